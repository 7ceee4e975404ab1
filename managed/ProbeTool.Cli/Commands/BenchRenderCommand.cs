using System.CommandLine;
using System.Globalization;
using System.Numerics;
using System.Text;
using ProbeTool.Rendering;
using ProbeTool.Rendering.Scenes;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool bench-render</c>: frame time per pass (background, shadows, objects, composite) of the three
/// sample objects over a synthetic 1280x720 frame, for 1, 3 and 8 shadowed lights, PCF against PCSS and
/// image-based shading against plain Blinn-Phong, all in one run; medians and ratios to the baseline
/// (IBL, 1 light, PCF). Each pass is closed by glFinish, so the passes do not overlap.
/// </summary>
internal sealed class BenchRenderCommand : ICliCommand
{
    private readonly Option<int> _width = new("--width") { Description = "Frame width.", HelpName = "W", DefaultValueFactory = _ => 1280 };
    private readonly Option<int> _height = new("--height") { Description = "Frame height.", HelpName = "H", DefaultValueFactory = _ => 720 };
    private readonly Option<int> _frames = new("--frames") { Description = "Timed frames per case (after 2 warm-up frames).", HelpName = "N", DefaultValueFactory = _ => 9 };
    private readonly Option<int> _mapSize = new("--map-size") { Description = "Shadow map size.", HelpName = "S", DefaultValueFactory = _ => 1024 };
    private readonly Option<string?> _csv = new("--csv") { Description = "Also write the medians as CSV.", HelpName = "FILE" };
    private readonly Option<string?> _chart = new("--chart") { Description = "Also chart shadow speed against penumbra accuracy (PNG).", HelpName = "FILE.png" };

