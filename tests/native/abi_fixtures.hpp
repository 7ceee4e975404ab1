#pragma once
// Shared by the ABI suite: objects built through the C ABI only, as a user builds them.
#include "probetool/probetool.h"

#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <vector>

namespace pt::fixtures {

// A camera of `lensmodel` with these intrinsics (fx fy cx cy, then distortion), or NULL after a
// test failure. The caller destroys it.
inline pt_camera* abi_camera(const char* lensmodel, std::initializer_list<double> intrinsics, int width = 640, int height = 480) {
    pt_camera_desc desc;
    pt_camera_desc_defaults(&desc);
    std::snprintf(desc.lensmodel, sizeof desc.lensmodel, "%s", lensmodel);
    desc.num_intrinsics = static_cast<int32_t>(intrinsics.size());
    int i = 0;
    for (double k : intrinsics) desc.intrinsics[i++] = k;
    desc.width = width, desc.height = height;
    pt_camera* camera = nullptr;
    EXPECT_EQ(pt_camera_create(&desc, &camera), PT_OK) << pt_last_error();
    return camera;
}

inline constexpr int kWidth = 320, kHeight = 240;

// Frames filmed once by the realistic studio (courtyard) at kWidth x kHeight, with their camera
// and rig, for the suites that push frames (threads, soak, faults).
struct Scene {
    pt_camera* camera = nullptr;
    pt_studio* studio = nullptr;
    pt_rig rig{};
    std::vector<std::vector<uint8_t>> frames;  // RGB8, kWidth x kHeight
    ~Scene() {
        pt_studio_destroy(studio);
        pt_camera_destroy(camera);
    }
};

// `count` frames along a short arc around the marker, rendered once.
inline void film(Scene& scene, int count) {
    scene.camera = abi_camera("LENSMODEL_PINHOLE", {277, 277, 159.5, 119.5}, kWidth, kHeight);
    ASSERT_NE(scene.camera, nullptr);
    pt_studio_options so;
    pt_studio_options_defaults(&so);
    const std::string hdri = pt::fixtures::hdri("courtyard");
    so.hdri_path = hdri.c_str();
    scene.rig = so.rig;
    ASSERT_EQ(pt_studio_create(&so, scene.camera, &scene.studio), PT_OK) << pt_last_error();
    for (int i = 0; i < count; ++i) {
        const double a = -0.3 + 0.6 * i / std::max(1, count - 1);
        const double eye[3] = {0.06 + 0.45 * std::sin(a), -0.45 * std::cos(a), 0.33}, target[3] = {0.06, 0, 0.02}, up[3] = {0, 0, 1};
        pt_pose pose;
        ASSERT_EQ(pt_pose_look_at(eye, target, up, &pose), PT_OK);
        pt_image* frame = nullptr;
        ASSERT_EQ(pt_studio_render(scene.studio, &pose, 0.85, 1 + i, &frame), PT_OK) << pt_last_error();
        std::vector<uint8_t> px(static_cast<size_t>(kWidth) * kHeight * 3);
        ASSERT_EQ(pt_image_read_pixels(frame, px.data(), px.size()), PT_OK);
        pt_image_destroy(frame);
        scene.frames.push_back(std::move(px));
    }
}

// A live probe for pushed frames of the scene's camera and rig (default options), or NULL
// after a test failure. The caller destroys it.
inline pt_live_probe* push_probe(const Scene& scene) {
    pt_live_options lo;
    pt_live_options_defaults(&lo);
    pt_live_probe* probe = nullptr;
    EXPECT_EQ(pt_live_probe_create(scene.camera, &scene.rig, nullptr, &lo, &probe), PT_OK) << pt_last_error();
    return probe;
}

}  // namespace pt::fixtures
