// Photographs through the C ABI: write a JPEG and a DNG with EXIF, read their info and
// pixels back, and the refusals as statuses with messages naming the file.
#include "probetool/probetool.h"

#include "fixtures.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <string>
#include <vector>

namespace {

pt_image* gradient(pt_pixel_type type, int w, int h) {
    pt_image* img = nullptr;
    EXPECT_EQ(pt_image_create(w, h, 3, type, &img), PT_OK);
    if (type == PT_PIXEL_U8) {
        std::vector<uint8_t> px(static_cast<size_t>(w) * h * 3);
        for (size_t i = 0; i < px.size(); ++i) px[i] = static_cast<uint8_t>(40 + (i * 7) % 160);
        EXPECT_EQ(pt_image_write_pixels(img, px.data(), px.size()), PT_OK);
    } else {
        std::vector<float> px(static_cast<size_t>(w) * h * 3);
        for (size_t i = 0; i < px.size(); ++i) px[i] = 0.01f + 0.9f * static_cast<float>(i) / static_cast<float>(px.size());
        EXPECT_EQ(pt_image_write_pixels(img, px.data(), px.size() * sizeof(float)), PT_OK);
    }
    return img;
}

pt_photo_metadata phone_metadata() {
    pt_photo_metadata m;
    std::memset(&m, 0, sizeof m);
    m.struct_size = sizeof m;
    m.has_exposure_s = 1, m.exposure_s = 1.0 / 500;
    m.has_iso = 1, m.iso = 64;
    m.has_f_number = 1, m.f_number = 1.8;
    m.has_focal_length_mm = 1, m.focal_length_mm = 5.1;
    m.has_focal_length_35mm = 1, m.focal_length_35mm = 24;
    m.has_make = 1, std::strcpy(m.make, "ProbeTool");
    m.has_model = 1, std::strcpy(m.model, "ABI Phone");
    return m;
}

}  // namespace

TEST(PhotoAbi, JpegMetadataRoundTrips) {
    const std::string path = pt::fixtures::scratch("abi-photo-jpeg") + "/p.jpg";
    pt_image* img = gradient(PT_PIXEL_U8, 40, 30);
    const pt_photo_metadata m = phone_metadata();
    ASSERT_EQ(pt_photo_write_jpeg(img, path.c_str(), 90, &m), PT_OK) << pt_last_error();
    pt_image_destroy(img);

    pt_photo_info info{};
    info.struct_size = sizeof info;
    ASSERT_EQ(pt_photo_info_read(path.c_str(), nullptr, &info), PT_OK) << pt_last_error();
    EXPECT_EQ(info.format, PT_PHOTO_JPEG);
    EXPECT_EQ(info.width, 40);
    EXPECT_EQ(info.height, 30);
    EXPECT_EQ(info.channels, 3);
    EXPECT_EQ(info.bits, 8);
    EXPECT_EQ(info.linear, 0);
    const pt_photo_metadata& b = info.metadata;
    EXPECT_TRUE(b.has_exposure_s && b.has_iso && b.has_gain && b.has_f_number && b.has_focal_length_mm && b.has_focal_length_35mm);
    EXPECT_DOUBLE_EQ(b.exposure_s, 1.0 / 500);
    EXPECT_DOUBLE_EQ(b.iso, 64);
    EXPECT_DOUBLE_EQ(b.gain, 0.64);
    EXPECT_NEAR(b.f_number, 1.8, 1e-9);
    EXPECT_NEAR(b.focal_length_mm, 5.1, 1e-9);
    EXPECT_DOUBLE_EQ(b.focal_length_35mm, 24);
    EXPECT_STREQ(b.make, "ProbeTool");
    EXPECT_STREQ(b.model, "ABI Phone");
    EXPECT_EQ(b.has_sensor_width_mm, 0);  // not written, so not present

    pt_image* back = nullptr;
    ASSERT_EQ(pt_photo_load(path.c_str(), nullptr, &back, nullptr), PT_OK) << pt_last_error();
    pt_image_info ii{};
    pt_image_get_info(back, &ii);
    EXPECT_EQ(ii.type, PT_PIXEL_U8);
    EXPECT_EQ(ii.width, 40);
    pt_image_destroy(back);
}

