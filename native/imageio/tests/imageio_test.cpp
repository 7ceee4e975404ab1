#include "core/error.hpp"
#include "imageio/imageio.hpp"
#include "fixtures.hpp"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <gtest/gtest.h>
#include <cmath>
#include <limits>

using namespace pt;

TEST(ImageIo, ReadsEveryBlenderHdriWithDwab) {
    for (const char* name : fixtures::kHdris) {
        LoadReport report;
        const cv::Mat env = load_image(fixtures::hdri(name), &report);
        EXPECT_EQ(env.type(), CV_32FC3) << name;
        EXPECT_EQ(env.cols, 1024) << name;
        EXPECT_EQ(env.rows, 512) << name;
        double lo, hi;
        cv::minMaxLoc(env.reshape(1), &lo, &hi);
        EXPECT_GE(lo, 0.0) << name << ": negatives must be gone";
        EXPECT_TRUE(std::isfinite(hi)) << name;
        EXPECT_LE(report.most_negative, 0.0);
    }
}

TEST(ImageIo, NegativesFromCompressionAreCountedAndZeroed) {
    // blender-data's DWAB HDRIs hold small negative values. At least one must, or the
    // loader's policy is untested on real data.
    int64_t negatives = 0;
    for (const char* name : fixtures::kHdris) {
        LoadReport report;
        load_image(fixtures::hdri(name), &report);
        negatives += report.negative_count;
        EXPECT_GT(report.most_negative, -1.0) << name << ": negatives should be small";
    }
    EXPECT_GT(negatives, 0);
}

TEST(ImageIo, NanAndInfAreSanitised) {
    const std::string path = fixtures::scratch("exr-nan") + "/bad.exr";
    // A float EXR holding NaN, +Inf, -Inf and a negative, written with OpenEXR directly.
    std::vector<float> px = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                             -std::numeric_limits<float>::infinity(), -0.5f, 1.0f, 2.0f};
    {
        Imf::Header header(2, 1);
        for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
        Imf::OutputFile file(path.c_str(), header);
        Imf::FrameBuffer fb;
        const char* names[3] = {"R", "G", "B"};
        for (int c = 0; c < 3; ++c)
            fb.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(px.data() + c), 3 * sizeof(float), 6 * sizeof(float)));
        file.setFrameBuffer(fb);
        file.writePixels(1);
    }
    LoadReport report;
    const cv::Mat img = load_image(path, &report);
    EXPECT_EQ(report.nan_count, 1);
    EXPECT_EQ(report.inf_count, 2);
    EXPECT_EQ(report.negative_count, 1);
    EXPECT_DOUBLE_EQ(report.most_negative, -0.5);
    const cv::Vec3f a = img.at<cv::Vec3f>(0, 0), b = img.at<cv::Vec3f>(0, 1);
    EXPECT_EQ(a, cv::Vec3f(0, 65504, 0));
    EXPECT_EQ(b, cv::Vec3f(0, 1, 2));
}

TEST(ImageIo, ExrRoundTripHalfAndFloat) {
    const std::string dir = fixtures::scratch("exr-roundtrip");
    cv::Mat img(7, 9, CV_32FC3);
    cv::randu(img, 0.0, 1000.0);
    for (bool f32 : {false, true}) {
        const std::string path = dir + (f32 ? "/f.exr" : "/h.exr");
        save_image(img, path, f32, {{"probetool.note", "hello"}});
        const cv::Mat back = load_image(path);
        ASSERT_EQ(back.size(), img.size());
        for (int i = 0; i < 7 * 9 * 3; ++i) {
            const float a = img.ptr<float>()[i], b = back.ptr<float>()[i];
            EXPECT_NEAR(b, a, f32 ? 0.0 : a * 1e-3 + 1e-3);
        }
        EXPECT_EQ(read_exr_attributes(path).at("probetool.note"), "hello");
    }
}

TEST(ImageIo, RefusesToWriteWhatHalfCannotHold) {
    cv::Mat img(2, 2, CV_32FC3, cv::Scalar::all(1e6));
    const std::string path = fixtures::scratch("exr-big") + "/big.exr";
    try {
        save_image(img, path);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("pixel (0,0)"), std::string::npos) << e.what();
    }
    EXPECT_NO_THROW(save_image(img, path, true));
}

TEST(ImageIo, PngRoundTripKeepsRgbOrder) {
    const std::string path = fixtures::scratch("png") + "/a.png";
    cv::Mat img(4, 5, CV_8UC3, cv::Scalar(255, 10, 0));  // red in RGB order
    save_image(img, path);
    const cv::Mat back = load_image(path);
    EXPECT_EQ(back.at<cv::Vec3b>(2, 3), cv::Vec3b(255, 10, 0));
}

TEST(ImageIo, MissingFileNamesTheFile) {
    try {
        load_image("/nonexistent/frame.png");
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::IO);
        EXPECT_NE(std::string(e.what()).find("/nonexistent/frame.png"), std::string::npos);
    }
    EXPECT_THROW(load_image("/nonexistent/env.exr"), Error);
}
