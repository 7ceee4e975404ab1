using System.Numerics;

namespace ProbeTool.Rendering.Tests;

/// <summary>Render tests on a hidden GLFW window (run under xvfb-run).</summary>
[TestFixture]
public class RendererTests
{
    private GlContext context = null!;

    [OneTimeSetUp]
    public void CreateContext() => context = new GlContext();

    [OneTimeTearDown]
    public void DisposeContext() => context.Dispose();

    private const int W = 160, H = 120;

    /// <summary>A renderer looking at the origin of M from <paramref name="eye"/>, z up in the image.</summary>
    private IblRenderer MakeRenderer(Vector3 eye, int width = W, int height = H, double f = 200)
    {
        var r = new IblRenderer(context, width, height);
        r.SetCamera(f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height, 0.01, 10);
        var up = MathF.Abs(Vector3.Normalize(eye).Z) > 0.99f ? Vector3.UnitY : Vector3.UnitZ;
        var (R, t) = Scene.LookAt(eye, Vector3.Zero, up);
        r.SetPose(R, t);
        return r;
    }

    [Test]
    public void ContextReportsACoreContextOfAtLeast33()
    {
        Assert.That(context.Renderer, Is.Not.Empty);
        var version = context.Version.Split(' ')[0].Split('.').Select(int.Parse).ToArray();
        Assert.That(version[0] * 10 + version[1], Is.GreaterThanOrEqualTo(33), context.Version);
        TestContext.Out.WriteLine($"{context.Renderer} / {context.Version}");
    }

    [Test]
    public void WhiteFurnaceDiffuseMirrorAndCombinedReturnUnitRadiance()
    {
        using var r = MakeRenderer(new Vector3(0.3f, -0.4f, 0.2f));
        r.SetEnvironment(Scene.Environment(32, _ => Vector3.One), 64, 32);
        r.SetIrradianceSH(Scene.ConstantSh());
        var sphere = Mesh.Sphere(0.1f, 48, 24);
        var materials = new[]
        {
            Material.DiffuseOf(Vector3.One),
            Material.MirrorOf(Vector3.One),
            new Material { Mode = MaterialMode.Combined, Albedo = new(0.5f), Reflectance = new(0.5f) },
        };
        foreach (var m in materials)
        {
            r.ClearObjects();
            r.AddObject(sphere, Matrix4x4.Identity, m);
            float[] linear = r.RenderLinear();
            var covered = Scene.Covered(linear, W, H).ToList();
            Assert.That(covered, Has.Count.GreaterThan(2000), $"{m.Mode}: sphere should cover many pixels");
            float worst = covered.Max(p => MathF.Max(MathF.Abs(p.Rgb.X - 1), MathF.Max(MathF.Abs(p.Rgb.Y - 1), MathF.Abs(p.Rgb.Z - 1))));
            Assert.That(worst, Is.LessThan(1e-3f), $"{m.Mode}: furnace radiance off by {worst}");
        }
    }

    [Test]
    public void WhiteFurnaceThroughLinearFilmAtHalfExposureGivesCode127Or128()
    {
        using var r = MakeRenderer(new Vector3(0, -0.5f, 0));
        r.SetEnvironment(Scene.Environment(32, _ => Vector3.One), 64, 32);
        r.SetIrradianceSH(Scene.ConstantSh());
        r.AddObject(Mesh.Sphere(0.1f), Matrix4x4.Identity, Material.DiffuseOf(Vector3.One));
        r.Film = Film.Linear(0.5f);
        float[] linear = r.RenderLinear();
        byte[] rgb = r.RenderRgb();
        Png.Save("furnace_linear_half.png", rgb, W, H);
        int count = 0;
        foreach (var (x, y, _) in Scene.Covered(linear, W, H))
        {
            int i = 3 * (y * W + x);
            for (int c = 0; c < 3; c++)
                Assert.That(rgb[i + c], Is.InRange(127, 128), $"pixel ({x},{y})");
            count++;
        }
        Assert.That(count, Is.GreaterThan(1000));
        Assert.That(rgb[0], Is.EqualTo(0), "no background: uncovered pixels are black");
    }

    // Intrinsics and an oblique pose (camera above and to the side of the tag) for projection tests.
    private const int PW = 640, PH = 480;
    private const double Fx = 821.5, Fy = 790.25, Cx = 342.3, Cy = 217.8;
    private static readonly Vector3[] ProjectionPoints =
        [new(0, 0, 0), new(0.08f, -0.05f, 0.03f), new(-0.1f, 0.12f, 0.0f), new(0.15f, 0.1f, 0.05f)];

