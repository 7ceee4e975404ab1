using System.Globalization;
using System.Text;
using System.Text.RegularExpressions;
using ProbeTool.CalibrationReports;

namespace ProbeTool.Cli.Tests;

/// <summary>
/// The managed calibration reports from hand-written report.json files (docs/formats.md): the
/// plots exist at their size and show what they should, report.md embeds exactly the PNGs there
/// are, and a bad file is refused naming the file and the field.
/// </summary>
[TestFixture]
public partial class CalibrationReportTests
{
    private string _root = "";

    [SetUp]
    public void SetUp()
    {
        _root = TestRunFolder.Path("calibration-report", TestContext.CurrentContext.Test.Name);
        if (Directory.Exists(_root)) Directory.Delete(_root, true);
        Directory.CreateDirectory(_root);
    }

    private static string N(double v) => v.ToString("R", CultureInfo.InvariantCulture);

    /// <summary>
    /// A 640x480 camera report: 3 views of 12 corners, one outlier in view 1; with
    /// <paramref name="grid"/>, an uncertainty grid of 8 x 6 points whose sigma grows down the image.
    /// </summary>
    private static string CameraJson(bool grid, string? dropField = null)
    {
        var views = new List<string>();
        for (int v = 0; v < 3; v++)
        {
            var corners = new List<string>();
            var residuals = new List<string>();
            var outlier = new List<string>();
            for (int i = 0; i < 12; i++)
            {
                double x = 80 + 40 * (i % 4) + 150 * v, y = 100 + 60 * (i / 4) + 20 * v;
                bool bad = v == 1 && i == 5;
                corners.Add($"[{N(x)}, {N(y)}]");
                residuals.Add(bad ? "[12.0, -9.0]" : $"[{N(0.2 * Math.Cos(i + v))}, {N(0.2 * Math.Sin(i + v))}]");
                outlier.Add(bad ? "1" : "0");
            }
            string rms = dropField == "views[1].rms_px" && v == 1 ? "" : $"\"rms_px\": {N(0.2 + 0.05 * v)}, ";
            views.Add($"{{\"file\": \"shot_{v}.png\", {rms}\"outliers\": {(v == 1 ? 1 : 0)}, " +
                      $"\"R_cb\": [1,0,0,0,1,0,0,0,1], \"t_cb_m\": [0,0,0.5], " +
                      $"\"corners_px\": [{string.Join(", ", corners)}], \"residuals_px\": [{string.Join(", ", residuals)}], " +
                      $"\"outlier\": [{string.Join(", ", outlier)}]}}");
        }
        string gridJson = "";
        if (grid)
        {
            const int cols = 8, rows = 6;
            var xs = Enumerable.Range(0, cols).Select(c => N(20 + c * 600.0 / (cols - 1)));
            var ys = Enumerable.Range(0, rows).Select(r => N(20 + r * 440.0 / (rows - 1)));
            int count = dropField == "uncertainty.grid.sigma_px" ? rows * cols - 1 : rows * cols;
            // Row-major, growing with the row (y); the top right point has no value (null: drawn blank).
            var sigma = Enumerable.Range(0, count).Select(k => k == cols - 1 ? "null" : N(0.05 + 0.1 * (k / cols)));
            gridJson = $", \"grid\": {{\"cols\": {cols}, \"rows\": {rows}, \"x\": [{string.Join(", ", xs)}], " +
                       $"\"y\": [{string.Join(", ", ys)}], \"sigma_px\": [{string.Join(", ", sigma)}]}}";
        }
        return $$"""
        {
          "lensmodel": "LENSMODEL_OPENCV5", "intrinsics": [600, 600, 320, 240, 0, 0, 0, 0, 0], "imagersize": [640, 480],
          "board": {"spec": "chessboard:4x3:0.03", "cols": 4, "rows": 3, "square_m": 0.03},
          "rms_px": 0.2236, "rms_all_points_px": 1.31, "noise_sigma_px": 0.2, "points": 36, "outliers": 1,
          "selection": "requested", "solve_time_s": 0.012, "rejected": ["blurry.png: chessboard 4x3 not found"],
          "views": [{{string.Join(",\n", views)}}],
          "candidates": [],
          "uncertainty": {"method": "test", "points": [
             {"pixel": [319.5, 239.5], "sigma_px": 0.08}, {"pixel": [32, 24], "sigma_px": 0.21}, {"pixel": [607, 24], "sigma_px": 0.2},
             {"pixel": [32, 455], "sigma_px": 0.55}, {"pixel": [607, 455], "sigma_px": 0.56}]{{gridJson}}},
          "opencv": {"lensmodel": "LENSMODEL_OPENCV5", "rms_px": 1.30, "intrinsics": [600, 600, 320, 240, 0, 0, 0, 0, 0], "time_s": 0.02,
                     "intrinsics_minus_opencv": [0, 0, 0, 0], "rms_ratio_mrcal_over_opencv": 1.0077}
        }
        """;
    }

