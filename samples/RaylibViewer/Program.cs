// A raylib app with a model lit by the ProbeTool light probe over the camera frames. raylib owns the window and
// the GL context; the app reads frames from a source (the synthetic studio or a recorded folder), feeds them to the
// native probe, publishes its lighting through a LightProbe, and each frame hands the newest snapshot to the
// ProbeTool.Raylib material on raylib's render thread.
using System.Diagnostics;
using System.Globalization;
using System.Numerics;
using ProbeTool;
using ProbeTool.Raylib;
using ProbeTool.Rendering.Scenes;
using Raylib_cs;
using static Raylib_cs.Raylib;

var options = ViewerOptions.Parse(args);
if (options is null) return 0;
try
{
    return Viewer.Run(options);
}
catch (Exception e) when (e is IOException or InvalidDataException or ProbeToolException or ArgumentException or InvalidOperationException)
{
    Console.Error.WriteLine($"RaylibViewer: {e.Message}");
    return 1;
}

/// <summary>Command line of the viewer.</summary>
sealed record ViewerOptions
{
    public string Source { get; init; } = "studio:" + ProbeFrame.DefaultHdri;
    public string? Model { get; init; }
    public string Material { get; init; } = "plastic";
    public float Scale { get; init; } = 1;
    public bool YUp { get; init; }
    public bool Headless { get; init; }
    public string Out { get; init; } = "out/raylib";
    public int Frames { get; init; } = 8;
    public bool Ideal { get; init; }
    public int Width { get; init; } = 640;
    public int Height { get; init; } = 360;
    public int Bench { get; init; }
    public double[]? ExposureCycle { get; init; }

    public const string Help = """
        RaylibViewer: a model lit by the ProbeTool light probe over the camera frames (raylib, ProbeTool.Raylib).

          --source SPEC     studio:HDRI (the synthetic studio filming HDRI) or a folder with frames.json,
                            camera.cameramodel and rig.json (as `probetool simulate` writes). Default: studio:city.exr
          --model PATH      a glTF (.gltf, .glb) or OBJ model, metres, z up (default: samples/models/globe.obj)
          --y-up            the model is y-up (glTF's convention; the default for .gltf/.glb): turned to z-up
          --scale S         scale of the model (default 1)
          --material NAME   diffuse | plastic | metal | mirror | own (the model's material) (default plastic)
          --exposure-cycle T1,T2,...   the frames cycle these exposures (s): the studio films them (a folder's
                            frames.json already holds them); the probe merges them (HDR, so a clipped sun
                            is measured); the frames at T1 are shown
          --frames N        frames to show (studio: frames along the orbit) (default 8)
          --width W, --height H   studio frame size (default 640x360)
          --ideal           studio: film the idealised world (no table in the mirror, no post, no camera body, a perfect lens)
          --headless        no visible window (hidden; under Xvfb without a display): frames go to --out
          --out DIR         with --headless: each frame as DIR/frame_NNN.png (default out/raylib)
          --bench N         after the frames: N more renders of the last frame, prints the median frame
                            time, and the upload time of a snapshot per map size
          --help            this text
        """;

