#include "core/error.hpp"
#include "core/json.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"
#include "studio/studio.hpp"
#include "fixtures.hpp"

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}
#include <opencv2/imgproc.hpp>
#include <gtest/gtest.h>
#include <cstdlib>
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
    o.ideal();  // the sky alone in the mirror: no table, post or camera body there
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
    for (const char* f : {"frame_00000.jpg", "frame_00002.jpg", "frames.json", "camera.cameramodel", "rig.json",
                          "truth/poses.json", "truth/env.exr", "truth/light.json", "truth/effects.json"})
        EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
    EXPECT_THROW(write_sequence(studio, s, fixtures::scratch("sequence-cancel"), [](double, const char*) { return false; }), Error);
}

// With mirror_reflects_table (the default), a pixel on the sphere whose reflected ray meets the
// tag's white border shows that border as a direct camera ray does, times the sphere's
// reflectance; off, it shows the HDRI as before.
TEST(Studio, MirrorReflectsTheTable) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.supersampling = 1;  // one ray per pixel: the pixel is exactly its ray
    o.rig.sphere_reflectance = Vec3(0.80, 0.72, 0.60);
    o.ideal();  // the table alone: no post or camera body to meet the reflected rays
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
    // The ideal studio: the frame is the one the HDRI describes (as before the realistic world).
    StudioOptions plain;
    plain.hdri_path = o.hdri_path;
    plain.supersampling = 1;
    plain.rig.sphere_reflectance = o.rig.sphere_reflectance;
    plain.ideal();
    const cv::Mat P = Studio(plain, cam).render_radiance(pose);
    EXPECT_EQ(cv::norm(P, L0, cv::NORM_INF), 0.0);
}

// ---------------------------------------------------------------- the realistic world

// A camera on the default orbit's first pose, 640x480 pinhole, and the ball's projection.
struct RigView {
    CameraModel cam = CameraModel::pinhole_from_fov(640, 480, 40);
    Pose pose;
    cv::Point2d centre;
    double radius_px = 0;
};

static RigView view_of_the_ball(const Rig& rig) {
    RigView v;
    v.pose = look_at(rig.sphere_center_m + Vec3(0.0, -0.30, 0.16), rig.sphere_center_m, Vec3(0, 0, 1));
    v.centre = v.cam.project(v.pose.to_camera(rig.sphere_center_m));
    v.radius_px = v.cam.focal_length_px() * rig.sphere_radius_m / cv::norm(v.pose.to_camera(rig.sphere_center_m));
    return v;
}

static double mean_luminance(const cv::Mat& L, const cv::Rect& r) {
    const cv::Scalar m = cv::mean(L(r));
    return 0.2126 * m[0] + 0.7152 * m[1] + 0.0722 * m[2];
}

// Every effect off films the studio of before (issue 11) bit for bit: the golden frame was
// rendered by the studio before the effects existed (`probetool simulate --width 160 --height
// 120 --frames 2 --seed 3`, frame 1), whose ball was a constant mirror: the rig's fresnel is
// the ball's, not an effect, so ideal() keeps it and the golden frame takes the rig of then.
TEST(StudioWorld, IdealStudioFilmsThePreviousStudioBitForBit) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    o.rig.sphere_fresnel = 0;
    o.ideal();
    const Studio studio(o, CameraModel::pinhole_from_fov(160, 120, 60));
    SequenceOptions s;
    s.frame_count = 2;
    s.seed = 3;
    s.truth_env_height = 16;
    s.jpeg_quality = 0;
    const std::string dir = fixtures::scratch("ideal-golden");
    write_sequence(studio, s, dir, nullptr);
    const char* root = std::getenv("PROBETOOL_SOURCE_DIR");
    const cv::Mat golden = load_image(std::string(root ? root : ".") + "/native/studio/tests/golden/ideal_frame_00001.png");
    const cv::Mat frame = load_image(dir + "/frame_00001.png");
    ASSERT_EQ(golden.size(), frame.size());
    EXPECT_EQ(cv::norm(golden, frame, cv::NORM_INF), 0.0);
    // And the still render is the sequence's frame when nothing drifts or blurs.
    const Pose pose = orbit_poses(o.rig, s)[1];
    EXPECT_EQ(cv::norm(studio.render(pose, studio.suggested_exposure(), s.seed * 1000003ull + 1), frame, cv::NORM_INF), 0.0);
}

