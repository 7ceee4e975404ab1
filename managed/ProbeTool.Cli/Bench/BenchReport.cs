using System.Globalization;
using System.Text;
using System.Text.Json;

namespace ProbeTool.Cli.Bench;

/// <summary>One method's figure of bench.json (docs/formats.md#benchjson): its speed and its error.</summary>
internal sealed record BenchRecord(string Stage, string Method, string Config, bool Baseline, bool Default,
                                   double CpuMedianMs, double CpuP25Ms, double CpuP75Ms, double WallMedianMs, double WallP25Ms,
                                   double WallP75Ms, int Runs, string ErrorName, string ErrorUnit, double Error, bool WallClockOnly = false)
{
    /// <summary>The time a chart plots: thread CPU time, or wall time where only that was measured (time.clock "wall").</summary>
    public double ChartMs => WallClockOnly ? WallMedianMs : CpuMedianMs;
}

/// <summary>One value of one failure cause through the live probe.</summary>
internal sealed record StabilityPoint(string Cause, string Unit, double Value, double MapError, double MapBudget, double? PoseErrorMm,
                                      string State, double Confidence, int FramesTaken, int Frames, bool OverBudget, bool Reported,
                                      bool SilentFailure, string? Note = null, double BoundShare = 0, double? LightError = null,
                                      IReadOnlyDictionary<string, double>? Methods = null);

/// <summary>Where a cause first puts the error over its budget, and what the probe said there.</summary>
internal sealed record BreakingPoint(string Cause, string Unit, double? Value, string? State, double From, double To,
                                     string Method = BreakingPoint.LiveProbe)
{
    /// <summary>The method of the stability map's own points (the others: a cause's extra merges, e.g. the bracket's).</summary>
    public const string LiveProbe = "live probe (defaults)";
}

/// <summary>
/// bench.json as <c>pt_bench_suite</c> writes it, checked on reading: every field the charts and
/// the summary use, every stage present; a bad file is refused naming the file and the field.
/// </summary>
internal sealed class BenchReport
{
    /// <summary>The stages every run measures (a run without one of them is incomplete).</summary>
    public static readonly string[] Stages = ["tracking", "sphere", "unwrap", "hdr", "response", "diffuse", "glossy", "lights", "shadows", "calibration", "frame"];

    public required string Commit { get; init; }
    public required bool Quick { get; init; }
    public required int Cores { get; init; }
    public required string CpuModel { get; init; }
    public required string Frame { get; init; }
    public required double RunSeconds { get; init; }
    public required IReadOnlyList<BenchRecord> Records { get; init; }
    public required IReadOnlyList<StabilityPoint> Stability { get; init; }
    public required IReadOnlyList<BreakingPoint> Breaks { get; init; }
    public required JsonElement ModelChoice { get; init; }
    private JsonDocument? _document;

