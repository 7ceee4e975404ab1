using System.Diagnostics;

namespace ProbeTool.TestSupport;

/// <summary>
/// Builds a sample app from NuGet packages as an outside app would: the given projects packed into a temporary
/// feed with a unique version (no NuGet cache can serve a stale copy), the sample's files copied beside it with its
/// nuget.config pointed at that feed, and built. Linked into the test projects that run samples.
/// </summary>
internal static class LocalFeed
{
    /// <summary>Runs a process to its end; fails the test on a non-zero exit or after <paramref name="timeoutS"/>. Returns stdout + stderr.</summary>
    public static string Run(string workingDir, string file, string arguments, int timeoutS = 300)
    {
        var psi = new ProcessStartInfo(file, arguments)
        {
            WorkingDirectory = workingDir, RedirectStandardOutput = true, RedirectStandardError = true, UseShellExecute = false,
        };
        psi.Environment["DOTNET_CLI_TELEMETRY_OPTOUT"] = "1";
        psi.Environment["DOTNET_NOLOGO"] = "1";
        using var p = Process.Start(psi)!;
        var stdout = p.StandardOutput.ReadToEndAsync();
        var stderr = p.StandardError.ReadToEndAsync();
        if (!p.WaitForExit(timeoutS * 1000)) { p.Kill(true); Assert.Fail($"{file} {arguments}: timed out after {timeoutS} s"); }
        string output = stdout.Result + stderr.Result;
        Assert.That(p.ExitCode, Is.EqualTo(0), $"{file} {arguments} failed:\n{output}");
        return output;
    }

    /// <summary>
    /// Packs <paramref name="projects"/> (paths under <paramref name="root"/>) into <paramref name="work"/>/feed, copies
    /// <paramref name="files"/> of <paramref name="sampleDir"/> into <paramref name="work"/>/app and builds it there
    /// against that feed. Returns the app's folder and the version.
    /// </summary>
    public static (string App, string Version) PackAndBuild(string root, string work, string[] projects, string sampleDir, string[] files)
    {
        string feed = Path.Combine(work, "feed"), app = Path.Combine(work, "app");
        string version = $"0.1.0-test{DateTime.UtcNow:yyyyMMddHHmmss}";
        foreach (string project in projects)
            Run(root, "dotnet", $"pack {project} -c Release -o \"{feed}\" -p:Version={version} -v q");
        Directory.CreateDirectory(app);
        foreach (string f in files) File.Copy(Path.Combine(sampleDir, f), Path.Combine(app, f));
        string config = Path.Combine(app, "nuget.config");
        File.WriteAllText(config, File.ReadAllText(config).Replace("../../build/nuget", feed));
        string home = Environment.GetFolderPath(Environment.SpecialFolder.UserProfile);
        Run(app, "dotnet", $"build -c Release -v q -p:ProbeToolVersion={version} " +
                           $"-p:RestorePackagesPath=\"{Path.Combine(work, "packages")}\" -p:RestoreFallbackFolders=\"{Path.Combine(home, ".nuget", "packages")}\"");
        return (app, version);
    }
}
