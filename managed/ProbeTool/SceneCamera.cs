using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>
/// Two cameras: the scene camera, which films the AR view and moves freely. It tracks the rig's
/// tag for the rendering pose and matches each frame to the environment camera's probe
/// (<see cref="Probe.CreateFixedCamera"/>), which alone feeds the map: the ball may be out of
/// this camera's view or covered (<c>pt_scene_camera</c>).
/// </summary>
/// <remarks>Feed both cameras' frames in time order, an environment frame before a scene frame of the same time.</remarks>
public sealed class SceneCamera : IDisposable
{
    private readonly SceneCameraHandle _handle;

    private SceneCamera(SceneCameraHandle handle) => _handle = handle;

    /// <summary>A scene camera for frames of <paramref name="camera"/> filming <paramref name="rig"/>'s tag; options give the frames' response.</summary>
    public static unsafe SceneCamera Create(CameraModel camera, Rig rig, ProbeOptions? options = null)
    {
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(rig);
        options ??= new ProbeOptions();
        var r = rig.ToNative();
        var o = options.ToNative();
        using var strings = new NativeStrings();
        o.response_path = (byte*)strings.Add(options.ResponsePath); // the tracker's edge refinement linearises the frame
        Status.Check(NativeMethods.pt_scene_camera_create(camera.Handle, &r, &o, out var h));
        return new SceneCamera(h);
    }

    /// <summary>
    /// One scene frame (8-bit RGB of the camera's size) at <paramref name="timestampS"/>: its pose and the
    /// environment frame it renders with (stale beyond <paramref name="maxAgeS"/> seconds).
    /// </summary>
    public unsafe SceneFrame Process(NativeImage frame, double timestampS, Probe environmentProbe, double maxAgeS = 0.5)
    {
        ArgumentNullException.ThrowIfNull(frame);
        ArgumentNullException.ThrowIfNull(environmentProbe);
        ObjectDisposedException.ThrowIf(_handle.IsClosed, this);
        var f = new PtSceneFrame { struct_size = (uint)sizeof(PtSceneFrame) };
        Status.Check(NativeMethods.pt_scene_camera_process(_handle, frame.Handle, timestampS, environmentProbe.Handle, maxAgeS, &f));
        return FromNative(f);
    }

    /// <summary>
    /// One scene frame matched to a live probe of the environment camera (<see cref="LightProbe.OpenFixedCamera"/>):
    /// its newest snapshot's map (the latest rule; <see cref="SceneMatch.AgeS"/> is negative when that frame is newer).
    /// </summary>
    public unsafe SceneFrame Process(NativeImage frame, double timestampS, LightProbe environmentProbe, double maxAgeS = 0.5)
    {
        ArgumentNullException.ThrowIfNull(frame);
        ArgumentNullException.ThrowIfNull(environmentProbe);
        ObjectDisposedException.ThrowIf(_handle.IsClosed, this);
        var f = new PtSceneFrame { struct_size = (uint)sizeof(PtSceneFrame) };
        Status.Check(NativeMethods.pt_scene_camera_process_live(_handle, frame.Handle, timestampS, environmentProbe.Handle, maxAgeS, &f));
        return FromNative(f);
    }

    internal static SceneFrame FromNative(in PtSceneFrame f)
    {
        var m = f.match;
        return new SceneFrame(f.pose_valid != 0, Pose.FromNative(in f.pose), Pose.FromNative(in f.pose_raw), f.hamming, f.track_ms,
                              new SceneMatch(m.has_map != 0, m.environment_index, m.environment_timestamp_s, m.age_s, m.stale != 0));
    }

    /// <inheritdoc/>
    public void Dispose() => _handle.Dispose();
}

/// <summary>What <see cref="SceneCamera.Process"/> made of a scene frame (<c>pt_scene_frame</c>).</summary>
/// <param name="PoseValid">The tag was found.</param>
/// <param name="Pose">Smoothed T_cm, for rendering.</param>
/// <param name="PoseRaw">Unsmoothed T_cm, for measuring.</param>
/// <param name="Hamming">Bits corrected (&gt; 0: the tag partly hidden).</param>
/// <param name="TrackMs">The tracker's time.</param>
/// <param name="Match">The environment frame it renders with.</param>
public sealed record SceneFrame(bool PoseValid, Pose Pose, Pose PoseRaw, int Hamming, double TrackMs, SceneMatch Match);
