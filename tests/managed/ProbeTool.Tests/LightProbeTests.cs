using System.Diagnostics;

namespace ProbeTool.Tests;

/// <summary>
/// The embedding API: <see cref="LightProbe"/> runs the native probe on a native worker, on a source the
/// plugin opens or on pushed frames, and its snapshots carry what the native probe measured.
/// </summary>
[NonParallelizable]
public class LightProbeTests
{
    private const int W = 640, H = 480, EnvH = 64;
    private CameraModel _camera = null!;
    private Studio _studio = null!;
    private TestSupport.TempDir _seqDir = null!;
    private Rig _rig = null!;

    [OneTimeSetUp]
    public void SetUp()
    {
        string hdri = TestSupport.RequireHdri("sunset.exr");
        _camera = CameraModel.Create(CameraDescription.FromFov(W, H, 60));
        // The studio's realistic default (JPEG frames, the table and the photographer in the mirror, blur, ...), the
        // orbit 70-97 deg round from the sun (from nearer its side the photographer's mirrored body hides the sun, a pixel
        // on this 640x480 ball, and the folder's probe finds no light; measured), 6 frames: two full cycles (the 7th, the
        // longest exposure, reads its tag only partly under the orbit's motion blur, measured, so the 8th and 9th would end
        // the folder unmerged).
        _studio = Studio.Create(new StudioOptions { HdriPath = hdri, Supersampling = 1 }, _camera);
        _seqDir = new TestSupport.TempDir();
        // A bracket cycled frame by frame, so that the sun keeps its energy and becomes a light.
        _studio.WriteSequence(new SequenceOptions { FrameCount = Frames, TruthEnvHeight = EnvH, OrbitStartDeg = -74, OrbitSweepDeg = 27,
                                                    ExposuresS = Cycle },
                              _seqDir.Path);
        _rig = Rig.Load(Path.Combine(_seqDir.Path, "rig.json"));
    }

    [OneTimeTearDown]
    public void TearDown()
    {
        _studio.Dispose();
        _camera.Dispose();
        _seqDir.Dispose();
    }

    private static readonly double[] Cycle = [0.1, 0.003, 0.0001];
    private const int Frames = 6;

    // As `probetool probe --exposure-cycle` sets the probe up (the exposure checks on).
    private static ProbeOptions Options => new() { EnvHeight = EnvH, BracketHoldFrames = Cycle.Length - 1 };

    [Test]
    public void OnAFolderItMatchesTheProbeRunFrameByFrame()
    {
        // The reference: the same native probe, driven frame by frame from C# as `probetool probe` does.
        using var source = FrameSource.Open(_seqDir.Path);
        using var reference = Probe.Create(_camera, _rig, Options with { Response = source.Response!.Value });
        var states = new List<ProbeState>();
        while (source.Read(out var info) is { } frame)
            using (frame)
                states.Add(reference.Process(frame, info.TimestampS, info.ExposureS, info.Gain).State);
        float[] map;
        using (var env = reference.Environment()) map = env.ReadFloats();
        float[] conf;
        using (var c = reference.Confidence()) conf = c.ReadFloats();
        var lights = reference.Lighting()!;

        using var dir = new TestSupport.TempDir();
        string jsonl = dir.File("frames.jsonl");
        using var probe = LightProbe.Open(_seqDir.Path, _camera, _rig, new LightProbeOptions { Probe = Options, FramesJsonlPath = jsonl });
        var seen = new List<ProbeSnapshot>();
        probe.Updated += seen.Add;
        Assert.That(probe.WaitUntilDone(TimeSpan.FromMinutes(2)), Is.True);
        Assert.That(probe.State, Is.EqualTo(LightProbeState.Finished), probe.Error);
        var s = probe.Latest!;
        // The managed side copies the newest snapshot: it may skip some, never reorders them.
        Assert.That(seen.Select(x => x.Sequence), Is.Ordered.Ascending.And.Unique);
        Assert.That(s.Sequence, Is.EqualTo(Frames), "one snapshot per frame");
        // The native worker's frames.jsonl has every frame.
        var lines = File.ReadAllLines(jsonl).Select(l => System.Text.Json.JsonDocument.Parse(l).RootElement).ToList();
        Assert.That(lines.Select(l => l.GetProperty("state").GetString()),
                    Is.EqualTo(states.Select(x => x switch { ProbeState.Tracking => "tracking", ProbeState.MarkerLost => "marker_lost", _ => x.ToString() })));
        Assert.That(s.Statistics, Is.EqualTo(new LightProbeStatistics(Frames, Frames, 0)), "a folder loses no frame");
        // Bit-identical: the same native code on the same frames, in the same order.
        Assert.That(s.Environment.ToArray(), Is.EqualTo(map));
        Assert.That(s.Confidence.ToArray(), Is.EqualTo(conf));
        Assert.That(s.Sh9.ToArray(), Is.EqualTo(lights.Sh9));
        Assert.That(s.Lights, Is.EqualTo(lights.Lights), "same lights, same ids");
        Assert.That(s.Lights, Is.Not.Empty);
        Assert.That(s.Result.State, Is.EqualTo(ProbeState.Tracking));
        Assert.That(s.Reason, Does.StartWith("the frame went into the map"));
        Assert.That(seen.Where(x => x.Result.State == ProbeState.MarkerLost).Select(x => x.Reason),
                    Has.All.StartWith("the tag is not in the frame"), "the first bracket's short exposures");
        Assert.That(s.TruthPose, Is.Not.Null);
        Assert.That((s.Result.Pose.CameraCenter - s.TruthPose!.Value.CameraCenter).Length, Is.LessThan(0.02), "pose within 2 cm");
        Assert.That(s.ClippedFraction, Is.InRange(0.0, 1.0));
        Assert.That(s.Result.Timings.TotalMs, Is.GreaterThan(0));
    }

