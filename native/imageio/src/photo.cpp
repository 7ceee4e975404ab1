// Photographs: JPEG through libjpeg (so a truncated file is an error, not grey rows), PNG and
// TIFF through OpenCV, camera RAW through LibRaw; EXIF through exiv2; DNG written with libtiff.
#include "imageio/photo.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/opencv_io.hpp"

#include <exiv2/exiv2.hpp>
#include <libraw/libraw.h>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_/IMWRITE_ constants; the code is in libprobetool_cvio.so
#include <opencv2/imgproc.hpp>
#include <tiffio.h>

#include <csetjmp>
#include <cstdarg>
#include <cstdio>
#include <jpeglib.h>
#include <jerror.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <numeric>
#include <vector>

namespace pt {
namespace fs = std::filesystem;
namespace {

// The biggest file read into memory: a 400 Mpx 16-bit RGB TIFF is 2.4 GB; beyond that the
// header is lying or the file is not a photo.
constexpr uintmax_t kMaxFileBytes = uintmax_t(3) << 30;

std::string lower_extension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    return ext;
}

bool is_raw_extension(const std::string& ext) {
    static const char* raws[] = {".dng", ".cr2", ".cr3", ".crw", ".nef", ".nrw", ".arw", ".srf", ".sr2", ".orf",
                                 ".rw2", ".raf", ".pef", ".srw", ".raw", ".rwl", ".3fr", ".iiq", ".erf", ".mrw"};
    return std::any_of(std::begin(raws), std::end(raws), [&](const char* r) { return ext == r; });
}

// What the extension promises, or nothing for an extension we do not know (then the content decides).
std::optional<PhotoFormat> format_of_extension(const std::string& ext) {
    if (ext == ".jpg" || ext == ".jpeg" || ext == ".jpe") return PhotoFormat::Jpeg;
    if (ext == ".png") return PhotoFormat::Png;
    if (ext == ".tif" || ext == ".tiff") return PhotoFormat::Tiff;
    if (is_raw_extension(ext)) return PhotoFormat::Raw;
    return std::nullopt;
}

std::vector<unsigned char> read_file(const std::string& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) fail(Status::IO, path + ": no such file");
    if (fs::is_directory(path, ec)) fail(Status::IO, path + ": is a folder, not a photo");
    const uintmax_t size = fs::file_size(path, ec);
    if (ec) fail(Status::IO, path + ": cannot read its size: " + ec.message());
    if (size == 0) fail(Status::Format, path + ": empty file (0 bytes)");
    if (size > kMaxFileBytes) fail(Status::Format, path + ": " + std::to_string(size) + " bytes is more than a photo read here may hold (3 GiB)");
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(Status::IO, path + ": cannot open for reading");
    std::vector<unsigned char> bytes(static_cast<size_t>(size));
    if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size)))
        fail(Status::IO, path + ": cannot read all " + std::to_string(size) + " bytes");
    return bytes;
}

// Only the first bytes: RAW files are opened by LibRaw itself, and the header is all the
// format sniffing needs.
std::vector<unsigned char> read_head(const std::string& path, size_t n) {
    std::error_code ec;
    if (!fs::exists(path, ec)) fail(Status::IO, path + ": no such file");
    if (fs::is_directory(path, ec)) fail(Status::IO, path + ": is a folder, not a photo");
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(Status::IO, path + ": cannot open for reading");
    std::vector<unsigned char> head(n);
    in.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(n));
    head.resize(static_cast<size_t>(in.gcount()));
    if (head.empty()) fail(Status::Format, path + ": empty file (0 bytes)");
    return head;
}

bool starts_with(const std::vector<unsigned char>& b, std::initializer_list<unsigned char> magic) {
    if (b.size() < magic.size()) return false;
    return std::equal(magic.begin(), magic.end(), b.begin());
}

std::string hex_head(const std::vector<unsigned char>& b) {
    std::string s;
    char buf[4];
    for (size_t i = 0; i < std::min<size_t>(8, b.size()); ++i) {
        std::snprintf(buf, sizeof buf, "%02x", b[i]);
        s += (i ? " " : "") + std::string(buf);
    }
    return s;
}

bool tiff_magic(const std::vector<unsigned char>& b) {
    return starts_with(b, {'I', 'I', 42, 0}) || starts_with(b, {'M', 'M', 0, 42}) || starts_with(b, {'I', 'I', 43, 0}) ||
           starts_with(b, {'M', 'M', 0, 43});
}

// The raw formats that are not TIFF inside: Fujifilm, Olympus, Panasonic, Canon CRW/CR3.
bool raw_magic(const std::vector<unsigned char>& b) {
    static const char fuji[] = "FUJIFILM";
    if (b.size() >= 8 && std::equal(fuji, fuji + 8, b.begin())) return true;
    if (starts_with(b, {'I', 'I', 'R', 'O'}) || starts_with(b, {'I', 'I', 'R', 'S'}) || starts_with(b, {'I', 'I', 'U', 0})) return true;
    if (b.size() >= 14 && b[6] == 'H' && b[7] == 'E' && b[8] == 'A' && b[9] == 'P' && b[10] == 'C' && b[11] == 'C' && b[12] == 'D') return true;
    if (b.size() >= 12 && b[4] == 'f' && b[5] == 't' && b[6] == 'y' && b[7] == 'p' && b[8] == 'c' && b[9] == 'r' && b[10] == 'x') return true;
    return false;
}

