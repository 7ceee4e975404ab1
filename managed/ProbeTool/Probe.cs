using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>What the probe made of a frame (<c>pt_probe_state</c>).</summary>
public enum ProbeState
{
    /// <summary>The frame went into the map.</summary>
    Tracking = 0,
    /// <summary>The tag is not in the frame.</summary>
    MarkerLost = 1,
    /// <summary>The tag is partly hidden or cut by the frame's edge.</summary>
    MarkerPartial = 2,
    /// <summary>Part of the sphere's silhouette is off the image.</summary>
    SpherePartlyOutOfFrame = 3,
    /// <summary>The sphere is off the image.</summary>
    SphereOutOfFrame = 4,
    /// <summary>The ball does not look like the map: an occluder, or a change being confirmed (held back).</summary>
    SphereHidden = 5,
    /// <summary>The tag's edges are blurred (motion or focus).</summary>
    Blurred = 6,
    /// <summary>Too little of the sphere is in range, most of it black.</summary>
    TooDark = 7,
    /// <summary>Too little of the sphere is in range, most of it saturated.</summary>
    TooBright = 8,
    /// <summary>The ball's rim contradicts where the rig puts it (the rig's sphere offset is wrong, or the ball moved): refused.</summary>
    SphereMisplaced = 9,
}

/// <summary>Whether frames of different exposures are a bracket (<c>pt_probe_bracket</c>).</summary>
public enum BracketMode
{
    /// <summary>Recognised from the frames' exposures (spread over more than 1/3 stop among the last 16 frames).</summary>
    Auto = 0,
    /// <summary>Always a bracket.</summary>
    On = 1,
    /// <summary>Never: no carried poses.</summary>
    Off = 2,
}

/// <summary>How long each stage of a frame took, milliseconds.</summary>
public readonly record struct ProbeTimings(double TrackMs, double PoseMs, double SphereMs, double ChecksMs, double UnwrapMs,
                                           double AccumulateMs, double TotalMs, double LightingMs = 0);

/// <summary>
/// The probe's newest lighting (<c>pt_probe_lighting</c>, docs/formats.md#lightingjson): SH9 of the
/// whole map and of the ambient (27 radiance coefficients each, layout of
/// <see cref="SphericalHarmonics.Project"/>, marker frame M) and the lights with stable ids.
/// </summary>
/// <param name="Sh9">The map's radiance, texels weighted by confidence.</param>
/// <param name="AmbientSh9">The same with the lights removed.</param>
/// <param name="Lights">Brightest first; ids stay with a light from frame to frame.</param>
public sealed record ProbeLighting(double[] Sh9, double[] AmbientSh9, IReadOnlyList<Light> Lights);

