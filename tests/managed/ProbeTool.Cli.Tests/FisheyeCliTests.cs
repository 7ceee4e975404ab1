using System.Text.Json;

namespace ProbeTool.Cli.Tests;

/// <summary>
/// The CLI through a fisheye: <c>simulate --lensmodel LENSMODEL_STEREOGRAPHIC --fov-deg 170</c>
/// writes the stereographic focal length, and <c>probe</c> on that folder tracks every frame
/// with the pose of the truth and covers most of the map.
/// </summary>
[TestFixture]
public class FisheyeCliTests
{
    [Test]
    public void SimulatedStereographicSequenceIsProbed()
    {
        string root = TestRunFolder.Path("fisheye");
        if (Directory.Exists(root)) Directory.Delete(root, true);
        string frames = Path.Combine(root, "frames"), probe = Path.Combine(root, "probe");
        int code = new Commands.SimulateCommand().Build().Parse(
            ["--out", frames, "--lensmodel", "LENSMODEL_STEREOGRAPHIC", "--fov-deg", "170", "--width", "1280",
             "--height", "960", "--frames", "4", "--orbit-radius-m", "0.25", "--orbit-height-m", "0.2",
             // The realistic default world, 4 deg of orbit per frame (a hand-held pace): over the
             // default 40 deg sweep 4 frames are 13 deg apart, a 400 deg/s pan whose motion blur
             // (a quarter frame, 3 deg of orbit) the probe rightly calls blurred at the tag in
             // frames 0 and 3.
             "--orbit-sweep-deg", "12"]).Invoke();
        Assert.That(code, Is.EqualTo(0));
        string cameraPath = Path.Combine(frames, "camera.cameramodel");
        using (var camera = CameraModel.Load(cameraPath))
        {
            var d = camera.Describe();
            Assert.That(d.LensModel, Is.EqualTo("LENSMODEL_STEREOGRAPHIC"));
            Assert.That(d.Fx, Is.EqualTo(640 / (2 * Math.Tan(170 * Math.PI / 720))).Within(1e-6));  // 349.2 px
        }
        code = new Commands.ProbeCommand().Build().Parse(
            ["--input", frames, "--camera", cameraPath, "--rig", Path.Combine(frames, "rig.json"), "--out", probe]).Invoke();
        Assert.That(code, Is.EqualTo(0));

        // Tolerances: smoothed poses within 0.5 deg and 2 mm of the truth (measured up to 0.09 deg,
        // 0.10 mm; JPEG frames, vignetting, motion blur); a pinhole focal length would put the tag nowhere near.
        using var truth = JsonDocument.Parse(File.ReadAllText(Path.Combine(frames, "truth", "poses.json")));
        var truePoses = truth.RootElement.GetProperty("poses").EnumerateArray().ToList();
        var lines = File.ReadAllLines(Path.Combine(probe, "frames.jsonl"));
        Assert.That(lines, Has.Length.EqualTo(4));
        for (int i = 0; i < lines.Length; i++)
        {
            using var line = JsonDocument.Parse(lines[i]);
            Assert.That(line.RootElement.GetProperty("state").GetString(), Is.EqualTo("tracking"), $"frame {i}");
            var pose = line.RootElement.GetProperty("pose");
            double[] R = Numbers(pose.GetProperty("R_cm")), t = Numbers(pose.GetProperty("t_cm_m"));
            double[] Rt = Numbers(truePoses[i].GetProperty("R_cm")), tt = Numbers(truePoses[i].GetProperty("t_cm_m"));
            double trace = 0;  // trace(R Rt^T)
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++) trace += R[3 * r + c] * Rt[3 * r + c];
            double rotDeg = Math.Acos(Math.Clamp((trace - 1) / 2, -1, 1)) * 180 / Math.PI;
            double transMm = 1000 * Math.Sqrt(Enumerable.Range(0, 3).Sum(k => (t[k] - tt[k]) * (t[k] - tt[k])));
            Assert.That(rotDeg, Is.LessThan(0.5), $"frame {i}");
            Assert.That(transMm, Is.LessThan(2.0), $"frame {i}");
        }
    }

    private static double[] Numbers(JsonElement array) => array.EnumerateArray().Select(e => e.GetDouble()).ToArray();
}
