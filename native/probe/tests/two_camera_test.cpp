#include "core/envmap.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "fixtures.hpp"
#include "marker/marker.hpp"
#include "probe/two_camera.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <fstream>

using namespace pt;

namespace {

constexpr int kEnvHeight = 32;

// What a map says against the studio's truth: coverage (confident texels), the median relative
// radiance error over confident unclipped texels.
struct MapScore {
    double coverage = 0, median_error = 0;
};

MapScore score(const Probe& probe, const Studio& studio, double exposure) {
    MapScore s;
    const cv::Mat truth = studio.truth_environment(kEnvHeight), env = probe.environment(), conf = probe.confidence();
    std::vector<double> rel;
    int covered = 0;
    for (int v = 0; v < kEnvHeight; ++v)
        for (int u = 0; u < 2 * kEnvHeight; ++u) {
            covered += conf.at<float>(v, u) > 0;
            const double t = luminance(cv::Vec3d(truth.at<cv::Vec3f>(v, u)));
            if (conf.at<float>(v, u) < 0.5f || t * exposure * 0.8 > 0.9) continue;
            rel.push_back(std::abs(luminance(cv::Vec3d(env.at<cv::Vec3f>(v, u))) - t) / std::max(t, 1e-6));
        }
    s.coverage = static_cast<double>(covered) / (2 * kEnvHeight * kEnvHeight);
    if (!rel.empty()) {
        std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
        s.median_error = rel[rel.size() / 2];
    }
    return s;
}

double median(std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

// The realistic studio (sunset), the scene camera (640x480 pinhole) and the default
// environment camera (640x480 webcam at its true pose) filming the same world.
struct TwoCameras {
    StudioOptions options;
    std::unique_ptr<Studio> scene, env, close_up;
    Pose env_pose;
    double exposure = 0;
    ProbeOptions probe_options;

    TwoCameras() {
        options.hdri_path = fixtures::hdri("sunset");
        options.supersampling = 1;
        scene = std::make_unique<Studio>(options, CameraModel::pinhole_from_fov(640, 480, 60));
        env = std::make_unique<Studio>(options, default_environment_camera_model());
        // The scene camera in close-up on the tag: a 40 deg lens 20 cm from it.
        close_up = std::make_unique<Studio>(options, CameraModel::pinhole_from_fov(640, 480, 40));
        env_pose = default_environment_camera_pose(options.rig);
        exposure = scene->suggested_exposure();
        probe_options.env_height = kEnvHeight;
        probe_options.response = options.response;
        probe_options.threads = 0;
    }
    // The close-up camera looking at the tag from 20 cm, 45 deg up, the ball out of its view,
    // moving round the tag from azimuth -100 to -80 deg.
    Pose tag_only_pose(int i) const {
        const double az = deg2rad(-100 + 20.0 * i / 11), el = deg2rad(45);
        const Vec3 eye = 0.2 * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        return look_at(eye, Vec3(0, 0, 0), Vec3(0, 0, 1));
    }
};

}  // namespace

TEST(TwoCamera, OrderPutsTheEnvironmentFrameFirstOnTies) {
    const auto order = two_camera_order({0.0, 1 / 30.0, 2 / 30.0}, {0.0, 0.05});
    const std::vector<std::pair<int, int64_t>> expected = {{1, 0}, {0, 0}, {0, 1}, {1, 1}, {0, 2}};
    EXPECT_EQ(order, expected);
}

TEST(TwoCamera, RefusesAnEnvironmentCameraThatDoesNotSeeTheTag) {
    TwoCameras c;
    const Pose away = look_at(Vec3(0.12, 0.3, 0.05), Vec3(0.12, 0.6, 0.05), Vec3(0, 0, 1));  // looking away from the rig
    try {
        make_fixed_camera_probe(c.env->camera(), c.options.rig, away, c.probe_options);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::InvalidArgument);
        EXPECT_NE(std::string(e.what()).find("environment_camera"), std::string::npos) << e.what();
    }
}

