// The sphere's centre and radius against the truth: tag corners and silhouette points
// generated from the true geometry through a distorted lens, with Gaussian noise.
#include "calibration/sphere.hpp"
#include "calibration/sphere_costs.hpp"
#include "core/error.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <cstdio>
#include <random>

using namespace pt;

namespace {

const CameraModel kCamera("LENSMODEL_OPENCV5", {610, 605, 322, 238, -0.2, 0.08, 0.0005, -0.0003, -0.01}, 640, 480);
const Vec3 kCenter(0.12, 0.01, 0.05);
const double kRadius = 0.03, kMarker = 0.10;

// Cameras on an arc around the rig, looking at the middle of tag and sphere.
std::vector<Pose> arc(int n, double sweep_deg, double distance = 0.45) {
    std::vector<Pose> poses;
    for (int i = 0; i < n; ++i) {
        const double az = deg2rad(-90 - 0.5 * sweep_deg + sweep_deg * (n > 1 ? double(i) / (n - 1) : 0.5));
        const double el = deg2rad(35 + std::min(15.0, 0.25 * sweep_deg) * std::sin(1.7 * i));
        const Vec3 eye = Vec3(0.06, 0, 0.02) + distance * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        poses.push_back(look_at(eye, Vec3(0.06, 0, 0.02), Vec3(0, 0, 1)));
    }
    return poses;
}

// The truth's observations: projected tag corners and points of the exact silhouette (the
// tangent cone, built here independently of the solver's code), each with noise.
// `inside_px` moves every silhouette point that far inside (f x angle), `arc_fraction` keeps
// them on that share of the outline (a stand-in for the rim where it shows no step).
SphereView observe(const Pose& T, double noise_px, uint64_t seed, int edges = 60, const Vec3& center = kCenter, double inside_px = 0,
                   double arc_fraction = 1) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n(0, noise_px);
    SphereView v;
    v.name = "view" + std::to_string(seed);
    v.tag_points_m = tag_corners_m(kMarker);
    // One draw per declarator, dy before dx: GCC's order of a call's arguments (unspecified; Clang's differs).
    for (const Vec3& p : v.tag_points_m) {
        const double dy = n(rng), dx = n(rng);
        v.tag_pixels.push_back(kCamera.project(T.to_camera(p)) + cv::Point2d(dx, dy));
    }
    const Vec3 S = T.to_camera(center);
    const Vec3 a = normalized(S);
    const Vec3 u = normalized(a.cross(Vec3(0, 1, 0))), w = a.cross(u);
    const double alpha = std::asin(kRadius / cv::norm(S)) - inside_px / kCamera.focal_length_px();
    for (int k = 0; k < edges; ++k) {
        const double phi = 2 * kPi * arc_fraction * (k + 0.3) / edges;
        const Vec3 ray = std::cos(alpha) * a + std::sin(alpha) * (std::cos(phi) * u + std::sin(phi) * w);
        const double dy = n(rng), dx = n(rng);
        v.edge_pixels.push_back(kCamera.project(ray) + cv::Point2d(dx, dy));
    }
    return v;
}

std::vector<SphereView> observe_all(const std::vector<Pose>& poses, double noise_px, uint64_t seed) {
    std::vector<SphereView> views;
    for (size_t i = 0; i < poses.size(); ++i) views.push_back(observe(poses[i], noise_px, seed * 1000 + i));
    return views;
}

}  // namespace

TEST(Sphere, CentreWithinHalfMillimetreFromEightViews) {
    const std::vector<SphereView> views = observe_all(arc(8, 100), 0.3, 1);
    const SphereCalibrationResult r = calibrate_sphere(kCamera, views);
    // The target: centre within 0.5 mm with 8 views at 0.3 px noise.
    EXPECT_LT(cv::norm(r.center_m - kCenter) * 1e3, 0.5) << r.center_m;
    EXPECT_LT(std::abs(r.radius_m - kRadius) * 1e3, 0.3);  // radius within 0.3 mm
    // Residuals are the noise: 0.3 px per coordinate (edge: along the normal), 20% slack.
    EXPECT_NEAR(r.edge_rms_px, 0.3, 0.06);
    // Tag corners: 4 per view fit 6 pose parameters, so their residual is well under the noise.
    EXPECT_LT(r.tag_rms_px, 0.3 * std::sqrt(2.0));
    // The reported 1-sigma is honest: the error is within 4 sigma per axis, and sigma is small.
    for (int k = 0; k < 3; ++k) {
        EXPECT_GT(r.center_sigma_mm[k], 0);
        EXPECT_LT(r.center_sigma_mm[k], 0.5);
        EXPECT_LT(std::abs(r.center_m[k] - kCenter[k]) * 1e3, 4 * r.center_sigma_mm[k] + 0.02) << k;
    }
    EXPECT_GT(r.radius_sigma_mm, 0);
}

