using System.Globalization;
using System.Text;
using System.Text.Json;
using ScottPlot;

namespace ProbeTool.CalibrationReports;

/// <summary>
/// The calibration reports beside report.json (docs/formats.md): report.md with PNG plots drawn
/// with ScottPlot from the fields of report.json alone, so any tool that has the file can redraw
/// them. The native solver writes report.json (and the outline overlays on the photos, which
/// are image work); everything else of the report is drawn here.
/// </summary>
public static class CalibrationReport
{
    private static readonly Color Inlier = Color.FromHex("#3a6ec8");
    private static readonly Color Outlier = Color.FromHex("#e03020");
    private static readonly Color Heldout = Color.FromHex("#e8902a");

    /// <summary>
    /// From DIR/report.json of <c>calibrate camera</c>: residuals.png, per_view_rms.png,
    /// uncertainty.png and report.md in DIR. Returns the files written.
    /// </summary>
    public static List<string> WriteCamera(string dir)
    {
        var r = CameraReport.Read(ReportJson.Load(Path.Combine(dir, "report.json")));
        var files = new List<string>
        {
            Save(ResidualsPlot(r), dir, "residuals.png", ImageFrameSize(r.Width, r.Height)),
            Save(PerViewPlot(r), dir, "per_view_rms.png", BarsSize(r.Views.Count)),
            Save(UncertaintyPlot(r), dir, "uncertainty.png", ImageFrameSize(r.Width, r.Height, colorbar: r.Grid is not null)),
        };
        string md = Path.Combine(dir, "report.md");
        AtomicFile.WriteAllText(md, CameraMarkdown(r, dir));
        files.Add(md);
        return files;
    }

    /// <summary>
    /// From DIR/report.json of <c>calibrate sphere</c>: per_view_rms.png and report.md in DIR,
    /// which embeds the native outline_&lt;image&gt;.png overlays that exist. Returns the files written.
    /// </summary>
    public static List<string> WriteSphere(string dir)
    {
        var r = SphereReport.Read(ReportJson.Load(Path.Combine(dir, "report.json")));
        var files = new List<string> { Save(SpherePerViewPlot(r), dir, "per_view_rms.png", BarsSize(r.Views.Count)) };
        string md = Path.Combine(dir, "report.md");
        AtomicFile.WriteAllText(md, SphereMarkdown(r, dir));
        files.Add(md);
        return files;
    }

    /// <summary>
    /// From DIR/report.json of <c>calibrate reflectance</c>: per_view_reflectance.png (each view's
    /// own R, G, B beside the overall value) and report.md in DIR. Returns the files written.
    /// </summary>
    public static List<string> WriteReflectance(string dir)
    {
        var r = ReflectanceReport.Read(ReportJson.Load(Path.Combine(dir, "report.json")));
        var files = new List<string> { Save(ReflectancePerViewPlot(r), dir, "per_view_reflectance.png", BarsSize(r.Views.Count)) };
        string md = Path.Combine(dir, "report.md");
        AtomicFile.WriteAllText(md, ReflectanceMarkdown(r, dir));
        files.Add(md);
        return files;
    }

    // ---- camera

    internal sealed record CameraView(string File, double RmsPx, int Outliers, double[] X, double[] Y, double[] Dx, double[] Dy, bool[] IsOutlier);

    internal sealed record UncertaintyGrid(double[] X, double[] Y, double[,] SigmaPx);

