using System.Numerics;

namespace ProbeTool.Rendering.Tests;

/// <summary>Helpers shared by the render tests: poses, environments, SH, image statistics.</summary>
internal static class Scene
{
    /// <summary>
    /// T_cm for a camera at <paramref name="eye"/> (in M) looking at <paramref name="target"/>,
    /// with <paramref name="up"/> (in M) appearing upward in the image (OpenCV y is down).
    /// </summary>
    public static (double[] R, double[] t) LookAt(Vector3 eye, Vector3 target, Vector3 up) =>
        Scenes.SyntheticFrames.LookAt(eye, target, up);

    /// <summary>Direction of texel (u, v) in the docs/conventions.md equirect layout.</summary>
    /// <remarks>The test's own copy of docs/conventions.md's layout: an independent reference, not the library's.</remarks>
    public static Vector3 Direction(int u, int v, int width, int height)
    {
        double theta = Math.PI * (v + 0.5) / height, phi = 2 * Math.PI * (u + 0.5) / width;
        return new Vector3((float)(Math.Sin(theta) * Math.Cos(phi)), (float)(Math.Sin(theta) * Math.Sin(phi)), (float)Math.Cos(theta));
    }

    /// <summary>An equirect map whose radiance is f(direction).</summary>
    public static float[] Environment(int height, Func<Vector3, Vector3> f) => Scenes.SyntheticFrames.Environment(height, f);

    /// <summary>The SH9 basis of docs/conventions.md.</summary>
    /// <remarks>The test's own SH9 basis (Y00 = 0.282095, the renderer's order): an independent reference.</remarks>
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
