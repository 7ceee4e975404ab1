using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>
/// A camera as mrcal describes it (<c>pt_camera_desc</c>): an mrcal lens model name, its
/// intrinsics (fx, fy, cx, cy in pixels, then the distortion terms in mrcal's = OpenCV's order)
/// and the imager size. Pixel coordinates follow mrcal: (0,0) is the centre of the top-left pixel.
/// </summary>
/// <param name="LensModel">"LENSMODEL_PINHOLE", "LENSMODEL_OPENCV4", "LENSMODEL_OPENCV5", "LENSMODEL_OPENCV8", ...</param>
/// <param name="Intrinsics">fx, fy, cx, cy, then distortion (at most 64 numbers).</param>
/// <param name="Width">Imager width, pixels.</param>
/// <param name="Height">Imager height, pixels.</param>
public sealed record CameraDescription(string LensModel, IReadOnlyList<double> Intrinsics, int Width, int Height)
{
    /// <summary>Most intrinsics a description holds (PT_MAX_INTRINSICS).</summary>
    public const int MaxIntrinsics = PtCameraDesc.MaxIntrinsics;

    /// <summary>Focal length along x, pixels.</summary>
    public double Fx => Intrinsics[0];
    /// <summary>Focal length along y, pixels.</summary>
    public double Fy => Intrinsics[1];
    /// <summary>Principal point x, pixels.</summary>
    public double Cx => Intrinsics[2];
    /// <summary>Principal point y, pixels.</summary>
    public double Cy => Intrinsics[3];

    /// <summary>The distortion terms (intrinsics after fx, fy, cx, cy).</summary>
    public IReadOnlyList<double> Distortion => Intrinsics.Skip(4).ToArray();

    /// <summary>Horizontal field of view in degrees, from fx and the width (ignoring distortion;
    /// stereographic: r = 2 f tan(theta/2), every other model as a pinhole: r = f tan(theta)).</summary>
    public double HorizontalFovDeg => IsStereographic(LensModel)
        ? 4 * Math.Atan(Width / 4.0 / Fx) * 180 / Math.PI
        : 2 * Math.Atan(Width / 2.0 / Fx) * 180 / Math.PI;

    private static bool IsStereographic(string lensModel) =>
        NormalizeLensModel(lensModel) == "LENSMODEL_STEREOGRAPHIC";

    /// <summary>The plugin's default camera (<c>pt_camera_desc_defaults</c>: 1280x720 pinhole, 60 deg h-FOV).</summary>
    public static unsafe CameraDescription Defaults()
    {
        var d = new PtCameraDesc();
        NativeMethods.pt_camera_desc_defaults(&d);
        return FromNative(in d);
    }

    /// <summary>
    /// A camera of horizontal field of view <paramref name="hfovDeg"/>, square pixels and the
    /// principal point at the image centre ((W-1)/2, (H-1)/2), with optional distortion. The
    /// focal length puts the image's side edges hfov/2 off-axis through the lens model's own
    /// projection: f = (W/2) / (2 tan(hfov/4)) for LENSMODEL_STEREOGRAPHIC (r = 2 f tan(theta/2),
    /// a fisheye: up to 180 deg and beyond), f = (W/2) / tan(hfov/2) for the pinhole and
    /// OpenCV models (distortion ignored).
    /// </summary>
    /// <param name="width">Pixels.</param>
    /// <param name="height">Pixels.</param>
    /// <param name="hfovDeg">Horizontal field of view, degrees, in (0, 180).</param>
    /// <param name="lensModel">mrcal lens model; null picks LENSMODEL_PINHOLE without distortion, else OPENCV4/5/8/12 by the number of terms.</param>
    /// <param name="distortion">Distortion terms in mrcal's order (k1, k2, p1, p2, k3, ...).</param>
    public static CameraDescription FromFov(int width, int height, double hfovDeg, string? lensModel = null,
                                            IReadOnlyList<double>? distortion = null)
    {
        if (!(hfovDeg > 0 && hfovDeg < 180))
            throw new ArgumentOutOfRangeException(nameof(hfovDeg), hfovDeg, "the field of view must be in (0, 180) degrees");
        distortion ??= Array.Empty<double>();
        lensModel = lensModel is null ? LensModelFor(distortion.Count) : NormalizeLensModel(lensModel);
        double f = IsStereographic(lensModel)
            ? width / 2.0 / (2 * Math.Tan(hfovDeg * Math.PI / 720))
            : width / 2.0 / Math.Tan(hfovDeg * Math.PI / 360);
        var intrinsics = new List<double> { f, f, (width - 1) / 2.0, (height - 1) / 2.0 };
        intrinsics.AddRange(distortion);
        return new CameraDescription(lensModel, intrinsics, width, height);
    }

