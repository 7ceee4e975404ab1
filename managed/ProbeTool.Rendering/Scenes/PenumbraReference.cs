using System.Numerics;

namespace ProbeTool.Rendering.Scenes;

/// <summary>
/// CPU ray-traced reference for soft shadows: a sphere above the z = 0 plane under one distant disk
/// light. The visibility of a plane point is the fraction of the light's disk (sampled on a stratified
/// grid, uniform in solid angle for small radii) whose rays miss the sphere.
/// </summary>
public static class PenumbraReference
{
    /// <summary>Visible fraction of a disk light (unit direction <paramref name="toLight"/>, angular radius
    /// <paramref name="angularRadiusRad"/>) from <paramref name="p"/>, past a sphere (centre, radius).</summary>
    public static double Visibility(Vector3 p, Vector3 sphereCenter, float sphereRadius, Vector3 toLight,
                                    double angularRadiusRad, int grid = 48)
    {
        Vector3 d = Vector3.Normalize(toLight);
        Vector3 helper = MathF.Abs(d.Z) < 0.9f ? Vector3.UnitZ : Vector3.UnitX;
        Vector3 x = Vector3.Normalize(Vector3.Cross(helper, d)), y = Vector3.Cross(d, x);
        double t = Math.Tan(angularRadiusRad);
        int inside = 0, visible = 0;
        for (int i = 0; i < grid; i++)
            for (int j = 0; j < grid; j++)
            {
                double a = 2 * (i + 0.5) / grid - 1, b = 2 * (j + 0.5) / grid - 1;
                if (a * a + b * b > 1) continue;
                inside++;
                Vector3 w = Vector3.Normalize(d + (float)(a * t) * x + (float)(b * t) * y);
                if (!HitsSphere(p, w, sphereCenter, sphereRadius)) visible++;
            }
        return (double)visible / inside;
    }

    private static bool HitsSphere(Vector3 origin, Vector3 dir, Vector3 c, float r)
    {
        Vector3 oc = c - origin;
        float along = Vector3.Dot(oc, dir);
        if (along <= 0) return false;
        return (oc - along * dir).LengthSquared() < r * r;
    }

    /// <summary>
    /// Distance between the 10 % and 90 % crossings of a rising visibility profile sampled at
    /// positions <paramref name="s"/> (metres, increasing); the first crossing of each level counts
    /// (linear interpolation). NaN if the profile does not cross both.
    /// </summary>
    public static double Width10To90(IReadOnlyList<double> s, IReadOnlyList<double> v)
    {
        double Cross(double level)
        {
            for (int k = 1; k < s.Count; k++)
                if (v[k - 1] < level && v[k] >= level)
                    return s[k - 1] + (level - v[k - 1]) / (v[k] - v[k - 1]) * (s[k] - s[k - 1]);
            return double.NaN;
        }
        return Cross(0.9) - Cross(0.1);
    }
}
