#include "core/envmap.hpp"
#include "core/error.hpp"
#include "fixtures.hpp"
#include "marker/marker.hpp"
#include "probe/probe.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <algorithm>

using namespace pt;

namespace {

// A 640x480 studio filming the rig from the default orbit, and a probe on it.
struct Scene {
    std::unique_ptr<Studio> studio;
    std::unique_ptr<Probe> probe;
    std::vector<Pose> poses;
    double exposure = 0;
    int64_t frame = 0;

    explicit Scene(const std::string& hdri = "interior", int count = 6, bool ideal = false) {
        StudioOptions o;
        o.hdri_path = fixtures::hdri(hdri);
        o.supersampling = 1;
        if (ideal) o.ideal();
        studio = std::make_unique<Studio>(o, CameraModel::pinhole_from_fov(640, 480, 60));
        ProbeOptions po;
        po.env_height = 32;
        po.response = o.response;
        po.threads = 0;
        probe = std::make_unique<Probe>(studio->camera(), o.rig, po);
        SequenceOptions s;
        s.frame_count = count;
        poses = orbit_poses(o.rig, s);
        exposure = studio->suggested_exposure();
    }
    cv::Mat film(const Pose& p, double exposure_scale = 1) const { return studio->render(p, exposure * exposure_scale, 5 + frame); }
    ProbeResult feed(const cv::Mat& frame_rgb, double exposure_scale = 1) {
        const double t = frame / 30.0;
        ++frame;
        return probe->process(frame_rgb, t, exposure * exposure_scale);
    }
    // Two good frames so that the probe has a map, a pose and a sphere.
    void warm_up() {
        for (int i = 0; i < 2; ++i) ASSERT_EQ(feed(film(poses[0])).state, ProbeState::Tracking);
    }
    // Pixels of the tag (its black square's corners) and of the sphere at pose p.
    std::vector<cv::Point2d> tag_px(const Pose& p) const {
        std::vector<cv::Point2d> q;
        for (const Vec3& c : marker_corners_m(studio->options().rig.marker_size_m)) q.push_back(studio->camera().project(p.to_camera(c)));
        return q;
    }
    cv::Point2d sphere_px(const Pose& p) const { return studio->camera().project(p.to_camera(studio->options().rig.sphere_center_m)); }
    double sphere_radius_px(const Pose& p) const {
        const double d = cv::norm(p.to_camera(studio->options().rig.sphere_center_m));
        return studio->camera().focal_length_px() * std::tan(std::asin(studio->options().rig.sphere_radius_m / d));
    }
};

cv::Rect box_of(const std::vector<cv::Point2d>& pts) {
    std::vector<cv::Point> p;
    for (const auto& q : pts) p.emplace_back(cv::Point(static_cast<int>(q.x), static_cast<int>(q.y)));
    return cv::boundingRect(p);
}

// Turns the camera about its own vertical axis by `deg` (the camera stays where it is).
Pose pan(const Pose& p, double deg) {
    const double a = deg2rad(deg);
    const Mat3 Ry(std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a));
    Pose out;
    out.R = Ry * p.R;
    out.t = Ry * p.t;
    return out;
}

// Checks that a failing frame left the map as it was and aged the probe by one frame.
void expect_failure(Scene& s, const cv::Mat& frame, ProbeState expected, double exposure_scale = 1) {
    const cv::Mat before = s.probe->environment();
    const int64_t good_index = s.probe->last_good().index;
    const ProbeResult r = s.feed(frame, exposure_scale);
    EXPECT_EQ(r.state, expected) << "got " << probe_state_name(r.state) << " (pattern " << r.pattern_match << ", edge "
                                 << r.edge_width_px << ", dark " << r.dark_fraction << ", bright " << r.bright_fraction << ")";
    EXPECT_FALSE(r.updated);
    EXPECT_EQ(cv::norm(s.probe->environment(), before, cv::NORM_INF), 0) << "the map changed";
    EXPECT_EQ(s.probe->last_good().index, good_index);
    EXPECT_EQ(r.age_frames, r.index - good_index);
    EXPECT_GT(r.age_s, 0);
    EXPECT_LT(r.confidence, s.probe->accumulator().mean_confidence());
}

void expect_recovers(Scene& s) {
    const ProbeResult r = s.feed(s.film(s.poses[0]));
    EXPECT_EQ(r.state, ProbeState::Tracking) << probe_state_name(r.state);
    EXPECT_TRUE(r.updated);
    EXPECT_EQ(r.age_frames, 0);
}

}  // namespace

