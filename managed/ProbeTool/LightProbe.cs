using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>State of a <see cref="LightProbe"/>'s native worker (<c>pt_live_state</c>).</summary>
public enum LightProbeState
{
    /// <summary>Processing frames (or waiting for the next).</summary>
    Running = 0,
    /// <summary>The source ended (or <see cref="LightProbeOptions.MaxFrames"/> were read). Bracket frames kept for a tracked member were merged first (as <c>probetool probe</c> does); the last snapshot, with that map, stays.</summary>
    Finished = 1,
    /// <summary>The worker failed; <see cref="LightProbe.Error"/> says why. The last good snapshot stays readable.</summary>
    Faulted = 2,
    /// <summary><see cref="LightProbe.Stop"/> was called.</summary>
    Stopped = 3,
}

/// <summary>Pixel layout of a frame given to <see cref="LightProbe.Push"/> (<c>pt_push_format</c>); 8 bits per channel.</summary>
public enum PushPixelFormat
{
    /// <summary>R, G, B.</summary>
    Rgb8 = 0,
    /// <summary>R, G, B, A (alpha ignored).</summary>
    Rgba8 = 1,
    /// <summary>B, G, R (OpenCV's and many webcam libraries' order).</summary>
    Bgr8 = 2,
    /// <summary>B, G, R, A (alpha ignored).</summary>
    Bgra8 = 3,
    /// <summary>One grey channel.</summary>
    Gray8 = 4,
}

/// <summary>
/// How a <see cref="LightProbe"/> runs (<c>pt_live_options</c> plus the probe's and the source's options);
/// unset properties take the plugin's defaults.
/// </summary>
public sealed record LightProbeOptions
{
    private static readonly Lazy<PtLiveOptions> s_native = new(Defaults, LazyThreadSafetyMode.PublicationOnly);

    /// <summary>The probe's own options (map size, response, checks, HDR weighting, lights), as for <see cref="ProbeTool.Probe"/>.</summary>
    public ProbeOptions Probe { get; init; } = new();
    /// <summary>How a source is opened (<see cref="LightProbe.Open"/> only): exposure, camera size, studio orbit, exposure cycle.</summary>
    public SourceOptions Source { get; init; } = new();
    /// <summary>Order of the SH the snapshots carry (0..8; 2 = SH9).</summary>
    public int ShOrder { get; init; } = s_native.Value.sh_order;
    /// <summary>Perceptual roughness of each prefiltered GGX level (alpha = r^2), each in (0, 1]; empty: no chain. Needs a power-of-two map height.</summary>
    public IReadOnlyList<double> GgxRoughness { get; init; } = DefaultRoughness();
    /// <summary>Rows of the SH irradiance map (0: none).</summary>
    public int IrradianceHeight { get; init; } = s_native.Value.irradiance_height;
    /// <summary>A source that declares its response (frames.json, the studio) sets the probe's, unless <see cref="ProbeOptions.ResponsePath"/> is given.</summary>
    public bool UseSourceResponse { get; init; } = s_native.Value.use_source_response != 0;
    /// <summary>Source mode: stop after this many frames (0: the source's end).</summary>
    public long MaxFrames { get; init; }
    /// <summary>If set, the worker writes one line per frame there (docs/formats.md#framesjsonl); the file is truncated at start.</summary>
    public string? FramesJsonlPath { get; init; }
    /// <summary>
    /// Two cameras (<see cref="LightProbe.OpenTwoCameras"/>, <see cref="LightProbe.ForPushedTwoCameras"/>): if set, the worker
    /// writes one line per scene camera frame there (docs/formats.md#scenejsonl; frames.jsonl gets the environment camera's);
    /// the file is truncated at start. A one-camera probe refuses it.
    /// </summary>
    public string? SceneJsonlPath { get; init; }

    private static unsafe PtLiveOptions Defaults()
    {
        PtLiveOptions o;
        NativeMethods.pt_live_options_defaults(&o);
        return o;
    }

    private static unsafe double[] DefaultRoughness()
    {
        var d = s_native.Value;
        var r = new double[d.ggx_count];
        for (int i = 0; i < r.Length; i++) r[i] = d.ggx_roughness[i];
        return r;
    }

