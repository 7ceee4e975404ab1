using System.Numerics;
using Raylib_cs;

namespace ProbeTool.Raylib;

/// <summary>
/// A camera for raylib in the marker frame M: projection and view as raylib matrices (column-vector maths, the
/// layout of Raymath). Build it from the real camera (<see cref="FromPinhole"/>: the objects then line up with
/// the filmed frame) or from a raylib <see cref="Camera3D"/>.
/// </summary>
/// <param name="Projection">Camera (GL axes: x right, y up, looking down -z) to clip.</param>
/// <param name="View">M to camera.</param>
public readonly record struct ProbeView(Matrix4x4 Projection, Matrix4x4 View)
{
    /// <summary>
    /// The real camera: OpenCV pinhole intrinsics (u = fx x/z + cx, pixel centres at integers, v down) of a
    /// width x height image and its pose T_cm (x_c = R x_m + t), so that M's points land on the pixels the
    /// camera filmed them at.
    /// </summary>
    public static ProbeView FromPinhole(double fx, double fy, double cx, double cy, int width, int height, Pose pose,
                                        double near = 0.01, double far = 20)
    {
        if (!(fx > 0) || !(fy > 0)) throw new ArgumentOutOfRangeException(nameof(fx), "focal lengths must be > 0");
        if (!(near > 0) || !(far > near)) throw new ArgumentOutOfRangeException(nameof(near), "need 0 < near < far");
        ArgumentOutOfRangeException.ThrowIfLessThan(width, 1);
        ArgumentOutOfRangeException.ThrowIfLessThan(height, 1);
        // GL camera axes are OpenCV's with y and z flipped; the projection then maps the OpenCV pixel (u, v) to
        // NDC x = 2 (u + 0.5) / W - 1, y = 1 - 2 (v + 0.5) / H (image row 0 at the top).
        double[] r = pose.Rotation, t = pose.Translation;
        var view = new Matrix4x4(
            (float)r[0], (float)r[1], (float)r[2], (float)t[0],
            (float)-r[3], (float)-r[4], (float)-r[5], (float)-t[1],
            (float)-r[6], (float)-r[7], (float)-r[8], (float)-t[2],
            0, 0, 0, 1);
        double w = width, h = height;
        var projection = new Matrix4x4(
            (float)(2 * fx / w), 0, (float)(1 - 2 * (cx + 0.5) / w), 0,
            0, (float)(2 * fy / h), (float)-(1 - 2 * (cy + 0.5) / h), 0,
            0, 0, (float)(-(far + near) / (far - near)), (float)(-2 * far * near / (far - near)),
            0, 0, -1, 0);
        return new ProbeView(projection, view);
    }

    /// <summary>A raylib camera (perspective) seen at <paramref name="aspect"/> = width / height.</summary>
    public static ProbeView FromCamera3D(Camera3D camera, float aspect, float near = 0.01f, float far = 100f) =>
        new(Raymath.MatrixPerspective(camera.FovY * MathF.PI / 180, aspect, near, far),
            Raymath.MatrixLookAt(camera.Position, camera.Target, camera.Up));

    /// <summary>The camera centre in M.</summary>
    public Vector3 PositionM
    {
        get
        {
            Matrix4x4.Invert(View, out var inverse);
            return new Vector3(inverse.M14, inverse.M24, inverse.M34); // column-vector maths: translation in column 4
        }
    }
}
