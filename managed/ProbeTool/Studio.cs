using System.Runtime.CompilerServices;
using System.Runtime.ExceptionServices;
using System.Runtime.InteropServices;
using System.Text;
using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>The brightest light of an environment.</summary>
/// <param name="Direction">Unit direction toward the light, marker frame M.</param>
/// <param name="Irradiance">Linear RGB irradiance that light alone gives a surface facing it (radiance x solid angle).</param>
public readonly record struct DirectionalLight(Vec3 Direction, Rgb Irradiance);

/// <summary>A near-field light of the studio (<c>pt_point_light</c>): an emitting sphere of uniform radiance.</summary>
/// <param name="PositionM">Its centre in M, metres (above the table, off the balls).</param>
/// <param name="RadiusM">Its radius, metres.</param>
/// <param name="Radiance">Linear RGB radiance (docs/conventions.md's unit).</param>
public readonly record struct PointLight(Vec3 PositionM, double RadiusM, Rgb Radiance)
{
    /// <summary>
    /// A point light from its text, "X,Y,Z,R,L" (a grey lamp) or "X,Y,Z,R,LR,LG,LB" (metres in M, linear radiance), as
    /// <c>studio:HDRI?point-light=</c> takes it; parsed natively (<c>pt_point_light_parse</c>), the numbers only.
    /// </summary>
    /// <param name="text">The numbers, comma separated.</param>
    /// <param name="name">Where the text came from (an option, "--point-light"): the error message starts with it.</param>
    /// <exception cref="ProbeToolArgumentException">Not 5 or 7 finite numbers.</exception>
    public static unsafe PointLight Parse(string text, string name)
    {
        ArgumentNullException.ThrowIfNull(text);
        ArgumentNullException.ThrowIfNull(name);
        PtPointLight p;
        Status.Check(NativeMethods.pt_point_light_parse(text, name, &p));
        return new PointLight(Vec3.From(p.position_m), p.radius_m, Rgb.From(p.radiance));
    }

    internal unsafe PtPointLight ToNative()
    {
        var p = new PtPointLight { radius_m = RadiusM };
        PositionM.CopyTo(p.position_m);
        Radiance.CopyTo(p.radiance);
        return p;
    }
}

/// <summary>
/// The synthetic studio (<c>pt_studio</c>): a chrome ball beside an AprilTag on a table, lit by
/// an HDRI, rendered through a camera model with exposure, gain, response, noise and clipping,
/// so that every stage can be scored against the truth.
/// </summary>
/// <remarks>
/// Owns its native object (the loaded HDRI and what every frame shares); <see cref="Dispose"/>
/// frees it. <see cref="Render"/>, <see cref="TruthEnvironment"/>, <see cref="DominantLight"/>
/// and <see cref="WriteSequence(SequenceOptions, string, IProgress{ValueTuple{double, string}}?, CancellationToken)"/>
/// are read-only and may run on several threads at once.
/// </remarks>
public sealed class Studio : IDisposable
{
    private readonly StudioHandle _handle;

    private Studio(StudioHandle handle, StudioOptions options, CameraDescription camera)
    {
        _handle = handle;
        Options = options;
        Camera = camera;
    }

    /// <summary>The options the studio was created with.</summary>
    public StudioOptions Options { get; }

    /// <summary>The camera the studio renders through (the studio holds its own copy).</summary>
    public CameraDescription Camera { get; }

    /// <summary>True once <see cref="Dispose"/> has run.</summary>
    public bool IsDisposed => _handle.IsClosed;

    private StudioHandle Handle
    {
        get
        {
            ObjectDisposedException.ThrowIf(_handle.IsClosed, this);
            return _handle;
        }
    }

    /// <summary>Loads the HDRI and precomputes what every frame shares. The camera is copied: it may be disposed afterwards.</summary>
    /// <exception cref="ProbeToolIOException">The HDRI cannot be read.</exception>
    /// <exception cref="ProbeToolArgumentException">An option is out of range (the message names it).</exception>
    public static unsafe Studio Create(StudioOptions options, CameraModel camera)
    {
        ArgumentNullException.ThrowIfNull(options);
        ArgumentNullException.ThrowIfNull(camera);
        byte[]? hdri = options.HdriPath is null ? null : Encoding.UTF8.GetBytes(options.HdriPath + "\0");
        fixed (byte* ph = hdri)
        {
            var o = options.ToNative(ph);
            StudioHandle h;
            if (options.Rig.SecondSphere is null && options.PointLights.Count == 0)
                Status.Check(NativeMethods.pt_studio_create(&o, camera.Handle, out h));
            else
            {
                var second = options.Rig.SecondSphere?.ToNative() ?? new PtSecondSphere { struct_size = (uint)sizeof(PtSecondSphere) };
                var lights = options.PointLights.Select(l => l.ToNative()).ToArray();
                fixed (PtPointLight* pl = lights)
                    Status.Check(NativeMethods.pt_studio_create_two_spheres(&o, camera.Handle, &second, pl, (nuint)lights.Length, out h));
            }
            return new Studio(h, options, camera.Describe());
        }
    }