    public static ViewerOptions? Parse(string[] args)
    {
        var o = new ViewerOptions();
        bool yUpGiven = false;
        for (int i = 0; i < args.Length; i++)
        {
            string Value() => i + 1 < args.Length ? args[++i] : throw new ArgumentException($"{args[i]} needs a value");
            int Int(string v) => int.TryParse(v, CultureInfo.InvariantCulture, out int n) && n > 0 ? n : throw new ArgumentException($"{args[i - 1]}: '{v}' is not a positive integer");
            switch (args[i])
            {
                case "--help" or "-h": Console.WriteLine(Help); return null;
                case "--source": o = o with { Source = Value() }; break;
                case "--model": o = o with { Model = Value() }; break;
                case "--material": o = o with { Material = Value() }; break;
                case "--scale": o = o with { Scale = float.Parse(Value(), CultureInfo.InvariantCulture) }; break;
                case "--y-up": o = o with { YUp = true }; yUpGiven = true; break;
                case "--headless": o = o with { Headless = true }; break;
                case "--ideal": o = o with { Ideal = true }; break;
                case "--out": o = o with { Out = Value() }; break;
                case "--frames": o = o with { Frames = Int(Value()) }; break;
                case "--width": o = o with { Width = Int(Value()) }; break;
                case "--height": o = o with { Height = Int(Value()) }; break;
                case "--bench": o = o with { Bench = Int(Value()) }; break;
                case "--exposure-cycle":
                    string list = Value();
                    var cycle = list.Split(',').Select(t => double.TryParse(t, CultureInfo.InvariantCulture, out double e) && e > 0 ? e
                        : throw new ArgumentException($"--exposure-cycle {list}: '{t}' is not an exposure > 0 s")).ToArray();
                    o = o with { ExposureCycle = cycle };
                    break;
                default: throw new ArgumentException($"unknown option '{args[i]}' (see --help)");
            }
        }
        string model = o.Model ?? DefaultModel();
        if (!File.Exists(model)) throw new FileNotFoundException($"--model: {model}: file not found");
        string ext = Path.GetExtension(model).ToLowerInvariant();
        if (ext is not (".obj" or ".gltf" or ".glb")) throw new ArgumentException($"--model: {model}: need .obj, .gltf or .glb");
        if (o.Material is not ("diffuse" or "plastic" or "metal" or "mirror" or "own")) throw new ArgumentException($"--material: unknown '{o.Material}'");
        return o with { Model = model, YUp = yUpGiven || ext is ".gltf" or ".glb" };
    }

    private static string DefaultModel()
    {
        string? samples = SampleScenes.FindSamplesDir(AppContext.BaseDirectory) ?? SampleScenes.FindSamplesDir(Directory.GetCurrentDirectory());
        return samples is null ? "globe.obj" : Path.Combine(samples, "models", "globe.obj");
    }

    public ProbeSurface Surface => Material switch
    {
        "diffuse" => ProbeSurface.Diffuse(new Vector3(0.8f)),
        "plastic" => new ProbeSurface(new Vector3(0.7f, 0.15f, 0.1f), 0f, 0.35f),
        "metal" => new ProbeSurface(new Vector3(0.95f, 0.8f, 0.5f), 1f, 0.3f),
        "mirror" => new ProbeSurface(new Vector3(0.95f), 1f, 0.02f),
        _ => new ProbeSurface(),
    };
}