/// <summary>The probe's answer for one frame (<c>pt_probe_result</c>).</summary>
public sealed record ProbeResult
{
    /// <summary>Frames processed before this one.</summary>
    public long Index { get; init; }
    /// <summary>The frame's capture time, seconds.</summary>
    public double TimestampS { get; init; }
    /// <summary>What the probe made of the frame.</summary>
    public ProbeState State { get; init; }
    /// <summary>The name frames.jsonl uses ("tracking", "marker_lost", ...).</summary>
    public string StateName { get; init; } = "";
    /// <summary>The map took this frame.</summary>
    public bool Updated { get; init; }
    /// <summary>The map dropped its history for this frame (a change of scene).</summary>
    public bool Refreshed { get; init; }
    /// <summary>True when <see cref="Pose"/> and the sphere are this frame's.</summary>
    public bool PoseValid { get; init; }
    /// <summary>T_cm of this frame (marker to camera).</summary>
    public Pose Pose { get; init; }
    /// <summary>Projection of the sphere's centre, pixels (x, y).</summary>
    public (double X, double Y) SphereCenterPx { get; init; }
    /// <summary>Equivalent radius of the sphere's silhouette, pixels.</summary>
    public double SphereRadiusPx { get; init; }
    /// <summary>Refined sphere centre in the camera frame, metres.</summary>
    public Vec3 SphereCenterCameraM { get; init; }
    /// <summary>The sphere's centre was refined from its edge in this frame.</summary>
    public bool SphereRefined { get; init; }
    /// <summary>Frames since the last update (-1 before the first).</summary>
    public long AgeFrames { get; init; }
    /// <summary>Seconds since the last update.</summary>
    public double AgeS { get; init; }
    /// <summary>Map coverage times 0.5^(age / half-life), in [0, 1].</summary>
    public double Confidence { get; init; }
    /// <summary>The checks' measures: pattern match of a lost tag, dark and saturated fractions of the sphere, the tag's edge width (px).</summary>
    public double PatternMatch { get; init; }
    /// <inheritdoc cref="PatternMatch"/>
    public double DarkFraction { get; init; }
    /// <inheritdoc cref="PatternMatch"/>
    public double BrightFraction { get; init; }
    /// <inheritdoc cref="PatternMatch"/>
    public double EdgeWidthPx { get; init; }
    /// <summary>This frame's unwrap against the map: median relative change and relative energy change.</summary>
    public double MedianChange { get; init; }
    /// <inheritdoc cref="MedianChange"/>
    public double EnergyChange { get; init; }
    /// <summary>Time of each stage.</summary>
    public ProbeTimings Timings { get; init; }
    /// <summary>Pose and sphere were carried from a tracked frame of a longer exposure (a bracket).</summary>
    public bool PoseHeld { get; init; }
    /// <summary>The tag did not read: the frame is kept for its bracket's tracked member (merged when it comes, or by <see cref="Probe.Flush"/>).</summary>
    public bool Deferred { get; init; }
    /// <summary>Kept frames merged with this frame's pose.</summary>
    public int DeferredMerged { get; init; }
    /// <summary>A bracket is recognised from the exposures (or forced).</summary>
    public bool Bracket { get; init; }
    /// <summary>The bracket's distinct exposures (1 without).</summary>
    public int BracketLength { get; init; }
    /// <summary>Median max-channel code of the sphere's pixels (0: not located).</summary>
    public int BallMedianCode { get; init; }
    /// <summary><see cref="ProbeOptions.AutoExposure"/>: the exposure proposed for the next frame, seconds (0: none).</summary>
    public double NextExposureS { get; init; }
    /// <summary>Share of the compared map where this frame's unwrap disagrees with it beyond its noise (frames.jsonl <c>map_change</c>; 0: none compared).</summary>
    public double MapChange { get; init; }
    /// <summary>The changed part is a change of the scene (a light moved or switched, frames.jsonl <c>map_changing</c>): its texels forgot their history, <see cref="Confidence"/> is scaled by 0.25 for this frame.</summary>
    public bool MapChanging { get; init; }

    internal static unsafe ProbeResult FromNative(in PtProbeResult r) => new()
    {
        Index = r.index,
        TimestampS = r.timestamp_s,
        State = (ProbeState)r.state,
        StateName = NativeMethods.FromUtf8(NativeMethods.pt_probe_state_name(r.state)),
        Updated = r.updated != 0,
        Refreshed = r.refreshed != 0,
        PoseValid = r.pose_valid != 0,
        Pose = r.pose_valid != 0 ? Pose.FromNative(r.pose) : Pose.Identity,
        SphereCenterPx = (r.sphere_center_px[0], r.sphere_center_px[1]),
        SphereRadiusPx = r.sphere_radius_px,
        SphereCenterCameraM = new Vec3(r.sphere_center_c_m[0], r.sphere_center_c_m[1], r.sphere_center_c_m[2]),
        SphereRefined = r.sphere_refined != 0,
        AgeFrames = r.age_frames,
        AgeS = r.age_s,
        Confidence = r.confidence,
        PatternMatch = r.pattern_match,
        DarkFraction = r.dark_fraction,
        BrightFraction = r.bright_fraction,
        EdgeWidthPx = r.edge_width_px,
        MedianChange = r.median_change,
        EnergyChange = r.energy_change,
        Timings = new ProbeTimings(r.timings.track_ms, r.timings.pose_ms, r.timings.sphere_ms, r.timings.checks_ms,
                                   r.timings.unwrap_ms, r.timings.accumulate_ms, r.timings.total_ms, r.timings.lighting_ms),
        PoseHeld = r.pose_held != 0,
        Deferred = r.deferred != 0,
        DeferredMerged = r.deferred_merged,
        Bracket = r.bracket != 0,
        BracketLength = r.bracket_length,
        BallMedianCode = r.ball_median_code,
        NextExposureS = r.next_exposure_s,
        MapChange = r.map_change,
        MapChanging = r.map_changing != 0,
    };
}