// The ball out of the scene camera's view: the single-camera probe cannot update, the
// environment camera's map does, every scene frame is tracked and matched to the newest
// environment frame, and that map matches the single-camera map (scene camera on its orbit,
// ball in view) within the stated tolerances.
TEST(TwoCamera, BallOutOfTheSceneCamerasViewMapStillUpdates) {
    TwoCameras c;
    // The reference: the usual single-camera setup on the default orbit, the ball in view.
    Probe single(c.scene->camera(), c.options.rig, c.probe_options);
    SequenceOptions seq;
    seq.frame_count = 6;
    std::vector<double> single_ms;
    for (const Pose& p : orbit_poses(c.options.rig, seq)) {
        const ProbeResult r = single.process(c.scene->render(p, c.exposure, 11 + single_ms.size()), single_ms.size() / 30.0, c.exposure);
        ASSERT_EQ(r.state, ProbeState::Tracking) << probe_state_name(r.state);
        single_ms.push_back(r.timings.total_ms);
    }

    // Two cameras: 12 scene frames at 30 fps, 6 environment frames at 15 fps from 13 ms on.
    Probe env = make_fixed_camera_probe(c.env->camera(), c.options.rig, c.env_pose, c.probe_options);
    Probe scene_only(c.close_up->camera(), c.options.rig, c.probe_options);  // what one camera would do here
    SceneCamera scene_camera(c.close_up->camera(), c.options.rig, c.probe_options);
    std::vector<double> scene_t, env_t;
    for (int i = 0; i < 12; ++i) scene_t.push_back(i / 30.0);
    for (int j = 0; j < 6; ++j) env_t.push_back(0.013 + j / 15.0);
    int env_updates = 0, scene_tracked = 0;
    std::vector<double> env_ms, scene_ms;
    for (const auto& [which, k] : two_camera_order(scene_t, env_t)) {
        if (which == 1) {
            const ProbeResult r = env.process(c.env->render(c.env_pose, c.exposure, 500 + k), env_t[k], c.exposure);
            EXPECT_EQ(r.state, ProbeState::Tracking) << "environment frame " << k << ": " << probe_state_name(r.state);
            env_updates += r.updated;
            env_ms.push_back(r.timings.total_ms);
            continue;
        }
        const Pose truth = c.tag_only_pose(static_cast<int>(k));
        // The ball is wholly outside the scene camera's image.
        const Vec3 ball_c = truth.to_camera(c.options.rig.sphere_center_m);
        const cv::Point2d ball_px = c.close_up->camera().project(ball_c);
        const double ball_r_px = c.close_up->camera().focal_length_px() * c.options.rig.sphere_radius_m / ball_c[2];
        ASSERT_TRUE(ball_px.x + ball_r_px < 0 || ball_px.x - ball_r_px > 639 || ball_px.y + ball_r_px < 0 || ball_px.y - ball_r_px > 479)
            << ball_px;
        const cv::Mat frame = c.close_up->render(truth, c.exposure, 900 + k);
        const SceneFrame f = scene_camera.process(frame, scene_t[k], env, 0.1);
        scene_ms.push_back(f.track_ms);
        ASSERT_TRUE(f.pose_valid) << "scene frame " << k;
        ++scene_tracked;
        // The tracked pose (raw: for measuring) within 1 deg and 5 mm of the truth (a ~250 px tag).
        cv::Vec3d w;
        cv::Rodrigues(f.pose_raw.R * truth.R.t(), w);
        EXPECT_LT(rad2deg(cv::norm(w)), 1.0);
        EXPECT_LT(cv::norm(f.pose_raw.t - truth.t), 0.005);
        const SceneMatch& match = f.match;
        if (scene_t[k] < env_t[0]) {
            EXPECT_FALSE(match.has_map);
            EXPECT_TRUE(match.stale);
        } else {
            // The latest rule: the newest environment frame at or before the scene frame, under one
            // environment frame interval old.
            ASSERT_TRUE(match.has_map);
            const int64_t latest = static_cast<int64_t>(std::floor((scene_t[k] - 0.013) * 15 + 1e-9));
            EXPECT_EQ(match.environment_index, latest) << "scene frame " << k;
            EXPECT_GE(match.age_s, 0);
            EXPECT_LT(match.age_s, 1 / 15.0 + 1e-9);
            EXPECT_FALSE(match.stale);
        }
        EXPECT_EQ(scene_only.process(frame, scene_t[k], c.exposure).state, ProbeState::SphereOutOfFrame);
    }
    EXPECT_EQ(scene_tracked, 12);
    EXPECT_EQ(env_updates, 6);
    EXPECT_FALSE(scene_only.has_map());

    const MapScore one = score(single, *c.scene, c.exposure), two = score(env, *c.scene, c.exposure);
    std::printf("single camera: coverage %.1f %%, median error %.3f, %.1f ms/frame\n", 100 * one.coverage, one.median_error,
                median(single_ms));
    std::printf("two cameras:   coverage %.1f %%, median error %.3f, %.1f ms/env frame, %.1f ms/scene frame\n", 100 * two.coverage,
                two.median_error, median(env_ms), median(scene_ms));
    // The environment camera's map against the single-camera one, on the texels both hold with
    // confidence: median relative difference within 8 % (measured 3.6 %; each map 3-4 % from the
    // truth: 32-row maps, the realistic world, PNG-free in-memory frames).
    const cv::Mat a = single.environment(), b = env.environment(), ca = single.confidence(), cb = env.confidence();
    std::vector<double> diff;
    for (int v = 0; v < kEnvHeight; ++v)
        for (int u = 0; u < 2 * kEnvHeight; ++u) {
            if (ca.at<float>(v, u) < 0.5f || cb.at<float>(v, u) < 0.5f) continue;
            const double la = luminance(cv::Vec3d(a.at<cv::Vec3f>(v, u))), lb = luminance(cv::Vec3d(b.at<cv::Vec3f>(v, u)));
            if (la * c.exposure * 0.8 > 0.9) continue;  // clipped in the reference
            diff.push_back(std::abs(lb - la) / std::max(la, 1e-6));
        }
    ASSERT_GT(diff.size(), 400u);
    std::printf("two vs single: %zu common texels, median relative difference %.3f\n", diff.size(), median(diff));
    EXPECT_LT(median(diff), 0.08);
    // Coverage within 5 points of the single camera's (measured 93.5 against 95.0 %), the error
    // against the truth within 8 % (measured 3.7 %).
    EXPECT_GT(two.coverage, one.coverage - 0.05);
    EXPECT_LT(two.median_error, 0.08);

    // The sun's direction: at the scene's exposure both maps clip it (their brightest texels lie
    // 24-35 deg off), so each setup also films two frames 6 stops shorter, where it reads.
    const double short_exposure = c.exposure / 64;
    ProbeOptions short_options = c.probe_options;
    short_options.check_exposure = false;  // the ball is mostly near black at 6 stops under
    Probe single_short(c.scene->camera(), c.options.rig, short_options);
    Probe env_short = make_fixed_camera_probe(c.env->camera(), c.options.rig, c.env_pose, short_options);
    const Pose orbit0 = orbit_poses(c.options.rig, seq)[0];
    for (int i = 0; i < 2; ++i) {
        const ProbeResult a = single_short.process(c.scene->render(orbit0, short_exposure, 70 + i), i / 30.0, short_exposure);
        const ProbeResult b = env_short.process(c.env->render(c.env_pose, short_exposure, 80 + i), i / 15.0, short_exposure);
        std::printf("6 stops under, frame %d: single camera %s (dark %.2f, median code %d), two cameras %s (dark %.2f, median code %d)\n", i, probe_state_name(a.state),
                    a.dark_fraction, a.ball_median_code, probe_state_name(b.state), b.dark_fraction, b.ball_median_code);
    }
    ASSERT_TRUE(single_short.has_map() && env_short.has_map());
    const Vec3 sun = c.scene->dominant_light().direction;
    const double sun_one = rad2deg(angle_between(find_dominant_light(single_short.environment(), 12.0).direction, sun));
    const double sun_two = rad2deg(angle_between(find_dominant_light(env_short.environment(), 12.0).direction, sun));
    std::printf("sun direction 6 stops under: single camera %.2f deg, two cameras %.2f deg off the truth\n", sun_one, sun_two);
    // Within a texel of the 32-row map (5.6 deg).
    EXPECT_LT(sun_one, 5.6);
    EXPECT_LT(sun_two, 5.6);
}

