using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>
/// The native glossy prefiltered chain (<c>pt_prefilter_chain</c>): one level per GGX lobe, each an equirect map
/// at its own resolution, an exact quadrature of the lobe over the map's texels (docs/conventions.md). What the
/// renderer's GGX material samples; the tables are built once per (map height, lobes).
/// </summary>
public sealed class Prefilter : IDisposable
{
    private readonly PrefilterChainHandle _handle;
    private readonly double[] _roughness;

    private Prefilter(PrefilterChainHandle handle, double[] roughness) => (_handle, _roughness) = (handle, roughness);

    /// <summary>A GGX chain for maps of <paramref name="envHeight"/> rows (a power of two &gt;= 4), one level per perceptual roughness in (0, 1], increasing.</summary>
    /// <exception cref="ProbeToolArgumentException">A height or roughness out of range (the message names it).</exception>
    public static unsafe Prefilter Ggx(int envHeight, IReadOnlyList<double> roughness)
    {
        ArgumentNullException.ThrowIfNull(roughness);
        double[] r = roughness.ToArray();
        PrefilterChainHandle h;
        fixed (double* p = r)
            Status.Check(NativeMethods.pt_prefilter_chain_create(envHeight, 1 /* PT_LOBE_GGX */, p, (nuint)r.Length, out h));
        return new Prefilter(h, r);
    }

    /// <summary>The roughness of each level.</summary>
    public IReadOnlyList<double> Roughness => _roughness;

    /// <summary>Filters <paramref name="env"/> (float RGB, the chain's height) into one map per level.</summary>
    public unsafe IReadOnlyList<PrefilteredLevel> Apply(NativeImage env)
    {
        ArgumentNullException.ThrowIfNull(env);
        ObjectDisposedException.ThrowIf(_handle.IsClosed, this);
        var raw = new nint[_roughness.Length];
        fixed (nint* p = raw)
            Status.Check(NativeMethods.pt_prefilter_chain_apply(_handle, env.Handle, p, (nuint)raw.Length));
        var levels = new PrefilteredLevel[raw.Length];
        for (int i = 0; i < raw.Length; i++)
        {
            var h = new ImageHandle();
            System.Runtime.InteropServices.Marshal.InitHandle(h, raw[i]);
            using var image = NativeImage.Adopt(h);
            levels[i] = new PrefilteredLevel(_roughness[i], new EquirectMap(image.Width, image.Height, image.ReadFloats()));
        }
        return levels;
    }

    /// <summary>Rows of level <paramref name="level"/> (width 2 x rows).</summary>
    public unsafe int LevelHeight(int level)
    {
        int h;
        Status.Check(NativeMethods.pt_prefilter_chain_level_height(_handle, (nuint)level, &h));
        return h;
    }

    /// <inheritdoc/>
    public void Dispose() => _handle.Dispose();
}
