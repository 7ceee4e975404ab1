using System.Runtime.CompilerServices;
using System.Runtime.ExceptionServices;
using System.Runtime.InteropServices;
using System.Text;
using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>Options of <see cref="Calibration.CalibrateCamera"/>.</summary>
public sealed record CameraCalibrationOptions
{
    // Unset properties take the plugin's defaults (pt_calibrate_camera_options_defaults).
    private static readonly Lazy<PtCalibrateCameraOptions> s_native = new(NativeDefaults.CalibrateCamera, LazyThreadSafetyMode.PublicationOnly);
    private static PtCalibrateCameraOptions D => s_native.Value;

    /// <summary>"auto" (the simplest of PINHOLE, OPENCV4, OPENCV5, OPENCV8 that cross-validation supports) or an mrcal lens model name.</summary>
    public string LensModel { get; init; } = "LENSMODEL_OPENCV5";  // what the plugin's NULL lensmodel means
    /// <summary>mrcal's outlier rejection.</summary>
    public bool RejectOutliers { get; init; } = D.reject_outliers != 0;
    /// <summary>Cross-validation folds of "auto".</summary>
    public int Folds { get; init; } = D.folds;
    /// <summary>"auto" keeps the simplest model whose held-out RMS is within this fraction of the best.</summary>
    public double AutoTolerance { get; init; } = D.auto_tolerance;
    /// <summary>Also run OpenCV's calibrateCamera on the same corners.</summary>
    public bool OpenCvBaseline { get; init; } = D.opencv_baseline != 0;
}

/// <summary>What <see cref="Calibration.CalibrateCamera"/> found (report.json holds the rest).</summary>
/// <param name="LensModel">The mrcal lens model solved (the chosen one with "auto").</param>
/// <param name="ViewsUsed">Images whose board was used.</param>
/// <param name="ViewsRejected">Images skipped (no whole board; report.json says why).</param>
/// <param name="Points">Corners used.</param>
/// <param name="Outliers">Corners mrcal rejected as outliers.</param>
/// <param name="TimeS">Seconds of the mrcal calibration of the chosen model.</param>
/// <param name="OpenCvTimeS">Seconds of cv::calibrateCamera on the same corners.</param>
/// <param name="RmsPx">sqrt(mean squared 2D reprojection error) over inlier points, pixels.</param>
/// <param name="RmsAllPx">The same over all points: OpenCV's definition, comparable with <paramref name="OpenCvRmsPx"/>.</param>
/// <param name="OpenCvRmsPx">cv::calibrateCamera's RMS on the same corners; negative when not run.</param>
/// <param name="CenterSigmaPx">Projection uncertainty (1-sigma) at the image centre, pixels.</param>
/// <param name="OpenCvInliersRmsPx">cv::calibrateCamera refitted on only the corners mrcal kept: comparable with <paramref name="RmsPx"/>; negative when not run.</param>
public sealed record CameraCalibrationResult(
    string LensModel, int ViewsUsed, int ViewsRejected, int Points, int Outliers,
    double RmsPx, double RmsAllPx, double OpenCvRmsPx, double TimeS, double OpenCvTimeS, double CenterSigmaPx,
    double OpenCvInliersRmsPx);

/// <summary>Options of <see cref="Calibration.CalibrateSphere"/>.</summary>
public sealed record SphereCalibrationOptions
{
    // Unset properties take the plugin's defaults (pt_calibrate_sphere_options_defaults).
    private static readonly Lazy<PtCalibrateSphereOptions> s_native = new(NativeDefaults.CalibrateSphere, LazyThreadSafetyMode.PublicationOnly);
    private static PtCalibrateSphereOptions D => s_native.Value;

