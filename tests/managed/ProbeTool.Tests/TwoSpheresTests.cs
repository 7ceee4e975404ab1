using System.Text.Json;

namespace ProbeTool.Tests;

/// <summary>
/// Two spheres through the C# API: rig.json's second_sphere, the studio filming a second ball and a lamp,
/// and the probe's lights with their near-field model (the accuracy itself: pt_lighting_tests NearField.*,
/// pt_probe_tests TwoSpheres.*).
/// </summary>
[NonParallelizable]
public class TwoSpheresTests
{
    private static Rig TwoBallRig() => new Rig() with
    {
        SphereCenterM = new Vec3(0.12, 0, 0.05),
        SecondSphere = new SecondSphere(new Vec3(-0.12, 0, 0.05), 0.03, Rgb.Gray(0.04), 1),
    };

    [Test]
    public void RigJsonKeepsTheSecondSphere()
    {
        using var dir = new TestSupport.TempDir();
        var rig = TwoBallRig();
        rig.Save(dir.File("rig.json"));
        var back = Rig.Load(dir.File("rig.json"));
        Assert.That(back.SecondSphere, Is.EqualTo(rig.SecondSphere));
        Assert.That(back.SphereCenterM, Is.EqualTo(rig.SphereCenterM));
        var plain = Rig.Load(dir.File("rig.json")) with { SecondSphere = null };
        plain.Save(dir.File("plain.json"));
        Assert.That(Rig.Load(dir.File("plain.json")).SecondSphere, Is.Null);
        // Overlapping balls are refused, naming the field.
        var bad = rig with { SecondSphere = rig.SecondSphere! with { CenterM = new Vec3(0.13, 0, 0.05) } };
        var e = Assert.Throws<ProbeToolFormatException>(() => bad.Save(dir.File("bad.json")))!;
        Assert.That(e.Message, Does.Contain("second_sphere.center_m"));
    }

    private static readonly PointLight Lamp = new(new Vec3(0.24, -0.18, 0.31), 0.025, Rgb.Gray(25));

    // Two real chrome balls (the rig's default Fresnel) 24 cm apart and the lamp 40 cm from them, 6 frames of the realistic studio at 960x540.
    private static void FilmTwoBalls(CameraModel camera, string dir)
    {
        string hdri = TestSupport.RequireHdri("sunset.exr");
        var rig = TwoBallRig() with { SecondSphere = TwoBallRig().SecondSphere! with { Reflectance = Rgb.Gray(0.8), Fresnel = Rig.Defaults().SphereFresnel } };
        using var studio = Studio.Create(new StudioOptions { HdriPath = hdri, Rig = rig, PointLights = [Lamp] }, camera);
        studio.WriteSequence(new SequenceOptions { FrameCount = 6, ExposuresS = [0.01, 0.04], OrbitStartDeg = -95, OrbitSweepDeg = 10,
                                                   OrbitRadiusM = 0.6, OrbitHeightM = 0.35, TruthEnvHeight = 64 }, dir);
    }

    [Test]
    public void TheStudioFilmsBothBallsAndTheLampAndTheProbeTriangulatesIt()
    {
        var lamp = Lamp;
        using var camera = CameraModel.Create(CameraDescription.FromFov(960, 540, 60));
        using var dir = new TestSupport.TempDir();
        FilmTwoBalls(camera, dir.Path);
        // The truth the sequence carries: the lamp, the second ball's map and a rig.json with both balls.
        using (var truth = JsonDocument.Parse(File.ReadAllText(Path.Combine(dir.Path, "truth", "point_lights.json"))))
            Assert.That(truth.RootElement.GetProperty("point_lights")[0].GetProperty("radius_m").GetDouble(), Is.EqualTo(0.025));
        Assert.That(File.Exists(Path.Combine(dir.Path, "truth", "env_second_sphere.exr")));
        var filmedRig = Rig.Load(Path.Combine(dir.Path, "rig.json"));
        Assert.That(filmedRig.SecondSphere, Is.Not.Null);

        using var source = FrameSource.Open(dir.Path);
        using var probe = Probe.Create(camera, filmedRig, new ProbeOptions { EnvHeight = 128, Response = source.Response!.Value, CheckExposure = false });
        while (source.Read(out var info) is { } frame)
            using (frame)
                probe.Process(frame, info.TimestampS, info.ExposureS, info.Gain);
        var lighting = probe.Lighting();
        Assert.That(lighting, Is.Not.Null);
        foreach (var l in lighting!.Lights)
            TestContext.Out.WriteLine($"light {l.Id}: {l.Model} parallax {l.ParallaxDeg:F2} +- {l.ParallaxSigmaDeg:F2} deg at {l.PositionM} +- {l.PositionSigmaM}");
        var point = lighting.Lights.Where(l => l.Model == LightModel.Point).ToList();
        Assert.That(point, Is.Not.Empty, "the lamp 40 cm from the balls is positioned");
        double error = point.Min(l => (l.PositionM!.Value - lamp.PositionM).Length);
        // As the native tests (1.2 cm there at 1280x720): within 4 cm at 960x540.
        Assert.That(error, Is.LessThan(0.04));
        Assert.That(point.All(l => l.PositionSigmaM is { } s && s.X > 0 && s.Y > 0 && s.Z > 0));
    }