    internal unsafe PtLiveOptions ToNative(nint framesJsonl, nint sceneJsonl)
    {
        if (GgxRoughness.Count > PtLiveOptions.MaxGgxLevels)
            throw new ArgumentException($"GgxRoughness: at most {PtLiveOptions.MaxGgxLevels} levels, got {GgxRoughness.Count}");
        var o = s_native.Value;
        o.struct_size = (uint)sizeof(PtLiveOptions);
        o.sh_order = ShOrder;
        o.ggx_count = GgxRoughness.Count;
        for (int i = 0; i < GgxRoughness.Count; i++) o.ggx_roughness[i] = GgxRoughness[i];
        o.irradiance_height = IrradianceHeight;
        o.use_source_response = UseSourceResponse ? 1 : 0;
        o.max_frames = MaxFrames;
        o.frames_jsonl_path = (byte*)framesJsonl;
        o.scene_jsonl_path = (byte*)sceneJsonl;
        return o;
    }
}

/// <summary>An equirectangular map in M (docs/conventions.md): Width = 2 x Height, RGB floats, row 0 the zenith.</summary>
/// <param name="Width">Texels across.</param>
/// <param name="Height">Rows.</param>
/// <param name="Rgb">Width x Height x 3 floats, row-major.</param>
public sealed record EquirectMap(int Width, int Height, ReadOnlyMemory<float> Rgb);

/// <summary>One level of the GGX split-sum prefiltered chain: the map filtered by the GGX lobe of <paramref name="Roughness"/> (n = v = R).</summary>
/// <param name="Roughness">Perceptual roughness (alpha = roughness^2).</param>
/// <param name="Map">The prefiltered radiance, at the level's own resolution.</param>
public sealed record PrefilteredLevel(double Roughness, EquirectMap Map);

/// <summary>Frames the native worker got, processed and dropped.</summary>
/// <param name="Received">Read from the source or pushed.</param>
/// <param name="Processed">Run through the probe (one snapshot each).</param>
/// <param name="Dropped">Pushed frames replaced before the worker took them, plus the threaded source's own drops.</param>
public readonly record struct LightProbeStatistics(long Received, long Processed, long Dropped);

/// <summary>
/// One consistent state of the light probe, as the native worker published it after a frame. Immutable:
/// the arrays are never written after publication, so a reader holding a snapshot sees all of its
/// fields from the same measurement. Snapshots whose frame did not change the map share its arrays.
/// </summary>
public sealed record ProbeSnapshot
{
    /// <summary>1 for the first snapshot, then +1 per processed frame.</summary>
    public long Sequence { get; init; }
    /// <summary>What the probe made of the frame: state, pose, sphere, age, confidence, per-stage timings.</summary>
    public required ProbeResult Result { get; init; }
    /// <summary>A sentence saying why <see cref="ProbeResult.State"/> is what it is, with the measure behind it.</summary>
    public string Reason { get; init; } = "";
    /// <summary>The source's index of the frame (pushed frames: the push count, from 0).</summary>
    public long FrameIndex { get; init; }
    /// <summary>The frame's capture time, seconds.</summary>
    public double TimestampS => Result.TimestampS;
    /// <summary>The frame's exposure (s, 0: unknown) and gain.</summary>
    public double ExposureS { get; init; }
    /// <inheritdoc cref="ExposureS"/>
    public double Gain { get; init; } = 1;
    /// <summary>The studio's true pose of the frame, when the source knows it.</summary>
    public Pose? TruthPose { get; init; }
    /// <summary>A frame went into the map; before that the maps are empty and the SH and levels too.</summary>
    public bool HasMap { get; init; }
    /// <summary>World map: linear radiance, <see cref="EnvWidth"/> x <see cref="EnvHeight"/> x 3, 0 where never seen.</summary>
    public ReadOnlyMemory<float> Environment { get; init; }
    /// <summary>Map width (2 x height).</summary>
    public int EnvWidth { get; init; }
    /// <summary>Map height.</summary>
    public int EnvHeight { get; init; }
    /// <summary>Per-texel confidence in [0, 1], EnvWidth x EnvHeight.</summary>
    public ReadOnlyMemory<float> Confidence { get; init; }
    /// <summary>Order of <see cref="Sh"/>.</summary>
    public int ShOrder { get; init; }
    /// <summary>Radiance SH of <see cref="ShOrder"/>, confidence-weighted: (order + 1)^2 RGB triples, index l*l + l + m (layout of <see cref="SphericalHarmonics.Project"/>).</summary>
    public ReadOnlyMemory<double> Sh { get; init; }
    /// <summary>The probe's lighting: SH9 of the map (27 doubles), empty with lighting off.</summary>
    public ReadOnlyMemory<double> Sh9 { get; init; }
    /// <summary>SH9 of the ambient (the map with the lights removed), 27 doubles; empty with lighting off.</summary>
    public ReadOnlyMemory<double> AmbientSh9 { get; init; }
    /// <summary>Lights that cast shadows, brightest first, with ids stable from frame to frame.</summary>
    public IReadOnlyList<Light> Lights { get; init; } = [];
    /// <summary>Of the seen texels, the share whose only samples were clipped (their radiance is a lower bound).</summary>
    public double ClippedFraction { get; init; }
    /// <summary>The GGX split-sum prefiltered chain of the map, by increasing roughness (what a renderer's specular term samples).</summary>
    public IReadOnlyList<PrefilteredLevel> GgxLevels { get; init; } = [];
    /// <summary>Irradiance E(n) from <see cref="Sh"/> as an equirect map (what a renderer's diffuse term samples at the normal); null when off.</summary>
    public EquirectMap? Irradiance { get; init; }
    /// <summary>Time the worker spent on SH, chain and irradiance for this map, ms (0: shared with an earlier snapshot).</summary>
    public double DeriveMs { get; init; }
    /// <summary>The sequence of the snapshot whose map this one carries (equal to <see cref="Sequence"/> when the map changed).</summary>
    public long MapSequence { get; init; }
    /// <summary>The worker's counters when the snapshot was published.</summary>
    public LightProbeStatistics Statistics { get; init; }
    /// <summary>
    /// Two cameras (<see cref="LightProbe.OpenTwoCameras"/>): the newest scene camera frame, its pose for rendering and the
    /// environment frame whose map it renders with; the rest of the snapshot is the environment camera's. Null for one
    /// camera and before the first scene frame.
    /// </summary>
    public SceneSnapshot? Scene { get; init; }
}

