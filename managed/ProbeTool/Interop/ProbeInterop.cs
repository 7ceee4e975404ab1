// Raw layer of the probe and frame-source section of probetool.h ("/* ---- probe */"): imports
// and handles (the struct mirrors are generated: Structs.g.cs), kept apart from NativeMethods.cs so that sections merge cleanly.
using System.Runtime.InteropServices;

namespace ProbeTool.Interop;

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