    /// <summary>&gt; 0: the sphere's radius is known (metres) and kept; 0: solved.</summary>
    public double RadiusM { get; init; } = D.radius_m;
    /// <summary>Huber loss scale, pixels.</summary>
    public double LossPx { get; init; } = D.loss_px;
    /// <summary>Fewer usable views are refused.</summary>
    public int MinViews { get; init; } = D.min_views;
    /// <summary>Views whose directions to the sphere span less are refused, degrees.</summary>
    public double MinSpreadDeg { get; init; } = D.min_spread_deg;
    /// <summary>Views where the sphere is smaller are refused, pixels of radius.</summary>
    public double MinRadiusPx { get; init; } = D.min_radius_px;
    /// <summary>&gt; 0: every n-th usable view is left out of the fit and validates it.</summary>
    public int HoldoutEvery { get; init; } = D.holdout_every;
    /// <summary>How far the nominal sphere's centre may be off, metres: the rim is searched that far.</summary>
    public double GuessToleranceM { get; init; } = D.guess_tolerance_m;
}

/// <summary>Options of <see cref="Calibration.CalibrateRigCamera"/> (<c>pt_calibrate_rig_camera_options</c>).</summary>
public sealed record RigCameraCalibrationOptions
{
    /// <summary>Huber loss scale, pixels.</summary>
    public double LossPx { get; init; } = 1.0;
    /// <summary>Refuse fewer frames that see the tag.</summary>
    public int MinFrames { get; init; } = 1;
    /// <summary>A corner error shared by every frame of the fixed camera, pixels, in the sigmas.</summary>
    public double CornerBiasPx { get; init; } = 0.15;
    /// <summary>Refuse a frame above max(this, 4 x the median frame's) corner RMS, pixels.</summary>
    public double MaxFrameRmsPx { get; init; } = 1.0;
}

/// <summary>What <see cref="Calibration.CalibrateRigCamera"/> found.</summary>
/// <param name="Camera">The pose and its uncertainty (CameraModel "": set it to the camera's file).</param>
/// <param name="CornerRmsPx">Per 2D corner over the frames used.</param>
/// <param name="NoiseSigmaPx">Per coordinate, from the residuals.</param>
/// <param name="TimeS">The solve's time.</param>
/// <param name="FramesUsed">Frames in the solve.</param>
/// <param name="Rejected">"file: why" per frame refused.</param>
public sealed record RigCameraCalibrationResult(EnvironmentCamera Camera, double CornerRmsPx, double NoiseSigmaPx, double TimeS,
                                                int FramesUsed, IReadOnlyList<string> Rejected);

/// <summary>What <see cref="Calibration.CalibrateSphere"/> found.</summary>
/// <param name="Rig">The nominal rig with the sphere's centre and radius replaced.</param>
/// <param name="CenterM">The sphere's centre in the marker frame, metres.</param>
/// <param name="RadiusM">The sphere's radius, metres.</param>
/// <param name="RadiusSigmaMm">1-sigma of the radius, millimetres (0 when it was given).</param>
/// <param name="TagRmsPx">RMS of the tag corners (2D), pixels.</param>
/// <param name="EdgeRmsPx">RMS of the silhouette points across the outline, pixels.</param>
/// <param name="SpreadDeg">Largest angle between two views' directions from the sphere, degrees.</param>
/// <param name="TimeS">Seconds of the solve.</param>
/// <param name="ViewsUsed">Images used.</param>
/// <param name="ViewsRejected">Images skipped (tag or outline not found; the report says why).</param>
/// <param name="CenterSigmaMm">1-sigma of the centre per axis of M, millimetres.</param>
/// <param name="HeldoutEdgeRmsPx">Silhouette RMS on held-out views, pixels; negative when none was held out.</param>
/// <param name="Rejected">"file: why" for each image skipped (the tag not found, the rim not measured, ...).</param>
public sealed record SphereCalibrationResult(
    Rig Rig, Vec3 CenterM, double RadiusM, Vec3 CenterSigmaMm, double RadiusSigmaMm,
    double TagRmsPx, double EdgeRmsPx, double HeldoutEdgeRmsPx, double SpreadDeg, double TimeS,
    int ViewsUsed, int ViewsRejected, IReadOnlyList<string> Rejected);