    internal sealed record CameraReport(
        string LensModel, int Width, int Height, double RmsPx, double? RmsAllPx, double? NoiseSigmaPx, int Points, int Outliers,
        string Selection, double? SolveTimeS, List<CameraView> Views, List<string> Rejected,
        List<(double X, double Y, double SigmaPx)> UncertaintyPoints, string UncertaintyMethod, UncertaintyGrid? Grid,
        (string LensModel, double RmsPx, double TimeS, double? InliersRmsPx)? OpenCv, List<(string LensModel, double Fit, double Heldout, double Sigma)> Candidates)
    {
        public static CameraReport Read(ReportJson j)
        {
            var root = j.Root;
            var size = j.Numbers(root, "", "imagersize", 2);
            int width = (int)size[0], height = (int)size[1];
            if (width < 1 || height < 1 || width != size[0] || height != size[1])
                throw j.Error("imagersize", $"[{size[0]}, {size[1]}] is not a positive image size");
            var views = new List<CameraView>();
            var items = j.Array(root, "", "views");
            for (int v = 0; v < items.Count; v++)
            {
                string p = $"views[{v}]";
                var view = items[v];
                var corners = j.Array(view, p, "corners_px");
                var residuals = j.Array(view, p, "residuals_px");
                var flags = j.Array(view, p, "outlier");
                if (residuals.Count != corners.Count || flags.Count != corners.Count)
                    throw j.Error($"{p}.residuals_px", $"{residuals.Count} residuals and {flags.Count} outlier flags for {corners.Count} corners");
                int n = corners.Count;
                double[] x = new double[n], y = new double[n], dx = new double[n], dy = new double[n];
                var bad = new bool[n];
                for (int i = 0; i < n; i++)
                {
                    var c = j.Numbers(corners[i], $"{p}.corners_px[{i}]", 2);
                    var d = j.Numbers(residuals[i], $"{p}.residuals_px[{i}]", 2);
                    (x[i], y[i], dx[i], dy[i]) = (c[0], c[1], d[0], d[1]);
                    bad[i] = j.Number(flags[i], $"{p}.outlier[{i}]") != 0;
                }
                views.Add(new CameraView(j.String(view, p, "file"), j.Number(view, p, "rms_px"), j.Int(view, p, "outliers"), x, y, dx, dy, bad));
            }

            var unc = j.Get(root, "", "uncertainty");
            var points = new List<(double, double, double)>();
            var up = j.Array(unc, "uncertainty", "points");
            for (int i = 0; i < up.Count; i++)
            {
                var px = j.Numbers(up[i], $"uncertainty.points[{i}]", "pixel", 2);
                points.Add((px[0], px[1], j.Number(up[i], $"uncertainty.points[{i}]", "sigma_px")));
            }
            UncertaintyGrid? grid = null;
            if (j.Optional(unc, "uncertainty", "grid") is JsonElement g)
            {
                const string gp = "uncertainty.grid";
                int cols = j.Int(g, gp, "cols"), rows = j.Int(g, gp, "rows");
                if (cols < 2 || rows < 2) throw j.Error($"{gp}.cols", $"{cols} x {rows}: at least 2 x 2 grid points are needed");
                var gx = j.Numbers(g, gp, "x", cols);
                var gy = j.Numbers(g, gp, "y", rows);
                // null (NaN in the writer) where a grid point has no projection: drawn blank.
                var cells = j.Array(g, gp, "sigma_px");
                if (cells.Count != rows * cols) throw j.Error($"{gp}.sigma_px", $"{cells.Count} numbers, {rows * cols} expected");
                var s = cells.Select((e, k) => e.ValueKind == JsonValueKind.Null ? double.NaN : j.Number(e, $"{gp}.sigma_px[{k}]")).ToArray();
                var sigma = new double[rows, cols];
                for (int r = 0; r < rows; r++)
                    for (int c = 0; c < cols; c++)
                        sigma[r, c] = s[r * cols + c];
                grid = new UncertaintyGrid(gx, gy, sigma);
            }

            (string, double, double, double?)? opencv = null;
            if (j.Optional(root, "", "opencv") is JsonElement o)
                opencv = (j.String(o, "opencv", "lensmodel"), j.Number(o, "opencv", "rms_px"), j.Number(o, "opencv", "time_s"),
                          j.Optional(o, "opencv", "inliers") is JsonElement inl ? j.Number(inl, "opencv.inliers", "rms_px") : null);
            var candidates = new List<(string, double, double, double)>();
            if (j.Optional(root, "", "candidates") is JsonElement cs)
            {
                var list = j.Array(cs, "candidates");
                for (int i = 0; i < list.Count; i++)
                {
                    string p = $"candidates[{i}]";
                    candidates.Add((j.String(list[i], p, "lensmodel"), j.Number(list[i], p, "fit_rms_px"),
                                    j.Number(list[i], p, "heldout_rms_px"), j.Number(list[i], p, "center_sigma_px")));
                }
            }
            return new CameraReport(
                j.String(root, "", "lensmodel"), width, height, j.Number(root, "", "rms_px"),
                j.Optional(root, "", "rms_all_points_px") is not null ? j.Number(root, "", "rms_all_points_px") : null,
                j.Optional(root, "", "noise_sigma_px") is not null ? j.Number(root, "", "noise_sigma_px") : null,
                j.Int(root, "", "points"), j.Int(root, "", "outliers"),
                j.Optional(root, "", "selection") is not null ? j.String(root, "", "selection") : "",
                j.Optional(root, "", "solve_time_s") is not null ? j.Number(root, "", "solve_time_s") : null,
                views, Strings(j, root, "rejected"), points,
                j.Optional(unc, "uncertainty", "method") is not null ? j.String(unc, "uncertainty", "method") : "",
                grid, opencv, candidates);
        }
    }

