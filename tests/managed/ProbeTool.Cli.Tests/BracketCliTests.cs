using System.Text.Json;

namespace ProbeTool.Cli.Tests;

/// <summary>
/// A recorded bracket through the CLI: <c>simulate</c> writes a static 5-exposure bracket 4 stops
/// apart (frames.json gives each its exposure), <c>probe</c> recognises it from the exposures
/// (no flag) and merges every frame with a tracked member's pose, and <c>merge --directions</c>
/// tracks the tag itself. The sun's energy against the truth is scored natively
/// (RecordedBracket.* in native/probe/tests/bracket_test.cpp); here the plumbing and the light.
/// </summary>
[TestFixture]
public class BracketCliTests
{
    private string _root = "";
    private string _frames = "";
    // 90 deg round the orbit from the sunset's sun (at -144 deg azimuth).
    private const string SunSideDeg = "-54";
    private const string Exposures = "8,0.5,0.03125,0.001953125,0.0001220703125";

    [OneTimeSetUp]
    public void Simulate()
    {
        _root = TestRunFolder.Path("bracket");
        if (Directory.Exists(_root)) Directory.Delete(_root, true);
        _frames = Path.Combine(_root, "frames");
        // The studio's realistic default (JPEG q85 with EXIF, the table and the photographer in the mirror, the post, blur,
        // vignetting, ...), 1280x720 (at 640x480 the light tracker reports no light within 5 frames), sunset, a static camera
        // 90 deg round the orbit from the sun (its reflection halfway out on the ball; from the sun's side the photographer's
        // mirrored body hides the sun, and the brightest light is the glow 17 deg above it, measured), as the native
        // RecordedBracket tests. 5 exposures 4 stops apart, the shortest keeping the sun in range (its brightest texel ~0.64 of
        // full scale).
        int code = new Commands.SimulateCommand().Build().Parse(
            ["--out", _frames, "--frames", "5", "--width", "1280", "--height", "720", "--orbit-sweep-deg", "0",
             "--orbit-start-deg", SunSideDeg, "--supersampling", "1", "--exposure-s", Exposures]).Invoke();
        Assert.That(code, Is.EqualTo(0));
    }

    private string Probe(string name, params string[] extra)
    {
        string outDir = Path.Combine(_root, name);
        int code = new Commands.ProbeCommand().Build().Parse(
            ["--input", _frames, "--camera", Path.Combine(_frames, "camera.cameramodel"), "--rig", Path.Combine(_frames, "rig.json"),
             "--out", outDir, .. extra]).Invoke();
        Assert.That(code, Is.EqualTo(0));
        return outDir;
    }

    private static List<JsonElement> Lines(string outDir) =>
        File.ReadAllLines(Path.Combine(outDir, "frames.jsonl")).Select(l => JsonDocument.Parse(l).RootElement.Clone()).ToList();

