// Raw layer: one LibraryImport per function of native/include/probetool/probetool.h; the blittable
// mirrors of its structs are generated from the header (Structs.g.cs, `make mirrors`), this file
// adds only their constants and helpers (partial structs); nothing here checks statuses (see
// Status.Check) or owns memory beyond what the SafeHandles do.
using System.Runtime.CompilerServices;
using System.Runtime.InteropServices;

namespace ProbeTool.Interop;

/// <summary>pt_status.</summary>
internal enum PtStatus : int
{
    Ok = 0,
    InvalidArgument = 1,
    IO = 2,
    Format = 3,
    BufferTooSmall = 4,
    NotFound = 5,
    Cancelled = 6,
    Internal = 7,
}

/// <summary>pt_pixel_type.</summary>
internal enum PtPixelType : int
{
    U8 = 0,
    F32 = 1,
}

/// <summary>pt_response_kind.</summary>
internal enum PtResponseKind : int
{
    Linear = 0,
    Srgb = 1,
    Gamma = 2,
}

/// <summary>pt_photo_metadata: each value with its has_ flag.</summary>
internal unsafe partial struct PtPhotoMetadata
{
    public const int TextCapacity = 64;
}

/// <summary>pt_load_report (40 bytes).</summary>
internal partial struct PtLoadReport
{
    public static PtLoadReport Create() => new() { struct_size = (uint)Unsafe.SizeOf<PtLoadReport>() };
}

/// <summary>pt_camera_desc (656 bytes).</summary>
internal unsafe partial struct PtCameraDesc
{
    public const int LensmodelNameCapacity = 128; // PT_LENSMODEL_NAME_CAPACITY
    public const int MaxIntrinsics = 64;          // PT_MAX_INTRINSICS
}

/// <summary>pt_rig (112 bytes).</summary>
internal unsafe partial struct PtRig
{
    public const int FamilyNameCapacity = 32; // PT_FAMILY_NAME_CAPACITY
}

/// <summary>pt_sequence_options (136 bytes).</summary>
internal unsafe partial struct PtSequenceOptions
{
    public const int MaxExposures = 8;
}

/// <summary>pt_calibrate_sphere_result (1160 bytes).</summary>
internal unsafe partial struct PtCalibrateSphereResult
{
    public const int RejectedCapacity = 1024; // PT_SPHERE_REJECTED_CAPACITY
}

/// <summary>pt_hdr_clipped_light (240 bytes).</summary>
internal unsafe partial struct PtHdrClippedLight
{
    public const int WhyCapacity = 128; // PT_HDR_WHY_CAPACITY
}

/// <summary>pt_hdr_direction_merge_report.</summary>
internal partial struct PtHdrDirectionMergeReport
{
    public const int MaxClippedLights = 8; // PT_HDR_MAX_CLIPPED_LIGHTS
}

/// <summary>pt_ball_image_report.</summary>
internal unsafe partial struct PtBallImageReport
{
    public const int TextCapacity = 192; // PT_BALL_TEXT_CAPACITY
}

/// <summary>
/// Every function of probetool.h. Strings cross as UTF-8. Functions returning <c>const char*</c>
/// return a raw pointer (the native side owns it; it must not be freed by the marshaller).
/// </summary>
internal static unsafe partial class NativeMethods
{
    /// <summary>The library name the resolver (<see cref="NativeLibraryResolver"/>) answers for.</summary>
    public const string LibraryName = "probetool";

    static NativeMethods() => NativeLibraryResolver.Install();

    // ------------------------------------------------------------ version and errors
    [LibraryImport(LibraryName)]
    public static partial void pt_version(int* major, int* minor, int* patch);

    [LibraryImport(LibraryName)]
    public static partial byte* pt_last_error();

    [LibraryImport(LibraryName)]
    public static partial byte* pt_status_name(PtStatus status);

    // ------------------------------------------------------------ images
    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_image_create(int width, int height, int channels, PtPixelType type,
                                                   out ImageHandle image);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_image_load(string path, PtLoadReport* report, out ImageHandle image);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_image_save(ImageHandle image, string path, int exr_float32);

    [LibraryImport(LibraryName)]
    public static partial void pt_image_destroy(nint image);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_image_get_info(ImageHandle image, out PtImageInfo info);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_image_read_pixels(ImageHandle image, void* buffer, nuint capacity_bytes);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_image_write_pixels(ImageHandle image, void* buffer, nuint size_bytes);

