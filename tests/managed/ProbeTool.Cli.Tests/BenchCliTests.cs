using System.Text.Json;
using ProbeTool.Cli.Bench;

namespace ProbeTool.Cli.Tests;

/// <summary>
/// <c>probetool bench --quick</c> end to end (the CI run of the one bench): the native driver
/// writes bench.json with every stage, the stability map and the model choices; the command
/// charts every stage and cause and writes summary.md embedding them. No timing is asserted:
/// only the file's schema, the presence of every part and that figures are finite. And
/// bench.json's reader refuses a file that lacks a stage or a field, naming it.
/// </summary>
[TestFixture]
public class BenchCliTests
{
    private static string Root(string name)
    {
        string root = TestRunFolder.Path("bench", name);
        if (Directory.Exists(root)) Directory.Delete(root, true);
        Directory.CreateDirectory(root);
        return root;
    }

    [Test]
    public void QuickRunWritesEveryStageChartAndSummary()
    {
        string dir = Root("quick");
        int code = new Commands.BenchCommand().Build().Parse(["--quick", "--out", dir]).Invoke();
        Assert.That(code, Is.EqualTo(0));
        var report = BenchReport.Read(Path.Combine(dir, "bench.json"));  // throws on a missing stage or field
        Assert.That(report.Quick, Is.True);
        Assert.That(report.Cores, Is.GreaterThan(0));
        foreach (string stage in BenchReport.Stages)
        {
            var rows = report.Records.Where(r => r.Stage == stage).ToList();
            Assert.That(rows.Count(r => r.Default), Is.GreaterThanOrEqualTo(1), $"{stage}: a default is marked");
            Assert.That(rows.Any(r => r.Baseline), $"{stage}: a baseline is measured in the same run");
            Assert.That(rows.All(r => r.Runs >= 1 && (r.WallClockOnly ? r.WallMedianMs > 0 && r.WallP25Ms <= r.WallP75Ms
                                                                      : r.CpuMedianMs > 0 && r.CpuP25Ms <= r.CpuP75Ms)), $"{stage}: timings");
            Assert.That(File.Exists(Path.Combine(dir, $"stage_{stage}.png")), $"stage_{stage}.png");
        }
        // The renderer's shadow passes run on llvmpipe's own threads: wall time only, so charted and labelled as wall time.
        Assert.That(report.Records.Where(r => r.Stage == "shadows").All(r => r.WallClockOnly && double.IsNaN(r.CpuMedianMs)));
        foreach (string cause in new[] { "sensor noise", "motion blur", "exposure", "JPEG quality", "marker occlusion", "sphere size", "marker size",
                                         "sphere offset error in the rig", "grazing view of the marker", "too few calibration views",
                                         "a light moving fast", "a light switched off", "bracket misalignment" })
        {
            Assert.That(report.Stability.Count(p => p.Cause == cause), Is.GreaterThanOrEqualTo(3), cause);
            Assert.That(report.Breaks.Any(b => b.Cause == cause), cause);
            Assert.That(File.Exists(Path.Combine(dir, $"stability_{BenchCharts.Slug(cause)}.png")), cause);
        }
        // The bracket's sweep charts its three merges beside the live probe, each with its breaking point.
        var bracket = report.Stability.Where(p => p.Cause == "bracket misalignment").ToList();
        Assert.That(bracket.All(p => p.Methods is { Count: 3 }), "bracket misalignment: the three merges at every value");
        Assert.That(report.Breaks.Count(b => b.Cause == "bracket misalignment"), Is.EqualTo(4));
        // The clean first value of each cause is within budget: the sweep measures from a working probe.
        foreach (var first in report.Stability.GroupBy(p => p.Cause).Select(g => g.First()))
            Assert.That(first.OverBudget, Is.False, $"{first.Cause} at {first.Value}: map error {first.MapError}");
        Assert.That(report.ModelChoice.EnumerateArray().Any(r => r.GetProperty("quantity").GetString()!.StartsWith("lens model")));
        // The map size row: the rule's pick with one step less and more, charted.
        var sizes = report.ModelChoice.EnumerateArray().Where(r => r.GetProperty("quantity").GetString()!.StartsWith("map size")).ToList();
        Assert.That(sizes, Is.Not.Empty);
        Assert.That(sizes.All(r => r.TryGetProperty("less", out _) && r.TryGetProperty("more", out _)));
        Assert.That(File.Exists(Path.Combine(dir, "model_map_size.png")));
        string summary = File.ReadAllText(Path.Combine(dir, "summary.md"));
        foreach (string png in Directory.GetFiles(dir, "*.png"))
            Assert.That(summary, Does.Contain($"]({Path.GetFileName(png)})"), png);
    }

    private static string MinimalJson(string[] stages, bool dropCpu = false) =>
        JsonSerializer.Serialize(new Dictionary<string, object?>
        {
            ["format"] = "probetool-bench", ["version"] = 1, ["quick"] = true, ["commit"] = "abc", ["run_s"] = 1.0,
            ["machine"] = new { cores = 2, cpu_model = "x" }, ["studio"] = new { frame = "640x360" },
            ["records"] = stages.Select(s => new Dictionary<string, object>
            {
                ["stage"] = s, ["method"] = "m", ["config"] = "c", ["baseline"] = true, ["default"] = true,
                ["time"] = dropCpu
                    ? new Dictionary<string, object> { ["unit"] = "ms", ["runs"] = 3, ["wall_median"] = 1.0, ["wall_p25"] = 1.0, ["wall_p75"] = 1.0 }
                    : new Dictionary<string, object> { ["unit"] = "ms", ["runs"] = 3, ["wall_median"] = 1.0, ["wall_p25"] = 1.0, ["wall_p75"] = 1.0,
                                                       ["cpu_median"] = 1.0, ["cpu_p25"] = 0.9, ["cpu_p75"] = 1.1 },
                ["error"] = new { name = "e", unit = "u", value = 0.1 },
            }).ToArray(),
            ["stability"] = new { points = Array.Empty<object>(), breaking_points = Array.Empty<object>() },
            ["model_choice"] = Array.Empty<object>(),
        });

    [Test]
    public void ReaderRefusesAMissingStageOrFieldNamingIt()
    {
        string dir = Root("reader");
        string all = Path.Combine(dir, "all.json"), missing = Path.Combine(dir, "missing.json"), nocpu = Path.Combine(dir, "nocpu.json");
        File.WriteAllText(all, MinimalJson(BenchReport.Stages));
        File.WriteAllText(missing, MinimalJson(BenchReport.Stages.Where(s => s != "hdr").ToArray()));
        File.WriteAllText(nocpu, MinimalJson(BenchReport.Stages, dropCpu: true));
        Assert.That(BenchReport.Read(all).Records, Has.Count.EqualTo(BenchReport.Stages.Length));
        var e = Assert.Throws<UserErrorException>(() => BenchReport.Read(missing))!;
        Assert.That(e.Message, Does.Contain("missing.json").And.Contain("\"hdr\""));
        e = Assert.Throws<UserErrorException>(() => BenchReport.Read(nocpu))!;
        Assert.That(e.Message, Does.Contain("records[0].time.cpu_median is missing"));
        // --from-json charts a file without running the driver.
        int code = new Commands.BenchCommand().Build().Parse(["--from-json", all, "--out", Path.Combine(dir, "out")]).Invoke();
        Assert.That(code, Is.EqualTo(0));
        Assert.That(File.Exists(Path.Combine(dir, "out", "stage_tracking.png")) && File.Exists(Path.Combine(dir, "out", "summary.md")));
    }
}
