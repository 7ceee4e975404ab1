using System.Numerics;

namespace ProbeTool.Rendering;

/// <summary>
/// The paper's view-space sphere maps (Supan and Stuppacher, section 4), made from a world map so
/// that both shading paths can be compared on the same light: the image of a mirror ball seen
/// orthographically along the camera's +z (OpenCV axes, row 0 = top), and its diffuse counterpart.
/// </summary>
public static class SphereMaps
{
    /// <summary>
    /// Builds (mirror radiance, irradiance / pi) sphere maps of <paramref name="size"/> x <paramref name="size"/>
    /// texels for a camera of rotation R (marker to camera, row-major). Texel (x, y) holds the ball's unit normal
    /// m = (x, y, -sqrt(1 - x^2 - y^2)) in camera coordinates; the mirror map stores the radiance along
    /// r = 2 (m.e) m - e with e = (0, 0, -1), the diffuse map E(m) / pi from the SH9 (RendererSH layout).
    /// Texels outside the disk hold the rim's values (clamped normal).
    /// </summary>
    public static (float[] Mirror, float[] Diffuse) FromWorld(float[] envRgb, int envWidth, int envHeight, float[] sh9rgb,
                                                            double[] rotationRowMajor9, int size = 128)
    {
        if (envWidth != 2 * envHeight || envRgb.Length != envWidth * envHeight * 3) throw new ArgumentException("environment must be a 2:1 RGB map");
        if (sh9rgb.Length != 27) throw new ArgumentException("SH9 RGB needs 27 floats");
        var mirror = new float[size * size * 3];
        var diffuse = new float[size * size * 3];
        double[] r = rotationRowMajor9;
        for (int row = 0; row < size; row++)
            for (int col = 0; col < size; col++)
            {
                double x = 2 * (col + 0.5) / size - 1, y = 2 * (row + 0.5) / size - 1;
                double rr = x * x + y * y;
                if (rr > 1) { x /= Math.Sqrt(rr); y /= Math.Sqrt(rr); rr = 1; }
                var m = new Vector3((float)x, (float)y, (float)-Math.Sqrt(1 - rr));
                var e = new Vector3(0, 0, -1);
                Vector3 refl = 2 * Vector3.Dot(m, e) * m - e;
                Vector3 reflM = CamToMarker(refl, r), normalM = CamToMarker(m, r);
                Vector3 radiance = Sample(envRgb, envWidth, envHeight, reflM);
                Vector3 irr = Irradiance(sh9rgb, normalM) / MathF.PI;
                int i = 3 * (row * size + col);
                (mirror[i], mirror[i + 1], mirror[i + 2]) = (radiance.X, radiance.Y, radiance.Z);
                (diffuse[i], diffuse[i + 1], diffuse[i + 2]) = (irr.X, irr.Y, irr.Z);
            }
        return (mirror, diffuse);
    }

    private static Vector3 CamToMarker(Vector3 v, double[] r) => new(
        (float)(r[0] * v.X + r[3] * v.Y + r[6] * v.Z),
        (float)(r[1] * v.X + r[4] * v.Y + r[7] * v.Z),
        (float)(r[2] * v.X + r[5] * v.Y + r[8] * v.Z));

    private static Vector3 Sample(float[] env, int w, int h, Vector3 d)
    {
        double phi = Math.Atan2(d.Y, d.X);
        if (phi < 0) phi += 2 * Math.PI;
        int u = Math.Clamp((int)(phi / (2 * Math.PI) * w), 0, w - 1);
        int v = Math.Clamp((int)(Math.Acos(Math.Clamp(d.Z, -1, 1)) / Math.PI * h), 0, h - 1);
        int i = 3 * (v * w + u);
        return new Vector3(Math.Max(env[i], 0), Math.Max(env[i + 1], 0), Math.Max(env[i + 2], 0));
    }

    /// <summary>E(n) from radiance SH9 (the renderer's convention), clamped at 0.</summary>
    public static Vector3 Irradiance(float[] sh, Vector3 n)
    {
        float[] y =
        [
            0.282095f, 0.488603f * n.Y, 0.488603f * n.Z, 0.488603f * n.X,
            1.092548f * n.X * n.Y, 1.092548f * n.Y * n.Z, 0.315392f * (3 * n.Z * n.Z - 1),
            1.092548f * n.X * n.Z, 0.546274f * (n.X * n.X - n.Y * n.Y),
        ];
        float[] a = [MathF.PI, 2 * MathF.PI / 3, 2 * MathF.PI / 3, 2 * MathF.PI / 3, MathF.PI / 4, MathF.PI / 4, MathF.PI / 4, MathF.PI / 4, MathF.PI / 4];
        Vector3 e = Vector3.Zero;
        for (int k = 0; k < 9; k++) e += a[k] * y[k] * new Vector3(sh[3 * k], sh[3 * k + 1], sh[3 * k + 2]);
        return Vector3.Max(e, Vector3.Zero);
    }
}
