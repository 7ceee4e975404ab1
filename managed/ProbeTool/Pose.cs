using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>
/// A rigid transform T_cm from the marker frame M to the camera frame (OpenCV's: +x right,
/// +y down, +z along the optical axis): x_c = R x_m + t (<c>pt_pose</c>).
/// </summary>
/// <param name="Rotation">R, 9 numbers, row-major.</param>
/// <param name="Translation">t, 3 numbers, metres.</param>
public readonly record struct Pose(double[] Rotation, double[] Translation)
{
    /// <summary>The identity: camera frame = marker frame.</summary>
    public static Pose Identity => new([1, 0, 0, 0, 1, 0, 0, 0, 1], [0, 0, 0]);

    /// <summary>
    /// The pose of a camera at <paramref name="eye"/> (marker frame, metres) looking at
    /// <paramref name="target"/>, with image-up as close to <paramref name="up"/> as possible
    /// (<c>pt_pose_look_at</c>).
    /// </summary>
    /// <exception cref="ProbeToolArgumentException">eye = target, or up parallel to the view direction.</exception>
    public static unsafe Pose LookAt(Vec3 eye, Vec3 target, Vec3 up)
    {
        double* e = stackalloc double[3], t = stackalloc double[3], u = stackalloc double[3];
        eye.CopyTo(e);
        target.CopyTo(t);
        up.CopyTo(u);
        PtPose p;
        Status.Check(NativeMethods.pt_pose_look_at(e, t, u, &p));
        return FromNative(in p);
    }

    /// <summary>Maps a marker-frame point to the camera frame: R x + t.</summary>
    public Vec3 Transform(Vec3 x)
    {
        Validate();
        var r = Rotation;
        return new(r[0] * x.X + r[1] * x.Y + r[2] * x.Z + Translation[0],
                   r[3] * x.X + r[4] * x.Y + r[5] * x.Z + Translation[1],
                   r[6] * x.X + r[7] * x.Y + r[8] * x.Z + Translation[2]);
    }

    /// <summary>The camera's centre in the marker frame: -Rᵀ t (metres).</summary>
    public Vec3 CameraCenter
    {
        get
        {
            Validate();
            var r = Rotation;
            var t = Translation;
            return new(-(r[0] * t[0] + r[3] * t[1] + r[6] * t[2]),
                       -(r[1] * t[0] + r[4] * t[1] + r[7] * t[2]),
                       -(r[2] * t[0] + r[5] * t[1] + r[8] * t[2]));
        }
    }

    /// <summary>The inverse transform (camera to marker): Rᵀ, -Rᵀ t.</summary>
    public Pose Inverse()
    {
        Validate();
        var r = Rotation;
        var c = CameraCenter;
        return new([r[0], r[3], r[6], r[1], r[4], r[7], r[2], r[5], r[8]], [c.X, c.Y, c.Z]);
    }

    private void Validate()
    {
        if (Rotation is null || Rotation.Length != 9)
            throw new ArgumentException($"a pose's Rotation needs 9 numbers (row-major), got {Rotation?.Length ?? 0}");
        if (Translation is null || Translation.Length != 3)
            throw new ArgumentException($"a pose's Translation needs 3 numbers (metres), got {Translation?.Length ?? 0}");
    }

    internal unsafe PtPose ToNative()
    {
        Validate();
        var p = new PtPose();
        for (int i = 0; i < 9; i++)
            p.rotation[i] = Rotation[i];
        for (int i = 0; i < 3; i++)
            p.translation_m[i] = Translation[i];
        return p;
    }

    internal static unsafe Pose FromNative(in PtPose p)
    {
        var r = new double[9];
        var t = new double[3];
        fixed (PtPose* q = &p)
        {
            for (int i = 0; i < 9; i++)
                r[i] = q->rotation[i];
            for (int i = 0; i < 3; i++)
                t[i] = q->translation_m[i];
        }
        return new Pose(r, t);
    }

    /// <summary>Equal when every element of R and t is equal.</summary>
    public bool Equals(Pose other) =>
        (Rotation ?? []).AsSpan().SequenceEqual(other.Rotation ?? []) &&
        (Translation ?? []).AsSpan().SequenceEqual(other.Translation ?? []);

    /// <inheritdoc/>
    public override int GetHashCode()
    {
        var h = new HashCode();
        foreach (double v in Rotation ?? [])
            h.Add(v);
        foreach (double v in Translation ?? [])
            h.Add(v);
        return h.ToHashCode();
    }

    /// <inheritdoc/>
    public override string ToString() =>
        $"Pose R=[{string.Join(", ", Rotation ?? [])}] t=[{string.Join(", ", Translation ?? [])}] m";
}
