using System.CommandLine;
using System.Diagnostics;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool simulate</c>: renders a synthetic sequence (frames, camera, rig and ground truth)
/// from an HDRI with the native studio.
/// </summary>
internal sealed class SimulateCommand : ICliCommand
{
    public const string DefaultHdri = "/usr/share/blender/datafiles/studiolights/world/sunset.exr";

    private readonly Option<string> _hdri = new("--hdri")
    {
        Description = "Equirectangular EXR lighting the scene.",
        HelpName = "PATH",
        DefaultValueFactory = _ => DefaultHdri,
    };
    private readonly Option<string> _out = new("--out") { Description = "Output directory (created if missing).", HelpName = "DIR", Required = true };
    private readonly Option<int> _frames = new("--frames") { Description = "Number of frames [default: the plugin's].", HelpName = "N" };
    private readonly Option<int> _width = new("--width") { Description = "Image width, pixels [default: the plugin's camera].", HelpName = "W" };
    private readonly Option<int> _height = new("--height") { Description = "Image height, pixels [default: the plugin's camera].", HelpName = "H" };
    private readonly Option<double> _fov = new("--fov-deg") { Description = "Horizontal field of view, degrees [default: the plugin's camera].", HelpName = "F" };
    private readonly Option<string?> _lensmodel = new("--lensmodel")
    {
        Description = "mrcal lens model (LENSMODEL_OPENCV8 or OPENCV8) [default: PINHOLE, or OPENCV4/5/8/12 by the number of --distortion terms].",
        HelpName = "NAME",
    };
    private readonly Option<string?> _distortion = new("--distortion") { Description = "Distortion terms in mrcal/OpenCV order, comma-separated.", HelpName = "k1,k2,..." };
    private readonly Option<string?> _exposure = new("--exposure-s") { Description = "Exposure cycle, seconds, comma-separated (at most 8).", HelpName = "T[,T2,...]" };
    private readonly Option<double> _noise = new("--noise-sigma") { Description = "Read noise, std-dev in linear [0,1] units.", HelpName = "S" };
    private readonly Option<int> _supersampling = new("--supersampling") { Description = "n x n rays per pixel (1..4).", HelpName = "N" };
    private readonly Option<ulong> _seed = new("--seed") { Description = "Seed of the noise.", HelpName = "N" };
    private readonly Option<double> _orbitRadius = new("--orbit-radius-m") { Description = "Radius of the camera orbit around the rig, metres.", HelpName = "R" };
    private readonly Option<double> _orbitHeight = new("--orbit-height-m") { Description = "Height of the camera orbit, metres.", HelpName = "H" };
    private readonly Option<double> _orbitStart = new("--orbit-start-deg") { Description = "Azimuth of the first frame about the rig, degrees (180: behind the tag, looking at the sphere).", HelpName = "D" };
    private readonly Option<bool> _mirrorTable = OnByDefault("--mirror-reflects-table",
        "The sphere mirrors the table, the tag and its shadow, and truth/env.exr holds the table below the horizon (false: the HDRI only)");
    private readonly Option<bool> _ideal = new("--ideal")
    {
        Description = "The idealised studio: every effect of the realistic world off (no table in the mirror, no support, no camera body, " +
                      "perfect lens, neutral white balance, no motion blur) and PNG frames; an effect's own option still applies on top. " +
                      "Without --rig the ball is a constant mirror (fresnel 0; the default rig's is real chrome, fresnel 1): the studio of before, bit for bit.",
    };
    private readonly Option<string?> _support = new("--support") { Description = "What holds the ball: post, ring or none [default: post].", HelpName = "post|ring|none" };
    private readonly Option<double> _supportRadius = new("--support-radius-m") { Description = "Radius of the support, metres [default: post 0.004, ring 0.8 x the sphere's radius].", HelpName = "R" };
    private readonly Option<bool> _cameraBody = OnByDefault("--camera-body", "The camera and the person behind it are mirrored near the ball's centre");
    private readonly Option<double> _vignetting = new("--vignetting") { Description = "Vignetting strength s in [0, 1]: radiance x (1 - s (1 - cos^4 a)) [default: 0.4].", HelpName = "S" };
    private readonly Option<double> _chromatic = new("--chromatic-aberration") { Description = "Lateral chromatic aberration k: red magnified by 1 + k, blue by 1 - k [default: 0.0008].", HelpName = "K" };
    private readonly Option<double> _lensBlur = new("--lens-blur-px")
    {
        Description = "Optical blur: a Gaussian PSF of this sigma in pixels, in linear light before encoding, in [0, 5] [default: 0].", HelpName = "SIGMA",
    };
    private readonly Option<double> _whiteBalance = new("--white-balance-drift") { Description = "Amplitude of the frames' red and blue white balance drift, in [0, 0.5] [default: 0.03].", HelpName = "A" };
    private readonly Option<bool> _motionBlur = OnByDefault("--motion-blur",
        "Each frame averages the orbit's poses over its exposure, at most a quarter frame (needs --supersampling >= 2)");
    private readonly Option<int> _jpegQuality = new("--jpeg-quality") { Description = "Frames as JPEG of this quality (1..100) with EXIF; 0: PNG [default: 85; --ideal: 0].", HelpName = "Q" };
    private readonly Option<double> _orbitSweep = new("--orbit-sweep-deg") { Description = "Azimuth swept over the sequence, degrees.", HelpName = "D" };
    private readonly Option<string?> _rig = new("--rig") { Description = "rig.json of the tag and sphere [default: the plugin's rig].", HelpName = "rig.json" };
    private readonly Option<string?> _board = new("--board")
    {
        Description = "Film a calibration board instead of the rig (chessboard:COLSxROWS:SQUARE_M or apriltag:COLSxROWS:TAG_M[:FAMILY]): " +
                      "board_NN.png, camera.cameramodel (the truth) and truth/board_poses.json, for `calibrate camera`.",
        HelpName = "SPEC",
    };
    private readonly Option<int> _views = new("--views") { Description = "Board views with --board.", HelpName = "N", DefaultValueFactory = _ => 12 };
    private readonly Option<string[]> _pointLight = new("--point-light")
    {
        Description = "A near-field light (repeatable): an emitting sphere at X,Y,Z in the marker frame (metres, above the table), of radius R metres and grey radiance L, or RGB radiance LR,LG,LB (docs/conventions.md's unit); truth in truth/point_lights.json. With a rig.json that has a second_sphere (--rig), both balls are filmed: the two-sphere setup.",
        HelpName = "X,Y,Z,R,L[G,B]",
        AllowMultipleArgumentsPerToken = false,
    };

