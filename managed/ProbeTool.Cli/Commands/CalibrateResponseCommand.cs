using System.CommandLine;
using System.Diagnostics;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool calibrate response</c>: recovers the camera's response curve per channel from a
/// static exposure bracket (a folder of frames with frames.json) and writes response.json.
/// </summary>
internal sealed class CalibrateResponseCommand : ICliCommand
{
    private readonly Option<string> _input = new("--input")
    {
        Description = "Folder with frames.json and its 8-bit frames: one static scene at several exposures.",
        HelpName = "DIR",
        Required = true,
    };
    private readonly Option<string> _out = new("--out") { Description = "Output response.json.", HelpName = "response.json", Required = true };
    private readonly Option<double> _smoothness = new("--smoothness") { Description = "Weight of the curve's smoothness term [default: the plugin's].", HelpName = "L" };
    private readonly Option<int> _samples = new("--samples-per-bin") { Description = "Sample pixels per code bin and frame [default: the plugin's].", HelpName = "N" };

    public Command Build()
    {
        var command = new Command("response", "Recover the camera's response curve from a static exposure bracket (Debevec-Malik).");
        foreach (Option o in new Option[] { _input, _out, _smoothness, _samples })
            command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, _ => Execute(parse)));
        return command;
    }

    private int Execute(ParseResult parse)
    {
        string input = Inputs.ExistingFolderWithFramesJson("--input", parse.GetValue(_input)!);
        string outPath = Path.GetFullPath(parse.GetValue(_out)!);
        var options = new ResponseCalibrationOptions();
        if (Inputs.Given(parse, _smoothness) is double s)
        {
            Inputs.Require(s > 0 && double.IsFinite(s), $"--smoothness {Inputs.F(s)}: must be > 0");
            options = options with { Smoothness = s };
        }
        if (Inputs.Given(parse, _samples) is int n)
        {
            Inputs.Require(n >= 1, $"--samples-per-bin {n}: must be >= 1");
            options = options with { SamplesPerBin = n };
        }
        var watch = Stopwatch.StartNew();
        var report = Inputs.Native($"--input {input}", () => Hdr.CalibrateResponse(input, outPath, options));
        watch.Stop();
        var curve = Hdr.LoadResponse(outPath);
        Console.WriteLine($"frames:      {report.FrameCount} ({input})");
        Console.WriteLine($"samples:     R {report.Samples[0]}, G {report.Samples[1]}, B {report.Samples[2]}");
        Console.WriteLine($"rms (ln):    R {Inputs.F(report.RmsLogResidual[0], "0.000")}, G {Inputs.F(report.RmsLogResidual[1], "0.000")}, B {Inputs.F(report.RmsLogResidual[2], "0.000")}");
        Console.WriteLine($"code 128:    R {Inputs.F(curve[0][128], "0.0000")}, G {Inputs.F(curve[1][128], "0.0000")}, B {Inputs.F(curve[2][128], "0.0000")} linear (code 255 = 1)");
        Console.WriteLine($"response:    {outPath}");
        Console.WriteLine($"time:        {Inputs.F(watch.Elapsed.TotalMilliseconds, "0")} ms");
        return ExitCodes.Ok;
    }
}
