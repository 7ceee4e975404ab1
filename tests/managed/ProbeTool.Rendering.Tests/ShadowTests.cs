using System.Numerics;
using ProbeTool.Rendering.Scenes;

namespace ProbeTool.Rendering.Tests;

/// <summary>Shadow maps, PCF/PCSS penumbrae against a ray-traced reference, differential compositing.</summary>
[TestFixture]
public class ShadowTests
{
    private GlContext context = null!;

    [OneTimeSetUp]
    public void CreateContext() => context = new GlContext();

    [OneTimeTearDown]
    public void DisposeContext() => context.Dispose();

    // A sphere of radius 5 cm whose centre is 15 cm above the table, one light at 60 deg elevation.
    private static readonly Vector3 SphereCenter = new(0, 0, 0.15f);
    private const float SphereRadius = 0.05f;
    private static readonly Vector3 ToLight = Vector3.Normalize(new Vector3(MathF.Cos(0.5f), MathF.Sin(0.5f), MathF.Tan(MathF.PI / 3)));
    private const int W = 400, H = 400;

    /// <summary>A renderer looking straight down at the shadow, whose ground ratio equals the light's visibility:
    /// the SH holds only the light's irradiance on the table (constant radiance E cos / pi).</summary>
    private IblRenderer ShadowScene(ShadowMethod method, double angularRadiusDeg)
    {
        var r = new IblRenderer(context, W, H);
        Vector3 shadowCentre = ShadowCentre();
        var (R, t) = Scene.LookAt(shadowCentre + new Vector3(0, 0, 0.6f), shadowCentre, Vector3.UnitY);
        r.SetCamera(900, 900, (W - 1) / 2.0, (H - 1) / 2.0, W, H, 0.01, 10);
        r.SetPose(R, t);
        float cos = ToLight.Z;
        r.SetIrradianceSH(Scene.ConstantSh(cos / MathF.PI));
        r.SetLights([new Light(new Vec3(ToLight.X, ToLight.Y, ToLight.Z), Rgb.Gray(1), angularRadiusDeg)]);
        r.Shadows = new ShadowSettings(method, 1, 2048);
        r.AddObject(Mesh.Sphere(SphereRadius, 128, 64), Matrix4x4.CreateTranslation(SphereCenter), Material.DiffuseOf(new(0.5f)));
        return r;
    }

    private static Vector3 ShadowCentre() => SphereCenter - SphereCenter.Z / ToLight.Z * ToLight;

    /// <summary>Points of the table on the line from the shadow's centre away from the light (where the
    /// shadow ellipse is longest), s in metres from the centre.</summary>
    private static Vector3 OnLine(double s)
    {
        Vector3 away = Vector3.Normalize(new Vector3(-ToLight.X, -ToLight.Y, 0));
        return ShadowCentre() + (float)s * away;
    }

    private static (List<double> S, List<double> Reference) ReferenceProfile(double angularRadiusDeg)
    {
        var s = new List<double>();
        var v = new List<double>();
        for (double x = 0.0; x <= 0.12; x += 0.0005)
        {
            s.Add(x);
            v.Add(PenumbraReference.Visibility(OnLine(x), SphereCenter, SphereRadius, ToLight, angularRadiusDeg * Math.PI / 180));
        }
        return (s, v);
    }

    private static List<double> GpuProfile(float[] ratio, IReadOnlyList<double> s, Vector3 eye, double f)
    {
        // Top-down camera with R from LookAt: project each point (bilinear in the ratio image).
        var (R, t) = Scene.LookAt(eye, ShadowCentre(), Vector3.UnitY);
        var values = new List<double>();
        foreach (double x in s)
        {
            Vector3 p = OnLine(x);
            double xc = R[0] * p.X + R[1] * p.Y + R[2] * p.Z + t[0];
            double yc = R[3] * p.X + R[4] * p.Y + R[5] * p.Z + t[1];
            double zc = R[6] * p.X + R[7] * p.Y + R[8] * p.Z + t[2];
            double u = f * xc / zc + (W - 1) / 2.0, v = f * yc / zc + (H - 1) / 2.0;
            int u0 = (int)Math.Floor(u), v0 = (int)Math.Floor(v);
            double a = u - u0, b = v - v0;
            double At(int uu, int vv) => ratio[Math.Clamp(vv, 0, H - 1) * W + Math.Clamp(uu, 0, W - 1)];
            values.Add((1 - b) * ((1 - a) * At(u0, v0) + a * At(u0 + 1, v0)) + b * ((1 - a) * At(u0, v0 + 1) + a * At(u0 + 1, v0 + 1)));
        }
        return values;
    }

