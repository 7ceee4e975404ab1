namespace ProbeTool.Tests;

/// <summary>Photographs through the .NET binding: metadata, pixels, and typed refusals naming the file.</summary>
public class PhotoTests
{
    private static NativeImage Rgb8(int w, int h)
    {
        var img = NativeImage.Create(w, h, 3, PixelType.U8);
        img.WriteBytes(Enumerable.Range(0, w * h * 3).Select(i => (byte)(30 + i % 170)).ToArray());
        return img;
    }

    private static readonly PhotoMetadata Phone = new()
    {
        ExposureS = 1.0 / 1000, Iso = 320, FNumber = 2.2, FocalLengthMm = 4.7, FocalLength35mm = 28,
        Make = "ProbeTool", Model = "Managed Phone — ü", SensorWidthMm = 5.6, SensorHeightMm = 4.2, Orientation = 1,
    };

    [Test]
    public void JpegMetadataRoundTripsEveryField()
    {
        using var tmp = new TestSupport.TempDir();
        string path = tmp.File("phone.jpg");
        using (var img = Rgb8(56, 42)) Photo.WriteJpeg(img, path, 90, Phone);
        var info = Photo.ReadInfo(path);
        Assert.That((info.Format, info.Width, info.Height, info.Channels, info.Bits, info.Linear),
            Is.EqualTo((PhotoFormat.Jpeg, 56, 42, 3, 8, false)));
        var m = info.Metadata;
        Assert.That(m.ExposureS, Is.EqualTo(1.0 / 1000));
        Assert.That(m.Iso, Is.EqualTo(320));
        Assert.That(m.Gain, Is.EqualTo(3.2).Within(1e-12));
        Assert.That(m.FNumber, Is.EqualTo(2.2).Within(1e-9));
        Assert.That(m.FocalLengthMm, Is.EqualTo(4.7).Within(1e-9));
        Assert.That(m.FocalLength35mm, Is.EqualTo(28));
        Assert.That(m.Make, Is.EqualTo("ProbeTool"));
        Assert.That(m.Model, Is.EqualTo("Managed Phone — ü"));  // UTF-8 through the fixed buffer
        Assert.That(m.Orientation, Is.EqualTo(1));
        // Through FocalPlaneX/YResolution (pixels per cm, a fraction over 10^6).
        Assert.That(m.SensorWidthMm!.Value, Is.EqualTo(5.6).Within(1e-5));
        Assert.That(m.SensorHeightMm!.Value, Is.EqualTo(4.2).Within(1e-5));
        Assert.That(m.FocalPlanePxPerMmX!.Value, Is.EqualTo(10.0).Within(1e-6));
        using var back = Photo.Load(path, out var loaded);
        Assert.That((back.Width, back.Height, back.PixelType), Is.EqualTo((56, 42, PixelType.U8)));
        Assert.That(loaded, Is.EqualTo(info));  // records: the metadata compared field by field
    }

    [Test]
    public void AbsentFieldsAreNull()
    {
        using var tmp = new TestSupport.TempDir();
        string path = tmp.File("bare.png");
        using (var img = Rgb8(8, 8)) img.Save(path);
        var info = Photo.ReadInfo(path);
        Assert.That(info.Format, Is.EqualTo(PhotoFormat.Png));
        Assert.That(info.Metadata, Is.EqualTo(new PhotoMetadata()));
    }

