using System.Text.Json;

namespace ProbeTool.Tests;

/// <summary>
/// The mirror-reflectance calibration against the studio's truth: a folder filmed with the table
/// in the mirror, measured through the binding and through <c>probetool calibrate reflectance</c>.
/// </summary>
[NonParallelizable]
public class ReflectanceTests
{
    private static readonly Rgb Truth = new(0.80, 0.72, 0.60);

    // Low over the tag, looking past it at the sphere: the tag's reflection is large in it.
    private static SequenceOptions LowOrbit(int frames) => new()
    {
        FrameCount = frames, OrbitRadiusM = 0.22, OrbitHeightM = 0.16, OrbitStartDeg = -160, OrbitSweepDeg = 40, TruthEnvHeight = 16,
        JpegQuality = 0,  // PNG: JPEG's 4:2:0 chroma blurs the thin white border's blue
    };

    private static void AssertWithin3Percent(Rgb measured)
    {
        // 8-bit sRGB frames with noise and poses from the tag's corners: 3% per channel.
        Assert.That(measured.R, Is.EqualTo(Truth.R).Within(0.03 * Truth.R));
        Assert.That(measured.G, Is.EqualTo(Truth.G).Within(0.03 * Truth.G));
        Assert.That(measured.B, Is.EqualTo(Truth.B).Within(0.03 * Truth.B));
    }

    [Test]
    public void FromAStudioFolderWithTheTableInTheMirror()
    {
        string hdri = TestSupport.RequireHdri("courtyard.exr");
        using var camera = CameraModel.Create(new CameraDescription("LENSMODEL_OPENCV4", [600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0], 640, 480));
        var truthRig = Rig.Defaults() with { SphereReflectance = Truth };
        Assert.That(new StudioOptions().MirrorReflectsTable, Is.True);  // on by default: the ball mirrors the table, as a real one does
        // The ideal studio with the table in the mirror: vignetting would differ between the border
        // seen directly and in the mirror, and this close orbit's motion blur smears the tag.
        using var studio = Studio.Create(new StudioOptions { HdriPath = hdri, Rig = truthRig }.Ideal() with { MirrorReflectsTable = true }, camera);
        using var dir = new TestSupport.TempDir();
        studio.WriteSequence(LowOrbit(3), dir.Path);

        var nominal = truthRig with { SphereReflectance = Rgb.Gray(0.5) };
        var stages = new List<string>();
        string report = dir.File("report.json");
        var r = Calibration.CalibrateReflectance(dir.Path, camera, nominal, reportPath: report,
            progress: new TestSupport.SyncProgress<(double Fraction, string Stage)>(p => stages.Add(p.Stage)));
        AssertWithin3Percent(r.Reflectance);
        Assert.That(r.Rig.SphereReflectance, Is.EqualTo(r.Reflectance));
        Assert.That(r.Rig.SphereCenterM, Is.EqualTo(nominal.SphereCenterM));
        Assert.That(r.ViewsUsed, Is.EqualTo(3));
        Assert.That(r.MirrorPixels, Is.GreaterThan(100));
        Assert.That(r.ResponseSource, Is.EqualTo(ResponseSource.FramesJson));
        Assert.That(stages, Does.Contain("measuring the border"));
        using var json = JsonDocument.Parse(File.ReadAllText(report));
        Assert.That(json.RootElement.GetProperty("views").GetArrayLength(), Is.EqualTo(3));
        Assert.That(json.RootElement.GetProperty("reflectance")[1].GetDouble(), Is.EqualTo(r.Reflectance.G).Within(1e-12));
    }

    [Test]
    public void NoFramesFolderIsAnIOErrorNamingIt()
    {
        using var camera = CameraModel.Create(new CameraDescription("LENSMODEL_OPENCV4", [600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0], 640, 480));
        using var dir = new TestSupport.TempDir();
        var e = Assert.Throws<ProbeToolIOException>(() => Calibration.CalibrateReflectance(dir.Path, camera, Rig.Defaults()));
        Assert.That(e!.Message, Does.Contain("frames.json"));
    }

    [Test]
    public void CliSimulatesThenCalibratesTheReflectance()
    {
        string hdri = TestSupport.RequireHdri("courtyard.exr");
        using var dir = new TestSupport.TempDir();
        string frames = dir.File("frames");
        (Rig.Defaults() with { SphereReflectance = Truth }).Save(dir.File("truth-rig.json"));
        var (code, _, err) = HdrTests.RunCli("simulate", "--hdri", hdri, "--out", frames, "--frames", "3", "--rig", dir.File("truth-rig.json"),
                                             "--width", "640", "--height", "480", "--fov-deg", "56", "--supersampling", "1",
                                             "--orbit-radius-m", "0.22", "--orbit-height-m", "0.16", "--orbit-start-deg", "-160",
                                             "--orbit-sweep-deg", "40", "--ideal", "--mirror-reflects-table");  // as above: the table in the mirror alone
        Assert.That(code, Is.EqualTo(0), err);
        (Rig.Defaults() with { SphereReflectance = Rgb.Gray(0.5) }).Save(dir.File("rig.json"));
        string outRig = dir.File("calibrated.json");
        (code, string stdout, err) = HdrTests.RunCli("calibrate", "reflectance", "--input", frames, "--camera", Path.Combine(frames, "camera.cameramodel"),
                                                     "--rig", dir.File("rig.json"), "--out", outRig, "--report", dir.File("report"));
        Assert.That(code, Is.EqualTo(0), err);
        Assert.That(stdout, Does.Contain("reflectance:"));
        AssertWithin3Percent(Rig.Load(outRig).SphereReflectance);
        foreach (string f in new[] { "report.json", "report.md", "per_view_reflectance.png" })
            Assert.That(File.Exists(dir.File("report/" + f)), Is.True, f);
        // Errors name the option and what is missing.
        (code, _, err) = HdrTests.RunCli("calibrate", "reflectance", "--input", dir.File("report"), "--camera", Path.Combine(frames, "camera.cameramodel"),
                                         "--rig", dir.File("rig.json"), "--out", outRig);
        Assert.That(code, Is.EqualTo(2));
        Assert.That(err, Does.Contain("--input").And.Contain("frames.json"));
    }
}
