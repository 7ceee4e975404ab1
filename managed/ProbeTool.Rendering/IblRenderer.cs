using System.Numerics;
using Silk.NET.OpenGL;

namespace ProbeTool.Rendering;

/// <summary>
/// Renders virtual objects lit by image-based lighting over the camera frame, offscreen, into a
/// framebuffer of the camera's size. Frames: marker frame M (world, metres, +z up out of the tag)
/// and OpenCV camera frame (+x right, +y down, +z forward); see DESIGN.md.
/// All methods must be called on the thread where <see cref="GlContext"/> was made current.
/// </summary>
public sealed unsafe class IblRenderer : IDisposable
{
    private readonly GlContext context;
    private readonly GL gl;
    private readonly ShaderProgram objectProgram;
    private readonly ShaderProgram backgroundProgram;
    private readonly uint emptyVao; // core profile needs a VAO bound even for attribute-less draws
    private readonly uint envTexture;
    private readonly uint backgroundTexture;
    private bool hasBackground;
    private readonly float[] sh = new float[27];

    private double fx, fy, cx, cy, near, far;
    private readonly double[] rotation = [1, 0, 0, 0, 1, 0, 0, 0, 1];
    private readonly double[] translation = [0, 0, 1];

    private RenderTarget? ldrTarget, hdrTarget;
    private readonly List<SceneObject> objects = new();
    private readonly Dictionary<Mesh, GpuMesh> meshes = new(ReferenceEqualityComparer.Instance);
    private bool disposed;

    private const int EnvUnit = 0, DecalUnit = 1, BackgroundUnit = 2;

    /// <summary>Render width in pixels (set by the constructor or <see cref="SetCamera"/>).</summary>
    public int Width { get; private set; }
    /// <summary>Render height in pixels (set by the constructor or <see cref="SetCamera"/>).</summary>
    public int Height { get; private set; }

    /// <summary>Film applied to the virtual objects in <see cref="RenderRgb"/> (not to the background).</summary>
    public Film Film { get; set; } = Film.Srgb(1f);

    /// <summary>
    /// Creates the renderer's GL resources on <paramref name="context"/>. Until told otherwise the
    /// camera has fx = fy = width, the principal point at the image centre, near 0.01 m, far 100 m,
    /// and sees the marker origin 1 m ahead (R = I, t = (0,0,1)); the environment and SH are black.
    /// </summary>
    /// <param name="context">The GL context; it must outlive the renderer.</param>
    /// <param name="width">Render width in pixels.</param>
    /// <param name="height">Render height in pixels.</param>
    public IblRenderer(GlContext context, int width, int height)
    {
        this.context = context;
        context.MakeCurrent();
        gl = context.Gl;
        SetCamera(width, width, (width - 1) / 2.0, (height - 1) / 2.0, width, height, 0.01, 100);

        objectProgram = new ShaderProgram(gl, "object", Shaders.ObjectVertex, Shaders.ObjectFragment);
        try
        {
            backgroundProgram = new ShaderProgram(gl, "background", Shaders.BackgroundVertex, Shaders.BackgroundFragment);
        }
        catch { objectProgram.Dispose(); throw; }

        gl.UseProgram(objectProgram.Handle);
        gl.Uniform1(objectProgram.Loc("uEnv"), EnvUnit);
        gl.Uniform1(objectProgram.Loc("uDecal"), DecalUnit);
        gl.UseProgram(backgroundProgram.Handle);
        gl.Uniform1(backgroundProgram.Loc("uBackground"), BackgroundUnit);
        gl.UseProgram(0);

        emptyVao = gl.GenVertexArray();
        envTexture = gl.GenTexture();
        backgroundTexture = gl.GenTexture();
        SetEnvironment(new float[6], 2, 1);
        CheckError("creating the renderer");
    }

