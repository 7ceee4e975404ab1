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
    /// The brightest texel of an equirectangular RGB map (DESIGN.md layout) as a light: its direction,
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
        int best = 0;
        double peak = -1;
        for (int i = 0; i < width * height; i++)
        {
            double y = Luma(rgb, i);
            if (y > peak) { peak = y; best = i; }
        }
        Vec3 d = TexelDirection(best % width, best / width, width, height);
        double cosMax = Math.Cos(Math.Max(Math.Max(angularRadiusDeg, gatherRadiusDeg), 180.0 / height) * Math.PI / 180);
        double r = 0, g = 0, b = 0;
        for (int v = 0; v < height; v++)
        {
            double theta = Math.PI * (v + 0.5) / height;
            double solid = (2 * Math.PI / width) * (Math.PI / height) * Math.Sin(theta);
            for (int u = 0; u < width; u++)
            {
                int i = v * width + u;
                if (Luma(rgb, i) < thresholdFraction * peak) continue;
                Vec3 e = TexelDirection(u, v, width, height);
                if (e.X * d.X + e.Y * d.Y + e.Z * d.Z < cosMax) continue;
                r += Math.Max(rgb[3 * i], 0) * solid; g += Math.Max(rgb[3 * i + 1], 0) * solid; b += Math.Max(rgb[3 * i + 2], 0) * solid;
            }
        }
        return new Light(d, new Rgb(r, g, b), angularRadiusDeg);
    }

    private static double Luma(ReadOnlySpan<float> rgb, int i)
    {
        double y = 0.2126 * rgb[3 * i] + 0.7152 * rgb[3 * i + 1] + 0.0722 * rgb[3 * i + 2];
        return double.IsFinite(y) ? y : 0;
    }

    private static Vec3 TexelDirection(int u, int v, int width, int height)
    {
        double t = Math.PI * (v + 0.5) / height, p = 2 * Math.PI * (u + 0.5) / width;
        return new Vec3(Math.Sin(t) * Math.Cos(p), Math.Sin(t) * Math.Sin(p), Math.Cos(t));
    }
}
