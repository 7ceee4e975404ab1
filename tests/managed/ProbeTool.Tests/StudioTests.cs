using System.Text.Json;

namespace ProbeTool.Tests;

[NonParallelizable]
public class StudioTests
{
    private const int W = 160, H = 120;
    private CameraModel _camera = null!;
    private Studio _studio = null!;
    private TestSupport.TempDir _seqDir = null!;
    private readonly List<(double Fraction, string Stage)> _progress = [];
    private double _exposure;

    private static readonly Vec3 RigMid = new(0.06, 0, 0.025);

    [OneTimeSetUp]
    public void SetUp()
    {
        string hdri = TestSupport.RequireHdri("sunset.exr");
        _camera = CameraModel.Create(CameraDescription.FromFov(W, H, 60));
        _studio = Studio.Create(new StudioOptions { HdriPath = hdri, Supersampling = 1 }, _camera);

        _seqDir = new TestSupport.TempDir();
        var seq = new SequenceOptions { FrameCount = 3, TruthEnvHeight = 16, OrbitSweepDeg = 30 };
        _studio.WriteSequence(seq, _seqDir.Path, new TestSupport.SyncProgress<(double, string)>(p => _progress.Add(p)));

        using var frames = JsonDocument.Parse(File.ReadAllText(Path.Combine(_seqDir.Path, "frames.json")));
        _exposure = frames.RootElement.GetProperty("frames")[0].GetProperty("exposure_s").GetDouble();
    }

    [OneTimeTearDown]
    public void TearDown()
    {
        _studio?.Dispose();
        _camera?.Dispose();
        _seqDir?.Dispose();
    }

    private static Pose ViewOfTheRig() => Pose.LookAt(RigMid + new Vec3(-0.05, -0.35, 0.3), RigMid, new Vec3(0, 0, 1));

    [Test]
    public void StudioKeepsItsOwnCopyOfTheCamera()
    {
        Assert.That(_studio.Camera, Is.EqualTo(_camera.Describe()));
        using var cam = CameraModel.Create(CameraDescription.FromFov(64, 48, 60));
        using var studio = Studio.Create(new StudioOptions { HdriPath = TestSupport.SunsetHdri }, cam);
        cam.Dispose();
        using var frame = studio.Render(ViewOfTheRig(), _exposure, 1);
        Assert.That((frame.Width, frame.Height), Is.EqualTo((64, 48)));
    }

    [Test]
    public void RenderGivesAnEightBitRgbFrameThatIsNotConstant()
    {
        using var frame = _studio.Render(ViewOfTheRig(), _exposure, seed: 5);
        Assert.That((frame.Width, frame.Height, frame.Channels, frame.PixelType), Is.EqualTo((W, H, 3, PixelType.U8)));
        var px = frame.ReadBytes();
        Assert.That(px.Max() - px.Min(), Is.GreaterThan(50), "a frame with contrast");
        int clipped = px.Count(b => b == 255), black = px.Count(b => b == 0);
        Assert.That(clipped, Is.LessThan(px.Length / 4), "not mostly clipped at the suggested exposure");
        Assert.That(black, Is.LessThan(px.Length / 4), "not mostly black at the suggested exposure");
    }

    [Test]
    public void SameSeedSameFrame()
    {
        using var a = _studio.Render(ViewOfTheRig(), _exposure, seed: 9);
        using var b = _studio.Render(ViewOfTheRig(), _exposure, seed: 9);
        Assert.That(a.ReadBytes(), Is.EqualTo(b.ReadBytes()));
    }

    [Test]
    public void LongerExposureIsBrighter()
    {
        using var a = _studio.Render(ViewOfTheRig(), _exposure / 4, seed: 1);
        using var b = _studio.Render(ViewOfTheRig(), _exposure, seed: 1);
        Assert.That(b.ReadBytes().Average(x => x), Is.GreaterThan(a.ReadBytes().Average(x => x) + 5));
    }

    [Test]
    public void TruthEnvironmentIsAFiniteEquirectMap()
    {
        using var env = _studio.TruthEnvironment(32);
        Assert.That((env.Width, env.Height, env.Channels, env.PixelType), Is.EqualTo((64, 32, 3, PixelType.F32)));
        var v = env.ReadFloats();
        Assert.That(v.All(x => float.IsFinite(x) && x >= 0), Is.True);
        Assert.That(v.Max(), Is.GreaterThan(0));
    }

