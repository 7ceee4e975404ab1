using System.Numerics;
using ProbeTool.Rendering;
using Raylib_cs;
using static Raylib_cs.Raylib;
using Material = Raylib_cs.Material;

namespace ProbeTool.Raylib.Tests;

/// <summary>
/// The raylib material against numbers that do not come from it: a diffuse sphere's pixels against the SH
/// irradiance evaluated on the CPU at the normal that geometry (ray-sphere intersection) gives each pixel, and the
/// table's shadow where the light's direction, projected through the sphere's centre onto z = 0, puts it.
/// The test is the host: one hidden raylib window (Xvfb), rendering into its own RenderTexture.
/// </summary>
[TestFixture]
public class ProbeMaterialTests
{
    private const int W = 480, H = 360;
    private const double Fx = 420, Fy = 420, Cx = (W - 1) / 2.0, Cy = (H - 1) / 2.0;
    private static readonly Vector3 Centre = new(0, 0, 0.05f);
    private const float Radius = 0.05f;
    private ProbeMaterial material = null!;
    private RenderTexture2D target;
    private Model sphere;
    private Pose pose;

    [OneTimeSetUp]
    public void Setup()
    {
        SetTraceLogLevel(TraceLogLevel.Warning);
        SetConfigFlags(ConfigFlags.HiddenWindow);
        InitWindow(W, H, "ProbeTool.Raylib tests");
        Assert.That((bool)IsWindowReady(), Is.True, "raylib could not open a window (run under xvfb-run)");
        material = new ProbeMaterial { TableHalfExtentM = 1 };
        target = LoadRenderTexture(W, H);
        sphere = LoadModelFromMesh(GenMeshSphere(Radius, 96, 96));
        pose = Pose.LookAt(new Vec3(0, -0.5, 0.3), new Vec3(Centre.X, Centre.Y, Centre.Z), new Vec3(0, 0, 1));
    }

    [OneTimeTearDown]
    public void TearDown()
    {
        UnloadModel(sphere);
        UnloadRenderTexture(target);
        material.Dispose();
        CloseWindow();
    }

    private static long sequence;

    /// <summary>Where the rendered frames are written for a look (the test's work directory).</summary>
    private static string OutputDir => Path.Combine(TestContext.CurrentContext.WorkDirectory, "raylib-frames");

    /// <summary>A probe state of known SH and lights (what the native probe would have measured), grey map, no GGX chain.</summary>
    private static ProbeSnapshot Snapshot(double[] sh, IEnumerable<Light> lights)
    {
        var env = new float[64 * 32 * 3];
        Array.Fill(env, 0.2f);
        var confidence = new float[64 * 32];
        Array.Fill(confidence, 1f);
        long n = Interlocked.Increment(ref sequence);
        return new ProbeSnapshot
        {
            Sequence = n, MapSequence = n, Result = new ProbeResult(), HasMap = true, Environment = env, EnvWidth = 64, EnvHeight = 32,
            Confidence = confidence, ShOrder = 2, Sh = sh, Sh9 = sh, Lights = [.. lights],
        };
    }

