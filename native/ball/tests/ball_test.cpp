// Mirror-ball photographs without a tag, scored against the studio's truth.
#include "ball/ball.hpp"
#include "ball_scene.hpp"
#include "comma_locale.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"
#include "lighting/lighting_json.hpp"
#include "lighting/sh.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>

namespace pt {
namespace {

namespace fs = std::filesystem;
using namespace ball_scene;

const int kWidth = 1600, kHeight = 1200;
const double kFovDeg = 50;

StudioOptions studio_options(const std::string& hdri) {
    StudioOptions o;
    // The scene (ball_scene.hpp) paints its own post, photographer and vignetting into the
    // radiance and shoots still photos: the studio's own effects off, so none is doubled.
    o.ideal();
    o.hdri_path = hdri;
    o.supersampling = 2;
    // The ball the `ball` command models: a constant mirror (BallOptions has one reflectance, no
    // Fresnel; process.cpp). On the rig's default real chrome (Fresnel 1) its finder is open:
    // BallFind.HandCutCropsTheBallNearlyFills measured 3.2 px and a radius 2.6 px off there.
    o.rig.sphere_fresnel = 0;
    return o;
}

// Distance at which the ball's radius is `frac` of the image width.
double distance_for(const CameraModel& cam, const Rig& rig, double frac) {
    return cam.focal_length_px() * rig.sphere_radius_m / (frac * cam.width());
}

double median(std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}
double percentile(std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(p * v.size()))];
}

// Relative luminance error against the truth of each texel seen with confidence >= 0.5.
std::vector<double> relative_errors(const cv::Mat& env, const cv::Mat& conf, const cv::Mat& truth) {
    std::vector<double> rel;
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) {
            if (conf.at<float>(v, u) < 0.5f) continue;
            const double lt = luminance(cv::Vec3d(truth.at<cv::Vec3f>(v, u))), le = luminance(cv::Vec3d(env.at<cv::Vec3f>(v, u)));
            if (lt > 0) rel.push_back(std::fabs(le - lt) / lt);
        }
    return rel;
}

// One still of the city HDRI's ball from 15 deg up, its radius `radius_frac` of the width.
Shot city_shot(int width, int height, double radius_frac, int seed) {
    const CameraModel cam = CameraModel::pinhole_from_fov(width, height, kFovDeg);
    const Studio studio(studio_options(fixtures::hdri("city")), cam);
    const Rig& rig = studio.options().rig;
    return shoot(studio, camera_pose(rig, distance_for(cam, rig, radius_frac), 0, 15, 0), studio.suggested_exposure(), seed, Realism{});
}

std::string write_png(const cv::Mat& rgb8, const std::string& path) {
    save_image(rgb8, path);
    return path;
}

struct Case {
    double radius_frac, off_axis_deg;
};

TEST(BallFind, FullFramesAgainstTruthAndHough) {
    const CameraModel cam = CameraModel::pinhole_from_fov(kWidth, kHeight, kFovDeg);
    const Studio studio(studio_options(fixtures::hdri("sunset")), cam);
    const Rig& rig = studio.options().rig;
    // Ball radius 1.5% / 5% / 12% / 24% of the width: ball 3-48% of the frame across.
    const Case cases[] = {{0.015, 0}, {0.05, 18}, {0.12, 8}, {0.24, 0}};
    for (const Case& c : cases) {
        const Pose T = camera_pose(rig, distance_for(cam, rig, c.radius_frac), 0, 15, c.off_axis_deg);
        const Shot s = shoot(studio, T, studio.suggested_exposure(), 3, Realism{});
        ASSERT_TRUE(s.outline.inside_frame);
        const BallFit far = find_ball(s.rgb8, nullptr);
        const BallFit persp = find_ball(s.rgb8, &cam);
        const BallCircle h = hough_circle(s.rgb8);
        const cv::Point2d t = s.outline.outline_center_px;
        ASSERT_TRUE(far.found) << far.why;
        ASSERT_TRUE(persp.found) << persp.why;
        const double e_far = cv::norm(far.centre_px - t), e_persp = cv::norm(persp.centre_px - t);
        const double e_hough = std::hypot(h.cx - t.x, h.cy - t.y);
        std::printf("ball r %.0f px, %.0f deg off-axis: circle fit centre %.3f px radius %+.3f px | cone fit centre %.3f px "
                    "radius %+.3f px rms %.2f px | HoughCircles centre %.2f px radius %+.2f px\n",
                    s.outline.radius_px, c.off_axis_deg, e_far, far.radius_px - s.outline.radius_px, e_persp,
                    persp.radius_px - s.outline.radius_px, persp.rim_rms_px, e_hough, h.r - s.outline.radius_px);
        // Sub-pixel on the rim despite the post and the photographer (measured 0.38-0.56 px
        // through the camera; the error is mostly downward: where the ball mirrors the
        // background just behind it, its rim has only the reflectance's 20% of contrast and the
        // edge found sits up to ~0.6 px inside). Without a camera the ellipse fit follows the
        // off-axis outline (0.39 px at 18 deg, where a circle was 1.6 px off); on the 24-px ball
        // the post's edges pull it down (measured 1.34 px).
        EXPECT_LT(e_persp, 0.6);
        EXPECT_LT(std::fabs(persp.radius_px - s.outline.radius_px), 0.4);
        EXPECT_LT(e_far, s.outline.radius_px < 30 ? 1.5 : 0.6);
        EXPECT_LT(std::fabs(far.radius_px - s.outline.radius_px), 0.7);
        EXPECT_LT(e_persp, e_hough);  // HoughCircles: 1.4-5 px
    }
}

