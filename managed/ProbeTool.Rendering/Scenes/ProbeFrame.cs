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
        // The studio's suggestion: a white sheet on the table reads 0.5 linear under E(up) (native SH irradiance).
        double tableE = EnvironmentMaps.Luminance(EnvironmentMaps.Irradiance(truthSh.Select(v => (double)v).ToArray(), new Vec3(0, 0, 1)));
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
        // frames.json and truth/poses.json are read natively (the folder source), never here.
        NativeImage? image = null;
        FrameInfo info = default;
        Response response;
        try
        {
            using var source = FrameSource.Open(dir, new SourceOptions { Threaded = false });
            long count = source.FrameCount ?? 0;
            if (index < 0 || index >= count)
                throw new InvalidDataException($"{framesPath}: frames: index {index} out of range 0..{count - 1}");
            response = source.Response ?? Response.Srgb;
            for (int k = 0; k <= index; k++)
            {
                image?.Dispose();
                image = source.Read(out info);
            }
        }
        catch (ProbeToolException e) when (e is not ProbeToolInternalException)
        {
            throw new InvalidDataException(e.Message, e);
        }
        using var frame = image!;
        if (info.TruthPose is not Pose pose)
            throw new InvalidDataException($"{posesPath}: not found, or no entry for frame {index} (its pose comes from there)");
        double exposure = info.ExposureS, gain = info.Gain;

        using var camera = CameraModel.Load(Path.Combine(dir, "camera.cameramodel"));
        var rig = Rig.Load(Path.Combine(dir, "rig.json"));
        var film = FilmOf(response, exposure, gain);
        var unwrapOptions = new UnwrapOptions { EnvHeight = envHeight, ExposureS = exposure, Gain = gain, Response = response };
        return FromUnwrap(frame.ReadBytes(), frame, camera, rig, pose, film, unwrapOptions, tableHalfExtentM);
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
        // The SH's radiance at every texel, evaluated natively.
        double[] fill = EnvironmentMaps.EvaluateSh(sh.Select(v => (double)v).ToArray(), 2, ShQuantity.Radiance,
                                                   EnvironmentMaps.Directions(width, height));
        for (int i = 0; i < width * height; i++)
        {
            float c = Math.Clamp(confidence[i], 0, 1);
            if (c >= 1) continue;
            for (int ch = 0; ch < 3; ch++)
                outMap[3 * i + ch] = c * env[3 * i + ch] + (1 - c) * (float)Math.Max(fill[3 * i + ch], 0);
        }
        return outMap;
    }
}
