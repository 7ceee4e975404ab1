using System.Numerics;
using System.Runtime.InteropServices;

using Raylib_cs;
using RlPixelFormat = Raylib_cs.PixelFormat;
using Material = Raylib_cs.Material;
using Film = ProbeTool.Rendering.Film;
using Dfg = ProbeTool.Rendering.Dfg;
using PointLights = ProbeTool.Rendering.PointLights;

namespace ProbeTool.Raylib;

/// <summary>
/// Surface of a drawn model: glTF metallic-roughness. Null fields take the model's own material (raylib
/// reads baseColorFactor, metallicFactor and roughnessFactor from glTF; OBJ gives its Kd and no metalness).
/// </summary>
/// <param name="BaseColor">Linear RGB base colour (multiplies the albedo texture).</param>
/// <param name="Metallic">Metalness in [0,1].</param>
/// <param name="Roughness">Perceptual roughness in [0,1] (alpha = roughness^2).</param>
/// <param name="Specular">KHR_materials_specular factor: 1 = the usual 4% dielectric reflection, 0 = Lambertian only.</param>
public sealed record ProbeSurface(Vector3? BaseColor = null, float? Metallic = null, float? Roughness = null, float Specular = 1f)
{
    /// <summary>A Lambertian surface of this albedo (no specular layer).</summary>
    public static ProbeSurface Diffuse(Vector3 albedo) => new(albedo, 0f, 1f, 0f);
}

/// <summary>A model that casts shadows: the model and its transform (raylib's, M = transform x model).</summary>
public readonly record struct ProbeCaster(Model Model, Matrix4x4 Transform);

/// <summary>
/// A raylib material lit by a ProbeTool light probe: the probe's SH irradiance for diffuse light, its prefiltered
/// GGX levels with the split-sum table for specular light, its lights with PCF soft shadows (on the objects and
/// on the real table), and the camera frame as background. The world is the marker frame M. A point light (two
/// spheres: <see cref="LightModel.Point"/>) casts its shadow from its position and falls off as 1/r^2 from its
/// <see cref="Light.ReferenceM"/>.
/// <para>
/// A render-thread plugin in the style of Unity's native rendering plugins: it never opens a window or a GL
/// context; the host creates the raylib window, and calls every method on its render thread, inside its own
/// frame. Per frame: <see cref="Update(ProbeSnapshot?)"/> (uploads only when the snapshot is newer),
/// <see cref="RenderShadows"/>, <see cref="DrawBackground"/>, then <see cref="Begin3D"/>, <see cref="DrawModel"/>...,
/// <see cref="End3D"/>, all between raylib's BeginDrawing/EndDrawing (or BeginTextureMode/EndTextureMode).
/// </para>
/// </summary>
public sealed unsafe class ProbeMaterial : IDisposable
{
    private readonly Shader objectShader, backgroundShader, depthShader;
    private readonly Material depthMaterial;
    private readonly uint dfgTexture, whiteTexture;
    private uint envTexture, confidenceTexture;
    private readonly uint[] ggxTextures = new uint[RaylibShaders.GgxLevels];
    private int envWidth, envHeight, confidenceWidth;
    private readonly (int W, int H)[] ggxSizes = new (int, int)[RaylibShaders.GgxLevels];
    private readonly float[] ggxRoughness = new float[RaylibShaders.GgxLevels];
    private readonly float[] ggxLod = new float[RaylibShaders.GgxLevels];
    private Texture2D background;
    private uint shadowFbo, shadowTexture;
    private int shadowTiles, shadowSize;
    private int shadowCount;
    private int lightCount;
    // Two spheres: a point light's position and its squared reference distance (w; 0 for a directional light).
    private readonly float[] lightPos = new float[4 * RaylibShaders.MaxShadowLights];
    private readonly float[] lightDir = new float[3 * RaylibShaders.MaxShadowLights];
    private readonly float[] lightIrr = new float[3 * RaylibShaders.MaxShadowLights];
    private readonly float[] lightSpan = new float[RaylibShaders.MaxShadowLights];
    private readonly float[] pcfRadius = new float[RaylibShaders.MaxShadowLights];
    private readonly Matrix4x4[] lightMatrix = new Matrix4x4[RaylibShaders.MaxShadowLights];
    private ProbeView view;
    private bool disposed;

