namespace ProbeTool.Tests;

/// <summary>The live probe and the frame sources through the C# API, on studio frames with known truth.</summary>
[NonParallelizable]
public class ProbeTests
{
    private const int W = 640, H = 480, EnvH = 32;
    private CameraModel _camera = null!;
    private Studio _studio = null!;
    private TestSupport.TempDir _seqDir = null!;

    [OneTimeSetUp]
    public void SetUp()
    {
        string hdri = TestSupport.RequireHdri("interior.exr");
        _camera = CameraModel.Create(CameraDescription.FromFov(W, H, 60));
        _studio = Studio.Create(new StudioOptions { HdriPath = hdri, Supersampling = 1 }, _camera);
        _seqDir = new TestSupport.TempDir();
        _studio.WriteSequence(new SequenceOptions { FrameCount = 4, TruthEnvHeight = EnvH, OrbitSweepDeg = 40 }, _seqDir.Path);
    }

    [OneTimeTearDown]
    public void TearDown()
    {
        _studio.Dispose();
        _camera.Dispose();
        _seqDir.Dispose();
    }

    [Test]
    public void ProbeOnASimulatedSequenceTracksAndMatchesTheTruth()
    {
        using var source = FrameSource.Open(_seqDir.Path);
        Assert.That(source.Response, Is.EqualTo(Response.Srgb));
        using var probe = Probe.Create(_camera, Rig.Load(Path.Combine(_seqDir.Path, "rig.json")),
                                       new ProbeOptions { EnvHeight = EnvH, Response = source.Response!.Value });
        int frames = 0;
        while (source.Read(out var info) is { } frame)
        {
            using (frame)
            {
                var r = probe.Process(frame, info.TimestampS, info.ExposureS, info.Gain);
                Assert.That(r.State, Is.EqualTo(ProbeState.Tracking), r.StateName);
                Assert.That(r.StateName, Is.EqualTo("tracking"));
                Assert.That(r.AgeFrames, Is.EqualTo(0));
                Assert.That(info.TruthPose, Is.Not.Null);
                // The tracked camera centre within 2 cm of the truth: a ~90 px tag at 0.6 m, where
                // 1 deg of rotation error alone moves the centre by 1 cm.
                var d = r.Pose.CameraCenter - info.TruthPose!.Value.CameraCenter;
                Assert.That(d.Length, Is.LessThan(0.02), "camera centre error, metres");
                Assert.That(r.Timings.TotalMs, Is.GreaterThan(0));
                Assert.That(r.SphereRadiusPx, Is.InRange(15, 40));
            }
            frames++;
        }
        Assert.That(frames, Is.EqualTo(4));

        // Loosely against the truth: the median relative luminance error of texels the map is
        // sure of (confidence >= 0.5), not clipped, within 15 %.
        using var env = probe.Environment();
        using var conf = probe.Confidence();
        using var truth = NativeImage.Load(Path.Combine(_seqDir.Path, "truth", "env.exr"));
        float[] e = env.ReadFloats(), c = conf.ReadFloats(), t = truth.ReadFloats();
        Assert.That(env.Width, Is.EqualTo(2 * EnvH));
        var rel = new List<double>();
        for (int i = 0; i < c.Length; i++)
        {
            double lt = 0.2126 * t[3 * i] + 0.7152 * t[3 * i + 1] + 0.0722 * t[3 * i + 2];
            double le = 0.2126 * e[3 * i] + 0.7152 * e[3 * i + 1] + 0.0722 * e[3 * i + 2];
            if (c[i] >= 0.5f && lt > 0 && lt < 1.0)
                rel.Add(Math.Abs(le - lt) / lt);
        }
        rel.Sort();
        Assert.That(rel.Count, Is.GreaterThan(300));
        Assert.That(rel[rel.Count / 2], Is.LessThan(0.15));

        using var sphereMap = probe.SphereMap(48);
        Assert.That(sphereMap.Width, Is.EqualTo(48));
        Assert.That(sphereMap.ReadFloats().Max(), Is.GreaterThan(0));
    }

    [Test]
    public void ACoveredTagLeavesTheMapAndTheProbeRecovers()
    {
        using var source = FrameSource.Open(_seqDir.Path);
        using var probe = Probe.Create(_camera, new Rig(), new ProbeOptions { EnvHeight = EnvH });
        using var frame = source.Read(out var info)!;
        Assert.That(probe.Process(frame, 0, info.ExposureS).State, Is.EqualTo(ProbeState.Tracking));
        float[] before;
        using (var env = probe.Environment())
            before = env.ReadFloats();
        // A grey frame: no tag anywhere.
        using var grey = NativeImage.Create(W, H, 3, PixelType.U8);
        grey.WriteBytes(Enumerable.Repeat((byte)120, W * H * 3).ToArray());
        var lost = probe.Process(grey, 0.033, info.ExposureS);
        Assert.That(lost.State, Is.EqualTo(ProbeState.MarkerLost));
        Assert.That(lost.Updated, Is.False);
        Assert.That(lost.AgeFrames, Is.EqualTo(1));
        Assert.That(lost.AgeS, Is.EqualTo(0.033).Within(1e-12));
        using (var env = probe.Environment())
            Assert.That(env.ReadFloats(), Is.EqualTo(before));
        Assert.That(probe.Process(frame, 0.066, info.ExposureS).State, Is.EqualTo(ProbeState.Tracking));
    }