    private static string SphereJson() => """
        {
          "sphere": {"center_m": [0.12, 0.0, 0.03], "radius_m": 0.03, "center_sigma_mm": [0.1, 0.12, 0.2], "radius_sigma_mm": 0.05},
          "first_guess": {"center_m": [0.121, 0.001, 0.031], "radius_m": 0.0302},
          "tag_rms_px": 0.3, "edge_rms_px": 0.25, "heldout_edge_rms_px": 0.4, "spread_deg": 80, "solve_time_s": 0.05,
          "ceres": "Ceres Solver Report: Iterations: 6", "rejected": ["frame_9.png: tag tag36h11 #0 not found"],
          "views": [
            {"name": "frame_0.png", "edge_rms_px": 0.2, "tag_rms_px": 0.3, "heldout": false, "R_cm": [1,0,0,0,1,0,0,0,1], "t_cm_m": [0,0,0.4]},
            {"name": "frame_1.png", "edge_rms_px": 0.3, "tag_rms_px": 0.25, "heldout": false, "R_cm": [1,0,0,0,1,0,0,0,1], "t_cm_m": [0,0,0.4]},
            {"name": "frame_2.png", "edge_rms_px": 0.4, "tag_rms_px": 0.2, "heldout": true, "R_cm": [1,0,0,0,1,0,0,0,1], "t_cm_m": [0,0,0.4]}
          ]
        }
        """;

    private string Dir(string name, string json)
    {
        string dir = Path.Combine(_root, name);
        Directory.CreateDirectory(dir);
        File.WriteAllText(Path.Combine(dir, "report.json"), json);
        return dir;
    }

    /// <summary>A PNG's width and height from its IHDR chunk.</summary>
    private static (int W, int H) PngSize(string path)
    {
        byte[] b = File.ReadAllBytes(path);
        Assert.That(b.Length, Is.GreaterThan(1000), path);  // a drawn chart, not an empty file
        Assert.That(b[1..4], Is.EqualTo("PNG"u8.ToArray()), path);
        int Be(int o) => (b[o] << 24) | (b[o + 1] << 16) | (b[o + 2] << 8) | b[o + 3];
        return (Be(16), Be(20));
    }

    [GeneratedRegex(@"!\[[^\]]*\]\(([^)]+)\)")]
    private static partial Regex ImageLink();

    /// <summary>report.md embeds every PNG of the folder and only files that exist.</summary>
    private static void AssertMarkdownEmbedsEveryPng(string dir)
    {
        string md = File.ReadAllText(Path.Combine(dir, "report.md"));
        var linked = ImageLink().Matches(md).Select(m => m.Groups[1].Value).ToHashSet();
        var pngs = Directory.GetFiles(dir, "*.png").Select(Path.GetFileName).ToHashSet();
        Assert.That(linked, Is.EquivalentTo(pngs!), md);
    }

    [Test]
    public void CameraReportWithoutGridLabelsThePoints()
    {
        string dir = Dir("no-grid", CameraJson(grid: false));
        var files = CalibrationReport.WriteCamera(dir);
        Assert.That(files.Select(Path.GetFileName), Is.EquivalentTo(new[] { "residuals.png", "per_view_rms.png", "uncertainty.png", "report.md" }));
        // Image-sized frames: the 640x480 data area scaled to 900 px wide plus 110 px for labels.
        Assert.That(PngSize(Path.Combine(dir, "residuals.png")), Is.EqualTo((1000, 785)));
        Assert.That(PngSize(Path.Combine(dir, "uncertainty.png")), Is.EqualTo((1000, 785)));
        Assert.That(PngSize(Path.Combine(dir, "per_view_rms.png")), Is.EqualTo((900, 460)));
        AssertMarkdownEmbedsEveryPng(dir);
        string md = File.ReadAllText(Path.Combine(dir, "report.md"));
        Assert.That(md, Does.Contain("0.080 px at (320, 240)"));
        Assert.That(md, Does.Contain("up to 0.560 px near the corners"));
        Assert.That(md, Does.Contain("blurry.png: chessboard 4x3 not found"));
        Assert.That(md, Does.Contain("| 1 | shot_1.png | 0.2500 | 1 |"));  // the view with the outlier
        Assert.That(md, Does.Contain("1.3000 px"));  // OpenCV's rms beside ours
    }

