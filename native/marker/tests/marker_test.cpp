// Marker tracking and pose against the studio's truth.
#include "core/error.hpp"
#include "fixtures.hpp"
#include "marker/marker.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <random>

using namespace pt;

namespace {

CameraModel lens(const std::string& name, int w = 640, int h = 480) {
    const double f = 0.8 * w, cx = (w - 1) / 2.0 + 3.5, cy = (h - 1) / 2.0 - 2.5;
    if (name == "OPENCV5") return CameraModel("LENSMODEL_OPENCV5", {f, f * 1.002, cx, cy, -0.12, 0.05, 0.0005, -0.0003, -0.01}, w, h);
    if (name == "OPENCV8")
        return CameraModel("LENSMODEL_OPENCV8", {f, f, cx, cy, 0.3, -0.08, 0.0004, 0.0002, 0.01, 0.55, -0.05, 0.02}, w, h);
    return CameraModel("LENSMODEL_PINHOLE", {f, f, cx, cy}, w, h);
}

StudioOptions studio_options() {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    return o;
}

// A camera on the table's front side looking at a point near the tag.
Pose view(double azimuth_deg, double elevation_deg, double distance_m, const Vec3& target = Vec3(0.03, 0, 0)) {
    const double a = deg2rad(azimuth_deg), e = deg2rad(elevation_deg);
    const Vec3 eye = target + Vec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)) * distance_m;
    return look_at(eye, target, Vec3(0, 0, 1));
}

double translation_error_mm(const Pose& a, const Pose& b) { return 1000 * cv::norm(a.t - b.t); }

// A tag seen almost face-on from far (~50 px wide) and `trials` sets of its corners, each
// coordinate with 0.3 px of Gaussian noise: the two planar solutions fit about equally.
struct FaceOnTag {
    CameraModel cam = lens("OPENCV5");
    double size = 0.1;
    Pose truth = view(-90, 78, 1.0, Vec3(0, 0, 0));
    std::vector<Corners> noisy_corners(uint32_t seed, int trials) const {
        std::mt19937 rng(seed);
        std::normal_distribution<double> noise(0, 0.3);
        const auto X = marker_corners_m(size);
        std::vector<Corners> out(trials);
        for (Corners& q : out)
            for (int i = 0; i < 4; ++i) {
                const double dy = noise(rng), dx = noise(rng);  // one draw per declarator, GCC's order of a call's arguments
                q[i] = cam.project(truth.to_camera(X[i])) + cv::Point2d(dx, dy);
            }
        return out;
    }
    // Those of `trials` noisy corner sets for which IPPE gives two solutions, each with the
    // pose solved alone (no previous pose).
    struct Trial {
        Corners corners;
        PoseSolution alone;
    };
    std::vector<Trial> ambiguous(uint32_t seed, int trials) const {
        std::vector<Trial> out;
        for (const Corners& q : noisy_corners(seed, trials)) {
            const PoseSolution s = solve_marker_pose(cam, q, size);
            if (std::isfinite(s.alternative_rms_px)) out.push_back({q, s});
        }
        return out;
    }
};

}  // namespace

TEST(Marker, CornerOrderIsTheMarkerFramesAndMatchesTheStudio) {
    // libapriltag's p[0..3] against the truth projection of marker_corners_m: at full
    // resolution corners land within 0.5 px of the truth (the studio's edges are
    // antialiased by 2x2 supersampling; noise 0.002), in the documented order (a wrong
    // order is off by the tag's width, ~100 px).
    const CameraModel cam = lens("PINHOLE");
    const Studio studio(studio_options(), cam);
    MarkerOptions mo;
    mo.decimation = 1;
    MarkerTracker tracker(cam, studio.options().rig, mo);
    for (double az : {-90.0, -30.0, 60.0, 180.0}) {  // the tag seen from four sides
        const Pose truth = view(az, 55, 0.45);
        const cv::Mat frame = studio.render(truth, studio.suggested_exposure(), 11);
        const MarkerObservation obs = tracker.track(frame);
        tracker.reset();
        ASSERT_TRUE(obs.found) << az;
        const auto X = marker_corners_m(studio.options().rig.marker_size_m);
        cv::Point2d mean(0, 0);
        for (int i = 0; i < 4; ++i) {
            const cv::Point2d q = cam.project(truth.to_camera(X[i]));
            EXPECT_LT(cv::norm(obs.corners_px[i] - q), 0.5) << "azimuth " << az << " corner " << i;
            mean += (obs.corners_px[i] - q) * 0.25;
        }
        // No half-pixel convention offset left (it would show as a common shift of ~0.5 px).
        EXPECT_LT(cv::norm(mean), 0.15) << az;
    }
}

