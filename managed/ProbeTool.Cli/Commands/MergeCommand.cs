using System.CommandLine;
using System.Diagnostics;
using System.Text.Json;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool merge</c>: merges a static exposure bracket (a folder of frames with frames.json)
/// into one linear HDR image, written as an EXR with the exposures and the response in its header;
/// with <c>--directions</c>, merges the frames' unwrapped world maps instead (each at its own pose,
/// so a moving camera does not ghost) and reports the lights that clip at every exposure.
/// </summary>
internal sealed class MergeCommand : ICliCommand
{
    private readonly Option<string> _input = new("--input")
    {
        Description = "Folder with frames.json and its 8-bit frames: one static camera at several exposures.",
        HelpName = "DIR",
        Required = true,
    };
    private readonly Option<string> _out = new("--out") { Description = "Output radiance (float RGB EXR).", HelpName = "merged.exr", Required = true };
    private readonly Option<string?> _response = new("--response")
    {
        Description = "response.json of the camera [default: frames.json's response, else sRGB].",
        HelpName = "response.json",
    };
    private readonly Option<string?> _clipped = new("--clipped") { Description = "Also write the clipped mask (1-channel EXR: 1 R, 2 G, 4 B).", HelpName = "clipped.exr" };
    private readonly Option<bool> _directions = new("--directions") { Description = "Merge in the world map's direction space (the camera may move): --out is the map." };
    private readonly Option<string?> _camera = new("--camera") { Description = "With --directions: mrcal camera model [default: DIR/camera.cameramodel].", HelpName = "FILE.cameramodel" };
    private readonly Option<string?> _rig = new("--rig") { Description = "With --directions: rig.json [default: DIR/rig.json].", HelpName = "rig.json" };
    private readonly Option<string?> _pose = new("--pose")
    {
        Description = "With --directions: poses.json of the frames (T_cm; the studio's truth is DIR/truth/poses.json) " +
                      "[default: tracked from the rig's tag in each frame, carried to the frames where it does not read].",
        HelpName = "POSES.json",
    };
    private readonly Option<int> _height = new("--env-height") { Description = "With --directions: rows of the map [default: the plugin's].", HelpName = "H" };
    private readonly Option<string?> _confidence = new("--confidence") { Description = "With --directions: also write the map's confidence (1-channel EXR).", HelpName = "conf.exr" };

