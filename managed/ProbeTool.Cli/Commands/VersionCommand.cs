using System.CommandLine;

namespace ProbeTool.Cli.Commands;

/// <summary><c>probetool version</c>: managed and native versions, and the native library actually loaded.</summary>
internal sealed class VersionCommand : ICliCommand
{
    public Command Build()
    {
        var command = new Command("version", "Print the managed and native versions and the native library loaded.");
        command.SetAction(parse => CommandRunner.Run(parse, _ =>
        {
            Console.WriteLine($"probetool (managed) {typeof(VersionCommand).Assembly.GetName().Version}");
            Console.WriteLine($"ProbeTool bindings  {NativeVersion.Managed} (native major {NativeVersion.ExpectedMajor} expected)");
            Console.WriteLine($"libprobetool        {NativeVersion.Native}");
            Console.WriteLine($"loaded from         {NativeLibraryInfo.LoadedPath} ({NativeLibraryInfo.FoundBy})");
            if (parse.GetValue(GlobalOptions.Verbose))
            {
                Console.WriteLine("search:");
                foreach (string attempt in NativeLibraryInfo.SearchLog)
                    Console.WriteLine($"  {attempt}");
            }
            return ExitCodes.Ok;
        }));
        return command;
    }
}
