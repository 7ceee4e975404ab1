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

    [OneTimeSetUp]
    public void Simulate()
    {
        _root = Path.Combine(Path.GetTempPath(), "probetool-cli-tests", "bracket");
        if (Directory.Exists(_root)) Directory.Delete(_root, true);
        _frames = Path.Combine(_root, "frames");
        // 1280x720 (at 640x480 the light tracker reports no light within 5 frames), sunset, the camera on the sun's side (its reflection inside the ball), static;
        // options set explicitly so that the studio's defaults do not matter. Still the idealised studio: on the realistic
        // default (JPEG, camera at -54 deg, 90 deg from the sun, as the native RecordedBracket tests) `probe` merged 3 of the 5
        // frames (the log says too_dark) and `merge --directions` called the static camera moving, where the native probe on
        // the same kind of recording merges all 5 (RecordedBracket.KeepsTheSunInEitherOrder, realistic): not yet diagnosed.
        int code = new Commands.SimulateCommand().Build().Parse(
            ["--ideal", "--out", _frames, "--frames", "5", "--width", "1280", "--height", "720", "--orbit-sweep-deg", "0",
             "--orbit-start-deg", "-150", "--supersampling", "1",
             "--exposure-s", "0.5,0.03125,0.001953125,0.0001220703125,0.00000762939453125"]).Invoke();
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

    [Test]
    public void MergeDirectionsTracksTheTag()
    {
        string env = Path.Combine(_root, "merged.exr");
        var stdout = new StringWriter();
        var saved = Console.Out;
        Console.SetOut(stdout);
        int code;
        try
        {
            code = new Commands.MergeCommand().Build().Parse(["--directions", "--input", _frames, "--out", env, "--env-height", "64"]).Invoke();
        }
        finally
        {
            Console.SetOut(saved);
        }
        Assert.That(code, Is.EqualTo(0), stdout.ToString());
        Assert.That(stdout.ToString(), Does.Contain("poses:       from the tag").And.Contain("static camera"));
        using var map = NativeImage.Load(env);
        Assert.That((map.Width, map.Height), Is.EqualTo((128, 64)));
    }
}
