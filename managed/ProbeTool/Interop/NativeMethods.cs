// Raw layer: one LibraryImport per function of native/include/probetool/probetool.h and blittable
// mirrors of its structs. Field names follow the C header; nothing here checks statuses (see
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

/// <summary>pt_light (88 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtLight
{
    public int id;
    public fixed double direction[3];
    public fixed double rgb[3];
    public double solid_angle_sr;
    public double angular_radius_deg;
    public double confidence;
    public int clipped;
}

/// <summary>pt_light_options.</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtLightOptions
{
    public uint struct_size;
    public int method;
    public int max_lights;
    public int paper_height;
    public double paper_threshold;
    public int median_cut_levels;
    public double min_share;
    public double region_fraction;
    public double max_radius_deg;
    public double clip_threshold;
}

/// <summary>pt_image_info (16 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtImageInfo
{
    public int width;
    public int height;
    public int channels;
    public PtPixelType type;
}

/// <summary>pt_photo_metadata: each value with its has_ flag.</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtPhotoMetadata
{
    public const int TextCapacity = 64;
    public uint struct_size;
    public int has_exposure_s; public double exposure_s;
    public int has_iso; public double iso;
    public int has_gain; public double gain;
    public int has_f_number; public double f_number;
    public int has_focal_length_mm; public double focal_length_mm;
    public int has_focal_length_35mm; public double focal_length_35mm;
    public int has_focal_plane_px_per_mm_x; public double focal_plane_px_per_mm_x;
    public int has_focal_plane_px_per_mm_y; public double focal_plane_px_per_mm_y;
    public int has_sensor_width_mm; public double sensor_width_mm;
    public int has_sensor_height_mm; public double sensor_height_mm;
    public int has_orientation; public int orientation;
    public int has_make; public fixed byte make[TextCapacity];
    public int has_model; public fixed byte model[TextCapacity];
}

/// <summary>pt_photo_info.</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtPhotoInfo
{
    public uint struct_size;
    public int format;
    public int width, height, channels, bits, linear;
    public PtPhotoMetadata metadata;
}

/// <summary>pt_photo_options.</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtPhotoOptions
{
    public uint struct_size;
    public long max_pixels;
    public int apply_orientation;
    public int raw_half_size;
}

/// <summary>pt_load_report (40 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtLoadReport
{
    public uint struct_size;
    public long negative_count;
    public long nan_count;
    public long inf_count;
    public double most_negative;

    public static PtLoadReport Create() => new() { struct_size = (uint)Unsafe.SizeOf<PtLoadReport>() };
}

/// <summary>pt_camera_desc (656 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtCameraDesc
{
    public const int LensmodelNameCapacity = 128; // PT_LENSMODEL_NAME_CAPACITY
    public const int MaxIntrinsics = 64;          // PT_MAX_INTRINSICS

    public uint struct_size;
    public fixed byte lensmodel[LensmodelNameCapacity];
    public int num_intrinsics;
    public fixed double intrinsics[MaxIntrinsics];
    public int width;
    public int height;
}

/// <summary>pt_pose (96 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtPose
{
    public fixed double rotation[9];
    public fixed double translation_m[3];
}

/// <summary>pt_rig (112 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtRig
{
    public const int FamilyNameCapacity = 32; // PT_FAMILY_NAME_CAPACITY

    public uint struct_size;
    public fixed byte marker_family[FamilyNameCapacity];
    public int marker_id;
    public double marker_size_m;
    public fixed double sphere_center_m[3];
    public double sphere_radius_m;
    public fixed double sphere_reflectance[3];
    public double sphere_fresnel;
}

/// <summary>pt_response (16 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtResponse
{
    public PtResponseKind kind;
    public double gamma;
}

/// <summary>pt_studio_options (312 bytes). <c>hdri_path</c> is a borrowed NUL-terminated UTF-8 string.</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtStudioOptions
{
    public uint struct_size;
    public byte* hdri_path;
    public double env_rotation_deg;
    public double env_scale;
    public PtRig rig;
    public fixed double table_albedo[3];
    public double table_half_extent_m;
    public double gain;
    public PtResponse response;
    public double noise_sigma;
    public double shot_noise;
    public int supersampling;
    public int threads;
    public int mirror_reflects_table;
    public int support;
    public double support_radius_m;
    public fixed double support_albedo[3];
    public int camera_body;
    public double vignetting;
    public double chromatic_aberration;
    public double white_balance_drift;
    public double white_balance_period_frames;
    public int motion_blur;
}

/// <summary>pt_sequence_options (136 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtSequenceOptions
{
    public const int MaxExposures = 8;

    public uint struct_size;
    public int frame_count;
    public double fps;
    public fixed double exposures_s[MaxExposures];
    public int exposure_count;
    public double orbit_radius_m;
    public double orbit_height_m;
    public double orbit_start_deg;
    public double orbit_sweep_deg;
    public ulong seed;
    public int truth_env_height;
    public int jpeg_quality;
}

/// <summary>pt_unwrap_options (48 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtUnwrapOptions
{
    public uint struct_size;
    public int env_height;
    public PtResponse response;
    public double exposure_s;
    public double gain;
    public double min_cos_incidence;
}

/// <summary>pt_calibrate_camera_options (40 bytes). <c>lensmodel</c> is a borrowed NUL-terminated UTF-8 string.</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtCalibrateCameraOptions
{
    public uint struct_size;
    public byte* lensmodel;
    public int reject_outliers;
    public int folds;
    public double auto_tolerance;
    public int opencv_baseline;
}