    public Command Build()
    {
        var command = new Command("merge", "Merge a static exposure bracket into linear HDR radiance (EXR).");
        foreach (Option o in new Option[] { _input, _out, _response, _clipped, _directions, _camera, _rig, _pose, _height, _confidence })
            command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, _ => Execute(parse)));
        return command;
    }

    private int Execute(ParseResult parse)
    {
        string input = Inputs.ExistingFolderWithFramesJson("--input", parse.GetValue(_input)!);
        string? response = parse.GetValue(_response) is string r ? Inputs.ExistingFile("--response", r) : null;
        string outPath = Path.GetFullPath(parse.GetValue(_out)!);
        if (parse.GetValue(_directions))
            return ExecuteDirections(parse, input, response, outPath);
        foreach (var o in new Option[] { _camera, _rig, _pose, _height, _confidence })
            Inputs.Require(parse.GetResult(o) is null or { Implicit: true }, $"{o.Name}: only with --directions");
        string? clipped = parse.GetValue(_clipped) is string c ? Path.GetFullPath(c) : null;
        var watch = Stopwatch.StartNew();
        var report = Inputs.Native(response is null ? $"--input {input}" : $"--input {input} --response {response}",
                                   () => Hdr.Merge(input, outPath, response, clipped));
        watch.Stop();
        Console.WriteLine($"frames:      {report.FrameCount}, exposures {Inputs.F(report.MinExposureS)} .. {Inputs.F(report.MaxExposureS)} s");
        Console.WriteLine(Describe(report.ResponseSource, response));
        Console.WriteLine($"clipped:     {report.ClippedPixels} pixels clipped at every exposure (their radiance is a lower bound)");
        Console.WriteLine($"unmeasured:  {report.UnmeasuredPixels} pixels near-black at every exposure");
        Console.WriteLine($"max:         {Inputs.F(report.MaxRadiance)} (radiance unit of docs/conventions.md)");
        Console.WriteLine($"merged:      {outPath}");
        if (clipped is not null)
            Console.WriteLine($"clipped map: {clipped}");
        Console.WriteLine($"time:        {Inputs.F(watch.Elapsed.TotalMilliseconds, "0")} ms");
        return ExitCodes.Ok;
    }

    private static string Describe(ResponseSource source, string? response) => source switch
    {
        ResponseSource.File => $"response:    {response}",
        ResponseSource.FramesJson => "response:    frames.json's",
        _ => "response:    none given and frames.json names none: the sRGB curve was ASSUMED",
    };

    private int ExecuteDirections(ParseResult parse, string input, string? response, string outPath)
    {
        Inputs.Require(parse.GetValue(_clipped) is null, "--clipped: not with --directions (the map's clipped lights are reported)");
        string cameraPath = parse.GetValue(_camera) ?? Path.Combine(input, "camera.cameramodel");
        string rigPath = parse.GetValue(_rig) ?? Path.Combine(input, "rig.json");
        string? posePath = parse.GetValue(_pose);
        using var camera = Inputs.Load("--camera", cameraPath, CameraModel.Load);
        var rig = Inputs.Load("--rig", rigPath, Rig.Load);
        List<Pose>? chosen = posePath is null ? null : PosesForFrames(input, posePath);
        int? height = Inputs.Given(parse, _height);
        if (height is int h)
            Inputs.Require(h >= 2, $"--env-height {h}: must be at least 2 rows");
        string? confidence = parse.GetValue(_confidence) is string c ? Path.GetFullPath(c) : null;

        var watch = Stopwatch.StartNew();
        var report = Inputs.Native($"--input {input}", () => Hdr.MergeDirections(input, camera, rig, chosen, outPath, confidence, response, height));
        watch.Stop();
        Console.WriteLine($"frames:      {report.FrameCount} ({(report.StaticCamera ? "static camera" : "moving camera")}), merged in direction space");
        Console.WriteLine(report.PosesFromTag
            ? $"poses:       from the tag: {report.TagTrackedFrames} of {report.FrameCount} frames tracked, the others carried from them"
            : $"poses:       {posePath}");
        Console.WriteLine(Describe(report.ResponseSource, response));
        Console.WriteLine($"coverage:    {Inputs.F(100 * report.Coverage, "0.0")} % of texels");
        Console.WriteLine($"clipped:     {report.ClippedTexels} texels clipped at every exposure, {report.ClippedLightCount} light(s)");
        for (int k = 0; k < report.ClippedLights.Count; k++)
        {
            var l = report.ClippedLights[k];
            string dir = $"({Inputs.F(l.Direction.X, "0.000")}, {Inputs.F(l.Direction.Y, "0.000")}, {Inputs.F(l.Direction.Z, "0.000")})";
            string bound = $"irradiance >= {Inputs.F(l.IrradianceLowerBound.R, "G4")}, {Inputs.F(l.IrradianceLowerBound.G, "G4")}, {Inputs.F(l.IrradianceLowerBound.B, "G4")}";
            string rec = l.IrradianceRecovered is Rgb r
                ? $"from the table shadow: {Inputs.F(r.R, "G4")}, {Inputs.F(r.G, "G4")}, {Inputs.F(r.B, "G4")}"
                : $"not recovered: {l.WhyNotRecovered}";
            Console.WriteLine($"  light {k}:   CLIPPED toward {dir}, {Inputs.F(l.SolidAngleSr, "G3")} sr; {bound}; {rec}");
        }
        Console.WriteLine($"map:         {outPath}");
        if (confidence is not null)
            Console.WriteLine($"confidence:  {confidence}");
        Console.WriteLine($"time:        {Inputs.F(watch.Elapsed.TotalMilliseconds, "0")} ms");
        return ExitCodes.Ok;
    }

    // One pose per frame of frames.json: by file name where poses.json names files, else in order.
    private static List<Pose> PosesForFrames(string input, string posePath)
    {
        var poses = PosesFile.Load("--pose", posePath);
        string framesJson = Path.Combine(input, "frames.json");
        List<string> files;
        try
        {
            using var doc = JsonDocument.Parse(File.ReadAllText(framesJson));
            files = doc.RootElement.GetProperty("frames").EnumerateArray().Select(f => f.GetProperty("file").GetString() ?? "").ToList();
        }
        catch (Exception e) when (e is JsonException or KeyNotFoundException or InvalidOperationException)
        {
            throw new UserErrorException($"--input {framesJson}: frames[].file unreadable ({e.Message})");
        }
        var chosen = new List<Pose>();
        for (int i = 0; i < files.Count; i++)
        {
            var byName = poses.Where(p => p.File is not null && Path.GetFileName(p.File) == Path.GetFileName(files[i])).ToList();
            if (byName.Count == 1)
                chosen.Add(byName[0].Pose);
            else if (poses.Count == files.Count && poses.All(p => p.File is null))
                chosen.Add(poses[i].Pose);
            else
                throw new UserErrorException($"--pose {posePath}: no single pose for frame {files[i]} ({byName.Count} entries name it)");
        }
        return chosen;
    }
}