TEST(BallFind, HandCutCropsTheBallNearlyFills) {
    const CameraModel cam = CameraModel::pinhole_from_fov(kWidth, kHeight, kFovDeg);
    const Studio studio(studio_options(fixtures::hdri("courtyard")), cam);
    const Rig& rig = studio.options().rig;
    std::mt19937 rng(5);
    for (int margin : {2, 8, 30}) {
        const Pose T = camera_pose(rig, distance_for(cam, rig, 0.1), 0, 10, 0);
        const Shot s = shoot(studio, T, studio.suggested_exposure(), 4, Realism{}, margin, 4, &rng);
        const BallFit f = find_ball(s.rgb8, nullptr);
        ASSERT_TRUE(f.found) << "margin " << margin << ": " << f.why;
        const double e = cv::norm(f.centre_px - s.outline.outline_center_px);
        std::printf("crop %dx%d (margin %d px): centre %.3f px, radius %+.3f px\n", s.rgb8.cols, s.rgb8.rows, margin, e,
                    f.radius_px - s.outline.radius_px);
        EXPECT_LT(e, 0.8);  // measured 0.71-0.73 px
        EXPECT_LT(std::fabs(f.radius_px - s.outline.radius_px), 0.5);
    }
}

// Photographers' sizes: a 12-Mpx photo with a large ball 20 deg off-axis (an ellipse 6% longer
// than wide) and the same cut to a crop the ball nearly fills (4 px of margin): the coarse
// search on the downscaled image finds it, the refinement at full resolution fits it. And a
// 50-Mpx full scene (8660x5774) with the ball 2% of the width across under the courtyard, whose
// mirrored surroundings are close to the background around the ball.
struct Big {
    int width, height;
    double radius_frac, off_axis_deg;
    const char* hdri;
    int seed;
    double far_centre_tol_px;  // the ellipse fit's centre, no camera (just above the measured)
};

void find_in_big_photo(const Big b) {
    {
        const CameraModel cam = CameraModel::pinhole_from_fov(b.width, b.height, 60);
        StudioOptions so = studio_options(fixtures::hdri(b.hdri));
        so.supersampling = 1;  // 12 and 50 Mpx: the pixels are small against the ball
        const Studio studio(so, cam);
        const Rig& rig = studio.options().rig;
        const Shot s = shoot(studio, camera_pose(rig, distance_for(cam, rig, b.radius_frac), 0, 15, b.off_axis_deg),
                             studio.suggested_exposure(), b.seed, Realism{});
        ASSERT_TRUE(s.outline.inside_frame);
        const cv::Point2d t = s.outline.outline_center_px;
        const auto t0 = std::chrono::steady_clock::now();
        const BallFit far = find_ball(s.rgb8, nullptr);
        const auto t1 = std::chrono::steady_clock::now();
        const BallFit persp = find_ball(s.rgb8, &cam);
        const auto t2 = std::chrono::steady_clock::now();
        // Printed, not asserted: the time of a find on this machine.
        std::printf("%dx%d: find without a camera %.0f ms, through it %.0f ms\n", b.width, b.height,
                    std::chrono::duration<double, std::milli>(t1 - t0).count(), std::chrono::duration<double, std::milli>(t2 - t1).count());
        ASSERT_TRUE(far.found) << b.width << "x" << b.height << ": " << far.why;
        ASSERT_TRUE(persp.found) << b.width << "x" << b.height << ": " << persp.why;
        // The baseline at 12 Mpx only (at 50 Mpx HoughCircles alone takes minutes).
        const BallCircle h = b.width <= 4000 ? hough_circle(s.rgb8) : BallCircle{};
        std::printf("%dx%d, ball r %.0f px %.0f deg off-axis: ellipse fit centre %.3f px radius %+.3f px | cone fit centre %.3f px "
                    "radius %+.3f px\n",
                    b.width, b.height, s.outline.radius_px, b.off_axis_deg, cv::norm(far.centre_px - t), far.radius_px - s.outline.radius_px,
                    cv::norm(persp.centre_px - t), persp.radius_px - s.outline.radius_px);
        if (h.r > 0) std::printf("  HoughCircles centre %.2f px radius %+.2f px\n", std::hypot(h.cx - t.x, h.cy - t.y), h.r - s.outline.radius_px);
        // Sub-pixel with and without a camera (tolerances just above the measured, printed above;
        // the error is mostly downward: the top rim, against a sky like the one the ball
        // mirrors there, is found slightly inside).
        EXPECT_LT(cv::norm(far.centre_px - t), b.far_centre_tol_px);
        EXPECT_LT(std::fabs(far.radius_px - s.outline.radius_px), 0.6);
        EXPECT_LT(cv::norm(persp.centre_px - t), 0.8);
        EXPECT_LT(std::fabs(persp.radius_px - s.outline.radius_px), 0.6);
        if (b.width != 4000) return;
        // The crop: the ball's bounding box and 4 px, no camera (its principal point is lost).
        const cv::Rect2d bb = s.outline.bounds_px;
        const cv::Rect roi = cv::Rect(static_cast<int>(bb.x) - 4, static_cast<int>(bb.y) - 4, static_cast<int>(bb.width) + 9,
                                      static_cast<int>(bb.height) + 9) &
                             cv::Rect(0, 0, s.rgb8.cols, s.rgb8.rows);  // the ball is 2 px from the photo's left edge
        const cv::Mat crop = s.rgb8(roi).clone();
        const BallFit c = find_ball(crop, nullptr);
        ASSERT_TRUE(c.found) << "crop: " << c.why;
        const double e = cv::norm(c.centre_px + cv::Point2d(roi.tl()) - t);
        std::printf("  its crop %dx%d: ellipse fit centre %.3f px radius %+.3f px\n", crop.cols, crop.rows, e,
                    c.radius_px - s.outline.radius_px);
        EXPECT_LT(e, 0.6);
        EXPECT_LT(std::fabs(c.radius_px - s.outline.radius_px), 0.6);
    }
}