/// <summary>pt_calibrate_camera_result (208 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtCalibrateCameraResult
{
    public uint struct_size;
    public fixed byte lensmodel[PtCameraDesc.LensmodelNameCapacity];
    public int views_used, views_rejected;
    public int points, outliers;
    public double rms_px, rms_all_px, opencv_rms_px, time_s, opencv_time_s, center_sigma_px;
    public double opencv_inliers_rms_px;
}

/// <summary>pt_calibrate_sphere_options (64 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtCalibrateSphereOptions
{
    public uint struct_size;
    public double radius_m;
    public double loss_px;
    public int min_views;
    public double min_spread_deg;
    public double min_radius_px;
    public int holdout_every;
    public double guess_tolerance_m;
}

/// <summary>pt_calibrate_sphere_result (1160 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtCalibrateSphereResult
{
    public uint struct_size;
    public fixed double center_m[3];
    public double radius_m;
    public fixed double center_sigma_mm[3];
    public double radius_sigma_mm;
    public double tag_rms_px, edge_rms_px, heldout_edge_rms_px, spread_deg, time_s;
    public int views_used, views_rejected;
    public const int RejectedCapacity = 1024; // PT_SPHERE_REJECTED_CAPACITY
    public fixed byte rejected[RejectedCapacity];
}

/// <summary>pt_calibrate_reflectance_options (16 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtCalibrateReflectanceOptions
{
    public uint struct_size;
    public int low_code, high_code, min_pixels;
}

/// <summary>pt_calibrate_reflectance_result (144 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtCalibrateReflectanceResult
{
    public uint struct_size;
    public fixed double reflectance[3];
    public fixed double direct_rgb[3];
    public fixed double mirror_rgb[3];
    public int direct_pixels, mirror_pixels, cells;
    public int views_used, views_rejected, views_measured;
    public fixed double view_spread[3];
    public double time_s;
    public int response_source;
}

/// <summary>pt_hdr_calibrate_options (32 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtHdrCalibrateOptions
{
    public uint struct_size;
    public double smoothness;
    public int bins;
    public int samples_per_bin;
    public ulong seed;
}

/// <summary>pt_hdr_calibration_report (48 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtHdrCalibrationReport
{
    public uint struct_size;
    public int frame_count;
    public fixed int samples[3];
    public fixed double rms_log_residual[3];
}

/// <summary>pt_hdr_merge_options (20 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtHdrMergeOptions
{
    public uint struct_size;
    public int low_code;
    public int high_code;
    public int exposure_weighting;
    public int threads;
}

/// <summary>pt_hdr_merge_report (56 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtHdrMergeReport
{
    public uint struct_size;
    public int frame_count;
    public int response_source;
    public double min_exposure_s;
    public double max_exposure_s;
    public long clipped_pixels;
    public long unmeasured_pixels;
    public double max_radiance;
}

/// <summary>pt_hdr_clipped_light (240 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtHdrClippedLight
{
    public const int WhyCapacity = 128; // PT_HDR_WHY_CAPACITY
    public fixed double direction[3];
    public double solid_angle_sr;
    public int texels;
    public fixed double irradiance_lower_bound[3];
    public int recovered;
    public fixed double irradiance_recovered[3];
    public fixed byte why_not_recovered[WhyCapacity];
}

/// <summary>pt_hdr_direction_merge_options (40 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtHdrDirectionMergeOptions
{
    public uint struct_size;
    public int env_height;
    public double min_cos_incidence;
    public PtHdrMergeOptions merge;
}

/// <summary>pt_hdr_direction_merge_report.</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtHdrDirectionMergeReport
{
    public const int MaxClippedLights = 8; // PT_HDR_MAX_CLIPPED_LIGHTS
    public uint struct_size;
    public int frame_count;
    public int response_source;
    public int static_camera;
    public double coverage;
    public long clipped_texels;
    public int clipped_light_count;
    public ClippedLights clipped_lights;
    public int poses_from_tag;
    public int tag_tracked_frames;

    [InlineArray(MaxClippedLights)]
    public struct ClippedLights
    {
        private PtHdrClippedLight _first;
    }
}

/// <summary>pt_ball_options (120 bytes).</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtBallOptions
{
    public uint struct_size;
    public double* exposures_s;
    public nuint exposure_count;
    public double* circles;
    public nuint circle_count;
    public byte* camera_path;
    public double fov_deg;
    public byte* response;
    public double rotate_deg;
    public fixed double up[3];
    public int env_height;
    public double reflectance;
    public int threads;
}

/// <summary>pt_ball_image_report.</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtBallImageReport
{
    public const int TextCapacity = 192; // PT_BALL_TEXT_CAPACITY
    public int set;
    public int width, height;
    public int used;
    public fixed double centre_px[2];
    public double radius_px;
    public double rim_rms_px;
    public int rim_edges, rim_inliers;
    public double exposure_s, gain;
    public double angular_radius_deg;
    public fixed byte camera[64];
    public fixed byte exposure_source[32];
    public fixed byte why[TextCapacity];
}

/// <summary>pt_ball_report.</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtBallReport
{
    public uint struct_size;
    public int image_count;
    public int perspective;
    public fixed byte mapping[96];
    public fixed byte response_source[128];
    public fixed byte blind_spot[PtBallImageReport.TextCapacity];
    public double coverage;
    public long clipped_texels;
    public double clipped_solid_angle_sr;
    public int back_used;
    public fixed double back_rotation[9];
    public double back_alignment_residual;
    public fixed double dominant_direction[3];
    public int light_count;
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
