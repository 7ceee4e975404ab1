using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>What holds the studio's ball (<c>pt_support</c>).</summary>
public enum StudioSupport
{
    /// <summary>Nothing: the ball floats, or rests on the table when its centre is one radius above it.</summary>
    None = 0,
    /// <summary>A thin dark post.</summary>
    Post = 1,
    /// <summary>A short wide dark tube the ball sits in.</summary>
    Ring = 2,
}

/// <summary>
/// How the synthetic studio renders (<c>pt_studio_options</c>). Properties left unset take the
/// plugin's defaults (<c>pt_studio_options_defaults</c>).
/// </summary>
public sealed record StudioOptions
{
    // The native defaults, fetched on first use; a failed load is not cached (PublicationOnly).
    private static readonly Lazy<PtStudioOptions> s_native = new(NativeDefaults.Studio, LazyThreadSafetyMode.PublicationOnly);
    private static PtStudioOptions D => s_native.Value;

    /// <summary>Equirectangular EXR used as the world (rows map to docs/conventions.md: row 0 = zenith +z).</summary>
    public string? HdriPath { get; init; } = HdriOf(D);

    /// <summary>Rotation of the HDRI about +z, degrees.</summary>
    public double EnvRotationDeg { get; init; } = D.env_rotation_deg;

    /// <summary>Multiplies the HDRI's radiance.</summary>
    public double EnvScale { get; init; } = D.env_scale;

    /// <summary>The tag and the sphere.</summary>
    public Rig Rig { get; init; } = Rig.FromNative(D.rig);

    /// <summary>Linear RGB albedo of the Lambertian table in the plane z = 0.</summary>
    public Rgb TableAlbedo { get; init; } = AlbedoOf(D);

    /// <summary>Half edge of the square table around the tag, metres.</summary>
    public double TableHalfExtentM { get; init; } = D.table_half_extent_m;

    /// <summary>Sensor gain: a pixel reads L x exposure x gain before the response curve and clipping.</summary>
    public double Gain { get; init; } = D.gain;

    /// <summary>Camera response applied to the linear value.</summary>
    public Response Response { get; init; } = Response.FromNative(D.response);

    /// <summary>Read noise, standard deviation in linear [0,1] units.</summary>
    public double NoiseSigma { get; init; } = D.noise_sigma;

    /// <summary>Shot noise: variance = ShotNoise x linear value.</summary>
    public double ShotNoise { get; init; } = D.shot_noise;

    /// <summary>n x n rays per pixel, 1..4.</summary>
    public int Supersampling { get; init; } = D.supersampling;

    /// <summary>Worker threads; 0 uses all cores.</summary>
    public int Threads { get; init; } = D.threads;

    /// <summary>
    /// Rays the sphere reflects onto the table see the table, the tag and the sphere's shadow as
    /// a camera ray does, times the reflectance (what <see cref="Calibration.CalibrateReflectance"/>
    /// measures), and the truth environment holds the table below the horizon, as the sphere's
    /// centre sees it. On by default; off: the mirror shows the HDRI only.
    /// </summary>
    public bool MirrorReflectsTable { get; init; } = D.mirror_reflects_table != 0;

    /// <summary>What holds the ball (default a post): a dark vertical cylinder from the table up to the ball, seen directly and in the mirror.</summary>
    public StudioSupport Support { get; init; } = (StudioSupport)D.support;

    /// <summary>The support's radius, metres; 0: the kind's default (post 4 mm, ring 0.8 x the sphere's radius).</summary>
    public double SupportRadiusM { get; init; } = D.support_radius_m;

    /// <summary>The support's Lambertian albedo (default 0.05).</summary>
    public Rgb SupportAlbedo { get; init; } = SupportAlbedoOf(D);

    /// <summary>The camera and the person behind it are mirrored near the ball's centre (on by default; never in the truth).</summary>
    public bool CameraBody { get; init; } = D.camera_body != 0;

    /// <summary>Vignetting strength s in [0, 1]: each pixel's radiance x (1 - s (1 - cos^4 a)), a its ray's angle from the optical axis.</summary>
    public double Vignetting { get; init; } = D.vignetting;

    /// <summary>Lateral chromatic aberration k: the red image magnified by 1 + k, the blue by 1 - k about the principal point (|k| &lt;= 0.02).</summary>
    public double ChromaticAberration { get; init; } = D.chromatic_aberration;

    /// <summary>Auto white balance drift in sequences: red and blue gains 1 + a sin(2 pi i / P + phase), a this amplitude in [0, 0.5].</summary>
    public double WhiteBalanceDrift { get; init; } = D.white_balance_drift;

    /// <summary>The white balance drift's period P, frames.</summary>
    public double WhiteBalancePeriodFrames { get; init; } = D.white_balance_period_frames;