    [Test]
    public void TheLightProbeWithTheSecondBallPositionsTheLampInItsSnapshots()
    {
        using var camera = CameraModel.Create(CameraDescription.FromFov(960, 540, 60));
        using var dir = new TestSupport.TempDir();
        FilmTwoBalls(camera, dir.Path);
        var rig = Rig.Load(Path.Combine(dir.Path, "rig.json"));
        Assert.That(rig.SecondSphere, Is.Not.Null);
        var options = new LightProbeOptions { Probe = new ProbeOptions { EnvHeight = 128, CheckExposure = false } };
        using var probe = LightProbe.Open(dir.Path, camera, rig, options);
        Assert.That(probe.WaitUntilDone(TimeSpan.FromMinutes(2)), Is.True);
        Assert.That(probe.State, Is.EqualTo(LightProbeState.Finished), probe.Error);
        var lights = probe.Latest!.Lights;
        foreach (var l in lights)
            TestContext.Out.WriteLine($"snapshot light {l.Id}: {l.Model} parallax {l.ParallaxDeg:F2} +- {l.ParallaxSigmaDeg:F2} deg at {l.PositionM} +- {l.PositionSigmaM}");
        var point = lights.Where(l => l.Model == LightModel.Point).ToList();
        Assert.That(point, Is.Not.Empty, "the lamp 40 cm from the balls is positioned");
        // The same frames as the Probe test above through the live worker: within 4 cm there too.
        Assert.That(point.Min(l => (l.PositionM!.Value - Lamp.PositionM).Length), Is.LessThan(0.04));
        Assert.That(point.All(l => l.ReferenceM == rig.SphereCenterM), "a point light's irradiance holds at the first ball");
        Assert.That(lights.Any(l => l.Model != LightModel.Point), "the sun stays directional or unpaired");

        // The same rig without its second ball: no light is paired.
        using var oneBall = LightProbe.Open(dir.Path, camera, rig with { SecondSphere = null }, options);
        Assert.That(oneBall.WaitUntilDone(TimeSpan.FromMinutes(2)), Is.True);
        Assert.That(oneBall.Latest!.Lights.All(l => l.Model == LightModel.Unpaired && l.PositionM is null));
    }

