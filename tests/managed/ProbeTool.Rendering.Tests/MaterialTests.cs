using System.Numerics;

namespace ProbeTool.Rendering.Tests;

/// <summary>Glossy, GGX, decal mix and the paper's sphere-map path, against closed forms.</summary>
[TestFixture]
public class MaterialTests
{
    private GlContext context = null!;
    private const int W = 160, H = 120;

    [OneTimeSetUp]
    public void CreateContext() => context = new GlContext();

    [OneTimeTearDown]
    public void DisposeContext() => context.Dispose();

    private IblRenderer Furnace(Vector3 eye, Func<Vector3, Vector3>? env = null)
    {
        var r = new IblRenderer(context, W, H);
        r.SetCamera(200, 200, (W - 1) / 2.0, (H - 1) / 2.0, W, H, 0.01, 10);
        var (R, t) = Scene.LookAt(eye, Vector3.Zero, Vector3.UnitZ);
        r.SetPose(R, t);
        r.SetEnvironment(Scene.Environment(64, env ?? (_ => Vector3.One)), 128, 64);
        r.SetIrradianceSH(Scene.ConstantSh());
        return r;
    }

    private static List<float> Greens(float[] linear) => Scene.Covered(linear, W, H).Select(p => p.Rgb.Y).ToList();

    [Test]
    public void GlossyInAWhiteFurnaceReturnsItsReflectance()
    {
        using var r = Furnace(new Vector3(0.3f, -0.4f, 0.2f));
        r.AddObject(Mesh.Sphere(0.1f), Matrix4x4.Identity, Material.GlossyOf(new Vector3(0.7f), 20));
        var g = Greens(r.RenderLinear());
        Assert.That(g, Has.Count.GreaterThan(2000));
        // Every mip level of a constant map is the constant: exact to float rounding.
        Assert.That(g.Max(v => MathF.Abs(v - 0.7f)), Is.LessThan(1e-3f));
    }

    [Test]
    public void LowShininessBlursTheSkyGroundEdgeThatAMirrorKeepsSharp()
    {
        // Sky 1 above the horizon, ground 0 below: a mirror shows almost only 0 or 1, a broad lobe mixes them.
        Func<Vector3, Vector3> twoTone = d => d.Z > 0 ? Vector3.One : Vector3.Zero;
        int Mixed(Material m)
        {
            using var r = Furnace(new Vector3(0, -0.5f, 0), twoTone);
            r.AddObject(Mesh.Sphere(0.1f), Matrix4x4.Identity, m);
            return Greens(r.RenderLinear()).Count(v => v > 0.1f && v < 0.9f);
        }
        int mirror = Mixed(Material.MirrorOf(Vector3.One)), glossy = Mixed(Material.GlossyOf(Vector3.One, 4));
        TestContext.Out.WriteLine($"pixels between 0.1 and 0.9: mirror {mirror}, glossy s=4 {glossy}");
        Assert.That(glossy, Is.GreaterThan(4 * mirror + 200));
    }

    /// <summary>Directional albedo of a GGX metal with F = 1 seen at normal incidence (n = v = z): at n = v the
    /// integrand depends on cos(l) alone, E = 2 pi int D G / 4 dcos, integrated with cos = 1 - t^2 (dense where the
    /// lobe is; Smith-Schlick G with k = alpha / 2, alpha = roughness^2). Independent of the renderer's table.</summary>
    private static double GgxAlbedoAtNormalIncidence(double roughness, int n = 200000)
    {
        double a = roughness * roughness, a2 = a * a, k = a / 2, sum = 0;
        for (int i = 0; i < n; i++)
        {
            double t = (i + 0.5) / n, cosL = 1 - t * t, dcos = 2 * t / n;
            double nh = Math.Sqrt((1 + cosL) / 2); // h halfway between l and z
            double d = a2 / (Math.PI * Math.Pow(nh * nh * (a2 - 1) + 1, 2));
            double g = cosL / (cosL * (1 - k) + k) / (1 - k + k);
            sum += 2 * Math.PI * d * g / 4 * dcos;
        }
        return sum;
    }

    [Test]
    public void GgxMetalInAWhiteFurnaceReflectsItsDirectionalAlbedo()
    {
        using var r = Furnace(new Vector3(0, -0.5f, 0));
        foreach (float roughness in new[] { 0.2f, 0.5f, 0.8f })
        {
            r.ClearObjects();
            r.AddObject(Mesh.Sphere(0.1f, 64, 32), Matrix4x4.Identity, Material.Pbr(Vector3.One, roughness, 1f));
            float[] linear = r.RenderLinear();
            // The sphere's centre pixel faces the camera: n = v.
            float centre = linear[4 * ((H / 2) * W + W / 2) + 1];
            double truth = GgxAlbedoAtNormalIncidence(roughness);
            TestContext.Out.WriteLine($"roughness {roughness}: rendered {centre:F4}, brute-force directional albedo {truth:F4}");
            // The DFG table is integrated with 128 importance samples on a 32 x 32 grid: 2 %.
            Assert.That(centre, Is.EqualTo(truth).Within(0.02), $"roughness {roughness}");
        }
    }