    [Test]
    public void SnapshotsCarryTheShOfTheChosenOrderTheGgxChainAndTheIrradiance()
    {
        using var probe = LightProbe.Open(_seqDir.Path, _camera, _rig, new LightProbeOptions
        {
            Probe = Options, ShOrder = 4, GgxRoughness = [0.3, 0.6, 1.0], IrradianceHeight = 16, MaxFrames = 2,
        });
        Assert.That(probe.WaitUntilDone(TimeSpan.FromMinutes(1)), Is.True);
        var s = probe.Latest!;
        Assert.That(s.Statistics.Received, Is.EqualTo(2), "MaxFrames");
        Assert.That((s.ShOrder, s.Sh.Length), Is.EqualTo((4, 25 * 3)));
        Assert.That(s.GgxLevels.Select(l => l.Roughness), Is.EqualTo(new[] { 0.3, 0.6, 1.0 }));
        Assert.That(s.GgxLevels.All(l => l.Map.Width == 2 * l.Map.Height && l.Map.Rgb.Length == l.Map.Width * l.Map.Height * 3));
        Assert.That(s.GgxLevels[0].Map.Height, Is.GreaterThanOrEqualTo(s.GgxLevels[2].Map.Height), "wider lobes, coarser levels");
        Assert.That(s.Irradiance!.Height, Is.EqualTo(16));
        // The SH9 part of the order-4 projection is the probe's SH9 (same weights, same texels); to float rounding.
        for (int k = 0; k < 27; k++)
            Assert.That(s.Sh.Span[k], Is.EqualTo(s.Sh9.Span[k]).Within(1e-6 * Math.Abs(s.Sh9.Span[0])));
        Assert.That(s.Irradiance.Rgb.ToArray().Min(), Is.GreaterThanOrEqualTo(0), "E(n) is clamped at 0");
        Assert.That(s.Irradiance.Rgb.Span[0], Is.GreaterThan(0), "the zenith row sees the sky");
    }

    [Test]
    public void TheStudioSourceFindsTheSunWhereTheStudioPutIt()
    {
        var truth = _studio.DominantLight();
        using var probe = LightProbe.Open("studio:sunset", _camera, new Rig(), new LightProbeOptions
        {
            // Idealised (this test isolates the studio source and the probe's light from the realistic world's effects): the
            // live studio source films its default orbit, nearer the sun's side, where on the realistic world the light is
            // 7.5 deg off (measured; not diagnosed further).
            Probe = Options, Source = new SourceOptions { StudioFrameCount = 9, ExposureCycleS = Cycle, StudioIdeal = true },
        });
        Assert.That(probe.WaitUntilDone(TimeSpan.FromMinutes(2)), Is.True);
        var s = probe.Latest!;
        Assert.That(s.Lights, Is.Not.Empty, s.Reason);
        double angle = Math.Acos(Math.Clamp(s.Lights[0].Direction.Dot(truth.Direction), -1, 1)) * 180 / Math.PI;
        TestContext.Out.WriteLine($"the probe's brightest light is {angle:F2} deg from the studio's sun (id {s.Lights[0].Id})");
        // 64-row map: 2.8 deg texels; the light is the centroid of a region of ~9 deg radius around the
        // sun low over the horizon, whose glow is lopsided: 5 deg.
        Assert.That(angle, Is.LessThan(5));
    }

