// Recorded brackets (frames of different exposures, the tag tracked by the real tracker), frames
// whose ball is partly clipped, and the exposure loop on the studio's live source, against the
// studio's truth. Studio options that matter are set here explicitly (the studio's defaults may
// grow more realistic: these tests must hold either way).
#include "capture/capture.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"
#include "env_measures.hpp"
#include "fixtures.hpp"
#include "lighting/lights.hpp"
#include "probe/exposure_control.hpp"
#include "probe/probe.hpp"
#include "studio/studio.hpp"
#include "studio/studio_source.hpp"
#include "unwrap/unwrap.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cstdio>

using namespace pt;
using fixtures::sun_energy;

namespace {

StudioOptions sunset_options() {
    StudioOptions o;
    // The idealised studio: these tests are of the bracket logic. On the realistic default two
    // things differ, both open: from these views the camera stands between the sun and the ball,
    // so the photographer's reflection hides the sun (as it would in the world); and, shortest
    // exposure first, the probe's change check holds back the 4th frame (median change 0.16
    // against the map of the deferred short exposures), and a mostly clipped frame's bounds
    // reach 1.33x (p95) the well-exposed values instead of 1.10x.
    o.ideal();
    o.hdri_path = fixtures::hdri("sunset");
    o.supersampling = 1;
    return o;
}

ProbeOptions probe_options(const StudioOptions& o) {
    ProbeOptions po;
    po.env_height = 128;
    po.response = o.response;
    po.threads = 0;
    return po;
}

// A static camera opposite the sun (its reflection well inside the ball), aimed between the tag
// and the ball, and a 5-exposure bracket 4 stops apart whose shortest keeps the sun in range.
struct StaticBracket {
    Studio studio;
    Pose pose;
    std::vector<double> exposures;  // longest first
    DominantLight truth;
    double truth_energy = 0;

    StaticBracket() : studio(sunset_options(), CameraModel::pinhole_from_fov(1280, 720, 60)) {
        truth = studio.dominant_light();
        const Vec3 S = studio.options().rig.sphere_center_m;
        const Vec3 toward = normalized(Vec3(truth.direction[0], truth.direction[1], 0));
        pose = look_at(S + normalized(toward + Vec3(0, 0, 0.6)) * 0.5, 0.5 * S, Vec3(0, 0, 1));
        double peak = 0;
        cv::minMaxLoc(studio.truth_environment(512).reshape(1), nullptr, &peak);
        const double shortest = 0.8 / (peak * 0.8);  // the brightest texel at 0.8 of full scale
        for (int k = 4; k >= 0; --k) exposures.push_back(shortest * std::pow(16.0, k));
        truth_energy = sun_energy(studio.truth_environment(128), truth.direction);
    }
    // Runs the probe over the bracket in the order given (indices into `exposures`), then
    // flushes it, as `probetool probe` does at the end of a recording.
    cv::Mat run(const std::vector<int>& order, BracketMode mode, std::vector<ProbeResult>* results = nullptr, int* flushed = nullptr) {
        ProbeOptions po = probe_options(studio.options());
        po.bracket = mode;
        Probe probe(studio.camera(), studio.options().rig, po);
        for (size_t i = 0; i < order.size(); ++i) {
            const double t = exposures[order[i]];
            // Each exposure's frame the same whatever the order (its noise seeded by the exposure).
            const ProbeResult r = probe.process(studio.render(pose, t, 31 + order[i]), i / 30.0, t);
            if (results) results->push_back(r);
        }
        const int f = probe.flush();
        if (flushed) *flushed = f;
        return probe.environment();
    }
};

}  // namespace