// The studio's default ball is real chrome (Rig::sphere_fresnel 1): in a uniform world of
// radiance 1 each ball pixel reads the rig's reflectance at its incidence, R0 = 0.8 at the
// centre rising toward 1 at the rim, and ideal() keeps it (the ball is the rig's, not an effect);
// the same rig at fresnel 0 films the flat mirror of before. One ray per pixel, at its centre,
// so each pixel's incidence is exact; tolerance 1e-4 relative (float radiance, a constant map).
TEST(StudioWorld, DefaultBallFilmsFresnelChrome) {
    const std::string dir = fixtures::scratch("uniform-world");
    save_image(cv::Mat(64, 128, CV_32FC3, cv::Scalar(1, 1, 1)), dir + "/uniform.exr", true);
    StudioOptions o;
    EXPECT_EQ(o.rig.sphere_fresnel, 1.0);
    o.hdri_path = dir + "/uniform.exr";
    o.supersampling = 1;
    o.ideal();
    StudioOptions flat = o;
    flat.rig.sphere_fresnel = 0;
    const RigView v = view_of_the_ball(o.rig);
    const cv::Mat L = Studio(o, v.cam).render_radiance(v.pose), L0 = Studio(flat, v.cam).render_radiance(v.pose);
    const RayGrid rays(v.cam);  // the studio's own rays (its default grid)
    const Vec3 C = v.pose.camera_center_m(), S = o.rig.sphere_center_m;
    const double r = o.rig.sphere_radius_m;
    int checked = 0, grazing = 0;
    double centre_g = 0, rim_g = 0;  // green at the most frontal pixel, the brightest at cos_i < 0.2
    double most_frontal = 0;
    for (int y = 0; y < L.rows; ++y)
        for (int x = 0; x < L.cols; ++x) {
            const Vec3 d = v.pose.R.t() * rays.ray(x, y);
            const Vec3 oc = C - S;
            const double b = oc.dot(d), disc = b * b - (oc.dot(oc) - r * r);
            if (disc <= 0) continue;
            const Vec3 n = (C + d * (-b - std::sqrt(disc)) - S) / r;
            const double cos_i = -d.dot(n);
            const Vec3 R = o.rig.reflectance_at(cos_i);
            const cv::Vec3f got = L.at<cv::Vec3f>(y, x), flat_got = L0.at<cv::Vec3f>(y, x);
            for (int c = 0; c < 3; ++c) {
                EXPECT_NEAR(got[c], R[c], 1e-4 * R[c]) << x << "," << y << " cos_i " << cos_i;
                EXPECT_NEAR(flat_got[c], o.rig.sphere_reflectance[c], 1e-4) << x << "," << y;
            }
            ++checked;
            if (cos_i > most_frontal) most_frontal = cos_i, centre_g = got[1];
            if (cos_i < 0.2) ++grazing, rim_g = std::max(rim_g, static_cast<double>(got[1]));
        }
    std::printf("fresnel chrome: %d ball pixels, %d at cos_i < 0.2; centre %.4f, brightest rim pixel %.4f\n", checked, grazing,
                centre_g, rim_g);
    ASSERT_GT(checked, 1000);
    ASSERT_GT(grazing, 20);
    EXPECT_NEAR(centre_g, 0.8, 1e-3);
    EXPECT_GT(rim_g, 1.05 * centre_g);  // Schlick: at cos_i 0.2, 0.8 + 0.2 x 0.8^5 = 0.866
}

TEST(StudioWorld, EveryEffectIsOnByDefault) {
    const StudioOptions o;
    EXPECT_TRUE(o.mirror_reflects_table);
    EXPECT_EQ(o.support, Support::Post);
    EXPECT_DOUBLE_EQ(o.support_radius(), 0.004);
    EXPECT_TRUE(o.camera_body);
    EXPECT_GT(o.vignetting, 0);
    EXPECT_GT(o.chromatic_aberration, 0);
    EXPECT_GT(o.white_balance_drift, 0);
    EXPECT_TRUE(o.motion_blur);
    EXPECT_EQ(SequenceOptions().jpeg_quality, 85);
    StudioOptions ring;
    ring.support = Support::Ring;
    EXPECT_DOUBLE_EQ(ring.support_radius(), 0.8 * ring.rig.sphere_radius_m);
}

// The truth is what the ball's centre sees: below the horizon the table (and the post at the
// nadir), above it the HDRI as before.
TEST(StudioWorld, TruthEnvironmentHoldsTheTableBelowTheHorizon) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    StudioOptions ideal = o;
    ideal.ideal();
    const CameraModel cam = CameraModel::pinhole_from_fov(160, 120, 60);
    const Studio real(o, cam), plain(ideal, cam);
    const int H = 64, W = 128;
    const cv::Mat T = real.truth_environment(H), P = plain.truth_environment(H);
    EXPECT_EQ(cv::norm(T.rowRange(0, H / 2), P.rowRange(0, H / 2), cv::NORM_INF), 0.0);  // the sky unchanged
    // A texel 10 deg below the horizon sees the grey table at d's hit, within 3% (the sphere's
    // shadow takes ~1% of the irradiance there; the texel's 16 directions see nearly the same).
    const Rig& rig = o.rig;
    const int v = H / 2 + 3, u = W / 8;
    const Vec3 d = envmap_direction(u, v, W, H);
    const Vec3 X = rig.sphere_center_m + d * (-rig.sphere_center_m[2] / d[2]);
    ASSERT_GT(std::max(std::fabs(X[0]), std::fabs(X[1])), 0.1);  // off the tag: the plain table
    const double expected = o.table_albedo[1] * real.table_irradiance() / kPi;  // unshadowed
    EXPECT_NEAR(T.at<cv::Vec3f>(v, u)[1], expected, 0.03 * expected);
    EXPECT_GT(std::fabs(T.at<cv::Vec3f>(v, u)[1] - P.at<cv::Vec3f>(v, u)[1]), 0.05 * expected);  // not the HDRI's ground
    // The nadir is the dark post: far darker than the table around it.
    EXPECT_LT(T.at<cv::Vec3f>(H - 1, 0)[1], 0.3 * expected);
}