    private static long RssBytes()
    {
        foreach (string line in File.ReadLines("/proc/self/status"))
            if (line.StartsWith("VmRSS:", StringComparison.Ordinal))
                return long.Parse(line.Split(' ', StringSplitOptions.RemoveEmptyEntries)[1]) * 1024;
        throw new InvalidOperationException("no VmRSS in /proc/self/status");
    }

    [Test]
    public void PushedFasterThanItRunsItDropsCountsKeepsTheNewestAndStaysFlat()
    {
        // Four studio frames in BGR, pushed round-robin 2,000 times as fast as the loop goes.
        var frames = new List<byte[]>();
        var poses = Poses();
        double exposure = Cycle[0];
        foreach (var pose in poses)
        {
            using var img = _studio.Render(pose, exposure, 1);
            byte[] rgb = img.ReadBytes();
            for (int i = 0; i < rgb.Length; i += 3) (rgb[i], rgb[i + 2]) = (rgb[i + 2], rgb[i]);
            frames.Add(rgb);
        }
        using var probe = LightProbe.ForPushedFrames(_camera, _rig, new LightProbeOptions { Probe = Options with { Response = Response.Srgb } });
        const int total = 2000;
        long rssAt200 = 0, managedAt200 = 0;
        for (int i = 0; i < total; i++)
        {
            probe.Push(frames[i % frames.Count], W, H, 3 * W, PushPixelFormat.Bgr8, exposure, 1, i / 30.0);
            if (i == 200)
            {
                GC.Collect();
                GC.WaitForPendingFinalizers();
                (rssAt200, managedAt200) = (RssBytes(), GC.GetTotalMemory(true));
            }
        }
        // Wait for the worker to take the last frame pushed.
        var deadline = DateTime.UtcNow + TimeSpan.FromMinutes(1);
        while (probe.Latest?.FrameIndex != total - 1 && DateTime.UtcNow < deadline) Thread.Sleep(20);
        GC.Collect();
        GC.WaitForPendingFinalizers();
        long rssEnd = RssBytes(), managedEnd = GC.GetTotalMemory(true);
        var stats = probe.Statistics;
        var s = probe.Latest!;
        TestContext.Out.WriteLine($"pushed {stats.Received}, processed {stats.Processed}, dropped {stats.Dropped}; " +
                                  $"RSS {rssAt200 / 1e6:F1} MB at frame 200 -> {rssEnd / 1e6:F1} MB at {total}; " +
                                  $"managed heap {managedAt200 / 1e6:F1} -> {managedEnd / 1e6:F1} MB");
        Assert.That(stats.Received, Is.EqualTo(total));
        Assert.That(stats.Dropped, Is.GreaterThan(0), "pushing far faster than the probe runs must drop frames");
        Assert.That(stats.Processed + stats.Dropped, Is.EqualTo(total), "every pushed frame is processed or counted as dropped");
        Assert.That(s.FrameIndex, Is.EqualTo(total - 1), "the newest frame is the one processed last");
        Assert.That(s.Sequence, Is.EqualTo(stats.Processed));
        Assert.That(s.Result.State, Is.EqualTo(ProbeState.Tracking), s.Reason);
        // Flat: one slot and one working buffer natively, snapshots replaced. 1,800 frames of 0.9 MB pushed
        // after the first reading would add 1.6 GB if any were kept; 40 MB covers allocator and GC slack.
        Assert.That(rssEnd - rssAt200, Is.LessThan(40_000_000), "process RSS growth, bytes");
        Assert.That(managedEnd - managedAt200, Is.LessThan(10_000_000), "managed heap growth, bytes");
    }

