using System.Text.Json;

namespace ProbeTool.Tests;

/// <summary>
/// Two cameras through the C# API: the studio's environment camera beside a scene sequence,
/// <c>calibrate rig-camera</c> against its true pose, rig.json's environment_camera, and the map
/// from the environment camera (<see cref="Probe.CreateFixedCamera"/>, <see cref="LightProbe.OpenFixedCamera"/>)
/// with the scene camera's poses (<see cref="SceneCamera"/>). The accuracy itself: pt_calibration_tests
/// RigCamera.*, pt_probe_tests TwoCamera.*.
/// </summary>
[NonParallelizable]
public class TwoCamerasTests
{
    private TestSupport.TempDir _dir = null!;
    private CameraModel _sceneCamera = null!;
    private Pose _truth;

    // A 6-frame scene sequence (0.17 s at 30 fps) and the environment camera's 3 frames beside it.
    [OneTimeSetUp]
    public void Film()
    {
        string hdri = TestSupport.RequireHdri("interior.exr");
        _dir = new TestSupport.TempDir();
        _sceneCamera = CameraModel.Create(CameraDescription.FromFov(640, 480, 60));
        var options = new StudioOptions { HdriPath = hdri, Supersampling = 1 };
        var scene = new SequenceOptions { FrameCount = 6, JpegQuality = 0 };
        using (var studio = Studio.Create(options, _sceneCamera))
            studio.WriteSequence(scene, _dir.Path);
        var (envCamera, envOptions) = Studio.DefaultEnvironmentCamera(options.Rig);
        using (envCamera)
        using (var envStudio = Studio.Create(options, envCamera))
            envStudio.WriteEnvironmentCamera(envOptions, scene, _dir.Path);
        using var truth = JsonDocument.Parse(File.ReadAllText(Path.Combine(_dir.Path, "truth", "env_camera.json")));
        _truth = new Pose(truth.RootElement.GetProperty("R_cm").EnumerateArray().Select(e => e.GetDouble()).ToArray(),
                          truth.RootElement.GetProperty("t_cm_m").EnumerateArray().Select(e => e.GetDouble()).ToArray());
        Assert.That(envOptions.Pose.Translation, Is.EqualTo(_truth.Translation).Within(1e-12));
    }

    [OneTimeTearDown]
    public void Clean()
    {
        _sceneCamera.Dispose();
        _dir.Dispose();
    }

    private string EnvDir => Path.Combine(_dir.Path, "env");

    [Test]
    public void RigCameraCalibrationFindsTheTruePoseWithinItsSigmaAndRigJsonKeepsIt()
    {
        using var envCamera = CameraModel.Load(Path.Combine(EnvDir, "camera.cameramodel"));
        var rig = Rig.Load(Path.Combine(_dir.Path, "rig.json"));
        var frames = Directory.GetFiles(EnvDir, "frame_*.png").Order().ToList();
        Assert.That(frames, Has.Count.EqualTo(3));
        var result = Calibration.CalibrateRigCamera(frames, envCamera, rig);
        Assert.That(result.FramesUsed, Is.EqualTo(3));
        Assert.That(result.Rejected, Is.Empty);
        var c = result.Camera.Pose.CameraCenter;
        var t = _truth.CameraCenter;
        var s = result.Camera.PositionSigmaMm;
        TestContext.Out.WriteLine($"centre error ({1e3 * (c.X - t.X):F2}, {1e3 * (c.Y - t.Y):F2}, {1e3 * (c.Z - t.Z):F2}) mm, sigma ({s.X:F2}, {s.Y:F2}, {s.Z:F2}) mm");
        // Within 3 sigma per axis (as the native RigCamera tests, over more seeds).
        Assert.That(Math.Abs(1e3 * (c.X - t.X)), Is.LessThan(3 * s.X));
        Assert.That(Math.Abs(1e3 * (c.Y - t.Y)), Is.LessThan(3 * s.Y));
        Assert.That(Math.Abs(1e3 * (c.Z - t.Z)), Is.LessThan(3 * s.Z));

        string path = Path.Combine(_dir.Path, "rig_two_cameras.json");
        var withCamera = rig with { EnvironmentCamera = result.Camera with { CameraModel = "env/camera.cameramodel" } };
        withCamera.Save(path);
        var back = Rig.Load(path);
        Assert.That(back.EnvironmentCamera, Is.Not.Null);
        Assert.That(back.EnvironmentCamera!.CameraModel, Is.EqualTo("env/camera.cameramodel"));
        Assert.That(back.EnvironmentCamera.Pose.Translation, Is.EqualTo(result.Camera.Pose.Translation));
        Assert.That(back.EnvironmentCamera.Covariance, Is.EqualTo(result.Camera.Covariance));
        Assert.That(Rig.Load(Path.Combine(_dir.Path, "rig.json")).EnvironmentCamera, Is.Null, "a rig without one loads as before");
    }

