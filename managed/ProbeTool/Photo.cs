using System.Text;
using ProbeTool.Interop;

namespace ProbeTool;

/// <summary>The container of a photograph (<c>pt_photo_format</c>).</summary>
public enum PhotoFormat
{
    /// <summary>JPEG (8-bit).</summary>
    Jpeg = 0,
    /// <summary>PNG (8- or 16-bit).</summary>
    Png = 1,
    /// <summary>TIFF (8- or 16-bit).</summary>
    Tiff = 2,
    /// <summary>Camera RAW (DNG, CR2, NEF, ARW, ...) decoded linear by LibRaw.</summary>
    Raw = 3,
}

/// <summary>
/// What a photo's EXIF (exiv2; LibRaw's own parse for RAW where EXIF lacks a field) says.
/// A null field was not in the file (<c>pt_photo_metadata</c>'s has_ flag was 0).
/// </summary>
public sealed record PhotoMetadata
{
    /// <summary>ExposureTime, seconds.</summary>
    public double? ExposureS { get; init; }
    /// <summary>ISOSpeedRatings.</summary>
    public double? Iso { get; init; }
    /// <summary>Iso / 100 (ISO 100 is gain 1), as frames.json's gain.</summary>
    public double? Gain { get; init; }
    /// <summary>FNumber.</summary>
    public double? FNumber { get; init; }
    /// <summary>FocalLength, mm (the lens's real focal length).</summary>
    public double? FocalLengthMm { get; init; }
    /// <summary>FocalLengthIn35mmFilm, mm.</summary>
    public double? FocalLength35mm { get; init; }
    /// <summary>FocalPlaneXResolution in pixels per mm of the sensor.</summary>
    public double? FocalPlanePxPerMmX { get; init; }
    /// <summary>FocalPlaneYResolution in pixels per mm of the sensor.</summary>
    public double? FocalPlanePxPerMmY { get; init; }
    /// <summary>Sensor width, mm: the image width over the focal-plane resolution.</summary>
    public double? SensorWidthMm { get; init; }
    /// <summary>Sensor height, mm.</summary>
    public double? SensorHeightMm { get; init; }
    /// <summary>EXIF Orientation 1..8 (1: as stored).</summary>
    public int? Orientation { get; init; }
    /// <summary>Make.</summary>
    public string? Make { get; init; }
    /// <summary>Model.</summary>
    public string? Model { get; init; }

    internal static unsafe PhotoMetadata FromNative(PtPhotoMetadata m)
    {
        static double? D(int has, double v) => has != 0 ? v : null;
        static string? Text(int has, byte* p)
        {
            if (has == 0) return null;
            int n = new ReadOnlySpan<byte>(p, PtPhotoMetadata.TextCapacity).IndexOf((byte)0);
            return Encoding.UTF8.GetString(p, n >= 0 ? n : PtPhotoMetadata.TextCapacity);
        }
        return new PhotoMetadata
        {
            ExposureS = D(m.has_exposure_s, m.exposure_s),
            Iso = D(m.has_iso, m.iso),
            Gain = D(m.has_gain, m.gain),
            FNumber = D(m.has_f_number, m.f_number),
            FocalLengthMm = D(m.has_focal_length_mm, m.focal_length_mm),
            FocalLength35mm = D(m.has_focal_length_35mm, m.focal_length_35mm),
            FocalPlanePxPerMmX = D(m.has_focal_plane_px_per_mm_x, m.focal_plane_px_per_mm_x),
            FocalPlanePxPerMmY = D(m.has_focal_plane_px_per_mm_y, m.focal_plane_px_per_mm_y),
            SensorWidthMm = D(m.has_sensor_width_mm, m.sensor_width_mm),
            SensorHeightMm = D(m.has_sensor_height_mm, m.sensor_height_mm),
            Orientation = m.has_orientation != 0 ? m.orientation : null,
            Make = Text(m.has_make, m.make),
            Model = Text(m.has_model, m.model),
        };
    }

    internal unsafe PtPhotoMetadata ToNative()
    {
        var m = new PtPhotoMetadata { struct_size = (uint)sizeof(PtPhotoMetadata) };
        static void Put(double? v, ref int has, ref double value) { has = v.HasValue ? 1 : 0; value = v ?? 0; }
        Put(ExposureS, ref m.has_exposure_s, ref m.exposure_s);
        Put(Iso, ref m.has_iso, ref m.iso);
        Put(Gain, ref m.has_gain, ref m.gain);
        Put(FNumber, ref m.has_f_number, ref m.f_number);
        Put(FocalLengthMm, ref m.has_focal_length_mm, ref m.focal_length_mm);
        Put(FocalLength35mm, ref m.has_focal_length_35mm, ref m.focal_length_35mm);
        Put(FocalPlanePxPerMmX, ref m.has_focal_plane_px_per_mm_x, ref m.focal_plane_px_per_mm_x);
        Put(FocalPlanePxPerMmY, ref m.has_focal_plane_px_per_mm_y, ref m.focal_plane_px_per_mm_y);
        Put(SensorWidthMm, ref m.has_sensor_width_mm, ref m.sensor_width_mm);
        Put(SensorHeightMm, ref m.has_sensor_height_mm, ref m.sensor_height_mm);
        m.has_orientation = Orientation.HasValue ? 1 : 0;
        m.orientation = Orientation ?? 0;
        static void Text(string? s, ref int has, byte* dest)
        {
            has = s is null ? 0 : 1;
            if (s is null) return;
            byte[] utf8 = Encoding.UTF8.GetBytes(s);
            if (utf8.Length >= PtPhotoMetadata.TextCapacity)
                throw new ArgumentException($"{s}: longer than {PtPhotoMetadata.TextCapacity - 1} UTF-8 bytes, which EXIF Make/Model hold here");
            utf8.CopyTo(new Span<byte>(dest, PtPhotoMetadata.TextCapacity));
        }
        Text(Make, ref m.has_make, m.make);
        Text(Model, ref m.has_model, m.model);
        return m;
    }
}

