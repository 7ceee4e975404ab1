using System.CommandLine;
using ProbeTool.Cli.Demo;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool demo</c>: the main job on the embedded default. Renders studio frames of the rig
/// under a real HDRI, unwraps frame 0 with its true pose (scored against the truth) and lights a
/// virtual object with a short exposure bracket merged in direction space (one 8-bit frame clips the sun).
/// </summary>
internal sealed class DemoCommand : ICliCommand
{
    private readonly Option<string> _out = new("--out")
    {
        Description = "Output directory (created if missing).", HelpName = "DIR", DefaultValueFactory = _ => "out/demo",
    };
    private readonly Option<string> _hdri = new("--hdri")
    {
        Description = "Equirectangular EXR lighting the studio.", HelpName = "PATH", DefaultValueFactory = _ => SimulateCommand.DefaultHdri,
    };
    private readonly Option<int> _frames = new("--frames") { Description = "Studio frames to render.", HelpName = "N", DefaultValueFactory = _ => 8 };
    private readonly Option<int> _width = new("--width") { Description = "Camera width, pixels.", HelpName = "W", DefaultValueFactory = _ => 1280 };
    private readonly Option<int> _height = new("--height") { Description = "Camera height, pixels.", HelpName = "H", DefaultValueFactory = _ => 720 };
    private readonly Option<int> _envHeight = new("--env-height") { Description = "Rows of the world map (width 2 x rows).", HelpName = "H", DefaultValueFactory = _ => 128 };
    private readonly Option<int> _bracket = new("--bracket-frames")
    {
        Description = "Frames of the exposure bracket (4 stops apart, merged in direction space) that lights the object; 0 or 1: frame 0 alone.",
        HelpName = "N", DefaultValueFactory = _ => 4,
    };

    private readonly Option<bool> _ideal = new("--ideal")
    {
        Description = "Film the idealised studio (no table in the mirror, no support, no camera body, perfect lens, no white balance drift or motion blur, PNG frames, " +
                      "the ball a constant mirror instead of real chrome) instead of the realistic default.",
    };

    private readonly Option<int?> _jpegQuality = new("--jpeg-quality")
    {
        Description = "Frames (and the bracket) as JPEG of this quality (1..100) with EXIF; 0: PNG [default: 85; --ideal: 0]. " +
                      "JPEG smears the sun's pixel or two on the ball in gamma space, which costs the bracket's sun a fifth of its energy.",
        HelpName = "Q",
    };

    public Command Build()
    {
        var command = new Command("demo",
            "Run the main job on the embedded default: studio frames -> exact unwrap -> a lit virtual object over the frame.");
        foreach (Option o in new Option[] { _out, _hdri, _frames, _width, _height, _envHeight, _bracket, _ideal, _jpegQuality })
            command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, token => Execute(parse, token)));
        return command;
    }

    private int Execute(ParseResult parse, CancellationToken token)
    {
        var settings = new FirstLitFrameSettings(
            Inputs.ExistingFile("--hdri", parse.GetValue(_hdri)!), parse.GetValue(_width), parse.GetValue(_height),
            parse.GetValue(_frames), parse.GetValue(_envHeight), BracketFrames: parse.GetValue(_bracket), Ideal: parse.GetValue(_ideal),
            JpegQuality: parse.GetValue(_jpegQuality));
        Inputs.Require(settings.Width >= 16 && settings.Height >= 16, $"--width/--height {settings.Width}x{settings.Height}: must be at least 16x16");
        Inputs.Require(settings.Frames >= 1, $"--frames {settings.Frames}: must be >= 1");
        Inputs.Require(settings.EnvHeight is >= 8 and <= 4096, $"--env-height {settings.EnvHeight}: must be in 8..4096");
        Inputs.Require(settings.JpegQuality is null or (>= 0 and <= 100), $"--jpeg-quality {settings.JpegQuality}: must be 0 (PNG) or 1..100");
        Inputs.Require(settings.BracketFrames is >= 0 and <= 8, $"--bracket-frames {settings.BracketFrames}: must be in 0..8");
        string outDir = Path.GetFullPath(parse.GetValue(_out)!);

        FirstLitFrameResult? r = null;
        ProgressDisplay.Run("demo", progress => r = FirstLitFrame.Run(settings, outDir, progress, token));

        Console.WriteLine($"frames:      {settings.Frames} {(settings.Ideal ? "ideal " : "")}studio frames {settings.Width}x{settings.Height} of {Path.GetFileName(settings.Hdri)} " +
                          $"in {r!.FramesDir} ({Inputs.F(r.StudioMsPerFrame, "0")} ms per frame)");
        Console.WriteLine($"unwrap:      frame 0 with its true pose -> {r.EnvPath} ({2 * settings.EnvHeight}x{settings.EnvHeight}, " +
                          $"{Inputs.F(r.UnwrapMs, "0.0")} ms) and {Path.GetFileName(r.ConfidencePath)}");
        Console.WriteLine($"vs truth:    relative radiance error median {Inputs.F(r.MedianRelativeError, "0.000")}, " +
                          $"p95 {Inputs.F(r.P95RelativeError, "0.000")} over the {r.CoveredTexels} texels the sphere shows");
        if (r.Bracket is { } b)
            Console.WriteLine($"hdr:         {b.Frames} frames over {Inputs.F(b.StopsSpanned, "0")} stops merged in direction space -> {b.EnvPath} " +
                              $"({Inputs.F(b.MergeMs, "0")} ms), {b.LightCount} lights; vs the true map: the sun {Inputs.F(b.PeakErrorDeg, "0.00")} deg off, " +
                              $"its irradiance (10 deg cone) x{Inputs.F(b.PeakIrradianceRatio, "0.000")} (one 8-bit frame: x{Inputs.F(b.SingleFrameRatio, "0.000")})");
        Console.WriteLine($"lit frames:  {string.Join(", ", r.LitPaths.Values.Select(Path.GetFileName))} " +
                          $"({r.LightCount} lights with soft shadows, {Inputs.F(r.RenderMsPerImage, "0")} ms each on {r.GlRenderer})");
        Console.WriteLine($"output:      {outDir}");
        return ExitCodes.Ok;
    }
}
