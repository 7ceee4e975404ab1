using System.Runtime.InteropServices;

namespace ProbeTool.Rendering.Tests;

/// <summary>
/// Without a display GlContext must fail with GLFW's reason. .NET's Environment API does not
/// touch the native environment that Xlib reads, so DISPLAY is changed through libc.
/// </summary>
[NonParallelizable]
public partial class NoDisplayTests
{
    [LibraryImport("libc", EntryPoint = "setenv", StringMarshalling = StringMarshalling.Utf8)]
    private static partial int SetEnv(string name, string value, int overwrite);

    [LibraryImport("libc", EntryPoint = "unsetenv", StringMarshalling = StringMarshalling.Utf8)]
    private static partial int UnsetEnv(string name);

    [Test]
    public void MissingDisplayGivesRenderingExceptionWithGlfwText()
    {
        Assume.That(GlContext.LiveCount, Is.EqualTo(0), "GLFW must be terminated to re-read DISPLAY");
        string? display = Environment.GetEnvironmentVariable("DISPLAY");
        UnsetEnv("DISPLAY");
        UnsetEnv("WAYLAND_DISPLAY");
        try
        {
            var ex = Assert.Throws<RenderingException>(() => new GlContext().Dispose());
            Assert.That(ex!.Message, Does.Contain("GLFW error").And.Contain("isplay"));
            TestContext.Out.WriteLine(ex.Message);
        }
        finally
        {
            if (display != null) SetEnv("DISPLAY", display, 1);
        }
    }
}
