using ProbeTool.Rendering.Scenes;

namespace ProbeTool.Rendering.Tests;

/// <summary>ProbeFrame from a folder of studio frames: the frame, its true pose, an unwrapped probe; clear errors.</summary>
[TestFixture]
public class ProbeFrameTests
{
    private static string WriteFrames()
    {
        string dir = Path.Combine(Path.GetTempPath(), $"probetool-probeframe-{Environment.ProcessId}-{Guid.NewGuid():N}");
        using var camera = CameraModel.Create(CameraDescription.FromFov(320, 180, 60));
        using var studio = Studio.Create(new StudioOptions { HdriPath = ProbeFrame.DefaultHdri }, camera);
        studio.WriteSequence(new SequenceOptions { FrameCount = 2, TruthEnvHeight = 16 }, dir);
        return dir;
    }

    [Test]
    public void LoadsTheFrameItsTruePoseAndUnwrapsItsProbe()
    {
        string dir = WriteFrames();
        try
        {
            var f = ProbeFrame.FromFolder(dir, 1, envHeight: 32);
            Assert.That((f.Width, f.Height, f.Background.Length), Is.EqualTo((320, 180, 320 * 180 * 3)));
            Assert.That((f.EnvWidth, f.EnvHeight, f.Confidence!.Length), Is.EqualTo((64, 32, 64 * 32)));
            using var poses = System.Text.Json.JsonDocument.Parse(File.ReadAllText(Path.Combine(dir, "truth", "poses.json")));
            var entry = poses.RootElement.GetProperty("poses").EnumerateArray().Single(p => p.GetProperty("file").GetString() == "frame_00001.jpg");
            double[] t = entry.GetProperty("t_cm_m").EnumerateArray().Select(x => x.GetDouble()).ToArray();
            Assert.That(f.Pose.Translation, Is.EqualTo(t), "the second frame's true pose");
            Assert.That(f.Confidence.Count(c => c > 0), Is.GreaterThan(f.Confidence.Length / 2), "the ball sees most directions");
            Assert.That(f.Sh9[1], Is.GreaterThan(0f), "the unwrapped sky has light (L00 green > 0)");
            Assert.That(f.Lights, Has.Count.EqualTo(1));
            Assert.That(f.Film.Exposure, Is.GreaterThan(0f));
        }
        finally { Directory.Delete(dir, true); }
    }

    [Test]
    public void MissingFilesAndFieldsAreNamed()
    {
        string dir = WriteFrames();
        try
        {
            var e = Assert.Throws<InvalidDataException>(() => ProbeFrame.FromFolder(dir, 5));
            Assert.That(e!.Message, Does.Contain("frames.json").And.Contain("index 5"));
            File.Delete(Path.Combine(dir, "truth", "poses.json"));
            e = Assert.Throws<InvalidDataException>(() => ProbeFrame.FromFolder(dir, 0));
            Assert.That(e!.Message, Does.Contain("poses.json").And.Contain("not found"));
            File.WriteAllText(Path.Combine(dir, "frames.json"), "{\"frames\": [{\"file\": \"frame_00000.png\"}]}");
            e = Assert.Throws<InvalidDataException>(() => ProbeFrame.FromFolder(dir, 0));
            Assert.That(e!.Message, Does.Contain("frames.json").And.Contain("exposure_s"));
        }
        finally { Directory.Delete(dir, true); }
    }
}