namespace {

// Frames in memory as a finite source (a recording: each frame's time and, for the scene, its truth).
class MemorySource : public FrameSource {
public:
    explicit MemorySource(std::vector<Frame> frames) : frames_(std::move(frames)) {}
    bool read(Frame& out) override {
        if (next_ >= frames_.size()) return false;
        const Frame& f = frames_[next_++];
        out.image = f.image.clone();
        out.timestamp_s = f.timestamp_s, out.exposure_s = f.exposure_s, out.gain = f.gain, out.index = f.index;
        out.truth_T_cm = f.truth_T_cm;
        return true;
    }
    std::string describe() const override { return "memory"; }

private:
    std::vector<Frame> frames_;
    size_t next_ = 0;
};

// Both cameras' recordings: the environment camera's 6 frames at 15 fps from 13 ms, the scene
// camera's 12 frames at 30 fps in close-up on the tag (the ball out of its view).
struct TwoRecordings {
    std::vector<Frame> env, scene;
    explicit TwoRecordings(const TwoCameras& c) {
        for (int j = 0; j < 6; ++j) {
            Frame f;
            f.image = c.env->render(c.env_pose, c.exposure, 500 + j);
            f.timestamp_s = 0.013 + j / 15.0, f.exposure_s = c.exposure, f.index = j;
            env.push_back(f);
        }
        for (int i = 0; i < 12; ++i) {
            Frame f;
            f.truth_T_cm = c.tag_only_pose(i);
            f.image = c.close_up->render(*f.truth_T_cm, c.exposure, 900 + i);
            f.timestamp_s = i / 30.0, f.exposure_s = c.exposure, f.index = i;
            scene.push_back(f);
        }
    }
    std::vector<double> times(const std::vector<Frame>& frames) const {
        std::vector<double> t;
        for (const Frame& f : frames) t.push_back(f.timestamp_s);
        return t;
    }
};

LiveProbeOptions two_camera_live_options(const TwoCameras& c) {
    LiveProbeOptions live;
    live.fixed_camera_pose = c.env_pose;
    live.ggx_roughness = {0.5};
    live.irradiance_height = 8;
    return live;
}

// A scene snapshot against the latest rule: tracked within 1 deg and 5 mm of the truth (a
// ~250 px tag), matched to the newest environment frame at or before it, under one environment
// frame interval (1/15 s) old, or to none before the first (13 ms).
void expect_scene_matched(const LiveSnapshot& s) {
    ASSERT_TRUE(s.has_scene && s.newest_is_scene);
    const double t = s.scene_info.timestamp_s;
    ASSERT_TRUE(s.scene.pose_valid) << "scene frame " << s.scene_info.index;
    ASSERT_TRUE(s.scene_info.truth_T_cm.has_value());
    cv::Vec3d w;
    cv::Rodrigues(s.scene.pose_raw.R * s.scene_info.truth_T_cm->R.t(), w);
    EXPECT_LT(rad2deg(cv::norm(w)), 1.0);
    EXPECT_LT(cv::norm(s.scene.pose_raw.t - s.scene_info.truth_T_cm->t), 0.005);
    if (t < 0.013) {
        EXPECT_FALSE(s.scene.match.has_map);
        EXPECT_TRUE(s.scene.match.stale);
        return;
    }
    ASSERT_TRUE(s.scene.match.has_map) << "scene frame " << s.scene_info.index;
    EXPECT_EQ(s.scene.match.environment_index, static_cast<int64_t>(std::floor((t - 0.013) * 15 + 1e-9)))
        << "scene frame " << s.scene_info.index;
    EXPECT_GE(s.scene.match.age_s, 0);
    EXPECT_LT(s.scene.match.age_s, 1 / 15.0 + 1e-9);
    EXPECT_FALSE(s.scene.match.stale);
    // The map it carries is the matched frame's: that environment frame is the snapshot's newest.
    EXPECT_EQ(s.frame_info.index, s.scene.match.environment_index);
}

}  // namespace