    [Test]
    public void PushedFromTwoThreadsWhileThreeThreadsReadEveryReaderSeesWholeSnapshots()
    {
        // The header's promise from .NET: pushes from any thread, and snapshots, statistics and state read on others
        // while the pump replaces the latest snapshot (the native side runs under TSan in Threads.*; the CLR cannot).
        var frames = Poses().Select(pose => { using var img = _studio.Render(pose, Cycle[0], 1); return img.ReadBytes(); }).ToList();
        using var probe = LightProbe.ForPushedFrames(_camera, _rig, new LightProbeOptions { Probe = Options with { Response = Response.Srgb } });
        const int perPusher = 30;
        var failures = new System.Collections.Concurrent.ConcurrentQueue<string>();
        using var stop = new CancellationTokenSource();
        var readers = Enumerable.Range(0, 3).Select(r => new Thread(() =>
        {
            long seen = 0;
            while (!stop.IsCancellationRequested)
            {
                var stats = probe.Statistics;
                if (stats.Processed + stats.Dropped > stats.Received) failures.Enqueue($"reader {r}: counters {stats}");
                _ = probe.State;
                var s = r == 0 ? probe.Latest : probe.WaitForNewer(seen, TimeSpan.FromMilliseconds(50));
                if (s is null) continue;
                if (s.Sequence < seen) failures.Enqueue($"reader {r}: sequence {s.Sequence} after {seen}");
                seen = s.Sequence;
                if (!s.HasMap) continue;
                var env = s.Environment.Span;
                if (env.Length != s.EnvWidth * s.EnvHeight * 3) failures.Enqueue($"reader {r}: map of {env.Length} floats");
                foreach (float v in env)
                    if (!float.IsFinite(v) || v < 0) { failures.Enqueue($"reader {r}: texel value {v}"); break; }
            }
        })).ToList();
        readers.ForEach(t => t.Start());
        var pushers = Enumerable.Range(0, 2).Select(p => new Thread(() =>
        {
            try
            {
                for (int i = 0; i < perPusher; i++)
                    probe.Push(frames[(i + p) % frames.Count], W, H, 3 * W, PushPixelFormat.Rgb8, Cycle[0], 1, i / 30.0);
            }
            catch (Exception e) { failures.Enqueue($"pusher {p}: {e.Message}"); }
        })).ToList();
        pushers.ForEach(t => t.Start());
        pushers.ForEach(t => t.Join());
        // Drained when every pushed frame was processed or replaced by a newer one (the slot keeps the newest).
        var deadline = DateTime.UtcNow + TimeSpan.FromMinutes(2);
        while (probe.Statistics is var st && st.Processed + st.Dropped < st.Received && DateTime.UtcNow < deadline) Thread.Sleep(20);
        stop.Cancel();
        readers.ForEach(t => t.Join());
        var end = probe.Statistics;
        Assert.That(failures, Is.Empty);
        Assert.That(probe.State, Is.EqualTo(LightProbeState.Running), probe.Error);
        Assert.That(end.Received, Is.EqualTo(2 * perPusher));
        Assert.That(end.Processed + end.Dropped, Is.EqualTo(end.Received), "every pushed frame is processed or counted as dropped");
        Assert.That(end.Processed, Is.GreaterThan(0));
    }

    private List<Pose> Poses()
    {
        var seq = new SequenceOptions { OrbitSweepDeg = 40 };
        var mid = new Vec3(_rig.SphereCenterM.X / 2, _rig.SphereCenterM.Y / 2, 0);
        return Enumerable.Range(0, 4).Select(k =>
        {
            double a = (seq.OrbitStartDeg + seq.OrbitSweepDeg * k / 4.0) * Math.PI / 180;
            var eye = mid + new Vec3(seq.OrbitRadiusM * Math.Cos(a), seq.OrbitRadiusM * Math.Sin(a), seq.OrbitHeightM);
            return Pose.LookAt(eye, mid, new Vec3(0, 0, 1));
        }).ToList();
    }

    [Test]
    public void APushOfTheWrongSizeIsRefusedByName()
    {
        using var probe = LightProbe.ForPushedFrames(_camera, _rig, new LightProbeOptions { Probe = Options });
        var e = Assert.Throws<ProbeToolArgumentException>(() => probe.Push(new byte[320 * 240 * 3], 320, 240, 960, PushPixelFormat.Rgb8, 0, 1, 0));
        Assert.That(e!.Message, Does.Contain("320x240").And.Contain("640x480"));
        using var opened = LightProbe.Open(_seqDir.Path, _camera, _rig, new LightProbeOptions { Probe = Options, MaxFrames = 1 });
        Assert.Throws<ProbeToolArgumentException>(() => opened.Push(new byte[W * H * 3], W, H, 3 * W, PushPixelFormat.Rgb8, 0, 1, 0));
    }

    [Test]
    public void AMissingSourceIsNotFound()
    {
        var e = Assert.Throws<NotFoundException>(() => LightProbe.Open("/nonexistent/frames", _camera, _rig));
        Assert.That(e!.Message, Does.Contain("/nonexistent/frames"));
    }
}
