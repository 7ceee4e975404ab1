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