    /// <summary>The roughness of the GGX levels when a snapshot carries none (mip stand-ins of the map, see <see cref="UploadLevels"/>).</summary>
    private static readonly float[] StandInRoughness = [0.25f, 0.5f, 0.75f, 1f];

    /// <summary>The camera's film: applied to the objects, inverted on the frame to composite the shadows.</summary>
    public Film Film { get; set; } = Film.Srgb(1f);

    /// <summary>Lights (the first, brightest ones) that cast shadows, 0..4.</summary>
    public int MaxShadowLights { get; set; } = 3;

    /// <summary>Edge of each light's shadow map, texels.</summary>
    public int ShadowMapSize { get; set; } = 1024;

    /// <summary>Half the side of the table square (z = 0, centred on the tag) that receives the shadows, metres.</summary>
    public float TableHalfExtentM { get; set; } = 1f;

    /// <summary>The snapshot last uploaded, or null.</summary>
    public ProbeSnapshot? Current { get; private set; }

    /// <summary>Size of the camera frame uploaded by <see cref="SetCameraFrame"/> (0 before).</summary>
    public (int Width, int Height) FrameSize => (background.Width, background.Height);

    /// <summary>
    /// Compiles the shaders and uploads the split-sum table. Call on the host's render thread after
    /// raylib's InitWindow (its GL context current).
    /// </summary>
    /// <exception cref="InvalidOperationException">No raylib window, or a shader did not compile (raylib logs why).</exception>
    public ProbeMaterial()
    {
        if (!Raylib_cs.Raylib.IsWindowReady()) throw new InvalidOperationException("ProbeMaterial needs raylib's window (InitWindow) on this thread first");
        objectShader = Load("object", RaylibShaders.ObjectVertex, RaylibShaders.ObjectFragment);
        backgroundShader = Load("background", RaylibShaders.BackgroundVertex, RaylibShaders.BackgroundFragment);
        depthShader = Load("depth", RaylibShaders.DepthVertex, RaylibShaders.DepthFragment);
        depthMaterial = Raylib_cs.Raylib.LoadMaterialDefault();
        depthMaterial.Shader = depthShader;

        // The table is RG; raylib has no RG float format, so B = 0.
        var rgb = new float[Dfg.Size * Dfg.Size * 3];
        for (int i = 0; i < Dfg.Size * Dfg.Size; i++) (rgb[3 * i], rgb[3 * i + 1]) = (Dfg.Table[2 * i], Dfg.Table[2 * i + 1]);
        fixed (float* p = rgb) dfgTexture = Rlgl.LoadTexture(p, Dfg.Size, Dfg.Size, RlPixelFormat.UncompressedR32G32B32, 1);
        Sampling(dfgTexture, repeatU: false, mipmaps: false);
        float one = 1;
        whiteTexture = Rlgl.LoadTexture(&one, 1, 1, RlPixelFormat.UncompressedR32, 1);
        // Black and certain until the first snapshot.
        float[] black = new float[2 * 1 * 3];
        UploadEnvironment(black, 2, 1, ReadOnlySpan<float>.Empty);
        UploadLevels([]);

        foreach (var (name, unit) in new[] { ("uEnv", RaylibShaders.EnvUnit), ("uConfidence", RaylibShaders.ConfidenceUnit), ("uDfg", RaylibShaders.DfgUnit),
                                            ("uShadow", RaylibShaders.ShadowUnit), ("uGgx0", RaylibShaders.GgxUnit0), ("uGgx1", RaylibShaders.GgxUnit0 + 1),
                                            ("uGgx2", RaylibShaders.GgxUnit0 + 2), ("uGgx3", RaylibShaders.GgxUnit0 + 3) })
            SetInt(objectShader, name, unit);
        SetInt(backgroundShader, "uShadow", RaylibShaders.ShadowUnit);
        SetProbeUniforms(new float[27]);
        EnsureShadowAtlas();
    }

    private static Shader Load(string what, string? vertex, string fragment)
    {
        var shader = Raylib_cs.Raylib.LoadShaderFromMemory(vertex, fragment);
        if (!Raylib_cs.Raylib.IsShaderValid(shader) || shader.Id == Rlgl.GetShaderIdDefault())
            throw new InvalidOperationException($"ProbeTool.Raylib: the {what} shader did not compile or link (see raylib's log above)");
        return shader;
    }

