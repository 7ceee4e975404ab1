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

/// <summary>Result of <see cref="PenumbraExperiment.Run"/>: 10-90 % widths in metres and the profile error.</summary>
/// <param name="ReferenceWidthM">Ray-traced width.</param>
/// <param name="RenderedWidthM">Width in the renderer's ground ratio.</param>
/// <param name="MaxVisibilityError">Largest |rendered - reference| visibility along the profile.</param>
/// <param name="ShadowPassMs">Median wall time of the shadow and ground passes of one 400x400 ratio render.</param>
/// <param name="ShadowPassP25Ms">Its first quartile over the timed renders.</param>
/// <param name="ShadowPassP75Ms">Its third quartile.</param>
public readonly record struct PenumbraResult(double ReferenceWidthM, double RenderedWidthM, double MaxVisibilityError, double ShadowPassMs,
                                             double ShadowPassP25Ms = double.NaN, double ShadowPassP75Ms = double.NaN)
{
    /// <summary>(rendered - reference) / reference.</summary>
    public double RelativeWidthError => (RenderedWidthM - ReferenceWidthM) / ReferenceWidthM;
}

/// <summary>
/// The penumbra test scene: a sphere of radius 5 cm, centre 15 cm above the table, one light at 60 deg
/// elevation; the renderer's ground ratio (seen from straight above, equal to the light's visibility
/// because the SH holds only that light) is compared with <see cref="PenumbraReference"/> along the line
/// from the shadow's centre away from the light.
/// </summary>
public static class PenumbraExperiment
{
    /// <summary>Sphere centre in M.</summary>
    public static readonly Vector3 SphereCenter = new(0, 0, 0.15f);
    /// <summary>Sphere radius, metres.</summary>
    public const float SphereRadius = 0.05f;
    /// <summary>Toward the light: azimuth 0.5 rad, elevation 60 deg.</summary>
    public static readonly Vector3 ToLight = Vector3.Normalize(new Vector3(MathF.Cos(0.5f), MathF.Sin(0.5f), MathF.Tan(MathF.PI / 3)));
    /// <summary>Render size and focal length of the top-down camera 0.6 m above the shadow.</summary>
    public const int Size = 400;
    private const double Focal = 900;

    /// <summary>Centre of the shadow on the table.</summary>
    public static Vector3 ShadowCentre => SphereCenter - SphereCenter.Z / ToLight.Z * ToLight;

    /// <summary>Table point at distance s (metres) from the shadow's centre, away from the light.</summary>
    public static Vector3 OnLine(double s) =>
        ShadowCentre + (float)s * Vector3.Normalize(new Vector3(-ToLight.X, -ToLight.Y, 0));

    /// <summary>A renderer set up for the experiment (the caller disposes it).</summary>
    public static IblRenderer MakeRenderer(GlContext context, ShadowMethod method, double angularRadiusDeg, int mapSize = 2048)
    {
        var r = new IblRenderer(context, Size, Size);
        var (R, t) = TopDownPose();
        r.SetCamera(Focal, Focal, (Size - 1) / 2.0, (Size - 1) / 2.0, Size, Size, 0.01, 10);
        r.SetPose(R, t);
        var sh = new float[27];
        sh[0] = sh[1] = sh[2] = ToLight.Z / MathF.PI * 2 * MathF.Sqrt(MathF.PI); // E(up) = the light's cos alone
        r.SetIrradianceSH(sh);
        r.SetLights([new Light(new Vec3(ToLight.X, ToLight.Y, ToLight.Z), Rgb.Gray(1), angularRadiusDeg)]);
        r.Shadows = new ShadowSettings(method, 1, mapSize);
        r.AddObject(Mesh.Sphere(SphereRadius, 128, 64), Matrix4x4.CreateTranslation(SphereCenter), Material.DiffuseOf(new(0.5f)));
        return r;
    }