TEST(Marker, PoseIsAccurateForEveryLensModel) {
    // Tolerances at 0.45-0.6 m, 640x480, f = 512 px (tag ~90-120 px wide), decimation 2,
    // pose refined on the edges: rotation 0.3 deg, translation 0.8 mm (measured: 0.02-0.13
    // deg, 0.04-0.38 mm). A wrong corner order or a distortion not removed gives degrees
    // and centimetres.
    for (const char* model : {"PINHOLE", "OPENCV5", "OPENCV8"}) {
        const CameraModel cam = lens(model);
        const Studio studio(studio_options(), cam);
        MarkerTracker tracker(cam, studio.options().rig);
        int k = 0;
        for (const Pose& truth : {view(-100, 50, 0.5), view(-140, 40, 0.6, Vec3(0.08, 0.03, 0))}) {
            const cv::Mat frame = studio.render(truth, studio.suggested_exposure(), 20 + k++);
            const MarkerObservation obs = tracker.track(frame);
            tracker.reset();
            ASSERT_TRUE(obs.found) << model << " pose " << k;
            EXPECT_LT(rotation_error_deg(obs.pose_raw.R, truth.R), 0.3) << model << " pose " << k;
            EXPECT_LT(translation_error_mm(obs.pose_raw, truth), 0.8) << model << " pose " << k;
            EXPECT_LT(obs.reprojection_rms_px, 0.5) << model << " pose " << k;
            EXPECT_EQ(obs.edge_points, 40) << model << " pose " << k;  // 4 edges x 10
            EXPECT_LT(obs.edge_rms_px, 0.2) << model << " pose " << k;
        }
    }
}

TEST(Marker, EdgeRefinementRemovesTheResponseBias) {
    // libapriltag's corners on sRGB codes sit inside the square (the tag looks farther):
    // from corners alone the depth is off by millimetres, from the linear edges by less
    // than 0.8 mm and less than half as much. With a linear camera and the response set to
    // match, the edges are as good: the response given is the one used.
    const CameraModel cam = lens("OPENCV5");
    for (const Response::Kind kind : {Response::Kind::Srgb, Response::Kind::Linear}) {
        StudioOptions so = studio_options();
        so.response.kind = kind;
        const Studio studio(so, cam);
        MarkerOptions corners_only, edges;
        corners_only.edge_refine = false;
        corners_only.response = edges.response = so.response;
        MarkerTracker a(cam, so.rig, corners_only), b(cam, so.rig, edges);
        double err_corners = 0, err_edges = 0;
        int k = 0;
        for (const Pose& truth : {view(-100, 40, 0.65), view(-70, 30, 0.7)}) {
            const cv::Mat frame = studio.render(truth, studio.suggested_exposure(), 70 + k++);
            const MarkerObservation oa = a.track(frame), ob = b.track(frame);
            a.reset();
            b.reset();
            ASSERT_TRUE(oa.found && ob.found);
            err_corners += translation_error_mm(oa.pose_raw, truth) / 2;
            err_edges += translation_error_mm(ob.pose_raw, truth) / 2;
        }
        EXPECT_LT(err_edges, 0.8) << static_cast<int>(kind) << " corners only: " << err_corners << " mm";
        if (kind == Response::Kind::Srgb) {
            EXPECT_GT(err_corners, 1.0);  // the bias is real
            EXPECT_LT(err_edges, 0.5 * err_corners);
        }
    }
}