    /// <summary>Uploads the newest snapshot of <paramref name="probe"/> if it is newer than the last uploaded; see <see cref="Update(ProbeSnapshot?)"/>.</summary>
    public bool Update(LightProbe probe)
    {
        ArgumentNullException.ThrowIfNull(probe);
        return Update(probe.Latest);
    }

    /// <summary>
    /// Uploads a snapshot when it is newer (higher sequence) than the last uploaded: the world map and its
    /// confidence into textures, the specular levels, the SH and the lights into uniforms. Returns true if it
    /// uploaded. Null or an older snapshot: nothing changes. Render thread only.
    /// </summary>
    public bool Update(ProbeSnapshot? snapshot)
    {
        ThrowIfDisposed();
        if (snapshot is null || (Current is not null && snapshot.Sequence <= Current.Sequence)) return false;
        if (!snapshot.HasMap) return false; // nothing measured yet: keep what is there
        // Snapshots whose frame left the map as it was share its arrays: only the lights may have changed.
        if (Current is null || snapshot.MapSequence != Current.MapSequence)
        {
            UploadEnvironment(snapshot.Environment.Span, snapshot.EnvWidth, snapshot.EnvHeight, snapshot.Confidence.Span);
            UploadLevels(snapshot.GgxLevels);
            SetProbeUniforms([.. snapshot.Sh9.ToArray().Select(v => (float)v)]);
        }
        Current = snapshot;
        return true;
    }

    private void SetProbeUniforms(float[] sh)
    {
        foreach (var s in new[] { objectShader, backgroundShader })
            fixed (float* p = sh) Raylib_cs.Raylib.SetShaderValueV(s, Loc(s, "uSh"), p, ShaderUniformDataType.Vec3, 9);
        SetFloats(objectShader, "uGgxRoughness", ggxRoughness, ShaderUniformDataType.Float, RaylibShaders.GgxLevels);
        SetFloats(objectShader, "uGgxLod", ggxLod, ShaderUniformDataType.Float, RaylibShaders.GgxLevels);
    }

    /// <summary>
    /// Sets the camera frame drawn by <see cref="DrawBackground"/>: 8-bit RGB as filmed, row 0 = the image's top row.
    /// Render thread only.
    /// </summary>
    public void SetCameraFrame(ReadOnlySpan<byte> rgb, int width, int height)
    {
        ThrowIfDisposed();
        ArgumentOutOfRangeException.ThrowIfLessThan(width, 1);
        ArgumentOutOfRangeException.ThrowIfLessThan(height, 1);
        if (rgb.Length != width * height * 3) throw new ArgumentException($"camera frame needs {width * height * 3} bytes for {width}x{height} RGB, got {rgb.Length}");
        fixed (byte* p = rgb)
        {
            if (background.Id == 0 || background.Width != width || background.Height != height)
            {
                if (background.Id != 0) Raylib_cs.Raylib.UnloadTexture(background);
                uint id = Rlgl.LoadTexture(p, width, height, RlPixelFormat.UncompressedR8G8B8, 1);
                background = new Texture2D { Id = id, Width = width, Height = height, Mipmaps = 1, Format = RlPixelFormat.UncompressedR8G8B8 };
                Sampling(id, repeatU: false, mipmaps: false);
            }
            else Rlgl.UpdateTexture(background.Id, 0, 0, width, height, RlPixelFormat.UncompressedR8G8B8, p);
        }
    }