/// <summary>The newest scene camera frame of a two-camera <see cref="ProbeSnapshot"/> (<c>pt_snapshot_scene</c>).</summary>
/// <param name="FrameIndex">The scene source's index of the frame (pushed: the scene push count, from 0).</param>
/// <param name="TimestampS">Its capture time, seconds.</param>
/// <param name="IsNewest">The snapshot was published for this frame; false: for an environment frame after it (<see cref="SceneFrame.Match"/> then names an older one than the snapshot's map).</param>
/// <param name="TruthPose">The studio's true pose of the frame, when the source knows it.</param>
/// <param name="Frame">Its tracked pose and match.</param>
public sealed record SceneSnapshot(long FrameIndex, double TimestampS, bool IsNewest, Pose? TruthPose, SceneFrame Frame);

/// <summary>
/// The embedding API: the native probe on a native worker thread, on frames of a source the plugin opens
/// (<see cref="Open"/>: a folder with frames.json, a video file, camera:N, studio:HDRI) or frames the app
/// pushes (<see cref="ForPushedFrames"/> and <see cref="Push"/>), publishing a <see cref="ProbeSnapshot"/>
/// after every frame.
/// </summary>
/// <remarks>
/// Threads: <see cref="Latest"/>, <see cref="State"/>, <see cref="Statistics"/>, <see cref="WaitForNewer"/>
/// and <see cref="Push"/> may be called from any thread at any time (<see cref="Latest"/> is one volatile
/// read: no lock, no tearing). <see cref="Updated"/> is raised on the probe's own thread that copies each
/// native snapshot into managed arrays; keep handlers short. <see cref="Stop"/> and <see cref="Dispose"/>
/// from one thread, after the last <see cref="Push"/> has returned. Pushing faster than the probe runs
/// drops frames (counted in <see cref="Statistics"/>): the newest frame is processed, memory stays flat.
/// </remarks>
public sealed class LightProbe : IDisposable
{
    private readonly LiveProbeHandle _handle;
    private readonly Thread _pump;
    private readonly object _gate = new();
    private volatile bool _stopping;
    private ProbeSnapshot? _latest;
    private Exception? _pumpError;

    private LightProbe(LiveProbeHandle handle, bool pushMode, string? source, Vec3? firstBallOfTwo = null, bool twoCameras = false)
    {
        _handle = handle;
        IsTwoCameras = twoCameras;
        _firstBallOfTwo = firstBallOfTwo; // before the pump's first snapshot
        IsPushMode = pushMode;
        Source = source;
        _pump = new Thread(Pump) { IsBackground = true, Name = "ProbeTool light probe snapshots" };
        _pump.Start();
    }

    /// <summary>True for a probe made by <see cref="ForPushedFrames"/>.</summary>
    public bool IsPushMode { get; }

    /// <summary>The source spec given to <see cref="Open"/> (two cameras: the environment camera's), null in push mode.</summary>
    public string? Source { get; }