    /// <summary>"OPENCV8" or "LENSMODEL_OPENCV8" gives "LENSMODEL_OPENCV8".</summary>
    public static string NormalizeLensModel(string name)
    {
        string n = name.Trim().ToUpperInvariant();
        return n.StartsWith("LENSMODEL_", StringComparison.Ordinal) ? n : "LENSMODEL_" + n;
    }

    /// <summary>The OpenCV lens model of <paramref name="distortionCount"/> terms (0 gives PINHOLE).</summary>
    /// <exception cref="ArgumentException">No OpenCV model has that many terms (0, 4, 5, 8 or 12).</exception>
    public static string LensModelFor(int distortionCount) => distortionCount switch
    {
        0 => "LENSMODEL_PINHOLE",
        4 => "LENSMODEL_OPENCV4",
        5 => "LENSMODEL_OPENCV5",
        8 => "LENSMODEL_OPENCV8",
        12 => "LENSMODEL_OPENCV12",
        _ => throw new ArgumentException(
            $"{distortionCount} distortion terms match no OpenCV lens model (4, 5, 8 or 12); name the model", nameof(distortionCount)),
    };

    internal static unsafe CameraDescription FromNative(in PtCameraDesc d)
    {
        fixed (PtCameraDesc* p = &d)
        {
            int n = Math.Clamp(p->num_intrinsics, 0, MaxIntrinsics);
            var intr = new double[n];
            for (int i = 0; i < n; i++)
                intr[i] = p->intrinsics[i];
            return new CameraDescription(NativeMethods.ReadFixedString(p->lensmodel, PtCameraDesc.LensmodelNameCapacity),
                                         intr, p->width, p->height);
        }
    }

    internal unsafe PtCameraDesc ToNative()
    {
        ArgumentNullException.ThrowIfNull(LensModel);
        ArgumentNullException.ThrowIfNull(Intrinsics);
        if (Intrinsics.Count > MaxIntrinsics)
            throw new ArgumentException($"{Intrinsics.Count} intrinsics given; at most {MaxIntrinsics} fit", nameof(Intrinsics));
        var d = new PtCameraDesc();
        NativeMethods.pt_camera_desc_defaults(&d);
        d.struct_size = (uint)sizeof(PtCameraDesc);
        NativeMethods.WriteFixedString(d.lensmodel, PtCameraDesc.LensmodelNameCapacity, LensModel, nameof(LensModel));
        d.num_intrinsics = Intrinsics.Count;
        for (int i = 0; i < MaxIntrinsics; i++)
            d.intrinsics[i] = i < Intrinsics.Count ? Intrinsics[i] : 0;
        d.width = Width;
        d.height = Height;
        return d;
    }

    /// <summary>Equal when the lens model, every intrinsic and the size are equal.</summary>
    public bool Equals(CameraDescription? other) =>
        other is not null && LensModel == other.LensModel && Width == other.Width && Height == other.Height &&
        Intrinsics.SequenceEqual(other.Intrinsics);

    /// <inheritdoc/>
    public override int GetHashCode()
    {
        var h = new HashCode();
        h.Add(LensModel);
        h.Add(Width);
        h.Add(Height);
        foreach (double v in Intrinsics)
            h.Add(v);
        return h.ToHashCode();
    }

    /// <inheritdoc/>
    public override string ToString() =>
        $"{LensModel} {Width}x{Height} [{string.Join(", ", Intrinsics.Select(v => v.ToString("G6", System.Globalization.CultureInfo.InvariantCulture)))}]";
}

/// <summary>
/// A camera model owned by the native plugin (<c>pt_camera</c>), read from or written to mrcal's
/// <c>.cameramodel</c> files. Projection maps camera-frame points (OpenCV frame: +x right,
/// +y down, +z forward; metres) to pixels, lens distortion included.
/// </summary>
/// <remarks>Owns its native object; <see cref="Dispose"/> frees it. All members are read-only and thread-safe.</remarks>
public sealed class CameraModel : IDisposable
{
    private readonly CameraHandle _handle;

    internal CameraModel(CameraHandle handle) => _handle = handle;

    internal CameraHandle Handle
    {
        get
        {
            ObjectDisposedException.ThrowIf(_handle.IsClosed, this);
            return _handle;
        }
    }

    /// <summary>True once <see cref="Dispose"/> has run.</summary>
    public bool IsDisposed => _handle.IsClosed;

