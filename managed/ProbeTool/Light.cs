namespace ProbeTool;

/// <summary>
/// The light as a shadow caster: a disk of directions around <see cref="Direction"/>. The renderer
/// needs only the direction, the irradiance (<see cref="Rgb"/>) and the angular radius; where the
/// light comes from (native extraction, the studio's truth, a brightest-texel search) does not matter.
/// </summary>
public readonly partial record struct Light
{
    /// <summary>A light of no tracked identity: direction (unit, M), irradiance, angular radius (degrees, the sun: 0.27).</summary>
    public Light(Vec3 direction, Rgb irradiance, double angularRadiusDeg)
        : this(-1, direction, irradiance, DiskSolidAngle(angularRadiusDeg), angularRadiusDeg, 1, false) { }

    /// <summary>Solid angle of a disk of this angular radius, steradians.</summary>
    public static double DiskSolidAngle(double angularRadiusDeg) => 2 * Math.PI * (1 - Math.Cos(angularRadiusDeg * Math.PI / 180));

    /// <summary>The light the studio's <see cref="DirectionalLight"/> describes, with the given angular radius.</summary>
    public static Light From(DirectionalLight light, double angularRadiusDeg) =>
        new(light.Direction, light.Irradiance, angularRadiusDeg);

    /// <summary>
    /// The brightest texel of an equirectangular RGB map (docs/conventions.md layout) as a light: its direction,
    /// and the irradiance of the texels within <paramref name="angularRadiusDeg"/> of it that are
    /// brighter than <paramref name="thresholdFraction"/> of the peak (radiance x texel solid angle),
    /// gathered within <paramref name="gatherRadiusDeg"/> (at least one texel) of it.
    /// A fixed cone around one peak, cheap and predictable (the demo scores the bracket's sun with
    /// it); <see cref="Lighting.ExtractLights"/> is the full extraction (several lights, adaptive regions).
    /// </summary>
    public static Light Brightest(ReadOnlySpan<float> rgb, int width, int height, double angularRadiusDeg = 2,
                                  double thresholdFraction = 0.05, double gatherRadiusDeg = 0)
    {
        if (width != 2 * height || rgb.Length != width * height * 3)
            throw new ArgumentException($"need a 2:1 RGB map of {width}x{height}, got {rgb.Length} floats");
        using var env = NativeImage.Create(width, height, 3, PixelType.F32);
        env.WriteFloats(rgb);
        // The native dominant light (one owner): the cone is at least one texel.
        double cone = Math.Max(Math.Max(angularRadiusDeg, gatherRadiusDeg), 180.0 / height);
        var (direction, irradiance, _) = EnvironmentMaps.DominantLight(env, cone, thresholdFraction);
        return new Light(direction, irradiance, angularRadiusDeg);
    }
}
