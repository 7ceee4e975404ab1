// The probe through a fisheye lens: the studio films the ball through mrcal's
// LENSMODEL_STEREOGRAPHIC (r = 2 f tan(theta/2)), 170 deg across, with the ball near the image
// centre, half-way out and near the edge, and the exact unwrap (which projects through the
// lens model) is scored against the truth environment and the HDRI's sun. Like for like: a
// pinhole camera from the same place, aimed at the ball, with the focal length that gives the
// ball the same size in pixels (stereographic is conformal; its scale at theta off-axis is
// f / cos^2(theta/2)). And the same fisheye frame unwrapped as if the lens were a pinhole
// must be clearly worse: the lens model is what makes it work.
#include "core/envmap.hpp"
#include "fixtures.hpp"
#include "lighting/sh.hpp"
#include "studio/studio.hpp"
#include "unwrap/unwrap.hpp"

#include <gtest/gtest.h>
#include <algorithm>

using namespace pt;

namespace {

constexpr int kW = 1920, kH = 1440;
constexpr double kFovDeg = 170;
constexpr double kDistance = 0.22;  // camera to ball centre, metres: ball ~72 px in radius at the centre

double stereographic_focal() { return 0.5 * kW / (2 * std::tan(deg2rad(kFovDeg) / 4)); }

CameraModel fisheye() {
    const double f = stereographic_focal();
    return CameraModel("LENSMODEL_STEREOGRAPHIC", {f, f, (kW - 1) * 0.5, (kH - 1) * 0.5}, kW, kH);
}

CameraModel pinhole(double f) { return CameraModel("LENSMODEL_PINHOLE", {f, f, (kW - 1) * 0.5, (kH - 1) * 0.5}, kW, kH); }

// ideal: the lens model alone (the camera body would hide the sun's reflection near the
// ball's centre, and vignetting, cos^4 at 75 deg off-axis, and the table's parallax are not the
// lens's); false: the studio's realistic default world, for the companion tests.
StudioOptions sunset(bool ideal = true) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    if (ideal) o.ideal();
    return o;
}

// From the sun's side of the ball (azimuth_deg = 0: its reflection at the ball's centre; the
// realistic companions turn 60 deg away so that the camera body does not hide it), the camera
// turned about its own y axis so that the ball's centre lies off_axis_deg from the optical
// axis, toward +x.
Pose pose_with_ball_at(const Studio& studio, double off_axis_deg, double azimuth_deg = 0) {
    const Vec3 S = studio.options().rig.sphere_center_m;
    const Vec3 sun = studio.dominant_light().direction;
    const double az = std::atan2(sun[1], sun[0]) + deg2rad(azimuth_deg);
    const Vec3 eye = S + normalized(Vec3(std::cos(az), std::sin(az), 0.6)) * kDistance;
    Pose p = look_at(eye, S, Vec3(0, 0, 1));
    const double a = deg2rad(off_axis_deg);
    const Mat3 Ry(std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a));  // +z -> toward +x
    p.R = Ry * p.R;
    p.t = Ry * p.t;
    return p;
}

struct Score {
    double median = 1e9, p95 = 1e9, sun_deg = 1e9;
    size_t texels = 0;
    double ball_radius_px = 0;
};

