using System.Numerics;
using Silk.NET.OpenGL;

namespace ProbeTool.Rendering;

using PixelType = Silk.NET.OpenGL.PixelType;

/// <summary>
/// Renders virtual objects lit by image-based lighting over the camera frame, offscreen, into a
/// framebuffer of the camera's size. Frames: marker frame M (world, metres, +z up out of the tag)
/// and OpenCV camera frame (+x right, +y down, +z forward); see docs/conventions.md.
/// All methods must be called on the thread where <see cref="GlContext"/> was made current.
/// </summary>
public sealed unsafe class IblRenderer : IDisposable
{
    private readonly GlContext context;
    private readonly GL gl;
    private readonly ShaderProgram objectProgram;
    private readonly ShaderProgram backgroundProgram;
    private readonly ShaderProgram groundProgram;
    private readonly ShaderProgram depthProgram;
    private readonly uint emptyVao; // core profile needs a VAO bound even for attribute-less draws
    private readonly uint envTexture;
    private readonly uint backgroundTexture;
    private readonly uint sphereMirrorTexture, sphereDiffuseTexture, dfgTexture, overlayTexture;
    private int overlayWidth, overlayHeight;
    private readonly uint compareSampler, depthSampler; // one shadow texture, read both ways
    private uint shadowTexture, shadowFbo;
    private int shadowLayers, shadowSize;
    private bool hasBackground;
    private readonly float[] sh = new float[27];
    private int envWidth = 2, envLevels;
    private readonly List<ProbeTool.Light> lights = new();
    private readonly float[] disk = MakeDisk(Shaders.DiskTaps);

    private double fx, fy, cx, cy, near, far;
    private readonly double[] rotation = [1, 0, 0, 0, 1, 0, 0, 0, 1];
    private readonly double[] translation = [0, 0, 1];

    private RenderTarget? ldrTarget, hdrTarget;
    private readonly List<SceneObject> objects = new();
    private readonly Dictionary<Mesh, GpuMesh> meshes = new(ReferenceEqualityComparer.Instance);
    private bool disposed;

    private const int EnvUnit = 0, DecalUnit = 1, BackgroundUnit = 2, ShadowCmpUnit = 3, ShadowDepthUnit = 4,
                      SphereMirrorUnit = 5, SphereDiffuseUnit = 6, DfgUnit = 7, GgxUnit0 = 8, IrradianceUnit = 14;

    /// <summary>Most GGX levels <see cref="SetSpecularChain"/> takes (texture units 8..13).</summary>
    public const int MaxGgxLevels = 6;
    private readonly uint[] ggxTextures = new uint[MaxGgxLevels];
    private readonly float[] ggxRoughness = new float[MaxGgxLevels];
    private int ggxCount;
    private readonly uint irradianceTexture;
    private bool hasIrradianceMap;

    /// <summary>
    /// When true, the GGX material samples a mip of the world map whose texel spans the lobe (the stand-in used
    /// before the native chain), even with a chain set; kept only to compare the two.
    /// </summary>
    public bool UseMipStandIn { get; set; }

    /// <summary>Render width in pixels (set by the constructor or <see cref="SetCamera"/>).</summary>
    public int Width { get; private set; }
    /// <summary>Render height in pixels (set by the constructor or <see cref="SetCamera"/>).</summary>
    public int Height { get; private set; }

    /// <summary>
    /// The real camera's film: applied to the virtual objects in <see cref="RenderRgb"/>, and inverted on the
    /// background to composite the shadows in linear space (the exposure cancels there).
    /// </summary>
    public Film Film { get; set; } = Film.Srgb(1f);

    /// <summary>Shadow method, how many lights get a map, map size.</summary>
    public ShadowSettings Shadows { get; set; } = new();

    /// <summary>The real table (z = 0 in M) that receives the objects' shadows by differential compositing.</summary>
    public GroundPlane Ground { get; set; } = new();

    /// <summary>Image-based (default), the paper's sphere maps, or plain Blinn-Phong.</summary>
    public LightingModel Lighting { get; set; } = LightingModel.ImageBased;

    /// <summary>When true, each render waits for the GPU after every pass and records <see cref="LastTimings"/>.</summary>
    public bool MeasurePasses { get; set; }

    /// <summary>Per-pass wall times of the last render, when <see cref="MeasurePasses"/> is on.</summary>
    public PassTimings LastTimings { get; private set; }

    /// <summary>The lights set by <see cref="SetLights"/>.</summary>
    public IReadOnlyList<ProbeTool.Light> Lights => lights;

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

        var built = new List<ShaderProgram>();
        try
        {
            built.Add(objectProgram = new ShaderProgram(gl, "object", Shaders.ObjectVertex, Shaders.ObjectFragment));
            built.Add(backgroundProgram = new ShaderProgram(gl, "background", Shaders.FullScreenVertex, Shaders.BackgroundFragment));
            built.Add(groundProgram = new ShaderProgram(gl, "ground", Shaders.FullScreenVertex, Shaders.GroundFragment));
            built.Add(depthProgram = new ShaderProgram(gl, "depth", Shaders.DepthVertex, Shaders.DepthFragment));
        }
        catch { foreach (var b in built) b.Dispose(); throw; }

