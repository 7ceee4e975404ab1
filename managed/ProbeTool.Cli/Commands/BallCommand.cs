using System.CommandLine;
using System.Diagnostics;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool ball</c>: mirror-ball photographs without a tag (a bracket, hand-held or cut by
/// hand) into an HDR environment map in the camera's frame W, with the outputs of
/// docs/formats.md#ball-outputs.
/// </summary>
internal sealed class BallCommand : ICliCommand
{
    private readonly Option<string[]> _images = new("--images")
    {
        Description = "Photos of the ball (JPEG, PNG, 8/16-bit TIFF, camera RAW: DNG, CR2, NEF, ARW): files or globs (quote them: \"ball/*.jpg\"). " +
                      "Several files are an exposure bracket; where their exposures start again, the rest is tried as a second view " +
                      "from another side (it is one when its map is turned by more than 15 deg: it then fills the blind spot).",
        HelpName = "GLOB|FILE",
        Required = true,
        AllowMultipleArgumentsPerToken = true,
    };
    private readonly Option<string[]> _back = new("--back")
    {
        Description = "A second set from another side of the same ball: aligned by rotation on the overlap, it fills the blind spot " +
                      "[default: the blind spot stays empty, confidence 0].",
        HelpName = "GLOB|FILE",
        AllowMultipleArgumentsPerToken = true,
    };
    private readonly Option<string> _out = new("--out") { Description = "Output folder (created).", HelpName = "DIR", Required = true };
    private readonly Option<string?> _exposures = new("--exposure-s")
    {
        Description = "Exposure time of each image in seconds, in order (--images then --back), for files without EXIF [default: EXIF's].",
        HelpName = "T1,T2,...",
    };
    private readonly Option<string[]> _ball = new("--ball")
    {
        Description = "The ball's circle in pixels, (0,0) the centre of the top-left pixel: given once for all images or once per image; " +
                      "it replaces the search and is refined on the rim.",
        HelpName = "CX,CY,R",
    };
    private readonly Option<string?> _camera = new("--camera") { Description = "mrcal camera model of the full frames: the exact perspective unwrap.", HelpName = "FILE.cameramodel" };
    private readonly Option<double> _fov = new("--fov-deg") { Description = "Horizontal field of view of a pinhole camera, degrees: the perspective unwrap without a model.", HelpName = "F" };
    private readonly Option<string?> _response = new("--response")
    {
        Description = "srgb, linear, gamma:G, recover (Debevec-Malik on the bracket's ball pixels) or a response.json " +
                      "[default: recover with 3 or more exposures, else sRGB].",
        HelpName = "RESPONSE",
    };
    private readonly Option<double> _rotate = new("--rotate-deg") { Description = "Turn the map about W's +z (from +x toward +y), degrees.", HelpName = "AZ" };
    private readonly Option<string?> _up = new("--up") { Description = "The direction of W that is up, made +z (e.g. for a tilted camera) [default: 0,0,1].", HelpName = "X,Y,Z" };
    private readonly Option<int> _height = new("--env-height") { Description = "Rows of env.exr (width twice as many).", HelpName = "H", DefaultValueFactory = _ => 256 };
    private readonly Option<double> _reflectance = new("--reflectance") { Description = "The ball's reflectance: the map is divided by it.", HelpName = "R", DefaultValueFactory = _ => 0.8 };

    public Command Build() =>
        CommandRunner.Command("ball", "Mirror-ball photographs without a tag into an HDR environment map (env.exr, env.hdr, lighting.json).",
                              [_images, _back, _out, _exposures, _ball, _camera, _fov, _response, _rotate, _up, _height, _reflectance], Execute);

    private int Execute(ParseResult parse, CancellationToken token)
    {
        var images = CalibrateCommand.ExpandFiles("--images", parse.GetValue(_images)!);
        var back = parse.GetValue(_back) is { Length: > 0 } b ? CalibrateCommand.ExpandFiles("--back", b) : [];
        var options = new BallOptions
        {
            BackImages = back,
            ExposuresS = parse.GetValue(_exposures) is string e ? Inputs.Exposures("--exposure-s", e, int.MaxValue) : [],
            Circles = (parse.GetValue(_ball) ?? []).Select(c =>
            {
                var v = Inputs.Tuple("--ball", c, 3, "CX,CY,R");
                return new BallCircle(v[0], v[1], v[2]);
            }).ToList(),
            CameraPath = parse.GetValue(_camera) is string cam ? Inputs.ExistingFile("--camera", cam) : null,
            FovDeg = parse.GetValue(_fov),
            Response = parse.GetValue(_response) is string r ? Inputs.ResponseArgument("--response", r, keywords: true) : null,
            RotateDeg = parse.GetValue(_rotate),
            EnvHeight = parse.GetValue(_height),
            Reflectance = parse.GetValue(_reflectance),
        };
        if (parse.GetValue(_up) is string up)
        {
            var v = Inputs.Tuple("--up", up, 3, "X,Y,Z");
            options = options with { Up = new Vec3(v[0], v[1], v[2]) };
        }
        string outDir = Path.GetFullPath(parse.GetValue(_out)!);
        var watch = Stopwatch.StartNew();
        BallResult? result = null;
        ProgressDisplay.Run("ball", progress =>
        {
            result = Inputs.Native("ball", () => Ball.Process(images, outDir, options, progress, token));
        });
        watch.Stop();
        var res = result!;
        string F(double v, string f = "0.00") => Inputs.F(v, f);
        foreach (var im in res.Images)
        {
            string name = Path.GetFileName(im.File) + (im.BackSet ? " (back)" : "");
            string where = im.RadiusPx > 0
                ? $"ball at ({F(im.CenterXPx)}, {F(im.CenterYPx)}) r {F(im.RadiusPx)} px, rim rms {F(im.RimRmsPx)} px ({im.RimInliers}/{im.RimEdges} edges)"
                : "no ball";
            string exposure = $"{Inputs.F(im.ExposureS)} s ({im.ExposureSource})" + (im.Gain != 1 ? $" gain {F(im.Gain, "0.###")}" : "");
            Console.WriteLine($"{name}: {im.Width}x{im.Height}, {where}, {exposure}, {im.Camera}" +
                              (im.Used ? "" : $" -- not used: {im.Why}"));
        }
        Console.WriteLine($"mapping:     {res.Mapping}" + (res.Perspective ? "" : " (no camera known: give --camera or --fov-deg for the exact one)"));
        Console.WriteLine($"response:    {res.ResponseSource}");
        Console.WriteLine($"map:         coverage {F(100 * res.Coverage, "0.0")}% of the sphere; blind spot {res.BlindSpot}");
        Console.WriteLine($"clipped:     {res.ClippedTexels} texels ({F(res.ClippedSolidAngleSr, "0.0000")} sr) clipped at every exposure: lower bounds");
        var d = res.DominantDirection;
        Console.WriteLine($"lights:      {res.LightCount}" + (res.LightCount > 0 ? $", the brightest toward {Inputs.Direction(d)} in W" : ""));
        Console.WriteLine($"output:      {outDir}: env.exr env.hdr angular.exr confidence.exr lighting.json ball.json preview.png overlays ({F(watch.Elapsed.TotalSeconds, "0.0")} s)");
        return ExitCodes.Ok;
    }
}
