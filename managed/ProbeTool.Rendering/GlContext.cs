using Silk.NET.OpenGL;

namespace ProbeTool.Rendering;

/// <summary>
/// A GLFW window with an OpenGL core context (4.5 if available, else 3.3), current on the
/// creating thread. Hidden by default, so it works headless under Xvfb; the renderer draws into
/// its own framebuffer objects, so the window's size does not limit the render size.
/// </summary>
public sealed class GlContext : IDisposable
{
    // GLFW is process-global: init on the first context, terminate after the last.
    private static readonly object InitLock = new();
    private static int initCount;

    private nint window;

    /// <summary>The OpenGL API bound to this context.</summary>
    public GL Gl { get; }

    /// <summary>GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".</summary>
    public string Renderer { get; }

    /// <summary>GL_VERSION, e.g. "4.5 (Core Profile) Mesa 22.3.6".</summary>
    public string Version { get; }

    internal bool IsAlive => window != 0;

    /// <summary>How many contexts hold GLFW initialised (for tests that need it terminated).</summary>
    internal static int LiveCount { get { lock (InitLock) return initCount; } }

    /// <summary>The native GLFWwindow* (for callers that drive their own event loop).</summary>
    public nint WindowHandle => window;

    /// <summary>
    /// Creates the window and context and makes it current on this thread.
    /// </summary>
    /// <param name="width">Window width in screen pixels.</param>
    /// <param name="height">Window height in screen pixels.</param>
    /// <param name="visible">Show the window (interactive use); hidden for headless runs.</param>
    /// <param name="title">Window title.</param>
    /// <exception cref="RenderingException">No display, or no OpenGL 3.3 core context.</exception>
    public GlContext(int width = 64, int height = 64, bool visible = false, string title = "ProbeTool")
    {
        ArgumentOutOfRangeException.ThrowIfLessThan(width, 1);
        ArgumentOutOfRangeException.ThrowIfLessThan(height, 1);
        AcquireGlfw();
        try
        {
            window = TryCreate(width, height, visible, title, 4, 5);
            if (window == 0)
                window = TryCreate(width, height, visible, title, 3, 3);
            if (window == 0)
                throw new RenderingException(
                    $"Could not create an OpenGL 3.3 core context: {Glfw.TakeLastError()}");
            Glfw.MakeContextCurrent(window);
            Gl = GL.GetApi(name => Glfw.GetProcAddress(name));
            Renderer = Gl.GetStringS(StringName.Renderer) ?? "";
            Version = Gl.GetStringS(StringName.Version) ?? "";
        }
        catch
        {
            if (window != 0) Glfw.DestroyWindow(window);
            window = 0;
            ReleaseGlfw();
            throw;
        }
    }

    private static nint TryCreate(int width, int height, bool visible, string title, int major, int minor)
    {
        Glfw.DefaultWindowHints();
        Glfw.WindowHint(Glfw.Visible, visible ? Glfw.True : Glfw.False);
        Glfw.WindowHint(Glfw.ContextVersionMajor, major);
        Glfw.WindowHint(Glfw.ContextVersionMinor, minor);
        Glfw.WindowHint(Glfw.OpenGLProfile, Glfw.OpenGLCoreProfile);
        Glfw.WindowHint(Glfw.OpenGLForwardCompat, Glfw.True);
        return Glfw.CreateWindow(width, height, title, 0, 0);
    }

    private static void AcquireGlfw()
    {
        lock (InitLock)
        {
            if (initCount == 0)
            {
                Glfw.InstallErrorCallback();
                if (Glfw.Init() != Glfw.True)
                    throw new RenderingException(
                        $"GLFW could not initialise (is there a display? try xvfb-run): {Glfw.TakeLastError()}");
            }
            initCount++;
        }
    }

    private static void ReleaseGlfw()
    {
        lock (InitLock)
        {
            if (--initCount == 0) Glfw.Terminate();
        }
    }

    /// <summary>Makes this context current on the calling thread (no-op if it already is).</summary>
    public void MakeCurrent()
    {
        ObjectDisposedException.ThrowIf(window == 0, this);
        if (Glfw.GetCurrentContext() != window) Glfw.MakeContextCurrent(window);
    }

    /// <summary>True once the user asked to close the (visible) window.</summary>
    public bool ShouldClose => Glfw.WindowShouldClose(window) != Glfw.False;

    /// <summary>True while the given GLFW key code (e.g. 256 = Escape) is held down.</summary>
    public bool IsKeyDown(int glfwKey) => Glfw.GetKey(window, glfwKey) == Glfw.Press;

    /// <summary>Size of the window's default framebuffer in pixels.</summary>
    public (int Width, int Height) FramebufferSize
    {
        get { Glfw.GetFramebufferSize(window, out int w, out int h); return (w, h); }
    }

    /// <summary>Presents the default framebuffer.</summary>
    public void SwapBuffers() => Glfw.SwapBuffers(window);

    /// <summary>Processes pending window events.</summary>
    public static void PollEvents() => Glfw.PollEvents();

    /// <summary>Sets the swap interval of the current context (0 = no vsync, 1 = vsync).</summary>
    public void SetSwapInterval(int interval) { MakeCurrent(); Glfw.SwapInterval(interval); }

    /// <summary>Destroys the window and its context; dispose renderers that use it first.</summary>
    public void Dispose()
    {
        if (window == 0) return;
        Gl.Dispose();
        Glfw.DestroyWindow(window);
        window = 0;
        ReleaseGlfw();
    }
}
