// Forged EXR headers are refused before OpenEXR allocates what they claim (found by fuzz_exr:
// native/fuzz/regressions/fuzz_exr/).
#include "core/error.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"

#include <fstream>
#include <gtest/gtest.h>
#include <iterator>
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

TEST(ExrHeader, TheFuzzersRegressionInputsAreRefused) {
    for (const char* input : {"native/fuzz/regressions/fuzz_exr/forged-attribute-size.exr"}) {
        try {
            load_image(input);
            FAIL() << input << " loaded";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(input), std::string::npos) << e.what();
        }
    }
}
