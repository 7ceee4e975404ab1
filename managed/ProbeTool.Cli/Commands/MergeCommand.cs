using System.CommandLine;
using System.Diagnostics;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool merge</c>: merges a static exposure bracket (a folder of frames with frames.json)
/// into one linear HDR image, written as an EXR with the exposures and the response in its header.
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

    public Command Build()
    {
        var command = new Command("merge", "Merge a static exposure bracket into linear HDR radiance (EXR).");
        foreach (Option o in new Option[] { _input, _out, _response, _clipped })
            command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, _ => Execute(parse)));
        return command;
    }

    private int Execute(ParseResult parse)
    {
        string input = Inputs.ExistingFolderWithFramesJson("--input", parse.GetValue(_input)!);
        string? response = parse.GetValue(_response) is string r ? Inputs.ExistingFile("--response", r) : null;
        string outPath = Path.GetFullPath(parse.GetValue(_out)!);
        string? clipped = parse.GetValue(_clipped) is string c ? Path.GetFullPath(c) : null;
        var watch = Stopwatch.StartNew();
        var report = Inputs.Native(response is null ? $"--input {input}" : $"--input {input} --response {response}",
                                   () => Hdr.Merge(input, outPath, response, clipped));
        watch.Stop();
        Console.WriteLine($"frames:      {report.FrameCount}, exposures {Inputs.F(report.MinExposureS)} .. {Inputs.F(report.MaxExposureS)} s");
        Console.WriteLine(report.ResponseSource switch
        {
            ResponseSource.File => $"response:    {response}",
            ResponseSource.FramesJson => "response:    frames.json's",
            _ => "response:    none given and frames.json names none: the sRGB curve was ASSUMED",
        });
        Console.WriteLine($"clipped:     {report.ClippedPixels} pixels clipped at every exposure (their radiance is a lower bound)");
        Console.WriteLine($"unmeasured:  {report.UnmeasuredPixels} pixels near-black at every exposure");
        Console.WriteLine($"max:         {Inputs.F(report.MaxRadiance)} (radiance unit of docs/conventions.md)");
        Console.WriteLine($"merged:      {outPath}");
        if (clipped is not null)
            Console.WriteLine($"clipped map: {clipped}");
        Console.WriteLine($"time:        {Inputs.F(watch.Elapsed.TotalMilliseconds, "0")} ms");
        return ExitCodes.Ok;
    }
}
