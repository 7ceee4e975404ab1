namespace ProbeTool.Rendering.Scenes;

/// <summary>Procedural, text-free decals for the sample scenes (8-bit sRGB, rows top to bottom).</summary>
public static class DecalTextures
{
    /// <summary>
    /// The can's label: a band over the middle 60 % of the height (alpha 255, elsewhere 0, so the chrome
    /// shows above and below), red with a white wave stripe and thin gold rims.
    /// </summary>
    public static Decal CanLabel(int width = 512, int height = 256)
    {
        var rgb = new byte[width * height * 3];
        var alpha = new byte[width * height];
        for (int y = 0; y < height; y++)
            for (int x = 0; x < width; x++)
            {
                double v = 1 - (y + 0.5) / height; // 0 at the bottom of the can, 1 at the top
                double u = (x + 0.5) / width;
                int i = y * width + x;
                if (v < 0.2 || v > 0.8) continue;
                (byte r, byte g, byte b) c = (200, 20, 30);
                if (v < 0.23 || v > 0.77) c = (212, 175, 55);
                double wave = 0.5 + 0.08 * Math.Sin(2 * Math.PI * 3 * u);
                if (Math.Abs(v - wave) < 0.04) c = (245, 245, 245);
                (rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]) = c;
                alpha[i] = 255;
            }
        return new Decal(rgb, width, height, IsSrgb: true, Alpha: alpha, Blend: DecalBlend.Mix);
    }

    /// <summary>
    /// The globe's map: an ocean-blue equirectangular image with a latitude-longitude grid every 15 degrees,
    /// the equator and the prime meridian in gold, and ice caps beyond 70 degrees (no continents).
    /// </summary>
    public static Decal GlobeGrid(int width = 1024, int height = 512)
    {
        var rgb = new byte[width * height * 3];
        for (int y = 0; y < height; y++)
            for (int x = 0; x < width; x++)
            {
                double lat = 90 - 180 * (y + 0.5) / height, lon = 360 * (x + 0.5) / width;
                (byte r, byte g, byte b) c = (30, 80, 160);
                if (Math.Abs(lat) > 70) c = (235, 240, 245);
                double gridLat = Math.Abs(lat - 15 * Math.Round(lat / 15)), gridLon = Math.Abs(lon - 15 * Math.Round(lon / 15));
                double lineWidth = 0.6;
                if (gridLat < lineWidth || gridLon < lineWidth / Math.Max(Math.Cos(lat * Math.PI / 180), 0.05)) c = (200, 210, 225);
                if (Math.Abs(lat) < 1.0 || lon < 1.0 || lon > 359) c = (212, 175, 55);
                int i = y * width + x;
                (rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]) = c;
            }
        return new Decal(rgb, width, height, IsSrgb: true, Blend: DecalBlend.Multiply);
    }
}
