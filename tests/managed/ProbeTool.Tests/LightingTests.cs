namespace ProbeTool.Tests;

public class LightingTests
{
    // A 128x64 map of radiance 0.1 with a 4 degree disc of radiance 1000 toward `sun`.
    private static NativeImage Planted(Vec3 sun)
    {
        const int w = 128, h = 64;
        var px = new float[w * h * 3];
        for (int v = 0; v < h; ++v)
            for (int u = 0; u < w; ++u)
            {
                double t = Math.PI * (v + 0.5) / h, p = 2 * Math.PI * (u + 0.5) / w;
                var d = new Vec3(Math.Sin(t) * Math.Cos(p), Math.Sin(t) * Math.Sin(p), Math.Cos(t));
                float value = d.Dot(sun) > Math.Cos(4 * Math.PI / 180) ? 1000f : 0.1f;
                for (int c = 0; c < 3; ++c) px[(v * w + u) * 3 + c] = value;
            }
        var img = NativeImage.Create(w, h, 3, PixelType.F32);
        img.WriteFloats(px);
        return img;
    }

    [Test]
    public void ExtractsThePlantedSun()
    {
        var sun = new Vec3(0.6, 0, 0.8);
        using var env = Planted(sun);
        var x = Lighting.ExtractLights(env);
        Assert.That(x.Lights, Has.Count.EqualTo(1));
        // Texel-centre centroid of a disc on 2.8 degree texels: within 1 degree.
        Assert.That(Math.Acos(Math.Min(1, x.Lights[0].Direction.Dot(sun))) * 180 / Math.PI, Is.LessThan(1.0));
        Assert.That(x.Lights[0].Id, Is.EqualTo(-1));
        Assert.That(x.Lights[0].Clipped, Is.False);
        Assert.That(x.Lights[0].AngularRadiusDeg, Is.InRange(3.0, 5.0));
        Assert.That(x.AmbientSh9[0], Is.EqualTo(0.1 * 2 * Math.Sqrt(Math.PI)).Within(0.01));
    }

    [Test]
    public void BadArgumentsAreTypedErrors()
    {
        using var env = Planted(new Vec3(0, 0, 1));
        Assert.Throws<ArgumentOutOfRangeException>(() => Lighting.ExtractLights(env, LightMethod.Adaptive, -1));
        var ex = Assert.Throws<ProbeToolArgumentException>(() => Lighting.ExtractLights(env, (LightMethod)7));
        Assert.That(ex!.Message, Does.Contain("options.method"));
        using var notAMap = NativeImage.Create(16, 16, 3, PixelType.F32);
        Assert.Throws<ProbeToolArgumentException>(() => Lighting.ExtractLights(notAMap));
    }

    [Test]
    public void MedianCutKeepsTheBrightestRegions()
    {
        using var env = Planted(new Vec3(0.6, 0, 0.8));
        var x = Lighting.ExtractLights(env, LightMethod.MedianCut, 16);
        Assert.That(x.Lights, Has.Count.EqualTo(16));
        for (int i = 1; i < x.Lights.Count; ++i)
            Assert.That(Lum(x.Lights[i - 1].Rgb), Is.GreaterThanOrEqualTo(Lum(x.Lights[i].Rgb)));
    }

    [Test]
    public void DominantLightSkipsUnsureTexels()
    {
        // The planted sun (confidence 0.11) and, 120 deg away, one texel 10x brighter that the
        // probe saw only at confidence 0.017 (a grazing rim texel of a short exposure): without
        // the confidence the bright texel is the light, with it (floor 0.05) the sun, within a
        // texel (2.8 deg). A confidence map of the wrong size is a typed error naming it.
        var sun = new Vec3(0.6, 0, 0.8);
        using var env = Planted(sun);
        var px = env.ReadFloats();
        var conf = new float[128 * 64];
        Array.Fill(conf, 0.11f);
        const int rimU = 64, rimV = 40;  // toward -x, below the horizon
        for (int c = 0; c < 3; ++c) px[(rimV * 128 + rimU) * 3 + c] = 1e4f;
        conf[rimV * 128 + rimU] = 0.017f;
        env.WriteFloats(px);
        using var confidence = NativeImage.Create(128, 64, 1, PixelType.F32);
        confidence.WriteFloats(conf);
        static double Deg(Vec3 a, Vec3 b) => Math.Acos(Math.Clamp(a.Dot(b), -1, 1)) * 180 / Math.PI;
        var blind = EnvironmentMaps.DominantLight(env, 4);
        var sure = EnvironmentMaps.DominantLight(env, confidence, 0.05, 4);
        Assert.That(Deg(blind.Direction, sun), Is.GreaterThan(90));
        Assert.That(Deg(sure.Direction, sun), Is.LessThan(2.8));
        using var small = NativeImage.Create(64, 32, 1, PixelType.F32);
        var ex = Assert.Throws<ProbeToolArgumentException>(() => EnvironmentMaps.DominantLight(env, small, 0.05, 4));
        Assert.That(ex!.Message, Does.Contain("confidence"));
    }

    private static double Lum(Rgb c) => 0.2126 * c.R + 0.7152 * c.G + 0.0722 * c.B;
}
