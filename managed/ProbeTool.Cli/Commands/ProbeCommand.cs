using System.CommandLine;
using System.Diagnostics;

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
        Description = "Frames: a folder with frames.json, a video file, camera:N, or studio:HDRI (a Blender studiolight name or an .exr; " +
                      "studio:HDRI?point-light=X,Y,Z,R,L adds a near-field lamp, repeat with &; the studio films --rig, with its second_sphere).",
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
    private readonly Option<int> _maxFrames = new("--max-frames")
    {
        Description = "Stop after N frames [default: the source's end; studio: 12]; with --env-input, N frames of both cameras together.",
        HelpName = "N",
    };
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

    // Two cameras: the map from a fixed environment camera, the poses from --input's scene camera.
    private readonly Option<string?> _envInput = new("--env-input")
    {
        Description = "Two cameras: the environment camera's frames (a folder with frames.json, a video, camera:N), fixed near the ball at the " +
                      "rig's environment_camera pose (calibrate rig-camera). The map comes from it alone; --input's frames give the poses " +
                      "for rendering (scene.jsonl), matched by time: each scene frame takes the map after every environment frame at or before it.",
        HelpName = "SRC",
    };
    private readonly Option<string?> _envCamera = new("--env-camera")
    {
        Description = "Two cameras: mrcal camera model of the environment camera [default: the rig's environment_camera.camera_model].",
        HelpName = "FILE.cameramodel",
    };
    private readonly Option<double> _maxEnvAge = new("--max-env-age-s")
    {
        Description = "Two cameras: a scene frame whose newest environment frame in the map is older than this is flagged stale in scene.jsonl [default: 0.5].",
        HelpName = "S",
    };

    public Command Build() =>
        CommandRunner.Command("probe", "Run the live light probe on a source and write its world map.",
                              [_input, _camera, _rig, _out, _response, _exposures, _maxFrames, _height, _halfLife, _exposure, _bracket, _autoExposure,
                               _envInput, _envCamera, _maxEnvAge], Execute);

    private int Execute(ParseResult parse, CancellationToken token)
    {
        if (parse.GetValue(_envInput) is string envInput)
            return ExecuteTwoCameras(parse, envInput, token);
        Inputs.Require(parse.GetValue(_envCamera) is null && Inputs.Given(parse, _maxEnvAge) is null,
                       "--env-camera, --max-env-age-s: only with --env-input (two cameras)");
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
        double[]? cycle = parse.GetValue(_exposures) is string cycleText ? Inputs.Exposures("--exposure-cycle", cycleText) : null;
        if (cycle is not null)
            sourceOptions = sourceOptions with { ExposureCycleS = cycle };
        string? responsePath = parse.GetValue(_response) is string rp ? Inputs.ResponseArgument("--response", rp, keywords: false) : null;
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
        // The folder's frame count (natively, from its frames.json) drives the progress bar when it is known.
        int? total = maxFrames ?? (studio ? 12 : null);
        if (source.FrameCount is long count)
            total = (int)Math.Min(total ?? int.MaxValue, count);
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
        File.Delete(jsonl); // the native writer appends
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
                    Inputs.Native($"--out {outDir}", () => { probe.AppendFrameJsonl(jsonl, info.Index); return 0; });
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

        var (weights, lighting) = WriteOutputs(probe, outDir);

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
            Console.WriteLine($"lights:      {lighting.Lights.Count}; brightest id {top.Id}, direction {Inputs.Direction(top.Direction)}, " +
                              $"radius {Inputs.F(top.AngularRadiusDeg, "0.0")} deg{(top.Clipped ? ", clipped (rgb is a lower bound)" : "")}");
        }
        // Two spheres (rig.json second_sphere): each light's model and its evidence.
        if (lighting is not null && rig.SecondSphere is not null)
            foreach (var l in lighting.Lights)
                Console.WriteLine($"  light {l.Id}: {l.Model.ToString().ToLowerInvariant()}, parallax {Inputs.F(l.ParallaxDeg, "0.00")} +- " +
                                  $"{Inputs.F(l.ParallaxSigmaDeg, "0.00")} deg" +
                                  (l.PositionM is { } p && l.PositionSigmaM is { } sp
                                      ? $", at ({Inputs.F(p.X, "0.000")}, {Inputs.F(p.Y, "0.000")}, {Inputs.F(p.Z, "0.000")}) m +- " +
                                        $"({Inputs.F(sp.X, "0.000")}, {Inputs.F(sp.Y, "0.000")}, {Inputs.F(sp.Z, "0.000")})"
                                      : ""));
        Console.WriteLine($"probe: {frames} frames, {tracked} tracked ({Inputs.F(100.0 * tracked / frames, "0")} %), " +
                          $"map coverage {Inputs.F(100 * covered, "0.0")} %, median {Inputs.F(totals[totals.Count / 2], "0.0")} ms/frame, " +
                          $"{Inputs.F(watch.Elapsed.TotalSeconds, "0.0")} s");
        return token.IsCancellationRequested ? ExitCodes.Cancelled : ExitCodes.Ok;
    }

    /// <summary>env.exr, confidence.exr and lighting.json of the probe's map; the confidence's texels and the lighting (null: no map).</summary>
    private static (float[] Weights, ProbeLighting? Lighting) WriteOutputs(Probe probe, string outDir)
    {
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
        return (weights, lighting);
    }

    private static FrameSource OpenSource(string input, SourceOptions options, string option = "--input")
    {
        try
        {
            return FrameSource.Open(input, options);
        }
        catch (ProbeToolException e) when (e is not ProbeToolInternalException)
        {
            // The native message names the source already: do not say it twice.
            throw new UserErrorException(e.Message.Contains(input, StringComparison.Ordinal) ? $"{option}: {e.Message}" : $"{option} {input}: {e.Message}", e);
        }
    }

    /// <summary>
    /// Two cameras: both sources through one live probe over two cameras (the native worker of
    /// <see cref="LightProbe.OpenTwoCameras"/>, which takes the frames in time order, an environment
    /// frame before a scene frame of the same time): the environment camera's frames into the map at
    /// rig.json's environment_camera pose, the scene camera's tracked for the rendering pose. The
    /// worker writes frames.jsonl and scene.jsonl; the maps and lighting.json are its last snapshot's.
    /// </summary>
    private int ExecuteTwoCameras(ParseResult parse, string envInput, CancellationToken token)
    {
        string input = parse.GetValue(_input)!;
        string rigPath = parse.GetValue(_rig)!;
        using var camera = Inputs.Load("--camera", parse.GetValue(_camera)!, CameraModel.Load);
        var rig = Inputs.Load("--rig", rigPath, Rig.Load);
        var environment = rig.EnvironmentCamera
            ?? throw new UserErrorException($"--rig {rigPath}: has no environment_camera; run calibrate rig-camera on the environment camera's frames first");
        string? envCameraPath = parse.GetValue(_envCamera)
            ?? (environment.CameraModel.Length > 0 ? Path.Combine(Path.GetDirectoryName(Path.GetFullPath(rigPath))!, environment.CameraModel) : null);
        Inputs.Require(envCameraPath is not null, $"--env-camera: not given, and --rig {rigPath}'s environment_camera names no camera_model");
        using var envCamera = Inputs.Load("--env-camera", envCameraPath!, CameraModel.Load);
        double maxAge = Inputs.Given(parse, _maxEnvAge) ?? 0.5;
        Inputs.Require(maxAge > 0, $"--max-env-age-s {Inputs.F(maxAge)}: must be > 0 seconds");
        Inputs.Require(parse.GetValue(_exposures) is null && Inputs.Given(parse, _exposure) is null && parse.GetValue(_autoExposure) is null,
                       "--exposure-cycle, --exposure-s, --auto-exposure: not with --env-input (two cameras read recorded or free-running sources)");
        int? maxFrames = Inputs.Given(parse, _maxFrames);
        Inputs.Require(maxFrames is null or > 0, $"--max-frames {maxFrames}: must be > 0");
        string? responsePath = parse.GetValue(_response) is string rp ? Inputs.ResponseArgument("--response", rp, keywords: false) : null;
        var probeOptions = new ProbeOptions { ResponsePath = responsePath, Threads = 0 };
        if (Inputs.Given(parse, _height) is int height)
        {
            Inputs.Require(height >= 2, $"--height {height}: must be at least 2 rows");
            probeOptions = probeOptions with { EnvHeight = height };
        }
        if (Inputs.Given(parse, _halfLife) is double halfLife)
        {
            Inputs.Require(halfLife > 0, $"--half-life {Inputs.F(halfLife)}: must be > 0 frames");
            probeOptions = probeOptions with { HalfLifeFrames = halfLife };
        }

        string outDir = Path.GetFullPath(parse.GetValue(_out)!);
        Directory.CreateDirectory(outDir);
        string jsonl = Path.Combine(outDir, "frames.jsonl"), sceneJsonl = Path.Combine(outDir, "scene.jsonl");
        var options = new LightProbeOptions
        {
            Probe = probeOptions,
            Source = new SourceOptions { StudioRig = rig },
            // The CLI writes the map, not what a renderer uploads.
            GgxRoughness = [],
            IrradianceHeight = 0,
            MaxFrames = maxFrames ?? 0,
            FramesJsonlPath = jsonl,
            SceneJsonlPath = sceneJsonl,
        };
        var watch = Stopwatch.StartNew();
        LightProbe probe;
        try
        {
            probe = LightProbe.OpenTwoCameras(input, envInput, camera, envCamera, rig, environment.Pose, options, maxAge);
        }
        catch (ProbeToolException e) when (e is not ProbeToolInternalException)
        {
            throw new UserErrorException($"--input {input}, --env-input {envInput}: {e.Message}", e);
        }
        ProbeSnapshot? last;
        using (probe)
        {
            ProgressDisplay.Run("probe (two cameras)", progress =>
            {
                long seen = 0;
                while (!token.IsCancellationRequested)
                {
                    // Null once the worker ended and its last snapshot was copied (or on the timeout while it runs).
                    if (probe.WaitForNewer(seen, TimeSpan.FromMilliseconds(200)) is not { } now)
                    {
                        if (probe.State != LightProbeState.Running) break;
                        continue;
                    }
                    seen = now.Sequence;
                    progress.Report((maxFrames is int t && t > 0 ? Math.Min(1.0, (double)now.Statistics.Processed / t) : 0,
                                     now.Scene is { IsNewest: true } scene ? (scene.Frame.PoseValid ? "tracking" : "tag not found") : now.Result.StateName));
                }
                // Ctrl+C ends the run like the end of the sources: the map so far is still written.
                if (token.IsCancellationRequested) probe.Stop();
                probe.WaitUntilDone(Timeout.InfiniteTimeSpan);
            });
            if (probe.State == LightProbeState.Faulted)
                throw new UserErrorException($"--input {input}, --env-input {envInput}: {probe.Error}");
            last = probe.Latest;
            watch.Stop();
            var envLines = File.Exists(jsonl) ? File.ReadAllLines(jsonl) : [];
            var sceneLines = File.Exists(sceneJsonl) ? File.ReadAllLines(sceneJsonl) : [];
            Inputs.Require(envLines.Length > 0, $"--env-input {envInput}: no frames");
            Inputs.Require(sceneLines.Length > 0, $"--input {input}: no frames");
            var weights = WriteOutputs(probe, last!, probeOptions.EnvHeight, outDir);
            PrintTwoCameras(input, envInput, envLines, sceneLines, maxAge, last!, weights, outDir, watch.Elapsed.TotalSeconds);
        }
        return token.IsCancellationRequested ? ExitCodes.Cancelled : ExitCodes.Ok;
    }

    /// <summary>Two cameras: env.exr, confidence.exr and lighting.json of the live probe's last snapshot; the confidence's texels.</summary>
    private static float[] WriteOutputs(LightProbe probe, ProbeSnapshot last, int envHeight, string outDir)
    {
        // Before any environment frame went into the map the maps are empty: written as zeros of the map's size, as a probe's.
        int h = last.HasMap ? last.EnvHeight : envHeight, w = 2 * h;
        float[] weights = last.HasMap ? last.Confidence.ToArray() : new float[w * h];
        using (var env = NativeImage.Create(w, h, 3, PixelType.F32))
        using (var conf = NativeImage.Create(w, h, 1, PixelType.F32))
        {
            env.WriteFloats(last.HasMap ? last.Environment.Span : new float[w * h * 3]);
            conf.WriteFloats(weights);
            Inputs.Native($"--out {outDir}", () => { env.Save(Path.Combine(outDir, "env.exr")); conf.Save(Path.Combine(outDir, "confidence.exr")); return 0; });
        }
        string lightingJson = Path.Combine(outDir, "lighting.json");
        if (last.HasMap && last.Sh9.Length > 0)
            Inputs.Native($"--out {outDir}", () => { probe.WriteLightingJson(lightingJson); return 0; });
        else if (File.Exists(lightingJson))
            File.Delete(lightingJson); // a stale one from an earlier run would mislead
        return weights;
    }

    /// <summary>Two cameras: the summary, from the worker's frames.jsonl and scene.jsonl lines.</summary>
    private static void PrintTwoCameras(string input, string envInput, string[] envLines, string[] sceneLines, double maxAge, ProbeSnapshot last,
                                        float[] weights, string outDir, double seconds)
    {
        var states = new Dictionary<string, int>();
        var envMs = new List<double>();
        foreach (string l in envLines)
        {
            using var line = System.Text.Json.JsonDocument.Parse(l);
            string state = line.RootElement.GetProperty("state").GetString()!;
            states[state] = states.GetValueOrDefault(state) + 1;
            envMs.Add(line.RootElement.GetProperty("timings_ms").GetProperty("total").GetDouble());
        }
        var sceneMs = new List<double>();
        var ages = new List<double>();
        int tracked = 0, stale = 0;
        foreach (string l in sceneLines)
        {
            using var line = System.Text.Json.JsonDocument.Parse(l);
            var r = line.RootElement;
            tracked += r.GetProperty("pose_valid").GetBoolean() ? 1 : 0;
            stale += r.GetProperty("stale").GetBoolean() ? 1 : 0;
            if (r.GetProperty("environment_age_s").ValueKind == System.Text.Json.JsonValueKind.Number)
                ages.Add(r.GetProperty("environment_age_s").GetDouble());
            sceneMs.Add(r.GetProperty("track_ms").GetDouble());
        }
        static double Median(List<double> v) => v.Count == 0 ? 0 : v.Order().ElementAt(v.Count / 2);
        double covered = weights.Count(w => w > 0) / (double)Math.Max(1, weights.Length);
        bool lighting = File.Exists(Path.Combine(outDir, "lighting.json"));
        Console.WriteLine($"env camera:  {envInput} ({envLines.Length} frames at the rig's environment_camera pose); states: " +
                          string.Join(", ", states.OrderByDescending(kv => kv.Value).Select(kv => $"{kv.Key} {kv.Value}")));
        Console.WriteLine($"scene:       {input} ({sceneLines.Length} frames, {tracked} with the tag's pose; the map {Inputs.F(Median(ages), "0.000")} s old " +
                          $"at the median, {stale} stale over {Inputs.F(maxAge)} s or before the first environment frame)");
        Console.WriteLine($"outputs:     {Path.Combine(outDir, "env.exr")}, confidence.exr, frames.jsonl (environment frames), scene.jsonl (scene poses)" +
                          (lighting ? ", lighting.json" : " (no lighting.json: no environment frame went into the map)"));
        if (lighting && last.Lights.Count > 0)
        {
            var top = last.Lights[0];
            Console.WriteLine($"lights:      {last.Lights.Count}; brightest id {top.Id}, direction {Inputs.Direction(top.Direction)}");
        }
        Console.WriteLine($"probe: two cameras, one live probe; {envLines.Length} environment frames ({Inputs.F(Median(envMs), "0.0")} ms median), " +
                          $"{sceneLines.Length} scene frames ({Inputs.F(Median(sceneMs), "0.0")} ms median), map coverage {Inputs.F(100 * covered, "0.0")} %, " +
                          $"{Inputs.F(seconds, "0.0")} s");
    }
}