    [Test]
    public void TheEnvironmentCameraFeedsTheMapAndTheSceneFramesAreMatchedByTime()
    {
        using var envCamera = CameraModel.Load(Path.Combine(EnvDir, "camera.cameramodel"));
        var rig = Rig.Load(Path.Combine(_dir.Path, "rig.json"));
        using var env = FrameSource.Open(EnvDir);
        using var scene = FrameSource.Open(_dir.Path);
        var options = new ProbeOptions { EnvHeight = 32, Response = env.Response!.Value };
        using var probe = Probe.CreateFixedCamera(envCamera, rig, _truth, options);
        using var tracker = SceneCamera.Create(_sceneCamera, rig, options);
        int updates = 0, matched = 0;
        InTimeOrder(env, scene, (environment, frame, info) =>
        {
            if (environment)
            {
                updates += probe.Process(frame, info.TimestampS, info.ExposureS, info.Gain).Updated ? 1 : 0;
                return;
            }
            var f = tracker.Process(frame, info.TimestampS, probe, 0.5);
            TestContext.Out.WriteLine($"scene frame {info.Index} at {info.TimestampS:F4} s: environment frame {f.Match.EnvironmentIndex} " +
                                      $"at {f.Match.EnvironmentTimestampS:F4} s, map {f.Match.HasMap}, age {f.Match.AgeS:F4} s");
            Assert.That(f.PoseValid, $"scene frame {info.Index}");
            // The scene frames at 0 and 1/30 s come before the environment camera's first (0.013 s
            // is after 0: only the first), the rest see the newest environment frame at or before them.
            if (info.TimestampS < 0.013)
                Assert.That(f.Match.HasMap, Is.False);
            else
            {
                Assert.That(f.Match.HasMap);
                Assert.That(f.Match.EnvironmentIndex, Is.EqualTo((long)Math.Floor((info.TimestampS - 0.013) * 15 + 1e-9)));
                Assert.That(f.Match.AgeS, Is.InRange(0, 1 / 15.0 + 1e-9));
                matched++;
            }
        });
        Assert.That(updates, Is.EqualTo(3));
        Assert.That(matched, Is.EqualTo(5));

        // The same map from the live worker (LightProbe) on the environment camera's folder, and a scene
        // frame matched to its newest snapshot.
        using var live = LightProbe.OpenFixedCamera(EnvDir, envCamera, rig, _truth, new LightProbeOptions { Probe = options });
        Assert.That(live.WaitUntilDone(TimeSpan.FromMinutes(2)), Is.True);
        Assert.That(live.State, Is.EqualTo(LightProbeState.Finished), live.Error);
        Assert.That(live.Latest!.HasMap);
        float[] map;
        using (var m = probe.Environment()) map = m.ReadFloats();
        Assert.That(live.Latest.Environment.ToArray(), Is.EqualTo(map).Within(1e-6f), "the live worker's map is the frame-by-frame probe's");
        using var last = FrameSource.Open(_dir.Path);
        NativeImage? frame = null;
        FrameInfo info = default;
        while (last.Read(out var i) is { } next)
        {
            frame?.Dispose();
            frame = next;
            info = i;
        }
        using (frame)
        {
            var f = tracker.Process(frame!, info.TimestampS, live, 0.5);
            Assert.That(f.PoseValid && f.Match.HasMap && !f.Match.Stale);
            Assert.That(f.Match.EnvironmentIndex, Is.EqualTo(2));
        }
    }

