using System.Runtime.InteropServices;
using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>Storage type of an image's samples (<c>pt_pixel_type</c>).</summary>
public enum PixelType
{
    /// <summary>8-bit codes, 0..255 (camera frames).</summary>
    U8 = 0,
    /// <summary>32-bit float (linear radiance for HDR images and environment maps).</summary>
    F32 = 1,
}

/// <summary>
/// What <see cref="NativeImage.Load(string, out LoadReport)"/> changed in an HDR file so that every
/// value is finite and &gt;= 0 (<c>pt_load_report</c>). All zero for 8-bit files.
/// </summary>
/// <param name="NegativeCount">Values &lt; 0 set to 0 (lossy compression such as DWAB leaves small ones).</param>
/// <param name="NanCount">NaN values set to 0.</param>
/// <param name="InfCount">Infinite values: +Inf set to 65504 (the largest half), -Inf to 0.</param>
/// <param name="MostNegative">The smallest value seen, 0 if none was negative.</param>
public readonly record struct LoadReport(long NegativeCount, long NanCount, long InfCount, double MostNegative);

/// <summary>
/// An image owned by the native plugin (<c>pt_image</c>): <see cref="Width"/> x <see cref="Height"/>
/// pixels, <see cref="Channels"/> interleaved channels in R, G, B, A order, rows top to bottom.
/// Environment maps are equirectangular in the marker frame M (width = 2 x height, row 0 the
/// zenith +z), linear RGB float.
/// </summary>
/// <remarks>
/// The instance owns its native image and frees it on <see cref="Dispose"/> (or, failing that,
/// when finalised). Read-only members may be called from several threads at once; writes
/// (<see cref="WriteBytes"/>, <see cref="WriteFloats"/>) must not overlap other calls.
/// </remarks>
public sealed class NativeImage : IDisposable
{
    private readonly ImageHandle _handle;
    private readonly PtImageInfo _info;

    private NativeImage(ImageHandle handle)
    {
        _handle = handle;
        Status.Check(NativeMethods.pt_image_get_info(handle, out _info));
    }

    /// <summary>Wraps a handle freshly returned by a native call (takes ownership).</summary>
    internal static NativeImage Adopt(ImageHandle handle)
    {
        try
        {
            return new NativeImage(handle);
        }
        catch
        {
            handle.Dispose();
            throw;
        }
    }

    /// <summary>The native handle, for calls that take the image; throws once disposed.</summary>
    internal ImageHandle Handle
    {
        get
        {
            ObjectDisposedException.ThrowIf(_handle.IsClosed, this);
            return _handle;
        }
    }

    /// <summary>Width in pixels.</summary>
    public int Width => _info.width;

    /// <summary>Height in pixels.</summary>
    public int Height => _info.height;

    /// <summary>Interleaved channels per pixel: 1, 3 (RGB) or 4 (RGBA).</summary>
    public int Channels => _info.channels;

    /// <summary>Storage type of the samples.</summary>
    public PixelType PixelType => (PixelType)_info.type;

    /// <summary>Number of samples: width x height x channels.</summary>
    public long SampleCount => (long)Width * Height * Channels;

    /// <summary>Size of all pixels in bytes (samples x 1 or 4).</summary>
    public long ByteSize => SampleCount * (PixelType == PixelType.F32 ? 4 : 1);

    /// <summary>True once <see cref="Dispose"/> has run.</summary>
    public bool IsDisposed => _handle.IsClosed;

    /// <summary>A new image of the given shape, all zero.</summary>
    /// <param name="width">Pixels, &gt; 0.</param>
    /// <param name="height">Pixels, &gt; 0.</param>
    /// <param name="channels">1, 3 (RGB) or 4 (RGBA).</param>
    /// <param name="type">Sample type.</param>
    /// <exception cref="ProbeToolArgumentException">A size or the channel count is out of range.</exception>
    public static NativeImage Create(int width, int height, int channels, PixelType type)
    {
        Status.Check(NativeMethods.pt_image_create(width, height, channels, (PtPixelType)type, out var h));
        return Adopt(h);
    }

    /// <summary>
    /// Loads a PNG/JPEG (8-bit, 1 or 3 channels as stored) or an OpenEXR file (float RGB, any
    /// compression, DWAB included). EXR values are sanitised (see <see cref="LoadReport"/>).
    /// </summary>
    /// <exception cref="ProbeToolIOException">The file cannot be opened or read.</exception>
    /// <exception cref="ProbeToolFormatException">The file is not an image this plugin reads.</exception>
    public static NativeImage Load(string path) => Load(path, out _);