    /// <summary>Profile positions (0 to 12 cm every 0.5 mm) and the ray-traced visibility there.</summary>
    public static (List<double> S, List<double> Visibility) Reference(double angularRadiusDeg)
    {
        var s = new List<double>();
        var v = new List<double>();
        for (int k = 0; k <= 240; k++)
        {
            s.Add(k * 0.0005);
            v.Add(PenumbraReference.Visibility(OnLine(k * 0.0005), SphereCenter, SphereRadius, ToLight, angularRadiusDeg * Math.PI / 180));
        }
        return (s, v);
    }

    /// <summary>The ground ratio sampled (bilinearly) at the profile positions.</summary>
    public static List<double> Sample(float[] ratio, IReadOnlyList<double> s)
    {
        var (R, t) = TopDownPose();
        var values = new List<double>();
        foreach (double x in s)
        {
            Vector3 p = OnLine(x);
            double xc = R[0] * p.X + R[1] * p.Y + R[2] * p.Z + t[0];
            double yc = R[3] * p.X + R[4] * p.Y + R[5] * p.Z + t[1];
            double zc = R[6] * p.X + R[7] * p.Y + R[8] * p.Z + t[2];
            double u = Focal * xc / zc + (Size - 1) / 2.0, v = Focal * yc / zc + (Size - 1) / 2.0;
            int u0 = (int)Math.Floor(u), v0 = (int)Math.Floor(v);
            double a = u - u0, b = v - v0;
            double At(int uu, int vv) => ratio[Math.Clamp(vv, 0, Size - 1) * Size + Math.Clamp(uu, 0, Size - 1)];
            values.Add((1 - b) * ((1 - a) * At(u0, v0) + a * At(u0 + 1, v0)) + b * ((1 - a) * At(u0, v0 + 1) + a * At(u0 + 1, v0 + 1)));
        }
        return values;
    }

    /// <summary>Runs the comparison for one method and angular radius; <paramref name="ratio"/> receives the ratio image.</summary>
    public static PenumbraResult Run(GlContext context, ShadowMethod method, double angularRadiusDeg, out float[] ratio, int timedRenders = 3)
    {
        var (s, reference) = Reference(angularRadiusDeg);
        using var r = MakeRenderer(context, method, angularRadiusDeg);
        ratio = r.RenderGroundRatio();
        var times = new List<double>();
        for (int k = 0; k < timedRenders; k++)
        {
            context.Gl.Finish();
            long t0 = System.Diagnostics.Stopwatch.GetTimestamp();
            r.RenderGroundRatio();
            times.Add(System.Diagnostics.Stopwatch.GetElapsedTime(t0).TotalMilliseconds);
        }
        times.Sort();
        var rendered = Sample(ratio, s);
        double maxErr = rendered.Zip(reference, (g, q) => Math.Abs(g - q)).Max();
        double At(double q) => times.Count > 0 ? times[(int)Math.Round(q * (times.Count - 1))] : double.NaN;
        return new PenumbraResult(PenumbraReference.Width10To90(s, reference), PenumbraReference.Width10To90(s, rendered), maxErr,
                                  times.Count > 0 ? times[times.Count / 2] : double.NaN, At(0.25), At(0.75));
    }

    private static (double[] R, double[] t) TopDownPose()
    {
        // Camera 0.6 m above the shadow's centre, looking down, image up = +y.
        Vector3 eye = ShadowCentre + new Vector3(0, 0, 0.6f);
        Vector3 z = -Vector3.UnitZ, x = Vector3.Normalize(Vector3.Cross(z, Vector3.UnitY)), y = Vector3.Cross(z, x);
        double[] r = [x.X, x.Y, x.Z, y.X, y.Y, y.Z, z.X, z.Y, z.Z];
        double[] t = [-Vector3.Dot(x, eye), -Vector3.Dot(y, eye), -Vector3.Dot(z, eye)];
        return (r, t);
    }
}
