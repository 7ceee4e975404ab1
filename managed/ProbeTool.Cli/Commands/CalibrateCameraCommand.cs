using System.CommandLine;
using System.Globalization;
using ProbeTool.CalibrationReports;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool calibrate camera</c>: intrinsics and lens model from chessboard or AprilTag-grid photos (mrcal),
/// with OpenCV's calibrateCamera on the same corners as the baseline.
/// </summary>
internal sealed class CalibrateCameraCommand : ICliCommand
{
    private readonly Option<string[]> _images = new("--images")
    {
        Description = "Board photos (8-bit PNG, JPEG, TIFF): files or shell globs, quoted so that every shell passes them as written: * ? [0-9] [!x] {a,b} (\"shots/left[0-9]*.jpg\", \"{a,b}*.png\").",
        HelpName = "GLOB",
        Required = true,
        AllowMultipleArgumentsPerToken = true,
    };
    private readonly Option<string> _board = new("--board")
    {
        Description = "chessboard:COLSxROWS:SQUARE_M (inner corners, the square's edge in metres, e.g. chessboard:9x6:0.025) or " +
                      "apriltag:COLSxROWS:TAG_M[:FAMILY] (tags across and down, the black square's edge in metres, gap = edge, " +
                      "ids 0.. row by row from the top left, tag36h11 by default, e.g. apriltag:6x4:0.03).",
        HelpName = "SPEC",
        Required = true,
    };
    private readonly Option<string> _out = new("--out") { Description = "The mrcal camera model to write.", HelpName = "cam.cameramodel", Required = true };
    private readonly Option<string> _lensmodel = new("--lensmodel")
    {
        Description = "auto (the simplest model cross-validation supports) or an mrcal name: LENSMODEL_PINHOLE, _OPENCV4, _OPENCV5, _OPENCV8, _SPLINED_STEREOGRAPHIC_order=3_Nx=16_Ny=12_fov_x_deg=100.",
        HelpName = "auto|NAME",
        DefaultValueFactory = _ => "LENSMODEL_OPENCV5",
    };
    private readonly Option<string?> _report = new("--report") { Description = "Folder for report.json and report.md.", HelpName = "DIR" };
    private readonly Option<bool> _keepOutliers = new("--keep-outliers")
    {
        Description = "Fit every corner (no mrcal outlier rejection): the same problem as OpenCV's calibrateCamera.",
    };

    public Command Build() =>
        CalibrateCommand.Subcommand("camera", "Calibrate the camera's intrinsics from chessboard or AprilTag-grid photos (mrcal; OpenCV as the baseline).", Execute,
                                    _images, _board, _out, _lensmodel, _report, _keepOutliers);

    private int Execute(ParseResult parse, CancellationToken token)
    {
        var files = CalibrateCommand.ExpandFiles("--images", parse.GetValue(_images)!);
        string board = parse.GetValue(_board)!;
        string outPath = Path.GetFullPath(parse.GetValue(_out)!);
        var (reportDir, reportJson) = CalibrateCommand.ReportPaths(parse, _report);
        var options = new CameraCalibrationOptions { LensModel = parse.GetValue(_lensmodel)!, RejectOutliers = !parse.GetValue(_keepOutliers) };

        CameraCalibrationResult? result = null;
        ProgressDisplay.Run("calibrate camera", progress =>
        {
            result = Inputs.Native("calibrate camera (--images, --board, --lensmodel, --out)",
                                   () => Calibration.CalibrateCamera(files, board, outPath, reportJson, options, progress, token));
            if (reportDir is not null)
            {
                progress.Report((1.0, "drawing the report"));
                CalibrationReport.WriteCamera(reportDir);
            }
        });
        var res = result!;
        string F(double v, string f = "0.0000") => Inputs.F(v, f);
        var lines = new List<string>
        {
            $"lens model:  {res.LensModel}",
            $"views:       {res.ViewsUsed} used, {res.ViewsRejected} without the board (see the report)",
            $"rms:         {F(res.RmsPx)} px over {res.Points - res.Outliers} inlier corners ({res.Outliers} outliers); all corners {F(res.RmsAllPx)} px",
            res.OpenCvRmsPx >= 0
                ? $"opencv:      {F(res.OpenCvRmsPx)} px (cv::calibrateCamera, all corners; mrcal/opencv {F(res.RmsAllPx / res.OpenCvRmsPx)}), " +
                  $"{F(res.OpenCvInliersRmsPx)} px on mrcal's inliers (mrcal/opencv {F(res.RmsPx / res.OpenCvInliersRmsPx)})"
                : "opencv:      not run",
            $"time:        mrcal {F(1e3 * res.TimeS, "0.0")} ms, opencv {F(1e3 * res.OpenCvTimeS, "0.0")} ms",
            $"uncertainty: {F(res.CenterSigmaPx, "0.000")} px (1-sigma projection at the image centre)",
            $"output:      {outPath}",
        };
        foreach (string line in lines)
            Console.WriteLine(line);
        if (reportDir is not null)
            Console.WriteLine($"report:      {Path.Combine(reportDir, "report.md")}");
        return ExitCodes.Ok;
    }
}