// Both cameras as two sources of one live probe: the worker takes them in time order, so
// every scene snapshot is matched by the latest rule, and its map is the frame-by-frame
// environment probe's (the same frames through the same code: equal to 1e-6). Its scene.jsonl
// has every scene frame (what `probe --env-input` writes), whichever snapshots a reader saw.
TEST(TwoCamera, LiveProbeOverBothSourcesMatchesTheSceneFramesByTime) {
    TwoCameras c;
    const TwoRecordings rec(c);
    SceneStream scene{c.close_up->camera(), 0.1, std::make_unique<MemorySource>(rec.scene)};
    LiveProbeOptions options = two_camera_live_options(c);
    options.scene_jsonl = fixtures::scratch("two_camera_scene_jsonl") + "/scene.jsonl";
    LiveProbe live(std::make_unique<MemorySource>(rec.env), std::move(scene), c.env->camera(), c.options.rig, c.probe_options,
                   options, false);
    ASSERT_TRUE(live.two_cameras());
    ASSERT_FALSE(live.push_mode());
    std::shared_ptr<const LiveSnapshot> s;
    int64_t seen = 0, scene_snapshots = 0;
    while (live.state() == LiveState::Running || (live.latest() && live.latest()->sequence > seen)) {
        s = live.wait_newer(seen, 5.0);
        if (!s || s->sequence <= seen) continue;
        seen = s->sequence;
        if (s->newest_is_scene) {
            ++scene_snapshots;
            expect_scene_matched(*s);
        }
    }
    ASSERT_EQ(live.state(), LiveState::Finished) << live.error();
    s = live.latest();
    ASSERT_TRUE(s);
    EXPECT_EQ(s->counters.processed, 18);
    EXPECT_EQ(s->counters.received, 18);
    EXPECT_GT(scene_snapshots, 0);
    // The last frame in time is the scene's 12th (0.367 s after the environment's 6th at 0.346 s).
    ASSERT_TRUE(s->has_scene);
    EXPECT_EQ(s->scene_info.index, 11);
    expect_scene_matched(*s);
    EXPECT_EQ(s->scene.match.environment_index, 5);

    Probe env = make_fixed_camera_probe(c.env->camera(), c.options.rig, c.env_pose, c.probe_options);
    for (const Frame& f : rec.env) ASSERT_TRUE(env.process(f.image, f.timestamp_s, f.exposure_s).updated);
    ASSERT_TRUE(s->has_map);
    EXPECT_LE(cv::norm(s->environment, env.environment(), cv::NORM_INF), 1e-6);

    std::ifstream lines(options.scene_jsonl);
    std::string line;
    int64_t k = 0;
    for (; std::getline(lines, line); ++k) {
        const nlohmann::json j = nlohmann::json::parse(line);
        EXPECT_EQ(j["index"].get<int64_t>(), k);
        EXPECT_TRUE(j["pose_valid"].get<bool>()) << line;
        EXPECT_EQ(j["R_cm"].size(), 9u);
        const double t = j["timestamp_s"].get<double>();
        EXPECT_EQ(j["environment_index"].get<int64_t>(), t < 0.013 ? -1 : static_cast<int64_t>(std::floor((t - 0.013) * 15 + 1e-9))) << line;
        EXPECT_EQ(j["environment_age_s"].is_null(), t < 0.013) << line;
    }
    EXPECT_EQ(k, 12);
}

