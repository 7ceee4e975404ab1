using System.Diagnostics;
using System.Numerics;
using ProbeTool.Rendering;

namespace ProbeTool.Cli.Demo;

/// <summary>What the first lit frame is made from.</summary>
/// <param name="Hdri">Equirect EXR that lights the studio.</param>
/// <param name="Width">Camera width, pixels.</param>
/// <param name="Height">Camera height, pixels.</param>
/// <param name="Frames">Studio frames rendered on the orbit (frame 0 is lit).</param>
/// <param name="EnvHeight">Rows of the unwrapped world map (width 2 x rows).</param>
/// <param name="Seed">Seed of the sensor noise.</param>
/// <param name="BracketFrames">Frames of the exposure bracket that lights the object (each 4 stops
/// shorter than the last, from frame 0's exposure); below 2, frame 0's unwrap lights it alone.</param>
/// <param name="Ideal">The idealised studio (every effect of the realistic world off, PNG frames) instead of the default world.</param>
/// <param name="JpegQuality">Frames as JPEG of this quality, 0: PNG; null: the studio's default (PNG when ideal).</param>
internal sealed record FirstLitFrameSettings(string Hdri, int Width = 1280, int Height = 720, int Frames = 8,
                                             int EnvHeight = 128, ulong Seed = 1, int BracketFrames = 4, bool Ideal = false,
                                             int? JpegQuality = null);

/// <summary>What <see cref="FirstLitFrame.Run"/> wrote and measured.</summary>
internal sealed record FirstLitFrameResult(
    string FramesDir, string EnvPath, string ConfidencePath, IReadOnlyDictionary<string, string> LitPaths,
    double StudioMsPerFrame, double UnwrapMs, double RenderMsPerImage,
    int CoveredTexels, double MedianRelativeError, double P95RelativeError, string GlRenderer, int LightCount,
    BracketResult? Bracket);

/// <summary>
/// The HDR bracket that lit the object, scored against the studio's true map: the brightest
/// texel's direction, and the irradiance within 10 degrees of it (merged over true); the single
/// 8-bit frame's ratio beside it shows what the clipping lost.
/// </summary>
internal sealed record BracketResult(string EnvPath, int Frames, double StopsSpanned, double MergeMs, int LightCount,
                                     double PeakErrorDeg, double PeakIrradianceRatio, double SingleFrameRatio, int ClippedLights);

/// <summary>
/// The foundation's end-to-end job: studio frames of the rig under a real HDRI, the sphere of
/// frame 0 unwrapped with its true pose into the world map, and a virtual object lit by the map
/// of a short exposure bracket (diffuse through SH9, mirror through the map, and both, with the
/// soft shadows of the lights extracted from it differentially composited onto the table) over
/// frame 0.
/// </summary>
internal static class FirstLitFrame
{
    /// <summary>The material modes rendered, with the file stem of each.</summary>
    public static readonly (string Name, MaterialMode Mode)[] Modes =
    [
        ("lit_diffuse", MaterialMode.Diffuse), ("lit_mirror", MaterialMode.Mirror), ("lit_combined", MaterialMode.Combined),
    ];