TEST(RecordedBracket, KeepsTheSunInEitherOrder) {
    // 1280x720, sunset, a static 5-exposure bracket 4 stops apart (x65536 .. x1 of the exposure
    // whose brightest texel reads 0.8), the tag tracked by the real tracker: it reads only in
    // the longer exposures; the others take the pose of the bracket's tracked member, held
    // forward (longest first) or kept until it comes (shortest first). Targets (issue 11): sun
    // energy within 15 % of the HDRI's (sun_energy: 3 deg cone minus its ring) and the map's
    // brightest compact spot within 1 deg of the HDRI's sun. Without the bracket (off), the
    // short frames are lost and the sun with them (measured 0.13). Measured with the bracket:
    // 1.08..1.09 of the truth in all three orders, the sun 0.36..0.38 deg off; one noise-free
    // frame of the shortest exposure at the true pose measures 1.085 itself (the studio's frame
    // against the 128-row truth at this pose), so the merge adds no error of its own.
    StaticBracket b;
    struct Case {
        const char* name;
        std::vector<int> order;
    };
    for (const Case& c : {Case{"longest first", {0, 1, 2, 3, 4}}, Case{"shortest first", {4, 3, 2, 1, 0}},
                          Case{"middle first", {2, 3, 4, 1, 0}}}) {
        std::vector<ProbeResult> results;
        int flushed = 0;
        const cv::Mat env = b.run(c.order, BracketMode::Auto, &results, &flushed);
        int tracked = 0, carried = flushed;
        for (const ProbeResult& r : results) {
            cv::Mat rvec;
            cv::Rodrigues(cv::Mat(r.pose.R * b.pose.R.t()), rvec);
            std::printf("  frame %lld: %s%s%s, merged %d, change median %.3f energy %.3f; pose %.3f deg, sphere (%.2f, %.2f) r %.2f\n",
                        static_cast<long long>(r.index), probe_state_name(r.state), r.pose_held ? " (held)" : "", r.deferred ? " (deferred)" : "",
                        r.deferred_merged, r.change.median_change, r.change.energy_change, rad2deg(cv::norm(rvec)), r.sphere_center_px.x,
                        r.sphere_center_px.y, r.sphere_radius_px);
            EXPECT_EQ(r.state, r.deferred ? ProbeState::MarkerLost : ProbeState::Tracking) << c.name << " frame " << r.index;
            tracked += r.state == ProbeState::Tracking && !r.pose_held;
            carried += r.pose_held + r.deferred_merged;
        }
        EXPECT_GE(tracked, 1) << c.name;
        EXPECT_EQ(tracked + carried, 5) << c.name << ": every frame goes into the map";
        const double ratio = sun_energy(env, b.truth.direction) / b.truth_energy;
        const double off = rad2deg(angle_between(find_dominant_light(env).direction, b.truth.direction));
        std::printf("recorded bracket, %s: %d tracked, %d carried; sun energy / truth %.3f, sun %.2f deg off\n", c.name, tracked,
                    carried, ratio, off);
        EXPECT_NEAR(ratio, 1.0, 0.15) << c.name;
        EXPECT_LT(off, 1.0) << c.name;
    }
    const double off_ratio = sun_energy(b.run({0, 1, 2, 3, 4}, BracketMode::Off), b.truth.direction) / b.truth_energy;
    std::printf("recorded bracket, bracket off: sun energy / truth %.3f\n", off_ratio);
    EXPECT_LT(off_ratio, 0.5);
}