    /// <summary>
    /// Renders the shadow maps of the current snapshot's lights (the first <see cref="MaxShadowLights"/>) with
    /// <paramref name="casters"/> as the occluders. Call once per frame before <see cref="DrawBackground"/> and
    /// <see cref="DrawModel"/>, outside <see cref="Begin3D"/>; it leaves the host's framebuffer, viewport and matrices
    /// as they were.
    /// </summary>
    public void RenderShadows(IReadOnlyList<ProbeCaster> casters)
    {
        ThrowIfDisposed();
        ArgumentNullException.ThrowIfNull(casters);
        EnsureShadowAtlas();
        var lights = Current?.Lights ?? [];
        shadowCount = casters.Count == 0 ? 0 : Math.Min(Math.Clamp(MaxShadowLights, 0, RaylibShaders.MaxShadowLights), lights.Count);
        lightCount = Math.Min(RaylibShaders.MaxShadowLights, lights.Count); // a point light falls off without a shadow too
        var (centre, radius) = CastersSphere(casters);
        for (int i = 0; i < lightCount; i++)
        {
            var l = lights[i];
            var d = Vector3.Normalize(new Vector3((float)l.Direction.X, (float)l.Direction.Y, (float)l.Direction.Z));
            (lightDir[3 * i], lightDir[3 * i + 1], lightDir[3 * i + 2]) = (d.X, d.Y, d.Z);
            (lightIrr[3 * i], lightIrr[3 * i + 1], lightIrr[3 * i + 2]) = ((float)l.Rgb.R, (float)l.Rgb.G, (float)l.Rgb.B);
            Vector3? point = PointLights.Position(l, centre, radius);
            (lightPos[4 * i], lightPos[4 * i + 1], lightPos[4 * i + 2], lightPos[4 * i + 3]) = point is { } lp
                ? (lp.X, lp.Y, lp.Z, PointLights.ReferenceDistanceSquared(l, lp, centre))
                : (0f, 0f, 0f, 0f);
            if (i >= shadowCount) continue;
            Matrix4x4 lightView, lightProjection;
            if (point is { } p)
            {
                // Perspective from the point light toward the casters' sphere, whose cone fills the tile; depth over
                // the sphere's near and far sides (receivers beyond compare against the cleared 1.0 as below).
                Vector3 toC = centre - p;
                float dist = toC.Length();
                Vector3 f = toC / dist, pointUp = MathF.Abs(f.Z) < 0.9f ? Vector3.UnitZ : Vector3.UnitX;
                float tanHalf = radius / MathF.Sqrt(MathF.Max(dist * dist - radius * radius, 1e-12f));
                lightView = Raymath.MatrixLookAt(p, centre, pointUp);
                lightProjection = Raymath.MatrixPerspective(2 * Math.Atan(tanHalf), 1, Math.Max(dist - radius, 1e-3), dist + radius);
            }
            else
            {
                // Orthographic from 2R out along d: the casters' sphere fills the tile and depth [R, 3R] -> [0, 1],
                // so a unit of uv and a unit of depth are both 2R metres.
                Vector3 up = MathF.Abs(d.Z) < 0.9f ? Vector3.UnitZ : Vector3.UnitX;
                lightView = Raymath.MatrixLookAt(centre + 2 * radius * d, centre, up);
                lightProjection = Raymath.MatrixOrtho(-radius, radius, -radius, radius, radius, 3 * radius);
            }
            lightMatrix[i] = lightProjection * lightView;
            lightSpan[i] = 2 * radius;
            // A fixed kernel: the penumbra of a blocker one caster radius above the receiver, tan(a) R / 2R in uv.
            pcfRadius[i] = MathF.Max((float)Math.Tan(l.AngularRadiusDeg * Math.PI / 180) / 2, 1f / shadowSize);
        }

        Rlgl.DrawRenderBatchActive();
        uint hostFbo = Rlgl.GetActiveFramebuffer();
        Matrix4x4 hostProjection = Rlgl.GetMatrixProjection(), hostModelview = Rlgl.GetMatrixModelview();
        Rlgl.EnableFramebuffer(shadowFbo);
        Rlgl.Viewport(0, 0, shadowTiles * shadowSize, shadowSize);
        Rlgl.EnableDepthMask();
        Rlgl.ClearScreenBuffers();
        Rlgl.EnableDepthTest();
        for (int i = 0; i < shadowCount; i++)
        {
            Rlgl.Viewport(i * shadowSize, 0, shadowSize, shadowSize);
            // The whole light matrix goes in the projection; modelview identity: raylib's mvp = P x V x model.
            Rlgl.SetMatrixProjection(lightMatrix[i]);
            Rlgl.SetMatrixModelView(Matrix4x4.Identity);
            foreach (var c in casters) DrawMeshes(c.Model, c.Transform, depthMaterial);
        }
        Rlgl.DisableDepthTest();
        Rlgl.EnableFramebuffer(hostFbo);
        if (hostFbo == 0) Rlgl.DisableFramebuffer();
        Rlgl.Viewport(0, 0, Rlgl.GetFramebufferWidth(), Rlgl.GetFramebufferHeight());
        Rlgl.SetMatrixProjection(hostProjection);
        Rlgl.SetMatrixModelView(hostModelview);
        foreach (var s in new[] { objectShader, backgroundShader }) SetLightUniforms(s);
    }