    public Command Build()
    {
        var command = new Command("bench-render", "Time the render passes: lights x shadow method x shading model, medians and ratios.");
        foreach (Option o in new Option[] { _width, _height, _frames, _mapSize, _csv, _chart }) command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, token => Execute(parse, token)));
        return command;
    }

    private sealed record Case(int Lights, ShadowMethod Method, LightingModel Lighting);

    private int Execute(ParseResult parse, CancellationToken token)
    {
        int w = parse.GetValue(_width), h = parse.GetValue(_height), n = parse.GetValue(_frames), size = parse.GetValue(_mapSize);
        Inputs.Require(w is >= 16 and <= 8192 && h is >= 16 and <= 8192, $"--width/--height {w}x{h}: must be 16..8192");
        Inputs.Require(n is >= 1 and <= 1000, $"--frames {n}: must be 1..1000");
        Inputs.Require(size is >= 16 and <= 8192, $"--map-size {size}: must be 16..8192");

        using var context = new GlContext();
        Console.WriteLine($"renderer: {context.Renderer} / {context.Version}, {w}x{h}, shadow maps {size}^2, {n} frames per case (median)");
        var objects = new List<SceneObject>();
        var offsets = new[] { new Vector3(0, 0, 0), new Vector3(0.16f, 0.05f, 0), new Vector3(-0.05f, 0.17f, 0) };
        foreach (var (name, offset) in SampleScenes.Names.Zip(offsets))
            foreach (var o in SampleScenes.Build(name, SceneMode.Combined))
                objects.Add(o with { ModelToMarker = o.ModelToMarker * Matrix4x4.CreateTranslation(offset) });

        var cases = new List<Case>();
        foreach (int lights in new[] { 1, 3, 8 })
            foreach (var method in new[] { ShadowMethod.Pcf, ShadowMethod.Pcss })
                foreach (var lighting in new[] { LightingModel.ImageBased, LightingModel.BlinnPhong })
                    cases.Add(new Case(lights, method, lighting));
        cases.Add(new Case(1, ShadowMethod.None, LightingModel.ImageBased));

        var results = new List<(Case Case, PassTimings Median)>();
        foreach (var c in cases)
        {
            token.ThrowIfCancellationRequested();
            var frame = SyntheticFrames.Outdoor(w, h, c.Lights);
            using var renderer = new IblRenderer(context, w, h);
            frame.ApplyTo(renderer);
            foreach (var o in objects) renderer.AddObject(o.Mesh, o.ModelToMarker, o.Material);
            renderer.Shadows = new ShadowSettings(c.Method, c.Lights, size);
            renderer.Lighting = c.Lighting;
            renderer.MeasurePasses = true;
            var samples = new List<PassTimings>();
            for (int i = 0; i < n + 2; i++)
            {
                renderer.RenderRgb();
                if (i >= 2) samples.Add(renderer.LastTimings);
            }
            double Med(Func<PassTimings, double> f) { var v = samples.Select(f).OrderBy(x => x).ToList(); return v[v.Count / 2]; }
            results.Add((c, new PassTimings(Med(t => t.BackgroundMs), Med(t => t.ShadowsMs), Med(t => t.ObjectsMs), Med(t => t.CompositeMs), Med(t => t.ReadbackMs))));
        }

        var baseline = results.First(r => r.Case == new Case(1, ShadowMethod.Pcf, LightingModel.ImageBased)).Median;
        string F(double v) => v.ToString("0.00", CultureInfo.InvariantCulture);
        Console.WriteLine($"{"lights",6} {"shadows",7} {"shading",10} | {"bg ms",7} {"shadow",7} {"objects",8} {"compos.",8} {"readbk",7} {"total",8} | x baseline");
        var csv = new StringBuilder("lights,shadows,shading,background_ms,shadows_ms,objects_ms,composite_ms,readback_ms,total_ms,ratio_to_baseline\n");
        foreach (var (c, m) in results)
        {
            double ratio = m.TotalMs / baseline.TotalMs;
            Console.WriteLine($"{c.Lights,6} {c.Method,7} {c.Lighting,10} | {F(m.BackgroundMs),7} {F(m.ShadowsMs),7} {F(m.ObjectsMs),8} {F(m.CompositeMs),8} {F(m.ReadbackMs),7} {F(m.TotalMs),8} | {F(ratio)}");
            csv.Append(CultureInfo.InvariantCulture, $"{c.Lights},{c.Method},{c.Lighting},{F(m.BackgroundMs)},{F(m.ShadowsMs)},{F(m.ObjectsMs)},{F(m.CompositeMs)},{F(m.ReadbackMs)},{F(m.TotalMs)},{F(ratio)}\n");
        }
        Console.WriteLine("baseline: 1 light, PCF, image-based shading");

        // Accuracy beside speed: the penumbra of a sphere above the table against the ray-traced reference.
        Console.WriteLine();
        Console.WriteLine($"{"radius",7} {"method",6} | {"ref mm",7} {"width mm",8} {"error",7} {"max|dV|",7} | {"ms (shadow+ground, 400^2)",25}");
        var accuracy = new List<(ShadowMethod Method, double Radius, PenumbraResult Result)>();
        foreach (double radius in new[] { 1.5, 4.0 })
            foreach (var method in new[] { ShadowMethod.Pcf, ShadowMethod.Pcss })
            {
                var r = PenumbraExperiment.Run(context, method, radius, out _, timedRenders: Math.Max(3, n));
                accuracy.Add((method, radius, r));
                Console.WriteLine($"{F(radius),7} {method,6} | {F(r.ReferenceWidthM * 1000),7} {F(r.RenderedWidthM * 1000),8} {F(100 * r.RelativeWidthError) + "%",7} {F(r.MaxVisibilityError),7} | {F(r.ShadowPassMs),25}");
            }
        if (parse.GetValue(_chart) is string chartPath)
        {
            var plot = new ScottPlot.Plot();
            foreach (var method in new[] { ShadowMethod.Pcf, ShadowMethod.Pcss })
            {
                var points = accuracy.Where(a => a.Method == method).ToList();
                var sc = plot.Add.Scatter(points.Select(p => p.Result.ShadowPassMs).ToArray(),
                                          points.Select(p => 100 * Math.Abs(p.Result.RelativeWidthError)).ToArray());
                sc.LegendText = $"{method} (angular radius 1.5 and 4 deg)";
                sc.LineWidth = 0;
                sc.MarkerSize = 10;
            }
            plot.Title("Soft shadows on llvmpipe: speed against penumbra accuracy");
            plot.XLabel("shadow + ground pass, ms (1 light, 400x400, median)");
            plot.YLabel("|10-90% width error| vs ray-traced, %");
            plot.Axes.SetLimitsY(0, 100);
            plot.Axes.SetLimitsX(0, 1.2 * accuracy.Max(a => a.Result.ShadowPassMs));
            plot.ShowLegend();
            plot.Legend.Alignment = ScottPlot.Alignment.UpperLeft;
            Directory.CreateDirectory(Path.GetDirectoryName(Path.GetFullPath(chartPath))!);
            AtomicFile.Write(chartPath, temporary => plot.SavePng(temporary, 800, 500));
            Console.WriteLine($"wrote:    {Path.GetFullPath(chartPath)}");
        }
        if (parse.GetValue(_csv) is string path)
        {
            Directory.CreateDirectory(Path.GetDirectoryName(Path.GetFullPath(path))!);
            AtomicFile.WriteAllText(path, csv.ToString());
            Console.WriteLine($"wrote:    {Path.GetFullPath(path)}");
        }
        return ExitCodes.Ok;
    }
}
