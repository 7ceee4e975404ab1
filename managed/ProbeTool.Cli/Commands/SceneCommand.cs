using System.CommandLine;
using System.Diagnostics;
using ProbeTool.Rendering;
using ProbeTool.Rendering.Scenes;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool scene</c>: one of the paper's sample scenes (teapot, can, globe) over a studio frame, lit by
/// the probe of that frame, with soft shadows composited into the table. Headless: writes PNGs; else a
/// window with keys. The scene logic lives in ProbeTool.Rendering.Scenes so that <c>demo --scene</c> can reuse it.
/// </summary>
internal sealed class SceneCommand : ICliCommand
{
    private readonly Option<string> _name = new("--name") { Description = "Scene: teapot, can or globe.", HelpName = "NAME", Required = true };
    private readonly Option<string> _mode = new("--mode") { Description = "diffuse (fig. 12), mirror (fig. 13), combined (fig. 14) or all.", HelpName = "MODE", DefaultValueFactory = _ => "combined" };
    private readonly Option<string> _shadows = new("--shadows") { Description = "pcss, pcf or none.", HelpName = "METHOD", DefaultValueFactory = _ => "pcss" };
    private readonly Option<int> _maxShadowLights = new("--shadow-lights") { Description = "Lights that get a shadow map.", HelpName = "N", DefaultValueFactory = _ => 3 };
    private readonly Option<bool> _headless = new("--headless") { Description = "No window: render and write PNGs into --out." };
    private readonly Option<string> _out = new("--out") { Description = "Output folder for --headless.", HelpName = "DIR", DefaultValueFactory = _ => "out/scene" };
    private readonly Option<string?> _input = new("--input") { Description = "A folder of studio frames (frames.json, camera.cameramodel, rig.json, truth/poses.json) [default: render one in the studio].", HelpName = "DIR" };
    private readonly Option<int> _frame = new("--frame-index") { Description = "Which frame of --input.", HelpName = "I", DefaultValueFactory = _ => 0 };
    private readonly Option<string?> _hdri = new("--hdri") { Description = "HDRI of the studio when no --input [default: Blender's city.exr].", HelpName = "EXR" };
    private readonly Option<string> _probe = new("--probe") { Description = "truth (the studio's HDR environment and light, what an HDR probe delivers) or unwrap (the frame's own ball: one 8-bit frame clips the sun, so shadows are faint); studio only.", HelpName = "SRC", DefaultValueFactory = _ => "truth" };
    private readonly Option<int> _width = new("--width") { Description = "Studio frame width.", HelpName = "W", DefaultValueFactory = _ => 1280 };
    private readonly Option<int> _height = new("--height") { Description = "Studio frame height.", HelpName = "H", DefaultValueFactory = _ => 720 };
    private readonly Option<string> _overlay = new("--overlay") { Description = "none, env or confidence: drawn over the top-left corner (keys E/F in the window).", HelpName = "WHAT", DefaultValueFactory = _ => "none" };