    // A two-ball rig live from the studio: LightProbe.Open on "studio:sunset?point-light=..." with the rig's second
    // ball in SourceOptions.StudioRig, the frames rendered as they are read (the default orbit, 12 frames 960x540,
    // an exposure cycle 0.01 / 0.04 s). Against the studio's truth: the lamp positioned within 4 cm (as the folder
    // test above) and 3.5 of its sigma, its parallax within 3.5 sigma of the angle between its true directions from
    // the two centres (coplanar with the baseline, so all in-plane); the sun directional, its parallax within 3.5
    // sigma of 0 (the accuracy itself: pt_probe_tests TwoSpheres.LiveStudioSource*).
    [Test]
    public void TheLightProbeOnTheStudiosLiveSourceFilmsBothBallsAndPositionsTheLamp()
    {
        string hdri = TestSupport.RequireHdri("sunset.exr");
        var rig = TwoBallRig() with { SecondSphere = TwoBallRig().SecondSphere! with { Reflectance = Rgb.Gray(0.8), Fresnel = Rig.Defaults().SphereFresnel } };
        using var camera = CameraModel.Create(CameraDescription.FromFov(960, 540, 60));
        var p = Lamp.PositionM;
        string spec = FormattableString.Invariant($"studio:{hdri}?point-light={p.X},{p.Y},{p.Z},{Lamp.RadiusM},{Lamp.Radiance.R}");
        var options = new LightProbeOptions
        {
            Probe = new ProbeOptions { EnvHeight = 128, CheckExposure = false },
            Source = new SourceOptions { StudioRig = rig, StudioFrameCount = 12, ExposureCycleS = [0.01, 0.04], Threaded = false },
            GgxRoughness = [],
            IrradianceHeight = 0,
        };
        using var probe = LightProbe.Open(spec, camera, rig, options);
        Assert.That(probe.WaitUntilDone(TimeSpan.FromMinutes(5)), Is.True);
        Assert.That(probe.State, Is.EqualTo(LightProbeState.Finished), probe.Error);
        var lights = probe.Latest!.Lights;
        foreach (var l in lights)
            TestContext.Out.WriteLine($"live light {l.Id}: {l.Model} parallax {l.ParallaxDeg:F2} +- {l.ParallaxSigmaDeg:F2} deg at {l.PositionM} +- {l.PositionSigmaM}");
        var point = lights.Where(l => l.Model == LightModel.Point).OrderBy(l => (l.PositionM!.Value - p).Length).ToList();
        Assert.That(point, Is.Not.Empty, "the lamp 40 cm from the balls is positioned");
        var lamp = point[0];
        double error = (lamp.PositionM!.Value - p).Length, sigma = lamp.PositionSigmaM!.Value.Length;
        double trueParallax = Math.Acos(Math.Clamp((p - rig.SphereCenterM).Normalized().Dot((p - rig.SecondSphere!.CenterM).Normalized()), -1, 1)) * 180 / Math.PI;
        TestContext.Out.WriteLine($"lamp {error * 100:F1} cm off (sigma {sigma * 100:F1} cm), parallax {lamp.ParallaxDeg:F2} +- {lamp.ParallaxSigmaDeg:F2} deg (true {trueParallax:F2})");
        Assert.That(error, Is.LessThan(0.04));
        Assert.That(error, Is.LessThan(3.5 * sigma));
        Assert.That(Math.Abs(lamp.ParallaxDeg - trueParallax), Is.LessThan(3.5 * lamp.ParallaxSigmaDeg));

        using var world = Studio.Create(new StudioOptions { HdriPath = hdri, Rig = rig }, camera);
        var sunDirection = world.DominantLight().Direction;
        var sun = lights.MaxBy(l => l.Direction.Dot(sunDirection));
        double sunOff = Math.Acos(Math.Clamp(sun.Direction.Dot(sunDirection), -1, 1)) * 180 / Math.PI;
        TestContext.Out.WriteLine($"sun {sunOff:F2} deg off: {sun.Model}, parallax {sun.ParallaxDeg:F2} +- {sun.ParallaxSigmaDeg:F2} deg");
        // The adaptive light's centroid takes in the glow above the sunset's sun (pt_probe_tests TwoSpheres.*: 6 deg).
        Assert.That(sunOff, Is.LessThan(6));
        Assert.That(sun.Model, Is.EqualTo(LightModel.Directional));
        Assert.That(Math.Abs(sun.ParallaxDeg), Is.LessThan(3.5 * sun.ParallaxSigmaDeg));
    }