static class Viewer
{
    public static int Run(ViewerOptions o)
    {
        // The camera and rig: the studio's own, or the folder's calibration.
        bool studio = o.Source.StartsWith("studio:", StringComparison.Ordinal);
        using var camera = studio ? CameraModel.Create(CameraDescription.FromFov(o.Width, o.Height, 60))
                                  : CameraModel.Load(Path.Combine(o.Source, "camera.cameramodel"));
        // The idealised studio's ball is a constant mirror (StudioOptions.IdealRig), as `simulate --ideal` films it.
        var rig = studio ? (o.Ideal ? StudioOptions.IdealRig() : new Rig()) : Rig.Load(Path.Combine(o.Source, "rig.json"));
        using var source = FrameSource.Open(o.Source, new SourceOptions
        {
            StudioCamera = camera, StudioRig = rig, StudioFrameCount = o.Frames * (o.ExposureCycle?.Length ?? 1), Threaded = false,
            ExposureCycleS = o.ExposureCycle, StudioIdeal = o.Ideal,
        });
        var response = source.Response ?? Response.Srgb;
        // The app owns the camera: it reads each frame, shows it, and pushes it to the probe (an AR session would too).
        using var lightProbe = LightProbe.ForPushedFrames(camera, rig, new LightProbeOptions
        {
            Probe = new ProbeOptions
            {
                Response = response, EnvHeight = 64,
                // An exposure cycle is a bracket: its short frames are meant to be dark, and borrow the pose of the last long one.
                CheckExposure = o.ExposureCycle is null, HdrWeighting = o.ExposureCycle is not null,
                BracketHoldFrames = o.ExposureCycle is null ? 0 : o.ExposureCycle.Length - 1,
            },
        });
        var d = camera.Describe();

        (byte[] Rgb, Pose Pose, ProbeSnapshot Snapshot, ProbeTool.Rendering.Film Film, Matrix4x4 Transform)? benchScene = null;
        SetTraceLogLevel(TraceLogLevel.Warning);
        if (o.Headless) SetConfigFlags(ConfigFlags.HiddenWindow);
        InitWindow(d.Width, d.Height, "ProbeTool raylib viewer");
        try
        {
            using var material = new ProbeMaterial { TableHalfExtentM = 0.6f };
            Model model = LoadModel(o.Model!);
            if (model.MeshCount == 0) throw new InvalidDataException($"--model: {o.Model}: raylib loaded no mesh from it");
            RenderTexture2D target = LoadRenderTexture(d.Width, d.Height); // headless: the host's offscreen frame
            try
            {
                Matrix4x4 transform = Placement(model, o);
                var caster = new ProbeCaster(model, transform);
                Directory.CreateDirectory(o.Out);
                int shown = 0;
                byte[]? last = null;
                Pose lastPose = default;
                while (shown < o.Frames && !(!o.Headless && WindowShouldClose()))
                {
                    using var frame = source.Read(out var info);
                    if (frame is null) break;
                    byte[] rgb = frame.ReadBytes();
                    long before = lightProbe.Latest?.Sequence ?? 0;
                    lightProbe.Push(rgb, frame.Width, frame.Height, frame.Width * 3, PushPixelFormat.Rgb8, info.ExposureS, info.Gain, info.TimestampS);
                    // A recorded sequence: wait for this frame's snapshot (a live camera would just draw the latest one).
                    var snapshot = lightProbe.WaitForNewer(before, TimeSpan.FromSeconds(30))
                                   ?? throw new InvalidOperationException($"the probe gave no snapshot: {lightProbe.State} {lightProbe.Error}");
                    if (o.ExposureCycle is { } c && info.Index % c.Length != 0) continue; // the bracket's short frames: for the probe only
                    Pose? pose = snapshot.Result.PoseValid ? snapshot.Result.Pose : info.TruthPose;
                    if (pose is null || !snapshot.HasMap) { Console.WriteLine($"frame {info.Index}: {snapshot.Result.StateName} ({snapshot.Reason}), not shown"); continue; }
                    material.Film = ProbeFrame.FilmOf(response, info.ExposureS, info.Gain);
                    last = rgb;
                    lastPose = pose.Value;
                    material.SetCameraFrame(last, frame.Width, frame.Height);
                    var view = ProbeView.FromPinhole(d.Fx, d.Fy, d.Cx, d.Cy, d.Width, d.Height, pose.Value);
                    material.Update(lightProbe);
                    RenderFrame(material, view, model, transform, caster, o, target);
                    if (o.Headless) SaveFrame(target, Path.Combine(o.Out, $"frame_{shown:D3}.png"));
                    var s = material.Current!;
                    Console.WriteLine($"frame {shown}: {snapshot.Result.StateName}, exposure {info.ExposureS:G3} s, snapshot {s.Sequence}, {s.Lights.Count} lights, {s.GgxLevels.Count} GGX levels" +
                                      (s.Lights.Count > 0 ? $", light 0 ({s.Lights[0].Direction.X:F3}, {s.Lights[0].Direction.Y:F3}, {s.Lights[0].Direction.Z:F3})" : ""));
                    shown++;
                }
                if (shown == 0) throw new InvalidOperationException($"{o.Source}: no frame was tracked and lit");
                if (o.Bench > 0)
                {
                    Bench(material, material.Current!, model, transform, caster, o, target, d, lastPose);
                    benchScene = (last!, lastPose, material.Current!, material.Film, transform);
                }
                Console.WriteLine($"{shown} frames{(o.Headless ? $" in {o.Out}" : "")}");
            }
            finally
            {
                UnloadRenderTexture(target);
                UnloadModel(model);
            }
        }
        finally
        {
            CloseWindow();
        }
        // The same scene with ProbeTool's own renderer, after raylib has let go of its context.
        if (benchScene is { } b) OwnRendererBench.Run(o, d, b.Rgb, b.Pose, b.Snapshot, b.Film, b.Transform);
        return 0;
    }