    [Test]
    public void CameraReportWithGridDrawsTheHeatmapYDown()
    {
        string dir = Dir("grid", CameraJson(grid: true));
        CalibrationReport.WriteCamera(dir);
        string png = Path.Combine(dir, "uncertainty.png");
        // Narrower data area (820 px) to leave room for the colour bar.
        Assert.That(PngSize(png), Is.EqualTo((1000, 725)));
        AssertMarkdownEmbedsEveryPng(dir);
        Assert.That(File.ReadAllText(Path.Combine(dir, "report.md")), Does.Contain("0.550 px at most over the 8 x 6 grid"));
        // The fixture's sigma grows with y: with y down, viridis' yellow (high) lies below its purple (low).
        using var image = NativeImage.Load(png);
        byte[] rgb = image.ReadBytes();
        int w = image.Width, h = image.Height, ch = image.Channels;
        double yellowRows = 0, purpleRows = 0;
        int yellow = 0, purple = 0;
        for (int y = 0; y < h; y++)
            for (int x = 200; x < 400; x++)  // left of the centre label, inside the data area
            {
                int o = (y * w + x) * ch;
                byte r = rgb[o], g = rgb[o + 1], b = rgb[o + 2];
                if (r > 180 && g > 180 && b < 90) { yellowRows += y; yellow++; }
                if (r > 50 && r < 110 && g < 40 && b > 70) { purpleRows += y; purple++; }
            }
        Assert.That(yellow, Is.GreaterThan(1000), "high sigma drawn");
        Assert.That(purple, Is.GreaterThan(1000), "low sigma drawn");
        Assert.That(yellowRows / yellow, Is.GreaterThan(purpleRows / purple + 200), "high sigma at the bottom of the image");
    }

    [Test]
    public void SphereReportEmbedsTheOutlinesThatExist()
    {
        string dir = Dir("sphere", SphereJson());
        // The native solver draws the outlines over the photos; two of the three are here.
        foreach (string stem in new[] { "frame_0", "frame_2" })
        {
            var p = new ScottPlot.Plot();
            p.Add.Circle(0, 0, 1);
            p.SavePng(Path.Combine(dir, $"outline_{stem}.png"), 64, 48);
        }
        var files = CalibrationReport.WriteSphere(dir);
        Assert.That(files.Select(Path.GetFileName), Is.EquivalentTo(new[] { "per_view_rms.png", "report.md" }));
        Assert.That(PngSize(Path.Combine(dir, "per_view_rms.png")), Is.EqualTo((900, 460)));
        AssertMarkdownEmbedsEveryPng(dir);
        string md = File.ReadAllText(Path.Combine(dir, "report.md"));
        Assert.That(md, Does.Contain("2 fitted, 1 held out, 1 rejected"));
        Assert.That(md, Does.Contain("(120.00, 0.00, 30.00) mm"));
        Assert.That(md, Does.Not.Contain("outline_frame_1.png"));
    }

