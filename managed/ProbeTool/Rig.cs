using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>
/// The physical rig: the AprilTag and the sphere beside it (<c>pt_rig</c>, stored as rig.json,
/// docs/formats.md#rigjson). Positions are in the marker frame M, metres.
/// </summary>
/// <remarks>
/// A plain value: properties left unset take the plugin's defaults (<c>pt_rig_defaults</c>:
/// tag36h11 #0 of 0.10 m; a 0.03 m ball at (0.12, 0, 0.05)).
/// </remarks>
public sealed record Rig
{
    // The native defaults, fetched on first use; a failed load is not cached (PublicationOnly).
    private static readonly Lazy<PtRig> s_native = new(NativeDefaults.Rig, LazyThreadSafetyMode.PublicationOnly);
    private static PtRig D => s_native.Value;

    /// <summary>libapriltag family name, "tag36h11" (at most 31 UTF-8 bytes).</summary>
    public string MarkerFamily { get; init; } = FamilyOf(D);

    /// <summary>The tag's id in its family.</summary>
    public int MarkerId { get; init; } = D.marker_id;

    /// <summary>Edge of the tag's black square, metres.</summary>
    public double MarkerSizeM { get; init; } = D.marker_size_m;

    /// <summary>Centre of the sphere in the marker frame, metres.</summary>
    public Vec3 SphereCenterM { get; init; } = CenterOf(D);

    /// <summary>Radius of the sphere, metres.</summary>
    public double SphereRadiusM { get; init; } = D.sphere_radius_m;

    /// <summary>Linear RGB reflectance of the sphere at normal incidence.</summary>
    public Rgb SphereReflectance { get; init; } = ReflectanceOf(D);

    /// <summary>
    /// The reflectance's rise toward grazing incidence, in [0, 1]: R(i) = R0 + (1 - R0) w (1 - cos i)^5
    /// with w this value and R0 <see cref="SphereReflectance"/>. 1 (default, as rig.json without "fresnel"):
    /// Schlick's Fresnel, a real ball (chrome rises from R0 toward 1 at the rim; black glossy from R0 ~ 0.04);
    /// 0: constant, an idealised mirror.
    /// </summary>
    public double SphereFresnel { get; init; } = D.sphere_fresnel;

    /// <summary>
    /// Two spheres: a second ball at a known place (rig.json <c>second_sphere</c>), or null. The probe
    /// keeps a map of each ball and triangulates the lights both see (<see cref="Light.Model"/>).
    /// </summary>
    public SecondSphere? SecondSphere { get; init; }

    /// <summary>
    /// Two cameras: the environment camera fixed near the ball (rig.json <c>environment_camera</c>,
    /// from <see cref="Calibration.CalibrateRigCamera"/>), or null. Its frames feed the map
    /// (<see cref="Probe.CreateFixedCamera"/>) while the scene camera moves freely.
    /// </summary>
    public EnvironmentCamera? EnvironmentCamera { get; init; }

    /// <summary>A rig with the plugin's defaults; change it with <c>with { ... }</c>.</summary>
    public Rig() { }

    /// <summary>The plugin's default rig (<c>pt_rig_defaults</c>).</summary>
    public static Rig Defaults() => new();

    /// <summary>Reads a rig.json file.</summary>
    /// <exception cref="ProbeToolIOException">The file cannot be read.</exception>
    /// <exception cref="ProbeToolFormatException">A field is missing or wrong (the message names it).</exception>
    public static unsafe Rig Load(string path)
    {
        ArgumentNullException.ThrowIfNull(path);
        var r = new PtRig { struct_size = (uint)sizeof(PtRig) };
        Status.Check(NativeMethods.pt_rig_load(path, &r));
        var second = new PtSecondSphere { struct_size = (uint)sizeof(PtSecondSphere) };
        Status.Check(NativeMethods.pt_rig_load_second_sphere(path, &second));
        var environment = new PtEnvironmentCamera { struct_size = (uint)sizeof(PtEnvironmentCamera) };
        Status.Check(NativeMethods.pt_rig_load_environment_camera(path, &environment));
        return FromNative(r) with
        {
            SecondSphere = ProbeTool.SecondSphere.FromNative(second),
            EnvironmentCamera = ProbeTool.EnvironmentCamera.FromNative(environment),
        };
    }