TEST(BallFind, TwelveMegapixelPhotoAndABigCrop) { find_in_big_photo({4000, 3000, 0.15, 20, "sunset", 51, 0.8}); }
// Measured 0.99 px without a camera (the bottom rim against the tag's black), 0.20 px through it.
TEST(BallFind, FiftyMegapixelSceneWithTheBallTwoPercentAcross) { find_in_big_photo({8660, 5774, 0.01, 10, "courtyard", 52, 1.2}); }

TEST(BallFind, GivenCircleIsRefinedAndAnEmptyImageIsNotABall) {
    const CameraModel cam = CameraModel::pinhole_from_fov(kWidth, kHeight, kFovDeg);
    const Studio studio(studio_options(fixtures::hdri("forest")), cam);
    const Rig& rig = studio.options().rig;
    const Pose T = camera_pose(rig, distance_for(cam, rig, 0.08), 0, 15, 5);
    const Shot s = shoot(studio, T, studio.suggested_exposure(), 6, Realism{});
    BallFindOptions o;
    // A user's click: 3 px off in centre and radius.
    o.given = BallCircle{s.outline.outline_center_px.x + 3, s.outline.outline_center_px.y - 2, s.outline.radius_px + 3};
    const BallFit f = find_ball(s.rgb8, nullptr, o);
    ASSERT_TRUE(f.found) << f.why;
    EXPECT_LT(cv::norm(f.centre_px - s.outline.outline_center_px), 0.5);
    const cv::Mat flat(600, 800, CV_8UC3, cv::Scalar(90, 100, 110));
    const BallFit none = find_ball(flat, nullptr);
    EXPECT_FALSE(none.found);
    EXPECT_FALSE(none.why.empty());
}

// The whole job on one photo of a direction-coded environment: each texel's colour says which
// direction it shows, so the unwrap's direction error is measured texel by texel.
struct DirectionScore {
    double median_deg, p95_deg, coverage;
};
DirectionScore direction_error(const Studio& studio, const Shot& s, const BallOptions& base, const std::string& dir) {
    BallOptions o = base;
    fs::create_directories(dir);
    o.images = {write_png(s.rgb8, dir + "/ball.png")};
    o.exposures_s = {s.exposure_s};
    o.response = "srgb";
    o.env_height = 128;
    const BallReport rep = process_ball(o, dir + "/out");
    EXPECT_TRUE(rep.images[0].used) << rep.images[0].why;
    const cv::Mat env = load_image(dir + "/out/env.exr");
    const cv::Mat conf = load_image(dir + "/out/confidence.exr");
    const cv::Mat truth = truth_in_w(studio.truth_environment(256), s.T_cm, s.center_c, 128);
    std::vector<double> err;
    // 4x4-texel blocks of the seen texels: the 8-bit code's quantisation and the noise average
    // out, the mapping's own error stays.
    cv::Mat seen = conf > 0.5f, mask;
    seen.convertTo(mask, CV_32F, 1.0 / 255);
    cv::Mat mask3, env_seen, truth_seen;
    cv::merge(std::vector<cv::Mat>(3, mask), mask3);
    env_seen = env.mul(mask3);
    truth_seen = truth.mul(mask3);
    const cv::Mat be = envmap_resample(env_seen, 32), bt = envmap_resample(truth_seen, 32), bm = envmap_resample(mask3, 32);
    for (int v = 0; v < be.rows; ++v)
        for (int u = 0; u < be.cols; ++u) {
            const float m = bm.at<cv::Vec3f>(v, u)[0];
            if (m < 0.999f) continue;
            err.push_back(rad2deg(angle_between(decode_direction(be.at<cv::Vec3f>(v, u) / m), decode_direction(bt.at<cv::Vec3f>(v, u) / m))));
        }
    std::printf("  fit: centre %.2f px off, radius %+.2f px\n", cv::norm(rep.images[0].fit.centre_px - s.outline.outline_center_px),
                rep.images[0].fit.radius_px - s.outline.radius_px);
    EXPECT_GT(err.size(), 100u);
    return {median(err), percentile(err, 0.95), rep.coverage};
}

