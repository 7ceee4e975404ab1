// Raw layer of the live probe section of probetool.h ("/* ---- live probe */"): imports and
// handles (the struct mirrors are generated: Structs.g.cs), kept apart from NativeMethods.cs so that sections merge cleanly.
using System.Runtime.InteropServices;

namespace ProbeTool.Interop;

/// <summary>pt_live_options.</summary>
internal unsafe partial struct PtLiveOptions
{
    public const int MaxGgxLevels = 16; // PT_LIVE_MAX_GGX_LEVELS
}

/// <summary>pt_live_stats.</summary>
internal unsafe partial struct PtLiveStats
{
    public const int ErrorCapacity = 512; // PT_LIVE_ERROR_CAPACITY
}

/// <summary>pt_snapshot_info.</summary>
internal unsafe partial struct PtSnapshotInfo
{
    public const int ReasonCapacity = 256;
}

internal static unsafe partial class NativeMethods
{
    // ------------------------------------------------------------ live probe
    [LibraryImport(LibraryName)]
    public static partial void pt_live_options_defaults(PtLiveOptions* options);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_live_probe_open(string spec, PtSourceOptions* source_options, CameraHandle camera, PtRig* rig,
                                                      PtProbeOptions* probe_options, PtLiveOptions* live_options,
                                                      out LiveProbeHandle probe);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_live_probe_create(CameraHandle camera, PtRig* rig, PtProbeOptions* probe_options,
                                                        PtLiveOptions* live_options, out LiveProbeHandle probe);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_live_probe_push(LiveProbeHandle probe, void* pixels, int width, int height, nuint stride_bytes,
                                                      int format, double exposure_s, double gain, double timestamp_s);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_live_probe_stats(LiveProbeHandle probe, PtLiveStats* stats);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_live_probe_wait(LiveProbeHandle probe, long after_sequence, double timeout_s,
                                                      out SnapshotHandle snapshot);

    [LibraryImport(LibraryName)]
    public static partial void pt_live_probe_stop(LiveProbeHandle probe);

    [LibraryImport(LibraryName)]
    public static partial void pt_live_probe_destroy(nint probe);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_snapshot_info_get(SnapshotHandle snapshot, PtSnapshotInfo* info);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_snapshot_maps(SnapshotHandle snapshot, float* rgb, nuint rgb_capacity, float* confidence,
                                                    nuint confidence_capacity);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_snapshot_sh(SnapshotHandle snapshot, double* coeffs, nuint capacity, double* sh9_out,
                                                  double* ambient_sh9_out);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_snapshot_lights(SnapshotHandle snapshot, PtLight* lights_out, nuint capacity, nuint* count_out);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_snapshot_irradiance(SnapshotHandle snapshot, float* rgb, nuint capacity);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_snapshot_ggx_level(SnapshotHandle snapshot, nuint level, double* roughness_out, int* height_out,
                                                         float* rgb, nuint capacity);

    [LibraryImport(LibraryName, StringMarshalling = StringMarshalling.Utf8)]
    public static partial PtStatus pt_snapshot_write_lighting_json(SnapshotHandle snapshot, string path);

    [LibraryImport(LibraryName)]
    public static partial void pt_snapshot_release(nint snapshot);
}

/// <summary>Owns one <c>pt_live_probe*</c>; releasing calls <c>pt_live_probe_destroy</c> (which stops and joins its worker).</summary>
internal sealed class LiveProbeHandle : SafeHandle
{
    public LiveProbeHandle() : base(IntPtr.Zero, ownsHandle: true) { }

    public override bool IsInvalid => handle == IntPtr.Zero;

    protected override bool ReleaseHandle()
    {
        NativeMethods.pt_live_probe_destroy(handle);
        return true;
    }
}

/// <summary>Owns one reference to a <c>pt_snapshot*</c>; releasing calls <c>pt_snapshot_release</c>.</summary>
internal sealed class SnapshotHandle : SafeHandle
{
    public SnapshotHandle() : base(IntPtr.Zero, ownsHandle: true) { }

    public override bool IsInvalid => handle == IntPtr.Zero;

    protected override bool ReleaseHandle()
    {
        NativeMethods.pt_snapshot_release(handle);
        return true;
    }
}

internal static unsafe partial class NativeMethods
{
    // ------------------------------------------------------------ prefiltered chains, irradiance maps
    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_prefilter_chain_create(int env_height, int kind, double* parameters, nuint count,
                                                             out PrefilterChainHandle chain);

    [LibraryImport(LibraryName)]
    public static partial void pt_prefilter_chain_destroy(nint chain);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_prefilter_chain_level_height(PrefilterChainHandle chain, nuint level, int* height_out);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_prefilter_chain_apply(PrefilterChainHandle chain, ImageHandle env, nint* levels_out, nuint count);

    [LibraryImport(LibraryName)]
    public static partial PtStatus pt_irradiance_map(ImageHandle env, int order, int height, out ImageHandle map);
}

/// <summary>Owns one <c>pt_prefilter_chain*</c>.</summary>
internal sealed class PrefilterChainHandle : SafeHandle
{
    public PrefilterChainHandle() : base(IntPtr.Zero, ownsHandle: true) { }

    public override bool IsInvalid => handle == IntPtr.Zero;

    protected override bool ReleaseHandle()
    {
        NativeMethods.pt_prefilter_chain_destroy(handle);
        return true;
    }
}
