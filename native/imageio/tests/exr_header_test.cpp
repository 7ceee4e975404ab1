// Forged EXR headers are refused before OpenEXR allocates what they claim (found by fuzz_exr:
// native/fuzz/regressions/fuzz_exr/).
#include "core/error.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <ImathBox.h>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <iterator>
#include <utility>
#include <vector>

using namespace pt;

namespace {
std::vector<char> bytes_of(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
}  // namespace

TEST(ExrHeader, AttributeClaimingMoreThanTheFileIsAFormatError) {
    const std::string dir = fixtures::scratch("exr-forged");
    save_image(cv::Mat(8, 16, CV_32FC3, cv::Scalar(0.5, 1, 2)), dir + "/good.exr");
    std::vector<char> b = bytes_of(dir + "/good.exr");
    // The first attribute follows the 8-byte magic and version: name, type, then its size.
    size_t at = 8;
    while (b[at]) ++at;
    ++at;
    while (b[at]) ++at;
    ++at;
    b[at] = '\xff', b[at + 1] = '\xff', b[at + 2] = '\xff', b[at + 3] = '\x7f';  // 2 GiB
    std::ofstream(dir + "/forged.exr", std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
    try {
        load_image(dir + "/forged.exr");
        FAIL() << "a forged attribute size was accepted";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::IO);  // as every unreadable EXR
        EXPECT_NE(std::string(e.what()).find("forged.exr"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("claims 2147483647 bytes"), std::string::npos) << e.what();
    }
    EXPECT_NO_THROW(load_image(dir + "/good.exr"));
}

// fuzz_exr's third finding: a channel list declared 55 bytes long that ends after 19. OpenEXR
// reads a chlist to its end marker, not to the declared size, so it read the next attribute
// from inside this one and took 0x69700000 for a size: 1.77 GB allocated for a 219-byte file.
TEST(ExrHeader, AttributeShorterThanItsDeclaredSizeIsRefusedBeforeOpenExrReadsIt) {
    const std::string input = "native/fuzz/regressions/fuzz_exr/chlist-shorter-than-declared.exr";
    try {
        load_image(input);
        FAIL() << input << " loaded";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::IO);
        EXPECT_NE(std::string(e.what()).find(input + ": corrupt EXR header: attribute 'channels' (chlist) declares 55 bytes, but its value takes 19"),
                  std::string::npos) << e.what();
    }
    // A well-formed file with every kind of attribute this check measures still loads.
    const std::string dir = fixtures::scratch("exr-attribute-sizes");
    save_image(cv::Mat(4, 6, CV_32FC3, cv::Scalar(0.5, 1, 2)), dir + "/good.exr", true, {{"comment", "a string attribute"}});
    EXPECT_EQ(load_image(dir + "/good.exr").size(), cv::Size(6, 4));
}

// fuzz_exr's fourth finding: a 4,161,537 x 322 data window (1.3 Gpx) in a 350-byte file made
// OpenEXR's InputFile allocate its line buffers (hundreds of MB) before the window was checked.
// Its fifth (UBSan): a window whose sides are both near 2^32 pixels; their product, the area,
// overflowed int64 in that check.
TEST(ExrHeader, DataWindowBeyondThePhotoLimitIsRefusedBeforeOpenExrAllocates) {
    const std::pair<std::string, std::string> inputs[] = {
        {"native/fuzz/regressions/fuzz_exr/data-window-beyond-the-limit.exr", ": the EXR's dataWindow is 4161537x322 pixels"},
        {"native/fuzz/regressions/fuzz_exr/data-window-area-overflows-int64.exr", ": the EXR's dataWindow is "}};
    for (const auto& [input, message] : inputs) {
        try {
            load_image(input);
            FAIL() << input << " loaded";
        } catch (const Error& e) {
            EXPECT_EQ(e.status(), Status::IO);
            EXPECT_NE(std::string(e.what()).find(input + message), std::string::npos) << e.what();
        }
    }
}

TEST(ExrHeader, TheFuzzersRegressionInputsAreRefused) {
    // negative-data-window.exr: a window from (-1,-1) to (255,0) with truncated pixel data;
    // it once overflowed a pointer (below), now OpenEXR reads up to the missing bytes.
    for (const char* input : {"native/fuzz/regressions/fuzz_exr/forged-attribute-size.exr",
                              "native/fuzz/regressions/fuzz_exr/negative-data-window.exr",
                              "native/fuzz/regressions/fuzz_exr/chlist-shorter-than-declared.exr",
                              "native/fuzz/regressions/fuzz_exr/data-window-beyond-the-limit.exr",
                              "native/fuzz/regressions/fuzz_exr/data-window-area-overflows-int64.exr"}) {
        try {
            load_image(input);
            FAIL() << input << " loaded";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(input), std::string::npos) << e.what();
        }
    }
}

