using System.Runtime.InteropServices;

namespace ProbeTool.Interop;

// Two spheres: rig.json's second_sphere and the lights' near-field evidence (probetool.h,
// "two spheres").

internal static unsafe partial class NativeMethods
{
    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_studio_create_two_spheres(PtStudioOptions* options, CameraHandle camera, PtSecondSphere* second,
                                                               PtPointLight* lights, nuint count, out StudioHandle studio);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_point_light_parse(string text, string name, PtPointLight* light);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_rig_load_second_sphere(string path, PtSecondSphere* second);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_rig_save_second_sphere(string path, PtSecondSphere* second);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_set_second_sphere(ProbeHandle probe, PtSecondSphere* second);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_lights_near_field(ProbeHandle probe, PtLightNearField* lights, nuint capacity, nuint* count);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_live_probe_open_two_spheres(string spec, PtSourceOptions* source_options, CameraHandle camera,
                                                                  PtRig* rig, PtSecondSphere* second, PtProbeOptions* probe_options,
                                                                  PtLiveOptions* live_options, out LiveProbeHandle probe);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_live_probe_create_two_spheres(CameraHandle camera, PtRig* rig, PtSecondSphere* second,
                                                                    PtProbeOptions* probe_options, PtLiveOptions* live_options,
                                                                    out LiveProbeHandle probe);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_snapshot_lights_near_field(SnapshotHandle snapshot, PtLightNearField* lights, nuint capacity, nuint* count);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_calibrate_two_spheres(
        byte** image_paths, nuint image_count, CameraHandle camera, PtRig* nominal, PtSecondSphere* nominal_second,
        PtCalibrateSphereOptions* options, double second_radius_m, byte* report_path, byte* second_report_path,
        delegate* unmanaged[Cdecl]<void*, double, byte*, int> progress, void* progress_user,
        PtRig* rig_out, PtSecondSphere* second_out, PtCalibrateSphereResult* result_out,
        PtCalibrateSphereResult* second_result_out);
}
