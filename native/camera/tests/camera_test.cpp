#include "camera/camera_model.hpp"
#include "core/error.hpp"
#include "comma_locale.hpp"
#include "fixtures.hpp"

#include <opencv2/calib3d.hpp>
#include <gtest/gtest.h>
#include <cstdio>
#include <fstream>
#include <random>

using namespace pt;

static CameraModel opencv8_camera() {
    return CameraModel("LENSMODEL_OPENCV8",
                       {1050, 1045, 641.5, 358.2, -0.21, 0.08, 0.0007, -0.0004, -0.012, 0.03, -0.01, 0.005}, 1280, 720);
}

TEST(CameraModel, ProjectionAgreesWithOpenCv) {
    const CameraModel cam = opencv8_camera();
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    std::vector<cv::Point3d> pts;
    for (int i = 0; i < 200; ++i) {
        const double y = u(rng), x = u(rng);  // one draw per declarator, GCC's order of a call's arguments
        pts.emplace_back(x, y * 0.6, 1.0);
    }
    std::vector<cv::Point2d> ocv;
    const auto& k = cam.intrinsics();
    const cv::Matx33d K(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, std::vector<double>(k.begin() + 4, k.end()), ocv);
    for (size_t i = 0; i < pts.size(); ++i) {
        const cv::Point2d q = cam.project(Vec3(pts[i].x, pts[i].y, pts[i].z));
        EXPECT_NEAR(q.x, ocv[i].x, 1e-6);
        EXPECT_NEAR(q.y, ocv[i].y, 1e-6);
    }
}

TEST(CameraModel, RayGridReprojectsWithinAHundredthOfAPixel) {
    const CameraModel cam = opencv8_camera();
    const RayGrid grid(cam);
    double worst = 0;
    for (double y = -0.5; y < 720; y += 13.37)
        for (double x = -0.5; x < 1280; x += 11.11) {
            const cv::Point2d q = cam.project(grid.ray(x, y));
            worst = std::max(worst, std::hypot(q.x - x, q.y - y));
        }
    EXPECT_LT(worst, 0.01);
}

TEST(CameraModel, SaveLoadRoundTripAndMrcalReadsIt) {
    const std::string path = fixtures::scratch("cameramodel") + "/cam.cameramodel";
    const CameraModel cam = opencv8_camera();
    cam.save(path);
    const CameraModel back = CameraModel::load(path);
    EXPECT_EQ(back.lensmodel(), "LENSMODEL_OPENCV8");
    EXPECT_EQ(back.width(), 1280);
    ASSERT_EQ(back.intrinsics().size(), cam.intrinsics().size());
    for (size_t i = 0; i < cam.intrinsics().size(); ++i) EXPECT_DOUBLE_EQ(back.intrinsics()[i], cam.intrinsics()[i]);
    // mrcal's own Python tools read the file (Debian's python3-mrcal).
    const std::string cmd = "/usr/bin/python3 -c \"import mrcal,sys; m=mrcal.cameramodel('" + path +
                            "'); l,i=m.intrinsics(); sys.exit(0 if l=='LENSMODEL_OPENCV8' and abs(i[0]-1050)<1e-9 else 3)\"";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
}

TEST(CameraModel, BadInputIsAClearError) {
    EXPECT_THROW(CameraModel("LENSMODEL_NOPE", {1, 1, 1, 1}, 10, 10), Error);
    try {
        CameraModel("LENSMODEL_OPENCV4", {1, 1, 1, 1}, 10, 10);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("takes 8 values"), std::string::npos) << e.what();
    }
    const std::string dir = fixtures::scratch("cameramodel-bad");
    std::ofstream(dir + "/bad.cameramodel") << "{ 'lensmodel': 'LENSMODEL_PINHOLE', 'intrinsics': [1,2] }";
    try {
        CameraModel::load(dir + "/bad.cameramodel");
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::Format);
        EXPECT_NE(std::string(e.what()).find("bad.cameramodel"), std::string::npos);
    }
    EXPECT_THROW(CameraModel::load(dir + "/missing.cameramodel"), Error);
}