// The post stands under the ball: below the ball's silhouette the frame shows the dark post
// instead of the table; the ring, wider, hides the lower rim of the ball itself.
TEST(StudioWorld, SupportHidesTheLowerRim) {
    StudioOptions none;
    none.hdri_path = fixtures::hdri("courtyard");
    none.ideal();
    none.supersampling = 1;
    StudioOptions post = none, ring = none;
    post.support = Support::Post;
    ring.support = Support::Ring;
    const RigView v = view_of_the_ball(none.rig);
    const cv::Mat L0 = Studio(none, v.cam).render_radiance(v.pose);
    const cv::Mat Lp = Studio(post, v.cam).render_radiance(v.pose);
    const cv::Mat Lr = Studio(ring, v.cam).render_radiance(v.pose);
    // Just below the silhouette's lowest point (3 px wide, 4 px tall patch, 2 px below the rim).
    const cv::Rect below(static_cast<int>(v.centre.x) - 1, static_cast<int>(v.centre.y + v.radius_px) + 2, 3, 4);
    EXPECT_LT(mean_luminance(Lp, below), 0.3 * mean_luminance(L0, below));  // the post, albedo 0.05 vs the table's 0.45
    // Inside the silhouette, 1.5 px from its rim, within 15 deg of its bottom: the ring covers
    // it (its front edge projects 0.9 radius below the centre from this 28 deg elevation);
    // 0.8 radius straight down the ball shows, with either support.
    for (int k = -3; k <= 3; ++k) {
        const double a = deg2rad(90 + 5.0 * k);  // image y down: 90 deg is the bottom
        const int x = static_cast<int>(std::lround(v.centre.x + (v.radius_px - 1.5) * std::cos(a)));
        const int y = static_cast<int>(std::lround(v.centre.y + (v.radius_px - 1.5) * std::sin(a)));
        EXPECT_NE(Lr.at<cv::Vec3f>(y, x), L0.at<cv::Vec3f>(y, x)) << x << "," << y;
    }
    const cv::Point low(static_cast<int>(v.centre.x), static_cast<int>(v.centre.y + 0.8 * v.radius_px));
    EXPECT_EQ(Lr.at<cv::Vec3f>(low), L0.at<cv::Vec3f>(low));
    EXPECT_EQ(Lp.at<cv::Vec3f>(low), L0.at<cv::Vec3f>(low));
    // At the very bottom of the rim the mirror reflects nearly straight on, past the ball: the
    // post is seen in it.
    double darkest = 1;
    for (int y = static_cast<int>(v.centre.y + v.radius_px - 3); y < v.centre.y + v.radius_px - 0.5; ++y)
        for (int x = static_cast<int>(v.centre.x) - 1; x <= static_cast<int>(v.centre.x) + 1; ++x)
            darkest = std::min(darkest, static_cast<double>(Lp.at<cv::Vec3f>(y, x)[1] / L0.at<cv::Vec3f>(y, x)[1]));
    EXPECT_LT(darkest, 0.8);
    // Above the equator nothing changes.
    const cv::Rect top(static_cast<int>(v.centre.x) - 3, static_cast<int>(v.centre.y - 0.7 * v.radius_px), 6, 4);
    EXPECT_EQ(cv::norm(L0(top), Lr(top), cv::NORM_INF), 0.0);
}

// The camera and the person behind it are where the mirror sends the rays through the ball's
// centre: a dark patch there; a ring at 0.8 radius (the sky and the table) is untouched.
TEST(StudioWorld, CameraBodyDarkensTheBallsCentre) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.ideal();
    StudioOptions body = o;
    body.camera_body = true;
    const RigView v = view_of_the_ball(o.rig);
    const cv::Mat L0 = Studio(o, v.cam).render_radiance(v.pose), Lb = Studio(body, v.cam).render_radiance(v.pose);
    const cv::Rect centre(static_cast<int>(v.centre.x) - 1, static_cast<int>(v.centre.y) - 1, 3, 3);
    EXPECT_LT(mean_luminance(Lb, centre), 0.25 * mean_luminance(L0, centre));
    int far = 0;
    for (int k = 0; k < 16; ++k) {
        const double a = 2 * kPi * k / 16;
        const int x = static_cast<int>(v.centre.x + 0.8 * v.radius_px * std::cos(a)), y = static_cast<int>(v.centre.y + 0.8 * v.radius_px * std::sin(a));
        far += L0.at<cv::Vec3f>(y, x) == Lb.at<cv::Vec3f>(y, x);
    }
    EXPECT_EQ(far, 16);
}

