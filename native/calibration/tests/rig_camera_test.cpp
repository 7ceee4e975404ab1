#include "calibration/rig_camera.hpp"
#include "core/error.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>

using namespace pt;

namespace {

// The studio's default environment camera (640x480 webcam) on the realistic default world.
struct EnvironmentCameraFrames {
    std::unique_ptr<Studio> studio;
    Pose truth;
    std::vector<cv::Mat> frames;
    std::vector<std::string> names;

    explicit EnvironmentCameraFrames(int count, uint64_t seed = 1, const std::string& hdri = "interior", bool fisheye = false,
                                     bool ideal = false) {
        StudioOptions o;
        if (ideal) o.ideal();
        o.hdri_path = fixtures::hdri(hdri);
        studio = std::make_unique<Studio>(o, fisheye ? fisheye_environment_camera_model() : default_environment_camera_model());
        truth = fisheye ? fisheye_environment_camera_pose(o.rig) : default_environment_camera_pose(o.rig);
        for (int i = 0; i < count; ++i) {
            FrameSpec f;
            f.poses = {truth};
            f.exposure_s = studio->suggested_exposure();
            f.seed = seed * 1000 + i;
            f.white_balance = studio->white_balance_gains(i, seed);
            frames.push_back(studio->render_frame(f));
            names.push_back("env_" + std::to_string(i));
        }
    }
};

// The rotation between two poses (deg) and the distance between their camera centres (mm).
double rotation_error_deg(const Pose& a, const Pose& b) {
    cv::Vec3d w;
    cv::Rodrigues(a.R * b.R.t(), w);
    return rad2deg(cv::norm(w));
}
double position_error_mm(const Pose& a, const Pose& b) { return 1e3 * cv::norm(a.camera_center_m() - b.camera_center_m()); }

}  // namespace

// The pose from the environment camera's own frames of the tag against the studio's truth:
// per axis within 3 of the reported sigmas (the camera's rotation in its own frame, the
// centre along M's axes), over three seeds.
TEST(RigCamera, PoseErrorWithinReportedSigma) {
    for (uint64_t seed : {1, 2, 3}) {
        EnvironmentCameraFrames scene(6, seed);
        const RigCameraResult r = calibrate_rig_camera(scene.frames, scene.names, scene.studio->camera(), scene.studio->options().rig);
        ASSERT_EQ(r.files.size(), 6u);
        cv::Vec3d w;
        cv::Rodrigues(r.T_cm.R * scene.truth.R.t(), w);  // in the camera frame, as the sigmas
        const Vec3 dc = 1e3 * (r.T_cm.camera_center_m() - scene.truth.camera_center_m());
        std::printf("seed %d: rotation %.3f deg (sigma %.3f %.3f %.3f), centre %.2f mm (%.2f %.2f %.2f; sigma %.2f %.2f %.2f), "
                    "corner rms %.3f px\n",
                    static_cast<int>(seed), rotation_error_deg(r.T_cm, scene.truth), r.rotation_sigma_deg[0], r.rotation_sigma_deg[1],
                    r.rotation_sigma_deg[2], position_error_mm(r.T_cm, scene.truth), dc[0], dc[1], dc[2], r.position_sigma_mm[0],
                    r.position_sigma_mm[1], r.position_sigma_mm[2], r.corner_rms_px);
        for (int k = 0; k < 3; ++k) {
            EXPECT_LE(std::fabs(rad2deg(w[k])), 3 * r.rotation_sigma_deg[k]) << "seed " << seed << " axis " << k;
            EXPECT_LE(std::fabs(dc[k]), 3 * r.position_sigma_mm[k]) << "seed " << seed << " axis " << k;
            EXPECT_GT(r.rotation_sigma_deg[k], 0);
            EXPECT_GT(r.position_sigma_mm[k], 0);
        }
        // The sigmas are a real calibration's: a webcam 30 cm from a 10 cm tag, well under a degree and a centimetre.
        EXPECT_LT(rotation_error_deg(r.T_cm, scene.truth), 0.5);
        EXPECT_LT(position_error_mm(r.T_cm, scene.truth), 10);
    }
}