    /// <summary>
    /// Sets the camera frame drawn behind the objects, stretched to the render size (shown
    /// unchanged when its size equals the render size).
    /// </summary>
    /// <param name="rgb">width * height * 3 bytes, 8-bit RGB as filmed; row 0 = top row of the image.</param>
    /// <param name="width">Image width in pixels.</param>
    /// <param name="height">Image height in pixels.</param>
    public void SetBackground(byte[] rgb, int width, int height)
    {
        ArgumentOutOfRangeException.ThrowIfLessThan(width, 1);
        ArgumentOutOfRangeException.ThrowIfLessThan(height, 1);
        if (rgb.Length != width * height * 3)
            throw new ArgumentException($"background needs {width * height * 3} bytes, got {rgb.Length}");
        Begin();
        gl.BindTexture(TextureTarget.Texture2D, backgroundTexture);
        gl.PixelStore(PixelStoreParameter.UnpackAlignment, 1); // RGB8 rows need not be 4-aligned
        fixed (byte* p = rgb)
            gl.TexImage2D(TextureTarget.Texture2D, 0, InternalFormat.Rgb8, (uint)width, (uint)height, 0,
                PixelFormat.Rgb, PixelType.UnsignedByte, p);
        SetSampling(TextureMinFilter.Linear, GLEnum.ClampToEdge, GLEnum.ClampToEdge);
        hasBackground = true;
        CheckError("uploading the background");
    }

    /// <summary>Removes the background; objects are then drawn over black.</summary>
    public void ClearBackground() => hasBackground = false;

    /// <summary>
    /// Sets the world environment seen by mirror surfaces: an equirectangular map in M of linear
    /// radiance. Row v, column u hold direction d = (sin t cos p, sin t sin p, cos t) with
    /// t = pi (v + 0.5) / height and p = 2 pi (u + 0.5) / width (row 0 = zenith +z, p from +x to +y).
    /// Negative and non-finite values (compression artefacts) are uploaded as 0.
    /// Stored as RGB32F, bilinear with mip maps, repeating in azimuth, clamped at the poles.
    /// </summary>
    /// <param name="rgb">width * height * 3 floats, linear radiance (any consistent unit).</param>
    /// <param name="width">Map width in texels; must be 2 * height.</param>
    /// <param name="height">Map height in texels.</param>
    public void SetEnvironment(float[] rgb, int width, int height)
    {
        ArgumentOutOfRangeException.ThrowIfLessThan(height, 1);
        if (width != 2 * height) throw new ArgumentException($"equirect map must be 2:1, got {width}x{height}");
        if (rgb.Length != width * height * 3)
            throw new ArgumentException($"environment needs {width * height * 3} floats, got {rgb.Length}");
        var clean = new float[rgb.Length];
        for (int i = 0; i < rgb.Length; i++)
            clean[i] = float.IsFinite(rgb[i]) && rgb[i] > 0 ? rgb[i] : 0f;
        Begin();
        gl.BindTexture(TextureTarget.Texture2D, envTexture);
        gl.PixelStore(PixelStoreParameter.UnpackAlignment, 4);
        fixed (float* p = clean)
            gl.TexImage2D(TextureTarget.Texture2D, 0, InternalFormat.Rgb32f, (uint)width, (uint)height, 0,
                PixelFormat.Rgb, PixelType.Float, p);
        SetSampling(TextureMinFilter.LinearMipmapLinear, GLEnum.Repeat, GLEnum.ClampToEdge);
        gl.GenerateMipmap(TextureTarget.Texture2D);
        CheckError("uploading the environment");
    }

    /// <summary>
    /// Sets the diffuse lighting: real SH coefficients (bands 0..2) of the environment's radiance
    /// in M, as 9 RGB triples in the order (l,m) = (0,0)(1,-1)(1,0)(1,1)(2,-2)(2,-1)(2,0)(2,1)(2,2),
    /// basis Y00 = 0.282095, Y1-1 = 0.488603 y, Y10 = 0.488603 z, Y11 = 0.488603 x,
    /// Y2-2 = 1.092548 xy, Y2-1 = 1.092548 yz, Y20 = 0.315392 (3z^2 - 1), Y21 = 1.092548 xz,
    /// Y22 = 0.546274 (x^2 - y^2). Irradiance E(n) = sum_l A_l sum_m L_lm Y_lm(n) with
    /// A0 = pi, A1 = 2pi/3, A2 = pi/4 (clamped at 0). A constant radiance 1 has L00 = 2 sqrt(pi).
    /// </summary>
    /// <param name="sh9rgb">27 floats: L00.r, L00.g, L00.b, L1-1.r, ...</param>
    public void SetIrradianceSH(float[] sh9rgb)
    {
        if (sh9rgb.Length != 27) throw new ArgumentException($"SH9 RGB needs 27 floats, got {sh9rgb.Length}");
        sh9rgb.CopyTo(sh, 0);
    }

