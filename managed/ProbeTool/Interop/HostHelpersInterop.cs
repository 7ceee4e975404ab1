// Raw layer of the "host helpers" section of probetool.h: what a .NET host would otherwise compute itself.
using System.Runtime.InteropServices;

namespace ProbeTool.Interop;

/// <summary>pt_pose_entry.</summary>
internal unsafe partial struct PtPoseEntry
{
    public const int FileCapacity = 256; // PT_POSE_FILE_CAPACITY
}

internal static unsafe partial class NativeMethods
{
    // ------------------------------------------------------------ host helpers
    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_dominant_light(ImageHandle env, double cone_deg, double threshold, double* direction_out,
                                                     double* irradiance_out, double* solid_angle_sr_out);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_dominant_light_confident(ImageHandle env, ImageHandle confidence, double min_confidence, double cone_deg,
                                                               double threshold, double* direction_out, double* irradiance_out,
                                                               double* solid_angle_sr_out);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_sh_evaluate(double* coeffs, int order, int quantity, double* directions, nuint n,
                                                  double* rgb_out, nuint capacity);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_luminance(double* rgb, nuint n, double* out_, nuint capacity);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_envmap_directions(int width, int height, double* directions_out, nuint capacity);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_envmap_texels(int width, int height, double* directions, nuint n, double* uv_out, nuint capacity);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_camera_sphere_maps(ImageHandle env, ImageHandle irradiance, PtPose* T_cm, int size,
                                                         out ImageHandle mirror, out ImageHandle diffuse);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_poses_load(string path, PtPoseEntry* entries_out, nuint capacity, nuint* count_out);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_source_frame_count(SourceHandle source, long* count_out);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_probe_append_frame_jsonl(ProbeHandle probe, long frame_index, string path);
}