    /// <summary>
    /// Renders one 8-bit RGB frame as the camera sees it at <paramref name="pose"/> (T_cm, marker
    /// to camera) with exposure time <paramref name="exposureS"/> seconds. The same seed gives the
    /// same frame. The caller owns the returned image.
    /// </summary>
    public unsafe NativeImage Render(Pose pose, double exposureS, ulong seed = 0)
    {
        var p = pose.ToNative();
        Status.Check(NativeMethods.pt_studio_render(Handle, &p, exposureS, seed, out var h));
        return NativeImage.Adopt(h);
    }

    /// <summary>
    /// The environment seen from the sphere's centre: equirectangular in M, linear RGB float,
    /// <paramref name="height"/> rows and 2 x height columns, box-filtered from the HDRI with
    /// solid-angle weights. The caller owns the returned image.
    /// </summary>
    public NativeImage TruthEnvironment(int height)
    {
        Status.Check(NativeMethods.pt_studio_truth_environment(Handle, height, out var h));
        return NativeImage.Adopt(h);
    }

    /// <summary>The direction (in M) toward the brightest light of the environment and the irradiance it alone gives.</summary>
    public unsafe DirectionalLight DominantLight()
    {
        double* d = stackalloc double[3], e = stackalloc double[3];
        Status.Check(NativeMethods.pt_studio_dominant_light(Handle, d, e));
        return new DirectionalLight(Vec3.From(d), Rgb.From(e));
    }

    /// <summary>
    /// Renders a sequence on an orbit into <paramref name="outDir"/> (created if missing):
    /// frame_NNNNN.png, frames.json, camera.cameramodel, rig.json, truth/poses.json,
    /// truth/env.exr and truth/light.json.
    /// </summary>
    /// <param name="options">What to render.</param>
    /// <param name="outDir">Output directory.</param>
    /// <param name="progress">
    /// Receives (fraction in [0,1], stage name). It is called synchronously on the calling thread
    /// from inside the native call: give an <see cref="IProgress{T}"/> that does not post elsewhere
    /// if the order matters (<see cref="Progress{T}"/> posts to the synchronisation context).
    /// </param>
    /// <param name="cancellationToken">Checked at every progress step; cancelling stops the native work.</param>
    /// <exception cref="OperationCanceledException">The token was cancelled (inner: <see cref="OperationCanceledByUserException"/>).</exception>
    public void WriteSequence(SequenceOptions options, string outDir,
                              IProgress<(double Fraction, string Stage)>? progress = null,
                              CancellationToken cancellationToken = default)
        => WriteSequenceCore(options, outDir, progress, null, cancellationToken);

    /// <summary>
    /// As <see cref="WriteSequence(SequenceOptions, string, IProgress{ValueTuple{double, string}}?, CancellationToken)"/>,
    /// with a callback that returns false to stop (which then throws <see cref="OperationCanceledByUserException"/>).
    /// An exception thrown by the callback stops the work and is rethrown.
    /// </summary>
    public void WriteSequence(SequenceOptions options, string outDir, Func<double, string, bool> onProgress)
    {
        ArgumentNullException.ThrowIfNull(onProgress);
        WriteSequenceCore(options, outDir, null, onProgress, default);
    }

    private unsafe void WriteSequenceCore(SequenceOptions options, string outDir,
                                          IProgress<(double, string)>? progress, Func<double, string, bool>? callback,
                                          CancellationToken token)
    {
        ArgumentNullException.ThrowIfNull(options);
        ArgumentNullException.ThrowIfNull(outDir);
        token.ThrowIfCancellationRequested();
        var o = options.ToNative();
        var ctx = new ProgressContext(progress, callback, token);
        var gch = GCHandle.Alloc(ctx);
        PtStatus status;
        try
        {
            status = NativeMethods.pt_studio_write_sequence(Handle, &o, outDir, &OnProgress, (void*)GCHandle.ToIntPtr(gch));
        }
        finally
        {
            gch.Free();
        }
        if (status == PtStatus.Ok)
            return;
        string message = NativeMethods.LastError();
        if (ctx.Error is not null)
            ExceptionDispatchInfo.Throw(ctx.Error);
        var error = ProbeToolException.FromStatus((ProbeToolStatus)status, message);
        if (status == PtStatus.Cancelled && ctx.CancelledByToken)
            throw new OperationCanceledException($"writing the sequence into {outDir} was cancelled", error, token);
        throw error;
    }