    /// <summary>
    /// Draws the camera frame over the current viewport with the shadows composited into the table, as the
    /// camera of <paramref name="cameraView"/> filmed it. Call outside <see cref="Begin3D"/> (raylib's 2D mode),
    /// after <see cref="RenderShadows"/>, before the models. Nothing is drawn before <see cref="SetCameraFrame"/>.
    /// </summary>
    public void DrawBackground(ProbeView cameraView, bool ratioOnly = false)
    {
        ThrowIfDisposed();
        if (background.Id == 0) return;
        int w = Rlgl.GetFramebufferWidth(), h = Rlgl.GetFramebufferHeight();
        Matrix4x4.Invert(cameraView.Projection * cameraView.View, out var inverse);
        Raylib_cs.Raylib.SetShaderValueMatrix(backgroundShader, Loc(backgroundShader, "uInvViewProj"), inverse);
        Raylib_cs.Raylib.SetShaderValue(backgroundShader, Loc(backgroundShader, "uViewport"), new Vector4(0, 0, w, h), ShaderUniformDataType.Vec4);
        SetFloat(backgroundShader, "uHalfExtent", TableHalfExtentM);
        SetInt(backgroundShader, "uRatioOnly", ratioOnly ? 1 : 0);
        SetFilm(backgroundShader);
        BindUnit(RaylibShaders.ShadowUnit, shadowTexture);
        Raylib_cs.Raylib.BeginShaderMode(backgroundShader);
        Raylib_cs.Raylib.DrawTexturePro(background, new Rectangle(0, 0, background.Width, background.Height), new Rectangle(0, 0, w, h),
                                        Vector2.Zero, 0, Color.White);
        Raylib_cs.Raylib.EndShaderMode(); // draws the batch while the shadow atlas is bound
        BindUnit(RaylibShaders.ShadowUnit, 0);
    }

    /// <summary>Starts raylib's 3D mode with <paramref name="cameraView"/>'s matrices (the real camera's when from <see cref="ProbeView.FromPinhole"/>).</summary>
    public void Begin3D(ProbeView cameraView)
    {
        ThrowIfDisposed();
        view = cameraView;
        Raylib_cs.Raylib.BeginMode3D(new Camera3D(Vector3.UnitZ, Vector3.Zero, Vector3.UnitY, 45, CameraProjection.Perspective));
        Rlgl.SetMatrixProjection(cameraView.Projection);
        Rlgl.SetMatrixModelView(cameraView.View);
    }

    /// <summary>Ends the 3D mode of <see cref="Begin3D"/>.</summary>
    public static void End3D() => Raylib_cs.Raylib.EndMode3D();

    /// <summary>
    /// Draws every mesh of <paramref name="model"/> at <paramref name="transform"/> (raylib's, column-vector) with the
    /// probe's light, its own albedo map and colour, and <paramref name="surface"/>'s overrides. Inside
    /// <see cref="Begin3D"/>; linear radiance instead of filmed codes with <paramref name="applyFilm"/> false.
    /// </summary>
    public void DrawModel(Model model, Matrix4x4 transform, ProbeSurface? surface = null, bool applyFilm = true)
    {
        ThrowIfDisposed();
        surface ??= new ProbeSurface();
        var s = objectShader;
        Raylib_cs.Raylib.SetShaderValue(s, Loc(s, "uCameraPosM"), view.PositionM, ShaderUniformDataType.Vec3);
        SetFilm(s);
        SetInt(s, "uApplyFilm", applyFilm ? 1 : 0);
        SetFloat(s, "uSpecular", surface.Specular);
        BindUnit(RaylibShaders.EnvUnit, envTexture);
        BindUnit(RaylibShaders.ConfidenceUnit, confidenceTexture);
        for (int k = 0; k < RaylibShaders.GgxLevels; k++) BindUnit(RaylibShaders.GgxUnit0 + k, ggxTextures[k]);
        BindUnit(RaylibShaders.DfgUnit, dfgTexture);
        BindUnit(RaylibShaders.ShadowUnit, shadowTexture);
        Matrix4x4 world = transform * model.Transform;
        for (int i = 0; i < model.MeshCount; i++)
        {
            Material m = model.Materials[model.MeshMaterial[i]];
            m.Shader = s;
            ref MaterialMap albedo = ref m.Maps[(int)MaterialMapIndex.Albedo];
            float roughnessOwn = m.Maps[(int)MaterialMapIndex.Roughness].Value;
            SetFloat(s, "uMetallic", surface.Metallic ?? m.Maps[(int)MaterialMapIndex.Metalness].Value);
            SetFloat(s, "uRoughness", surface.Roughness ?? (roughnessOwn > 0 ? roughnessOwn : 0.5f)); // OBJ: none
            Color own = albedo.Color; // the maps are the host's model's: override for this draw only
            if (surface.BaseColor is { } c) albedo.Color = new Color(Byte(c.X), Byte(c.Y), Byte(c.Z), (byte)255);
            Raylib_cs.Raylib.DrawMesh(model.Meshes[i], m, world);
            albedo.Color = own;
        }
        for (int k = RaylibShaders.EnvUnit; k <= RaylibShaders.ShadowUnit; k++) BindUnit(k, 0);
    }