/// <summary>What <see cref="Calibration.CalibrateTwoSpheres"/> found.</summary>
/// <param name="Rig">The nominal rig with both balls' centres and radii replaced (each ball's reflectance kept).</param>
/// <param name="First">The rig's sphere (<see cref="SphereCalibrationResult.Rig"/> is <paramref name="Rig"/>).</param>
/// <param name="Second">Its second sphere, from the same views; <see cref="SphereCalibrationResult.RadiusSigmaMm"/> 0 when its radius was given.</param>
public sealed record TwoSphereCalibrationResult(Rig Rig, SphereCalibrationResult First, SphereCalibrationResult Second);

/// <summary>Options of <see cref="Calibration.CalibrateReflectance"/> (<c>pt_calibrate_reflectance_options</c>).</summary>
public sealed record ReflectanceCalibrationOptions
{
    // Unset properties take the plugin's defaults (pt_calibrate_reflectance_options_defaults).
    private static readonly Lazy<PtCalibrateReflectanceOptions> s_native = new(NativeDefaults.CalibrateReflectance, LazyThreadSafetyMode.PublicationOnly);
    private static PtCalibrateReflectanceOptions D => s_native.Value;

    /// <summary>Codes at or below are near-black and not used.</summary>
    public int LowCode { get; init; } = D.low_code;
    /// <summary>Codes at or above are clipped and not used.</summary>
    public int HighCode { get; init; } = D.high_code;
    /// <summary>Fewer border pixels directly or in the mirror are refused.</summary>
    public int MinPixels { get; init; } = D.min_pixels;
}

/// <summary>What <see cref="Calibration.CalibrateReflectance"/> found (report.json holds the per-view values).</summary>
/// <param name="Rig">The rig given, with the sphere's reflectance replaced.</param>
/// <param name="Reflectance">Linear RGB reflectance: the white border's radiance in the mirror over its radiance seen directly, cell by cell.</param>
/// <param name="DirectRgb">Mean radiance of the border seen directly (cells weighted as the mirror saw them).</param>
/// <param name="MirrorRgb">Mean radiance of the border in the mirror.</param>
/// <param name="DirectPixels">Border pixels used directly, over all views.</param>
/// <param name="MirrorPixels">Border pixels used in the mirror, over all views.</param>
/// <param name="Cells">Border cells seen both ways.</param>
/// <param name="ViewsUsed">Frames whose tag was found.</param>
/// <param name="ViewsRejected">Frames skipped (the report says why).</param>
/// <param name="ViewsMeasured">Views with enough mirror pixels to measure alone.</param>
/// <param name="ViewSpread">Max - min of those views' own values per channel; null with fewer than 2.</param>
/// <param name="TimeS">Seconds of detection and measurement.</param>
/// <param name="ResponseSource">Where the response that linearised the frames came from.</param>
public sealed record ReflectanceCalibrationResult(
    Rig Rig, Rgb Reflectance, Rgb DirectRgb, Rgb MirrorRgb, int DirectPixels, int MirrorPixels, int Cells,
    int ViewsUsed, int ViewsRejected, int ViewsMeasured, Rgb? ViewSpread, double TimeS, ResponseSource ResponseSource);

