// The calibration section of the C ABI, as a user calls it: image files in, a camera model
// or a rig out, against known truth.
#include "probetool/probetool.h"
#include "abi_fixtures.hpp"
#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace {

// A chessboard (inner corners cols x rows, square s) filmed by a pinhole camera: each pixel
// maps back to the board through the inverse homography, 3x3 samples a pixel.
void write_board_png(const std::string& path, double f, double cx, double cy, const double R[9], const double t[3], int cols,
                     int rows, double s) {
    const int W = 640, H = 480;
    std::vector<uint8_t> px(W * H);
    // H = K [r1 r2 t]; invert the 3x3 by cofactors.
    double M[9] = {f * R[0] + cx * R[6], f * R[1] + cx * R[7], f * t[0] + cx * t[2],
                   f * R[3] + cy * R[6], f * R[4] + cy * R[7], f * t[1] + cy * t[2],
                   R[6], R[7], t[2]};
    double I[9] = {M[4] * M[8] - M[5] * M[7], M[2] * M[7] - M[1] * M[8], M[1] * M[5] - M[2] * M[4],
                   M[5] * M[6] - M[3] * M[8], M[0] * M[8] - M[2] * M[6], M[2] * M[3] - M[0] * M[5],
                   M[3] * M[7] - M[4] * M[6], M[1] * M[6] - M[0] * M[7], M[0] * M[4] - M[1] * M[3]};
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            double sum = 0;
            for (int sy = 0; sy < 3; ++sy)
                for (int sx = 0; sx < 3; ++sx) {
                    const double u = x + (sx - 1) / 3.0, v = y + (sy - 1) / 3.0;
                    const double w = I[6] * u + I[7] * v + I[8];
                    const double bx = (I[0] * u + I[1] * v + I[2]) / w, by = (I[3] * u + I[4] * v + I[5]) / w;
                    const double a = std::floor(bx / s + 1), c = std::floor(by / s + 1);
                    double val = 0.5;
                    if (a >= 0 && c >= 0 && a <= cols && c <= rows)
                        val = (static_cast<long>(a + c) % 2 == 0) ? 0.05 : 0.95;
                    else if (a >= -1 && c >= -1 && a <= cols + 1 && c <= rows + 1)
                        val = 0.95;
                    sum += val;
                }
            px[y * W + x] = static_cast<uint8_t>(std::lround(255 * sum / 9));
        }
    pt_image* img = nullptr;
    ASSERT_EQ(pt_image_create(W, H, 1, PT_PIXEL_U8, &img), PT_OK);
    ASSERT_EQ(pt_image_write_pixels(img, px.data(), px.size()), PT_OK);
    ASSERT_EQ(pt_image_save(img, path.c_str(), 0), PT_OK) << pt_last_error();
    pt_image_destroy(img);
}

void rotation(double ax, double ay, double R[9]) {
    const double cx = std::cos(ax), sx = std::sin(ax), cy = std::cos(ay), sy = std::sin(ay);
    const double r[9] = {cy, sx * sy, cx * sy, 0, cx, -sx, -sy, sx * cy, cx * cy};  // Ry * Rx
    for (int i = 0; i < 9; ++i) R[i] = r[i];
}

}  // namespace

