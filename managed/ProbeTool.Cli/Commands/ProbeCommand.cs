using System.CommandLine;
using System.Diagnostics;
using System.Text.Json;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool probe</c>: runs the live probe on a source (folder with frames.json, video,
/// camera:N, studio:HDRI) and writes the world map, its confidence and one JSON line per frame
/// (docs/formats.md#framesjsonl) with the lighting after it, and the newest lighting as
/// lighting.json (docs/formats.md#lightingjson).
/// </summary>
internal sealed class ProbeCommand : ICliCommand
{
    private readonly Option<string> _input = new("--input")
    {
        Description = "Frames: a folder with frames.json, a video file, camera:N, or studio:HDRI (a Blender studiolight name or an .exr).",
        HelpName = "SRC",
        Required = true,
    };
    private readonly Option<string> _camera = new("--camera") { Description = "mrcal camera model of the frames (studio: the camera filming).", HelpName = "FILE.cameramodel", Required = true };
    private readonly Option<string> _rig = new("--rig") { Description = "rig.json of the tag and sphere.", HelpName = "rig.json", Required = true };
    private readonly Option<string> _out = new("--out") { Description = "Output folder: env.exr, confidence.exr, frames.jsonl, lighting.json.", HelpName = "DIR", Required = true };
    private readonly Option<string?> _response = new("--response")
    {
        Description = "response.json of the camera (probetool calibrate response) [default: the source's (frames.json, studio), else sRGB, said so].",
        HelpName = "response.json",
    };
    private readonly Option<string?> _exposures = new("--exposure-cycle")
    {
        Description = "Studio or camera: cycle these exposures (s, comma separated) frame by frame; video: label its frames so. The probe merges them (HDR), a bracket.",
        HelpName = "T1,T2,...",
    };
    private readonly Option<int> _maxFrames = new("--max-frames") { Description = "Stop after N frames [default: the source's end; studio: 12].", HelpName = "N" };
    private readonly Option<int> _height = new("--height") { Description = "Rows of the world map (width 2 x height) [default: the plugin's].", HelpName = "H" };
    private readonly Option<double> _halfLife = new("--half-life") { Description = "Frames in which a texel's weight halves [default: the plugin's].", HelpName = "FRAMES" };
    private readonly Option<double> _exposure = new("--exposure-s") { Description = "Video: the frames' exposure; camera, studio: set it (the probe's exposure loop then off, unless --auto-exposure on: where it starts).", HelpName = "T" };
    private readonly Option<string> _bracket = new("--bracket")
    {
        Description = "Frames of different exposures are a bracket, merged in direction space with the pose carried to frames whose tag " +
                      "does not read: auto (recognised from the frames' exposures), on, off.",
        HelpName = "auto|on|off",
        DefaultValueFactory = _ => "auto",
    };
    private readonly Option<string?> _autoExposure = new("--auto-exposure")
    {
        Description = "Live sources (camera:N, studio:): the probe sets the source's exposure from the ball's pixels (median at mid-grey) " +
                      "and brackets by itself when the ball's range exceeds one exposure [default: on for live sources without " +
                      "--exposure-s or --exposure-cycle].",
        HelpName = "on|off",
    };

    public Command Build()
    {
        var command = new Command("probe", "Run the live light probe on a source and write its world map.");
        foreach (Option o in new Option[] { _input, _camera, _rig, _out, _response, _exposures, _maxFrames, _height, _halfLife, _exposure, _bracket, _autoExposure })
            command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, token => Execute(parse, token)));
        return command;
    }

    private int Execute(ParseResult parse, CancellationToken token)
    {
        string input = parse.GetValue(_input)!;
        using var camera = Inputs.Load("--camera", parse.GetValue(_camera)!, CameraModel.Load);
        var rig = Inputs.Load("--rig", parse.GetValue(_rig)!, Rig.Load);
        int? maxFrames = Inputs.Given(parse, _maxFrames);
        Inputs.Require(maxFrames is null or > 0, $"--max-frames {maxFrames}: must be > 0");
        bool studio = input.StartsWith("studio:", StringComparison.Ordinal);

        var sourceOptions = new SourceOptions { StudioCamera = camera, StudioRig = rig, StudioFrameCount = maxFrames ?? 12 };
        if (Inputs.Given(parse, _exposure) is double exposure)
        {
            Inputs.Require(exposure > 0, $"--exposure-s {Inputs.F(exposure)}: must be > 0 seconds");
            sourceOptions = sourceOptions with { ExposureS = exposure };
        }
        double[]? cycle = parse.GetValue(_exposures) is string cycleText ? Inputs.NumberList("--exposure-cycle", cycleText) : null;
        if (cycle is not null)
        {
            Inputs.Require(cycle.All(e => e > 0), $"--exposure-cycle {parse.GetValue(_exposures)}: every exposure must be > 0 seconds");
            Inputs.Require(cycle.Length <= 64, "--exposure-cycle: at most 64 exposures");
            sourceOptions = sourceOptions with { ExposureCycleS = cycle };
        }
        string? responsePath = parse.GetValue(_response) is string rp ? Inputs.ExistingFile("--response", rp) : null;
        // The folder's frame count drives the progress bar when it is known.
        int? total = maxFrames ?? (studio ? 12 : null);
        if (Directory.Exists(input) && File.Exists(Path.Combine(input, "frames.json")))
            total = Math.Min(total ?? int.MaxValue, CountFrames(Path.Combine(input, "frames.json")));

        var bracket = parse.GetValue(_bracket) switch
        {
            "auto" => BracketMode.Auto,
            "on" => BracketMode.On,
            "off" => BracketMode.Off,
            var b => throw new UserErrorException($"--bracket {b}: must be auto, on or off"),
        };
        bool live = studio || input.StartsWith("camera:", StringComparison.Ordinal);
        bool fixedExposure = Inputs.Given(parse, _exposure) is not null || cycle is not null;
        bool autoExposure = parse.GetValue(_autoExposure) switch
        {
            null => live && !fixedExposure,
            "on" => true,
            "off" => false,
            var a => throw new UserErrorException($"--auto-exposure {a}: must be on or off"),
        };
        Inputs.Require(!autoExposure || live, "--auto-exposure on: only for live sources (camera:N, studio:), whose exposure the probe can set");
        Inputs.Require(!autoExposure || cycle is null, "--auto-exposure on: not with --exposure-cycle (it fixes the exposures)");

        using var source = OpenSource(input, sourceOptions);
        var options = new ProbeOptions
        {
            Response = source.Response ?? Response.Srgb,
            ResponsePath = responsePath,
            Threads = 0,
            // The tag does not read in a bracket's short exposures: they take a tracked member's pose.
            Bracket = bracket,
            BracketHoldFrames = cycle is null ? 0 : cycle.Length - 1,
            AutoExposure = autoExposure,
        };
        string responseNote = responsePath is not null ? responsePath
                            : source.Response is not null ? "the source's (frames.json or studio)"
                            : "sRGB assumed (no --response, and the source declares none)";
        if (responsePath is null && source.Response is null)
            Console.WriteLine("response: sRGB assumed (no --response, and the source declares none)");
        if (Inputs.Given(parse, _height) is int height)
        {
            Inputs.Require(height >= 2, $"--height {height}: must be at least 2 rows");
            options = options with { EnvHeight = height };
        }
        if (Inputs.Given(parse, _halfLife) is double halfLife)
        {
            Inputs.Require(halfLife > 0, $"--half-life {Inputs.F(halfLife)}: must be > 0 frames");
            options = options with { HalfLifeFrames = halfLife };
        }
        using var probe = Inputs.Native(responsePath is null ? "probe (--camera, --rig, --height, --half-life)" : $"--response {responsePath}",
                                        () => Probe.Create(camera, rig, options));

        string outDir = Path.GetFullPath(parse.GetValue(_out)!);
        Directory.CreateDirectory(outDir);
        string jsonl = Path.Combine(outDir, "frames.jsonl");
        var states = new Dictionary<string, int>();
        var totals = new List<double>();
        int frames = 0, held = 0, deferredMerged = 0, flushed = 0, exposureRefused = 0;
        bool bracketSeen = false;
        var exposures = new List<double>();
        var watch = Stopwatch.StartNew();
        using (var writer = new StreamWriter(jsonl))
        {
            ProgressDisplay.Run("probe", progress =>
            {
                // Ctrl+C ends the run like the end of the source: a live camera stops this way,
                // and the map so far is still written.
                while ((maxFrames is null || frames < maxFrames) && !token.IsCancellationRequested)
                {
                    FrameInfo info;
                    NativeImage? frame;
                    try
                    {
                        frame = source.Read(out info);
                    }
                    catch (ProbeToolException e) when (e is not ProbeToolInternalException)
                    {
                        throw new UserErrorException($"--input {input}: frame {frames}: {e.Message}", e);
                    }
                    if (frame is null)
                        break;
                    ProbeResult r;
                    using (frame)
                        r = Inputs.Native($"--input {input}: frame {frames}", () => probe.Process(frame, info.TimestampS, info.ExposureS, info.Gain));
                    writer.WriteLine(FrameLine(r, info, probe.Lighting()));
                    // The exposure loop: the source's exposure set as a camera's would be.
                    if (r.NextExposureS > 0 && !source.SetExposure(r.NextExposureS))
                        exposureRefused++;
                    held += r.PoseHeld ? 1 : 0;
                    deferredMerged += r.DeferredMerged;
                    bracketSeen |= r.Bracket;
                    exposures.Add(info.ExposureS);
                    states[r.StateName] = states.GetValueOrDefault(r.StateName) + 1;
                    totals.Add(r.Timings.TotalMs);
                    frames++;
                    double fraction = total is int t && t > 0 ? (double)frames / t : 0;
                    progress.Report((fraction, r.StateName));
                }
            });
        }
        // The end of a recording: frames kept for their bracket's tracked member take its pose now.
        flushed = Inputs.Native($"--input {input}", () => probe.Flush());
        watch.Stop();
        Inputs.Require(frames > 0, $"--input {input}: no frames");

        using (var env = probe.Environment())
            Inputs.Native($"--out {outDir}", () => { env.Save(Path.Combine(outDir, "env.exr")); return 0; });
        float[] weights;
        using (var conf = probe.Confidence())
        {
            Inputs.Native($"--out {outDir}", () => { conf.Save(Path.Combine(outDir, "confidence.exr")); return 0; });
            weights = conf.ReadFloats();
        }

        string lightingJson = Path.Combine(outDir, "lighting.json");
        var lighting = probe.Lighting();
        if (lighting is not null)
            Inputs.Native($"--out {outDir}", () => { probe.WriteLightingJson(lightingJson); return 0; });
        else if (File.Exists(lightingJson))
            File.Delete(lightingJson); // a stale one from an earlier run would mislead

        totals.Sort();
        int tracked = states.GetValueOrDefault("tracking");
        double covered = weights.Count(w => w > 0) / (double)Math.Max(1, weights.Length);
        Console.WriteLine($"input:       {input} ({frames} frames, {source.Dropped} dropped)");
        Console.WriteLine($"states:      {string.Join(", ", states.OrderByDescending(kv => kv.Value).Select(kv => $"{kv.Key} {kv.Value}"))}");
        Console.WriteLine($"response:    {responseNote}");
        if (bracketSeen)
            Console.WriteLine($"bracket:     {exposures.Distinct().Count()} exposures ({Inputs.F(exposures.Min())} .. {Inputs.F(exposures.Max())} s); " +
                              $"{held + deferredMerged + flushed} frames whose tag did not read took a tracked member's pose " +
                              $"({held} held, {deferredMerged + flushed} kept and merged after)");
        if (autoExposure)
            Console.WriteLine($"exposure:    set by the probe's loop on the ball; last frames at {string.Join(", ", exposures.TakeLast(5).Select(e => Inputs.F(e)))} s" +
                              (exposureRefused > 0 ? $" ({exposureRefused} settings refused by the source)" : ""));
        Console.WriteLine($"outputs:     {Path.Combine(outDir, "env.exr")}, confidence.exr, frames.jsonl" +
                          (lighting is not null ? ", lighting.json" : " (no lighting.json: no frame went into the map)"));
        if (lighting is not null && lighting.Lights.Count > 0)
        {
            var top = lighting.Lights[0];
            Console.WriteLine($"lights:      {lighting.Lights.Count}; brightest id {top.Id}, direction ({Inputs.F(top.Direction.X, "0.000")}, " +
                              $"{Inputs.F(top.Direction.Y, "0.000")}, {Inputs.F(top.Direction.Z, "0.000")}), " +
                              $"radius {Inputs.F(top.AngularRadiusDeg, "0.0")} deg{(top.Clipped ? ", clipped (rgb is a lower bound)" : "")}");
        }
        Console.WriteLine($"probe: {frames} frames, {tracked} tracked ({Inputs.F(100.0 * tracked / frames, "0")} %), " +
                          $"map coverage {Inputs.F(100 * covered, "0.0")} %, median {Inputs.F(totals[totals.Count / 2], "0.0")} ms/frame, " +
                          $"{Inputs.F(watch.Elapsed.TotalSeconds, "0.0")} s");
        return token.IsCancellationRequested ? ExitCodes.Cancelled : ExitCodes.Ok;
    }

    private static FrameSource OpenSource(string input, SourceOptions options)
    {
        try
        {
            return FrameSource.Open(input, options);
        }
        catch (ProbeToolException e) when (e is not ProbeToolInternalException)
        {
            // The native message names the source already: do not say it twice.
            throw new UserErrorException(e.Message.Contains(input, StringComparison.Ordinal) ? $"--input: {e.Message}" : $"--input {input}: {e.Message}", e);
        }
    }

    private static int CountFrames(string framesJson)
    {
        try
        {
            using var doc = JsonDocument.Parse(File.ReadAllText(framesJson));
            return doc.RootElement.TryGetProperty("frames", out var f) && f.ValueKind == JsonValueKind.Array ? f.GetArrayLength() : 0;
        }
        catch (JsonException)
        {
            return 0; // the native reader reports the error with its field
        }
    }

    private static string FrameLine(ProbeResult r, FrameInfo info, ProbeLighting? lighting)
    {
        using var ms = new MemoryStream();
        using (var w = new Utf8JsonWriter(ms))
        {
            w.WriteStartObject();
            w.WriteNumber("index", info.Index);
            w.WriteNumber("timestamp_s", info.TimestampS);
            w.WriteNumber("exposure_s", info.ExposureS);
            w.WriteString("state", r.StateName);
            w.WriteBoolean("updated", r.Updated);
            w.WriteBoolean("refreshed", r.Refreshed);
            w.WriteBoolean("pose_held", r.PoseHeld);
            w.WriteBoolean("deferred", r.Deferred);
            w.WriteNumber("deferred_merged", r.DeferredMerged);
            w.WriteBoolean("bracket", r.Bracket);
            w.WriteNumber("clipped_fraction", r.BrightFraction);
            w.WriteNumber("dark_fraction", r.DarkFraction);
            if (r.NextExposureS > 0)
                w.WriteNumber("next_exposure_s", r.NextExposureS);
            w.WriteNumber("age_frames", r.AgeFrames);
            w.WriteNumber("age_s", r.AgeS);
            w.WriteNumber("confidence", r.Confidence);
            if (r.PoseValid)
            {
                w.WriteStartObject("pose");
                w.WriteStartArray("R_cm");
                foreach (double v in r.Pose.Rotation) w.WriteNumberValue(v);
                w.WriteEndArray();
                w.WriteStartArray("t_cm_m");
                foreach (double v in r.Pose.Translation) w.WriteNumberValue(v);
                w.WriteEndArray();
                w.WriteEndObject();
            }
            else
                w.WriteNull("pose");
            if (r.SphereRadiusPx > 0)
            {
                w.WriteStartObject("sphere");
                w.WriteStartArray("center_px");
                w.WriteNumberValue(r.SphereCenterPx.X);
                w.WriteNumberValue(r.SphereCenterPx.Y);
                w.WriteEndArray();
                w.WriteNumber("radius_px", r.SphereRadiusPx);
                w.WriteBoolean("refined", r.SphereRefined);
                w.WriteEndObject();
            }
            else
                w.WriteNull("sphere");
            var t = r.Timings;
            w.WriteStartObject("timings_ms");
            w.WriteNumber("track", t.TrackMs);
            w.WriteNumber("pose", t.PoseMs);
            w.WriteNumber("sphere", t.SphereMs);
            w.WriteNumber("checks", t.ChecksMs);
            w.WriteNumber("unwrap", t.UnwrapMs);
            w.WriteNumber("accumulate", t.AccumulateMs);
            w.WriteNumber("lighting", t.LightingMs);
            w.WriteNumber("total", t.TotalMs);
            w.WriteEndObject();
            // The probe's newest lighting (this frame's when it updated the map).
            if (lighting is null)
            {
                w.WriteNull("sh9");
                w.WriteNull("lights");
            }
            else
            {
                w.WriteStartArray("sh9");
                for (int k = 0; k < 9; k++)
                {
                    w.WriteStartArray();
                    for (int c = 0; c < 3; c++) w.WriteNumberValue(lighting.Sh9[3 * k + c]);
                    w.WriteEndArray();
                }
                w.WriteEndArray();
                w.WriteStartArray("lights");
                foreach (var l in lighting.Lights)
                {
                    w.WriteStartObject();
                    w.WriteNumber("id", l.Id);
                    w.WriteStartArray("direction");
                    w.WriteNumberValue(l.Direction.X);
                    w.WriteNumberValue(l.Direction.Y);
                    w.WriteNumberValue(l.Direction.Z);
                    w.WriteEndArray();
                    w.WriteStartArray("rgb");
                    w.WriteNumberValue(l.Rgb.R);
                    w.WriteNumberValue(l.Rgb.G);
                    w.WriteNumberValue(l.Rgb.B);
                    w.WriteEndArray();
                    w.WriteNumber("angular_radius_deg", l.AngularRadiusDeg);
                    w.WriteBoolean("clipped", l.Clipped);
                    w.WriteEndObject();
                }
                w.WriteEndArray();
            }
            w.WriteEndObject();
        }
        return System.Text.Encoding.UTF8.GetString(ms.ToArray());
    }
}