/// <summary>
/// Options of <see cref="Photo.ReadInfo"/> and <see cref="Photo.Load"/> (<c>pt_photo_options</c>).
/// </summary>
public sealed record PhotoReadOptions
{
    private static readonly PtPhotoOptions D = Defaults();

    private static unsafe PtPhotoOptions Defaults()
    {
        PtPhotoOptions o;
        NativeMethods.pt_photo_options_defaults(&o);
        return o;
    }

    /// <summary>Refuse images with more pixels before decoding (a forged header must not allocate gigabytes).</summary>
    public long MaxPixels { get; init; } = D.max_pixels;
    /// <summary>Turn the pixels as EXIF Orientation says (what a viewer shows); false: as stored.</summary>
    public bool ApplyOrientation { get; init; } = D.apply_orientation != 0;
    /// <summary>RAW only: half-size decode, one pixel per 2x2 Bayer block.</summary>
    public bool RawHalfSize { get; init; } = D.raw_half_size != 0;

    internal unsafe PtPhotoOptions ToNative() => new()
    {
        struct_size = (uint)sizeof(PtPhotoOptions),
        max_pixels = MaxPixels,
        apply_orientation = ApplyOrientation ? 1 : 0,
        raw_half_size = RawHalfSize ? 1 : 0,
    };
}

/// <summary>What a photo holds (<c>pt_photo_info</c>).</summary>
/// <param name="Format">The container.</param>
/// <param name="Width">Width of the image <see cref="Photo.Load"/> gives with the same options.</param>
/// <param name="Height">Its height.</param>
/// <param name="Channels">1 (grey), 3 (RGB) or 4 (RGBA).</param>
/// <param name="Bits">8 or 16 per channel as stored.</param>
/// <param name="Linear">Values proportional to radiance (RAW): no response curve is needed.</param>
/// <param name="Metadata">The EXIF fields present.</param>
public sealed record PhotoInfo(PhotoFormat Format, int Width, int Height, int Channels, int Bits, bool Linear, PhotoMetadata Metadata)
{
    internal static PhotoInfo FromNative(PtPhotoInfo i) =>
        new((PhotoFormat)i.format, i.width, i.height, i.channels, i.bits, i.linear != 0, PhotoMetadata.FromNative(i.metadata));
}

/// <summary>
/// Photographs as cameras and phones write them: JPEG, PNG, TIFF (8/16-bit) and camera RAW
/// (DNG, CR2, NEF, ARW, decoded linear), with their EXIF. Refusals (missing, empty,
/// truncated, corrupt, oversized, content that is not what the extension says) throw
/// <see cref="ProbeToolIOException"/> or <see cref="ProbeToolFormatException"/>, whose message names the file.
/// </summary>
public static class Photo
{
    /// <summary>Format, size and metadata without decoding the pixels.</summary>
    public static unsafe PhotoInfo ReadInfo(string path, PhotoReadOptions? options = null)
    {
        ArgumentNullException.ThrowIfNull(path);
        var o = (options ?? new PhotoReadOptions()).ToNative();
        var info = new PtPhotoInfo { struct_size = (uint)sizeof(PtPhotoInfo) };
        Status.Check(NativeMethods.pt_photo_info_read(path, &o, &info));
        return PhotoInfo.FromNative(info);
    }

    /// <summary>
    /// Decodes a photo: 8-bit files as <see cref="PixelType.U8"/> codes; 16-bit files and RAW as
    /// <see cref="PixelType.F32"/>, value = code / 65535 (RAW: linear, 1 = the sensor's white level).
    /// </summary>
    public static unsafe NativeImage Load(string path, out PhotoInfo info, PhotoReadOptions? options = null)
    {
        ArgumentNullException.ThrowIfNull(path);
        var o = (options ?? new PhotoReadOptions()).ToNative();
        var i = new PtPhotoInfo { struct_size = (uint)sizeof(PtPhotoInfo) };
        Status.Check(NativeMethods.pt_photo_load(path, &o, out var handle, &i));
        info = PhotoInfo.FromNative(i);
        return NativeImage.Adopt(handle);
    }

    /// <summary>Writes an 8-bit RGB image as a JPEG (quality 1..100) with the EXIF fields of <paramref name="metadata"/> that are set.</summary>
    public static unsafe void WriteJpeg(NativeImage rgb8, string path, int quality, PhotoMetadata? metadata = null)
    {
        ArgumentNullException.ThrowIfNull(rgb8);
        ArgumentNullException.ThrowIfNull(path);
        var m = (metadata ?? new PhotoMetadata()).ToNative();
        Status.Check(NativeMethods.pt_photo_write_jpeg(rgb8.Handle, path, quality, &m));
    }

    /// <summary>Writes a float RGB image of linear values in [0,1] as a DNG (LinearRaw, 16-bit) with EXIF.</summary>
    public static unsafe void WriteDng(NativeImage linearRgb, string path, PhotoMetadata? metadata = null)
    {
        ArgumentNullException.ThrowIfNull(linearRgb);
        ArgumentNullException.ThrowIfNull(path);
        var m = (metadata ?? new PhotoMetadata()).ToNative();
        Status.Check(NativeMethods.pt_photo_write_dng(linearRgb.Handle, path, &m));
    }
}