TEST(Marker, EdgeRefinementHoldsTheDepthUnderLensBlur) {
    // A lens blurs (its PSF, demosaicing): here a Gaussian of sigma 0.7 px in linear light
    // (StudioOptions::lens_blur_px) on the ideal studio, the tag 0.4-0.5 m away (~150-200 px),
    // as on the Blender frames of issue 11. libapriltag's corners, found in sRGB codes, put the
    // tag ~0.75 % too far along the ray (the blur widens the code-space shift of each edge
    // toward the dark side); the edges found in linear light remove it, if each search starts
    // on its edge: in one pass the sub-pixel peak kept part of the corners' bias (+0.060 %
    // mean, measured), in three +0.012 % (sigma 0: +0.011 %, one pass +0.051 %).
    const CameraModel cam = lens("PINHOLE");
    StudioOptions so = studio_options();
    so.ideal();
    so.lens_blur_px = 0.7;
    const Studio studio(so, cam);
    MarkerOptions corners_only;
    corners_only.edge_refine = false;
    MarkerTracker a(cam, so.rig, corners_only), b(cam, so.rig);
    double mean_corners = 0, mean_edges = 0;
    int k = 0;
    const Pose views[] = {view(-100, 40, 0.45), view(-70, 30, 0.5), view(-120, 55, 0.4), view(-85, 50, 0.42)};
    for (const Pose& truth : views) {
        const cv::Mat frame = studio.render(truth, studio.suggested_exposure(), 70 + k++);
        const MarkerObservation oa = a.track(frame), ob = b.track(frame);
        a.reset();
        b.reset();
        ASSERT_TRUE(oa.found && ob.found);
        ASSERT_GT(ob.edge_points, 0);
        const double d = cv::norm(truth.t);
        const double depth_corners = 100 * (cv::norm(oa.pose_raw.t) - d) / d, depth_edges = 100 * (cv::norm(ob.pose_raw.t) - d) / d;
        mean_corners += depth_corners / 4;
        mean_edges += depth_edges / 4;
        // Each view: within 0.05 % (0.2 mm at 0.45 m; measured -0.00..+0.03 %).
        EXPECT_LT(std::fabs(depth_edges), 0.05) << k << " corners only " << depth_corners << " %";
        EXPECT_LT(rotation_error_deg(ob.pose_raw.R, truth.R), 0.1) << k;  // measured 0.02-0.08 deg
    }
    EXPECT_GT(mean_corners, 0.4);               // the bias is real (measured +0.75 %)
    EXPECT_LT(std::fabs(mean_edges), 0.025);    // measured +0.012 % (one pass: +0.060 %)
}

TEST(Marker, PreviousPoseResolvesThePlanarAmbiguity) {
    // A tag seen almost face-on from far (~50 px wide): the two planar solutions fit 0.3 px
    // noisy corners about equally, so the lower error alone sometimes keeps the mirrored
    // pose. With the previous pose (here the last frame's truth) the kept solution must be
    // the one nearer the truth every time.
    const FaceOnTag tag;
    int lower_error_wrong = 0, trials = 0;
    for (const FaceOnTag::Trial& t : tag.ambiguous(3, 60)) {
        const int trial = trials++;
        const Corners& q = t.corners;
        const PoseSolution& blind = t.alone;
        if (rotation_error_deg(blind.pose.R, tag.truth.R) > rotation_error_deg(blind.alternative.R, tag.truth.R)) ++lower_error_wrong;
        const PoseSolution guided = solve_marker_pose(tag.cam, q, tag.size, &tag.truth);
        EXPECT_TRUE(guided.chosen_by_previous);
        EXPECT_LT(rotation_error_deg(guided.pose.R, tag.truth.R), rotation_error_deg(guided.alternative.R, tag.truth.R)) << trial;
    }
    EXPECT_GT(trials, 40);
    EXPECT_GT(lower_error_wrong, 0) << "the case is not ambiguous: the test proves nothing";
}