    /// <summary>
    /// Sets the pinhole intrinsics (OpenCV convention, no distortion: u = fx x/z + cx,
    /// v = fy y/z + cy in camera coordinates, pixel centres at integer coordinates, v down) and
    /// the render size. Resizes the framebuffers if the size changes.
    /// </summary>
    /// <param name="fx">Focal length in pixels along x.</param>
    /// <param name="fy">Focal length in pixels along y.</param>
    /// <param name="cx">Principal point x in pixels.</param>
    /// <param name="cy">Principal point y in pixels.</param>
    /// <param name="width">Image width in pixels.</param>
    /// <param name="height">Image height in pixels.</param>
    /// <param name="near">Near clip distance along the optical axis, metres (&gt; 0).</param>
    /// <param name="far">Far clip distance along the optical axis, metres (&gt; near).</param>
    public void SetCamera(double fx, double fy, double cx, double cy, int width, int height, double near, double far)
    {
        if (!(fx > 0) || !(fy > 0)) throw new ArgumentOutOfRangeException(nameof(fx), "focal lengths must be > 0");
        if (!(near > 0) || !(far > near)) throw new ArgumentOutOfRangeException(nameof(near), "need 0 < near < far");
        ArgumentOutOfRangeException.ThrowIfLessThan(width, 1);
        ArgumentOutOfRangeException.ThrowIfLessThan(height, 1);
        (this.fx, this.fy, this.cx, this.cy, this.near, this.far) = (fx, fy, cx, cy, near, far);
        if (width != Width || height != Height)
        {
            ldrTarget?.Dispose(); ldrTarget = null;
            hdrTarget?.Dispose(); hdrTarget = null;
            (Width, Height) = (width, height);
        }
    }

    /// <summary>
    /// Sets the camera pose T_cm (marker to camera): x_c = R x_m + t, with x_c in the OpenCV
    /// camera frame and x_m in the marker frame M.
    /// </summary>
    /// <param name="rotationRowMajor9">R as 9 doubles, row-major; must be a rotation.</param>
    /// <param name="translation3">t in metres: the marker origin in camera coordinates.</param>
    public void SetPose(double[] rotationRowMajor9, double[] translation3)
    {
        if (rotationRowMajor9.Length != 9) throw new ArgumentException("R needs 9 values");
        if (translation3.Length != 3) throw new ArgumentException("t needs 3 values");
        rotationRowMajor9.CopyTo(rotation, 0);
        translation3.CopyTo(translation, 0);
    }

    /// <summary>
    /// Adds a virtual object. <paramref name="modelToMarker"/> follows System.Numerics' row-vector
    /// convention: p_m = Vector3.Transform(p_model, modelToMarker), metres. The mesh is uploaded
    /// once and shared by every object that uses the same <see cref="Mesh"/> instance.
    /// </summary>
    public void AddObject(Mesh mesh, Matrix4x4 modelToMarker, Material material)
    {
        if (!Matrix4x4.Invert(modelToMarker, out Matrix4x4 inverse))
            throw new ArgumentException("modelToMarker is not invertible");
        material.Decal?.Validate();
        Begin();
        if (!meshes.TryGetValue(mesh, out GpuMesh? gpu))
            meshes[mesh] = gpu = new GpuMesh(gl, mesh);
        uint decal = material.Decal is { } d ? UploadDecal(d) : 0;
        // Normals go through the inverse transpose; in column-vector form that is inverse itself.
        float[] normalMatrix =
        [
            inverse.M11, inverse.M21, inverse.M31,
            inverse.M12, inverse.M22, inverse.M32,
            inverse.M13, inverse.M23, inverse.M33,
        ];
        objects.Add(new SceneObject(gpu, modelToMarker, normalMatrix, material, decal));
        CheckError("adding an object");
    }