    /// <summary>True for a probe made by <see cref="OpenTwoCameras"/> or <see cref="ForPushedTwoCameras"/>: its snapshots carry <see cref="ProbeSnapshot.Scene"/>.</summary>
    public bool IsTwoCameras { get; }

    /// <summary>
    /// Opens <paramref name="source"/> natively and starts the probe on it: a folder with frames.json, a
    /// video file, "camera:N" or "studio:HDRI" (filmed by <paramref name="camera"/> unless
    /// <see cref="SourceOptions.StudioCamera"/> is set). <paramref name="camera"/> and <paramref name="rig"/> are copied.
    /// </summary>
    /// <exception cref="NotFoundException">No such device, folder, file or HDRI.</exception>
    /// <exception cref="ProbeToolArgumentException">An option is out of range (the message names it).</exception>
    public static LightProbe Open(string source, CameraModel camera, Rig rig, LightProbeOptions? options = null) =>
        OpenCore(source, camera, rig, null, options);

    /// <summary>
    /// Two cameras: as <see cref="Open"/>, for the environment camera fixed near the ball at
    /// <paramref name="cameraPose"/> (T_cm, <see cref="Rig.EnvironmentCamera"/>'s from <c>calibrate
    /// rig-camera</c>): every frame of <paramref name="source"/> is unwrapped at that pose, the tag is not
    /// searched, so the map keeps updating whatever the scene camera sees. The scene camera's frames go
    /// through a <see cref="SceneCamera"/> (<see cref="SceneCamera.Process(NativeImage, double, LightProbe, double)"/>)
    /// for their rendering pose and the map they render with.
    /// </summary>
    /// <exception cref="ProbeToolArgumentException">The tag's place is outside the camera's image, or an option is out of range.</exception>
    public static LightProbe OpenFixedCamera(string source, CameraModel camera, Rig rig, Pose cameraPose, LightProbeOptions? options = null) =>
        OpenCore(source, camera, rig, cameraPose, options);

    /// <summary>
    /// Two cameras as two sources of one probe: the native worker reads <paramref name="environmentSource"/> (the
    /// environment camera fixed near the ball at <paramref name="environmentPose"/>, which alone feeds the map, as
    /// <see cref="OpenFixedCamera"/>) and <paramref name="sceneSource"/> (the scene camera, tracked for the rendering
    /// pose) and takes their frames in time order, an environment frame first on a tie. Every snapshot carries the
    /// environment camera's map and lights and, in <see cref="ProbeSnapshot.Scene"/>, the newest scene frame matched to
    /// the map after every environment frame at or before it (stale beyond <paramref name="maxEnvironmentAgeS"/>).
    /// <see cref="LightProbeOptions.Source"/> opens both; <see cref="LightProbeOptions.MaxFrames"/> counts both cameras' frames.
    /// </summary>
    /// <exception cref="NotFoundException">No such device, folder or file.</exception>
    /// <exception cref="ProbeToolArgumentException">The tag's place is outside the environment camera's image, or an option is out of range.</exception>
    public static LightProbe OpenTwoCameras(string sceneSource, string environmentSource, CameraModel sceneCamera, CameraModel environmentCamera,
                                            Rig rig, Pose environmentPose, LightProbeOptions? options = null, double maxEnvironmentAgeS = 0.5)
    {
        ArgumentNullException.ThrowIfNull(sceneSource);
        ArgumentNullException.ThrowIfNull(sceneCamera);
        return OpenCore(environmentSource, environmentCamera, rig, environmentPose, options, new SceneSource(sceneSource, sceneCamera, maxEnvironmentAgeS));
    }

    /// <summary>
    /// Two cameras in push mode: <see cref="Push"/> gives the environment camera's frames (at <paramref name="environmentPose"/>),
    /// <see cref="PushScene"/> the scene camera's; snapshots as <see cref="OpenTwoCameras"/>'s. Push both in time order;
    /// when both wait, the worker takes the older first.
    /// </summary>
    public static unsafe LightProbe ForPushedTwoCameras(CameraModel sceneCamera, CameraModel environmentCamera, Rig rig, Pose environmentPose,
                                                        LightProbeOptions? options = null, double maxEnvironmentAgeS = 0.5)
    {
        ArgumentNullException.ThrowIfNull(sceneCamera);
        RefuseSecondSphere(rig);
        options ??= new LightProbeOptions();
        using var strings = new NativeStrings();
        var (r, p, l) = NativeArguments(environmentCamera, rig, options, strings);
        var T = environmentPose.ToNative();
        Status.Check(NativeMethods.pt_live_probe_create_two_cameras(sceneCamera.Handle, environmentCamera.Handle, &r, &T, maxEnvironmentAgeS,
                                                                    &p, &l, out var h));
        return new LightProbe(h, pushMode: true, null, twoCameras: true);
    }