// Push mode: environment and scene frames pushed in time order, one at a time, each snapshot
// read before the next push, so every scene frame is checked; a snapshot after an environment
// frame keeps the newest scene frame.
TEST(TwoCamera, PushedFramesOfBothCamerasAreMatchedFrameByFrame) {
    TwoCameras c;
    const TwoRecordings rec(c);
    LiveProbe live(nullptr, SceneStream{c.close_up->camera(), 0.1, nullptr}, c.env->camera(), c.options.rig, c.probe_options,
                   two_camera_live_options(c), false);
    ASSERT_TRUE(live.push_mode());
    int64_t seen = 0, scenes = 0, last_scene = -1;
    for (const auto& [which, k] : two_camera_order(rec.times(rec.scene), rec.times(rec.env))) {
        const Frame& f = which == 1 ? rec.env[k] : rec.scene[k];
        if (which == 1)
            live.push(f.image.data, f.image.cols, f.image.rows, f.image.step, PushFormat::Rgb8, f.exposure_s, 1, f.timestamp_s);
        else
            live.push_scene(f.image.data, f.image.cols, f.image.rows, f.image.step, PushFormat::Rgb8, f.exposure_s, 1, f.timestamp_s);
        std::shared_ptr<const LiveSnapshot> s;
        for (int tries = 0; tries < 600 && !(s && s->sequence > seen); ++tries) s = live.wait_newer(seen, 1.0);
        ASSERT_TRUE(s && s->sequence == seen + 1) << live.error();
        seen = s->sequence;
        if (which == 0) {
            // The pushed frame's truth is not pushed: check the pose against the recording's.
            LiveSnapshot checked = *s;
            checked.scene_info.truth_T_cm = f.truth_T_cm;
            EXPECT_EQ(checked.scene_info.index, k);
            expect_scene_matched(checked);
            ++scenes, last_scene = k;
        } else {
            EXPECT_EQ(s->frame_info.index, k);
            EXPECT_TRUE(s->result.updated);
            EXPECT_EQ(s->has_scene, last_scene >= 0);
            EXPECT_FALSE(s->newest_is_scene);
            if (last_scene >= 0) EXPECT_EQ(s->scene_info.index, last_scene);
        }
    }
    EXPECT_EQ(scenes, 12);
    EXPECT_EQ(live.counters().dropped, 0);
    // A scene frame of the wrong size, and push_scene on a one-camera probe, are refused.
    const cv::Mat small(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
    EXPECT_THROW(live.push_scene(small.data, small.cols, small.rows, small.step, PushFormat::Rgb8, c.exposure, 1, 1.0), Error);
    LiveProbe one(c.env->camera(), c.options.rig, c.probe_options, two_camera_live_options(c));
    EXPECT_THROW(one.push_scene(small.data, small.cols, small.rows, small.step, PushFormat::Rgb8, c.exposure, 1, 1.0), Error);
    // A one-camera probe has no scene frames for a scene.jsonl: refused.
    LiveProbeOptions with_scene_jsonl = two_camera_live_options(c);
    with_scene_jsonl.scene_jsonl = fixtures::scratch("two_camera_one_camera") + "/scene.jsonl";
    EXPECT_THROW(LiveProbe(c.env->camera(), c.options.rig, c.probe_options, with_scene_jsonl), Error);
}

namespace {

// A hand over the ball: a skin-coloured ellipse (with a knuckle's shading) covering the ball's
// disc and 40 % around it in the scene camera's frame, the tag left clear.
cv::Mat cover_ball(const cv::Mat& frame, const CameraModel& camera, const Rig& rig, const Pose& T_cm, cv::Rect* cover_out) {
    const Vec3 ball_c = T_cm.to_camera(rig.sphere_center_m);
    const cv::Point2d centre = camera.project(ball_c);
    const double r = 1.4 * camera.focal_length_px() * rig.sphere_radius_m / ball_c[2];
    cv::Mat covered = frame.clone();
    const cv::Point c(cvRound(centre.x), cvRound(centre.y));
    cv::ellipse(covered, c, cv::Size(cvRound(r), cvRound(1.2 * r)), 20, 0, 360, cv::Scalar(205, 150, 120), cv::FILLED, cv::LINE_AA);
    cv::ellipse(covered, c + cv::Point(cvRound(0.3 * r), 0), cv::Size(cvRound(0.4 * r), cvRound(0.8 * r)), 20, 0, 360,
                cv::Scalar(170, 120, 95), cv::FILLED, cv::LINE_AA);
    *cover_out = cv::Rect(c.x - cvRound(1.2 * r), c.y - cvRound(1.2 * r), cvRound(2.4 * r), cvRound(2.4 * r));
    return covered;
}

}  // namespace

// The ball covered in the scene camera's view (a virtual object's user's hand over it) rather
// than out of view: the scene camera still tracks the tag on every frame, the environment
// camera's map updates on every one of its frames (one live probe over both sources) and
// matches the truth within the ball-out-of-view test's tolerances; the single camera on the
// same covered frames cannot measure the ball.
TEST(TwoCamera, BallCoveredInTheSceneCamerasViewMapStillUpdates) {
    TwoCameras c;
    SequenceOptions seq;
    seq.frame_count = 12;
    const std::vector<Pose> orbit = orbit_poses(c.options.rig, seq);
    const auto corners_m = marker_corners_m(c.options.rig.marker_size_m);
    std::vector<Frame> scene, env;
    std::vector<double> env_ms;
    Probe single(c.scene->camera(), c.options.rig, c.probe_options);
    int single_updates = 0;
    for (int i = 0; i < 12; ++i) {
        Frame f;
        f.truth_T_cm = orbit[i];
        cv::Rect cover;
        f.image = cover_ball(c.scene->render(orbit[i], c.exposure, 300 + i), c.scene->camera(), c.options.rig, orbit[i], &cover);
        bool tag_clear = true;  // the hand leaves the tag clear (at the orbit's end the ball stands in front of a corner)
        for (const Vec3& corner : corners_m) tag_clear &= !cover.contains(c.scene->camera().project(orbit[i].to_camera(corner)));
        if (!tag_clear) continue;
        f.timestamp_s = i / 30.0, f.exposure_s = c.exposure, f.index = i;
        const ProbeResult r = single.process(f.image, f.timestamp_s, c.exposure);
        single_updates += r.updated;
        if (i < 3) std::printf("single camera, covered frame %d: %s\n", i, probe_state_name(r.state));
        scene.push_back(f);
    }
    for (int j = 0; j < 6; ++j) {
        Frame f;
        f.image = c.env->render(c.env_pose, c.exposure, 700 + j);
        f.timestamp_s = 0.013 + j / 15.0, f.exposure_s = c.exposure, f.index = j;
        env.push_back(f);
    }
    ASSERT_GE(scene.size(), 8u);
    EXPECT_EQ(single_updates, 0) << "the single camera cannot measure the covered ball";
    const size_t scene_frames = scene.size();
    LiveProbe live(std::make_unique<MemorySource>(env), SceneStream{c.scene->camera(), 0.1, std::make_unique<MemorySource>(scene)},
                   c.env->camera(), c.options.rig, c.probe_options, two_camera_live_options(c), false);
    int64_t seen = 0, env_updates = 0, scene_tracked = 0;
    while (live.state() == LiveState::Running || (live.latest() && live.latest()->sequence > seen)) {
        const std::shared_ptr<const LiveSnapshot> s = live.wait_newer(seen, 5.0);
        if (!s || s->sequence <= seen) continue;
        // Every snapshot is counted once by what it was published for (skipped ones are not).
        seen = s->sequence;
        if (s->newest_is_scene) scene_tracked += s->scene.pose_valid;
        else env_updates += s->result.updated;
        if (s->newest_is_scene) expect_scene_matched(*s);
    }
    ASSERT_EQ(live.state(), LiveState::Finished) << live.error();
    const std::shared_ptr<const LiveSnapshot> last = live.latest();
    EXPECT_EQ(last->counters.processed, static_cast<int64_t>(scene_frames + 6));
    EXPECT_TRUE(last->has_scene);
    if (last->newest_is_scene) expect_scene_matched(*last);
    // The frame-by-frame fixed-camera probe on the same environment frames: what the live map must equal.
    Probe reference = make_fixed_camera_probe(c.env->camera(), c.options.rig, c.env_pose, c.probe_options);
    for (const Frame& f : env) EXPECT_TRUE(reference.process(f.image, f.timestamp_s, c.exposure).updated);
    EXPECT_LE(cv::norm(last->environment, reference.environment(), cv::NORM_INF), 1e-6);
    const MapScore two = score(reference, *c.scene, c.exposure);
    std::printf("ball covered: two cameras coverage %.1f %%, median error %.3f; snapshots seen: %lld scene tracked, %lld env updates; "
                "single camera took %d of %zu covered frames\n",
                100 * two.coverage, two.median_error, static_cast<long long>(scene_tracked), static_cast<long long>(env_updates),
                single_updates, scene_frames);
    // As the ball-out-of-view test: coverage above 88 % (measured 93.5 % there), error within 8 %.
    EXPECT_GT(two.coverage, 0.88);
    EXPECT_LT(two.median_error, 0.08);
}

// A fisheye environment camera (1280x960 stereographic, 170 deg, low beside the ball): the
// probe unwraps through its lens model. Its map against the truth, beside the webcam's and the
// single camera's on the same world (the ball-out-of-view test's figures), and the sun's
// direction from frames 6 stops under.
TEST(TwoCamera, FisheyeEnvironmentCameraMapAgainstTheTruth) {
    TwoCameras c;
    const Studio fish(c.options, fisheye_environment_camera_model());
    const Pose pose = fisheye_environment_camera_pose(c.options.rig);
    Probe env = make_fixed_camera_probe(fish.camera(), c.options.rig, pose, c.probe_options);
    std::vector<double> ms;
    for (int j = 0; j < 3; ++j) {
        const ProbeResult r = env.process(fish.render(pose, c.exposure, 600 + j), j / 15.0, c.exposure);
        ASSERT_EQ(r.state, ProbeState::Tracking) << "fisheye frame " << j << ": " << probe_state_name(r.state);
        EXPECT_TRUE(r.updated);
        ms.push_back(r.timings.total_ms);
        if (j == 0) std::printf("fisheye: ball radius %.0f px\n", r.sphere_radius_px);
    }
    const MapScore s = score(env, *c.scene, c.exposure);
    ProbeOptions short_options = c.probe_options;
    short_options.check_exposure = false;  // the ball is mostly near black at 6 stops under
    Probe env_short = make_fixed_camera_probe(fish.camera(), c.options.rig, pose, short_options);
    for (int i = 0; i < 2; ++i) env_short.process(fish.render(pose, c.exposure / 64, 80 + i), i / 15.0, c.exposure / 64);
    ASSERT_TRUE(env_short.has_map());
    const double sun = rad2deg(angle_between(find_dominant_light(env_short.environment(), 12.0).direction, c.scene->dominant_light().direction));
    std::printf("fisheye environment camera: coverage %.1f %%, median error %.3f, sun %.2f deg off, %.1f ms/frame\n", 100 * s.coverage,
                s.median_error, sun, median(ms));
    // Coverage above 88 % and the error within 8 % (the webcam's tolerances; measured: see the
    // README's two-cameras table), the sun within a texel of the 32-row map (5.6 deg).
    EXPECT_GT(s.coverage, 0.88);
    EXPECT_LT(s.median_error, 0.08);
    EXPECT_LT(sun, 5.6);
}