    /// <summary>A camera from a description.</summary>
    /// <exception cref="ProbeToolArgumentException">Unknown lens model, wrong number of intrinsics, bad size.</exception>
    public static unsafe CameraModel Create(CameraDescription description)
    {
        ArgumentNullException.ThrowIfNull(description);
        var d = description.ToNative();
        Status.Check(NativeMethods.pt_camera_create(&d, out var h));
        return new CameraModel(h);
    }

    /// <summary>Reads an mrcal <c>.cameramodel</c> file.</summary>
    /// <exception cref="ProbeToolIOException">The file cannot be read.</exception>
    /// <exception cref="ProbeToolFormatException">A field of the file is wrong (the message names it).</exception>
    public static CameraModel Load(string path)
    {
        ArgumentNullException.ThrowIfNull(path);
        Status.Check(NativeMethods.pt_camera_load(path, out var h));
        return new CameraModel(h);
    }

    /// <summary>Writes an mrcal <c>.cameramodel</c> file (extrinsics identity) that mrcal's tools read.</summary>
    /// <exception cref="ProbeToolIOException">The file cannot be written.</exception>
    public void Save(string path)
    {
        ArgumentNullException.ThrowIfNull(path);
        Status.Check(NativeMethods.pt_camera_save(Handle, path));
    }

    /// <summary>The lens model, intrinsics and imager size.</summary>
    public unsafe CameraDescription Describe()
    {
        var d = new PtCameraDesc { struct_size = (uint)sizeof(PtCameraDesc) };
        Status.Check(NativeMethods.pt_camera_describe(Handle, &d));
        return CameraDescription.FromNative(in d);
    }

    /// <summary>Imager width, pixels.</summary>
    public int Width => Describe().Width;

    /// <summary>Imager height, pixels.</summary>
    public int Height => Describe().Height;

    /// <summary>
    /// Projects camera-frame points (x, y, z triples, metres) to pixels (u, v pairs). Points with
    /// z &lt;= 0 give NaN pixels.
    /// </summary>
    /// <param name="points">n x 3 numbers.</param>
    /// <returns>n x 2 numbers.</returns>
    public double[] Project(ReadOnlySpan<double> points)
    {
        var pixels = new double[points.Length / 3 * 2];
        Project(points, pixels);
        return pixels;
    }

    /// <summary>Projects n = points.Length / 3 points into <paramref name="pixels"/> (at least 2n numbers).</summary>
    /// <exception cref="ArgumentException">The length of <paramref name="points"/> is not a multiple of 3.</exception>
    /// <exception cref="BufferTooSmallException"><paramref name="pixels"/> holds fewer than 2n numbers.</exception>
    public unsafe void Project(ReadOnlySpan<double> points, Span<double> pixels)
    {
        if (points.Length % 3 != 0)
            throw new ArgumentException($"points must hold x,y,z triples; {points.Length} numbers given", nameof(points));
        fixed (double* pin = points)
        fixed (double* pout = pixels)
            Status.Check(NativeMethods.pt_camera_project(Handle, pin, (nuint)(points.Length / 3), pout, (nuint)pixels.Length));
    }

    /// <summary>Projects one camera-frame point (metres) to a pixel (u, v).</summary>
    public (double U, double V) Project(Vec3 point)
    {
        Span<double> px = stackalloc double[2];
        Project([point.X, point.Y, point.Z], px);
        return (px[0], px[1]);
    }

    /// <summary>Unprojects pixels (u, v pairs) to unit view rays in the camera frame (x, y, z triples).</summary>
    public double[] Unproject(ReadOnlySpan<double> pixels)
    {
        var rays = new double[pixels.Length / 2 * 3];
        Unproject(pixels, rays);
        return rays;
    }

    /// <summary>Unprojects n = pixels.Length / 2 pixels into <paramref name="rays"/> (at least 3n numbers).</summary>
    /// <exception cref="ArgumentException">The length of <paramref name="pixels"/> is odd.</exception>
    /// <exception cref="BufferTooSmallException"><paramref name="rays"/> holds fewer than 3n numbers.</exception>
    public unsafe void Unproject(ReadOnlySpan<double> pixels, Span<double> rays)
    {
        if (pixels.Length % 2 != 0)
            throw new ArgumentException($"pixels must hold u,v pairs; {pixels.Length} numbers given", nameof(pixels));
        fixed (double* pin = pixels)
        fixed (double* pout = rays)
            Status.Check(NativeMethods.pt_camera_unproject(Handle, pin, (nuint)(pixels.Length / 2), pout, (nuint)rays.Length));
    }

    /// <inheritdoc/>
    public override string ToString() => IsDisposed ? "CameraModel (disposed)" : $"CameraModel {Describe()}";

    /// <summary>Frees the native camera. Safe to call more than once.</summary>
    public void Dispose() => _handle.Dispose();
}
