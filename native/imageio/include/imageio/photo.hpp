#pragma once
// Photographs as cameras and phones write them: JPEG, PNG, TIFF (8/16-bit) and camera RAW
// (DNG, CR2, NEF, ARW) with their EXIF. The one owner of these formats; everything that reads a
// frame or a photo comes through here (load_image routes its 8-bit formats to read_photo).
// EXIF through exiv2 for every format that carries it, LibRaw's own metadata for RAW where
// exiv2 lacks a field. Every refusal is a pt::Error naming the file and what is wrong.
#include <opencv2/core.hpp>
#include <cstdint>
#include <optional>
#include <string>

namespace pt {

// What a photo's EXIF (or, for RAW, LibRaw) says. A field is present when it holds a value
// (std::optional); absent fields were not in the file, or held a value that makes no sense
// (zero or negative exposure, ISO, f-number or focal length).
struct PhotoMetadata {
    std::optional<double> exposure_s;          // ExposureTime, seconds
    std::optional<double> iso;                 // ISOSpeedRatings (PhotographicSensitivity)
    std::optional<double> gain;                // iso / 100: ISO 100 is gain 1 (docs/formats.md)
    std::optional<double> f_number;            // FNumber
    std::optional<double> focal_length_mm;     // FocalLength, the lens's real focal length
    std::optional<double> focal_length_35mm;   // FocalLengthIn35mmFilm (35 mm equivalent)
    // FocalPlaneX/YResolution converted to pixels per millimetre of the sensor.
    std::optional<double> focal_plane_px_per_mm_x, focal_plane_px_per_mm_y;
    // Sensor size in mm: the EXIF image width/height (PixelX/YDimension, else the decoded size)
    // divided by the focal-plane resolution. Only when EXIF has the focal-plane resolution.
    std::optional<double> sensor_width_mm, sensor_height_mm;
    std::optional<std::string> make, model;    // Make, Model (trimmed)
    std::optional<int> orientation;            // EXIF Orientation 1..8 (1 = as stored)
    // Why the metadata could not be read although the pixels could (empty when it could).
    std::string metadata_error;
};

enum class PhotoFormat { Jpeg, Png, Tiff, Raw };
const char* photo_format_name(PhotoFormat format);  // "jpeg", "png", "tiff", "raw"

struct PhotoReadOptions {
    // Refuse images with more pixels than this before decoding (a forged header must not
    // allocate gigabytes). 400 Mpx holds every camera sold today.
    int64_t max_pixels = 400'000'000;
    // Turn the pixels as EXIF Orientation says (what a viewer shows). Off: the sensor's layout.
    bool apply_orientation = false;
    // RAW only: LibRaw's half-size decode (one pixel per 2x2 Bayer block, 4x faster).
    bool raw_half_size = false;
};

// What a photo holds, without its pixels where the format allows (PNG, TIFF, JPEG read only
// their headers; RAW is opened, not unpacked).
struct PhotoInfo {
    PhotoFormat format = PhotoFormat::Jpeg;
    int width = 0, height = 0;  // of the image read_photo returns with default options
    int channels = 0;           // 1 (grey), 3 (RGB) or 4 (RGBA)
    int bits = 0;               // 8 or 16 per channel
    bool linear = false;        // values proportional to radiance (RAW): no response curve needed
    PhotoMetadata metadata;
};

struct Photo {
    // RGB(A) order or grey, row 0 the top row. CV_8U or CV_16U. RAW: CV_16UC3, linear,
    // full scale 65535 = the sensor's white level (after black subtraction and camera white
    // balance, in linear sRGB primaries).
    cv::Mat image;
    PhotoInfo info;
};

// Reads a photograph and its metadata. The format is recognised from the file's content
// (not its extension; a mismatch is an error naming both). Throws pt::Error (IO: missing or
// unreadable; Format: corrupt, truncated, empty, unsupported, or too large).
Photo read_photo(const std::string& path, const PhotoReadOptions& options = {});

// Header and metadata only, without decoding the pixels.
PhotoInfo read_photo_info(const std::string& path, const PhotoReadOptions& options = {});

// The exposure of a frame whose list (frames.json) may leave it out. Each field separately:
// the list's value when given, else the photo's EXIF (ExposureTime; gain = ISO / 100), else,
// for the gain only, 1. Throws pt::Error (Format) naming `where` (e.g. "frames.json:
// frames[3].exposure_s") and `file` when neither the list nor EXIF gives an exposure time.
struct FrameExposure {
    double exposure_s = 0, gain = 1;
    bool exposure_from_exif = false, gain_from_exif = false;
};
FrameExposure frame_exposure(const std::string& file, const std::string& where, std::optional<double> listed_exposure_s,
                             std::optional<double> listed_gain, const PhotoMetadata& exif);

// Writes 8-bit RGB (CV_8UC3, RGB order) as a JPEG through OpenCV's encoder, with EXIF written
// through exiv2: ExposureTime, ISOSpeedRatings, FNumber, FocalLength, FocalLengthIn35mmFilm,
// Make, Model, Orientation (the fields of `metadata` that are present; gain is written as
// ISO = 100 * gain when iso is absent). quality 1..100.
void write_jpeg(const std::string& path, const cv::Mat& rgb8, int quality, const PhotoMetadata& metadata = {});

// How write_dng stores the pixels: three samples per pixel (LinearRaw), or one per pixel
// through an RGGB Bayer mosaic (CFA, PhotometricInterpretation 32803) as most cameras do, so
// that LibRaw demosaics it.
enum class DngLayout { LinearRaw, BayerRggb };

// A DNG for tests and round trips, written with libtiff: 16 bits per sample, DNGVersion 1.4, a
// colour matrix that makes the camera space linear sRGB, neutral white balance, black 0, white
// 65535, and the EXIF (exposure time, ISO, f-number, focal length, make, model) that
// `metadata` holds. `linear16` is CV_16UC3 in RGB order (Bayer: sampled at each site's colour;
// even width and height).
void write_dng(const std::string& path, const cv::Mat& linear16, const PhotoMetadata& metadata = {},
               DngLayout layout = DngLayout::LinearRaw);

}  // namespace pt
