using System.Globalization;
using ScottPlot;

namespace ProbeTool.CalibrationReports;

/// <summary>
/// Charts of pt_calibration_bench --csv (docs/formats.md): accuracy and solve time against the
/// number of views, one series per corner-noise level, with the targets of issue 7.
/// </summary>
public static class CalibrationBenchCharts
{
    /// <summary>The sphere centre must be within 0.5 mm at 0.3 px noise and 8 views (issue 7).</summary>
    public const double CenterTargetMm = 0.5;

    /// <summary>One cell of the bench (docs/formats.md, the calibration bench CSV).</summary>
    /// <param name="Table">"intrinsics" or "sphere".</param>
    /// <param name="Views">Views in the solve.</param>
    /// <param name="NoisePx">Corner noise, pixels.</param>
    /// <param name="Values">The table's metrics by column name (medians over seeds).</param>
    /// <param name="Line">Line of the CSV, from 1, for messages.</param>
    public sealed record Row(string Table, int Views, double NoisePx, Dictionary<string, double> Values, int Line);

    private static readonly string[] Required = ["table", "views", "noise_px"];
    private static readonly Dictionary<string, string[]> TableColumns = new()
    {
        ["intrinsics"] = ["rms_px", "opencv_rms_px", "focal_error_px", "center_error_px", "time_ms", "opencv_time_ms"],
        ["sphere"] = ["time_ms", "sphere_center_error_mm", "radius_error_mm", "sigma_mm"],
    };

    /// <summary>The rows of the CSV, or a <see cref="CalibrationReportException"/> naming the file, line and column.</summary>
    public static List<Row> Read(string path)
    {
        string file = ReportJson.ExistingFile(path);
        var lines = File.ReadAllLines(file);
        if (lines.Length == 0) throw new CalibrationReportException($"{path}: empty, a header line is needed");
        var header = lines[0].Split(',').Select(h => h.Trim()).ToArray();
        foreach (string name in Required.Concat(TableColumns.Values.SelectMany(c => c)).Distinct())
            if (!header.Contains(name)) throw new CalibrationReportException($"{path}: line 1: column {name} missing");
        int Col(string name) => System.Array.IndexOf(header, name);
        var rows = new List<Row>();
        for (int l = 1; l < lines.Length; l++)
        {
            if (lines[l].Trim().Length == 0) continue;
            var cells = lines[l].Split(',');
            if (cells.Length != header.Length)
                throw new CalibrationReportException($"{path}: line {l + 1}: {cells.Length} cells, the header has {header.Length}");
            string table = cells[Col("table")].Trim();
            if (!TableColumns.TryGetValue(table, out var needed))
                throw new CalibrationReportException($"{path}: line {l + 1}: table \"{table}\" is not intrinsics or sphere");
            double Num(string name)
            {
                string text = cells[Col(name)].Trim();
                if (!double.TryParse(text, NumberStyles.Float, CultureInfo.InvariantCulture, out double v) || !double.IsFinite(v))
                    throw new CalibrationReportException($"{path}: line {l + 1}: {name} \"{text}\" is not a number");
                return v;
            }
            double views = Num("views");
            if (views < 1 || views != Math.Floor(views))
                throw new CalibrationReportException($"{path}: line {l + 1}: views {views} is not a positive integer");
            rows.Add(new Row(table, (int)views, Num("noise_px"), needed.ToDictionary(n => n, Num), l + 1));
        }
        if (!rows.Any(r => r.Table == "intrinsics") && !rows.Any(r => r.Table == "sphere"))
            throw new CalibrationReportException($"{path}: no rows");
        return rows;
    }

    /// <summary>Writes the charts into <paramref name="dir"/>; returns the files written.</summary>
    public static List<string> Write(List<Row> rows, string dir)
    {
        Directory.CreateDirectory(dir);
        var files = new List<string>();
        var intr = rows.Where(r => r.Table == "intrinsics").ToList();
        var sph = rows.Where(r => r.Table == "sphere").ToList();
        if (intr.Count > 0)
        {
            files.Add(Save(ByNoise(intr, "focal_error_px", "Intrinsics: focal length error (mrcal, OPENCV5 truth)",
                                   "|f - f_true|, px (median)", log: true), dir, "calibration_focal_error.png"));
            var rms = ByNoise(intr, "rms_px", "Reprojection RMS: mrcal (solid) and OpenCV (dashed, open), same corners",
                              "rms over all corners, px (median)", log: true, dashed: "opencv_rms_px");
            files.Add(Save(rms, dir, "calibration_rms.png"));
        }
        if (sph.Count > 0)
        {
            var center = ByNoise(sph, "sphere_center_error_mm", "Sphere centre error (Ceres, r = 30 mm at 0.45 m)",
                                 "|centre - truth|, mm (median)", log: true);
            var target = center.Add.HorizontalLine(Y(CenterTargetMm, log: true), 1.5f, Colors.Red, LinePattern.Dashed);
            target.LegendText = $"target {CenterTargetMm} mm (0.3 px, 8 views)";
            files.Add(Save(center, dir, "calibration_sphere_center.png"));
            files.Add(Save(ByNoise(sph, "radius_error_mm", "Sphere radius error (Ceres)", "|radius - truth|, mm (median)", log: true),
                           dir, "calibration_sphere_radius.png"));
        }
        files.Add(Save(TimePlot(intr, sph), dir, "calibration_time.png"));
        return files;
    }

