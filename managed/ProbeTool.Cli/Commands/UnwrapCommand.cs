using System.CommandLine;
using System.Diagnostics;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool unwrap</c>: unwraps the mirror ball of one frame into a world environment map
/// (equirectangular EXR in the marker frame) and, optionally, its confidence map.
/// </summary>
internal sealed class UnwrapCommand : ICliCommand
{
    private readonly Option<string> _frame = new("--frame") { Description = "The camera frame: an 8-bit PNG, JPEG or TIFF, RGB, grey (taken as RGB) or RGBA (alpha ignored) (docs/formats.md#photographs).", HelpName = "IMAGE", Required = true };
    private readonly Option<string> _camera = new("--camera") { Description = "mrcal camera model of the frame.", HelpName = "FILE.cameramodel", Required = true };
    private readonly Option<string> _rig = new("--rig") { Description = "rig.json of the tag and sphere.", HelpName = "rig.json", Required = true };
    private readonly Option<string> _pose = new("--pose")
    {
        Description = "poses.json: {\"poses\":[{\"file\":...,\"R_cm\":[9],\"t_cm_m\":[3]}]} (T_cm, marker to camera).",
        HelpName = "POSES.json",
        Required = true,
    };
    private readonly Option<int> _index = new("--index")
    {
        Description = "Which entry of poses.json is the frame's [default: the entry whose \"file\" is the frame's name].",
        HelpName = "I",
    };
    private readonly Option<double> _exposure = new("--exposure-s") { Description = "Exposure time of the frame, seconds [default: the plugin's].", HelpName = "T" };
    private readonly Option<int> _height = new("--height") { Description = "Rows of the environment map (width 2 x height) [default: the plugin's].", HelpName = "H" };
    private readonly Option<string> _out = new("--out") { Description = "Output environment map (linear RGB EXR).", HelpName = "env.exr", Required = true };
    private readonly Option<string?> _confidence = new("--confidence") { Description = "Also write the confidence map (1-channel EXR, [0,1]).", HelpName = "conf.exr" };

    public Command Build()
    {
        var command = new Command("unwrap", "Unwrap the mirror ball of one frame into a world environment map.");
        foreach (Option o in new Option[] { _frame, _camera, _rig, _pose, _index, _exposure, _height, _out, _confidence })
            command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, _ => Execute(parse)));
        return command;
    }

    private int Execute(ParseResult parse)
    {
        string framePath = parse.GetValue(_frame)!;
        Inputs.ExistingFile("--frame", framePath);
        string posesPath = parse.GetValue(_pose)!;
        var poses = PosesFile.Load("--pose", posesPath);

        PoseEntry entry;
        if (Inputs.Given(parse, _index) is int index)
        {
            Inputs.Require(index >= 0 && index < poses.Count,
                           $"--index {index}: {posesPath} holds {poses.Count} poses (0..{poses.Count - 1})");
            entry = poses[index];
        }
        else
        {
            string name = Path.GetFileName(framePath);
            var matches = poses.Where(p => p.File is not null && Path.GetFileName(p.File) == name).ToList();
            Inputs.Require(matches.Count == 1, matches.Count == 0
                ? $"--pose {posesPath}: no entry has \"file\": \"{name}\"; give --index"
                : $"--pose {posesPath}: {matches.Count} entries have \"file\": \"{name}\"; give --index");
            entry = matches[0];
        }
        if (entry.File is not null && Path.GetFileName(entry.File) != Path.GetFileName(framePath))
            Console.Error.WriteLine($"warning: poses[{entry.Index}] is for {entry.File}, the frame is {Path.GetFileName(framePath)}");

        using var frame = Inputs.Load("--frame", framePath, NativeImage.Load);
        using var camera = Inputs.Load("--camera", parse.GetValue(_camera)!, CameraModel.Load);
        var rig = Inputs.Load("--rig", parse.GetValue(_rig)!, Rig.Load);

        var options = new UnwrapOptions();
        if (Inputs.Given(parse, _exposure) is double exposure)
        {
            Inputs.Require(exposure > 0, $"--exposure-s {Inputs.F(exposure)}: must be > 0 seconds");
            options = options with { ExposureS = exposure };
        }
        if (Inputs.Given(parse, _height) is int height)
        {
            Inputs.Require(height >= 2, $"--height {height}: must be at least 2 rows");
            options = options with { EnvHeight = height };
        }

        string outPath = Path.GetFullPath(parse.GetValue(_out)!);
        string? confPath = parse.GetValue(_confidence) is string c ? Path.GetFullPath(c) : null;

        var watch = Stopwatch.StartNew();
        var (env, conf) = Inputs.Native("unwrap",
                                        () => Unwrap.Run(frame, camera, rig, entry.Pose, options));
        watch.Stop();
        using (env)
        using (conf)
        {
            Inputs.Native($"--out {outPath}", () => { env.Save(outPath); return 0; });
            if (confPath is not null)
                Inputs.Native($"--confidence {confPath}", () => { conf.Save(confPath); return 0; });

            float[] weights = conf.ReadFloats();
            double covered = weights.Count(w => w > 0) / (double)Math.Max(1, weights.Length);
            Console.WriteLine($"frame:       {Path.GetFullPath(framePath)} (pose {entry.Index})");
            Console.WriteLine($"environment: {outPath} ({env.Width}x{env.Height})");
            if (confPath is not null)
                Console.WriteLine($"confidence:  {confPath}");
            Console.WriteLine($"coverage:    {Inputs.F(100 * covered, "0.0")} % of texels with confidence > 0");
            Console.WriteLine($"time:        {Inputs.F(watch.Elapsed.TotalMilliseconds, "0.0")} ms");
        }
        return ExitCodes.Ok;
    }
}