    [Test]
    public void PcssPenumbraMatchesTheRayTracedReferenceAndPcfIsFurtherOff([Values(1.5, 4.0)] double angularRadiusDeg)
    {
        var (s, reference) = ReferenceProfile(angularRadiusDeg);
        double refWidth = PenumbraReference.Width10To90(s, reference);
        Assert.That(refWidth, Is.GreaterThan(0.002), "the reference must have a measurable penumbra");
        var widths = new Dictionary<ShadowMethod, double>();
        var errors = new Dictionary<ShadowMethod, double>();
        foreach (var method in new[] { ShadowMethod.Pcf, ShadowMethod.Pcss })
        {
            using var r = ShadowScene(method, angularRadiusDeg);
            float[] ratio = r.RenderGroundRatio();
            var gpu = GpuProfile(ratio, s, ShadowCentre() + new Vector3(0, 0, 0.6f), 900);
            widths[method] = PenumbraReference.Width10To90(s, gpu);
            errors[method] = gpu.Zip(reference, (g, q) => Math.Abs(g - q)).Max();
            var img = new byte[W * H * 3];
            for (int i = 0; i < W * H; i++) img[3 * i] = img[3 * i + 1] = img[3 * i + 2] = (byte)(255 * Math.Clamp(ratio[i], 0, 1));
            Png.Save($"penumbra_{method}_{angularRadiusDeg}.png", img, W, H);
        }
        TestContext.Out.WriteLine($"a = {angularRadiusDeg} deg: 10-90% width ray-traced {refWidth * 1000:F2} mm, " +
            $"PCF {widths[ShadowMethod.Pcf] * 1000:F2} mm (max |dV| {errors[ShadowMethod.Pcf]:F3}), " +
            $"PCSS {widths[ShadowMethod.Pcss] * 1000:F2} mm (max |dV| {errors[ShadowMethod.Pcss]:F3})");
        // PCSS estimates the blocker at the average depth of the occluding texels, which for a sphere
        // lies in front of the silhouette: allow 25 % on the width.
        Assert.That(widths[ShadowMethod.Pcss], Is.EqualTo(refWidth).Within(25).Percent, "PCSS penumbra width");
        Assert.That(Math.Abs(widths[ShadowMethod.Pcf] - refWidth), Is.GreaterThan(Math.Abs(widths[ShadowMethod.Pcss] - refWidth)),
            "PCF's fixed kernel should be further from the reference than PCSS");
    }

    [Test]
    public void UmbraIsDarkAndFarTableIsUntouched()
    {
        using var r = ShadowScene(ShadowMethod.Pcss, 1.5);
        float[] ratio = r.RenderGroundRatio();
        var centre = GpuProfile(ratio, [0.0, 0.2], ShadowCentre() + new Vector3(0, 0, 0.6f), 900);
        // Umbra: the light is fully hidden (ratio < 0.02); 20 cm away it is fully visible (> 0.999).
        Assert.That(centre[0], Is.LessThan(0.02));
        Assert.That(centre[1], Is.GreaterThan(0.999));
    }

