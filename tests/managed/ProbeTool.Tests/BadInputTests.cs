namespace ProbeTool.Tests;

/// <summary>
/// The bad-input catalogue from .NET (docs/reliability.md#bad-input): each broken file gives
/// the typed exception of its status, with the native message naming the file (and the field),
/// and nothing else (no crash, no other exception type).
/// </summary>
[TestFixture]
public class BadInputTests
{
    private string _dir = "";

    [SetUp]
    public void SetUp()
    {
        _dir = ProbeTool.TestSupport.TestRunFolder.Fresh("bad-input-" + TestContext.CurrentContext.Test.Name);
    }

    private string Write(string name, byte[] bytes)
    {
        string path = Path.Combine(_dir, name);
        File.WriteAllBytes(path, bytes);
        return path;
    }

    private string Write(string name, string text) => Write(name, System.Text.Encoding.UTF8.GetBytes(text));

    private static uint Crc32(ReadOnlySpan<byte> bytes)
    {
        uint c = 0xFFFFFFFF;
        foreach (byte b in bytes)
        {
            c ^= b;
            for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
        }
        return ~c;
    }

    private static void ExpectNamed(ProbeToolException e, params string[] parts)
    {
        foreach (string p in parts) Assert.That(e.NativeMessage, Does.Contain(p));
    }

    [Test]
    public void BrokenImagesAreTypedErrorsNamingTheFile()
    {
        ExpectNamed(Assert.Throws<ProbeToolIOException>(() => NativeImage.Load(Path.Combine(_dir, "missing.png")))!, "missing.png");
        ExpectNamed(Assert.Throws<ProbeToolFormatException>(() => NativeImage.Load(Write("empty.png", Array.Empty<byte>())))!, "empty.png");
        using (var img = NativeImage.Create(32, 24, 3, PixelType.U8)) img.Save(Path.Combine(_dir, "good.png"));
        byte[] good = File.ReadAllBytes(Path.Combine(_dir, "good.png"));
        ExpectNamed(Assert.Throws<ProbeToolFormatException>(() => NativeImage.Load(Write("cut.png", good[..(good.Length / 2)])))!, "cut.png");
        ExpectNamed(Assert.Throws<ProbeToolFormatException>(() => NativeImage.Load(Write("text.png", "not a png")))!, "text.png");
        // A PNG header claiming 100,000 x 100,000 pixels: refused before anything is allocated.
        byte[] huge = Convert.FromHexString("89504E470D0A1A0A0000000D49484452000186A0000186A00802000000");
        uint crc = Crc32(huge.AsSpan(12, 17));
        byte[] withCrc = [.. huge, (byte)(crc >> 24), (byte)(crc >> 16), (byte)(crc >> 8), (byte)crc];
        ExpectNamed(Assert.Throws<ProbeToolFormatException>(() => NativeImage.Load(Write("huge.png", withCrc)))!, "huge.png", "100000");
    }

    [Test]
    public void BrokenJsonFilesAreFormatErrorsNamingTheField()
    {
        ExpectNamed(Assert.Throws<ProbeToolFormatException>(() => Rig.Load(Write("rig.json", "{\"marker\": ")))!, "rig.json");
        ExpectNamed(Assert.Throws<ProbeToolFormatException>(() => Rig.Load(Write("rig3.json",
            "{\"marker\": {\"family\": \"tag36h11\", \"id\": 0, \"size_m\": 0.1}, \"sphere\": {\"center_m\": [0.12, 0], \"radius_m\": 0.03}}")))!,
            "rig3.json", "sphere.center_m");
        ExpectNamed(Assert.Throws<ProbeToolFormatException>(() => CameraModel.Load(Write("c.cameramodel", "{ 'lensmodel': 'LENSMODEL_PINHOLE', ")))!,
            "c.cameramodel");
    }

    [Test]
    public void UnwritableOutputIsAnIOErrorAndKeepsThePreviousFile()
    {
        using var img = NativeImage.Create(16, 8, 3, PixelType.U8);
        ExpectNamed(Assert.Throws<ProbeToolIOException>(() => img.Save(Path.Combine(_dir, "no", "such", "out.png")))!, "out.png");
        string previous = Path.Combine(_dir, "kept.png");
        img.Save(previous);
        byte[] before = File.ReadAllBytes(previous);
        using var hdr = NativeImage.Create(16, 8, 3, PixelType.F32);
        // A float image cannot be a PNG: refused, and the file already there is untouched.
        Assert.Throws<ProbeToolArgumentException>(() => hdr.Save(previous));
        Assert.That(File.ReadAllBytes(previous), Is.EqualTo(before));
        Assert.That(Directory.GetFiles(_dir, ".*tmp-*"), Is.Empty);
    }
}