// Renders once, films twice (the studio's exposure for the radiance error; one that keeps
// the sun unclipped for its direction) and unwraps both frames with `unwrap_camera`.
Score score(const Studio& studio, const CameraModel& unwrap_camera, const Pose& pose) {
    const int H = 64;
    // Through the lens's vignetting and chromatic aberration (none on the ideal studio).
    const cv::Mat radiance = studio.apply_lens(studio.render_radiance(pose));
    const cv::Mat truth = studio.truth_environment(H);
    const double exposure = studio.suggested_exposure();
    UnwrapOptions u;
    u.env_height = H;
    u.exposure_s = exposure;
    u.response = studio.options().response;
    const UnwrapResult r = unwrap(studio.film(radiance, exposure, 3), unwrap_camera, studio.options().rig, pose, u);
    Score s;
    double best = 0;
    cv::minMaxLoc(r.confidence, nullptr, &best);
    std::vector<double> rel;
    for (int v = 0; v < H && best > 0; ++v)
        for (int x = 0; x < 2 * H; ++x) {
            if (r.confidence.at<float>(v, x) < 0.5 * best) continue;
            const double t = luminance(cv::Vec3d(truth.at<cv::Vec3f>(v, x)));
            if (t * exposure * 0.8 > 0.9) continue;  // clipped in the frame
            rel.push_back(std::abs(luminance(cv::Vec3d(r.env.at<cv::Vec3f>(v, x))) - t) / std::max(t, 1e-6));
        }
    s.texels = rel.size();
    if (!rel.empty()) {
        std::sort(rel.begin(), rel.end());
        s.median = rel[rel.size() / 2];
        s.p95 = rel[rel.size() * 95 / 100];
    }
    // The sun, at an exposure that keeps it under the clip (as Unwrap.SunDirectionAndEnergyMatchTheHdri).
    double peak = 0;
    cv::minMaxLoc(studio.truth_environment(512).reshape(1), nullptr, &peak);
    u.exposure_s = 1.0 / peak;
    u.env_height = 256;
    const UnwrapResult rs = unwrap(studio.film(radiance, u.exposure_s, 4), unwrap_camera, studio.options().rig, pose, u);
    // Only well-covered texels: the rim's taps mix in the background beside the ball.
    double any = 0;
    cv::minMaxLoc(rs.confidence, nullptr, &any);
    cv::Mat env = cv::Mat::zeros(rs.env.size(), rs.env.type());
    rs.env.copyTo(env, rs.confidence >= 0.5 * any);
    if (any > 0) s.sun_deg = rad2deg(angle_between(find_dominant_light(env).direction, studio.dominant_light().direction));
    // The ball's radius in pixels where it is filmed: its rim's angular radius times the local scale.
    const Vec3 c = pose.to_camera(studio.options().rig.sphere_center_m);
    const Vec3 side = normalized(c.cross(Vec3(0, 1, 0)));
    const double rim = std::asin(studio.options().rig.sphere_radius_m / cv::norm(c));
    const Vec3 edge = normalized(c) * std::cos(rim) + side * std::sin(rim);
    s.ball_radius_px = cv::norm(studio.camera().project(edge) - studio.camera().project(c));
    return s;
}

void print(const char* what, double off_axis, const Score& s) {
    std::printf("%-24s ball %5.1f deg off-axis, r %5.1f px: %5zu texels, median %.4f, p95 %.4f, sun %.3f deg\n", what,
                off_axis, s.ball_radius_px, s.texels, s.median, s.p95, s.sun_deg);
}

// One row of the table: the ball `off_axis_deg` from the fisheye's axis; fisheye, the
// like-for-like pinhole, and the fisheye frame unwrapped as a pinhole.
void compare(double off_axis_deg, double pretend_median_at_least, double pretend_p95_at_least) {
    const Studio fish(sunset(), fisheye());
    const Pose pose = pose_with_ball_at(fish, off_axis_deg);
    const Score f = score(fish, fish.camera(), pose);
    const double half = 0.5 * deg2rad(off_axis_deg);
    const Studio pin(sunset(), pinhole(stereographic_focal() / (std::cos(half) * std::cos(half))));
    const Score p = score(pin, pin.camera(), pose_with_ball_at(pin, 0));
    const Score wrong = score(fish, pinhole(stereographic_focal()), pose);
    print("stereographic 170 deg", off_axis_deg, f);
    print("pinhole, same ball px", 0, p);
    print("fisheye unwrapped as pinhole", off_axis_deg, wrong);
    ::testing::Test::RecordProperty("fisheye_median", std::to_string(f.median));
    ::testing::Test::RecordProperty("fisheye_p95", std::to_string(f.p95));
    ::testing::Test::RecordProperty("fisheye_sun_deg", std::to_string(f.sun_deg));
    ::testing::Test::RecordProperty("pinhole_median", std::to_string(p.median));
    ::testing::Test::RecordProperty("pinhole_p95", std::to_string(p.p95));
    // Tolerances as Unwrap.StudioFrameAgainstTheTruth (median 5%, p95 35%); the sun within
    // 1 deg (a texel of the 256-row map is 0.7 deg; the sun's image on this ~72 px ball is
    // under a pixel, so noise moves it more than in the 0.5 deg unwrap test); and within a small margin of the
    // pinhole's figures (the fisheye frame's ball is no worse sampled): median within 1.5
    // percentage points, p95 within 10.
    ASSERT_GT(f.texels, 1000u);
    EXPECT_LT(f.median, 0.05);
    EXPECT_LT(f.p95, 0.35);
    EXPECT_LT(f.sun_deg, 1.0);
    EXPECT_LT(p.sun_deg, 1.0);
    EXPECT_LT(f.median, p.median + 0.015);
    EXPECT_LT(f.p95, p.p95 + 0.10);
    // Ignoring the lens: the unwrap samples the wrong pixels (no texel at all counts as
    // failing: its figures stay at 1e9).
    EXPECT_GT(wrong.median, pretend_median_at_least);
    EXPECT_GT(wrong.p95, pretend_p95_at_least);
}

}  // namespace