// Vignetting is 1 - s (1 - cos^4 a) of the pixel's ray angle a; chromatic aberration moves the
// red image outward by k x the distance from the principal point, the blue inward.
TEST(StudioWorld, LensVignettesAndShiftsRedAndBlue) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.ideal();
    o.vignetting = 0.4;
    const CameraModel cam = CameraModel::pinhole_from_fov(640, 480, 60);
    const Studio studio(o, cam);
    const cv::Mat flat(480, 640, CV_32FC3, cv::Scalar::all(1));
    const cv::Mat v = studio.apply_lens(flat);
    const double f = cam.intrinsics()[0], cx = cam.intrinsics()[2], cy = cam.intrinsics()[3];
    for (const cv::Point& p : {cv::Point(320, 240), cv::Point(0, 0), cv::Point(639, 100), cv::Point(100, 479)}) {
        const double r = std::hypot(p.x - cx, p.y - cy), cos_a = f / std::hypot(f, r);
        EXPECT_NEAR(v.at<cv::Vec3f>(p)[1], 1 - 0.4 * (1 - std::pow(cos_a, 4)), 2e-4) << p;  // the ray grid's interpolation
    }
    o.vignetting = 0;
    o.chromatic_aberration = 0.01;
    const Studio ca(o, cam);
    cv::Mat dot(480, 640, CV_32FC3, cv::Scalar::all(0));
    cv::circle(dot, cv::Point(560, 240), 4, cv::Scalar::all(1), -1);  // 240 px right of the centre
    const cv::Mat shifted = ca.apply_lens(dot);
    cv::Mat ch[3];
    cv::split(shifted, ch);
    const auto centroid_x = [](const cv::Mat& m) {
        const cv::Moments mo = cv::moments(m);
        return mo.m10 / mo.m00;
    };
    EXPECT_NEAR(centroid_x(ch[0]) - centroid_x(ch[1]), 0.01 * (560 - cx), 0.1);   // red outward by k r
    EXPECT_NEAR(centroid_x(ch[2]) - centroid_x(ch[1]), -0.01 * (560 - cx), 0.1);  // blue inward
    EXPECT_NEAR(cv::sum(ch[0])[0], cv::sum(ch[1])[0] * (1.01 * 1.01), 0.01 * cv::sum(ch[1])[0]);  // magnified: same radiance, larger
}

// The optical blur is a Gaussian PSF in linear light: a step of radiance becomes its CDF
// (half-way on the edge, 84 % one sigma past it) and no radiance is lost or made; off (0) it
// leaves the radiance as it is.
TEST(StudioWorld, LensBlurIsAGaussianInLinearLight) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.ideal();
    const CameraModel cam = CameraModel::pinhole_from_fov(160, 120, 60);
    cv::Mat step(120, 160, CV_32FC3, cv::Scalar::all(0.05));
    step.colRange(80, 160).setTo(cv::Scalar::all(0.85));  // the edge at x = 79.5
    EXPECT_EQ(cv::norm(Studio(o, cam).apply_lens(step), step, cv::NORM_INF), 0.0);
    o.lens_blur_px = 1.5;
    const cv::Mat b = Studio(o, cam).apply_lens(step);
    const auto at = [&](int x) { return (b.at<cv::Vec3f>(60, x)[1] - 0.05) / 0.8; };
    // OpenCV's sampled kernel at integer offsets: within 0.01 of the continuous CDF.
    EXPECT_NEAR(at(79) + at(80), 1.0, 1e-5);          // symmetric about the edge
    EXPECT_NEAR(at(81), 0.5 * std::erfc(-1.0 / std::sqrt(2.0)), 0.01);  // 1.5 px = 1 sigma past it: 0.841
    EXPECT_NEAR(at(72), 0.0, 1e-3);                    // 5 sigma off: the plateaus
    EXPECT_NEAR(at(87), 1.0, 1e-3);
    EXPECT_NEAR(cv::sum(b)[1], cv::sum(step)[1], 1e-4 * cv::sum(step)[1]);  // radiance kept (replicated borders)
    o.lens_blur_px = 5.5;
    EXPECT_THROW(Studio(o, cam), Error);
}

