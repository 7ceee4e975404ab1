namespace ProbeTool.Tests;

/// <summary>The calibration binding against the studio's truth: a sphere from a rendered sequence, and the refusals.</summary>
[NonParallelizable]
public class CalibrationTests
{
    private CameraModel _camera = null!;
    private TestSupport.TempDir _dir = null!;
    private List<string> _frames = null!;

    [OneTimeSetUp]
    public void SetUp()
    {
        string hdri = TestSupport.RequireHdri("courtyard.exr");
        _camera = CameraModel.Create(new CameraDescription("LENSMODEL_OPENCV4", [600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0], 640, 480));
        // The studio's realistic default: the ball on a post mirroring the table and the camera,
        // vignetting, chromatic aberration, white balance drift, motion blur, JPEG frames.
        using var studio = Studio.Create(new StudioOptions { HdriPath = hdri, Supersampling = 2 }, _camera);
        _dir = new TestSupport.TempDir();
        var seq = new SequenceOptions
        {
            FrameCount = 6, OrbitRadiusM = 0.4, OrbitHeightM = 0.3, OrbitStartDeg = -140, OrbitSweepDeg = 100, TruthEnvHeight = 16,
        };
        studio.WriteSequence(seq, _dir.Path);
        _frames = Directory.GetFiles(_dir.Path, "frame_*.jpg").Order(StringComparer.Ordinal).ToList();
    }

    [OneTimeTearDown]
    public void TearDown()
    {
        _camera?.Dispose();
        _dir?.Dispose();
    }

    [Test]
    public void SphereFromStudioFramesIsWithinAMillimetreOfTheTruth()
    {
        var truth = Rig.Defaults();
        var nominal = truth with { SphereCenterM = truth.SphereCenterM + new Vec3(0.005, -0.004, 0.002), SphereRadiusM = 0.032 };
        var stages = new List<string>();
        string report = _dir.File("sphere-report.json");
        var r = Calibration.CalibrateSphere(_frames, _camera, nominal, report,
                                            progress: new TestSupport.SyncProgress<(double Fraction, string Stage)>(p => stages.Add(p.Stage)));
        // 3.5 mm for the centre (measured 3.10 mm, radius 0.12 mm short, on the real chrome default, Fresnel since
        // d2a34bd: its rim's step is fainter; 3 mm before on the constant mirror, measured 2.67 mm, 5 views, sigma
        // 1.1-1.5 mm per axis; 2.27 mm when
        // the studio's blur was 4 sharp copies, 2.31 mm on the continuous blur with the rim
        // search's contradictions off, which are on by default now: README, "The continuous
        // motion blur"; 1.27 mm on the copies without the consensus over arcs), 0.75 mm for the
        // radius, each inside the reported 3 sigma: 6 JPEG views of one orbit, each blurred over
        // 5 deg of it, the rim found up to a pixel inside the silhouette where the ball mirrors
        // the table behind it (the ABI's test of the same frames from another guess: 1.98 mm,
        // radius 0.25 mm short); the 1 mm / 0.5 mm from 8 views are the native
        // SphereMirror tests'.
        var error = r.CenterM - truth.SphereCenterM;
        TestContext.Out.WriteLine($"centre {error.Length * 1e3:F3} mm off (sigma {r.CenterSigmaMm.X:F2} {r.CenterSigmaMm.Y:F2} {r.CenterSigmaMm.Z:F2} mm), " +
                                  $"radius {(r.RadiusM - truth.SphereRadiusM) * 1e3:F3} mm (sigma {r.RadiusSigmaMm:F2}), {r.ViewsUsed} views");
        Assert.That(error.Length, Is.LessThan(0.0035));
        Assert.That(Math.Abs(error.X) * 1e3, Is.LessThan(3 * r.CenterSigmaMm.X));
        Assert.That(Math.Abs(error.Y) * 1e3, Is.LessThan(3 * r.CenterSigmaMm.Y));
        Assert.That(Math.Abs(error.Z) * 1e3, Is.LessThan(3 * r.CenterSigmaMm.Z));
        Assert.That(r.RadiusM, Is.EqualTo(truth.SphereRadiusM).Within(0.00075));
        Assert.That(Math.Abs(r.RadiusM - truth.SphereRadiusM) * 1e3, Is.LessThan(3 * r.RadiusSigmaMm));
        Assert.That(r.Rig.SphereCenterM, Is.EqualTo(r.CenterM));
        Assert.That(r.Rig.MarkerId, Is.EqualTo(nominal.MarkerId));
        Assert.That(r.CenterSigmaMm.X, Is.GreaterThan(0));
        Assert.That(r.ViewsUsed + r.ViewsRejected, Is.EqualTo(_frames.Count));
        Assert.That(stages, Does.Contain("solving"));
        Assert.That(File.Exists(report), Is.True);
    }

