#include "core/error.hpp"
#include "imageio/imageio.hpp"
#include "studio/studio.hpp"
#include "fixtures.hpp"

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}
#include <opencv2/imgproc.hpp>
#include <gtest/gtest.h>
#include <filesystem>

using namespace pt;

static std::string constant_hdri(float value) {
    const std::string path = fixtures::scratch("constant-hdri-" + std::to_string(value)) + "/white.exr";
    save_image(cv::Mat(64, 128, CV_32FC3, cv::Scalar::all(value)), path, true);
    return path;
}

TEST(Studio, TagPatternIsLibapriltagsImage) {
    const TagPattern p = make_tag_pattern("tag36h11", 0);
    EXPECT_EQ(p.cells.rows, 10);
    EXPECT_EQ(p.black_cells, 8);
    EXPECT_EQ(p.cells.at<uint8_t>(0, 0), 1);  // white border
    EXPECT_EQ(p.cells.at<uint8_t>(1, 1), 0);  // black border
    EXPECT_THROW(make_tag_pattern("tag99h1", 0), Error);
    EXPECT_THROW(make_tag_pattern("tag36h11", 100000), Error);
}

TEST(Studio, WhiteFurnace) {
    // Constant sky L = 1: the mirror shows its reflectance, the table its albedo (E = pi)
    // away from the sphere's shadow.
    StudioOptions o;
    o.hdri_path = constant_hdri(1.0f);
    o.noise_sigma = o.shot_noise = 0;
    const CameraModel cam = CameraModel::pinhole_from_fov(320, 240, 60);
    const Studio studio(o, cam);
    EXPECT_NEAR(studio.table_irradiance(), kPi, 1e-3);
    const Pose pose = look_at(Vec3(0.12, -0.5, 0.3), o.rig.sphere_center_m, Vec3(0, 0, 1));
    const cv::Mat L = studio.render_radiance(pose);
    const cv::Point2d centre = cam.project(pose.to_camera(o.rig.sphere_center_m));
    const cv::Vec3f at_sphere = L.at<cv::Vec3f>(static_cast<int>(centre.y), static_cast<int>(centre.x));
    EXPECT_NEAR(at_sphere[0], o.rig.sphere_reflectance[0], 1e-4);
    const cv::Point2d table = cam.project(pose.to_camera(Vec3(-0.3, 0.0, 0)));
    EXPECT_NEAR(L.at<cv::Vec3f>(static_cast<int>(table.y), static_cast<int>(table.x))[1], o.table_albedo[1], 2e-3);
}

TEST(Studio, RenderedTagIsDetectedWhereTheTruthPutsIt) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    const CameraModel cam("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0}, 640, 480);
    const Studio studio(o, cam);
    const Pose pose = look_at(Vec3(0.05, -0.35, 0.35), Vec3(0.04, 0, 0), Vec3(0, 0, 1));
    const cv::Mat frame = studio.render(pose, studio.suggested_exposure(), 5);
    cv::Mat grey;
    cv::cvtColor(frame, grey, cv::COLOR_RGB2GRAY);
    apriltag_family_t* fam = tag36h11_create();
    apriltag_detector_t* det = apriltag_detector_create();
    apriltag_detector_add_family_bits(det, fam, 1);
    det->quad_decimate = 1.0f;  // full resolution: sub-pixel corners
    image_u8_t img{grey.cols, grey.rows, static_cast<int32_t>(grey.step), grey.data};
    zarray_t* found = apriltag_detector_detect(det, &img);
    ASSERT_EQ(zarray_size(found), 1);
    apriltag_detection_t* d = nullptr;
    zarray_get(found, 0, &d);
    EXPECT_EQ(d->id, 0);
    const cv::Point2d centre = cam.project(pose.to_camera(Vec3(0, 0, 0)));
    EXPECT_NEAR(d->c[0], centre.x, 0.5);
    EXPECT_NEAR(d->c[1], centre.y, 0.5);
    apriltag_detections_destroy(found);
    apriltag_detector_destroy(det);
    tag36h11_destroy(fam);
}

TEST(Studio, NoiseIsSeededAndFramesAreEightBit) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    const Studio studio(o, CameraModel::pinhole_from_fov(160, 120, 60));
    const Pose pose = orbit_poses(o.rig, SequenceOptions())[0];
    const cv::Mat a = studio.render(pose, studio.suggested_exposure(), 1);
    const cv::Mat b = studio.render(pose, studio.suggested_exposure(), 1);
    const cv::Mat c = studio.render(pose, studio.suggested_exposure(), 2);
    EXPECT_EQ(a.type(), CV_8UC3);
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
    EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0);
}

TEST(Studio, WriteSequenceWritesEveryFileAndReportsProgress) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    const Studio studio(o, CameraModel::pinhole_from_fov(160, 120, 60));
    SequenceOptions s;
    s.frame_count = 3;
    s.truth_env_height = 32;
    const std::string dir = fixtures::scratch("sequence");
    double last = -1;
    write_sequence(studio, s, dir, [&](double f, const char*) {
        EXPECT_GE(f, last);
        last = f;
        return true;
    });
    EXPECT_EQ(last, 1.0);
    for (const char* f : {"frame_00000.png", "frame_00002.png", "frames.json", "camera.cameramodel", "rig.json",
                          "truth/poses.json", "truth/env.exr", "truth/light.json"})
        EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
    EXPECT_THROW(write_sequence(studio, s, fixtures::scratch("sequence-cancel"), [](double, const char*) { return false; }), Error);
}