    /// <inheritdoc cref="Load(string)"/>
    /// <param name="path">File path; the format comes from the file's content/extension.</param>
    /// <param name="report">What was changed to make every value finite and non-negative.</param>
    public static unsafe NativeImage Load(string path, out LoadReport report)
    {
        ArgumentNullException.ThrowIfNull(path);
        var r = PtLoadReport.Create();
        Status.Check(NativeMethods.pt_image_load(path, &r, out var h));
        report = new LoadReport(r.negative_count, r.nan_count, r.inf_count, r.most_negative);
        return Adopt(h);
    }

    /// <summary>
    /// Saves by extension: <c>.png</c> (U8, 1/3/4 channels) or <c>.exr</c> (F32, 1/3/4 channels,
    /// half floats with ZIP compression unless <paramref name="exrFloat32"/>).
    /// </summary>
    /// <exception cref="ProbeToolArgumentException">The type does not suit the extension, or a value does not fit (the message names the first bad pixel).</exception>
    /// <exception cref="ProbeToolIOException">The file cannot be written.</exception>
    public void Save(string path, bool exrFloat32 = false)
    {
        ArgumentNullException.ThrowIfNull(path);
        Status.Check(NativeMethods.pt_image_save(Handle, path, exrFloat32 ? 1 : 0));
    }

    /// <summary>All pixels as raw bytes (row-major, interleaved; floats in machine byte order).</summary>
    public byte[] ReadBytes()
    {
        var buffer = new byte[checked((int)ByteSize)];
        ReadBytes(buffer);
        return buffer;
    }

    /// <summary>Copies all pixels as raw bytes into <paramref name="destination"/>.</summary>
    /// <exception cref="BufferTooSmallException">The span is smaller than <see cref="ByteSize"/>.</exception>
    public unsafe void ReadBytes(Span<byte> destination)
    {
        fixed (byte* p = destination)
            Status.Check(NativeMethods.pt_image_read_pixels(Handle, p, (nuint)destination.Length));
    }

    /// <summary>
    /// The paper's sphere maps for the camera rotation of <paramref name="T_cm"/> (<c>pt_camera_sphere_maps</c>): the
    /// mirror ball's radiance from <paramref name="env"/> and irradiance / pi from the E(n) map <paramref name="irradiance"/>.
    /// </summary>
    public static unsafe (NativeImage Mirror, NativeImage Diffuse) CameraSphereMaps(NativeImage env, NativeImage irradiance, Pose T_cm, int size)
    {
        ArgumentNullException.ThrowIfNull(env);
        ArgumentNullException.ThrowIfNull(irradiance);
        var p = T_cm.ToNative();
        Status.Check(NativeMethods.pt_camera_sphere_maps(env.Handle, irradiance.Handle, &p, size, out var m, out var d));
        return (Adopt(m), Adopt(d));
    }

    /// <summary>All samples of an F32 image (row-major, interleaved).</summary>
    /// <exception cref="InvalidOperationException">The image is 8-bit.</exception>
    public float[] ReadFloats()
    {
        RequireType(PixelType.F32);
        var buffer = new float[checked((int)SampleCount)];
        ReadBytes(MemoryMarshal.AsBytes(buffer.AsSpan()));
        return buffer;
    }

    /// <summary>Overwrites all pixels from raw bytes; the span must hold exactly <see cref="ByteSize"/> bytes.</summary>
    /// <exception cref="ProbeToolArgumentException">The size is not the image's byte size.</exception>
    public unsafe void WriteBytes(ReadOnlySpan<byte> source)
    {
        fixed (byte* p = source)
            Status.Check(NativeMethods.pt_image_write_pixels(Handle, p, (nuint)source.Length));
    }

    /// <summary>Overwrites all samples of an F32 image; exactly <see cref="SampleCount"/> floats.</summary>
    /// <exception cref="InvalidOperationException">The image is 8-bit.</exception>
    /// <exception cref="ProbeToolArgumentException">The count is not the image's sample count.</exception>
    public void WriteFloats(ReadOnlySpan<float> source)
    {
        RequireType(PixelType.F32);
        WriteBytes(MemoryMarshal.AsBytes(source));
    }

    private void RequireType(PixelType type)
    {
        ObjectDisposedException.ThrowIf(_handle.IsClosed, this);
        if (PixelType != type)
            throw new InvalidOperationException($"the image is {PixelType}, not {type}");
    }

    /// <inheritdoc/>
    public override string ToString() => $"NativeImage {Width}x{Height}x{Channels} {PixelType}";

    /// <summary>Frees the native image. Safe to call more than once.</summary>
    public void Dispose() => _handle.Dispose();
}
