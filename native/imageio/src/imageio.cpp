#include "imageio/imageio.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/opencv_io.hpp"
#include "imageio/photo.hpp"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImathBox.h>
#include <fstream>
#include <half.h>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_/IMWRITE_ constants; the code is in libprobetool_cvio.so
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace pt {
namespace {

bool has_extension(const std::string& path, const std::string& ext) {
    if (path.size() < ext.size()) return false;
    std::string tail = path.substr(path.size() - ext.size());
    std::transform(tail.begin(), tail.end(), tail.begin(), ::tolower);
    return tail == ext;
}

// How many bytes OpenEXR 3.1's reader takes for an attribute value of this type, whatever
// size the file declares (it reads these types by their content and does not skip to the
// declared end, so a mismatch makes it read the next attribute from the wrong place: found by
// fuzz_exr, a chlist declared 55 bytes long that ended after 19 made it read a size of
// 1.77 GB); more than value.size() if the value runs past it; -1 for types read by their
// declared size (string, floatvector, opaque ones).
int64_t exr_attribute_value_size(const std::string& type, const std::string& value) {
    static const std::map<std::string, int64_t> fixed = {
        {"box2i", 16}, {"box2f", 16}, {"chromaticities", 32}, {"compression", 1}, {"deepImageState", 1}, {"double", 8},
        {"envmap", 1}, {"float", 4}, {"int", 4}, {"keycode", 28}, {"lineOrder", 1}, {"m33f", 36}, {"m33d", 72},
        {"m44f", 64}, {"m44d", 128}, {"rational", 8}, {"tiledesc", 9}, {"timecode", 8}, {"v2i", 8}, {"v2f", 8},
        {"v2d", 16}, {"v3i", 12}, {"v3f", 12}, {"v3d", 24}};
    if (const auto it = fixed.find(type); it != fixed.end()) return it->second;
    const auto int32_at = [&](size_t at) {
        uint32_t v = 0;
        for (int k = 0; k < 4; ++k) v |= uint32_t(static_cast<unsigned char>(value[at + k])) << (8 * k);
        return static_cast<int64_t>(static_cast<int32_t>(v));
    };
    const int64_t beyond = static_cast<int64_t>(value.size()) + 1;
    if (type == "chlist") {  // channels: a NUL-terminated name and 16 bytes each, then a NUL
        size_t at = 0;
        while (at < value.size() && value[at] != '\0') {
            const size_t end = value.find('\0', at);
            if (end == std::string::npos) return beyond;
            at = end + 1 + 16;
        }
        return at < value.size() ? static_cast<int64_t>(at + 1) : beyond;
    }
    if (type == "stringvector") {  // strings of an int32 length each, up to the declared size
        size_t at = 0;
        while (at < value.size()) {
            if (at + 4 > value.size()) return beyond;
            const int64_t n = int32_at(at);
            if (n < 0 || at + 4 + static_cast<uint64_t>(n) > value.size()) return beyond;
            at += 4 + static_cast<size_t>(n);
        }
        return static_cast<int64_t>(at);
    }
    if (type == "preview") {  // width, height, then 4 bytes a pixel
        if (value.size() < 8) return beyond;
        const uint64_t w = static_cast<uint32_t>(int32_at(0)), h = static_cast<uint32_t>(int32_at(4));
        // Divided, not multiplied: w * h * 4 wraps past 2^64 (2^31 x 2^31 gives 0, which fitted).
        if (h != 0 && w > (value.size() - 8) / 4 / h) return beyond;
        return static_cast<int64_t>(8 + w * h * 4);
    }
    return -1;
}

// A forged data window must not allocate: OpenEXR's InputFile allocates its line buffers
// for the window's width before a caller sees the header (fuzz_exr: a 4,161,537 x 322 window
// in a 350-byte file), so the photos' limit (PhotoReadOptions::max_pixels) is applied here.
void check_exr_data_window(const std::string& box2i, const std::string& path) {
    int32_t v[4];
    std::memcpy(v, box2i.data(), sizeof v);  // min.x, min.y, max.x, max.y, little-endian as x86 and ARM
    const int64_t width = int64_t(v[2]) - v[0] + 1, height = int64_t(v[3]) - v[1] + 1;
    // Divided, not multiplied: each side reaches 2^32, and their product overflows int64 (fuzz_exr).
    if (width <= 0 || height <= 0 || width > PhotoReadOptions{}.max_pixels / height)
        fail(Status::IO, path + ": the EXR's dataWindow is " + std::to_string(width) + "x" + std::to_string(height) +
                                 " pixels (corrupt, or more than " + std::to_string(PhotoReadOptions{}.max_pixels / 1000000) + " Mpx)");
}

// Walks the EXR header(s) before OpenEXR reads them: OpenEXR 3.1 allocates each attribute at
// the size the file claims, so a forged size asked for gigabytes (found by fuzz_exr). Every
// attribute must fit in the file and be as long as OpenEXR will read it; names and type names
// are NUL-terminated within 256 bytes.
// PT_ERROR_IO, as every EXR this library cannot read (pt_image_load's contract).
void check_exr_header(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(Status::IO, path + ": cannot open for reading");
    in.seekg(0, std::ios::end);
    const int64_t file_size = static_cast<int64_t>(in.tellg());
    in.seekg(0);
    unsigned char head[8];
    if (!in.read(reinterpret_cast<char*>(head), 8)) fail(Status::IO, path + ": not an OpenEXR file (shorter than its 8-byte header)");
    if (!(head[0] == 0x76 && head[1] == 0x2f && head[2] == 0x31 && head[3] == 0x01)) fail(Status::IO, path + ": not an OpenEXR file (no magic number)");
    const bool multipart = (head[5] & 0x10) != 0;  // version flags, bit 12
    auto read_name = [&](const char* what) {
        std::string name;
        for (char c; in.get(c) && c != '\0';) {
            name += c;
            if (name.size() > 255) fail(Status::IO, path + ": corrupt EXR header (an attribute " + what + " runs past 255 bytes)");
        }
        if (!in) fail(Status::IO, path + ": truncated EXR header");
        return name;
    };
    for (int part = 0;; ++part) {
        int attributes = 0;
        for (;;) {
            const std::string name = read_name("name");
            if (name.empty()) break;  // the end of this header
            const std::string type = read_name("type");
            unsigned char b[4];
            if (!in.read(reinterpret_cast<char*>(b), 4)) fail(Status::IO, path + ": truncated EXR header (attribute '" + name + "')");
            const int64_t size = static_cast<int32_t>(b[0] | b[1] << 8 | b[2] << 16 | uint32_t(b[3]) << 24);
            const int64_t left = file_size - static_cast<int64_t>(in.tellg());
            if (size < 0 || size > left)
                fail(Status::IO, path + ": corrupt EXR header: attribute '" + name + "' (" + type + ") claims " + std::to_string(size) +
                                         " bytes, the file has " + std::to_string(left) + " left");
            std::string value(static_cast<size_t>(size), '\0');
            if (!in.read(value.data(), size)) fail(Status::IO, path + ": truncated EXR header (attribute '" + name + "')");
            const int64_t taken = exr_attribute_value_size(type, value);
            if (taken >= 0 && taken != size)
                fail(Status::IO, path + ": corrupt EXR header: attribute '" + name + "' (" + type + ") declares " + std::to_string(size) +
                                         " bytes, but its value takes " + (taken > size ? "more" : std::to_string(taken)));
            if (name == "dataWindow" && type == "box2i") check_exr_data_window(value, path);
            ++attributes;
        }
        // Multi-part files: headers follow one another up to an empty one.
        if (!multipart || attributes == 0 || part > 1000) break;
    }
}

cv::Mat load_exr(const std::string& path) {
    check_exr_header(path);
    try {
        Imf::InputFile file(path.c_str());
        const Imath::Box2i dw = file.header().dataWindow();
        const int64_t width = int64_t(dw.max.x) - dw.min.x + 1, height = int64_t(dw.max.y) - dw.min.y + 1;
        // check_exr_header has bounded the window (PhotoReadOptions::max_pixels).
        const Imf::ChannelList& channels = file.header().channels();
        const bool rgb = channels.findChannel("R") || channels.findChannel("G") || channels.findChannel("B");
        const bool grey = !rgb && channels.findChannel("Y");
        if (!rgb && !grey) fail(Status::Format, path + ": no R, G, B or Y channel in the EXR header");
        cv::Mat out(static_cast<int>(height), static_cast<int>(width), grey ? CV_32FC1 : CV_32FC3, cv::Scalar::all(0));
        const int nc = out.channels();
        const size_t xs = sizeof(float) * nc, ys = xs * static_cast<size_t>(width);
        // The data window's first pixel lands at out(0,0): OpenEXR's Slice::Make shifts the
        // origin in signed arithmetic (shifting it by hand converted a negative dw.min to
        // size_t: fuzz_exr's pointer overflow). OpenEXR refuses windows beyond +-2^30, so
        // its offsets fit in 64 bits at the 400 Mpx limit.
        char* first = reinterpret_cast<char*>(out.ptr<float>());
        Imf::FrameBuffer fb;
        if (grey) {
            fb.insert("Y", Imf::Slice::Make(Imf::FLOAT, first, dw, xs, ys));
        } else {
            const char* names[3] = {"R", "G", "B"};
            for (int c = 0; c < 3; ++c) fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, first + c * sizeof(float), dw, xs, ys));
        }
        file.setFrameBuffer(fb);
        file.readPixels(dw.min.y, dw.max.y);
        return out;
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        fail(Status::IO, path + ": cannot read EXR: " + e.what());
    }
}

