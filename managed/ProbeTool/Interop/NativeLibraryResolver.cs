using System.Reflection;
using System.Runtime.CompilerServices;
using System.Runtime.InteropServices;

namespace ProbeTool.Interop;

/// <summary>
/// Finds and loads libprobetool.so for every <c>[LibraryImport("probetool")]</c> of this
/// assembly, in this order:
/// (a) the environment variable <c>PROBETOOL_NATIVE_PATH</c> (the library file, or a directory holding it);
/// (b) the build tree: <c>build/native/libprobetool.so</c> in <see cref="AppContext.BaseDirectory"/> or any of its parents;
/// (c) <c>runtimes/&lt;rid&gt;/native/libprobetool.so</c> beside the assembly (the NuGet layout), rid being
///     <see cref="RuntimeInformation.RuntimeIdentifier"/> then <c>linux-x64</c>;
/// (d) the runtime's default probing for "probetool".
/// The first library found is loaded and its version checked (<see cref="NativeVersion.ExpectedMajor"/>).
/// </summary>
internal static unsafe partial class NativeLibraryResolver
{
    public const string EnvironmentVariable = "PROBETOOL_NATIVE_PATH";
    public const string FileName = "libprobetool.so";

    private static int s_installed;
    private static readonly object s_gate = new();
    private static nint s_handle;
    private static Exception? s_failure;

    /// <summary>Absolute path of the library that was loaded (null before the first load).</summary>
    public static string? LoadedPath { get; private set; }

    /// <summary>Which rule found it: "PROBETOOL_NATIVE_PATH", "build tree", "runtimes", "default probing".</summary>
    public static string? FoundBy { get; private set; }

    /// <summary>Every place looked at, with what happened there, in order.</summary>
    public static IReadOnlyList<string> Attempts { get; private set; } = Array.Empty<string>();

    /// <summary>The loaded version (valid once loaded).</summary>
    public static Version? LoadedVersion { get; private set; }

#pragma warning disable CA2255 // ModuleInitializer in a library: the resolver must be in place before any P/Invoke.
    [ModuleInitializer]
#pragma warning restore CA2255
    internal static void Install()
    {
        if (Interlocked.Exchange(ref s_installed, 1) == 0)
            NativeLibrary.SetDllImportResolver(typeof(NativeLibraryResolver).Assembly, Resolve);
    }

    private static nint Resolve(string libraryName, Assembly assembly, DllImportSearchPath? searchPath)
    {
        if (libraryName != NativeMethods.LibraryName)
            return IntPtr.Zero; // libc etc.: default probing
        return EnsureLoaded(assembly, searchPath);
    }

    /// <summary>Loads the library once (thread-safe); later calls return the same handle or rethrow the same failure.</summary>
    public static nint EnsureLoaded() => EnsureLoaded(typeof(NativeLibraryResolver).Assembly, null);

    private static nint EnsureLoaded(Assembly assembly, DllImportSearchPath? searchPath)
    {
        lock (s_gate)
        {
            if (s_handle != IntPtr.Zero)
                return s_handle;
            if (s_failure is not null)
                throw Rethrowable(s_failure);
            try
            {
                s_handle = Load(assembly, searchPath);
                return s_handle;
            }
            catch (Exception e)
            {
                s_failure = e;
                throw;
            }
        }
    }

    private static Exception Rethrowable(Exception e) => e switch
    {
        ProbeToolVersionException v => new ProbeToolVersionException(v.NativeVersion, v.ExpectedMajor, v.LibraryPath),
        DllNotFoundException d => new DllNotFoundException(d.Message),
        _ => new DllNotFoundException(e.Message, e),
    };

