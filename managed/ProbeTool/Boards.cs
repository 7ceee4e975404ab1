using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>
/// Synthetic calibration-board views with known truth (<c>pt_board_poses</c>, <c>pt_board_render</c>):
/// to try <see cref="Calibration.CalibrateCamera"/> without a camera, and for tests. A board is a
/// spec as for the calibration ("chessboard:9x6:0.025", "apriltag:6x4:0.03"); its frame B puts
/// corner (row i, column j) at (j s, i s, 0). Pure functions: any thread.
/// </summary>
public static class Boards
{
    /// <summary>
    /// <paramref name="count"/> poses T_cb (board to camera) that tilt the board by up to
    /// <paramref name="maxTiltDeg"/> about both axes and spread it over the image, the whole board
    /// in view. The same seed gives the same poses.
    /// </summary>
    /// <exception cref="ProbeToolArgumentException">A bad spec or count (the message names it), or the board fits no pose.</exception>
    public static unsafe Pose[] Poses(CameraModel camera, string board, int count, ulong seed = 0, double maxTiltDeg = 45)
    {
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(board);
        ArgumentOutOfRangeException.ThrowIfLessThan(count, 1);
        var native = new PtPose[count];
        fixed (PtPose* p = native)
            Status.Check(NativeMethods.pt_board_poses(camera.Handle, board, count, seed, maxTiltDeg, p, (nuint)count));
        return native.Select(p => Pose.FromNative(p)).ToArray();
    }

    /// <summary>
    /// The board as <paramref name="camera"/> films it at <paramref name="pose"/> (T_cb): one 8-bit
    /// channel, the board on mid-grey with a white margin, <paramref name="supersampling"/>² rays a
    /// pixel, Gaussian noise of <paramref name="noiseCodes"/> codes. The caller owns the image.
    /// </summary>
    public static unsafe NativeImage Render(CameraModel camera, string board, Pose pose, int supersampling = 4,
                                            double noiseCodes = 2, ulong seed = 0)
    {
        ArgumentNullException.ThrowIfNull(camera);
        ArgumentNullException.ThrowIfNull(board);
        var p = pose.ToNative();
        Status.Check(NativeMethods.pt_board_render(camera.Handle, board, &p, supersampling, noiseCodes, seed, out var h));
        return NativeImage.Adopt(h);
    }
}
