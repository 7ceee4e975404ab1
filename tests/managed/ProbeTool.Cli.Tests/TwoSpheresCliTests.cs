using System.Text.Json;

namespace ProbeTool.Cli.Tests;

/// <summary>
/// A two-ball rig live through the CLI: <c>probe --input 'studio:HDRI?point-light=...' --rig RIG_WITH_SECOND_SPHERE</c>
/// (samples/two_spheres/run_live.sh), the studio filming both balls and the lamp as the probe reads them.
/// </summary>
[TestFixture]
public class TwoSpheresCliTests
{
    private static readonly Vec3 Lamp = new(0.24, -0.18, 0.31);

    // The sample's rig (two chrome balls 24 cm apart) and a 1280x720 pinhole of 60 deg in a fresh folder.
    private static (string Root, string Camera, string Rig) Setup(string name)
    {
        string root = TestRunFolder.Path(name);
        if (Directory.Exists(root)) Directory.Delete(root, true);
        Directory.CreateDirectory(root);
        string camera = Path.Combine(root, "camera.cameramodel"), rig = Path.Combine(root, "rig.json");
        using (var model = CameraModel.Create(CameraDescription.FromFov(1280, 720, 60)))
            model.Save(camera);
        var twoBalls = new Rig() with
        {
            SphereCenterM = new Vec3(0.12, 0, 0.05),
            SecondSphere = new SecondSphere(new Vec3(-0.12, 0, 0.05), 0.03, Rgb.Gray(0.8)),
        };
        twoBalls.Save(rig);
        return (root, camera, rig);
    }

    private static (int Code, string Error) Probe(params string[] args)
    {
        var r = CliRun.Invoke(new Commands.ProbeCommand(), args);
        return (r.Code, r.Stderr);
    }

    [Test]
    public void ProbeOnTheStudiosLiveSourcePositionsTheLamp()
    {
        var (root, camera, rig) = Setup("two-spheres-live");
        string outDir = Path.Combine(root, "probe");
        var (code, error) = Probe("--input", $"studio:sunset?point-light={Lamp.X},{Lamp.Y},{Lamp.Z},0.025,23", "--camera", camera, "--rig", rig,
                                  "--exposure-cycle", "0.01,0.04", "--max-frames", "12", "--out", outDir);
        Assert.That(code, Is.EqualTo(0), error);
        using var lighting = JsonDocument.Parse(File.ReadAllText(Path.Combine(outDir, "lighting.json")));
        var lights = lighting.RootElement.GetProperty("lights").EnumerateArray().ToList();
        var point = lights.Where(l => l.TryGetProperty("model", out var m) && m.GetString() == "point").ToList();
        Assert.That(point, Is.Not.Empty, "the lamp 40 cm from the balls is positioned");
        static Vec3 V(JsonElement e) => new(e[0].GetDouble(), e[1].GetDouble(), e[2].GetDouble());
        double error0 = point.Min(l => (V(l.GetProperty("position_m")) - Lamp).Length);
        TestContext.Out.WriteLine($"lamp {error0 * 100:F1} cm off");
        // As the managed LightProbe test on the same source (measured 1.2 cm here at 1280x720): within 4 cm.
        Assert.That(error0, Is.LessThan(0.04));
        Assert.That(lights.Any(l => l.TryGetProperty("model", out var m) && m.GetString() == "directional"), "the sun stays directional");
    }

    [TestCase("?point-light=0.2,0.1,0.3", "point-light: \"0.2,0.1,0.3\" is not X,Y,Z,R,L")]
    [TestCase("?lamp=1", "option \"lamp=1\" is not point-light=")]
    [TestCase("?point-light=-0.12,0,0.05,0.01,5", "must not overlap a ball")]
    public void BadStudioOptionsAreUserErrors(string query, string message)
    {
        var (root, camera, rig) = Setup("two-spheres-live-bad");
        var (code, error) = Probe("--input", "studio:sunset" + query, "--camera", camera, "--rig", rig, "--out", Path.Combine(root, "probe"));
        Assert.That(code, Is.EqualTo(2));
        Assert.That(error, Does.Contain(message).And.Contain("--input"));
    }
}
