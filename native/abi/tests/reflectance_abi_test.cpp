// The mirror-reflectance section of the C ABI, as a user calls it: a filmed frames folder in,
// the rig with its reflectance out, against the studio's truth.
#include "probetool/probetool.h"
#include "abi_fixtures.hpp"
#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <cstdio>
#include <filesystem>
#include <string>

namespace {

pt_camera* opencv4_camera() {
    return pt::fixtures::abi_camera("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0});
}

// A folder filmed by the studio with the table in the mirror, on an orbit at `height_m`.
void film(const pt_camera* cam, const pt_rig& rig, double radius_m, double height_m, int frames, const std::string& dir) {
    pt_studio_options so;
    pt_studio_options_defaults(&so);
    EXPECT_EQ(so.mirror_reflects_table, 1);  // on by default: the ball mirrors the table, as a real one does
    const std::string hdri = pt::fixtures::hdri("courtyard");
    so.hdri_path = hdri.c_str();
    so.rig = rig;
    so.mirror_reflects_table = 1;
    // The table in the mirror alone (as the calibration suite): vignetting differs between the
    // border seen directly and mirrored, this close orbit's motion blur smears the tag.
    so.support = PT_SUPPORT_NONE;
    so.camera_body = 0;
    so.vignetting = so.chromatic_aberration = so.white_balance_drift = 0;
    so.motion_blur = 0;
    pt_studio* studio = nullptr;
    ASSERT_EQ(pt_studio_create(&so, cam, &studio), PT_OK) << pt_last_error();
    pt_sequence_options seq;
    pt_sequence_options_defaults(&seq);
    seq.frame_count = frames;
    seq.orbit_radius_m = radius_m;
    seq.orbit_height_m = height_m;
    seq.orbit_start_deg = -160;
    seq.orbit_sweep_deg = 40;
    seq.truth_env_height = 16;
    seq.jpeg_quality = 0;  // PNG: JPEG's 4:2:0 chroma blurs the thin border's blue
    ASSERT_EQ(pt_studio_write_sequence(studio, &seq, dir.c_str(), nullptr, nullptr), PT_OK) << pt_last_error();
    pt_studio_destroy(studio);
}

}  // namespace

TEST(AbiReflectance, FromAFilmedFolderUpdatesTheRig) {
    const std::string dir = pt::fixtures::scratch("abi-calibrate-reflectance");
    pt_camera* cam = opencv4_camera();
    pt_rig truth;
    pt_rig_defaults(&truth);
    const double rho[3] = {0.80, 0.72, 0.60};
    for (int c = 0; c < 3; ++c) truth.sphere_reflectance[c] = rho[c];
    // Low over the tag, looking past it at the sphere: the tag's reflection is large.
    film(cam, truth, 0.22, 0.16, 3, dir);
    pt_rig nominal = truth;
    for (int c = 0; c < 3; ++c) nominal.sphere_reflectance[c] = 0.5;  // what a user starts from
    pt_rig out;
    out.struct_size = sizeof out;
    pt_calibrate_reflectance_result r;
    r.struct_size = sizeof r;
    int calls = 0;
    const std::string report = dir + "/report/report.json";
    std::filesystem::create_directories(dir + "/report");
    ASSERT_EQ(pt_calibrate_reflectance(dir.c_str(), nullptr, cam, &nominal, nullptr, report.c_str(),
                                       [](void* u, double, const char*) { return ++*static_cast<int*>(u), 0; }, &calls, &out, &r),
              PT_OK)
        << pt_last_error();
    std::printf("reflectance %.4f %.4f %.4f (truth 0.80 0.72 0.60), %d direct, %d mirror pixels, %d views, spread %.4f %.4f %.4f, %.3f s\n",
                r.reflectance[0], r.reflectance[1], r.reflectance[2], r.direct_pixels, r.mirror_pixels, r.views_used,
                r.view_spread[0], r.view_spread[1], r.view_spread[2], r.time_s);
    EXPECT_GT(calls, 3);
    EXPECT_EQ(r.views_used, 3);
    EXPECT_EQ(r.views_rejected, 0);
    EXPECT_EQ(r.response_source, PT_HDR_RESPONSE_FRAMES_JSON);
    // 8-bit sRGB frames with noise, poses from the tag: within 3% per channel of the truth.
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(r.reflectance[c], rho[c], 0.03 * rho[c]) << c;
        EXPECT_EQ(out.sphere_reflectance[c], r.reflectance[c]);
        EXPECT_EQ(out.sphere_center_m[c], nominal.sphere_center_m[c]);  // only the reflectance changes
    }
    EXPECT_EQ(out.sphere_radius_m, nominal.sphere_radius_m);
    EXPECT_TRUE(std::filesystem::exists(report));
    pt_camera_destroy(cam);
}

TEST(AbiReflectance, ErrorsSayWhatIsWrong) {
    const std::string dir = pt::fixtures::scratch("abi-calibrate-reflectance-errors");
    pt_camera* cam = opencv4_camera();
    pt_rig rig, out;
    pt_rig_defaults(&rig);
    EXPECT_EQ(pt_calibrate_reflectance(nullptr, nullptr, cam, &rig, nullptr, nullptr, nullptr, nullptr, &out, nullptr),
              PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("frames_dir"), std::string::npos);
    EXPECT_EQ(pt_calibrate_reflectance(dir.c_str(), nullptr, cam, &rig, nullptr, nullptr, nullptr, nullptr, &out, nullptr), PT_ERROR_IO);
    EXPECT_NE(std::string(pt_last_error()).find("frames.json"), std::string::npos);
    pt_calibrate_reflectance_options o;
    pt_calibrate_reflectance_options_defaults(&o);
    o.low_code = 250;
    EXPECT_EQ(pt_calibrate_reflectance(dir.c_str(), nullptr, cam, &rig, &o, nullptr, nullptr, nullptr, &out, nullptr),
              PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("options.low_code"), std::string::npos);
    // From high above the tag's reflection in the sphere is a few pixels: refused, with advice.
    film(cam, rig, 0.1, 0.7, 1, dir);
    EXPECT_EQ(pt_calibrate_reflectance(dir.c_str(), nullptr, cam, &rig, nullptr, nullptr, nullptr, nullptr, &out, nullptr),
              PT_ERROR_NOT_FOUND);
    EXPECT_NE(std::string(pt_last_error()).find("low over the tag"), std::string::npos) << pt_last_error();
    pt_camera_destroy(cam);
}
