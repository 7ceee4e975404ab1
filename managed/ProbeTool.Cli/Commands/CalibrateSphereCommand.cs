using System.CommandLine;
using ProbeTool.CalibrationReports;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool calibrate sphere</c>: the sphere's centre in the marker frame and its radius from
/// photos of the tag and the sphere from several directions (Ceres), written into rig.json. A rig with a
/// second_sphere (two spheres) gets both balls from the same photos.
/// </summary>
internal sealed class CalibrateSphereCommand : ICliCommand
{
    private readonly Option<string> _input = new("--input") { Description = "Folder of photos (8-bit .png, .jpg, .tif) of the tag and the sphere.", HelpName = "DIR", Required = true };
    private readonly Option<string> _camera = new("--camera") { Description = "mrcal camera model of the photos.", HelpName = "cam.cameramodel", Required = true };
    private readonly Option<string> _rig = new("--rig")
    {
        Description = "rig.json: the tag, and the sphere roughly where it is (within --guess-tolerance-m). With a second_sphere, both balls are calibrated from the same photos.",
        HelpName = "rig.json",
        Required = true,
    };
    private readonly Option<string> _out = new("--out") { Description = "rig.json to write, with the calibrated sphere (may be the --rig file).", HelpName = "rig.json", Required = true };
    private readonly Option<string?> _report = new("--report") { Description = "Folder for report.json and report.md (two spheres: the second ball's in DIR/second_sphere).", HelpName = "DIR" };
    private readonly Option<double> _radius = new("--radius-m") { Description = "The sphere's radius when known, metres [default: solved].", HelpName = "R" };
    private readonly Option<double> _secondRadius = new("--second-radius-m") { Description = "Two spheres: the second ball's radius when known, metres [default: solved].", HelpName = "R" };
    private readonly Option<int> _holdout = new("--holdout-every") { Description = "Leave every n-th view out of the fit to validate it [default: none].", HelpName = "N" };
    private readonly Option<double> _tolerance = new("--guess-tolerance-m")
    {
        Description = "How far the --rig sphere's centre may be off, metres: its rim is searched that far around the predicted outline [default: 0.025].",
        HelpName = "M",
    };

    public Command Build() =>
        CalibrateCommand.Subcommand("sphere", "Calibrate the sphere's offset from the tag and its radius (Ceres).", Execute,
                                    _input, _camera, _rig, _out, _report, _radius, _secondRadius, _holdout, _tolerance);

    private int Execute(ParseResult parse, CancellationToken token)
    {
        var files = CalibrateCommand.ImagesIn("--input", parse.GetValue(_input)!);
        using var camera = Inputs.Load("--camera", parse.GetValue(_camera)!, CameraModel.Load);
        var rig = Inputs.Load("--rig", parse.GetValue(_rig)!, Rig.Load);
        var options = new SphereCalibrationOptions();
        if (Inputs.Given(parse, _radius) is double radius)
        {
            Inputs.Require(radius > 0, $"--radius-m {Inputs.F(radius)}: must be > 0 metres");
            options = options with { RadiusM = radius };
        }
        if (Inputs.Given(parse, _holdout) is int every)
        {
            Inputs.Require(every >= 2, $"--holdout-every {every}: must be >= 2");
            options = options with { HoldoutEvery = every };
        }
        if (Inputs.Given(parse, _tolerance) is double tolerance)
        {
            Inputs.Require(tolerance > 0 && tolerance <= 0.5, $"--guess-tolerance-m {Inputs.F(tolerance)}: must be in (0, 0.5] metres");
            options = options with { GuessToleranceM = tolerance };
        }
        double secondRadius = 0;
        if (Inputs.Given(parse, _secondRadius) is double r2)
        {
            Inputs.Require(rig.SecondSphere is not null, "--second-radius-m: the --rig has no second_sphere");
            Inputs.Require(r2 > 0, $"--second-radius-m {Inputs.F(r2)}: must be > 0 metres");
            secondRadius = r2;
        }
        string outPath = Path.GetFullPath(parse.GetValue(_out)!);
        var (reportDir, reportJson) = CalibrateCommand.ReportPaths(parse, _report);
        if (rig.SecondSphere is not null)
            return ExecuteTwoSpheres(files, camera, rig, options, secondRadius, outPath, reportDir, reportJson, token);

        SphereCalibrationResult? result = null;
        ProgressDisplay.Run("calibrate sphere", progress =>
        {
            result = Inputs.Native("calibrate sphere (--input, --camera, --rig)",
                                   () => Calibration.CalibrateSphere(files, camera, rig, reportJson, options, progress, token));
            if (reportDir is not null)
            {
                progress.Report((1.0, "drawing the report"));
                CalibrationReport.WriteSphere(reportDir);
            }
        });
        var res = result!;
        Inputs.Native($"--out {outPath}", () => { res.Rig.Save(outPath); return 0; });
        var lines = BallLines("", res, options.RadiusM > 0);
        lines.Add($"output:      {outPath}");
        foreach (string line in lines)
            Console.WriteLine(line);
        if (reportDir is not null)
            Console.WriteLine($"report:      {Path.Combine(reportDir, "report.md")}");
        return ExitCodes.Ok;
    }