    /// <summary>Every corner's residual, magnified, over an image-sized frame (y down); outliers red.</summary>
    private static Plot ResidualsPlot(CameraReport r)
    {
        var plot = new Plot();
        double longest = 1e-9;
        foreach (var v in r.Views)
            for (int i = 0; i < v.X.Length; i++)
                if (!v.IsOutlier[i]) longest = Math.Max(longest, Math.Sqrt(v.Dx[i] * v.Dx[i] + v.Dy[i] * v.Dy[i]));
        // The longest inlier residual drawn as 4% of the image width; outliers are clipped to 3x that.
        double scale = Math.Max(1, Math.Round(0.04 * r.Width / longest));
        double clip = 3 * 0.04 * r.Width;
        var inliers = new List<Coordinates>();
        var outliers = new List<Coordinates>();
        foreach (var v in r.Views)
            for (int i = 0; i < v.X.Length; i++)
            {
                double dx = scale * v.Dx[i], dy = scale * v.Dy[i], len = Math.Sqrt(dx * dx + dy * dy);
                if (len > clip) (dx, dy) = (dx * clip / len, dy * clip / len);
                var line = plot.Add.Line(v.X[i], v.Y[i], v.X[i] + dx, v.Y[i] + dy);
                line.LineWidth = v.IsOutlier[i] ? 1.5f : 1;
                line.LineColor = v.IsOutlier[i] ? Outlier : Inlier.WithAlpha(0.8);
                line.MarkerSize = 0;
                (v.IsOutlier[i] ? outliers : inliers).Add(new Coordinates(v.X[i], v.Y[i]));
            }
        var mi = plot.Add.Markers(inliers.ToArray(), MarkerShape.FilledCircle, 2.5f, Inlier);
        mi.LegendText = $"inlier corners ({inliers.Count})";
        if (outliers.Count > 0)
        {
            var mo = plot.Add.Markers(outliers.ToArray(), MarkerShape.FilledCircle, 4, Outlier);
            mo.LegendText = $"outliers ({outliers.Count})";
        }
        ImageFrame(plot, r.Width, r.Height);
        plot.Title($"Residuals x{F(scale, "0")} (projection minus observation; longest inlier {F(longest, "0.000")} px), rms {F(r.RmsPx, "0.0000")} px");
        plot.ShowLegend(Alignment.LowerRight);
        return plot;
    }

    /// <summary>A bar per view (views with outliers red), the overall RMS as a line.</summary>
    private static Plot PerViewPlot(CameraReport r)
    {
        var plot = new Plot();
        var bars = r.Views.Select((v, i) => new Bar
        {
            Position = i, Value = v.RmsPx, FillColor = v.Outliers > 0 ? Outlier : Inlier, LineWidth = 0,
        }).ToList();
        plot.Add.Bars(bars);
        plot.Add.HorizontalLine(r.RmsPx, 1.5f, Colors.Black, LinePattern.Dashed);
        AddLegendLine(plot, Colors.Black, LinePattern.Dashed, $"overall {F(r.RmsPx, "0.0000")} px");
        AddLegendSwatch(plot, Inlier, "no outliers");
        if (r.Views.Any(v => v.Outliers > 0)) AddLegendSwatch(plot, Outlier, "with outliers");
        return PerViewAxes(plot, r.Views.Select(v => v.File).ToList(),
                           1.2 * Math.Max(r.RmsPx, r.Views.Select(v => v.RmsPx).DefaultIfEmpty(0).Max()),
                           $"Per-view RMS of the inlier corners, {r.LensModel}", "rms, px");
    }