    /// <summary>Removes all objects and frees their meshes and decals on the GPU.</summary>
    public void ClearObjects()
    {
        Begin();
        foreach (var o in objects)
            if (o.DecalTexture != 0) gl.DeleteTexture(o.DecalTexture);
        foreach (var m in meshes.Values) m.Dispose();
        objects.Clear();
        meshes.Clear();
    }

    /// <summary>
    /// Renders the background and the filmed objects (depth-tested) and reads back 8-bit RGB,
    /// Width * Height * 3 bytes, row 0 = top row (same layout as the background).
    /// </summary>
    public byte[] RenderRgb()
    {
        Begin();
        ldrTarget ??= new RenderTarget(gl, Width, Height, InternalFormat.Rgba8);
        Draw(ldrTarget, applyFilm: true, drawBackground: hasBackground);
        var rows = new byte[Width * Height * 3];
        gl.PixelStore(PixelStoreParameter.PackAlignment, 1);
        fixed (byte* p = rows)
            gl.ReadPixels(0, 0, (uint)Width, (uint)Height, PixelFormat.Rgb, PixelType.UnsignedByte, p);
        CheckError("rendering RGB");
        return FlipRows(rows, Width * 3, Height);
    }

    /// <summary>
    /// Renders the objects only, without film, into an RGBA32F target and reads it back:
    /// Width * Height * 4 floats, row 0 = top; RGB = linear radiance leaving the surface
    /// (environment units), A = 1 where an object covers the pixel centre, 0 elsewhere.
    /// </summary>
    public float[] RenderLinear()
    {
        Begin();
        hdrTarget ??= new RenderTarget(gl, Width, Height, InternalFormat.Rgba32f);
        Draw(hdrTarget, applyFilm: false, drawBackground: false);
        var rows = new float[Width * Height * 4];
        gl.PixelStore(PixelStoreParameter.PackAlignment, 4);
        fixed (float* p = rows)
            gl.ReadPixels(0, 0, (uint)Width, (uint)Height, PixelFormat.Rgba, PixelType.Float, p);
        CheckError("rendering linear radiance");
        return FlipRows(rows, Width * 4, Height);
    }

    /// <summary>
    /// Copies the last <see cref="RenderRgb"/> frame to the context's window, scaled to its
    /// framebuffer, and swaps buffers (for visible, interactive windows).
    /// </summary>
    public void PresentToWindow()
    {
        Begin();
        if (ldrTarget is null) return;
        var (w, h) = context.FramebufferSize;
        gl.BindFramebuffer(FramebufferTarget.ReadFramebuffer, ldrTarget.Fbo);
        gl.BindFramebuffer(FramebufferTarget.DrawFramebuffer, 0);
        gl.BlitFramebuffer(0, 0, Width, Height, 0, 0, w, h, ClearBufferMask.ColorBufferBit, BlitFramebufferFilter.Linear);
        gl.BindFramebuffer(FramebufferTarget.Framebuffer, 0);
        context.SwapBuffers();
    }

