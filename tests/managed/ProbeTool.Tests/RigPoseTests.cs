namespace ProbeTool.Tests;

public class RigPoseTests
{
    [Test]
    public void SavedAndLoadedRigIsEqual()
    {
        using var tmp = new TestSupport.TempDir();
        var rig = Rig.Defaults() with
        {
            MarkerFamily = "tag25h9",
            MarkerId = 17,
            MarkerSizeM = 0.123456789012345,
            SphereCenterM = new Vec3(0.1 / 3, -0.2 / 7, 0.05 + 1e-13),
            SphereRadiusM = 0.0254 * 1.5,
            SphereReflectance = new Rgb(0.61, 0.62, 0.6300000001),
        };
        rig.Save(tmp.File("rig.json"));
        var back = Rig.Load(tmp.File("rig.json"));
        Assert.That(back, Is.EqualTo(rig));
    }

    [Test]
    public void TooLongFamilyIsRejectedBeforeTheNativeCall()
    {
        var rig = Rig.Defaults() with { MarkerFamily = new string('x', 40) };
        Assert.Throws<ArgumentException>(() => rig.Save("/tmp/never.json"));
    }

    [Test]
    public void LookAtPutsTheTargetOnTheOpticalAxis()
    {
        var eye = new Vec3(0.4, -0.3, 0.35);
        var target = new Vec3(0.06, 0, 0.02);
        var pose = Pose.LookAt(eye, target, new Vec3(0, 0, 1));

        var r = pose.Rotation;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
            {
                double dot = r[3 * i] * r[3 * j] + r[3 * i + 1] * r[3 * j + 1] + r[3 * i + 2] * r[3 * j + 2];
                Assert.That(dot, Is.EqualTo(i == j ? 1 : 0).Within(1e-12), "R orthonormal");
            }
        double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) + r[2] * (r[3] * r[7] - r[4] * r[6]);
        Assert.That(det, Is.EqualTo(1).Within(1e-12), "a rotation, not a reflection");

        var tc = pose.Transform(target);
        Assert.That(tc.X, Is.EqualTo(0).Within(1e-12));
        Assert.That(tc.Y, Is.EqualTo(0).Within(1e-12));
        Assert.That(tc.Z, Is.EqualTo((target - eye).Length).Within(1e-12));

        var c = pose.CameraCenter;
        Assert.That((c - eye).Length, Is.EqualTo(0).Within(1e-12));

        // Image-up is -y in the camera frame: world +z must point to -y (up in the image).
        var upInCamera = pose.Transform(target + new Vec3(0, 0, 0.01)) - tc;
        Assert.That(upInCamera.Y, Is.LessThan(0));
        Assert.That(upInCamera.X, Is.EqualTo(0).Within(1e-12), "no roll");
    }

    [Test]
    public void PoseInverseComposesToIdentity()
    {
        var pose = Pose.LookAt(new Vec3(1, 2, 3), new Vec3(0, 0, 0), new Vec3(0, 0, 1));
        var x = new Vec3(0.3, -0.1, 0.7);
        var back = pose.Inverse().Transform(pose.Transform(x));
        Assert.That((back - x).Length, Is.LessThan(1e-12));
        Assert.That(pose, Is.EqualTo(new Pose((double[])pose.Rotation.Clone(), (double[])pose.Translation.Clone())));
    }
}
