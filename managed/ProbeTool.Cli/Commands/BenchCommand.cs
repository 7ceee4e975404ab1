using System.CommandLine;
using System.Diagnostics;
using ProbeTool.Cli.Bench;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool bench --out DIR [--quick]</c>: runs the native bench driver (pt_bench_suite, beside
/// libprobetool.so), which measures every stage and writes DIR/bench.json; adds the shadows stage (the
/// managed renderer's, <see cref="ShadowBench"/>); then charts each stage
/// and each failure cause (ScottPlot) and writes DIR/summary.md with the charts inline.
/// </summary>
internal sealed class BenchCommand : ICliCommand
{
    private readonly Option<string> _out = new("--out") { Description = "Folder for bench.json, the charts and summary.md.", HelpName = "DIR", Required = true };
    private readonly Option<bool> _quick = new("--quick") { Description = "Fewer runs, smaller frames (640x360), two HDRIs, fewer sweep values: the CI run (a few minutes on 2 cores)." };
    private readonly Option<string?> _only = new("--only") { Description = "Only these parts (comma-separated: tracking, sphere, unwrap, hdr, diffuse, glossy, lights, shadows, calibration, frame, stability, model; shadows need an OpenGL context: a display or xvfb-run); the check that every stage is present is then off.", HelpName = "LIST" };
    private readonly Option<string?> _driver = new("--driver") { Description = "The pt_bench_suite executable (default: beside the loaded libprobetool.so).", HelpName = "FILE" };
    private readonly Option<string?> _fromJson = new("--from-json") { Description = "Chart an existing bench.json instead of running the bench.", HelpName = "FILE" };

    public Command Build()
    {
        var command = new Command("bench", "Speed against accuracy of every stage with its baselines, the stability map and the model choices: bench.json, charts, summary.md.");
        foreach (Option o in new Option[] { _out, _quick, _only, _driver, _fromJson }) command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, token => Execute(parse, token)));
        return command;
    }

    private int Execute(ParseResult parse, CancellationToken token)
    {
        string dir = Path.GetFullPath(parse.GetValue(_out)!);
        Directory.CreateDirectory(dir);
        string json = Path.Combine(dir, "bench.json");
        string? only = parse.GetValue(_only);
        if (parse.GetValue(_fromJson) is string from)
        {
            json = Inputs.ExistingFile("--from-json", from);
        }
        else
        {
            string driver = parse.GetValue(_driver) is string d ? Inputs.ExistingFile("--driver", d)
                          : Path.Combine(Path.GetDirectoryName(NativeLibraryInfo.LoadedPath)!, "pt_bench_suite");
            if (!File.Exists(driver))
                throw new UserErrorException($"--driver: {driver} not found (build it: make native)");
            var args = new List<string> { "--out", json, "--commit", Commit() };
            if (parse.GetValue(_quick)) args.Add("--quick");
            if (only is not null) args.AddRange(["--only", only]);
            Run(driver, args, token);
            // Shadows are the managed renderer's: measured here, added to the driver's records.
            if (only is null || only.Split(',').Contains("shadows"))
                ShadowBench.AddTo(json, ShadowBench.Measure(parse.GetValue(_quick)));
        }
        var report = BenchReport.Read(json, requireEveryStage: only is null);
        foreach (string f in BenchCharts.Write(report, dir))
            Console.WriteLine($"wrote: {f}");
        Console.WriteLine($"wrote: {json}");
        int silent = report.Stability.Count(p => p.SilentFailure);
        if (silent > 0)
            Console.WriteLine($"stability: {silent} silent failure(s): over budget while the probe said tracking (see summary.md)");
        return ExitCodes.Ok;
    }

    /// <summary>The commit of the working tree the tool runs from (with "-dirty" when it has changes), or "unknown".</summary>
    private static string Commit()
    {
        string? Git(string args)
        {
            try
            {
                var psi = new ProcessStartInfo("git", args) { RedirectStandardOutput = true, RedirectStandardError = true, WorkingDirectory = AppContext.BaseDirectory };
                using var p = Process.Start(psi)!;
                string o = p.StandardOutput.ReadToEnd().Trim();
                p.WaitForExit();
                return p.ExitCode == 0 ? o : null;
            }
            catch (System.ComponentModel.Win32Exception) { return null; }
        }
        string? sha = Git("rev-parse --short=12 HEAD");
        if (sha is null) return "unknown";
        return string.IsNullOrEmpty(Git("status --porcelain --untracked-files=no")) ? sha : sha + "-dirty";
    }

    /// <summary>Runs the driver, its progress (stderr) passed through; a failure ends the command.</summary>
    private static void Run(string driver, List<string> args, CancellationToken token)
    {
        var psi = new ProcessStartInfo(driver) { RedirectStandardError = false, RedirectStandardOutput = false };
        foreach (string a in args) psi.ArgumentList.Add(a);
        using var p = Process.Start(psi) ?? throw new InvalidOperationException($"cannot start {driver}");
        using var kill = token.Register(() => { try { p.Kill(true); } catch (InvalidOperationException) { } });
        p.WaitForExit();
        token.ThrowIfCancellationRequested();
        if (p.ExitCode != 0)
            throw new InvalidOperationException($"{Path.GetFileName(driver)} exited with {p.ExitCode} (its message is above)");
    }
}