/// <summary>Camera intrinsics (mrcal), the sphere's offset and radius (Ceres) and its reflectance, from image files.</summary>
/// <remarks>Each call is independent and may run on any thread; progress is reported on the calling thread.</remarks>
public static class Calibration
{
    /// <summary>
    /// Calibrates a camera from chessboard or AprilTag-grid photos. <paramref name="board"/> is
    /// "chessboard:COLSxROWS:SQUARE_M" (inner corners, metres) or "apriltag:COLSxROWS:TAG_M[:FAMILY]"
    /// (tags, black-square edge in metres, docs/formats.md). Images without the whole board are
    /// skipped (listed in the report). Writes the mrcal .cameramodel and, unless null, report.json.
    /// </summary>
    /// <exception cref="NotFoundException">Fewer than 3 images show the board (the message lists why per file).</exception>
    /// <exception cref="ProbeToolArgumentException">A bad board spec or option (the message names it).</exception>
    public static unsafe CameraCalibrationResult CalibrateCamera(
        IReadOnlyList<string> images, string board, string cameraOutPath, string? reportPath = null,
        CameraCalibrationOptions? options = null, IProgress<(double Fraction, string Stage)>? progress = null,
        CancellationToken cancellationToken = default)
    {
        ArgumentNullException.ThrowIfNull(images);
        ArgumentNullException.ThrowIfNull(board);
        ArgumentNullException.ThrowIfNull(cameraOutPath);
        options ??= new CameraCalibrationOptions();
        cancellationToken.ThrowIfCancellationRequested();
        var o = new PtCalibrateCameraOptions();
        NativeMethods.pt_calibrate_camera_options_defaults(&o);
        o.reject_outliers = options.RejectOutliers ? 1 : 0;
        o.folds = options.Folds;
        o.auto_tolerance = options.AutoTolerance;
        o.opencv_baseline = options.OpenCvBaseline ? 1 : 0;
        var r = new PtCalibrateCameraResult { struct_size = (uint)sizeof(PtCalibrateCameraResult) };
        using var paths = new Utf8Array(images);
        fixed (byte* pb = Utf8(board), pl = Utf8(options.LensModel), pc = Utf8(cameraOutPath), pr = Utf8(reportPath))
        {
            o.lensmodel = pl;
            using var np = new NativeProgress(progress, cancellationToken);
            np.Check(NativeMethods.pt_calibrate_camera(paths.Pointers, (nuint)images.Count, pb, &o, pc, pr,
                &Studio.OnProgress, np.User, &r));
        }
        return new CameraCalibrationResult(
            NativeMethods.ReadFixedString(r.lensmodel, PtCameraDesc.LensmodelNameCapacity), r.views_used, r.views_rejected,
            r.points, r.outliers, r.rms_px, r.rms_all_px, r.opencv_rms_px, r.time_s, r.opencv_time_s, r.center_sigma_px,
            r.opencv_inliers_rms_px);
    }

    /// <summary>
    /// Calibrates the sphere's centre (in the marker frame) and radius from photos of the tag and
    /// the sphere from several directions. <paramref name="nominal"/> gives the tag and a rough
    /// sphere (within <see cref="SphereCalibrationOptions.GuessToleranceM"/>) to search the rim around.
    /// </summary>
    /// <exception cref="ProbeToolArgumentException">The views cannot determine the sphere: the message says what to capture.</exception>
    public static unsafe SphereCalibrationResult CalibrateSphere(
        IReadOnlyList<string> images, CameraModel camera, Rig nominal, string? reportPath = null,
        SphereCalibrationOptions? options = null, IProgress<(double Fraction, string Stage)>? progress = null,
        CancellationToken cancellationToken = default)
    {
        ArgumentNullException.ThrowIfNull(images);
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(nominal);
        cancellationToken.ThrowIfCancellationRequested();
        var o = SphereOptionsToNative(options ?? new SphereCalibrationOptions());
        var rig = nominal.ToNative();
        var outRig = new PtRig { struct_size = (uint)sizeof(PtRig) };
        var r = new PtCalibrateSphereResult { struct_size = (uint)sizeof(PtCalibrateSphereResult) };
        using var paths = new Utf8Array(images);
        fixed (byte* pr = Utf8(reportPath))
        {
            using var np = new NativeProgress(progress, cancellationToken);
            np.Check(NativeMethods.pt_calibrate_sphere(paths.Pointers, (nuint)images.Count, camera.Handle, &rig, &o, pr,
                &Studio.OnProgress, np.User, &outRig, &r));
        }
        return SphereResultFromNative(Rig.FromNative(outRig), r);
    }

    private static unsafe PtCalibrateSphereOptions SphereOptionsToNative(SphereCalibrationOptions options)
    {
        var o = new PtCalibrateSphereOptions();
        NativeMethods.pt_calibrate_sphere_options_defaults(&o);
        o.radius_m = options.RadiusM;
        o.loss_px = options.LossPx;
        o.min_views = options.MinViews;
        o.min_spread_deg = options.MinSpreadDeg;
        o.min_radius_px = options.MinRadiusPx;
        o.holdout_every = options.HoldoutEvery;
        o.guess_tolerance_m = options.GuessToleranceM;
        return o;
    }

