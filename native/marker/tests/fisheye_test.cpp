// Marker tracking through a fisheye lens (mrcal's LENSMODEL_STEREOGRAPHIC, 170 deg across):
// libapriltag finds the tag in the distorted frame, the pose comes from its corners
// unprojected through the model (IPPE) and is refined through the model, against the
// studio's truth, with the tag from the image centre to near its edge.
#include "fixtures.hpp"
#include "marker/marker.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>

using namespace pt;

namespace {

constexpr int kW = 1280, kH = 960;

double stereographic_focal() { return 0.5 * kW / (2 * std::tan(deg2rad(170) / 4)); }  // r = 2 f tan(theta/2): 170 deg across

CameraModel fisheye() {
    const double f = stereographic_focal();
    return CameraModel("LENSMODEL_STEREOGRAPHIC", {f, f, (kW - 1) * 0.5, (kH - 1) * 0.5}, kW, kH);
}

// Looking down at the tag from 0.3 m (50 deg elevation), the camera turned about its own y
// axis so that the tag's centre lies off_axis_deg from the optical axis.
Pose view_with_tag_at(double off_axis_deg) {
    const Vec3 target(0, 0, 0);
    const double e = deg2rad(50), a = deg2rad(-100);
    const Vec3 eye = target + Vec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)) * 0.3;
    Pose p = look_at(eye, target, Vec3(0, 0, 1));
    const double r = deg2rad(off_axis_deg);
    const Mat3 Ry(std::cos(r), 0, std::sin(r), 0, 1, 0, -std::sin(r), 0, std::cos(r));
    p.R = Ry * p.R;
    p.t = Ry * p.t;
    return p;
}

struct Result {
    bool found = false;
    double rot_deg = 0, trans_mm = 0, rms_px = 0;
    int edge_points = 0;
};

Result track_at(const Studio& studio, double off_axis_deg, uint64_t seed) {
    const Pose truth = view_with_tag_at(off_axis_deg);
    MarkerTracker tracker(studio.camera(), studio.options().rig);
    const MarkerObservation obs = tracker.track(studio.render(truth, studio.suggested_exposure(), seed));
    Result r;
    r.found = obs.found;
    if (!obs.found) return r;
    r.rot_deg = rotation_error_deg(obs.pose_raw.R, truth.R);
    r.trans_mm = 1000 * cv::norm(obs.pose_raw.t - truth.t);
    r.rms_px = obs.reprojection_rms_px;
    r.edge_points = obs.edge_points;
    return r;
}

void print(double off_axis, const Result& r, const char* lens = "stereographic") {
    if (!r.found)
        std::printf("%-13s tag %4.0f deg off-axis: not found\n", lens, off_axis);
    else
        std::printf("%-13s tag %4.0f deg off-axis: rotation %.3f deg, translation %.3f mm, corner rms %.3f px, %d edge points\n", lens,
                    off_axis, r.rot_deg, r.trans_mm, r.rms_px, r.edge_points);
}

StudioOptions courtyard() {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    return o;
}

}  // namespace

TEST(FisheyeMarker, PoseThroughAStereographicLensFromCentreToHalfWay) {
    // Tag ~120 px wide at the centre (0.3 m, f = 349 px), growing off-axis (the lens is
    // conformal, scale f / cos^2(theta/2)). Tolerances as Marker.PoseIsAccurateForEveryLensModel
    // (rotation 0.3 deg, translation 0.8 mm), the pose refined on all four edges through the
    // lens model (measured up to 55 deg: 0.06-0.14 deg, 0.01-0.17 mm). Beside each, like for
    // like, a pinhole aimed at the tag with the focal length that gives it the same size in
    // pixels (f / cos^2(theta/2)), printed for comparison and held to the same tolerances.
    const Studio studio(courtyard(), fisheye());
    int k = 0;
    for (double off_axis : {0.0, 20.0, 40.0, 55.0}) {
        const Result r = track_at(studio, off_axis, 30 + k++);
        print(off_axis, r);
        const double c = std::cos(deg2rad(off_axis) / 2), f = stereographic_focal() / (c * c);
        const Studio pin(courtyard(), CameraModel("LENSMODEL_PINHOLE", {f, f, (kW - 1) * 0.5, (kH - 1) * 0.5}, kW, kH));
        const Result p = track_at(pin, 0, 30 + k);
        print(0, p, "pinhole");
        ASSERT_TRUE(p.found) << off_axis;
        EXPECT_LT(p.rot_deg, 0.3) << off_axis;
        EXPECT_LT(p.trans_mm, 0.8) << off_axis;
        ASSERT_TRUE(r.found) << off_axis;
        EXPECT_LT(r.rot_deg, 0.3) << off_axis;
        EXPECT_LT(r.trans_mm, 0.8) << off_axis;
        EXPECT_LT(r.rms_px, 0.5) << off_axis;
        EXPECT_EQ(r.edge_points, 40) << off_axis;
    }
}

