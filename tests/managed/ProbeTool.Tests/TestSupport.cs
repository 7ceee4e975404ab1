namespace ProbeTool.Tests;

/// <summary>Paths and helpers shared by the suites.</summary>
internal static class TestSupport
{
    /// <summary>The repository root: the first parent of the test binaries holding native/include/probetool/probetool.h.</summary>
    public static string RepoRoot { get; } = FindRepoRoot();

    /// <summary>The real HDRIs of Debian's blender-data (CC0, 1024x512, DWAB).</summary>
    public const string HdriDir = "/usr/share/blender/datafiles/studiolights/world";

    /// <summary>sunset.exr: a real sun low over the horizon.</summary>
    public static string SunsetHdri => Path.Combine(HdriDir, "sunset.exr");

    /// <summary>Skips the test when the real HDRIs are not installed (package blender-data).</summary>
    public static string RequireHdri(string name = "sunset.exr")
    {
        string p = Path.Combine(HdriDir, name);
        if (!File.Exists(p))
            Assert.Ignore($"{p} is missing: install Debian's blender-data");
        return p;
    }

    private static string FindRepoRoot()
    {
        for (var d = new DirectoryInfo(AppContext.BaseDirectory); d is not null; d = d.Parent)
            if (File.Exists(Path.Combine(d.FullName, "native", "include", "probetool", "probetool.h")))
                return d.FullName;
        throw new InvalidOperationException($"no repository root above {AppContext.BaseDirectory}");
    }

    /// <summary>A fresh temporary directory, deleted by <see cref="IDisposable.Dispose"/>.</summary>
    public sealed class TempDir : IDisposable
    {
        public string Path { get; } = Directory.CreateTempSubdirectory("probetool-tests-").FullName;
        public string File(string name) => System.IO.Path.Combine(Path, name);
        public void Dispose()
        {
            try { Directory.Delete(Path, recursive: true); } catch (IOException) { }
        }
    }

    /// <summary>An <see cref="IProgress{T}"/> that runs synchronously on the reporting thread.</summary>
    public sealed class SyncProgress<T>(Action<T> report) : IProgress<T>
    {
        public void Report(T value) => report(value);
    }
}