// White balance drifts slowly, seeded, within its amplitude; the frame's red and blue follow
// it; effects.json records every frame's gains.
TEST(StudioWorld, WhiteBalanceDriftsSlowlyAndIsRecorded) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    o.ideal();
    o.white_balance_drift = 0.05;
    o.response.kind = Response::Kind::Linear;
    const Studio studio(o, CameraModel::pinhole_from_fov(160, 120, 60));
    const double max_step = 2 * kPi * 0.05 / o.white_balance_period_frames;
    for (int i = 0; i < 300; ++i) {
        const Vec3 g = studio.white_balance_gains(i, 7), h = studio.white_balance_gains(i + 1, 7);
        EXPECT_EQ(g[1], 1.0);
        EXPECT_LE(std::fabs(g[0] - 1), 0.05 + 1e-12);
        EXPECT_LE(std::fabs(g[0] - h[0]), max_step + 1e-12);
        EXPECT_LE(std::fabs(g[2] - h[2]), max_step + 1e-12);
    }
    EXPECT_EQ(studio.white_balance_gains(3, 7), studio.white_balance_gains(3, 7));
    EXPECT_NE(studio.white_balance_gains(3, 7), studio.white_balance_gains(3, 8));
    // Linear response, no noise: the red codes scale by the red gain (where nothing clips).
    StudioOptions quiet = o;
    quiet.noise_sigma = quiet.shot_noise = 0;
    const Studio q(quiet, studio.camera());
    const cv::Mat L = q.render_radiance(orbit_poses(o.rig, SequenceOptions())[0]);
    const double e = 0.3 * q.suggested_exposure();
    const cv::Mat neutral = q.film(L, e, 1), tinted = q.film(L, e, 1, Vec3(1.05, 1, 0.95));
    // Over the pixels whose codes are well inside the range (rounding and clipping aside).
    for (int c = 0; c < 3; ++c) {
        double sn = 0, st = 0;
        for (int y = 0; y < neutral.rows; ++y)
            for (int x = 0; x < neutral.cols; ++x) {
                const int n = neutral.at<cv::Vec3b>(y, x)[c];
                if (n < 40 || n > 230) continue;
                sn += n, st += tinted.at<cv::Vec3b>(y, x)[c];
            }
        ASSERT_GT(sn, 0) << c;
        EXPECT_NEAR(st / sn, c == 0 ? 1.05 : c == 2 ? 0.95 : 1.0, 0.005) << c;
    }
    SequenceOptions s;
    s.frame_count = 3;
    s.truth_env_height = 16;
    s.seed = 7;
    s.jpeg_quality = 0;
    const std::string dir = fixtures::scratch("wb-drift");
    write_sequence(studio, s, dir, nullptr);
    const auto effects = read_json_file(dir + "/truth/effects.json");
    for (int i = 0; i < 3; ++i) {
        const Vec3 g = studio.white_balance_gains(i, 7);
        EXPECT_EQ(effects["frames"][i]["white_balance_rgb"][0].get<double>(), g[0]);
        EXPECT_EQ(effects["frames"][i]["white_balance_rgb"][2].get<double>(), g[2]);
    }
    EXPECT_EQ(effects["white_balance_drift"].get<double>(), 0.05);
}

// Motion blur averages the orbit over the exposure (at most a quarter frame, 1.4 deg of this
// orbit): it smears the frame (less gradient energy than the still), centred on the still's
// pose; off, the still itself.
TEST(StudioWorld, MotionBlurAveragesTheOrbitOverTheExposure) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.ideal();
    o.noise_sigma = o.shot_noise = 0;
    o.motion_blur = true;
    const Studio studio(o, CameraModel::pinhole_from_fov(320, 240, 60));
    SequenceOptions s;
    s.frame_count = 12;
    s.orbit_sweep_deg = 60;
    const double exposure = 2.0 / s.fps;  // longer than a frame: the blur is capped at a quarter frame
    EXPECT_DOUBLE_EQ(motion_blur_span_frames(exposure, s.fps), 0.25);
    EXPECT_DOUBLE_EQ(motion_blur_span_frames(0.001, s.fps), 0.001 * s.fps);
    const FrameSpec blurred = sequence_frame(studio, s, 5, 5, 1, exposure);
    // As many poses as keep neighbours' images within 0.25 px, an odd count, the middle one the
    // frame's time.
    const size_t n = blurred.poses.size();
    ASSERT_GE(n, 5u);
    EXPECT_EQ(n % 2, 1u);
    const Pose still = orbit_poses(o.rig, s)[5];
    EXPECT_LT(cv::norm(blurred.poses[n / 2].camera_center_m() - still.camera_center_m()), 1e-12);
    EXPECT_LE(studio.blur_extent_px(blurred.poses.front(), blurred.poses[n / 2], blurred.poses.back()) / (n - 1), 0.25);
    // Centred: the first and last poses are symmetric about the still's camera centre.
    const Vec3 mid = 0.5 * (blurred.poses.front().camera_center_m() + blurred.poses.back().camera_center_m());
    EXPECT_LT(cv::norm(mid - still.camera_center_m()), 1e-4);  // the chord's sagitta over a 0.55 m orbit
    EXPECT_NEAR(cv::norm(blurred.poses.front().camera_center_m() - blurred.poses.back().camera_center_m()),
                0.55 * deg2rad(60.0 / 11 * 0.25 * (n - 1.0) / n), 1e-4);  // n samples at the centres of n intervals
    // Over the distant background at the top of the frame, which moves most (~9 px here),
    // smoothed over 1 px first: the blur's stochastic times leave per-pixel noise on a moving
    // texture (StudioOptions::motion_blur), which a 3 x 3 Sobel alone reads as gradient.
    // Measured 0.82 of the still's (the 4 discrete poses of before: 0.85 smoothed, 0.77 not).
    const auto gradient_energy = [](const cv::Mat& rgb) {
        cv::Mat grey, gx;
        cv::cvtColor(rgb.rowRange(0, 40), grey, cv::COLOR_RGB2GRAY);
        grey.convertTo(grey, CV_32F);
        cv::GaussianBlur(grey, grey, cv::Size(0, 0), 1.0);
        cv::Sobel(grey, gx, CV_32F, 1, 0);
        return cv::norm(gx, cv::NORM_L2SQR);
    };
    const double e = 0.5 * studio.suggested_exposure();
    FrameSpec spec = blurred;
    spec.exposure_s = e;
    const cv::Mat a = studio.render_frame(spec), b = studio.render(still, e, spec.seed);
    EXPECT_LT(gradient_energy(a), 0.9 * gradient_energy(b));
    StudioOptions off = o;
    off.motion_blur = false;
    const Studio still_studio(off, studio.camera());
    FrameSpec still_spec = sequence_frame(still_studio, s, 5, 5, 1, exposure);
    EXPECT_EQ(still_spec.poses.size(), 1u);
    still_spec.exposure_s = e;
    EXPECT_EQ(cv::norm(still_studio.render_frame(still_spec), b, cv::NORM_INF), 0.0);
}