    [Test]
    public void AnEnvironmentCameraThatDoesNotSeeTheTagIsRefused()
    {
        using var envCamera = CameraModel.Load(Path.Combine(EnvDir, "camera.cameramodel"));
        var away = Pose.LookAt(new Vec3(0.12, 0.3, 0.05), new Vec3(0.12, 0.6, 0.05), new Vec3(0, 0, 1));
        var e = Assert.Throws<ProbeToolArgumentException>(() => Probe.CreateFixedCamera(envCamera, new Rig(), away))!;
        Assert.That(e.Message, Does.Contain("environment_camera"));
    }

    // Both cameras' frames in time order, an environment frame first on a tie (the two-camera rule); each
    // frame disposed after `each` (environment?, frame, its info).
    private static void InTimeOrder(FrameSource env, FrameSource scene, Action<bool, NativeImage, FrameInfo> each)
    {
        var envFrame = env.Read(out var envInfo);
        var sceneFrame = scene.Read(out var sceneInfo);
        while (envFrame is not null || sceneFrame is not null)
        {
            bool environment = envFrame is not null && (sceneFrame is null || envInfo.TimestampS <= sceneInfo.TimestampS);
            using (var frame = environment ? envFrame! : sceneFrame!)
                each(environment, frame, environment ? envInfo : sceneInfo);
            if (environment) envFrame = env.Read(out envInfo);
            else sceneFrame = scene.Read(out sceneInfo);
        }
    }

    // A scene snapshot published for its frame, against the latest rule (as the frame-by-frame test above):
    // tracked, matched to the newest environment frame at or before it, under 1/15 s old; none before 0.013 s.
    private static void AssertMatched(SceneSnapshot scene, ProbeSnapshot snapshot)
    {
        Assert.That(scene.IsNewest);
        Assert.That(scene.Frame.PoseValid, $"scene frame {scene.FrameIndex}");
        if (scene.TimestampS < 0.013)
        {
            Assert.That(scene.Frame.Match.HasMap, Is.False);
            Assert.That(scene.Frame.Match.Stale);
            return;
        }
        Assert.That(scene.Frame.Match.HasMap, $"scene frame {scene.FrameIndex}");
        Assert.That(scene.Frame.Match.EnvironmentIndex, Is.EqualTo((long)Math.Floor((scene.TimestampS - 0.013) * 15 + 1e-9)));
        Assert.That(scene.Frame.Match.AgeS, Is.InRange(0, 1 / 15.0 + 1e-9));
        Assert.That(scene.Frame.Match.Stale, Is.False);
        Assert.That(snapshot.FrameIndex, Is.EqualTo(scene.Frame.Match.EnvironmentIndex), "the snapshot's map is the matched frame's");
    }

