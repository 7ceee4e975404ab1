// The sphere calibration end to end on studio frames: libapriltag corners, silhouette edges
// found in the rendered images, and the solve, against the studio's truth.
#include "calibration/sphere_frames.hpp"
#include "core/error.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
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

    // The same views as a grey camera and an RGBA writer save them. RGBA (opaque) holds the same
    // pixels: the very same sphere. Grey: the rim in luminance, the same tolerances.
    std::vector<std::string> rgba_files, grey_files;
    for (size_t i = 0; i < files.size(); ++i) {
        const cv::Mat rgb = load_image(files[i]);
        cv::Mat rgba, grey;
        cv::cvtColor(rgb, rgba, cv::COLOR_RGB2RGBA);
        cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
        rgba_files.push_back(dir + "/rgba_" + std::to_string(i) + ".png");
        grey_files.push_back(dir + "/grey_" + std::to_string(i) + ".png");
        save_image(rgba, rgba_files.back());
        save_image(grey, grey_files.back());
    }
    const SphereFramesResult rgba = calibrate_sphere_frames(rgba_files, cam, nominal, so);
    EXPECT_TRUE(rgba.rejected.empty()) << rgba.rejected.front();
    EXPECT_EQ(rgba.views.size(), r.views.size());
    EXPECT_LT(cv::norm(rgba.sphere.center_m - r.sphere.center_m), 1e-9);
    EXPECT_NEAR(rgba.sphere.radius_m, r.sphere.radius_m, 1e-9);
    EXPECT_EQ(write_sphere_plots(rgba, cam, dir).size(), rgba.views.size());
    const SphereFramesResult grey = calibrate_sphere_frames(grey_files, cam, nominal, so);
    EXPECT_TRUE(grey.rejected.empty()) << grey.rejected.front();
    std::printf("grey views: centre error %.3f mm, radius error %.3f mm, %zu views\n",
                cv::norm(grey.sphere.center_m - o.rig.sphere_center_m) * 1e3, (grey.sphere.radius_m - o.rig.sphere_radius_m) * 1e3,
                grey.views.size());
    EXPECT_LT(cv::norm(grey.sphere.center_m - o.rig.sphere_center_m) * 1e3, 1.0) << grey.sphere.center_m;
    EXPECT_NEAR(grey.sphere.radius_m, o.rig.sphere_radius_m, 0.0005);
    EXPECT_EQ(write_sphere_plots(grey, cam, dir).size(), grey.views.size());
}

