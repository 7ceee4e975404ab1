using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>What SH the native side evaluates (<c>pt_sh_quantity</c>).</summary>
public enum ShQuantity
{
    /// <summary>The radiance the coefficients reconstruct: sum L_lm Y_lm(d).</summary>
    Radiance = 0,
    /// <summary>Irradiance E(n) = sum A_l L_lm Y_lm(n), clamped at 0.</summary>
    Irradiance = 1,
}

/// <summary>An entry of a poses.json (docs/formats.md#truth): the frame it names (null when none) and its T_cm.</summary>
public sealed record PoseEntry(int Index, string? File, Pose Pose);

/// <summary>
/// The equirect map's geometry, luminance, SH evaluation, the brightest light and poses.json, all computed by
/// the native plugin (one owner per computation): a host never re-derives the conventions of docs/conventions.md.
/// </summary>
public static class EnvironmentMaps
{
    /// <summary>Unit directions (M) of every texel centre of a width x height map, row-major, 3 doubles each.</summary>
    public static unsafe double[] Directions(int width, int height)
    {
        var d = new double[3L * width * height];
        fixed (double* p = d) Status.Check(NativeMethods.pt_envmap_directions(width, height, p, (nuint)d.Length));
        return d;
    }

    /// <summary>Continuous texel coordinates (u, v) of a direction (texel centres at integer + 0.5).</summary>
    public static unsafe (double U, double V) Texel(Vec3 direction, int width, int height)
    {
        double* d = stackalloc double[3];
        double* uv = stackalloc double[2];
        direction.CopyTo(d);
        Status.Check(NativeMethods.pt_envmap_texels(width, height, d, 1, uv, 2));
        return (uv[0], uv[1]);
    }

    /// <summary>Rec. 709 luminance of a linear RGB value.</summary>
    public static unsafe double Luminance(Rgb c)
    {
        double* rgb = stackalloc double[3];
        double y;
        c.CopyTo(rgb);
        Status.Check(NativeMethods.pt_luminance(rgb, 1, &y, 1));
        return y;
    }

    /// <summary>Evaluates radiance SH of <paramref name="order"/> ((order + 1)^2 RGB triples) at unit directions (3 doubles each).</summary>
    public static unsafe double[] EvaluateSh(ReadOnlySpan<double> coefficients, int order, ShQuantity quantity, ReadOnlySpan<double> directions)
    {
        int needed = 3 * (order + 1) * (order + 1);
        if (coefficients.Length < needed) throw new ArgumentException($"order {order} needs {needed} coefficients, got {coefficients.Length}");
        var rgb = new double[directions.Length / 3 * 3];
        fixed (double* c = coefficients)
        fixed (double* d = directions)
        fixed (double* o = rgb)
            Status.Check(NativeMethods.pt_sh_evaluate(c, order, (int)quantity, d, (nuint)(directions.Length / 3), o, (nuint)rgb.Length));
        return rgb;
    }

    /// <summary>The irradiance the SH9 <paramref name="sh9"/> (27 values) gives a surface of normal <paramref name="normal"/>.</summary>
    public static Rgb Irradiance(ReadOnlySpan<double> sh9, Vec3 normal)
    {
        var e = EvaluateSh(sh9, 2, ShQuantity.Irradiance, normal.Normalized().ToArray());
        return new Rgb(e[0], e[1], e[2]);
    }

    /// <summary>
    /// The brightest compact light of <paramref name="env"/>: the texels within <paramref name="coneDeg"/> of its
    /// brightest texel brighter than <paramref name="threshold"/> x its luminance (<c>pt_dominant_light</c>).
    /// </summary>
    public static unsafe (Vec3 Direction, Rgb Irradiance, double SolidAngleSr) DominantLight(NativeImage env, double coneDeg, double threshold = 0.05)
    {
        ArgumentNullException.ThrowIfNull(env);
        double* d = stackalloc double[3];
        double* e = stackalloc double[3];
        double solid;
        Status.Check(NativeMethods.pt_dominant_light(env.Handle, coneDeg, threshold, d, e, &solid));
        return (Vec3.From(d), Rgb.From(e), solid);
    }

    /// <summary>
    /// The same on a measured map and its <paramref name="confidence"/> (float, one channel): texels below
    /// <paramref name="minConfidence"/> take no part (<c>pt_dominant_light_confident</c>). No texel sure enough:
    /// a zero direction.
    /// </summary>
    public static unsafe (Vec3 Direction, Rgb Irradiance, double SolidAngleSr) DominantLight(NativeImage env, NativeImage confidence, double minConfidence,
                                                                                          double coneDeg, double threshold = 0.05)
    {
        ArgumentNullException.ThrowIfNull(env);
        ArgumentNullException.ThrowIfNull(confidence);
        double* d = stackalloc double[3];
        double* e = stackalloc double[3];
        double solid;
        Status.Check(NativeMethods.pt_dominant_light_confident(env.Handle, confidence.Handle, minConfidence, coneDeg, threshold, d, e, &solid));
        return (Vec3.From(d), Rgb.From(e), solid);
    }

    /// <summary>Reads a poses.json (native reader; errors name the file and the field).</summary>
    /// <exception cref="ProbeToolFormatException">A field is missing or wrong.</exception>
    public static unsafe IReadOnlyList<PoseEntry> LoadPoses(string path)
    {
        ArgumentNullException.ThrowIfNull(path);
        var entries = new PtPoseEntry[64];
        nuint count = 0;
        while (true)
        {
            PtStatus s;
            fixed (PtPoseEntry* p = entries) s = NativeMethods.pt_poses_load(path, p, (nuint)entries.Length, &count);
            if (s == PtStatus.BufferTooSmall && (int)count > entries.Length) { entries = new PtPoseEntry[(int)count]; continue; }
            Status.Check(s);
            break;
        }
        var list = new List<PoseEntry>((int)count);
        for (int i = 0; i < (int)count; i++)
        {
            fixed (PtPoseEntry* e = &entries[i])
            {
                string file = NativeMethods.ReadFixedString(e->file, PtPoseEntry.FileCapacity);
                list.Add(new PoseEntry(i, file.Length > 0 ? file : null, Pose.FromNative(e->T_cm)));
            }
        }
        return list;
    }
}