// fuzz_cameramodel's finding (native/fuzz/regressions/fuzz_cameramodel/): mrcal 2.2's parser reads
// past the end of the text when a string or a comment is still open there, and crashed in a memcpy
// on this 75-byte file. CameraModel::load refuses it before mrcal sees it, naming file and field.
TEST(CameraModel, TextThatMrcal22ReadsPastTheEndOfIsRefusedNamingFileAndField) {
    const std::string dir = fixtures::scratch("cameramodel-open-string");
    const auto refusal = [&](const std::string& name, const std::string& text) {
        std::ofstream(dir + "/" + name, std::ios::binary) << text;
        try {
            CameraModel::load(dir + "/" + name);
        } catch (const Error& e) {
            EXPECT_EQ(e.status(), Status::Format) << e.what();
            return std::string(e.what());
        }
        return std::string("loaded");
    };
    const std::string found = refusal("found.cameramodel",
                                      "# written by ProbeTool 0.1\n{\n    'lensmodel':  'LENSOODEL_# written by OPEP");
    EXPECT_NE(found.find("found.cameramodel: line 3: the value after 'lensmodel': the string opened with ' is not closed"),
              std::string::npos) << found;
    // The fuzzer's own 75 bytes, replayed from the regression folder.
    const std::string input = "native/fuzz/regressions/fuzz_cameramodel/unclosed-string-at-the-end.cameramodel";
    try {
        CameraModel::load(input);
        ADD_FAILURE() << input << " loaded";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(input + ": line 3: the value after 'lensmodel'"), std::string::npos) << e.what();
    }
    const std::string key = refusal("key.cameramodel", "{\n 'lensmodel': 'LENSMODEL_PINHOLE',\n 'intrin");
    EXPECT_NE(key.find("key.cameramodel: line 3: a key"), std::string::npos) << key;
    const std::string comment = refusal("comment.cameramodel", "{ 'lensmodel': 'LENSMODEL_PINHOLE', # no newline");
    EXPECT_NE(comment.find("comment.cameramodel: line 1: the last comment has no newline"), std::string::npos) << comment;

    // Quotes inside comments and '#' inside strings are what mrcal reads too: this model loads.
    std::ofstream(dir + "/fine.cameramodel") << "# it's a comment with a quote\n{\n 'lensmodel': \"LENSMODEL_PINHOLE\", # 'x\n"
                                                " 'intrinsics': [ 500, 500, 319.5, 239.5 ], 'imagersize': [ 640, 480 ],\n"
                                                " 'extrinsics': [ 0, 0, 0, 0, 0, 0 ]\n}\n";
    const CameraModel fine = CameraModel::load(dir + "/fine.cameramodel");
    EXPECT_EQ(fine.width(), 640);
    EXPECT_DOUBLE_EQ(fine.intrinsics()[2], 319.5);
}

// A host's decimal comma (de_DE): printf("%.17g") wrote "1050,5" and mrcal's parser (strtod)
// refused "1050.5" there; the file is the same and reads back the same under any locale.
TEST(CameraModel, SaveLoadUnderACommaLocale) {
    const std::string dir = fixtures::scratch("cameramodel-locale");
    const CameraModel cam = opencv8_camera();
    cam.save(dir + "/c.cameramodel");  // in the C locale
    std::string text_c, text_comma;
    {
        ASSERT_COMMA_LOCALE(locale);
        cam.save(dir + "/comma.cameramodel");
        const CameraModel back = CameraModel::load(dir + "/c.cameramodel");
        ASSERT_EQ(back.intrinsics().size(), cam.intrinsics().size());
        for (size_t i = 0; i < cam.intrinsics().size(); ++i) EXPECT_EQ(back.intrinsics()[i], cam.intrinsics()[i]) << i;
        EXPECT_EQ(CameraModel::load(dir + "/comma.cameramodel").intrinsics(), cam.intrinsics());
    }
    for (auto [file, text] : {std::pair{"/c.cameramodel", &text_c}, std::pair{"/comma.cameramodel", &text_comma}}) {
        std::ifstream in(dir + file);
        *text = std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    }
    EXPECT_EQ(text_comma, text_c);
    EXPECT_NE(text_c.find("641.5"), std::string::npos) << text_c;
}