    // One ball's summary lines, each label prefixed (two spheres: "first " / "second ").
    private static List<string> BallLines(string ball, SphereCalibrationResult res, bool radiusGiven)
    {
        string F(double v, string f = "0.000") => Inputs.F(v, f);
        string Label(string name) => (ball + name + ":").PadRight(ball.Length + 13);
        var c = res.CenterM;
        var s = res.CenterSigmaMm;
        var lines = new List<string>
        {
            $"{Label("centre")}({F(1e3 * c.X, "0.00")}, {F(1e3 * c.Y, "0.00")}, {F(1e3 * c.Z, "0.00")}) mm in the marker frame, 1-sigma ({F(s.X)}, {F(s.Y)}, {F(s.Z)}) mm",
            radiusGiven
                ? $"{Label("radius")}{F(1e3 * res.RadiusM, "0.00")} mm (given)"
                : $"{Label("radius")}{F(1e3 * res.RadiusM, "0.00")} mm, 1-sigma {F(res.RadiusSigmaMm)} mm",
            $"{Label("views")}{res.ViewsUsed} used, {res.ViewsRejected} skipped (see the report); directions span {F(res.SpreadDeg, "0.0")} deg",
            $"{Label("residuals")}tag {F(res.TagRmsPx)} px, silhouette {F(res.EdgeRmsPx)} px" +
                (res.HeldoutEdgeRmsPx >= 0 ? $", held-out silhouette {F(res.HeldoutEdgeRmsPx)} px" : ""),
            $"{Label("time")}{F(1e3 * res.TimeS, "0.0")} ms (solve)",
        };
        foreach (string why in res.Rejected)
            lines.Add($"{Label("skipped")}{why}");
        return lines;
    }

    // Two spheres: both balls from the same photos; the second ball's report in DIR/second_sphere.
    private static int ExecuteTwoSpheres(List<string> files, CameraModel camera, Rig rig, SphereCalibrationOptions options,
                                         double secondRadius, string outPath, string? reportDir, string? reportJson,
                                         CancellationToken token)
    {
        string? secondDir = reportDir is null ? null : Path.Combine(reportDir, "second_sphere");
        if (secondDir is not null) Directory.CreateDirectory(secondDir);
        string? secondJson = secondDir is null ? null : Path.Combine(secondDir, "report.json");
        TwoSphereCalibrationResult? result = null;
        ProgressDisplay.Run("calibrate sphere (two spheres)", progress =>
        {
            result = Inputs.Native("calibrate sphere (--input, --camera, --rig)",
                                   () => Calibration.CalibrateTwoSpheres(files, camera, rig, reportJson, secondJson, options,
                                                                         secondRadius, progress, token));
            if (reportDir is not null)
            {
                progress.Report((1.0, "drawing the reports"));
                CalibrationReport.WriteSphere(reportDir);
                CalibrationReport.WriteSphere(secondDir!);
            }
        });
        var res = result!;
        Inputs.Native($"--out {outPath}", () => { res.Rig.Save(outPath); return 0; });
        var lines = BallLines("first ", res.First, options.RadiusM > 0);
        lines.AddRange(BallLines("second ", res.Second, secondRadius > 0));
        double baseline = (res.First.CenterM - res.Second.CenterM).Length;
        lines.Add($"baseline:    {Inputs.F(1e3 * baseline, "0.00")} mm between the centres");
        lines.Add($"output:      {outPath}");
        foreach (string line in lines)
            Console.WriteLine(line);
        if (reportDir is not null)
            Console.WriteLine($"report:      {Path.Combine(reportDir, "report.md")}, {Path.Combine(secondDir!, "report.md")}");
        return ExitCodes.Ok;
    }
}