    private static unsafe SphereCalibrationResult SphereResultFromNative(Rig rig, PtCalibrateSphereResult r) => new(
        rig, Vec3.From(r.center_m), r.radius_m, Vec3.From(r.center_sigma_mm), r.radius_sigma_mm,
        r.tag_rms_px, r.edge_rms_px, r.heldout_edge_rms_px, r.spread_deg, r.time_s, r.views_used, r.views_rejected,
        NativeMethods.ReadFixedString(r.rejected, PtCalibrateSphereResult.RejectedCapacity)
            .Split('\n', StringSplitOptions.RemoveEmptyEntries));

    /// <summary>
    /// Two spheres: calibrates both balls of <paramref name="nominal"/> (its sphere and its
    /// <see cref="Rig.SecondSphere"/>, each roughly where it is) from the same photos. Each ball is
    /// calibrated as <see cref="CalibrateSphere"/> calibrates one (its own refusals and 1-sigma), on the
    /// photos where both balls' rims were measured. <paramref name="options"/> apply to both except the
    /// radius: <paramref name="secondRadiusM"/> &gt; 0 is the second ball's known radius, 0 solved.
    /// </summary>
    /// <exception cref="ProbeToolArgumentException">The rig has no second sphere, or the views cannot determine a ball (the message names it and says what to capture).</exception>
    public static unsafe TwoSphereCalibrationResult CalibrateTwoSpheres(
        IReadOnlyList<string> images, CameraModel camera, Rig nominal, string? reportPath = null,
        string? secondReportPath = null, SphereCalibrationOptions? options = null, double secondRadiusM = 0,
        IProgress<(double Fraction, string Stage)>? progress = null, CancellationToken cancellationToken = default)
    {
        ArgumentNullException.ThrowIfNull(images);
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(nominal);
        if (nominal.SecondSphere is null)
            throw new ProbeToolArgumentException("rig: two spheres need a second_sphere");
        cancellationToken.ThrowIfCancellationRequested();
        var o = SphereOptionsToNative(options ?? new SphereCalibrationOptions());
        var rig = nominal.ToNative();
        var second = nominal.SecondSphere.ToNative();
        var outRig = new PtRig { struct_size = (uint)sizeof(PtRig) };
        var outSecond = new PtSecondSphere { struct_size = (uint)sizeof(PtSecondSphere) };
        var r1 = new PtCalibrateSphereResult { struct_size = (uint)sizeof(PtCalibrateSphereResult) };
        var r2 = new PtCalibrateSphereResult { struct_size = (uint)sizeof(PtCalibrateSphereResult) };
        using var paths = new Utf8Array(images);
        fixed (byte* pr = Utf8(reportPath), pr2 = Utf8(secondReportPath))
        {
            using var np = new NativeProgress(progress, cancellationToken);
            np.Check(NativeMethods.pt_calibrate_two_spheres(paths.Pointers, (nuint)images.Count, camera.Handle, &rig, &second,
                &o, secondRadiusM, pr, pr2, &Studio.OnProgress,
                np.User, &outRig, &outSecond, &r1, &r2));
        }
        var solved = Rig.FromNative(outRig) with { SecondSphere = SecondSphere.FromNative(outSecond) };
        return new TwoSphereCalibrationResult(solved, SphereResultFromNative(solved, r1), SphereResultFromNative(solved, r2));
    }

