using System.Text.Json;

namespace ProbeTool.Tests;

/// <summary>
/// The map's own change signal through the C# API (<c>pt_probe_result.map_change</c>, <c>map_changing</c>): a lamp
/// switched off is flagged, and each frame's values are those frames.jsonl writes for it (the accuracy of the test
/// itself: pt_probe_tests MapChange.*).
/// </summary>
public class MapChangeTests
{
    [Test]
    public void ALampSwitchedOffSetsMapChangingAsFramesJsonlSaysIt()
    {
        // As pt_probe_tests MapChange.ALampSwitchedOff...: the realistic sunset studio, 1280x720 at one ray a pixel, the
        // slow orbit (1 deg a frame), a 3 cm lamp 0.35 m from the ball reading 0.6 of full scale, on for 3 frames, then off.
        string hdri = TestSupport.RequireHdri("sunset.exr");
        using var camera = CameraModel.Create(CameraDescription.FromFov(1280, 720, 60));
        var rig = new Rig();
        using var dir = new TestSupport.TempDir();
        double exposure;
        using (var plain = Studio.Create(new StudioOptions { HdriPath = hdri, Rig = rig, Supersampling = 1 }, camera))
        {
            plain.WriteSequence(new SequenceOptions { FrameCount = 1, TruthEnvHeight = 16, JpegQuality = 0 }, dir.File("exposure"));
            using var frames = JsonDocument.Parse(File.ReadAllText(dir.File("exposure/frames.json")));
            exposure = frames.RootElement.GetProperty("frames")[0].GetProperty("exposure_s").GetDouble(); // the studio's suggestion
        }
        double radiance = 0.6 / (exposure * 0.8);
        var lamp = new PointLight(rig.SphereCenterM + new Vec3(0, 0.25, 0.25), 0.03, Rgb.Gray(radiance));
        using var on = Studio.Create(new StudioOptions { HdriPath = hdri, Rig = rig, Supersampling = 1, PointLights = [lamp] }, camera);
        using var off = Studio.Create(new StudioOptions { HdriPath = hdri, Rig = rig, Supersampling = 1 }, camera);
        using var probe = Probe.Create(camera, rig, new ProbeOptions { Response = Response.Srgb, Threads = 0 });
        string jsonl = dir.File("frames.jsonl");
        var results = new List<ProbeResult>();
        for (int i = 0; i < 6; i++)
        {
            double a = (-110 + i) * Math.PI / 180;
            var target = new Vec3(0.06, 0, 0);
            var pose = Pose.LookAt(target + new Vec3(0.55 * Math.Cos(a), 0.55 * Math.Sin(a), 0.35), target, new Vec3(0, 0, 1));
            using var frame = (i < 3 ? on : off).Render(pose, exposure, (ulong)(300 + i));
            results.Add(probe.Process(frame, i / 30.0, exposure, 1));
            probe.AppendFrameJsonl(jsonl, i);
        }
        foreach (var r in results)
            TestContext.Out.WriteLine($"frame {r.Index}: {r.StateName}, map_change {r.MapChange:F4}, map_changing {r.MapChanging}, confidence {r.Confidence:F3}");
        Assert.That(results.All(r => r.State == ProbeState.Tracking));
        Assert.That(results.Take(3).Any(r => r.MapChanging), Is.False, "the lamp on, the scene still");
        Assert.That(results[0].MapChange, Is.Zero, "nothing to compare the first frame with");
        var flagged = results.Skip(3).Where(r => r.MapChanging).ToList();
        Assert.That(flagged, Is.Not.Empty, "the lamp switched off is a change of the scene");
        Assert.That(flagged.All(r => r.MapChange > 0));

        // The ABI's fields are the frame's frames.jsonl values.
        var lines = File.ReadAllLines(jsonl);
        Assert.That(lines, Has.Length.EqualTo(results.Count));
        for (int i = 0; i < lines.Length; i++)
        {
            using var line = JsonDocument.Parse(lines[i]);
            Assert.That(results[i].MapChange, Is.EqualTo(line.RootElement.GetProperty("map_change").GetDouble()).Within(1e-12), $"frame {i}");
            Assert.That(results[i].MapChanging, Is.EqualTo(line.RootElement.GetProperty("map_changing").GetBoolean()), $"frame {i}");
        }
    }
}