    /// <summary>
    /// Two cameras: the studio's default environment camera for <paramref name="rig"/>, a 640x480
    /// pinhole webcam (60 deg) 0.30 m from the ball, seeing ball and tag; its pose, 15 fps from 13 ms on.
    /// <paramref name="fisheye"/>: the fisheye environment camera instead, a 1280x960 stereographic lens (170 deg)
    /// 0.16 m from the ball and 8 cm above the table, looking at the ball (the tag ~40 deg off its axis).
    /// Create a <see cref="Studio"/> with that camera to film it (<see cref="WriteEnvironmentCamera"/>).
    /// </summary>
    public static unsafe (CameraModel Camera, EnvironmentCameraOptions Options) DefaultEnvironmentCamera(Rig rig, bool fisheye = false)
    {
        ArgumentNullException.ThrowIfNull(rig);
        var r = rig.ToNative();
        var o = new PtEnvironmentCameraOptions { struct_size = (uint)sizeof(PtEnvironmentCameraOptions) };
        CameraHandle camera;
        Status.Check(fisheye ? NativeMethods.pt_studio_fisheye_environment_camera_defaults(&r, &o, out camera)
                             : NativeMethods.pt_studio_environment_camera_defaults(&r, &o, out camera));
        return (new CameraModel(camera), new EnvironmentCameraOptions(Pose.FromNative(in o.T_cm), o.fps, o.time_offset_s, o.frame_count));
    }

    /// <summary>
    /// Two cameras: films this studio's camera as the environment camera beside a scene sequence
    /// of <paramref name="scene"/> into <paramref name="outDir"/>/env/ (frames, frames.json,
    /// camera.cameramodel) and <paramref name="outDir"/>/truth/env_camera.json (its true pose).
    /// </summary>
    public unsafe void WriteEnvironmentCamera(EnvironmentCameraOptions camera, SequenceOptions scene, string outDir,
                                              IProgress<(double Fraction, string Stage)>? progress = null,
                                              CancellationToken cancellationToken = default)
    {
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(scene);
        ArgumentNullException.ThrowIfNull(outDir);
        cancellationToken.ThrowIfCancellationRequested();
        var o = new PtEnvironmentCameraOptions
        {
            struct_size = (uint)sizeof(PtEnvironmentCameraOptions),
            T_cm = camera.Pose.ToNative(),
            fps = camera.Fps,
            time_offset_s = camera.TimeOffsetS,
            frame_count = camera.FrameCount,
        };
        var s = scene.ToNative();
        var ctx = new ProgressContext(progress, null, cancellationToken);
        var gch = GCHandle.Alloc(ctx);
        PtStatus status;
        try
        {
            status = NativeMethods.pt_studio_write_environment_camera(Handle, &o, &s, outDir, &OnProgress, (void*)GCHandle.ToIntPtr(gch));
        }
        finally
        {
            gch.Free();
        }
        Calibration.Check(status, ctx, cancellationToken);
    }

    internal sealed class ProgressContext(IProgress<(double, string)>? progress, Func<double, string, bool>? callback,
                                         CancellationToken token)
    {
        public readonly IProgress<(double, string)>? Progress = progress;
        public readonly Func<double, string, bool>? Callback = callback;
        public readonly CancellationToken Token = token;
        public Exception? Error;
        public bool CancelledByToken;
    }

    [UnmanagedCallersOnly(CallConvs = [typeof(CallConvCdecl)])]
    internal static unsafe int OnProgress(void* user, double fraction, byte* stage)
    {
        ProgressContext? ctx = null;
        try
        {
            ctx = (ProgressContext)GCHandle.FromIntPtr((nint)user).Target!;
            if (ctx.Token.IsCancellationRequested)
            {
                ctx.CancelledByToken = true;
                return 1;
            }
            string name = NativeMethods.FromUtf8(stage);
            ctx.Progress?.Report((fraction, name));
            if (ctx.Callback is not null && !ctx.Callback(fraction, name))
                return 1;
            if (ctx.Token.IsCancellationRequested)
            {
                ctx.CancelledByToken = true;
                return 1;
            }
            return 0;
        }
        catch (Exception e)
        {
            // Never let an exception cross into native code: stop, and rethrow after the call.
            if (ctx is not null)
                ctx.Error = e;
            return 1;
        }
    }

    /// <summary>Frees the native studio. Safe to call more than once.</summary>
    public void Dispose() => _handle.Dispose();
}