    [Test]
    public void DngIsLinearFloatWithItsExposure()
    {
        using var tmp = new TestSupport.TempDir();
        string path = tmp.File("raw.dng");
        float[] radiance = Enumerable.Range(0, 32 * 24 * 3).Select(i => 0.02f + 0.9f * i / (32 * 24 * 3)).ToArray();
        using (var img = NativeImage.Create(32, 24, 3, PixelType.F32))
        {
            img.WriteFloats(radiance);
            Photo.WriteDng(img, path, new PhotoMetadata { ExposureS = 0.5, Iso = 100, Model = "Managed DNG" });
        }
        using var back = Photo.Load(path, out var info);
        Assert.That((info.Format, info.Linear, info.Bits, back.PixelType), Is.EqualTo((PhotoFormat.Raw, true, 16, PixelType.F32)));
        Assert.That(info.Metadata.ExposureS, Is.EqualTo(0.5));
        Assert.That(info.Metadata.Gain, Is.EqualTo(1.0));
        Assert.That(info.Metadata.Model, Is.EqualTo("Managed DNG"));
        // LibRaw's linear decode returns the written radiance: 16-bit quantisation and LibRaw's
        // truncating colour conversion, within 3 codes of 65535 (5e-5).
        float[] px = back.ReadFloats();
        Assert.That(px.Zip(radiance, (a, b) => Math.Abs(a - b)).Max(), Is.LessThan(5e-5));
    }

    [Test]
    public void MissingFileIsAnIOExceptionNamingIt()
    {
        var e = Assert.Throws<ProbeToolIOException>(() => Photo.ReadInfo("/nonexistent/shot.jpg"));
        Assert.That(e!.Message, Does.Contain("/nonexistent/shot.jpg"));
    }

    [Test]
    public void TruncatedEmptyAndMisnamedFilesAreFormatExceptionsNamingThem()
    {
        using var tmp = new TestSupport.TempDir();
        string whole = tmp.File("whole.jpg");
        using (var img = Rgb8(96, 64)) Photo.WriteJpeg(img, whole, 95);
        byte[] bytes = File.ReadAllBytes(whole);
        File.WriteAllBytes(tmp.File("cut.jpg"), bytes[..(bytes.Length * 2 / 3)]);
        File.WriteAllBytes(tmp.File("empty.jpg"), []);
        File.WriteAllText(tmp.File("notes.png"), "not an image");
        foreach (var (name, what) in new[] { ("cut.jpg", "truncated JPEG"), ("empty.jpg", "empty file"), ("notes.png", "not a photo") })
        {
            var e = Assert.Throws<ProbeToolFormatException>(() => Photo.Load(tmp.File(name), out _).Dispose(), name);
            Assert.That(e!.Message, Does.Contain(tmp.File(name)).And.Contain(what));
        }
    }

    [Test]
    public void TooLargeForTheCallersLimit()
    {
        using var tmp = new TestSupport.TempDir();
        string path = tmp.File("a.jpg");
        using (var img = Rgb8(30, 20)) Photo.WriteJpeg(img, path, 80);
        var e = Assert.Throws<ProbeToolFormatException>(() => Photo.ReadInfo(path, new PhotoReadOptions { MaxPixels = 100 }));
        Assert.That(e!.Message, Does.Contain("30x20 pixels"));
        Assert.That(new PhotoReadOptions().MaxPixels, Is.EqualTo(400_000_000));
    }

    [Test]
    public void WriterRefusesBadArguments()
    {
        using var tmp = new TestSupport.TempDir();
        using var img = Rgb8(8, 8);
        Assert.Throws<ProbeToolArgumentException>(() => Photo.WriteJpeg(img, tmp.File("q.jpg"), 0));
        Assert.Throws<ProbeToolArgumentException>(() => Photo.WriteJpeg(img, tmp.File("e.jpg"), 90, new PhotoMetadata { ExposureS = -1 }));
        Assert.Throws<ArgumentException>(() => Photo.WriteJpeg(img, tmp.File("m.jpg"), 90, new PhotoMetadata { Make = new string('x', 64) }));
        Assert.Throws<ProbeToolArgumentException>(() => Photo.WriteDng(img, tmp.File("u8.dng")));
        using var small = NativeImage.Create(16, 16, 3, PixelType.F32);
        var e = Assert.Throws<ProbeToolArgumentException>(() => Photo.WriteDng(small, tmp.File("small.dng")));
        Assert.That(e!.Message, Does.Contain("small.dng").And.Contain("22x22"));
    }
}