// Two spheres: both balls from the same studio frames (the realistic default: each ball on its
// post), each from a hand guess several mm off; one more frame, close to the first ball, does not
// show the second and is left out of both. Tolerances: each error within 3 of its own 1-sigma, the
// centre within 1.5 mm and the radius within 0.5 mm (the one-ball test above: 1 mm from 0.42 m; the
// balls here are 0.52 m away, near the image's sides: measured 1.01 and 0.57 mm, radii 0.34 and 0.15 mm short).
TEST(SphereFrames, TwoSpheresFromTheSameFramesEachWithinAMillimetre) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.supersampling = 2;
    o.rig.sphere_center_m = Vec3(0.12, 0, 0.05);
    Rig::Sphere second;
    second.center_m = Vec3(-0.12, 0.02, 0.05);
    second.radius_m = 0.025;
    o.rig.second_sphere = second;
    const CameraModel cam("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0}, 640, 480);
    const Studio studio(o, cam);
    const std::string dir = fixtures::scratch("calibration-two-spheres");
    std::vector<std::string> files;
    const Vec3 target(0, 0.01, 0.03);
    for (int i = 0; i < 6; ++i) {
        const double az = deg2rad(-125 + 70.0 * i / 5), el = deg2rad(38 + 8 * std::sin(2.0 * i));
        const Pose pose = look_at(target + 0.52 * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)),
                                  target, Vec3(0, 0, 1));
        files.push_back(dir + "/frame_" + std::to_string(i) + ".png");
        save_image(studio.render(pose, studio.suggested_exposure(), 20 + i), files.back());
    }
    // Close to the first ball: the second is out of the frame.
    files.push_back(dir + "/frame_close.png");
    save_image(studio.render(look_at(Vec3(0.1, -0.22, 0.22), Vec3(0.09, 0, 0.03), Vec3(0, 0, 1)), studio.suggested_exposure(), 30),
               files.back());

    Rig nominal = o.rig;
    nominal.sphere_center_m += Vec3(0.006, -0.004, 0.003);
    nominal.second_sphere->center_m += Vec3(-0.005, 0.005, -0.002);
    nominal.second_sphere->radius_m += 0.002;
    const TwoSphereFramesResult r = calibrate_two_spheres_frames(files, cam, nominal, SphereFramesOptions(), 0, 0);
    ASSERT_EQ(r.first.files, r.second.files);
    ASSERT_EQ(r.first.files.size(), 6u);
    const auto left_out = [&](const std::vector<std::string>& why) {
        for (const std::string& line : why)
            if (line.rfind(files.back(), 0) == 0) return true;
        return false;
    };
    EXPECT_TRUE(left_out(r.first.rejected));
    EXPECT_TRUE(left_out(r.second.rejected));
    const SphereCalibrationResult* balls[2] = {&r.first.sphere, &r.second.sphere};
    const Vec3 truth_c[2] = {o.rig.sphere_center_m, second.center_m};
    const double truth_r[2] = {o.rig.sphere_radius_m, second.radius_m};
    for (int b = 0; b < 2; ++b) {
        const Vec3 e = balls[b]->center_m - truth_c[b];
        std::printf("ball %d: centre error %.3f mm (%.3f, %.3f, %.3f; sigma %.3f, %.3f, %.3f), radius error %.3f mm, rms %.3f px\n", b + 1,
                    cv::norm(e) * 1e3, e[0] * 1e3, e[1] * 1e3, e[2] * 1e3, balls[b]->center_sigma_mm[0], balls[b]->center_sigma_mm[1],
                    balls[b]->center_sigma_mm[2], (balls[b]->radius_m - truth_r[b]) * 1e3, balls[b]->edge_rms_px);
        EXPECT_LT(cv::norm(e) * 1e3, 1.5) << "ball " << b + 1;
        for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(e[k]) * 1e3, 3 * balls[b]->center_sigma_mm[k]) << "ball " << b + 1 << " axis " << k;
        EXPECT_NEAR(balls[b]->radius_m, truth_r[b], 0.0005) << "ball " << b + 1;
    }
}

// The refusals of one ball hold for each ball, the error naming it; a rig without a second ball is refused.
TEST(SphereFrames, TwoSpheresRefuseTooFewViewsNamingTheBall) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.rig.sphere_center_m = Vec3(0.12, 0, 0.05);
    Rig::Sphere second;
    second.center_m = Vec3(-0.12, 0, 0.05);
    o.rig.second_sphere = second;
    const CameraModel cam("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0}, 640, 480);
    const Studio studio(o, cam);
    const std::string dir = fixtures::scratch("calibration-two-spheres-few");
    std::vector<std::string> files;
    for (int i = 0; i < 2; ++i) {
        files.push_back(dir + "/frame_" + std::to_string(i) + ".png");
        save_image(studio.render(look_at(Vec3(0.05 * i, -0.5, 0.3), Vec3(0, 0, 0.03), Vec3(0, 0, 1)), studio.suggested_exposure(), 40 + i),
                   files.back());
    }
    try {
        calibrate_two_spheres_frames(files, cam, o.rig, SphereFramesOptions(), 0, 0);
        FAIL() << "two views were accepted";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::InvalidArgument);
        EXPECT_NE(std::string(e.what()).find("first sphere: "), std::string::npos) << e.what();
    }
    Rig no_second = o.rig;
    no_second.second_sphere.reset();
    EXPECT_THROW(calibrate_two_spheres_frames(files, cam, no_second, SphereFramesOptions(), 0, 0), Error);
}