    /// <summary>Writes a rig.json file.</summary>
    /// <exception cref="ProbeToolIOException">The file cannot be written.</exception>
    /// <exception cref="ProbeToolArgumentException">A value is out of range (the message names the field).</exception>
    public unsafe void Save(string path)
    {
        ArgumentNullException.ThrowIfNull(path);
        var r = ToNative();
        Status.Check(NativeMethods.pt_rig_save(&r, path));
        if (SecondSphere is not null)
        {
            var second = SecondSphere.ToNative();
            Status.Check(NativeMethods.pt_rig_save_second_sphere(path, &second));
        }
        if (EnvironmentCamera is not null)
        {
            var environment = EnvironmentCamera.ToNative();
            Status.Check(NativeMethods.pt_rig_save_environment_camera(path, &environment));
        }
    }

    private static unsafe string FamilyOf(PtRig r) => NativeMethods.ReadFixedString(r.marker_family, PtRig.FamilyNameCapacity);
    private static unsafe Vec3 CenterOf(PtRig r) => Vec3.From(r.sphere_center_m);
    private static unsafe Rgb ReflectanceOf(PtRig r) => Rgb.From(r.sphere_reflectance);

    internal static Rig FromNative(PtRig r) => new()
    {
        MarkerFamily = FamilyOf(r),
        MarkerId = r.marker_id,
        MarkerSizeM = r.marker_size_m,
        SphereCenterM = CenterOf(r),
        SphereRadiusM = r.sphere_radius_m,
        SphereReflectance = ReflectanceOf(r),
        SphereFresnel = r.sphere_fresnel,
    };

    internal unsafe PtRig ToNative()
    {
        var r = NativeDefaults.Rig();
        r.struct_size = (uint)sizeof(PtRig);
        NativeMethods.WriteFixedString(r.marker_family, PtRig.FamilyNameCapacity, MarkerFamily ?? "", nameof(MarkerFamily));
        r.marker_id = MarkerId;
        r.marker_size_m = MarkerSizeM;
        SphereCenterM.CopyTo(r.sphere_center_m);
        r.sphere_radius_m = SphereRadiusM;
        SphereReflectance.CopyTo(r.sphere_reflectance);
        r.sphere_fresnel = SphereFresnel;
        return r;
    }
}

/// <summary>A second ball of the rig (<c>pt_second_sphere</c>, rig.json <c>second_sphere</c>).</summary>
/// <param name="CenterM">Its centre in the marker frame M, metres.</param>
/// <param name="RadiusM">Its radius, metres.</param>
/// <param name="Reflectance">Linear RGB reflectance at normal incidence (chrome 0.8, black glossy 0.04).</param>
/// <param name="Fresnel">As <see cref="Rig.SphereFresnel"/> (its default, 1: a real ball; 0 a constant mirror).</param>
public sealed record SecondSphere(Vec3 CenterM, double RadiusM, Rgb Reflectance, double Fresnel = 1)
{
    internal unsafe PtSecondSphere ToNative()
    {
        var s = new PtSecondSphere { struct_size = (uint)sizeof(PtSecondSphere), present = 1, radius_m = RadiusM, fresnel = Fresnel };
        CenterM.CopyTo(s.center_m);
        Reflectance.CopyTo(s.reflectance);
        return s;
    }

    internal static unsafe SecondSphere? FromNative(PtSecondSphere s) =>
        s.present == 0 ? null : new(Vec3.From(s.center_m), s.radius_m, Rgb.From(s.reflectance), s.fresnel);
}

/// <summary>
/// The environment camera of a two-camera rig (<c>pt_environment_camera</c>, rig.json
/// <c>environment_camera</c>): fixed near the ball, its pose in M from <c>calibrate rig-camera</c>.
/// </summary>
/// <param name="Pose">T_cm, marker to environment camera.</param>
/// <param name="RotationSigmaDeg">1-sigma of its rotation about the camera's x, y, z, degrees.</param>
/// <param name="PositionSigmaMm">1-sigma of its centre along M's x, y, z, millimetres.</param>
/// <param name="Covariance">6x6 row-major of (w, t_cm): w the rotation in the camera frame (rad), t in m.</param>
/// <param name="CameraModel">Its .cameramodel, relative to rig.json's folder; "" when not named.</param>
public sealed record EnvironmentCamera(Pose Pose, Vec3 RotationSigmaDeg, Vec3 PositionSigmaMm, double[] Covariance, string CameraModel = "")
{
    internal unsafe PtEnvironmentCamera ToNative()
    {
        if (Covariance is null || Covariance.Length != 36)
            throw new ArgumentException($"EnvironmentCamera.Covariance: needs 36 numbers (6x6 row-major), got {Covariance?.Length ?? 0}");
        var c = new PtEnvironmentCamera { struct_size = (uint)sizeof(PtEnvironmentCamera), present = 1, T_cm = Pose.ToNative() };
        for (int i = 0; i < 36; i++)
            c.covariance[i] = Covariance[i];
        RotationSigmaDeg.CopyTo(c.rotation_sigma_deg);
        PositionSigmaMm.CopyTo(c.position_sigma_mm);
        NativeMethods.WriteFixedString(c.camera_model, PtEnvironmentCamera.CameraModelCapacity, CameraModel ?? "", nameof(CameraModel));
        return c;
    }