    [Test]
    public void ReflectanceReportPlotsEveryViewAndNamesABadField()
    {
        const string json = """
            {
              "reflectance": [0.80, 0.72, 0.60], "previous_reflectance": [0.8, 0.8, 0.8], "direct_rgb": [0.5, 0.5, 0.5],
              "mirror_rgb": [0.4, 0.36, 0.3], "direct_pixels": 30000, "mirror_pixels": 300, "cells": 23, "response": "frames.json",
              "views_measured": 2, "view_spread": [0.01, 0.004, 0.006], "time_s": 0.4, "rejected": ["frame_3.png: tag tag36h11 #0 not found"],
              "views": [
                {"file": "frame_0.png", "direct_pixels": 10000, "mirror_pixels": 150, "reflectance": [0.81, 0.72, 0.60]},
                {"file": "frame_1.png", "direct_pixels": 10000, "mirror_pixels": 140, "reflectance": [0.80, 0.72, 0.61]},
                {"file": "frame_2.png", "direct_pixels": 10000, "mirror_pixels": 10, "reflectance": null}
              ]
            }
            """;
        string dir = Dir("reflectance", json);
        var files = CalibrationReport.WriteReflectance(dir);
        Assert.That(files.Select(Path.GetFileName), Is.EquivalentTo(new[] { "per_view_reflectance.png", "report.md" }));
        Assert.That(PngSize(Path.Combine(dir, "per_view_reflectance.png")), Is.EqualTo((900, 460)));
        AssertMarkdownEmbedsEveryPng(dir);
        string md = File.ReadAllText(Path.Combine(dir, "report.md"));
        Assert.That(md, Does.Contain("(0.8000, 0.7200, 0.6000) linear RGB (was (0.8000, 0.8000, 0.8000))"));
        Assert.That(md, Does.Contain("3 used, 1 rejected").And.Contain("frame_3.png: tag tag36h11 #0 not found"));
        string bad = Dir("reflectance-bad", json.Replace("\"cells\": 23", "\"cells\": \"many\""));
        var e = Assert.Throws<CalibrationReportException>(() => CalibrationReport.WriteReflectance(bad));
        Assert.That(e!.Message, Does.Contain(Path.Combine(bad, "report.json")).And.Contain("cells"));
    }

    [Test]
    public void BadReportNamesTheFileAndTheField()
    {
        string missing = Path.Combine(Dir("missing", CameraJson(grid: false, dropField: "views[1].rms_px")), "report.json");
        var e = Assert.Throws<CalibrationReportException>(() => CalibrationReport.WriteCamera(Path.GetDirectoryName(missing)!));
        Assert.That(e!.Message, Does.Contain(missing).And.Contain("views[1].rms_px").And.Contain("missing"));

        string shortGrid = Path.Combine(Dir("short-grid", CameraJson(grid: true, dropField: "uncertainty.grid.sigma_px")), "report.json");
        e = Assert.Throws<CalibrationReportException>(() => CalibrationReport.WriteCamera(Path.GetDirectoryName(shortGrid)!));
        Assert.That(e!.Message, Does.Contain(shortGrid).And.Contain("uncertainty.grid.sigma_px").And.Contain("47 numbers, 48 expected"));

        string sphere = Path.Combine(Dir("sphere-bad", SphereJson().Replace("\"spread_deg\": 80", "\"spread_deg\": \"wide\"")), "report.json");
        e = Assert.Throws<CalibrationReportException>(() => CalibrationReport.WriteSphere(Path.GetDirectoryName(sphere)!));
        Assert.That(e!.Message, Does.Contain(sphere).And.Contain("spread_deg: not a number"));

        string notJson = Path.Combine(Dir("not-json", "{\"views\": ["), "report.json");
        e = Assert.Throws<CalibrationReportException>(() => CalibrationReport.WriteCamera(Path.GetDirectoryName(notJson)!));
        Assert.That(e!.Message, Does.Contain(notJson).And.Contain("not valid JSON"));
        Assert.That(File.Exists(Path.Combine(Path.GetDirectoryName(notJson)!, "report.md")), Is.False);
    }

    // ---- the benchmark's charts

    private static string BenchCsv()
    {
        var csv = new StringBuilder("table,views,noise_px,rms_px,opencv_rms_px,focal_error_px,center_error_px,time_ms,opencv_time_ms,sphere_center_error_mm,radius_error_mm,sigma_mm,first_guess_error_mm\n");
        foreach (int v in new[] { 3, 5, 8 })
            foreach (double n in new[] { 0.1, 0.3 })
            {
                csv.Append(CultureInfo.InvariantCulture, $"intrinsics,{v},{n},{1.4 * n},{1.4 * n},{10 * n / v},{12 * n / v},{5 * v},{7 * v},,,,\n");
                csv.Append(CultureInfo.InvariantCulture, $"sphere,{v},{n},,,,,{4 * v},,{2 * n / v},{0.1 * n / v},{n / v},{3 * n / v}\n");
            }
        return csv.ToString();
    }

