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
}

/// <summary>An 8-bit RGB image used as a decal; row 0 is the top row of the image.</summary>
/// <param name="Rgb">Width * Height * 3 bytes, rows top to bottom.</param>
/// <param name="Width">Width in pixels.</param>
/// <param name="Height">Height in pixels.</param>
/// <param name="IsSrgb">True if the codes are sRGB-encoded (usual for images): they are
/// linearised before multiplying the albedo. False: code/255 is used as a linear factor.</param>
public sealed record Decal(byte[] Rgb, int Width, int Height, bool IsSrgb = true)
{
    internal void Validate()
    {
        ArgumentOutOfRangeException.ThrowIfLessThan(Width, 1);
        ArgumentOutOfRangeException.ThrowIfLessThan(Height, 1);
        if (Rgb.Length != Width * Height * 3)
            throw new ArgumentException($"decal needs {Width * Height * 3} bytes, got {Rgb.Length}");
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
    /// <summary>Optional decal multiplying the albedo, mapped with the mesh's UVs.</summary>
    public Decal? Decal { get; init; }

    /// <summary>A diffuse material with the given linear albedo.</summary>
    public static Material DiffuseOf(Vector3 albedo) => new() { Mode = MaterialMode.Diffuse, Albedo = albedo };
    /// <summary>A mirror material with the given linear reflectance.</summary>
    public static Material MirrorOf(Vector3 reflectance) => new() { Mode = MaterialMode.Mirror, Reflectance = reflectance };
}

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