TEST(RecordedBracket, PosesFromTheTagForMergeDirections) {
    // bracket_poses_from_tag (merge --directions without poses): the frames whose tag does not
    // read take the tracked one's pose. Against the truth: within 0.5 deg and 3 mm of the
    // camera's true pose (the tracker's own error at this distance; measured below).
    StaticBracket b;
    std::vector<cv::Mat> frames;
    for (size_t i = 0; i < b.exposures.size(); ++i) frames.push_back(b.studio.render(b.pose, b.exposures[i], 51 + i));
    std::vector<bool> tracked;
    const std::vector<Pose> poses = bracket_poses_from_tag(frames, b.studio.camera(), b.studio.options().rig, b.studio.options().response,
                                                           "bracket", &tracked);
    ASSERT_EQ(poses.size(), frames.size());
    const int read = static_cast<int>(std::count(tracked.begin(), tracked.end(), true));
    EXPECT_GE(read, 1);
    EXPECT_LT(read, 5);  // the short exposures do not read: this tests the carrying
    for (size_t i = 0; i < poses.size(); ++i) {
        cv::Mat rvec;
        cv::Rodrigues(cv::Mat(poses[i].R * b.pose.R.t()), rvec);
        const double deg = rad2deg(cv::norm(rvec)), mm = 1000 * cv::norm(poses[i].camera_center_m() - b.pose.camera_center_m());
        std::printf("frame %zu (%s): %.3f deg, %.2f mm from the truth\n", i, tracked[i] ? "tag read" : "carried", deg, mm);
        EXPECT_LT(deg, 0.5) << "frame " << i;
        EXPECT_LT(mm, 3.0) << "frame " << i;
    }
    std::vector<cv::Mat> dark(2, cv::Mat(frames[0].size(), CV_8UC3, cv::Scalar::all(0)));
    try {
        bracket_poses_from_tag(dark, b.studio.camera(), b.studio.options().rig, b.studio.options().response, "dark/frames.json");
        ADD_FAILURE() << "no tag in black frames: expected NotFound";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::NotFound);
        EXPECT_NE(std::string(e.what()).find("dark/frames.json"), std::string::npos) << e.what();
    }
}

namespace {

// The exposure at which a frame's median grey code is `code` (a camera's auto exposure at
// mid-grey), found by three linearised steps from the studio's suggestion.
double auto_exposure_at(const Studio& studio, const Pose& pose, int code) {
    double t = studio.suggested_exposure();
    for (int k = 0; k < 4; ++k) {
        cv::Mat grey;
        cv::cvtColor(studio.render(pose, t, 3 + k), grey, cv::COLOR_RGB2GRAY);
        std::vector<uint8_t> v(grey.begin<uint8_t>(), grey.end<uint8_t>());
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        const int m = std::clamp<int>(v[v.size() / 2], 2, 253);
        const Response& r = studio.options().response;
        t *= r.to_linear(code / 255.0) / r.to_linear(m / 255.0);
    }
    return t;
}

// A 640x480 studio of an HDRI and the default orbit's first pose.
struct OneView {
    Studio studio;
    Pose pose;
    explicit OneView(const std::string& hdri) : studio(with_hdri(hdri), CameraModel::pinhole_from_fov(640, 480, 60)) {
        SequenceOptions s;
        s.frame_count = 1;
        pose = orbit_poses(studio.options().rig, s)[0];
    }
    static StudioOptions with_hdri(const std::string& hdri) {
        StudioOptions o = sunset_options();
        o.hdri_path = fixtures::hdri(hdri);
        return o;
    }
};

}  // namespace