    /// <summary>
    /// The 1-sigma projection uncertainty over the image: a heatmap of uncertainty.grid when the
    /// report has one, with the sampled points labelled; otherwise the points alone.
    /// </summary>
    private static Plot UncertaintyPlot(CameraReport r)
    {
        var plot = new Plot();
        if (r.Grid is { } g)
        {
            var hm = plot.Add.Heatmap(g.SigmaPx);
            // The extent spans the outer cells' centres (the grid points); row 0, the image's
            // top row of points, goes at the smallest y, drawn at the top with y down.
            hm.Extent = new CoordinateRect(g.X[0], g.X[^1], g.Y[0], g.Y[^1]);
            hm.Colormap = new ScottPlot.Colormaps.Viridis();
            hm.NaNCellColor = Colors.Transparent;
            var bar = plot.Add.ColorBar(hm);
            bar.Label = "1-sigma, px";
        }
        foreach (var (x, y, s) in r.UncertaintyPoints)
        {
            plot.Add.Marker(x, y, MarkerShape.FilledCircle, 8, Outlier);
            var t = plot.Add.Text($"{F(s, "0.000")} px", x, y);
            t.LabelFontSize = 13;
            t.LabelBackgroundColor = Colors.White.WithAlpha(0.8);
            t.LabelAlignment = x < 0.5 * r.Width ? Alignment.UpperLeft : Alignment.UpperRight;
            t.OffsetY = 6;
        }
        ImageFrame(plot, r.Width, r.Height);
        plot.Title(r.Grid is null
            ? "Projection uncertainty (1-sigma, worst direction) at the centre and corners"
            : "Projection uncertainty (1-sigma, worst direction) over the image");
        return plot;
    }

    private static string CameraMarkdown(CameraReport r, string dir)
    {
        var md = new StringBuilder("# Camera calibration\n\n");
        md.Append($"- lens model: {r.LensModel}" + (r.Selection.Length > 0 ? $" ({r.Selection})" : "") + "\n");
        md.Append($"- image: {r.Width} x {r.Height}; views: {r.Views.Count} used, {r.Rejected.Count} rejected\n");
        md.Append($"- rms_px: {F(r.RmsPx, "0.0000")} px over {r.Points - r.Outliers} inlier corners, {r.Outliers} outliers of {r.Points}");
        if (r.RmsAllPx is double all) md.Append($"; all corners {F(all, "0.0000")} px");
        md.Append('\n');
        if (r.OpenCv is var (ocvModel, ocvRms, ocvTime, ocvInliers))
        {
            md.Append($"- OpenCV calibrateCamera ({ocvModel}, same corners): {F(ocvRms, "0.0000")} px");
            if (r.RmsAllPx is double a) md.Append($"; ours over all corners / OpenCV's = {F(a / ocvRms, "0.0000")}");
            if (ocvInliers is double oi) md.Append($"; refitted on mrcal's inliers {F(oi, "0.0000")} px, rms_px / that = {F(r.RmsPx / oi, "0.0000")}");
            md.Append($"; time {F(1e3 * ocvTime, "0.0")} ms" + (r.SolveTimeS is double t ? $" against mrcal's {F(1e3 * t, "0.0")} ms" : "") + "\n");
        }
        if (r.NoiseSigmaPx is double n) md.Append($"- corner noise estimated from the residuals: {F(n, "0.000")} px per coordinate\n");
        if (r.UncertaintyPoints.Count > 0)
        {
            md.Append($"- projection uncertainty (1-sigma): {F(r.UncertaintyPoints[0].SigmaPx, "0.000")} px at ({F(r.UncertaintyPoints[0].X, "0")}, {F(r.UncertaintyPoints[0].Y, "0")})");
            if (r.UncertaintyPoints.Count > 1) md.Append($", up to {F(r.UncertaintyPoints.Skip(1).Max(p => p.SigmaPx), "0.000")} px near the corners");
            if (r.Grid is { } g) md.Append($", {F(Max(g.SigmaPx), "0.000")} px at most over the {g.X.Length} x {g.Y.Length} grid");
            md.Append('\n');
        }
        if (r.UncertaintyMethod.Length > 0) md.Append($"- uncertainty method: {r.UncertaintyMethod}\n");
        if (r.Candidates.Count > 0)
        {
            md.Append("\n## Lens models compared\n\n| model | fit rms px | held-out rms px | centre 1-sigma px |\n|---|---|---|---|\n");
            foreach (var c in r.Candidates)
                md.Append($"| {c.LensModel}{(c.LensModel == r.LensModel ? " (chosen)" : "")} | {F(c.Fit, "0.0000")} | {F(c.Heldout, "0.0000")} | {F(c.Sigma, "0.000")} |\n");
        }
        Image(md, dir, "residuals.png", "Residuals", "Each corner's residual, magnified (the title says how much); outliers red, drawn at most 3x as long as the longest inlier.");
        Image(md, dir, "per_view_rms.png", "Per-view RMS", "Views with outliers red; the dashed line is the overall rms_px.");
        Image(md, dir, "uncertainty.png", "Projection uncertainty", "");
        var worst = r.Views.Select((v, i) => (v, i)).Where(t => t.v.Outliers > 0).OrderByDescending(t => t.v.Outliers).Take(10).ToList();
        if (worst.Count > 0)
        {
            md.Append("\n## Views with outliers\n\n| view | file | rms px | outliers |\n|---|---|---|---|\n");
            foreach (var (v, i) in worst) md.Append($"| {i} | {v.File} | {F(v.RmsPx, "0.0000")} | {v.Outliers} |\n");
        }
        Rejected(md, r.Rejected);
        return md.ToString();
    }

