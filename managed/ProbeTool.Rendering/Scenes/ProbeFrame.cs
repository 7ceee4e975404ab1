using System.Text.Json;

namespace ProbeTool.Rendering.Scenes;

/// <summary>Where a <see cref="ProbeFrame"/>'s lighting comes from.</summary>
public enum ProbeSource
{
    /// <summary>Unwrap the mirror ball of the frame itself (the paper's single-frame LDR probe).</summary>
    Unwrap,
    /// <summary>The studio's truth environment and dominant light (what a finished HDR probe delivers).</summary>
    Truth,
}

/// <summary>
/// One camera frame with everything needed to put virtual objects into it: the filmed image, the
/// camera (pinhole part of the model), its pose T_cm, its film, and the light probe's state
/// (environment map in M, SH9 of radiance, lights, and the map's confidence when it was unwrapped).
/// </summary>
public sealed record ProbeFrame(
    byte[] Background, int Width, int Height,
    double Fx, double Fy, double Cx, double Cy,
    Pose Pose, Film Film,
    float[] Environment, int EnvWidth, int EnvHeight, float[] Sh9,
    IReadOnlyList<Light> Lights, float TableHalfExtentM, float[]? Confidence = null)
{
    /// <summary>Angular radius given to lights found by the brightest-texel search, degrees.</summary>
    public const double DefaultLightRadiusDeg = 1.0;

    /// <summary>The studio's HDRI when none is given (Debian's blender-data, CC0): a high sun, so shadows show.</summary>
    public const string DefaultHdri = "/usr/share/blender/datafiles/studiolights/world/city.exr";

    /// <summary>Sets background, camera, pose, film, environment, SH and lights of <paramref name="r"/>.</summary>
    public void ApplyTo(IblRenderer r)
    {
        r.SetCamera(Fx, Fy, Cx, Cy, Width, Height, 0.01, 20);
        r.SetPose(Pose.Rotation, Pose.Translation);
        r.SetBackground(Background, Width, Height);
        r.SetEnvironment(Environment, EnvWidth, EnvHeight);
        r.SetIrradianceSH(Sh9);
        r.SetLights(Lights);
        r.Film = Film;
        r.Ground = new GroundPlane(TableHalfExtentM);
    }

    /// <summary>The renderer's film for a camera response, exposure time and gain.</summary>
    public static Film FilmOf(Response response, double exposureS, double gain) => response.Kind switch
    {
        ResponseKind.Linear => Film.Linear((float)(exposureS * gain)),
        ResponseKind.Gamma => Film.PowerLaw((float)(exposureS * gain), (float)response.GammaValue),
        _ => Film.Srgb((float)(exposureS * gain)),
    };

    /// <summary>
    /// Renders a frame in the synthetic studio (camera on its orbit at <paramref name="azimuthDeg"/>) and
    /// builds its probe. The exposure is the studio's choice: a white sheet on the table at about 0.5 linear.
    /// </summary>
    public static ProbeFrame FromStudio(string? hdriPath = null, int width = 1280, int height = 720, double hfovDeg = 60,
                                        double azimuthDeg = -100, ProbeSource source = ProbeSource.Unwrap, int envHeight = 128)
    {
        var options = new StudioOptions { HdriPath = hdriPath ?? DefaultHdri };
        using var camera = CameraModel.Create(CameraDescription.FromFov(width, height, hfovDeg));
        using var studio = Studio.Create(options, camera);
        var seq = new SequenceOptions();
        double a = azimuthDeg * Math.PI / 180;
        var rig = options.Rig;
        var mid = new Vec3(rig.SphereCenterM.X / 2, rig.SphereCenterM.Y / 2, 0);
        var eye = mid + new Vec3(seq.OrbitRadiusM * Math.Cos(a), seq.OrbitRadiusM * Math.Sin(a), seq.OrbitHeightM);
        var pose = Pose.LookAt(eye, mid, new Vec3(0, 0, 1));

        using var truth = studio.TruthEnvironment(envHeight);
        float[] truthEnv = truth.ReadFloats();
        float[] truthSh = SphericalHarmonics.ProjectFloat(truth);
        // The studio's suggestion: a white sheet on the table reads 0.5 linear, E(up) = pi * 0.282095 * L00.
        double tableE = Math.PI * 0.282095 * Luma(truthSh, 0) + 2 * Math.PI / 3 * 0.488603 * Luma(truthSh, 2)
                      + Math.PI / 4 * 0.315392 * 2 * Luma(truthSh, 6);
        double exposure = 0.5 / (0.85 * Math.Max(tableE, 1e-9) / Math.PI * options.Gain);
        using var frame = studio.Render(pose, exposure, seq.Seed);
        byte[] rgb = frame.ReadBytes();
        var film = FilmOf(options.Response, exposure, options.Gain);

        var desc = camera.Describe();
        if (source == ProbeSource.Truth)
        {
            var light = Light.From(studio.DominantLight(), DefaultLightRadiusDeg);
            return new ProbeFrame(rgb, width, height, desc.Fx, desc.Fy, desc.Cx, desc.Cy, pose, film,
                truthEnv, 2 * envHeight, envHeight, truthSh, [light], (float)options.TableHalfExtentM);
        }
        var unwrapOptions = new UnwrapOptions { EnvHeight = envHeight, ExposureS = exposure, Gain = options.Gain, Response = options.Response };
        return FromUnwrap(rgb, frame, camera, rig, pose, film, unwrapOptions, (float)options.TableHalfExtentM);
    }

    /// <summary>
    /// Loads frame <paramref name="index"/> of a folder of frames (frames.json, camera.cameramodel, rig.json and
    /// truth/poses.json, as <c>probetool simulate</c> writes) and unwraps its probe.
    /// </summary>
    /// <exception cref="InvalidDataException">A file is missing or malformed; the message names it and the field.</exception>
    public static ProbeFrame FromFolder(string dir, int index = 0, int envHeight = 128, float tableHalfExtentM = 0.6f)
    {
        string framesPath = Path.Combine(dir, "frames.json"), posesPath = Path.Combine(dir, "truth", "poses.json");
        using var framesDoc = ParseJson(framesPath);
        var frames = Field(framesDoc.RootElement, "frames", framesPath);
        if (index < 0 || index >= frames.GetArrayLength())
            throw new InvalidDataException($"{framesPath}: frames: index {index} out of range 0..{frames.GetArrayLength() - 1}");
        var entry = frames[index];
        string file = Field(entry, "file", framesPath).GetString() ?? throw new InvalidDataException($"{framesPath}: frames[{index}].file: not a string");
        // What frames.json leaves out comes from the frame's EXIF (docs/formats.md#framesjson).
        PhotoMetadata? exif = null;
        PhotoMetadata Exif() => exif ??= Photo.ReadInfo(Path.Combine(dir, file)).Metadata;
        double exposure = entry.TryGetProperty("exposure_s", out var t) ? t.GetDouble()
            : Exif().ExposureS ?? throw new InvalidDataException($"{framesPath}: frames[{index}].exposure_s: missing, and {file} has no EXIF ExposureTime");
        double gain = entry.TryGetProperty("gain", out var g) ? g.GetDouble() : Exif().Gain ?? 1;
        var response = Response.Srgb;
        if (framesDoc.RootElement.TryGetProperty("response", out var resp))
        {
            string kind = Field(resp, "kind", framesPath).GetString() ?? "srgb";
            response = kind switch
            {
                "linear" => Response.Linear,
                "gamma" => Response.Gamma(resp.TryGetProperty("gamma", out var ge) ? ge.GetDouble() : 2.2),
                "srgb" => Response.Srgb,
                _ => throw new InvalidDataException($"{framesPath}: response.kind: unknown '{kind}'"),
            };
        }
        using var posesDoc = ParseJson(posesPath);
        Pose? pose = null;
        foreach (var p in Field(posesDoc.RootElement, "poses", posesPath).EnumerateArray())
            if (p.TryGetProperty("file", out var f) && f.GetString() == file)
                pose = new Pose(Field(p, "R_cm", posesPath).EnumerateArray().Select(x => x.GetDouble()).ToArray(),
                                Field(p, "t_cm_m", posesPath).EnumerateArray().Select(x => x.GetDouble()).ToArray());
        if (pose is null) throw new InvalidDataException($"{posesPath}: poses: no entry for \"{file}\"");

        using var camera = CameraModel.Load(Path.Combine(dir, "camera.cameramodel"));
        var rig = Rig.Load(Path.Combine(dir, "rig.json"));
        using var frame = NativeImage.Load(Path.Combine(dir, file));
        if (frame.Channels != 3 || frame.PixelType != PixelType.U8) throw new InvalidDataException($"{Path.Combine(dir, file)}: need 8-bit RGB");
        var film = FilmOf(response, exposure, gain);
        var unwrapOptions = new UnwrapOptions { EnvHeight = envHeight, ExposureS = exposure, Gain = gain, Response = response };
        return FromUnwrap(frame.ReadBytes(), frame, camera, rig, pose.Value, film, unwrapOptions, tableHalfExtentM);
    }

    private static ProbeFrame FromUnwrap(byte[] rgb, NativeImage frame, CameraModel camera, Rig rig, Pose pose, Film film,
                                         UnwrapOptions options, float tableHalfExtentM)
    {
        var (env, conf) = Unwrap.Run(frame, camera, rig, pose, options);
        using (env)
        using (conf)
        {
            float[] sh = SphericalHarmonics.ProjectFloat(env, conf);
            float[] map = FillBlind(env.ReadFloats(), conf.ReadFloats(), env.Width, env.Height, sh);
            var light = Light.Brightest(map, env.Width, env.Height, DefaultLightRadiusDeg);
            var d = camera.Describe();
            return new ProbeFrame(rgb, frame.Width, frame.Height, d.Fx, d.Fy, d.Cx, d.Cy, pose, film,
                map, env.Width, env.Height, sh, [light], tableHalfExtentM, conf.ReadFloats());
        }
    }

    /// <summary>Texels the ball could not see (confidence 0) get the SH reconstruction instead of black,
    /// blended by confidence elsewhere, so mirrors do not reflect a black hole behind the ball.</summary>
    public static float[] FillBlind(float[] env, float[] confidence, int width, int height, float[] sh)
    {
        var outMap = (float[])env.Clone();
        for (int v = 0; v < height; v++)
            for (int u = 0; u < width; u++)
            {
                int i = v * width + u;
                float c = Math.Clamp(confidence[i], 0, 1);
                if (c >= 1) continue;
                double t = Math.PI * (v + 0.5) / height, p = 2 * Math.PI * (u + 0.5) / width;
                var d = new System.Numerics.Vector3((float)(Math.Sin(t) * Math.Cos(p)), (float)(Math.Sin(t) * Math.Sin(p)), (float)Math.Cos(t));
                float[] y =
                [
                    0.282095f, 0.488603f * d.Y, 0.488603f * d.Z, 0.488603f * d.X,
                    1.092548f * d.X * d.Y, 1.092548f * d.Y * d.Z, 0.315392f * (3 * d.Z * d.Z - 1),
                    1.092548f * d.X * d.Z, 0.546274f * (d.X * d.X - d.Y * d.Y),
                ];
                for (int ch = 0; ch < 3; ch++)
                {
                    float s = 0;
                    for (int k = 0; k < 9; k++) s += y[k] * sh[3 * k + ch];
                    outMap[3 * i + ch] = c * env[3 * i + ch] + (1 - c) * Math.Max(s, 0);
                }
            }
        return outMap;
    }

    private static double Luma(float[] sh, int k) => 0.2126 * sh[3 * k] + 0.7152 * sh[3 * k + 1] + 0.0722 * sh[3 * k + 2];

    private static JsonDocument ParseJson(string path)
    {
        if (!File.Exists(path)) throw new InvalidDataException($"{path}: file not found");
        try { return JsonDocument.Parse(File.ReadAllText(path)); }
        catch (JsonException e) { throw new InvalidDataException($"{path}: not valid JSON: {e.Message}"); }
    }

    private static JsonElement Field(JsonElement e, string name, string path) =>
        e.ValueKind == JsonValueKind.Object && e.TryGetProperty(name, out var v) ? v : throw new InvalidDataException($"{path}: missing field '{name}'");
}
