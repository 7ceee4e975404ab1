using System.Numerics;

namespace ProbeTool.Rendering;

/// <summary>
/// Two spheres give a light a position (<see cref="LightModel.Point"/>): what both renderers (<see cref="IblRenderer"/>
/// and ProbeTool.Raylib's material) need of it to cast its shadow from there and to let its irradiance fall off as 1/r^2.
/// </summary>
public static class PointLights
{
    /// <summary>
    /// The light's position when it is a point light outside the casters' bounding sphere (centre, radius); null for a
    /// directional light, or one among the casters (its shadow map could not look at them).
    /// </summary>
    public static Vector3? Position(Light light, Vector3 castersCentre, float castersRadius)
    {
        if (light.Model != LightModel.Point || light.PositionM is not { } p) return null;
        var v = new Vector3((float)p.X, (float)p.Y, (float)p.Z);
        return Vector3.Distance(v, castersCentre) > 1.05f * castersRadius ? v : null;
    }

    /// <summary>
    /// The squared distance at which the point light at <paramref name="position"/> gives its <see cref="Light.Rgb"/>:
    /// from its <see cref="Light.ReferenceM"/> (where the probe measured it, the first ball's centre), else from the
    /// casters' centre. The shaders scale its irradiance by this over the squared distance to the shaded point.
    /// </summary>
    public static float ReferenceDistanceSquared(Light light, Vector3 position, Vector3 castersCentre)
    {
        Vector3 reference = light.ReferenceM is { } r ? new Vector3((float)r.X, (float)r.Y, (float)r.Z) : castersCentre;
        return MathF.Max(Vector3.DistanceSquared(position, reference), 1e-6f);
    }
}
