using ProbeTool.Cli.Demo;

namespace ProbeTool.Cli.Tests;

/// <summary>The demo's end-to-end job, scored against the studio's truth and a golden image.</summary>
[TestFixture]
public class FirstLitFrameTests
{
    private const string Sunset = "/usr/share/blender/datafiles/studiolights/world/sunset.exr";
    private const string GoldenName = "first_lit_frame_320x180.png";
    // The golden (the renderer's image) on the ideal studio: on the realistic world the
    // distant-environment unwrap's p95 error exceeds 0.6 (the table's parallax, the post and the
    // camera body; `make demo`: p95 4.6 at 1280x720); FirstLitFrameRealisticTests measures the whole.
    private static readonly FirstLitFrameSettings Small = new(Sunset, Width: 320, Height: 180, Frames: 1, EnvHeight: 64, Ideal: true);

    private string _dir = "";
    private FirstLitFrameResult _result = null!;

    [OneTimeSetUp]
    public void RunTheJob()
    {
        _dir = TestRunFolder.Path("first-lit-frame");
        if (Directory.Exists(_dir)) Directory.Delete(_dir, true);
        _result = FirstLitFrame.Run(Small, _dir, new Progress<(double, string)>(), CancellationToken.None);
    }

    [Test]
    public void WritesEveryPromisedFile()
    {
        foreach (string f in new[] { "env.exr", "confidence.exr", "lit_diffuse.png", "lit_mirror.png", "lit_combined.png",
                                     "frames/frames.json", "frames/frame_00000.png", "frames/truth/env.exr",
                                     "env_hdr.exr", "confidence_hdr.exr", "bracket/frames.json" })
            Assert.That(File.Exists(Path.Combine(_dir, f)), Is.True, f);
    }

    [Test]
    public void UnwrapMatchesTheTruth()
    {
        // A 320x180 frame shows the sphere at ~25 px radius: tolerances are looser than the
        // native 1280x720 test (median 0.03 there). Median within 8 %, p95 within 60 %.
        Assert.That(_result.CoveredTexels, Is.GreaterThan(500));
        Assert.That(_result.MedianRelativeError, Is.LessThan(0.08));
        Assert.That(_result.P95RelativeError, Is.LessThan(0.6));
    }

    [Test]
    public void TheBracketRecoversTheSunThatOneFrameClips()
    {
        var b = _result.Bracket;
        Assert.That(b, Is.Not.Null);
        // The sun in the merged map: within two texels of the true map's brightest one (a texel of a
        // 64-row map is 2.8 deg; a pixel of the 25 px ball spans several), its irradiance within
        // 10 deg of it within 20% of the truth, where one 8-bit frame (clipped) has less than half
        // of it (measured: 3.97 deg, x0.907, x0.383). The lights cast the shadows.
        Assert.That(b!.PeakErrorDeg, Is.LessThan(6.0));
        Assert.That(b.PeakIrradianceRatio, Is.InRange(0.8, 1.2));
        Assert.That(b.SingleFrameRatio, Is.LessThan(0.5));
        Assert.That(_result.LightCount, Is.GreaterThanOrEqualTo(1));
    }

    [Test]
    public void TheObjectChangesTheFrame()
    {
        using var frame = NativeImage.Load(Path.Combine(_dir, "frames", "frame_00000.png"));
        using var lit = NativeImage.Load(_result.LitPaths["lit_combined"]);
        byte[] a = frame.ReadBytes(), b = lit.ReadBytes();
        int changed = 0;
        for (int i = 0; i < a.Length; i += 3)
            if (Math.Abs(a[i] - b[i]) + Math.Abs(a[i + 1] - b[i + 1]) + Math.Abs(a[i + 2] - b[i + 2]) > 30) changed++;
        // The virtual sphere (r = 3.5 cm) covers some hundreds of pixels at this size, not the whole frame.
        Assert.That(changed, Is.InRange(200, a.Length / 3 / 10));
    }