TEST(Sphere, FirstGuessFromOneViewWithKnownRadiusAndFromConesWithout) {
    const std::vector<SphereView> views = observe_all(arc(4, 90), 0.3, 2);
    const SphereFirstGuess one = guess_sphere(kCamera, {views[0]}, kRadius);
    EXPECT_LT(cv::norm(one.center_m - kCenter), 0.005);  // within 5 mm: a start, not the answer
    const SphereFirstGuess cones = guess_sphere(kCamera, views, 0);
    EXPECT_LT(cv::norm(cones.center_m - kCenter), 0.005);
    EXPECT_NEAR(cones.radius_m, kRadius, 0.002);
}

TEST(Sphere, KnownRadiusIsKeptAndHeldOutViewsValidate) {
    const std::vector<SphereView> views = observe_all(arc(10, 120), 0.3, 3);
    SphereCalibrationOptions o;
    o.radius_m = kRadius;
    o.holdout = {2, 7};
    const SphereCalibrationResult r = calibrate_sphere(kCamera, views, o);
    EXPECT_EQ(r.radius_m, kRadius);
    EXPECT_LT(cv::norm(r.center_m - kCenter) * 1e3, 0.5);
    // The held-out silhouettes fit as well as the noise allows (0.3 px, plus pose error from 4 corners).
    EXPECT_GT(r.heldout_edge_rms_px, 0.2);
    EXPECT_LT(r.heldout_edge_rms_px, 0.6);
    // Per view: the held-out ones flagged; the fitted views' tag RMS (4 corners each) make up
    // the overall one exactly, and every view's is within the noise (0.3 px a coordinate).
    double sum = 0;
    for (size_t i = 0; i < views.size(); ++i) {
        EXPECT_EQ(r.view_heldout[i], i == 2 || i == 7) << i;
        EXPECT_LT(r.view_tag_rms_px[i], 1.0) << i;
        if (!r.view_heldout[i]) sum += r.view_tag_rms_px[i] * r.view_tag_rms_px[i];
    }
    EXPECT_NEAR(std::sqrt(sum / (views.size() - 2)), r.tag_rms_px, 1e-9);
    // A wrong sphere shows up on held-out views.
    SphereCalibrationOptions bad = o;
    bad.radius_m = kRadius * 1.1;
    EXPECT_GT(calibrate_sphere(kCamera, views, bad).heldout_edge_rms_px, 2 * r.heldout_edge_rms_px);
}

TEST(Sphere, RobustToOutlyingEdgePoints) {
    std::vector<SphereView> views = observe_all(arc(8, 100), 0.3, 4);
    for (int i = 0; i < 8; ++i) views[i].edge_pixels[(i * 7) % 60] += cv::Point2d(6, -5);  // edge finder mistakes
    const SphereCalibrationResult r = calibrate_sphere(kCamera, views);
    EXPECT_LT(cv::norm(r.center_m - kCenter) * 1e3, 0.6);  // Huber keeps the centre within 0.6 mm
}

TEST(Sphere, DerivativesMatchNumericDifferences) {
    const Pose T = arc(3, 60)[1];
    const SphereView v = observe(T, 0.0, 5);
    cv::Vec3d r;
    cv::Rodrigues(T.R, r);
    double pose[6] = {r[0] + 0.01, r[1] - 0.02, r[2], T.t[0] + 0.003, T.t[1], T.t[2] - 0.004};
    double center[3] = {kCenter[0] + 0.002, kCenter[1], kCenter[2] - 0.001};
    double radius = kRadius * 1.02;
    // Central differences, step 1e-7 in each parameter (radians, metres): truncation and
    // round-off both near 1e-6 of the derivative; 1e-4 relative (plus 1e-3 absolute) passes
    // a right Jacobian and fails a wrong one.
    auto check = [](ceres::CostFunction& f, std::vector<double*> blocks) {
        const auto& sizes = f.parameter_block_sizes();
        const int m = f.num_residuals();
        std::vector<std::vector<double>> J(blocks.size());
        std::vector<double*> Jp;
        for (size_t b = 0; b < blocks.size(); ++b) J[b].resize(m * sizes[b]), Jp.push_back(J[b].data());
        std::vector<double> r0(m), rp(m), rm(m);
        ASSERT_TRUE(f.Evaluate(blocks.data(), r0.data(), Jp.data()));
        for (size_t b = 0; b < blocks.size(); ++b)
            for (int c = 0; c < sizes[b]; ++c) {
                const double x = blocks[b][c], h = 1e-7;
                blocks[b][c] = x + h;
                f.Evaluate(blocks.data(), rp.data(), nullptr);
                blocks[b][c] = x - h;
                f.Evaluate(blocks.data(), rm.data(), nullptr);
                blocks[b][c] = x;
                for (int i = 0; i < m; ++i) {
                    const double num = (rp[i] - rm[i]) / (2 * h), ana = J[b][i * sizes[b] + c];
                    EXPECT_NEAR(ana, num, 1e-4 * std::abs(num) + 1e-3) << "block " << b << " col " << c << " row " << i;
                }
            }
    };
    for (int k = 0; k < 4; ++k) {
        std::unique_ptr<ceres::CostFunction> tag(sphere_costs::tag(kCamera, v.tag_points_m[k], v.tag_pixels[k]));
        check(*tag, {pose});
    }
    for (int k = 0; k < 60; k += 13) {
        std::unique_ptr<ceres::CostFunction> edge(sphere_costs::edge(kCamera, v.edge_pixels[k]));
        check(*edge, {pose, center, &radius});
    }
}

