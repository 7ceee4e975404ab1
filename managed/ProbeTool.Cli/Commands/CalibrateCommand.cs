using System.CommandLine;
using System.IO.Enumeration;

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

    /// <summary>The files a list of paths and globs ("dir/*.png", "dir/left??.jpg") names, sorted, or a user error naming the option.</summary>
    internal static List<string> ExpandFiles(string option, IEnumerable<string> items)
    {
        var files = new List<string>();
        foreach (string item in items)
        {
            string name = Path.GetFileName(item);
            if (name.IndexOfAny(['*', '?']) >= 0)
            {
                string dir = Path.GetDirectoryName(item) is { Length: > 0 } d ? d : ".";
                Inputs.Require(Directory.Exists(dir), $"{option} {item}: folder {dir} not found");
                // FileSystemName's simple expressions: '*' any run, '?' exactly one character, case
                // sensitive as in a shell (Directory.GetFiles' own pattern lets '?' match nothing).
                var matches = Directory.EnumerateFiles(dir)
                    .Where(f => FileSystemName.MatchesSimpleExpression(name, Path.GetFileName(f), ignoreCase: false))
                    .Select(Path.GetFullPath).Order(StringComparer.Ordinal).ToList();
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

    /// <summary>The .png and .jpg files of a folder, sorted by name.</summary>
    internal static List<string> ImagesIn(string option, string dir)
    {
        Inputs.Require(Directory.Exists(dir), $"{option} {dir}: folder not found");
        var files = Directory.GetFiles(dir)
            .Where(f => Path.GetExtension(f).ToLowerInvariant() is ".png" or ".jpg" or ".jpeg")
            .Select(Path.GetFullPath).Order(StringComparer.Ordinal).ToList();
        Inputs.Require(files.Count > 0, $"{option} {dir}: no .png or .jpg images");
        return files;
    }
}