    [Test]
    public void DominantLightIsAUnitDirectionWithPositiveIrradiance()
    {
        var light = _studio.DominantLight();
        Assert.That(light.Direction.Length, Is.EqualTo(1).Within(1e-9));
        Assert.That(light.Irradiance.R, Is.GreaterThan(0));
        Assert.That(light.Irradiance.G, Is.GreaterThan(0));
        Assert.That(light.Irradiance.B, Is.GreaterThan(0));
        // The sun of sunset.exr is above the horizon: the brightest texel of the truth map is in the upper half.
        Assert.That(light.Direction.Z, Is.GreaterThan(-0.05));
    }

    [Test]
    public void ShOfTheTruthMapHasPositiveDcAndWeightsOfOneChangeNothing()
    {
        using var env = _studio.TruthEnvironment(32);
        var sh = SphericalHarmonics.Project(env);
        Assert.That(sh, Has.Length.EqualTo(27));
        Assert.That(sh[0], Is.GreaterThan(0));
        Assert.That(sh[1], Is.GreaterThan(0));
        Assert.That(sh[2], Is.GreaterThan(0));

        using var ones = NativeImage.Create(64, 32, 1, PixelType.F32);
        ones.WriteFloats(Enumerable.Repeat(1f, 64 * 32).ToArray());
        var weighted = SphericalHarmonics.Project(env, ones);
        for (int k = 0; k < 27; k++)
            Assert.That(weighted[k], Is.EqualTo(sh[k]).Within(1e-6 * Math.Abs(sh[0]) + 1e-12), $"coefficient {k}");
    }

    [Test]
    public void ShOfAConstantMapIsItsDcTermOnly()
    {
        using var env = NativeImage.Create(64, 32, 3, PixelType.F32);
        env.WriteFloats(Enumerable.Repeat(2f, 64 * 32 * 3).ToArray());
        var sh = SphericalHarmonics.Project(env);
        // L = 2 everywhere: c00 = 2 * integral(Y00) = 2 * 0.282095 * 4 pi.
        for (int c = 0; c < 3; c++)
            Assert.That(sh[c], Is.EqualTo(2 * 0.282095 * 4 * Math.PI).Within(1e-3));
        // The others vanish up to the quadrature error of a 32-row map (Y20 is the worst: ~1e-3 of c00).
        for (int k = 3; k < 27; k++)
            Assert.That(sh[k], Is.EqualTo(0).Within(2e-3 * sh[0]), $"coefficient {k}");
    }

    [Test]
    public void WriteSequenceWritesEveryFile()
    {
        string d = _seqDir.Path;
        // JPEG frames by default (SequenceOptions.JpegQuality 85).
        foreach (string f in new[] { "frame_00000.jpg", "frame_00001.jpg", "frame_00002.jpg", "frames.json",
                                     "camera.cameramodel", "rig.json", "truth/poses.json", "truth/env.exr", "truth/light.json",
                                     "truth/effects.json" })
            Assert.That(File.Exists(Path.Combine(d, f)), Is.True, f);
        Assert.That(File.Exists(Path.Combine(d, "frame_00003.jpg")), Is.False);

        using var frame = NativeImage.Load(Path.Combine(d, "frame_00001.jpg"));
        Assert.That((frame.Width, frame.Height, frame.Channels), Is.EqualTo((W, H, 3)));
        using var cam = CameraModel.Load(Path.Combine(d, "camera.cameramodel"));
        var got = cam.Describe();
        var want = _camera.Describe();
        Assert.That(got.LensModel, Is.EqualTo(want.LensModel));
        Assert.That(got.Intrinsics, Is.EqualTo(want.Intrinsics).Within(1e-9));
        Assert.That(Rig.Load(Path.Combine(d, "rig.json")), Is.EqualTo(_studio.Options.Rig));
        using var env = NativeImage.Load(Path.Combine(d, "truth/env.exr"));
        Assert.That((env.Width, env.Height), Is.EqualTo((32, 16)));

        using var poses = JsonDocument.Parse(File.ReadAllText(Path.Combine(d, "truth/poses.json")));
        var list = poses.RootElement.GetProperty("poses");
        Assert.That(list.GetArrayLength(), Is.EqualTo(3));
        Assert.That(list[0].GetProperty("file").GetString(), Is.EqualTo("frame_00000.jpg"));
        Assert.That(list[0].GetProperty("R_cm").GetArrayLength(), Is.EqualTo(9));
        Assert.That(list[0].GetProperty("t_cm_m").GetArrayLength(), Is.EqualTo(3));
    }