    /// <summary>Reads and checks <paramref name="path"/>; <paramref name="requireEveryStage"/>: a stage missing is an error.</summary>
    public static BenchReport Read(string path, bool requireEveryStage = true)
    {
        var doc = Inputs.Json("bench.json", path);
        var root = doc.RootElement;
        var f = new Fields(path);
        if (f.Str(root, "format") != "probetool-bench")
            throw new UserErrorException($"{path}: format must be \"probetool-bench\"");
        if (f.Num(root, "version") != 1)
            throw new UserErrorException($"{path}: version must be 1");
        var machine = f.Obj(root, "machine");
        var records = new List<BenchRecord>();
        var recs = f.Arr(root, "records");
        for (int i = 0; i < recs.GetArrayLength(); i++)
        {
            var r = recs[i];
            string at = $"records[{i}]";
            var t = f.Obj(r, "time", at);
            var e = f.Obj(r, "error", at);
            // time.clock "wall": only wall time was measured (work on threads of its own: the renderer, the solver); no cpu_*.
            bool wallOnly = t.TryGetProperty("clock", out _) && f.Str(t, "clock", at + ".time") == "wall";
            double Cpu(string name) => wallOnly ? double.NaN : f.Num(t, name, at + ".time");
            records.Add(new BenchRecord(f.Str(r, "stage", at), f.Str(r, "method", at), f.Str(r, "config", at), f.Bool(r, "baseline", at),
                f.Bool(r, "default", at), Cpu("cpu_median"), Cpu("cpu_p25"),
                Cpu("cpu_p75"), f.Num(t, "wall_median", at + ".time"), f.Num(t, "wall_p25", at + ".time"),
                f.Num(t, "wall_p75", at + ".time"), (int)f.Num(t, "runs", at + ".time"), f.Str(e, "name", at + ".error"),
                f.Str(e, "unit", at + ".error"), f.Num(e, "value", at + ".error"), wallOnly));
        }
        if (requireEveryStage)
            foreach (string stage in Stages)
                if (!records.Any(r => r.Stage == stage))
                    throw new UserErrorException($"{path}: records: no record of stage \"{stage}\"");
        var stab = f.Obj(root, "stability");
        var points = new List<StabilityPoint>();
        var pts = f.Arr(stab, "points", "stability");
        for (int i = 0; i < pts.GetArrayLength(); i++)
        {
            var p = pts[i];
            string at = $"stability.points[{i}]";
            double? pose = p.TryGetProperty("pose_error_mm", out var pe) && pe.ValueKind == JsonValueKind.Number ? pe.GetDouble() : null;
            points.Add(new StabilityPoint(f.Str(p, "cause", at), f.Str(p, "unit", at), f.Num(p, "value", at), f.Num(p, "map_error", at),
                f.Num(p, "map_budget", at), pose, f.Str(p, "state", at), f.Num(p, "confidence", at), (int)f.Num(p, "frames_taken", at),
                (int)f.Num(p, "frames", at), f.Bool(p, "over_budget", at), f.Bool(p, "reported", at), f.Bool(p, "silent_failure", at),
                p.TryGetProperty("note", out var n) && n.ValueKind == JsonValueKind.String ? n.GetString() : null,
                p.TryGetProperty("bound_share", out var bs) && bs.ValueKind == JsonValueKind.Number ? bs.GetDouble() : 0,
                p.TryGetProperty("light_error", out var le) && le.ValueKind == JsonValueKind.Number ? le.GetDouble() : null,
                p.TryGetProperty("methods", out var ms) ? MethodErrors(f, ms, at + ".methods") : null));
        }
        var breaks = new List<BreakingPoint>();
        var brs = f.Arr(stab, "breaking_points", "stability");
        for (int i = 0; i < brs.GetArrayLength(); i++)
        {
            var b = brs[i];
            string at = $"stability.breaking_points[{i}]";
            var swept = f.Arr(b, "swept", at);
            double? value = b.GetProperty("breaking_value").ValueKind == JsonValueKind.Number ? b.GetProperty("breaking_value").GetDouble() : null;
            string? state = b.TryGetProperty("state_there", out var st) && st.ValueKind == JsonValueKind.String ? st.GetString() : null;
            string method = b.TryGetProperty("method", out var bm) && bm.ValueKind == JsonValueKind.String ? bm.GetString()! : BreakingPoint.LiveProbe;
            breaks.Add(new BreakingPoint(f.Str(b, "cause", at), f.Str(b, "unit", at), value, state, swept[0].GetDouble(), swept[1].GetDouble(),
                                         method));
        }
        return new BenchReport
        {
            Commit = f.Str(root, "commit"), Quick = f.Bool(root, "quick"), Cores = (int)f.Num(machine, "cores", "machine"),
            CpuModel = f.Str(machine, "cpu_model", "machine"), Frame = f.Str(f.Obj(root, "studio"), "frame", "studio"),
            RunSeconds = f.Num(root, "run_s"), Records = records, Stability = points, Breaks = breaks,
            ModelChoice = f.Arr(root, "model_choice"), _document = doc,
        };
    }

    /// <summary>A point's other methods: {name: map error}, each a finite number.</summary>
    private static Dictionary<string, double> MethodErrors(Fields f, JsonElement methods, string at)
    {
        if (methods.ValueKind != JsonValueKind.Object) throw new UserErrorException($"{f.File}: {at} must be an object");
        return methods.EnumerateObject().ToDictionary(m => m.Name, m => f.Num(methods, m.Name, at));
    }

