using System.Text.Json;

namespace ProbeTool.Cli.Tests;

/// <summary>
/// <c>probetool ball</c> on a simulated bracket: a glob of PNGs with <c>--exposure-s</c>, a
/// camera model for the perspective unwrap, every output in DIR; and the refusals exit 2 naming
/// the option or the file.
/// </summary>
[TestFixture]
public class BallCliTests
{
    [Test]
    public void SimulatedBracketGivesEveryOutput()
    {
        string root = TestRunFolder.Path("ball");
        if (Directory.Exists(root)) Directory.Delete(root, true);
        string frames = Path.Combine(root, "frames"), outDir = Path.Combine(root, "out");
        int code = new Commands.SimulateCommand().Build().Parse(
            ["--ideal", "--out", frames, "--width", "960", "--height", "540", "--frames", "3", "--orbit-radius-m", "0.3",
             "--orbit-sweep-deg", "0", "--exposure-s", "0.002,0.008,0.032", "--supersampling", "1"]).Invoke();
        Assert.That(code, Is.EqualTo(0));
        var ball = CliRun.Invoke(new Commands.BallCommand(),
            "--images", Path.Combine(frames, "frame_*.*"), "--out", outDir, "--exposure-s", "0.002,0.008,0.032",
            "--camera", Path.Combine(frames, "camera.cameramodel"), "--env-height", "64", "--rotate-deg", "30");
        Assert.That(ball.Code, Is.EqualTo(0), ball.Stdout + ball.Stderr);
        // A summary line per image, and the blind spot said (one set: left empty).
        string summary = ball.Stdout;
        for (int k = 0; k < 3; ++k)
            Assert.That(summary, Does.Contain($"frame_{k:D5}."), summary);
        Assert.That(summary, Does.Contain("blind spot empty (zero confidence)").And.Contain("mapping:     perspective"), summary);
        foreach (string f in new[] { "env.exr", "env.hdr", "angular.exr", "confidence.exr", "lighting.json", "ball.json", "preview.png",
                                     "overlay_frame_00000.png" })
            Assert.That(File.Exists(Path.Combine(outDir, f)), f);
        using var doc = JsonDocument.Parse(File.ReadAllText(Path.Combine(outDir, "ball.json")));
        Assert.That(doc.RootElement.GetProperty("mapping").GetString(), Is.EqualTo("perspective"));
        var images = doc.RootElement.GetProperty("images");
        Assert.That(images.GetArrayLength(), Is.EqualTo(3));
        // The two brighter exposures show the rim; the darkest of the sunset (0.002 s) is nearly
        // black: it is either fitted or left out with its reason.
        Assert.That(images[1].GetProperty("used").GetBoolean() && images[2].GetProperty("used").GetBoolean());
        Assert.That(images[0].GetProperty("used").GetBoolean() || images[0].GetProperty("why").GetString()!.Length > 0);
        Assert.That(images[2].GetProperty("exposure_s").GetDouble(), Is.EqualTo(0.032));
    }

    [TestCase("--ball", "1,2", "--ball \"1,2\": needs CX,CY,R")]
    [TestCase("--up", "0,0", "--up \"0,0\": needs X,Y,Z")]
    [TestCase("--exposure-s", "x", "--exposure-s \"x\"")]
    public void BadOptionsAreUserErrors(string option, string value, string message)
    {
        string root = TestRunFolder.Path("ball-bad");
        Directory.CreateDirectory(root);
        string image = Path.Combine(root, "any.png");
        File.WriteAllBytes(image, [0]);
        var r = CliRun.Invoke(new Commands.BallCommand(), "--images", image, "--out", Path.Combine(root, "out"), option, value);
        Assert.That(r.Code, Is.EqualTo(2));
        Assert.That(r.Stderr, Does.Contain(message));
    }
}
