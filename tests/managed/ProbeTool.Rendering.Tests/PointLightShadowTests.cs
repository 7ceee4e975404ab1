using System.Numerics;

namespace ProbeTool.Rendering.Tests;

/// <summary>
/// Two spheres give a light a position (<see cref="LightModel.Point"/>): its shadow is cast from there,
/// not along the direction the probe's first ball saw it in. A 5 cm ball 15 cm above the table, a lamp
/// 40 cm from it; the table's shadow ratio seen from straight above.
/// </summary>
[TestFixture]
public class PointLightShadowTests
{
    private GlContext context = null!;

    [OneTimeSetUp]
    public void CreateContext() => context = new GlContext();

    [OneTimeTearDown]
    public void DisposeContext() => context.Dispose();

    private const int Size = 400;
    private const double Focal = 500;
    private static readonly Vector3 Eye = new(0, -0.05f, 1.0f);
    private static readonly Vector3 Caster = new(0, 0, 0.15f);
    private const float CasterRadius = 0.05f;
    private static readonly Vector3 Lamp = new(0.25f, 0.1f, 0.45f);
    // The direction a ball at (0.3, -0.2, 0.05) sees the lamp in: its shadow as a directional light falls elsewhere.
    private static readonly Vector3 SeenFromBall = Vector3.Normalize(Lamp - new Vector3(0.3f, -0.2f, 0.05f));

    private float[] GroundRatio(Light light, params Vector3[] casters)
    {
        using var r = new IblRenderer(context, Size, Size);
        Vector3 z = -Vector3.UnitZ, x = Vector3.Normalize(Vector3.Cross(z, Vector3.UnitY)), y = Vector3.Cross(z, x);
        r.SetCamera(Focal, Focal, (Size - 1) / 2.0, (Size - 1) / 2.0, Size, Size, 0.01, 10);
        r.SetPose([x.X, x.Y, x.Z, y.X, y.Y, y.Z, z.X, z.Y, z.Z], [-Vector3.Dot(x, Eye), -Vector3.Dot(y, Eye), -Vector3.Dot(z, Eye)]);
        // E(up): the light's cos alone, as the probe measured it (along its direction): the renderer moves that share
        // to the light's position, so an SH without it would take from the table more light than it held.
        float up = (float)(light.Direction.Z / Math.Sqrt(light.Direction.X * light.Direction.X + light.Direction.Y * light.Direction.Y +
                                                         light.Direction.Z * light.Direction.Z));
        var sh = new float[27];
        sh[0] = sh[1] = sh[2] = up / MathF.PI * 2 * MathF.Sqrt(MathF.PI);
        r.SetIrradianceSH(sh);
        r.SetLights([light]);
        r.Shadows = new ShadowSettings(ShadowMethod.Pcf, 1, 2048);
        r.Ground = new GroundPlane(1f, true, SkyOcclusion: false);
        foreach (var caster in casters.Length > 0 ? casters : [Caster])
            r.AddObject(Mesh.Sphere(CasterRadius, 96, 48), Matrix4x4.CreateTranslation(caster), Material.DiffuseOf(new(0.5f)));
        return r.RenderGroundRatio();
    }

    // The table point (z = 0) that pixel (u, v) of the top-down camera sees.
    private static Vector2 TableAt(int u, int v)
    {
        double xc = (u - (Size - 1) / 2.0) / Focal, yc = (v - (Size - 1) / 2.0) / Focal;
        // Camera x = M +x, camera y = M -y (image up = +y), looking down from Eye.
        return new Vector2((float)(Eye.X + xc * Eye.Z), (float)(Eye.Y - yc * Eye.Z));
    }

    // Centroid on the table of the pixels darker than half the light (the umbra and half the penumbra).
    private static Vector2 ShadowCentroid(float[] ratio, out int pixels, Func<Vector2, bool>? where = null)
    {
        Vector2 sum = Vector2.Zero;
        pixels = 0;
        for (int v = 0; v < Size; v++)
            for (int u = 0; u < Size; u++)
                if (ratio[v * Size + u] is >= 0 and < 0.5f && (where?.Invoke(TableAt(u, v)) ?? true)) { sum += TableAt(u, v); pixels++; }
        return pixels > 0 ? sum / pixels : new Vector2(float.NaN);
    }

