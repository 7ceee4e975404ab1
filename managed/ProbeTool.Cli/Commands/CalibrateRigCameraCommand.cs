using System.CommandLine;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool calibrate rig-camera</c>: two cameras. The environment camera's pose relative to the
/// tag, from its own frames of the tag (it stays fixed), with the solve's uncertainty, written as
/// rig.json's <c>environment_camera</c> (docs/formats.md#rigjson).
/// </summary>
internal sealed class CalibrateRigCameraCommand : ICliCommand
{
    private readonly Option<string> _input = new("--input")
    {
        Description = "Folder of the environment camera's frames (8-bit .png, .jpg, .tif) that see the tag; the camera must not move between them.",
        HelpName = "DIR",
        Required = true,
    };
    private readonly Option<string> _camera = new("--camera") { Description = "mrcal camera model of the environment camera.", HelpName = "env.cameramodel", Required = true };
    private readonly Option<string> _rig = new("--rig") { Description = "rig.json of the tag and sphere.", HelpName = "rig.json", Required = true };
    private readonly Option<string> _out = new("--out")
    {
        Description = "rig.json to write, the --rig file with environment_camera set (may be the --rig file); its camera_model names --camera relative to it.",
        HelpName = "rig.json",
        Required = true,
    };
    private readonly Option<string?> _report = new("--report") { Description = "Folder for report.json.", HelpName = "DIR" };
    private readonly Option<double> _bias = new("--corner-bias-px")
    {
        Description = "A tag corner's location error shared by every frame (the lens's blur and colour fringes at the tag), pixels, in the sigmas [default: 0.15].",
        HelpName = "PX",
    };

    public Command Build() =>
        CalibrateCommand.Subcommand("rig-camera", "Calibrate the environment camera's pose relative to the tag (two cameras; Ceres, with its uncertainty).", Execute,
                                    _input, _camera, _rig, _out, _report, _bias);

    private int Execute(ParseResult parse, CancellationToken token)
    {
        var files = CalibrateCommand.ImagesIn("--input", parse.GetValue(_input)!);
        string cameraPath = Path.GetFullPath(parse.GetValue(_camera)!);
        using var camera = Inputs.Load("--camera", cameraPath, CameraModel.Load);
        var rig = Inputs.Load("--rig", parse.GetValue(_rig)!, Rig.Load);
        var options = new RigCameraCalibrationOptions();
        if (Inputs.Given(parse, _bias) is double bias)
        {
            Inputs.Require(bias >= 0, $"--corner-bias-px {Inputs.F(bias)}: must be >= 0 pixels");
            options = options with { CornerBiasPx = bias };
        }
        string outPath = Path.GetFullPath(parse.GetValue(_out)!);
        var (reportDir, reportJson) = CalibrateCommand.ReportPaths(parse, _report);

        RigCameraCalibrationResult? result = null;
        ProgressDisplay.Run("calibrate rig-camera", progress =>
            result = Inputs.Native("calibrate rig-camera (--input, --camera, --rig)",
                                   () => Calibration.CalibrateRigCamera(files, camera, rig, reportJson, options, progress, token)));
        var res = result!;
        string relative = Path.GetRelativePath(Path.GetDirectoryName(outPath)!, cameraPath);
        var environment = res.Camera with { CameraModel = relative };
        Inputs.Native($"--out {outPath}", () => { (rig with { EnvironmentCamera = environment }).Save(outPath); return 0; });
        string F(double v, string f = "0.000") => Inputs.F(v, f);
        var c = environment.Pose.CameraCenter;
        var sp = environment.PositionSigmaMm;
        var sr = environment.RotationSigmaDeg;
        Console.WriteLine($"centre:      ({F(1e3 * c.X, "0.0")}, {F(1e3 * c.Y, "0.0")}, {F(1e3 * c.Z, "0.0")}) mm in the marker frame, 1-sigma ({F(sp.X, "0.00")}, {F(sp.Y, "0.00")}, {F(sp.Z, "0.00")}) mm");
        Console.WriteLine($"rotation:    1-sigma ({F(sr.X)}, {F(sr.Y)}, {F(sr.Z)}) deg about the camera's x, y, z");
        Console.WriteLine($"frames:      {res.FramesUsed} used, {res.Rejected.Count} skipped; corner RMS {F(res.CornerRmsPx)} px, noise {F(res.NoiseSigmaPx)} px per coordinate");
        Console.WriteLine($"time:        {F(1e3 * res.TimeS, "0.0")} ms");
        Console.WriteLine($"output:      {outPath} (environment_camera, camera_model {relative})");
        foreach (string why in res.Rejected)
            Console.WriteLine($"skipped:     {why}");
        if (reportJson is not null)
            Console.WriteLine($"report:      {reportJson}");
        return ExitCodes.Ok;
    }
}