// The blur is continuous: a straight edge moving w px during the exposure reads as a linear ramp
// w px wide (the step convolved with the motion's box, sampled at the pixel's 2 sub-pixel
// columns), not as n x n sharp copies; a flat region keeps its mean. The truth is geometry: the
// camera looks straight down from 0.15 m and slides 5 mm along the image's x, so the tag's
// outer edge (white print, the table beyond) moves f x 5 mm / 0.15 m = 9.2 px.
TEST(StudioWorld, MotionBlurIsALinearRampNotCopies) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.ideal();
    o.motion_blur = true;
    o.supersampling = 2;
    const Studio studio(o, CameraModel::pinhole_from_fov(320, 240, 60));
    const CameraModel& cam = studio.camera();
    const TagPattern tag = make_tag_pattern(o.rig.marker_family, o.rig.marker_id);
    const double half = 0.5 * o.rig.marker_size_m / tag.black_cells * tag.cells.cols;  // the print's outer edge
    const double height = 0.15, slide = 0.005;
    // Over the print's left edge: the ball (x >= 0.09 m) is out of view.
    const Vec3 over(-half, 0, 0);
    const auto pose_at = [&](double s) {
        const Vec3 shift(slide * s, 0, 0);
        return look_at(over + shift + Vec3(0, 0, height), over + shift, Vec3(0, 1, 0));
    };
    const std::vector<Pose> poses = studio.exposure_poses(pose_at);
    const Pose still = pose_at(0);
    const double w = cam.focal_length_px() * slide / height;
    EXPECT_NEAR(studio.blur_extent_px(pose_at(-0.5), still, pose_at(0.5)), w, 1e-6);
    EXPECT_EQ(poses.size(), 37u);  // 4 x 9.24 px, rounded up to odd
    const cv::Mat blurred = studio.render_radiance(poses), sharp = studio.render_radiance(still);
    // The edge's column at the frame's time, and which side the print is on.
    const double xe = cam.project(still.to_camera(over)).x;
    const double side = cam.project(still.to_camera(over + Vec3(0.005, 0, 0))).x > xe ? 1 : -1;
    // The profile: the green radiance, averaged over 160 rows along the edge.
    const int y0 = 40, y1 = 200;
    std::vector<double> profile(static_cast<size_t>(cam.width()), 0.0);
    for (int y = y0; y < y1; ++y)
        for (int x = 0; x < cam.width(); ++x) profile[static_cast<size_t>(x)] += blurred.at<cv::Vec3f>(y, x)[1] / (y1 - y0);
    const auto level = [&](double from, double to) {  // the mean over columns xe + side x [from, to]
        double sum = 0;
        int count = 0;
        for (int x = 0; x < cam.width(); ++x) {
            const double d = side * (x - xe);
            if (d >= from && d <= to) sum += profile[static_cast<size_t>(x)], ++count;
        }
        return sum / count;
    };
    // The print's white band is 23 px wide: its level from 6-9 px inside, the table's beyond.
    const double print = level(0.5 * w + 1.5, 0.5 * w + 4.5), table = level(-0.5 * w - 12, -0.5 * w - 2);
    ASSERT_GT(print, 1.5 * table);
    // A ray at sub-pixel column u sees the print for the fraction of the exposure its point is
    // past the moving edge: clamp(1/2 + side (u - xe) / w, 0, 1).
    const auto ramp = [&](double u) { return std::clamp(0.5 + side * (u - xe) / w, 0.0, 1.0); };
    double worst = 0, least_step = 1;
    double prev = -1;
    for (int x = static_cast<int>(xe - 0.5 * w - 3); x <= static_cast<int>(xe + 0.5 * w + 3); ++x) {
        const double v = (profile[static_cast<size_t>(x)] - table) / (print - table);
        worst = std::max(worst, std::abs(v - 0.5 * (ramp(x - 0.25) + ramp(x + 0.25))));
        // Inside the ramp (both sub-columns at least 1 px from its ends) every column climbs.
        const double into = side * (x - xe) + 0.5 * w;
        if (prev >= 0 && into > 1.5 && into < w - 1.5) least_step = std::min(least_step, side * (v - prev) * w);
        prev = v;
    }
    // The noise the stochastic times add, per pixel (one row, not averaged): RMS over the ramp.
    double sum2 = 0;
    int count = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = static_cast<int>(xe - 0.5 * w + 1); x <= static_cast<int>(xe + 0.5 * w - 1); ++x) {
            const double v = (blurred.at<cv::Vec3f>(y, x)[1] - table) / (print - table);
            sum2 += std::pow(v - 0.5 * (ramp(x - 0.25) + ramp(x + 0.25)), 2), ++count;
        }
    std::printf("blur %.2f px over %zu poses: worst deviation from the ramp %.4f of the contrast (per pixel RMS %.4f), "
                "least step %.2f of the slope\n",
                w, poses.size(), worst, std::sqrt(sum2 / count), least_step);
    // Within 0.06 of the contrast (measured 0.017): the stratified times' noise over 160 rows
    // (per pixel 0.11 RMS), the poses' 0.25 px spacing (at most 1/74) and the table's shading
    // across the band; the 4 sharp copies of before (4 poses 2.3 px apart) deviate by 0.088.
    EXPECT_LT(worst, 0.06);
    // No plateau: each column inside the ramp climbs at least half the ramp's slope (measured
    // 0.97; the 4 copies' plateaus climb 0.00).
    EXPECT_GT(least_step, 0.5);
    // A flat region (the table, 20-60 px beyond the edge, rows 40-200) keeps its mean within
    // 0.5% (the table's irradiance over the 5 mm slide changes less) and the blur adds no noise.
    double sum_blurred = 0, sum_sharp = 0, worst_pixel = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = 0; x < cam.width(); ++x) {
            const double d = -side * (x - xe);
            if (d < 0.5 * w + 20 || d > 0.5 * w + 60) continue;
            const double b = blurred.at<cv::Vec3f>(y, x)[1], a = sharp.at<cv::Vec3f>(y, x)[1];
            sum_blurred += b, sum_sharp += a;
            worst_pixel = std::max(worst_pixel, std::abs(b / a - 1));
        }
    std::printf("flat region: blurred mean / still mean %.5f, worst pixel %.5f\n", sum_blurred / sum_sharp, worst_pixel);
    EXPECT_NEAR(sum_blurred / sum_sharp, 1.0, 0.005);
    EXPECT_LT(worst_pixel, 0.005);
}

