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
        using var studio = Studio.Create(new StudioOptions { HdriPath = hdri, Supersampling = 2 }, _camera);
        _dir = new TestSupport.TempDir();
        var seq = new SequenceOptions
        {
            FrameCount = 6, OrbitRadiusM = 0.4, OrbitHeightM = 0.3, OrbitStartDeg = -140, OrbitSweepDeg = 100, TruthEnvHeight = 16,
        };
        studio.WriteSequence(seq, _dir.Path);
        _frames = Directory.GetFiles(_dir.Path, "frame_*.png").Order(StringComparer.Ordinal).ToList();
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
        // Rendered 8-bit frames: 1 mm for the centre, 0.5 mm for the radius.
        Assert.That((r.CenterM - truth.SphereCenterM).Length, Is.LessThan(0.001));
        Assert.That(r.RadiusM, Is.EqualTo(truth.SphereRadiusM).Within(0.0005));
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
}
