using System.Numerics;

namespace ProbeTool.Rendering;

/// <summary>Which lighting terms a <see cref="Material"/> uses; the terms add up.</summary>
[Flags]
public enum MaterialMode
{
    /// <summary>Lambertian: L = albedo / pi * E(n), E from the SH irradiance.</summary>
    Diffuse = 1,
    /// <summary>Perfect mirror: L = reflectance * env(reflected view direction in M).</summary>
    Mirror = 2,
    /// <summary>Diffuse plus mirror (e.g. a varnished object).</summary>
    Combined = Diffuse | Mirror,
    /// <summary>Glossy Phong lobe of <see cref="Material.Shininess"/>: L = reflectance * env blurred to the
    /// lobe's width around the reflected direction (a mip level of the world map chosen by shininess).</summary>
    Glossy = 4,
    /// <summary>glTF metallic-roughness (GGX, split-sum): <see cref="Material.Albedo"/> is the base colour;
    /// <see cref="Material.Roughness"/> and <see cref="Material.Metallic"/> set the lobe and F0.</summary>
    Ggx = 8,
}

/// <summary>How a <see cref="Decal"/> combines with the base material.</summary>
public enum DecalBlend
{
    /// <summary>The decal's RGB multiplies the diffuse albedo.</summary>
    Multiply,
    /// <summary>Where the decal's alpha covers, a diffuse paint of the decal's colour replaces whatever the
    /// base material shows (a printed label on chrome): L = mix(base, decal / pi * E, alpha).</summary>
    Mix,
}

/// <summary>An 8-bit RGB image used as a decal; row 0 is the top row of the image.</summary>
/// <param name="Rgb">Width * Height * 3 bytes, rows top to bottom.</param>
/// <param name="Width">Width in pixels.</param>
/// <param name="Height">Height in pixels.</param>
/// <param name="IsSrgb">True if the codes are sRGB-encoded (usual for images): they are
/// linearised before multiplying the albedo. False: code/255 is used as a linear factor.</param>
/// <param name="Alpha">Optional coverage, Width * Height bytes (255 = covered); used by <see cref="DecalBlend.Mix"/>.</param>
/// <param name="Blend">How the decal combines with the base material.</param>
public sealed record Decal(byte[] Rgb, int Width, int Height, bool IsSrgb = true, byte[]? Alpha = null,
                           DecalBlend Blend = DecalBlend.Multiply)
{
    internal void Validate()
    {
        ArgumentOutOfRangeException.ThrowIfLessThan(Width, 1);
        ArgumentOutOfRangeException.ThrowIfLessThan(Height, 1);
        if (Rgb.Length != Width * Height * 3)
            throw new ArgumentException($"decal needs {Width * Height * 3} bytes, got {Rgb.Length}");
        if (Alpha is not null && Alpha.Length != Width * Height)
            throw new ArgumentException($"decal alpha needs {Width * Height} bytes, got {Alpha.Length}");
    }
}

/// <summary>
/// Surface description of a virtual object. Albedo and reflectance are linear RGB factors in [0,1].
/// </summary>
public sealed record Material
{
    /// <summary>Which terms are rendered.</summary>
    public MaterialMode Mode { get; init; } = MaterialMode.Diffuse;
    /// <summary>Diffuse albedo, linear RGB (1 = white, reflects all incident light).</summary>
    public Vector3 Albedo { get; init; } = new(0.8f);
    /// <summary>Mirror reflectance, linear RGB (1 = perfect chrome).</summary>
    public Vector3 Reflectance { get; init; } = Vector3.One;
    /// <summary>Optional decal (see <see cref="DecalBlend"/>), mapped with the mesh's UVs.</summary>
    public Decal? Decal { get; init; }
    /// <summary>Phong exponent of <see cref="MaterialMode.Glossy"/> (and of the highlight in <see cref="LightingModel.BlinnPhong"/>); &gt;= 1.</summary>
    public float Shininess { get; init; } = 64f;
    /// <summary>Perceptual roughness of <see cref="MaterialMode.Ggx"/>, [0,1] (glTF's roughnessFactor).</summary>
    public float Roughness { get; init; } = 0.5f;
    /// <summary>Metalness of <see cref="MaterialMode.Ggx"/>, [0,1] (glTF's metallicFactor).</summary>
    public float Metallic { get; init; } = 0f;