    private static byte Byte(float linear) => (byte)Math.Clamp(linear * 255 + 0.5f, 0, 255);

    /// <summary>Every mesh of the model with one material (the depth pass).</summary>
    private static void DrawMeshes(Model model, Matrix4x4 transform, Material material)
    {
        Matrix4x4 world = transform * model.Transform;
        for (int i = 0; i < model.MeshCount; i++)
            Raylib_cs.Raylib.DrawMesh(model.Meshes[i], material, world);
    }

    /// <summary>Bounding sphere (box of the transformed bounding boxes) of the casters, M.</summary>
    private static (Vector3 Centre, float Radius) CastersSphere(IReadOnlyList<ProbeCaster> casters)
    {
        Vector3 lo = new(float.MaxValue), hi = new(float.MinValue);
        foreach (var c in casters)
        {
            BoundingBox box = Raylib_cs.Raylib.GetModelBoundingBox(c.Model);
            Matrix4x4 world = c.Transform * c.Model.Transform;
            for (int k = 0; k < 8; k++)
            {
                var corner = new Vector3((k & 1) != 0 ? box.Max.X : box.Min.X, (k & 2) != 0 ? box.Max.Y : box.Min.Y, (k & 4) != 0 ? box.Max.Z : box.Min.Z);
                var p = Raymath.Vector3Transform(corner, world);
                lo = Vector3.Min(lo, p);
                hi = Vector3.Max(hi, p);
            }
        }
        if (casters.Count == 0) return (Vector3.Zero, 0); // no shadow maps; every point light stays one
        return ((lo + hi) / 2, MathF.Max((hi - lo).Length() / 2, 1e-4f));
    }

    private void UploadEnvironment(ReadOnlySpan<float> rgb, int width, int height, ReadOnlySpan<float> confidence)
    {
        if (width != 2 * height || rgb.Length != width * height * 3)
            throw new ArgumentException($"the world map must be a 2:1 RGB map, got {width}x{height} with {rgb.Length} floats");
        fixed (float* p = rgb)
        {
            if (envTexture == 0 || width != envWidth || height != envHeight)
            {
                if (envTexture != 0)
                {
                    for (int k = 0; k < RaylibShaders.GgxLevels; k++) if (ggxTextures[k] == envTexture) ggxTextures[k] = 0; // stand-ins
                    Rlgl.UnloadTexture(envTexture);
                }
                envTexture = Rlgl.LoadTexture(p, width, height, RlPixelFormat.UncompressedR32G32B32, 1);
                (envWidth, envHeight) = (width, height);
            }
            else Rlgl.UpdateTexture(envTexture, 0, 0, width, height, RlPixelFormat.UncompressedR32G32B32, p);
        }
        int mipmaps = 1;
        Rlgl.GenTextureMipmaps(envTexture, width, height, RlPixelFormat.UncompressedR32G32B32, &mipmaps);
        Sampling(envTexture, repeatU: true, mipmaps: true);
        if (confidence.IsEmpty)
        {
            if (confidenceTexture != 0 && confidenceTexture != whiteTexture) Rlgl.UnloadTexture(confidenceTexture);
            (confidenceTexture, confidenceWidth) = (whiteTexture, 0);
            return;
        }
        if (confidence.Length != width * height) throw new ArgumentException($"confidence needs {width * height} floats, got {confidence.Length}");
        fixed (float* p = confidence)
        {
            if (confidenceTexture == 0 || confidenceTexture == whiteTexture || confidenceWidth != width)
            {
                if (confidenceTexture != 0 && confidenceTexture != whiteTexture) Rlgl.UnloadTexture(confidenceTexture);
                confidenceTexture = Rlgl.LoadTexture(p, width, height, RlPixelFormat.UncompressedR32, 1);
                confidenceWidth = width;
            }
            else Rlgl.UpdateTexture(confidenceTexture, 0, 0, width, height, RlPixelFormat.UncompressedR32, p);
        }
        Sampling(confidenceTexture, repeatU: true, mipmaps: false);
    }

