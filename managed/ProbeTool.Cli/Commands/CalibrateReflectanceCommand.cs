using System.CommandLine;
using ProbeTool.CalibrationReports;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool calibrate reflectance</c>: the sphere's RGB reflectance from the tag's own
/// reflection (its white border seen directly and in the mirror), written into rig.json.
/// </summary>
internal sealed class CalibrateReflectanceCommand : ICliCommand
{
    private readonly Option<string> _input = new("--input")
    {
        Description = "Frames folder (frames.json with exposures, docs/formats.md#framesjson) filmed low over the tag, close to the sphere.",
        HelpName = "DIR",
        Required = true,
    };
    private readonly Option<string> _camera = new("--camera") { Description = "mrcal camera model of the frames.", HelpName = "cam.cameramodel", Required = true };
    private readonly Option<string> _rig = new("--rig") { Description = "rig.json with the sphere already calibrated (calibrate sphere).", HelpName = "rig.json", Required = true };
    private readonly Option<string> _out = new("--out") { Description = "rig.json to write, with the measured reflectance (may be the --rig file).", HelpName = "rig.json", Required = true };
    private readonly Option<string?> _response = new("--response") { Description = "response.json [default: frames.json's response, else sRGB].", HelpName = "response.json" };
    private readonly Option<string?> _report = new("--report") { Description = "Folder for report.json and report.md.", HelpName = "DIR" };

    public Command Build() =>
        CalibrateCommand.Subcommand("reflectance", "Measure the sphere's RGB reflectance from the tag's reflection in it.", Execute,
                                    _input, _camera, _rig, _out, _response, _report);

    private int Execute(ParseResult parse, CancellationToken token)
    {
        string input = Path.GetFullPath(parse.GetValue(_input)!);
        Inputs.Require(Directory.Exists(input), $"--input {input}: folder not found");
        Inputs.Require(File.Exists(Path.Combine(input, "frames.json")), $"--input {input}: no frames.json (docs/formats.md#framesjson)");
        using var camera = Inputs.Load("--camera", parse.GetValue(_camera)!, CameraModel.Load);
        var rig = Inputs.Load("--rig", parse.GetValue(_rig)!, Rig.Load);
        string? response = parse.GetValue(_response) is string rp ? Inputs.ExistingFile("--response", rp) : null;
        string outPath = Path.GetFullPath(parse.GetValue(_out)!);
        var (reportDir, reportJson) = CalibrateCommand.ReportPaths(parse, _report);

        ReflectanceCalibrationResult? result = null;
        ProgressDisplay.Run("calibrate reflectance", progress =>
            result = Inputs.Native($"calibrate reflectance (--input {input}, --camera, --rig)",
                                   () => Calibration.CalibrateReflectance(input, camera, rig, response, reportJson, null, progress, token)));
        var res = result!;
        Inputs.Native($"--out {outPath}", () => { res.Rig.Save(outPath); return 0; });
        string F(double v, string f = "0.0000") => Inputs.F(v, f);
        string Rgb(Rgb c, string f = "0.0000") => $"({F(c.R, f)}, {F(c.G, f)}, {F(c.B, f)})";
        string source = res.ResponseSource switch
        {
            ResponseSource.File => "the --response file",
            ResponseSource.FramesJson => "frames.json's",
            _ => "sRGB (assumed: frames.json names none)",
        };
        var lines = new List<string>
        {
            $"reflectance: {Rgb(res.Reflectance)} linear RGB (was {Rgb(rig.SphereReflectance)})",
            $"border:      {Rgb(res.DirectRgb, "0.000")} directly, {Rgb(res.MirrorRgb, "0.000")} in the mirror",
            $"pixels:      {res.DirectPixels} direct, {res.MirrorPixels} in the mirror, over {res.Cells} border cells",
            $"views:       {res.ViewsUsed} used, {res.ViewsRejected} skipped (see the report)" +
                (res.ViewSpread is Rgb s ? $"; {res.ViewsMeasured} measured alone, spread {Rgb(s)}" : ""),
            $"response:    {source}",
            $"time:        {F(1e3 * res.TimeS, "0.0")} ms",
            $"output:      {outPath}",
        };
        foreach (string line in lines)
            Console.WriteLine(line);
        if (reportDir is not null)
        {
            CalibrationReport.WriteReflectance(reportDir);
            Console.WriteLine($"report:      {Path.Combine(reportDir, "report.md")}");
        }
        return ExitCodes.Ok;
    }
}