    // Two cameras: the scene camera's source beside the environment camera's.
    private sealed record SceneSource(string Spec, CameraModel Camera, double MaxAgeS);

    private static void RefuseSecondSphere(Rig rig)
    {
        ArgumentNullException.ThrowIfNull(rig);
        if (rig.SecondSphere is not null)
            throw new ArgumentException("rig.SecondSphere: a fixed environment camera feeds one ball; a rig with a second sphere is not supported there", nameof(rig));
    }

    private static unsafe LightProbe OpenCore(string source, CameraModel camera, Rig rig, Pose? fixedPose, LightProbeOptions? options,
                                              SceneSource? scene = null)
    {
        ArgumentNullException.ThrowIfNull(source);
        options ??= new LightProbeOptions();
        using var strings = new NativeStrings();
        var (r, p, l) = NativeArguments(camera, rig, options, strings);
        double[] cycle = options.Source.ExposureCycleS?.ToArray() ?? [];
        bool added = false;
        var studioCamera = options.Source.StudioCamera?.Handle;
        fixed (double* pc = cycle)
        try
        {
            var so = options.Source.ToNative();
            so.exposure_cycle_s = cycle.Length > 0 ? pc : null;
            so.exposure_cycle_count = cycle.Length;
            if (studioCamera is not null)
            {
                studioCamera.DangerousAddRef(ref added);
                so.studio_camera = studioCamera.DangerousGetHandle();
            }
            LiveProbeHandle h;
            if (fixedPose is Pose pose)
            {
                RefuseSecondSphere(rig);
                var T = pose.ToNative();
                if (scene is null)
                    Status.Check(NativeMethods.pt_live_probe_open_fixed_camera(source, &so, camera.Handle, &r, &T, &p, &l, out h));
                else
                    Status.Check(NativeMethods.pt_live_probe_open_two_cameras(scene.Spec, source, &so, scene.Camera.Handle, camera.Handle, &r, &T,
                                                                             scene.MaxAgeS, &p, &l, out h));
            }
            else if (rig.SecondSphere is null)
                Status.Check(NativeMethods.pt_live_probe_open(source, &so, camera.Handle, &r, &p, &l, out h));
            else
            {
                var second = rig.SecondSphere.ToNative();
                Status.Check(NativeMethods.pt_live_probe_open_two_spheres(source, &so, camera.Handle, &r, &second, &p, &l, out h));
            }
            return new LightProbe(h, pushMode: false, source, TwoSpheresOf(rig), twoCameras: scene is not null);
        }
        finally
        {
            if (added) studioCamera!.DangerousRelease();
        }
    }

    /// <summary>A probe that processes the frames the app gives <see cref="Push"/> (frames of <paramref name="camera"/>'s size). <paramref name="camera"/> and <paramref name="rig"/> are copied.</summary>
    /// <exception cref="ProbeToolArgumentException">An option is out of range (the message names it).</exception>
    public static unsafe LightProbe ForPushedFrames(CameraModel camera, Rig rig, LightProbeOptions? options = null)
    {
        options ??= new LightProbeOptions();
        using var strings = new NativeStrings();
        var (r, p, l) = NativeArguments(camera, rig, options, strings);
        LiveProbeHandle h;
        if (rig.SecondSphere is null)
            Status.Check(NativeMethods.pt_live_probe_create(camera.Handle, &r, &p, &l, out h));
        else
        {
            var second = rig.SecondSphere.ToNative();
            Status.Check(NativeMethods.pt_live_probe_create_two_spheres(camera.Handle, &r, &second, &p, &l, out h));
        }
        return new LightProbe(h, pushMode: true, null, TwoSpheresOf(rig));
    }

    // The rig, probe and live options as the ABI takes them; the strings live as long as `strings`.
    private static unsafe (PtRig, PtProbeOptions, PtLiveOptions) NativeArguments(CameraModel camera, Rig rig, LightProbeOptions options,
                                                                                 NativeStrings strings)
    {
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(rig);
        var p = options.Probe.ToNative();
        p.response_path = (byte*)strings.Add(options.Probe.ResponsePath);
        return (rig.ToNative(), p, options.ToNative(strings.Add(options.FramesJsonlPath), strings.Add(options.SceneJsonlPath)));
    }

