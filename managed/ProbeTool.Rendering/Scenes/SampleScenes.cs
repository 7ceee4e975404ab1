using System.Numerics;

namespace ProbeTool.Rendering.Scenes;

/// <summary>How a sample scene is lit, after the paper's figures 12 to 14.</summary>
public enum SceneMode
{
    /// <summary>Figure 12: diffuse only (SH irradiance), decals as albedo.</summary>
    Diffuse,
    /// <summary>Figure 13: reflective only (mirror lookups), printed decals stay diffuse.</summary>
    Reflective,
    /// <summary>Figure 14: diffuse plus reflective.</summary>
    Combined,
}

/// <summary>One object of a scene: mesh, placement in the marker frame (row-vector convention), material.</summary>
public sealed record SceneObject(string Name, Mesh Mesh, Matrix4x4 ModelToMarker, Material Material);

/// <summary>
/// The paper's sample scenes: the teapot (mirror), the can (mirror with a printed label) and the globe
/// (diffuse, reflective and a decal), placed on the table behind-left of the tag (the studio's ball
/// stands at +x). Models and decals come from samples/models and samples/textures when found, else
/// they are generated in memory (the same generators wrote those files; the teapot's patches are embedded).
/// </summary>
public static class SampleScenes
{
    /// <summary>The scene names.</summary>
    public static readonly IReadOnlyList<string> Names = ["teapot", "can", "globe"];

    /// <summary>Where the objects stand in M: left of and behind the tag, clear of the ball at +x.</summary>
    public static readonly Vector3 Anchor = new(-0.09f, 0.10f, 0f);

    /// <summary>
    /// Finds the repository's samples/ folder from <paramref name="start"/> (default: the app's base directory)
    /// upwards, or null.
    /// </summary>
    public static string? FindSamplesDir(string? start = null)
    {
        for (var dir = new DirectoryInfo(start ?? AppContext.BaseDirectory); dir is not null; dir = dir.Parent)
        {
            string candidate = Path.Combine(dir.FullName, "samples");
            if (File.Exists(Path.Combine(candidate, "models", "teapot.bpt"))) return candidate;
        }
        return null;
    }

    /// <summary>Builds scene <paramref name="name"/> in <paramref name="mode"/>.</summary>
    /// <exception cref="ArgumentException">Unknown name.</exception>
    public static IReadOnlyList<SceneObject> Build(string name, SceneMode mode, string? samplesDir = null)
    {
        samplesDir ??= FindSamplesDir();
        Matrix4x4 at = Matrix4x4.CreateTranslation(Anchor);
        switch (name)
        {
            case "teapot":
            {
                var mesh = LoadMesh(samplesDir, "teapot.obj", () => Models.Teapot(BptPath(samplesDir), 0.035f));
                var material = mode switch
                {
                    SceneMode.Diffuse => Material.DiffuseOf(new(0.8f)),
                    SceneMode.Reflective => Material.MirrorOf(new(0.9f)),
                    _ => new Material { Mode = MaterialMode.Combined, Albedo = new(0.35f), Reflectance = new(0.6f) },
                };
                // Spout toward the camera's right (+x), handle left: rotate a little toward the viewer.
                return [new SceneObject("teapot", mesh, Matrix4x4.CreateRotationZ(-0.35f) * at, material)];
            }
            case "can":
            {
                var mesh = LoadMesh(samplesDir, "can.obj", () => Models.Can());
                var label = LoadDecal(samplesDir, "can_label.png", DecalTextures.CanLabel, DecalBlend.Mix);
                var material = mode switch
                {
                    SceneMode.Diffuse => new Material { Mode = MaterialMode.Diffuse, Albedo = new(0.75f), Decal = label },
                    SceneMode.Reflective => new Material { Mode = MaterialMode.Mirror, Reflectance = new(0.9f), Decal = label },
                    _ => new Material { Mode = MaterialMode.Combined, Albedo = new(0.25f), Reflectance = new(0.7f), Decal = label },
                };
                return [new SceneObject("can", mesh, Matrix4x4.CreateRotationZ(-1.2f) * at, material)];
            }
            case "globe":
            {
                var mesh = LoadMesh(samplesDir, "globe.obj", () => Models.Globe());
                var map = LoadDecal(samplesDir, "globe_grid.png", DecalTextures.GlobeGrid, DecalBlend.Multiply);
                var material = mode switch
                {
                    SceneMode.Diffuse => new Material { Mode = MaterialMode.Diffuse, Albedo = new(0.9f), Decal = map },
                    SceneMode.Reflective => new Material { Mode = MaterialMode.Mirror, Reflectance = new(0.85f) },
                    _ => new Material { Mode = MaterialMode.Combined, Albedo = new(0.8f), Reflectance = new(0.25f), Decal = map },
                };
                return [new SceneObject("globe", mesh, Matrix4x4.CreateRotationZ(-1.9f) * at, material)];
            }
            default:
                throw new ArgumentException($"unknown scene '{name}' (known: {string.Join(", ", Names)})", nameof(name));
        }
    }

