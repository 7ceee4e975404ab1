using System.Text.Json;

namespace ProbeTool.Cli.Tests;

/// <summary>
/// Two cameras through the CLI: <c>simulate --env-camera</c>, <c>calibrate rig-camera</c> on the
/// environment camera's frames (against its true pose), and <c>probe --env-input</c>: the map from
/// the environment camera, scene.jsonl with every scene frame's pose and match.
/// </summary>
[TestFixture]
public class TwoCamerasCliTests
{
    // simulate --env-camera (6 scene frames, `extra` options) and calibrate rig-camera on its frames, in a fresh folder.
    private static (string Frames, string Env, string Rig, string Probe) SimulateAndCalibrate(string name, params string[] extra)
    {
        string root = TestRunFolder.Path(name);
        if (Directory.Exists(root)) Directory.Delete(root, true);
        string frames = Path.Combine(root, "frames"), rig = Path.Combine(root, "rig.json"), env = Path.Combine(frames, "env");
        Assert.That(new Commands.SimulateCommand().Build().Parse(
            ["--out", frames, "--frames", "6", "--supersampling", "1", "--env-camera", .. extra]).Invoke(), Is.EqualTo(0));
        Assert.That(new Commands.CalibrateCommand().Build().Parse(
            ["rig-camera", "--input", env, "--camera", Path.Combine(env, "camera.cameramodel"), "--rig", Path.Combine(frames, "rig.json"),
             "--out", rig]).Invoke(), Is.EqualTo(0));
        return (frames, env, rig, Path.Combine(root, "probe"));
    }

    [Test]
    public void SimulateCalibrateAndProbe()
    {
        var (frames, env, rig, probe) = SimulateAndCalibrate("two-cameras");
        var calibrated = Rig.Load(rig).EnvironmentCamera!;
        Assert.That(calibrated.CameraModel, Is.EqualTo(Path.Combine("frames", "env", "camera.cameramodel")));
        using (var truth = JsonDocument.Parse(File.ReadAllText(Path.Combine(frames, "truth", "env_camera.json"))))
        {
            var c = truth.RootElement.GetProperty("camera_center_m").EnumerateArray().Select(e => e.GetDouble()).ToArray();
            var got = calibrated.Pose.CameraCenter;
            // Within 3 of its sigma per axis (measured 0.7 mm off, sigma 0.3-0.5 mm).
            Assert.That(Math.Abs(1e3 * (got.X - c[0])), Is.LessThan(3 * calibrated.PositionSigmaMm.X));
            Assert.That(Math.Abs(1e3 * (got.Y - c[1])), Is.LessThan(3 * calibrated.PositionSigmaMm.Y));
            Assert.That(Math.Abs(1e3 * (got.Z - c[2])), Is.LessThan(3 * calibrated.PositionSigmaMm.Z));
        }
        Assert.That(new Commands.ProbeCommand().Build().Parse(
            ["--input", frames, "--camera", Path.Combine(frames, "camera.cameramodel"), "--rig", rig, "--env-input", env, "--out", probe]).Invoke(),
            Is.EqualTo(0));
        Assert.That(File.Exists(Path.Combine(probe, "env.exr")));
        Assert.That(File.ReadAllLines(Path.Combine(probe, "frames.jsonl")), Has.Length.EqualTo(3), "one line per environment frame");
        var scene = File.ReadAllLines(Path.Combine(probe, "scene.jsonl"));
        Assert.That(scene, Has.Length.EqualTo(6));
        for (int i = 0; i < scene.Length; i++)
        {
            using var line = JsonDocument.Parse(scene[i]);
            var r = line.RootElement;
            Assert.That(r.GetProperty("pose_valid").GetBoolean(), $"scene frame {i}");
            // The environment camera's first frame is at 0.013 s: scene frame 0 (0 s) has no map yet.
            Assert.That(r.GetProperty("stale").GetBoolean(), Is.EqualTo(i == 0), $"scene frame {i}");
            Assert.That(r.GetProperty("environment_index").GetInt64(), Is.EqualTo(i == 0 ? -1 : (long)Math.Floor((i / 30.0 - 0.013) * 15 + 1e-9)));
        }

        // The CLI runs the embedding's live probe over two cameras: LightProbe.OpenTwoCameras on the same
        // folders, rig and cameras gives its map (env.exr holds half floats: within their 2^-11 rounding).
        using var sceneCamera = CameraModel.Load(Path.Combine(frames, "camera.cameramodel"));
        using var envCamera = CameraModel.Load(Path.Combine(env, "camera.cameramodel"));
        using var live = LightProbe.OpenTwoCameras(frames, env, sceneCamera, envCamera, Rig.Load(rig), calibrated.Pose,
                                                   new LightProbeOptions { Probe = new ProbeOptions { Threads = 0 } });
        Assert.That(live.WaitUntilDone(TimeSpan.FromMinutes(2)), Is.True);
        Assert.That(live.State, Is.EqualTo(LightProbeState.Finished), live.Error);
        var embedded = live.Latest!.Environment.ToArray();
        using var written = NativeImage.Load(Path.Combine(probe, "env.exr"));
        var cli = written.ReadFloats();
        Assert.That(cli, Has.Length.EqualTo(embedded.Length));
        Assert.That(embedded.Count(v => v > 0), Is.GreaterThan(embedded.Length / 2), "a map, not an empty one");
        for (int k = 0; k < cli.Length; k++)
            Assert.That(cli[k], Is.EqualTo(embedded[k]).Within(1e-3 * Math.Abs(embedded[k]) + 1e-7), $"texel value {k}");
        // lighting.json is the last snapshot's lighting (SH9 as written by the native writer, 1e-9 for its text).
        using var lighting = JsonDocument.Parse(File.ReadAllText(Path.Combine(probe, "lighting.json")));
        var sh9 = lighting.RootElement.GetProperty("sh9").EnumerateArray().SelectMany(c => c.EnumerateArray().Select(v => v.GetDouble())).ToArray();
        Assert.That(sh9, Is.EqualTo(live.Latest.Sh9.ToArray()).Within(1e-9));
    }

