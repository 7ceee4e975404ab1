using System.Text.Json;

namespace ProbeTool.Cli.Tests;

/// <summary>
/// <c>simulate --point-light</c> reads its numbers with the native parser of the studio: URI's point-light option
/// (pt_point_light_parse): a grey lamp of 5 numbers or an RGB one of 7, and the same error text naming the option.
/// </summary>
[TestFixture]
public class PointLightCliTests
{
    private static (int Code, string Error) Simulate(string outDir, params string[] extra)
    {
        var r = CliRun.Invoke(new Commands.SimulateCommand(),
            ["--out", outDir, "--frames", "1", "--width", "160", "--height", "120", "--supersampling", "1", .. extra]);
        return (r.Code, r.Stderr);
    }

    [Test]
    public void GreyAndRgbLampsReachTheTruthAsGiven()
    {
        string outDir = TestRunFolder.Fresh("point-light-cli");
        var (code, error) = Simulate(outDir, "--point-light", "0.24,-0.18,0.31,0.025,23", "--point-light", "-0.2,0.1,0.4,0.02,5,4,3");
        Assert.That(code, Is.EqualTo(0), error);
        using var truth = JsonDocument.Parse(File.ReadAllText(Path.Combine(outDir, "truth", "point_lights.json")));
        var lights = truth.RootElement.GetProperty("point_lights").EnumerateArray().ToList();
        Assert.That(lights, Has.Count.EqualTo(2));
        double[] Numbers(JsonElement e, string name) => e.GetProperty(name).EnumerateArray().Select(v => v.GetDouble()).ToArray();
        Assert.That(Numbers(lights[0], "position_m"), Is.EqualTo(new[] { 0.24, -0.18, 0.31 }));
        Assert.That(lights[0].GetProperty("radius_m").GetDouble(), Is.EqualTo(0.025));
        Assert.That(Numbers(lights[0], "radiance_rgb"), Is.EqualTo(new[] { 23.0, 23.0, 23.0 }));
        Assert.That(Numbers(lights[1], "position_m"), Is.EqualTo(new[] { -0.2, 0.1, 0.4 }));
        Assert.That(Numbers(lights[1], "radiance_rgb"), Is.EqualTo(new[] { 5.0, 4.0, 3.0 }));
    }

    [TestCase("0.2,0.1,0.3", "(3 numbers)")]
    [TestCase("0.2,0.1,0.3,0.01,bright", "('bright' is not a number)")]
    public void BadNumbersAreExitCode2WithTheNativeTextNamingTheOption(string text, string says)
    {
        string outDir = TestRunFolder.Path("point-light-cli-bad");
        var (code, error) = Simulate(outDir, "--point-light", text);
        Assert.That(code, Is.EqualTo(2), error);
        // The studio: URI's message for the same text, but naming --point-light (TwoSpheresCliTests has the URI's).
        Assert.That(error, Does.StartWith($"error: --point-light: \"{text}\" is not X,Y,Z,R,L or X,Y,Z,R,LR,LG,LB (metres, linear radiance) {says}"));
        Assert.That(Directory.Exists(outDir), Is.False, "nothing written");
    }
}
