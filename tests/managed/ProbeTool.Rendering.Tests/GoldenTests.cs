using System.Numerics;
using System.Runtime.CompilerServices;
using ProbeTool.Rendering.Scenes;

namespace ProbeTool.Rendering.Tests;

/// <summary>
/// Golden images of every sample scene in every material mode, and of a shadow case, over a synthetic
/// frame (analytic sky and sun, grey table, no native studio), compared per pixel with a tolerance.
/// Regenerate after an intended change with <c>PROBETOOL_UPDATE_GOLDEN=1 xvfb-run -a dotnet test ...
/// --filter GoldenTests</c> (this also rewrites the generated samples/models/*.obj and samples/textures/*.png).
/// </summary>
[TestFixture]
public class GoldenTests
{
    private GlContext context = null!;
    private const int W = 320, H = 200;
    // A pixel differs when a channel is off by more than 6 codes (llvmpipe versions, float order);
    // at most 0.5 % of the pixels may differ.
    private const int CodeTolerance = 6;
    private const double MaxDifferingFraction = 0.005;

    private static bool Update => Environment.GetEnvironmentVariable("PROBETOOL_UPDATE_GOLDEN") == "1";

    private static string GoldenDir([CallerFilePath] string here = "") => Path.Combine(Path.GetDirectoryName(here)!, "golden");
    private static string SamplesDir([CallerFilePath] string here = "") =>
        Path.GetFullPath(Path.Combine(Path.GetDirectoryName(here)!, "..", "..", "..", "samples"));

    [OneTimeSetUp]
    public void Setup()
    {
        context = new GlContext();
        if (Update) SampleScenes.WriteAssets(SamplesDir());
    }

    [OneTimeTearDown]
    public void TearDown() => context.Dispose();

    /// <summary>A synthetic frame: sky gradient with a sun of radius 2 deg at 55 deg elevation, grey ground, sRGB film.</summary>
    internal static ProbeFrame SyntheticFrame(int width = W, int height = H, int lightCount = 1)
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
        float[] env = Scene.Environment(eh, Radiance);
        var sh = new float[27];
        for (int v = 0; v < eh; v++)
            for (int u = 0; u < ew; u++)
            {
                Vector3 d = Scene.Direction(u, v, ew, eh);
                double solid = (2 * Math.PI / ew) * (Math.PI / eh) * Math.Sin(Math.PI * (v + 0.5) / eh);
                float[] y = Scene.Basis(d);
                int i = 3 * (v * ew + u);
                for (int k = 0; k < 9; k++)
                    for (int c = 0; c < 3; c++) sh[3 * k + c] += (float)(y[k] * env[i + c] * solid);
            }
        var light = Light.Brightest(env, ew, eh, 2.0, 0.05, 3);
        var lights = new List<Light> { light };
        // Extra dim lights for the multi-light cases (also in the environment? small enough to ignore).
        for (int k = 1; k < lightCount; k++)
        {
            double a = 2 * Math.PI * k / lightCount;
            lights.Add(new Light(new Vec3(Math.Cos(a) * 0.6, Math.Sin(a) * 0.6, 0.8).Normalized(), Rgb.Gray(0.05 * light.Irradiance.G), 3));
        }
        var eye = new Vec3(0.05, -0.55, 0.35);
        var (R, t) = Scene.LookAt(new Vector3(0.05f, -0.55f, 0.35f), new Vector3(-0.03f, 0.05f, 0.03f), Vector3.UnitZ);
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

    private static IEnumerable<TestCaseData> Cases()
    {
        foreach (string scene in SampleScenes.Names)
            foreach (SceneMode mode in Enum.GetValues<SceneMode>())
                yield return new TestCaseData(scene, mode, ShadowMethod.Pcss).SetName($"Golden_{scene}_{mode}");
        yield return new TestCaseData("globe", SceneMode.Diffuse, ShadowMethod.Pcf).SetName("Golden_globe_Diffuse_pcf_shadow");
    }

