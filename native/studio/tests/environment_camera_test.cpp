#include "camera/camera_model.hpp"
#include "core/json.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <filesystem>

using namespace pt;

// The environment camera's folder beside a scene sequence: its own frames, lens and clock,
// its true pose; the ball and the tag in its view.
TEST(EnvironmentCamera, WritesItsFramesLensAndTruePose) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("interior");
    o.supersampling = 1;
    const Studio env(o, default_environment_camera_model());
    SequenceOptions scene;
    scene.frame_count = 10;  // 0.3 s at 30 fps
    scene.jpeg_quality = 0;
    EnvironmentCameraOptions c;
    c.T_cm = default_environment_camera_pose(o.rig);
    const std::string dir = fixtures::scratch("environment_camera");
    write_environment_camera(env, c, scene, dir);

    const nlohmann::json frames = read_json_file(dir + "/env/frames.json");
    // 0.013 s + i / 15 up to the scene's last frame at 0.3 s: 5 frames.
    ASSERT_EQ(frames["frames"].size(), 5u);
    for (size_t i = 0; i < 5; ++i) EXPECT_NEAR(frames["frames"][i]["timestamp_s"].get<double>(), 0.013 + i / 15.0, 1e-12);
    const CameraModel lens = CameraModel::load(dir + "/env/camera.cameramodel");
    EXPECT_EQ(lens.width(), 640);
    const nlohmann::json truth = read_json_file(dir + "/truth/env_camera.json");
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(truth["t_cm_m"][i].get<double>(), c.T_cm.t[i], 1e-12);

    // The ball and the tag are inside its image, the ball brighter than black and not one flat code.
    const cv::Mat frame = load_image(dir + "/env/" + frames["frames"][0]["file"].get<std::string>());
    ASSERT_EQ(frame.cols, 640);
    const cv::Point2d ball = lens.project(c.T_cm.to_camera(o.rig.sphere_center_m)), tag = lens.project(c.T_cm.to_camera(Vec3(0, 0, 0)));
    for (const cv::Point2d& q : {ball, tag}) {
        EXPECT_GT(q.x, 40);
        EXPECT_LT(q.x, 600);
        EXPECT_GT(q.y, 40);
        EXPECT_LT(q.y, 440);
    }
    cv::Scalar mean, sd;
    cv::meanStdDev(frame(cv::Rect(static_cast<int>(ball.x) - 10, static_cast<int>(ball.y) - 10, 20, 20)), mean, sd);
    EXPECT_GT(mean[1], 5);
    EXPECT_GT(sd[1], 2);
}