void save_exr(const cv::Mat& image, const std::string& path, bool float32,
              const std::map<std::string, std::string>& attributes) {
    const int nc = image.channels();
    require(image.depth() == CV_32F && (nc == 1 || nc == 3 || nc == 4), path + ": EXR needs a float image of 1, 3 or 4 channels");
    cv::Mat img = image.isContinuous() ? image : image.clone();
    // Half floats cannot hold what does not fit: refuse rather than write Inf.
    const float limit = float32 ? std::numeric_limits<float>::max() : 65504.0f;
    for (int y = 0; y < img.rows; ++y) {
        const float* p = img.ptr<float>(y);
        for (int i = 0; i < img.cols * nc; ++i) {
            if (!std::isfinite(p[i]) || std::fabs(p[i]) > limit)
                fail(Status::InvalidArgument, path + ": pixel (" + std::to_string(i / nc) + "," + std::to_string(y) +
                                                  ") holds " + std::to_string(p[i]) + ", which the EXR cannot store");
        }
    }
    try {
        Imf::Header header(img.cols, img.rows);
        header.compression() = Imf::ZIP_COMPRESSION;
        for (const auto& [k, v] : attributes) header.insert(k, Imf::StringAttribute(v));
        const Imf::PixelType type = float32 ? Imf::FLOAT : Imf::HALF;
        const char* names4[4] = {"R", "G", "B", "A"};
        const char* names1[1] = {"Y"};
        const char** names = nc == 1 ? names1 : names4;
        for (int c = 0; c < nc; ++c) header.channels().insert(names[c], Imf::Channel(type));
        Imf::OutputFile file(path.c_str(), header);
        Imf::FrameBuffer fb;
        std::vector<half> halves;
        if (float32) {
            char* base = reinterpret_cast<char*>(img.ptr<float>());
            for (int c = 0; c < nc; ++c)
                fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), sizeof(float) * nc, sizeof(float) * nc * img.cols));
        } else {
            halves.resize(static_cast<size_t>(img.total()) * nc);
            const float* src = img.ptr<float>();
            for (size_t i = 0; i < halves.size(); ++i) halves[i] = half(src[i]);
            char* base = reinterpret_cast<char*>(halves.data());
            for (int c = 0; c < nc; ++c)
                fb.insert(names[c], Imf::Slice(Imf::HALF, base + c * sizeof(half), sizeof(half) * nc, sizeof(half) * nc * img.cols));
        }
        file.setFrameBuffer(fb);
        file.writePixels(img.rows);
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        fail(Status::IO, path + ": cannot write EXR: " + e.what());
    }
}

}  // namespace