    private IblRenderer MakeProjectionRenderer(out double[] R, out double[] t)
    {
        var r = new IblRenderer(context, PW, PH);
        r.SetCamera(Fx, Fy, Cx, Cy, PW, PH, 0.05, 5);
        (R, t) = Scene.LookAt(new Vector3(0.25f, -0.35f, 0.4f), new Vector3(0.02f, 0.01f, 0), Vector3.UnitZ);
        r.SetPose(R, t);
        r.SetIrradianceSH(Scene.ConstantSh());
        r.Film = Film.Linear(1f);
        return r;
    }

    private static (double X, double Y) Centroid(IEnumerable<(int X, int Y)> pixels)
    {
        var list = pixels.ToList();
        return (list.Average(p => p.X), list.Average(p => p.Y));
    }

    [Test]
    public void MarkerPointsProjectLikeOpenCvPinholeAndBackgroundShowsThrough()
    {
        using var r = MakeProjectionRenderer(out double[] R, out double[] t);
        var background = new byte[PW * PH * 3];
        new Random(7).NextBytes(background);
        r.SetBackground(background, PW, PH);
        // No table: with one, the ball would (rightly) darken it a little by the sky it hides.
        r.Ground = new GroundPlane(Enabled: false);

        var ball = Mesh.Sphere(0.003f, 24, 12); // 3.5 to 6 px radius: its image centre is the projected point
        foreach (Vector3 p in ProjectionPoints)
        {
            r.ClearObjects();
            r.AddObject(ball, Matrix4x4.CreateTranslation(p), Material.DiffuseOf(Vector3.One));
            float[] linear = r.RenderLinear();
            var covered = Scene.Covered(linear, PW, PH).ToList();
            Assert.That(covered, Has.Count.GreaterThan(30), $"point {p} should be visible");
            var (mx, my) = Centroid(covered.Select(c => (c.X, c.Y)));

            // OpenCV projectPoints without distortion.
            double xc = R[0] * p.X + R[1] * p.Y + R[2] * p.Z + t[0];
            double yc = R[3] * p.X + R[4] * p.Y + R[5] * p.Z + t[1];
            double zc = R[6] * p.X + R[7] * p.Y + R[8] * p.Z + t[2];
            double u = Fx * xc / zc + Cx, v = Fy * yc / zc + Cy;
            TestContext.Out.WriteLine($"{p}: rendered ({mx:F3}, {my:F3}) pinhole ({u:F3}, {v:F3}) from {covered.Count} px");
            Assert.That(mx, Is.EqualTo(u).Within(0.5), $"u of {p}");
            Assert.That(my, Is.EqualTo(v).Within(0.5), $"v of {p}");

            byte[] rgb = r.RenderRgb();
            for (int i = 0; i < PW * PH; i++)
            {
                bool isCovered = linear[4 * i + 3] > 0.5f;
                for (int c = 0; c < 3; c++)
                    if (isCovered) Assert.That(rgb[3 * i + c], Is.EqualTo(255), "white furnace object at exposure 1 saturates");
                    else if (rgb[3 * i + c] != background[3 * i + c])
                        Assert.Fail($"background changed at pixel ({i % PW},{i / PW}) channel {c}: {rgb[3 * i + c]} vs {background[3 * i + c]}");
            }
            if (p == ProjectionPoints[1]) Png.Save("projection_over_noise.png", rgb, PW, PH);
        }
    }