// The fisheye environment camera (1280x960 stereographic, 170 deg, low beside the ball looking
// at it, the tag ~40 deg off its axis): the tag is found in its distorted frames and the pose
// solved through its lens model, within 3 of its sigmas per axis as the webcam's, on the ideal
// studio and the realistic default world (measured 0.21 and 0.29 mm, 0.05 and 0.06 deg off;
// with libapriltag's straight-line corners it was 1.76 mm off on both: model_corners).
TEST(RigCamera, FisheyePoseAgainstTheTruth) {
    for (bool ideal : {true, false}) {
        EnvironmentCameraFrames scene(4, 1, "interior", true, ideal);
        const RigCameraResult r = calibrate_rig_camera(scene.frames, scene.names, scene.studio->camera(), scene.studio->options().rig);
        ASSERT_EQ(r.files.size(), 4u);
        cv::Vec3d w;
        cv::Rodrigues(r.T_cm.R * scene.truth.R.t(), w);
        const Vec3 dc = 1e3 * (r.T_cm.camera_center_m() - scene.truth.camera_center_m());
        std::printf("fisheye, %s studio: rotation %.3f deg (sigma %.3f %.3f %.3f), centre %.2f mm (%.2f %.2f %.2f; sigma %.2f %.2f %.2f), "
                    "corner rms %.3f px, %.2f s\n",
                    ideal ? "ideal" : "realistic", rotation_error_deg(r.T_cm, scene.truth), r.rotation_sigma_deg[0], r.rotation_sigma_deg[1],
                    r.rotation_sigma_deg[2], position_error_mm(r.T_cm, scene.truth), dc[0], dc[1], dc[2], r.position_sigma_mm[0],
                    r.position_sigma_mm[1], r.position_sigma_mm[2], r.corner_rms_px, r.time_s);
        for (int k = 0; k < 3; ++k) {
            EXPECT_LE(std::fabs(rad2deg(w[k])), 3 * r.rotation_sigma_deg[k]) << "axis " << k;
            EXPECT_LE(std::fabs(dc[k]), 3 * r.position_sigma_mm[k]) << "axis " << k;
        }
        EXPECT_LT(rotation_error_deg(r.T_cm, scene.truth), 0.2);
        EXPECT_LT(position_error_mm(r.T_cm, scene.truth), 1);
    }
}

// The fisheye through the CLI's path (`simulate --env-camera --env-camera-lens fisheye
// --supersampling 1`, then `calibrate rig-camera` on its files): write_environment_camera's
// three JPEG q85 frames at one ray a pixel under the default sunset, read back from disk, over
// three seeds and, at the first, two other heights of the camera (other views of the tag).
// Every axis within 3 of its sigma, the centre under 0.8 mm, the rotation under 0.2 deg
// (measured 0.33-0.38 mm, up to 1.8 sigma, over the seeds; 0.59 mm, 2.6 sigma, 6 cm high;
// 0.43 mm, 2.0 sigma, 10 cm high; 0.08-0.14 deg).
// Before the edge refinement's guard allowed for the lens's bias on libapriltag's corners
// (straight_edge_corner_bias_px), the refinement was refused at one ray a pixel and these
// corners used: 2.26 mm off, 4.0 / 13.8 / 3.2 sigma per axis, on every seed alike.
TEST(RigCamera, FisheyeCliFramesWithinSigmaOverSeedsAndViews) {
    struct View { uint64_t seed; double height_m; };
    for (const View v : {View{1, 0.08}, View{2, 0.08}, View{3, 0.08}, View{1, 0.06}, View{1, 0.10}}) {
        StudioOptions o;
        o.hdri_path = fixtures::hdri("sunset");
        o.supersampling = 1;
        const Studio studio(o, fisheye_environment_camera_model());
        SequenceOptions scene;
        scene.frame_count = 6;  // the CLI test's: 3 environment frames at 15 fps
        scene.seed = v.seed;
        EnvironmentCameraOptions c;
        c.T_cm = fisheye_environment_camera_pose(o.rig, v.height_m);
        char name[64];
        std::snprintf(name, sizeof name, "rig_camera_fisheye_%d_%.0f", static_cast<int>(v.seed), 1e3 * v.height_m);
        const std::string dir = fixtures::scratch(name);
        write_environment_camera(studio, c, scene, dir);
        std::vector<std::string> files;
        for (const auto& e : std::filesystem::directory_iterator(dir + "/env"))
            if (e.path().extension() == ".jpg") files.push_back(e.path().string());
        std::sort(files.begin(), files.end());
        ASSERT_EQ(files.size(), 3u);
        const RigCameraResult r = calibrate_rig_camera(files, CameraModel::load(dir + "/env/camera.cameramodel"), o.rig);
        ASSERT_EQ(r.files.size(), 3u) << (r.rejected.empty() ? "" : r.rejected[0]);
        cv::Vec3d w;
        cv::Rodrigues(r.T_cm.R * c.T_cm.R.t(), w);
        const Vec3 dc = 1e3 * (r.T_cm.camera_center_m() - c.T_cm.camera_center_m());
        std::printf("fisheye, CLI frames, seed %d, %.0f mm high: rotation %.3f deg, centre %.2f mm (%.2f %.2f %.2f; sigma %.2f %.2f %.2f; "
                    "%.1f %.1f %.1f sigma), corner rms %.3f px\n",
                    static_cast<int>(v.seed), 1e3 * v.height_m, rotation_error_deg(r.T_cm, c.T_cm), position_error_mm(r.T_cm, c.T_cm), dc[0],
                    dc[1], dc[2], r.position_sigma_mm[0], r.position_sigma_mm[1], r.position_sigma_mm[2],
                    std::fabs(dc[0]) / r.position_sigma_mm[0], std::fabs(dc[1]) / r.position_sigma_mm[1],
                    std::fabs(dc[2]) / r.position_sigma_mm[2], r.corner_rms_px);
        for (int k = 0; k < 3; ++k) {
            EXPECT_LE(std::fabs(rad2deg(w[k])), 3 * r.rotation_sigma_deg[k]) << "seed " << v.seed << " height " << v.height_m << " axis " << k;
            EXPECT_LE(std::fabs(dc[k]), 3 * r.position_sigma_mm[k]) << "seed " << v.seed << " height " << v.height_m << " axis " << k;
        }
        EXPECT_LT(rotation_error_deg(r.T_cm, c.T_cm), 0.2);
        EXPECT_LT(position_error_mm(r.T_cm, c.T_cm), 0.8);
    }
}