// The format the content says, checked against what the extension promises.
PhotoFormat sniff_format(const std::string& path, const std::vector<unsigned char>& head) {
    const std::string ext = lower_extension(path);
    const std::optional<PhotoFormat> promised = format_of_extension(ext);
    std::optional<PhotoFormat> found;
    if (starts_with(head, {0xFF, 0xD8, 0xFF})) found = PhotoFormat::Jpeg;
    else if (starts_with(head, {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A})) found = PhotoFormat::Png;
    else if (tiff_magic(head)) {
        // TIFF is also the container of most RAW formats (DNG, CR2, NEF, ARW): the extension tells.
        found = promised == PhotoFormat::Raw ? PhotoFormat::Raw : PhotoFormat::Tiff;
    } else if (raw_magic(head)) found = PhotoFormat::Raw;
    if (!found)
        fail(Status::Format, path + ": not a photo ProbeTool reads (JPEG, PNG, TIFF or camera RAW); the file starts with bytes " +
                                 hex_head(head) + (head.size() < 8 ? " and is only " + std::to_string(head.size()) + " bytes long" : ""));
    if (promised && *promised != *found)
        fail(Status::Format, path + ": the extension says " + photo_format_name(*promised) + " but the content is " +
                                 photo_format_name(*found) + " (rename the file or re-export it)");
    return *found;
}

void check_size(const std::string& path, int64_t width, int64_t height, const PhotoReadOptions& options) {
    if (width <= 0 || height <= 0)
        fail(Status::Format, path + ": the header gives a size of " + std::to_string(width) + "x" + std::to_string(height) + " pixels");
    if (width > (int64_t(1) << 30) || height > (int64_t(1) << 30) || width * height > options.max_pixels)
        fail(Status::Format, path + ": the header gives " + std::to_string(width) + "x" + std::to_string(height) +
                                 " pixels, more than the " + std::to_string(options.max_pixels / 1000000) +
                                 " Mpx a photo may have here (PhotoReadOptions::max_pixels); corrupt or forged header");
}

// ------------------------------------------------------------------ EXIF (exiv2)

void init_exiv2() {
    static std::once_flag once;
    std::call_once(once, [] {
        Exiv2::XmpParser::initialize();  // the XMP toolkit is not thread-safe before this
        Exiv2::LogMsg::setLevel(Exiv2::LogMsg::mute);  // warnings go into metadata_error, not stderr
    });
}

std::optional<double> positive(double v) {
    if (std::isfinite(v) && v > 0) return v;
    return std::nullopt;
}

std::optional<double> number(const Exiv2::ExifData& exif, Exiv2::ExifData::const_iterator it) {
    if (it == exif.end() || it->count() == 0) return std::nullopt;
    // Rationals in double precision (toFloat would round 1/250 to a float's 7 digits).
    const Exiv2::TypeId type = it->typeId();
    if (type == Exiv2::unsignedRational || type == Exiv2::signedRational) {
        const Exiv2::Rational r = it->toRational(0);
        if (r.second == 0) return std::nullopt;
        const double num = type == Exiv2::unsignedRational ? static_cast<double>(static_cast<uint32_t>(r.first)) : r.first;
        const double den = type == Exiv2::unsignedRational ? static_cast<double>(static_cast<uint32_t>(r.second)) : r.second;
        return positive(num / den);
    }
    return positive(static_cast<double>(it->toFloat(0)));
}

std::optional<double> number(const Exiv2::ExifData& exif, const char* key) {
    return number(exif, exif.findKey(Exiv2::ExifKey(key)));
}

std::optional<std::string> text(const Exiv2::ExifData& exif, Exiv2::ExifData::const_iterator it) {
    if (it == exif.end()) return std::nullopt;
    std::string s = it->toString();
    const auto end = s.find('\0');
    if (end != std::string::npos) s.resize(end);
    const auto a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
    if (a == std::string::npos) return std::nullopt;
    return s.substr(a, b - a + 1);
}

// Millimetres per FocalPlaneResolutionUnit (EXIF: 2 inch, 3 cm; TIFF/EP and DNG: 4 mm, 5 um).
std::optional<double> mm_per_resolution_unit(const Exiv2::ExifData& exif) {
    const auto it = exif.findKey(Exiv2::ExifKey("Exif.Photo.FocalPlaneResolutionUnit"));
    const long unit = it == exif.end() || it->count() == 0 ? 2 : it->toLong(0);  // EXIF's default is inches
    switch (unit) {
    case 2: return 25.4;
    case 3: return 10.0;
    case 4: return 1.0;
    case 5: return 0.001;
    default: return std::nullopt;
    }
}