        gl.UseProgram(objectProgram.Handle);
        gl.Uniform1(objectProgram.Loc("uEnv"), EnvUnit);
        gl.Uniform1(objectProgram.Loc("uDecal"), DecalUnit);
        gl.Uniform1(objectProgram.Loc("uSphereMirror"), SphereMirrorUnit);
        gl.Uniform1(objectProgram.Loc("uSphereDiffuse"), SphereDiffuseUnit);
        gl.Uniform1(objectProgram.Loc("uDfg"), DfgUnit);
        for (int i = 0; i < MaxGgxLevels; i++) gl.Uniform1(objectProgram.Loc($"uGgx{i}"), GgxUnit0 + i);
        foreach (var p in new[] { objectProgram, groundProgram })
        {
            gl.UseProgram(p.Handle);
            gl.Uniform1(p.Loc("uShadowCmp"), ShadowCmpUnit);
            gl.Uniform1(p.Loc("uShadowDepth"), ShadowDepthUnit);
            gl.Uniform1(p.Loc("uIrradianceMap"), IrradianceUnit);
            fixed (float* d = disk) gl.Uniform2(p.Loc("uDisk"), (uint)Shaders.DiskTaps, d);
        }
        gl.UseProgram(backgroundProgram.Handle);
        gl.Uniform1(backgroundProgram.Loc("uBackground"), BackgroundUnit);
        gl.UseProgram(groundProgram.Handle);
        gl.Uniform1(groundProgram.Loc("uBackground"), BackgroundUnit);
        gl.UseProgram(0);

        emptyVao = gl.GenVertexArray();
        envTexture = gl.GenTexture();
        backgroundTexture = gl.GenTexture();
        sphereMirrorTexture = gl.GenTexture();
        sphereDiffuseTexture = gl.GenTexture();
        overlayTexture = gl.GenTexture();
        dfgTexture = gl.GenTexture();
        irradianceTexture = gl.GenTexture();
        for (int i = 0; i < MaxGgxLevels; i++) ggxTextures[i] = gl.GenTexture();
        gl.BindTexture(TextureTarget.Texture2D, dfgTexture);
        fixed (float* p = Dfg.Table)
            gl.TexImage2D(TextureTarget.Texture2D, 0, InternalFormat.RG32f, Dfg.Size, Dfg.Size, 0, PixelFormat.RG, PixelType.Float, p);
        SetSampling(TextureMinFilter.Linear, GLEnum.ClampToEdge, GLEnum.ClampToEdge);
        compareSampler = gl.GenSampler();
        gl.SamplerParameter(compareSampler, SamplerParameterI.MinFilter, (int)TextureMinFilter.Linear);
        gl.SamplerParameter(compareSampler, SamplerParameterI.MagFilter, (int)TextureMagFilter.Linear);
        gl.SamplerParameter(compareSampler, SamplerParameterI.CompareMode, (int)GLEnum.CompareRefToTexture);
        gl.SamplerParameter(compareSampler, SamplerParameterI.CompareFunc, (int)GLEnum.Lequal);
        depthSampler = gl.GenSampler();
        gl.SamplerParameter(depthSampler, SamplerParameterI.MinFilter, (int)TextureMinFilter.Nearest);
        gl.SamplerParameter(depthSampler, SamplerParameterI.MagFilter, (int)TextureMagFilter.Nearest);
        foreach (uint smp in new[] { compareSampler, depthSampler })
        {
            gl.SamplerParameter(smp, SamplerParameterI.WrapS, (int)GLEnum.ClampToEdge);
            gl.SamplerParameter(smp, SamplerParameterI.WrapT, (int)GLEnum.ClampToEdge);
        }
        SetEnvironment(new float[6], 2, 1);
        float[] black = new float[3];
        SetSphereMaps(black, black, 1);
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

    /// <summary>
    /// Sets an image drawn over the top-left corner of <see cref="RenderRgb"/>'s frame at its own size in pixels
    /// (for interactive views: the environment map, its confidence, the lights). Null removes it.
    /// </summary>
    /// <param name="rgb">width * height * 3 bytes, row 0 = top, or null.</param>
    /// <param name="width">Overlay width in pixels.</param>
    /// <param name="height">Overlay height in pixels.</param>
    public void SetOverlay(byte[]? rgb, int width = 0, int height = 0)
    {
        if (rgb is null) { overlayWidth = overlayHeight = 0; return; }
        ArgumentOutOfRangeException.ThrowIfLessThan(width, 1);
        ArgumentOutOfRangeException.ThrowIfLessThan(height, 1);
        if (rgb.Length != width * height * 3) throw new ArgumentException($"overlay needs {width * height * 3} bytes, got {rgb.Length}");
        Begin();
        gl.BindTexture(TextureTarget.Texture2D, overlayTexture);
        gl.PixelStore(PixelStoreParameter.UnpackAlignment, 1);
        fixed (byte* p = rgb)
            gl.TexImage2D(TextureTarget.Texture2D, 0, InternalFormat.Rgb8, (uint)width, (uint)height, 0, PixelFormat.Rgb, PixelType.UnsignedByte, p);
        SetSampling(TextureMinFilter.Nearest, GLEnum.ClampToEdge, GLEnum.ClampToEdge);
        (overlayWidth, overlayHeight) = (width, height);
        CheckError("uploading the overlay");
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
        envWidth = width;
        envLevels = (int)Math.Floor(Math.Log2(width));
        CheckError("uploading the environment");
    }

    /// <summary>
    /// Sets the lights that cast shadows (up to 8; the first <see cref="ShadowSettings.MaxLights"/> get a
    /// shadow map). They must be part of the environment and SH already (as extracted lights are): a
    /// shadow removes the occluded light's share of the irradiance; it adds no light.
    /// </summary>
    public void SetLights(IEnumerable<ProbeTool.Light> newLights)
    {
        var list = newLights.ToList();
        if (list.Count > Shaders.MaxLights) throw new ArgumentException($"at most {Shaders.MaxLights} lights, got {list.Count}");
        foreach (var l in list)
        {
            if (!(l.Direction.Length > 0) || !double.IsFinite(l.Direction.Length)) throw new ArgumentException("light direction must be a finite non-zero vector");
            if (!(l.AngularRadiusDeg >= 0 && l.AngularRadiusDeg < 45)) throw new ArgumentException($"angular radius {l.AngularRadiusDeg} deg must be in [0, 45)");
        }
        lights.Clear();
        lights.AddRange(list);
    }

