namespace ProbeTool.Cli.Tests;

/// <summary>A command of the CLI run in this process, as <c>probetool</c> runs it, with what it printed.</summary>
internal static class CliRun
{
    /// <summary>Parses and invokes <paramref name="args"/> on <paramref name="command"/>; its exit code, stdout and stderr.</summary>
    public static (int Code, string Stdout, string Stderr) Invoke(ICliCommand command, params string[] args)
    {
        var stdout = new StringWriter();
        var stderr = new StringWriter();
        var (savedOut, savedError) = (Console.Out, Console.Error);
        Console.SetOut(stdout);
        Console.SetError(stderr);
        try
        {
            int code = command.Build().Parse(args).Invoke();
            return (code, stdout.ToString(), stderr.ToString());
        }
        finally
        {
            Console.SetOut(savedOut);
            Console.SetError(savedError);
        }
    }
}

/// <summary>Valid inputs the CLI tests share, written into a test's folder.</summary>
internal static class CliInputs
{
    /// <summary>A 320x240, 60 deg camera model and the default rig, written into <paramref name="root"/>; their paths.</summary>
    public static (string Camera, string Rig) WriteCameraAndRig(string root)
    {
        string camera = Path.Combine(root, "camera.cameramodel");
        using (var model = CameraModel.Create(CameraDescription.FromFov(320, 240, 60)))
            model.Save(camera);
        string rig = Path.Combine(root, "rig.json");
        Rig.Defaults().Save(rig);
        return (camera, rig);
    }
}