    internal static unsafe EnvironmentCamera? FromNative(PtEnvironmentCamera c)
    {
        if (c.present == 0)
            return null;
        var covariance = new double[36];
        for (int i = 0; i < 36; i++)
            covariance[i] = c.covariance[i];
        return new(ProbeTool.Pose.FromNative(in c.T_cm), Vec3.From(c.rotation_sigma_deg), Vec3.From(c.position_sigma_mm), covariance,
                   NativeMethods.ReadFixedString(c.camera_model, PtEnvironmentCamera.CameraModelCapacity));
    }
}

/// <summary>Kind of camera response curve (<c>pt_response_kind</c>).</summary>
public enum ResponseKind
{
    /// <summary>code = linear.</summary>
    Linear = 0,
    /// <summary>The sRGB transfer curve.</summary>
    Srgb = 1,
    /// <summary>code = linear^(1/gamma).</summary>
    Gamma = 2,
}

/// <summary>Camera response: linear sensor value in [0,1] to code in [0,1] (<c>pt_response</c>).</summary>
/// <param name="Kind">The curve.</param>
/// <param name="GammaValue">The exponent of <see cref="ResponseKind.Gamma"/> (ignored by the others).</param>
public readonly record struct Response(ResponseKind Kind, double GammaValue = 2.2)
{
    /// <summary>code = linear.</summary>
    public static Response Linear => new(ResponseKind.Linear, 1);

    /// <summary>The sRGB curve.</summary>
    public static Response Srgb => new(ResponseKind.Srgb, 2.2);

    /// <summary>code = linear^(1/gamma).</summary>
    public static Response Gamma(double gamma) => new(ResponseKind.Gamma, gamma);

    internal PtResponse ToNative() => new() { kind = (PtResponseKind)Kind, gamma = GammaValue };

    internal static Response FromNative(PtResponse r) => new((ResponseKind)r.kind, r.gamma);
}

/// <summary>The native *_defaults() functions, as filled structs.</summary>
internal static unsafe class NativeDefaults
{
    public static PtRig Rig()
    {
        var r = new PtRig();
        NativeMethods.pt_rig_defaults(&r);
        return r;
    }

    public static PtStudioOptions Studio()
    {
        var o = new PtStudioOptions();
        NativeMethods.pt_studio_options_defaults(&o);
        return o;
    }

    public static PtSequenceOptions Sequence()
    {
        var o = new PtSequenceOptions();
        NativeMethods.pt_sequence_options_defaults(&o);
        return o;
    }

    public static PtUnwrapOptions Unwrap()
    {
        var o = new PtUnwrapOptions();
        NativeMethods.pt_unwrap_options_defaults(&o);
        return o;
    }

    public static PtCalibrateCameraOptions CalibrateCamera()
    {
        var o = new PtCalibrateCameraOptions();
        NativeMethods.pt_calibrate_camera_options_defaults(&o);
        return o;
    }

    public static PtCalibrateSphereOptions CalibrateSphere()
    {
        var o = new PtCalibrateSphereOptions();
        NativeMethods.pt_calibrate_sphere_options_defaults(&o);
        return o;
    }

    public static PtCalibrateReflectanceOptions CalibrateReflectance()
    {
        var o = new PtCalibrateReflectanceOptions();
        NativeMethods.pt_calibrate_reflectance_options_defaults(&o);
        return o;
    }

    public static PtBallOptions Ball()
    {
        var o = new PtBallOptions();
        NativeMethods.pt_ball_options_defaults(&o);
        return o;
    }

    public static PtSourceOptions Source()
    {
        var o = new PtSourceOptions();
        NativeMethods.pt_source_options_defaults(&o);
        return o;
    }
}
