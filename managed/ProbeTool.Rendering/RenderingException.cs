namespace ProbeTool.Rendering;

/// <summary>
/// A failure of the windowing system, the OpenGL context or a GL resource
/// (no display, no suitable context, shader compile/link error, incomplete framebuffer).
/// The message carries GLFW's error text or the GL info log.
/// </summary>
public sealed class RenderingException : Exception
{
    /// <summary>Creates the exception with a message that explains the failure.</summary>
    public RenderingException(string message) : base(message) { }
}