PhotoMetadata metadata_from_exif(const Exiv2::ExifData& exif, int width, int height) {
    PhotoMetadata m;
    m.exposure_s = number(exif, Exiv2::exposureTime(exif));
    m.iso = number(exif, Exiv2::isoSpeed(exif));
    // exiv2 reads the EXIF 2.3 sensitivity tags only when SensitivityType names one; writers
    // that leave SensitivityType out still mean ISO by them.
    for (const char* key : {"Exif.Photo.ISOSpeed", "Exif.Photo.RecommendedExposureIndex", "Exif.Photo.StandardOutputSensitivity"})
        if (!m.iso) m.iso = number(exif, key);
    m.f_number = number(exif, Exiv2::fNumber(exif));
    m.focal_length_mm = number(exif, Exiv2::focalLength(exif));
    m.focal_length_35mm = number(exif, "Exif.Photo.FocalLengthIn35mmFilm");
    m.make = text(exif, Exiv2::make(exif));
    m.model = text(exif, Exiv2::model(exif));
    const auto orient = exif.findKey(Exiv2::ExifKey("Exif.Image.Orientation"));
    if (orient != exif.end() && orient->count() > 0) {
        const long o = orient->toLong(0);
        if (o >= 1 && o <= 8) m.orientation = static_cast<int>(o);
    }
    const auto unit_mm = mm_per_resolution_unit(exif);
    const auto rx = number(exif, "Exif.Photo.FocalPlaneXResolution"), ry = number(exif, "Exif.Photo.FocalPlaneYResolution");
    if (unit_mm && rx) m.focal_plane_px_per_mm_x = *rx / *unit_mm;
    if (unit_mm && ry) m.focal_plane_px_per_mm_y = *ry / *unit_mm;
    // The focal-plane resolution refers to the image EXIF describes (PixelX/YDimension).
    const double w = number(exif, "Exif.Photo.PixelXDimension").value_or(width);
    const double h = number(exif, "Exif.Photo.PixelYDimension").value_or(height);
    if (m.focal_plane_px_per_mm_x && w > 0) m.sensor_width_mm = w / *m.focal_plane_px_per_mm_x;
    if (m.focal_plane_px_per_mm_y && h > 0) m.sensor_height_mm = h / *m.focal_plane_px_per_mm_y;
    if (m.iso) m.gain = *m.iso / 100.0;
    return m;
}

// Never throws: a photo whose pixels decode but whose EXIF is damaged keeps its pixels.
PhotoMetadata read_exif(const std::string& path, const unsigned char* bytes, size_t size, int width, int height) {
    init_exiv2();
    try {
        Exiv2::Image::AutoPtr image = bytes ? Exiv2::ImageFactory::open(bytes, static_cast<long>(size)) : Exiv2::ImageFactory::open(path);
        if (!image.get()) {
            PhotoMetadata m;
            m.metadata_error = "exiv2 does not know this format";
            return m;
        }
        image->readMetadata();
        return metadata_from_exif(image->exifData(), width, height);
    } catch (const std::exception& e) {
        PhotoMetadata m;
        m.metadata_error = std::string("exiv2: ") + e.what();
        return m;
    }
}

// ------------------------------------------------------------------ JPEG (libjpeg)

struct JpegError {
    jpeg_error_mgr mgr;
    std::jmp_buf jump;
    int fatal_code = 0;
    int truncation_code = 0;  // JWRN_JPEG_EOF or JWRN_HIT_MARKER: the data ended early
    char message[JMSG_LENGTH_MAX] = {0};
};

void jpeg_fatal(j_common_ptr cinfo) {
    auto* err = reinterpret_cast<JpegError*>(cinfo->err);
    err->fatal_code = err->mgr.msg_code;
    (*cinfo->err->format_message)(cinfo, err->message);
    std::longjmp(err->jump, 1);
}

void jpeg_message(j_common_ptr cinfo, int level) {
    auto* err = reinterpret_cast<JpegError*>(cinfo->err);
    if (level >= 0) return;  // trace messages
    if (err->mgr.msg_code == JWRN_JPEG_EOF || err->mgr.msg_code == JWRN_HIT_MARKER) {
        if (!err->truncation_code) {
            err->truncation_code = err->mgr.msg_code;
            (*cinfo->err->format_message)(cinfo, err->message);
        }
    }
    ++err->mgr.num_warnings;
}

struct JpegHeader {
    int width = 0, height = 0, components = 0;
};

// The C library long-jumps out on a fatal error, so this function holds no C++ object whose
// destructor the jump would skip; it reports through plain values.
bool jpeg_decode_c(const unsigned char* bytes, size_t size, bool decode, int64_t max_pixels, JpegError& err, JpegHeader& header,
                   cv::Mat* out) {
    jpeg_decompress_struct cinfo;
    cinfo.err = jpeg_std_error(&err.mgr);
    err.mgr.error_exit = jpeg_fatal;
    err.mgr.emit_message = jpeg_message;
    if (setjmp(err.jump)) {
        jpeg_destroy_decompress(&cinfo);
        return false;
    }
    jpeg_create_decompress(&cinfo);
    jpeg_mem_src(&cinfo, bytes, static_cast<unsigned long>(size));
    jpeg_read_header(&cinfo, TRUE);
    header.width = static_cast<int>(cinfo.image_width);
    header.height = static_cast<int>(cinfo.image_height);
    header.components = cinfo.num_components;
    if (!decode || int64_t(header.width) * header.height > max_pixels || (header.components != 1 && header.components != 3)) {
        jpeg_destroy_decompress(&cinfo);
        return true;
    }
    cinfo.out_color_space = header.components == 1 ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_start_decompress(&cinfo);
    out->create(static_cast<int>(cinfo.output_height), static_cast<int>(cinfo.output_width), header.components == 1 ? CV_8UC1 : CV_8UC3);
    while (cinfo.output_scanline < cinfo.output_height) {
        JSAMPROW row = out->ptr<unsigned char>(static_cast<int>(cinfo.output_scanline));
        jpeg_read_scanlines(&cinfo, &row, 1);
    }
    jpeg_finish_decompress(&cinfo);
    jpeg_destroy_decompress(&cinfo);
    return true;
}

JpegHeader jpeg_read(const std::string& path, const std::vector<unsigned char>& bytes, const PhotoReadOptions& options, cv::Mat* out) {
    JpegError err;
    JpegHeader header;
    const bool ok = jpeg_decode_c(bytes.data(), bytes.size(), out != nullptr, options.max_pixels, err, header, out);
    if (!ok) fail(Status::Format, path + ": corrupt JPEG (libjpeg: " + err.message + ")");
    check_size(path, header.width, header.height, options);
    if (header.components != 1 && header.components != 3)
        fail(Status::Format, path + ": a JPEG of " + std::to_string(header.components) + " colour components (CMYK?) is not read here; only grey or RGB");
    if (err.truncation_code) fail(Status::Format, path + ": truncated JPEG, the image data ends early (libjpeg: " + err.message + ")");
    return header;
}