    [Test]
    public void ProbeRecognisesTheBracketAndKeepsTheSun()
    {
        var lines = Lines(Probe("auto"));
        Assert.That(lines, Has.Count.EqualTo(5));
        int merged = 0;
        foreach (var l in lines)
        {
            Assert.That(l.TryGetProperty("clipped_fraction", out var clipped), Is.True);
            Assert.That(l.TryGetProperty("dark_fraction", out var dark), Is.True);
            Assert.That(clipped.GetDouble() + dark.GetDouble(), Is.InRange(0.0, 1.0));
            merged += (l.GetProperty("updated").GetBoolean() ? 1 : 0) + l.GetProperty("deferred_merged").GetInt32();
        }
        // Every frame goes into the map, the short ones with a tracked member's pose.
        Assert.That(merged, Is.EqualTo(5));
        Assert.That(lines.Skip(1).All(l => l.GetProperty("bracket").GetBoolean()), Is.True);
        Assert.That(lines.Count(l => l.GetProperty("pose_held").GetBoolean()), Is.GreaterThanOrEqualTo(2));
        // The shortest exposure is nearly all black, and went in all the same.
        Assert.That(lines[4].GetProperty("dark_fraction").GetDouble(), Is.GreaterThan(0.9));

        // The brightest light toward the HDRI's sun: within 5 deg (the adaptive light's centroid
        // takes in the sunset's glow above the sun: measured ~3.5 deg; the map's own brightest spot
        // is scored within 1 deg natively), not clipped (the short exposures hold it).
        using var truth = JsonDocument.Parse(File.ReadAllText(Path.Combine(_frames, "truth", "light.json")));
        double[] sun = truth.RootElement.GetProperty("direction").EnumerateArray().Select(e => e.GetDouble()).ToArray();
        using var lighting = JsonDocument.Parse(File.ReadAllText(Path.Combine(_root, "auto", "lighting.json")));
        var top = lighting.RootElement.GetProperty("lights")[0];
        double[] d = top.GetProperty("direction").EnumerateArray().Select(e => e.GetDouble()).ToArray();
        double deg = Math.Acos(Math.Clamp(d[0] * sun[0] + d[1] * sun[1] + d[2] * sun[2], -1, 1)) * 180 / Math.PI;
        Assert.That(deg, Is.LessThan(5.0));
        Assert.That(top.GetProperty("clipped").GetBoolean(), Is.False);

        // --bracket off: the frames whose tag does not read are lost (the sun with them: 0.13 of
        // its energy, natively), nothing kept for later.
        var off = Lines(Probe("off", "--bracket", "off"));
        Assert.That(off.Count(l => l.GetProperty("state").GetString() == "marker_lost" && !l.GetProperty("updated").GetBoolean()),
                    Is.GreaterThanOrEqualTo(2));
        Assert.That(off.All(l => !l.GetProperty("bracket").GetBoolean() && !l.GetProperty("deferred").GetBoolean()), Is.True);
    }

    [Test]
    public void BadBracketValueIsRefused()
    {
        int code = new Commands.ProbeCommand().Build().Parse(
            ["--input", _frames, "--camera", Path.Combine(_frames, "camera.cameramodel"), "--rig", Path.Combine(_frames, "rig.json"),
             "--out", Path.Combine(_root, "bad"), "--bracket", "maybe"]).Invoke();
        Assert.That(code, Is.EqualTo(2));
        code = new Commands.ProbeCommand().Build().Parse(
            ["--input", _frames, "--camera", Path.Combine(_frames, "camera.cameramodel"), "--rig", Path.Combine(_frames, "rig.json"),
             "--out", Path.Combine(_root, "bad"), "--auto-exposure", "on"]).Invoke();
        Assert.That(code, Is.EqualTo(2), "a folder's exposure cannot be set");
    }

    // merge --directions without --pose on a folder: its exit code and what it printed.
    private (int Code, string Stdout) MergeDirections(string frames, string env)
    {
        var r = CliRun.Invoke(new Commands.MergeCommand(), "--directions", "--input", frames, "--out", env, "--env-height", "64");
        return (r.Code, r.Stdout);
    }

    [Test]
    public void MergeDirectionsTracksTheTag()
    {
        // The tripod bracket is static (the tag's corners move less than a pixel between the tracked frames, though the
        // tracker's poses of these JPEG frames differ by millimetres in depth: see RecordedBracket.MergeDirectionsCalls...).
        string env = Path.Combine(_root, "merged.exr");
        var (code, stdout) = MergeDirections(_frames, env);
        Assert.That(code, Is.EqualTo(0), stdout);
        Assert.That(stdout, Does.Contain("poses:       from the tag").And.Contain("(static camera)"));
        using var map = NativeImage.Load(env);
        Assert.That((map.Width, map.Height), Is.EqualTo((128, 64)));
    }

    [Test]
    public void MergeDirectionsCallsAMovingCameraMoving()
    {
        // The same bracket filmed by a camera orbiting 2 deg over the 5 frames (0.5 deg a frame): moving.
        string frames = Path.Combine(_root, "moving");
        Assert.That(new Commands.SimulateCommand().Build().Parse(
            ["--out", frames, "--frames", "5", "--width", "1280", "--height", "720", "--orbit-sweep-deg", "2",
             "--orbit-start-deg", SunSideDeg, "--supersampling", "1", "--exposure-s", Exposures]).Invoke(), Is.EqualTo(0));
        var (code, stdout) = MergeDirections(frames, Path.Combine(_root, "moving.exr"));
        Assert.That(code, Is.EqualTo(0), stdout);
        Assert.That(stdout, Does.Contain("poses:       from the tag").And.Contain("(moving camera)"));
    }
}
