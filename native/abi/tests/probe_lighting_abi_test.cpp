// The probe's lighting, response file and exposure cycle through the C ABI.
#include "probetool/probetool.h"
#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

namespace {

double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

}  // namespace

TEST(AbiProbeLighting, ResponseFileExposureCycleAndLighting) {
    // The studio's curve (sRGB) written as a calibrated table: the probe linearises with it.
    const std::string dir = pt::fixtures::scratch("abi-probe-lighting");
    nlohmann::json table = nlohmann::json::array();
    for (int c = 0; c < 3; ++c) {
        std::vector<double> lin;
        for (int z = 0; z < 256; ++z) lin.push_back(srgb_to_linear(z / 255.0));
        table.push_back(lin);
    }
    const std::string response = dir + "/response.json";
    std::ofstream(response) << nlohmann::json{{"format", "probetool.response"}, {"version", 1}, {"kind", "table"}, {"linear", table}}.dump();

    pt_camera_desc desc;
    pt_camera_desc_defaults(&desc);
    desc.intrinsics[0] = desc.intrinsics[1] = 554.0;
    desc.intrinsics[2] = 319.5;
    desc.intrinsics[3] = 239.5;
    desc.width = 640;
    desc.height = 480;
    pt_camera* camera = nullptr;
    ASSERT_EQ(pt_camera_create(&desc, &camera), PT_OK) << pt_last_error();
    const double cycle[2] = {0.5, 0.25};  // seconds; interior's suggestion is ~0.6 s
    pt_source_options so;
    pt_source_options_defaults(&so);
    so.studio_camera = camera;
    so.studio_frame_count = 4;
    so.exposure_cycle_s = cycle;
    so.exposure_cycle_count = 2;
    so.threaded = 0;
    pt_source* source = nullptr;
    ASSERT_EQ(pt_source_open("studio:interior", &so, &source), PT_OK) << pt_last_error();

    pt_probe_options po;
    pt_probe_options_defaults(&po);
    EXPECT_EQ(po.lighting, 1);
    EXPECT_EQ(po.light_method, PT_LIGHT_METHOD_ADAPTIVE);
    po.env_height = 32;
    po.response_path = response.c_str();
    pt_rig rig;
    pt_rig_defaults(&rig);
    pt_probe* probe = nullptr;
    ASSERT_EQ(pt_probe_create(camera, &rig, &po, &probe), PT_OK) << pt_last_error();
    size_t count = 99;
    double sh9[27], ambient[27];
    EXPECT_EQ(pt_probe_lighting(probe, nullptr, 0, &count, sh9, ambient), PT_ERROR_NOT_FOUND);

    for (int i = 0; i < 4; ++i) {
        pt_image* frame = nullptr;
        pt_frame_info info;
        info.struct_size = sizeof info;
        ASSERT_EQ(pt_source_read(source, &frame, &info), PT_OK) << pt_last_error();
        ASSERT_NE(frame, nullptr);
        EXPECT_DOUBLE_EQ(info.exposure_s, cycle[i % 2]);
        pt_probe_result r;
        r.struct_size = sizeof r;
        ASSERT_EQ(pt_probe_process(probe, frame, info.timestamp_s, info.exposure_s, info.gain, &r), PT_OK) << pt_last_error();
        EXPECT_EQ(r.state, PT_PROBE_TRACKING) << pt_probe_state_name(r.state);
        EXPECT_GT(r.timings.lighting_ms, 0);
        pt_image_destroy(frame);
    }
    std::vector<pt_light> lights(16);
    ASSERT_EQ(pt_probe_lighting(probe, lights.data(), lights.size(), &count, sh9, ambient), PT_OK) << pt_last_error();
    EXPECT_GT(sh9[0], 0);
    EXPECT_GT(ambient[0], 0);
    EXPECT_LE(ambient[1], sh9[1] + 1e-9);  // the lights' energy left the ambient
    for (size_t i = 0; i < count; ++i) EXPECT_GT(lights[i].id, 0);
    if (count > 0) {
        size_t needed = 0;
        EXPECT_EQ(pt_probe_lighting(probe, lights.data(), 0, &needed, nullptr, nullptr), PT_ERROR_BUFFER_TOO_SMALL);
        EXPECT_EQ(needed, count);
    }
    const std::string path = dir + "/lighting.json";
    ASSERT_EQ(pt_probe_write_lighting_json(probe, path.c_str()), PT_OK) << pt_last_error();
    const nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
    EXPECT_EQ(j.at("lights").size(), count);
    EXPECT_NEAR(j.at("sh9").at(0).at(1).get<double>(), sh9[1], 1e-6 * std::fabs(sh9[1]) + 1e-12);
    pt_probe_destroy(probe);

    // A response file that is not there: the error names it.
    po.response_path = "/no/such/response.json";
    EXPECT_NE(pt_probe_create(camera, &rig, &po, &probe), PT_OK);
    EXPECT_NE(std::string(pt_last_error()).find("/no/such/response.json"), std::string::npos) << pt_last_error();
    po.response_path = nullptr;
    po.light_method = 7;
    EXPECT_EQ(pt_probe_create(camera, &rig, &po, &probe), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("light_method"), std::string::npos) << pt_last_error();
    pt_source_close(source);
    pt_camera_destroy(camera);
}