    /// <summary>
    /// Gives the probe one frame: 8-bit pixels of <paramref name="format"/>, rows <paramref name="stride"/> bytes apart,
    /// the camera model's size; its exposure (s, 0: unknown), gain (1: unity) and capture time (s). The pixels are
    /// copied into the native slot and the call returns at once; a frame still waiting there is replaced (dropped).
    /// Any thread.
    /// </summary>
    /// <exception cref="ProbeToolArgumentException">Wrong size, stride or format; or the probe opened its own source, or stopped.</exception>
    public unsafe void Push(ReadOnlySpan<byte> pixels, int width, int height, int stride, PushPixelFormat format,
                            double exposureS, double gain, double timestampS)
    {
        CheckPushBuffer(pixels, width, height, stride, format);
        fixed (byte* p = pixels)
            Status.Check(NativeMethods.pt_live_probe_push(Handle, p, width, height, (nuint)stride, (int)format, exposureS, gain, timestampS));
    }

    /// <summary>Two cameras in push mode (<see cref="ForPushedTwoCameras"/>): one scene camera frame, as <see cref="Push"/> (the scene camera model's size).</summary>
    /// <exception cref="ProbeToolArgumentException">Wrong size, stride or format; or the probe has no scene camera, reads its own sources, or stopped.</exception>
    public unsafe void PushScene(ReadOnlySpan<byte> pixels, int width, int height, int stride, PushPixelFormat format,
                                 double exposureS, double gain, double timestampS)
    {
        CheckPushBuffer(pixels, width, height, stride, format);
        fixed (byte* p = pixels)
            Status.Check(NativeMethods.pt_live_probe_push_scene(Handle, p, width, height, (nuint)stride, (int)format, exposureS, gain, timestampS));
    }

    // The span holds a frame of that size, stride and format (the native side checks the size against the camera's).
    private static void CheckPushBuffer(ReadOnlySpan<byte> pixels, int width, int height, int stride, PushPixelFormat format)
    {
        ArgumentOutOfRangeException.ThrowIfNegativeOrZero(height);
        ArgumentOutOfRangeException.ThrowIfNegativeOrZero(stride);
        int channels = format switch { PushPixelFormat.Rgba8 or PushPixelFormat.Bgra8 => 4, PushPixelFormat.Gray8 => 1, _ => 3 };
        long needed = (long)stride * (height - 1) + (long)width * channels;
        if (pixels.Length < needed)
            throw new ArgumentException($"pixels: {pixels.Length} bytes, a {width}x{height} {format} frame with stride {stride} needs {needed}");
    }

    /// <summary>
    /// Writes the newest snapshot's lighting as lighting.json (docs/formats.md#lightingjson), as
    /// <see cref="ProbeTool.Probe.WriteLightingJson"/> does for a probe's.
    /// </summary>
    /// <exception cref="NotFoundException">No frame went into the map yet (or lighting is off).</exception>
    public void WriteLightingJson(string path)
    {
        ArgumentNullException.ThrowIfNull(path);
        Status.Check(NativeMethods.pt_live_probe_wait(Handle, 0, 0, out var snapshot));
        using (snapshot)
        {
            if (snapshot.IsInvalid) throw new NotFoundException("light probe: no snapshot yet");
            Status.Check(NativeMethods.pt_snapshot_write_lighting_json(snapshot, path));
        }
    }

    /// <summary>The newest snapshot, or null before the first. Any thread, no lock.</summary>
    public ProbeSnapshot? Latest => Volatile.Read(ref _latest);

    /// <summary>The native worker's state. Any thread.</summary>
    public LightProbeState State => (LightProbeState)Stats().state;

    /// <summary>The worker's failure when <see cref="State"/> is <see cref="LightProbeState.Faulted"/>, else null.</summary>
    public unsafe string? Error
    {
        get
        {
            var s = Stats();
            string e = NativeMethods.ReadFixedString(s.error, PtLiveStats.ErrorCapacity);
            return e.Length > 0 ? e : _pumpError?.Message;
        }
    }

    /// <summary>Frames received, processed and dropped so far. Any thread.</summary>
    public LightProbeStatistics Statistics
    {
        get
        {
            var s = Stats();
            return new LightProbeStatistics(s.received, s.processed, s.dropped);
        }
    }

    /// <summary>Raised on the probe's snapshot thread after each new snapshot; keep handlers short.</summary>
    public event Action<ProbeSnapshot>? Updated;