// A frame without the tag is refused, saying so; a frame of another camera pose (the camera
// knocked) is refused as disagreeing with the others.
TEST(RigCamera, RefusesFramesWithoutTheTagOrFromAnotherPose) {
    EnvironmentCameraFrames scene(4);
    scene.frames.push_back(cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)));
    scene.names.push_back("grey");
    Pose knocked = scene.truth;
    Mat3 dR;
    cv::Rodrigues(cv::Vec3d(0, deg2rad(2), 0), dR);
    knocked.R = dR * knocked.R;
    FrameSpec f;
    f.poses = {knocked};
    f.exposure_s = scene.studio->suggested_exposure();
    scene.frames.push_back(scene.studio->render_frame(f));
    scene.names.push_back("knocked");
    const RigCameraResult r = calibrate_rig_camera(scene.frames, scene.names, scene.studio->camera(), scene.studio->options().rig);
    EXPECT_EQ(r.files.size(), 4u);
    ASSERT_EQ(r.rejected.size(), 2u);
    EXPECT_NE(r.rejected[0].find("grey: the rig's tag is not seen"), std::string::npos) << r.rejected[0];
    EXPECT_NE(r.rejected[1].find("knocked: corner RMS"), std::string::npos) << r.rejected[1];
    EXPECT_LT(rotation_error_deg(r.T_cm, scene.truth), 0.5);

    // No frame with the tag: NotFound naming why.
    try {
        calibrate_rig_camera(std::vector<cv::Mat>{scene.frames[4]}, {"grey"}, scene.studio->camera(), scene.studio->options().rig);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::NotFound);
        EXPECT_NE(std::string(e.what()).find("grey: the rig's tag is not seen"), std::string::npos) << e.what();
    }
}

// rig.json keeps the calibrated pose and its uncertainty; a rig without one loads as before.
TEST(RigCamera, RigJsonRoundTrip) {
    EnvironmentCameraFrames scene(2);
    const RigCameraResult r = calibrate_rig_camera(scene.frames, scene.names, scene.studio->camera(), scene.studio->options().rig);
    Rig rig = scene.studio->options().rig;
    const std::string dir = fixtures::scratch("rig_camera");
    const std::string plain = dir + "/plain.json", with = dir + "/with.json";
    save_rig(rig, plain);
    EXPECT_FALSE(load_rig(plain).environment_camera.has_value());
    rig.environment_camera = r.environment_camera("env/camera.cameramodel");
    save_rig(rig, with);
    const Rig back = load_rig(with);
    ASSERT_TRUE(back.environment_camera.has_value());
    EXPECT_LT(cv::norm(back.environment_camera->T_cm.R - r.T_cm.R), 1e-12);
    EXPECT_LT(cv::norm(back.environment_camera->T_cm.t - r.T_cm.t), 1e-12);
    EXPECT_EQ(back.environment_camera->position_sigma_mm, r.position_sigma_mm);
    EXPECT_EQ(back.environment_camera->covariance, r.covariance);
    EXPECT_EQ(back.environment_camera->camera_model, "env/camera.cameramodel");
}