    /// <summary>
    /// Sets the paper's view-space sphere maps, used by <see cref="LightingModel.SphereMap"/>: square RGB float
    /// images of a mirror ball as the camera sees it (orthographic, OpenCV camera axes, row 0 = top).
    /// <paramref name="mirror"/> holds radiance (looked up with the reflected eye vector), <paramref name="diffuse"/>
    /// holds irradiance / pi (looked up with the view-space normal). See <see cref="SphereMaps"/>.
    /// </summary>
    public void SetSphereMaps(float[] mirror, float[] diffuse, int size)
    {
        ArgumentOutOfRangeException.ThrowIfLessThan(size, 1);
        if (mirror.Length != size * size * 3 || diffuse.Length != size * size * 3)
            throw new ArgumentException($"sphere maps need {size * size * 3} floats each");
        Begin();
        foreach (var (tex, data) in new[] { (sphereMirrorTexture, mirror), (sphereDiffuseTexture, diffuse) })
        {
            gl.BindTexture(TextureTarget.Texture2D, tex);
            gl.PixelStore(PixelStoreParameter.UnpackAlignment, 4);
            fixed (float* p = data)
                gl.TexImage2D(TextureTarget.Texture2D, 0, InternalFormat.Rgb32f, (uint)size, (uint)size, 0,
                    PixelFormat.Rgb, PixelType.Float, p);
            SetSampling(TextureMinFilter.Linear, GLEnum.ClampToEdge, GLEnum.ClampToEdge);
        }
        CheckError("uploading the sphere maps");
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
    /// Sets the specular term of <see cref="MaterialMode.Ggx"/>: the native GGX split-sum prefiltered chain of the
    /// same environment (a <see cref="ProbeSnapshot.GgxLevels"/>, or <see cref="Prefilter.Ggx"/>), levels by increasing
    /// roughness, each an equirect map at its own resolution (bilinear, repeating in azimuth). A roughness between
    /// levels blends the two; below the first, the mirror lookup and the first. An empty list: the mip stand-in.
    /// </summary>
    public void SetSpecularChain(IReadOnlyList<PrefilteredLevel> levels)
    {
        ArgumentNullException.ThrowIfNull(levels);
        if (levels.Count > MaxGgxLevels) throw new ArgumentException($"at most {MaxGgxLevels} GGX levels, got {levels.Count}");
        for (int i = 0; i < levels.Count; i++)
        {
            if (!(levels[i].Roughness > (i == 0 ? 0 : levels[i - 1].Roughness)))
                throw new ArgumentException("GGX levels must be in increasing roughness above 0");
            UploadEquirect(ggxTextures[i], levels[i].Map, $"GGX level {i}");
            ggxRoughness[i] = (float)levels[i].Roughness;
        }
        ggxCount = levels.Count;
        CheckError("uploading the GGX chain");
    }

    /// <summary>
    /// Sets the diffuse irradiance E(n) as an equirect map in M (a <see cref="ProbeSnapshot.Irradiance"/>: the native
    /// irradiance of the probe's SH), looked up at the normal; it replaces <see cref="SetIrradianceSH"/> until
    /// null is passed.
    /// </summary>
    public void SetIrradianceMap(EquirectMap? map)
    {
        hasIrradianceMap = map is not null;
        if (map is not null) UploadEquirect(irradianceTexture, map, "irradiance map");
        CheckError("uploading the irradiance map");
    }

    private void UploadEquirect(uint texture, EquirectMap map, string what)
    {
        if (map.Width != 2 * map.Height || map.Rgb.Length != map.Width * map.Height * 3)
            throw new ArgumentException($"{what}: must be a 2:1 RGB map, got {map.Width}x{map.Height} with {map.Rgb.Length} floats");
        Begin();
        gl.BindTexture(TextureTarget.Texture2D, texture);
        gl.PixelStore(PixelStoreParameter.UnpackAlignment, 4);
        fixed (float* p = map.Rgb.Span)
            gl.TexImage2D(TextureTarget.Texture2D, 0, InternalFormat.Rgb32f, (uint)map.Width, (uint)map.Height, 0,
                PixelFormat.Rgb, PixelType.Float, p);
        SetSampling(TextureMinFilter.Linear, GLEnum.Repeat, GLEnum.ClampToEdge);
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
        long t0 = Stamp();
        gl.PixelStore(PixelStoreParameter.PackAlignment, 1);
        fixed (byte* p = rows)
            gl.ReadPixels(0, 0, (uint)Width, (uint)Height, PixelFormat.Rgb, PixelType.UnsignedByte, p);
        if (MeasurePasses) LastTimings = LastTimings with { ReadbackMs = Ms(t0, Stamp()) };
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
    /// Renders the ground's shadow ratio (shadowed / unshadowed irradiance of the z = 0 plane, the factor
    /// that differential compositing applies to the camera pixels) without the objects in front:
    /// Width * Height floats, row 0 = top; -1 where the pixel's ray misses the ground square.
    /// </summary>
    public float[] RenderGroundRatio()
    {
        Begin();
        hdrTarget ??= new RenderTarget(gl, Width, Height, InternalFormat.Rgba32f);
        RenderShadowMaps();
        gl.BindFramebuffer(FramebufferTarget.Framebuffer, hdrTarget.Fbo);
        gl.Viewport(0, 0, (uint)Width, (uint)Height);
        gl.ClearColor(-1, -1, -1, -1);
        gl.Clear(ClearBufferMask.ColorBufferBit | ClearBufferMask.DepthBufferBit);
        DrawGround(ratioOnly: true);
        var rgba = new float[Width * Height * 4];
        gl.PixelStore(PixelStoreParameter.PackAlignment, 4);
        fixed (float* p = rgba)
            gl.ReadPixels(0, 0, (uint)Width, (uint)Height, PixelFormat.Rgba, PixelType.Float, p);
        CheckError("rendering the ground ratio");
        var flipped = FlipRows(rgba, Width * 4, Height);
        var ratio = new float[Width * Height];
        for (int i = 0; i < ratio.Length; i++) ratio[i] = flipped[4 * i];
        return ratio;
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
        long t0 = Stamp();
        RenderShadowMaps();
        long t1 = Stamp();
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
            gl.Uniform2(backgroundProgram.Loc("uOrigin"), 0f, 0f);
            gl.ActiveTexture(TextureUnit.Texture0 + BackgroundUnit);
            gl.BindTexture(TextureTarget.Texture2D, backgroundTexture);
            gl.BindVertexArray(emptyVao);
            gl.DrawArrays(PrimitiveType.Triangles, 0, 3);
        }
        long t2 = Stamp();
        // Differential compositing: only where the table receives a shadow can the ratio differ from 1.
        if (drawBackground && Ground.Enabled && (ActiveShadowCount > 0 || (Ground.SkyOcclusion && objects.Count > 0))) DrawGround(ratioOnly: false);
        long t3 = Stamp();

        gl.Enable(EnableCap.DepthTest);
        gl.DepthFunc(DepthFunction.Less);
        var p = objectProgram;
        gl.UseProgram(p.Handle);
        float[] viewProj = ViewProjection();
        fixed (float* m = viewProj) gl.UniformMatrix4(p.Loc("uViewProj"), 1, false, m);
        gl.Uniform3(p.Loc("uCameraPosM"), CameraPositionInMarker());
        SetCommonUniforms(p);
        gl.Uniform1(p.Loc("uApplyFilm"), applyFilm ? 1 : 0);
        gl.Uniform1(p.Loc("uExposure"), Film.Exposure);
        gl.Uniform1(p.Loc("uLighting"), (int)Lighting);
        gl.Uniform1(p.Loc("uEnvLevels"), (float)envLevels);
        gl.Uniform1(p.Loc("uEnvWidth"), (float)envWidth);
        float[] mToCam = [.. rotation.Select(v => (float)v)]; // row-major R read as column-major = R^T... transpose below
        float[] rColumnMajor = [mToCam[0], mToCam[3], mToCam[6], mToCam[1], mToCam[4], mToCam[7], mToCam[2], mToCam[5], mToCam[8]];
        fixed (float* r = rColumnMajor) gl.UniformMatrix3(p.Loc("uMToCam"), 1, false, r);
        gl.ActiveTexture(TextureUnit.Texture0 + EnvUnit);
        gl.BindTexture(TextureTarget.Texture2D, envTexture);
        gl.ActiveTexture(TextureUnit.Texture0 + SphereMirrorUnit);
        gl.BindTexture(TextureTarget.Texture2D, sphereMirrorTexture);
        gl.ActiveTexture(TextureUnit.Texture0 + SphereDiffuseUnit);
        gl.BindTexture(TextureTarget.Texture2D, sphereDiffuseTexture);
        gl.ActiveTexture(TextureUnit.Texture0 + DfgUnit);
        gl.BindTexture(TextureTarget.Texture2D, dfgTexture);

        foreach (var o in objects)
        {
            Matrix4x4 model = o.Model;
            // A System.Numerics matrix in memory order is the column-major column-vector matrix GL wants.
            gl.UniformMatrix4(p.Loc("uModel"), 1, false, &model.M11);
            fixed (float* n = o.NormalMatrix) gl.UniformMatrix3(p.Loc("uNormalMatrix"), 1, false, n);
            var mat = o.Material;
            gl.Uniform1(p.Loc("uMode"), (int)mat.Mode);
            gl.Uniform3(p.Loc("uAlbedo"), mat.Albedo);
            gl.Uniform3(p.Loc("uReflectance"), mat.Reflectance);
            gl.Uniform1(p.Loc("uShininess"), Math.Max(mat.Shininess, 1f));
            gl.Uniform1(p.Loc("uRoughness"), Math.Clamp(mat.Roughness, 0f, 1f));
            gl.Uniform1(p.Loc("uMetallic"), Math.Clamp(mat.Metallic, 0f, 1f));
            gl.Uniform1(p.Loc("uHasDecal"), o.DecalTexture != 0 ? 1 : 0);
            gl.Uniform1(p.Loc("uDecalBlend"), mat.Decal is { Blend: DecalBlend.Mix } ? 1 : 0);
            gl.ActiveTexture(TextureUnit.Texture0 + DecalUnit);
            gl.BindTexture(TextureTarget.Texture2D, o.DecalTexture);
            gl.BindVertexArray(o.Mesh.Vao);
            gl.DrawElements(PrimitiveType.Triangles, (uint)o.Mesh.IndexCount, DrawElementsType.UnsignedInt, null);
        }
        gl.BindVertexArray(0);
        gl.UseProgram(0);
        if (applyFilm && overlayWidth > 0)
        {
            // The background program over a sub-viewport at the top left shows the overlay texture 1:1.
            gl.Disable(EnableCap.DepthTest);
            int w = Math.Min(overlayWidth, Width), h = Math.Min(overlayHeight, Height);
            gl.Viewport(0, Height - h, (uint)w, (uint)h);
            gl.UseProgram(backgroundProgram.Handle);
            gl.Uniform2(backgroundProgram.Loc("uViewport"), (float)w, h);
            gl.Uniform2(backgroundProgram.Loc("uOrigin"), 0f, Height - h);
            gl.ActiveTexture(TextureUnit.Texture0 + BackgroundUnit);
            gl.BindTexture(TextureTarget.Texture2D, overlayTexture);
            gl.BindVertexArray(emptyVao);
            gl.DrawArrays(PrimitiveType.Triangles, 0, 3);
            gl.BindVertexArray(0);
            gl.UseProgram(0);
            gl.Viewport(0, 0, (uint)Width, (uint)Height);
        }
        gl.ReadBuffer(ReadBufferMode.ColorAttachment0);
        long t4 = Stamp();
        if (MeasurePasses)
            LastTimings = new PassTimings(Ms(t1, t2), Ms(t0, t1), Ms(t3, t4), Ms(t2, t3), 0);
    }

    private int ActiveShadowCount =>
        Shadows.Method == ShadowMethod.None || objects.Count == 0 ? 0 : Math.Min(Math.Clamp(Shadows.MaxLights, 0, Shaders.MaxLights), lights.Count);

    /// <summary>Lights, shadow maps and film response: what the object and ground programs share.</summary>
    private void SetCommonUniforms(ShaderProgram p)
    {
        gl.Uniform1(p.Loc("uHasIrradianceMap"), hasIrradianceMap ? 1 : 0);
        gl.ActiveTexture(TextureUnit.Texture0 + IrradianceUnit);
        gl.BindTexture(TextureTarget.Texture2D, irradianceTexture);
        gl.Uniform1(p.Loc("uGgxCount"), UseMipStandIn ? 0 : ggxCount);
        fixed (float* r = ggxRoughness) gl.Uniform1(p.Loc("uGgxRoughness"), (uint)MaxGgxLevels, r);
        for (int i = 0; i < MaxGgxLevels; i++)
        {
            gl.ActiveTexture(TextureUnit.Texture0 + GgxUnit0 + i);
            gl.BindTexture(TextureTarget.Texture2D, ggxTextures[i]);
        }
        fixed (float* s = sh) gl.Uniform3(p.Loc("uSh"), 9, s);
        int count = lights.Count, shadowed = ActiveShadowCount;
        var dir = new float[3 * Shaders.MaxLights];
        var irr = new float[3 * Shaders.MaxLights];
        var tan = new float[Shaders.MaxLights];
        var pcf = new float[Shaders.MaxLights];
        var span = new float[Shaders.MaxLights];
        var matrices = new float[16 * Shaders.MaxLights];
        var pos = new float[4 * Shaders.MaxLights];
        for (int i = 0; i < count; i++)
        {
            var l = lights[i];
            var d = Vector3.Normalize(new Vector3((float)l.Direction.X, (float)l.Direction.Y, (float)l.Direction.Z));
            (dir[3 * i], dir[3 * i + 1], dir[3 * i + 2]) = (d.X, d.Y, d.Z);
            if (PointLightPosition(l) is { } lp) (pos[4 * i], pos[4 * i + 1], pos[4 * i + 2], pos[4 * i + 3]) = (lp.X, lp.Y, lp.Z, PointLights.ReferenceDistanceSquared(l, lp, casterCenter));
            (irr[3 * i], irr[3 * i + 1], irr[3 * i + 2]) = ((float)l.Rgb.R, (float)l.Rgb.G, (float)l.Rgb.B);
            tan[i] = (float)Math.Tan(l.AngularRadiusDeg * Math.PI / 180);
            if (i < shadowed)
            {
                Array.Copy(LightMatrix(l), 0, matrices, 16 * i, 16);
                span[i] = 2 * casterRadius;
                // A fixed kernel: the penumbra of a blocker one caster radius above the receiver.
                pcf[i] = Math.Max(tan[i] / 2, 1f / shadowSize);
            }
        }
        gl.Uniform1(p.Loc("uLightCount"), count);
        gl.Uniform1(p.Loc("uShadowCount"), shadowed);
        gl.Uniform1(p.Loc("uShadowMethod"), shadowed > 0 ? (int)Shadows.Method : 0);
        gl.Uniform1(p.Loc("uTexel"), shadowSize > 0 ? 1f / shadowSize : 0f);
        fixed (float* x = dir) gl.Uniform3(p.Loc("uLightDir"), Shaders.MaxLights, x);
        fixed (float* x = pos) gl.Uniform4(p.Loc("uLightPos"), Shaders.MaxLights, x);
        fixed (float* x = irr) gl.Uniform3(p.Loc("uLightIrr"), Shaders.MaxLights, x);
        fixed (float* x = tan) gl.Uniform1(p.Loc("uLightTan"), Shaders.MaxLights, x);
        fixed (float* x = pcf) gl.Uniform1(p.Loc("uPcfRadius"), Shaders.MaxLights, x);
        fixed (float* x = span) gl.Uniform1(p.Loc("uLightSpan"), Shaders.MaxLights, x);
        fixed (float* x = matrices) gl.UniformMatrix4(p.Loc("uLightMatrix"), Shaders.MaxLights, false, x);
        gl.Uniform1(p.Loc("uResponse"), (int)Film.Response);
        gl.Uniform1(p.Loc("uInvGamma"), Film.Gamma > 0 ? 1f / Film.Gamma : 1f);
        gl.ActiveTexture(TextureUnit.Texture0 + ShadowCmpUnit);
        gl.BindTexture(TextureTarget.Texture2DArray, shadowTexture);
        gl.BindSampler(ShadowCmpUnit, compareSampler);
        gl.ActiveTexture(TextureUnit.Texture0 + ShadowDepthUnit);
        gl.BindTexture(TextureTarget.Texture2DArray, shadowTexture);
        gl.BindSampler(ShadowDepthUnit, depthSampler);
    }

    private Vector3 casterCenter;
    private float casterRadius = 1;

    /// <summary>
    /// A light's position when it is a point light (two spheres: <see cref="LightModel.Point"/>) outside the
    /// casters' bounding sphere; null for a directional light (or one among the casters).
    /// </summary>
    private Vector3? PointLightPosition(ProbeTool.Light l) => PointLights.Position(l, casterCenter, casterRadius);

    /// <summary>The light's clip space: perspective from a point light's position, else orthographic along its direction.</summary>
    private float[] LightMatrix(ProbeTool.Light l)
    {
        var d = Vector3.Normalize(new Vector3((float)l.Direction.X, (float)l.Direction.Y, (float)l.Direction.Z));
        return PointLightPosition(l) is { } p ? PointLightMatrix(p) : LightMatrix(d);
    }

    /// <summary>
    /// M -> a point light's perspective clip space, column-major: from its position p toward the casters'
    /// bounding sphere (centre c, radius R), whose cone fills [-1,1]^2; depth from |p - c| - R to a far plane
    /// well beyond the table (receivers past it clamp to 1 and compare as in the orthographic map).
    /// </summary>
    private float[] PointLightMatrix(Vector3 p)
    {
        Vector3 toC = casterCenter - p;
        float dist = toC.Length();
        Vector3 f = toC / dist;
        Vector3 helper = MathF.Abs(f.Z) < 0.9f ? Vector3.UnitZ : Vector3.UnitX;
        Vector3 x = Vector3.Normalize(Vector3.Cross(helper, f)), y = Vector3.Cross(f, x);
        float tanHalf = casterRadius / MathF.Sqrt(MathF.Max(dist * dist - casterRadius * casterRadius, 1e-12f));
        float near = MathF.Max(dist - casterRadius, 1e-3f), far = dist + casterRadius + 10 * dist;
        // View: x, y, f as rows about p; projection: x' = x / (z tan), y' = y / (z tan), OpenGL depth.
        float a = (far + near) / (far - near), b = -2 * far * near / (far - near);
        float[] rows =
        [
            x.X / tanHalf, x.Y / tanHalf, x.Z / tanHalf, -Vector3.Dot(x, p) / tanHalf,
            y.X / tanHalf, y.Y / tanHalf, y.Z / tanHalf, -Vector3.Dot(y, p) / tanHalf,
            a * f.X, a * f.Y, a * f.Z, -a * Vector3.Dot(f, p) + b,
            f.X, f.Y, f.Z, -Vector3.Dot(f, p),
        ];
        var colMajor = new float[16];
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) colMajor[4 * j + i] = rows[4 * i + j];
        return colMajor;
    }