TEST(Probe, TracksAnOrbitAndMatchesTheTruth) {
    Scene s("interior", 6);
    for (const Pose& p : s.poses) {
        const ProbeResult r = s.feed(s.film(p));
        ASSERT_EQ(r.state, ProbeState::Tracking) << probe_state_name(r.state);
        EXPECT_TRUE(r.updated);
        EXPECT_EQ(r.age_frames, 0);
        // Pose from four corners of a ~90 px tag: 1 deg and 5 mm; the refined sphere within 1.5 px.
        EXPECT_LT(rotation_error_deg(r.pose.R, p.R), 1.0);
        EXPECT_LT(cv::norm(r.pose.t - p.t), 0.005);
        EXPECT_LT(cv::norm(r.sphere_center_px - s.sphere_px(p)), 1.5);
        EXPECT_NEAR(r.sphere_radius_px, s.sphere_radius_px(p), 1.0);
        EXPECT_GT(r.timings.unwrap_ms, 0);
        EXPECT_GE(r.timings.total_ms, r.timings.unwrap_ms + r.timings.sphere_ms);
    }
    // Median relative error over confident unclipped texels, the unwrap test's measure: 12 %
    // (a ~28 px ball, and the tracked pose instead of the true one).
    const cv::Mat truth = s.studio->truth_environment(32), env = s.probe->environment(), conf = s.probe->confidence();
    std::vector<double> rel;
    for (int v = 0; v < 32; ++v)
        for (int u = 0; u < 64; ++u) {
            const double t = luminance(cv::Vec3d(truth.at<cv::Vec3f>(v, u)));
            if (conf.at<float>(v, u) < 0.5f || t * s.exposure * 0.8 > 0.9) continue;
            rel.push_back(std::abs(luminance(cv::Vec3d(env.at<cv::Vec3f>(v, u))) - t) / std::max(t, 1e-6));
        }
    ASSERT_GT(rel.size(), 300u);
    std::sort(rel.begin(), rel.end());
    std::printf("probe map vs truth: %zu texels, median %.4f\n", rel.size(), rel[rel.size() / 2]);
    EXPECT_LT(rel[rel.size() / 2], 0.12);
    const cv::Mat sphere_map = s.probe->view_sphere_map(64);
    EXPECT_GT(cv::mean(sphere_map)[0], 0);
}

TEST(Probe, MarkerLostWhenTheTagIsCoveredOrGone) {
    Scene s;
    s.warm_up();
    cv::Mat frame = s.film(s.poses[0]);
    cv::rectangle(frame, box_of(s.tag_px(s.poses[0])) + cv::Size(8, 8) - cv::Point(4, 4), cv::Scalar(110, 100, 90), cv::FILLED);
    expect_failure(s, frame, ProbeState::MarkerLost);
    // Looking away: neither tag nor sphere in the frame.
    expect_failure(s, s.film(pan(s.poses[0], 50)), ProbeState::MarkerLost);
    expect_recovers(s);
}

TEST(Probe, MarkerPartlyHidden) {
    Scene s;
    s.warm_up();
    cv::Mat frame = s.film(s.poses[0]);
    // Cover the tag's top-left quarter: the quad breaks, the rest of the pattern still shows.
    const cv::Rect tag = box_of(s.tag_px(s.poses[0]));
    cv::rectangle(frame, cv::Rect(tag.x - 4, tag.y - 4, tag.width / 2, tag.height / 2), cv::Scalar(200, 180, 160), cv::FILLED);
    expect_failure(s, frame, ProbeState::MarkerPartial);
    expect_recovers(s);
}

TEST(Probe, SpherePartlyAndWhollyOutOfFrame) {
    Scene s;
    s.warm_up();
    // Pan until the sphere's centre sits on the frame's edge, then past it by two radii,
    // with the tag still inside.
    const Pose p0 = s.poses[0];
    // pan(+) moves image points right: pan so that the sphere leaves on its side of the tag.
    const double dir = s.sphere_px(p0).x > s.tag_px(p0)[0].x ? 1 : -1;
    auto find = [&](double target_x) {
        for (double deg = 0; deg < 40; deg += 0.05) {
            const Pose p = pan(p0, dir * deg);
            const double x = s.sphere_px(p).x;
            if ((dir > 0 && x >= target_x) || (dir < 0 && x <= target_x)) return p;
        }
        ADD_FAILURE() << "no pan puts the sphere there";
        return p0;
    };
    const double r = s.sphere_radius_px(p0);
    const bool right = dir > 0;
    const Pose partly = find(right ? 639 : 0);
    const Pose gone = find(right ? 639 + 2 * r : -2 * r);
    for (const Pose& p : {partly, gone})
        for (const auto& c : s.tag_px(p)) ASSERT_TRUE(c.x > 5 && c.x < 634 && c.y > 5 && c.y < 474) << "tag left the frame";
    expect_failure(s, s.film(partly), ProbeState::SpherePartlyOutOfFrame);
    expect_failure(s, s.film(gone), ProbeState::SphereOutOfFrame);
    expect_recovers(s);
}

