using Silk.NET.OpenGL;

namespace ProbeTool.Rendering;

/// <summary>A linked GL program with cached uniform locations.</summary>
internal sealed class ShaderProgram : IDisposable
{
    private readonly GL gl;
    private readonly Dictionary<string, int> locations = new();
    public uint Handle { get; private set; }

    public ShaderProgram(GL gl, string name, string vertexSource, string fragmentSource)
    {
        this.gl = gl;
        uint vs = Compile(ShaderType.VertexShader, name, vertexSource);
        uint fs;
        try { fs = Compile(ShaderType.FragmentShader, name, fragmentSource); }
        catch { gl.DeleteShader(vs); throw; }

        Handle = gl.CreateProgram();
        gl.AttachShader(Handle, vs);
        gl.AttachShader(Handle, fs);
        gl.LinkProgram(Handle);
        gl.DetachShader(Handle, vs);
        gl.DetachShader(Handle, fs);
        gl.DeleteShader(vs);
        gl.DeleteShader(fs);
        gl.GetProgram(Handle, ProgramPropertyARB.LinkStatus, out int ok);
        if (ok == 0)
        {
            string log = gl.GetProgramInfoLog(Handle);
            gl.DeleteProgram(Handle);
            Handle = 0;
            throw new RenderingException($"Linking shader program '{name}' failed:\n{log}");
        }
    }

    private uint Compile(ShaderType type, string name, string source)
    {
        uint shader = gl.CreateShader(type);
        gl.ShaderSource(shader, source);
        gl.CompileShader(shader);
        gl.GetShader(shader, ShaderParameterName.CompileStatus, out int ok);
        if (ok == 0)
        {
            string log = gl.GetShaderInfoLog(shader);
            gl.DeleteShader(shader);
            throw new RenderingException($"Compiling {type} of '{name}' failed:\n{log}");
        }
        return shader;
    }

    /// <summary>Uniform location, or -1 if the compiler dropped it (GL ignores -1).</summary>
    public int Loc(string uniform)
    {
        if (!locations.TryGetValue(uniform, out int loc))
            locations[uniform] = loc = gl.GetUniformLocation(Handle, uniform);
        return loc;
    }

    public void Dispose()
    {
        if (Handle != 0) gl.DeleteProgram(Handle);
        Handle = 0;
    }
}