    private void Draw(RenderTarget target, bool applyFilm, bool drawBackground)
    {
        gl.BindFramebuffer(FramebufferTarget.Framebuffer, target.Fbo);
        gl.Viewport(0, 0, (uint)Width, (uint)Height);
        gl.ClearColor(0, 0, 0, applyFilm ? 1 : 0);
        gl.Clear(ClearBufferMask.ColorBufferBit | ClearBufferMask.DepthBufferBit);
        gl.Disable(EnableCap.Blend);
        gl.Disable(EnableCap.CullFace); // our projection flips y, and meshes may be open

        if (drawBackground)
        {
            gl.Disable(EnableCap.DepthTest);
            gl.UseProgram(backgroundProgram.Handle);
            gl.Uniform2(backgroundProgram.Loc("uViewport"), (float)Width, Height);
            gl.ActiveTexture(TextureUnit.Texture0 + BackgroundUnit);
            gl.BindTexture(TextureTarget.Texture2D, backgroundTexture);
            gl.BindVertexArray(emptyVao);
            gl.DrawArrays(PrimitiveType.Triangles, 0, 3);
        }

        gl.Enable(EnableCap.DepthTest);
        gl.DepthFunc(DepthFunction.Less);
        var p = objectProgram;
        gl.UseProgram(p.Handle);
        float[] viewProj = ViewProjection();
        fixed (float* m = viewProj) gl.UniformMatrix4(p.Loc("uViewProj"), 1, false, m);
        gl.Uniform3(p.Loc("uCameraPosM"), CameraPositionInMarker());
        fixed (float* s = sh) gl.Uniform3(p.Loc("uSh"), 9, s);
        gl.Uniform1(p.Loc("uApplyFilm"), applyFilm ? 1 : 0);
        gl.Uniform1(p.Loc("uExposure"), Film.Exposure);
        gl.Uniform1(p.Loc("uResponse"), (int)Film.Response);
        gl.Uniform1(p.Loc("uInvGamma"), Film.Gamma > 0 ? 1f / Film.Gamma : 1f);
        gl.ActiveTexture(TextureUnit.Texture0 + EnvUnit);
        gl.BindTexture(TextureTarget.Texture2D, envTexture);

        foreach (var o in objects)
        {
            Matrix4x4 model = o.Model;
            // A System.Numerics matrix in memory order is the column-major column-vector matrix GL wants.
            gl.UniformMatrix4(p.Loc("uModel"), 1, false, &model.M11);
            fixed (float* n = o.NormalMatrix) gl.UniformMatrix3(p.Loc("uNormalMatrix"), 1, false, n);
            gl.Uniform1(p.Loc("uMode"), (int)o.Material.Mode);
            gl.Uniform3(p.Loc("uAlbedo"), o.Material.Albedo);
            gl.Uniform3(p.Loc("uReflectance"), o.Material.Reflectance);
            gl.Uniform1(p.Loc("uHasDecal"), o.DecalTexture != 0 ? 1 : 0);
            gl.ActiveTexture(TextureUnit.Texture0 + DecalUnit);
            gl.BindTexture(TextureTarget.Texture2D, o.DecalTexture);
            gl.BindVertexArray(o.Mesh.Vao);
            gl.DrawElements(PrimitiveType.Triangles, (uint)o.Mesh.IndexCount, DrawElementsType.UnsignedInt, null);
        }
        gl.BindVertexArray(0);
        gl.UseProgram(0);
        gl.ReadBuffer(ReadBufferMode.ColorAttachment0);
    }