    [Test]
    public void CalibrateTwoSpheresGivesBothBallsFromTheSameViews()
    {
        string hdri = TestSupport.RequireHdri("courtyard.exr");
        using var camera = CameraModel.Create(new CameraDescription("LENSMODEL_OPENCV4", [600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0], 640, 480));
        var truth = TwoBallRig() with { SecondSphere = new SecondSphere(new Vec3(-0.12, 0.02, 0.05), 0.025, Rgb.Gray(0.8)) };
        using var studio = Studio.Create(new StudioOptions { HdriPath = hdri, Supersampling = 2, Rig = truth }, camera);
        using var dir = new TestSupport.TempDir();
        studio.WriteSequence(new SequenceOptions { FrameCount = 6, OrbitRadiusM = 0.5, OrbitHeightM = 0.3, OrbitStartDeg = -140,
                                                   OrbitSweepDeg = 100, TruthEnvHeight = 16 }, dir.Path);
        var frames = Directory.GetFiles(dir.Path, "frame_*.jpg").Order(StringComparer.Ordinal).ToList();
        // Each ball guessed by hand, several millimetres off.
        var nominal = truth with
        {
            SphereCenterM = truth.SphereCenterM + new Vec3(0.005, -0.004, 0.002),
            SecondSphere = truth.SecondSphere! with { CenterM = truth.SecondSphere.CenterM + new Vec3(-0.004, 0.005, -0.002), RadiusM = 0.027 },
        };
        string report = dir.File("report.json"), secondReport = dir.File("second-report.json");
        var r = Calibration.CalibrateTwoSpheres(frames, camera, nominal, report, secondReport);
        static string Mm(Vec3 v) => $"({v.X * 1e3:F2}, {v.Y * 1e3:F2}, {v.Z * 1e3:F2})";
        static string Sigma(Vec3 v) => $"({v.X:F2}, {v.Y:F2}, {v.Z:F2})";
        TestContext.Out.WriteLine($"first ball {Mm(r.First.CenterM - truth.SphereCenterM)} mm off (sigma {Sigma(r.First.CenterSigmaMm)}), " +
                                  $"second {Mm(r.Second.CenterM - truth.SecondSphere.CenterM)} mm off (sigma {Sigma(r.Second.CenterSigmaMm)}), " +
                                  $"radii {r.First.RadiusM * 1e3:F2} / {r.Second.RadiusM * 1e3:F2} mm, {r.First.ViewsUsed} views");
        // Each error inside 3 of its reported sigma per axis (0.9-2.4 mm here), the centre within 4.5 mm and the radius
        // within 1 mm (both balls real chrome, the default Fresnel since d2a34bd: measured 1.41 and 1.56 mm, radii 0.25 mm
        // short / 0.77 mm long, 4 views; 0.75 mm before, on the constant mirror; the one-ball test of JPEG studio frames, CalibrationTests: 3 mm from 0.4 m with the ball
        // mid-frame; here each ball is 0.5 m away near the frame's side, where the orbit's continuous blur smears it
        // most; measured 2.66 and 3.93 mm, radii 0.39 / 0.08 mm, 4 views; with the rim search's contradictions off
        // 1.86 and 8.99 mm, the second radius 1.8 mm short; 2.3 and 3.2 mm when the studio's blur was 4 sharp copies:
        // README, "The continuous motion blur").
        foreach (var (res, centre, radius) in new[] { (r.First, truth.SphereCenterM, truth.SphereRadiusM),
                                                      (r.Second, truth.SecondSphere.CenterM, truth.SecondSphere.RadiusM) })
        {
            var e = res.CenterM - centre;
            Assert.That(e.Length, Is.LessThan(0.0045));
            Assert.That(Math.Abs(e.X) * 1e3, Is.LessThan(3 * res.CenterSigmaMm.X));
            Assert.That(Math.Abs(e.Y) * 1e3, Is.LessThan(3 * res.CenterSigmaMm.Y));
            Assert.That(Math.Abs(e.Z) * 1e3, Is.LessThan(3 * res.CenterSigmaMm.Z));
            Assert.That(res.RadiusM, Is.EqualTo(radius).Within(0.001));
        }
        Assert.That(r.Second.ViewsUsed, Is.EqualTo(r.First.ViewsUsed), "the same views");
        Assert.That(r.Rig.SphereCenterM, Is.EqualTo(r.First.CenterM));
        Assert.That(r.Rig.SecondSphere!.CenterM, Is.EqualTo(r.Second.CenterM));
        Assert.That(r.Rig.SecondSphere.Reflectance, Is.EqualTo(truth.SecondSphere.Reflectance), "the ball's reflectance is kept");
        Assert.That(File.Exists(report) && File.Exists(secondReport), Is.True);

        // A rig without a second ball is refused; too few views name the ball.
        Assert.Throws<ProbeToolArgumentException>(() => Calibration.CalibrateTwoSpheres(frames, camera, nominal with { SecondSphere = null }));
        var few = Assert.Throws<ProbeToolArgumentException>(() => Calibration.CalibrateTwoSpheres(frames.Take(2).ToList(), camera, nominal))!;
        Assert.That(few.Message, Does.Contain("sphere: ").And.Contain("capture at least"));
    }
}