    public Command Build()
    {
        var command = new Command("scene", "Render a sample scene (teapot, can, globe) lit by the probe, with composited soft shadows.");
        foreach (Option o in new Option[] { _name, _mode, _shadows, _maxShadowLights, _headless, _out, _input, _frame, _hdri, _probe, _width, _height, _overlay })
            command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, token => Execute(parse, token)));
        return command;
    }

    internal static SceneMode ParseMode(string text) => text switch
    {
        "diffuse" => SceneMode.Diffuse,
        "mirror" or "reflective" => SceneMode.Reflective,
        "combined" => SceneMode.Combined,
        _ => throw new UserErrorException($"--mode {text}: must be diffuse, mirror, combined or all"),
    };

    internal static ShadowMethod ParseShadows(string text) => text switch
    {
        "pcss" => ShadowMethod.Pcss,
        "pcf" => ShadowMethod.Pcf,
        "none" => ShadowMethod.None,
        _ => throw new UserErrorException($"--shadows {text}: must be pcss, pcf or none"),
    };

    private int Execute(ParseResult parse, CancellationToken token)
    {
        string name = parse.GetValue(_name)!;
        Inputs.Require(SampleScenes.Names.Contains(name), $"--name {name}: must be one of {string.Join(", ", SampleScenes.Names)}");
        string modeText = parse.GetValue(_mode)!;
        SceneMode[] modes = modeText == "all" ? [SceneMode.Diffuse, SceneMode.Reflective, SceneMode.Combined] : [ParseMode(modeText)];
        var shadows = new ShadowSettings(ParseShadows(parse.GetValue(_shadows)!), parse.GetValue(_maxShadowLights));
        Inputs.Require(shadows.MaxLights is >= 0 and <= 8, $"--shadow-lights {shadows.MaxLights}: must be 0..8");
        bool headless = parse.GetValue(_headless);

        var watch = Stopwatch.StartNew();
        ProbeFrame frame;
        if (parse.GetValue(_input) is string input)
        {
            Inputs.Require(Directory.Exists(input), $"--input {input}: folder not found");
            try { frame = ProbeFrame.FromFolder(input, parse.GetValue(_frame)); }
            catch (InvalidDataException e) { throw new UserErrorException($"--input {e.Message}", e); }
        }
        else
        {
            string probe = parse.GetValue(_probe)!;
            Inputs.Require(probe is "unwrap" or "truth", $"--probe {probe}: must be unwrap or truth");
            int w = parse.GetValue(_width), h = parse.GetValue(_height);
            Inputs.Require(w is >= 16 and <= 8192 && h is >= 16 and <= 8192, $"--width/--height {w}x{h}: must be 16..8192");
            string? hdri = parse.GetValue(_hdri);
            if (hdri is not null) Inputs.ExistingFile("--hdri", hdri);
            frame = Inputs.Native("studio frame", () => ProbeFrame.FromStudio(hdri, w, h, source: probe == "truth" ? ProbeSource.Truth : ProbeSource.Unwrap));
        }
        Console.WriteLine($"probe:   {frame.EnvWidth}x{frame.EnvHeight} map, {frame.Lights.Count} light(s) in {Inputs.F(watch.Elapsed.TotalMilliseconds, "0")} ms");
        var eUp = SphereMaps.Irradiance(frame.Sh9, System.Numerics.Vector3.UnitZ);
        Console.WriteLine($"table:   E(up) = {Inputs.F(eUp.Y, "0.###")} (green, from the SH)");
        foreach (var l in frame.Lights)
            Console.WriteLine($"light:   dir ({Inputs.F(l.Direction.X, "0.000")}, {Inputs.F(l.Direction.Y, "0.000")}, {Inputs.F(l.Direction.Z, "0.000")}), " +
                              $"irradiance {Inputs.F(l.Rgb.G, "0.###")} " +
                              $"({Inputs.F(100 * l.Rgb.G * Math.Max(l.Direction.Z, 0) / Math.Max(eUp.Y, 1e-9), "0")} % of the table's), radius {Inputs.F(l.AngularRadiusDeg)} deg");

        using var context = new GlContext(headless ? 64 : Math.Min(frame.Width, 1280), headless ? 64 : Math.Min(frame.Height, 720), visible: !headless, title: $"ProbeTool scene: {name}");
        using var player = new ScenePlayer(context, frame, name, modes[0], shadows);
        player.Overlay = parse.GetValue(_overlay) switch
        {
            "none" => ProbeOverlay.None,
            "env" => ProbeOverlay.Environment,
            "confidence" => ProbeOverlay.Confidence,
            var o => throw new UserErrorException($"--overlay {o}: must be none, env or confidence"),
        };
        if (headless)
        {
            string outDir = Path.GetFullPath(parse.GetValue(_out)!);
            foreach (var mode in modes)
            {
                token.ThrowIfCancellationRequested();
                player.Mode = mode;
                var t = Stopwatch.StartNew();
                byte[] rgb = player.Render();
                string path = Path.Combine(outDir, $"{name}_{mode.ToString().ToLowerInvariant()}_{shadows.Method.ToString().ToLowerInvariant()}.png");
                Inputs.Native($"--out {path}", () => { ScenePlayer.SavePng(path, rgb, frame.Width, frame.Height); return 0; });
                Console.WriteLine($"wrote:   {path} ({Inputs.F(t.Elapsed.TotalMilliseconds, "0")} ms)");
            }
            return ExitCodes.Ok;
        }

        Console.WriteLine("keys:    1/2/3 diffuse/mirror/combined, T/C/G teapot/can/globe, S shadows pcss/pcf/none, L lights on/off, E/F environment/confidence overlay, Esc quit");
        var previous = new HashSet<int>();
        bool Pressed(int key)
        {
            bool down = context.IsKeyDown(key), was = previous.Contains(key);
            if (down) previous.Add(key); else previous.Remove(key);
            return down && !was;
        }
        while (!context.ShouldClose && !token.IsCancellationRequested)
        {
            GlContext.PollEvents();
            if (context.IsKeyDown(256)) break;
            if (Pressed('1')) player.Mode = SceneMode.Diffuse;
            if (Pressed('2')) player.Mode = SceneMode.Reflective;
            if (Pressed('3')) player.Mode = SceneMode.Combined;
            if (Pressed('T')) player.Scene = "teapot";
            if (Pressed('C')) player.Scene = "can";
            if (Pressed('G')) player.Scene = "globe";
            if (Pressed('L')) player.LightsEnabled = !player.LightsEnabled;
            if (Pressed('E')) player.Overlay = player.Overlay == ProbeOverlay.Environment ? ProbeOverlay.None : ProbeOverlay.Environment;
            if (Pressed('F')) player.Overlay = player.Overlay == ProbeOverlay.Confidence ? ProbeOverlay.None : ProbeOverlay.Confidence;
            if (Pressed('S'))
                player.Shadows = player.Shadows with { Method = player.Shadows.Method switch { ShadowMethod.Pcss => ShadowMethod.Pcf, ShadowMethod.Pcf => ShadowMethod.None, _ => ShadowMethod.Pcss } };
            player.Render();
            player.Renderer.PresentToWindow();
        }
        return ExitCodes.Ok;
    }
}