    /// <summary>
    /// Waits until a snapshot newer than <paramref name="afterSequence"/> is there, or the worker ended and every
    /// snapshot was copied, or the timeout passed; returns <see cref="Latest"/> if it is newer, else null.
    /// </summary>
    public ProbeSnapshot? WaitForNewer(long afterSequence, TimeSpan timeout)
    {
        var deadline = DateTime.UtcNow + timeout;
        lock (_gate)
        {
            while (true)
            {
                var s = Latest;
                if (s is not null && s.Sequence > afterSequence) return s;
                if (!_pump.IsAlive) return null;
                var left = deadline - DateTime.UtcNow;
                if (left <= TimeSpan.Zero) return null;
                Monitor.Wait(_gate, left);
            }
        }
    }

    /// <summary>Waits until the worker is no longer running (source ended, faulted or stopped) and its last snapshot was copied; false on timeout.</summary>
    public bool WaitUntilDone(TimeSpan timeout) => _pump.Join(timeout);

    /// <summary>Stops the native worker (a blocked source read ends first) and the snapshot thread. The last snapshot stays. Idempotent.</summary>
    public void Stop()
    {
        if (_handle.IsClosed) return;
        _stopping = true;
        NativeMethods.pt_live_probe_stop(_handle);
        _pump.Join();
    }

    /// <summary>Stops the probe and frees the native side.</summary>
    public void Dispose()
    {
        Stop();
        _handle.Dispose();
    }

    internal LiveProbeHandle Handle
    {
        get
        {
            ObjectDisposedException.ThrowIf(_handle.IsClosed, this);
            return _handle;
        }
    }

    private unsafe PtLiveStats Stats()
    {
        var s = new PtLiveStats { struct_size = (uint)sizeof(PtLiveStats) };
        Status.Check(NativeMethods.pt_live_probe_stats(Handle, &s));
        return s;
    }

    // Copies each native snapshot into managed arrays once, so that readers never call native code.
    private void Pump()
    {
        long seen = 0;
        try
        {
            while (true)
            {
                if (TakeNewer(ref seen, 0.2)) continue;
                // Nothing newer: done once the worker is (a last snapshot may land between the wait and the state read).
                if (_stopping || (LightProbeState)Stats().state != LightProbeState.Running)
                {
                    while (TakeNewer(ref seen, 0)) { }
                    break;
                }
            }
        }
        catch (Exception e) when (e is ProbeToolException or ObjectDisposedException)
        {
            _pumpError = e; // surfaces through State/Error on the caller's side
        }
        lock (_gate) Monitor.PulseAll(_gate);
    }

    private bool TakeNewer(ref long seen, double timeoutS)
    {
        Status.Check(NativeMethods.pt_live_probe_wait(_handle, seen, timeoutS, out var native));
        using (native)
        {
            if (native.IsInvalid) return false;
            var snapshot = Convert(native, Volatile.Read(ref _latest));
            if (_firstBallOfTwo is { } firstBall) snapshot = snapshot with { Lights = WithNearField(native, snapshot.Lights, firstBall) };
            if (IsTwoCameras) snapshot = snapshot with { Scene = SceneOf(native) };
            if (snapshot.Sequence <= seen) return false;
            seen = snapshot.Sequence;
            Volatile.Write(ref _latest, snapshot);
        }
        lock (_gate) Monitor.PulseAll(_gate);
        Updated?.Invoke(Volatile.Read(ref _latest)!);
        return true;
    }

    // Two spheres: the first ball's centre (where a point light's irradiance holds); null for one ball.
    private readonly Vec3? _firstBallOfTwo;

    private static Vec3? TwoSpheresOf(Rig rig) => rig.SecondSphere is null ? null : rig.SphereCenterM;

    // The snapshot's lights with their near-field evidence (two spheres: point lights have a position).
    private static unsafe Light[] WithNearField(SnapshotHandle h, IReadOnlyList<Light> lights, Vec3 firstBallCenterM)
    {
        var near = new PtLightNearField[Math.Max(1, lights.Count)];
        nuint count = 0;
        fixed (PtLightNearField* pn = near)
            Status.Check(NativeMethods.pt_snapshot_lights_near_field(h, pn, (nuint)near.Length, &count));
        return ProbeTool.Lighting.WithNearField(lights, near.AsSpan(0, Math.Min((int)count, near.Length)), firstBallCenterM).ToArray();
    }