    [Test]
    public void CoverageMatchesAPinholeRayCastToATenthOfAPixel()
    {
        // A 1 cm ball: its silhouette's centroid is not the projected centre under perspective,
        // so compare against the pixels whose OpenCV pinhole ray (through the pixel centre) hits
        // the exact sphere. A half-pixel slip in the conventions moves the centroid by 0.5 px.
        using var r = MakeProjectionRenderer(out double[] R, out double[] t);
        const double radius = 0.01;
        var ball = Mesh.Sphere((float)radius, 128, 64);
        double[] eye = [0, 0, 0];
        for (int i = 0; i < 3; i++) eye[i] = -(R[i] * t[0] + R[3 + i] * t[1] + R[6 + i] * t[2]);
        foreach (Vector3 p in ProjectionPoints)
        {
            r.ClearObjects();
            r.AddObject(ball, Matrix4x4.CreateTranslation(p), Material.DiffuseOf(Vector3.One));
            var rendered = Scene.Covered(r.RenderLinear(), PW, PH).Select(c => (c.X, c.Y)).ToList();
            var expected = new List<(int X, int Y)>();
            for (int y = 0; y < PH; y++)
                for (int x = 0; x < PW; x++)
                {
                    double dx = (x - Cx) / Fx, dy = (y - Cy) / Fy; // camera ray (dx, dy, 1)
                    double[] d = [R[0] * dx + R[3] * dy + R[6], R[1] * dx + R[4] * dy + R[7], R[2] * dx + R[5] * dy + R[8]];
                    double[] oc = [eye[0] - p.X, eye[1] - p.Y, eye[2] - p.Z];
                    double a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                    double b = oc[0] * d[0] + oc[1] * d[1] + oc[2] * d[2];
                    double c = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - radius * radius;
                    if (b * b - a * c > 0) expected.Add((x, y));
                }
            var (rx, ry) = Centroid(rendered);
            var (ex, ey) = Centroid(expected);
            int mismatched = rendered.Except(expected).Count() + expected.Except(rendered).Count();
            TestContext.Out.WriteLine($"{p}: rendered ({rx:F3}, {ry:F3}) ray cast ({ex:F3}, {ey:F3}), {expected.Count} px, {mismatched} differ");
            Assert.That(rx, Is.EqualTo(ex).Within(0.1), $"u of {p}");
            Assert.That(ry, Is.EqualTo(ey).Within(0.1), $"v of {p}");
            Assert.That(mismatched, Is.LessThan(0.02 * expected.Count), "only rim pixels may differ");
        }
    }

    [Test]
    public void DirectionalShFromAboveLightsTheTopAndMatchesTheClosedForm()
    {
        using var r = MakeRenderer(new Vector3(0, -0.5f, 0));
        r.SetIrradianceSH(Scene.Grey(Scene.Basis(Vector3.UnitZ)));
        r.AddObject(Mesh.Sphere(0.1f, 64, 32), Matrix4x4.Identity, Material.DiffuseOf(Vector3.One));
        float[] linear = r.RenderLinear();
        Png.SaveLinear("sh_from_above.png", linear, W, H, 2.5f);
        var covered = Scene.Covered(linear, W, H).ToList();
        double cyImg = (H - 1) / 2.0;
        double top = covered.Where(p => p.Y < cyImg - 10).Average(p => p.Rgb.X);
        double bottom = covered.Where(p => p.Y > cyImg + 10).Average(p => p.Rgb.X);
        Assert.That(top, Is.GreaterThan(bottom + 0.1), "top must be lit, bottom dark");

        // At the centre the normal is horizontal (toward the camera): E = pi Y00^2 - pi/4 * 2 Y20(+z) * 0.315392.
        double e = Math.PI * 0.282095 * 0.282095 - Math.PI / 4 * 0.630784 * 0.315392;
        int centre = 4 * ((H / 2) * W + W / 2);
        Assert.That(linear[centre], Is.EqualTo(e / Math.PI).Within(2e-3), "centre radiance");
    }

    [Test]
    public void MirrorSeenFromTheSideShowsSkyOnTopAndGroundBelow()
    {
        using var r = MakeRenderer(new Vector3(0, -0.6f, 0));
        r.SetEnvironment(Scene.Environment(64, d => d.Z > 0 ? new Vector3(1, 0, 0) : new Vector3(0, 0, 1)), 128, 64);
        r.AddObject(Mesh.Sphere(0.1f, 64, 32), Matrix4x4.Identity, Material.MirrorOf(Vector3.One));
        float[] linear = r.RenderLinear();
        Png.SaveLinear("mirror_red_sky_blue_ground.png", linear, W, H);
        AssertHalves(linear, vertical: true, "red above (z>0), blue below",
            firstHalf: c => c.X > 2 * c.Z, secondHalf: c => c.Z > 2 * c.X);
    }

    [Test]
    public void MirrorSeenFromTheSideShowsPlusXOnTheRight()
    {
        // Camera at -y looking along +y with z up: image right is +x of M.
        using var r = MakeRenderer(new Vector3(0, -0.6f, 0));
        r.SetEnvironment(Scene.Environment(64, d => d.X > 0 ? new Vector3(1, 0, 0) : new Vector3(0, 1, 0)), 128, 64);
        r.AddObject(Mesh.Sphere(0.1f, 64, 32), Matrix4x4.Identity, Material.MirrorOf(Vector3.One));
        float[] linear = r.RenderLinear();
        Png.SaveLinear("mirror_red_plus_x.png", linear, W, H);
        AssertHalves(linear, vertical: false, "green left (-x), red right (+x)",
            firstHalf: c => c.Y > 2 * c.X, secondHalf: c => c.X > 2 * c.Y);
    }