    // ------------------------------------------------------------ photographs
    [LibraryImport(LibraryName)]
    public static partial void pt_photo_options_defaults(PtPhotoOptions* options);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_photo_info_read(string path, PtPhotoOptions* options, PtPhotoInfo* info);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_photo_load(string path, PtPhotoOptions* options, out ImageHandle image, PtPhotoInfo* info);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_photo_write_jpeg(ImageHandle rgb8, string path, int quality, PtPhotoMetadata* metadata);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_photo_write_dng(ImageHandle linearRgb, string path, PtPhotoMetadata* metadata);

    // ------------------------------------------------------------ camera models
    [LibraryImport(LibraryName)]
    public static partial void pt_camera_desc_defaults(PtCameraDesc* desc);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_camera_create(PtCameraDesc* desc, out CameraHandle camera);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_camera_load(string path, out CameraHandle camera);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_camera_save(CameraHandle camera, string path);

    [LibraryImport(LibraryName)]
    public static partial void pt_camera_destroy(nint camera);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_camera_describe(CameraHandle camera, PtCameraDesc* desc);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_camera_project(CameraHandle camera, double* points, nuint n,
                                                     double* pixels_out, nuint pixels_capacity);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_camera_unproject(CameraHandle camera, double* pixels, nuint n,
                                                       double* rays_out, nuint rays_capacity);

    // ------------------------------------------------------------ poses, rigs
    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_pose_look_at(double* eye_m, double* target_m, double* up, PtPose* pose);

    [LibraryImport(LibraryName)]
    public static partial void pt_rig_defaults(PtRig* rig);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_rig_load(string path, PtRig* rig);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_rig_save(PtRig* rig, string path);

    // ------------------------------------------------------------ synthetic studio
    [LibraryImport(LibraryName)]
    public static partial void pt_studio_options_defaults(PtStudioOptions* options);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_studio_create(PtStudioOptions* options, CameraHandle camera,
                                                    out StudioHandle studio);

    [LibraryImport(LibraryName)]
    public static partial void pt_studio_destroy(nint studio);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_studio_render(StudioHandle studio, PtPose* T_cm, double exposure_s,
                                                    ulong seed, out ImageHandle frame);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_studio_truth_environment(StudioHandle studio, int height, out ImageHandle env);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_studio_dominant_light(StudioHandle studio, double* direction_out,
                                                            double* irradiance_out);

    [LibraryImport(LibraryName)]
    public static partial void pt_sequence_options_defaults(PtSequenceOptions* options);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_studio_write_sequence(
        StudioHandle studio, PtSequenceOptions* options, string out_dir,
        delegate* unmanaged[Cdecl]<void*, double, byte*, int> progress, void* progress_user);

    // ------------------------------------------------------------ calibration
    [LibraryImport(LibraryName)]
    public static partial void pt_calibrate_camera_options_defaults(PtCalibrateCameraOptions* options);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_calibrate_camera(
        byte** image_paths, nuint image_count, byte* board, PtCalibrateCameraOptions* options,
        byte* camera_out_path, byte* report_path,
        delegate* unmanaged[Cdecl]<void*, double, byte*, int> progress, void* progress_user,
        PtCalibrateCameraResult* result_out);

    [LibraryImport(LibraryName)]
    public static partial void pt_calibrate_sphere_options_defaults(PtCalibrateSphereOptions* options);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_calibrate_sphere(
        byte** image_paths, nuint image_count, CameraHandle camera, PtRig* nominal,
        PtCalibrateSphereOptions* options, byte* report_path,
        delegate* unmanaged[Cdecl]<void*, double, byte*, int> progress, void* progress_user,
        PtRig* rig_out, PtCalibrateSphereResult* result_out);

    [LibraryImport(LibraryName)]
    public static partial void pt_calibrate_reflectance_options_defaults(PtCalibrateReflectanceOptions* options);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_calibrate_reflectance(
        byte* frames_dir, byte* response_path, CameraHandle camera, PtRig* rig,
        PtCalibrateReflectanceOptions* options, byte* report_path,
        delegate* unmanaged[Cdecl]<void*, double, byte*, int> progress, void* progress_user,
        PtRig* rig_out, PtCalibrateReflectanceResult* result_out);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_write_targets(string out_dir, string board, PtRig* rig, double dpi);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_board_poses(CameraHandle camera, string board, int count, ulong seed, double max_tilt_deg,
                                                  PtPose* poses_out, nuint capacity);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_board_render(CameraHandle camera, string board, PtPose* T_cb, int supersampling,
                                                   double noise_codes, ulong seed, out ImageHandle image);

    // ------------------------------------------------------------ unwrap
    [LibraryImport(LibraryName)]
    public static partial void pt_unwrap_options_defaults(PtUnwrapOptions* options);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_unwrap(ImageHandle frame, CameraHandle camera, PtRig* rig, PtPose* T_cm,
                                             PtUnwrapOptions* options, out ImageHandle env,
                                             out ImageHandle confidence);

