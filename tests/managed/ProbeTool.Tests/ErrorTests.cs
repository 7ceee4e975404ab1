using System.Text.Json;
using System.Text.Json.Nodes;
using ProbeTool.Interop;

namespace ProbeTool.Tests;

public class ErrorTests
{
    [Test]
    public void NegativeWidthIsATypedArgumentErrorWithTheNativeMessage()
    {
        var e = Assert.Throws<ProbeToolArgumentException>(() => NativeImage.Create(-1, 10, 3, PixelType.U8))!;
        Assert.That(e.Status, Is.EqualTo(ProbeToolStatus.InvalidArgument));
        Assert.That(e.NativeMessage, Is.Not.Empty);
        Assert.That(e.Message, Does.Contain(e.NativeMessage));
        Assert.That(e.NativeMessage, Does.Contain("width"));
        Assert.That(e, Is.InstanceOf<ProbeToolException>());
    }

    [Test]
    public void FailedCallLeavesTheOutputHandleNull()
    {
        var status = NativeMethods.pt_image_create(-1, 10, 3, PtPixelType.U8, out var handle);
        Assert.That(status, Is.EqualTo(PtStatus.InvalidArgument));
        Assert.That(handle.IsInvalid, Is.True);
        handle.Dispose();
    }

    [Test]
    public void LastErrorIsThreadLocal()
    {
        Assert.Throws<ProbeToolArgumentException>(() => NativeImage.Create(0, 10, 3, PixelType.U8));
        string? other = null;
        var t = new Thread(() => other = NativeMethods.LastError());
        t.Start();
        t.Join();
        Assert.That(other, Is.EqualTo(""));
    }

    [Test]
    public void MissingCameraModelIsAnIOErrorNamingTheFile()
    {
        using var tmp = new TestSupport.TempDir();
        string path = tmp.File("no_such_camera.cameramodel");
        var e = Assert.Throws<ProbeToolIOException>(() => CameraModel.Load(path))!;
        Assert.That(e.Message, Does.Contain("no_such_camera.cameramodel"));
        Assert.That(e.Message, Does.Contain(e.NativeMessage));
    }

    [Test]
    public void MissingImageIsAnIOErrorNamingTheFile()
    {
        using var tmp = new TestSupport.TempDir();
        var e = Assert.Throws<ProbeToolIOException>(() => NativeImage.Load(tmp.File("absent_frame.png")))!;
        Assert.That(e.Message, Does.Contain("absent_frame.png"));
    }

    [Test]
    public void RigWithAWrongFieldIsAFormatErrorNamingTheField()
    {
        using var tmp = new TestSupport.TempDir();
        string path = tmp.File("rig.json");
        Rig.Defaults().Save(path);

        // Replace the first numeric field, wherever the file puts it and whatever it calls it, with a string.
        var json = JsonNode.Parse(File.ReadAllText(path))!;
        var (parent, field) = FirstNumericField(json);
        parent[field] = "not a number";
        File.WriteAllText(path, json.ToJsonString());

        var e = Assert.Throws<ProbeToolFormatException>(() => Rig.Load(path))!;
        Assert.That(e.Message, Does.Contain(field));
        Assert.That(e.Message, Does.Contain(e.NativeMessage));
    }

    [Test]
    public void RigWithAMissingFieldIsAFormatErrorNamingTheField()
    {
        using var tmp = new TestSupport.TempDir();
        string path = tmp.File("rig.json");
        Rig.Defaults().Save(path);
        var json = JsonNode.Parse(File.ReadAllText(path))!;
        var (parent, field) = FirstNumericField(json);
        parent.Remove(field);
        File.WriteAllText(path, json.ToJsonString());

        var e = Assert.Throws<ProbeToolFormatException>(() => Rig.Load(path))!;
        Assert.That(e.Message, Does.Contain(field));
    }