    /// <summary>
    /// Inside 0.8 of the sphere's image radius, every pixel more than 2 px from the dividing line
    /// must satisfy the predicate of its half (top/bottom or left/right).
    /// </summary>
    private static void AssertHalves(float[] linear, bool vertical, string what,
        Func<Vector3, bool> firstHalf, Func<Vector3, bool> secondHalf)
    {
        var covered = Scene.Covered(linear, W, H).ToList();
        double mx = covered.Average(p => p.X), my = covered.Average(p => p.Y);
        double radius = Math.Sqrt(covered.Count / Math.PI);
        int checkedFirst = 0, checkedSecond = 0;
        foreach (var (x, y, c) in covered)
        {
            double dx = x - mx, dy = y - my;
            if (dx * dx + dy * dy > 0.64 * radius * radius) continue;
            double s = vertical ? dy : dx;
            if (Math.Abs(s) <= 2) continue;
            bool ok = s < 0 ? firstHalf(c) : secondHalf(c);
            if (s < 0) checkedFirst++; else checkedSecond++;
            if (!ok) Assert.Fail($"{what}: pixel ({x},{y}) has {c}");
        }
        Assert.That(checkedFirst, Is.GreaterThan(300));
        Assert.That(checkedSecond, Is.GreaterThan(300));
    }

    [Test]
    public void MirrorReflectsTheAnalyticDirectionAcrossTheSeam([Values(3f, 90f, 180f, 270f)] float cameraAzimuthDeg)
    {
        // env(d) = (d + 1) / 2 is smooth, so filtering barely changes it; the camera at azimuth 0
        // looks at the reflection of +x near the middle of the ball: the u = 0/1 seam (3 degrees off,
        // so the seam does not fall between two 2x2 derivative quads).
        float a = cameraAzimuthDeg * MathF.PI / 180;
        var eye = new Vector3(0.6f * MathF.Cos(a), 0.6f * MathF.Sin(a), 0.15f);
        using var r = MakeRenderer(eye);
        var (R, t) = Scene.LookAt(eye, Vector3.Zero, Vector3.UnitZ);
        r.SetEnvironment(Scene.Environment(128, d => (d + Vector3.One) / 2), 256, 128);
        const float radius = 0.1f;
        r.AddObject(Mesh.Sphere(radius, 128, 64), Matrix4x4.Identity, Material.MirrorOf(Vector3.One));
        float[] linear = r.RenderLinear();
        Png.SaveLinear($"mirror_direction_coded_{cameraAzimuthDeg}.png", linear, W, H);

        double f = 200, pcx = (W - 1) / 2.0, pcy = (H - 1) / 2.0;
        int tested = 0;
        float worst = 0;
        (int, int) worstAt = default;
        foreach (var (x, y, c) in Scene.Covered(linear, W, H))
        {
            // Back-project the pixel centre into M: ray from the eye along R^T K^-1 (x, y, 1).
            double dx = (x - pcx) / f, dy = (y - pcy) / f;
            var dir = Vector3.Normalize(new Vector3(
                (float)(R[0] * dx + R[3] * dy + R[6]), (float)(R[1] * dx + R[4] * dy + R[7]), (float)(R[2] * dx + R[5] * dy + R[8])));
            float b = Vector3.Dot(eye, dir), disc = b * b - (eye.LengthSquared() - radius * radius);
            if (disc <= 0) continue;
            Vector3 hit = eye + dir * (-b - MathF.Sqrt(disc));
            Vector3 n = hit / radius;
            if (Vector3.Dot(n, -dir) < 0.5f) continue; // grazing rim: large footprint, heavy filtering
            Vector3 expected = (Vector3.Reflect(dir, n) + Vector3.One) / 2;
            float error = (c - expected).Length();
            if (error > worst) { worst = error; worstAt = (x, y); }
            tested++;
        }
        Assert.That(tested, Is.GreaterThan(1000));
        Assert.That(worst, Is.LessThan(0.03f), $"reflected direction error, worst at pixel {worstAt}");
    }