    /// <summary>
    /// Runs the job into <paramref name="outDir"/>: frames/ (the studio sequence with its truth),
    /// env.exr, confidence.exr and one PNG per entry of <see cref="Modes"/>.
    /// </summary>
    public static FirstLitFrameResult Run(FirstLitFrameSettings s, string outDir,
                                          IProgress<(double Fraction, string Stage)> progress, CancellationToken token)
    {
        Directory.CreateDirectory(outDir);
        string framesDir = Path.Combine(outDir, "frames");

        // 1. The studio: a pinhole camera (the renderer below is pinhole too) orbiting the rig.
        var cameraDesc = CameraDescription.FromFov(s.Width, s.Height, 60);
        using var camera = CameraModel.Create(cameraDesc);
        var studioOptions = new StudioOptions { HdriPath = s.Hdri };
        if (s.Ideal)
            studioOptions = studioOptions.Ideal() with { Rig = StudioOptions.IdealRig() };
        using var studio = Studio.Create(studioOptions, camera);
        int jpegQuality = s.JpegQuality ?? (s.Ideal ? 0 : new SequenceOptions().JpegQuality);
        var sequence = new SequenceOptions { FrameCount = s.Frames, Seed = s.Seed, JpegQuality = jpegQuality };
        var watch = Stopwatch.StartNew();
        studio.WriteSequence(sequence, framesDir, new StageProgress(progress, 0.0, 0.8, "studio"), token);
        double studioMs = watch.Elapsed.TotalMilliseconds / s.Frames;

        // 2. Frame 0, its exposure and its true pose, as a user's files would give them.
        // (frames.json and truth/poses.json read natively, by the folder source.)
        FrameInfo first;
        NativeImage frame;
        using (var source = FrameSource.Open(framesDir, new SourceOptions { Threaded = false }))
            frame = source.Read(out first) ?? throw new InvalidOperationException($"{framesDir}: no frames");
        using var _frame = frame;
        var pose = first.TruthPose ?? throw new InvalidOperationException($"{framesDir}: no truth/poses.json entry for frame 0");
        var rig = Rig.Load(Path.Combine(framesDir, "rig.json"));

        // 3. The exact unwrap into the world map, scored against the studio's truth.
        progress.Report((0.8, "unwrap"));
        watch.Restart();
        var unwrapOptions = new UnwrapOptions
        {
            EnvHeight = s.EnvHeight, ExposureS = first.ExposureS, Gain = first.Gain, Response = studioOptions.Response,
        };
        var (env, confidence) = Unwrap.Run(frame, camera, rig, pose, unwrapOptions);
        double unwrapMs = watch.Elapsed.TotalMilliseconds;
        using var _env = env;
        using var _confidence = confidence;
        string envPath = Path.Combine(outDir, "env.exr"), confidencePath = Path.Combine(outDir, "confidence.exr");
        env.Save(envPath);
        confidence.Save(confidencePath);
        using var truth = studio.TruthEnvironment(s.EnvHeight);
        var (covered, median, p95) = RelativeError(env.ReadFloats(), truth.ReadFloats(), confidence.ReadFloats());

        // 4. What lights the object: one 8-bit frame clips the sun (its lights would be lower
        // bounds, too faint to be found), so a short bracket, each frame 4 stops below the last,
        // merged in the map's direction space (each frame at its own pose: the camera moves on).
        NativeImage lightingEnv = env, lightingConfidence = confidence;
        BracketResult? bracket = null;
        if (s.BracketFrames >= 2)
        {
            progress.Report((0.82, "bracket"));
            string bracketDir = Path.Combine(outDir, "bracket");
            var exposures = Enumerable.Range(0, s.BracketFrames).Select(i => first.ExposureS / Math.Pow(16, i)).ToList();
            studio.WriteSequence(new SequenceOptions { FrameCount = s.BracketFrames, ExposuresS = exposures, OrbitSweepDeg = 2 * s.BracketFrames, Seed = s.Seed + 1,
                                                       JpegQuality = jpegQuality },
                                 bracketDir, null, token);
            var bracketPoses = EnvironmentMaps.LoadPoses(Path.Combine(bracketDir, "truth", "poses.json")).Select(p => p.Pose).ToList();
            string hdrPath = Path.Combine(outDir, "env_hdr.exr"), hdrConfidencePath = Path.Combine(outDir, "confidence_hdr.exr");
            watch.Restart();
            var merge = Hdr.MergeDirections(bracketDir, camera, rig, bracketPoses, hdrPath, hdrConfidencePath, envHeight: s.EnvHeight);
            double mergeMs = watch.Elapsed.TotalMilliseconds;
            lightingEnv = NativeImage.Load(hdrPath);
            lightingConfidence = NativeImage.Load(hdrConfidencePath);
            // Everything within 10 deg of the brightest texel (the ball's footprint blurs the sun
            // over a few texels: a fixed cone compares like with like).
            Light Peak(NativeImage map) => Light.Brightest(map.ReadFloats(), map.Width, map.Height, 0.27, 0, 10);
            // The merged map's unsure texels take no part (native kDominantLightMinConfidence): a
            // rim texel one short exposure saw grazing (confidence ~0.02) reads its near-black
            // code brighter than a sun JPEG smeared (at 320x180, 155 deg from the sun).
            const double MinConfidence = 0.05;
            var (mergedDirection, mergedRgb, _) = EnvironmentMaps.DominantLight(lightingEnv, lightingConfidence, MinConfidence,
                                                                               Math.Max(10, 180.0 / lightingEnv.Height), 0);
            Light merged = new(mergedDirection, mergedRgb, 0.27), expected = Peak(truth), single = Peak(env);
            bracket = new BracketResult(hdrPath, s.BracketFrames, 4.0 * (s.BracketFrames - 1), mergeMs,
                                        Lighting.ExtractLights(lightingEnv).Lights.Count, AngleDeg(merged.Direction, expected.Direction),
                                        Luma(merged.Rgb) / Luma(expected.Rgb), Luma(single.Rgb) / Luma(expected.Rgb),
                                        merge.ClippedLightCount);
        }
        using var _lightingEnv = lightingEnv == env ? null : lightingEnv;
        using var _lightingConfidence = lightingConfidence == confidence ? null : lightingConfidence;

        // 5. A virtual sphere on the table, lit by that map and filmed like frame 0.
        progress.Report((0.85, "render"));
        float[] sh9 = SphericalHarmonics.ProjectFloat(lightingEnv, lightingConfidence);
        // The lights that cast the shadows (PCSS, the renderer's default), from the same map.
        var lights = Lighting.ExtractLights(lightingEnv).Lights;
        using var gl = new GlContext(s.Width, s.Height);
        using var renderer = new IblRenderer(gl, s.Width, s.Height);
        renderer.SetBackground(frame.ReadBytes(), frame.Width, frame.Height);
        renderer.SetEnvironment(lightingEnv.ReadFloats(), lightingEnv.Width, lightingEnv.Height);
        renderer.SetIrradianceSH(sh9);
        renderer.SetLights(lights);
        renderer.SetCamera(cameraDesc.Fx, cameraDesc.Fy, cameraDesc.Cx, cameraDesc.Cy, s.Width, s.Height, 0.01, 100);
        renderer.SetPose(pose.Rotation, pose.Translation);
        renderer.Film = FilmOf(studioOptions.Response, first.ExposureS * first.Gain);
        const float objectRadius = 0.035f;
        var mesh = Mesh.Sphere(objectRadius);
        // Resting on the table on the far side of the tag from the chrome ball.
        var place = Matrix4x4.CreateTranslation(-(float)rig.SphereCenterM.X, 0.02f, objectRadius);
        var paths = new Dictionary<string, string>();
        watch.Restart();
        foreach (var (name, mode) in Modes)
        {
            token.ThrowIfCancellationRequested();
            renderer.ClearObjects();
            renderer.AddObject(mesh, place, new Material { Mode = mode, Albedo = new Vector3(0.8f), Reflectance = new Vector3(0.9f) });
            byte[] rgb = renderer.RenderRgb();
            using var image = NativeImage.Create(s.Width, s.Height, 3, PixelType.U8);
            image.WriteBytes(rgb);
            string path = Path.Combine(outDir, name + ".png");
            image.Save(path);
            paths[name] = path;
        }
        double renderMs = watch.Elapsed.TotalMilliseconds / Modes.Length;
        progress.Report((1.0, "done"));
        return new FirstLitFrameResult(framesDir, envPath, confidencePath, paths, studioMs, unwrapMs, renderMs,
                                       covered, median, p95, gl.Renderer, lights.Count, bracket);
    }

