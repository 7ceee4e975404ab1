using System.CommandLine;
using ProbeTool.CalibrationReports;

namespace ProbeTool.Cli.Commands;

/// <summary><c>probetool chart</c>: charts of benchmark output. Subcommands: <c>calibration</c>, <c>soak</c>.</summary>
internal sealed class ChartCommand : ICliCommand
{
    public Command Build()
    {
        var command = new Command("chart", "Chart benchmark results (PNG).");
        command.Subcommands.Add(new ChartCalibrationCommand().Build());
        command.Subcommands.Add(new ChartSoakCommand().Build());
        return command;
    }
}

/// <summary>
/// <c>probetool chart calibration</c>: accuracy and solve time against the number of views and
/// the corner noise, from <c>pt_calibration_bench --csv</c>.
/// </summary>
internal sealed class ChartCalibrationCommand : ICliCommand
{
    private readonly Option<string> _csv = new("--csv") { Description = "The CSV of pt_calibration_bench --csv.", HelpName = "FILE", Required = true };
    private readonly Option<string> _out = new("--out") { Description = "Folder for the calibration_*.png charts.", HelpName = "DIR", Required = true };

    public Command Build()
    {
        var command = new Command("calibration", "Chart intrinsics and sphere accuracy and solve time against views and noise (pt_calibration_bench --csv).");
        command.Options.Add(_csv);
        command.Options.Add(_out);
        command.SetAction(parse => CommandRunner.Run(parse, _ =>
        {
            var rows = CalibrationBenchCharts.Read(Inputs.ExistingFile("--csv", parse.GetValue(_csv)!));
            foreach (string f in CalibrationBenchCharts.Write(rows, Path.GetFullPath(parse.GetValue(_out)!)))
                Console.WriteLine($"wrote: {f}");
            return ExitCodes.Ok;
        }));
        return command;
    }
}

/// <summary>
/// <c>probetool chart soak</c>: the soaks' resident memory against the frames processed, one line per CSV the soak
/// tests write (PROBETOOL_SOAK_CSV; columns frame, rss_kib, fds, threads, then any others; docs/formats.md#soak-csv).
/// </summary>
internal sealed class ChartSoakCommand : ICliCommand
{
    private readonly Option<string[]> _csv = new("--csv")
    {
        Description = "A soak CSV (frame,rss_kib,fds,threads[,...]); repeat for one line per run, labelled by the file name.",
        HelpName = "FILE",
        Required = true,
        AllowMultipleArgumentsPerToken = true,
    };
    private readonly Option<string> _out = new("--out") { Description = "The chart to write (PNG).", HelpName = "FILE.png", Required = true };

    public Command Build()
    {
        var command = new Command("soak", "Chart resident memory against frames, one line per soak CSV (the soak tests' output).");
        command.Options.Add(_csv);
        command.Options.Add(_out);
        command.SetAction(parse => CommandRunner.Run(parse, _ =>
        {
            var plot = new ScottPlot.Plot();
            double top = 0;
            foreach (string given in parse.GetValue(_csv)!)
            {
                var rows = Read(Inputs.ExistingFile("--csv", given));
                var line = plot.Add.Scatter(rows.Select(r => r.frame).ToArray(), rows.Select(r => r.rssMiB).ToArray());
                line.LegendText = Path.GetFileNameWithoutExtension(given);
                line.LineWidth = 2;
                line.MarkerSize = 3;
                top = Math.Max(top, rows.Max(r => r.rssMiB));
            }
            plot.Title("Soak: resident memory against frames");
            plot.XLabel("frames processed");
            plot.YLabel("resident memory, MiB");
            plot.Axes.SetLimitsY(0, top * 1.15);
            plot.ShowLegend(ScottPlot.Alignment.LowerRight);
            string outPath = Path.GetFullPath(parse.GetValue(_out)!);
            AtomicFile.Write(outPath, temporary => plot.SavePng(temporary, 900, 450));
            Console.WriteLine($"wrote: {outPath}");
            return ExitCodes.Ok;
        }));
        return command;
    }

    private static List<(double frame, double rssMiB)> Read(string csv)
    {
        var rows = File.ReadAllLines(csv).Skip(1).Where(l => l.Length > 0).Select((l, i) =>
        {
            string[] f = l.Split(',');
            if (f.Length < 4 || !double.TryParse(f[0], System.Globalization.CultureInfo.InvariantCulture, out double frame) ||
                !double.TryParse(f[1], System.Globalization.CultureInfo.InvariantCulture, out double rss))
                throw new UserErrorException($"{csv}: line {i + 2}: expected frame,rss_kib,fds,threads");
            return (frame, rssMiB: rss / 1024.0);
        }).ToList();
        if (rows.Count == 0) throw new UserErrorException($"{csv}: no rows");
        return rows;
    }
}
