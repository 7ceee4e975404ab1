namespace ProbeTool.Cli.Tests;

/// <summary>frames.json entries that leave exposure_s or gain out take them from the frame's EXIF.</summary>
[TestFixture]
public class FramesFileTests
{
    private string _dir = "";

    [SetUp]
    public void MakeFolder()
    {
        _dir = Path.Combine(Path.GetTempPath(), "probetool-cli-tests", "frames-exif");
        if (Directory.Exists(_dir)) Directory.Delete(_dir, true);
        Directory.CreateDirectory(_dir);
        using var img = NativeImage.Create(16, 16, 3, PixelType.U8);
        img.WriteBytes(Enumerable.Repeat((byte)90, 16 * 16 * 3).ToArray());
        Photo.WriteJpeg(img, Path.Combine(_dir, "IMG_1.jpg"), 90, new PhotoMetadata { ExposureS = 1.0 / 125, Iso = 200 });
        img.Save(Path.Combine(_dir, "plain.png"));
    }

    private string Frames(string json)
    {
        string path = Path.Combine(_dir, "frames.json");
        File.WriteAllText(path, json);
        return path;
    }

    [Test]
    public void ExposureAndGainComeFromExifWhenLeftOut()
    {
        var entries = FramesFile.Load("--input", Frames("""{"frames": [{"file": "IMG_1.jpg"}, {"file": "IMG_1.jpg", "exposure_s": 0.5, "gain": 3}]}"""));
        Assert.That((entries[0].ExposureS, entries[0].Gain), Is.EqualTo((1.0 / 125, 2.0)));
        Assert.That((entries[1].ExposureS, entries[1].Gain), Is.EqualTo((0.5, 3.0)));  // listed values win
    }

    [Test]
    public void MissingExposureWithoutExifNamesTheFieldAndTheFile()
    {
        var e = Assert.Throws<UserErrorException>(() => FramesFile.Load("--input", Frames("""{"frames": [{"file": "plain.png"}]}""")));
        Assert.That(e!.Message, Does.Contain("frames[0].exposure_s").And.Contain("plain.png has no EXIF ExposureTime"));
    }

    [Test]
    public void JpegFrameLoadsThroughTheImageLoader()
    {
        // What unwrap --frame, calibrate and the demo use to read a frame.
        using var frame = NativeImage.Load(Path.Combine(_dir, "IMG_1.jpg"));
        Assert.That((frame.Width, frame.Height, frame.Channels, frame.PixelType), Is.EqualTo((16, 16, 3, PixelType.U8)));
        Assert.That(frame.ReadBytes().Max() - frame.ReadBytes().Min(), Is.LessThanOrEqualTo(2));  // flat grey, JPEG within 2 codes
    }
}
