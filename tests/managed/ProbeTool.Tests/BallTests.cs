using System.Runtime.CompilerServices;
using System.Runtime.InteropServices;
using System.Text.Json;
using ProbeTool.Interop;

namespace ProbeTool.Tests;

/// <summary><see cref="Ball.Process"/> on a studio bracket (a ball beside a tag, no tag used), its typed errors and struct mirrors.</summary>
[NonParallelizable]
public class BallTests
{
    private TestSupport.TempDir _dir = null!;
    private List<string> _frames = null!;
    private readonly double[] _exposures = [0.002, 0.008, 0.032];

    [OneTimeSetUp]
    public void SetUp()
    {
        string hdri = TestSupport.RequireHdri("courtyard.exr");
        _dir = new TestSupport.TempDir();
        using var camera = CameraModel.Create(CameraDescription.FromFov(960, 540, 50));
        // PNG crops without EXIF on the idealised studio: the binding's contract, not the finder's realism
        // (tests/native ball_test.cpp films the post, the photographer and vignetting).
        using var studio = Studio.Create(new StudioOptions { HdriPath = hdri, Supersampling = 1 }.Ideal(), camera);
        var seq = new SequenceOptions { JpegQuality = 0, FrameCount = 3, OrbitSweepDeg = 0, OrbitRadiusM = 0.3, TruthEnvHeight = 16, ExposuresS = _exposures };
        studio.WriteSequence(seq, _dir.Path);
        _frames = Directory.GetFiles(_dir.Path, "frame_*.*").Order(StringComparer.Ordinal).ToList();
    }

    [OneTimeTearDown]
    public void TearDown() => _dir?.Dispose();

    [Test]
    public void BracketGivesTheMapsAndBallJson()
    {
        string outDir = _dir.File("out");
        var result = Ball.Process(_frames, outDir, new BallOptions { ExposuresS = _exposures, EnvHeight = 64, Response = "srgb" });
        Assert.That(result.Images, Has.Count.EqualTo(3));
        Assert.That(result.Images.Select(i => i.Used), Is.All.True, string.Join("; ", result.Images.Select(i => i.Why)));
        Assert.That(result.Perspective, Is.False);
        Assert.That(result.Mapping, Is.EqualTo("far-camera (orthographic)"));
        Assert.That(result.BlindSpot, Is.EqualTo("empty (zero confidence)"));
        Assert.That(result.Coverage, Is.GreaterThan(0.8).And.LessThanOrEqualTo(1.0));
        // The same ball in all three frames of a static camera: radii within 4 px of each other
        // (measured up to 3.6 px of 72 on these small frames: the finder's spread over exposures).
        double r0 = result.Images[0].RadiusPx;
        Assert.That(result.Images.Select(i => i.RadiusPx), Is.All.EqualTo(r0).Within(4.0));
        foreach (string f in new[] { "env.exr", "env.hdr", "angular.exr", "confidence.exr", "lighting.json", "ball.json", "preview.png" })
            Assert.That(File.Exists(Path.Combine(outDir, f)), f);
        using var doc = JsonDocument.Parse(File.ReadAllText(Path.Combine(outDir, "ball.json")));
        var first = doc.RootElement.GetProperty("images")[0];
        Assert.That(first.GetProperty("radius_px").GetDouble(), Is.EqualTo(r0).Within(1e-9));
        Assert.That(first.GetProperty("exposure_s").GetDouble(), Is.EqualTo(0.002));
        Assert.That(File.Exists(Path.Combine(outDir, first.GetProperty("overlay").GetString()!)));
        using var env = NativeImage.Load(Path.Combine(outDir, "env.exr"));
        Assert.That((env.Width, env.Height), Is.EqualTo((128, 64)));
    }

    [Test]
    public void RefusalsAreTyped()
    {
        Assert.Throws<ProbeToolIOException>(() => Ball.Process([_dir.File("missing.png")], _dir.File("o1")));
        Assert.Throws<ProbeToolArgumentException>(() => Ball.Process(_frames, _dir.File("o2")));  // no exposure for 3 PNGs
        var bad = new BallOptions { ExposuresS = _exposures, Circles = [new(1, 1, 1), new(1, 1, 1)] };
        var e = Assert.Throws<ProbeToolArgumentException>(() => Ball.Process(_frames, _dir.File("o3"), bad))!;
        Assert.That(e.Message, Does.Contain("--ball"));
        string blank = _dir.File("blank.png");
        using (var img = NativeImage.Create(320, 240, 3, PixelType.U8)) img.Save(blank);
        var nf = Assert.Throws<NotFoundException>(() => Ball.Process([blank], _dir.File("o4")))!;
        Assert.That(nf.Message, Does.Contain("blank.png"));
    }
}