    /// <summary>
    /// M -> clip, column-major. The projection acts on OpenCV camera coordinates directly with
    /// w_clip = z_c, so NDC x = 2 (u + 0.5) / W - 1 and NDC y = 1 - 2 (v + 0.5) / H for the
    /// OpenCV pixel (u, v): OpenCV's pixel centre (i, j) is GL's window point (i + 0.5, H - j - 0.5),
    /// and the top image row ends up at the top of the framebuffer.
    /// </summary>
    private float[] ViewProjection()
    {
        double w = Width, h = Height;
        var proj = new double[4, 4];
        proj[0, 0] = 2 * fx / w; proj[0, 2] = 2 * (cx + 0.5) / w - 1;
        proj[1, 1] = -2 * fy / h; proj[1, 2] = 1 - 2 * (cy + 0.5) / h;
        proj[2, 2] = (far + near) / (far - near); proj[2, 3] = -2 * far * near / (far - near); // z_c = near -> -1, far -> +1
        proj[3, 2] = 1;
        var view = new double[4, 4];
        for (int r = 0; r < 3; r++)
        {
            for (int c = 0; c < 3; c++) view[r, c] = rotation[3 * r + c];
            view[r, 3] = translation[r];
        }
        view[3, 3] = 1;
        var result = new float[16];
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++)
            {
                double sum = 0;
                for (int k = 0; k < 4; k++) sum += proj[r, k] * view[k, c];
                result[4 * c + r] = (float)sum;
            }
        return result;
    }

    /// <summary>Camera centre in M: c = -R^T t.</summary>
    private Vector3 CameraPositionInMarker()
    {
        var c = new double[3];
        for (int i = 0; i < 3; i++)
            c[i] = -(rotation[i] * translation[0] + rotation[3 + i] * translation[1] + rotation[6 + i] * translation[2]);
        return new Vector3((float)c[0], (float)c[1], (float)c[2]);
    }

    private uint UploadDecal(Decal d)
    {
        uint tex = gl.GenTexture();
        gl.BindTexture(TextureTarget.Texture2D, tex);
        gl.PixelStore(PixelStoreParameter.UnpackAlignment, 1);
        // Rows go up top-first, so texture t = 0 is the image's top; flip to OBJ's v-up convention.
        byte[] bottomUp = FlipRows(d.Rgb, d.Width * 3, d.Height);
        fixed (byte* p = bottomUp)
            gl.TexImage2D(TextureTarget.Texture2D, 0, d.IsSrgb ? InternalFormat.Srgb8 : InternalFormat.Rgb8,
                (uint)d.Width, (uint)d.Height, 0, PixelFormat.Rgb, PixelType.UnsignedByte, p);
        SetSampling(TextureMinFilter.LinearMipmapLinear, GLEnum.Repeat, GLEnum.Repeat);
        gl.GenerateMipmap(TextureTarget.Texture2D);
        return tex;
    }

    private void SetSampling(TextureMinFilter min, GLEnum wrapS, GLEnum wrapT)
    {
        gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureMinFilter, (int)min);
        gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureMagFilter, (int)TextureMagFilter.Linear);
        gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureWrapS, (int)wrapS);
        gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureWrapT, (int)wrapT);
    }

    private static T[] FlipRows<T>(T[] data, int rowLength, int rows)
    {
        var flipped = new T[data.Length];
        for (int r = 0; r < rows; r++)
            Array.Copy(data, r * rowLength, flipped, (rows - 1 - r) * rowLength, rowLength);
        return flipped;
    }

    private void Begin()
    {
        ObjectDisposedException.ThrowIf(disposed, this);
        context.MakeCurrent();
    }

    private void CheckError(string what)
    {
        GLEnum error = gl.GetError();
        if (error != GLEnum.NoError) throw new RenderingException($"OpenGL error {error} while {what}");
    }

    /// <summary>Frees every GL resource of the renderer. Call before disposing the context.</summary>
    public void Dispose()
    {
        if (disposed) return;
        if (context.IsAlive)
        {
            ClearObjects();
            ldrTarget?.Dispose();
            hdrTarget?.Dispose();
            objectProgram.Dispose();
            backgroundProgram.Dispose();
            gl.DeleteVertexArray(emptyVao);
            gl.DeleteTexture(envTexture);
            gl.DeleteTexture(backgroundTexture);
        }
        disposed = true;
    }

    private sealed record SceneObject(GpuMesh Mesh, Matrix4x4 Model, float[] NormalMatrix, Material Material, uint DecalTexture);

    /// <summary>Interleaved position, normal, uv (8 floats per vertex) plus a 32-bit index buffer.</summary>
    private sealed class GpuMesh : IDisposable
    {
        private readonly GL gl;
        public uint Vao { get; }
        private readonly uint vbo, ebo;
        public int IndexCount { get; }

        public GpuMesh(GL gl, Mesh mesh)
        {
            this.gl = gl;
            int n = mesh.Positions.Count;
            var vertices = new float[n * 8];
            for (int i = 0; i < n; i++)
            {
                Vector3 p = mesh.Positions[i], q = mesh.Normals[i];
                Vector2 t = mesh.Uvs[i];
                vertices[8 * i + 0] = p.X; vertices[8 * i + 1] = p.Y; vertices[8 * i + 2] = p.Z;
                vertices[8 * i + 3] = q.X; vertices[8 * i + 4] = q.Y; vertices[8 * i + 5] = q.Z;
                vertices[8 * i + 6] = t.X; vertices[8 * i + 7] = t.Y;
            }
            uint[] indices = mesh.Indices.Select(i => (uint)i).ToArray();
            IndexCount = indices.Length;

            Vao = gl.GenVertexArray();
            gl.BindVertexArray(Vao);
            vbo = gl.GenBuffer();
            gl.BindBuffer(BufferTargetARB.ArrayBuffer, vbo);
            fixed (float* v = vertices)
                gl.BufferData(BufferTargetARB.ArrayBuffer, (nuint)(vertices.Length * sizeof(float)), v, BufferUsageARB.StaticDraw);
            ebo = gl.GenBuffer();
            gl.BindBuffer(BufferTargetARB.ElementArrayBuffer, ebo);
            fixed (uint* e = indices)
                gl.BufferData(BufferTargetARB.ElementArrayBuffer, (nuint)(indices.Length * sizeof(uint)), e, BufferUsageARB.StaticDraw);
            const uint stride = 8 * sizeof(float);
            gl.VertexAttribPointer(0, 3, VertexAttribPointerType.Float, false, stride, (void*)0);
            gl.VertexAttribPointer(1, 3, VertexAttribPointerType.Float, false, stride, (void*)(3 * sizeof(float)));
            gl.VertexAttribPointer(2, 2, VertexAttribPointerType.Float, false, stride, (void*)(6 * sizeof(float)));
            gl.EnableVertexAttribArray(0);
            gl.EnableVertexAttribArray(1);
            gl.EnableVertexAttribArray(2);
            gl.BindVertexArray(0);
        }

        public void Dispose()
        {
            gl.DeleteVertexArray(Vao);
            gl.DeleteBuffer(vbo);
            gl.DeleteBuffer(ebo);
        }
    }

    /// <summary>An FBO with one colour texture and a 24-bit depth renderbuffer.</summary>
    private sealed class RenderTarget : IDisposable
    {
        private readonly GL gl;
        public uint Fbo { get; }
        private readonly uint color, depth;

        public RenderTarget(GL gl, int width, int height, InternalFormat colorFormat)
        {
            this.gl = gl;
            color = gl.GenTexture();
            gl.BindTexture(TextureTarget.Texture2D, color);
            bool isFloat = colorFormat == InternalFormat.Rgba32f;
            gl.TexImage2D(TextureTarget.Texture2D, 0, colorFormat, (uint)width, (uint)height, 0,
                PixelFormat.Rgba, isFloat ? PixelType.Float : PixelType.UnsignedByte, null);
            gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureMinFilter, (int)TextureMinFilter.Nearest);
            gl.TexParameter(TextureTarget.Texture2D, TextureParameterName.TextureMagFilter, (int)TextureMagFilter.Nearest);
            depth = gl.GenRenderbuffer();
            gl.BindRenderbuffer(RenderbufferTarget.Renderbuffer, depth);
            gl.RenderbufferStorage(RenderbufferTarget.Renderbuffer, InternalFormat.DepthComponent24, (uint)width, (uint)height);
            Fbo = gl.GenFramebuffer();
            gl.BindFramebuffer(FramebufferTarget.Framebuffer, Fbo);
            gl.FramebufferTexture2D(FramebufferTarget.Framebuffer, FramebufferAttachment.ColorAttachment0, TextureTarget.Texture2D, color, 0);
            gl.FramebufferRenderbuffer(FramebufferTarget.Framebuffer, FramebufferAttachment.DepthAttachment, RenderbufferTarget.Renderbuffer, depth);
            GLEnum status = gl.CheckFramebufferStatus(FramebufferTarget.Framebuffer);
            if (status != GLEnum.FramebufferComplete)
            {
                Dispose();
                throw new RenderingException($"Framebuffer {width}x{height} {colorFormat} incomplete: {status}");
            }
        }

        public void Dispose()
        {
            gl.DeleteFramebuffer(Fbo);
            gl.DeleteTexture(color);
            gl.DeleteRenderbuffer(depth);
        }
    }
}