    // Ray-traced: the centroid of the table points (1 mm grid) from which the segment to the lamp meets the
    // ball (the hard shadow of a point; the 2-degree light's penumbra is symmetric about its edge to first order).
    private static Vector2 ReferenceCentroid(out double areaM2) => ReferenceCentroid(Lamp, Caster, out areaM2);

    private static Vector2 ReferenceCentroid(Vector3 lamp, Vector3 caster, out double areaM2)
    {
        Vector2 sum = Vector2.Zero;
        int n = 0;
        const float step = 0.001f;
        for (float x = -0.45f; x < 0.45f; x += step)
            for (float y = -0.3f; y < 0.2f; y += step)
            {
                Vector3 p = new(x, y, 0), toLamp = lamp - p;
                float length = toLamp.Length();
                Vector3 d = toLamp / length, oc = p - caster;
                float b = Vector3.Dot(oc, d), c = oc.LengthSquared() - CasterRadius * CasterRadius, disc = b * b - c;
                if (disc <= 0) continue;
                float t = -b - MathF.Sqrt(disc);
                if (t > 0 && t < length) { sum += new Vector2(x, y); n++; }
            }
        areaM2 = n * step * step;
        return sum / n;
    }

    private static Vector2 Where(Vector3 origin, Vector3 through)
    {
        float t = origin.Z / (origin.Z - through.Z);
        Vector3 p = origin + (through - origin) * t;
        return new Vector2(p.X, p.Y);
    }