TEST(Probe, MostlyDarkOrClippedFramesStillCount) {
    // 5 stops under and over: most of the ball is black (resp. saturated), but what is in range
    // goes into the map (the rest as bounds), and the state says how much was which. A ball
    // with nothing in range is refused (ClippedFrame.NothingUsableLeavesTheMapUntouched).
    Scene s;
    s.warm_up();
    // 1/160 (7.3 stops under): the table mirrored in the ball's lower half is brighter than
    // the ideal studio's sky there, so 1/40 left only 0.49 of the ball black.
    const ProbeResult dark = s.feed(s.film(s.poses[0], 1.0 / 160), 1.0 / 160);
    EXPECT_EQ(dark.state, ProbeState::Tracking) << probe_state_name(dark.state);
    EXPECT_GT(dark.dark_fraction, 0.6);
    const ProbeResult bright = s.feed(s.film(s.poses[0], 40), 40);
    EXPECT_EQ(bright.state, ProbeState::Tracking) << probe_state_name(bright.state);
    EXPECT_GT(bright.bright_fraction, 0.6);
    expect_recovers(s);
}

TEST(Probe, MotionBlur) {
    Scene s;
    s.warm_up();
    cv::Mat blurred;
    cv::GaussianBlur(s.film(s.poses[0]), blurred, cv::Size(0, 0), 2.5);
    expect_failure(s, blurred, ProbeState::Blurred);
    // A horizontal smear (motion blur proper), 9 px.
    cv::Mat smear;
    cv::blur(s.film(s.poses[0]), smear, cv::Size(9, 1));
    expect_failure(s, smear, ProbeState::Blurred);
    expect_recovers(s);
}

TEST(Probe, SphereHiddenIsHeldBackAndRecovers) {
    Scene s;
    s.warm_up();
    cv::Mat frame = s.film(s.poses[0]);
    const cv::Point2d c = s.sphere_px(s.poses[0]);
    const int r = static_cast<int>(s.sphere_radius_px(s.poses[0]) * 1.3);
    cv::rectangle(frame, cv::Rect(static_cast<int>(c.x) - r, static_cast<int>(c.y) - r, 2 * r, 2 * r), cv::Scalar(90, 70, 60), cv::FILLED);
    // Held back for refresh_frames - 1 frames (then it would be taken for a change of scene).
    for (int i = 0; i + 1 < s.probe->options().accumulator.refresh_frames; ++i) expect_failure(s, frame, ProbeState::SphereHidden);
    expect_recovers(s);
}

TEST(Probe, BadFramesAreErrors) {
    Scene s;
    EXPECT_THROW(s.probe->process(cv::Mat(100, 100, CV_8UC3), 0, 0.01), Error);
    EXPECT_THROW(s.probe->process(cv::Mat(480, 640, CV_8UC1), 0, 0.01), Error);
    EXPECT_THROW(s.probe->process(cv::Mat(480, 640, CV_8UC3), 0, -1), Error);
    EXPECT_THROW(s.probe->view_sphere_map(64), Error);  // no map yet
    ProbeOptions bad;
    bad.max_edge_width_px = 0;
    EXPECT_THROW(Probe(s.studio->camera(), Rig(), bad), Error);
}

TEST(Probe, EdgeWidthMeasuresBlur) {
    // The tag's edge width against a Gaussian blur of known sigma (10-90 % of a Gaussian
    // edge = 2.56 sigma, on top of the ~1 px of the sharp, antialiased edge): within 25 %.
    Scene s;
    cv::Mat grey;
    cv::cvtColor(s.film(s.poses[0]), grey, cv::COLOR_RGB2GRAY);
    const auto q = s.tag_px(s.poses[0]);
    const std::array<cv::Point2d, 4> corners{q[0], q[1], q[2], q[3]};
    const double cell = cv::norm(q[1] - q[0]) / 8;
    const double sharp = tag_edge_width_px(grey, corners, cell);
    std::printf("edge width: sharp %.2f px", sharp);
    EXPECT_GT(sharp, 0.5);
    EXPECT_LT(sharp, 1.8);
    for (double sigma : {1.0, 2.0, 3.0}) {
        cv::Mat b;
        cv::GaussianBlur(grey, b, cv::Size(0, 0), sigma);
        const double w = tag_edge_width_px(b, corners, cell);
        const double expected = std::hypot(2.56 * sigma, sharp);
        std::printf(", sigma %.0f: %.2f (expected %.2f)", sigma, w, expected);
        EXPECT_NEAR(w, expected, 0.25 * expected);
    }
    std::printf("\n");
}

