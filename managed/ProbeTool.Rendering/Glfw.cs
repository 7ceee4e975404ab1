using System.Runtime.CompilerServices;
using System.Runtime.InteropServices;

namespace ProbeTool.Rendering;

/// <summary>
/// Minimal P/Invoke surface of Debian's GLFW 3.3 (libglfw.so.3). Only what <see cref="GlContext"/>
/// and simple viewers need.
/// </summary>
internal static unsafe partial class Glfw
{
    private const string Lib = "libglfw.so.3";

    public const int True = 1;
    public const int False = 0;
    public const int Press = 1;
    public const int KeyEscape = 256;

    public const int Visible = 0x00020004;
    public const int ContextVersionMajor = 0x00022002;
    public const int ContextVersionMinor = 0x00022003;
    public const int OpenGLForwardCompat = 0x00022006;
    public const int OpenGLProfile = 0x00022008;
    public const int OpenGLCoreProfile = 0x00032001;

    [LibraryImport(Lib, EntryPoint = "glfwInit")]
    public static partial int Init();

    [LibraryImport(Lib, EntryPoint = "glfwTerminate")]
    public static partial void Terminate();

    [LibraryImport(Lib, EntryPoint = "glfwSetErrorCallback")]
    private static partial nint SetErrorCallback(delegate* unmanaged[Cdecl]<int, byte*, void> callback);

    [LibraryImport(Lib, EntryPoint = "glfwDefaultWindowHints")]
    public static partial void DefaultWindowHints();

    [LibraryImport(Lib, EntryPoint = "glfwWindowHint")]
    public static partial void WindowHint(int hint, int value);

    [LibraryImport(Lib, EntryPoint = "glfwCreateWindow", StringMarshalling = StringMarshalling.Utf8)]
    public static partial nint CreateWindow(int width, int height, string title, nint monitor, nint share);

    [LibraryImport(Lib, EntryPoint = "glfwDestroyWindow")]
    public static partial void DestroyWindow(nint window);

    [LibraryImport(Lib, EntryPoint = "glfwMakeContextCurrent")]
    public static partial void MakeContextCurrent(nint window);

    [LibraryImport(Lib, EntryPoint = "glfwGetCurrentContext")]
    public static partial nint GetCurrentContext();

    [LibraryImport(Lib, EntryPoint = "glfwGetProcAddress", StringMarshalling = StringMarshalling.Utf8)]
    public static partial nint GetProcAddress(string procName);

    [LibraryImport(Lib, EntryPoint = "glfwSwapBuffers")]
    public static partial void SwapBuffers(nint window);

    [LibraryImport(Lib, EntryPoint = "glfwPollEvents")]
    public static partial void PollEvents();

    [LibraryImport(Lib, EntryPoint = "glfwWindowShouldClose")]
    public static partial int WindowShouldClose(nint window);

    [LibraryImport(Lib, EntryPoint = "glfwGetFramebufferSize")]
    public static partial void GetFramebufferSize(nint window, out int width, out int height);

    [LibraryImport(Lib, EntryPoint = "glfwGetKey")]
    public static partial int GetKey(nint window, int key);

    [LibraryImport(Lib, EntryPoint = "glfwSwapInterval")]
    public static partial void SwapInterval(int interval);

    // GLFW reports errors on the thread that caused them, so a thread-local slot is enough to
    // hand the text to the caller that just failed.
    [ThreadStatic] private static string? lastError;

    /// <summary>
    /// Installs the error callback. It is a static function pointer (UnmanagedCallersOnly), so
    /// unlike a marshalled delegate there is nothing the GC could collect under GLFW's feet.
    /// </summary>
    public static void InstallErrorCallback() => SetErrorCallback(&OnError);

    /// <summary>Returns and clears the last GLFW error text reported on this thread.</summary>
    public static string TakeLastError()
    {
        string text = lastError ?? "no GLFW error reported";
        lastError = null;
        return text;
    }

    [UnmanagedCallersOnly(CallConvs = new[] { typeof(CallConvCdecl) })]
    private static void OnError(int code, byte* description)
    {
        string text = Marshal.PtrToStringUTF8((nint)description) ?? "";
        lastError = $"GLFW error 0x{code:X5}: {text}";
    }
}