TEST(ClippedFrame, MostlyClippedBallFillsTheMap) {
    // One 640x480 frame of the courtyard (the brightest sky against its table among the HDRIs)
    // over-exposed until most of the ball clips: from the exposure that puts the frame's median at
    // code 120 (a camera's auto exposure; in the studio it clips 14 % of this ball), longer by
    // half stops until two thirds of the ball clip (the case: a frame at auto exposure
    // with a third of the ball good). It must go into the map as what it measured, against the
    // same frame well exposed (at code 120, noise-free, through the same unwrap: the unwrap's own
    // error is not this test's): measured texels within 12 % (median relative difference,
    // measured 8 %: the texels this frame still measures are the darkest, at low codes in the
    // reference, whose quantisation dominates), clipped texels as lower bounds (at most 10 %
    // above in 95 % of them, measured 5.8 %: the same quantisation), the map's coverage the
    // same (clipped texels count, as bounds). With the old rule (refuse above 60 % saturated)
    // the map stays empty.
    const OneView view("courtyard");
    const Studio& studio = view.studio;
    const StudioOptions& o = studio.options();
    const Pose& pose = view.pose;
    const double t_mid = auto_exposure_at(studio, pose, 120);
    StudioOptions quiet_options = o;  // the reference without noise: its own noise is not this test's
    quiet_options.noise_sigma = quiet_options.shot_noise = 0;
    const Studio quiet(quiet_options, studio.camera());
    Probe well(studio.camera(), o.rig, probe_options(o));
    const ProbeResult w = well.process(quiet.render(pose, t_mid, 7), 0, t_mid);
    ASSERT_EQ(w.state, ProbeState::Tracking);
    double t = t_mid;
    ProbeResult r;
    cv::Mat frame;
    std::unique_ptr<Probe> probe;
    for (int k = 0; k <= 12; ++k, t *= std::sqrt(2.0)) {
        frame = studio.render(pose, t, 8);
        probe = std::make_unique<Probe>(studio.camera(), o.rig, probe_options(o));
        r = probe->process(frame, 0, t);
        if (r.bright_fraction >= 2.0 / 3) break;
    }
    std::printf("exposure %.4g s = %.0fx the frame's mid-grey %.4g s (which clips %.3f): state %s, clipped %.3f, dark %.3f of the ball\n", t,
                t / t_mid, t_mid, w.bright_fraction, probe_state_name(r.state), r.bright_fraction, r.dark_fraction);
    ASSERT_EQ(r.state, ProbeState::Tracking);
    ASSERT_GE(r.bright_fraction, 2.0 / 3) << "the case must clip most of the ball";
    const cv::Mat env = probe->environment(), conf = probe->confidence(), clipped = probe->accumulator().clipped();
    const cv::Mat ref = well.environment(), ref_clipped = well.accumulator().clipped();
    std::vector<double> rel, over;
    int seen = 0;
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) {
            if (conf.at<float>(v, u) <= 0) continue;
            ++seen;
            if (ref_clipped.at<uint8_t>(v, u)) continue;  // the reference itself is a bound there
            const double e = luminance(cv::Vec3d(env.at<cv::Vec3f>(v, u))), g = luminance(cv::Vec3d(ref.at<cv::Vec3f>(v, u)));
            if (g <= 0) continue;
            if (clipped.at<uint8_t>(v, u)) over.push_back(e / g);
            else rel.push_back(std::fabs(e - g) / g);
        }
    ASSERT_GT(rel.size(), 200u);
    ASSERT_GT(over.size(), 200u);
    std::sort(rel.begin(), rel.end());
    std::sort(over.begin(), over.end());
    const double median = rel[rel.size() / 2], p95_over = over[over.size() * 95 / 100];
    std::printf("texels seen %d (%.1f %% of the map): measured %zu, median relative difference %.4f; clipped %zu, p95 of bound/value %.3f; "
                "mean confidence %.4f (well exposed: %.4f)\n",
                seen, 100.0 * seen / env.total(), rel.size(), median, over.size(), p95_over, probe->accumulator().mean_confidence(),
                well.accumulator().mean_confidence());
    EXPECT_LT(median, 0.12);
    EXPECT_LT(p95_over, 1.10);
    EXPECT_GT(probe->accumulator().mean_confidence(), 0.95 * well.accumulator().mean_confidence());

    ProbeOptions strict = probe_options(o);
    strict.max_bright_fraction = 0.6;  // the old rule
    strict.max_dark_fraction = 0.6;
    Probe old(studio.camera(), o.rig, strict);
    const ProbeResult before = old.process(frame, 0, t);
    EXPECT_TRUE(before.state == ProbeState::TooBright || r.bright_fraction <= 0.6) << probe_state_name(before.state);
    std::printf("with the old rule (refuse above 60 %% saturated): %s, map %s\n", probe_state_name(before.state), old.has_map() ? "filled" : "empty");
}