/// <summary>
/// How the probe works (<c>pt_probe_options</c>); unset properties take the plugin's defaults.
/// </summary>
public sealed record ProbeOptions
{
    private static readonly Lazy<PtProbeOptions> s_native = new(Defaults, LazyThreadSafetyMode.PublicationOnly);
    private static PtProbeOptions D => s_native.Value;

    /// <summary>Rows of the world map (width 2 x height).</summary>
    public int EnvHeight { get; init; } = D.env_height;
    /// <summary>Response curve of the frames' codes.</summary>
    public Response Response { get; init; } = Response.FromNative(D.response);
    /// <summary>Unwrap: texels more grazing than this cosine get no confidence.</summary>
    public double MinCosIncidence { get; init; } = D.min_cos_incidence;
    /// <summary>Unwrap threads (0: all cores).</summary>
    public int Threads { get; init; } = D.threads;
    /// <summary>A texel's weight halves in this many good frames.</summary>
    public double HalfLifeFrames { get; init; } = D.half_life_frames;
    /// <summary>Large change: median relative luminance change above this.</summary>
    public double RefreshMedianChange { get; init; } = D.refresh_median_change;
    /// <summary>Large change: relative energy change above this.</summary>
    public double RefreshEnergyChange { get; init; } = D.refresh_energy_change;
    /// <summary>Agreeing changed frames before the history is dropped.</summary>
    public int RefreshFrames { get; init; } = D.refresh_frames;
    /// <summary>Tag edge width (10-90 %, pixels) above which a frame is blurred.</summary>
    public double MaxEdgeWidthPx { get; init; } = D.max_edge_width_px;
    /// <summary>Too dark / too bright only when fewer of the sphere's pixels than this are in range (above <see cref="DarkCode"/>, below <see cref="BrightCode"/>); in a bracket, when none is.</summary>
    public double MinUsableFraction { get; init; } = D.min_usable_fraction;
    /// <summary>Stricter: too dark above this fraction of the sphere at or below <see cref="DarkCode"/> (1: off).</summary>
    public double MaxDarkFraction { get; init; } = D.max_dark_fraction;
    /// <inheritdoc cref="MaxDarkFraction"/>
    public int DarkCode { get; init; } = D.dark_code;
    /// <summary>Stricter: too bright above this fraction of the sphere at or above <see cref="BrightCode"/> (1: off).</summary>
    public double MaxBrightFraction { get; init; } = D.max_bright_fraction;
    /// <inheritdoc cref="MaxBrightFraction"/>
    public int BrightCode { get; init; } = D.bright_code;
    /// <summary>A tag not found but with this much of its pattern showing is partly hidden (else lost).</summary>
    public double MinPatternMatch { get; init; } = D.min_pattern_match;
    /// <summary>Fit the sphere's edge every frame.</summary>
    public bool RefineSphere { get; init; } = D.refine_sphere != 0;
    /// <summary>A response.json (calibrated table, or parametric) that replaces <see cref="Response"/>; read at create.</summary>
    public string? ResponsePath { get; init; }
    /// <summary>The too dark / too bright checks; off for an exposure cycle (the short exposure is meant to be dark).</summary>
    public bool CheckExposure { get; init; } = D.check_exposure != 0;
    /// <summary>Weight each channel by the hat of its codes in the map's blend (HDR merge of exposures).</summary>
    public bool HdrWeighting { get; init; } = D.hdr_weighting != 0;
    /// <summary>SH9, lights and their ids after each update (<see cref="Probe.Lighting"/>).</summary>
    public bool Lighting { get; init; } = D.lighting != 0;
    /// <summary>How the lights are found.</summary>
    public LightMethod LightMethod { get; init; } = (LightMethod)D.light_method;
    /// <summary>
    /// N &gt; 0: a frame whose tag is not found, shorter than a tracked one and at most N frames from it,
    /// takes that frame's pose (a bracket's short exposures; a bracket of n exposures: n - 1); 0: the recognised bracket's length - 1.
    /// </summary>
    public int BracketHoldFrames { get; init; } = D.bracket_hold_frames;
    /// <summary>Whether frames of different exposures are merged as a bracket (carried poses).</summary>
    public BracketMode Bracket { get; init; } = (BracketMode)D.bracket;
    /// <summary>Propose <see cref="ProbeResult.NextExposureS"/> from the sphere's pixels (a live source's exposure loop, with an automatic bracket).</summary>
    public bool AutoExposure { get; init; } = D.auto_exposure != 0;

