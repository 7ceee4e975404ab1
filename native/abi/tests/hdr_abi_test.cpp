// The HDR part of the C ABI: calibrate and merge a studio bracket folder, and the errors.
#include "probetool/probetool.h"
#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <fstream>
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>
#include <filesystem>
#include <string>

namespace {

// A static bracket of 4 exposures written by the studio (orbit sweep 0).
std::string write_bracket(const std::string& name) {
    const std::string dir = pt::fixtures::scratch(name);
    pt_camera_desc desc;
    pt_camera_desc_defaults(&desc);
    desc.width = 480, desc.height = 270;
    desc.intrinsics[0] = desc.intrinsics[1] = 0.866 * 480, desc.intrinsics[2] = 239.5, desc.intrinsics[3] = 134.5;
    pt_camera* cam = nullptr;
    EXPECT_EQ(pt_camera_create(&desc, &cam), PT_OK) << pt_last_error();
    const std::string hdri = pt::fixtures::hdri("interior");
    pt_studio_options so;
    pt_studio_options_defaults(&so);
    so.hdri_path = hdri.c_str();
    so.supersampling = 1;
    // A bracket as a camera with its white balance locked writes it, lossless: the response
    // calibration assumes one colour balance over the bracket.
    so.white_balance_drift = 0;
    pt_studio* studio = nullptr;
    EXPECT_EQ(pt_studio_create(&so, cam, &studio), PT_OK) << pt_last_error();
    pt_sequence_options seq;
    pt_sequence_options_defaults(&seq);
    seq.frame_count = 4;
    seq.orbit_sweep_deg = 0;
    const double t[4] = {0.0005, 0.002, 0.008, 0.032};
    for (int i = 0; i < 4; ++i) seq.exposures_s[i] = t[i];
    seq.exposure_count = 4;
    seq.truth_env_height = 16;
    seq.jpeg_quality = 0;
    EXPECT_EQ(pt_studio_write_sequence(studio, &seq, dir.c_str(), nullptr, nullptr), PT_OK) << pt_last_error();
    pt_studio_destroy(studio);
    pt_camera_destroy(cam);
    return dir;
}

}  // namespace

