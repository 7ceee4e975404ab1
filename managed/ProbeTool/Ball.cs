using System.Runtime.InteropServices;
using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>A circle in an image, pixels, (0,0) the centre of the top-left pixel.</summary>
public readonly record struct BallCircle(double CenterX, double CenterY, double Radius);

/// <summary>Options of <see cref="Ball.Process"/> (<c>pt_ball_options</c>).</summary>
public sealed record BallOptions
{
    // Unset properties take the plugin's defaults (pt_ball_options_defaults).
    private static readonly Lazy<PtBallOptions> s_native = new(NativeDefaults.Ball, LazyThreadSafetyMode.PublicationOnly);
    private static unsafe PtBallOptions D => s_native.Value;

    /// <summary>A second set of photos from another side of the same ball: fills the blind spot.</summary>
    public IReadOnlyList<string> BackImages { get; init; } = [];
    /// <summary>Exposure time per image (front then back), seconds; empty: EXIF's.</summary>
    public IReadOnlyList<double> ExposuresS { get; init; } = [];
    /// <summary>The ball's outline given instead of searched: none, one for all, or one per image.</summary>
    public IReadOnlyList<BallCircle> Circles { get; init; } = [];
    /// <summary>mrcal .cameramodel of full frames (null: none).</summary>
    public string? CameraPath { get; init; }
    /// <summary>Horizontal field of view of a pinhole, degrees; 0: not given.</summary>
    public double FovDeg { get; init; }
    /// <summary>null: automatic; "srgb", "linear", "gamma:G", "recover" or a response.json path.</summary>
    public string? Response { get; init; }
    /// <summary>Turn of the environment frame W about +z, degrees (from +x toward +y).</summary>
    public double RotateDeg { get; init; }
    /// <summary>The direction of W that is up (becomes +z).</summary>
    public Vec3 Up { get; init; } = DefaultUp();
    /// <summary>Rows of env.exr (width twice as many).</summary>
    public int EnvHeight { get; init; } = D.env_height;
    /// <summary>The ball's reflectance (the map is divided by it).</summary>
    public double Reflectance { get; init; } = D.reflectance;
    /// <summary>Worker threads; 0: all cores.</summary>
    public int Threads { get; init; } = D.threads;

    private static unsafe Vec3 DefaultUp()
    {
        var d = D;
        return new(d.up[0], d.up[1], d.up[2]);
    }
}

/// <summary>One photo of <see cref="Ball.Process"/>: where the ball is and whether it was merged.</summary>
public sealed record BallImageResult(
    string File, bool BackSet, int Width, int Height, bool Used, double CenterXPx, double CenterYPx, double RadiusPx,
    double RimRmsPx, int RimEdges, int RimInliers, double ExposureS, double Gain, double AngularRadiusDeg, string Camera,
    string ExposureSource, string Why);

/// <summary>What <see cref="Ball.Process"/> made (<c>pt_ball_report</c>).</summary>
public sealed record BallResult(
    IReadOnlyList<BallImageResult> Images, bool Perspective, string Mapping, string ResponseSource, string BlindSpot,
    double Coverage, long ClippedTexels, double ClippedSolidAngleSr, bool BackUsed, double BackAlignmentResidual,
    Vec3 DominantDirection, int LightCount);