    /// <summary>
    /// Golden image with an epsilon: a channel may differ by 4 codes anywhere (Mesa versions,
    /// float order); at most 0.5 % of the pixels may differ by more. Regenerate with
    /// PROBETOOL_UPDATE_GOLDEN=1 after a deliberate change, and look at the new image.
    /// </summary>
    [Test]
    public void CombinedFrameMatchesTheGolden()
    {
        string golden = Path.Combine(TestContext.CurrentContext.TestDirectory, "golden", GoldenName);
        if (Environment.GetEnvironmentVariable("PROBETOOL_UPDATE_GOLDEN") == "1")
        {
            string source = Path.GetFullPath(Path.Combine(TestContext.CurrentContext.TestDirectory, "../../../golden", GoldenName));
            File.Copy(_result.LitPaths["lit_combined"], source, true);
            Assert.Pass($"golden rewritten: {source}");
        }
        Assert.That(File.Exists(golden), Is.True, $"{golden} is missing: run with PROBETOOL_UPDATE_GOLDEN=1");
        using var expected = NativeImage.Load(golden);
        using var actual = NativeImage.Load(_result.LitPaths["lit_combined"]);
        Assert.That((actual.Width, actual.Height), Is.EqualTo((expected.Width, expected.Height)));
        byte[] e = expected.ReadBytes(), a = actual.ReadBytes();
        int beyond = 0, worst = 0;
        for (int i = 0; i < e.Length; i += 3)
        {
            int d = Math.Max(Math.Abs(e[i] - a[i]), Math.Max(Math.Abs(e[i + 1] - a[i + 1]), Math.Abs(e[i + 2] - a[i + 2])));
            worst = Math.Max(worst, d);
            if (d > 4) beyond++;
        }
        double fraction = beyond / (e.Length / 3.0);
        Assert.That(fraction, Is.LessThanOrEqualTo(0.005), $"{beyond} pixels differ by more than 4 codes (worst {worst})");
    }
}

/// <summary>
/// The same job on the studio's realistic default world (JPEG frames, the table and the tag in
/// the mirror, the post, the camera body, the lens's effects) at 640x360 (ball ~50 px in
/// radius): the whole, measured against the truth (what the ball's centre sees, the table
/// included). At the golden's 320x180 the bracket's brightest texel lands 155 deg from the sun,
/// so this runs larger. Diagnosed (measured, `probetool demo --width 320 --height 180 --frames 1
/// --env-height 64`): the brightest texel of env_hdr.exr (11.1, grey, at texel (3,35)) is a rim
/// texel of confidence 0.017 (the sun's 0.11), one short exposure's near-floor code read as
/// radiance (code ~7 at 0.0002 s); the sun, which JPEG smears on this 25 px ball (the shortest
/// frame's brightest code 13 is not the sun's), peaks at 4.9 there. Fixed since: the demo scores
/// the bracket's sun over the merged map's texels of confidence >= 0.05
/// (pt_dominant_light_confident); the same command then measures the sun 3.32 deg off, x0.851
/// (one frame x0.396), median 0.051, p95 4.31 over 6465 texels. This test still runs at 640x360.
/// </summary>
[TestFixture]
public class FirstLitFrameRealisticTests
{
    private static readonly FirstLitFrameSettings Medium = new(
        "/usr/share/blender/datafiles/studiolights/world/sunset.exr", Width: 640, Height: 360, Frames: 1, EnvHeight: 64);

    [Test]
    public void UnwrapAndBracketOnTheRealisticWorld()
    {
        string dir = TestRunFolder.Path("first-lit-frame-realistic");
        if (Directory.Exists(dir)) Directory.Delete(dir, true);
        var result = FirstLitFrame.Run(Medium, dir, new Progress<(double, string)>(), CancellationToken.None);
        var b = result.Bracket!;
        TestContext.Out.WriteLine($"realistic: {result.CoveredTexels} texels, median {result.MedianRelativeError:0.000}, p95 {result.P95RelativeError:0.000}; " +
                                  $"bracket sun {b.PeakErrorDeg:0.00} deg, x{b.PeakIrradianceRatio:0.000} (one frame x{b.SingleFrameRatio:0.000})");
        Assert.That(File.Exists(Path.Combine(dir, "frames", "frame_00000.jpg")), Is.True, "the realistic studio writes JPEG");
        // Measured: 7368 texels, median 0.043, p95 3.60; the bracket's sun 1.95 deg off, x0.809
        // (one frame x0.388). Tolerances: the median as the ideal fixture's (8 %); the p95 below 5
        // (the ideal's 0.6 grows with the near world the distant-environment unwrap gets wrong:
        // the mirrored table's ~3 cm parallax, the post's nadir, the camera body); the sun within
        // 6 deg (two 2.8 deg texels), its irradiance 0.65-1.2 of the truth (the ideal fixture
        // 0.8-1.2; `make demo` at 1280x720 keeps x0.76 on this world), one frame under half.
        Assert.That(result.CoveredTexels, Is.GreaterThan(2000));
        Assert.That(result.MedianRelativeError, Is.LessThan(0.08));
        Assert.That(result.P95RelativeError, Is.LessThan(5.0));
        Assert.That(b.PeakErrorDeg, Is.LessThan(6.0));
        Assert.That(b.PeakIrradianceRatio, Is.InRange(0.65, 1.2));
        Assert.That(b.SingleFrameRatio, Is.LessThan(0.5));
    }
}