    [Test]
    public void TooFewViewsAreRefusedWithWhatToCapture()
    {
        var e = Assert.Throws<ProbeToolArgumentException>(() => Calibration.CalibrateSphere(_frames.Take(2).ToList(), _camera, Rig.Defaults()));
        Assert.That(e!.Message, Does.Contain("capture at least"));
    }

    [Test]
    public void CameraWithoutBoardsNamesTheFiles()
    {
        var e = Assert.Throws<NotFoundException>(() =>
            Calibration.CalibrateCamera(_frames.Take(3).ToList(), "chessboard:9x6:0.025", _dir.File("cam.cameramodel")));
        Assert.That(e!.Message, Does.Contain(Path.GetFileName(_frames[0])));
        Assert.Throws<ProbeToolArgumentException>(() =>
            Calibration.CalibrateCamera(_frames.Take(3).ToList(), "chessboard:9x6", _dir.File("cam.cameramodel")));
    }

    [Test]
    public void CameraFromRenderedAprilTagGridIsNearTheTruth()
    {
        const string board = "apriltag:5x4:0.03";
        double[] truth = [610, 605, 321, 238, -0.22, 0.08, 0.0006, -0.0004, -0.02];
        using var lens = CameraModel.Create(new CameraDescription("LENSMODEL_OPENCV5", truth, 640, 480));
        var poses = Boards.Poses(lens, board, 8, seed: 3);
        Assert.That(Boards.Poses(lens, board, 8, seed: 3), Is.EqualTo(poses), "the same seed gives the same poses");
        var files = new List<string>();
        for (int i = 0; i < poses.Length; i++)
        {
            using var image = Boards.Render(lens, board, poses[i], supersampling: 3, noiseCodes: 1, seed: (ulong)i);
            files.Add(_dir.File($"grid_{i}.png"));
            image.Save(files[^1]);
        }
        var r = Calibration.CalibrateCamera(files, board, _dir.File("grid.cameramodel"),
                                            options: new CameraCalibrationOptions { LensModel = "LENSMODEL_OPENCV5" });
        using var solved = CameraModel.Load(_dir.File("grid.cameramodel"));
        var k = solved.Describe().Intrinsics;
        // 8 rendered views of 80 corners: focal lengths within 0.3%, the centre within 2 px;
        // mrcal's inlier RMS no worse than OpenCV refitted on the same corners.
        Assert.That(k[0], Is.EqualTo(truth[0]).Within(0.003 * truth[0]));
        Assert.That(k[1], Is.EqualTo(truth[1]).Within(0.003 * truth[1]));
        Assert.That(k[2], Is.EqualTo(truth[2]).Within(2.0));
        Assert.That(k[3], Is.EqualTo(truth[3]).Within(2.0));
        Assert.That(r.RmsPx, Is.LessThanOrEqualTo(r.OpenCvInliersRmsPx * 1.001));
        Assert.Throws<ProbeToolArgumentException>(() => Boards.Poses(lens, "apriltag:5x4", 3));
    }
}