    private static unsafe PtProbeOptions Defaults()
    {
        var o = new PtProbeOptions();
        NativeMethods.pt_probe_options_defaults(&o);
        return o;
    }

    internal unsafe PtProbeOptions ToNative()
    {
        var o = Defaults();
        o.struct_size = (uint)sizeof(PtProbeOptions);
        o.env_height = EnvHeight;
        o.response = Response.ToNative();
        o.min_cos_incidence = MinCosIncidence;
        o.threads = Threads;
        o.half_life_frames = HalfLifeFrames;
        o.refresh_median_change = RefreshMedianChange;
        o.refresh_energy_change = RefreshEnergyChange;
        o.refresh_frames = RefreshFrames;
        o.max_edge_width_px = MaxEdgeWidthPx;
        o.max_dark_fraction = MaxDarkFraction;
        o.dark_code = DarkCode;
        o.max_bright_fraction = MaxBrightFraction;
        o.bright_code = BrightCode;
        o.min_pattern_match = MinPatternMatch;
        o.refine_sphere = RefineSphere ? 1 : 0;
        o.check_exposure = CheckExposure ? 1 : 0;
        o.hdr_weighting = HdrWeighting ? 1 : 0;
        o.lighting = Lighting ? 1 : 0;
        o.light_method = (int)LightMethod;
        o.bracket_hold_frames = BracketHoldFrames;
        o.bracket = (int)Bracket;
        o.min_usable_fraction = MinUsableFraction;
        o.auto_exposure = AutoExposure ? 1 : 0;
        return o;
    }
}

/// <summary>
/// The live light probe (<c>pt_probe</c>): per frame it tracks the tag, poses, locates the
/// sphere, checks the frame, unwraps and blends it into a world environment map. A frame that
/// fails a check leaves the map untouched; <see cref="ProbeResult.State"/> says why.
/// </summary>
/// <remarks>One probe per video stream. Not thread-safe: serialise calls.</remarks>
public sealed class Probe : IDisposable
{
    private readonly ProbeHandle _handle;
    private readonly Vec3 _firstBallCenterM; // where a point light's irradiance holds (Light.ReferenceM)

    private Probe(ProbeHandle handle, ProbeOptions options, Vec3 firstBallCenterM)
    {
        _handle = handle;
        Options = options;
        _firstBallCenterM = firstBallCenterM;
    }

    /// <summary>The options the probe was created with.</summary>
    public ProbeOptions Options { get; }

    internal ProbeHandle Handle
    {
        get
        {
            ObjectDisposedException.ThrowIf(_handle.IsClosed, this);
            return _handle;
        }
    }

