using System.Runtime.CompilerServices;
using ProbeTool.TestSupport;

namespace ProbeTool.Raylib.Tests;

/// <summary>
/// samples/RaylibViewer as an outside app: ProbeTool, ProbeTool.Rendering and ProbeTool.Raylib packed into a
/// temporary local feed (a unique version, so no NuGet cache serves a stale copy), the sample built from it and run
/// headless under Xvfb on the studio source and on a recorded folder; its frames against a golden.
/// Regenerate the golden after an intended change with <c>PROBETOOL_UPDATE_GOLDEN=1</c>. About 2-3 min.
/// </summary>
[TestFixture]
public class RaylibViewerTests
{
    private const string Hdri = "/usr/share/blender/datafiles/studiolights/world/city.exr";
    private const string Cycle = "0.262,0.0164,0.001,0.00006"; // the studio's exposure of city.exr at 640x360, then 4, 8, 12 stops shorter
    // A pixel differs when a channel is off by more than 6 codes (llvmpipe versions, float order); at most 0.5% may.
    private const int CodeTolerance = 6;
    private const double MaxDifferingFraction = 0.005;

    private static string RepoRoot([CallerFilePath] string here = "") =>
        Path.GetFullPath(Path.Combine(Path.GetDirectoryName(here)!, "..", "..", ".."));
    private static string GoldenDir([CallerFilePath] string here = "") => Path.Combine(Path.GetDirectoryName(here)!, "golden");

    private string work = "", app = "";

    private static string Run(string workingDir, string file, string arguments) => LocalFeed.Run(workingDir, file, arguments);

    [OneTimeSetUp]
    public void PackAndBuild()
    {
        string root = RepoRoot();
        Assert.That(File.Exists(Path.Combine(root, "build", "native", "libprobetool.so")), Is.True, "build the native library first");
        work = Path.Combine(Path.GetTempPath(), $"probetool-raylib-{Environment.ProcessId}-{DateTime.UtcNow.Ticks}");
        (app, _) = LocalFeed.PackAndBuild(root, work, ["managed/ProbeTool", "managed/ProbeTool.Rendering", "managed/ProbeTool.Raylib"],
            Path.Combine(root, "samples", "RaylibViewer"), ["Program.cs", "RaylibViewer.csproj", "Directory.Build.props", "nuget.config"]);
        Assert.That(File.Exists(Path.Combine(app, "bin", "Release", "net10.0", "runtimes", "linux-x64", "native", "libraylib.so")), Is.True,
                    "raylib's native library comes with the packages");
    }

    [OneTimeTearDown]
    public void Clean()
    {
        try { if (work.Length > 0) Directory.Delete(work, true); } catch (IOException) { }
    }

    private string Viewer(string arguments) =>
        Run(app, "dotnet", $"bin/Release/net10.0/RaylibViewer.dll --headless --model \"{Path.Combine(RepoRoot(), "samples", "models", "globe.obj")}\" {arguments}");

    [Test]
    public void StudioFramesMatchTheGolden()
    {
        string output = Path.Combine(work, "studio");
        string log = Viewer($"--source studio:{Hdri} --ideal --frames 3 --exposure-cycle {Cycle} --out \"{output}\"");
        TestContext.Out.WriteLine(log);
        Assert.That(log, Does.Contain("3 frames in"));
        Assert.That(log, Does.Contain("frame 2: tracking").And.Contain("1 lights, 4 GGX levels"), "the native probe's light and chain reach the viewer");
        string frame = Path.Combine(output, "frame_002.png");
        string golden = Path.Combine(GoldenDir(), "raylib_viewer_studio_frame_002.png");
        if (Environment.GetEnvironmentVariable("PROBETOOL_UPDATE_GOLDEN") == "1")
        {
            Directory.CreateDirectory(GoldenDir());
            File.Copy(frame, golden, true);
            Assert.Pass($"golden rewritten: {golden}");
        }
        Assert.That(File.Exists(golden), $"no golden {golden}: run with PROBETOOL_UPDATE_GOLDEN=1 once");
        using var a = NativeImage.Load(frame);
        using var b = NativeImage.Load(golden);
        Assert.That((a.Width, a.Height), Is.EqualTo((b.Width, b.Height)));
        byte[] x = a.ReadBytes(), y = b.ReadBytes();
        int channels = a.Channels, differing = 0, worst = 0;
        Assert.That(b.Channels, Is.EqualTo(channels));
        for (int i = 0; i < a.Width * a.Height; i++)
        {
            int d = 0;
            for (int c = 0; c < Math.Min(channels, 3); c++) d = Math.Max(d, Math.Abs(x[channels * i + c] - y[channels * i + c]));
            worst = Math.Max(worst, d);
            if (d > CodeTolerance) differing++;
        }
        double fraction = differing / (double)(a.Width * a.Height);
        TestContext.Out.WriteLine($"{differing} pixels differ by > {CodeTolerance} codes ({fraction:P3}), worst {worst}");
        Assert.That(fraction, Is.LessThanOrEqualTo(MaxDifferingFraction), $"{frame} differs from {golden}");
    }

    [Test]
    public void RunsOnARecordedFolder()
    {
        string folder = Path.Combine(work, "recorded"), output = Path.Combine(work, "folder-frames");
        string cli = Path.Combine(RepoRoot(), "managed", "ProbeTool.Cli", "bin", "Release", "net10.0", "probetool.dll");
        Assert.That(File.Exists(cli), Is.True, "build the CLI first (make managed)");
        Run(work, "dotnet", $"\"{cli}\" simulate --hdri {Hdri} --frames 8 --width 640 --height 360 --exposure-s {Cycle} --out \"{folder}\"");
        string log = Viewer($"--source \"{folder}\" --frames 2 --exposure-cycle {Cycle} --out \"{output}\"");
        TestContext.Out.WriteLine(log);
        Assert.That(log, Does.Contain("2 frames in"));
        Assert.That(Directory.GetFiles(output, "frame_*.png"), Has.Length.EqualTo(2));
        Assert.That(log, Does.Contain("frame 1: tracking"), "the folder's frames are tracked by the native probe");
        using var shown = NativeImage.Load(Path.Combine(output, "frame_001.png"));
        Assert.That((shown.Width, shown.Height), Is.EqualTo((640, 360)));
    }
}
