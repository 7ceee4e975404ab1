namespace ProbeTool.Tests;

public class ImageTests
{
    [Test]
    public void CreateGivesTheShapeAllZero()
    {
        using var img = NativeImage.Create(7, 5, 3, PixelType.F32);
        Assert.That((img.Width, img.Height, img.Channels, img.PixelType), Is.EqualTo((7, 5, 3, PixelType.F32)));
        Assert.That(img.ByteSize, Is.EqualTo(7 * 5 * 3 * 4));
        Assert.That(img.ReadFloats(), Is.All.EqualTo(0f));
    }

    [Test]
    public void WrittenPixelsReadBack()
    {
        using var img = NativeImage.Create(5, 4, 4, PixelType.U8);
        var bytes = Enumerable.Range(0, 80).Select(i => (byte)(i * 3)).ToArray();
        img.WriteBytes(bytes);
        Assert.That(img.ReadBytes(), Is.EqualTo(bytes));
    }

    [TestCase(1)]
    [TestCase(3)]
    public void PngRoundTripIsExact(int channels)
    {
        using var tmp = new TestSupport.TempDir();
        const int w = 13, h = 7;
        var rng = new Random(42);
        var bytes = new byte[w * h * channels];
        rng.NextBytes(bytes);
        using (var img = NativeImage.Create(w, h, channels, PixelType.U8))
        {
            img.WriteBytes(bytes);
            img.Save(tmp.File("rt.png"));
        }
        using var back = NativeImage.Load(tmp.File("rt.png"), out var report);
        Assert.That((back.Width, back.Height, back.Channels, back.PixelType), Is.EqualTo((w, h, channels, PixelType.U8)));
        Assert.That(back.ReadBytes(), Is.EqualTo(bytes));
        Assert.That(report, Is.EqualTo(default(LoadReport)));
    }

    private static float[] HdrRamp(int n)
    {
        var rng = new Random(7);
        var v = new float[n];
        for (int i = 0; i < n; i++)
            v[i] = (float)(Math.Pow(10, rng.NextDouble() * 8 - 4)); // 1e-4 .. 1e4, like sky to sun
        v[0] = 0;
        v[1] = 30000; // a sun
        return v;
    }

    [Test]
    public void ExrHalfRoundTripIsWithinHalfPrecision()
    {
        using var tmp = new TestSupport.TempDir();
        const int w = 16, h = 8;
        var values = HdrRamp(w * h * 3);
        using (var img = NativeImage.Create(w, h, 3, PixelType.F32))
        {
            img.WriteFloats(values);
            img.Save(tmp.File("rt.exr"));
        }
        using var back = NativeImage.Load(tmp.File("rt.exr"));
        Assert.That((back.Width, back.Height, back.Channels, back.PixelType), Is.EqualTo((w, h, 3, PixelType.F32)));
        var got = back.ReadFloats();
        for (int i = 0; i < values.Length; i++)
        {
            // half: 11 significant bits, so relative error <= 2^-11 (plus the subnormal floor).
            double tol = Math.Max(Math.Abs(values[i]) * Math.Pow(2, -11), 6e-8);
            Assert.That(got[i], Is.EqualTo(values[i]).Within(tol), $"sample {i}");
            Assert.That((float)(Half)values[i], Is.EqualTo(got[i]), $"sample {i} is not the nearest half");
        }
    }

    [Test]
    public void ExrFloat32RoundTripIsExact()
    {
        using var tmp = new TestSupport.TempDir();
        var values = HdrRamp(9 * 4 * 3);
        using (var img = NativeImage.Create(9, 4, 3, PixelType.F32))
        {
            img.WriteFloats(values);
            img.Save(tmp.File("rt32.exr"), exrFloat32: true);
        }
        using var back = NativeImage.Load(tmp.File("rt32.exr"));
        Assert.That(back.ReadFloats(), Is.EqualTo(values));
    }

    [Test]
    public void OneChannelExrRoundTrips()
    {
        using var tmp = new TestSupport.TempDir();
        var values = Enumerable.Range(0, 32).Select(i => i / 31f).ToArray();
        using (var img = NativeImage.Create(8, 4, 1, PixelType.F32))
        {
            img.WriteFloats(values);
            img.Save(tmp.File("conf.exr"));
        }
        using var back = NativeImage.Load(tmp.File("conf.exr"));
        Assert.That(back.Channels, Is.EqualTo(1));
        Assert.That(back.ReadFloats(), Is.EqualTo(values).Within(1e-3));
    }

    [Test]
    public void RealDwabHdriLoadsSanitised()
    {
        string path = TestSupport.RequireHdri("sunset.exr");
        using var env = NativeImage.Load(path, out var report);
        Assert.That((env.Width, env.Height, env.Channels, env.PixelType), Is.EqualTo((1024, 512, 3, PixelType.F32)));
        var v = env.ReadFloats();
        Assert.That(v.All(float.IsFinite), Is.True, "every value finite");
        Assert.That(v.Min(), Is.GreaterThanOrEqualTo(0f), "no negative values left");
        Assert.That(report.NegativeCount, Is.GreaterThanOrEqualTo(0));
        Assert.That(report.MostNegative, Is.LessThanOrEqualTo(0));
        Assert.That(report.NegativeCount > 0, Is.EqualTo(report.MostNegative < 0));
        // The sun: far brighter than the median.
        var sorted = v.OrderBy(x => x).ToArray();
        Assert.That(sorted[^1], Is.GreaterThan(100 * sorted[sorted.Length / 2]));
    }

    [Test]
    public void AtLeastOneBlenderHdriHasNegativeValuesReported()
    {
        if (!Directory.Exists(TestSupport.HdriDir))
            Assert.Ignore("blender-data not installed");
        long negatives = 0;
        foreach (string f in Directory.GetFiles(TestSupport.HdriDir, "*.exr"))
        {
            using var img = NativeImage.Load(f, out var r);
            negatives += r.NegativeCount;
            if (r.NegativeCount > 0)
                Assert.That(r.MostNegative, Is.LessThan(0), f);
        }
        Assert.That(negatives, Is.GreaterThan(0), "DWAB compression leaves small negative values in these files");
    }
}
