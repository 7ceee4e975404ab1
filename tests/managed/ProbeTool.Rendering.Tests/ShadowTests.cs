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

    private const int W = PenumbraExperiment.Size, H = PenumbraExperiment.Size;

    [Test]
    public void PcssPenumbraMatchesTheRayTracedReferenceAndPcfIsFurtherOff([Values(1.5, 4.0)] double angularRadiusDeg)
    {
        var results = new Dictionary<ShadowMethod, PenumbraResult>();
        foreach (var method in new[] { ShadowMethod.Pcf, ShadowMethod.Pcss })
        {
            results[method] = PenumbraExperiment.Run(context, method, angularRadiusDeg, out float[] ratio, timedRenders: 0);
            var img = new byte[W * H * 3];
            for (int i = 0; i < W * H; i++) img[3 * i] = img[3 * i + 1] = img[3 * i + 2] = (byte)(255 * Math.Clamp(ratio[i], 0, 1));
            Png.Save($"penumbra_{method}_{angularRadiusDeg}.png", img, W, H);
        }
        var (pcf, pcss) = (results[ShadowMethod.Pcf], results[ShadowMethod.Pcss]);
        double refWidth = pcss.ReferenceWidthM;
        Assert.That(refWidth, Is.GreaterThan(0.002), "the reference must have a measurable penumbra");
        TestContext.Out.WriteLine($"a = {angularRadiusDeg} deg: 10-90% width ray-traced {refWidth * 1000:F2} mm, " +
            $"PCF {pcf.RenderedWidthM * 1000:F2} mm ({pcf.RelativeWidthError:P0}, max |dV| {pcf.MaxVisibilityError:F3}), " +
            $"PCSS {pcss.RenderedWidthM * 1000:F2} mm ({pcss.RelativeWidthError:P0}, max |dV| {pcss.MaxVisibilityError:F3})");
        // PCSS averages the blockers' depths, which for a sphere lie in front of its silhouette (measured
        // +7 % and +8 %): allow 15 % on the width and 0.1 on the visibility anywhere along the profile.
        Assert.That(pcss.RenderedWidthM, Is.EqualTo(refWidth).Within(15).Percent, "PCSS penumbra width");
        Assert.That(pcss.MaxVisibilityError, Is.LessThan(0.1), "PCSS profile");
        Assert.That(Math.Abs(pcf.RelativeWidthError), Is.GreaterThan(Math.Abs(pcss.RelativeWidthError)),
            "PCF's fixed kernel should be further from the reference than PCSS");
    }

    [Test]
    public void UmbraIsDarkAndFarTableIsUntouched()
    {
        using var r = PenumbraExperiment.MakeRenderer(context, ShadowMethod.Pcss, 1.5);
        var values = PenumbraExperiment.Sample(r.RenderGroundRatio(), [0.0, 0.2]);
        // Umbra: the light is fully hidden (ratio < 0.02); 20 cm away it is fully visible (> 0.999).
        Assert.That(values[0], Is.LessThan(0.02));
        Assert.That(values[1], Is.GreaterThan(0.999));
    }

    [Test]
    public void DifferentialCompositingScalesTheLinearisedCameraPixelsByTheRatio()
    {
        using var r = PenumbraExperiment.MakeRenderer(context, ShadowMethod.Pcss, 1.5);
        // The same scene seen with a background of code 200 everywhere, through a gamma-2.2 film.
        const byte code = 200;
        var bg = Enumerable.Repeat(code, W * H * 3).ToArray();
        r.SetBackground(bg, W, H);
        r.Film = Film.PowerLaw(1f, 2.2f);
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
    public void SkyOcclusionOfASphereOnTheTableMatchesARayTracedCosineIntegral()
    {
        // Uniform sky of radiance 1 over the upper hemisphere only (E(up) = pi), no lights: the table's ratio
        // is the cosine-weighted fraction of the sky that a sphere resting on it leaves visible.
        const float radius = 0.05f;
        var centre = new Vector3(0, 0, radius);
        using var r = new IblRenderer(context, W, H);
        var (R, t) = Scene.LookAt(new Vector3(0, 0, 0.6f), Vector3.Zero, Vector3.UnitY);
        r.SetCamera(900, 900, (W - 1) / 2.0, (H - 1) / 2.0, W, H, 0.01, 10);
        r.SetPose(R, t);
        r.SetIrradianceSH(Scene.ConstantSh(1));
        r.AddObject(Mesh.Sphere(radius), Matrix4x4.CreateTranslation(centre), Material.DiffuseOf(new(0.5f)));
        float[] ratio = r.RenderGroundRatio();
        foreach (float x in new[] { 0.02f, 0.05f, 0.1f })
        {
            // Reference: cosine-weighted hemisphere directions (stratified), visible unless they hit the sphere.
            var p = new Vector3(x, 0, 0);
            int n = 400, visible = 0;
            for (int i = 0; i < n; i++)
                for (int j = 0; j < n; j++)
                {
                    double u1 = (i + 0.5) / n, u2 = (j + 0.5) / n, sr = Math.Sqrt(u1), phi = 2 * Math.PI * u2;
                    var d = new Vector3((float)(sr * Math.Cos(phi)), (float)(sr * Math.Sin(phi)), (float)Math.Sqrt(1 - u1));
                    Vector3 oc = centre - p;
                    float along = Vector3.Dot(oc, d);
                    if (!(along > 0 && (oc - along * d).LengthSquared() < radius * radius)) visible++;
                }
            double expected = visible / (double)(n * n);
            int u = (int)Math.Round(900 * x / 0.6 + (W - 1) / 2.0), v = (H - 1) / 2; // image x = +x seen from above
            TestContext.Out.WriteLine($"x = {x} m: ratio {ratio[v * W + u]:F4}, ray-traced {expected:F4}");
            // The pixel's footprint (0.7 mm) and the sampling: 0.01.
            Assert.That(ratio[v * W + u], Is.EqualTo(expected).Within(0.01), $"x = {x}");
        }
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
