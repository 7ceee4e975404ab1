using System.Diagnostics;
using System.Runtime.InteropServices;
using System.Text.Json;

namespace ProbeTool.Cli.Tests;

/// <summary>
/// The CLI as its own process (docs/reliability.md#faults, #bad-input): SIGINT (Ctrl+C) and SIGTERM in the middle of
/// <c>probe</c> and <c>simulate</c> stop it cleanly with exit code 130 / 143, one line "cancelled (SIG...)", and outputs
/// that are whole (no temporary left); and an output folder without write permission is exit code 2 with an error
/// naming it, nothing written and the previous outputs byte for byte. As root, which permissions do not stop, the child
/// runs without capabilities (setpriv): still uid 0, so it reads the checkout wherever it is, but the folder's mode
/// bits hold.
/// </summary>
[TestFixture]
public class CliProcessTests
{
    private string _root = "", _camera = "", _rig = "", _recording = "";

    [OneTimeSetUp]
    public void SetUp()
    {
        _root = TestRunFolder.Fresh("cli-process");
        _camera = Path.Combine(_root, "camera.cameramodel");
        using (var camera = CameraModel.Create(CameraDescription.FromFov(320, 240, 60)))
            camera.Save(_camera);
        _rig = Path.Combine(_root, "rig.json");
        Rig.Defaults().Save(_rig);
        // A short recording (the realistic studio) for the runs that read a folder.
        _recording = Path.Combine(_root, "recording");
        Assert.That(new Commands.SimulateCommand().Build().Parse(
            ["--out", _recording, "--frames", "2", "--width", "320", "--height", "240", "--supersampling", "1"]).Invoke(), Is.EqualTo(0));
    }

    [DllImport("libc", SetLastError = true)]
    private static extern int kill(int pid, int sig);

    [DllImport("libc")]
    private static extern uint geteuid();

    private const int SigInt = 2, SigTerm = 15;

    /// <summary>The CLI of this build (the apphost beside the test assembly), its signals at their defaults
    /// (a shell without job control starts background jobs with SIGINT ignored), as root without capabilities.</summary>
    private static ProcessStartInfo Cli(params string[] args)
    {
        var psi = new ProcessStartInfo("env") { RedirectStandardOutput = true, RedirectStandardError = true, UseShellExecute = false };
        psi.ArgumentList.Add("--default-signal=INT,TERM");
        if (geteuid() == 0)
            foreach (string a in new[] { "setpriv", "--bounding-set=-all", "--inh-caps=-all", "--ambient-caps=-all" })
                psi.ArgumentList.Add(a);
        psi.ArgumentList.Add(Path.Combine(AppContext.BaseDirectory, "probetool"));
        foreach (string a in args)
            psi.ArgumentList.Add(a);
        psi.Environment["DOTNET_NOLOGO"] = "1";
        return psi;
    }

    private sealed record Finished(int Code, string Stdout, string Stderr);

    // The end of a child: a hang is a failure (300 s: far beyond any run here), not a figure.
    private static Finished WaitFor(Process p, Task<string> stdout, Task<string> stderr)
    {
        if (!p.WaitForExit(300_000))
        {
            p.Kill(true);
            Assert.Fail($"probetool did not end after its signal:\n{stderr.Result}");
        }
        return new Finished(p.ExitCode, stdout.Result, stderr.Result);
    }

    private static Finished Run(params string[] args)
    {
        using var p = Process.Start(Cli(args))!;
        var stdout = p.StandardOutput.ReadToEndAsync();
        var stderr = p.StandardError.ReadToEndAsync();
        return WaitFor(p, stdout, stderr);
    }

    /// <summary>Starts the CLI, sends <paramref name="signal"/> once <paramref name="started"/> holds (polled), and waits for its end.</summary>
    private static Finished Interrupt(int signal, Func<bool> started, params string[] args)
    {
        using var p = Process.Start(Cli(args))!;
        var stdout = p.StandardOutput.ReadToEndAsync();
        var stderr = p.StandardError.ReadToEndAsync();
        while (!started())
        {
            if (p.HasExited)
                Assert.Fail($"probetool ended (exit {p.ExitCode}) before it was signalled:\n{stderr.Result}");
            Thread.Sleep(50);
        }
        Assert.That(kill(p.Id, signal), Is.EqualTo(0), "kill(2)");
        return WaitFor(p, stdout, stderr);
    }

    private static int LineCount(string path)
    {
        try { return File.ReadAllLines(path).Length; }
        catch (IOException) { return 0; }
    }