    /// <summary>A probe for frames of <paramref name="camera"/> filming <paramref name="rig"/>; both are copied.</summary>
    /// <exception cref="ProbeToolArgumentException">An option is out of range (the message names it).</exception>
    public static unsafe Probe Create(CameraModel camera, Rig rig, ProbeOptions? options = null)
    {
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(rig);
        options ??= new ProbeOptions();
        var r = rig.ToNative();
        var o = options.ToNative();
        using var strings = new NativeStrings();
        o.response_path = (byte*)strings.Add(options.ResponsePath);
        Status.Check(NativeMethods.pt_probe_create(camera.Handle, &r, &o, out var h));
        if (rig.SecondSphere is not null)
        {
            var second = rig.SecondSphere.ToNative();
            var status = NativeMethods.pt_probe_set_second_sphere(h, &second);
            if (status != PtStatus.Ok) h.Dispose();
            Status.Check(status);
        }
        return new Probe(h, options, rig.SphereCenterM);
    }

    /// <summary>
    /// Two cameras: a probe for a camera that does not move (the environment camera), every frame
    /// unwrapped at <paramref name="cameraPose"/> (T_cm; <see cref="Rig.EnvironmentCamera"/>'s, from
    /// <c>calibrate rig-camera</c>): the tag is not searched, the blur check is off. The map keeps
    /// updating whatever the scene camera sees; <see cref="MatchSceneFrame"/> says which of its
    /// frames a scene frame renders with.
    /// </summary>
    /// <exception cref="ProbeToolArgumentException">The tag's place is outside the camera's image, or an option is out of range.</exception>
    public static unsafe Probe CreateFixedCamera(CameraModel camera, Rig rig, Pose cameraPose, ProbeOptions? options = null)
    {
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(rig);
        options ??= new ProbeOptions();
        var r = rig.ToNative();
        var o = options.ToNative();
        var pose = cameraPose.ToNative();
        using var strings = new NativeStrings();
        o.response_path = (byte*)strings.Add(options.ResponsePath);
        Status.Check(NativeMethods.pt_probe_create_fixed_camera(camera.Handle, &r, &pose, &o, out var h));
        return new Probe(h, options, rig.SphereCenterM);
    }

    /// <summary>
    /// Two cameras: which frame of this (environment) probe a scene frame at
    /// <paramref name="sceneTimestampS"/> renders with. Rule (latest): frames are fed in time order, an
    /// environment frame before a scene frame of the same time; the scene frame uses the map as it
    /// is after every environment frame at or before its time. Stale beyond <paramref name="maxAgeS"/>.
    /// </summary>
    public unsafe SceneMatch MatchSceneFrame(double sceneTimestampS, double maxAgeS)
    {
        var m = new PtSceneMatch { struct_size = (uint)sizeof(PtSceneMatch) };
        Status.Check(NativeMethods.pt_probe_match_scene_frame(Handle, sceneTimestampS, maxAgeS, &m));
        return new SceneMatch(m.has_map != 0, m.environment_index, m.environment_timestamp_s, m.age_s, m.stale != 0);
    }

    /// <summary>
    /// One frame: 8-bit RGB of the camera's size, its capture time (s), exposure (s; 0: unknown)
    /// and gain (1: unity). A failed check is not an exception: see the result's state.
    /// </summary>
    public unsafe ProbeResult Process(NativeImage frame, double timestampS, double exposureS, double gain = 1)
    {
        ArgumentNullException.ThrowIfNull(frame);
        var r = new PtProbeResult { struct_size = (uint)sizeof(PtProbeResult) };
        Status.Check(NativeMethods.pt_probe_process(Handle, frame.Handle, timestampS, exposureS, gain, &r));
        return ProbeResult.FromNative(r);
    }

    /// <summary>A copy of the world map: float RGB, linear radiance, 0 where never seen. The caller owns it.</summary>
    public NativeImage Environment()
    {
        Status.Check(NativeMethods.pt_probe_environment(Handle, out var h));
        return NativeImage.Adopt(h);
    }

    /// <summary>A copy of the map's confidence: float, 1 channel, [0, 1]. The caller owns it.</summary>
    public NativeImage Confidence()
    {
        Status.Check(NativeMethods.pt_probe_confidence(Handle, out var h));
        return NativeImage.Adopt(h);
    }