    [Test]
    public void EveryEffectIsOnByDefaultAndIdealTurnsThemOff()
    {
        var o = new StudioOptions();
        Assert.That((o.MirrorReflectsTable, o.Support, o.CameraBody, o.MotionBlur), Is.EqualTo((true, StudioSupport.Post, true, true)));
        Assert.That(o.Vignetting, Is.GreaterThan(0));
        Assert.That(o.ChromaticAberration, Is.GreaterThan(0));
        Assert.That(o.WhiteBalanceDrift, Is.GreaterThan(0));
        Assert.That(o.SupportAlbedo.G, Is.EqualTo(0.05).Within(1e-12));
        Assert.That(new SequenceOptions().JpegQuality, Is.EqualTo(85));
        var ideal = o.Ideal();
        Assert.That((ideal.MirrorReflectsTable, ideal.Support, ideal.CameraBody, ideal.MotionBlur), Is.EqualTo((false, StudioSupport.None, false, false)));
        Assert.That((ideal.Vignetting, ideal.ChromaticAberration, ideal.WhiteBalanceDrift), Is.EqualTo((0.0, 0.0, 0.0)));
    }

    [Test]
    public void EffectsJsonRecordsTheWorldAndEachFramesWhiteBalance()
    {
        using var effects = JsonDocument.Parse(File.ReadAllText(Path.Combine(_seqDir.Path, "truth/effects.json")));
        var e = effects.RootElement;
        Assert.That(e.GetProperty("support").GetString(), Is.EqualTo("post"));
        Assert.That(e.GetProperty("support_radius_m").GetDouble(), Is.EqualTo(0.004).Within(1e-12));
        Assert.That(e.GetProperty("jpeg_quality").GetInt32(), Is.EqualTo(85));
        var frames = e.GetProperty("frames");
        Assert.That(frames.GetArrayLength(), Is.EqualTo(3));
        foreach (var f in frames.EnumerateArray())
        {
            var wb = f.GetProperty("white_balance_rgb");
            Assert.That(wb[1].GetDouble(), Is.EqualTo(1));
            Assert.That(Math.Abs(wb[0].GetDouble() - 1), Is.LessThanOrEqualTo(_studio.Options.WhiteBalanceDrift + 1e-12));
        }
    }

    [Test]
    public void TheIdealStudioRendersOtherFramesThanTheRealOne()
    {
        using var ideal = Studio.Create(_studio.Options.Ideal(), _camera);
        using var a = ideal.Render(ViewOfTheRig(), _exposure, seed: 5);
        using var b = _studio.Render(ViewOfTheRig(), _exposure, seed: 5);
        Assert.That(a.ReadBytes(), Is.Not.EqualTo(b.ReadBytes()));
    }

    [Test]
    public void WriteSequenceReportsProgressFromZeroToOne()
    {
        Assert.That(_progress, Is.Not.Empty);
        Assert.That(_progress[0].Fraction, Is.EqualTo(0));
        Assert.That(_progress[^1].Fraction, Is.EqualTo(1));
        Assert.That(_progress.All(p => p.Fraction is >= 0 and <= 1), Is.True);
        Assert.That(_progress.All(p => !string.IsNullOrEmpty(p.Stage)), Is.True);
        for (int i = 1; i < _progress.Count; i++)
            Assert.That(_progress[i].Fraction, Is.GreaterThanOrEqualTo(_progress[i - 1].Fraction), $"report {i} goes back");
    }

    [Test]
    public void CancellingFromTheProgressCallbackThrowsTheCancelException()
    {
        using var tmp = new TestSupport.TempDir();
        using var cts = new CancellationTokenSource();
        int reports = 0;
        var seq = new SequenceOptions { FrameCount = 50, TruthEnvHeight = 16 };
        var e = Assert.Throws<OperationCanceledException>(() => _studio.WriteSequence(seq, tmp.Path,
            new TestSupport.SyncProgress<(double, string)>(_ => { if (++reports == 2) cts.Cancel(); }), cts.Token))!;
        Assert.That(e.CancellationToken, Is.EqualTo(cts.Token));
        Assert.That(e.InnerException, Is.InstanceOf<OperationCanceledByUserException>());
        Assert.That(reports, Is.LessThan(5), "stopped soon after the cancel");
        Assert.That(File.Exists(tmp.File("frame_00049.jpg")), Is.False);
    }