    // ---- sphere

    internal sealed record SphereView(string Name, double EdgeRmsPx, double? TagRmsPx, bool Heldout);

    internal sealed record SphereReport(
        double[] CenterM, double RadiusM, double[] CenterSigmaMm, double RadiusSigmaMm, double[]? GuessCenterM, double? GuessRadiusM,
        double TagRmsPx, double EdgeRmsPx, double HeldoutEdgeRmsPx, double SpreadDeg, double SolveTimeS, string Ceres,
        List<SphereView> Views, List<string> Rejected)
    {
        public static SphereReport Read(ReportJson j)
        {
            var root = j.Root;
            var s = j.Get(root, "", "sphere");
            var views = new List<SphereView>();
            var items = j.Array(root, "", "views");
            for (int v = 0; v < items.Count; v++)
            {
                string p = $"views[{v}]";
                views.Add(new SphereView(j.String(items[v], p, "name"), j.Number(items[v], p, "edge_rms_px"),
                                         j.Optional(items[v], p, "tag_rms_px") is not null ? j.Number(items[v], p, "tag_rms_px") : null,
                                         j.Bool(items[v], p, "heldout", false)));
            }
            var guess = j.Optional(root, "", "first_guess");
            return new SphereReport(
                j.Numbers(s, "sphere", "center_m", 3), j.Number(s, "sphere", "radius_m"),
                j.Numbers(s, "sphere", "center_sigma_mm", 3), j.Number(s, "sphere", "radius_sigma_mm"),
                guess is JsonElement g ? j.Numbers(g, "first_guess", "center_m", 3) : null,
                guess is JsonElement g2 ? j.Number(g2, "first_guess", "radius_m") : null,
                j.Number(root, "", "tag_rms_px"), j.Number(root, "", "edge_rms_px"),
                j.Optional(root, "", "heldout_edge_rms_px") is not null ? j.Number(root, "", "heldout_edge_rms_px") : -1,
                j.Number(root, "", "spread_deg"), j.Number(root, "", "solve_time_s"),
                j.Optional(root, "", "ceres") is not null ? j.String(root, "", "ceres") : "",
                views, Strings(j, root, "rejected"));
        }
    }

