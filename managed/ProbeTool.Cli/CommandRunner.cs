using System.CommandLine;
using System.Runtime.InteropServices;

namespace ProbeTool.Cli;

/// <summary>Runs a command's body with the tool's error and cancellation conventions.</summary>
internal static class CommandRunner
{
    /// <summary>
    /// A command of the tool: its options, and its body run by <see cref="Run"/> with the parse.
    /// </summary>
    public static Command Command(string name, string description, IEnumerable<Option> options, Func<ParseResult, CancellationToken, int> body)
    {
        var command = new Command(name, description);
        foreach (Option o in options)
            command.Options.Add(o);
        command.SetAction(parse => Run(parse, token => body(parse, token)));
        return command;
    }

    /// <summary>
    /// Runs <paramref name="body"/>. User errors (bad input, native argument/IO/format/not-found
    /// errors) print one "error: ..." line and give exit code 2; with --verbose the stack trace
    /// follows. Ctrl+C (SIGINT) cancels the token and gives 130, SIGTERM the same and 143; either
    /// way one line on stderr, "cancelled (SIGINT)" or "cancelled (SIGTERM)". The outputs a command
    /// writes on its way out (probe's map so far) are written whole, as always (AtomicFile).
    /// </summary>
    public static int Run(ParseResult parse, Func<CancellationToken, int> body)
    {
        bool verbose = parse.GetValue(GlobalOptions.Verbose);
        using var cts = new CancellationTokenSource();
        // The first signal decides the exit code and the message.
        int signalled = 0;
        void Cancel(int exitCode)
        {
            Interlocked.CompareExchange(ref signalled, exitCode, 0);
            cts.Cancel();
        }
        ConsoleCancelEventHandler onCancel = (_, e) =>
        {
            if (!cts.IsCancellationRequested)
            {
                e.Cancel = true; // first Ctrl+C: stop cleanly; a second one kills the process
                Cancel(ExitCodes.Cancelled);
            }
        };
        Console.CancelKeyPress += onCancel;
        // SIGTERM (kill, systemd, a container's stop) takes Ctrl+C's path; a second one ends the process at once.
        using var onTerm = PosixSignalRegistration.Create(PosixSignal.SIGTERM, context =>
        {
            if (!cts.IsCancellationRequested)
            {
                context.Cancel = true;
                Cancel(ExitCodes.Terminated);
            }
        });
        int code;
        try
        {
            code = body(cts.Token);
        }
        catch (Exception e)
        {
            string message;
            (code, message) = Classify(e);
            if (code != ExitCodes.Cancelled)
            {
                Console.Error.WriteLine(message);
                if (verbose)
                    Console.Error.WriteLine(e.ToString());
                else if (code == ExitCodes.Failure && e is not (ProbeToolVersionException or DllNotFoundException or ProbeTool.Rendering.RenderingException))
                    Console.Error.WriteLine("(run with --verbose for the stack trace)");
                return code;
            }
            if (verbose)
                Console.Error.WriteLine(e.ToString());
        }
        finally
        {
            Console.CancelKeyPress -= onCancel;
        }
        if (code != ExitCodes.Cancelled)
            return code;
        // Cancelled: by a signal (its own code), or without one (the native side's cancel, 130).
        Console.Error.WriteLine(signalled switch
        {
            ExitCodes.Terminated => "cancelled (SIGTERM)",
            ExitCodes.Cancelled => "cancelled (SIGINT)",
            _ => "cancelled",
        });
        return signalled == 0 ? ExitCodes.Cancelled : signalled;
    }

    private static (int code, string message) Classify(Exception e) => e switch
    {
        UserErrorException u => (ExitCodes.UserError, $"error: {u.Message}"),
        ProbeTool.CalibrationReports.CalibrationReportException r => (ExitCodes.UserError, $"error: {r.Message}"),
        OperationCanceledException => (ExitCodes.Cancelled, "cancelled"),
        OperationCanceledByUserException => (ExitCodes.Cancelled, "cancelled"),
        ProbeToolInternalException p => (ExitCodes.Failure, $"internal error in libprobetool: {p.Message}"),
        ProbeToolException p => (ExitCodes.UserError, $"error: {p.Message}"),
        ProbeToolVersionException v => (ExitCodes.Failure, $"error: {v.Message}"),
        DllNotFoundException d => (ExitCodes.Failure, $"error: {d.Message}"),
        ProbeTool.Rendering.RenderingException r => (ExitCodes.Failure, $"error: {r.Message}"),
        // A managed writer's missing folder or full disk (AtomicFile names the file).
        IOException io => (ExitCodes.UserError, $"error: {io.Message}"),
        // A folder without write permission ("Access to the path '...' is denied.").
        UnauthorizedAccessException ua => (ExitCodes.UserError, $"error: {ua.Message}"),
        _ => (ExitCodes.Failure, $"internal error: {e.GetType().Name}: {e.Message}"),
    };
}