    [Test]
    public void CallbackReturningFalseThrowsOperationCanceledByUser()
    {
        using var tmp = new TestSupport.TempDir();
        var seq = new SequenceOptions { FrameCount = 20, TruthEnvHeight = 16 };
        var e = Assert.Throws<OperationCanceledByUserException>(() => _studio.WriteSequence(seq, tmp.Path, (f, _) => f < 0.1))!;
        Assert.That(e.Status, Is.EqualTo(ProbeToolStatus.Cancelled));
        Assert.That(e.NativeMessage, Is.Not.Empty);
    }

    [Test]
    public void AnExceptionInTheProgressCallbackStopsAndPropagates()
    {
        using var tmp = new TestSupport.TempDir();
        var seq = new SequenceOptions { FrameCount = 20, TruthEnvHeight = 16 };
        Assert.Throws<InvalidTimeZoneException>(() => _studio.WriteSequence(seq, tmp.Path,
            new TestSupport.SyncProgress<(double, string)>(_ => throw new InvalidTimeZoneException("from the callback"))));
    }

    [Test]
    public void AnAlreadyCancelledTokenThrowsBeforeAnyWork()
    {
        using var tmp = new TestSupport.TempDir();
        Assert.Throws<OperationCanceledException>(() => _studio.WriteSequence(new SequenceOptions { FrameCount = 2 },
            Path.Combine(tmp.Path, "out"), null, new CancellationToken(true)));
        Assert.That(Directory.Exists(Path.Combine(tmp.Path, "out")), Is.False);
    }

    [Test]
    public void UnwrapOfARenderedFrameCoversPartOfTheSphereAndMatchesTheTruth()
    {
        var pose = ViewOfTheRig();
        using var frame = _studio.Render(pose, _exposure, seed: 2);
        var options = new UnwrapOptions
        {
            EnvHeight = 32,
            ExposureS = _exposure,
            Gain = _studio.Options.Gain,
            Response = _studio.Options.Response,
        };
        var (env, conf) = Unwrap.Run(frame, _camera, _studio.Options.Rig, pose, options);
        using (env)
        using (conf)
        {
            Assert.That((env.Width, env.Height, env.Channels, env.PixelType), Is.EqualTo((64, 32, 3, PixelType.F32)));
            Assert.That((conf.Width, conf.Height, conf.Channels, conf.PixelType), Is.EqualTo((64, 32, 1, PixelType.F32)));
            var c = conf.ReadFloats();
            var e = env.ReadFloats();
            Assert.That(c.All(x => x is >= 0 and <= 1), Is.True, "confidence in [0,1]");
            double covered = c.Count(x => x > 0) / (double)c.Length;
            Assert.That(covered, Is.InRange(0.2, 0.95), "a mirror ball shows most, but not all, of the sphere of directions");
            for (int i = 0; i < c.Length; i++)
                if (c[i] == 0)
                    Assert.That(e[3 * i] == 0 && e[3 * i + 1] == 0 && e[3 * i + 2] == 0, Is.True, $"texel {i}: zero confidence holds 0");

            // Median ratio to the truth over the better half of the covered texels: within a factor 1.5.
            using var truth = _studio.TruthEnvironment(32);
            var t = truth.ReadFloats();
            var ratios = new List<double>();
            float cmax = c.Max();
            for (int i = 0; i < c.Length; i++)
                if (c[i] > 0.5 * cmax && t[3 * i + 1] > 0)
                    ratios.Add(e[3 * i + 1] / t[3 * i + 1]);
            Assert.That(ratios, Is.Not.Empty);
            ratios.Sort();
            Assert.That(ratios[ratios.Count / 2], Is.InRange(1 / 1.5, 1.5));

            using var envOnly = Unwrap.RunEnvironmentOnly(frame, _camera, _studio.Options.Rig, pose, options);
            Assert.That(envOnly.ReadFloats(), Is.EqualTo(e));
        }
    }
}