    /// <summary>Typed field access whose errors name the file and the dotted field.</summary>
    private sealed class Fields(string file)
    {
        public string File => file;
        private JsonElement Get(JsonElement e, string name, string? at, JsonValueKind kind, string what)
        {
            string field = at is null ? name : $"{at}.{name}";
            if (e.ValueKind != JsonValueKind.Object || !e.TryGetProperty(name, out var v))
                throw new UserErrorException($"{file}: {field} is missing");
            bool ok = kind == JsonValueKind.True ? v.ValueKind is JsonValueKind.True or JsonValueKind.False : v.ValueKind == kind;
            if (!ok) throw new UserErrorException($"{file}: {field} must be {what}");
            return v;
        }
        public string Str(JsonElement e, string name, string? at = null) => Get(e, name, at, JsonValueKind.String, "a string").GetString()!;
        public bool Bool(JsonElement e, string name, string? at = null) => Get(e, name, at, JsonValueKind.True, "true or false").GetBoolean();
        public JsonElement Obj(JsonElement e, string name, string? at = null) => Get(e, name, at, JsonValueKind.Object, "an object");
        public JsonElement Arr(JsonElement e, string name, string? at = null) => Get(e, name, at, JsonValueKind.Array, "an array");
        public double Num(JsonElement e, string name, string? at = null)
        {
            double v = Get(e, name, at, JsonValueKind.Number, "a number").GetDouble();
            if (!double.IsFinite(v)) throw new UserErrorException($"{file}: {(at is null ? name : at + "." + name)} must be finite");
            return v;
        }
    }
}

/// <summary>The charts (ScottPlot) and summary.md of a bench run.</summary>
internal static class BenchCharts
{
    private static string F(double v) => v.ToString(v >= 100 ? "F0" : v >= 10 ? "F1" : v >= 1 ? "F2" : "G3", CultureInfo.InvariantCulture);

    /// <summary>Floors for the log axes: an error of 0 (the reference itself) sits on the floor.</summary>
    private const double ErrorFloor = 1e-4, TimeFloorMs = 1e-4;

    /// <summary>Ticks at 1, 2 and 5 of every decade over [lo, hi] (log10 values), labelled with the values.</summary>
    private static ScottPlot.TickGenerators.NumericManual LogTicks(double lo, double hi)
    {
        var ticks = new ScottPlot.TickGenerators.NumericManual();
        for (int d = (int)Math.Floor(lo) - 1; d <= (int)Math.Ceiling(hi); d++)
            foreach (double m in new[] { 1.0, 2.0, 5.0 })
            {
                double at = Math.Log10(m) + d;
                if (at >= lo - 0.3 && at <= hi + 0.3)
                    ticks.AddMajor(at, (m * Math.Pow(10, d)).ToString("G3", CultureInfo.InvariantCulture));
            }
        return ticks;
    }