    [Test]
    public void DecalTopRowLandsOnTheNorthPoleSideAndIsLinearised()
    {
        using var r = MakeRenderer(new Vector3(0, -0.5f, 0));
        r.SetIrradianceSH(Scene.ConstantSh());
        // 8x8 decal: top half red, bottom half sRGB code 188 grey (linear ~0.5). Rows within
        // 12 px of the equator are skipped: bilinear filtering blends the two halves there.
        var decal = new byte[8 * 8 * 3];
        for (int y = 0; y < 8; y++)
            for (int x = 0; x < 8; x++)
            {
                int i = 3 * (8 * y + x);
                (decal[i], decal[i + 1], decal[i + 2]) = y < 4 ? ((byte)255, (byte)0, (byte)0) : ((byte)188, (byte)188, (byte)188);
            }
        var material = new Material { Mode = MaterialMode.Diffuse, Albedo = Vector3.One, Decal = new Decal(decal, 8, 8) };
        r.AddObject(Mesh.Sphere(0.1f, 64, 32), Matrix4x4.Identity, material);
        float[] linear = r.RenderLinear();
        Png.SaveLinear("decal.png", linear, W, H);
        double cyImg = (H - 1) / 2.0;
        var covered = Scene.Covered(linear, W, H).ToList();
        var upper = covered.Where(p => p.Y < cyImg - 12 && p.Y > cyImg - 25 && Math.Abs(p.X - W / 2) < 10).ToList();
        var lower = covered.Where(p => p.Y > cyImg + 12 && p.Y < cyImg + 25 && Math.Abs(p.X - W / 2) < 10).ToList();
        Assert.That(upper, Is.Not.Empty);
        Assert.That(lower, Is.Not.Empty);
        Assert.That(upper.All(p => p.Rgb.X > 0.99f && p.Rgb.Y < 0.01f), "north side red");
        double grey = Math.Pow((188 / 255.0 + 0.055) / 1.055, 2.4);
        Assert.That(lower.Max(p => Math.Abs(p.Rgb.Y - grey)), Is.LessThan(2e-3), "south side linearised grey");
    }

    [Test]
    public void SrgbAndGammaFilmsEncodeTheLinearValue()
    {
        using var r = MakeRenderer(new Vector3(0, -0.5f, 0));
        r.SetIrradianceSH(Scene.ConstantSh(0.2f)); // radiance 0.2 everywhere on a white diffuse ball
        r.AddObject(Mesh.Sphere(0.1f), Matrix4x4.Identity, Material.DiffuseOf(Vector3.One));
        int centre = 3 * ((H / 2) * W + W / 2);
        r.Film = Film.Srgb(1f);
        double srgb = 1.055 * Math.Pow(0.2, 1 / 2.4) - 0.055;
        Assert.That(r.RenderRgb()[centre], Is.EqualTo(255 * srgb).Within(1.0));
        r.Film = Film.PowerLaw(2f, 2.2f);
        Assert.That(r.RenderRgb()[centre], Is.EqualTo(255 * Math.Pow(0.4, 1 / 2.2)).Within(1.0));
        r.Film = Film.Linear(10f);
        Assert.That(r.RenderRgb()[centre], Is.EqualTo(255), "clipped at 1");
    }

    [Test]
    public void DepthTestKeepsTheNearerObject()
    {
        using var r = MakeRenderer(new Vector3(0, -0.6f, 0));
        r.SetIrradianceSH(Scene.ConstantSh());
        r.Film = Film.Linear(1f);
        var sphere = Mesh.Sphere(0.05f);
        // Far red ball first, then a near blue one in front of it (nearer to the camera at -y).
        r.AddObject(sphere, Matrix4x4.CreateTranslation(0, 0.1f, 0), Material.DiffuseOf(new Vector3(1, 0, 0)));
        r.AddObject(sphere, Matrix4x4.CreateTranslation(0, -0.1f, 0), Material.DiffuseOf(new Vector3(0, 0, 1)));
        byte[] rgb = r.RenderRgb();
        int centre = 3 * ((H / 2) * W + W / 2);
        Assert.That((rgb[centre], rgb[centre + 2]), Is.EqualTo(((byte)0, (byte)255)));
        r.ClearObjects();
        r.AddObject(sphere, Matrix4x4.CreateTranslation(0, -0.1f, 0), Material.DiffuseOf(new Vector3(0, 0, 1)));
        r.AddObject(sphere, Matrix4x4.CreateTranslation(0, 0.1f, 0), Material.DiffuseOf(new Vector3(1, 0, 0)));
        rgb = r.RenderRgb();
        Assert.That((rgb[centre], rgb[centre + 2]), Is.EqualTo(((byte)0, (byte)255)), "order must not matter");
    }

