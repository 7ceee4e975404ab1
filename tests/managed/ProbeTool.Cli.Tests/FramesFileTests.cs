namespace ProbeTool.Cli.Tests;

/// <summary>frames.json entries that leave exposure_s or gain out take them from the frame's EXIF.</summary>
[TestFixture]
public class FramesFileTests
{
    private string _dir = "";

    [SetUp]
    public void MakeFolder()
    {
        _dir = TestRunFolder.Path("frames-exif");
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

    // frames.json is read natively, by the folder source every command and LightProbe use.
    private static List<FrameInfo> ReadAll(string dir)
    {
        using var source = FrameSource.Open(dir, new SourceOptions { Threaded = false });
        var infos = new List<FrameInfo>();
        while (source.Read(out var info) is NativeImage frame)
        {
            frame.Dispose();
            infos.Add(info);
        }
        return infos;
    }

    [Test]
    public void ExposureAndGainComeFromExifWhenLeftOut()
    {
        Frames("""{"frames": [{"file": "IMG_1.jpg", "timestamp_s": 0}, {"file": "IMG_1.jpg", "timestamp_s": 0.1, "exposure_s": 0.5, "gain": 3}]}""");
        var entries = ReadAll(_dir);
        Assert.That(entries, Has.Count.EqualTo(2));
        Assert.That(entries[0].ExposureS, Is.EqualTo(1.0 / 125).Within(1e-12));
        Assert.That(entries[0].Gain, Is.EqualTo(2.0).Within(1e-12));
        Assert.That((entries[1].ExposureS, entries[1].Gain), Is.EqualTo((0.5, 3.0)));  // listed values win
    }

    [Test]
    public void MissingExposureWithoutExifNamesTheFieldAndTheFile()
    {
        Frames("""{"frames": [{"file": "plain.png", "timestamp_s": 0}]}""");
        var e = Assert.Catch<ProbeToolException>(() => ReadAll(_dir));
        Assert.That(e!.Message, Does.Contain("exposure_s").And.Contain("plain.png has no EXIF ExposureTime"));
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
