using Silk.NET.OpenGL;

namespace ProbeTool.Rendering.Tests;

using PixelType = Silk.NET.OpenGL.PixelType;

/// <summary>The render-thread upload of probe snapshots into host-owned textures.</summary>
[TestFixture]
public class ProbeUploaderTests
{
    [Test]
    public unsafe void UploadsTheNewestSnapshotOnceIntoTheHostsTextures()
    {
        using var context = new GlContext();
        GL gl = context.Gl;
        ProbeSnapshot? latest = null;
        var uploader = new ProbeUploader(() => latest);
        uint env = gl.GenTexture(), conf = gl.GenTexture();
        Assert.That(uploader.UploadTo(gl, env, conf), Is.False, "nothing to upload yet");

        const int h = 8, w = 16;
        var map = Enumerable.Range(0, w * h * 3).Select(i => i * 0.5f).ToArray();
        var confidence = Enumerable.Range(0, w * h).Select(i => i / (float)(w * h)).ToArray();
        latest = new ProbeSnapshot
        {
            Sequence = 1, Result = new ProbeResult(), HasMap = true, Environment = map, EnvWidth = w, EnvHeight = h, Confidence = confidence,
        };
        Assert.That(uploader.UploadTo(gl, env, conf), Is.True);
        Assert.That(uploader.UploadTo(gl, env, conf), Is.False, "the same snapshot is not uploaded twice");

        var back = new float[w * h * 3];
        gl.BindTexture(TextureTarget.Texture2D, env);
        fixed (float* p = back) gl.GetTexImage(TextureTarget.Texture2D, 0, PixelFormat.Rgb, PixelType.Float, p);
        Assert.That(back, Is.EqualTo(map), "RGB32F holds the floats exactly");
        var backConf = new float[w * h];
        gl.BindTexture(TextureTarget.Texture2D, conf);
        fixed (float* p = backConf) gl.GetTexImage(TextureTarget.Texture2D, 0, PixelFormat.Red, PixelType.Float, p);
        Assert.That(backConf, Is.EqualTo(confidence));
        Assert.That(uploader.Current!.Sequence, Is.EqualTo(1));

        // The textures are the host's: still valid after the uploader is gone.
        Assert.That(gl.IsTexture(env), Is.True);
        gl.DeleteTexture(env);
        gl.DeleteTexture(conf);
    }
}