TEST(Probe, ALightSwitchedOffShowsOnTheThirdFrame) {
    // The whole scene dims to a quarter (env_scale 0.25) at the same exposure: two frames are
    // held back as "sphere hidden", the third refreshes the map, which then reads a quarter
    // of what it read (accumulator.hpp's figure, through the whole pipeline).
    Scene s;
    for (int i = 0; i < 3; ++i) ASSERT_EQ(s.feed(s.film(s.poses[0])).state, ProbeState::Tracking);
    const cv::Mat before = s.probe->environment(), conf = s.probe->confidence();
    StudioOptions dim = s.studio->options();
    dim.env_scale = 0.25;
    const Studio dark(dim, s.studio->camera());
    const int refresh = s.probe->options().accumulator.refresh_frames;
    for (int n = 1; n <= refresh; ++n) {
        const ProbeResult r = s.feed(dark.render(s.poses[0], s.exposure, 40 + n));
        if (n < refresh) {
            EXPECT_EQ(r.state, ProbeState::SphereHidden) << n << ": " << probe_state_name(r.state);
            EXPECT_FALSE(r.updated);
        } else {
            EXPECT_EQ(r.state, ProbeState::Tracking) << probe_state_name(r.state);
            EXPECT_TRUE(r.refreshed);
            EXPECT_EQ(r.age_frames, 0);
        }
    }
    // Texel by texel (confident, not clipped before), the map now reads a quarter of what it
    // read: median ratio within 10 % (8-bit codes of a 4x dimmer ball).
    const cv::Mat after = s.probe->environment();
    std::vector<double> ratio;
    for (int v = 0; v < before.rows; ++v)
        for (int u = 0; u < before.cols; ++u) {
            const double b = before.at<cv::Vec3f>(v, u)[1];
            if (conf.at<float>(v, u) < 0.5f || b <= 0 || b * s.exposure * 0.8 > 0.9) continue;
            ratio.push_back(after.at<cv::Vec3f>(v, u)[1] / b);
        }
    ASSERT_GT(ratio.size(), 200u);
    std::nth_element(ratio.begin(), ratio.begin() + ratio.size() / 2, ratio.end());
    EXPECT_NEAR(ratio[ratio.size() / 2], 0.25, 0.025);
}

TEST(Probe, TracksThroughADistortedLens) {
    // An OPENCV5 lens (barrel distortion): the tag, the sphere's silhouette and the unwrap all
    // go through the model. Sphere centre within 1.5 px of the truth's projection.
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.supersampling = 1;
    const CameraModel cam("LENSMODEL_OPENCV5", {520, 520, 319.5, 239.5, -0.15, 0.04, 0.0005, -0.0003, -0.005}, 640, 480);
    const Studio studio(o, cam);
    ProbeOptions po;
    po.env_height = 32;
    Probe probe(cam, o.rig, po);
    SequenceOptions seq;
    seq.frame_count = 3;
    int k = 0;
    for (const Pose& p : orbit_poses(o.rig, seq)) {
        const ProbeResult r = probe.process(studio.render(p, studio.suggested_exposure(), 7 + k), k / 30.0, studio.suggested_exposure());
        ++k;
        ASSERT_EQ(r.state, ProbeState::Tracking) << probe_state_name(r.state);
        EXPECT_LT(cv::norm(r.sphere_center_px - cam.project(p.to_camera(o.rig.sphere_center_m))), 1.5);
        EXPECT_LT(rotation_error_deg(r.pose.R, p.R), 1.0);
    }
    EXPECT_GT(probe.accumulator().mean_confidence(), 0.3);
}

// A rig whose sphere is 16 mm (half its radius) off where it really is, as the bench's
// stability map films it (1280x720, sunset): the rim searched where the rig puts the ball fits
// no circle of its size there, so the probe refuses the frame and says why instead of
// unwrapping about the wrong place (the map error was 0.35-0.38, silently). 2 mm off: the
// refinement moves the ball there and the frame is taken.
TEST(Probe, SphereFarFromTheRigIsMisplacedNotTaken) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    o.supersampling = 1;
    const Studio studio(o, CameraModel::pinhole_from_fov(1280, 720, 60));
    SequenceOptions q;
    q.frame_count = 2;
    q.orbit_sweep_deg = 1;
    const Pose pose = orbit_poses(o.rig, q)[0];
    const double exposure = studio.suggested_exposure();
    const cv::Mat frame = studio.render(pose, exposure, 7);
    for (const auto& [offset_mm, expected] : {std::pair{16.0, ProbeState::SphereMisplaced}, std::pair{2.0, ProbeState::Tracking}}) {
        Rig wrong = o.rig;
        wrong.sphere_center_m[1] += offset_mm / 1000;
        ProbeOptions po;
        po.env_height = 32;
        po.response = o.response;
        Probe probe(studio.camera(), wrong, po);
        const ProbeResult r = probe.process(frame, 0, exposure);
        EXPECT_EQ(r.state, expected) << offset_mm << " mm: " << probe_state_name(r.state);
        EXPECT_EQ(r.updated, expected == ProbeState::Tracking) << offset_mm;
    }
}