TEST(ClippedFrame, NothingUsableLeavesTheMapUntouched) {
    // A frame whose ball is all black (or all white) has nothing to give: refused, the map as it was.
    const OneView view("interior");
    const Studio& studio = view.studio;
    const StudioOptions& o = studio.options();
    const Pose& pose = view.pose;
    const double t = studio.suggested_exposure();
    Probe probe(studio.camera(), o.rig, probe_options(o));
    ASSERT_EQ(probe.process(studio.render(pose, t, 1), 0, t).state, ProbeState::Tracking);
    const cv::Mat before = probe.environment();
    cv::Mat frame = studio.render(pose, t, 2);
    const ProbeResult good = probe.process(frame, 0.033, t);
    ASSERT_EQ(good.state, ProbeState::Tracking);
    // The ball painted black, then white, the tag left as it is (so the frame is otherwise fine).
    for (const auto& [value, expected] : {std::pair{0, ProbeState::TooDark}, std::pair{255, ProbeState::TooBright}}) {
        cv::Mat painted = frame.clone();
        cv::circle(painted, cv::Point(cvRound(good.sphere_center_px.x), cvRound(good.sphere_center_px.y)),
                   cvRound(good.sphere_radius_px + 3), cv::Scalar::all(value), cv::FILLED);
        const cv::Mat map = probe.environment();
        const ProbeResult r = probe.process(painted, 0.066, t);
        EXPECT_EQ(r.state, expected) << probe_state_name(r.state);
        EXPECT_FALSE(r.updated);
        EXPECT_EQ(cv::norm(probe.environment(), map, cv::NORM_INF), 0) << "the map changed";
    }
    (void)before;
}

namespace {

// The studio's live source (unthreaded, the camera static unless `sweep_deg`), the probe with
// its exposure loop, the source's exposure set from each result as a camera's would be.
struct LiveLoop {
    std::shared_ptr<Studio> studio;
    std::unique_ptr<FrameSource> source;
    std::unique_ptr<Probe> probe;
    std::vector<ProbeResult> results;
    std::vector<double> exposures;
    std::vector<Pose> truths;

    LiveLoop(const std::string& hdri, double start_scale, int frames, int width = 640, double start_deg = -110) {
        StudioOptions o = sunset_options();
        o.hdri_path = fixtures::hdri(hdri);
        studio = std::make_shared<Studio>(o, CameraModel::pinhole_from_fov(width, width * 9 / 16, 60));
        StudioSourceOptions so;
        so.orbit.frame_count = frames;
        so.orbit.orbit_sweep_deg = 0;  // a static camera
        so.orbit.orbit_start_deg = start_deg;
        so.orbit.exposures_s = {studio->suggested_exposure() * start_scale};
        source = open_studio(studio, so);
        ProbeOptions po = probe_options(o);
        po.auto_exposure = true;
        probe = std::make_unique<Probe>(studio->camera(), o.rig, po);
        Frame f;
        while (source->read(f)) {
            results.push_back(probe->process(f.image, f.timestamp_s, f.exposure_s, f.gain));
            exposures.push_back(f.exposure_s);
            truths.push_back(*f.truth_T_cm);
            EXPECT_GT(results.back().next_exposure_s, 0);
            EXPECT_TRUE(source->set_exposure(results.back().next_exposure_s));
        }
    }
};

}  // namespace

TEST(ExposureLoop, ConvergesFromABadExposure) {
    // The interior, starting 32x (5 stops) too long, then 32x too short: the loop meters the
    // frame until the tag reads, then the ball, and puts the ball's median within 1/2 stop of
    // mid-grey (code 118) within 6 frames (max step 8x a frame: two steps for 5 stops, then the
    // ball), and stays there.
    for (const double start : {32.0, 1.0 / 32}) {
        LiveLoop loop("interior", start, 10);
        const Response& resp = loop.studio->options().response;
        int converged_at = -1;
        for (size_t i = 0; i < loop.results.size(); ++i) {
            const ProbeResult& r = loop.results[i];
            const bool base = r.exposure_member == 0 && r.ball_pixels > 0;  // the bracket's base
            const double stops = base ? std::fabs(std::log2(resp.to_linear(r.ball_median_code / 255.0) / resp.to_linear(118 / 255.0))) : 99;
            std::printf("start x%g frame %zu: exposure %.4g s, %s, ball median %d (%.2f stops off), clipped %.3f, next %.4g s\n", start, i,
                        loop.exposures[i], probe_state_name(r.state), r.ball_median_code, stops, r.bright_fraction, r.next_exposure_s);
            if (base && stops < 0.5 && converged_at < 0) converged_at = static_cast<int>(i);
            if (converged_at >= 0 && base) EXPECT_LT(stops, 0.5) << "frame " << i << ": the loop must stay converged";
        }
        ASSERT_GE(converged_at, 0) << "start x" << start;
        EXPECT_LE(converged_at, 6) << "start x" << start;
        EXPECT_EQ(loop.results.back().state, ProbeState::Tracking);
    }
}

