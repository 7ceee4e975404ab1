using System.Numerics;

namespace ProbeTool.Rendering.Tests;

/// <summary>Helpers shared by the render tests: poses, environments, SH, image statistics.</summary>
internal static class Scene
{
    /// <summary>
    /// T_cm for a camera at <paramref name="eye"/> (in M) looking at <paramref name="target"/>,
    /// with <paramref name="up"/> (in M) appearing upward in the image (OpenCV y is down).
    /// </summary>
    public static (double[] R, double[] t) LookAt(Vector3 eye, Vector3 target, Vector3 up)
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

    /// <summary>Direction of texel (u, v) in the DESIGN.md equirect layout.</summary>
    public static Vector3 Direction(int u, int v, int width, int height)
    {
        double theta = Math.PI * (v + 0.5) / height, phi = 2 * Math.PI * (u + 0.5) / width;
        return new Vector3((float)(Math.Sin(theta) * Math.Cos(phi)), (float)(Math.Sin(theta) * Math.Sin(phi)), (float)Math.Cos(theta));
    }

    /// <summary>An equirect map whose radiance is f(direction).</summary>
    public static float[] Environment(int height, Func<Vector3, Vector3> f)
    {
        int width = 2 * height;
        var map = new float[width * height * 3];
        for (int v = 0; v < height; v++)
            for (int u = 0; u < width; u++)
            {
                Vector3 c = f(Direction(u, v, width, height));
                int i = 3 * (v * width + u);
                (map[i], map[i + 1], map[i + 2]) = (c.X, c.Y, c.Z);
            }
        return map;
    }

    /// <summary>The SH9 basis of DESIGN/renderer docs.</summary>
    public static float[] Basis(Vector3 d) =>
    [
        0.282095f, 0.488603f * d.Y, 0.488603f * d.Z, 0.488603f * d.X,
        1.092548f * d.X * d.Y, 1.092548f * d.Y * d.Z, 0.315392f * (3 * d.Z * d.Z - 1),
        1.092548f * d.X * d.Z, 0.546274f * (d.X * d.X - d.Y * d.Y),
    ];

    /// <summary>SH9 RGB with the same coefficients in all three channels.</summary>
    public static float[] Grey(float[] coefficients)
    {
        var sh = new float[27];
        for (int k = 0; k < 9; k++) sh[3 * k] = sh[3 * k + 1] = sh[3 * k + 2] = coefficients[k];
        return sh;
    }

    /// <summary>Constant radiance 1: only L00 = 2 sqrt(pi).</summary>
    public static float[] ConstantSh(float radiance = 1f)
    {
        var c = new float[9];
        c[0] = radiance * 2 * MathF.Sqrt(MathF.PI);
        return Grey(c);
    }

    /// <summary>Pixels with coverage (alpha &gt; 0.5) in a RenderLinear result.</summary>
    public static IEnumerable<(int X, int Y, Vector3 Rgb)> Covered(float[] rgba, int width, int height)
    {
        for (int y = 0; y < height; y++)
            for (int x = 0; x < width; x++)
            {
                int i = 4 * (y * width + x);
                if (rgba[i + 3] > 0.5f) yield return (x, y, new Vector3(rgba[i], rgba[i + 1], rgba[i + 2]));
            }
    }
}