    /// <summary>
    /// Two cameras (<c>calibrate rig-camera</c>): the environment camera's pose in the marker frame
    /// from its own frames of the tag (<paramref name="images"/>, the camera fixed), with the
    /// solve's uncertainty. Frames without the tag, or disagreeing with the others (the camera
    /// moved), are refused and listed. Set the result's <see cref="RigCameraCalibrationResult.Camera"/>
    /// as <see cref="Rig.EnvironmentCamera"/> and save the rig.
    /// </summary>
    /// <exception cref="NotFoundException">No frame shows the rig's tag (the message lists why per file).</exception>
    public static unsafe RigCameraCalibrationResult CalibrateRigCamera(
        IReadOnlyList<string> images, CameraModel camera, Rig rig, string? reportPath = null, RigCameraCalibrationOptions? options = null,
        IProgress<(double Fraction, string Stage)>? progress = null, CancellationToken cancellationToken = default)
    {
        ArgumentNullException.ThrowIfNull(images);
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(rig);
        options ??= new RigCameraCalibrationOptions();
        cancellationToken.ThrowIfCancellationRequested();
        var o = new PtCalibrateRigCameraOptions();
        NativeMethods.pt_calibrate_rig_camera_options_defaults(&o);
        o.loss_px = options.LossPx;
        o.min_frames = options.MinFrames;
        o.corner_bias_px = options.CornerBiasPx;
        o.max_frame_rms_px = options.MaxFrameRmsPx;
        var r = rig.ToNative();
        var result = new PtCalibrateRigCameraResult { struct_size = (uint)sizeof(PtCalibrateRigCameraResult) };
        using var paths = new Utf8Array(images);
        fixed (byte* pr = Utf8(reportPath))
        {
            using var np = new NativeProgress(progress, cancellationToken);
            np.Check(NativeMethods.pt_calibrate_rig_camera(paths.Pointers, (nuint)images.Count, camera.Handle, &r, &o, pr,
                &Studio.OnProgress, np.User, &result));
        }
        return new RigCameraCalibrationResult(
            EnvironmentCamera.FromNative(result.camera)!, result.corner_rms_px, result.noise_sigma_px, result.time_s, result.frames_used,
            NativeMethods.ReadFixedString(result.rejected, PtCalibrateRigCameraResult.RejectedCapacity)
                .Split('\n', StringSplitOptions.RemoveEmptyEntries));
    }

    /// <summary>
    /// Measures the sphere's RGB reflectance from the tag's own reflection: the tag's white border
    /// seen directly and in the mirror, in the frames folder <paramref name="framesDir"/>
    /// (frames.json and its 8-bit frames, docs/formats.md#framesjson). Each frame's pose comes
    /// from the tag; the frames are linearised with <paramref name="responsePath"/> (null:
    /// frames.json's response, else sRGB) and their exposure and gain. <paramref name="rig"/>'s
    /// sphere must already be calibrated. Capture with the camera low over the tag, close to the sphere.
    /// </summary>
    /// <exception cref="NotFoundException">No frame shows the tag, or its reflection is too small (the message says what to capture).</exception>
    /// <exception cref="ProbeToolIOException">The folder or frames.json is missing.</exception>
    public static unsafe ReflectanceCalibrationResult CalibrateReflectance(
        string framesDir, CameraModel camera, Rig rig, string? responsePath = null, string? reportPath = null,
        ReflectanceCalibrationOptions? options = null, IProgress<(double Fraction, string Stage)>? progress = null,
        CancellationToken cancellationToken = default)
    {
        ArgumentNullException.ThrowIfNull(framesDir);
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(rig);
        options ??= new ReflectanceCalibrationOptions();
        cancellationToken.ThrowIfCancellationRequested();
        var o = new PtCalibrateReflectanceOptions();
        NativeMethods.pt_calibrate_reflectance_options_defaults(&o);
        o.low_code = options.LowCode;
        o.high_code = options.HighCode;
        o.min_pixels = options.MinPixels;
        var nativeRig = rig.ToNative();
        var outRig = new PtRig { struct_size = (uint)sizeof(PtRig) };
        var r = new PtCalibrateReflectanceResult { struct_size = (uint)sizeof(PtCalibrateReflectanceResult) };
        fixed (byte* pd = Utf8(framesDir), pp = Utf8(responsePath), pr = Utf8(reportPath))
        {
            using var np = new NativeProgress(progress, cancellationToken);
            np.Check(NativeMethods.pt_calibrate_reflectance(pd, pp, camera.Handle, &nativeRig, &o, pr,
                &Studio.OnProgress, np.User, &outRig, &r));
        }
        return new ReflectanceCalibrationResult(
            Rig.FromNative(outRig), Rgb.From(r.reflectance), Rgb.From(r.direct_rgb), Rgb.From(r.mirror_rgb),
            r.direct_pixels, r.mirror_pixels, r.cells, r.views_used, r.views_rejected, r.views_measured,
            r.views_measured >= 2 ? Rgb.From(r.view_spread) : null, r.time_s, (ResponseSource)r.response_source);
    }

