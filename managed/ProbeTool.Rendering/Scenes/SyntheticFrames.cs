using System.Numerics;

namespace ProbeTool.Rendering.Scenes;

/// <summary>Frames made without the native studio (analytic sky, sun and table): for golden images and benchmarks.</summary>
public static class SyntheticFrames
{
    /// <summary>A synthetic frame: sky gradient with a sun of radius 2 deg at 55 deg elevation, grey ground, sRGB film.</summary>
    public static ProbeFrame Outdoor(int width = 320, int height = 200, int lightCount = 1)
    {
        Vector3 sunDir = Vector3.Normalize(new Vector3(-0.5f, 0.45f, 1.0f));
        const float sunRadiance = 400f;
        float sunCos = MathF.Cos(2f * MathF.PI / 180);
        Vector3 Radiance(Vector3 d)
        {
            if (Vector3.Dot(d, sunDir) > sunCos) return new Vector3(1f, 0.95f, 0.85f) * sunRadiance;
            if (d.Z < 0) return new Vector3(0.25f, 0.22f, 0.2f);
            return Vector3.Lerp(new Vector3(0.9f, 0.95f, 1.0f), new Vector3(0.3f, 0.5f, 0.9f), d.Z) * 1.2f;
        }
        const int eh = 128, ew = 256;
        float[] env = Environment(eh, Radiance);
        float[] sh;
        using (var image = NativeImage.Create(ew, eh, 3, PixelType.F32))
        {
            image.WriteFloats(env);
            sh = SphericalHarmonics.ProjectFloat(image);
        }
        var light = Light.Brightest(env, ew, eh, 2.0, 0.05, 3);
        var lights = new List<Light> { light };
        // Extra dim lights for the multi-light benchmark cases: not in the map; 5 % of the sun each, so the
        // shadows they subtract stay small.
        for (int k = 1; k < lightCount; k++)
        {
            double a = 2 * Math.PI * k / lightCount;
            lights.Add(new Light(new Vec3(Math.Cos(a) * 0.6, Math.Sin(a) * 0.6, 0.8).Normalized(), Rgb.Gray(0.05 * light.Rgb.G), 3));
        }
        var (R, t) = LookAt(new Vector3(0.05f, -0.55f, 0.35f), new Vector3(-0.03f, 0.05f, 0.03f), Vector3.UnitZ);
        // The table as filmed: uniform albedo 0.45 under E(up), with the film's exposure.
        Vector3 eUp = SphereMaps.Irradiance(sh, Vector3.UnitZ);
        float exposure = 0.5f / (0.85f * eUp.Y / MathF.PI);
        var film = Film.Srgb(exposure);
        var bg = new byte[width * height * 3];
        for (int y = 0; y < height; y++)
            for (int x = 0; x < width; x++)
            {
                bool far = y < height / 5; // a darker wall far away
                Vector3 lin = far ? new Vector3(0.12f) : 0.45f / MathF.PI * eUp * exposure * (((x / 40 + y / 40) % 2 == 0) ? 1f : 0.85f);
                int i = 3 * (y * width + x);
                for (int c = 0; c < 3; c++) bg[i + c] = (byte)Math.Round(255 * Srgb(Math.Clamp(c == 0 ? lin.X : c == 1 ? lin.Y : lin.Z, 0, 1)));
            }
        double f = width / (2 * Math.Tan(30 * Math.PI / 180));
        return new ProbeFrame(bg, width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0, new Pose(R, t), film,
            env, ew, eh, sh, lights, 0.6f);
    }

    private static double Srgb(double x) => x <= 0.0031308 ? 12.92 * x : 1.055 * Math.Pow(x, 1 / 2.4) - 0.055;


    /// <summary>An equirect map whose radiance is f(direction), the texel directions the native side's.</summary>
    internal static float[] Environment(int height, Func<Vector3, Vector3> f)
    {
        int width = 2 * height;
        double[] d = EnvironmentMaps.Directions(width, height);
        var map = new float[width * height * 3];
        for (int i = 0; i < width * height; i++)
        {
            Vector3 c = f(new Vector3((float)d[3 * i], (float)d[3 * i + 1], (float)d[3 * i + 2]));
            (map[3 * i], map[3 * i + 1], map[3 * i + 2]) = (c.X, c.Y, c.Z);
        }
        return map;
    }

    /// <summary>
    /// T_cm for a camera at <paramref name="eye"/> (in M) looking at <paramref name="target"/>,
    /// with <paramref name="up"/> (in M) appearing upward in the image (OpenCV y is down).
    /// </summary>
    internal static (double[] R, double[] t) LookAt(Vector3 eye, Vector3 target, Vector3 up)
    {
        Vector3 z = Vector3.Normalize(target - eye);
        Vector3 x = Vector3.Normalize(Vector3.Cross(z, up));
        Vector3 y = Vector3.Cross(z, x);
        double[] r = [x.X, x.Y, x.Z, y.X, y.Y, y.Z, z.X, z.Y, z.Z];
        double[] t =
        [
            -(r[0] * eye.X + r[1] * eye.Y + r[2] * eye.Z),
            -(r[3] * eye.X + r[4] * eye.Y + r[5] * eye.Z),
            -(r[6] * eye.X + r[7] * eye.Y + r[8] * eye.Z),
        ];
        return (r, t);
    }
}