TEST(PhotoAbi, DngIsLinearFloatWithExposure) {
    const std::string path = pt::fixtures::scratch("abi-photo-dng") + "/r.dng";
    pt_image* img = gradient(PT_PIXEL_F32, 32, 24);
    std::vector<float> written(32 * 24 * 3);
    ASSERT_EQ(pt_image_read_pixels(img, written.data(), written.size() * sizeof(float)), PT_OK);
    pt_photo_metadata m = phone_metadata();
    ASSERT_EQ(pt_photo_write_dng(img, path.c_str(), &m), PT_OK) << pt_last_error();
    pt_image_destroy(img);

    pt_image* back = nullptr;
    pt_photo_info info{};
    info.struct_size = sizeof info;
    ASSERT_EQ(pt_photo_load(path.c_str(), nullptr, &back, &info), PT_OK) << pt_last_error();
    EXPECT_EQ(info.format, PT_PHOTO_RAW);
    EXPECT_EQ(info.linear, 1);
    EXPECT_EQ(info.bits, 16);
    EXPECT_DOUBLE_EQ(info.metadata.exposure_s, 1.0 / 500);
    EXPECT_DOUBLE_EQ(info.metadata.iso, 64);
    pt_image_info ii{};
    pt_image_get_info(back, &ii);
    ASSERT_EQ(ii.type, PT_PIXEL_F32);
    ASSERT_EQ(ii.width, 32);
    std::vector<float> px(written.size());
    ASSERT_EQ(pt_image_read_pixels(back, px.data(), px.size() * sizeof(float)), PT_OK);
    // LibRaw's linear decode gives the written values: 16-bit quantisation and LibRaw's
    // truncating colour conversion, within 3 codes of 65535 (5e-5).
    double worst = 0;
    for (size_t i = 0; i < px.size(); ++i) worst = std::max(worst, std::fabs(static_cast<double>(px[i]) - written[i]));
    EXPECT_LT(worst, 5e-5);
    pt_image_destroy(back);
}

TEST(PhotoAbi, RefusalsAreStatusesNamingTheFile) {
    const std::string dir = pt::fixtures::scratch("abi-photo-refusals");
    pt_photo_info info{};
    info.struct_size = sizeof info;
    EXPECT_EQ(pt_photo_info_read((dir + "/missing.jpg").c_str(), nullptr, &info), PT_ERROR_IO);
    EXPECT_NE(std::string(pt_last_error()).find("missing.jpg"), std::string::npos) << pt_last_error();
    { std::ofstream(dir + "/empty.png"); }
    EXPECT_EQ(pt_photo_info_read((dir + "/empty.png").c_str(), nullptr, &info), PT_ERROR_FORMAT);
    EXPECT_NE(std::string(pt_last_error()).find("empty.png: empty file"), std::string::npos) << pt_last_error();
    pt_image* img = nullptr;
    EXPECT_EQ(pt_photo_load((dir + "/empty.png").c_str(), nullptr, &img, nullptr), PT_ERROR_FORMAT);
    EXPECT_EQ(img, nullptr);
    // Options below the photo's size refuse it.
    pt_image* rgb = gradient(PT_PIXEL_U8, 20, 20);
    ASSERT_EQ(pt_photo_write_jpeg(rgb, (dir + "/ok.jpg").c_str(), 80, nullptr), PT_OK);
    pt_image_destroy(rgb);
    pt_photo_options o;
    pt_photo_options_defaults(&o);
    EXPECT_EQ(o.max_pixels, 400000000);
    o.max_pixels = 100;
    EXPECT_EQ(pt_photo_load((dir + "/ok.jpg").c_str(), &o, &img, nullptr), PT_ERROR_FORMAT);
    EXPECT_NE(std::string(pt_last_error()).find("20x20 pixels"), std::string::npos) << pt_last_error();
    // pt_photo_info has one released layout: a smaller struct is a mirror missing fields, refused.
    pt_photo_info small{};
    small.struct_size = offsetof(pt_photo_info, metadata);
    EXPECT_EQ(pt_photo_info_read((dir + "/ok.jpg").c_str(), nullptr, &small), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("matches no layout"), std::string::npos) << pt_last_error();
}
