// Two cameras as two sources of one live probe, through the C ABI: the arguments it refuses
// (naming them), push_scene on a probe without a scene camera, and a scene frame's snapshot. The matching itself: pt_probe_tests
// TwoCamera.*.
#include "probetool/probetool.h"

#include <gtest/gtest.h>
#include <string>
#include <vector>

namespace {

struct Cameras {
    pt_rig rig{};
    pt_environment_camera_options env_options{};
    pt_camera* env = nullptr;
    pt_camera* scene = nullptr;
    pt_probe_options probe{};
    pt_live_options live{};
    Cameras() {
        pt_rig_defaults(&rig);
        env_options.struct_size = sizeof env_options;
        EXPECT_EQ(pt_studio_environment_camera_defaults(&rig, &env_options, &env), PT_OK) << pt_last_error();
        pt_camera_desc d{};
        pt_camera_desc_defaults(&d);
        d.width = 320, d.height = 240;
        EXPECT_EQ(pt_camera_create(&d, &scene), PT_OK) << pt_last_error();
        pt_probe_options_defaults(&probe);
        probe.env_height = 16;
        pt_live_options_defaults(&live);
        live.ggx_count = 0;
    }
    ~Cameras() {
        pt_camera_destroy(env);
        pt_camera_destroy(scene);
    }
};

}  // namespace

TEST(TwoCamerasAbi, RefusedArgumentsAreNamed) {
    Cameras c;
    pt_live_probe* probe = nullptr;
    EXPECT_EQ(pt_live_probe_create_two_cameras(c.scene, c.env, &c.rig, &c.env_options.T_cm, 0, &c.probe, &c.live, &probe),
              PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("max_age_s"), std::string::npos) << pt_last_error();
    EXPECT_EQ(probe, nullptr);
    EXPECT_EQ(pt_live_probe_create_two_cameras(c.scene, c.env, &c.rig, nullptr, 0.5, &c.probe, &c.live, &probe), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("environment_T_cm"), std::string::npos) << pt_last_error();
    EXPECT_EQ(pt_live_probe_create_two_cameras(nullptr, c.env, &c.rig, &c.env_options.T_cm, 0.5, &c.probe, &c.live, &probe),
              PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("scene_camera"), std::string::npos) << pt_last_error();
    EXPECT_EQ(pt_live_probe_open_two_cameras("/nonexistent/scene", "/nonexistent/env", nullptr, c.scene, c.env, &c.rig,
                                             &c.env_options.T_cm, 0.5, &c.probe, &c.live, &probe),
              PT_ERROR_NOT_FOUND);
    EXPECT_NE(std::string(pt_last_error()).find("/nonexistent/"), std::string::npos) << pt_last_error();
    EXPECT_EQ(probe, nullptr);

    // push_scene on a one-camera probe.
    pt_live_probe* one = nullptr;
    ASSERT_EQ(pt_live_probe_create(c.env, &c.rig, &c.probe, &c.live, &one), PT_OK) << pt_last_error();
    std::vector<unsigned char> black(320 * 240 * 3, 0);
    EXPECT_EQ(pt_live_probe_push_scene(one, black.data(), 320, 240, 960, PT_PUSH_RGB8, 0.01, 1, 0), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("no scene camera"), std::string::npos) << pt_last_error();
    pt_live_probe_destroy(one);
}

TEST(TwoCamerasAbi, SceneFrameSnapshot) {
    Cameras c;
    pt_live_probe* probe = nullptr;
    ASSERT_EQ(pt_live_probe_create_two_cameras(c.scene, c.env, &c.rig, &c.env_options.T_cm, 0.5, &c.probe, &c.live, &probe), PT_OK)
        << pt_last_error();
    std::vector<unsigned char> black(640 * 480 * 3, 0);
    EXPECT_EQ(pt_live_probe_push_scene(probe, black.data(), 640, 480, 1920, PT_PUSH_RGB8, 0.01, 1, 0), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("scene camera"), std::string::npos) << pt_last_error();
    // A black scene frame: no tag, no environment frame yet (no map, stale).
    ASSERT_EQ(pt_live_probe_push_scene(probe, black.data(), 320, 240, 960, PT_PUSH_RGB8, 0.01, 1, 0.25), PT_OK) << pt_last_error();
    pt_snapshot* s = nullptr;
    for (int tries = 0; tries < 120 && !s; ++tries) ASSERT_EQ(pt_live_probe_wait(probe, 0, 1.0, &s), PT_OK) << pt_last_error();
    ASSERT_NE(s, nullptr);
    pt_snapshot_scene scene{};
    scene.struct_size = sizeof scene;
    ASSERT_EQ(pt_snapshot_scene_get(s, &scene), PT_OK) << pt_last_error();
    EXPECT_EQ(scene.struct_size, sizeof scene);
    EXPECT_EQ(scene.has_scene, 1);
    EXPECT_EQ(scene.newest_is_scene, 1);
    EXPECT_EQ(scene.scene_index, 0);
    EXPECT_DOUBLE_EQ(scene.scene_timestamp_s, 0.25);
    EXPECT_EQ(scene.frame.pose_valid, 0);
    EXPECT_EQ(scene.frame.match.has_map, 0);
    EXPECT_EQ(scene.frame.match.stale, 1);
    // A struct_size that matches no layout is refused, naming the field.
    pt_snapshot_scene other{};
    other.struct_size = 12;
    EXPECT_EQ(pt_snapshot_scene_get(s, &other), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("out.struct_size"), std::string::npos) << pt_last_error();
    EXPECT_EQ(pt_snapshot_scene_get(s, nullptr), PT_ERROR_INVALID_ARGUMENT);
    pt_snapshot_release(s);
    pt_live_probe_destroy(probe);
}
