// Raw layer of the probe and frame-source section of probetool.h ("/* ---- probe */"): struct
// mirrors, imports and handles, kept apart from NativeMethods.cs so that sections merge cleanly.
using System.Runtime.InteropServices;

namespace ProbeTool.Interop;

/// <summary>pt_probe_options.</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtProbeOptions
{
    public uint struct_size;
    public int env_height;
    public PtResponse response;
    public double min_cos_incidence;
    public int threads;
    public double half_life_frames;
    public double refresh_median_change;
    public double refresh_energy_change;
    public int refresh_frames;
    public double max_edge_width_px;
    public double max_dark_fraction;
    public int dark_code;
    public double max_bright_fraction;
    public int bright_code;
    public double min_pattern_match;
    public int refine_sphere;
    public nint response_path;     // const char*, borrowed for pt_probe_create
    public int check_exposure;
    public int hdr_weighting;
    public int lighting;
    public int light_method;
    public int bracket_hold_frames;
    public int bracket;              // pt_probe_bracket
    public double min_usable_fraction;
    public int auto_exposure;
}

/// <summary>pt_probe_timings.</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtProbeTimings
{
    public double track_ms, pose_ms, sphere_ms, checks_ms, unwrap_ms, accumulate_ms, total_ms;
    public double lighting_ms;
}

/// <summary>pt_probe_result.</summary>
[StructLayout(LayoutKind.Sequential)]
internal unsafe struct PtProbeResult
{
    public uint struct_size;
    public long index;
    public double timestamp_s;
    public int state;
    public int updated;
    public int refreshed;
    public int pose_valid;
    public PtPose pose;
    public fixed double sphere_center_px[2];
    public double sphere_radius_px;
    public fixed double sphere_center_c_m[3];
    public int sphere_refined;
    public long age_frames;
    public double age_s;
    public double confidence;
    public double pattern_match, dark_fraction, bright_fraction, edge_width_px;
    public double median_change, energy_change;
    public PtProbeTimings timings;
    public int pose_held;
    public int deferred;
    public int deferred_merged;
    public int bracket;
    public int bracket_length;
    public int ball_median_code;
    public double next_exposure_s;
}

/// <summary>pt_source_options. <c>studio_camera</c> is a borrowed pt_camera* (copied by pt_source_open).</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtSourceOptions
{
    public uint struct_size;
    public double exposure_s;
    public double gain;
    public int width, height;
    public double fps;
    public nint studio_camera;
    public PtRig studio_rig;
    public int studio_frame_count;
    public int studio_loop;
    public int threaded;
    public nint exposure_cycle_s;  // const double*, borrowed for pt_source_open
    public int exposure_cycle_count;
    public int studio_ideal;
}

/// <summary>pt_frame_info.</summary>
[StructLayout(LayoutKind.Sequential)]
internal struct PtFrameInfo
{
    public uint struct_size;
    public long index;
    public double timestamp_s, exposure_s, gain;
    public int has_truth;
    public PtPose truth_T_cm;
}

internal static unsafe partial class NativeMethods
{
    // ------------------------------------------------------------ probe
    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_lighting(ProbeHandle probe, PtLight* lights_out, nuint capacity, nuint* count_out,
                                                     double* sh9_out, double* ambient_sh9_out);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_probe_write_lighting_json(ProbeHandle probe, string path);

    [LibraryImport(LibraryName)]
    public static partial byte* pt_probe_state_name(int state);

    [LibraryImport(LibraryName)]
    public static partial void pt_probe_options_defaults(PtProbeOptions* options);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_create(CameraHandle camera, PtRig* rig, PtProbeOptions* options, out ProbeHandle probe);

    [LibraryImport(LibraryName)]
    public static partial void pt_probe_destroy(nint probe);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_process(ProbeHandle probe, ImageHandle frame, double timestamp_s, double exposure_s,
                                                    double gain, PtProbeResult* result);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_environment(ProbeHandle probe, out ImageHandle env);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_confidence(ProbeHandle probe, out ImageHandle confidence);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_sphere_map(ProbeHandle probe, int size, out ImageHandle map);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_reset(ProbeHandle probe);

    // ------------------------------------------------------------ frame sources
    [LibraryImport(LibraryName)]
    public static partial void pt_source_options_defaults(PtSourceOptions* options);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_source_open(string spec, PtSourceOptions* options, out SourceHandle source);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_source_read(SourceHandle source, out ImageHandle frame, PtFrameInfo* info);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_source_response(SourceHandle source, PtResponse* response, int* known);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_source_dropped(SourceHandle source, long* dropped);

    // ------------------------------------------------------------ brackets and exposure control

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_probe_flush(ProbeHandle probe, int* merged);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_source_set_exposure(SourceHandle source, double exposure_s, int* applied);

    [LibraryImport(LibraryName)]
    public static partial void pt_source_close(nint source);
}

/// <summary>Owns one <c>pt_probe*</c>; releasing calls <c>pt_probe_destroy</c>.</summary>
internal sealed class ProbeHandle : SafeHandle
{
    public ProbeHandle() : base(IntPtr.Zero, ownsHandle: true) { }

    public override bool IsInvalid => handle == IntPtr.Zero;

    protected override bool ReleaseHandle()
    {
        NativeMethods.pt_probe_destroy(handle);
        return true;
    }
}

/// <summary>Owns one <c>pt_source*</c>; releasing calls <c>pt_source_close</c> (which stops its capture thread).</summary>
internal sealed class SourceHandle : SafeHandle
{
    public SourceHandle() : base(IntPtr.Zero, ownsHandle: true) { }

    public override bool IsInvalid => handle == IntPtr.Zero;

    protected override bool ReleaseHandle()
    {
        NativeMethods.pt_source_close(handle);
        return true;
    }
}