// Pretend-pinhole thresholds: near the centre the two lenses differ by ~theta^2/4 in radius
// (a few pixels across the ball), so the median barely moves and only the p95 is required
// to be worse (measured 0.33 against 0.16); off-axis the pinhole model puts the ball
// hundreds of pixels from where it is (measured median 0.54 at 40 deg, no ball at 75 deg).
TEST(Fisheye, StereographicBallNearTheCentre) { compare(5, 0, 0.25); }
TEST(Fisheye, StereographicBallHalfWayOut) { compare(40, 0.3, 1.0); }
TEST(Fisheye, StereographicBallNearTheEdge) { compare(75, 0.3, 1.0); }

namespace {

// The realistic default world through the same lenses: the camera 60 deg in azimuth from the
// sun (the camera body off its reflection). The truth is what the ball's centre sees and the
// unwrap takes the world as distant, so the mirrored table's parallax, the post and the camera
// body cost the fisheye and the pinhole alike; vignetting darkens the fisheye's ball off-axis
// (x0.74 at 40 deg, x0.60 at 75 deg: the unwrap does not divide it out, nor would it without a
// flat-field calibration) and the pinhole's not at all (its ball is on-axis).
void compare_realistic(double off_axis_deg, double median_below, double p95_below) {
    const Studio fish(sunset(false), fisheye());
    const Pose pose = pose_with_ball_at(fish, off_axis_deg, 60);
    const Score f = score(fish, fish.camera(), pose);
    const double half = 0.5 * deg2rad(off_axis_deg);
    const Studio pin(sunset(false), pinhole(stereographic_focal() / (std::cos(half) * std::cos(half))));
    const Score p = score(pin, pin.camera(), pose_with_ball_at(pin, 0, 60));
    print("realistic stereographic", off_axis_deg, f);
    print("realistic pinhole", 0, p);
    ASSERT_GT(f.texels, 1000u);
    EXPECT_LT(f.median, median_below);
    EXPECT_LT(f.p95, p95_below);
    EXPECT_LT(f.sun_deg, 1.0);
    EXPECT_LT(p.sun_deg, 1.0);
}

}  // namespace

// Measured (median / p95, sun; fisheye | pinhole, same ball px): 5 deg 3.3% / 92%, 0.27 deg |
// 3.0% / 91%, 0.25 deg; 75 deg 39% / 80%, 0.22 deg | 3.0% / 99%, 0.23 deg. The p95 is the
// near world's (the mirrored table's parallax, the post, the camera body: 14-16% on the ideal
// studio); at 75 deg the median is the vignetting's x0.60, which the unwrap does not divide
// out. Tolerances: the sun within 1 deg as on the ideal studio; median 4.5% at 5 deg, 45% at
// 75 deg; p95 120%.
TEST(Fisheye, RealisticWorldBallNearTheCentre) { compare_realistic(5, 0.045, 1.2); }
TEST(Fisheye, RealisticWorldBallNearTheEdge) { compare_realistic(75, 0.45, 1.2); }
