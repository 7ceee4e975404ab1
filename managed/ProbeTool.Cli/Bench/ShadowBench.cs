using System.Diagnostics;
using System.Text.Json.Nodes;
using ProbeTool.Rendering;
using ProbeTool.Rendering.Scenes;

namespace ProbeTool.Cli.Bench;

/// <summary>
/// The shadows stage of the bench, measured where shadows are made (the managed renderer): PCF and
/// PCSS against the ray-traced penumbra of <see cref="PenumbraExperiment"/> (a sphere above the table
/// under one disk light of angular radius 1.5 and 4 deg), as bench.json records (docs/formats.md#benchjson).
/// </summary>
internal static class ShadowBench
{
    /// <summary>The light's angular radii measured (a small and a large sun).</summary>
    public static readonly double[] RadiiDeg = [1.5, 4.0];

    /// <summary>Measures and returns the records; <paramref name="quick"/>: fewer timed renders.</summary>
    public static List<JsonObject> Measure(bool quick)
    {
        int renders = quick ? 5 : 15;
        var records = new List<JsonObject>();
        using var context = new GlContext();
        Console.Error.WriteLine($"  shadows on {context.Renderer}");
        foreach (double radius in RadiiDeg)
        {
            string config = $"light radius {radius:0.0} deg";
            foreach (var method in new[] { ShadowMethod.Pcf, ShadowMethod.Pcss })
            {
                var r = PenumbraExperiment.Run(context, method, radius, out _, timedRenders: renders);
                // 10-90 % width error against the ray-traced reference, relative (|.|).
                records.Add(Record(config, method == ShadowMethod.Pcf ? "PCF" : "PCSS (penumbra from the blocker distance)",
                    r.ShadowPassMs, r.ShadowPassP25Ms, r.ShadowPassP75Ms, renders, Math.Abs(r.RelativeWidthError), false,
                    method == ShadowMethod.Pcss,
                    new JsonObject { ["max_visibility_error"] = r.MaxVisibilityError, ["width_mm"] = 1000 * r.RenderedWidthM,
                                     ["reference_width_mm"] = 1000 * r.ReferenceWidthM }));
            }
            // The reference itself: the CPU ray tracer's profile (241 points, 48x48 rays each), error 0 by definition.
            var times = new List<double>();
            for (int k = 0; k < (quick ? 2 : 4); k++)
            {
                long t0 = Stopwatch.GetTimestamp();
                PenumbraExperiment.Reference(radius);
                times.Add(Stopwatch.GetElapsedTime(t0).TotalMilliseconds);
            }
            times.Sort();
            double Q(double q) => times[(int)Math.Round(q * (times.Count - 1))];
            records.Add(Record(config, "ray-traced penumbra (the reference)", Q(0.5), Q(0.25), Q(0.75), times.Count, 0, true, false,
                new JsonObject { ["note"] = "a 1D profile of 241 points, not a frame" }));
        }
        return records;
    }

    private static JsonObject Record(string config, string method, double median, double p25, double p75, int runs, double error,
                                     bool baseline, bool chosen, JsonObject metrics) => new()
    {
        ["stage"] = "shadows", ["method"] = method, ["config"] = config, ["baseline"] = baseline, ["default"] = chosen,
        // The renderer (llvmpipe) works on its own threads: wall time of the passes closed by glFinish, no thread CPU time.
        ["time"] = new JsonObject { ["unit"] = "ms", ["runs"] = runs, ["clock"] = "wall", ["wall_median"] = median, ["wall_p25"] = p25,
                                    ["wall_p75"] = p75, ["note"] = "wall time (the renderer's own threads)" },
        ["error"] = new JsonObject { ["name"] = "penumbra 10-90% width", ["unit"] = "relative", ["value"] = error },
        ["metrics"] = metrics,
    };

    /// <summary>Adds <paramref name="records"/> to bench.json's records (rewritten in place).</summary>
    public static void AddTo(string benchJson, IEnumerable<JsonObject> records)
    {
        var root = JsonNode.Parse(File.ReadAllText(benchJson)) as JsonObject
                   ?? throw new UserErrorException($"{benchJson}: not a JSON object");
        if (root["records"] is not JsonArray list) throw new UserErrorException($"{benchJson}: records is missing");
        foreach (var r in records) list.Add(r);
        File.WriteAllText(benchJson, root.ToJsonString(new System.Text.Json.JsonSerializerOptions { WriteIndented = true }));
    }
}
