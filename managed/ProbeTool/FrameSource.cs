using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>How <see cref="FrameSource.Open"/> opens a source (<c>pt_source_options</c>); unset properties take the plugin's defaults.</summary>
public sealed record SourceOptions
{
    private static readonly Lazy<PtSourceOptions> s_native = new(NativeDefaults.Source, LazyThreadSafetyMode.PublicationOnly);
    private static PtSourceOptions D => s_native.Value;

    /// <summary>Camera: &gt; 0 sets the exposure (s) with auto exposure off; studio: &gt; 0 films at it (without a cycle); video: the exposure the frames report (0: unknown).</summary>
    public double ExposureS { get; init; } = D.exposure_s;
    /// <summary>Camera: &gt;= 0 sets the gain (driver units); -1 leaves it.</summary>
    public double Gain { get; init; } = D.gain;
    /// <summary>Camera: requested size (0: the driver's).</summary>
    public int Width { get; init; } = D.width;
    /// <inheritdoc cref="Width"/>
    public int Height { get; init; } = D.height;
    /// <summary>Camera: requested rate; studio: the timestamps' rate.</summary>
    public double Fps { get; init; } = D.fps;
    /// <summary>Studio: the camera filming (null: 640x480, 60 deg).</summary>
    public CameraModel? StudioCamera { get; init; }
    /// <summary>Studio: the rig filmed, with its <see cref="Rig.SecondSphere"/> on its own post when it has one (near-field lamps: the spec's <c>?point-light=X,Y,Z,R,L</c>).</summary>
    public Rig StudioRig { get; init; } = new();
    /// <summary>Studio: frames along the orbit.</summary>
    public int StudioFrameCount { get; init; } = D.studio_frame_count;
    /// <summary>Studio: run the orbit back and forth without end.</summary>
    public bool StudioLoop { get; init; } = D.studio_loop != 0;
    /// <summary>Studio: film the idealised world (every effect of the realistic one off).</summary>
    public bool StudioIdeal { get; init; }
    /// <summary>Capture on its own thread; live sources then keep only the newest frame when the reader lags.</summary>
    public bool Threaded { get; init; } = D.threaded != 0;
    /// <summary>
    /// An exposure cycle (seconds). Camera: auto exposure off, the exposure stepped before each frame
    /// (drivers that apply it a frame late mislabel frames); studio: frame i at exposure i mod count;
    /// video: frame i labelled with exposure i mod count (a bracket filmed as a video).
    /// </summary>
    public IReadOnlyList<double>? ExposureCycleS { get; init; }

    /// <summary>The native struct without the borrowed pointers (studio camera, exposure cycle), which the caller sets.</summary>
    internal unsafe PtSourceOptions ToNative()
    {
        var o = new PtSourceOptions();
        NativeMethods.pt_source_options_defaults(&o);
        o.struct_size = (uint)sizeof(PtSourceOptions);
        o.exposure_s = ExposureS;
        o.gain = Gain;
        o.width = Width;
        o.height = Height;
        o.fps = Fps;
        o.studio_rig = StudioRig.ToNative();
        if (StudioRig.SecondSphere is not null)
            o.studio_second_sphere = StudioRig.SecondSphere.ToNative();
        o.studio_frame_count = StudioFrameCount;
        o.studio_loop = StudioLoop ? 1 : 0;
        o.studio_ideal = StudioIdeal ? 1 : 0;
        o.threaded = Threaded ? 1 : 0;
        return o;
    }
}

/// <summary>What a source says about a frame (<c>pt_frame_info</c>).</summary>
/// <param name="Index">Capture order; gaps are dropped frames.</param>
/// <param name="TimestampS">Capture time, seconds (a folder: as its frames.json has it; else from the first frame).</param>
/// <param name="ExposureS">Exposure time, seconds (0: unknown).</param>
/// <param name="Gain">Linear sensor gain.</param>
/// <param name="TruthPose">The studio's (or truth/poses.json's) T_cm, when known.</param>
public readonly record struct FrameInfo(long Index, double TimestampS, double ExposureS, double Gain, Pose? TruthPose);