TEST(BallUnwrap, DirectionErrorPerspectiveAgainstFarCamera) {
    const std::string dir = fixtures::scratch("ball_direction");
    save_image(direction_coded_hdri(256), dir + "/coded.exr", true);
    const CameraModel cam = CameraModel::pinhole_from_fov(kWidth, kHeight, kFovDeg);
    StudioOptions so = studio_options(dir + "/coded.exr");
    so.noise_sigma = 0.0005;
    const Studio studio(so, cam);
    const Rig& rig = studio.options().rig;
    cam.save(dir + "/camera.cameramodel");
    struct Geometry { double frac, off_axis; };
    for (const Geometry g : {Geometry{0.12, 0}, Geometry{0.12, 10}, Geometry{0.04, 0}}) {
        const Pose T = camera_pose(rig, distance_for(cam, rig, g.frac), 0, 15, g.off_axis);
        Realism none;
        none.post = none.photographer = false;
        none.vignetting = 0;
        const Shot s = shoot(studio, T, 1.0, 7, none);
        BallOptions persp;
        persp.camera_path = dir + "/camera.cameramodel";
        const DirectionScore p = direction_error(studio, s, persp, dir + "/p");
        const DirectionScore f = direction_error(studio, s, BallOptions(), dir + "/f");
        const double alpha = rad2deg(std::asin(rig.sphere_radius_m / cv::norm(s.center_c)));
        std::printf("ball r %.0f px, angular radius %.2f deg, %.0f deg off-axis: perspective median %.2f p95 %.2f deg | "
                    "far camera median %.2f p95 %.2f deg (coverage %.3f / %.3f)\n",
                    s.outline.radius_px, alpha, g.off_axis, p.median_deg, p.p95_deg, f.median_deg, f.p95_deg, p.coverage, f.coverage);
        // The exact unwrap on 4x4-texel blocks (5.6 deg) of the 128-row map: measured median
        // 0.55-0.86 deg, p95 1.2-1.9 deg (the fit's sub-pixel error, grazing texels). The far
        // camera ignores the ball's angular size: its error grows with it (4.2 deg at 6.4 deg).
        EXPECT_LT(p.median_deg, 1.0);
        EXPECT_LT(p.p95_deg, 2.5);
        EXPECT_GT(f.p95_deg, p.p95_deg);
    }
}

// The map a flawless far-camera (orthographic) unwrap makes of a ball seen on-axis at angular
// radius alpha, from the truth in W: each direction's orthographic ball point (normal along
// d - y), the ray through that point of the outline's disc in the real perspective view,
// reflected off the real sphere.
cv::Mat far_camera_view_of(const cv::Mat& truth_w, double alpha) {
    cv::Mat out(truth_w.size(), CV_32FC3);
    const Vec3 C(0, 1 / std::sin(alpha), 0);  // the unit sphere's centre, the camera at the origin
    for (int v = 0; v < out.rows; ++v)
        for (int u = 0; u < out.cols; ++u) {
            const Vec3 d = envmap_direction(u, v, out.cols, out.rows);
            const Vec3 n = normalized(d - Vec3(0, 1, 0));
            const Vec3 ray = normalized(Vec3(n[0] * std::tan(alpha), 1, n[2] * std::tan(alpha)));
            const double b = ray.dot(C), disc = b * b - C.dot(C) + 1;
            const Vec3 P = ray * (b - std::sqrt(std::max(0.0, disc))), m = P - C;
            out.at<cv::Vec3f>(v, u) = envmap_bilinear(truth_w, ray - m * (2 * ray.dot(m)));
        }
    return out;
}

