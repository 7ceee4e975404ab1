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
