using Silk.NET.OpenGL;

namespace ProbeTool.Rendering;

using PixelType = Silk.NET.OpenGL.PixelType;

/// <summary>
/// The render-thread half of the embedding API, in the style of a Unity native plugin's render event:
/// each frame the host calls <see cref="UploadTo"/> on its GL thread, and the newest snapshot of a
/// <see cref="LightProbe"/> (if it changed) goes into GL textures that the host created and owns.
/// </summary>
public sealed class ProbeUploader
{
    private readonly Func<ProbeSnapshot?> latest;
    private long uploaded;

    /// <summary>Uploads from <paramref name="probe"/>'s <see cref="LightProbe.Latest"/>.</summary>
    public ProbeUploader(LightProbe probe) : this(() => probe.Latest) => ArgumentNullException.ThrowIfNull(probe);

    /// <summary>Uploads whatever <paramref name="latest"/> returns (a host that keeps its own snapshots).</summary>
    public ProbeUploader(Func<ProbeSnapshot?> latest) => this.latest = latest ?? throw new ArgumentNullException(nameof(latest));

    /// <summary>The snapshot last uploaded (its SH and lights go to the host's uniforms), or null.</summary>
    public ProbeSnapshot? Current { get; private set; }

    /// <summary>
    /// If a snapshot newer than the last uploaded one exists, uploads its environment map into
    /// <paramref name="envTexture"/> (GL_TEXTURE_2D, RGB32F, mip-mapped, wrapping in azimuth) and, if
    /// <paramref name="confidenceTexture"/> is not 0 and the snapshot has one, its confidence (R32F);
    /// returns true. Else does nothing and returns false. Call on the thread where <paramref name="gl"/>'s
    /// context is current; the textures stay the host's (never deleted here). Leaves texture unit 0's
    /// 2D binding changed.
    /// </summary>
    public unsafe bool UploadTo(GL gl, uint envTexture, uint confidenceTexture = 0)
    {
        var snapshot = latest();
        if (snapshot is null || !snapshot.HasMap || snapshot.Sequence <= uploaded) return false;
        gl.ActiveTexture(TextureUnit.Texture0);
        gl.BindTexture(TextureTarget.Texture2D, envTexture);
        gl.PixelStore(PixelStoreParameter.UnpackAlignment, 4);
        fixed (float* p = snapshot.Environment.Span)
            gl.TexImage2D(TextureTarget.Texture2D, 0, InternalFormat.Rgb32f, (uint)snapshot.EnvWidth, (uint)snapshot.EnvHeight, 0,
                PixelFormat.Rgb, PixelType.Float, p);
        gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureMinFilter, (int)TextureMinFilter.LinearMipmapLinear);
        gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureMagFilter, (int)TextureMagFilter.Linear);
        gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureWrapS, (int)GLEnum.Repeat);
        gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureWrapT, (int)GLEnum.ClampToEdge);
        gl.GenerateMipmap(TextureTarget.Texture2D);
        if (confidenceTexture != 0 && !snapshot.Confidence.IsEmpty)
        {
            gl.BindTexture(TextureTarget.Texture2D, confidenceTexture);
            fixed (float* p = snapshot.Confidence.Span)
                gl.TexImage2D(TextureTarget.Texture2D, 0, InternalFormat.R32f, (uint)snapshot.EnvWidth, (uint)snapshot.EnvHeight, 0,
                    PixelFormat.Red, PixelType.Float, p);
            gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureMinFilter, (int)TextureMinFilter.Linear);
            gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureMagFilter, (int)TextureMagFilter.Linear);
        }
        GLEnum error = gl.GetError();
        if (error != GLEnum.NoError) throw new RenderingException($"OpenGL error {error} while uploading probe snapshot {snapshot.Sequence}");
        uploaded = snapshot.Sequence;
        Current = snapshot;
        return true;
    }

    /// <summary>For this library's own renderer: sets the environment, the native GGX chain, the native SH irradiance
    /// map (the SH9 where the snapshot has none) and the lights of <paramref name="renderer"/> from the newest snapshot
    /// if it changed; returns true if it did. Nothing is computed here: the snapshot's maps go up as they are.</summary>
    public bool ApplyTo(IblRenderer renderer)
    {
        var snapshot = latest();
        if (snapshot is null || !snapshot.HasMap || snapshot.Sequence <= uploaded) return false;
        renderer.SetEnvironment(snapshot.Environment.ToArray(), snapshot.EnvWidth, snapshot.EnvHeight);
        if (!snapshot.Sh9.IsEmpty) renderer.SetIrradianceSH(snapshot.Sh9.ToArray().Select(v => (float)v).ToArray());
        renderer.SetIrradianceMap(snapshot.Irradiance);
        renderer.SetSpecularChain(snapshot.GgxLevels.Take(IblRenderer.MaxGgxLevels).ToList());
        renderer.SetLights(snapshot.Lights.Take(8));
        uploaded = snapshot.Sequence;
        Current = snapshot;
        return true;
    }
}