// ------------------------------------------------------------------ PNG and TIFF (OpenCV)

// The PNG header: IHDR is the first chunk, at a fixed place (PNG spec 11.2.2).
void png_header(const std::string& path, const std::vector<unsigned char>& b, PhotoInfo& info) {
    if (b.size() < 33 || !(b[12] == 'I' && b[13] == 'H' && b[14] == 'D' && b[15] == 'R'))
        fail(Status::Format, path + ": truncated PNG (no IHDR header chunk)");
    auto be32 = [&](size_t at) { return (uint32_t(b[at]) << 24) | (uint32_t(b[at + 1]) << 16) | (uint32_t(b[at + 2]) << 8) | b[at + 3]; };
    info.width = static_cast<int>(std::min<uint32_t>(be32(16), INT32_MAX));
    info.height = static_cast<int>(std::min<uint32_t>(be32(20), INT32_MAX));
    const int depth = b[24], colour = b[25];
    info.bits = depth == 16 ? 16 : 8;  // 1/2/4-bit PNGs are expanded to 8
    info.channels = colour == 0 ? 1 : colour == 4 ? 4 : colour == 2 ? 3 : colour == 6 ? 4 : 3;  // palette: RGB
    if (colour == 4) info.channels = 4;  // grey + alpha comes out as BGRA from OpenCV
}

// libtiff's messages per file (TIFFOpenExt), not through its process-wide handlers: several
// threads may read photos at once, and the first error goes into ours.
struct TiffMessages {
    std::string first_error;
};

int tiff_collect_error(TIFF*, void* user, const char* module, const char* fmt, va_list args) {
    auto* messages = static_cast<TiffMessages*>(user);
    if (messages->first_error.empty()) {
        char text[512];
        std::vsnprintf(text, sizeof text, fmt, args);
        messages->first_error = (module ? std::string(module) + ": " : std::string()) + text;
    }
    return 1;  // handled: libtiff does not print it
}

int tiff_ignore_warning(TIFF*, void*, const char*, const char*, va_list) { return 1; }

// `messages` must outlive the TIFF*.
TIFF* tiff_open(const std::string& path, const char* mode, TiffMessages& messages) {
    TIFFOpenOptions* options = TIFFOpenOptionsAlloc();
    TIFFOpenOptionsSetErrorHandlerExtR(options, tiff_collect_error, &messages);
    TIFFOpenOptionsSetWarningHandlerExtR(options, tiff_ignore_warning, nullptr);
    TIFF* tif = TIFFOpenExt(path.c_str(), mode, options);
    TIFFOpenOptionsFree(options);
    return tif;
}

void tiff_header(const std::string& path, PhotoInfo& info) {
    TiffMessages messages;
    TIFF* tif = tiff_open(path, "r", messages);
    if (!tif) fail(Status::Format, path + ": corrupt TIFF (libtiff: " + messages.first_error + ")");
    uint32_t w = 0, h = 0;
    uint16_t spp = 1, bps = 1, format = SAMPLEFORMAT_UINT, photometric = PHOTOMETRIC_RGB;
    TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &w);
    TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &h);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
    TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &bps);
    TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &format);
    TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &photometric);
    TIFFClose(tif);
    info.width = static_cast<int>(std::min<uint32_t>(w, INT32_MAX));
    info.height = static_cast<int>(std::min<uint32_t>(h, INT32_MAX));
    if (format == SAMPLEFORMAT_IEEEFP || bps > 16)
        fail(Status::Format, path + ": a TIFF of " + std::to_string(bps) + "-bit " + (format == SAMPLEFORMAT_IEEEFP ? "float" : "integer") +
                                 " samples is not read here; only 8- or 16-bit (write HDR as .exr)");
    if (photometric == PHOTOMETRIC_CFA || photometric == 34892)
        fail(Status::Format, path + ": a raw sensor TIFF (CFA or LinearRaw): name it .dng so that LibRaw decodes it");
    info.bits = bps == 16 ? 16 : 8;
    info.channels = photometric == PHOTOMETRIC_PALETTE ? 3 : spp >= 4 ? 4 : spp == 3 ? 3 : spp == 2 ? 4 : 1;
}

cv::Mat opencv_decode(const std::string& path, const std::vector<unsigned char>& bytes, const char* what) {
    cv::Mat img;
    try {
        img = cvio::imdecode(bytes, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
        fail(Status::Format, path + ": corrupt " + what + " (OpenCV: " + e.what() + ")");
    }
    if (img.empty()) fail(Status::Format, path + ": corrupt or truncated " + what + " (the decoder gave up)");
    if (img.depth() != CV_8U && img.depth() != CV_16U)
        fail(Status::Format, path + ": only 8- or 16-bit " + what + " is read here");
    if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2RGB);
    else if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2RGBA);
    else if (img.channels() == 2) fail(Status::Format, path + ": grey + alpha " + what + " is not read here");
    return img;
}

// ------------------------------------------------------------------ RAW (LibRaw)

// LibRaw reports damaged data through a callback (its default prints to stderr and decodes on).
void raw_data_error(void* data, const char* /*file*/, const int offset);