/// <summary>Turns a frame of the mirror ball into a world environment map.</summary>
public static class Unwrap
{
    /// <summary>
    /// Unwraps the sphere seen in <paramref name="frame"/> (8-bit RGB) into the world environment
    /// map (equirectangular in M, linear RGB float, <see cref="UnwrapOptions.EnvHeight"/> rows)
    /// with exact perspective, and a 1-channel float confidence map in [0,1] of the same size
    /// (texels of zero confidence hold 0). The caller owns both images.
    /// </summary>
    /// <param name="frame">The camera frame, 8-bit RGB.</param>
    /// <param name="camera">The camera that took it.</param>
    /// <param name="rig">The tag and the sphere.</param>
    /// <param name="pose">T_cm of the frame (marker to camera).</param>
    /// <param name="options">Null for the defaults.</param>
    public static unsafe (NativeImage Environment, NativeImage Confidence) Run(
        NativeImage frame, CameraModel camera, Rig rig, Pose pose, UnwrapOptions? options = null)
    {
        ArgumentNullException.ThrowIfNull(frame);
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(rig);
        var r = rig.ToNative();
        var p = pose.ToNative();
        var o = (options ?? new UnwrapOptions()).ToNative();
        Status.Check(NativeMethods.pt_unwrap(frame.Handle, camera.Handle, &r, &p, &o, out var env, out var conf));
        var e = NativeImage.Adopt(env);
        try
        {
            return (e, NativeImage.Adopt(conf));
        }
        catch
        {
            e.Dispose();
            throw;
        }
    }

    /// <summary>As <see cref="Run"/>, without computing the confidence map.</summary>
    public static unsafe NativeImage RunEnvironmentOnly(NativeImage frame, CameraModel camera, Rig rig, Pose pose,
                                                        UnwrapOptions? options = null)
    {
        ArgumentNullException.ThrowIfNull(frame);
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(rig);
        var r = rig.ToNative();
        var p = pose.ToNative();
        var o = (options ?? new UnwrapOptions()).ToNative();
        Status.Check(NativeMethods.pt_unwrap_no_confidence(frame.Handle, camera.Handle, &r, &p, &o, out var env, 0));
        return NativeImage.Adopt(env);
    }
}

/// <summary>Spherical-harmonic projection of environment maps.</summary>
public static class SphericalHarmonics
{
    /// <summary>Number of coefficients per channel of order 2 (9) and in total (27).</summary>
    public const int BasisCount = 9, CoefficientCount = 27;

    /// <summary>The irradiance map E(n) of <paramref name="env"/> from its SH of <paramref name="order"/> (0..8), <paramref name="height"/> rows (<c>pt_irradiance_map</c>).</summary>
    public static EquirectMap IrradianceMap(NativeImage env, int order = 2, int height = 32)
    {
        ArgumentNullException.ThrowIfNull(env);
        Status.Check(NativeMethods.pt_irradiance_map(env.Handle, order, height, out var h));
        using var map = NativeImage.Adopt(h);
        return new EquirectMap(map.Width, map.Height, map.ReadFloats());
    }

    /// <summary>
    /// Projects the radiance of an environment map (equirectangular in M, RGB float) on the 9
    /// real SH basis functions, in the order (0,0) (1,-1) (1,0) (1,1) (2,-2) (2,-1) (2,0) (2,1)
    /// (2,2), Y00 = 0.282095, as 9 RGB triples: result[3 k + c].
    /// </summary>
    /// <param name="env">The environment map.</param>
    /// <param name="weights">
    /// Optional per-texel confidence (1 channel float, same size). With weights, texels of zero
    /// weight do not count and the rest are renormalised over the covered solid angle.
    /// </param>
    public static unsafe double[] Project(NativeImage env, NativeImage? weights = null)
    {
        ArgumentNullException.ThrowIfNull(env);
        var c = new double[CoefficientCount];
        fixed (double* pc = c)
        {
            var status = weights is null
                ? NativeMethods.pt_sh9_project_unweighted(env.Handle, 0, pc)
                : NativeMethods.pt_sh9_project(env.Handle, weights.Handle, pc);
            Status.Check(status);
        }
        return c;
    }

    /// <summary>As <see cref="Project"/>, as floats (for shader uniforms).</summary>
    public static float[] ProjectFloat(NativeImage env, NativeImage? weights = null) =>
        Array.ConvertAll(Project(env, weights), v => (float)v);
}

/// <summary>The studio's environment camera (<c>pt_environment_camera_options</c>).</summary>
/// <param name="Pose">Its fixed pose T_cm.</param>
/// <param name="Fps">Its frame rate.</param>
/// <param name="TimeOffsetS">Its first frame's time on the scene camera's clock.</param>
/// <param name="FrameCount">Frames; 0: as many as cover the scene sequence's duration.</param>
public sealed record EnvironmentCameraOptions(Pose Pose, double Fps = 15, double TimeOffsetS = 0.013, int FrameCount = 0);
