using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>Versions of the bindings and of the native plugin they load.</summary>
public static class NativeVersion
{
    /// <summary>
    /// The native major version these bindings are written for (PT_VERSION_MAJOR of the
    /// header they mirror). Loading a library of another major throws <see cref="ProbeToolVersionException"/>.
    /// </summary>
    public const int ExpectedMajor = 0;

    /// <summary>PT_VERSION_MINOR of the header these bindings mirror (newer minors stay compatible).</summary>
    public const int HeaderMinor = 1;

    /// <summary>Version of this managed assembly.</summary>
    public static Version Managed => typeof(NativeVersion).Assembly.GetName().Version ?? new Version(0, 0);

    /// <summary>
    /// Version of the native library actually loaded (<c>pt_version</c>). Loads it if needed.
    /// </summary>
    /// <exception cref="DllNotFoundException">The library was not found; the message lists every path tried.</exception>
    /// <exception cref="ProbeToolVersionException">Its major version is not <see cref="ExpectedMajor"/>.</exception>
    public static unsafe Version Native
    {
        get
        {
            NativeLibraryResolver.EnsureLoaded();
            int major, minor, patch;
            NativeMethods.pt_version(&major, &minor, &patch);
            return new Version(major, minor, patch);
        }
    }
}

/// <summary>Where the native plugin was found and loaded from.</summary>
public static class NativeLibraryInfo
{
    /// <summary>The name of the environment variable that overrides the search: a file or a directory.</summary>
    public const string PathEnvironmentVariable = NativeLibraryResolver.EnvironmentVariable;

    /// <summary>Loads the library now (it is otherwise loaded by the first call that needs it).</summary>
    /// <exception cref="DllNotFoundException">The library was not found; the message lists every path tried.</exception>
    /// <exception cref="ProbeToolVersionException">Its major version is not <see cref="NativeVersion.ExpectedMajor"/>.</exception>
    public static void EnsureLoaded() => NativeLibraryResolver.EnsureLoaded();

    /// <summary>Absolute path of the loaded libprobetool.so (loads it if needed).</summary>
    public static string LoadedPath
    {
        get
        {
            NativeLibraryResolver.EnsureLoaded();
            return NativeLibraryResolver.LoadedPath!;
        }
    }

    /// <summary>
    /// Which rule found the library: "PROBETOOL_NATIVE_PATH", "build tree", "runtimes" or
    /// "default probing" (loads it if needed).
    /// </summary>
    public static string FoundBy
    {
        get
        {
            NativeLibraryResolver.EnsureLoaded();
            return NativeLibraryResolver.FoundBy!;
        }
    }

    /// <summary>Every place the last search looked at and what happened there, in order.</summary>
    public static IReadOnlyList<string> SearchLog => NativeLibraryResolver.Attempts;
}
