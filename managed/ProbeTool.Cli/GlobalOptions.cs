using System.CommandLine;

namespace ProbeTool.Cli;

/// <summary>Options every command accepts.</summary>
internal static class GlobalOptions
{
    /// <summary>--verbose: stack traces on errors, more detail in output.</summary>
    public static readonly Option<bool> Verbose = new("--verbose", "-v")
    {
        Description = "Show details, and the stack trace of any error.",
        Recursive = true,
    };
}

/// <summary>Process exit codes.</summary>
internal static class ExitCodes
{
    public const int Ok = 0;
    /// <summary>Something went wrong that is not the user's input (a bug, a missing native library).</summary>
    public const int Failure = 1;
    /// <summary>Bad input: a missing file, a wrong field, a bad option value.</summary>
    public const int UserError = 2;
    /// <summary>Interrupted (Ctrl+C, SIGINT): 128 + 2, as a shell reports it.</summary>
    public const int Cancelled = 130;
    /// <summary>Stopped by SIGTERM: 128 + 15.</summary>
    public const int Terminated = 143;
}

/// <summary>One command of the tool; <see cref="Build"/> returns it with its options and action.</summary>
internal interface ICliCommand
{
    Command Build();
}

/// <summary>A mistake in the user's input; the message names the option, file and field.</summary>
internal sealed class UserErrorException(string message, Exception? inner = null) : Exception(message, inner);