    [Test]
    public void ShowcaseSceneRendersWithoutErrors()
    {
        const int w = 480, h = 320;
        using var r = new IblRenderer(context, w, h);
        r.SetCamera(420, 420, (w - 1) / 2.0, (h - 1) / 2.0, w, h, 0.05, 10);
        var (R, t) = Scene.LookAt(new Vector3(0.0f, -0.55f, 0.3f), new Vector3(0, 0, 0.05f), Vector3.UnitZ);
        r.SetPose(R, t);
        // Blue sky, warm sun toward +x+z, brown ground.
        var sun = Vector3.Normalize(new Vector3(1, 0.3f, 1));
        Vector3 Env(Vector3 d) => d.Z > 0
            ? Vector3.Lerp(new(0.9f, 0.9f, 1.0f), new(0.2f, 0.4f, 0.9f), d.Z) + (Vector3.Dot(d, sun) > 0.99f ? new Vector3(40, 36, 30) : Vector3.Zero)
            : new Vector3(0.25f, 0.18f, 0.1f);
        const int eh = 128;
        float[] env = Scene.Environment(eh, Env);
        r.SetEnvironment(env, 2 * eh, eh);
        r.SetIrradianceSH(ProjectSh(env, 2 * eh, eh));
        var background = new byte[w * h * 3];
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
            {
                bool check = ((x / 40) + (y / 40)) % 2 == 0;
                byte g = (byte)(check ? 170 : 90);
                (background[3 * (y * w + x)], background[3 * (y * w + x) + 1], background[3 * (y * w + x) + 2]) = (g, g, (byte)(g - 20));
            }
        r.SetBackground(background, w, h);
        r.AddObject(Mesh.Sphere(0.06f), Matrix4x4.CreateTranslation(-0.1f, 0, 0.06f), Material.MirrorOf(new Vector3(0.9f)));
        r.AddObject(Mesh.Sphere(0.05f), Matrix4x4.CreateTranslation(0.1f, 0.05f, 0.05f), Material.DiffuseOf(new Vector3(0.8f, 0.3f, 0.2f)));
        r.AddObject(Mesh.Torus(0.06f, 0.02f), Matrix4x4.CreateRotationX(1.2f) * Matrix4x4.CreateTranslation(0.02f, -0.12f, 0.08f),
            new Material { Mode = MaterialMode.Combined, Albedo = new(0.1f, 0.5f, 0.1f), Reflectance = new(0.3f) });
        r.Film = Film.Srgb(0.8f);
        byte[] rgb = r.RenderRgb();
        string path = Png.Save("showcase.png", rgb, w, h);
        TestContext.Out.WriteLine(path);
        Assert.That(rgb.Distinct().Count(), Is.GreaterThan(50));
    }

    /// <summary>Projects an equirect map onto SH9 (solid-angle weighted), RGB interleaved.</summary>
    private static float[] ProjectSh(float[] env, int width, int height)
    {
        var sh = new double[27];
        for (int v = 0; v < height; v++)
        {
            double theta = Math.PI * (v + 0.5) / height;
            double dOmega = (2 * Math.PI / width) * (Math.PI / height) * Math.Sin(theta);
            for (int u = 0; u < width; u++)
            {
                float[] y = Scene.Basis(Scene.Direction(u, v, width, height));
                int i = 3 * (v * width + u);
                for (int k = 0; k < 9; k++)
                    for (int c = 0; c < 3; c++) sh[3 * k + c] += env[i + c] * y[k] * dOmega;
            }
        }
        return sh.Select(x => (float)x).ToArray();
    }

    [Test]
    public void BadInputsAreRejected()
    {
        using var r = new IblRenderer(context, 8, 8);
        Assert.Throws<ArgumentException>(() => r.SetEnvironment(new float[3 * 30], 10, 3));
        Assert.Throws<ArgumentException>(() => r.SetIrradianceSH(new float[9]));
        Assert.Throws<ArgumentException>(() => r.SetBackground(new byte[10], 8, 8));
        Assert.Throws<ArgumentOutOfRangeException>(() => r.SetCamera(100, 100, 4, 4, 8, 8, 1, 0.5));
    }
}