    /// <summary>
    /// The probe's GGX chain (by increasing roughness, each level at its own resolution) into the level textures; the
    /// shader interpolates in roughness between them, from the mirror map at roughness 0. More levels than the
    /// shader's 4: the 4 spread over them; none (a probe run without a chain): the map's mips stand in, the
    /// mip whose texel spans the lobe (about 1.2 roughness^2 radians).
    /// </summary>
    private void UploadLevels(IReadOnlyList<PrefilteredLevel> levels)
    {
        for (int k = 0; k < RaylibShaders.GgxLevels; k++)
        {
            if (levels.Count == 0)
            {
                FreeLevel(k);
                ggxTextures[k] = envTexture;
                ggxSizes[k] = (envWidth, envHeight);
                ggxRoughness[k] = StandInRoughness[k];
                float sigma = 1.2f * StandInRoughness[k] * StandInRoughness[k];
                ggxLod[k] = MathF.Min(MathF.Log2(MathF.Max(sigma * envWidth / (2 * MathF.PI), 1)), MathF.Floor(MathF.Log2(envWidth)));
                continue;
            }
            var level = levels[levels.Count <= RaylibShaders.GgxLevels ? Math.Min(k, levels.Count - 1)
                                                                        : (int)Math.Round(k * (levels.Count - 1) / (double)(RaylibShaders.GgxLevels - 1))];
            var map = level.Map;
            if (map.Width != 2 * map.Height || map.Rgb.Length != map.Width * map.Height * 3)
                throw new ArgumentException($"GGX level of roughness {level.Roughness}: need a 2:1 RGB map, got {map.Width}x{map.Height} with {map.Rgb.Length} floats");
            fixed (float* p = map.Rgb.Span)
            {
                if (ggxTextures[k] == 0 || ggxTextures[k] == envTexture || ggxSizes[k] != (map.Width, map.Height))
                {
                    FreeLevel(k);
                    ggxTextures[k] = Rlgl.LoadTexture(p, map.Width, map.Height, RlPixelFormat.UncompressedR32G32B32, 1);
                    ggxSizes[k] = (map.Width, map.Height);
                }
                else Rlgl.UpdateTexture(ggxTextures[k], 0, 0, map.Width, map.Height, RlPixelFormat.UncompressedR32G32B32, p);
            }
            Sampling(ggxTextures[k], repeatU: true, mipmaps: false);
            ggxRoughness[k] = (float)level.Roughness;
            ggxLod[k] = 0;
        }
    }

    private void FreeLevel(int k)
    {
        if (ggxTextures[k] != 0 && ggxTextures[k] != envTexture && Array.IndexOf(ggxTextures, ggxTextures[k]) == k) Rlgl.UnloadTexture(ggxTextures[k]);
        ggxTextures[k] = 0;
    }

    private void EnsureShadowAtlas()
    {
        int tiles = Math.Clamp(MaxShadowLights, 1, RaylibShaders.MaxShadowLights), size = Math.Clamp(ShadowMapSize, 16, 4096);
        if (shadowFbo != 0 && tiles == shadowTiles && size == shadowSize) return;
        if (shadowFbo != 0) { Rlgl.UnloadFramebuffer(shadowFbo); Rlgl.UnloadTexture(shadowTexture); }
        shadowFbo = Rlgl.LoadFramebuffer();
        shadowTexture = Rlgl.LoadTextureDepth(tiles * size, size, false);
        Rlgl.FramebufferAttach(shadowFbo, shadowTexture, FramebufferAttachType.Depth, FramebufferAttachTextureType.Texture2D, 0);
        if (!Rlgl.FramebufferComplete(shadowFbo)) throw new InvalidOperationException($"ProbeTool.Raylib: the {tiles * size}x{size} shadow framebuffer is incomplete");
        Rlgl.DisableFramebuffer();
        (shadowTiles, shadowSize) = (tiles, size);
    }