    /// <summary>stage_STAGE.png: CPU time against error, each method a curve, baselines square and dashed, the default circled.</summary>
    public static string StageChart(BenchReport report, string stage, string dir)
    {
        var rows = report.Records.Where(r => r.Stage == stage).ToList();
        var plot = new ScottPlot.Plot();
        var palette = new ScottPlot.Palettes.Category10();
        int k = 0;
        foreach (var method in rows.Select(r => r.Method).Distinct())
        {
            var pts = rows.Where(r => r.Method == method).ToList();
            double[] xs = pts.Select(p => Math.Log10(Math.Max(TimeFloorMs, p.ChartMs))).ToArray();
            double[] ys = pts.Select(p => Math.Log10(Math.Max(ErrorFloor, p.Error))).ToArray();
            bool baseline = pts[0].Baseline;
            var sc = plot.Add.Scatter(xs, ys);
            sc.Color = palette.GetColor(k++);
            sc.LegendText = baseline ? $"{method} (baseline)" : method;
            sc.MarkerSize = 9;
            sc.MarkerShape = baseline ? ScottPlot.MarkerShape.FilledSquare : ScottPlot.MarkerShape.FilledCircle;
            sc.LineWidth = pts.Count > 1 ? 1.5f : 0;
            if (baseline) sc.LinePattern = ScottPlot.LinePattern.Dashed;
            for (int i = 0; i < pts.Count; i++)
                if (pts.Count > 1 || pts[i].Config.Length < 20)
                {
                    var t = plot.Add.Text(pts[i].Config, xs[i], ys[i]);
                    t.LabelFontSize = 10;
                    t.LabelOffsetX = 6;
                    t.LabelOffsetY = -14;
                    t.LabelFontColor = sc.Color;
                }
        }
        foreach (var d in rows.Where(r => r.Default))
        {
            var ring = plot.Add.Marker(Math.Log10(Math.Max(TimeFloorMs, d.ChartMs)), Math.Log10(Math.Max(ErrorFloor, d.Error)));
            ring.Shape = ScottPlot.MarkerShape.OpenCircle;
            ring.Size = 26;
            ring.LineWidth = 2;
            ring.Color = ScottPlot.Colors.Black;
            ring.LegendText = "chosen default";
        }
        var e0 = rows[0];
        plot.Title($"{stage}: speed against accuracy ({report.Frame}, {(report.Quick ? "quick" : "full")} run, {report.Commit})");
        plot.XLabel(rows.All(r => r.WallClockOnly) ? "wall time per call, ms (median; only wall time measured, see bench.json time.note; log)"
                    : rows.Any(r => r.WallClockOnly) ? "time per call, ms (median; CPU of one thread, wall where marked; log)"
                    : "CPU time per call, ms (median, one thread; log)");
        plot.YLabel($"{e0.ErrorName} error, {e0.ErrorUnit} (log)");
        var allX = rows.Select(r => Math.Log10(Math.Max(TimeFloorMs, r.ChartMs))).ToList();
        var allY = rows.Select(r => Math.Log10(Math.Max(ErrorFloor, r.Error))).ToList();
        plot.Axes.Bottom.TickGenerator = LogTicks(allX.Min(), allX.Max());
        plot.Axes.Left.TickGenerator = LogTicks(allY.Min(), allY.Max());
        plot.Axes.Margins(0.15, 0.15);
        plot.ShowLegend(ScottPlot.Edge.Bottom);  // outside the data
        plot.Legend.FontSize = 11;
        string path = Path.Combine(dir, $"stage_{stage}.png");
        AtomicFile.Write(path, temporary => plot.SavePng(temporary, 1000, 680));
        return path;
    }