    [Test]
    public void OneLightProbeOverBothCamerasMatchesTheSceneFramesByTime()
    {
        using var envCamera = CameraModel.Load(Path.Combine(EnvDir, "camera.cameramodel"));
        var rig = Rig.Load(Path.Combine(_dir.Path, "rig.json"));
        var options = new LightProbeOptions { Probe = new ProbeOptions { EnvHeight = 32 } };
        using var probe = LightProbe.OpenTwoCameras(_dir.Path, EnvDir, _sceneCamera, envCamera, rig, _truth, options, maxEnvironmentAgeS: 0.5);
        Assert.That(probe.IsTwoCameras);
        var scenes = new List<(SceneSnapshot Scene, ProbeSnapshot Snapshot)>();
        probe.Updated += s =>
        {
            if (s.Scene is { IsNewest: true } scene)
                lock (scenes) scenes.Add((scene, s));
        };
        Assert.That(probe.WaitUntilDone(TimeSpan.FromMinutes(2)), Is.True);
        Assert.That(probe.State, Is.EqualTo(LightProbeState.Finished), probe.Error);
        var last = probe.Latest!;
        // 6 scene frames and 3 environment frames, in time order: the last is the scene's (1/6 s, after 0.146 s).
        Assert.That(last.Statistics.Processed, Is.EqualTo(9));
        Assert.That(last.Scene, Is.Not.Null);
        Assert.That(last.Scene!.FrameIndex, Is.EqualTo(5));
        Assert.That(last.Scene.TruthPose, Is.Not.Null, "the folder's truth/poses.json");
        AssertMatched(last.Scene, last);
        Assert.That(last.Scene.Frame.Match.EnvironmentIndex, Is.EqualTo(2));
        lock (scenes)
        {
            Assert.That(scenes, Is.Not.Empty);
            foreach (var (scene, snapshot) in scenes) AssertMatched(scene, snapshot);
        }

        // Its map is the frame-by-frame fixed-camera probe's on the same frames (the same code).
        using var env = FrameSource.Open(EnvDir);
        using var frameByFrame = Probe.CreateFixedCamera(envCamera, rig, _truth, new ProbeOptions { EnvHeight = 32, Response = env.Response!.Value });
        while (env.Read(out var info) is { } frame)
            using (frame)
                frameByFrame.Process(frame, info.TimestampS, info.ExposureS, info.Gain);
        using var map = frameByFrame.Environment();
        Assert.That(last.Environment.ToArray(), Is.EqualTo(map.ReadFloats()).Within(1e-6f));
    }

    [Test]
    public void PushedFramesOfBothCamerasGoThroughOneLightProbe()
    {
        using var envCamera = CameraModel.Load(Path.Combine(EnvDir, "camera.cameramodel"));
        var rig = Rig.Load(Path.Combine(_dir.Path, "rig.json"));
        using var env = FrameSource.Open(EnvDir);
        using var sceneSource = FrameSource.Open(_dir.Path);
        var options = new LightProbeOptions { Probe = new ProbeOptions { EnvHeight = 32, Response = env.Response!.Value } };
        using var probe = LightProbe.ForPushedTwoCameras(_sceneCamera, envCamera, rig, _truth, options);
        Assert.That(probe.IsPushMode && probe.IsTwoCameras);
        long seen = 0;
        int scenes = 0;
        InTimeOrder(env, sceneSource, (environment, frame, info) =>
        {
            byte[] rgb = frame.ReadBytes();
            if (environment)
                probe.Push(rgb, frame.Width, frame.Height, 3 * frame.Width, PushPixelFormat.Rgb8, info.ExposureS, info.Gain, info.TimestampS);
            else
                probe.PushScene(rgb, frame.Width, frame.Height, 3 * frame.Width, PushPixelFormat.Rgb8, info.ExposureS, info.Gain, info.TimestampS);
            // One frame at a time: each snapshot is read before the next push (none dropped).
            var s = probe.WaitForNewer(seen, TimeSpan.FromMinutes(1));
            Assert.That(s, Is.Not.Null, probe.Error);
            Assert.That(s!.Sequence, Is.EqualTo(seen + 1));
            seen = s.Sequence;
            if (environment)
            {
                Assert.That(s.FrameIndex, Is.EqualTo(info.Index));
                Assert.That(s.Scene?.IsNewest ?? false, Is.False);
                return;
            }
            Assert.That(s.Scene, Is.Not.Null);
            Assert.That(s.Scene!.FrameIndex, Is.EqualTo(info.Index));
            AssertMatched(s.Scene, s);
            scenes++;
        });
        Assert.That(scenes, Is.EqualTo(6));
        Assert.That(probe.Statistics.Dropped, Is.Zero);
        var e = Assert.Throws<ProbeToolArgumentException>(() => probe.PushScene(new byte[320 * 240 * 3], 320, 240, 960, PushPixelFormat.Rgb8, 0, 1, 1));
        Assert.That(e!.Message, Does.Contain("scene camera"));
    }
}