    private static readonly Color[] Palette = [Color.FromHex("#1f77b4"), Color.FromHex("#ff7f0e"), Color.FromHex("#2ca02c"),
                                               Color.FromHex("#d62728"), Color.FromHex("#9467bd"), Color.FromHex("#8c564b")];

    /// <summary>A metric against the number of views, one series per noise level (and optionally a dashed twin).</summary>
    private static Plot ByNoise(List<Row> rows, string metric, string title, string ylabel, bool log, string? dashed = null)
    {
        var plot = new Plot();
        var noises = rows.Select(r => r.NoisePx).Distinct().Order().ToList();
        for (int k = 0; k < noises.Count; k++)
        {
            var s = rows.Where(r => r.NoisePx == noises[k]).OrderBy(r => r.Views).ToList();
            var color = Palette[k % Palette.Length];
            var main = plot.Add.Scatter(s.Select(r => (double)r.Views).ToArray(), s.Select(r => Y(r.Values[metric], log)).ToArray(), color);
            main.LegendText = $"noise {F(noises[k])} px";
            if (dashed is not null)
                main.LegendText += $", mrcal/OpenCV {Median(s.Select(r => r.Values[metric] / r.Values[dashed])).ToString("0.0000", CultureInfo.InvariantCulture)}";
            main.LineWidth = 2;
            main.MarkerSize = 7;
            if (dashed is not null)
            {
                var twin = plot.Add.Scatter(s.Select(r => (double)r.Views).ToArray(), s.Select(r => Y(r.Values[dashed], log)).ToArray(), color);
                twin.LinePattern = LinePattern.Dashed;
                twin.MarkerShape = MarkerShape.OpenCircle;
                twin.MarkerSize = 9;
            }
        }
        Finish(plot, rows, title, ylabel, log);
        return plot;
    }

    /// <summary>Solve time against views: mrcal and OpenCV on the same corners, and the sphere's Ceres solve.</summary>
    private static Plot TimePlot(List<Row> intr, List<Row> sph)
    {
        var plot = new Plot();
        void Series(List<Row> rows, string metric, string label, Color color, LinePattern pattern)
        {
            if (rows.Count == 0) return;
            // The time barely depends on the noise: the median over the noise levels per view count.
            var byViews = rows.GroupBy(r => r.Views).OrderBy(g => g.Key).ToList();
            var sc = plot.Add.Scatter(byViews.Select(g => (double)g.Key).ToArray(),
                                      byViews.Select(g => Math.Log10(Median(g.Select(r => r.Values[metric])))).ToArray(), color);
            sc.LegendText = label;
            sc.LinePattern = pattern;
            sc.LineWidth = 2;
            sc.MarkerSize = 7;
        }
        Series(intr, "time_ms", "mrcal intrinsics (OPENCV5)", Palette[0], LinePattern.Solid);
        Series(intr, "opencv_time_ms", "OpenCV calibrateCamera (same corners)", Palette[1], LinePattern.Dashed);
        Series(sph, "time_ms", "sphere centre and radius (Ceres)", Palette[2], LinePattern.Solid);
        Finish(plot, intr.Concat(sph).ToList(), "Solve time against the number of views (median over noise levels)", "time, ms (median)", log: true);
        return plot;
    }

    private static void Finish(Plot plot, List<Row> rows, string title, string ylabel, bool log)
    {
        plot.Title(title);
        plot.XLabel("views");
        plot.YLabel(ylabel + (log ? ", log scale" : ""));
        var ticks = new ScottPlot.TickGenerators.NumericManual();
        foreach (int v in rows.Select(r => r.Views).Distinct().Order()) ticks.AddMajor(v, v.ToString(CultureInfo.InvariantCulture));
        plot.Axes.Bottom.TickGenerator = ticks;
        if (log)
        {
            // Log axis: the data are log10 values; labelled ticks at 1, 2, 5 of each decade in view,
            // unlabelled ones between.
            plot.Axes.AutoScale();
            var limits = plot.Axes.GetLimits();
            var y = new ScottPlot.TickGenerators.NumericManual();
            for (int d = (int)Math.Floor(limits.Bottom) - 1; d <= (int)Math.Ceiling(limits.Top); d++)
                for (int m = 1; m <= 9; m++)
                {
                    double at = d + Math.Log10(m);
                    if (at < limits.Bottom || at > limits.Top) continue;
                    if (m is 1 or 2 or 5) y.AddMajor(at, F(m * Math.Pow(10, d)));
                    else y.AddMinor(at);
                }
            plot.Axes.Left.TickGenerator = y;
        }
        plot.ShowLegend(Edge.Right);
    }

    private static double Y(double v, bool log) => log ? Math.Log10(Math.Max(v, 1e-6)) : v;

    private static double Median(IEnumerable<double> values)
    {
        var v = values.Order().ToList();
        return v.Count % 2 == 1 ? v[v.Count / 2] : 0.5 * (v[v.Count / 2 - 1] + v[v.Count / 2]);
    }

    private static string F(double v) => v.ToString("G4", CultureInfo.InvariantCulture);

    private static string Save(Plot plot, string dir, string name)
    {
        string path = Path.Combine(dir, name);
        AtomicFile.Write(path, temporary => plot.SavePng(temporary, 1000, 500));
        return path;
    }
}