    /// <summary>stability_CAUSE.png: the map error (and pose error) against the cause, the confidence on the right axis, states labelled, silent failures crossed.</summary>
    public static string StabilityChart(BenchReport report, string cause, string dir)
    {
        var pts = report.Stability.Where(p => p.Cause == cause).OrderBy(p => p.Value).ToList();
        var plot = new ScottPlot.Plot();
        double[] xs = pts.Select(p => p.Value).ToArray();
        var err = plot.Add.Scatter(xs, pts.Select(p => p.MapError).ToArray());
        err.LegendText = "map error (median relative luminance; clipped texels, lower bounds, left out)";
        err.MarkerSize = 8;
        var budget = plot.Add.HorizontalLine(pts[0].MapBudget);
        budget.LinePattern = ScottPlot.LinePattern.Dashed;
        budget.Color = ScottPlot.Colors.Gray;
        budget.LegendText = $"map budget {F(pts[0].MapBudget)}";
        if (pts.All(p => p.LightError is not null))
        {
            // The light causes: the map over the lamp's disc (docs/formats.md#benchjson), same budget line.
            var light = plot.Add.Scatter(xs, pts.Select(p => p.LightError!.Value).ToArray());
            light.LegendText = "light error (the map over the lamp's disc, relative)";
            light.MarkerShape = ScottPlot.MarkerShape.FilledDiamond;
            light.MarkerSize = 9;
        }
        // A cause's other methods (the bracket's merges), one curve each, on the map error's axis.
        var methodNames = pts.Where(p => p.Methods is not null).SelectMany(p => p.Methods!.Keys).Distinct().ToList();
        var shapes = new[] { ScottPlot.MarkerShape.FilledSquare, ScottPlot.MarkerShape.OpenSquare, ScottPlot.MarkerShape.OpenDiamond,
                             ScottPlot.MarkerShape.Cross };
        for (int m = 0; m < methodNames.Count; m++)
        {
            var with = pts.Where(p => p.Methods is not null && p.Methods.ContainsKey(methodNames[m])).ToList();
            var curve = plot.Add.Scatter(with.Select(p => p.Value).ToArray(), with.Select(p => p.Methods![methodNames[m]]).ToArray());
            curve.LegendText = $"{methodNames[m]}: map error";
            curve.MarkerShape = shapes[m % shapes.Length];
            curve.MarkerSize = 8;
            curve.LinePattern = ScottPlot.LinePattern.Dashed;
        }
        double highest = pts.Max(p => Math.Max(Math.Max(p.MapError, p.LightError ?? 0), p.Methods?.Values.DefaultIfEmpty(0).Max() ?? 0));
        var conf = plot.Add.Scatter(xs, pts.Select(p => p.Confidence).ToArray());
        conf.Axes.YAxis = plot.Axes.Right;
        conf.LegendText = "probe confidence (right axis)";
        conf.MarkerShape = ScottPlot.MarkerShape.FilledTriangleUp;
        conf.MarkerSize = 8;
        conf.LinePattern = ScottPlot.LinePattern.Dotted;
        foreach (var p in pts)
        {
            var t = plot.Add.Text($"{p.State} {p.FramesTaken}/{p.Frames}{(p.Note is null ? "" : " + " + p.Note)}", p.Value, p.MapError);
            t.LabelFontSize = 10;
            t.LabelRotation = -30;
            t.LabelOffsetY = -12;
        }
        var silent = pts.Where(p => p.SilentFailure).ToList();
        if (silent.Count > 0)
        {
            var x = plot.Add.Scatter(silent.Select(p => p.Value).ToArray(), silent.Select(p => p.MapError).ToArray());
            x.LineWidth = 0;
            x.MarkerShape = ScottPlot.MarkerShape.Eks;
            x.MarkerSize = 22;
            x.MarkerLineWidth = 3;
            x.Color = ScottPlot.Colors.Red;
            x.LegendText = "SILENT: over budget, probe said tracking, confidence kept";
        }
        plot.Title($"Stability: {cause} (live probe, {report.Frame})");
        plot.XLabel(pts[0].Unit);
        plot.YLabel("map error");
        plot.Axes.Right.Label.Text = "confidence";
        plot.Axes.AutoScale();
        double span = xs.Max() - xs.Min();
        plot.Axes.SetLimitsX(xs.Min() - 0.06 * span, xs.Max() + 0.1 * span);
        plot.Axes.SetLimitsY(0, Math.Max(1.2 * pts[0].MapBudget, Math.Min(2.0, 1.15 * highest)), plot.Axes.Left);
        plot.Axes.SetLimitsY(0, Math.Max(0.05, 1.15 * pts.Max(p => p.Confidence)), plot.Axes.Right);
        plot.ShowLegend(ScottPlot.Edge.Bottom);
        plot.Legend.FontSize = 11;
        string path = Path.Combine(dir, $"stability_{Slug(cause)}.png");
        AtomicFile.Write(path, temporary => plot.SavePng(temporary, 1000, 620));
        return path;
    }