    /// <summary>A sequence's frame averages the orbit's poses over its exposure (needs <see cref="Supersampling"/> &gt;= 2).</summary>
    public bool MotionBlur { get; init; } = D.motion_blur != 0;

    /// <summary>Optical blur: a Gaussian PSF of this sigma in pixels, in linear light before encoding, in [0, 5] (default 0: none).</summary>
    public double LensBlurPx { get; init; } = D.lens_blur_px;

    /// <summary>
    /// Near-field lights (scene content, which <see cref="Ideal"/> keeps): emitting spheres at known places
    /// (<c>pt_point_light</c>). The rig's <see cref="ProbeTool.Rig.SecondSphere"/> is filmed too.
    /// </summary>
    public IReadOnlyList<PointLight> PointLights { get; init; } = [];

    /// <summary>
    /// These options with every effect of the realistic world off: the HDRI alone in the mirror,
    /// nothing holding the ball, no camera body, a perfect lens, neutral white balance, no blur.
    /// The rig is the scene's, not an effect, and is kept (a black glossy ball keeps its Fresnel);
    /// with <see cref="IdealRig"/> (a constant mirror) it films the idealised studio of before, bit for bit.
    /// </summary>
    public StudioOptions Ideal() => this with
    {
        MirrorReflectsTable = false, Support = StudioSupport.None, CameraBody = false, Vignetting = 0,
        ChromaticAberration = 0, WhiteBalanceDrift = 0, MotionBlur = false, LensBlurPx = 0,
    };

    /// <summary>
    /// The idealised studio's ball: the default rig with a constant reflectance (<see cref="Rig.SphereFresnel"/> 0)
    /// instead of a real ball's Fresnel rise; <c>simulate --ideal</c> and <c>demo --ideal</c> film it when no rig is given.
    /// </summary>
    public static Rig IdealRig() => Rig.Defaults() with { SphereFresnel = 0 };

    private static unsafe string? HdriOf(PtStudioOptions o) => o.hdri_path == null ? null : NativeMethods.FromUtf8(o.hdri_path);
    private static unsafe Rgb AlbedoOf(PtStudioOptions o) => Rgb.From(o.table_albedo);
    private static unsafe Rgb SupportAlbedoOf(PtStudioOptions o) => Rgb.From(o.support_albedo);

    /// <summary>Fills the native struct; <paramref name="hdriUtf8"/> must stay pinned for the call (null for NULL).</summary>
    internal unsafe PtStudioOptions ToNative(byte* hdriUtf8)
    {
        var o = NativeDefaults.Studio();
        o.struct_size = (uint)sizeof(PtStudioOptions);
        o.hdri_path = hdriUtf8;
        o.env_rotation_deg = EnvRotationDeg;
        o.env_scale = EnvScale;
        o.rig = (Rig ?? new Rig()).ToNative();
        TableAlbedo.CopyTo(o.table_albedo);
        o.table_half_extent_m = TableHalfExtentM;
        o.gain = Gain;
        o.response = Response.ToNative();
        o.noise_sigma = NoiseSigma;
        o.shot_noise = ShotNoise;
        o.supersampling = Supersampling;
        o.threads = Threads;
        o.mirror_reflects_table = MirrorReflectsTable ? 1 : 0;
        o.support = (int)Support;
        o.support_radius_m = SupportRadiusM;
        SupportAlbedo.CopyTo(o.support_albedo);
        o.camera_body = CameraBody ? 1 : 0;
        o.vignetting = Vignetting;
        o.chromatic_aberration = ChromaticAberration;
        o.white_balance_drift = WhiteBalanceDrift;
        o.white_balance_period_frames = WhiteBalancePeriodFrames;
        o.motion_blur = MotionBlur ? 1 : 0;
        o.lens_blur_px = LensBlurPx;
        return o;
    }
}

/// <summary>
/// A sequence rendered on an orbit (<c>pt_sequence_options</c>). Properties left unset take the
/// plugin's defaults (<c>pt_sequence_options_defaults</c>).
/// </summary>
public sealed record SequenceOptions
{
    /// <summary>Most exposures in one cycle.</summary>
    public const int MaxExposures = PtSequenceOptions.MaxExposures;

    // The native defaults, fetched on first use; a failed load is not cached (PublicationOnly).
    private static readonly Lazy<PtSequenceOptions> s_native = new(NativeDefaults.Sequence, LazyThreadSafetyMode.PublicationOnly);
    private static PtSequenceOptions D => s_native.Value;

    /// <summary>Number of frames.</summary>
    public int FrameCount { get; init; } = D.frame_count;

    /// <summary>Frames per second (timestamps in frames.json).</summary>
    public double Fps { get; init; } = D.fps;

    /// <summary>Exposure cycle, seconds: frame i uses ExposuresS[i % count]. 1 to 8 values.</summary>
    public IReadOnlyList<double> ExposuresS { get; init; } = ExposuresOf(D);