    /// <summary>Adds the scene's objects to the renderer (after clearing it).</summary>
    public static void AddTo(IblRenderer renderer, IReadOnlyList<SceneObject> scene)
    {
        renderer.ClearObjects();
        foreach (var o in scene) renderer.AddObject(o.Mesh, o.ModelToMarker, o.Material);
    }

    /// <summary>
    /// Writes the generated assets into <paramref name="samplesDir"/>: models/can.obj, models/globe.obj,
    /// models/teapot.obj (tessellated from models/teapot.bpt), textures/can_label.png (RGBA), textures/globe_grid.png.
    /// </summary>
    public static void WriteAssets(string samplesDir)
    {
        string models = Path.Combine(samplesDir, "models"), textures = Path.Combine(samplesDir, "textures");
        Directory.CreateDirectory(textures);
        Models.SaveObj(Models.Can(), Path.Combine(models, "can.obj"), "Drinks can: closed cylinder r 0.033 m, h 0.12 m, base on z = 0 (z up, metres).\nGenerated by ProbeTool.Rendering.Scenes.Models.Can; side uv wraps once, caps on the edge rows v = 0 and 1.");
        Models.SaveObj(Models.Globe(), Path.Combine(models, "globe.obj"), "Globe: UV sphere r 0.06 m resting on z = 0 (z up, metres).\nGenerated by ProbeTool.Rendering.Scenes.Models.Globe; u = longitude from +x, v = 0 south to 1 north.");
        Models.SaveObj(Models.Teapot(BptPath(samplesDir)), Path.Combine(models, "teapot.obj"), "Utah teapot (Newell 1975, public-domain patch data in teapot.bpt), 32 patches x 12 x 12 quads,\nscale 0.035 m per unit (z up, base on z = 0). Generated by ProbeTool.Rendering.Scenes.Models.Teapot.");
        SaveDecal(DecalTextures.CanLabel(), Path.Combine(textures, "can_label.png"));
        SaveDecal(DecalTextures.GlobeGrid(), Path.Combine(textures, "globe_grid.png"));
    }

    private static string? BptPath(string? samplesDir) =>
        samplesDir is null ? null : Path.Combine(samplesDir, "models", "teapot.bpt");

    private static Mesh LoadMesh(string? samplesDir, string file, Func<Mesh> generate)
    {
        string? path = samplesDir is null ? null : Path.Combine(samplesDir, "models", file);
        return path is not null && File.Exists(path) ? Mesh.LoadObj(path) : generate();
    }

    private static Decal LoadDecal(string? samplesDir, string file, Func<int, int, Decal> generate, DecalBlend blend)
    {
        string? path = samplesDir is null ? null : Path.Combine(samplesDir, "textures", file);
        if (path is null || !File.Exists(path)) return generate(blend == DecalBlend.Mix ? 512 : 1024, blend == DecalBlend.Mix ? 256 : 512);
        using var image = NativeImage.Load(path);
        if (image.PixelType != PixelType.U8 || image.Channels < 3) throw new InvalidDataException($"{path}: decal must be 8-bit RGB or RGBA");
        byte[] data = image.ReadBytes();
        int n = image.Width * image.Height, c = image.Channels;
        var rgb = new byte[3 * n];
        byte[]? alpha = c == 4 ? new byte[n] : null;
        for (int i = 0; i < n; i++)
        {
            rgb[3 * i] = data[c * i]; rgb[3 * i + 1] = data[c * i + 1]; rgb[3 * i + 2] = data[c * i + 2];
            if (alpha is not null) alpha[i] = data[c * i + 3];
        }
        return new Decal(rgb, image.Width, image.Height, IsSrgb: true, Alpha: alpha, Blend: blend);
    }

    private static void SaveDecal(Decal d, string path)
    {
        int c = d.Alpha is null ? 3 : 4, n = d.Width * d.Height;
        var data = new byte[c * n];
        for (int i = 0; i < n; i++)
        {
            data[c * i] = d.Rgb[3 * i]; data[c * i + 1] = d.Rgb[3 * i + 1]; data[c * i + 2] = d.Rgb[3 * i + 2];
            if (d.Alpha is not null) data[c * i + 3] = d.Alpha[i];
        }
        using var image = NativeImage.Create(d.Width, d.Height, c, PixelType.U8);
        image.WriteBytes(data);
        image.Save(path);
    }
}