    [Test]
    public void DifferentialCompositingScalesTheLinearisedCameraPixelsByTheRatio()
    {
        using var r = ShadowScene(ShadowMethod.Pcss, 1.5);
        // The same scene seen with a background of code 200 everywhere, through a gamma-2.2 film.
        const byte code = 200;
        var bg = Enumerable.Repeat(code, W * H * 3).ToArray();
        r.SetBackground(bg, W, H);
        r.Film = Film.PowerLaw(1f, 2.2f);
        r.ClearObjects();
        // A sphere too small to be seen from above would still not cast: keep it, look where it is not.
        r.AddObject(Mesh.Sphere(SphereRadius, 64, 32), Matrix4x4.CreateTranslation(SphereCenter), Material.DiffuseOf(new(0.5f)));
        float[] ratio = r.RenderGroundRatio();
        byte[] rgb = r.RenderRgb();
        Png.Save("composite_gamma.png", rgb, W, H);
        float[] linear = r.RenderLinear(); // coverage of the sphere itself
        int checkedPixels = 0;
        for (int i = 0; i < W * H; i += 7)
        {
            if (linear[4 * i + 3] > 0.5f || ratio[i] < 0) continue;
            // Expected: 255 * (ratio * (code/255)^2.2)^(1/2.2); one code of rounding.
            double expected = 255 * Math.Pow(ratio[i] * Math.Pow(code / 255.0, 2.2), 1 / 2.2);
            Assert.That(rgb[3 * i], Is.EqualTo(expected).Within(1.01), $"pixel {i % W},{i / W} ratio {ratio[i]}");
            checkedPixels++;
        }
        Assert.That(checkedPixels, Is.GreaterThan(1000));
        // And the umbra is really darker than the background.
        Assert.That(ratio.Where(x => x >= 0).Min(), Is.LessThan(0.02));
    }

    [Test]
    public void AnObjectShadowsAnotherObject()
    {
        using var r = new IblRenderer(context, 200, 200);
        var (R, t) = Scene.LookAt(new Vector3(0.5f, -0.5f, 0.6f), new Vector3(0, 0, 0.1f), Vector3.UnitZ);
        r.SetCamera(300, 300, 99.5, 99.5, 200, 200, 0.01, 10);
        r.SetPose(R, t);
        r.SetIrradianceSH(Scene.ConstantSh(1 / MathF.PI)); // E(up) = 1 from the ambient alone
        r.SetLights([new Light(new Vec3(0, 0, 1), Rgb.Gray(0.8), 1)]); // a light from straight above holding 0.8 of it
        var big = Mesh.Sphere(0.08f, 64, 32);
        r.AddObject(big, Matrix4x4.CreateTranslation(0, 0, 0.08f), Material.DiffuseOf(Vector3.One));
        r.Shadows = new ShadowSettings(ShadowMethod.None);
        float[] lit = r.RenderLinear();
        r.AddObject(Mesh.Sphere(0.03f, 32, 16), Matrix4x4.CreateTranslation(0.0f, 0.0f, 0.3f), Material.DiffuseOf(Vector3.One));
        r.Shadows = new ShadowSettings(ShadowMethod.Pcss);
        float[] shadowed = r.RenderLinear();
        // The top of the big sphere (M point (0,0,0.16)) projects to a pixel that the small sphere does not cover.
        double xc = R[0] * 0 + R[1] * 0 + R[2] * 0.16 + t[0], yc = R[3] * 0 + R[4] * 0 + R[5] * 0.16 + t[1], zc = R[6] * 0.16 + t[2];
        int u = (int)Math.Round(300 * xc / zc + 99.5), v = (int)Math.Round(300 * yc / zc + 99.5);
        int i = 4 * (v * 200 + u);
        // Unshadowed: 1/pi * E with E = 1; shadowed by the small sphere's umbra: 1/pi * (1 - 0.8). 10 % slack for PCSS edges.
        Assert.That(lit[i], Is.EqualTo(1 / Math.PI).Within(0.02));
        Assert.That(shadowed[i], Is.EqualTo(0.2 / Math.PI).Within(0.1 * 0.2 / Math.PI + 0.01), $"pixel ({u},{v})");
    }
}