TEST(Marker, APreviousPoseFromAnUnrelatedViewDoesNotDecide) {
    // Issue 11: a folder of unrelated views, each one's tag pose picked between the two planar
    // solutions by its nearness to the view before. Here the previous pose is another view's:
    // turned about the axis from the truth toward the mirrored solution, 10 deg past the
    // mirrored one (so that one is the nearer, and 10 deg away: not the same motion). The
    // second view's pose must be the one it gets alone (the same solution, exactly), in every
    // trial; and the old rule (the nearer solution) would have been wrong in most of them.
    const FaceOnTag tag;
    int trials = 0, nearer_was_wrong = 0, trial = 0;
    for (const FaceOnTag::Trial& t : tag.ambiguous(5, 60)) {
        ++trial;
        const PoseSolution& alone = t.alone;
        // The mirrored solution is the one farther from the truth.
        const bool alone_right = rotation_error_deg(alone.pose.R, tag.truth.R) < rotation_error_deg(alone.alternative.R, tag.truth.R);
        const Pose& mirrored = alone_right ? alone.alternative : alone.pose;
        Vec3 w;
        cv::Rodrigues(Mat3(tag.truth.R.t() * mirrored.R), w);
        const double angle = cv::norm(w);
        if (!(angle > 1e-6)) continue;
        Pose previous = tag.truth;
        Mat3 turn;
        cv::Rodrigues(Vec3(w * ((angle + deg2rad(10.0)) / angle)), turn);
        previous.R = tag.truth.R * turn;
        ++trials;
        if (alone_right) ++nearer_was_wrong;  // the nearer solution is the mirrored one
        const PoseSolution after = solve_marker_pose(tag.cam, t.corners, tag.size, &previous);
        EXPECT_FALSE(after.chosen_by_previous) << trial;
        EXPECT_EQ(rotation_error_deg(after.pose.R, alone.pose.R), 0.0) << trial;
        EXPECT_EQ(cv::norm(after.pose.t - alone.pose.t), 0.0) << trial;
    }
    EXPECT_GT(trials, 40);
    EXPECT_GT(nearer_was_wrong, trials / 2) << "the old rule would not have failed: the test proves nothing";
}

TEST(Marker, TrackingFollowsTheTagAndFallsBackToTheFullFrame) {
    const CameraModel cam = lens("OPENCV5");
    const Studio studio(studio_options(), cam);
    MarkerTracker tracker(cam, studio.options().rig);
    const double ex = studio.suggested_exposure();
    const cv::Rect full(0, 0, cam.width(), cam.height());

    const Pose p0 = view(-90, 50, 0.5);
    const MarkerObservation a = tracker.track(studio.render(p0, ex, 1));
    ASSERT_TRUE(a.found);
    EXPECT_FALSE(a.tracked);  // nothing to track yet: full frame
    EXPECT_EQ(a.search_region, full);

    // A small motion (a few degrees of orbit): found inside the crop.
    const Pose p1 = view(-84, 52, 0.49);
    const MarkerObservation b = tracker.track(studio.render(p1, ex, 2));
    ASSERT_TRUE(b.found);
    EXPECT_TRUE(b.tracked);
    EXPECT_FALSE(b.fell_back);
    EXPECT_LT(b.search_region.area(), full.area() / 2);
    EXPECT_LT(rotation_error_deg(b.pose_raw.R, p1.R), 0.3);  // as PoseIsAccurateForEveryLensModel
    EXPECT_LT(translation_error_mm(b.pose_raw, p1), 0.8);

    // A jump that puts the tag outside the crop: the crop misses, the full frame finds it.
    const Pose p2 = view(-90, 50, 0.5, Vec3(-0.12, 0.07, 0));
    const MarkerObservation c = tracker.track(studio.render(p2, ex, 3));
    ASSERT_TRUE(c.found);
    EXPECT_FALSE(c.tracked);
    EXPECT_TRUE(c.fell_back);
    EXPECT_LT(translation_error_mm(c.pose_raw, p2), 0.8);
    EXPECT_TRUE(c.filter_reset);  // a jump: the filter restarts at the measurement
    EXPECT_LT(translation_error_mm(c.pose, p2), 0.8);
}