    /// <summary>A diffuse material with the given linear albedo.</summary>
    public static Material DiffuseOf(Vector3 albedo) => new() { Mode = MaterialMode.Diffuse, Albedo = albedo };
    /// <summary>A mirror material with the given linear reflectance.</summary>
    public static Material MirrorOf(Vector3 reflectance) => new() { Mode = MaterialMode.Mirror, Reflectance = reflectance };
    /// <summary>A glossy Phong material.</summary>
    public static Material GlossyOf(Vector3 reflectance, float shininess) => new() { Mode = MaterialMode.Glossy, Reflectance = reflectance, Shininess = shininess };
    /// <summary>A glTF metallic-roughness material.</summary>
    public static Material Pbr(Vector3 baseColor, float roughness, float metallic) =>
        new() { Mode = MaterialMode.Ggx, Albedo = baseColor, Roughness = roughness, Metallic = metallic };
}

/// <summary>Which lighting the objects get.</summary>
public enum LightingModel
{
    /// <summary>Image-based: SH irradiance and world-map reflections, lights only for shadows.</summary>
    ImageBased,
    /// <summary>The paper's alternative path: lookups in a view-space sphere map (see
    /// <see cref="IblRenderer.SetSphereMaps"/>), diffuse with the view-space normal, reflection with the reflected
    /// eye vector. Shadows as for <see cref="ImageBased"/>.</summary>
    SphereMap,
    /// <summary>Plain Blinn-Phong from the lights plus a constant ambient (SH band 0): the baseline of the benchmark.</summary>
    BlinnPhong,
}

/// <summary>How the lights' shadows are filtered.</summary>
public enum ShadowMethod
{
    /// <summary>No shadows.</summary>
    None,
    /// <summary>Percentage-closer filtering with a fixed kernel per light: radius = tan(angular radius) x the casters'
    /// bounding radius (the penumbra at a typical blocker distance).</summary>
    Pcf,
    /// <summary>Percentage-closer soft shadows (Fernando 2005): blocker search, then a kernel of
    /// (receiver - blocker distance) x tan(angular radius), so contact shadows are sharp and far ones soft.</summary>
    Pcss,
}

/// <summary>Shadow configuration of an <see cref="IblRenderer"/>.</summary>
/// <param name="Method">Filter.</param>
/// <param name="MaxLights">How many of the lights (the first ones) get a shadow map, 0..8.</param>
/// <param name="MapSize">Edge of each square shadow map, texels.</param>
public sealed record ShadowSettings(ShadowMethod Method = ShadowMethod.Pcss, int MaxLights = 3, int MapSize = 1024);

/// <summary>The real table: the marker's z = 0 plane, receiving the virtual objects' shadows.</summary>
/// <param name="HalfExtentM">Half the side of the square of the plane that receives shadows, metres, centred on the tag.</param>
/// <param name="Enabled">False: no ground shadows.</param>
/// <param name="SkyOcclusion">Also darken the table by the sky each object hides (the form factor of its sphere of equal volume;
/// exact for spheres, an approximation for other shapes), so objects get contact shadows from the ambient light too.</param>
public sealed record GroundPlane(float HalfExtentM = 1f, bool Enabled = true, bool SkyOcclusion = true);

/// <summary>How linear film exposure maps to output codes.</summary>
public enum FilmResponse
{
    /// <summary>code = clip(x).</summary>
    Linear,
    /// <summary>code = sRGB OETF(clip(x)).</summary>
    Srgb,
    /// <summary>code = clip(x)^(1/gamma).</summary>
    Gamma,
}

/// <summary>
/// The virtual camera's film, matched to the real camera so objects look filmed by it:
/// x = radiance * Exposure, clipped to [0,1], then the response curve; output code = 255 * curve(x).
/// </summary>
/// <param name="Exposure">Scale from scene radiance to linear film value (radiance 1/Exposure saturates).</param>
/// <param name="Response">Response curve.</param>
/// <param name="Gamma">Exponent for <see cref="FilmResponse.Gamma"/> (code = x^(1/Gamma); values &lt;= 0 act as 1); ignored otherwise.</param>
public readonly record struct Film(float Exposure = 1f, FilmResponse Response = FilmResponse.Srgb, float Gamma = 2.2f)
{
    /// <summary>Linear response with exposure k.</summary>
    public static Film Linear(float exposure) => new(exposure, FilmResponse.Linear);
    /// <summary>sRGB response with exposure k.</summary>
    public static Film Srgb(float exposure) => new(exposure, FilmResponse.Srgb);
    /// <summary>Power-law response code = x^(1/gamma) with exposure k.</summary>
    public static Film PowerLaw(float exposure, float gamma) => new(exposure, FilmResponse.Gamma, gamma);
}
