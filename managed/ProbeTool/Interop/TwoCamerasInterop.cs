using System.Runtime.InteropServices;

namespace ProbeTool.Interop;

// Two cameras: rig.json's environment_camera, the fixed-camera probe, the scene frame's match,
// calibrate rig-camera and the studio's environment camera (probetool.h, "two cameras").

// The structs' fields are generated (Structs.g.cs, `make mirrors`); their constants here.

/// <summary>pt_environment_camera (696 bytes).</summary>
internal unsafe partial struct PtEnvironmentCamera
{
    public const int CameraModelCapacity = 256; // PT_CAMERA_MODEL_PATH_CAPACITY
}

/// <summary>pt_calibrate_rig_camera_result (1760 bytes).</summary>
internal unsafe partial struct PtCalibrateRigCameraResult
{
    public const int RejectedCapacity = 1024; // PT_SPHERE_REJECTED_CAPACITY
}

/// <summary>Owns one <c>pt_scene_camera*</c>; releasing calls <c>pt_scene_camera_destroy</c>.</summary>
internal sealed class SceneCameraHandle : SafeHandle
{
    public SceneCameraHandle() : base(IntPtr.Zero, ownsHandle: true) { }

    public override bool IsInvalid => handle == IntPtr.Zero;

    protected override bool ReleaseHandle()
    {
        NativeMethods.pt_scene_camera_destroy(handle);
        return true;
    }
}

internal static unsafe partial class NativeMethods
{
    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_scene_camera_create(CameraHandle camera, PtRig* rig, PtProbeOptions* options, out SceneCameraHandle scene);

    [LibraryImport(LibraryName)]
    public static partial void pt_scene_camera_destroy(nint scene);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_scene_camera_process_live(SceneCameraHandle scene, ImageHandle frame, double timestamp_s,
                                                               LiveProbeHandle environment_probe, double max_age_s, PtSceneFrame* frame_out);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_live_probe_open_fixed_camera(string spec, PtSourceOptions* source_options, CameraHandle camera, PtRig* rig,
                                                                  PtPose* T_cm, PtProbeOptions* probe_options, PtLiveOptions* live_options,
                                                                  out LiveProbeHandle probe);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_live_probe_open_two_cameras(string scene_spec, string environment_spec, PtSourceOptions* source_options,
                                                                 CameraHandle scene_camera, CameraHandle environment_camera, PtRig* rig,
                                                                 PtPose* environment_T_cm, double max_age_s, PtProbeOptions* probe_options,
                                                                 PtLiveOptions* live_options, out LiveProbeHandle probe);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_live_probe_create_two_cameras(CameraHandle scene_camera, CameraHandle environment_camera, PtRig* rig,
                                                                   PtPose* environment_T_cm, double max_age_s, PtProbeOptions* probe_options,
                                                                   PtLiveOptions* live_options, out LiveProbeHandle probe);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_live_probe_push_scene(LiveProbeHandle probe, void* pixels, int width, int height, nuint stride_bytes,
                                                           int format, double exposure_s, double gain, double timestamp_s);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_snapshot_scene_get(SnapshotHandle snapshot, PtSnapshotScene* scene);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_scene_camera_process(SceneCameraHandle scene, ImageHandle frame, double timestamp_s, ProbeHandle environment_probe,
                                                          double max_age_s, PtSceneFrame* frame_out);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_rig_load_environment_camera(string path, PtEnvironmentCamera* camera);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_rig_save_environment_camera(string path, PtEnvironmentCamera* camera);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_create_fixed_camera(CameraHandle camera, PtRig* rig, PtPose* T_cm, PtProbeOptions* options,
                                                               out ProbeHandle probe);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_match_scene_frame(ProbeHandle probe, double scene_timestamp_s, double max_age_s, PtSceneMatch* match);

    [LibraryImport(LibraryName)]
    public static partial void pt_calibrate_rig_camera_options_defaults(PtCalibrateRigCameraOptions* options);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_calibrate_rig_camera(
        byte** image_paths, nuint image_count, CameraHandle camera, PtRig* rig, PtCalibrateRigCameraOptions* options, byte* report_path,
        delegate* unmanaged[Cdecl]<void*, double, byte*, int> progress, void* progress_user, PtCalibrateRigCameraResult* result);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_studio_environment_camera_defaults(PtRig* rig, PtEnvironmentCameraOptions* options, out CameraHandle camera);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_studio_fisheye_environment_camera_defaults(PtRig* rig, PtEnvironmentCameraOptions* options, out CameraHandle camera);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_studio_write_environment_camera(
        StudioHandle studio, PtEnvironmentCameraOptions* options, PtSequenceOptions* scene, string out_dir,
        delegate* unmanaged[Cdecl]<void*, double, byte*, int> progress, void* progress_user);
}