TEST(Marker, ATagTheCropCutsIsSearchedInTheFullFrame) {
    // Issue 11: in a folder of unrelated views the next view's tag lay partly outside the last
    // one's crop; libapriltag still decoded it, its quad closed along the crop's border, and
    // those corners were 3 px RMS off the square. Here the tag moves 5 cm, past the crop's
    // left side: the crop's detection (corners 0.64 px RMS off, measured without the check) is
    // not taken; the full frame is searched, and its corners and pose are the ones a fresh
    // tracker reads.
    const CameraModel cam = lens("OPENCV5");
    const Studio studio(studio_options(), cam);
    const double ex = studio.suggested_exposure();
    MarkerTracker tracker(cam, studio.options().rig), alone(cam, studio.options().rig);
    ASSERT_TRUE(tracker.track(studio.render(view(-90, 50, 0.5), ex, 1)).found);
    const cv::Mat frame = studio.render(view(-90, 50, 0.5, Vec3(-0.02, 0, 0)), ex, 2);
    const MarkerObservation o = tracker.track(frame), a = alone.track(frame);
    ASSERT_TRUE(o.found && a.found);
    EXPECT_TRUE(o.fell_back);
    EXPECT_FALSE(o.tracked);
    EXPECT_LT(o.reprojection_rms_px, 0.3);  // measured 0.044 px (the cut crop's: 0.64 px)
    for (int i = 0; i < 4; ++i) EXPECT_EQ(cv::norm(o.corners_px[i] - a.corners_px[i]), 0.0) << i;
    EXPECT_LT(rotation_error_deg(o.pose_raw.R, a.pose_raw.R), 1e-9);
}

TEST(Marker, NoTagIsNotFoundNotAnError) {
    const CameraModel cam = lens("PINHOLE");
    const Studio studio(studio_options(), cam);
    MarkerTracker tracker(cam, studio.options().rig);
    // Looking at the sky, and a blank frame.
    const Pose sky = look_at(Vec3(0, -0.5, 0.3), Vec3(0, 0.5, 0.8), Vec3(0, 0, 1));
    MarkerObservation o = tracker.track(studio.render(sky, studio.suggested_exposure(), 4));
    EXPECT_FALSE(o.found);
    o = tracker.track(cv::Mat(cam.height(), cam.width(), CV_8UC1, cv::Scalar(128)));
    EXPECT_FALSE(o.found);
    // After a loss the tracker searches the full frame again and finds the tag.
    const Pose p = view(-90, 50, 0.5);
    o = tracker.track(studio.render(p, studio.suggested_exposure(), 5));
    EXPECT_TRUE(o.found);
    EXPECT_FALSE(o.fell_back);
    // Wrong input is an error naming what is wrong.
    EXPECT_THROW(tracker.track(cv::Mat(10, 10, CV_8UC1)), Error);
    EXPECT_THROW(tracker.track(cv::Mat(cam.height(), cam.width(), CV_32FC1)), Error);
    Rig bad = studio.options().rig;
    bad.marker_family = "tag99h9";
    EXPECT_THROW(MarkerTracker(cam, bad), Error);
    MarkerOptions mo;
    mo.decimation = 0;
    EXPECT_THROW(MarkerTracker(cam, studio.options().rig, mo), Error);
}

TEST(Marker, SmoothingLagIsWhatTheHeaderStates) {
    // Constant velocity along x: an exponential filter lags (1 - alpha) / alpha frames.
    for (double alpha : {0.3, 0.6, 1.0}) {
        PoseFilter f(alpha, 1.0, 30.0);
        const double v = 0.001;  // m per frame
        Pose out;
        for (int i = 0; i < 200; ++i) {
            Pose z;
            z.t = Vec3(v * i, 0, 0.5);
            z.R = Mat3(1, 0, 0, 0, std::cos(0.002 * i), -std::sin(0.002 * i), 0, std::sin(0.002 * i), std::cos(0.002 * i));
            out = f.update(z);
        }
        const double lag_frames = (v * 199 - out.t[0]) / v;
        EXPECT_NEAR(lag_frames, (1 - alpha) / alpha, 1e-3) << alpha;
        const double rot_lag = (0.002 * 199 - std::atan2(out.R(2, 1), out.R(2, 2))) / 0.002;
        EXPECT_NEAR(rot_lag, (1 - alpha) / alpha, 1e-3) << alpha;
    }
    // A jump resets to the measurement.
    PoseFilter f(0.5, 0.03, 8.0);
    Pose a, b;
    a.t = Vec3(0, 0, 0.5);
    b.t = Vec3(0.1, 0, 0.5);
    f.update(a);
    bool reset = false;
    const Pose out = f.update(b, &reset);
    EXPECT_TRUE(reset);
    EXPECT_LT(cv::norm(out.t - b.t), 1e-12);
}