/// <summary>
/// Frames from a camera ("camera:N"), the synthetic studio ("studio:HDRI"), a folder with
/// frames.json or a video file (<c>pt_source</c>). Disposing stops the capture thread.
/// </summary>
public sealed class FrameSource : IDisposable
{
    private readonly SourceHandle _handle;

    private FrameSource(SourceHandle handle, string spec)
    {
        _handle = handle;
        Spec = spec;
    }

    /// <summary>The string the source was opened with.</summary>
    public string Spec { get; }

    private SourceHandle Handle
    {
        get
        {
            ObjectDisposedException.ThrowIf(_handle.IsClosed, this);
            return _handle;
        }
    }

    /// <summary>Opens a source.</summary>
    /// <exception cref="NotFoundException">No such device, folder, file or HDRI.</exception>
    /// <exception cref="ProbeToolFormatException">frames.json or the video cannot be read (the message names the field).</exception>
    public static unsafe FrameSource Open(string spec, SourceOptions? options = null)
    {
        ArgumentNullException.ThrowIfNull(spec);
        options ??= new SourceOptions();
        var o = options.ToNative();
        bool added = false;
        var camera = options.StudioCamera?.Handle;
        double[] cycle = options.ExposureCycleS?.ToArray() ?? [];
        fixed (double* pc = cycle)
        try
        {
            o.exposure_cycle_s = cycle.Length > 0 ? pc : null;
            o.exposure_cycle_count = cycle.Length;
            if (camera is not null)
            {
                camera.DangerousAddRef(ref added);
                o.studio_camera = camera.DangerousGetHandle();
            }
            Status.Check(NativeMethods.pt_source_open(spec, &o, out var h));
            return new FrameSource(h, spec);
        }
        finally
        {
            if (added)
                camera!.DangerousRelease();
        }
    }

    /// <summary>The next frame (8-bit RGB, the caller owns it), or null at the end of a finite source. Blocks until one is there.</summary>
    public unsafe NativeImage? Read(out FrameInfo info)
    {
        var i = new PtFrameInfo { struct_size = (uint)sizeof(PtFrameInfo) };
        Status.Check(NativeMethods.pt_source_read(Handle, out var h, &i));
        if (h.IsInvalid)
        {
            h.Dispose();
            info = default;
            return null;
        }
        info = new FrameInfo(i.index, i.timestamp_s, i.exposure_s, i.gain, i.has_truth != 0 ? Pose.FromNative(i.truth_T_cm) : null);
        return NativeImage.Adopt(h);
    }

    /// <summary>The response curve the source declares (frames.json, the studio), or null.</summary>
    public unsafe Response? Response
    {
        get
        {
            PtResponse r;
            int known;
            Status.Check(NativeMethods.pt_source_response(Handle, &r, &known));
            return known != 0 ? ProbeTool.Response.FromNative(r) : null;
        }
    }

    /// <summary>Frames the source holds (a folder's frames.json), or null when it cannot tell (video, camera, studio).</summary>
    public unsafe long? FrameCount
    {
        get
        {
            long n;
            Status.Check(NativeMethods.pt_source_frame_count(Handle, &n));
            return n >= 0 ? n : null;
        }
    }

    /// <summary>Frames overwritten unread so far (threaded live sources).</summary>
    public unsafe long Dropped
    {
        get
        {
            long d;
            Status.Check(NativeMethods.pt_source_dropped(Handle, &d));
            return d;
        }
    }

    /// <summary>
    /// Sets the exposure (seconds) of the next frames, as a camera's driver would (camera:N: auto exposure off;
    /// studio: replaces its cycle). The next frame may still carry the old one; frames report what they were
    /// taken at. False where the source cannot (folders, videos).
    /// </summary>
    public unsafe bool SetExposure(double exposureS)
    {
        int applied;
        Status.Check(NativeMethods.pt_source_set_exposure(Handle, exposureS, &applied));
        return applied != 0;
    }

    /// <inheritdoc/>
    public void Dispose() => _handle.Dispose();
}