    private static string[] Temporaries(string dir) =>
        Directory.GetFiles(dir, "*", SearchOption.AllDirectories).Where(f => Path.GetFileName(f).Contains(".tmp-")).ToArray();

    private static string LastLine(string text) => text.TrimEnd().Split('\n')[^1].TrimEnd('\r');

    /// <summary>The map's file is whole: it loads, twice as wide as high, every value finite.</summary>
    private static void AssertWholeMap(string path)
    {
        using var image = NativeImage.Load(path);
        Assert.That(image.Width, Is.EqualTo(2 * image.Height), path);
        Assert.That(image.ReadFloats().All(float.IsFinite), Is.True, $"{path}: a value not finite");
    }

    [TestCase(SigInt, 130, "cancelled (SIGINT)")]
    [TestCase(SigTerm, 143, "cancelled (SIGTERM)")]
    public void ProbeStopsOnTheSignalAndWritesTheMapSoFarWhole(int signal, int exitCode, string message)
    {
        string outDir = Path.Combine(_root, $"probe-{signal}");
        // An earlier run's outputs in the folder: the interrupted run replaces them with its own map, whole.
        Assert.That(new Commands.ProbeCommand().Build().Parse(
            ["--input", "studio:sunset", "--camera", _camera, "--rig", _rig, "--out", outDir, "--max-frames", "2"]).Invoke(), Is.EqualTo(0));
        string jsonl = Path.Combine(outDir, "frames.jsonl");
        // The live studio renders frames as long as it is asked: the signal comes after the tenth frame's line (by then
        // the probe's exposure loop has settled and frames went into the map; deterministic: the studio is seeded).
        var r = Interrupt(signal, () => LineCount(jsonl) >= 10,
            "probe", "--input", "studio:sunset", "--camera", _camera, "--rig", _rig, "--out", outDir, "--max-frames", "100000");

        Assert.That(r.Code, Is.EqualTo(exitCode), r.Stderr);
        Assert.That(LastLine(r.Stderr), Is.EqualTo(message));
        Assert.That(r.Stderr.Split('\n').Count(l => l.StartsWith("cancelled", StringComparison.Ordinal)), Is.EqualTo(1), r.Stderr);
        // Every line of frames.jsonl whole, as many as the summary's frames (the previous run's two are gone).
        string[] lines = File.ReadAllLines(jsonl);
        foreach (string line in lines)
            Assert.DoesNotThrow(() => JsonDocument.Parse(line), $"frames.jsonl: a broken line: {line}");
        var summary = System.Text.RegularExpressions.Regex.Match(r.Stdout, @"^probe: (\d+) frames", System.Text.RegularExpressions.RegexOptions.Multiline);
        Assert.That(summary.Success, Is.True, r.Stdout);
        Assert.That(lines, Has.Length.EqualTo(int.Parse(summary.Groups[1].Value)).And.Length.GreaterThanOrEqualTo(10));
        Assert.That(JsonDocument.Parse(lines[^1]).RootElement.GetProperty("index").GetInt32(), Is.EqualTo(lines.Length - 1), "the last line is the last frame's");
        AssertWholeMap(Path.Combine(outDir, "env.exr"));
        AssertWholeMap(Path.Combine(outDir, "confidence.exr"));
        // The map so far, not an empty one: the frames that went in are in it.
        Assert.That(lines.Count(l => JsonDocument.Parse(l).RootElement.GetProperty("updated").GetBoolean()), Is.GreaterThan(0));
        using (var confidence = NativeImage.Load(Path.Combine(outDir, "confidence.exr")))
            Assert.That(confidence.ReadFloats().Count(w => w > 0), Is.GreaterThan(0), "confidence.exr: no texel seen");
        Assert.That(Temporaries(outDir), Is.Empty);
    }