// A hand-held bracket (0.4 deg of shake per exposure), merged per texel in direction space:
// full frames through the camera (perspective), and the same cut by hand into crops of
// different sizes (no camera: the far-camera mapping).
TEST(BallHdr, HandHeldBracketMergesWithoutGhosts) {
    const CameraModel cam = CameraModel::pinhole_from_fov(kWidth, kHeight, kFovDeg);
    const Studio studio(studio_options(fixtures::hdri("sunset")), cam);
    const Rig& rig = studio.options().rig;
    const double t0 = studio.suggested_exposure();
    const std::vector<double> stops = {1.0 / 256, 1.0 / 32, 1.0 / 4, 2.0};
    // The full frames also without the camera: the far camera's own error, apart from the crops'.
    for (const int mode : {0, 1, 2}) {
        const bool crops = mode == 2, with_camera = mode == 0;
        const std::string dir = fixtures::scratch(crops ? "ball_hdr_crops" : with_camera ? "ball_hdr_frames" : "ball_hdr_frames_far");
        std::mt19937 rng(11);
        BallOptions o;
        o.env_height = 128;
        o.response = "recover";
        if (with_camera) {
            cam.save(dir + "/camera.cameramodel");
            o.camera_path = dir + "/camera.cameramodel";
        }
        std::vector<Shot> shots;
        for (size_t k = 0; k < stops.size(); ++k) {
            const Pose T = camera_pose(rig, distance_for(cam, rig, 0.15), 0, 20, 0, 0.4, &rng);
            // Crops cut by hand with 10-16 px of margin.
            shots.push_back(shoot(studio, T, t0 * stops[k], 20 + k, Realism{}, crops ? 10 : -1, 6, &rng));
            o.images.push_back(write_png(shots.back().rgb8, dir + "/bracket_" + std::to_string(k) + ".png"));
            o.exposures_s.push_back(shots.back().exposure_s);
        }
        const BallReport rep = process_ball(o, dir + "/out");
        for (const BallImageReport& r : rep.images) EXPECT_TRUE(r.used) << r.file << ": " << r.why;
        EXPECT_EQ(rep.mapping, with_camera ? "perspective" : "far-camera (orthographic)");
        const cv::Mat env = load_image(dir + "/out/env.exr"), conf = load_image(dir + "/out/confidence.exr");
        // The truth in the W of the first exposure (the others' W differ by their shake's roll only).
        const cv::Mat truth = truth_in_w(studio.truth_environment(256), shots[0].T_cm, shots[0].center_c, 128);
        const std::vector<double> rel = relative_errors(env, conf, truth);
        // What a flawless far-camera unwrap of these photos gives: each texel's far-camera ball
        // point, the truth where the real (perspective) ball sends that point's ray. Against it
        // the far camera's method error, apart from the mapping's own (ideal vs truth).
        const double alpha = std::asin(rig.sphere_radius_m / cv::norm(shots[0].center_c));
        const cv::Mat ideal_far = far_camera_view_of(truth, alpha);
        const std::vector<double> rel_ideal = relative_errors(env, conf, ideal_far), rel_limit = relative_errors(ideal_far, conf, truth);
        // The sun as the same measure finds it in both maps (the brightest texels' centroid).
        cv::Mat seen_env = env.clone();
        seen_env.setTo(cv::Scalar::all(0), conf <= 0);
        const DominantLight sun_truth = find_dominant_light(truth), sun = find_dominant_light(seen_env);
        const double sun_err = rad2deg(angle_between(sun.direction, sun_truth.direction));
        const LightingFrame lf = read_lighting_json(dir + "/out/lighting.json");
        ASSERT_FALSE(lf.lights.empty());
        std::printf("hand-held bracket of %zu %s (%s, %s): relative radiance error median %.3f p95 %.3f, sun %.2f deg off, "
                    "its energy x%.3f, coverage %.3f, clipped texels %lld\n",
                    stops.size(), crops ? "crops" : "full frames", rep.mapping.c_str(), rep.response_source.c_str(), median(rel),
                    percentile(rel, 0.95), sun_err, luminance(sun.irradiance) / luminance(sun_truth.irradiance), rep.coverage,
                    static_cast<long long>(rep.clipped_texels));
        const DominantLight sun_ideal = find_dominant_light(ideal_far);
        std::printf("  against a flawless far-camera unwrap (ball's angular radius %.1f deg): median %.3f, sun %.2f deg off it; "
                    "that unwrap against the truth: median %.3f, sun %.2f deg off\n",
                    rad2deg(alpha), median(rel_ideal), rad2deg(angle_between(sun.direction, sun_ideal.direction)), median(rel_limit),
                    rad2deg(angle_between(sun_ideal.direction, sun_truth.direction)));
        // Measured: median 0.039 through the camera, the sun 1.48 deg off; without it 0.154
        // (frames) and 0.156 (crops), the sun 8.3 and 8.6 deg off. The crops add nothing to the
        // far camera's error: it is the mapping's own (it ignores the ball's 8 deg angular
        // radius; a low sun is seen near the rim, where that error is largest): a flawless
        // far-camera unwrap is 0.092 and 7.3 deg off the truth, and against that unwrap the
        // far camera's maps are 0.076-0.077 and 1.40-1.41 deg off, the sun as close as through
        // the camera.
        EXPECT_LT(median(rel), with_camera ? 0.05 : 0.17);
        EXPECT_LT(sun_err, with_camera ? 2.0 : 10.0);
        if (!with_camera) {
            EXPECT_LT(median(rel_ideal), 0.09);
            EXPECT_LT(rad2deg(angle_between(sun.direction, sun_ideal.direction)), 2.0);
        }
        EXPECT_TRUE(fs::exists(dir + "/out/env.hdr"));
        EXPECT_TRUE(fs::exists(dir + "/out/angular.exr"));
        EXPECT_TRUE(fs::exists(dir + "/out/preview.png"));
        const nlohmann::json j = read_json_file(dir + "/out/ball.json");
        ASSERT_EQ(j["images"].size(), stops.size());
        EXPECT_TRUE(fs::exists(dir + "/out/" + j["images"][0]["overlay"].get<std::string>()));
    }
}