    private void SetLightUniforms(Shader s)
    {
        SetInt(s, "uShadowCount", shadowCount);
        SetInt(s, "uLightCount", lightCount);
        SetFloats(s, "uLightPos", lightPos, ShaderUniformDataType.Vec4, RaylibShaders.MaxShadowLights);
        SetInt(s, "uShadowTiles", shadowTiles);
        SetFloats(s, "uLightDir", lightDir, ShaderUniformDataType.Vec3, RaylibShaders.MaxShadowLights);
        SetFloats(s, "uLightIrr", lightIrr, ShaderUniformDataType.Vec3, RaylibShaders.MaxShadowLights);
        SetFloats(s, "uLightSpan", lightSpan, ShaderUniformDataType.Float, RaylibShaders.MaxShadowLights);
        SetFloats(s, "uPcfRadius", pcfRadius, ShaderUniformDataType.Float, RaylibShaders.MaxShadowLights);
        SetFloat(s, "uShadowTexel", 1f / shadowSize);
        Rlgl.EnableShader(s.Id);
        fixed (Matrix4x4* m = lightMatrix) Rlgl.SetUniformMatrices(Loc(s, "uLightMatrix"), m, RaylibShaders.MaxShadowLights);
    }

    private void SetFilm(Shader s)
    {
        SetFloat(s, "uExposure", Film.Exposure);
        SetInt(s, "uResponse", (int)Film.Response);
        SetFloat(s, "uInvGamma", Film.Gamma > 0 ? 1f / Film.Gamma : 1f);
    }

    private static void BindUnit(int unit, uint texture)
    {
        Rlgl.ActiveTextureSlot(unit);
        Rlgl.EnableTexture(texture);
        Rlgl.ActiveTextureSlot(0); // raylib binds its own textures on unit 0
    }

    private static void Sampling(uint texture, bool repeatU, bool mipmaps)
    {
        const int WrapS = 0x2802, WrapT = 0x2803, MagFilter = 0x2800, MinFilter = 0x2801;
        const int Repeat = 0x2901, ClampToEdge = 0x812F, Linear = 0x2601, LinearMipmapLinear = 0x2703;
        Rlgl.TextureParameters(texture, WrapS, repeatU ? Repeat : ClampToEdge);
        Rlgl.TextureParameters(texture, WrapT, ClampToEdge);
        Rlgl.TextureParameters(texture, MagFilter, Linear);
        Rlgl.TextureParameters(texture, MinFilter, mipmaps ? LinearMipmapLinear : Linear);
    }

    private static int Loc(Shader s, string name) => Raylib_cs.Raylib.GetShaderLocation(s, name);
    private static void SetInt(Shader s, string name, int v) => Raylib_cs.Raylib.SetShaderValue(s, Loc(s, name), v, ShaderUniformDataType.Int);
    private static void SetFloat(Shader s, string name, float v) => Raylib_cs.Raylib.SetShaderValue(s, Loc(s, name), v, ShaderUniformDataType.Float);
    private static void SetFloats(Shader s, string name, float[] v, ShaderUniformDataType type, int count)
    {
        fixed (float* p = v) Raylib_cs.Raylib.SetShaderValueV(s, Loc(s, name), p, type, count);
    }

    private void ThrowIfDisposed() => ObjectDisposedException.ThrowIf(disposed, this);

    /// <summary>Frees the shaders, textures and shadow framebuffer. Render thread, before raylib's CloseWindow.</summary>
    public void Dispose()
    {
        if (disposed) return;
        disposed = true;
        if (!Raylib_cs.Raylib.IsWindowReady()) return; // the context is gone, and its objects with it
        Raylib_cs.Raylib.UnloadShader(objectShader);
        Raylib_cs.Raylib.UnloadShader(backgroundShader);
        Raylib_cs.Raylib.UnloadShader(depthShader);
        if (background.Id != 0) Raylib_cs.Raylib.UnloadTexture(background);
        for (int k = 0; k < RaylibShaders.GgxLevels; k++) FreeLevel(k);
        foreach (uint t in new[] { envTexture, dfgTexture, whiteTexture, shadowTexture })
            if (t != 0) Rlgl.UnloadTexture(t);
        if (confidenceTexture != 0 && confidenceTexture != whiteTexture) Rlgl.UnloadTexture(confidenceTexture);
        if (shadowFbo != 0) Rlgl.UnloadFramebuffer(shadowFbo);
    }
}