    [TestCase(SigInt, 130, "cancelled (SIGINT)")]
    [TestCase(SigTerm, 143, "cancelled (SIGTERM)")]
    public void SimulateStopsOnTheSignalAndLeavesThePreviousRecordingsFilesAsTheyWere(int signal, int exitCode, string message)
    {
        string outDir = Path.Combine(_root, $"simulate-{signal}");
        string[] simulate = ["--out", outDir, "--width", "320", "--height", "240", "--supersampling", "1"];
        Assert.That(new Commands.SimulateCommand().Build().Parse([.. simulate, "--frames", "2"]).Invoke(), Is.EqualTo(0));
        // frames.json and the truth are written after the last frame: an interrupted run leaves the previous ones.
        string[] written = ["frames.json", "camera.cameramodel", "rig.json", Path.Combine("truth", "poses.json"), Path.Combine("truth", "env.exr")];
        var before = written.ToDictionary(f => f, f => File.ReadAllBytes(Path.Combine(outDir, f)));

        var r = Interrupt(signal, () => File.Exists(Path.Combine(outDir, "frame_00004.jpg")), ["simulate", .. simulate, "--frames", "100000"]);

        Assert.That(r.Code, Is.EqualTo(exitCode), r.Stderr);
        Assert.That(LastLine(r.Stderr), Is.EqualTo(message));
        foreach (string f in written)
            Assert.That(File.ReadAllBytes(Path.Combine(outDir, f)), Is.EqualTo(before[f]), $"{f} changed");
        // Every frame it wrote is whole.
        string[] frames = Directory.GetFiles(outDir, "frame_*.jpg");
        Assert.That(frames, Has.Length.GreaterThanOrEqualTo(5));
        foreach (string frame in frames)
        {
            using var image = NativeImage.Load(frame);
            Assert.That((image.Width, image.Height), Is.EqualTo((320, 240)), frame);
        }
        Assert.That(Temporaries(outDir), Is.Empty);
    }

    private static Dictionary<string, byte[]> Contents(string dir) =>
        Directory.GetFiles(dir, "*", SearchOption.AllDirectories).ToDictionary(f => Path.GetRelativePath(dir, f), File.ReadAllBytes);

    [Test]
    public void AFolderWithoutWritePermissionIsExitCode2NamingItAndNothingIsWritten()
    {
        string locked = Path.Combine(_root, "locked");
        // The previous outputs of a run that could write.
        Assert.That(new Commands.ProbeCommand().Build().Parse(
            ["--input", _recording, "--camera", _camera, "--rig", _rig, "--out", locked]).Invoke(), Is.EqualTo(0));
        var before = Contents(locked);
        // A soak CSV (docs/formats.md) for the managed writer's chart.
        string csv = Path.Combine(_root, "soak.csv");
        File.WriteAllText(csv, "frame,rss_kib,fds,threads\n" + string.Concat(Enumerable.Range(1, 20).Select(i => $"{50 * i},{100000 + i},7,3\n")));
        Assert.That(before.Keys, Is.SupersetOf(new[] { "env.exr", "confidence.exr", "frames.jsonl" }));
        File.SetUnixFileMode(locked, UnixFileMode.UserRead | UnixFileMode.UserExecute | UnixFileMode.GroupRead | UnixFileMode.GroupExecute |
                                     UnixFileMode.OtherRead | UnixFileMode.OtherExecute);
        try
        {
            // The native writers (probe's frames.jsonl and maps; simulate's folder) and a managed one (chart, AtomicFile).
            string[][] runs =
            [
                ["probe", "--input", _recording, "--camera", _camera, "--rig", _rig, "--out", locked],
                ["simulate", "--out", Path.Combine(locked, "recording"), "--frames", "1", "--width", "160", "--height", "120"],
                ["chart", "soak", "--csv", csv, "--out", Path.Combine(locked, "soak.png")],
            ];
            foreach (string[] args in runs)
            {
                var r = Run(args);
                string what = string.Join(' ', args.Take(2));
                Assert.That(r.Code, Is.EqualTo(2), $"{what}:\n{r.Stderr}");
                string error = r.Stderr.Split('\n').Single(l => l.StartsWith("error: ", StringComparison.Ordinal));
                Assert.That(error, Does.Contain(locked), $"{what}: the error names the folder");
                Assert.That(error, Does.Contain("denied").IgnoreCase, $"{what}: the error says why");
                Assert.That(error, Does.Not.Contain(".tmp-"), $"{what}: the error names the temporary");
                var after = Contents(locked);
                Assert.That(after.Keys, Is.EquivalentTo(before.Keys), $"{what}: files added or removed");
                foreach (var (file, bytes) in before)
                    Assert.That(after[file], Is.EqualTo(bytes), $"{what}: {file} changed");
            }
        }
        finally
        {
            File.SetUnixFileMode(locked, UnixFileMode.UserRead | UnixFileMode.UserWrite | UnixFileMode.UserExecute |
                                         UnixFileMode.GroupRead | UnixFileMode.GroupExecute | UnixFileMode.OtherRead | UnixFileMode.OtherExecute);
        }
    }
}