    /// <summary>The paper's view-space sphere map (size x size, float RGB) from the last good camera direction.</summary>
    /// <exception cref="NotFoundException">No good frame yet.</exception>
    public NativeImage SphereMap(int size)
    {
        Status.Check(NativeMethods.pt_probe_sphere_map(Handle, size, out var h));
        return NativeImage.Adopt(h);
    }

    /// <summary>The newest lighting (after the last frame that went into the map), or null before the first (or with lighting off).</summary>
    public unsafe ProbeLighting? Lighting()
    {
        var sh9 = new double[SphericalHarmonics.CoefficientCount];
        var ambient = new double[SphericalHarmonics.CoefficientCount];
        var lights = new PtLight[16];
        nuint count = 0;
        for (;;)
        {
            PtStatus status;
            fixed (PtLight* pl = lights)
            fixed (double* ps = sh9)
            fixed (double* pa = ambient)
                status = NativeMethods.pt_probe_lighting(Handle, pl, (nuint)lights.Length, &count, ps, pa);
            if (status == PtStatus.NotFound)
                return null;
            if (status == PtStatus.BufferTooSmall && (int)count > lights.Length)
            {
                lights = new PtLight[(int)count];
                continue;
            }
            Status.Check(status);
            break;
        }
        var result = lights.Take((int)count).Select(ProbeTool.Lighting.FromNative).ToList();
        // The near-field evidence, in the same order (two spheres; unpaired otherwise).
        var near = new PtLightNearField[Math.Max(1, result.Count)];
        nuint nearCount = 0;
        fixed (PtLightNearField* pn = near)
            Status.Check(NativeMethods.pt_probe_lights_near_field(Handle, pn, (nuint)near.Length, &nearCount));
        result = ProbeTool.Lighting.WithNearField(result, near.AsSpan(0, Math.Min((int)nearCount, near.Length)), _firstBallCenterM);
        return new ProbeLighting(sh9, ambient, result);
    }

    /// <summary>Writes the newest lighting as lighting.json (docs/formats.md#lightingjson).</summary>
    /// <exception cref="NotFoundException">No frame went into the map yet.</exception>
    public void WriteLightingJson(string path)
    {
        ArgumentNullException.ThrowIfNull(path);
        Status.Check(NativeMethods.pt_probe_write_lighting_json(Handle, path));
    }

    /// <summary>Appends one line for the last processed frame to a frames.jsonl (docs/formats.md#framesjsonl), written natively.</summary>
    /// <param name="path">The file (created if missing).</param>
    /// <param name="frameIndex">The source's index of that frame (<see cref="FrameInfo.Index"/>).</param>
    public void AppendFrameJsonl(string path, long frameIndex)
    {
        ArgumentNullException.ThrowIfNull(path);
        Status.Check(NativeMethods.pt_probe_append_frame_jsonl(Handle, frameIndex, path));
    }

    /// <summary>Drops the map and the last good state.</summary>
    public void Reset() => Status.Check(NativeMethods.pt_probe_reset(Handle));

    /// <summary>
    /// The end of a recording: frames still kept for a bracket's tracked member (<see cref="ProbeResult.Deferred"/>)
    /// are merged with the last tracked pose. Returns how many went into the map.
    /// </summary>
    public unsafe int Flush()
    {
        int merged;
        Status.Check(NativeMethods.pt_probe_flush(Handle, &merged));
        return merged;
    }

    /// <inheritdoc/>
    public void Dispose() => _handle.Dispose();
}

/// <summary>Which environment frame a scene frame renders with (<c>pt_scene_match</c>, <see cref="Probe.MatchSceneFrame"/>).</summary>
/// <param name="HasMap">An environment frame went into the map at or before the scene frame.</param>
/// <param name="EnvironmentIndex">The newest such frame's index in the environment stream; -1 without.</param>
/// <param name="EnvironmentTimestampS">Its timestamp, seconds.</param>
/// <param name="AgeS">The scene frame's time minus its time.</param>
/// <param name="Stale">Older than the maximum age asked for, or no map yet.</param>
public sealed record SceneMatch(bool HasMap, long EnvironmentIndex, double EnvironmentTimestampS, double AgeS, bool Stale);