    [TestCaseSource(nameof(Cases))]
    public void MatchesGolden(string scene, SceneMode mode, ShadowMethod shadows)
    {
        var frame = SyntheticFrame();
        using var player = new ScenePlayer(context, frame, scene, mode, new ShadowSettings(shadows, 3, 1024));
        byte[] rgb = player.Render();
        string name = $"{scene}_{mode.ToString().ToLowerInvariant()}_{shadows.ToString().ToLowerInvariant()}.png";
        string golden = Path.Combine(GoldenDir(), name);
        Png.Save(name, rgb, W, H);
        if (Update)
        {
            Directory.CreateDirectory(GoldenDir());
            ScenePlayer.SavePng(golden, rgb, W, H);
            Assert.Pass($"golden rewritten: {golden}");
        }
        Assert.That(File.Exists(golden), $"no golden {golden}: run with PROBETOOL_UPDATE_GOLDEN=1 once");
        using var expected = NativeImage.Load(golden);
        Assert.That((expected.Width, expected.Height, expected.Channels), Is.EqualTo((W, H, 3)));
        byte[] e = expected.ReadBytes();
        int differing = 0, worst = 0;
        for (int i = 0; i < W * H; i++)
        {
            int d = 0;
            for (int c = 0; c < 3; c++) d = Math.Max(d, Math.Abs(e[3 * i + c] - rgb[3 * i + c]));
            worst = Math.Max(worst, d);
            if (d > CodeTolerance) differing++;
        }
        double fraction = differing / (double)(W * H);
        TestContext.Out.WriteLine($"{name}: {differing} pixels differ by > {CodeTolerance} codes ({fraction:P3}), worst {worst}");
        Assert.That(fraction, Is.LessThanOrEqualTo(MaxDifferingFraction), $"{name} differs from its golden (see {Png.OutputDir}/{name})");
    }

    [Test]
    public void TheVirtualObjectChangesTheFrameAndItsShadowDarkensTheTable()
    {
        // Guards the goldens against being trivially equal: with and without the globe.
        var frame = SyntheticFrame();
        using var player = new ScenePlayer(context, frame, "globe", SceneMode.Diffuse, new ShadowSettings());
        byte[] with = player.Render();
        player.LightsEnabled = false;
        byte[] withoutShadow = player.Render();
        long darker = 0;
        for (int i = 0; i < with.Length; i++) if (with[i] + 10 < withoutShadow[i]) darker++;
        Assert.That(darker, Is.GreaterThan(300), "the sun's shadow must darken some of the table");
        Assert.That(with.Zip(frame.Background, (a, b) => a != b).Count(x => x), Is.GreaterThan(3000), "the globe must show");
    }

    [Test]
    public void CommittedModelsLoadAndMatchTheirGenerators()
    {
        string models = Path.Combine(SamplesDir(), "models");
        foreach (var (file, generated) in new[] { ("can.obj", Models.Can()), ("globe.obj", Models.Globe()),
                                                  ("teapot.obj", Models.Teapot(Path.Combine(models, "teapot.bpt"))) })
        {
            var mesh = Mesh.LoadObj(Path.Combine(models, file));
            Assert.That(mesh.Indices, Has.Count.EqualTo(generated.Indices.Count), file);
            // Positions are written with 6 decimals: equal to 1e-6 m.
            // Corner by corner (the loader renumbers vertices in the order faces use them).
            float worst = Enumerable.Range(0, mesh.Indices.Count)
                .Max(k => Vector3.Distance(mesh.Positions[mesh.Indices[k]], generated.Positions[generated.Indices[k]]));
            Assert.That(worst, Is.LessThan(2e-6f), file);
        }
        var teapot = Mesh.LoadObj(Path.Combine(models, "teapot.obj"));
        float height = teapot.Positions.Max(p => p.Z) - teapot.Positions.Min(p => p.Z);
        Assert.That(height, Is.EqualTo(3.15f * 0.035f).Within(1e-4f), "the teapot stands 3.15 units tall, lid knob included");
    }
}