    [Test]
    public void APointLightsShadowFallsWhereItsRayThroughTheBallMeetsTheTable()
    {
        var direction = new Vec3(SeenFromBall.X, SeenFromBall.Y, SeenFromBall.Z);
        var directional = new Light(direction, Rgb.Gray(1), 2);
        var point = directional with
        {
            Model = LightModel.Point,
            PositionM = new Vec3(Lamp.X, Lamp.Y, Lamp.Z),
            PositionSigmaM = new Vec3(0.01, 0.01, 0.01),
        };
        // The shadow's expected centres: from the lamp's position through the ball's centre; along the direction.
        Vector2 fromPoint = Where(Lamp, Caster);
        Vector2 alongDirection = Where(Caster + SeenFromBall, Caster);
        Vector2 pointCentroid = ShadowCentroid(GroundRatio(point), out int pointPixels);
        Vector2 reference = ReferenceCentroid(out double referenceArea);
        Vector2 directionalCentroid = ShadowCentroid(GroundRatio(directional), out int directionalPixels);
        double pointError = Vector2.Distance(pointCentroid, reference), directionalError = Vector2.Distance(directionalCentroid, alongDirection);
        double pixelArea = Math.Pow(Eye.Z / Focal, 2);
        TestContext.Out.WriteLine($"point light: shadow centroid {pointError * 1000:F1} mm from the ray-traced one " +
            $"({Vector2.Distance(reference, fromPoint) * 1000:F1} mm beyond the lamp's ray through the centre), area " +
            $"{pointPixels * pixelArea * 1e4:F1} cm2 vs {referenceArea * 1e4:F1} cm2; " +
            $"as directional {directionalError * 1000:F1} mm from its ray ({directionalPixels} px); the two shadows " +
            $"{Vector2.Distance(pointCentroid, directionalCentroid) * 1000:F0} mm apart");
        Assert.That(pointPixels, Is.GreaterThan(200));
        Assert.That(directionalPixels, Is.GreaterThan(200));
        // A point light's shadow of a sphere is an ellipse whose centroid lies beyond the ray through the
        // centre (11.6 mm here); against the ray-traced centroid: within 3 mm (2 shadow-map texels of the
        // PCF kernel at this distance), its area within 5 %. The directional shadow against its own ray
        // within 3 mm too; the two shadows are 16 cm apart.
        Assert.That(pointError, Is.LessThan(0.003));
        Assert.That(pointPixels * pixelArea, Is.EqualTo(referenceArea).Within(5).Percent);
        Assert.That(directionalError, Is.LessThan(0.003));
        Assert.That(Vector2.Distance(pointCentroid, directionalCentroid), Is.GreaterThan(0.1));
    }
    // The issue's desk lamp: 40 cm above the middle of the table, two 5 cm balls 15 cm up on its left and right. From
    // the lamp's position their shadows fall away from it on both sides (outward, each within 5 mm of its ray-traced
    // centroid); the same light as directional (the direction the first ball of a rig at (0.12, -0.1, 0.05) sees it
    // in) puts both shadows on the same side of their balls (the left one's on the wrong side).
    [Test]
    public void ADeskLampsShadowsFallAwayFromItOnTheLeftAndTheRightOfTheTable()
    {
        Vector3 lamp = new(0, 0, 0.40f), left = new(-0.15f, 0, 0.15f), right = new(0.15f, 0, 0.15f);
        Vector3 seen = Vector3.Normalize(lamp - new Vector3(0.12f, -0.1f, 0.05f));
        var directional = new Light(new Vec3(seen.X, seen.Y, seen.Z), Rgb.Gray(1), 2);
        var point = directional with { Model = LightModel.Point, PositionM = new Vec3(lamp.X, lamp.Y, lamp.Z), PositionSigmaM = new Vec3(0.01, 0.01, 0.01) };
        float[] pointRatio = GroundRatio(point, left, right), directionalRatio = GroundRatio(directional, left, right);
        foreach (var (caster, side) in new[] { (left, -1), (right, 1) })
        {
            // Each ball's shadows within 12 cm of where they fall.
            Vector2 reference = ReferenceCentroid(lamp, caster, out _), directionalFoot = Where(caster + seen, caster);
            bool NearThePoint(Vector2 p) => Math.Sign(p.X) == side && Vector2.Distance(p, reference) < 0.12f;
            bool NearTheDirectional(Vector2 p) => Math.Sign(p.X) == side && Vector2.Distance(p, directionalFoot) < 0.12f;
            Vector2 shadow = ShadowCentroid(pointRatio, out int pixels, NearThePoint), along = ShadowCentroid(directionalRatio, out int alongPixels, NearTheDirectional);
            TestContext.Out.WriteLine($"{(side < 0 ? "left" : "right")} ball: point light's shadow {(shadow.X - caster.X) * 100:F1} cm along x from the " +
                                      $"ball's foot ({Vector2.Distance(shadow, reference) * 1000:F1} mm from the ray-traced one, {pixels} px), " +
                                      $"as directional {(along.X - caster.X) * 100:F1} cm ({alongPixels} px)");
            Assert.That(pixels, Is.GreaterThan(200));
            Assert.That(alongPixels, Is.GreaterThan(200));
            // Within 2 mm of the ray-traced centroid (about a PCF kernel here; measured 0.6 mm left, 0.3 mm right).
            Assert.That(Vector2.Distance(shadow, reference), Is.LessThan(0.002));
            // Away from the lamp: the ray from (0, 0, 0.40) through a ball 15 cm off the middle meets the table 24 cm off.
            Assert.That(side * (shadow.X - caster.X), Is.GreaterThan(0.05));
            // Directional: the same offset for both balls, 5 cm toward +x (the lamp is toward -x from the rig's first ball).
            Assert.That(along.X - caster.X, Is.GreaterThan(0.02));
        }
        // The rest of the table is lit: every pixel more than 12 cm from both ray-traced shadows reads 1 (within 1 %;
        // the penumbra of the 2-degree lamp is ~1 cm wide, the shadows ~16 cm long), the corners of the view too.
        Vector2 leftShadow = ReferenceCentroid(lamp, left, out _), rightShadow = ReferenceCentroid(lamp, right, out _);
        float darkest = 1;
        int far = 0;
        for (int v = 0; v < Size; v++)
            for (int u = 0; u < Size; u++)
            {
                Vector2 p = TableAt(u, v);
                if (Vector2.Distance(p, leftShadow) < 0.12f || Vector2.Distance(p, rightShadow) < 0.12f || pointRatio[v * Size + u] < 0) continue;
                darkest = Math.Min(darkest, pointRatio[v * Size + u]);
                far++;
            }
        TestContext.Out.WriteLine($"the table away from the shadows: {far} px, the darkest {darkest:F4}");
        Assert.That(far, Is.GreaterThan(Size * Size / 2));
        Assert.That(darkest, Is.GreaterThan(0.99f));
    }
}