    /// <summary>
    /// model_map_size.png: per HDRI the map error at the map size the rule picks and one step smaller
    /// and larger (map height, log2 axis), the picked size circled: a larger map should not help.
    /// Null when bench.json has no map size row.
    /// </summary>
    public static string? MapSizeChart(BenchReport report, string dir)
    {
        var rows = report.ModelChoice.EnumerateArray()
            .Where(r => r.GetProperty("quantity").GetString()!.StartsWith("map size", StringComparison.Ordinal)).ToList();
        if (rows.Count == 0) return null;
        var plot = new ScottPlot.Plot();
        var palette = new ScottPlot.Palettes.Category10();
        int k = 0;
        foreach (var row in rows)
        {
            var pts = new List<(double H, double E)>();
            if (row.TryGetProperty("less", out var less)) pts.Add((less.GetProperty("value").GetDouble(), less.GetProperty("error").GetDouble()));
            pts.Add((row.GetProperty("picked").GetDouble(), row.GetProperty("error_picked").GetDouble()));
            if (row.TryGetProperty("more", out var more)) pts.Add((more.GetProperty("value").GetDouble(), more.GetProperty("error").GetDouble()));
            var sc = plot.Add.Scatter(pts.Select(p => Math.Log2(p.H)).ToArray(), pts.Select(p => p.E).ToArray());
            sc.Color = palette.GetColor(k++);
            sc.LegendText = row.GetProperty("hdri").GetString()! +
                            (row.TryGetProperty("world", out var world) && world.ValueKind == JsonValueKind.String ? $" ({world.GetString()} studio)" : "");
            if (row.TryGetProperty("world", out var w) && w.GetString() == "ideal") sc.LinePattern = ScottPlot.LinePattern.Dashed;
            sc.MarkerSize = 8;
            var ring = plot.Add.Marker(Math.Log2(row.GetProperty("picked").GetDouble()), row.GetProperty("error_picked").GetDouble());
            ring.Shape = ScottPlot.MarkerShape.OpenCircle;
            ring.Size = 22;
            ring.LineWidth = 2;
            ring.Color = ScottPlot.Colors.Black;
        }
        var ticks = new ScottPlot.TickGenerators.NumericManual();
        for (int h = 16; h <= 2048; h *= 2) ticks.AddMajor(Math.Log2(h), $"{2 * h}x{h}");
        plot.Axes.Bottom.TickGenerator = ticks;
        double r0 = rows[0].GetProperty("sphere_radius_px").GetDouble();
        plot.Title($"Map size: the rule's pick (circled) against one step less and more (ball {F(r0)} px, {report.Frame})");
        plot.XLabel("environment map size");
        plot.YLabel(rows[0].GetProperty("error_unit").GetString()!);
        plot.Axes.Margins(0.15, 0.15);
        plot.ShowLegend(ScottPlot.Edge.Bottom);
        plot.Legend.FontSize = 11;
        string path = Path.Combine(dir, "model_map_size.png");
        plot.SavePng(path, 1000, 620);
        return path;
    }

    public static string Slug(string s) => new(s.ToLowerInvariant().Select(c => char.IsLetterOrDigit(c) ? c : '_').ToArray());