TEST(AbiCalibration, CameraFromChessboardFilesAgainstTheTruth) {
    const std::string dir = pt::fixtures::scratch("abi-calibrate-camera");
    const int cols = 9, rows = 6;
    const double s = 0.03, f = 700, cx = 318, cy = 242;
    std::vector<std::string> files;
    const double tilts[5][2] = {{0.35, 0}, {-0.35, 0.1}, {0, 0.4}, {0.1, -0.4}, {0.3, 0.3}};
    for (int i = 0; i < 5; ++i) {
        double R[9];
        rotation(tilts[i][0], tilts[i][1], R);
        // Board middle on the optical axis, 0.55 m away.
        const double mid[2] = {0.5 * (cols - 1) * s, 0.5 * (rows - 1) * s};
        const double t[3] = {-(R[0] * mid[0] + R[1] * mid[1]) + 0.02 * (i % 3 - 1), -(R[3] * mid[0] + R[4] * mid[1]),
                             0.55 - (R[6] * mid[0] + R[7] * mid[1])};
        files.push_back(dir + "/board_" + std::to_string(i) + ".png");
        write_board_png(files.back(), f, cx, cy, R, t, cols, rows, s);
    }
    files.push_back(dir + "/blank.png");  // no board: skipped and reported
    {
        pt_image* img = nullptr;
        ASSERT_EQ(pt_image_create(640, 480, 1, PT_PIXEL_U8, &img), PT_OK);
        ASSERT_EQ(pt_image_save(img, files.back().c_str(), 0), PT_OK);
        pt_image_destroy(img);
    }
    std::vector<const char*> paths;
    for (const auto& p : files) paths.push_back(p.c_str());
    pt_calibrate_camera_options o;
    pt_calibrate_camera_options_defaults(&o);
    o.lensmodel = "LENSMODEL_PINHOLE";
    pt_calibrate_camera_result r;
    r.struct_size = sizeof r;
    const std::string cam = dir + "/cam.cameramodel", report = dir + "/report.json";
    ASSERT_EQ(pt_calibrate_camera(paths.data(), paths.size(), "chessboard:9x6:0.03", &o, cam.c_str(), report.c_str(), nullptr,
                                  nullptr, &r),
              PT_OK)
        << pt_last_error();
    EXPECT_EQ(r.views_used, 5);
    EXPECT_EQ(r.views_rejected, 1);
    EXPECT_STREQ(r.lensmodel, "LENSMODEL_PINHOLE");
    EXPECT_LT(r.rms_px, 0.1);  // noise-free renders: the detector's own error
    EXPECT_NEAR(r.rms_all_px, r.opencv_rms_px, 0.01 * r.opencv_rms_px);
    pt_camera* loaded = nullptr;
    ASSERT_EQ(pt_camera_load(cam.c_str(), &loaded), PT_OK);
    pt_camera_desc d;
    d.struct_size = sizeof d;
    ASSERT_EQ(pt_camera_describe(loaded, &d), PT_OK);
    EXPECT_NEAR(d.intrinsics[0], f, 0.005 * f);  // 0.5%
    EXPECT_NEAR(d.intrinsics[2], cx, 2.0);
    EXPECT_NEAR(d.intrinsics[3], cy, 2.0);
    pt_camera_destroy(loaded);
    EXPECT_TRUE(std::filesystem::exists(report));
}

TEST(AbiCalibration, BadInputsNameTheFieldOrFile) {
    pt_calibrate_camera_options o;
    pt_calibrate_camera_options_defaults(&o);
    const char* missing[] = {"/nonexistent/a.png", "/nonexistent/b.png", "/nonexistent/c.png"};
    EXPECT_EQ(pt_calibrate_camera(missing, 3, "chessboard:9x6", &o, "/tmp/x.cameramodel", nullptr, nullptr, nullptr, nullptr),
              PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("chessboard:COLSxROWS:SQUARE_M"), std::string::npos) << pt_last_error();
    EXPECT_NE(pt_calibrate_camera(missing, 3, "chessboard:9x6:0.03", &o, "/tmp/x.cameramodel", nullptr, nullptr, nullptr, nullptr),
              PT_OK);
    // Images are read in parallel: the message names whichever missing file failed first.
    EXPECT_NE(std::string(pt_last_error()).find("/nonexistent/"), std::string::npos) << pt_last_error();
    EXPECT_EQ(pt_calibrate_camera(nullptr, 0, "chessboard:9x6:0.03", &o, "/tmp/x", nullptr, nullptr, nullptr, nullptr),
              PT_ERROR_INVALID_ARGUMENT);
    pt_calibrate_sphere_options so;
    pt_calibrate_sphere_options_defaults(&so);
    pt_rig rig;
    pt_rig_defaults(&rig);
    pt_rig out;
    out.struct_size = sizeof out;
    EXPECT_EQ(pt_calibrate_sphere(missing, 3, nullptr, &rig, &so, nullptr, nullptr, nullptr, &out, nullptr),
              PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("camera"), std::string::npos);
}