    /// <summary>Per view, the silhouette and the tag RMS side by side; held-out views orange; the fitted views' overall lines.</summary>
    private static Plot SpherePerViewPlot(SphereReport r)
    {
        var plot = new Plot();
        bool tags = r.Views.Any(v => v.TagRmsPx is not null);
        double w = tags ? 0.4 : 0.8;
        var edge = r.Views.Select((v, i) => new Bar
        {
            Position = tags ? i - 0.2 : i, Value = v.EdgeRmsPx, Size = w, FillColor = v.Heldout ? Heldout : Inlier, LineWidth = 0,
        }).ToList();
        plot.Add.Bars(edge);
        AddLegendSwatch(plot, Inlier, "silhouette rms (fitted views)");
        if (r.Views.Any(v => v.Heldout)) AddLegendSwatch(plot, Heldout, "silhouette rms (held-out views)");
        plot.Add.HorizontalLine(r.EdgeRmsPx, 1.5f, Inlier, LinePattern.Dashed);
        AddLegendLine(plot, Inlier, LinePattern.Dashed, $"silhouette overall {F(r.EdgeRmsPx, "0.000")} px");
        if (tags)
        {
            var tagColor = Color.FromHex("#7a7a7a");
            plot.Add.Bars(r.Views.Select((v, i) => new Bar
            {
                Position = i + 0.2, Value = v.TagRmsPx ?? 0, Size = w, FillColor = tagColor, LineWidth = 0,
                FillHatch = v.Heldout ? new ScottPlot.Hatches.Striped() : null, FillHatchColor = Heldout,
            }).ToList());
            AddLegendSwatch(plot, tagColor, "tag corner rms");
            plot.Add.HorizontalLine(r.TagRmsPx, 1.5f, tagColor, LinePattern.Dotted);
            AddLegendLine(plot, tagColor, LinePattern.Dotted, $"tag overall {F(r.TagRmsPx, "0.000")} px");
        }
        double top = new[] { r.EdgeRmsPx, r.TagRmsPx }.Concat(r.Views.Select(v => Math.Max(v.EdgeRmsPx, v.TagRmsPx ?? 0))).Max();
        return PerViewAxes(plot, r.Views.Select(v => v.Name).ToList(), 1.3 * top, "Sphere calibration: per-view RMS", "rms, px");
    }

    private static string SphereMarkdown(SphereReport r, string dir)
    {
        var md = new StringBuilder("# Sphere calibration\n\n");
        string Mm(double[] v) => $"({F(1e3 * v[0], "0.00")}, {F(1e3 * v[1], "0.00")}, {F(1e3 * v[2], "0.00")}) mm";
        md.Append($"- centre: {Mm(r.CenterM)} in the marker frame, 1-sigma ({F(r.CenterSigmaMm[0], "0.000")}, {F(r.CenterSigmaMm[1], "0.000")}, {F(r.CenterSigmaMm[2], "0.000")}) mm\n");
        md.Append(r.RadiusSigmaMm > 0
            ? $"- radius: {F(1e3 * r.RadiusM, "0.00")} mm, 1-sigma {F(r.RadiusSigmaMm, "0.000")} mm\n"
            : $"- radius: {F(1e3 * r.RadiusM, "0.00")} mm (given)\n");
        if (r.GuessCenterM is { } gc)
            md.Append($"- first guess: centre {Mm(gc)}, radius {F(1e3 * (r.GuessRadiusM ?? 0), "0.00")} mm\n");
        int held = r.Views.Count(v => v.Heldout);
        md.Append($"- views: {r.Views.Count - held} fitted, {held} held out, {r.Rejected.Count} rejected; directions span {F(r.SpreadDeg, "0.0")} deg\n");
        md.Append($"- residuals: tag corners {F(r.TagRmsPx, "0.000")} px, silhouette {F(r.EdgeRmsPx, "0.000")} px");
        if (r.HeldoutEdgeRmsPx >= 0) md.Append($", held-out silhouettes {F(r.HeldoutEdgeRmsPx, "0.000")} px");
        md.Append('\n');
        md.Append($"- solve: {F(1e3 * r.SolveTimeS, "0.0")} ms" + (r.Ceres.Length > 0 ? $" ({r.Ceres})" : "") + "\n");
        Image(md, dir, "per_view_rms.png", "Per-view RMS", "Silhouette points across the outline and tag corners, per view.");
        var outlines = r.Views.Select(v => "outline_" + Path.GetFileNameWithoutExtension(v.Name) + ".png")
                              .Where(f => File.Exists(Path.Combine(dir, f))).ToList();
        if (outlines.Count > 0)
        {
            md.Append("\n## Outlines over the views\n\nThe solved outline red, the silhouette points used green, the tag corners blue.\n\n");
            foreach (string f in outlines) md.Append($"![{f}]({f})\n");
        }
        Rejected(md, r.Rejected);
        return md.ToString();
    }