    /// <summary>Renders the frame as a host would, returns RGBA rows top to bottom.</summary>
    private Color[] Render(bool drawBackground, ProbeSurface surface, string suffix = "")
    {
        var view = ProbeView.FromPinhole(Fx, Fy, Cx, Cy, W, H, pose);
        var caster = new ProbeCaster(sphere, Raymath.MatrixTranslate(Centre.X, Centre.Y, Centre.Z));
        BeginTextureMode(target);
        ClearBackground(Color.Black);
        material.RenderShadows([caster]);
        if (drawBackground) material.DrawBackground(view);
        material.Begin3D(view);
        material.DrawModel(sphere, caster.Transform, surface);
        ProbeMaterial.End3D();
        EndTextureMode();
        Image image = LoadImageFromTexture(target.Texture);
        ImageFlipVertical(ref image);
        Directory.CreateDirectory(OutputDir);
        ExportImage(image, Path.Combine(OutputDir, $"{TestContext.CurrentContext.Test.Name}{suffix}.png"));
        var pixels = new Color[W * H];
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) pixels[y * W + x] = GetImageColor(image, x, y);
        UnloadImage(image);
        return pixels;
    }

    /// <summary>The pixel (OpenCV convention) where the camera films point p of M.</summary>
    private (int U, int V) Project(Vector3 p)
    {
        var c = pose.Transform(new Vec3(p.X, p.Y, p.Z));
        return ((int)Math.Round(Fx * c.X / c.Z + Cx), (int)Math.Round(Fy * c.Y / c.Z + Cy));
    }

    /// <summary>The sphere's outward normal at the point pixel (u, v)'s centre ray meets it first (geometry only).</summary>
    private Vector3 NormalAtPixel(int u, int v)
    {
        var inverse = pose.Inverse();
        var o = pose.CameraCenter;
        var far = inverse.Transform(new Vec3((u - Cx) / Fx, (v - Cy) / Fy, 1));
        var d = Vector3.Normalize(new Vector3((float)(far.X - o.X), (float)(far.Y - o.Y), (float)(far.Z - o.Z)));
        var oc = new Vector3((float)o.X, (float)o.Y, (float)o.Z) - Centre;
        float b = Vector3.Dot(oc, d), disc = b * b - (oc.LengthSquared() - Radius * Radius);
        Assert.That(disc, Is.GreaterThan(0), $"pixel ({u}, {v}) misses the sphere");
        float t = -b - MathF.Sqrt(disc);
        return Vector3.Normalize(oc + t * d);
    }

    // Ramamoorthi & Hanrahan's irradiance of a grey SH9 (the layout of ProbeSnapshot.Sh9, one channel), written
    // here from the paper so that the renderer's GLSL is not its own reference.
    private static double CpuIrradiance(double[] l, Vector3 n)
    {
        double x = n.X, y = n.Y, z = n.Z;
        double[] basis = [0.282095, 0.488603 * y, 0.488603 * z, 0.488603 * x, 1.092548 * x * y, 1.092548 * y * z,
                          0.315392 * (3 * z * z - 1), 1.092548 * x * z, 0.546274 * (x * x - y * y)];
        double[] band = [Math.PI, 2 * Math.PI / 3, 2 * Math.PI / 3, 2 * Math.PI / 3, Math.PI / 4, Math.PI / 4, Math.PI / 4, Math.PI / 4, Math.PI / 4];
        double e = 0;
        for (int k = 0; k < 9; k++) e += band[k] * l[k] * basis[k];
        return e;
    }

    private static double[] Grey(double[] l) => [.. l.SelectMany(v => new[] { v, v, v })];

    [Test]
    public void DiffuseSphereMatchesTheCpuShIrradianceAtFiveNormals()
    {
        double[] sh = [1.0, 0.1, 0.3, -0.15, 0.05, 0.04, 0.08, -0.03, 0.06]; // an uneven sky, brighter above
        material.Update(Snapshot(Grey(sh), []));
        const float exposure = 2.0f; // linear film: code / 255 = radiance x exposure, radiance = albedo / pi x E
        material.Film = Film.Linear(exposure);
        var pixels = Render(drawBackground: false, ProbeSurface.Diffuse(Vector3.One));

        Vector3 toCamera = Vector3.Normalize(new Vector3(0, -0.5f, 0.3f) - Centre);
        Vector3[] normals =
        [
            toCamera,
            Vector3.Normalize(toCamera + new Vector3(0.6f, 0, 0)),
            Vector3.Normalize(toCamera + new Vector3(-0.6f, 0, 0)),
            Vector3.Normalize(toCamera + new Vector3(0, 0, 0.6f)),
            Vector3.Normalize(toCamera + new Vector3(0.3f, 0.2f, -0.5f)),
        ];
        foreach (var target in normals)
        {
            var (u, v) = Project(Centre + Radius * target);
            Vector3 n = NormalAtPixel(u, v);
            double expected = CpuIrradiance(sh, n) / Math.PI * exposure;
            Color c = pixels[v * W + u];
            double measured = c.G / 255.0;
            TestContext.Out.WriteLine($"n ({n.X:F3}, {n.Y:F3}, {n.Z:F3}) at ({u}, {v}): rendered {measured:F4}, CPU SH {expected:F4} ({measured / expected - 1:P2})");
            Assert.That(expected, Is.InRange(0.15, 0.95), "the film must keep the expected value in range");
            // 3%: the mesh's facets and 8-bit codes (0.4% at these levels) are well inside it.
            Assert.That(measured, Is.EqualTo(expected).Within(3).Percent, $"pixel ({u}, {v}) of normal ({n.X:F3}, {n.Y:F3}, {n.Z:F3})");
            Assert.That((c.R, c.B), Is.EqualTo((c.G, c.G)), "a grey sky on a white sphere stays grey");
        }
    }

    [Test]
    public void TableShadowFallsWhereTheLightPutsIt()
    {
        // Ambient sky of radiance 0.2 plus a light of irradiance 2 (its part of the SH: irradiance x Y_lm(d)).
        var d = Vector3.Normalize(new Vector3(-0.6f, 0.5f, 0.55f));
        const double irradiance = 2.0;
        double[] basis = [0.282095, 0.488603 * d.Y, 0.488603 * d.Z, 0.488603 * d.X, 1.092548 * d.X * d.Y, 1.092548 * d.Y * d.Z,
                          0.315392 * (3 * d.Z * d.Z - 1), 1.092548 * d.X * d.Z, 0.546274 * (d.X * d.X - d.Y * d.Y)];
        double[] sh = [.. basis.Select(y => irradiance * y)];
        sh[0] += 0.2 * 2 * Math.Sqrt(Math.PI);
        var light = new Light(new Vec3(d.X, d.Y, d.Z), Rgb.Gray(irradiance), 0.5);
        material.Update(Snapshot(Grey(sh), [light]));
        material.Film = Film.Srgb(1f);
        byte[] grey = new byte[W * H * 3];
        Array.Fill(grey, (byte)180);
        material.SetCameraFrame(grey, W, H);
        var pixels = Render(drawBackground: true, ProbeSurface.Diffuse(new Vector3(0.8f)));

        // The light's ray through the sphere's centre meets the table here: the middle of the umbra.
        Vector3 shadow = Centre - d * (Centre.Z / d.Z);
        // The same distance from the contact point on the other side: lit table.
        Vector3 lit = new(-shadow.X, -shadow.Y, 0);
        double Linear(Color c) => SrgbToLinear(c.G / 255.0) / SrgbToLinear(180 / 255.0);
        var (su, sv) = Project(shadow);
        var (lu, lv) = Project(lit);
        double inShadow = Linear(pixels[sv * W + su]), inLight = Linear(pixels[lv * W + lu]);
        Vector3 up = Vector3.UnitZ;
        double full = CpuIrradiance(sh, up);
        double expected = (full - irradiance * d.Z) / full; // the light's share of the table's irradiance removed
        TestContext.Out.WriteLine($"umbra at ({su}, {sv}): ratio {inShadow:F3} (expected {expected:F3}); lit side at ({lu}, {lv}): {inLight:F3}");
        Assert.That(inLight, Is.EqualTo(1).Within(0.02), "the table away from the shadow keeps the filmed code");
        // 0.04: the PCF kernel of a 0.5 deg light is all inside the umbra here; 8-bit codes of dark values.
        Assert.That(inShadow, Is.EqualTo(expected).Within(0.04), "the umbra keeps only the ambient share");

        // The darkened table pixels (outside the sphere) are centred near the projected umbra: the shadow is where the light puts it.
        double sumU = 0, sumV = 0, count = 0;
        var (cu, cv) = Project(Centre);
        for (int v = 0; v < H; v++)
            for (int u = 0; u < W; u++)
            {
                if (Math.Abs(u - cu) < 1.05 * Fx * Radius / 0.56 && Math.Abs(v - cv) < 1.05 * Fy * Radius / 0.56) continue; // the sphere's box
                if (Linear(pixels[v * W + u]) < 0.9) { sumU += u; sumV += v; count++; }
            }
        Assert.That(count, Is.GreaterThan(50), "no darkened table pixels");
        double du = sumU / count - su, dv = sumV / count - sv;
        TestContext.Out.WriteLine($"{count} darkened pixels, centroid ({sumU / count:F1}, {sumV / count:F1}), {Math.Sqrt(du * du + dv * dv):F1} px from the umbra's projection");
        // The shadow's centroid (its part outside the sphere's box) is within 15 px of the projected centre: a light
        // mirrored or off by more than ~10 deg puts it elsewhere.
        Assert.That(Math.Sqrt(du * du + dv * dv), Is.LessThan(15));
    }

    // The SH of an ambient sky of radiance 0.2 plus a light of irradiance `irradiance` in direction d (its part: irradiance x Y_lm(d)).
    private static double[] SkyWithLight(Vector3 d, double irradiance)
    {
        double[] basis = [0.282095, 0.488603 * d.Y, 0.488603 * d.Z, 0.488603 * d.X, 1.092548 * d.X * d.Y, 1.092548 * d.Y * d.Z,
                          0.315392 * (3 * d.Z * d.Z - 1), 1.092548 * d.X * d.Z, 0.546274 * (d.X * d.X - d.Y * d.Y)];
        double[] sh = [.. basis.Select(y => irradiance * y)];
        sh[0] += 0.2 * 2 * Math.Sqrt(Math.PI);
        return sh;
    }

    // Centroid of the table pixels outside the sphere's box that are in shadow: `shadowed(u, v)`.
    private (double U, double V, int Count) Centroid(Func<int, int, bool> shadowed)
    {
        double sumU = 0, sumV = 0;
        int count = 0;
        var (cu, cv) = Project(Centre);
        for (int v = 0; v < H; v++)
            for (int u = 0; u < W; u++)
            {
                if (Math.Abs(u - cu) < 1.05 * Fx * Radius / 0.56 && Math.Abs(v - cv) < 1.05 * Fy * Radius / 0.56) continue; // the sphere's box
                if (shadowed(u, v)) { sumU += u; sumV += v; count++; }
            }
        return (sumU / Math.Max(count, 1), sumV / Math.Max(count, 1), count);
    }

    // The rendered shadow: darkened below 0.9 of the filmed code (the umbra and most of the 0.5 deg light's penumbra).
    private (double U, double V, int Count) ShadowCentroid(Color[] pixels) =>
        Centroid((u, v) => SrgbToLinear(pixels[v * W + u].G / 255.0) / SrgbToLinear(180 / 255.0) < 0.9);

    // Ray-traced: the table points pixel (u, v) sees from which the way to the light (toward `lamp`, or along
    // `direction` when lamp is null) meets the sphere: the hard shadow of a point, or of a direction.
    private (double U, double V, int Count) TracedShadowCentroid(Vector3? lamp, Vector3 direction)
    {
        var inverse = pose.Inverse();
        var o = pose.CameraCenter;
        return Centroid((u, v) =>
        {
            var far = inverse.Transform(new Vec3((u - Cx) / Fx, (v - Cy) / Fy, 1));
            double t = o.Z / (o.Z - far.Z);
            if (t <= 0) return false;
            var p = new Vector3((float)(o.X + t * (far.X - o.X)), (float)(o.Y + t * (far.Y - o.Y)), 0);
            Vector3 toLight = lamp is { } l ? l - p : direction;
            float length = lamp is null ? float.MaxValue : toLight.Length();
            Vector3 d = Vector3.Normalize(toLight), oc = p - Centre;
            float b = Vector3.Dot(oc, d), disc = b * b - (oc.LengthSquared() - Radius * Radius);
            if (disc <= 0) return false;
            float hit = -b - MathF.Sqrt(disc);
            return hit > 0 && hit < length;
        });
    }

    [Test]
    public void APointLightShinesFromItsPositionFallingOffAndCastsItsShadowFromThere()
    {
        // Two spheres: a lamp 39 cm from the sphere, its irradiance (1) measured at a ball 60 cm from it, which sees it
        // in direction dBall: the SH hold it from there. The lamp lights the sphere from its own position, by 1/r^2.
        var lamp = new Vector3(0.35f, 0.05f, 0.22f);
        var ball = new Vector3(-0.1f, -0.3f, 0.05f);
        Vector3 dBall = Vector3.Normalize(lamp - ball);
        const double irradiance = 1.0;
        double[] sh = SkyWithLight(dBall, irradiance);
        var directional = new Light(new Vec3(dBall.X, dBall.Y, dBall.Z), Rgb.Gray(irradiance), 0.5);
        var point = directional with
        {
            Model = LightModel.Point, PositionM = new Vec3(lamp.X, lamp.Y, lamp.Z), PositionSigmaM = new Vec3(0.01, 0.01, 0.01),
            ReferenceM = new Vec3(ball.X, ball.Y, ball.Z),
        };
        byte[] grey = new byte[W * H * 3];
        Array.Fill(grey, (byte)180);
        material.SetCameraFrame(grey, W, H);
        const float exposure = 0.6f;
        material.Film = Film.Linear(exposure);
        material.Update(Snapshot(Grey(sh), [point]));
        var lit = Render(drawBackground: false, ProbeSurface.Diffuse(Vector3.One));

        // The CPU reference: the SH irradiance with the light's share as the ball saw it replaced by the lamp's own,
        // (r0 / r)^2 of its irradiance at the cosine toward it (the points face the lamp: no shadow).
        double r0 = Vector3.Distance(lamp, ball);
        Vector3 toCamera = Vector3.Normalize(new Vector3(0, -0.5f, 0.3f) - Centre), toLamp = Vector3.Normalize(lamp - Centre);
        Vector3[] normals =
        [
            Vector3.Normalize(toCamera + toLamp),
            Vector3.Normalize(toCamera + 2 * toLamp),
            Vector3.Normalize(toCamera + toLamp + new Vector3(0, 0, 0.4f)),
            Vector3.Normalize(toCamera + toLamp - new Vector3(0, 0, 0.3f)),
        ];
        foreach (var target in normals)
        {
            var (u, v) = Project(Centre + Radius * target);
            Vector3 n = NormalAtPixel(u, v), p = Centre + Radius * n;
            Vector3 toL = lamp - p;
            double c = Vector3.Dot(n, Vector3.Normalize(toL));
            Assert.That(c, Is.GreaterThan(0.3), "the point faces the lamp");
            double e = CpuIrradiance(sh, n) - irradiance * Math.Max(Vector3.Dot(n, dBall), 0) + irradiance * r0 * r0 / toL.LengthSquared() * c;
            double expected = e / Math.PI * exposure, measured = lit[v * W + u].G / 255.0;
            TestContext.Out.WriteLine($"n ({n.X:F3}, {n.Y:F3}, {n.Z:F3}) at ({u}, {v}), {toL.Length():F3} m from the lamp: rendered {measured:F4}, CPU {expected:F4} ({measured / expected - 1:P2})");
            Assert.That(expected, Is.InRange(0.1, 0.95), "the film must keep the expected value in range");
            // 3% as for the SH alone: the mesh's facets and 8-bit codes.
            Assert.That(measured, Is.EqualTo(expected).Within(3).Percent, $"pixel ({u}, {v})");
        }

        // The table's shadow: from the lamp's position, not along the direction the ball saw, each against its ray trace.
        material.Film = Film.Srgb(1f);
        var pointShadow = ShadowCentroid(Render(drawBackground: true, ProbeSurface.Diffuse(new Vector3(0.8f)), "_point"));
        material.Update(Snapshot(Grey(sh), [directional]));
        var directionalShadow = ShadowCentroid(Render(drawBackground: true, ProbeSurface.Diffuse(new Vector3(0.8f)), "_directional"));
        var pointTraced = TracedShadowCentroid(lamp, Vector3.Zero);
        var directionalTraced = TracedShadowCentroid(null, dBall);
        static double Apart((double U, double V, int Count) a, (double U, double V, int Count) b) => Math.Sqrt(Math.Pow(a.U - b.U, 2) + Math.Pow(a.V - b.V, 2));
        TestContext.Out.WriteLine($"point light: {pointShadow.Count} darkened px ({pointTraced.Count} ray-traced), centroid {Apart(pointShadow, pointTraced):F1} px " +
                                  $"from the ray-traced one; as directional: {directionalShadow.Count} px ({directionalTraced.Count}), " +
                                  $"{Apart(directionalShadow, directionalTraced):F1} px; the two {Apart(pointShadow, directionalShadow):F1} px apart");
        Assert.That(pointShadow.Count, Is.GreaterThan(50));
        Assert.That(directionalShadow.Count, Is.GreaterThan(50));
        // 2 px (measured 0.3 and 0.4 px): the 1024-texel maps' PCF kernel and the penumbra's outer part left out
        // (< 0.9) may shift the centroid a little; the two shadows are ~10 cm (43 px) apart on the table, so either
        // light in the other's place fails by far.
        Assert.That(Apart(pointShadow, pointTraced), Is.LessThan(2));
        Assert.That(Apart(directionalShadow, directionalTraced), Is.LessThan(2));
        Assert.That(Apart(pointShadow, directionalShadow), Is.GreaterThan(30));
    }

    [Test]
    public void AnOlderSnapshotIsNotUploaded()
    {
        var newer = Snapshot(new double[27], []);
        Assert.That(material.Update(newer), Is.True);
        Assert.That(material.Update(newer with { Sequence = newer.Sequence - 1 }), Is.False);
        Assert.That(material.Update((ProbeSnapshot?)null), Is.False);
        Assert.That(material.Current, Is.SameAs(newer));
    }

    [Test]
    public void ABadCameraFrameIsRefusedByName()
    {
        var e = Assert.Throws<ArgumentException>(() => material.SetCameraFrame(new byte[10], W, H));
        Assert.That(e!.Message, Does.Contain("camera frame needs"));
    }

    private static double SrgbToLinear(double c) => c <= 0.04045 ? c / 12.92 : Math.Pow((c + 0.055) / 1.055, 2.4);
}
