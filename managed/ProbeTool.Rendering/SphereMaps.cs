using System.Numerics;

namespace ProbeTool.Rendering;

/// <summary>
/// The paper's view-space sphere maps (Supan and Stuppacher, section 4), made natively from a world map
/// (<c>pt_camera_sphere_maps</c>) so that both shading paths can be compared on the same light: the image of a
/// mirror ball seen orthographically along the camera's +z (OpenCV axes, row 0 = top), and its diffuse counterpart.
/// </summary>
public static class SphereMaps
{
    /// <summary>
    /// Builds (mirror radiance, irradiance / pi) sphere maps of <paramref name="size"/> x <paramref name="size"/>
    /// texels for a camera of rotation R (marker to camera, row-major). Texel (x, y) holds the ball's unit normal
    /// m = (x, y, -sqrt(1 - x^2 - y^2)) in camera coordinates; the mirror map stores the radiance along
    /// r = 2 (m.e) m - e with e = (0, 0, -1), the diffuse map E(m) / pi from <paramref name="irradiance"/> (an E(n)
    /// map: <see cref="ProbeSnapshot.Irradiance"/> or <see cref="SphericalHarmonics.IrradianceMap"/>).
    /// Texels outside the disk hold the rim's values (clamped normal).
    /// </summary>
    public static (float[] Mirror, float[] Diffuse) FromWorld(EquirectMap environment, EquirectMap irradiance,
                                                            double[] rotationRowMajor9, int size = 128)
    {
        using var env = Upload(environment);
        using var irr = Upload(irradiance);
        var (mirror, diffuse) = NativeImage.CameraSphereMaps(env, irr, new Pose(rotationRowMajor9, [0, 0, 1]), size);
        using (mirror)
        using (diffuse)
            return (mirror.ReadFloats(), diffuse.ReadFloats());
    }

    private static NativeImage Upload(EquirectMap map)
    {
        var image = NativeImage.Create(map.Width, map.Height, 3, PixelType.F32);
        image.WriteFloats(map.Rgb.Span);
        return image;
    }

    /// <summary>E(n) from radiance SH9 (the renderer's convention), clamped at 0: the native evaluation.</summary>
    public static Vector3 Irradiance(float[] sh, Vector3 n)
    {
        var e = EnvironmentMaps.Irradiance(sh.Select(v => (double)v).ToArray(), new Vec3(n.X, n.Y, n.Z));
        return new Vector3((float)e.R, (float)e.G, (float)e.B);
    }
}