void sanitize_hdr(cv::Mat& image, LoadReport& report) {
    CV_Assert(image.depth() == CV_32F);
    const int n = image.cols * image.channels();
    for (int y = 0; y < image.rows; ++y) {
        float* p = image.ptr<float>(y);
        for (int i = 0; i < n; ++i) {
            const float v = p[i];
            if (std::isnan(v)) {
                ++report.nan_count;
                p[i] = 0;
            } else if (std::isinf(v)) {
                ++report.inf_count;
                p[i] = v > 0 ? 65504.0f : 0.0f;
            } else if (v < 0) {
                ++report.negative_count;
                report.most_negative = std::min(report.most_negative, static_cast<double>(v));
                p[i] = 0;
            }
        }
    }
}

cv::Mat load_image(const std::string& path, LoadReport* report) {
    if (has_extension(path, ".exr")) {
        cv::Mat img = load_exr(path);
        LoadReport local;
        sanitize_hdr(img, report ? *report : local);
        return img;
    }
    // Frames and textures are photos: one reader for JPEG/PNG/TIFF, which refuses truncated files.
    cv::Mat img = read_photo(path).image;
    if (img.depth() != CV_8U) fail(Status::Format, path + ": only 8-bit images are read here (this one has " + std::to_string(8 * img.elemSize1()) + " bits per channel)");
    return img;
}

