using System.CommandLine;

namespace ProbeTool.Cli.Commands;

/// <summary><c>probetool targets</c>: printable chessboard or AprilTag grid and marker (with the sphere's footprint) at exact size.</summary>
internal sealed class TargetsCommand : ICliCommand
{
    private readonly Option<string> _out = new("--out") { Description = "Folder to write the SVG and PNG files into.", HelpName = "DIR", Required = true };
    private readonly Option<string> _board = new("--board")
    {
        Description = "chessboard:COLSxROWS:SQUARE_M (inner corners, metres) or apriltag:COLSxROWS:TAG_M[:FAMILY] (tags, black-square edge in metres).",
        HelpName = "SPEC",
        DefaultValueFactory = _ => "chessboard:9x6:0.025",
    };
    private readonly Option<string?> _rig = new("--rig") { Description = "rig.json of the tag and sphere [default: the plugin's rig].", HelpName = "rig.json" };
    private readonly Option<double> _dpi = new("--dpi") { Description = "Resolution of the PNG files.", HelpName = "DPI", DefaultValueFactory = _ => 300 };

    public Command Build()
    {
        var command = new Command("targets", "Write printable calibration targets (SVG in millimetres, PNG at --dpi).");
        foreach (Option o in new Option[] { _out, _board, _rig, _dpi })
            command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, _ => Execute(parse)));
        return command;
    }

    private int Execute(ParseResult parse)
    {
        string outDir = Path.GetFullPath(parse.GetValue(_out)!);
        var rig = parse.GetValue(_rig) is string rp ? Inputs.Load("--rig", rp, Rig.Load) : Rig.Defaults();
        string board = parse.GetValue(_board)!;
        double dpi = parse.GetValue(_dpi);
        Inputs.Native("targets (--board, --dpi, --out)", () => { Calibration.WriteTargets(outDir, board, rig, dpi); return 0; });
        foreach (string f in Directory.GetFiles(outDir).Where(f => f.EndsWith(".svg") || f.EndsWith("dpi.png")).Order(StringComparer.Ordinal))
            Console.WriteLine(f);
        Console.WriteLine("Print at 100% (no fit-to-page) and check one square and the tag's black square with a ruler.");
        return ExitCodes.Ok;
    }
}
