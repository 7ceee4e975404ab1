using System.CommandLine;
using System.Diagnostics;
using System.Globalization;
using ProbeTool.Rendering;

namespace ProbeTool.Cli.Commands;

/// <summary>
/// <c>probetool bench-upload</c>: what a render thread pays to take one <see cref="ProbeSnapshot"/> per map size:
/// <see cref="ProbeUploader.UploadTo"/> (the map with its mips and the confidence, into host textures) and
/// <see cref="ProbeUploader.ApplyTo"/> (the map, the native GGX chain and the SH irradiance map into the renderer),
/// each waited for with glFinish; medians.
/// </summary>
internal sealed class BenchUploadCommand : ICliCommand
{
    private readonly Option<string> _heights = new("--heights") { Description = "Map heights (rows; powers of two, comma separated).", HelpName = "H1,H2,...", DefaultValueFactory = _ => "32,64,128,256,512" };
    private readonly Option<int> _repeats = new("--repeats") { Description = "Timed uploads per size (after 2 warm-up uploads).", HelpName = "N", DefaultValueFactory = _ => 21 };

    public Command Build()
    {
        var command = new Command("bench-upload", "Time the upload of a light probe snapshot per map size (medians).");
        foreach (Option o in new Option[] { _heights, _repeats }) command.Options.Add(o);
        command.SetAction(parse => CommandRunner.Run(parse, token => Execute(parse, token)));
        return command;
    }

    private int Execute(ParseResult parse, CancellationToken token)
    {
        int[] heights = Inputs.NumberList("--heights", parse.GetValue(_heights)!).Select(v => (int)v).ToArray();
        Inputs.Require(heights.All(h => h >= 4 && h <= 2048 && (h & (h - 1)) == 0), "--heights: each a power of two in 4..2048");
        int n = parse.GetValue(_repeats);
        Inputs.Require(n is >= 1 and <= 1000, $"--repeats {n}: must be 1..1000");
        using var context = new GlContext();
        var gl = context.Gl;
        Console.WriteLine($"renderer: {context.Renderer} / {context.Version}; {n} uploads per size (median), 4 GGX levels, 32-row irradiance map");
        Console.WriteLine($"{"map",9} {"MB",6} | {"UploadTo ms",11} {"ApplyTo ms",10}");
        foreach (int h in heights)
        {
            token.ThrowIfCancellationRequested();
            var snapshot = Snapshot(h);
            using var renderer = new IblRenderer(context, 64, 64);
            uint env = gl.GenTexture(), conf = gl.GenTexture();
            long sequence = 0;
            ProbeSnapshot? current = null;
            var uploader = new ProbeUploader(() => current);
            double Time(Action upload)
            {
                current = snapshot with { Sequence = ++sequence };
                var watch = Stopwatch.StartNew();
                upload();
                gl.Finish();
                return watch.Elapsed.TotalMilliseconds;
            }
            var to = new List<double>();
            var apply = new List<double>();
            for (int i = 0; i < n + 2; i++)
            {
                double a = Time(() => uploader.UploadTo(gl, env, conf));
                double b = Time(() => uploader.ApplyTo(renderer));
                if (i >= 2) { to.Add(a); apply.Add(b); }
            }
            gl.DeleteTexture(env);
            gl.DeleteTexture(conf);
            double Median(List<double> v) { v.Sort(); return v[v.Count / 2]; }
            double mb = (snapshot.Environment.Length + snapshot.Confidence.Length + snapshot.GgxLevels.Sum(l => l.Map.Rgb.Length)
                         + snapshot.Irradiance!.Rgb.Length) * 4 / 1e6;
            string F(double v, string f = "0.00") => v.ToString(f, CultureInfo.InvariantCulture);
            Console.WriteLine($"{$"{2 * h}x{h}",9} {F(mb, "0.0"),6} | {F(Median(to)),11} {F(Median(apply)),10}");
        }
        return ExitCodes.Ok;
    }

    // A snapshot as the live probe publishes one: a smooth sky with a sun, its native chain and irradiance.
    private static ProbeSnapshot Snapshot(int h)
    {
        int w = 2 * h;
        double[] d = EnvironmentMaps.Directions(w, h);
        var map = new float[w * h * 3];
        var sun = new Vec3(-0.5, 0.45, 1).Normalized();
        for (int i = 0; i < w * h; i++)
        {
            var dir = new Vec3(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
            float v = dir.Dot(sun) > 0.9995 ? 500f : (float)(1 + 0.5 * dir.Z);
            map[3 * i] = map[3 * i + 1] = map[3 * i + 2] = v;
        }
        using var image = NativeImage.Create(w, h, 3, PixelType.F32);
        image.WriteFloats(map);
        using var chain = Prefilter.Ggx(h, [0.25, 0.5, 0.75, 1.0]);
        return new ProbeSnapshot
        {
            Result = new ProbeResult(), HasMap = true, Environment = map, EnvWidth = w, EnvHeight = h,
            Confidence = Enumerable.Repeat(1f, w * h).ToArray(), GgxLevels = chain.Apply(image),
            Irradiance = SphericalHarmonics.IrradianceMap(image, 2, 32), Sh9 = SphericalHarmonics.Project(image),
        };
    }
}
