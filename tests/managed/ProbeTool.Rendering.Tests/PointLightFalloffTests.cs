using System.Numerics;

namespace ProbeTool.Rendering.Tests;

/// <summary>
/// A point light (two spheres: <see cref="LightModel.Point"/>) lights the scene with 1/r^2 from its position:
/// its <see cref="Light.Rgb"/> holds at <see cref="Light.ReferenceM"/> (the first ball's centre), and two
/// patches on one ray from the lamp, at 0.3 m and 0.6 m, get (r0 / r)^2 of it. The rendered radiance is
/// compared with a CPU reference, albedo / pi x Rgb x (r0 / r)^2 x cos.
/// </summary>
[TestFixture]
public class PointLightFalloffTests
{
    private GlContext context = null!;

    [OneTimeSetUp]
    public void CreateContext() => context = new GlContext();

    [OneTimeTearDown]
    public void DisposeContext() => context.Dispose();

    private const int Size = 400;
    private const double Focal = 500;
    private const float Albedo = 0.5f;
    private const float PatchHalf = 0.015f;
    private static readonly Vector3 Eye = new(0, 0, 1.2f);
    private static readonly Vector3 Lamp = new(-0.3f, 0, 0.6f);
    private static readonly Vector3 Ray = Vector3.Normalize(new Vector3(1, 0, -1)); // from the lamp
    // The first ball, 0.5 m from the lamp, sees it behind the patches (n . direction < 0): the patches'
    // light is then only the fall-off term, not the share of the probe's irradiance that it replaces.
    private static readonly Vector3 Ball = new(-0.7f, 0, 0.3f);
    private static readonly Vector3 Near = Lamp + 0.3f * Ray, Far = Lamp + 0.6f * Ray;

    private static readonly Light LampLight = new Light(ToVec3(Vector3.Normalize(Lamp - Ball)), Rgb.Gray(2), 2) with
    {
        Model = LightModel.Point,
        PositionM = ToVec3(Lamp),
        PositionSigmaM = new Vec3(0.01, 0.01, 0.01),
        ReferenceM = ToVec3(Ball),
    };

    private static Vec3 ToVec3(Vector3 v) => new(v.X, v.Y, v.Z);

    // A square patch facing the lamp (normal -Ray), counter-clockwise seen from its front.
    private static Mesh Patch()
    {
        Vector3 n = -Ray, e1 = Vector3.UnitY, e2 = Vector3.Cross(n, e1);
        Vector3[] p = [-PatchHalf * (e1 + e2), PatchHalf * (e1 - e2), PatchHalf * (e1 + e2), PatchHalf * (e2 - e1)];
        return new Mesh(p, [n, n, n, n], [new(0, 0), new(1, 0), new(1, 1), new(0, 1)], [0, 1, 2, 0, 2, 3]);
    }

    private float[] Render(LightingModel lighting, bool withLamp)
    {
        using var r = new IblRenderer(context, Size, Size);
        Vector3 z = -Vector3.UnitZ, x = Vector3.Normalize(Vector3.Cross(z, Vector3.UnitY)), y = Vector3.Cross(z, x);
        r.SetCamera(Focal, Focal, (Size - 1) / 2.0, (Size - 1) / 2.0, Size, Size, 0.01, 10);
        r.SetPose([x.X, x.Y, x.Z, y.X, y.Y, y.Z, z.X, z.Y, z.Z], [-Vector3.Dot(x, Eye), -Vector3.Dot(y, Eye), -Vector3.Dot(z, Eye)]);
        var sh = new float[27];
        sh[0] = sh[1] = sh[2] = 0.3f; // a uniform ambient, the same with and without the lamp
        r.SetIrradianceSH(sh);
        r.SetLights(withLamp ? [LampLight] : []);
        r.Lighting = lighting;
        r.Shadows = new ShadowSettings(ShadowMethod.None);
        r.Ground = new GroundPlane(1f, false);
        r.AddObject(Patch(), Matrix4x4.CreateTranslation(Near), Material.DiffuseOf(new(Albedo)));
        r.AddObject(Patch(), Matrix4x4.CreateTranslation(Far), Material.DiffuseOf(new(Albedo)));
        return r.RenderLinear();
    }

    // Mean red radiance of the 3x3 pixels around where the top-down camera sees p.
    private static double RadianceAt(float[] rgba, Vector3 p)
    {
        double depth = Eye.Z - p.Z;
        int u = (int)Math.Round((Size - 1) / 2.0 + Focal * (p.X - Eye.X) / depth);
        int v = (int)Math.Round((Size - 1) / 2.0 - Focal * (p.Y - Eye.Y) / depth);
        double sum = 0;
        for (int dv = -1; dv <= 1; dv++)
            for (int du = -1; du <= 1; du++)
            {
                int i = 4 * ((v + dv) * Size + u + du);
                Assert.That(rgba[i + 3], Is.EqualTo(1f), $"pixel ({u + du}, {v + dv}) misses the patch at {p}");
                sum += rgba[i];
            }
        return sum / 9;
    }

    // The CPU reference: a diffuse patch facing the lamp at distance r gets Rgb x (r0 / r)^2.
    private static double ReferenceRadiance(Vector3 p)
    {
        double r0 = Vector3.Distance(Lamp, Ball), r = Vector3.Distance(Lamp, p);
        return Albedo / Math.PI * LampLight.Rgb.R * (r0 * r0) / (r * r);
    }

    [TestCase(LightingModel.BlinnPhong)]
    [TestCase(LightingModel.ImageBased)]
    public void APatchAtTwiceTheDistanceGetsAQuarter(LightingModel lighting)
    {
        float[] lit = Render(lighting, withLamp: true), ambient = Render(lighting, withLamp: false);
        double near = RadianceAt(lit, Near) - RadianceAt(ambient, Near);
        double far = RadianceAt(lit, Far) - RadianceAt(ambient, Far);
        TestContext.Out.WriteLine($"{lighting}: the lamp's radiance at 0.3 m {near:F4} (CPU {ReferenceRadiance(Near):F4}), " +
                                  $"at 0.6 m {far:F4} (CPU {ReferenceRadiance(Far):F4}), ratio {far / near:F4}");
        // Float shading on flat patches; 1 %: the 3x3 pixels' spread in distance changes 1/r^2 by < 0.1 %.
        Assert.That(near, Is.EqualTo(ReferenceRadiance(Near)).Within(1).Percent);
        Assert.That(far, Is.EqualTo(ReferenceRadiance(Far)).Within(1).Percent);
        Assert.That(far / near, Is.EqualTo(0.25).Within(1).Percent);
    }
}
