namespace ProbeTool.Rendering.Scenes;

/// <summary>
/// Plays a sample scene over a <see cref="ProbeFrame"/>: owns an <see cref="IblRenderer"/> on the caller's context
/// and re-builds what changed (scene, mode, shadows, lights) before each render. Render-thread only.
/// </summary>
public sealed class ScenePlayer : IDisposable
{
    private readonly IblRenderer renderer;
    private ProbeFrame frame;
    private string scene;
    private SceneMode mode;
    private bool objectsDirty = true;

    /// <summary>The renderer (for settings such as <see cref="IblRenderer.Lighting"/> or pass timings).</summary>
    public IblRenderer Renderer => renderer;

    /// <summary>Creates the renderer at the frame's size and applies the frame.</summary>
    public ScenePlayer(GlContext context, ProbeFrame frame, string scene, SceneMode mode, ShadowSettings shadows)
    {
        renderer = new IblRenderer(context, frame.Width, frame.Height);
        this.frame = frame;
        this.scene = scene;
        this.mode = mode;
        frame.ApplyTo(renderer);
        renderer.Shadows = shadows;
        SampleScenes.Build(scene, mode); // fail early on an unknown name
    }

    /// <summary>The scene's name (see <see cref="SampleScenes.Names"/>).</summary>
    public string Scene { get => scene; set { if (value != scene) { scene = value; objectsDirty = true; } } }

    /// <summary>Material mode, after the paper's figures 12-14.</summary>
    public SceneMode Mode { get => mode; set { if (value != mode) { mode = value; objectsDirty = true; } } }

    /// <summary>Shadow settings.</summary>
    public ShadowSettings Shadows { get => renderer.Shadows; set => renderer.Shadows = value; }

    /// <summary>False: no lights (no shadows), the IBL alone.</summary>
    public bool LightsEnabled { get; set; } = true;

    /// <summary>What is shown over the top-left corner.</summary>
    public ProbeOverlay Overlay
    {
        get => overlay;
        set
        {
            overlay = value;
            var image = Overlays.Build(frame, value);
            renderer.SetOverlay(image?.Rgb, image?.Width ?? 0, image?.Height ?? 0);
        }
    }
    private ProbeOverlay overlay;

    /// <summary>Replaces the frame (a new camera image and probe state).</summary>
    public void SetFrame(ProbeFrame next) { frame = next; next.ApplyTo(renderer); Overlay = overlay; }

    /// <summary>Renders the filmed composite: 8-bit RGB, rows top to bottom, the frame's size.</summary>
    public byte[] Render()
    {
        if (objectsDirty)
        {
            SampleScenes.AddTo(renderer, SampleScenes.Build(scene, mode));
            objectsDirty = false;
        }
        renderer.SetLights(LightsEnabled ? frame.Lights : []);
        return renderer.RenderRgb();
    }

    /// <summary>Writes 8-bit RGB rows as a PNG (through the native image I/O).</summary>
    public static void SavePng(string path, byte[] rgb, int width, int height)
    {
        using var image = NativeImage.Create(width, height, 3, PixelType.U8);
        image.WriteBytes(rgb);
        Directory.CreateDirectory(Path.GetDirectoryName(Path.GetFullPath(path))!);
        image.Save(path);
    }

    /// <summary>Frees the renderer.</summary>
    public void Dispose() => renderer.Dispose();
}