    /// <summary>The model on the table behind-left of the tag (clear of the ball), base on z = 0.</summary>
    static Matrix4x4 Placement(Model model, ViewerOptions o)
    {
        Matrix4x4 up = o.YUp ? Raymath.MatrixRotateX(MathF.PI / 2) : Matrix4x4.Identity;
        Matrix4x4 scaled = Raymath.MatrixScale(o.Scale, o.Scale, o.Scale) * up;
        BoundingBox box = GetModelBoundingBox(model);
        float minZ = float.MaxValue;
        for (int k = 0; k < 8; k++)
        {
            var c = new Vector3((k & 1) != 0 ? box.Max.X : box.Min.X, (k & 2) != 0 ? box.Max.Y : box.Min.Y, (k & 4) != 0 ? box.Max.Z : box.Min.Z);
            minZ = MathF.Min(minZ, Raymath.Vector3Transform(c, scaled).Z);
        }
        Vector3 at = SampleScenes.Anchor;
        return Raymath.MatrixTranslate(at.X, at.Y, at.Z - minZ) * scaled;
    }

    /// <summary>One frame, the host's way: everything between BeginTextureMode / BeginDrawing and their End.</summary>
    static void RenderFrame(ProbeMaterial material, ProbeView view, Model model, Matrix4x4 transform, ProbeCaster caster,
                            ViewerOptions o, RenderTexture2D target)
    {
        if (o.Headless) BeginTextureMode(target); else BeginDrawing();
        ClearBackground(Color.Black);
        material.RenderShadows([caster]);
        material.DrawBackground(view);
        material.Begin3D(view);
        material.DrawModel(model, transform, o.Surface);
        ProbeMaterial.End3D();
        if (o.Headless) EndTextureMode(); else EndDrawing();
    }

    static void SaveFrame(RenderTexture2D target, string path)
    {
        Image image = LoadImageFromTexture(target.Texture);
        ImageFlipVertical(ref image); // GL rows are bottom-up
        if (!ExportImage(image, path)) throw new IOException($"{path}: raylib could not write the PNG");
        UnloadImage(image);
    }

    /// <summary>Waits for the GPU: reading one pixel of the frame back finishes every command before it.</summary>
    static unsafe void Finish(RenderTexture2D target)
    {
        BeginTextureMode(target);
        byte* p = Rlgl.ReadScreenPixels(1, 1);
        MemFree(p);
        EndTextureMode();
    }

    /// <summary>Median frame time of the last frame rendered again, and the upload time of a snapshot per map size.</summary>
    static void Bench(ProbeMaterial material, ProbeSnapshot snapshot, Model model, Matrix4x4 transform, ProbeCaster caster,
                      ViewerOptions o, RenderTexture2D target, CameraDescription d, Pose pose)
    {
        var view = ProbeView.FromPinhole(d.Fx, d.Fy, d.Cx, d.Cy, d.Width, d.Height, pose);
        var headless = o with { Headless = true };
        double Median(List<double> xs) { xs.Sort(); return xs[xs.Count / 2]; }
        var times = new List<double>();
        for (int i = 0; i < o.Bench + 3; i++)
        {
            long t0 = Stopwatch.GetTimestamp();
            RenderFrame(material, view, model, transform, caster, headless, target);
            Finish(target);
            if (i >= 3) times.Add(Stopwatch.GetElapsedTime(t0).TotalMilliseconds); // 3 warm-up frames
        }
        Console.WriteLine($"bench: frame {d.Width}x{d.Height}, {snapshot.Lights.Count} lights ({Math.Min(snapshot.Lights.Count, material.MaxShadowLights)} shadowed, " +
                          $"{material.ShadowMapSize}^2 maps): median {Median(times):F2} ms over {times.Count} frames (llvmpipe; readback of 1 texel)");
        foreach (int h in new[] { 32, 64, 128, 256, 512 })
        {
            // A snapshot of this map size, every derived map scaled with it (the chain's levels at the shipped snapshot's
            // ratios to its map), so that an upload is the map, the confidence and the chain.
            EquirectMap Map(int height) { var rgb = new float[2 * height * height * 3]; Array.Fill(rgb, 0.5f); return new EquirectMap(2 * height, height, rgb); }
            var conf = new float[2 * h * h];
            Array.Fill(conf, 1f);
            var levels = snapshot.GgxLevels.Select(l => new PrefilteredLevel(l.Roughness, Map(Math.Max(4, h * l.Map.Height / snapshot.EnvHeight)))).ToList();
            var uploads = new List<double>();
            for (int i = 0; i < 12; i++)
            {
                long seq = material.Current!.Sequence + 1;
                var next = snapshot with { Sequence = seq, MapSequence = seq, Environment = Map(h).Rgb, EnvWidth = 2 * h, EnvHeight = h, Confidence = conf, GgxLevels = levels };
                long t0 = Stopwatch.GetTimestamp();
                material.Update(next);
                Finish(target);
                if (i >= 2) uploads.Add(Stopwatch.GetElapsedTime(t0).TotalMilliseconds);
            }
            Console.WriteLine($"bench: upload {2 * h}x{h} map + confidence + {levels.Count} GGX levels ({string.Join(", ", levels.Select(l => $"{l.Map.Width}x{l.Map.Height}"))}): median {Median(uploads):F2} ms over {uploads.Count}");
        }
    }
}