TEST(FisheyeMarker, WhereTrackingDegradesNearTheEdge) {
    // Measured stability boundary. From ~60 deg off-axis libapriltag's straight-line fit to the
    // tag's curved edges leaves its corners 2-3 px out (the corners' pose alone: 0.23-0.39 deg,
    // 1.2-1.5 mm); the edge refinement through the lens model corrects that, its guard scaled
    // with the tag's size (a fixed 2 px guard rejected it here). Tolerances as above up to
    // 72 deg (measured 0.05-0.17 deg, 0.04-0.45 mm). At 74 deg the tag reaches the image's
    // edge: still found, its corner RMS (1.4 px) flagging the fit; from 76 deg libapriltag no
    // longer finds it, and the tracker says so (never a bad pose that looks good).
    const Studio studio(courtyard(), fisheye());
    int k = 0;
    for (double off_axis : {60.0, 65.0, 70.0, 72.0}) {
        const Result r = track_at(studio, off_axis, 40 + k++);
        print(off_axis, r);
        ASSERT_TRUE(r.found) << off_axis;
        EXPECT_LT(r.rot_deg, 0.3) << off_axis;
        EXPECT_LT(r.trans_mm, 0.8) << off_axis;
        EXPECT_EQ(r.edge_points, 40) << off_axis;
    }
    for (double off_axis : {74.0, 76.0, 80.0}) {
        const Result r = track_at(studio, off_axis, 40 + k++);
        print(off_axis, r);
        if (r.found) EXPECT_TRUE((r.rot_deg < 0.5 && r.trans_mm < 2.5) || r.rms_px > 1.0) << off_axis;
    }
}

TEST(FisheyeMarker, StraightLineCornersBiasedAsPredictedAndRefined) {
    // libapriltag fits the tag's edges as straight lines: through the fisheye its corners are
    // where the lines fitted to the curved edges meet, which straight_edge_corner_bias_px
    // predicts from the pose. The studio's fisheye environment camera (the tag ~40 deg off its
    // axis, 0.16 m from the ball) at 1 and 2 rays a pixel: each corner's distance from the truth
    // within 0.9 px of the prediction (measured 1.9-3.9 px off, predicted 0.7-4.0 px, 0.0-0.8 px
    // apart: the rest is libapriltag's own pixel-level error, larger at 1 ray a pixel). The
    // edge refinement takes the frame at both (at 1 ray a pixel the old guard, 2 px or 2.5 % of
    // the edge, refused the 4.0 px move one corner needs, and calibrate rig-camera fell back to
    // these corners: 2.3 mm off), its corners within 0.5 px of the truth. Through the pinhole
    // the prediction is 0.
    StudioOptions o;
    o.hdri_path = fixtures::hdri("interior");
    const Pose truth = fisheye_environment_camera_pose(o.rig);
    const std::array<Vec3, 4> X = marker_corners_m(o.rig.marker_size_m);
    for (int rays : {1, 2}) {
        o.supersampling = rays;
        const Studio studio(o, fisheye_environment_camera_model());
        MarkerTracker tracker(studio.camera(), o.rig);
        const MarkerObservation obs = tracker.track(studio.render(truth, studio.suggested_exposure(), 50 + rays));
        ASSERT_TRUE(obs.found) << rays;
        EXPECT_EQ(obs.edge_points, 40) << rays;
        const std::array<double, 4> predicted = straight_edge_corner_bias_px(studio.camera(), truth, o.rig.marker_size_m);
        for (int k = 0; k < 4; ++k) {
            const cv::Point2d t = studio.camera().project(truth.to_camera(X[k]));
            const double measured = cv::norm(obs.corners_px[k] - t);
            const double refined = cv::norm(studio.camera().project(obs.pose_raw.to_camera(X[k])) - t);
            std::printf("%d ray(s) a pixel, corner %d: libapriltag %.2f px off the truth, predicted %.2f px; refined %.2f px off\n", rays, k,
                        measured, predicted[k], refined);
            EXPECT_NEAR(measured, predicted[k], 0.9) << rays << " corner " << k;
            EXPECT_LT(refined, 0.5) << rays << " corner " << k;
        }
    }
    const CameraModel pinhole = CameraModel::pinhole_from_fov(1280, 960, 60);
    for (double b : straight_edge_corner_bias_px(pinhole, truth, o.rig.marker_size_m)) EXPECT_EQ(b, 0);
}