/// <summary>Mirror-ball photographs without a tag (docs/formats.md#ball-outputs).</summary>
public static class Ball
{
    /// <summary>
    /// Finds the ball in each photo of <paramref name="images"/> (a bracket of one side), unwraps
    /// each exposure with its own fitted outline in the camera's frame W, merges them per texel in
    /// direction space and writes env.exr, env.hdr, angular.exr, confidence.exr, lighting.json,
    /// ball.json, overlay_*.png and preview.png into <paramref name="outDir"/>.
    /// </summary>
    /// <exception cref="NotFoundException">No photo of a set shows a ball.</exception>
    /// <exception cref="ProbeToolIOException">A photo is missing or cannot be written to.</exception>
    /// <exception cref="ProbeToolFormatException">A photo cannot be decoded.</exception>
    /// <exception cref="ProbeToolArgumentException">An option is wrong: the message names it.</exception>
    public static unsafe BallResult Process(
        IReadOnlyList<string> images, string outDir, BallOptions? options = null,
        IProgress<(double Fraction, string Stage)>? progress = null, CancellationToken cancellationToken = default)
    {
        ArgumentNullException.ThrowIfNull(images);
        ArgumentNullException.ThrowIfNull(outDir);
        options ??= new BallOptions();
        cancellationToken.ThrowIfCancellationRequested();
        var o = new PtBallOptions();
        NativeMethods.pt_ball_options_defaults(&o);
        o.fov_deg = options.FovDeg;
        o.rotate_deg = options.RotateDeg;
        o.up[0] = options.Up.X;
        o.up[1] = options.Up.Y;
        o.up[2] = options.Up.Z;
        o.env_height = options.EnvHeight;
        o.reflectance = options.Reflectance;
        o.threads = options.Threads;
        double[] exposures = [.. options.ExposuresS];
        double[] circles = [.. options.Circles.SelectMany(c => new[] { c.CenterX, c.CenterY, c.Radius })];
        int total = images.Count + options.BackImages.Count;
        var reports = new PtBallImageReport[Math.Max(1, total)];
        var report = new PtBallReport { struct_size = (uint)sizeof(PtBallReport) };
        using var front = new Calibration.Utf8Array(images);
        using var back = new Calibration.Utf8Array(options.BackImages);
        fixed (byte* camera = Calibration.Utf8(options.CameraPath))
        fixed (byte* response = Calibration.Utf8(options.Response))
        fixed (byte* dir = Calibration.Utf8(outDir))
        fixed (double* pe = exposures)
        fixed (double* pc = circles)
        fixed (PtBallImageReport* pr = reports)
        {
            o.camera_path = camera;
            o.response = response;
            o.exposures_s = pe;
            o.exposure_count = (nuint)exposures.Length;
            o.circles = pc;
            o.circle_count = (nuint)options.Circles.Count;
            var ctx = new Studio.ProgressContext(progress, null, cancellationToken);
            var gch = GCHandle.Alloc(ctx);
            PtStatus status;
            try
            {
                status = NativeMethods.pt_ball_process(front.Pointers, (nuint)images.Count, back.Pointers,
                                                       (nuint)options.BackImages.Count, &o, dir, &Studio.OnProgress,
                                                       (void*)GCHandle.ToIntPtr(gch), &report, pr, (nuint)reports.Length);
            }
            finally
            {
                gch.Free();
            }
            Calibration.Check(status, ctx, cancellationToken);
        }
        var list = new List<BallImageResult>();
        for (int i = 0; i < total; i++)
        {
            var r = reports[i];
            string file = i < images.Count ? images[i] : options.BackImages[i - images.Count];
            list.Add(new BallImageResult(
                file, r.set == 1, r.width, r.height, r.used != 0, r.centre_px[0], r.centre_px[1], r.radius_px, r.rim_rms_px,
                r.rim_edges, r.rim_inliers, r.exposure_s, r.gain, r.angular_radius_deg,
                NativeMethods.ReadFixedString(r.camera, 64), NativeMethods.ReadFixedString(r.exposure_source, 32),
                NativeMethods.ReadFixedString(r.why, PtBallImageReport.TextCapacity)));
        }
        return new BallResult(
            list, report.perspective == 1, NativeMethods.ReadFixedString(report.mapping, 96),
            NativeMethods.ReadFixedString(report.response_source, 128),
            NativeMethods.ReadFixedString(report.blind_spot, PtBallImageReport.TextCapacity), report.coverage,
            report.clipped_texels, report.clipped_solid_angle_sr, report.back_used != 0, report.back_alignment_residual,
            new Vec3(report.dominant_direction[0], report.dominant_direction[1], report.dominant_direction[2]),
            report.light_count);
    }
}