/// <summary>
/// ProbeTool.Rendering's IblRenderer on the scene the raylib bench rendered (same frame, pose, snapshot, model,
/// material, PCF shadows of the same lights at the same map size, no sky occlusion): median frame time without
/// the full-frame readback, so both sides count the same passes.
/// </summary>
static class OwnRendererBench
{
    public static void Run(ViewerOptions o, CameraDescription d, byte[] rgb, Pose pose, ProbeSnapshot snapshot,
                           ProbeTool.Rendering.Film film, Matrix4x4 raylibTransform)
    {
        if (!o.Model!.EndsWith(".obj", StringComparison.OrdinalIgnoreCase)) { Console.WriteLine("bench: ProbeTool.Rendering reads OBJ only: skipped"); return; }
        using var context = new ProbeTool.Rendering.GlContext();
        using var renderer = new ProbeTool.Rendering.IblRenderer(context, d.Width, d.Height);
        renderer.SetCamera(d.Fx, d.Fy, d.Cx, d.Cy, d.Width, d.Height, 0.01, 20);
        renderer.SetPose(pose.Rotation, pose.Translation);
        renderer.SetBackground(rgb, d.Width, d.Height);
        new ProbeTool.Rendering.ProbeUploader(() => snapshot).ApplyTo(renderer);
        renderer.Film = film;
        renderer.Ground = new ProbeTool.Rendering.GroundPlane(0.6f, SkyOcclusion: false);
        renderer.Shadows = new ProbeTool.Rendering.ShadowSettings(ProbeTool.Rendering.ShadowMethod.Pcf, 3, 1024);
        var surface = o.Surface;
        var baseColor = surface.BaseColor ?? new Vector3(0.8f);
        var material = surface.Specular == 0 ? ProbeTool.Rendering.Material.DiffuseOf(baseColor)
                                             : ProbeTool.Rendering.Material.Pbr(baseColor, surface.Roughness ?? 0.5f, surface.Metallic ?? 0f);
        // raylib's matrices act on column vectors; System.Numerics' on row vectors: the transpose.
        renderer.AddObject(ProbeTool.Rendering.Mesh.LoadObj(o.Model), Matrix4x4.Transpose(raylibTransform), material);
        renderer.MeasurePasses = true;
        var times = new List<double>();
        for (int i = 0; i < o.Bench + 3; i++)
        {
            byte[] frame = renderer.RenderRgb();
            if (i >= 3) times.Add(renderer.LastTimings.TotalMs - renderer.LastTimings.ReadbackMs);
            if (i == 0 && o.Headless) ProbeTool.Rendering.Scenes.ScenePlayer.SavePng(Path.Combine(o.Out, "probetool_renderer.png"), frame, d.Width, d.Height);
        }
        times.Sort();
        Console.WriteLine($"bench: ProbeTool.Rendering (IblRenderer, {context.Renderer}) same scene: median {times[times.Count / 2]:F2} ms over {times.Count} frames (passes, readback excluded)");
    }
}