    // ---- reflectance

    internal sealed record ReflectanceView(string File, int DirectPixels, int MirrorPixels, double[]? Reflectance);

    internal sealed record ReflectanceReport(double[] Reflectance, double[] Previous, int DirectPixels, int MirrorPixels, int Cells,
                                             string Response, double[]? ViewSpread, double TimeS, List<ReflectanceView> Views,
                                             List<string> Rejected)
    {
        public static ReflectanceReport Read(ReportJson j)
        {
            var root = j.Root;
            var views = new List<ReflectanceView>();
            var items = j.Array(root, "", "views");
            for (int v = 0; v < items.Count; v++)
            {
                string p = $"views[{v}]";
                views.Add(new ReflectanceView(j.String(items[v], p, "file"), j.Int(items[v], p, "direct_pixels"), j.Int(items[v], p, "mirror_pixels"),
                                              j.Optional(items[v], p, "reflectance") is not null ? j.Numbers(items[v], p, "reflectance", 3) : null));
            }
            return new ReflectanceReport(
                j.Numbers(root, "", "reflectance", 3), j.Numbers(root, "", "previous_reflectance", 3),
                j.Int(root, "", "direct_pixels"), j.Int(root, "", "mirror_pixels"), j.Int(root, "", "cells"), j.String(root, "", "response"),
                j.Optional(root, "", "view_spread") is not null ? j.Numbers(root, "", "view_spread", 3) : null,
                j.Number(root, "", "time_s"), views, Strings(j, root, "rejected"));
        }
    }

    private static readonly Color[] Channels = [Color.FromHex("#d03a2a"), Color.FromHex("#3a9a3a"), Color.FromHex("#3a5ad0")];

    private static Plot ReflectancePerViewPlot(ReflectanceReport r)
    {
        var plot = new Plot();
        string[] names = ["R", "G", "B"];
        for (int c = 0; c < 3; c++)
        {
            int ch = c;
            plot.Add.Bars(r.Views.Select((v, i) => new Bar
            {
                Position = i + (ch - 1) * 0.27, Value = v.Reflectance?[ch] ?? 0, Size = 0.25, FillColor = Channels[ch], LineWidth = 0,
            }).ToList());
            plot.Add.HorizontalLine(r.Reflectance[c], 1.5f, Channels[c], LinePattern.Dashed);
            AddLegendLine(plot, Channels[c], LinePattern.Dashed, $"{names[c]} overall {F(r.Reflectance[c], "0.0000")}");
        }
        double top = r.Reflectance.Concat(r.Views.SelectMany(v => v.Reflectance ?? [])).Max();
        return PerViewAxes(plot, r.Views.Select(v => Path.GetFileName(v.File)).ToList(), 1.25 * top,
                           "Mirror reflectance: each view alone (no bar: too few mirror pixels)", "reflectance (mirror / direct)");
    }

    private static string ReflectanceMarkdown(ReflectanceReport r, string dir)
    {
        var md = new StringBuilder("# Mirror reflectance\n\n");
        string Rgb(double[] v) => $"({F(v[0], "0.0000")}, {F(v[1], "0.0000")}, {F(v[2], "0.0000")})";
        md.Append($"- reflectance: {Rgb(r.Reflectance)} linear RGB (was {Rgb(r.Previous)})\n");
        md.Append($"- pixels: {r.DirectPixels} direct, {r.MirrorPixels} in the mirror, over {r.Cells} border cells\n");
        md.Append($"- views: {r.Views.Count} used, {r.Rejected.Count} rejected" +
                  (r.ViewSpread is { } s ? $"; spread of the views' own values {Rgb(s)}" : "") + "\n");
        md.Append($"- response: {r.Response}; time {F(1e3 * r.TimeS, "0.0")} ms\n");
        Image(md, dir, "per_view_reflectance.png", "Per-view reflectance",
              "Each view's own value per channel against the overall one: a view far off sees the border badly (motion, clipping, a reflection on the paper).");
        Rejected(md, r.Rejected);
        return md.ToString();
    }

    // ---- shared

    private static string F(double v, string format) => v.ToString(format, CultureInfo.InvariantCulture);