    // The fisheye environment camera (simulate --env-camera-lens fisheye): calibrate rig-camera finds the
    // tag in its distorted frames, the probe unwraps through its lens model on every frame.
    [Test]
    public void FisheyeEnvironmentCamera()
    {
        Assert.That(new Commands.SimulateCommand().Build().Parse(
            ["--out", TestRunFolder.Path("no-env-camera"), "--frames", "1", "--env-camera-lens", "fisheye"]).Invoke(),
            Is.Not.EqualTo(0), "--env-camera-lens needs --env-camera");
        var (frames, env, rig, probe) = SimulateAndCalibrate("two-cameras-fisheye", "--width", "640", "--height", "480", "--env-camera-lens", "fisheye");
        using (var model = CameraModel.Load(Path.Combine(env, "camera.cameramodel")))
        {
            Assert.That(model.Describe().LensModel, Is.EqualTo("LENSMODEL_STEREOGRAPHIC"));
            Assert.That((model.Width, model.Height), Is.EqualTo((1280, 960)));
        }
        var calibrated = Rig.Load(rig).EnvironmentCamera!;
        using (var truth = JsonDocument.Parse(File.ReadAllText(Path.Combine(frames, "truth", "env_camera.json"))))
        {
            var c = truth.RootElement.GetProperty("camera_center_m").EnumerateArray().Select(e => e.GetDouble()).ToArray();
            var got = calibrated.Pose.CameraCenter;
            double offMm = 1e3 * Math.Sqrt(Math.Pow(got.X - c[0], 2) + Math.Pow(got.Y - c[1], 2) + Math.Pow(got.Z - c[2], 2));
            TestContext.Out.WriteLine($"fisheye environment camera's centre {offMm:F2} mm off the truth");
            // Within 3 of its sigma per axis and under 0.8 mm (measured 0.33 mm, 0.7 / 0.7 / 1.5 sigma;
            // the native RigCamera.FisheyeCliFramesWithinSigmaOverSeedsAndViews holds the same over
            // seeds and heights). It was 2.32 mm, 13.6 sigma on Y: at one ray a pixel the edge
            // refinement was refused and libapriltag's straight-line corners used.
            double[] offSigma = [Math.Abs(1e3 * (got.X - c[0])) / calibrated.PositionSigmaMm.X,
                                 Math.Abs(1e3 * (got.Y - c[1])) / calibrated.PositionSigmaMm.Y,
                                 Math.Abs(1e3 * (got.Z - c[2])) / calibrated.PositionSigmaMm.Z];
            TestContext.Out.WriteLine($"  per axis in sigma: {offSigma[0]:F1}, {offSigma[1]:F1}, {offSigma[2]:F1}");
            Assert.That(offSigma, Has.All.LessThan(3.0));
            Assert.That(offMm, Is.LessThan(0.8));
        }
        Assert.That(new Commands.ProbeCommand().Build().Parse(
            ["--input", frames, "--camera", Path.Combine(frames, "camera.cameramodel"), "--rig", rig, "--env-input", env, "--out", probe]).Invoke(),
            Is.EqualTo(0));
        var envLines = File.ReadAllLines(Path.Combine(probe, "frames.jsonl"));
        Assert.That(envLines, Has.Length.EqualTo(3));
        int updated = 0;
        foreach (string l in envLines)
        {
            using var line = JsonDocument.Parse(l);
            TestContext.Out.WriteLine($"environment frame {line.RootElement.GetProperty("index").GetInt64()}: {line.RootElement.GetProperty("state").GetString()}");
            updated += line.RootElement.GetProperty("updated").GetBoolean() ? 1 : 0;
        }
        // Every frame (one read sphere_misplaced with the 2.32 mm pose: its rim, projected through the
        // lens model, rightly contradicted the prediction from the biased pose).
        Assert.That(updated, Is.EqualTo(3));
        var scene = File.ReadAllLines(Path.Combine(probe, "scene.jsonl"));
        Assert.That(scene, Has.Length.EqualTo(6));
        foreach (string l in scene)
        {
            using var line = JsonDocument.Parse(l);
            Assert.That(line.RootElement.GetProperty("pose_valid").GetBoolean(), l);
        }
    }
}