// The sun's energy survives the realistic world: in a frame of the default studio, the sun's
// reflection in the ball holds the energy of the ideal studio's within the vignetting at its
// pixel (the mirror's sun is not near the centre, where the camera body is).
TEST(StudioWorld, SunEnergyInTheMirrorIsKept) {
    StudioOptions ideal;
    ideal.hdri_path = fixtures::hdri("sunset");
    ideal.ideal();
    StudioOptions real = ideal;
    real.mirror_reflects_table = true;
    real.support = Support::Post;
    real.camera_body = true;
    real.vignetting = 0.4;
    const RigView v = view_of_the_ball(ideal.rig);
    const Studio a(ideal, v.cam), b(real, v.cam);
    const cv::Mat La = a.render_radiance(v.pose), Lb = b.apply_lens(b.render_radiance(v.pose));
    // The brightest pixel of the ball and the energy in a 9x9 window around it.
    const cv::Rect ball(static_cast<int>(v.centre.x - v.radius_px), static_cast<int>(v.centre.y - v.radius_px),
                        static_cast<int>(2 * v.radius_px), static_cast<int>(2 * v.radius_px));
    cv::Mat grey;
    cv::cvtColor(La(ball), grey, cv::COLOR_RGB2GRAY);
    cv::Point peak;
    cv::minMaxLoc(grey, nullptr, nullptr, nullptr, &peak);
    peak += ball.tl();
    const cv::Rect w(peak.x - 4, peak.y - 4, 9, 9);
    const double ea = cv::sum(La(w))[1], eb = cv::sum(Lb(w))[1];
    EXPECT_NEAR(eb / ea, b.vignetting_at(peak.x, peak.y), 0.02);
}

// Frames are JPEG (quality 85) carrying the EXIF a phone writes: exposure time, ISO = 100 x
// gain, f-number and focal length, read back through exiv2; frames.json still lists exposure
// and gain; the JPEG differs from the lossless frame only by its compression.
TEST(StudioWorld, JpegFramesCarryExifThatReadsBack) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    o.gain = 2;
    const CameraModel cam = CameraModel::pinhole_from_fov(320, 240, 60);
    const Studio studio(o, cam);
    SequenceOptions s;
    s.frame_count = 2;
    s.truth_env_height = 16;
    s.exposures_s = {0.004, 0.016};
    const std::string dir = fixtures::scratch("jpeg-exif");
    write_sequence(studio, s, dir, nullptr);
    for (int i = 0; i < 2; ++i) {
        const std::string file = dir + "/frame_0000" + std::to_string(i) + ".jpg";
        const Photo photo = read_photo(file);
        EXPECT_EQ(photo.info.format, PhotoFormat::Jpeg);
        const PhotoMetadata& m = photo.info.metadata;
        ASSERT_TRUE(m.exposure_s && m.iso && m.f_number && m.focal_length_mm) << file;
        EXPECT_NEAR(*m.exposure_s, s.exposures_s[i], 1e-6 * s.exposures_s[i]);  // an EXIF rational
        EXPECT_NEAR(*m.iso, 200, 0.5);
        EXPECT_NEAR(*m.f_number, 1.8, 1e-3);
        EXPECT_NEAR(*m.focal_length_mm, cam.focal_length_px() * 6.17 / 320, 1e-2);
        const auto frames = read_json_file(dir + "/frames.json")["frames"];
        EXPECT_EQ(frames[i]["file"].get<std::string>(), "frame_0000" + std::to_string(i) + ".jpg");
        EXPECT_EQ(frames[i]["exposure_s"].get<double>(), s.exposures_s[i]);
        EXPECT_EQ(frames[i]["gain"].get<double>(), 2.0);
        // The same frame rendered losslessly: JPEG at 85 stays within a few codes on average.
        const cv::Mat lossless = studio.render_frame(sequence_frame(studio, s, i, i, 1, s.exposures_s[i]));
        cv::Mat diff;
        cv::absdiff(photo.image, lossless, diff);
        const cv::Scalar mean_diff = cv::mean(diff);
        EXPECT_GT(mean_diff[1], 0);    // lossy
        EXPECT_LT(mean_diff[1], 6.0);  // quality 85 of a noisy frame (measured ~4 codes: noise and 4:2:0 chroma)
    }
    EXPECT_EQ(read_json_file(dir + "/truth/effects.json")["jpeg_quality"].get<int>(), 85);
}

