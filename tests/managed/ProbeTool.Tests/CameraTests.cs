namespace ProbeTool.Tests;

public class CameraTests
{
    private static CameraDescription Opencv8() =>
        CameraDescription.FromFov(640, 480, 70, null, [-0.21, 0.07, 0.0012, -0.0007, -0.011, 0.0003, 0.0002, -0.0001]);

    [Test]
    public void CreateDescribeGivesTheDescription()
    {
        var desc = Opencv8();
        Assert.That(desc.LensModel, Is.EqualTo("LENSMODEL_OPENCV8"));
        using var cam = CameraModel.Create(desc);
        Assert.That(cam.Describe(), Is.EqualTo(desc));
        Assert.That((cam.Width, cam.Height), Is.EqualTo((640, 480)));
    }

    [Test]
    public void SavedAndLoadedCameraHasTheSameIntrinsics()
    {
        using var tmp = new TestSupport.TempDir();
        var desc = Opencv8();
        using (var cam = CameraModel.Create(desc))
            cam.Save(tmp.File("cam.cameramodel"));
        using var back = CameraModel.Load(tmp.File("cam.cameramodel"));
        var got = back.Describe();
        Assert.That(got.LensModel, Is.EqualTo(desc.LensModel));
        Assert.That((got.Width, got.Height), Is.EqualTo((desc.Width, desc.Height)));
        Assert.That(got.Intrinsics.Count, Is.EqualTo(desc.Intrinsics.Count));
        for (int i = 0; i < desc.Intrinsics.Count; i++)
            Assert.That(got.Intrinsics[i], Is.EqualTo(desc.Intrinsics[i]).Within(1e-12 * Math.Max(1, Math.Abs(desc.Intrinsics[i]))), $"intrinsic {i}");
    }

    [Test]
    public void SavedFileIsAnMrcalCameraModel()
    {
        using var tmp = new TestSupport.TempDir();
        using (var cam = CameraModel.Create(Opencv8()))
            cam.Save(tmp.File("cam.cameramodel"));
        string text = File.ReadAllText(tmp.File("cam.cameramodel"));
        Assert.That(text, Does.Contain("LENSMODEL_OPENCV8"));
        Assert.That(text, Does.Contain("intrinsics"));
        Assert.That(text, Does.Contain("imagersize"));
    }

    [Test]
    public void PinholeProjectsThroughThePrincipalPointAndFocalLength()
    {
        var desc = CameraDescription.FromFov(640, 480, 90);
        using var cam = CameraModel.Create(desc);
        Assert.That(desc.Fx, Is.EqualTo(320).Within(1e-9));
        var (u, v) = cam.Project(new Vec3(0, 0, 2));
        Assert.That(u, Is.EqualTo(desc.Cx).Within(1e-9));
        Assert.That(v, Is.EqualTo(desc.Cy).Within(1e-9));
        var px = cam.Project([0.5, -0.25, 1.0, 0, 0, -1]);
        Assert.That(px[0], Is.EqualTo(desc.Cx + 0.5 * desc.Fx).Within(1e-9));
        Assert.That(px[1], Is.EqualTo(desc.Cy - 0.25 * desc.Fy).Within(1e-9));
        Assert.That(double.IsNaN(px[2]) && double.IsNaN(px[3]), Is.True, "z <= 0 gives NaN");
    }

    // The field of view is the lens model's own: a ray hfov/2 off-axis, projected by mrcal
    // through the native plugin, must land on the image's side edge (x = -0.5 and W - 0.5 with
    // mrcal's pixel centres; the principal point is at (W-1)/2). A pinhole focal length on a
    // stereographic lens would put it hundreds of pixels off (170 deg: f = 56 px instead of 349).
    [TestCase("LENSMODEL_STEREOGRAPHIC", 170.0)]
    [TestCase("LENSMODEL_STEREOGRAPHIC", 100.0)]
    [TestCase("LENSMODEL_PINHOLE", 100.0)]
    public void FieldOfViewReachesTheImageEdgeThroughTheLensModel(string lensModel, double hfovDeg)
    {
        var desc = CameraDescription.FromFov(1280, 960, hfovDeg, lensModel);
        Assert.That(desc.LensModel, Is.EqualTo(lensModel));
        Assert.That(desc.HorizontalFovDeg, Is.EqualTo(hfovDeg).Within(1e-9), "HorizontalFovDeg inverts FromFov");
        using var cam = CameraModel.Create(desc);
        double half = hfovDeg * Math.PI / 360;
        var (u, v) = cam.Project(new Vec3(Math.Sin(half), 0, Math.Cos(half)));
        Assert.That(u, Is.EqualTo(desc.Cx + 640).Within(1e-6));
        Assert.That(v, Is.EqualTo(desc.Cy).Within(1e-6));
        if (lensModel == "LENSMODEL_STEREOGRAPHIC")
            Assert.That(desc.Fx, Is.EqualTo(640 / (2 * Math.Tan(hfovDeg * Math.PI / 720))).Within(1e-9));
    }

    [Test]
    public void UnprojectInvertsProjectWithDistortion()
    {
        using var cam = CameraModel.Create(Opencv8());
        var rng = new Random(3);
        var pts = new double[3 * 50];
        for (int i = 0; i < 50; i++)
        {
            pts[3 * i] = rng.NextDouble() * 0.8 - 0.4;
            pts[3 * i + 1] = rng.NextDouble() * 0.6 - 0.3;
            pts[3 * i + 2] = 1 + rng.NextDouble();
        }
        var px = cam.Project(pts);
        var rays = cam.Unproject(px);
        for (int i = 0; i < 50; i++)
        {
            var p = new Vec3(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]).Normalized();
            var r = new Vec3(rays[3 * i], rays[3 * i + 1], rays[3 * i + 2]);
            Assert.That(r.Length, Is.EqualTo(1).Within(1e-9), "unit rays");
            Assert.That(p.Dot(r), Is.EqualTo(1).Within(1e-9), $"ray {i}");
        }
    }

    [Test]
    public void ProjectIntoATooSmallBufferIsBufferTooSmall()
    {
        using var cam = CameraModel.Create(CameraDescription.Defaults());
        var e = Assert.Throws<BufferTooSmallException>(() => cam.Project([0.0, 0, 1, 0, 0, 2], new double[3]))!;
        Assert.That(e.Message, Does.Contain("4"));
        Assert.Throws<ArgumentException>(() => cam.Project([0.0, 0]));
    }

    [Test]
    public void LoadingWhatWasNotWrittenByUsAlsoWorks()
    {
        // A hand-written mrcal model, as mrcal's tools write them.
        using var tmp = new TestSupport.TempDir();
        File.WriteAllText(tmp.File("hand.cameramodel"), """
            # generated by hand
            {
                'lensmodel':  'LENSMODEL_OPENCV4',
                # fx fy cx cy k1 k2 p1 p2
                'intrinsics': [ 800, 810, 319.5, 239.5, -0.1, 0.02, 0.001, -0.002 ],
                'extrinsics': [ 0, 0, 0, 0, 0, 0 ],
                'imagersize': [ 640, 480 ],
            }
            """);
        using var cam = CameraModel.Load(tmp.File("hand.cameramodel"));
        var d = cam.Describe();
        Assert.That(d.LensModel, Is.EqualTo("LENSMODEL_OPENCV4"));
        Assert.That(d.Intrinsics, Is.EqualTo(new[] { 800, 810, 319.5, 239.5, -0.1, 0.02, 0.001, -0.002 }));
        Assert.That((d.Width, d.Height), Is.EqualTo((640, 480)));
    }
}