TEST(Sphere, DegenerateDataIsRefusedWithWhatToCapture) {
    auto message = [](const std::vector<SphereView>& views, const SphereCalibrationOptions& o = {}) {
        try {
            calibrate_sphere(kCamera, views, o);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    // Too few views.
    EXPECT_NE(message(observe_all(arc(2, 90), 0.3, 6)).find("capture at least 1 more"), std::string::npos);
    // Too little spread of directions.
    EXPECT_NE(message(observe_all(arc(5, 8), 0.3, 7)).find("degrees apart"), std::string::npos);
    // Sphere too small in the image: cameras 3 m away.
    EXPECT_NE(message(observe_all(arc(5, 90, 3.0), 0.3, 8)).find("move the camera closer"), std::string::npos);
    // Malformed input names the view.
    std::vector<SphereView> views = observe_all(arc(4, 90), 0.3, 9);
    views[1].edge_pixels.resize(3);
    EXPECT_NE(message(views).find("view9001"), std::string::npos);
}


// A ball resting on the tag's plane whose every view shows a stand-in for its rim 1 px inside
// it on 7 of its 12 arcs (as the mirrored table's far edge is where the ball mirrors the table
// down to its rim): the solved centre lies on the plane within resting_gap_m, so every view
// gets the stand-in term (SphereCalibrationOptions::resting_gap_m) and the solution moves
// out by half of it. Off (resting_gap_m = 0) no view has arcs dropped, so nothing covers the
// bias: measured, the radius 0.75 mm short against a 3 sigma of 0.35 mm; on, 0.50 mm against
// 1.11 mm.
TEST(Sphere, ABallRestingOnTheTagsPlaneTakesEveryViewsRimForAStandIn) {
    const Vec3 resting(0.12, 0.01, kRadius);
    std::vector<SphereView> views;
    const std::vector<Pose> poses = arc(8, 100);
    for (size_t i = 0; i < poses.size(); ++i) views.push_back(observe(poses[i], 0.1, 11000 + i, 60, resting, 1.0, 7.0 / 12));
    SphereCalibrationOptions off;
    off.resting_gap_m = 0;
    const SphereCalibrationResult r0 = calibrate_sphere(kCamera, views, off), r = calibrate_sphere(kCamera, views);
    EXPECT_FALSE(r0.resting);
    EXPECT_TRUE(r.resting);
    const double short0 = (kRadius - r0.radius_m) * 1e3, short1 = (kRadius - r.radius_m) * 1e3;
    std::printf("radius short by %.3f mm (3 sigma %.3f) off, %.3f mm (3 sigma %.3f) on\n", short0, 3 * r0.radius_sigma_mm, short1,
                3 * r.radius_sigma_mm);
    // Without the term the error is outside its 3 sigma (the fault); with it, inside, the centre
    // per axis too, and the half-shift brings the radius closer: by at least a quarter.
    EXPECT_GT(short0, 3 * r0.radius_sigma_mm);
    EXPECT_LT(std::abs(short1), 3 * r.radius_sigma_mm);
    EXPECT_LT(std::abs(short1), 0.75 * short0);
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(r.center_m[k] - resting[k]) * 1e3, 3 * r.center_sigma_mm[k]) << k;
    // A ball 2 cm above the plane (a post) is not resting: the same views solve as with it off.
    std::vector<SphereView> high;
    for (size_t i = 0; i < poses.size(); ++i) high.push_back(observe(poses[i], 0.1, 11000 + i, 60, kCenter, 1.0, 7.0 / 12));
    const SphereCalibrationResult h = calibrate_sphere(kCamera, high), h0 = calibrate_sphere(kCamera, high, off);
    EXPECT_FALSE(h.resting);
    EXPECT_EQ(h.radius_m, h0.radius_m);
    EXPECT_EQ(h.radius_sigma_mm, h0.radius_sigma_mm);
}