TEST(BallBack, SecondSideFillsTheBlindSpot) {
    const std::string dir = fixtures::scratch("ball_back");
    const CameraModel cam = CameraModel::pinhole_from_fov(kWidth, kHeight, kFovDeg);
    const Studio studio(studio_options(fixtures::hdri("courtyard")), cam);
    const Rig& rig = studio.options().rig;
    cam.save(dir + "/camera.cameramodel");
    const double D = distance_for(cam, rig, 0.15);
    Realism r;
    r.photographer = false;
    const Shot front = shoot(studio, camera_pose(rig, D, -90, 10, 0), studio.suggested_exposure(), 31, r);
    const Shot back = shoot(studio, camera_pose(rig, D, 90, 10, 0), studio.suggested_exposure(), 32, r);
    BallOptions o;
    o.env_height = 128;
    o.response = "srgb";
    o.camera_path = dir + "/camera.cameramodel";
    o.images = {write_png(front.rgb8, dir + "/front.png")};
    o.exposures_s = {front.exposure_s};
    const BallReport one = process_ball(o, dir + "/one");
    o.back_images = {write_png(back.rgb8, dir + "/back.png")};
    o.exposures_s.push_back(back.exposure_s);
    const BallReport two = process_ball(o, dir + "/two");
    // The truth rotation from the back set's W to the front's.
    const Mat3 Wa = front.T_cm.R.t() * ball_frame(front.center_c), Wb = back.T_cm.R.t() * ball_frame(back.center_c);
    const Mat3 truth = Wa.t() * Wb;
    cv::Matx31d rv;
    cv::Rodrigues(two.back_rotation * truth.t(), rv);
    const double rot_err = rad2deg(cv::norm(rv));
    std::printf("one side: coverage %.3f (%s); two sides: coverage %.3f (%s), rotation %.2f deg off the truth\n", one.coverage,
                one.blind_spot.c_str(), two.coverage, two.blind_spot.c_str(), rot_err);
    EXPECT_EQ(one.blind_spot, "empty (zero confidence)");
    EXPECT_NE(two.blind_spot.find("filled"), std::string::npos);
    EXPECT_GT(two.coverage, one.coverage);
    EXPECT_GT(two.coverage, 0.999);
    // The robust alignment with the occluders masked (measured: see the printout).
    EXPECT_LT(rot_err, 1.0);

    // Both views in one --images (the exposure repeats): found to be two by their rotation.
    BallOptions one_list = o;
    one_list.images = {o.images[0], o.back_images[0]};
    one_list.back_images.clear();
    const BallReport detected = process_ball(one_list, dir + "/detected");
    cv::Rodrigues(detected.back_rotation * truth.t(), rv);
    std::printf("one --images of both views: %s; rotation %.2f deg off the truth\n", detected.blind_spot.c_str(),
                rad2deg(cv::norm(rv)));
    EXPECT_NE(detected.views.find("two views detected"), std::string::npos) << detected.views;
    EXPECT_NE(detected.blind_spot.find("filled"), std::string::npos);
    EXPECT_LT(rad2deg(cv::norm(rv)), 1.0);
    EXPECT_GT(detected.coverage, 0.999);
    ASSERT_EQ(detected.images.size(), 2u);
    EXPECT_EQ(detected.images[1].set, 1);

    // Two shots of one side at one exposure (0.5 deg of shake): one view, merged as one set.
    std::mt19937 rng(3);
    const Shot again = shoot(studio, camera_pose(rig, D, -90, 10, 0, 0.5, &rng), studio.suggested_exposure(), 33, r);
    one_list.images = {o.images[0], write_png(again.rgb8, dir + "/again.png")};
    one_list.exposures_s = {front.exposure_s, again.exposure_s};
    const BallReport same = process_ball(one_list, dir + "/same");
    std::printf("two shots of one side: %s\n", same.blind_spot.c_str());
    EXPECT_NE(same.views.find("one view"), std::string::npos) << same.views;
    EXPECT_EQ(same.blind_spot.rfind("empty (zero confidence)", 0), 0u) << same.blind_spot;
    EXPECT_EQ(same.images[1].set, 0);
}

TEST(BallFormats, JpegPngAndTiffDecodeToTheSameBall) {
    const std::string dir = fixtures::scratch("ball_formats");
    const Shot s = city_shot(800, 600, 0.1, 8);
    cv::Mat bgr;
    cv::cvtColor(s.rgb8, bgr, cv::COLOR_RGB2BGR);
    cv::imwrite(dir + "/b.jpg", bgr, {cv::IMWRITE_JPEG_QUALITY, 92});
    cv::imwrite(dir + "/b.png", bgr);
    cv::imwrite(dir + "/b8.tif", bgr);
    cv::Mat b16;
    bgr.convertTo(b16, CV_16U, 257);
    cv::imwrite(dir + "/b16.tif", b16);
    const BallFit reference = find_ball(s.rgb8, nullptr);
    ASSERT_TRUE(reference.found) << reference.why;
    for (const char* name : {"b.jpg", "b.png", "b8.tif", "b16.tif"}) {
        const BallPhoto p = load_photo(dir + "/" + name);
        ASSERT_EQ(p.rgb8.type(), CV_8UC3) << name;
        EXPECT_EQ(p.rgb8.size(), s.rgb8.size()) << name;
        const BallFit f = find_ball(p.rgb8, nullptr);
        ASSERT_TRUE(f.found) << name << ": " << f.why;
        // Lossless formats decode to the same pixels, so to the same fit; JPEG (quality 92)
        // moves it by compression noise only.
        EXPECT_LT(cv::norm(f.centre_px - reference.centre_px), std::string(name) == "b.jpg" ? 0.3 : 1e-9) << name;
        // Against the truth: this 800x600 frame is the finder's worst case measured (3.0-3.1 px:
        // the top rim against a background like the ball's own reflection of it).
        EXPECT_LT(cv::norm(f.centre_px - s.outline.outline_center_px), 3.5) << name;
    }
}

