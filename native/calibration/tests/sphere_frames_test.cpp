// The sphere calibration end to end on studio frames: libapriltag corners, silhouette edges
// found in the rendered images, and the solve, against the studio's truth.
#include "calibration/sphere_frames.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <cstdio>

using namespace pt;

namespace {

std::vector<Pose> around(const Rig& rig, int n) {
    std::vector<Pose> poses;
    const Vec3 target = 0.5 * rig.sphere_center_m;
    for (int i = 0; i < n; ++i) {
        const double az = deg2rad(-150 + 80.0 * i / (n - 1)), el = deg2rad(40 + 10 * std::sin(2.0 * i));
        poses.push_back(look_at(target + 0.42 * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)),
                                target, Vec3(0, 0, 1)));
    }
    return poses;
}

}  // namespace

TEST(SphereFrames, TagCornersComeInTheMarkerFramesOrder) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    const CameraModel cam("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0}, 640, 480);
    const Studio studio(o, cam);
    const Pose pose = around(o.rig, 5)[1];
    std::vector<cv::Point2d> corners;
    ASSERT_TRUE(detect_tag_corners(studio.render(pose, studio.suggested_exposure(), 3), o.rig, &corners));
    const std::vector<Vec3> m = tag_corners_m(o.rig.marker_size_m);
    // 0.4 px: libapriltag's own error here is up to ~0.3 px; without the half-pixel shift it
    // is ~0.7 px, and a corner out of order is off by the tag's size.
    for (int k = 0; k < 4; ++k) EXPECT_LT(cv::norm(corners[k] - cam.project(pose.to_camera(m[k]))), 0.4) << k;
}

TEST(SphereFrames, StudioFramesGiveTheSphereFromARoughNominalRig) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.supersampling = 2;
    // The studio's realistic default: the ball on a post, mirroring the table and the camera.
    const CameraModel cam("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0}, 640, 480);
    const Studio studio(o, cam);
    const std::string dir = fixtures::scratch("calibration-sphere-frames");
    std::vector<std::string> files;
    const std::vector<Pose> poses = around(o.rig, 6);
    for (size_t i = 0; i < poses.size(); ++i) {
        files.push_back(dir + "/frame_" + std::to_string(i) + ".png");
        save_image(studio.render(poses[i], studio.suggested_exposure(), 10 + i), files.back());
    }
    Rig nominal = o.rig;  // a hand-placed guess: 8 mm off and 2 mm too large
    nominal.sphere_center_m += Vec3(0.006, -0.004, 0.003);
    nominal.sphere_radius_m += 0.002;
    SphereFramesOptions so;
    const SphereFramesResult r = calibrate_sphere_frames(files, cam, nominal, so);
    EXPECT_TRUE(r.rejected.empty()) << r.rejected.front();
    std::printf("centre error %.3f mm, radius error %.3f mm, silhouette rms %.3f px, %zu views\n",
                cv::norm(r.sphere.center_m - o.rig.sphere_center_m) * 1e3, (r.sphere.radius_m - o.rig.sphere_radius_m) * 1e3,
                r.sphere.edge_rms_px, r.views.size());
    // Rendered frames (8-bit, noise, 2x2 supersampling): centre within 1 mm, radius 0.5 mm.
    EXPECT_LT(cv::norm(r.sphere.center_m - o.rig.sphere_center_m) * 1e3, 1.0) << r.sphere.center_m;
    EXPECT_NEAR(r.sphere.radius_m, o.rig.sphere_radius_m, 0.0005);
    EXPECT_LT(r.sphere.edge_rms_px, 1.0);
    const std::vector<std::string> plots = write_sphere_plots(r, cam, dir);
    EXPECT_EQ(plots.size(), r.views.size());  // edge points of an 8-bit render, within a pixel
}
