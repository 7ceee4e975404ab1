using System.Diagnostics;
using System.Text.Json;

namespace ProbeTool.Tests;

/// <summary>The HDR bindings and the CLI's <c>calibrate response</c> and <c>merge</c> commands on a studio bracket.</summary>
[NonParallelizable]
public class HdrTests
{
    private TestSupport.TempDir _dir = null!;
    private string Bracket => Path.Combine(_dir.Path, "bracket");

    [OneTimeSetUp]
    public void SetUp()
    {
        string hdri = TestSupport.RequireHdri("interior.exr");
        _dir = new TestSupport.TempDir();
        using var camera = CameraModel.Create(CameraDescription.FromFov(480, 270, 60));
        // A bracket as a camera with its white balance locked writes it, lossless: the response
        // calibration assumes one colour balance over the bracket.
        using var studio = Studio.Create(new StudioOptions { HdriPath = hdri, Supersampling = 1, WhiteBalanceDrift = 0 }, camera);
        // A static camera (no sweep) stepping through 5 exposures two stops apart.
        var seq = new SequenceOptions
        {
            FrameCount = 5, OrbitSweepDeg = 0, TruthEnvHeight = 16, JpegQuality = 0,
            ExposuresS = [0.0005, 0.002, 0.008, 0.032, 0.128],
        };
        studio.WriteSequence(seq, Bracket);
    }

    [OneTimeTearDown]
    public void TearDown() => _dir?.Dispose();

    [Test]
    public void CalibratedCurveIsCloseToTheStudiosSrgb()
    {
        string response = _dir.File("response.json");
        var report = Hdr.CalibrateResponse(Bracket, response);
        Assert.That(report.FrameCount, Is.EqualTo(5));
        Assert.That(report.Samples, Has.All.GreaterThan(100));
        var curve = Hdr.LoadResponse(response);
        // Full scale: code 255 reads 1. The studio films through sRGB (code 128 = 0.2159);
        // tolerance 20% for a small frame (the native suite measures the curve's error).
        for (int c = 0; c < 3; c++)
        {
            Assert.That(curve[c][255], Is.EqualTo(1.0f).Within(1e-6));
            Assert.That(curve[c][128] / 0.2159, Is.EqualTo(1.0).Within(0.20), $"channel {c}");
        }
        using var doc = JsonDocument.Parse(File.ReadAllText(response));
        Assert.That(doc.RootElement.GetProperty("format").GetString(), Is.EqualTo("probetool.response"));
        Assert.That(doc.RootElement.GetProperty("made_by").GetProperty("method").GetString(), Is.EqualTo("debevec-malik"));
    }

    [Test]
    public void MergeSaysWhereTheResponseCameFrom()
    {
        string merged = _dir.File("merged.exr");
        var report = Hdr.Merge(Bracket, merged);
        Assert.That(report.ResponseSource, Is.EqualTo(ResponseSource.FramesJson));  // the studio names sRGB
        Assert.That(report.MinExposureS, Is.EqualTo(0.0005));
        Assert.That(report.MaxRadiance, Is.GreaterThan(0));
        using var image = NativeImage.Load(merged);
        Assert.That(image.Width, Is.EqualTo(480));
        // Without a response anywhere: sRGB assumed, and said so.
        string bare = Path.Combine(_dir.Path, "bare");
        Directory.CreateDirectory(bare);
        foreach (var f in Directory.GetFiles(Bracket, "frame_*.png"))
            File.Copy(f, Path.Combine(bare, Path.GetFileName(f)), true);
        var frames = JsonDocument.Parse(File.ReadAllText(Path.Combine(Bracket, "frames.json"))).RootElement.GetProperty("frames");
        File.WriteAllText(Path.Combine(bare, "frames.json"), $"{{\"frames\": {frames.GetRawText()}}}");
        Assert.That(Hdr.Merge(bare, _dir.File("bare.exr")).ResponseSource, Is.EqualTo(ResponseSource.AssumedSrgb));
    }

    [Test]
    public void BadFolderIsAnIOErrorNamingFramesJson()
    {
        using var empty = new TestSupport.TempDir();
        var e = Assert.Throws<ProbeToolIOException>(() => Hdr.CalibrateResponse(empty.Path, empty.File("r.json")));
        Assert.That(e!.Message, Does.Contain("frames.json"));
    }

    [Test]
    public void BadResponseFileNamesTheField()
    {
        string bad = _dir.File("bad-response.json");
        File.WriteAllText(bad, "{\"kind\": \"log\"}");
        var e = Assert.Throws<ProbeToolFormatException>(() => Hdr.LoadResponse(bad));
        Assert.That(e!.Message, Does.Contain("kind").And.Contain("bad-response.json"));
    }

    // ---------------------------------------------------------------- the CLI