struct RawFile {
    std::unique_ptr<LibRaw> raw = std::make_unique<LibRaw>(LIBRAW_OPTIONS_NONE);
    std::string data_error;
    RawFile() { raw->set_dataerror_handler(raw_data_error, this); }
    RawFile(const RawFile&) = delete;
    RawFile& operator=(const RawFile&) = delete;
    ~RawFile() { raw->recycle(); }
};

void raw_data_error(void* data, const char* /*file*/, const int offset) {
    auto* file = static_cast<RawFile*>(data);
    if (file->data_error.empty())
        file->data_error = offset < 0 ? "unexpected end of file" : "corrupt data near byte " + std::to_string(offset);
}

void libraw_check(const std::string& path, int code, const std::string& step) {
    if (code == LIBRAW_SUCCESS) return;
    // Reading past the end once the file has opened means the data is cut short.
    if (code == LIBRAW_IO_ERROR && step != "open")
        fail(Status::Format, path + ": truncated or corrupt RAW data (LibRaw: " + libraw_strerror(code) + " during " + step + ")");
    fail(code == LIBRAW_IO_ERROR ? Status::IO : Status::Format, path + ": LibRaw cannot " + step + " this RAW file: " + libraw_strerror(code));
}

// EXIF orientation of LibRaw's flip (0 none, 3 180, 5 90 CCW, 6 90 CW).
std::optional<int> orientation_of_flip(int flip) {
    switch (flip) {
    case 0: return 1;
    case 3: return 3;
    case 5: return 8;
    case 6: return 6;
    default: return std::nullopt;
    }
}

// LibRaw's linear decode: 16 bits, gamma 1 (no curve), no auto-brightening, the camera's
// white balance, linear sRGB primaries. Full scale 65535 is the white level.
void set_linear_params(LibRaw& raw, const PhotoReadOptions& options) {
    auto& p = raw.imgdata.params;
    p.output_bps = 16;
    p.gamm[0] = 1.0;
    p.gamm[1] = 1.0;
    p.no_auto_bright = 1;
    p.use_camera_wb = 1;
    p.use_camera_matrix = 1;
    p.output_color = 1;
    p.highlight = 0;  // clip highlights, as the sensor did
    // The white level from the file, never the data's own maximum (LibRaw's default takes the
    // brightest pixel as white when it is above 75% of the white level: a brightness change).
    p.adjust_maximum_thr = 0.0f;
    p.half_size = options.raw_half_size ? 1 : 0;
    p.user_flip = options.apply_orientation ? -1 : 0;
}

// Fills what exiv2 left absent from LibRaw's own parse of the file.
void fill_from_libraw(PhotoMetadata& m, const LibRaw& raw) {
    const auto& d = raw.imgdata;
    if (!m.exposure_s) m.exposure_s = positive(d.other.shutter);
    if (!m.iso) m.iso = positive(d.other.iso_speed);
    if (!m.f_number) m.f_number = positive(d.other.aperture);
    if (!m.focal_length_mm) m.focal_length_mm = positive(d.other.focal_len);
    if (!m.focal_length_35mm) m.focal_length_35mm = positive(d.lens.FocalLengthIn35mmFormat);
    if (!m.make && d.idata.make[0]) m.make = std::string(d.idata.make);
    if (!m.model && d.idata.model[0]) m.model = std::string(d.idata.model);
    if (!m.orientation) m.orientation = orientation_of_flip(d.sizes.flip);
    if (m.iso && !m.gain) m.gain = *m.iso / 100.0;
}

void raw_open(const std::string& path, RawFile& file, const PhotoReadOptions& options, PhotoInfo& info) {
    set_linear_params(*file.raw, options);
    libraw_check(path, file.raw->open_file(path.c_str()), "open");
    const auto& s = file.raw->imgdata.sizes;
    check_size(path, s.raw_width, s.raw_height, options);
    check_size(path, s.width, s.height, options);
    const bool half = options.raw_half_size;
    int w = half ? (s.width + 1) / 2 : s.width, h = half ? (s.height + 1) / 2 : s.height;
    if (options.apply_orientation && (s.flip == 5 || s.flip == 6)) std::swap(w, h);
    info.width = w;
    info.height = h;
    info.channels = 3;
    info.bits = 16;
    info.linear = true;
}

cv::Mat raw_decode(const std::string& path, RawFile& file) {
    LibRaw& raw = *file.raw;
    libraw_check(path, raw.unpack(), "unpack");
    if (!file.data_error.empty()) fail(Status::Format, path + ": truncated or corrupt RAW data (LibRaw: " + file.data_error + ")");
    libraw_check(path, raw.dcraw_process(), "process");
    int code = LIBRAW_SUCCESS;
    libraw_processed_image_t* img = raw.dcraw_make_mem_image(&code);
    libraw_check(path, code, "convert");
    if (!img) fail(Status::Format, path + ": LibRaw produced no image");
    std::unique_ptr<libraw_processed_image_t, void (*)(libraw_processed_image_t*)> hold(img, LibRaw::dcraw_clear_mem);
    if (img->type != LIBRAW_IMAGE_BITMAP || img->colors != 3 || img->bits != 16)
        fail(Status::Format, path + ": LibRaw gave " + std::to_string(img->colors) + " colours of " + std::to_string(img->bits) +
                                 " bits, not 16-bit RGB");
    cv::Mat out(img->height, img->width, CV_16UC3);
    std::memcpy(out.data, img->data, out.total() * out.elemSize());
    return out;
}

// ------------------------------------------------------------------ orientation