namespace {
// A float RGB EXR written by OpenEXR itself with the given data window; pixel (x, y) of the
// window (counted from its corner) holds (1 + x, 100 + y, 0.25 * (y * w + x)), all exact in float.
cv::Mat write_windowed_exr(const std::string& path, const Imath::Box2i& data_window) {
    const int w = data_window.max.x - data_window.min.x + 1, h = data_window.max.y - data_window.min.y + 1;
    cv::Mat pixels(h, w, CV_32FC3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) pixels.at<cv::Vec3f>(y, x) = cv::Vec3f(1.0f + x, 100.0f + y, 0.25f * (y * w + x));
    Imf::Header header(Imath::Box2i(Imath::V2i(0, 0), Imath::V2i(w - 1, h - 1)), data_window);
    const char* names[3] = {"R", "G", "B"};
    for (const char* name : names) header.channels().insert(name, Imf::Channel(Imf::FLOAT));
    Imf::OutputFile file(path.c_str(), header);
    Imf::FrameBuffer fb;
    for (int c = 0; c < 3; ++c)
        fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, pixels.ptr<float>() + c, data_window, 3 * sizeof(float), 3 * sizeof(float) * w));
    file.setFrameBuffer(fb);
    file.writePixels(h);
    return pixels;
}
}  // namespace

// fuzz_exr's finding (native/fuzz/regressions/fuzz_exr/negative-data-window.exr): a negative
// data window made the reader shift its frame buffer by a negative offset converted to size_t
// (UBSan: pointer overflow). Negative windows are legal (overscan): read them, pixel-exact.
TEST(ExrHeader, NegativeDataWindowReadsBackPixelExact) {
    const std::string dir = fixtures::scratch("exr-negative-window");
    for (const Imath::Box2i window : {Imath::Box2i(Imath::V2i(-3, -2), Imath::V2i(1, 1)),
                                      Imath::Box2i(Imath::V2i(-40, 7), Imath::V2i(-31, 9)),
                                      Imath::Box2i(Imath::V2i(5, -9), Imath::V2i(10, -1))}) {
        const std::string path = dir + "/window" + std::to_string(window.min.x) + "_" + std::to_string(window.min.y) + ".exr";
        const cv::Mat written = write_windowed_exr(path, window);
        const cv::Mat read = load_image(path);
        ASSERT_EQ(read.type(), CV_32FC3) << path;
        ASSERT_EQ(read.size(), written.size()) << path;
        // Float32 in, float32 out: every value equal, no tolerance.
        EXPECT_EQ(cv::norm(read, written, cv::NORM_INF), 0.0) << path;
    }
}

// OpenEXR's own header check refuses a data window beyond +-2^30 (which keeps Slice::Make's
// signed offsets from overflowing at the 400 Mpx limit); the file is patched, since OpenEXR
// will not write one.
// The same overflow in the preview's size, unsigned: 2^31 x 2^31 x 4 bytes wraps to 0, so an
// 8-byte preview declaring it passed as exactly its size and OpenEXR allocated 2^62 pixels.
TEST(ExrHeader, PreviewWhoseSizeWrapsIsRefusedBeforeOpenExrAllocates) {
    const std::string dir = fixtures::scratch("exr-preview-wraps");
    save_image(cv::Mat(4, 6, CV_32FC3, cv::Scalar(0.5, 1, 2)), dir + "/good.exr");
    std::vector<char> b = bytes_of(dir + "/good.exr");
    // A first attribute after the magic and version: "preview", type "preview", 8 bytes: width, height.
    const std::string preview("preview\0preview\0\x08\0\0\0\0\0\0\x80\0\0\0\x80", 28);
    b.insert(b.begin() + 8, preview.begin(), preview.end());
    std::ofstream(dir + "/wraps.exr", std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
    try {
        load_image(dir + "/wraps.exr");
        FAIL() << "a 2^31 x 2^31 preview in 8 bytes was accepted";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::IO);
        EXPECT_NE(std::string(e.what()).find(dir + "/wraps.exr: corrupt EXR header: attribute 'preview' (preview) declares 8 bytes, but its value takes more"),
                  std::string::npos) << e.what();
    }
}

TEST(ExrHeader, DataWindowFarFromTheOriginIsAnErrorNamingFileAndField) {
    const std::string dir = fixtures::scratch("exr-far-window");
    write_windowed_exr(dir + "/near.exr", Imath::Box2i(Imath::V2i(-3, -2), Imath::V2i(1, 1)));
    std::vector<char> b = bytes_of(dir + "/near.exr");
    const std::string name("dataWindow\0box2i\0", 17);
    const auto at = std::search(b.begin(), b.end(), name.begin(), name.end());
    ASSERT_NE(at, b.end());
    // After the name, the type and the 4-byte size: min.x, min.y, max.x, max.y (little-endian int32).
    const int32_t window[4] = {-(1 << 30) - 5, -2, -(1 << 30) - 1, 1};
    std::memcpy(&*(at + static_cast<std::ptrdiff_t>(name.size()) + 4), window, sizeof window);
    std::ofstream(dir + "/far.exr", std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
    try {
        load_image(dir + "/far.exr");
        FAIL() << "a data window 2^30 pixels from the origin was read";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::IO);
        EXPECT_NE(std::string(e.what()).find("far.exr"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("data window"), std::string::npos) << e.what();
    }
}
