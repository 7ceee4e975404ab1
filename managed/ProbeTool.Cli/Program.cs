using System.CommandLine;
using System.CommandLine.Help;
using ProbeTool.Cli;
using ProbeTool.Cli.Commands;

// Every command of the tool. To add one: a class under Commands/ implementing ICliCommand.
ICliCommand[] commands =
[
    new VersionCommand(),
    new SimulateCommand(),
    new UnwrapCommand(),
    new DemoCommand(),
    new ProbeCommand(),
    new CalibrateCommand(),
    new TargetsCommand(),
    new MergeCommand(),
    new BallCommand(),
    new SceneCommand(),
    new BenchRenderCommand(),
    new BenchUploadCommand(),
    new ChartCommand(),
    new BenchCommand(),
];

var root = new RootCommand("ProbeTool: a chrome ball beside an AprilTag as a live HDR light probe.");
root.Options.Add(GlobalOptions.Verbose);
foreach (var command in commands)
    root.Subcommands.Add(command.Build());

ParseResult parse = root.Parse(args);
if (parse.Errors.Count > 0 && parse.Action is not HelpAction)
{
    // Bad usage is a user error: one line per problem, exit 2, no help dump.
    foreach (var error in parse.Errors)
        Console.Error.WriteLine($"error: {error.Message}");
    string name = parse.CommandResult.Command is RootCommand ? "" : " " + parse.CommandResult.Command.Name;
    Console.Error.WriteLine($"Run 'probetool{name} --help' for usage.");
    return ExitCodes.UserError;
}
return parse.Invoke(new InvocationConfiguration { EnableDefaultExceptionHandler = false, ProcessTerminationTimeout = null });