    /// <summary>pt_unwrap with <c>confidence_out</c> = NULL.</summary>
    [LibraryImport(LibraryName, EntryPoint = "pt_unwrap")]
    public static partial PtStatus pt_unwrap_no_confidence(ImageHandle frame, CameraHandle camera, PtRig* rig,
                                                           PtPose* T_cm, PtUnwrapOptions* options,
                                                           out ImageHandle env, nint confidence_null);

    // ------------------------------------------------------------ lighting
    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_sh9_project(ImageHandle env, ImageHandle weights, double* coeffs_out);

    /// <summary>pt_sh9_project with <c>weights</c> = NULL.</summary>
    [LibraryImport(LibraryName, EntryPoint = "pt_sh9_project")]
    public static partial PtStatus pt_sh9_project_unweighted(ImageHandle env, nint weights_null, double* coeffs_out);

    [LibraryImport(LibraryName)]
    public static partial void pt_light_options_defaults(PtLightOptions* options);

    /// <summary>pt_extract_lights with <c>clip_mask</c> and <c>weights</c> = NULL.</summary>
    [LibraryImport(LibraryName, EntryPoint = "pt_extract_lights")]
    public static partial PtStatus pt_extract_lights_plain(ImageHandle env, nint clip_mask_null, nint weights_null,
                                                           PtLightOptions* options, PtLight* lights_out, nuint capacity,
                                                           nuint* count_out, double* ambient_sh9_out);
    // ------------------------------------------------------------ hdr
    [LibraryImport(LibraryName)]
    public static partial void pt_hdr_calibrate_options_defaults(PtHdrCalibrateOptions* options);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_hdr_calibrate_response(string frames_dir, PtHdrCalibrateOptions* options,
                                                             string response_out, PtHdrCalibrationReport* report);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_hdr_response_load(string path, float* linear_out, nuint capacity);

    [LibraryImport(LibraryName)]
    public static partial void pt_hdr_merge_options_defaults(PtHdrMergeOptions* options);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_hdr_merge(string frames_dir, string? response_path, PtHdrMergeOptions* options,
                                                string exr_out, string? clipped_out, PtHdrMergeReport* report);

    [LibraryImport(LibraryName)]
    public static partial void pt_hdr_direction_merge_options_defaults(PtHdrDirectionMergeOptions* options);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_hdr_merge_directions(string frames_dir, string? response_path, CameraHandle camera,
                                                           PtRig* rig, PtPose* poses, nuint pose_count,
                                                           PtHdrDirectionMergeOptions* options, string env_out,
                                                           string? confidence_out, PtHdrDirectionMergeReport* report);

    [LibraryImport(LibraryName)]
    public static partial void pt_ball_options_defaults(PtBallOptions* options);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_ball_process(
        byte** images, nuint image_count, byte** back_images, nuint back_count, PtBallOptions* options, byte* out_dir,
        delegate* unmanaged[Cdecl]<void*, double, byte*, int> progress, void* progress_user, PtBallReport* report,
        PtBallImageReport* image_reports, nuint image_report_capacity);

    // ------------------------------------------------------------ helpers

    /// <summary>A native NUL-terminated UTF-8 string (borrowed), "" for NULL.</summary>
    public static string FromUtf8(byte* s) => s == null ? "" : Marshal.PtrToStringUTF8((nint)s) ?? "";

    /// <summary>pt_last_error() as a managed string.</summary>
    public static string LastError() => FromUtf8(pt_last_error());

    /// <summary>pt_status_name(status) as a managed string.</summary>
    public static string StatusName(PtStatus status) => FromUtf8(pt_status_name(status));

    /// <summary>Reads a fixed char buffer up to its first NUL.</summary>
    public static string ReadFixedString(byte* buffer, int capacity)
    {
        var span = new ReadOnlySpan<byte>(buffer, capacity);
        int n = span.IndexOf((byte)0);
        return System.Text.Encoding.UTF8.GetString(n < 0 ? span : span[..n]);
    }

    /// <summary>Writes <paramref name="value"/> into a fixed char buffer, NUL-terminated.</summary>
    /// <exception cref="ArgumentException">The UTF-8 form does not fit with its NUL.</exception>
    public static void WriteFixedString(byte* buffer, int capacity, string value, string what)
    {
        var span = new Span<byte>(buffer, capacity);
        span.Clear();
        int needed = System.Text.Encoding.UTF8.GetByteCount(value);
        if (needed >= capacity)
            throw new ArgumentException($"{what} \"{value}\" is {needed} bytes in UTF-8; at most {capacity - 1} fit.", what);
        System.Text.Encoding.UTF8.GetBytes(value, span);
    }
}
