using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>How <see cref="Lighting.ExtractLights"/> finds lights (<c>pt_light_method</c>).</summary>
public enum LightMethod
{
    /// <summary>The paper's: max-filter downscale, threshold, connected clusters.</summary>
    Paper = 0,
    /// <summary>Debevec's median cut: 2^levels regions of equal energy, one light each.</summary>
    MedianCut = 1,
    /// <summary>Lights added while each explains a share of the energy above the SH9 ambient.</summary>
    Adaptive = 2,
}

/// <summary>A light of the environment (<c>pt_light</c>, docs/formats.md#lightingjson).</summary>
/// <param name="Id">Stable id from a tracker; -1 from a single extraction.</param>
/// <param name="Direction">Unit vector in the marker frame M toward the light.</param>
/// <param name="Rgb">Irradiance the light gives a surface facing it (radiance x steradians).</param>
/// <param name="SolidAngleSr">Solid angle of its texels, steradians.</param>
/// <param name="AngularRadiusDeg">Radius of a disc of that solid angle (shadow softness), degrees.</param>
/// <param name="Confidence">[0,1]: share of its energy above the ambient, times the map's confidence.</param>
/// <param name="Clipped">A texel of it was clipped: <paramref name="Rgb"/> is a lower bound.</param>
public readonly partial record struct Light(int Id, Vec3 Direction, Rgb Rgb, double SolidAngleSr, double AngularRadiusDeg,
                                    double Confidence, bool Clipped)
{
    /// <summary>Two spheres: directional or a point light, and why (docs/formats.md#lightingjson).</summary>
    public LightModel Model { get; init; }

    /// <summary>The evidence: the angle between the two balls' directions toward the light, degrees (&gt; 0 converging).</summary>
    public double ParallaxDeg { get; init; }

    /// <summary>The 1-sigma of <see cref="ParallaxDeg"/>, degrees.</summary>
    public double ParallaxSigmaDeg { get; init; }

    /// <summary>A point light's position in M, metres (<see cref="LightModel.Point"/>; null otherwise).</summary>
    public Vec3? PositionM { get; init; }

    /// <summary>The 1-sigma of <see cref="PositionM"/> per axis of M, metres.</summary>
    public Vec3? PositionSigmaM { get; init; }

    /// <summary>
    /// Where a point light's <see cref="Rgb"/> holds: the point of M the probe measured it at (the rig's first
    /// ball's centre, rig.json <c>sphere.center_m</c>). A surface at distance r from <see cref="PositionM"/>
    /// facing it gets <see cref="Rgb"/> x (r0 / r)^2, r0 its distance from here (docs/formats.md#lightingjson).
    /// </summary>
    public Vec3? ReferenceM { get; init; }
}

/// <summary>How a light is modelled (<c>pt_light_model</c>): directional unless two balls show a significant parallax.</summary>
public enum LightModel
{
    /// <summary>One ball, or no light of the second ball paired with it: directional, nothing measured.</summary>
    Unpaired = 0,
    /// <summary>Seen by both balls; its parallax is not significant (a sun, a far window).</summary>
    Directional = 1,
    /// <summary>Seen by both balls with a parallax above 3 sigma: it has a position.</summary>
    Point = 2,
}

/// <summary>The lights of a map and the SH9 of what is left (the ambient).</summary>
/// <param name="Lights">Brightest first.</param>
/// <param name="AmbientSh9">27 radiance coefficients of the ambient, layout of <see cref="SphericalHarmonics.Project"/>.</param>
public sealed record LightExtraction(IReadOnlyList<Light> Lights, double[] AmbientSh9);

/// <summary>Light sources from environment maps.</summary>
public static class Lighting
{
    /// <summary>
    /// Extracts up to <paramref name="maxLights"/> lights from an environment map (equirect in M,
    /// RGB float). Median cut gives 2^4 regions, so it needs <paramref name="maxLights"/> &gt;= 16
    /// to keep them all; fewer keeps the brightest.
    /// </summary>
    public static unsafe LightExtraction ExtractLights(NativeImage env, LightMethod method = LightMethod.Adaptive, int maxLights = 8)
    {
        ArgumentNullException.ThrowIfNull(env);
        ArgumentOutOfRangeException.ThrowIfNegative(maxLights);
        PtLightOptions o;
        NativeMethods.pt_light_options_defaults(&o);
        o.method = (int)method;
        o.max_lights = maxLights;
        var lights = new PtLight[Math.Max(1, maxLights)];
        var ambient = new double[SphericalHarmonics.CoefficientCount];
        nuint count = 0;
        fixed (PtLight* pl = lights)
        fixed (double* pa = ambient)
        {
            Status.Check(NativeMethods.pt_extract_lights_plain(env.Handle, 0, 0, &o, pl, (nuint)lights.Length, &count, pa));
        }
        return new LightExtraction(lights.Take((int)count).Select(FromNative).ToList(), ambient);
    }

    /// <summary>A <c>pt_light</c> as a <see cref="Light"/>.</summary>
    internal static unsafe Light FromNative(PtLight l) =>
        new(l.id, Vec3.From(l.direction), Rgb.From(l.rgb), l.solid_angle_sr, l.angular_radius_deg, l.confidence, l.clipped != 0);

    /// <summary>
    /// Two spheres: the lights with their near-field evidence (<c>pt_light_near_field</c>, in the lights' order);
    /// a point light's irradiance holds at <paramref name="firstBallCenterM"/> (<see cref="Light.ReferenceM"/>).
    /// </summary>
    internal static unsafe List<Light> WithNearField(IEnumerable<Light> lights, ReadOnlySpan<PtLightNearField> near, Vec3 firstBallCenterM)
    {
        var result = lights.ToList();
        for (int i = 0; i < result.Count && i < near.Length; i++)
        {
            var n = near[i];
            var model = (LightModel)n.model;
            bool point = model == LightModel.Point;
            result[i] = result[i] with
            {
                Model = model,
                ParallaxDeg = n.parallax_deg,
                ParallaxSigmaDeg = n.parallax_sigma_deg,
                PositionM = point ? Vec3.From(n.position_m) : null,
                PositionSigmaM = point ? Vec3.From(n.position_sigma_m) : null,
                ReferenceM = point ? firstBallCenterM : null,
            };
        }
        return result;
    }
}
