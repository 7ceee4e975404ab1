using ProbeTool.Interop;

namespace ProbeTool.Tests;

public class HandleTests
{
    [Test]
    public void DisposingTwiceIsSafe()
    {
        var img = NativeImage.Create(8, 8, 3, PixelType.U8);
        img.Dispose();
        Assert.DoesNotThrow(img.Dispose);
        Assert.That(img.IsDisposed, Is.True);

        var cam = CameraModel.Create(CameraDescription.Defaults());
        cam.Dispose();
        Assert.DoesNotThrow(cam.Dispose);
    }

    [Test]
    public void RawHandleReleasesOnceAndDestroyAcceptsNull()
    {
        Status.Check(NativeMethods.pt_image_create(2, 2, 1, PtPixelType.U8, out var h));
        Assert.That(h.IsInvalid, Is.False);
        h.Dispose();
        Assert.DoesNotThrow(h.Dispose);
        Assert.That(h.IsClosed, Is.True);
        Assert.DoesNotThrow(() => NativeMethods.pt_image_destroy(0));
        Assert.DoesNotThrow(() => NativeMethods.pt_camera_destroy(0));
        Assert.DoesNotThrow(() => NativeMethods.pt_studio_destroy(0));
    }

    [Test]
    public void UsingADisposedImageThrowsObjectDisposed()
    {
        var img = NativeImage.Create(8, 8, 3, PixelType.U8);
        img.Dispose();
        Assert.Throws<ObjectDisposedException>(() => img.ReadBytes());
        Assert.Throws<ObjectDisposedException>(() => img.WriteBytes(new byte[192]));
        Assert.Throws<ObjectDisposedException>(() => img.Save("/tmp/never.png"));
    }

    [Test]
    public void UsingADisposedCameraThrowsObjectDisposed()
    {
        var cam = CameraModel.Create(CameraDescription.Defaults());
        cam.Dispose();
        Assert.Throws<ObjectDisposedException>(() => cam.Describe());
        Assert.Throws<ObjectDisposedException>(() => cam.Project([0.0, 0, 1]));
        Assert.Throws<ObjectDisposedException>(() => Studio.Create(new StudioOptions(), cam));
    }

    [Test]
    public void PassingADisposedImageToAnotherCallThrowsObjectDisposed()
    {
        var env = NativeImage.Create(16, 8, 3, PixelType.F32);
        env.Dispose();
        Assert.Throws<ObjectDisposedException>(() => SphericalHarmonics.Project(env));
    }
}