cv::Mat oriented(const cv::Mat& img, int orientation) {
    cv::Mat out;
    switch (orientation) {
    case 2: cv::flip(img, out, 1); break;
    case 3: cv::rotate(img, out, cv::ROTATE_180); break;
    case 4: cv::flip(img, out, 0); break;
    case 5: cv::transpose(img, out); break;
    case 6: cv::rotate(img, out, cv::ROTATE_90_CLOCKWISE); break;
    case 7: cv::transpose(img, out); cv::rotate(out, out, cv::ROTATE_180); break;
    case 8: cv::rotate(img, out, cv::ROTATE_90_COUNTERCLOCKWISE); break;
    default: return img;
    }
    return out;
}

Photo read_any(const std::string& path, const PhotoReadOptions& options, bool decode) {
    Photo photo;
    PhotoInfo& info = photo.info;
    const std::vector<unsigned char> head = read_head(path, 64);
    info.format = sniff_format(path, head);
    if (info.format == PhotoFormat::Raw) {
        RawFile file;
        raw_open(path, file, options, info);
        info.metadata = read_exif(path, nullptr, 0, file.raw->imgdata.sizes.width, file.raw->imgdata.sizes.height);
        fill_from_libraw(info.metadata, *file.raw);
        if (decode) {
            photo.image = raw_decode(path, file);
            info.width = photo.image.cols;
            info.height = photo.image.rows;
        }
        return photo;
    }
    // Without decoding, the headers are all that is needed: a JPEG's SOF comes after its APP
    // segments (EXIF <= 64 KiB each), well inside the first 4 MiB; TIFF is read by libtiff itself.
    const std::vector<unsigned char> bytes = decode ? read_file(path) : read_head(path, size_t(4) << 20);
    if (info.format == PhotoFormat::Jpeg) {
        const JpegHeader h = jpeg_read(path, bytes, options, decode ? &photo.image : nullptr);
        info.width = h.width;
        info.height = h.height;
        info.channels = h.components;
        info.bits = 8;
    } else {
        if (info.format == PhotoFormat::Png) png_header(path, bytes, info);
        else tiff_header(path, info);
        check_size(path, info.width, info.height, options);
        if (decode) photo.image = opencv_decode(path, bytes, photo_format_name(info.format));
    }
    info.metadata = decode ? read_exif(path, bytes.data(), bytes.size(), info.width, info.height)
                           : read_exif(path, nullptr, 0, info.width, info.height);
    if (decode) {
        if (options.apply_orientation && info.metadata.orientation) photo.image = oriented(photo.image, *info.metadata.orientation);
        info.width = photo.image.cols;
        info.height = photo.image.rows;
        info.channels = photo.image.channels();
        info.bits = photo.image.depth() == CV_16U ? 16 : 8;
    } else if (options.apply_orientation && info.metadata.orientation.value_or(1) >= 5) {
        std::swap(info.width, info.height);
    }
    return photo;
}

}  // namespace

const char* photo_format_name(PhotoFormat format) {
    switch (format) {
    case PhotoFormat::Jpeg: return "JPEG";
    case PhotoFormat::Png: return "PNG";
    case PhotoFormat::Tiff: return "TIFF";
    case PhotoFormat::Raw: return "camera RAW";
    }
    return "unknown";
}

FrameExposure frame_exposure(const std::string& file, const std::string& where, std::optional<double> listed_exposure_s,
                             std::optional<double> listed_gain, const PhotoMetadata& exif) {
    FrameExposure e;
    if (listed_exposure_s) e.exposure_s = *listed_exposure_s;
    else if (exif.exposure_s) {
        e.exposure_s = *exif.exposure_s;
        e.exposure_from_exif = true;
    } else
        fail(Status::Format, where + " is missing and " + file + " has no EXIF ExposureTime" +
                                 (exif.metadata_error.empty() ? "" : " (" + exif.metadata_error + ")") + ": give exposure_s in seconds");
    if (listed_gain) e.gain = *listed_gain;
    else if (exif.gain) {
        e.gain = *exif.gain;
        e.gain_from_exif = true;
    }
    return e;
}

FrameExposure frame_exposure(const std::string& file, const std::string& where, std::optional<double> listed_exposure_s,
                             std::optional<double> listed_gain) {
    if (listed_exposure_s && listed_gain) return frame_exposure(file, where, listed_exposure_s, listed_gain, PhotoMetadata{});
    PhotoMetadata exif;
    try {
        exif = read_photo_info(file).metadata;
    } catch (const Error& e) {
        if (!listed_exposure_s) fail(e.status(), where + " is missing, and the frame cannot give it from EXIF: " + e.what());
    }
    return frame_exposure(file, where, listed_exposure_s, listed_gain, exif);
}

Photo read_photo(const std::string& path, const PhotoReadOptions& options) { return read_any(path, options, true); }

PhotoInfo read_photo_info(const std::string& path, const PhotoReadOptions& options) { return read_any(path, options, false).info; }

// ------------------------------------------------------------------ writing

