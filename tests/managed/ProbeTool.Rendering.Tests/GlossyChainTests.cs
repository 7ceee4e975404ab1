using System.Numerics;

namespace ProbeTool.Rendering.Tests;

/// <summary>
/// The GGX material's specular term with the native prefiltered chain against a brute-force convolution of
/// the same map (computed here, independently: every texel weighted by the GGX lobe around the reflected
/// direction), and against the mip stand-in it replaced. Writes the side-by-side figure glossy_chain.png.
/// </summary>
[TestFixture]
public class GlossyChainTests
{
    private const int W = 200, H = 200, EnvH = 64;
    private static readonly Vector3 Eye = new(0.25f, -0.3f, 0.15f);
    private const float Radius = 0.1f;

    /// <summary>Lobe::weight of native/lighting (GGX, n = v = R): D(h) (n.l) with alpha = roughness^2.</summary>
    private static double GgxWeight(double cosAngle, double roughness)
    {
        if (cosAngle <= 0) return 0;
        double a2 = Math.Pow(Math.Max(roughness * roughness, 1e-4), 2);
        double cos2H = (1 + cosAngle) / 2, t = cos2H * (a2 - 1) + 1;
        return a2 / (Math.PI * t * t) * cosAngle;
    }

    private static Vector3 BruteForce(float[] env, Vector3 r, double roughness)
    {
        double sr = 0, sg = 0, sb = 0, sw = 0;
        for (int v = 0; v < EnvH; v++)
        {
            double omega = (2 * Math.PI / (2 * EnvH)) * (Math.PI / EnvH) * Math.Sin(Math.PI * (v + 0.5) / EnvH);
            for (int u = 0; u < 2 * EnvH; u++)
            {
                Vector3 d = Scene.Direction(u, v, 2 * EnvH, EnvH);
                double w = GgxWeight(Vector3.Dot(d, r), roughness) * omega;
                if (w == 0) continue;
                int i = 3 * (v * 2 * EnvH + u);
                sr += w * env[i]; sg += w * env[i + 1]; sb += w * env[i + 2]; sw += w;
            }
        }
        return new Vector3((float)(sr / sw), (float)(sg / sw), (float)(sb / sw));
    }

    // The split-sum scale + bias of F0 = 1 as the shader reads it (bilinear in the same table).
    private static float EnvBrdfSum(float nv, float roughness)
    {
        const int n = Dfg.Size;
        float x = Math.Clamp(nv * n - 0.5f, 0, n - 1), y = Math.Clamp(roughness * n - 0.5f, 0, n - 1);
        int x0 = (int)x, y0 = (int)y, x1 = Math.Min(x0 + 1, n - 1), y1 = Math.Min(y0 + 1, n - 1);
        float fx = x - x0, fy = y - y0;
        float At(int xx, int yy) => Dfg.Table[2 * (yy * n + xx)] + Dfg.Table[2 * (yy * n + xx) + 1];
        return (1 - fy) * ((1 - fx) * At(x0, y0) + fx * At(x1, y0)) + fy * ((1 - fx) * At(x0, y1) + fx * At(x1, y1));
    }

