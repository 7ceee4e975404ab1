using Spectre.Console;

namespace ProbeTool.Cli;

/// <summary>
/// Shows the progress of long work: a Spectre.Console progress bar when stdout is an
/// interactive terminal, otherwise plain lines on stderr (one per stage and per 10 %).
/// </summary>
internal static class ProgressDisplay
{
    /// <summary>True when a live progress bar can be drawn.</summary>
    public static bool Interactive =>
        !Console.IsOutputRedirected && AnsiConsole.Profile.Capabilities.Interactive;

    /// <summary>Runs <paramref name="work"/>, giving it a synchronous progress sink.</summary>
    public static void Run(string title, Action<IProgress<(double Fraction, string Stage)>> work)
    {
        if (Interactive)
        {
            AnsiConsole.Progress()
                .AutoClear(false)
                .Columns(new TaskDescriptionColumn(), new ProgressBarColumn(), new PercentageColumn(),
                         new ElapsedTimeColumn(), new RemainingTimeColumn(), new SpinnerColumn())
                .Start(ctx =>
                {
                    var task = ctx.AddTask(Markup.Escape(title), maxValue: 1.0);
                    work(new Sink((fraction, stage) =>
                    {
                        task.Description = Markup.Escape($"{title}: {stage}");
                        task.Value = Math.Clamp(fraction, 0, 1);
                    }));
                    task.Value = 1.0;
                    task.StopTask();
                });
        }
        else
        {
            string? lastStage = null;
            int lastDecile = -1;
            work(new Sink((fraction, stage) =>
            {
                int decile = (int)Math.Floor(Math.Clamp(fraction, 0, 1) * 10);
                if (stage != lastStage || decile != lastDecile)
                {
                    Console.Error.WriteLine($"{title}: {stage} {Math.Clamp(fraction, 0, 1) * 100:0}%");
                    lastStage = stage;
                    lastDecile = decile;
                }
            }));
        }
    }

    /// <summary>An <see cref="IProgress{T}"/> that reports synchronously (unlike <see cref="Progress{T}"/>).</summary>
    private sealed class Sink(Action<double, string> report) : IProgress<(double Fraction, string Stage)>
    {
        public void Report((double Fraction, string Stage) value) => report(value.Fraction, value.Stage);
    }
}