// Photographers' files: JPEG with EXIF (exposure, ISO, f-number, 35 mm focal length: the camera
// and the bracket come from the files alone), and a RAW bracket the project writes as DNG (focal
// length and sensor size).
TEST(BallFormats, JpegWithExifAndDngBracket) {
    const std::string dir = fixtures::scratch("ball_exif_dng");
    const CameraModel cam = CameraModel::pinhole_from_fov(1200, 900, kFovDeg);
    const Studio studio(studio_options(fixtures::hdri("sunset")), cam);
    const Rig& rig = studio.options().rig;
    const Pose T = camera_pose(rig, distance_for(cam, rig, 0.12), 0, 15, 0);
    cv::Mat L = studio.render_radiance(T);
    const Vec3 center_c = T.to_camera(rig.sphere_center_m);
    const SphereOutline outline = sphere_outline(cam, center_c, rig.sphere_radius_m, 256);
    add_realism(L, outline, Realism{});
    const double t0 = studio.suggested_exposure();
    // 35 mm equivalent of this pinhole: the diagonal's field of view.
    const double f35 = cam.focal_length_px() * 43.2666 / std::hypot(1200.0, 900.0);
    std::vector<std::string> jpegs, dngs;
    for (int k = 0; k < 3; ++k) {
        const double t = t0 * std::pow(8.0, k - 1);
        PhotoMetadata m;
        m.exposure_s = t;
        m.iso = 100;
        m.f_number = 4;
        m.focal_length_35mm = f35;
        jpegs.push_back(dir + "/ball_" + std::to_string(k) + ".jpg");
        write_jpeg(jpegs.back(), studio.film(L, t, 40 + k), 95, m);
        cv::Mat linear16(L.size(), CV_16UC3);
        for (int y = 0; y < L.rows; ++y)
            for (int x = 0; x < L.cols; ++x)
                for (int c = 0; c < 3; ++c)
                    linear16.at<cv::Vec3w>(y, x)[c] = cv::saturate_cast<uint16_t>(65535 * std::min(1.0, L.at<cv::Vec3f>(y, x)[c] * t));
        // The DNG carries the focal length in mm and the sensor's size (FocalPlaneXResolution)
        // instead of the 35 mm equivalent: the other way EXIF gives the camera.
        PhotoMetadata raw = m;
        raw.focal_length_35mm.reset();
        raw.sensor_width_mm = 6.4;
        raw.sensor_height_mm = 4.8;
        raw.focal_length_mm = cam.focal_length_px() * 6.4 / 1200;
        dngs.push_back(dir + "/ball_" + std::to_string(k) + ".dng");
        write_dng(dngs.back(), linear16, raw);
    }
    const cv::Mat truth = truth_in_w(studio.truth_environment(256), T, center_c, 64);
    for (const auto& [files, name] : {std::pair{jpegs, "jpeg"}, std::pair{dngs, "dng"}}) {
        BallOptions o;
        o.images = files;
        o.env_height = 64;
        const BallReport rep = process_ball(o, dir + "/out_" + name);  // JPEG: sRGB assumed; DNG: linear
        for (size_t k = 0; k < rep.images.size(); ++k) {
            EXPECT_TRUE(rep.images[k].used) << rep.images[k].file << ": " << rep.images[k].why;
            EXPECT_EQ(rep.images[k].exposure_source, "exif");
            EXPECT_NEAR(rep.images[k].exposure_s, t0 * std::pow(8.0, static_cast<double>(k) - 1), 1e-6 * t0);
            EXPECT_EQ(rep.images[k].camera, std::string(name) == "jpeg" ? "exif 35mm focal" : "exif focal length and sensor size") << name;
        }
        EXPECT_EQ(rep.mapping, "perspective");
        const cv::Mat env = load_image(dir + "/out_" + std::string(name) + "/env.exr"), conf = load_image(dir + "/out_" + std::string(name) + "/confidence.exr");
        const std::vector<double> rel = relative_errors(env, conf, truth);
        std::printf("%s bracket (%s): relative radiance error median %.3f p95 %.3f\n", name, rep.response_source.c_str(),
                    median(rel), percentile(rel, 0.95));
        // The post and the photographer are in the photos, not in the truth: the median only
        // (measured DNG 0.122).
        EXPECT_LT(median(rel), 0.15) << name;
    }
}

// RAW keeps its 16 bits through the merge: one dark DNG exposure (4 stops under: most of the
// ball in the bottom 2% of the sensor's range) against the same data as 8-bit sRGB codes in a PNG,
// through the same camera; no post or photographer, so the truth is what the ball shows.
TEST(BallFormats, DngIsMergedAtSixteenBits) {
    const std::string dir = fixtures::scratch("ball_dng16");
    const CameraModel cam = CameraModel::pinhole_from_fov(1200, 900, kFovDeg);
    const Studio studio(studio_options(fixtures::hdri("courtyard")), cam);
    const Rig& rig = studio.options().rig;
    const Pose T = camera_pose(rig, distance_for(cam, rig, 0.15), 0, 15, 0);
    const cv::Mat L = studio.render_radiance(T);
    const Vec3 center_c = T.to_camera(rig.sphere_center_m);
    const double t = studio.suggested_exposure() / 16;
    cv::Mat linear16(L.size(), CV_16UC3);
    L.convertTo(linear16, CV_16UC3, 65535 * t);  // saturating, as a sensor
    PhotoMetadata m;
    m.exposure_s = t;
    write_dng(dir + "/dark.dng", linear16, m);
    const BallPhoto raw = load_photo(dir + "/dark.dng");
    ASSERT_FALSE(raw.linear16.empty());
    EXPECT_LE(cv::norm(raw.linear16, linear16, cv::NORM_INF), 1);  // the DNG round trip: within LibRaw's rounding
    save_image(raw.rgb8, dir + "/dark8.png");
    const cv::Mat truth = truth_in_w(studio.truth_environment(256), T, center_c, 64);
    double medians[2];
    for (int k = 0; k < 2; ++k) {
        BallOptions o;
        o.images = {k == 0 ? dir + "/dark.dng" : dir + "/dark8.png"};
        o.exposures_s = {t};
        o.fov_deg = kFovDeg;
        o.env_height = 64;
        if (k == 1) o.response = "srgb";  // the PNG holds the sRGB encoding of the same data
        const std::string out = dir + (k == 0 ? "/out16" : "/out8");
        const BallReport rep = process_ball(o, out);
        ASSERT_TRUE(rep.images[0].used) << rep.images[0].why;
        const std::vector<double> rel = relative_errors(load_image(out + "/env.exr"), load_image(out + "/confidence.exr"), truth);
        medians[k] = median(rel);
        std::printf("dark exposure (1/16 of the suggested) %s (%s): relative radiance error median %.4f p95 %.4f\n",
                    k == 0 ? "DNG, 16-bit linear" : "the same as 8-bit sRGB PNG", rep.response_source.c_str(), medians[k],
                    percentile(rel, 0.95));
    }
    // Measured: see the printout; the 16-bit merge must beat the 8-bit codes of the same data.
    EXPECT_LT(medians[0], medians[1]);
}