    /// <summary>The first object member holding a number, depth first (rig.json nests: marker.size_m, ...).</summary>
    private static (JsonObject parent, string field) FirstNumericField(JsonNode node)
    {
        if (node is JsonObject o)
        {
            foreach (var (key, value) in o)
            {
                if (value is JsonValue v && v.GetValueKind() == JsonValueKind.Number)
                    return (o, key);
                if (value is JsonObject)
                {
                    try { return FirstNumericField(value); } catch (InvalidOperationException) { }
                }
            }
        }
        throw new InvalidOperationException("no numeric field in the rig file");
    }

    [Test]
    public void RigThatIsNotJsonIsAFormatError()
    {
        using var tmp = new TestSupport.TempDir();
        string path = tmp.File("broken_rig.json");
        File.WriteAllText(path, "{ \"marker_family\": ");
        var e = Assert.Throws<ProbeToolFormatException>(() => Rig.Load(path))!;
        Assert.That(e.Message, Does.Contain("broken_rig.json"));
    }

    [Test]
    public void TooSmallBufferSaysTheSizeNeeded()
    {
        using var img = NativeImage.Create(4, 3, 3, PixelType.U8);
        var e = Assert.Throws<BufferTooSmallException>(() => img.ReadBytes(new byte[10]))!;
        Assert.That(e.Message, Does.Contain("36"));
    }

    [Test]
    public void WrongWriteSizeIsAnArgumentError()
    {
        using var img = NativeImage.Create(4, 3, 1, PixelType.F32);
        Assert.Throws<ProbeToolArgumentException>(() => img.WriteFloats(new float[11]));
        Assert.Throws<InvalidOperationException>(() => NativeImage.Create(2, 2, 1, PixelType.U8).ReadFloats());
    }

    [Test]
    public void SavingNaNIsAnErrorNamingThePixel()
    {
        using var tmp = new TestSupport.TempDir();
        using var img = NativeImage.Create(4, 3, 3, PixelType.F32);
        var values = new float[36];
        values[3 * (2 * 4 + 1) + 1] = float.NaN; // pixel (x=1, y=2), green
        img.WriteFloats(values);
        var e = Assert.Throws(Is.InstanceOf<ProbeToolException>(), () => img.Save(tmp.File("nan.exr")))!;
        Assert.That(((ProbeToolException)e).Status, Is.Not.EqualTo(ProbeToolStatus.Internal));
        Assert.That(e.Message, Does.Contain("1").And.Contain("2"));
    }

    [Test]
    public void SavingFloatsAsPngIsAnArgumentError()
    {
        using var tmp = new TestSupport.TempDir();
        using var img = NativeImage.Create(4, 3, 3, PixelType.F32);
        Assert.Throws(Is.InstanceOf<ProbeToolException>(), () => img.Save(tmp.File("float.png")));
    }

    [Test]
    public void UnknownLensModelIsAnArgumentErrorNamingIt()
    {
        var desc = CameraDescription.Defaults() with { LensModel = "LENSMODEL_BOGUS" };
        var e = Assert.Throws<ProbeToolArgumentException>(() => CameraModel.Create(desc))!;
        Assert.That(e.Message, Does.Contain("LENSMODEL_BOGUS"));
    }

    [Test]
    public void LookAtWithEyeOnTargetIsAnArgumentError()
    {
        Assert.Throws<ProbeToolArgumentException>(() => Pose.LookAt(new Vec3(1, 2, 3), new Vec3(1, 2, 3), new Vec3(0, 0, 1)));
    }

    [Test]
    public void MissingHdriIsAnIOErrorNamingTheFile()
    {
        using var cam = CameraModel.Create(CameraDescription.FromFov(64, 48, 60));
        var e = Assert.Throws<ProbeToolIOException>(() => Studio.Create(new StudioOptions { HdriPath = "/nonexistent/missing_world.exr" }, cam))!;
        Assert.That(e.Message, Does.Contain("missing_world.exr"));
    }
}