    /// <summary>Radius of the camera orbit around the rig's midpoint, metres.</summary>
    public double OrbitRadiusM { get; init; } = D.orbit_radius_m;

    /// <summary>Height of the camera orbit above the table, metres.</summary>
    public double OrbitHeightM { get; init; } = D.orbit_height_m;

    /// <summary>Azimuth of the first frame, degrees.</summary>
    public double OrbitStartDeg { get; init; } = D.orbit_start_deg;

    /// <summary>Azimuth swept over the sequence, degrees.</summary>
    public double OrbitSweepDeg { get; init; } = D.orbit_sweep_deg;

    /// <summary>Seed of the noise.</summary>
    public ulong Seed { get; init; } = D.seed;

    /// <summary>Rows of truth/env.exr.</summary>
    public int TruthEnvHeight { get; init; } = D.truth_env_height;

    /// <summary>Frames as JPEG of this quality (1..100) with EXIF (exposure, ISO, f-number, focal length); 0: lossless PNG.</summary>
    public int JpegQuality { get; init; } = D.jpeg_quality;

    private static unsafe double[] ExposuresOf(PtSequenceOptions o)
    {
        int n = Math.Clamp(o.exposure_count, 0, MaxExposures);
        var e = new double[n];
        for (int i = 0; i < n; i++)
            e[i] = o.exposures_s[i];
        return e;
    }

    internal unsafe PtSequenceOptions ToNative()
    {
        var exposures = ExposuresS ?? [];
        if (exposures.Count > MaxExposures)
            throw new ArgumentException($"{exposures.Count} exposures given; at most {MaxExposures} fit", nameof(ExposuresS));
        var o = NativeDefaults.Sequence();
        o.struct_size = (uint)sizeof(PtSequenceOptions);
        o.frame_count = FrameCount;
        o.fps = Fps;
        for (int i = 0; i < MaxExposures; i++)
            o.exposures_s[i] = i < exposures.Count ? exposures[i] : 0;
        o.exposure_count = exposures.Count;
        o.orbit_radius_m = OrbitRadiusM;
        o.orbit_height_m = OrbitHeightM;
        o.orbit_start_deg = OrbitStartDeg;
        o.orbit_sweep_deg = OrbitSweepDeg;
        o.seed = Seed;
        o.truth_env_height = TruthEnvHeight;
        o.jpeg_quality = JpegQuality;
        return o;
    }

    /// <summary>Equal when every value, each exposure included, is equal.</summary>
    public bool Equals(SequenceOptions? other) =>
        other is not null && FrameCount == other.FrameCount && Fps == other.Fps &&
        (ExposuresS ?? []).SequenceEqual(other.ExposuresS ?? []) && OrbitRadiusM == other.OrbitRadiusM &&
        OrbitHeightM == other.OrbitHeightM && OrbitStartDeg == other.OrbitStartDeg &&
        OrbitSweepDeg == other.OrbitSweepDeg && Seed == other.Seed && TruthEnvHeight == other.TruthEnvHeight;

    /// <inheritdoc/>
    public override int GetHashCode() => HashCode.Combine(FrameCount, Fps, OrbitRadiusM, OrbitHeightM, Seed, TruthEnvHeight);
}

/// <summary>
/// How <see cref="Unwrap.Run"/> turns a frame into an environment map (<c>pt_unwrap_options</c>).
/// Properties left unset take the plugin's defaults (<c>pt_unwrap_options_defaults</c>).
/// </summary>
public sealed record UnwrapOptions
{
    // The native defaults, fetched on first use; a failed load is not cached (PublicationOnly).
    private static readonly Lazy<PtUnwrapOptions> s_native = new(NativeDefaults.Unwrap, LazyThreadSafetyMode.PublicationOnly);
    private static PtUnwrapOptions D => s_native.Value;

    /// <summary>Rows of the output map (width = 2 x height).</summary>
    public int EnvHeight { get; init; } = D.env_height;

    /// <summary>Camera response whose inverse is applied to the frame's codes before sampling.</summary>
    public Response Response { get; init; } = Response.FromNative(D.response);

    /// <summary>Exposure time of the frame, seconds (the linear value is divided by ExposureS x Gain).</summary>
    public double ExposureS { get; init; } = D.exposure_s;

    /// <summary>Sensor gain of the frame.</summary>
    public double Gain { get; init; } = D.gain;

    /// <summary>Texels whose view ray meets the sphere more grazing than this cosine get no confidence.</summary>
    public double MinCosIncidence { get; init; } = D.min_cos_incidence;

    internal unsafe PtUnwrapOptions ToNative()
    {
        var o = NativeDefaults.Unwrap();
        o.struct_size = (uint)sizeof(PtUnwrapOptions);
        o.env_height = EnvHeight;
        o.response = Response.ToNative();
        o.exposure_s = ExposureS;
        o.gain = Gain;
        o.min_cos_incidence = MinCosIncidence;
        return o;
    }
}
