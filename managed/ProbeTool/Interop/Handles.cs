using System.Runtime.InteropServices;

namespace ProbeTool.Interop;

/// <summary>Owns one <c>pt_image*</c>; releasing calls <c>pt_image_destroy</c>.</summary>
internal sealed class ImageHandle : SafeHandle
{
    /// <summary>An invalid (NULL) handle, filled in by the marshaller on return.</summary>
    public ImageHandle() : base(IntPtr.Zero, ownsHandle: true) { }

    public override bool IsInvalid => handle == IntPtr.Zero;

    protected override bool ReleaseHandle()
    {
        NativeMethods.pt_image_destroy(handle);
        return true;
    }
}

/// <summary>Owns one <c>pt_camera*</c>; releasing calls <c>pt_camera_destroy</c>.</summary>
internal sealed class CameraHandle : SafeHandle
{
    public CameraHandle() : base(IntPtr.Zero, ownsHandle: true) { }

    public override bool IsInvalid => handle == IntPtr.Zero;

    protected override bool ReleaseHandle()
    {
        NativeMethods.pt_camera_destroy(handle);
        return true;
    }
}

/// <summary>Owns one <c>pt_studio*</c>; releasing calls <c>pt_studio_destroy</c>.</summary>
internal sealed class StudioHandle : SafeHandle
{
    public StudioHandle() : base(IntPtr.Zero, ownsHandle: true) { }

    public override bool IsInvalid => handle == IntPtr.Zero;

    protected override bool ReleaseHandle()
    {
        NativeMethods.pt_studio_destroy(handle);
        return true;
    }
}