    [Test]
    public void TheNativeChainMatchesBruteForceAndBeatsTheMipStandIn()
    {
        string hdri = Path.Combine("/usr/share/blender/datafiles/studiolights/world", "sunset.exr");
        if (!File.Exists(hdri)) Assert.Ignore("blender-data is missing");
        using var context = new GlContext();
        using var camera = CameraModel.Create(CameraDescription.FromFov(64, 48, 60));
        using var studio = Studio.Create(new StudioOptions { HdriPath = hdri }, camera);
        using var envImage = studio.TruthEnvironment(EnvH);
        float[] env = envImage.ReadFloats();
        double[] levels = [0.25, 0.5, 0.75, 1.0];
        using var chain = Prefilter.Ggx(EnvH, levels);
        var chainLevels = chain.Apply(envImage);

        using var r = new IblRenderer(context, W, H);
        const double f = 260;
        r.SetCamera(f, f, (W - 1) / 2.0, (H - 1) / 2.0, W, H, 0.01, 10);
        var (R, t) = Scene.LookAt(Eye, Vector3.Zero, Vector3.UnitZ);
        r.SetPose(R, t);
        r.SetEnvironment(env, 2 * EnvH, EnvH);
        r.SetSpecularChain(chainLevels);
        var rows = new List<byte[]>();
        var report = new List<string>();
        foreach (double roughness in new[] { 0.5, 0.35 })
        {
            r.ClearObjects();
            // A metal of F0 = 1: the pixel is the prefiltered radiance times the split-sum (A + B), no diffuse.
            r.AddObject(Mesh.Sphere(Radius, 96, 48), Matrix4x4.Identity,
                        new Material { Mode = MaterialMode.Ggx, Albedo = Vector3.One, Metallic = 1, Roughness = (float)roughness });
            r.UseMipStandIn = false;
            float[] native = r.RenderLinear();
            r.UseMipStandIn = true;
            float[] standIn = r.RenderLinear();
            r.UseMipStandIn = false;

            // The reference at each covered pixel: the analytic sphere's normal and reflection for that pixel's ray.
            var reference = new float[W * H * 4];
            var errNative = new List<double>();
            var errStandIn = new List<double>();
            Vector3 c = CameraCentre(R, t);
            // Rows in parallel (the brute force is W x H x all texels); each row's errors kept apart, then joined.
            var rowErrors = new (List<double> Native, List<double> StandIn)[H];
            Parallel.For(0, H, y =>
            {
                var en = new List<double>();
                var es = new List<double>();
                for (int x = 0; x < W; x++)
                {
                    int i = 4 * (y * W + x);
                    if (native[i + 3] < 0.5f) continue;
                    Vector3 ray = RayInMarker(R, (x - (W - 1) / 2.0) / f, (y - (H - 1) / 2.0) / f);
                    if (!Hit(c, ray, out Vector3 p)) continue;
                    Vector3 n = Vector3.Normalize(p), view = ray;
                    float nv = -Vector3.Dot(n, view);
                    Vector3 refl = view - 2 * Vector3.Dot(view, n) * n;
                    Vector3 expected = BruteForce(env, refl, roughness) * EnvBrdfSum(nv, (float)roughness);
                    (reference[i], reference[i + 1], reference[i + 2], reference[i + 3]) = (expected.X, expected.Y, expected.Z, 1);
                    if (nv < 0.3f) continue; // the rim: the mesh's facets and the analytic sphere part
                    float Luma(float[] a) => 0.2126f * a[i] + 0.7152f * a[i + 1] + 0.0722f * a[i + 2];
                    float le = 0.2126f * expected.X + 0.7152f * expected.Y + 0.0722f * expected.Z;
                    en.Add(Math.Abs(Luma(native) - le) / le);
                    es.Add(Math.Abs(Luma(standIn) - le) / le);
                }
                rowErrors[y] = (en, es);
            });
            foreach (var (en, es) in rowErrors) { errNative.AddRange(en); errStandIn.AddRange(es); }
            errNative.Sort();
            errStandIn.Sort();
            double Median(List<double> e) => e[e.Count / 2];
            double P95(List<double> e) => e[(int)(e.Count * 0.95)];
            string line = $"roughness {roughness}: relative luminance error vs brute force over {errNative.Count} pixels: " +
                          $"native chain median {Median(errNative):P1} p95 {P95(errNative):P1}; mip stand-in median {Median(errStandIn):P1} p95 {P95(errStandIn):P1}";
            report.Add(line);
            TestContext.Out.WriteLine(line);
            Assert.That(errNative.Count, Is.GreaterThan(5000));
            // On a level (0.5) the chain is the same quadrature as the reference, up to its point-sun taps and the
            // level's bilinear lookup: 3 % median. Between levels (0.35) the blend of 0.25 and 0.5 stands for the
            // true lobe: 8 %. Either way far below the stand-in's error.
            Assert.That(Median(errNative), Is.LessThan(roughness == 0.5 ? 0.03 : 0.08));
            Assert.That(Median(errNative), Is.LessThan(Median(errStandIn) / 2), "the native chain is better than the mip stand-in");
            rows.Add(SideBySide(native, standIn, reference, Exposure(reference)));
        }
        string path = Png.Save("glossy_chain.png", rows.SelectMany(b => b).ToArray(), 3 * W, rows.Count * H);
        File.WriteAllLines(Path.ChangeExtension(path, ".txt"), report);
        TestContext.Out.WriteLine($"figure: {path} (rows: roughness 0.5, 0.35; columns: native chain, mip stand-in, brute force)");
    }

    private static float Exposure(float[] reference)
    {
        var l = new List<float>();
        for (int i = 0; i < reference.Length; i += 4) if (reference[i + 3] > 0) l.Add(0.2126f * reference[i] + 0.7152f * reference[i + 1] + 0.0722f * reference[i + 2]);
        l.Sort();
        return 0.5f / l[(int)(l.Count * 0.9)];
    }

    // Three W x H panels, sRGB-encoded at one exposure.
    private static byte[] SideBySide(float[] a, float[] b, float[] c, float exposure)
    {
        var rgb = new byte[3 * W * H * 3];
        float[][] panels = [a, b, c];
        for (int y = 0; y < H; y++)
            for (int p = 0; p < 3; p++)
                for (int x = 0; x < W; x++)
                    for (int ch = 0; ch < 3; ch++)
                    {
                        float v = Math.Clamp(panels[p][4 * (y * W + x) + ch] * exposure, 0, 1);
                        float s = v <= 0.0031308f ? 12.92f * v : 1.055f * MathF.Pow(v, 1 / 2.4f) - 0.055f;
                        rgb[3 * (y * 3 * W + p * W + x) + ch] = (byte)MathF.Round(255 * s);
                    }
        return rgb;
    }

    private static Vector3 CameraCentre(double[] R, double[] t) => new(
        (float)-(R[0] * t[0] + R[3] * t[1] + R[6] * t[2]),
        (float)-(R[1] * t[0] + R[4] * t[1] + R[7] * t[2]),
        (float)-(R[2] * t[0] + R[5] * t[1] + R[8] * t[2]));

    private static Vector3 RayInMarker(double[] R, double xc, double yc) => Vector3.Normalize(new Vector3(
        (float)(R[0] * xc + R[3] * yc + R[6]), (float)(R[1] * xc + R[4] * yc + R[7]), (float)(R[2] * xc + R[5] * yc + R[8])));

    private static bool Hit(Vector3 c, Vector3 d, out Vector3 p)
    {
        float b = Vector3.Dot(c, d), disc = b * b - (c.LengthSquared() - Radius * Radius);
        p = default;
        if (disc < 0) return false;
        p = c + (-b - MathF.Sqrt(disc)) * d;
        return true;
    }
}
