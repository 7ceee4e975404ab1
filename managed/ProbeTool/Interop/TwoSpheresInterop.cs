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
    public static partial PtStatus pt_rig_load_second_sphere(string path, PtSecondSphere* second);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_rig_save_second_sphere(string path, PtSecondSphere* second);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_set_second_sphere(ProbeHandle probe, PtSecondSphere* second);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_lights_near_field(ProbeHandle probe, PtLightNearField* lights, nuint capacity, nuint* count);
}