    private readonly Option<bool> _envCamera = new("--env-camera")
    {
        Description = "Two cameras: also film the studio's environment camera, fixed near the ball (a 640x480 webcam, 60 deg, 0.30 m from it, " +
                      "seeing ball and tag; 15 fps from 0.013 s on the scene's clock), into OUT/env/ (frames, frames.json, camera.cameramodel), " +
                      "its true pose into truth/env_camera.json. Then: calibrate rig-camera --input OUT/env, probe --env-input OUT/env.",
    };
    private readonly Option<string> _envCameraLens = new("--env-camera-lens")
    {
        Description = "The --env-camera's lens: webcam (the 640x480 pinhole above) or fisheye (1280x960 stereographic, 170 deg across, " +
                      "0.16 m from the ball and 0.08 m above the table, looking at the ball; the tag ~40 deg off its axis).",
        HelpName = "webcam|fisheye",
        DefaultValueFactory = _ => "webcam",
    };

    public Command Build()
    {
        var command = new Command("simulate", "Render a synthetic sequence of the rig under an HDRI, with its ground truth.");
        foreach (Option o in new Option[] { _hdri, _out, _frames, _width, _height, _fov, _lensmodel, _distortion, _exposure,
                                            _noise, _supersampling, _seed, _orbitRadius, _orbitHeight, _orbitStart, _orbitSweep, _mirrorTable,
                                            _ideal, _support, _supportRadius, _cameraBody, _vignetting, _chromatic, _lensBlur, _whiteBalance,
                                            _motionBlur, _jpegQuality, _rig, _pointLight, _envCamera,
                                            _envCameraLens, _board, _views })
            command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, token => Execute(parse, token)));
        return command;
    }

    private int Execute(ParseResult parse, CancellationToken token)
    {
        string hdri = Inputs.ExistingFile("--hdri", parse.GetValue(_hdri)!);
        string outDir = Path.GetFullPath(parse.GetValue(_out)!);
        string lens = parse.GetValue(_envCameraLens)!;
        Inputs.Require(lens is "webcam" or "fisheye", $"--env-camera-lens {lens}: must be webcam or fisheye");
        Inputs.Require(parse.GetResult(_envCameraLens) is null or { Implicit: true } || parse.GetValue(_envCamera), "--env-camera-lens: needs --env-camera");

        // Camera: pinhole from the field of view, with distortion if given.
        var defaults = CameraDescription.Defaults();
        int width = Inputs.Given(parse, _width) ?? defaults.Width;
        int height = Inputs.Given(parse, _height) ?? defaults.Height;
        Inputs.Require(width > 0, $"--width {width}: must be > 0");
        Inputs.Require(height > 0, $"--height {height}: must be > 0");
        double fov = Inputs.Given(parse, _fov) ?? defaults.HorizontalFovDeg;
        Inputs.Require(fov > 0 && fov < 180, $"--fov-deg {Inputs.F(fov)}: must be in (0, 180)");
        string? distortionText = parse.GetValue(_distortion);
        double[] distortion = distortionText is null ? [] : Inputs.NumberList("--distortion", distortionText);
        string? lensmodel = parse.GetValue(_lensmodel);
        if (lensmodel is null && distortion.Length > 0 && distortion.Length is not (4 or 5 or 8 or 12))
            throw new UserErrorException($"--distortion: {distortion.Length} terms match no OpenCV lens model (4, 5, 8 or 12); give --lensmodel");
        var cameraDesc = CameraDescription.FromFov(width, height, fov, lensmodel, distortion);
        using var camera = Inputs.Native("camera (--width/--height/--fov-deg/--lensmodel/--distortion)", () => CameraModel.Create(cameraDesc));
        if (parse.GetValue(_board) is string board)
            return SimulateBoard(parse, board, camera, cameraDesc, outDir, token);

        // Studio.
        bool ideal = parse.GetValue(_ideal);
        var studioOptions = new StudioOptions { HdriPath = hdri, Rig = ideal ? StudioOptions.IdealRig() : Rig.Defaults() };
        string? rigPath = parse.GetValue(_rig);
        if (rigPath is not null)
            studioOptions = studioOptions with { Rig = Inputs.Load("--rig", rigPath, Rig.Load) };
        if (Inputs.Given(parse, _noise) is double noise)
            studioOptions = studioOptions with { NoiseSigma = noise };
        if (Inputs.Given(parse, _supersampling) is int ss)
            studioOptions = studioOptions with { Supersampling = ss };
        if (ideal)
            studioOptions = studioOptions.Ideal();
        if (Inputs.Given(parse, _mirrorTable) is bool mirror)
            studioOptions = studioOptions with { MirrorReflectsTable = mirror };
        if (parse.GetValue(_support) is string support)
            studioOptions = studioOptions with
            {
                Support = support.ToLowerInvariant() switch
                {
                    "post" => StudioSupport.Post,
                    "ring" => StudioSupport.Ring,
                    "none" => StudioSupport.None,
                    _ => throw new UserErrorException($"--support {support}: must be post, ring or none"),
                },
            };
        if (Inputs.Given(parse, _supportRadius) is double supportRadius)
            studioOptions = studioOptions with { SupportRadiusM = supportRadius };
        if (Inputs.Given(parse, _cameraBody) is bool body)
            studioOptions = studioOptions with { CameraBody = body };
        if (Inputs.Given(parse, _vignetting) is double vignetting)
            studioOptions = studioOptions with { Vignetting = vignetting };
        if (Inputs.Given(parse, _chromatic) is double chromatic)
            studioOptions = studioOptions with { ChromaticAberration = chromatic };
        if (Inputs.Given(parse, _lensBlur) is double lensBlur)
            studioOptions = studioOptions with { LensBlurPx = lensBlur };
        if (Inputs.Given(parse, _whiteBalance) is double drift)
            studioOptions = studioOptions with { WhiteBalanceDrift = drift };
        if (Inputs.Given(parse, _motionBlur) is bool blur)
            studioOptions = studioOptions with { MotionBlur = blur };
        if (parse.GetValue(_pointLight) is { Length: > 0 } pointLights)
        {
            var lights = new List<PointLight>();
            foreach (string text in pointLights)
            {
                // The native parser, the studio: URI's (its message names the option already).
                try { lights.Add(PointLight.Parse(text, "--point-light")); }
                catch (ProbeToolArgumentException e) { throw new UserErrorException(e.Message, e); }
            }
            studioOptions = studioOptions with { PointLights = lights };
        }
        var createWatch = Stopwatch.StartNew();
        using var studio = Inputs.Native($"studio (--hdri {hdri}, --noise-sigma, --supersampling, --rig, --support*, --vignetting, --chromatic-aberration, --lens-blur-px, --white-balance-drift)",
                                         () => Studio.Create(studioOptions, camera));
        createWatch.Stop();

        // Sequence.
        var seq = new SequenceOptions();
        if (Inputs.Given(parse, _frames) is int frames)
            seq = seq with { FrameCount = frames };
        if (parse.GetValue(_exposure) is string exposureText)
        {
            var exposures = Inputs.NumberList("--exposure-s", exposureText);
            Inputs.Require(exposures.Length <= SequenceOptions.MaxExposures,
                           $"--exposure-s: {exposures.Length} exposures given, at most {SequenceOptions.MaxExposures}");
            seq = seq with { ExposuresS = exposures };
        }
        if (Inputs.Given(parse, _seed) is ulong seed)
            seq = seq with { Seed = seed };
        if (Inputs.Given(parse, _orbitRadius) is double radius)
            seq = seq with { OrbitRadiusM = radius };
        if (Inputs.Given(parse, _orbitHeight) is double oh)
            seq = seq with { OrbitHeightM = oh };
        if (Inputs.Given(parse, _orbitStart) is double start)
            seq = seq with { OrbitStartDeg = start };
        if (Inputs.Given(parse, _orbitSweep) is double sweep)
            seq = seq with { OrbitSweepDeg = sweep };
        if (Inputs.Given(parse, _jpegQuality) is int quality)
            seq = seq with { JpegQuality = quality };
        else if (ideal)
            seq = seq with { JpegQuality = 0 };
        Inputs.Require(seq.JpegQuality is >= 0 and <= 100, $"--jpeg-quality {seq.JpegQuality}: must be 0 (PNG) or 1..100");
        Inputs.Require(seq.FrameCount > 0, $"--frames {seq.FrameCount}: must be > 0");

        var watch = Stopwatch.StartNew();
        ProgressDisplay.Run("simulate", progress =>
            Inputs.Native("sequence (--frames, --exposure-s, --orbit-*, --jpeg-quality, --out)",
                          () => { studio.WriteSequence(seq, outDir, progress, token); return 0; }));
        watch.Stop();
        int envFrames = parse.GetValue(_envCamera) ? SimulateEnvironmentCamera(studioOptions, seq, outDir, lens == "fisheye", token) : 0;

        Console.WriteLine($"frames:      {seq.FrameCount} ({width}x{height}, {cameraDesc.LensModel}, h-fov {Inputs.F(fov, "0.##")} deg)");
        if (envFrames > 0)
            Console.WriteLine($"env camera:  {envFrames} frames in {Path.Combine(outDir, "env")} (its true pose: truth/env_camera.json)");
        Console.WriteLine($"hdri:        {hdri}");
        Console.WriteLine($"world:       {(ideal ? "ideal, " : "")}table in the mirror {OnOff(studioOptions.MirrorReflectsTable)}, support {studioOptions.Support.ToString().ToLowerInvariant()}, " +
                          $"camera body {OnOff(studioOptions.CameraBody)}, vignetting {Inputs.F(studioOptions.Vignetting)}, chromatic aberration {Inputs.F(studioOptions.ChromaticAberration)}, lens blur {Inputs.F(studioOptions.LensBlurPx)} px, " +
                          $"white balance drift {Inputs.F(studioOptions.WhiteBalanceDrift)}, motion blur {OnOff(studioOptions.MotionBlur)}, " +
                          (seq.JpegQuality > 0 ? $"JPEG q{seq.JpegQuality}" : "PNG") + " (truth/effects.json)");
        Console.WriteLine(seq.ExposuresS.Count == 0
            ? "exposures:   the studio's suggestion (see frames.json)"
            : $"exposures:   {string.Join(", ", seq.ExposuresS.Select(e => Inputs.F(e)))} s");
        Console.WriteLine($"time:        {Inputs.F(watch.Elapsed.TotalMilliseconds / seq.FrameCount, "0.0")} ms per frame " +
                          $"({Inputs.F(watch.Elapsed.TotalSeconds, "0.00")} s total, studio setup {Inputs.F(createWatch.Elapsed.TotalMilliseconds, "0")} ms)");
        Console.WriteLine($"output:      {outDir}");
        return ExitCodes.Ok;
    }

    /// <summary>The studio's default environment camera beside the sequence; the number of its frames.</summary>
    private static int SimulateEnvironmentCamera(StudioOptions studioOptions, SequenceOptions seq, string outDir, bool fisheye, CancellationToken token)
    {
        var (envCamera, envOptions) = Inputs.Native("--env-camera", () => Studio.DefaultEnvironmentCamera(studioOptions.Rig ?? new Rig(), fisheye));
        using (envCamera)
        {
            using var envStudio = Inputs.Native("--env-camera: studio", () => Studio.Create(studioOptions, envCamera));
            ProgressDisplay.Run("simulate env camera", progress =>
                Inputs.Native("--env-camera (--out)", () => { envStudio.WriteEnvironmentCamera(envOptions, seq, outDir, progress, token); return 0; }));
        }
        return Directory.GetFiles(Path.Combine(outDir, "env"), "frame_*").Length;
    }

    private static string OnOff(bool on) => on ? "on" : "off";

    /// <summary>A flag of the realistic world, on unless given false (`--name` alone means true).</summary>
    private static Option<bool> OnByDefault(string name, string description) => new(name)
    {
        Description = description + " [default: true].", HelpName = "true|false", Arity = ArgumentArity.ZeroOrOne,
        DefaultValueFactory = _ => true,
    };

    /// <summary>--board: views of a calibration board through the camera, with the true camera and poses.</summary>
    private int SimulateBoard(ParseResult parse, string board, CameraModel camera, CameraDescription cameraDesc, string outDir,
                              CancellationToken token)
    {
        int views = parse.GetValue(_views);
        Inputs.Require(views > 0, $"--views {views}: must be > 0");
        int ss = Inputs.Given(parse, _supersampling) ?? 4;
        ulong seed = Inputs.Given(parse, _seed) ?? 1;
        var poses = Inputs.Native($"--board {board}", () => Boards.Poses(camera, board, views, seed));
        Directory.CreateDirectory(Path.Combine(outDir, "truth"));
        var watch = Stopwatch.StartNew();
        var files = new List<string>();
        ProgressDisplay.Run("simulate", progress =>
        {
            for (int i = 0; i < views; i++)
            {
                token.ThrowIfCancellationRequested();
                progress.Report(((double)i / views, "rendering board views"));
                using var image = Inputs.Native($"--board {board} (--supersampling)", () => Boards.Render(camera, board, poses[i], ss, 2, seed * 1000 + (ulong)i));
                string name = $"board_{i:D2}.png";
                image.Save(Path.Combine(outDir, name));
                files.Add(name);
            }
            progress.Report((1, "done"));
        });
        watch.Stop();
        camera.Save(Path.Combine(outDir, "camera.cameramodel"));
        AtomicFile.WriteStream(Path.Combine(outDir, "truth", "board_poses.json"), stream =>
        {
            using var json = new System.Text.Json.Utf8JsonWriter(stream, new() { Indented = true });
            json.WriteStartObject();
            json.WriteString("board", board);
            json.WriteStartArray("poses");
            for (int i = 0; i < views; i++)
            {
                json.WriteStartObject();
                json.WriteString("file", files[i]);
                json.WriteStartArray("R_cb");
                foreach (double v in poses[i].Rotation) json.WriteNumberValue(v);
                json.WriteEndArray();
                json.WriteStartArray("t_cb_m");
                foreach (double v in poses[i].Translation) json.WriteNumberValue(v);
                json.WriteEndArray();
                json.WriteEndObject();
            }
            json.WriteEndArray();
            json.WriteEndObject();
        });
        Console.WriteLine($"views:       {views} of {board} ({cameraDesc.Width}x{cameraDesc.Height}, {cameraDesc.LensModel})");
        Console.WriteLine($"time:        {Inputs.F(watch.Elapsed.TotalMilliseconds / views, "0.0")} ms per view");
        Console.WriteLine($"output:      {outDir}");
        Console.WriteLine($"next:        ./probetool calibrate camera --images \"{Path.Combine(outDir, "board_*.png")}\" --board {board} --out cam.cameramodel");
        return ExitCodes.Ok;
    }
}