    /// <summary>
    /// Relative luminance error |L - L_true| / L_true over the texels the sphere shows
    /// (confidence &gt; 0): their count, median and 95th percentile.
    /// </summary>
    public static (int Count, double Median, double P95) RelativeError(float[] env, float[] truth, float[] confidence)
    {
        var errors = new List<double>();
        for (int i = 0; i < confidence.Length; i++)
        {
            if (confidence[i] <= 0) continue;
            double l = Luminance(env, i), t = Luminance(truth, i);
            if (t > 0) errors.Add(Math.Abs(l - t) / t);
        }
        if (errors.Count == 0) return (0, double.NaN, double.NaN);
        errors.Sort();
        return (errors.Count, errors[errors.Count / 2], errors[Math.Min(errors.Count - 1, (int)(0.95 * errors.Count))]);
    }

    private static double Luma(Rgb c) => EnvironmentMaps.Luminance(c);

    private static double AngleDeg(Vec3 a, Vec3 b) => Math.Acos(Math.Clamp(a.Normalized().Dot(b.Normalized()), -1, 1)) * 180 / Math.PI;

    /// <summary>The renderer's film for a camera of this response at this exposure x gain.</summary>
    public static Film FilmOf(Response response, double exposureTimesGain) => response.Kind switch
    {
        ResponseKind.Linear => Film.Linear((float)exposureTimesGain),
        ResponseKind.Gamma => Film.PowerLaw((float)exposureTimesGain, (float)response.GammaValue),
        _ => Film.Srgb((float)exposureTimesGain),
    };

    private static double Luminance(float[] rgb, int texel) => Luma(new Rgb(rgb[3 * texel], rgb[3 * texel + 1], rgb[3 * texel + 2]));

    /// <summary>Maps a sub-task's progress [0,1] into [from, to] of the whole job.</summary>
    private sealed class StageProgress(IProgress<(double, string)> outer, double from, double to, string stage)
        : IProgress<(double, string)>
    {
        public void Report((double, string) value) => outer.Report((from + (to - from) * value.Item1, $"{stage}: {value.Item2}"));
    }
}