    private static unsafe SceneSnapshot? SceneOf(SnapshotHandle h)
    {
        var s = new PtSnapshotScene { struct_size = (uint)sizeof(PtSnapshotScene) };
        Status.Check(NativeMethods.pt_snapshot_scene_get(h, &s));
        if (s.has_scene == 0) return null;
        return new SceneSnapshot(s.scene_index, s.scene_timestamp_s, s.newest_is_scene != 0, s.has_truth != 0 ? Pose.FromNative(s.truth_T_cm) : null,
                                 SceneCamera.FromNative(s.frame));
    }

    private static unsafe ProbeSnapshot Convert(SnapshotHandle h, ProbeSnapshot? previous)
    {
        var i = new PtSnapshotInfo { struct_size = (uint)sizeof(PtSnapshotInfo) };
        Status.Check(NativeMethods.pt_snapshot_info_get(h, &i));
        var lights = new PtLight[Math.Max(1, i.light_count)];
        nuint count = 0;
        fixed (PtLight* pl = lights)
            Status.Check(NativeMethods.pt_snapshot_lights(h, pl, (nuint)lights.Length, &count));
        var snapshot = new ProbeSnapshot
        {
            Sequence = i.sequence,
            Result = ProbeResult.FromNative(i.result),
            Reason = NativeMethods.ReadFixedString(i.reason, PtSnapshotInfo.ReasonCapacity),
            FrameIndex = i.frame_index,
            ExposureS = i.exposure_s,
            Gain = i.gain,
            TruthPose = i.has_truth != 0 ? Pose.FromNative(i.truth_T_cm) : null,
            HasMap = i.has_map != 0,
            Lights = lights.Take((int)count).Select(Lighting.FromNative).ToArray(),
            ClippedFraction = i.clipped_fraction,
            DeriveMs = i.derive_ms,
            MapSequence = i.map_sequence,
            Statistics = new LightProbeStatistics(i.received, i.processed, i.dropped),
        };
        if (i.has_lighting != 0)
        {
            double[] sh9 = new double[27], ambient = new double[27];
            fixed (double* a = sh9)
            fixed (double* b = ambient)
                Status.Check(NativeMethods.pt_snapshot_sh(h, null, 0, a, b));
            snapshot = snapshot with { Sh9 = sh9, AmbientSh9 = ambient };
        }
        if (i.has_map == 0) return snapshot;
        if (previous is not null && previous.HasMap && previous.MapSequence == i.map_sequence)
            return snapshot with
            {
                // The same native map: share the arrays already copied.
                Environment = previous.Environment, Confidence = previous.Confidence, EnvWidth = previous.EnvWidth,
                EnvHeight = previous.EnvHeight, ShOrder = previous.ShOrder, Sh = previous.Sh, GgxLevels = previous.GgxLevels,
                Irradiance = previous.Irradiance,
            };
        int w = i.env_width, ht = i.env_height;
        var env = new float[w * ht * 3];
        var conf = new float[w * ht];
        fixed (float* pe = env)
        fixed (float* pc = conf)
            Status.Check(NativeMethods.pt_snapshot_maps(h, pe, (nuint)env.Length, pc, (nuint)conf.Length));
        var sh = new double[3 * (i.sh_order + 1) * (i.sh_order + 1)];
        fixed (double* ps = sh)
            Status.Check(NativeMethods.pt_snapshot_sh(h, ps, (nuint)sh.Length, null, null));
        var levels = new PrefilteredLevel[i.ggx_count];
        for (int k = 0; k < levels.Length; k++)
        {
            double roughness;
            int rows;
            Status.Check(NativeMethods.pt_snapshot_ggx_level(h, (nuint)k, &roughness, &rows, null, 0));
            var rgb = new float[2 * rows * rows * 3];
            fixed (float* pr = rgb)
                Status.Check(NativeMethods.pt_snapshot_ggx_level(h, (nuint)k, null, null, pr, (nuint)rgb.Length));
            levels[k] = new PrefilteredLevel(roughness, new EquirectMap(2 * rows, rows, rgb));
        }
        EquirectMap? irradiance = null;
        if (i.irradiance_height > 0)
        {
            int ih = i.irradiance_height;
            var rgb = new float[2 * ih * ih * 3];
            fixed (float* pr = rgb)
                Status.Check(NativeMethods.pt_snapshot_irradiance(h, pr, (nuint)rgb.Length));
            irradiance = new EquirectMap(2 * ih, ih, rgb);
        }
        return snapshot with
        {
            Environment = env, Confidence = conf, EnvWidth = w, EnvHeight = ht, ShOrder = i.sh_order, Sh = sh,
            GgxLevels = levels, Irradiance = irradiance,
        };
    }
}