namespace {

// An EXIF rational for a positive value: 1/N when the value is the reciprocal of a whole number
// (shutter speeds), else a decimal fraction with the most digits (up to 9) that fit 32 bits.
Exiv2::URational rational_of(double v) {
    if (v < 1) {
        const double n = std::round(1.0 / v);
        if (n <= 4294967295.0 && std::fabs(1.0 / n - v) <= 1e-9 * v) return {1, static_cast<uint32_t>(n)};
    }
    uint64_t den = 1000000000;
    while (den > 1 && v * static_cast<double>(den) > 4294967295.0) den /= 10;
    const uint64_t num = static_cast<uint64_t>(std::llround(v * static_cast<double>(den)));
    const uint64_t g = std::gcd(num, den);
    return {static_cast<uint32_t>(num / g), static_cast<uint32_t>(den / g)};
}

void require_positive(const std::string& path, const char* field, const std::optional<double>& v) {
    if (v && !(std::isfinite(*v) && *v > 0)) fail(Status::InvalidArgument, path + ": metadata." + field + " must be > 0");
}

void fill_exif(const std::string& path, Exiv2::ExifData& exif, const PhotoMetadata& m, int width, int height) {
    require_positive(path, "exposure_s", m.exposure_s);
    require_positive(path, "iso", m.iso);
    require_positive(path, "gain", m.gain);
    require_positive(path, "f_number", m.f_number);
    require_positive(path, "focal_length_mm", m.focal_length_mm);
    require_positive(path, "focal_length_35mm", m.focal_length_35mm);
    if (m.exposure_s) exif["Exif.Photo.ExposureTime"] = rational_of(*m.exposure_s);
    const std::optional<double> iso = m.iso ? m.iso : m.gain ? std::optional<double>(*m.gain * 100.0) : std::nullopt;
    if (iso) {
        if (*iso > 65535) fail(Status::InvalidArgument, path + ": metadata.iso " + std::to_string(*iso) + " does not fit EXIF ISOSpeedRatings (<= 65535)");
        exif["Exif.Photo.ISOSpeedRatings"] = static_cast<uint16_t>(std::max(1L, std::lround(*iso)));
    }
    if (m.f_number) exif["Exif.Photo.FNumber"] = rational_of(*m.f_number);
    if (m.focal_length_mm) exif["Exif.Photo.FocalLength"] = rational_of(*m.focal_length_mm);
    if (m.focal_length_35mm) exif["Exif.Photo.FocalLengthIn35mmFilm"] = static_cast<uint16_t>(std::lround(std::min(*m.focal_length_35mm, 65535.0)));
    if (m.make) exif["Exif.Image.Make"] = *m.make;
    if (m.model) exif["Exif.Image.Model"] = *m.model;
    if (m.orientation) {
        if (*m.orientation < 1 || *m.orientation > 8) fail(Status::InvalidArgument, path + ": metadata.orientation must be 1..8");
        exif["Exif.Image.Orientation"] = static_cast<uint16_t>(*m.orientation);
    }
    exif["Exif.Photo.PixelXDimension"] = static_cast<uint32_t>(width);
    exif["Exif.Photo.PixelYDimension"] = static_cast<uint32_t>(height);
    // Pixels per centimetre: EXIF 2.3 knows inch and cm only.
    const auto px_per_mm_x = m.focal_plane_px_per_mm_x ? m.focal_plane_px_per_mm_x
                             : m.sensor_width_mm        ? std::optional<double>(width / *m.sensor_width_mm) : std::nullopt;
    const auto px_per_mm_y = m.focal_plane_px_per_mm_y ? m.focal_plane_px_per_mm_y
                             : m.sensor_height_mm       ? std::optional<double>(height / *m.sensor_height_mm) : std::nullopt;
    require_positive(path, "focal_plane_px_per_mm_x (or sensor_width_mm)", px_per_mm_x);
    require_positive(path, "focal_plane_px_per_mm_y (or sensor_height_mm)", px_per_mm_y);
    if (px_per_mm_x) exif["Exif.Photo.FocalPlaneXResolution"] = rational_of(*px_per_mm_x * 10.0);
    if (px_per_mm_y) exif["Exif.Photo.FocalPlaneYResolution"] = rational_of(*px_per_mm_y * 10.0);
    if (px_per_mm_x || px_per_mm_y) exif["Exif.Photo.FocalPlaneResolutionUnit"] = static_cast<uint16_t>(3);
}


}  // namespace

void write_jpeg(const std::string& path, const cv::Mat& rgb8, int quality, const PhotoMetadata& metadata) {
    require(!rgb8.empty() && rgb8.type() == CV_8UC3, path + ": write_jpeg needs an 8-bit RGB image (CV_8UC3)");
    require(quality >= 1 && quality <= 100, path + ": JPEG quality must be 1..100, not " + std::to_string(quality));
    cv::Mat bgr;
    cv::cvtColor(rgb8, bgr, cv::COLOR_RGB2BGR);
    std::vector<unsigned char> encoded;
    try {
        if (!cvio::imencode(".jpg", bgr, encoded, {cv::IMWRITE_JPEG_QUALITY, quality}))
            fail(Status::Internal, path + ": OpenCV's JPEG encoder failed");
    } catch (const cv::Exception& e) {
        fail(Status::Internal, path + ": OpenCV's JPEG encoder failed: " + e.what());
    }
    init_exiv2();
    try {
        Exiv2::Image::AutoPtr image = Exiv2::ImageFactory::open(encoded.data(), static_cast<long>(encoded.size()));
        Exiv2::ExifData exif;
        fill_exif(path, exif, metadata, rgb8.cols, rgb8.rows);
        image->setExifData(exif);
        image->writeMetadata();
        Exiv2::BasicIo& io = image->io();
        io.seek(0, Exiv2::BasicIo::beg);
        const Exiv2::DataBuf buf = io.read(static_cast<long>(io.size()));
        write_file_atomically(path, buf.pData_, static_cast<size_t>(buf.size_));
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        fail(Status::Internal, path + ": exiv2 cannot write the EXIF: " + e.what());
    }
}