TEST(AbiCalibration, SphereFromStudioFramesUpdatesTheRig) {
    const std::string dir = pt::fixtures::scratch("abi-calibrate-sphere");
    pt_camera* cam = pt::fixtures::abi_camera("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0});
    ASSERT_NE(cam, nullptr);
    pt_studio_options so;
    pt_studio_options_defaults(&so);
    const std::string hdri = pt::fixtures::hdri("courtyard");
    so.hdri_path = hdri.c_str();
    so.supersampling = 2;
    // The studio's realistic default: the ball on a post mirroring the table, the camera
    // mirrored, vignetting, chromatic aberration, white balance drift, motion blur, JPEG frames.
    pt_studio* studio = nullptr;
    ASSERT_EQ(pt_studio_create(&so, cam, &studio), PT_OK) << pt_last_error();
    // probetool simulate's own sequence: an orbit at the studio's suggested exposure.
    pt_sequence_options seq;
    pt_sequence_options_defaults(&seq);
    seq.frame_count = 6;
    seq.orbit_radius_m = 0.4;
    seq.orbit_height_m = 0.3;
    seq.orbit_start_deg = -140;
    seq.orbit_sweep_deg = 100;
    seq.truth_env_height = 16;
    ASSERT_EQ(pt_studio_write_sequence(studio, &seq, dir.c_str(), nullptr, nullptr), PT_OK) << pt_last_error();
    std::vector<std::string> files;
    for (int i = 0; i < 6; ++i) files.push_back(dir + "/frame_0000" + std::to_string(i) + (seq.jpeg_quality > 0 ? ".jpg" : ".png"));
    pt_studio_destroy(studio);
    std::vector<const char*> paths;
    for (const auto& p : files) paths.push_back(p.c_str());
    pt_rig nominal;
    pt_rig_defaults(&nominal);
    const double truth[3] = {nominal.sphere_center_m[0], nominal.sphere_center_m[1], nominal.sphere_center_m[2]};
    nominal.sphere_center_m[0] += 0.005;  // a hand guess, 5 mm off
    nominal.sphere_center_m[2] -= 0.003;
    pt_calibrate_sphere_options o;
    pt_calibrate_sphere_options_defaults(&o);
    pt_rig out;
    out.struct_size = sizeof out;
    pt_calibrate_sphere_result r;
    r.struct_size = sizeof r;
    int calls = 0;
    const std::string report = dir + "/report.json";
    ASSERT_EQ(pt_calibrate_sphere(paths.data(), paths.size(), cam, &nominal, &o, report.c_str(),
                                  [](void* u, double, const char*) { return ++*static_cast<int*>(u), 0; }, &calls, &out, &r),
              PT_OK)
        << pt_last_error();
    EXPECT_GT(calls, 6);
    // The last view looks past the sphere at the tag, which the sphere hides: skipped, reported.
    EXPECT_GE(r.views_used, 5);
    EXPECT_EQ(r.views_used + r.views_rejected, 6);
    // Centre within 3 mm of the studio's truth and inside the reported 3 sigma per axis
    // (measured 2.77 mm on the real chrome default, Fresnel 1 since d2a34bd: its rim's step is
    // fainter; 1.97 mm on the constant mirror before, enforced 2.5 mm; sigma 1.1-1.4 mm per axis:
    // 5 views of one orbit, each blurred over 5 deg of it; 0.87 mm when the studio's blur was 4
    // sharp copies, the continuous blur smears the tag and the rim over 4-6 px: README, "The
    // continuous motion blur"); radius within 0.75 mm (measured 0.14 mm short, 0.24 mm on the
    // constant mirror: the rim found up to a pixel inside the silhouette where the ball mirrors
    // the table behind it; the 1 mm / 0.5 mm from 8 views are SphereMirror's), and inside
    // the reported 3 sigma.
    const double e = std::hypot(out.sphere_center_m[0] - truth[0], out.sphere_center_m[1] - truth[1], out.sphere_center_m[2] - truth[2]);
    std::printf("centre error %.3f mm, radius error %+.3f mm (sigma %.3f mm)\n", e * 1e3, (out.sphere_radius_m - 0.03) * 1e3,
                r.radius_sigma_mm);
    EXPECT_LT(e, 0.003);
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(out.sphere_center_m[k] - truth[k]) * 1e3, 3 * r.center_sigma_mm[k]) << k;
    EXPECT_NEAR(out.sphere_radius_m, 0.03, 0.00075);
    EXPECT_LT(std::abs(out.sphere_radius_m - 0.03) * 1e3, 3 * r.radius_sigma_mm);
    EXPECT_EQ(out.marker_id, nominal.marker_id);
    EXPECT_TRUE(std::filesystem::exists(report));
    pt_camera_destroy(cam);
}

