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

// With mirror_reflects_table, a pixel on the sphere whose reflected ray meets the tag's white
// border shows that border as a direct camera ray does, times the sphere's reflectance; off,
// it shows the HDRI as before.
TEST(Studio, MirrorReflectsTheTableWhenAsked) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.supersampling = 1;  // one ray per pixel: the pixel is exactly its ray
    o.rig.sphere_reflectance = Vec3(0.80, 0.72, 0.60);
    o.mirror_reflects_table = true;
    const CameraModel cam = CameraModel::pinhole_from_fov(640, 480, 40);
    const Studio with(o, cam);
    StudioOptions off = o;
    off.mirror_reflects_table = false;
    const Studio without(off, cam);
    const Rig& rig = o.rig;
    const Pose pose = look_at(rig.sphere_center_m + Vec3(-0.24, -0.07, 0.09), Vec3(0.08, 0, 0.02), Vec3(0, 0, 1));
    const cv::Mat L = with.render_radiance(pose), L0 = without.render_radiance(pose);
    const TagPattern tag = make_tag_pattern(rig.marker_family, rig.marker_id);
    const double cell = rig.marker_size_m / tag.black_cells, outer = 0.5 * cell * tag.cells.cols;
    const RayGrid rays(cam);  // the studio's own rays
    const Vec3 C = pose.camera_center_m(), S = rig.sphere_center_m;
    int checked = 0, env_differs = 0;
    for (int y = 0; y < cam.height(); ++y)
        for (int x = 0; x < cam.width(); ++x) {
            const Vec3 d = pose.direction_to_marker(rays.ray(x, y));
            const double b = (C - S).dot(d), disc = b * b - ((C - S).dot(C - S) - rig.sphere_radius_m * rig.sphere_radius_m);
            if (disc <= 0) continue;
            const Vec3 hit = C + d * (-b - std::sqrt(disc)), n = (hit - S) / rig.sphere_radius_m;
            const Vec3 refl = d - 2 * d.dot(n) * n;
            if (refl[2] >= 0) continue;
            const Vec3 X = hit + refl * (-hit[2] / refl[2]);
            // The middle of a white border cell, so that the direct pixel sees the same white.
            const double m = std::max(std::fabs(X[0]), std::fabs(X[1]));
            if (!(m > 0.5 * rig.marker_size_m + 0.4 * cell && m < outer - 0.4 * cell)) continue;
            const cv::Point2d q = cam.project(pose.to_camera(X));
            const int qx = static_cast<int>(std::lround(q.x)), qy = static_cast<int>(std::lround(q.y));
            if (qx < 0 || qy < 0 || qx >= cam.width() || qy >= cam.height()) continue;
            const cv::Vec3f direct = L.at<cv::Vec3f>(qy, qx), mirrored = L.at<cv::Vec3f>(y, x);
            // The direct pixel sees a point within half a pixel of X: its irradiance (the
            // sphere's shadow) differs by well under 1%.
            for (int c = 0; c < 3; ++c) EXPECT_NEAR(mirrored[c], rig.sphere_reflectance[c] * direct[c], 0.01 * mirrored[c]) << x << "," << y;
            const cv::Vec3f env = L0.at<cv::Vec3f>(y, x);
            if (std::fabs(env[1] - mirrored[1]) > 0.05 * mirrored[1]) ++env_differs;
            ++checked;
        }
    EXPECT_GT(checked, 50);                // the border is seen in the mirror from here
    EXPECT_GT(env_differs, checked / 2);   // and it is not what the HDRI would have given
    // Off, the default: the frame is the one the truth environment describes (as before).
    StudioOptions plain;
    plain.hdri_path = o.hdri_path;
    plain.supersampling = 1;
    plain.rig.sphere_reflectance = o.rig.sphere_reflectance;
    const cv::Mat P = Studio(plain, cam).render_radiance(pose);
    EXPECT_EQ(cv::norm(P, L0, cv::NORM_INF), 0.0);
}