    /// <summary>Writes every chart and DIR/summary.md; returns the files written.</summary>
    public static List<string> Write(BenchReport report, string dir)
    {
        Directory.CreateDirectory(dir);
        var files = new List<string>();
        var md = new StringBuilder();
        md.AppendLine($"# ProbeTool bench ({(report.Quick ? "quick" : "full")} run)");
        md.AppendLine();
        md.AppendLine($"Commit `{report.Commit}`, {report.Cores} cores ({report.CpuModel}), studio frames {report.Frame} (realistic world), " +
                      $"every timing on one thread, {F(report.RunSeconds)} s in all. Figures: median CPU time of repeated runs " +
                      "[quartiles], wall time beside it; errors against the studio's truth or the brute-force reference. " +
                      "Charts: each method a point or a curve, baselines square and dashed, the chosen default circled.");
        md.AppendLine();
        foreach (string stage in BenchReport.Stages.Concat(report.Records.Select(r => r.Stage)).Distinct())
        {
            var rows = report.Records.Where(r => r.Stage == stage).ToList();
            if (rows.Count == 0) continue;
            string chart = StageChart(report, stage, dir);
            files.Add(chart);
            md.AppendLine($"## {stage}");
            md.AppendLine();
            md.AppendLine($"![{stage}]({Path.GetFileName(chart)})");
            md.AppendLine();
            md.AppendLine($"| method | config | CPU ms [p25-p75] | wall ms | {rows[0].ErrorName} error ({rows[0].ErrorUnit}) |");
            md.AppendLine("|---|---|---|---|---|");
            foreach (var r in rows)
                md.AppendLine($"| {(r.Default ? "**" + r.Method + "** (default)" : r.Method)}{(r.Baseline ? " (baseline)" : "")} | {r.Config} | " +
                              $"{(r.WallClockOnly ? "- (wall only)" : $"{F(r.CpuMedianMs)} [{F(r.CpuP25Ms)}-{F(r.CpuP75Ms)}]")} | " +
                              $"{F(r.WallMedianMs)}{(r.WallClockOnly ? $" [{F(r.WallP25Ms)}-{F(r.WallP75Ms)}]" : "")} | {F(r.Error)} |");
            md.AppendLine();
        }
        if (report.Stability.Count > 0)
        {
            md.AppendLine("## Stability map (live probe, defaults)");
            md.AppendLine();
            md.AppendLine("Each cause swept over its range: two clean frames build the map, then the frames under the cause. " +
                          "Over budget: the map's error above its budget (or the pose's, for frames the map took); the map's error is over the texels it " +
                          "measured: texels it holds only as lower bounds (every sample clipped, marked so in the map) are left out. Reported: " +
                          "the state is not `tracking`, the confidence fell below half its clean value, or the stage outside the probe said so " +
                          "(the calibration's projection uncertainty). A silent failure is over budget and not reported.");
            md.AppendLine();
            md.AppendLine("| cause | swept | breaks at | state there | silent failures |");
            md.AppendLine("|---|---|---|---|---|");
            foreach (var b in report.Breaks)
            {
                bool probe = b.Method == BreakingPoint.LiveProbe;
                int silent = report.Stability.Count(p => p.Cause == b.Cause && p.SilentFailure);
                md.AppendLine($"| {b.Cause}{(probe ? "" : $" ({b.Method})")} | {F(b.From)} .. {F(b.To)} {b.Unit} | " +
                              $"{(b.Value is double v ? F(v) : "never (within the range)")} | " +
                              $"{b.State ?? "-"} | {(!probe ? "-" : silent == 0 ? "none" : $"**{silent}**")} |");
            }
            md.AppendLine();
            foreach (string cause in report.Stability.Select(p => p.Cause).Distinct())
            {
                string chart = StabilityChart(report, cause, dir);
                files.Add(chart);
                md.AppendLine($"![{cause}]({Path.GetFileName(chart)})");
                md.AppendLine();
            }
        }
        if (report.ModelChoice.GetArrayLength() > 0)
        {
            md.AppendLine("## Model no more than the scene needs");
            md.AppendLine();
            if (MapSizeChart(report, dir) is string sizeChart)
            {
                files.Add(sizeChart);
                md.AppendLine($"![map size]({Path.GetFileName(sizeChart)})");
                md.AppendLine();
            }
            md.AppendLine("| scene | quantity | picked (error) | one less (error) | one more (error) |");
            md.AppendLine("|---|---|---|---|---|");
            string Step(JsonElement row, string name)
            {
                if (!row.TryGetProperty(name, out var s)) return "-";
                // Lights: the share of the energy above the ambient they explain says more than the
                // irradiance split, which lights + ambient conserve at any count.
                string err = s.TryGetProperty("explained_share", out var x) ? $"explains {F(x.GetDouble())}"
                           : s.TryGetProperty("error", out var e) ? F(e.GetDouble()) : "";
                return $"{s.GetProperty("value")} ({err})";
            }
            foreach (var row in report.ModelChoice.EnumerateArray())
            {
                string scene = row.TryGetProperty("hdri", out var h) ? h.GetString()! : row.GetProperty("set").GetString()!;
                string quantity = row.GetProperty("quantity").GetString()!;
                if (row.TryGetProperty("candidates", out var cands))
                {
                    var list = string.Join("; ", cands.EnumerateArray().Select(c =>
                        $"{c.GetProperty("lensmodel").GetString()!.Replace("LENSMODEL_", "")} held-out {F(c.GetProperty("heldout_rms_px").GetDouble())} px"));
                    md.AppendLine($"| {scene} | {quantity} | {row.GetProperty("picked").GetString()!.Replace("LENSMODEL_", "")} | candidates: {list} | |");
                    continue;
                }
                string picked = row.TryGetProperty("explained_share_picked", out var ex)
                    ? $"{row.GetProperty("picked")} (explains {F(ex.GetDouble())})"
                    : $"{row.GetProperty("picked")} ({F(row.GetProperty("error_picked").GetDouble())})";
                md.AppendLine($"| {scene} | {quantity} | {picked} | {Step(row, "less")} | {Step(row, "more")} |");
            }
            md.AppendLine();
        }
        string summary = Path.Combine(dir, "summary.md");
        AtomicFile.WriteAllText(summary, md.ToString());
        files.Add(summary);
        return files;
    }
}
