namespace ProbeTool;

/// <summary>A 3-vector of doubles (a point in metres or a direction, in the frame the member's doc names).</summary>
public readonly record struct Vec3(double X, double Y, double Z)
{
    /// <summary>(0, 0, 0).</summary>
    public static Vec3 Zero => default;

    /// <summary>Euclidean length.</summary>
    public double Length => Math.Sqrt(X * X + Y * Y + Z * Z);

    /// <summary>This vector scaled to length 1.</summary>
    public Vec3 Normalized() { double l = Length; return new(X / l, Y / l, Z / l); }

    /// <summary>Dot product.</summary>
    public double Dot(Vec3 o) => X * o.X + Y * o.Y + Z * o.Z;

    /// <summary>Cross product.</summary>
    public Vec3 Cross(Vec3 o) => new(Y * o.Z - Z * o.Y, Z * o.X - X * o.Z, X * o.Y - Y * o.X);

    /// <summary>Component-wise sum.</summary>
    public static Vec3 operator +(Vec3 a, Vec3 b) => new(a.X + b.X, a.Y + b.Y, a.Z + b.Z);

    /// <summary>Component-wise difference.</summary>
    public static Vec3 operator -(Vec3 a, Vec3 b) => new(a.X - b.X, a.Y - b.Y, a.Z - b.Z);

    /// <summary>Scaling.</summary>
    public static Vec3 operator *(double s, Vec3 a) => new(s * a.X, s * a.Y, s * a.Z);

    /// <summary>The components as a new array [X, Y, Z].</summary>
    public double[] ToArray() => [X, Y, Z];

    /// <summary>From the first three elements of <paramref name="v"/>.</summary>
    public static Vec3 From(ReadOnlySpan<double> v) =>
        v.Length >= 3 ? new(v[0], v[1], v[2]) : throw new ArgumentException($"needs 3 numbers, got {v.Length}", nameof(v));

    internal unsafe void CopyTo(double* p) { p[0] = X; p[1] = Y; p[2] = Z; }
    internal static unsafe Vec3 From(double* p) => new(p[0], p[1], p[2]);
}

/// <summary>A linear RGB triple (reflectance, albedo, irradiance or radiance: see the member's doc for the unit).</summary>
public readonly record struct Rgb(double R, double G, double B)
{
    /// <summary>The same value in all three channels.</summary>
    public static Rgb Gray(double v) => new(v, v, v);

    /// <summary>The channels as a new array [R, G, B].</summary>
    public double[] ToArray() => [R, G, B];

    internal unsafe void CopyTo(double* p) { p[0] = R; p[1] = G; p[2] = B; }
    internal static unsafe Rgb From(double* p) => new(p[0], p[1], p[2]);
}