    /// <summary>
    /// Writes printable targets at exact size into <paramref name="outDir"/>: chessboard.svg and
    /// chessboard_&lt;dpi&gt;dpi.png (apriltag_grid.svg and apriltag_grid_&lt;dpi&gt;dpi.png for an AprilTag grid) for <paramref name="board"/>, marker.svg and marker_&lt;dpi&gt;dpi.png
    /// with the rig's tag and the sphere's footprint. SVG sizes are in millimetres; print at 100%.
    /// </summary>
    public static unsafe void WriteTargets(string outDir, string board, Rig rig, double dpi = 300)
    {
        ArgumentNullException.ThrowIfNull(outDir);
        ArgumentNullException.ThrowIfNull(board);
        ArgumentNullException.ThrowIfNull(rig);
        var r = rig.ToNative();
        Status.Check(NativeMethods.pt_write_targets(outDir, board, &r, dpi));
    }

    internal static byte[]? Utf8(string? s) => s is null ? null : Encoding.UTF8.GetBytes(s + "\0");

    internal static void Check(PtStatus status, Studio.ProgressContext ctx, CancellationToken token)
    {
        if (status == PtStatus.Ok)
            return;
        string message = NativeMethods.LastError();
        if (ctx.Error is not null)
            ExceptionDispatchInfo.Throw(ctx.Error);
        var error = ProbeToolException.FromStatus((ProbeToolStatus)status, message);
        if (status == PtStatus.Cancelled && ctx.CancelledByToken)
            throw new OperationCanceledException("calibration was cancelled", error, token);
        throw error;
    }

    /// <summary>A native call's progress callback (<see cref="Studio.OnProgress"/>): the context it reports to, pinned for the call; <see cref="Check"/> its status (a callback's exception or the token's cancellation first).</summary>
    internal sealed unsafe class NativeProgress : IDisposable
    {
        private readonly Studio.ProgressContext _context;
        private readonly CancellationToken _token;
        private GCHandle _handle;

        public NativeProgress(IProgress<(double Fraction, string Stage)>? progress, CancellationToken token)
        {
            _context = new Studio.ProgressContext(progress, null, token);
            _token = token;
            _handle = GCHandle.Alloc(_context);
        }

        /// <summary>The callback's user pointer.</summary>
        public void* User => (void*)GCHandle.ToIntPtr(_handle);

        public void Check(PtStatus status) => Calibration.Check(status, _context, _token);

        public void Dispose()
        {
            if (_handle.IsAllocated) _handle.Free();
        }
    }

    /// <summary>NUL-terminated UTF-8 copies of strings in native memory, as a char** array.</summary>
    internal sealed unsafe class Utf8Array : IDisposable
    {
        private readonly nint[] _strings;
        private readonly nint _array;

        public Utf8Array(IReadOnlyList<string> items)
        {
            _strings = new nint[items.Count];
            for (int i = 0; i < items.Count; i++)
                _strings[i] = Marshal.StringToCoTaskMemUTF8(items[i] ?? throw new ArgumentException($"images[{i}] is null", nameof(items)));
            _array = Marshal.AllocCoTaskMem(Math.Max(1, items.Count) * sizeof(nint));
            for (int i = 0; i < items.Count; i++)
                ((nint*)_array)[i] = _strings[i];
        }

        public byte** Pointers => (byte**)_array;

        public void Dispose()
        {
            foreach (nint s in _strings)
                Marshal.FreeCoTaskMem(s);
            Marshal.FreeCoTaskMem(_array);
        }
    }
}