    private static nint Load(Assembly assembly, DllImportSearchPath? searchPath)
    {
        var attempts = new List<string>();
        try
        {
            foreach (var (path, rule) in Candidates(assembly))
            {
                if (!File.Exists(path))
                {
                    attempts.Add($"{path}: not found");
                    continue;
                }
                nint h;
                try
                {
                    h = NativeLibrary.Load(path);
                }
                catch (Exception e) when (e is DllNotFoundException or BadImageFormatException)
                {
                    // A library it needs is missing: say which, and the Debian package, before anything else.
                    if (NativeDependencies.Explain(e.Message) is string missing)
                        throw new DllNotFoundException($"{path} cannot be loaded: {missing}. ({e.Message})", e);
                    attempts.Add($"{path}: exists but could not be loaded: {e.Message}");
                    continue;
                }
                attempts.Add($"{path}: loaded");
                return Accept(h, Path.GetFullPath(path), rule);
            }

            // (d) default probing (LD_LIBRARY_PATH, the app directory, the system's paths).
            if (NativeLibrary.TryLoad(NativeMethods.LibraryName, assembly, searchPath, out nint dh))
            {
                string where = PathOfLoadedLibrary(dh) ?? FileName;
                attempts.Add($"default probing for \"{NativeMethods.LibraryName}\": loaded {where}");
                return Accept(dh, where, "default probing");
            }
            attempts.Add($"default probing for \"{NativeMethods.LibraryName}\" (LD_LIBRARY_PATH, app directory, system paths): not found");

            throw new DllNotFoundException(
                $"{FileName} was not found. Looked at, in order:{Environment.NewLine}  " +
                string.Join(Environment.NewLine + "  ", attempts) + Environment.NewLine +
                $"Build it (cmake -S . -B build && cmake --build build) or set {EnvironmentVariable} to the library or its directory.");
        }
        finally
        {
            Attempts = attempts;
        }
    }

    private static IEnumerable<(string path, string rule)> Candidates(Assembly assembly)
    {
        // (a)
        string? env = Environment.GetEnvironmentVariable(EnvironmentVariable);
        if (!string.IsNullOrWhiteSpace(env))
            yield return (Directory.Exists(env) ? Path.Combine(env, FileName) : env, EnvironmentVariable);

        // (b)
        var seen = new HashSet<string>();
        for (var dir = new DirectoryInfo(AppContext.BaseDirectory); dir is not null; dir = dir.Parent)
        {
            string p = Path.Combine(dir.FullName, "build", "native", FileName);
            if (seen.Add(p))
                yield return (p, "build tree");
        }

        // (c)
        string assemblyDir = string.IsNullOrEmpty(assembly.Location)
            ? AppContext.BaseDirectory
            : Path.GetDirectoryName(assembly.Location) ?? AppContext.BaseDirectory;
        foreach (string rid in new[] { RuntimeInformation.RuntimeIdentifier, "linux-x64" }.Distinct())
            yield return (Path.Combine(assemblyDir, "runtimes", rid, "native", FileName), "runtimes");
    }

    private static nint Accept(nint handle, string path, string rule)
    {
        int major = -1, minor = -1, patch = -1;
        if (!NativeLibrary.TryGetExport(handle, "pt_version", out nint fn))
        {
            NativeLibrary.Free(handle);
            throw new DllNotFoundException($"{path} was loaded but exports no pt_version: it is not libprobetool.");
        }
        ((delegate* unmanaged[Cdecl]<int*, int*, int*, void>)fn)(&major, &minor, &patch);
        var version = new Version(major, minor, patch);
        if (major != NativeVersion.ExpectedMajor)
        {
            NativeLibrary.Free(handle);
            throw new ProbeToolVersionException(version, NativeVersion.ExpectedMajor, path);
        }
        LoadedPath = path;
        FoundBy = rule;
        LoadedVersion = version;
        return handle;
    }

    // ------------------------------------------------------------ where did default probing find it?

    [StructLayout(LayoutKind.Sequential)]
    private struct DlInfo
    {
        public nint dli_fname;
        public nint dli_fbase;
        public nint dli_sname;
        public nint dli_saddr;
    }

    [LibraryImport("libc.so.6", EntryPoint = "dladdr")]
    private static partial int dladdr(nint address, out DlInfo info);

    private static string? PathOfLoadedLibrary(nint handle)
    {
        try
        {
            if (!NativeLibrary.TryGetExport(handle, "pt_version", out nint fn))
                return null;
            if (dladdr(fn, out var info) == 0 || info.dli_fname == 0)
                return null;
            string? p = Marshal.PtrToStringUTF8(info.dli_fname);
            return string.IsNullOrEmpty(p) ? null : Path.GetFullPath(p);
        }
        catch (Exception e) when (e is DllNotFoundException or EntryPointNotFoundException)
        {
            return null;
        }
    }
}