    [Test]
    public void BenchChartsAreDrawnFromTheCsv()
    {
        string csv = Path.Combine(_root, "bench.csv");
        File.WriteAllText(csv, BenchCsv());
        var rows = CalibrationBenchCharts.Read(csv);
        Assert.That(rows.Count(r => r.Table == "sphere"), Is.EqualTo(6));
        Assert.That(rows.Single(r => r.Table == "intrinsics" && r.Views == 5 && r.NoisePx == 0.3).Values["opencv_time_ms"], Is.EqualTo(35));
        var files = CalibrationBenchCharts.Write(rows, Path.Combine(_root, "charts"));
        Assert.That(files.Select(Path.GetFileName), Is.EquivalentTo(new[]
        {
            "calibration_focal_error.png", "calibration_rms.png", "calibration_sphere_center.png", "calibration_sphere_radius.png", "calibration_time.png",
        }));
        foreach (string f in files) Assert.That(PngSize(f), Is.EqualTo((1000, 500)), f);
    }

    [Test]
    public void BadCsvNamesTheLineAndTheColumn()
    {
        string csv = Path.Combine(_root, "bad.csv");
        File.WriteAllText(csv, BenchCsv().Replace("sphere,8,0.3,,,,,32,", "sphere,8,0.3,,,,,fast,"));
        var e = Assert.Throws<CalibrationReportException>(() => CalibrationBenchCharts.Read(csv));
        Assert.That(e!.Message, Does.Contain(csv).And.Contain("line 13").And.Contain("time_ms \"fast\""));
        File.WriteAllText(csv, "table,views\nintrinsics,3\n");
        e = Assert.Throws<CalibrationReportException>(() => CalibrationBenchCharts.Read(csv));
        Assert.That(e!.Message, Does.Contain("column noise_px missing"));
    }
}

/// <summary>
/// The whole chain on studio frames: <c>simulate</c>, then <c>calibrate sphere --report</c>:
/// the native report.json is what the managed writer reads (fields, names), and report.md embeds
/// the native outlines and the managed plot.
/// </summary>
[TestFixture]
public class CalibrateSphereReportTests
{
    [Test]
    public void SphereCommandWritesTheReportFromTheNativeJson()
    {
        string root = TestRunFolder.Path("calibrate-sphere-report");
        if (Directory.Exists(root)) Directory.Delete(root, true);
        string frames = Path.Combine(root, "frames"), report = Path.Combine(root, "report");
        int code = new Commands.SimulateCommand().Build().Parse(
            ["--out", frames, "--frames", "5", "--width", "480", "--height", "360", "--supersampling", "1",
             "--orbit-sweep-deg", "60", "--orbit-radius-m", "0.4", "--orbit-height-m", "0.3"]).Invoke();
        Assert.That(code, Is.EqualTo(0));
        // A hand-placed guess: 6 mm off and 2 mm too large (the simulated rig is the truth).
        string rig = File.ReadAllText(Path.Combine(frames, "rig.json"));
        string nominal = Path.Combine(root, "nominal.json");
        File.WriteAllText(nominal, rig.Replace("0.12,", "0.124,").Replace("\"radius_m\": 0.03", "\"radius_m\": 0.032"));
        Assert.That(File.ReadAllText(nominal), Is.Not.EqualTo(rig));
        code = new Commands.CalibrateSphereCommand().Build().Parse(
            ["--input", frames, "--camera", Path.Combine(frames, "camera.cameramodel"), "--rig", nominal,
             "--out", Path.Combine(root, "rig.json"), "--report", report, "--holdout-every", "3"]).Invoke();
        Assert.That(code, Is.EqualTo(0));

        using var json = System.Text.Json.JsonDocument.Parse(File.ReadAllText(Path.Combine(report, "report.json")));
        var views = json.RootElement.GetProperty("views").EnumerateArray().ToList();
        Assert.That(views, Has.Count.GreaterThanOrEqualTo(3));
        Assert.That(views.Count(v => v.GetProperty("heldout").GetBoolean()), Is.EqualTo(views.Count / 3));
        string md = File.ReadAllText(Path.Combine(report, "report.md"));
        var pngs = Directory.GetFiles(report, "*.png").Select(f => Path.GetFileName(f)).ToList();
        Assert.That(pngs, Has.Count.EqualTo(views.Count + 1));  // an outline per view, and per_view_rms.png
        foreach (string png in pngs) Assert.That(md, Does.Contain($"]({png})"), png);
        Assert.That(md, Does.Contain($"{views.Count - views.Count / 3} fitted, {views.Count / 3} held out"));
    }

