using System.CommandLine;
using ProbeTool.CalibrationReports;

namespace ProbeTool.Cli.Commands;

/// <summary><c>probetool chart</c>: charts of benchmark output. Subcommands: <c>calibration</c>.</summary>
internal sealed class ChartCommand : ICliCommand
{
    public Command Build()
    {
        var command = new Command("chart", "Chart benchmark results (PNG).");
        command.Subcommands.Add(new ChartCalibrationCommand().Build());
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