    private static double Max(double[,] a) => a.Cast<double>().Where(double.IsFinite).DefaultIfEmpty(double.NaN).Max();

    private static List<string> Strings(ReportJson j, JsonElement root, string name)
    {
        if (j.Optional(root, "", name) is not JsonElement v) return [];
        var items = j.Array(v, name);
        return items.Select((e, i) => e.ValueKind == JsonValueKind.String ? e.GetString()! : throw j.Error($"{name}[{i}]", "not a string")).ToList();
    }

    private static void Image(StringBuilder md, string dir, string file, string title, string caption)
    {
        if (!File.Exists(Path.Combine(dir, file))) return;
        md.Append($"\n## {title}\n\n![{title}]({file})\n");
        if (caption.Length > 0) md.Append($"\n{caption}\n");
    }

    private static void Rejected(StringBuilder md, List<string> rejected)
    {
        if (rejected.Count == 0) return;
        md.Append("\n## Rejected images\n\n");
        foreach (string why in rejected) md.Append($"- {why}\n");
    }

    /// <summary>Axes that are the image: x right, y down, 1 px = 1 unit, limits the image's edges.</summary>
    private static void ImageFrame(Plot plot, int width, int height)
    {
        plot.Axes.SetLimits(-0.5, width - 0.5, height - 0.5, -0.5);
        plot.XLabel("x, px");
        plot.YLabel("y, px (down)");
    }

    private static (int W, int H) ImageFrameSize(int width, int height, bool colorbar = false)
    {
        // About 1000 px wide, the data area with the image's aspect (plus room for the labels).
        int w = 1000, plotW = colorbar ? 820 : 900;
        return (w, (int)Math.Round(plotW * (double)height / width) + 110);
    }

    private static (int W, int H) BarsSize(int views) => (Math.Clamp(320 + 28 * views, 900, 2600), 460);

    /// <summary>The frame of a per-view bar chart: one named tick per view, y from 0 to <paramref name="top"/>, the legend right.</summary>
    private static Plot PerViewAxes(Plot plot, List<string> names, double top, string title, string yLabel)
    {
        ViewTicks(plot, names);
        plot.Axes.SetLimitsY(0, top + 1e-9);
        plot.Axes.SetLimitsX(-0.6, Math.Max(1, names.Count) - 0.4);
        plot.Title(title);
        plot.YLabel(yLabel);
        plot.ShowLegend(Edge.Right);
        return plot;
    }

    private static void ViewTicks(Plot plot, List<string> names)
    {
        var ticks = new ScottPlot.TickGenerators.NumericManual();
        int every = Math.Max(1, (int)Math.Ceiling(names.Count / 40.0));
        for (int i = 0; i < names.Count; i += every)
            ticks.AddMajor(i, names.Count <= 16 ? Path.GetFileNameWithoutExtension(names[i]) : i.ToString(CultureInfo.InvariantCulture));
        plot.Axes.Bottom.TickGenerator = ticks;
        if (names.Count <= 16)
        {
            // Slanted file names; ScottPlot does not size the axis for rotated labels, so reserve room.
            plot.Axes.Bottom.TickLabelStyle.Rotation = -30;
            plot.Axes.Bottom.TickLabelStyle.Alignment = Alignment.MiddleRight;
            int longest = names.Max(n => Path.GetFileNameWithoutExtension(n).Length);
            plot.Axes.Bottom.MinimumSize = Math.Min(160, 20 + 4 * longest);
        }
        else
            plot.XLabel("view (the index into report.json's views)");
    }

    private static void AddLegendSwatch(Plot plot, Color color, string text) =>
        plot.Legend.ManualItems.Add(new LegendItem { LabelText = text, FillColor = color, LineWidth = 0 });

    private static void AddLegendLine(Plot plot, Color color, LinePattern pattern, string text) =>
        plot.Legend.ManualItems.Add(new LegendItem { LabelText = text, LineColor = color, LineWidth = 1.5f, LinePattern = pattern });

    private static string Save(Plot plot, string dir, string name, (int W, int H) size)
    {
        string path = Path.Combine(dir, name);
        AtomicFile.Write(path, temporary => plot.SavePng(temporary, size.W, size.H));
        return path;
    }
}