    [Test]
    public void TwoSpheresGetBothBallsAndAReportEach()
    {
        string root = TestRunFolder.Path("calibrate-two-spheres");
        if (Directory.Exists(root)) Directory.Delete(root, true);
        Directory.CreateDirectory(root);
        string frames = Path.Combine(root, "frames"), report = Path.Combine(root, "report");
        var truth = new Rig() with
        {
            SphereCenterM = new Vec3(0.12, 0, 0.05),
            SecondSphere = new SecondSphere(new Vec3(-0.12, 0.02, 0.05), 0.025, Rgb.Gray(0.8)),
        };
        string truthRig = Path.Combine(root, "truth.json");
        truth.Save(truthRig);
        int code = new Commands.SimulateCommand().Build().Parse(
            ["--out", frames, "--rig", truthRig, "--frames", "6", "--width", "640", "--height", "480", "--supersampling", "1",
             "--orbit-start-deg", "-140", "--orbit-sweep-deg", "100", "--orbit-radius-m", "0.5", "--orbit-height-m", "0.3"]).Invoke();
        Assert.That(code, Is.EqualTo(0));
        // Both balls guessed by hand, a few millimetres off.
        string nominal = Path.Combine(root, "nominal.json");
        (truth with
        {
            SphereCenterM = new Vec3(0.124, -0.003, 0.052),
            SecondSphere = truth.SecondSphere! with { CenterM = new Vec3(-0.116, 0.024, 0.048), RadiusM = 0.027 },
        }).Save(nominal);
        string outRig = Path.Combine(root, "rig.json");
        code = new Commands.CalibrateSphereCommand().Build().Parse(
            ["--input", frames, "--camera", Path.Combine(frames, "camera.cameramodel"), "--rig", nominal,
             "--out", outRig, "--report", report]).Invoke();
        Assert.That(code, Is.EqualTo(0));
        var solved = Rig.Load(outRig);
        // 3 mm as the binding's test of the same setup (TwoSpheresTests): 6 JPEG frames of the realistic studio.
        Assert.That((solved.SphereCenterM - truth.SphereCenterM).Length, Is.LessThan(0.003));
        Assert.That((solved.SecondSphere!.CenterM - truth.SecondSphere.CenterM).Length, Is.LessThan(0.003));
        foreach (string dir in new[] { report, Path.Combine(report, "second_sphere") })
        {
            Assert.That(File.Exists(Path.Combine(dir, "report.json")), dir);
            Assert.That(File.Exists(Path.Combine(dir, "report.md")), dir);
        }
    }
}