void write_dng(const std::string& path, const cv::Mat& linear16, const PhotoMetadata& metadata, DngLayout layout) {
    require(!linear16.empty() && linear16.type() == CV_16UC3, path + ": write_dng needs a 16-bit RGB image (CV_16UC3)");
    // dcraw's heritage: LibRaw takes anything under 22 pixels on a side for a thumbnail, not a raw.
    require(linear16.cols >= 22 && linear16.rows >= 22, path + ": a DNG needs at least 22x22 pixels (LibRaw reads no smaller raw image)");
    const bool bayer = layout == DngLayout::BayerRggb;
    require(!bayer || (linear16.cols % 2 == 0 && linear16.rows % 2 == 0), path + ": a Bayer DNG needs an even width and height");
    cv::Mat img;
    if (bayer) {
        // R at (even row, even column), B at (odd, odd), G elsewhere.
        img.create(linear16.size(), CV_16UC1);
        for (int y = 0; y < img.rows; ++y)
            for (int x = 0; x < img.cols; ++x) {
                const int c = (y % 2 == 0) ? (x % 2 == 0 ? 0 : 1) : (x % 2 == 0 ? 1 : 2);
                img.at<uint16_t>(y, x) = linear16.at<cv::Vec3w>(y, x)[c];
            }
    } else {
        img = linear16.isContinuous() ? linear16 : linear16.clone();
    }
    // Into a temporary beside `path`, renamed when complete: a failed write leaves no half DNG.
    write_atomically(path, [&](const std::string& file) {
        {
            TiffMessages messages;
            TIFF* tif = tiff_open(file, "w", messages);
            if (!tif) fail(Status::IO, path + ": cannot open for writing (libtiff: " + messages.first_error + ")");
            const uint8_t dng_version[4] = {1, 4, 0, 0}, dng_backward[4] = {1, 1, 0, 0};
            // ColorMatrix1 maps XYZ to camera space. The camera space here is linear sRGB, so it is
            // the XYZ -> linear sRGB (D65) matrix; LibRaw then converts camera -> sRGB as identity.
            const float xyz_to_srgb[9] = {3.2404542f, -1.5371385f, -0.4985314f, -0.9692660f, 1.8760108f,
                                          0.0415560f, 0.0556434f,  -0.2040259f, 1.0572252f};
            const float neutral[3] = {1, 1, 1};
            const uint32_t white = 65535;
            const float black[1] = {0};
            const std::string model = metadata.model.value_or("ProbeTool DNG");
            TIFFSetField(tif, TIFFTAG_SUBFILETYPE, 0);
            TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, static_cast<uint32_t>(img.cols));
            TIFFSetField(tif, TIFFTAG_IMAGELENGTH, static_cast<uint32_t>(img.rows));
            TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 16);
            TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, bayer ? 1 : 3);
            TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_NONE);
            TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, bayer ? PHOTOMETRIC_CFA : 34892);  // 34892: LinearRaw
            if (bayer) {
                const uint16_t repeat[2] = {2, 2};
                const uint8_t rggb[4] = {0, 1, 1, 2}, planes[3] = {0, 1, 2};
                TIFFSetField(tif, TIFFTAG_CFAREPEATPATTERNDIM, repeat);
                TIFFSetField(tif, TIFFTAG_CFAPATTERN, 4, rggb);
                TIFFSetField(tif, TIFFTAG_CFAPLANECOLOR, 3, planes);
                TIFFSetField(tif, TIFFTAG_CFALAYOUT, 1);  // rectangular
            }
            TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
            TIFFSetField(tif, TIFFTAG_ORIENTATION, ORIENTATION_TOPLEFT);
            TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, static_cast<uint32_t>(img.rows));
            TIFFSetField(tif, TIFFTAG_MAKE, metadata.make.value_or("ProbeTool").c_str());
            TIFFSetField(tif, TIFFTAG_MODEL, model.c_str());
            TIFFSetField(tif, TIFFTAG_DNGVERSION, dng_version);
            TIFFSetField(tif, TIFFTAG_DNGBACKWARDVERSION, dng_backward);
            TIFFSetField(tif, TIFFTAG_UNIQUECAMERAMODEL, model.c_str());
            TIFFSetField(tif, TIFFTAG_COLORMATRIX1, 9, xyz_to_srgb);
            TIFFSetField(tif, TIFFTAG_CALIBRATIONILLUMINANT1, 21);  // D65
            TIFFSetField(tif, TIFFTAG_ASSHOTNEUTRAL, 3, neutral);
            TIFFSetField(tif, TIFFTAG_WHITELEVEL, 1, &white);
            TIFFSetField(tif, TIFFTAG_BLACKLEVEL, 1, black);
            bool ok = true;
            for (int y = 0; y < img.rows && ok; ++y) ok = TIFFWriteScanline(tif, const_cast<uint16_t*>(img.ptr<uint16_t>(y)), static_cast<uint32_t>(y), 0) == 1;
            ok = ok && TIFFWriteDirectory(tif) == 1;
            TIFFClose(tif);
            if (!ok) fail(Status::IO, path + ": libtiff cannot write the DNG (" + messages.first_error + ")");
        }
        // The EXIF block (exposure, ISO, lens) goes in through exiv2, as for a JPEG.
        init_exiv2();
        try {
            Exiv2::Image::AutoPtr image = Exiv2::ImageFactory::open(file);
            image->readMetadata();
            Exiv2::ExifData exif = image->exifData();
            fill_exif(path, exif, metadata, img.cols, img.rows);
            image->setExifData(exif);
            image->writeMetadata();
        } catch (const Error&) {
            throw;
        } catch (const std::exception& e) {
            fail(Status::Internal, path + ": exiv2 cannot write the DNG's EXIF: " + e.what());
        }
    });
}

}  // namespace pt
