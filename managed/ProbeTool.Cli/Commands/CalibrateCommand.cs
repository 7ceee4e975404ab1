using System.CommandLine;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool calibrate</c>: the parent of the calibration commands. Each subcommand is a
/// class of its own implementing <see cref="ICliCommand"/>; to add one, list it in
/// <see cref="Subcommands"/>.
/// </summary>
internal sealed class CalibrateCommand : ICliCommand
{
    private static ICliCommand[] Subcommands =>
    [
        new CalibrateCameraCommand(),
        new CalibrateSphereCommand(),
        new CalibrateRigCameraCommand(),
        new CalibrateReflectanceCommand(),
        new CalibrateResponseCommand(),
    ];

    public Command Build()
    {
        var command = new Command("calibrate", "Calibrate the camera (intrinsics, lens model, response curve) and the rig (the sphere's offset, radius and reflectance).");
        foreach (var sub in Subcommands)
            command.Subcommands.Add(sub.Build());
        return command;
    }

    /// <summary>A calibrate subcommand: its options, its action run through <see cref="CommandRunner"/>.</summary>
    internal static Command Subcommand(string name, string description, Func<ParseResult, CancellationToken, int> execute, params Option[] options)
    {
        var command = new Command(name, description);
        foreach (Option o in options)
            command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, token => execute(parse, token)));
        return command;
    }

    /// <summary>The files a list of paths and globs ("dir/*.png", "dir/left[0-9]*.jpg", "{a,b}*.png") names, sorted, or a user error naming the option.</summary>
    internal static List<string> ExpandFiles(string option, IEnumerable<string> items)
    {
        var files = new List<string>();
        foreach (string item in items)
        {
            // Shell globs (FileGlob): * ? [0-9] [!x] {a,b}, case sensitive as in a shell.
            if (FileGlob.IsPattern(item))
            {
                var matches = FileGlob.Expand(item, out var missing);
                Inputs.Require(missing.Count == 0, $"{option} {item}: {string.Join(", ", missing)} not found");
                Inputs.Require(matches.Count > 0, $"{option} {item}: no file matches");
                files.AddRange(matches);
            }
            else
                files.Add(Inputs.ExistingFile(option, item));
        }
        return files;
    }

    /// <summary>--report DIR: the folder (created) and its report.json, or nulls without the option.</summary>
    internal static (string? Dir, string? Json) ReportPaths(ParseResult parse, Option<string?> report)
    {
        if (parse.GetValue(report) is not string r) return (null, null);
        string dir = Path.GetFullPath(r);
        Directory.CreateDirectory(dir);
        return (dir, Path.Combine(dir, "report.json"));
    }

    /// <summary>The .png, .jpg and .tif files of a folder (8-bit photos, docs/formats.md#photographs), sorted by name.</summary>
    internal static List<string> ImagesIn(string option, string dir)
    {
        Inputs.Require(Directory.Exists(dir), $"{option} {dir}: folder not found");
        var files = Directory.GetFiles(dir)
            .Where(f => Path.GetExtension(f).ToLowerInvariant() is ".png" or ".jpg" or ".jpeg" or ".tif" or ".tiff")
            .Select(Path.GetFullPath).Order(StringComparer.Ordinal).ToList();
        Inputs.Require(files.Count > 0, $"{option} {dir}: no .png, .jpg or .tif images");
        return files;
    }
}