// Two spheres and a point light: each truth map holds the lamp where its own ball's centre sees
// it, with its energy (L x the disc's solid angle, within 3 %: the 4x4 sub-texel coverage of a
// 3-degree disc at 256 rows); the filmed frame shows the second ball where it stands; overlapping
// balls and a lamp inside a ball are refused.
TEST(StudioWorld, SecondSphereAndPointLightsAreFilmedWithTheirTruth) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    Rig::Sphere second;
    second.center_m = Vec3(-0.12, 0, 0.05);
    o.rig.second_sphere = second;
    PointLight lamp;
    lamp.position_m = Vec3(0.2, -0.2, 0.35);
    lamp.radius_m = 0.02;
    lamp.radiance = Vec3(40, 40, 40);
    o.point_lights = {lamp};
    const Studio studio(o, CameraModel::pinhole_from_fov(640, 360, 60));
    const int H = 256;
    for (int ball = 0; ball < 2; ++ball) {
        const Vec3 S = ball == 0 ? o.rig.sphere_center_m : second.center_m;
        const cv::Mat env = ball == 0 ? studio.truth_environment(H) : studio.truth_environment_second_sphere(H);
        StudioOptions dark = o;
        dark.point_lights.clear();
        const Studio unlit(dark, studio.camera());
        const cv::Mat without = ball == 0 ? unlit.truth_environment(H) : unlit.truth_environment_second_sphere(H);
        const Vec3 w = lamp.position_m - S;
        const double dist = cv::norm(w);
        const double omega = 2 * kPi * (1 - std::sqrt(1 - std::pow(lamp.radius_m / dist, 2)));
        double energy = 0;
        Vec3 centroid(0, 0, 0);
        for (int v = 0; v < H; ++v)
            for (int u = 0; u < 2 * H; ++u) {
                // Near the lamp only: the table below the horizon is lit by it too.
                if (angle_between(envmap_direction(u, v, 2 * H, H), w) > 3 * std::asin(lamp.radius_m / dist)) continue;
                const double extra = env.at<cv::Vec3f>(v, u)[1] - without.at<cv::Vec3f>(v, u)[1];
                if (extra <= 0) continue;
                const double e = extra * envmap_texel_solid_angle(v, 2 * H, H);
                energy += e;
                centroid += e * envmap_direction(u, v, 2 * H, H);
            }
        EXPECT_NEAR(energy / (lamp.radiance[1] * omega), 1.0, 0.03) << "ball " << ball;
        EXPECT_LT(rad2deg(angle_between(centroid, w)), 0.2) << "ball " << ball;
    }
    // The second ball in the frame: its projection is a mirror, not the table behind it.
    const Pose T = look_at(Vec3(0, -0.6, 0.35), Vec3(0, 0, 0.03), Vec3(0, 0, 1));
    StudioOptions one = o;
    one.rig.second_sphere.reset();
    const cv::Mat with_ball = studio.render_radiance(T), without_ball = Studio(one, studio.camera()).render_radiance(T);
    const cv::Point2d c = studio.camera().project(T.to_camera(second.center_m));
    const cv::Vec3f a = with_ball.at<cv::Vec3f>(cvRound(c.y), cvRound(c.x)), b = without_ball.at<cv::Vec3f>(cvRound(c.y), cvRound(c.x));
    EXPECT_GT(cv::norm(a - b), 0.05 * cv::norm(b));
    StudioOptions overlapping = o;
    overlapping.rig.second_sphere->center_m = o.rig.sphere_center_m + Vec3(0.04, 0, 0);
    EXPECT_THROW(Studio(overlapping, studio.camera()), Error);
    StudioOptions inside = o;
    inside.point_lights[0].position_m = o.rig.sphere_center_m;
    EXPECT_THROW(Studio(inside, studio.camera()), Error);
}