TEST(ExposureLoop, BracketsTheSunsetAndKeepsTheSun) {
    // Sunset from the studio's live source, static camera, starting at the studio's suggestion:
    // the loop finds the ball's range beyond one exposure (the sun clips at mid-grey) and
    // brackets 4 stops apart until the shortest no longer clips. Tolerances: a bracket of at
    // least 3 exposures within 24 frames; against one ideal frame (below), the sun's energy
    // within 15 % and the map's sun within 1 deg.
    const Vec3 sun = Studio(sunset_options(), CameraModel::pinhole_from_fov(64, 36, 60)).dominant_light().direction;
    // 1280x720 (at 640 px the ball is 25 px across the radius and one frame's sun alone is
    // 30 % off), the camera on the sun's side, 6 deg round the orbit from it (the ball clear of the tag).
    LiveLoop loop("sunset", 1.0, 24, 1280, rad2deg(std::atan2(sun[1], sun[0])) - 6);
    int longest_cycle = 1;
    for (size_t i = 0; i < loop.results.size(); ++i) {
        const ProbeResult& r = loop.results[i];
        longest_cycle = std::max(longest_cycle, r.bracket_length);
        cv::Mat rvec;
        cv::Rodrigues(cv::Mat(r.pose.R * loop.truths[i].R.t()), rvec);
        std::printf("frame %2zu: exposure %.4g s, %s%s, bracket %d, ball median %d, max %d, clipped %.4f; pose %.3f deg %.2f mm, sphere (%.2f, %.2f)\n",
                    i, loop.exposures[i], probe_state_name(r.state), r.pose_held ? " (held)" : "", r.bracket_length, r.ball_median_code,
                    r.ball_max_code, r.bright_fraction, rad2deg(cv::norm(rvec)),
                    1000 * cv::norm(r.pose.camera_center_m() - loop.truths[i].camera_center_m()), r.sphere_center_px.x, r.sphere_center_px.y);
    }
    loop.probe->flush();
    EXPECT_GE(longest_cycle, 3);
    // The reference: one frame at the bracket's shortest exposure (the sun in range) unwrapped
    // at the true pose, so that the unwrap's own error at this pose (against the truth, printed)
    // is not the loop's.
    const double shortest = *std::min_element(loop.exposures.begin(), loop.exposures.end());
    UnwrapOptions u;
    u.env_height = 128;
    u.response = loop.studio->options().response;
    u.exposure_s = shortest;
    const UnwrapResult ideal =
        unwrap(loop.studio->render(loop.truths[0], shortest, 99), loop.studio->camera(), loop.studio->options().rig, loop.truths[0], u);
    const DominantLight truth = loop.studio->dominant_light();
    const cv::Mat env = loop.probe->environment();
    const double ratio = sun_energy(env, truth.direction) / sun_energy(ideal.env, truth.direction);
    const double truth_ratio = sun_energy(env, truth.direction) / sun_energy(loop.studio->truth_environment(env.rows), truth.direction);
    const double off = rad2deg(angle_between(find_dominant_light(env).direction, find_dominant_light(ideal.env).direction));
    std::printf("live auto bracket: sun energy / one ideal frame's %.3f (/ truth %.3f; the ideal frame's / truth %.3f), sun %.2f deg from "
                "the ideal frame's (%.2f deg from the HDRI's)\n",
                ratio, truth_ratio, truth_ratio / ratio, off, rad2deg(angle_between(find_dominant_light(env).direction, truth.direction)));
    EXPECT_NEAR(ratio, 1.0, 0.15);
    EXPECT_LT(off, 1.0);
}

TEST(ExposureLoop, ControllerRefusesBadOptions) {
    ExposureControlOptions o;
    o.target_code = 300;
    EXPECT_THROW(ExposureController(Response(), o), Error);
    ExposureController c{Response()};
    EXPECT_THROW(c.update(ExposureMeasure{}), Error);  // exposure 0
}