TEST(BallRefusals, EachNamesTheFileOrOption) {
    const std::string dir = fixtures::scratch("ball_refusals");
    const Shot s = city_shot(640, 480, 0.12, 9);
    const std::string png = write_png(s.rgb8, dir + "/ok.png");
    const std::string png2 = write_png(s.rgb8, dir + "/ok2.png");
    {
        std::FILE* f = std::fopen((dir + "/junk.jpg").c_str(), "w");
        std::fputs("not a jpeg", f);
        std::fclose(f);
    }
    save_image(cv::Mat(480, 640, CV_8UC3, cv::Scalar(80, 80, 80)), dir + "/blank.png");
    CameraModel::pinhole_from_fov(1000, 500, 50).save(dir + "/other.cameramodel");
    auto refuse = [&](BallOptions o, const std::string& needle, Status status) {
        try {
            process_ball(o, dir + "/out");
            ADD_FAILURE() << "accepted; expected an error naming " << needle;
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
            EXPECT_EQ(e.status(), status) << e.what();
        }
    };
    BallOptions o;
    refuse(o, "--images", Status::InvalidArgument);
    o.images = {dir + "/missing.png"};
    refuse(o, "missing.png", Status::IO);
    o.images = {dir + "/junk.jpg"};
    refuse(o, "junk.jpg", Status::Format);
    o.images = {png, png2};
    refuse(o, "ok.png: carries no exposure time", Status::InvalidArgument);
    o.exposures_s = {0.01};
    refuse(o, "--exposure-s", Status::InvalidArgument);
    o.exposures_s = {0.01, 0.04};
    o.circles = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
    refuse(o, "--ball", Status::InvalidArgument);
    o.circles.clear();
    o.camera_path = dir + "/other.cameramodel";
    refuse(o, "ok.png: 640x480 but --camera", Status::InvalidArgument);
    o.camera_path.clear();
    o.response = "gamma:x";
    refuse(o, "--response", Status::InvalidArgument);
    o.response.clear();
    o.up = Vec3(0, 0, 0);
    refuse(o, "--up", Status::InvalidArgument);
    o.up = Vec3(0, 0, 1);
    o.images = {dir + "/blank.png"};
    o.exposures_s.clear();
    refuse(o, "blank.png", Status::NotFound);
}

// A host's decimal comma (de_DE): std::stod read "gamma:0.5" as 0 there (refused as out of
// range; "gamma:2.5" silently became 2) and took "gamma:2,5". The same map under both locales.
TEST(BallRefusals, GammaUnderACommaLocale) {
    const std::string dir = fixtures::scratch("ball_gamma_locale");
    const Shot s = city_shot(640, 480, 0.12, 9);
    BallOptions o;
    o.images = {write_png(s.rgb8, dir + "/ball.png")};
    o.exposures_s = {s.exposure_s};
    o.env_height = 64;
    o.response = "gamma:0.5";
    process_ball(o, dir + "/c");
    {
        ASSERT_COMMA_LOCALE(locale);
        process_ball(o, dir + "/comma");
        o.response = "gamma:2,5";
        try {
            process_ball(o, dir + "/refused");
            ADD_FAILURE() << "gamma:2,5 accepted";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("--response: gamma:2,5 is not gamma:G with a number G"), std::string::npos) << e.what();
        }
    }
    const cv::Mat c = load_image(dir + "/c/env.exr"), comma = load_image(dir + "/comma/env.exr");
    ASSERT_EQ(c.size(), comma.size());
    EXPECT_EQ(cv::norm(c, comma, cv::NORM_INF), 0.0);
}

TEST(BallFrame, UpAndAzimuthTurnW) {
    // +y of W is the ball's ray, +z the image's up, +x the image's right.
    const Mat3 B = ball_frame(Vec3(0, 0, 1));
    EXPECT_NEAR(cv::norm(B * Vec3(1, 0, 0) - Vec3(1, 0, 0)), 0, 1e-12);
    EXPECT_NEAR(cv::norm(B * Vec3(0, 0, 1) - Vec3(0, -1, 0)), 0, 1e-12);
    // --up names the direction that becomes +z; --rotate-deg turns about +z from +x toward +y.
    const Mat3 Q = user_turn(Vec3(0, -1, 1), 90);
    EXPECT_NEAR(cv::norm(Q * normalized(Vec3(0, -1, 1)) - Vec3(0, 0, 1)), 0, 1e-12);
    EXPECT_NEAR(cv::norm(user_turn(Vec3(0, 0, 1), 90) * Vec3(1, 0, 0) - Vec3(0, 1, 0)), 0, 1e-12);
}

}  // namespace
}  // namespace pt