/// <summary>
/// <c>calibrate camera --report</c> on rendered chessboard photos: the native report.json (with
/// every corner's residual) is what the managed writer reads, and report.md embeds its plots.
/// </summary>
[TestFixture]
public class CalibrateCameraReportTests
{
    /// <summary>
    /// A 9x6 board of 30 mm squares seen by a 640x480 pinhole camera (f = 700) through the plane's
    /// homography, 3x3 supersampled: each pixel's subsamples mapped back onto the board.
    /// </summary>
    private static void WriteBoard(string path, double ax, double ay, double shift)
    {
        const int W = 640, H = 480, cols = 9, rows = 6;
        const double f = 700, cx = 318, cy = 242, s = 0.03;
        double ca = Math.Cos(ax), sa = Math.Sin(ax), cb = Math.Cos(ay), sb = Math.Sin(ay);
        double[] R = [cb, sa * sb, ca * sb, 0, ca, -sa, -sb, sa * cb, ca * cb];  // Ry * Rx
        double mx = 0.5 * (cols - 1) * s, my = 0.5 * (rows - 1) * s;
        double[] t = [-(R[0] * mx + R[1] * my) + shift, -(R[3] * mx + R[4] * my), 0.55 - (R[6] * mx + R[7] * my)];
        // Board point (X, Y, 0) -> pixel through M = K [r1 r2 t]; its inverse by cofactors.
        double[] M = [f * R[0] + cx * R[6], f * R[1] + cx * R[7], f * t[0] + cx * t[2],
                      f * R[3] + cy * R[6], f * R[4] + cy * R[7], f * t[1] + cy * t[2], R[6], R[7], t[2]];
        double[] I = [M[4] * M[8] - M[5] * M[7], M[2] * M[7] - M[1] * M[8], M[1] * M[5] - M[2] * M[4],
                      M[5] * M[6] - M[3] * M[8], M[0] * M[8] - M[2] * M[6], M[2] * M[3] - M[0] * M[5],
                      M[3] * M[7] - M[4] * M[6], M[1] * M[6] - M[0] * M[7], M[0] * M[4] - M[1] * M[3]];
        var px = new byte[W * H];
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++)
            {
                double sum = 0;
                for (int sy = -1; sy <= 1; sy++)
                    for (int sx = -1; sx <= 1; sx++)
                    {
                        double u = x + sx / 3.0, v = y + sy / 3.0, w = I[6] * u + I[7] * v + I[8];
                        double a = Math.Floor((I[0] * u + I[1] * v + I[2]) / w / s + 1), c = Math.Floor((I[3] * u + I[4] * v + I[5]) / w / s + 1);
                        sum += a >= 0 && c >= 0 && a <= cols && c <= rows ? ((long)(a + c) % 2 == 0 ? 0.05 : 0.95)
                             : a >= -1 && c >= -1 && a <= cols + 1 && c <= rows + 1 ? 0.95 : 0.5;  // white margin, grey beyond
                    }
                px[y * W + x] = (byte)Math.Round(255 * sum / 9);
            }
        using var image = NativeImage.Create(W, H, 1, PixelType.U8);
        image.WriteBytes(px);
        image.Save(path);
    }

    [Test]
    public void CameraCommandWritesTheReportFromTheNativeJson()
    {
        string root = TestRunFolder.Path("calibrate-camera-report");
        if (Directory.Exists(root)) Directory.Delete(root, true);
        string shots = Path.Combine(root, "shots"), report = Path.Combine(root, "report");
        Directory.CreateDirectory(shots);
        double[,] tilts = { { 0.35, 0 }, { -0.35, 0.1 }, { 0, 0.4 }, { 0.1, -0.4 }, { 0.3, 0.3 } };
        for (int i = 0; i < 5; i++) WriteBoard(Path.Combine(shots, $"board_{i}.png"), tilts[i, 0], tilts[i, 1], 0.02 * (i % 3 - 1));
        int code = new Commands.CalibrateCameraCommand().Build().Parse(
            ["--images", Path.Combine(shots, "*.png"), "--board", "chessboard:9x6:0.03", "--lensmodel", "LENSMODEL_PINHOLE",
             "--out", Path.Combine(root, "cam.cameramodel"), "--report", report]).Invoke();
        Assert.That(code, Is.EqualTo(0));

        using var json = System.Text.Json.JsonDocument.Parse(File.ReadAllText(Path.Combine(report, "report.json")));
        var views = json.RootElement.GetProperty("views").EnumerateArray().ToList();
        Assert.That(views, Has.Count.EqualTo(5));
        Assert.That(views[0].GetProperty("residuals_px").GetArrayLength(), Is.EqualTo(54));  // every corner of the 9x6 board
        // Noise-free renders: the detector's own error (< 0.1 px), the focal length within 0.5% of the truth.
        Assert.That(json.RootElement.GetProperty("rms_px").GetDouble(), Is.LessThan(0.1));
        Assert.That(json.RootElement.GetProperty("intrinsics")[0].GetDouble(), Is.EqualTo(700).Within(3.5));
        string md = File.ReadAllText(Path.Combine(report, "report.md"));
        var pngs = Directory.GetFiles(report, "*.png").Select(f => Path.GetFileName(f)).Order().ToList();
        Assert.That(pngs, Is.EqualTo(new[] { "per_view_rms.png", "residuals.png", "uncertainty.png" }));
        foreach (string png in pngs) Assert.That(md, Does.Contain($"]({png})"), png);
        Assert.That(md, Does.Contain("lens model: LENSMODEL_PINHOLE"));
        Assert.That(md, Does.Contain("270 inlier corners"));
    }
}
