using System.Runtime.CompilerServices;

namespace ProbeTool.Rendering.Tests;

/// <summary>
/// Packs ProbeTool and ProbeTool.Rendering into a temporary local feed, builds samples/EmbeddingApp from
/// those packages (not project references) and runs it: the NuGet packaging works end to end, native
/// plugin included. About 30-60 s; the version is unique per run so no NuGet cache can serve a stale copy.
/// </summary>
[TestFixture]
public class PackagingTests
{
    private static string RepoRoot([CallerFilePath] string here = "") =>
        Path.GetFullPath(Path.Combine(Path.GetDirectoryName(here)!, "..", "..", ".."));

    private static string Run(string workingDir, string file, string arguments, int timeoutS = 240) =>
        ProbeTool.TestSupport.LocalFeed.Run(workingDir, file, arguments, timeoutS);

    [Test]
    public void EmbeddingAppBuildsFromTheLocalFeedAndRuns()
    {
        string root = RepoRoot();
        string native = Path.Combine(root, "build", "native", "libprobetool.so");
        Assert.That(File.Exists(native), Is.True, $"build the native library first ({native})");
        string work = Path.Combine(Path.GetTempPath(), $"probetool-packaging-{Environment.ProcessId}-{DateTime.UtcNow.Ticks}");
        string feed = Path.Combine(work, "feed");
        try
        {
            // The sample, as a user would have it, with its nuget.config pointed at a feed of freshly packed packages.
            var (app, version) = ProbeTool.TestSupport.LocalFeed.PackAndBuild(root, work, ["managed/ProbeTool", "managed/ProbeTool.Rendering"],
                Path.Combine(root, "samples", "EmbeddingApp"), ["Program.cs", "EmbeddingApp.csproj", "Directory.Build.props", "nuget.config"]);
            var packed = Directory.GetFiles(feed, "*.nupkg").Select(Path.GetFileName).ToList();
            Assert.That(packed, Is.EquivalentTo(new[] { $"ProbeTool.{version}.nupkg", $"ProbeTool.Rendering.{version}.nupkg" }));
            using (var zip = System.IO.Compression.ZipFile.OpenRead(Path.Combine(feed, $"ProbeTool.{version}.nupkg")))
                Assert.That(zip.Entries.Select(e => e.FullName), Does.Contain("runtimes/linux-x64/native/libprobetool.so"));

            // A recorded folder, as `probetool simulate` writes one: the app runs the native probe on it.
            string frames = Path.Combine(work, "frames");
            using (var camera = CameraModel.Create(CameraDescription.FromFov(320, 240, 60)))
            using (var studio = Studio.Create(new StudioOptions { HdriPath = "/usr/share/blender/datafiles/studiolights/world/city.exr", Supersampling = 1 }, camera))
                studio.WriteSequence(new SequenceOptions { FrameCount = 3, OrbitSweepDeg = 20 }, frames);
            string png = Path.Combine(work, "embedding.png");
            string output = Run(app, "dotnet", $"bin/Release/net10.0/EmbeddingApp.dll \"{frames}\" \"{png}\"", 120);
            TestContext.Out.WriteLine(output);
            Assert.That(output, Does.Contain($"snapshot 3: 3 frames of {frames} through the native probe, state tracking, env 128x64 (texture width 128), 4 GGX levels"));
            Assert.That(new FileInfo(png).Length, Is.GreaterThan(1000));
            // The app ran the packaged plugin, not the repository's build.
            Assert.That(File.Exists(Path.Combine(app, "bin", "Release", "net10.0", "runtimes", "linux-x64", "native", "libprobetool.so")), Is.True);
        }
        finally
        {
            try { Directory.Delete(work, true); } catch (IOException) { }
        }
    }
}
