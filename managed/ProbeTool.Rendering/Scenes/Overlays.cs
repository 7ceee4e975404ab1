namespace ProbeTool.Rendering.Scenes;

/// <summary>What an interactive view shows over its top-left corner.</summary>
public enum ProbeOverlay
{
    /// <summary>Nothing.</summary>
    None,
    /// <summary>The environment map (filmed like the objects), with the lights marked.</summary>
    Environment,
    /// <summary>The environment map's confidence (black 0 to white 1), with the lights marked.</summary>
    Confidence,
}

/// <summary>Builds overlay images of a probe's state: 2 pixels per texel of the equirect map, lights as red crosses.</summary>
public static class Overlays
{
    /// <summary>The overlay image for <paramref name="kind"/>, or null for <see cref="ProbeOverlay.None"/>.</summary>
    public static (byte[] Rgb, int Width, int Height)? Build(ProbeFrame frame, ProbeOverlay kind)
    {
        if (kind == ProbeOverlay.None) return null;
        int ew = frame.EnvWidth, eh = frame.EnvHeight, scale = ew <= 256 ? 2 : 1, w = ew * scale, h = eh * scale;
        var rgb = new byte[w * h * 3];
        float exposure = frame.Film.Exposure;
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
            {
                int t = (y / scale) * ew + x / scale, o = 3 * (y * w + x);
                for (int c = 0; c < 3; c++)
                {
                    double v = kind == ProbeOverlay.Confidence
                        ? (frame.Confidence is { } conf ? conf[t] : 1.0)
                        : Srgb(Math.Clamp(frame.Environment[3 * t + c] * exposure, 0, 1));
                    rgb[o + c] = (byte)Math.Round(255 * Math.Clamp(v, 0, 1));
                }
            }
        foreach (var l in frame.Lights)
        {
            var (u, v) = EnvironmentMaps.Texel(l.Direction.Normalized(), w, h);
            int cx = (int)u, cy = (int)v;
            for (int k = -6; k <= 6; k++)
            {
                Mark(rgb, w, h, cx + k, cy);
                Mark(rgb, w, h, cx, cy + k);
            }
        }
        return (rgb, w, h);
    }

    private static void Mark(byte[] rgb, int w, int h, int x, int y)
    {
        if (y < 0 || y >= h) return;
        x = ((x % w) + w) % w;
        int o = 3 * (y * w + x);
        (rgb[o], rgb[o + 1], rgb[o + 2]) = ((byte)255, (byte)0, (byte)0);
    }

    private static double Srgb(double x) => x <= 0.0031308 ? 12.92 * x : 1.055 * Math.Pow(x, 1 / 2.4) - 0.055;
}