    [Test]
    public void MixDecalPaintsDiffuseWhereItsAlphaCoversAndLeavesTheMirrorElsewhere()
    {
        // Left half of the decal red paint (alpha 255), right half transparent; a mirror sphere in a white furnace.
        const int dw = 64, dh = 4;
        var rgb = new byte[dw * dh * 3];
        var alpha = new byte[dw * dh];
        for (int i = 0; i < dw * dh; i++) { rgb[3 * i] = 255; alpha[i] = (byte)(i % dw < dw / 2 ? 255 : 0); }
        // Seen from +x: the visible half spans u in (0.75, 1) and (0, 0.25), half painted, half clear.
        using var r = Furnace(new Vector3(0.5f, 0, 0));
        var m = new Material { Mode = MaterialMode.Mirror, Reflectance = new(0.5f), Decal = new Decal(rgb, dw, dh, IsSrgb: false, Alpha: alpha, Blend: DecalBlend.Mix) };
        r.AddObject(Mesh.Sphere(0.1f, 64, 32), Matrix4x4.Identity, m);
        var covered = Scene.Covered(r.RenderLinear(), W, H).ToList();
        // Paint: red/pi * E with E = pi -> (1, 0, 0). Chrome: 0.5 * env = (0.5, 0.5, 0.5). Texel-boundary pixels blend.
        int paint = covered.Count(p => MathF.Abs(p.Rgb.X - 1) < 0.01f && p.Rgb.Y < 0.01f);
        int chrome = covered.Count(p => MathF.Abs(p.Rgb.X - 0.5f) < 0.01f && MathF.Abs(p.Rgb.Y - 0.5f) < 0.01f);
        Assert.That(paint, Is.GreaterThan(covered.Count / 5), "painted half");
        Assert.That(chrome, Is.GreaterThan(covered.Count / 5), "chrome half");
        Assert.That(paint + chrome, Is.GreaterThan(covered.Count * 8 / 10));
    }

    [Test]
    public void SphereMapPathMatchesTheWorldMapPathForADiffuseAndAMirrorSphere()
    {
        // A smooth environment (sky brighter than ground, brighter toward +x): both paths light the same.
        Func<Vector3, Vector3> env = d => new Vector3(1 + 0.5f * d.Z + 0.3f * d.X);
        var eye = new Vector3(0.2f, -0.5f, 0.15f);
        using var r = Furnace(eye, env);
        float[] map = Scene.Environment(64, env);
        var sh = new float[27];
        for (int v = 0; v < 64; v++)
            for (int u = 0; u < 128; u++)
            {
                Vector3 d = Scene.Direction(u, v, 128, 64);
                double solid = (2 * Math.PI / 128) * (Math.PI / 64) * Math.Sin(Math.PI * (v + 0.5) / 64);
                float[] y = Scene.Basis(d);
                Vector3 c = env(d);
                for (int k = 0; k < 9; k++) for (int ch = 0; ch < 3; ch++) sh[3 * k + ch] += (float)(y[k] * c.X * solid);
            }
        r.SetIrradianceSH(sh);
        var (R, _) = Scene.LookAt(eye, Vector3.Zero, Vector3.UnitZ);
        // The native sphere maps: the mirror from the map, the diffuse from its native SH irradiance.
        EquirectMap irradiance;
        using (var image = NativeImage.Create(128, 64, 3, PixelType.F32))
        {
            image.WriteFloats(map);
            irradiance = SphericalHarmonics.IrradianceMap(image, 2, 32);
        }
        var (mirror, diffuse) = SphereMaps.FromWorld(new EquirectMap(128, 64, map), irradiance, R, 128);
        r.SetSphereMaps(mirror, diffuse, 128);
        foreach (var m in new[] { Material.DiffuseOf(Vector3.One), Material.MirrorOf(Vector3.One) })
        {
            r.ClearObjects();
            r.AddObject(Mesh.Sphere(0.05f), Matrix4x4.Identity, m);
            r.Lighting = LightingModel.ImageBased;
            var world = Scene.Covered(r.RenderLinear(), W, H).ToList();
            r.Lighting = LightingModel.SphereMap;
            var sphere = Scene.Covered(r.RenderLinear(), W, H).ToList();
            Assert.That(sphere, Has.Count.EqualTo(world.Count));
            double meanRel = world.Zip(sphere, (a, b) => Math.Abs(a.Rgb.Y - b.Rgb.Y) / a.Rgb.Y).Average();
            TestContext.Out.WriteLine($"{m.Mode}: mean relative difference sphere map vs world map {meanRel:P2}");
            // The paper's path is an orthographic approximation (the eye vector is taken as the optical axis
            // everywhere): within 5 % on average for an object near the image centre.
            Assert.That(meanRel, Is.LessThan(0.05), m.Mode.ToString());
        }
    }
}