TEST(AbiHdr, CalibrateThenMergeAFolder) {
    const std::string dir = write_bracket("abi-hdr");
    const std::string response = dir + "/response.json", merged = dir + "/merged.exr", clipped = dir + "/clipped.exr";
    pt_hdr_calibration_report cr{};
    cr.struct_size = sizeof cr;
    ASSERT_EQ(pt_hdr_calibrate_response(dir.c_str(), nullptr, response.c_str(), &cr), PT_OK) << pt_last_error();
    EXPECT_EQ(cr.frame_count, 4);
    EXPECT_GT(cr.samples[0], 100);
    std::vector<float> lin(768);
    ASSERT_EQ(pt_hdr_response_load(response.c_str(), lin.data(), lin.size()), PT_OK) << pt_last_error();
    EXPECT_FLOAT_EQ(lin[255], 1.0f);
    // The studio films through sRGB: code 128 is 0.216 linear; tolerance 25% (a small, dim frame).
    EXPECT_NEAR(lin[128] / 0.2158, 1.0, 0.25);

    pt_hdr_merge_report mr{};
    mr.struct_size = sizeof mr;
    ASSERT_EQ(pt_hdr_merge(dir.c_str(), response.c_str(), nullptr, merged.c_str(), clipped.c_str(), &mr), PT_OK) << pt_last_error();
    EXPECT_EQ(mr.response_source, PT_HDR_RESPONSE_FILE);
    EXPECT_EQ(mr.frame_count, 4);
    EXPECT_DOUBLE_EQ(mr.min_exposure_s, 0.0005);
    EXPECT_TRUE(std::isfinite(mr.max_radiance) && mr.max_radiance > 0);
    pt_image* img = nullptr;
    ASSERT_EQ(pt_image_load(merged.c_str(), nullptr, &img), PT_OK) << pt_last_error();
    pt_image_info info;
    pt_image_get_info(img, &info);
    EXPECT_EQ(info.width, 480);
    EXPECT_EQ(info.type, PT_PIXEL_F32);
    pt_image_destroy(img);
    // Without a response file: frames.json names the studio's.
    ASSERT_EQ(pt_hdr_merge(dir.c_str(), nullptr, nullptr, merged.c_str(), nullptr, &mr), PT_OK) << pt_last_error();
    EXPECT_EQ(mr.response_source, PT_HDR_RESPONSE_FRAMES_JSON);

    // Direction space, with the true poses the studio wrote.
    pt_camera* cam = nullptr;
    ASSERT_EQ(pt_camera_load((dir + "/camera.cameramodel").c_str(), &cam), PT_OK) << pt_last_error();
    pt_rig rig;
    rig.struct_size = sizeof rig;
    ASSERT_EQ(pt_rig_load((dir + "/rig.json").c_str(), &rig), PT_OK) << pt_last_error();
    std::vector<pt_pose> poses;
    const nlohmann::json truth = nlohmann::json::parse(std::ifstream(dir + "/truth/poses.json"));
    for (const auto& p : truth["poses"]) {
        pt_pose pose;
        for (int i = 0; i < 9; ++i) pose.rotation[i] = p["R_cm"][i].get<double>();
        for (int i = 0; i < 3; ++i) pose.translation_m[i] = p["t_cm_m"][i].get<double>();
        poses.push_back(pose);
    }
    ASSERT_EQ(poses.size(), 4u);
    pt_hdr_direction_merge_options dopt;
    pt_hdr_direction_merge_options_defaults(&dopt);
    dopt.env_height = 32;
    auto dr = std::make_unique<pt_hdr_direction_merge_report>();
    dr->struct_size = sizeof *dr;
    const std::string env = dir + "/env.exr";
    ASSERT_EQ(pt_hdr_merge_directions(dir.c_str(), response.c_str(), cam, &rig, poses.data(), poses.size(), &dopt, env.c_str(), nullptr,
                                      dr.get()),
              PT_OK)
        << pt_last_error();
    EXPECT_EQ(dr->frame_count, 4);
    EXPECT_TRUE(dr->static_camera);
    EXPECT_GT(dr->coverage, 0.5);
    for (int k = 0; k < std::min(dr->clipped_light_count, PT_HDR_MAX_CLIPPED_LIGHTS); ++k)
        EXPECT_TRUE(dr->clipped_lights[k].recovered || dr->clipped_lights[k].why_not_recovered[0] != 0);
    // One pose too few is refused, naming the count.
    EXPECT_EQ(pt_hdr_merge_directions(dir.c_str(), nullptr, cam, &rig, poses.data(), 3, nullptr, env.c_str(), nullptr, nullptr),
              PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("pose_count"), std::string::npos) << pt_last_error();
    pt_camera_destroy(cam);
}

TEST(AbiHdr, ErrorsNameTheFolderAndField) {
    const std::string dir = pt::fixtures::scratch("abi-hdr-bad");
    EXPECT_EQ(pt_hdr_calibrate_response(dir.c_str(), nullptr, (dir + "/r.json").c_str(), nullptr), PT_ERROR_IO);
    EXPECT_NE(std::string(pt_last_error()).find("frames.json"), std::string::npos) << pt_last_error();
    EXPECT_EQ(pt_hdr_merge(nullptr, nullptr, nullptr, "x.exr", nullptr, nullptr), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("frames_dir"), std::string::npos);
    float small[10];
    EXPECT_EQ(pt_hdr_response_load("whatever.json", small, 10), PT_ERROR_BUFFER_TOO_SMALL);
    pt_hdr_merge_options o;
    pt_hdr_merge_options_defaults(&o);
    o.struct_size = 3;
    EXPECT_EQ(pt_hdr_merge(dir.c_str(), nullptr, &o, "x.exr", nullptr, nullptr), PT_ERROR_INVALID_ARGUMENT);
}