    [Test]
    public void StudioSourceCarriesTheTruthAndCameraErrorsAreClear()
    {
        using (var studio = FrameSource.Open("studio:interior", new SourceOptions { StudioCamera = _camera, StudioFrameCount = 2 }))
        {
            using var a = studio.Read(out var ia);
            Assert.That(a, Is.Not.Null);
            Assert.That(a!.Width, Is.EqualTo(W));
            Assert.That(ia.TruthPose, Is.Not.Null);
            using var b = studio.Read(out _);
            Assert.That(studio.Read(out _), Is.Null);
        }
        var e = Assert.Throws<NotFoundException>(() => FrameSource.Open("camera:9"));
        Assert.That(e!.Message, Does.Contain("camera:9: no such device"));
        Assert.Throws<NotFoundException>(() => FrameSource.Open(Path.Combine(_seqDir.Path, "nothing-here")));
        Assert.Throws<ProbeToolArgumentException>(() => Probe.Create(_camera, new Rig(), new ProbeOptions { HalfLifeFrames = 0 }));
    }

    [Test]
    public void ExposureCycleGivesLightingWithStableIds()
    {
        // Sunset, cycling 0.042 s (the tag reads; the sun clips) and 0.0026 s (the tag does not
        // read: the pose is carried on from the frame before at the camera's velocity). From the 3rd update on the tracker
        // reports the sun: one id, within 4 deg of the HDRI's sun (-0.808, -0.586, 0.058) (measured
        // 1.97..2.81 deg on the studio's realistic default world: a clipped blob, its direction from
        // its clipped core, not the glow above it; 7.5 deg when its energy centroid was taken).
        string hdri = TestSupport.RequireHdri("sunset.exr");
        double[] cycle = [0.042, 0.0026];
        using var source = FrameSource.Open("studio:" + hdri, new SourceOptions { StudioCamera = _camera, StudioFrameCount = 6, ExposureCycleS = cycle });
        using var probe = Probe.Create(_camera, new Rig(), new ProbeOptions
        {
            EnvHeight = 128, Response = source.Response!.Value, CheckExposure = false, BracketHoldFrames = cycle.Length - 1,
            // The source's 6 frames sweep 40 deg: its motion blur rightly fails the blur check; this test is about lighting ids.
            MaxEdgeWidthPx = 50,
        });
        Assert.That(probe.Lighting(), Is.Null);
        Assert.Throws<NotFoundException>(() => probe.WriteLightingJson(Path.Combine(_seqDir.Path, "none.json")));
        var sun = new Vec3(-0.808, -0.586, 0.058);
        var ids = new HashSet<int>();
        var errors = new List<double>();
        int frames = 0;
        while (source.Read(out var info) is { } frame)
        {
            using (frame)
            {
                Assert.That(info.ExposureS, Is.EqualTo(cycle[frames % 2]));
                var r = probe.Process(frame, info.TimestampS, info.ExposureS, info.Gain);
                // The first short exposure: no camera velocity yet to carry the pose on.
                Assert.That(r.State, Is.EqualTo(frames == 1 ? ProbeState.MarkerLost : ProbeState.Tracking), r.StateName);
                Assert.That(r.PoseHeld, Is.EqualTo(frames % 2 == 1 && frames > 1), $"frame {frames}");
                Assert.That(r.Timings.LightingMs, frames == 1 ? Is.EqualTo(0) : Is.GreaterThan(0));
                var lighting = probe.Lighting();
                Assert.That(lighting, Is.Not.Null);
                Assert.That(lighting!.Sh9, Has.Length.EqualTo(27));
                Assert.That(lighting.Sh9[0], Is.GreaterThan(0));
                if (frames >= 3) // the 3rd update
                {
                    Assert.That(lighting.Lights, Is.Not.Empty, $"frame {frames}");
                    var top = lighting.Lights[0];
                    ids.Add(top.Id);
                    double cos = top.Direction.X * sun.X + top.Direction.Y * sun.Y + top.Direction.Z * sun.Z;
                    errors.Add(Math.Acos(Math.Min(1, cos / sun.Length)) * 180 / Math.PI);
                }
            }
            frames++;
        }
        TestContext.Out.WriteLine("degrees from the sun: " + string.Join(", ", errors.Select(e => e.ToString("0.00"))));
        Assert.That(frames, Is.EqualTo(6));
        Assert.That(ids, Has.Count.EqualTo(1));
        Assert.That(errors.Max(), Is.LessThan(4.0), "degrees from the sun: " + string.Join(", ", errors.Select(e => e.ToString("0.00"))));
        string path = Path.Combine(_seqDir.Path, "lighting.json");
        probe.WriteLightingJson(path);
        using var doc = System.Text.Json.JsonDocument.Parse(File.ReadAllText(path));
        Assert.That(doc.RootElement.GetProperty("sh9").GetArrayLength(), Is.EqualTo(9));
        Assert.That(doc.RootElement.GetProperty("lights").GetArrayLength(), Is.EqualTo(probe.Lighting()!.Lights.Count));
        Assert.That(doc.RootElement.GetProperty("lights")[0].GetProperty("id").GetInt32(), Is.EqualTo(ids.Single()));
    }
}