void save_image(const cv::Mat& image, const std::string& path, bool exr_float32,
                const std::map<std::string, std::string>& attributes) {
    require(!image.empty(), path + ": nothing to save (empty image)");
    // Into a temporary beside `path` (same extension: the encoder goes by it), then renamed.
    if (has_extension(path, ".exr"))
        return write_atomically(path, [&](const std::string& file) {
            save_exr(image, file, exr_float32, attributes);
            // OpenEXR finishes the file in OutputFile's destructor, which swallows its errors (a
            // full disk): read back that every chunk is there before the rename publishes it.
            bool complete = false;
            try {
                complete = Imf::InputFile(file.c_str()).isComplete();
            } catch (const std::exception&) {
            }
            if (!complete) fail(Status::IO, path + ": the EXR could not be written completely (disk full?)");
        });
    // Radiance .hdr (RGBE) holds float RGB; everything else here is 8-bit.
    const bool radiance = has_extension(path, ".hdr");
    if (radiance) require(image.type() == CV_32FC3, path + ": a Radiance .hdr needs a float RGB image");
    else require(image.depth() == CV_8U, path + ": PNG/JPEG need an 8-bit image");
    cv::Mat bgr;
    if (image.channels() == 3) cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
    else if (image.channels() == 4) cv::cvtColor(image, bgr, cv::COLOR_RGBA2BGRA);
    else bgr = image;
    bool ok = false;
    try {
        write_atomically(path, [&](const std::string& file) {
            ok = cvio::imwrite(file, bgr);
            if (!ok) fail(Status::IO, path + ": cannot write image (folder missing, disk full or unknown extension)");
        });
    } catch (const cv::Exception& e) {
        fail(Status::IO, path + ": cannot write image: " + e.what());
    }
}

std::map<std::string, std::string> read_exr_attributes(const std::string& path) {
    std::map<std::string, std::string> out;
    try {
        Imf::InputFile file(path.c_str());
        for (auto it = file.header().begin(); it != file.header().end(); ++it)
            if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) out[it.name()] = s->value();
    } catch (const std::exception& e) {
        fail(Status::IO, path + ": cannot read EXR header: " + e.what());
    }
    return out;
}

}  // namespace pt