    internal static (int Code, string Out, string Err) RunCli(params string[] args)
    {
        string config = AppContext.BaseDirectory.Contains("/Debug/") ? "Debug" : "Release";
        string dll = Path.Combine(TestSupport.RepoRoot, "managed", "ProbeTool.Cli", "bin", config, "net10.0", "probetool.dll");
        if (!File.Exists(dll))
            Assert.Fail($"{dll} is missing: build ProbeTool.sln ({config}) first");
        var psi = new ProcessStartInfo("dotnet") { RedirectStandardOutput = true, RedirectStandardError = true };
        psi.ArgumentList.Add(dll);
        foreach (var a in args)
            psi.ArgumentList.Add(a);
        using var p = Process.Start(psi)!;
        var stdout = p.StandardOutput.ReadToEndAsync();
        var stderr = p.StandardError.ReadToEndAsync();
        if (!p.WaitForExit(120_000))
        {
            p.Kill(true);
            Assert.Fail("the CLI did not finish in 120 s");
        }
        return (p.ExitCode, stdout.Result, stderr.Result);
    }

    [Test]
    public void CliCalibrateResponseErrorPath()
    {
        using var empty = new TestSupport.TempDir();
        var (code, _, err) = RunCli("calibrate", "response", "--input", empty.Path, "--out", empty.File("r.json"));
        Assert.That(code, Is.EqualTo(2), err);
        Assert.That(err, Does.StartWith("error: --input").And.Contain("frames.json"));
        (code, _, err) = RunCli("calibrate", "response", "--input", Path.Combine(empty.Path, "missing"), "--out", empty.File("r.json"));
        Assert.That(code, Is.EqualTo(2), err);
        Assert.That(err, Does.Contain("folder not found"));
        (code, _, err) = RunCli("calibrate", "response", "--input", Bracket, "--out", empty.File("r.json"), "--smoothness", "-1");
        Assert.That(code, Is.EqualTo(2), err);
        Assert.That(err, Does.Contain("--smoothness"));
    }

    [Test]
    public void CliCalibrateThenMergeRoundTrip()
    {
        using var tmp = new TestSupport.TempDir();
        string response = tmp.File("response.json"), merged = tmp.File("merged.exr");
        var (code, stdout, err) = RunCli("calibrate", "response", "--input", Bracket, "--out", response);
        Assert.That(code, Is.EqualTo(0), err);
        Assert.That(stdout, Does.Contain("response:"));
        var curve = Hdr.LoadResponse(response);
        Assert.That(curve[1][128] / 0.2159, Is.EqualTo(1.0).Within(0.20));
        (code, stdout, err) = RunCli("merge", "--input", Bracket, "--out", merged, "--response", response);
        Assert.That(code, Is.EqualTo(0), err);
        Assert.That(stdout, Does.Contain(response));
        using var image = NativeImage.Load(merged);
        Assert.That(image.Height, Is.EqualTo(270));
        (code, _, err) = RunCli("merge", "--input", Bracket, "--out", merged, "--response", tmp.File("none.json"));
        Assert.That(code, Is.EqualTo(2));
        Assert.That(err, Does.Contain("--response").And.Contain("file not found"));
    }

    [Test]
    public void CliMergeInDirectionSpace()
    {
        using var tmp = new TestSupport.TempDir();
        string env = tmp.File("env.exr");
        var (code, stdout, err) = RunCli("merge", "--directions", "--input", Bracket, "--out", env, "--env-height", "32",
                                         "--confidence", tmp.File("conf.exr"));
        Assert.That(code, Is.EqualTo(0), err);
        Assert.That(stdout, Does.Contain("static camera").And.Contain("direction space"));
        using (var map = NativeImage.Load(env))
            Assert.That((map.Width, map.Height), Is.EqualTo((64, 32)));
        (code, _, err) = RunCli("merge", "--directions", "--input", Bracket, "--out", env, "--pose", tmp.File("none.json"));
        Assert.That(code, Is.EqualTo(2));
        Assert.That(err, Does.Contain("--pose"));
        (code, _, err) = RunCli("merge", "--input", Bracket, "--out", env, "--env-height", "32");
        Assert.That(code, Is.EqualTo(2));
        Assert.That(err, Does.Contain("only with --directions"));
    }

    [Test]
    public void MergeDirectionsNeedsOnePosePerFrame()
    {
        using var camera = CameraModel.Load(Path.Combine(Bracket, "camera.cameramodel"));
        var rig = Rig.Load(Path.Combine(Bracket, "rig.json"));
        var pose = Pose.LookAt(new Vec3(0.3, -0.4, 0.3), new Vec3(0.06, 0, 0), new Vec3(0, 0, 1));
        var e = Assert.Throws<ProbeToolArgumentException>(() => Hdr.MergeDirections(Bracket, camera, rig, [pose, pose], _dir.File("e.exr")));
        Assert.That(e!.Message, Does.Contain("pose_count"));
    }
}
