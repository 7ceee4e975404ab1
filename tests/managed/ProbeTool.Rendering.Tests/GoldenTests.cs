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

    internal static ProbeFrame SyntheticFrame(int width = W, int height = H, int lightCount = 1) =>
        SyntheticFrames.Outdoor(width, height, lightCount);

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