    /// <summary>
    /// M -> the light's orthographic clip space, column-major: the casters' bounding sphere (centre c,
    /// radius R) fills [-1,1]^2, and depth runs from c + R d (z = -1, toward the light) to c - R d.
    /// </summary>
    private float[] LightMatrix(Vector3 d)
    {
        Vector3 helper = MathF.Abs(d.Z) < 0.9f ? Vector3.UnitZ : Vector3.UnitX;
        Vector3 x = Vector3.Normalize(Vector3.Cross(helper, d)), y = Vector3.Cross(d, x);
        float r = casterRadius;
        Vector3 c = casterCenter;
        float[] rows =
        [
            x.X / r, x.Y / r, x.Z / r, -Vector3.Dot(c, x) / r,
            y.X / r, y.Y / r, y.Z / r, -Vector3.Dot(c, y) / r,
            -d.X / r, -d.Y / r, -d.Z / r, Vector3.Dot(c, d) / r,
            0, 0, 0, 1,
        ];
        var colMajor = new float[16];
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) colMajor[4 * j + i] = rows[4 * i + j];
        return colMajor;
    }

    /// <summary>One depth map per shadowed light, of the objects only (the table casts nothing).</summary>
    private void RenderShadowMaps()
    {
        int count = ActiveShadowCount;
        int layers = Math.Max(1, Math.Min(Math.Clamp(Shadows.MaxLights, 1, Shaders.MaxLights), Shaders.MaxLights));
        int size = Math.Clamp(Shadows.MapSize, 16, 8192);
        if (shadowTexture == 0 || layers != shadowLayers || size != shadowSize)
        {
            if (shadowTexture != 0) { gl.DeleteTexture(shadowTexture); gl.DeleteFramebuffer(shadowFbo); }
            shadowTexture = gl.GenTexture();
            gl.BindTexture(TextureTarget.Texture2DArray, shadowTexture);
            // 24-bit fixed point: GL clamps the reference depth to [0,1], so receivers beyond the
            // casters' far side still compare correctly against the cleared 1.0.
            gl.TexImage3D(TextureTarget.Texture2DArray, 0, InternalFormat.DepthComponent24, (uint)size, (uint)size, (uint)layers, 0,
                PixelFormat.DepthComponent, PixelType.UnsignedInt, null);
            gl.TexParameter(TextureTarget.Texture2DArray, TextureParameterName.TextureMinFilter, (int)TextureMinFilter.Nearest);
            gl.TexParameter(TextureTarget.Texture2DArray, TextureParameterName.TextureMagFilter, (int)TextureMagFilter.Nearest);
            shadowFbo = gl.GenFramebuffer();
            (shadowLayers, shadowSize) = (layers, size);
        }
        // Bounding sphere of all casters (box of their spheres); point lights need it with shadows off too.
        if (objects.Count > 0)
        {
            Vector3 lo = new(float.MaxValue), hi = new(float.MinValue);
            foreach (var o in objects)
            {
                var (c, radius) = WorldSphere(o);
                Vector3 r = new(radius);
                lo = Vector3.Min(lo, c - r);
                hi = Vector3.Max(hi, c + r);
            }
            casterCenter = (lo + hi) / 2;
            casterRadius = MathF.Max((hi - lo).Length() / 2, 1e-4f);
        }
        if (count == 0) return;

        gl.BindFramebuffer(FramebufferTarget.Framebuffer, shadowFbo);
        gl.DrawBuffer(DrawBufferMode.None);
        gl.ReadBuffer(ReadBufferMode.None);
        gl.Viewport(0, 0, (uint)size, (uint)size);
        gl.Enable(EnableCap.DepthTest);
        gl.DepthFunc(DepthFunction.Less);
        gl.Disable(EnableCap.CullFace);
        gl.Enable(EnableCap.PolygonOffsetFill);
        gl.PolygonOffset(1.5f, 2f); // slope-scaled bias against acne
        gl.UseProgram(depthProgram.Handle);
        for (int i = 0; i < count; i++)
        {
            gl.FramebufferTextureLayer(FramebufferTarget.Framebuffer, FramebufferAttachment.DepthAttachment, shadowTexture, 0, i);
            gl.Clear(ClearBufferMask.DepthBufferBit);
            float[] m = LightMatrix(lights[i]);
            fixed (float* pm = m) gl.UniformMatrix4(depthProgram.Loc("uLightMatrix"), 1, false, pm);
            foreach (var o in objects)
            {
                Matrix4x4 model = o.Model;
                gl.UniformMatrix4(depthProgram.Loc("uModel"), 1, false, &model.M11);
                gl.BindVertexArray(o.Mesh.Vao);
                gl.DrawElements(PrimitiveType.Triangles, (uint)o.Mesh.IndexCount, DrawElementsType.UnsignedInt, null);
            }
        }
        gl.Disable(EnableCap.PolygonOffsetFill);
        gl.BindVertexArray(0);
        gl.DrawBuffer(DrawBufferMode.ColorAttachment0);
        gl.BindFramebuffer(FramebufferTarget.Framebuffer, 0);
        CheckError("rendering the shadow maps");
    }

    /// <summary>An object's bounding sphere in M (or, with <paramref name="volume"/>, its sphere of equal volume).</summary>
    private static (Vector3 Center, float Radius) WorldSphere(SceneObject o, bool volume = false)
    {
        Vector3 c = Vector3.Transform(volume ? o.Mesh.VolumeCenter : o.Mesh.Center, o.Model);
        float scale = MathF.Sqrt(MathF.Max(new Vector3(o.Model.M11, o.Model.M12, o.Model.M13).LengthSquared(),
            MathF.Max(new Vector3(o.Model.M21, o.Model.M22, o.Model.M23).LengthSquared(), new Vector3(o.Model.M31, o.Model.M32, o.Model.M33).LengthSquared())));
        return (c, (volume ? o.Mesh.VolumeRadius : o.Mesh.Radius) * scale);
    }

    /// <summary>Full-screen pass over the ground: composite (ratio x linearised background) or the ratio itself.</summary>
    private void DrawGround(bool ratioOnly)
    {
        gl.Disable(EnableCap.DepthTest);
        var p = groundProgram;
        gl.UseProgram(p.Handle);
        SetCommonUniforms(p);
        gl.Uniform2(p.Loc("uViewport"), (float)Width, Height);
        gl.Uniform4(p.Loc("uIntrinsics"), (float)fx, (float)fy, (float)cx, (float)cy);
        float[] rt = [.. rotation.Select(v => (float)v)]; // row-major R = column-major R^T
        fixed (float* r = rt) gl.UniformMatrix3(p.Loc("uCamToM"), 1, false, r);
        gl.Uniform3(p.Loc("uCameraPosM"), CameraPositionInMarker());
        gl.Uniform1(p.Loc("uHalfExtent"), Ground.HalfExtentM);
        gl.Uniform1(p.Loc("uRatioOnly"), ratioOnly ? 1 : 0);
        gl.Uniform1(p.Loc("uDirectOnly"), Lighting == LightingModel.BlinnPhong ? 1 : 0);
        var occluders = new float[4 * Shaders.MaxLights];
        int occluderCount = Ground.SkyOcclusion ? Math.Min(objects.Count, Shaders.MaxLights) : 0;
        for (int k = 0; k < occluderCount; k++)
        {
            var (c, r) = WorldSphere(objects[k], volume: true);
            (occluders[4 * k], occluders[4 * k + 1], occluders[4 * k + 2], occluders[4 * k + 3]) = (c.X, c.Y, c.Z, r);
        }
        gl.Uniform1(p.Loc("uOccluderCount"), occluderCount);
        fixed (float* o = occluders) gl.Uniform4(p.Loc("uOccluders"), (uint)Shaders.MaxLights, o);
        gl.ActiveTexture(TextureUnit.Texture0 + BackgroundUnit);
        gl.BindTexture(TextureTarget.Texture2D, backgroundTexture);
        gl.BindVertexArray(emptyVao);
        gl.DrawArrays(PrimitiveType.Triangles, 0, 3);
        gl.BindVertexArray(0);
        gl.UseProgram(0);
    }

    private long Stamp()
    {
        if (!MeasurePasses) return 0;
        gl.Finish();
        return System.Diagnostics.Stopwatch.GetTimestamp();
    }

    private static double Ms(long a, long b) => (b - a) * 1000.0 / System.Diagnostics.Stopwatch.Frequency;

    /// <summary>Vogel spiral: n points uniform in area over the unit disk, as (x, y) pairs.</summary>
    private static float[] MakeDisk(int n)
    {
        var d = new float[2 * n];
        double golden = Math.PI * (3 - Math.Sqrt(5));
        for (int k = 0; k < n; k++)
        {
            double r = Math.Sqrt((k + 0.5) / n), a = k * golden;
            d[2 * k] = (float)(r * Math.Cos(a));
            d[2 * k + 1] = (float)(r * Math.Sin(a));
        }
        return d;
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
        var rgba = new byte[d.Width * d.Height * 4];
        for (int i = 0; i < d.Width * d.Height; i++)
        {
            rgba[4 * i] = d.Rgb[3 * i]; rgba[4 * i + 1] = d.Rgb[3 * i + 1]; rgba[4 * i + 2] = d.Rgb[3 * i + 2];
            rgba[4 * i + 3] = d.Alpha is null ? (byte)255 : d.Alpha[i];
        }
        byte[] bottomUp = FlipRows(rgba, d.Width * 4, d.Height);
        fixed (byte* p = bottomUp)
            gl.TexImage2D(TextureTarget.Texture2D, 0, d.IsSrgb ? InternalFormat.Srgb8Alpha8 : InternalFormat.Rgba8,
                (uint)d.Width, (uint)d.Height, 0, PixelFormat.Rgba, PixelType.UnsignedByte, p);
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
            groundProgram.Dispose();
            depthProgram.Dispose();
            gl.DeleteVertexArray(emptyVao);
            gl.DeleteTexture(envTexture);
            gl.DeleteTexture(backgroundTexture);
            gl.DeleteTexture(sphereMirrorTexture);
            gl.DeleteTexture(irradianceTexture);
            foreach (uint t in ggxTextures) gl.DeleteTexture(t);
            gl.DeleteTexture(sphereDiffuseTexture);
            gl.DeleteTexture(dfgTexture);
            gl.DeleteTexture(overlayTexture);
            gl.DeleteSampler(compareSampler);
            gl.DeleteSampler(depthSampler);
            if (shadowTexture != 0) { gl.DeleteTexture(shadowTexture); gl.DeleteFramebuffer(shadowFbo); }
        }
        disposed = true;
    }

    /// <summary>The objects currently added, with their materials (for hosts that re-create scenes).</summary>
    public int ObjectCount => objects.Count;

    private sealed record SceneObject(GpuMesh Mesh, Matrix4x4 Model, float[] NormalMatrix, Material Material, uint DecalTexture);

    /// <summary>Interleaved position, normal, uv (8 floats per vertex) plus a 32-bit index buffer.</summary>
    private sealed class GpuMesh : IDisposable
    {
        private readonly GL gl;
        public uint Vao { get; }
        private readonly uint vbo, ebo;
        public int IndexCount { get; }
        /// <summary>Bounding sphere in the model frame (box centre, farthest vertex).</summary>
        public Vector3 Center { get; }
        public float Radius { get; }
        /// <summary>Centroid and radius of the sphere of equal volume, model frame.</summary>
        public Vector3 VolumeCenter { get; }
        public float VolumeRadius { get; }

        public GpuMesh(GL gl, Mesh mesh)
        {
            this.gl = gl;
            int n = mesh.Positions.Count;
            Vector3 lo = new(float.MaxValue), hi = new(float.MinValue);
            foreach (var v in mesh.Positions) { lo = Vector3.Min(lo, v); hi = Vector3.Max(hi, v); }
            Center = (lo + hi) / 2;
            Radius = mesh.Positions.Count == 0 ? 0 : mesh.Positions.Max(v => Vector3.Distance(v, Center));
            // Sphere of the same volume at the centroid (signed tetrahedra from the origin): the proxy that
            // hides the sky from the table. Open meshes give a rough volume: keep it inside the bounds.
            double volume = 0;
            Vector3 moment = Vector3.Zero;
            for (int t = 0; t + 2 < mesh.Indices.Count; t += 3)
            {
                Vector3 a = mesh.Positions[mesh.Indices[t]], b = mesh.Positions[mesh.Indices[t + 1]], c = mesh.Positions[mesh.Indices[t + 2]];
                float v6 = Vector3.Dot(a, Vector3.Cross(b, c));
                volume += v6 / 6.0;
                moment += v6 / 24f * (a + b + c);
            }
            if (Math.Abs(volume) > 1e-12)
            {
                VolumeCenter = moment / (float)volume;
                VolumeRadius = Math.Min((float)Math.Cbrt(3 * Math.Abs(volume) / (4 * Math.PI)), Radius);
                if (Vector3.Distance(VolumeCenter, Center) > Radius) VolumeCenter = Center;
            }
            else (VolumeCenter, VolumeRadius) = (Center, 0.5f * Radius);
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

/// <summary>Wall time per pass of one render, milliseconds (each pass waited for with glFinish).</summary>
/// <param name="BackgroundMs">Drawing the camera frame.</param>
/// <param name="ShadowsMs">Depth maps of the casters, one per shadowed light.</param>
/// <param name="ObjectsMs">Shading the virtual objects (their shadow lookups included).</param>
/// <param name="CompositeMs">Differential compositing of the table's shadows into the camera frame.</param>
/// <param name="ReadbackMs">Reading the frame back to the CPU (RenderRgb only).</param>
public readonly record struct PassTimings(double BackgroundMs, double ShadowsMs, double ObjectsMs, double CompositeMs, double ReadbackMs)
{
    /// <summary>Sum of the passes.</summary>
    public double TotalMs => BackgroundMs + ShadowsMs + ObjectsMs + CompositeMs + ReadbackMs;
}