// An AprilTag grid filmed through a distorting lens, rendered through the ABI itself, calibrated
// through the ABI: the whole path a user without a camera can try.
TEST(AbiCalibration, CameraFromRenderedAprilTagGridAgainstTheTruth) {
    const std::string dir = pt::fixtures::scratch("abi-calibrate-apriltag");
    const double truth[9] = {610, 605, 321, 238, -0.22, 0.08, 0.0006, -0.0004, -0.02};
    pt_camera* camera = pt::fixtures::abi_camera("LENSMODEL_OPENCV5", {610, 605, 321, 238, -0.22, 0.08, 0.0006, -0.0004, -0.02});
    ASSERT_NE(camera, nullptr);
    const char* board = "apriltag:5x4:0.03";
    const int views = 8;
    std::vector<pt_pose> poses(views);
    ASSERT_EQ(pt_board_poses(camera, board, views, 7, 0, poses.data(), poses.size()), PT_OK) << pt_last_error();
    std::vector<std::string> files;
    for (int i = 0; i < views; ++i) {
        pt_image* img = nullptr;
        ASSERT_EQ(pt_board_render(camera, board, &poses[i], 3, 1.0, i, &img), PT_OK) << pt_last_error();
        files.push_back(dir + "/grid_" + std::to_string(i) + ".png");
        ASSERT_EQ(pt_image_save(img, files.back().c_str(), 0), PT_OK) << pt_last_error();
        pt_image_destroy(img);
    }
    std::vector<const char*> paths;
    for (const auto& p : files) paths.push_back(p.c_str());
    pt_calibrate_camera_options o;
    pt_calibrate_camera_options_defaults(&o);
    pt_calibrate_camera_result r;
    r.struct_size = sizeof r;
    const std::string cam = dir + "/cam.cameramodel";
    ASSERT_EQ(pt_calibrate_camera(paths.data(), paths.size(), board, &o, cam.c_str(), nullptr, nullptr, nullptr, &r), PT_OK)
        << pt_last_error();
    EXPECT_EQ(r.views_used, views);
    EXPECT_LT(r.rms_px, 0.25);  // libapriltag's corners on 1-code noise: about 0.1 px
    pt_camera* solved = nullptr;
    ASSERT_EQ(pt_camera_load(cam.c_str(), &solved), PT_OK);
    pt_camera_desc s;
    s.struct_size = sizeof s;
    ASSERT_EQ(pt_camera_describe(solved, &s), PT_OK);
    // 8 views of 80 corners: focal lengths within 0.3%, the centre within 2 px.
    EXPECT_NEAR(s.intrinsics[0], truth[0], 0.003 * truth[0]);
    EXPECT_NEAR(s.intrinsics[1], truth[1], 0.003 * truth[1]);
    EXPECT_NEAR(s.intrinsics[2], truth[2], 2.0);
    EXPECT_NEAR(s.intrinsics[3], truth[3], 2.0);
    // And the board functions name what is wrong.
    EXPECT_EQ(pt_board_poses(camera, "apriltag:5x4", 3, 0, 0, poses.data(), poses.size()), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("TAG_M"), std::string::npos) << pt_last_error();
    EXPECT_EQ(pt_board_poses(camera, board, 9, 0, 0, poses.data(), poses.size()), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("capacity"), std::string::npos) << pt_last_error();
    pt_camera_destroy(solved);
    pt_camera_destroy(camera);
}
