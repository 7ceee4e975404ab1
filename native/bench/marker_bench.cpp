// Speed and accuracy of marker tracking, pose and sphere localisation on studio frames
// (Google Benchmark; report the medians). Everything runs on one core: libapriltag with
// nthreads = 1. The baseline is libapriltag's own apriltag_detector_detect on the same grey
// full frame. Each benchmark carries its accuracy against the studio's truth as counters,
// measured once over the orbit's frames (not timed):
//   rot_deg, trans_mm   tag pose error (raw, unsmoothed, refined on the edges unless the
//                       label says corners only), median over the frames
//   sphere_mm, sphere_lat_mm, sphere_px
//                       sphere centre error (3D, across the line of sight, and of the
//                       silhouette centre in pixels), refined unless the name says NoRefine
// Run: build/native/pt_marker_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// The machine is shared: compare CPU times (single-threaded work), not wall times. The
// figures measured are summarised in marker/marker.hpp and sphere/sphere.hpp.
#include "fixtures.hpp"
#include "marker/marker.hpp"
#include "marker/tag_family.hpp"
#include "sphere/sphere.hpp"
#include "studio/studio.hpp"

extern "C" {
#include <apriltag/common/zarray.h>
}
#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <map>
#include <memory>
#include <tuple>

using namespace pt;

namespace {

constexpr int kFrames = 4;  // orbit frames for the accuracy figures

struct Scene {
    std::unique_ptr<Studio> studio;
    std::vector<Pose> poses;
    std::vector<cv::Mat> frames, greys;
};

const Scene& scene(int width, int height) {
    static std::map<std::pair<int, int>, Scene> cache;
    Scene& s = cache[{width, height}];
    if (!s.studio) {
        StudioOptions o;
        o.hdri_path = fixtures::hdri("sunset");
        const double f = 0.78 * width;  // ~65 degree horizontal field of view
        s.studio = std::make_unique<Studio>(
            o, CameraModel("LENSMODEL_OPENCV5", {f, f, (width - 1) / 2.0, (height - 1) / 2.0, -0.12, 0.05, 0.0005, -0.0003, -0.01},
                           width, height));
        SequenceOptions seq;
        seq.frame_count = 12;  // 3.3 degrees of orbit per frame: a 30 fps hand-held motion
        const std::vector<Pose> orbit = orbit_poses(o.rig, seq);
        s.poses.assign(orbit.begin(), orbit.begin() + kFrames);
        for (int i = 0; i < kFrames; ++i) {
            s.frames.push_back(s.studio->render(s.poses[i], s.studio->suggested_exposure(), 100 + i));
            cv::Mat g;
            cv::cvtColor(s.frames.back(), g, cv::COLOR_RGB2GRAY);
            s.greys.push_back(g);
        }
    }
    return s;
}

MarkerOptions marker_options(double decimation, bool tracking, bool edges = true) {
    MarkerOptions m;
    m.edge_refine = edges;
    m.decimation = static_cast<float>(decimation);
    m.threads = 1;
    m.tracking = tracking;
    return m;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[v.size() / 2];
}

// Accuracy of one detector setting over the scene's frames, as benchmark counters.
void accuracy(benchmark::State& state, const Scene& s, double decimation, bool refine, bool edges = true) {
    const Rig& rig = s.studio->options().rig;
    const CameraModel& cam = s.studio->camera();
    MarkerTracker tracker(cam, rig, marker_options(decimation, true, edges));
    SphereOptions so;
    so.refine = refine;
    std::vector<double> rot, trans, smm, slat, spx;
    for (int i = 0; i < kFrames; ++i) {
        const MarkerObservation obs = tracker.track(s.frames[i]);
        if (!obs.found) continue;
        const Pose& truth = s.poses[i];
        rot.push_back(rotation_error_deg(obs.pose_raw.R, truth.R));
        trans.push_back(1000 * cv::norm(obs.pose_raw.t - truth.t));
        const SphereResult r = locate_sphere(cam, obs.pose_raw, rig, s.frames[i], so);
        const Vec3 S = truth.to_camera(rig.sphere_center_m), e = r.center_c - S, u = normalized(S);
        smm.push_back(1000 * cv::norm(e));
        slat.push_back(1000 * cv::norm(e - u * e.dot(u)));
        spx.push_back(cv::norm(r.outline.outline_center_px - sphere_outline(cam, S, rig.sphere_radius_m).outline_center_px));
    }
    state.counters["found"] = static_cast<double>(rot.size()) / kFrames;
    state.counters["rot_deg"] = median(rot);
    state.counters["trans_mm"] = median(trans);
    state.counters["sphere_mm"] = median(smm);
    state.counters["sphere_lat_mm"] = median(slat);
    state.counters["sphere_px"] = median(spx);
}

std::string label(int w, int h, double dec) {
    return std::to_string(w) + "x" + std::to_string(h) + " dec" + std::to_string(static_cast<int>(dec));
}

// Baseline: libapriltag alone on the grey full frame.
void BM_AprilTagDetect(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const double dec = static_cast<double>(state.range(2));
    const Scene& s = scene(w, h);
    auto family = make_tag_family("tag36h11");
    apriltag_detector_t* td = apriltag_detector_create();
    apriltag_detector_add_family_bits(td, family.get(), 1);
    td->quad_decimate = static_cast<float>(dec);
    td->nthreads = 1;
    const cv::Mat& g = s.greys[0];
    image_u8_t img{g.cols, g.rows, static_cast<int32_t>(g.step), g.data};
    for (auto _ : state) {
        zarray_t* found = apriltag_detector_detect(td, &img);
        benchmark::DoNotOptimize(zarray_size(found));
        apriltag_detections_destroy(found);
    }
    apriltag_detector_destroy(td);
    accuracy(state, s, dec, true);
    state.SetLabel(label(w, h, dec));
}

// Our detection on the full frame (grey in; same work as the baseline plus the id filter).
void BM_DetectFullFrame(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const double dec = static_cast<double>(state.range(2));
    const Scene& s = scene(w, h);
    MarkerTracker tracker(s.studio->camera(), s.studio->options().rig, marker_options(dec, false));
    Corners c;
    for (auto _ : state) benchmark::DoNotOptimize(tracker.detect(s.greys[0], cv::Rect(), c));
    accuracy(state, s, dec, true);
    state.SetLabel(label(w, h, dec));
}

// A whole frame through the tracker, RGB in: grey conversion, detection, pose, filter.
// Tracking off: every frame searched in full; on: in the crop around the last corners
// (the frames alternate between two orbit poses 3.3 degrees apart, so the tag moves).
void BM_Track(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const double dec = static_cast<double>(state.range(2));
    const bool tracking = state.range(3) != 0;
    const Scene& s = scene(w, h);
    MarkerTracker tracker(s.studio->camera(), s.studio->options().rig, marker_options(dec, tracking));
    tracker.track(s.frames[0]);
    int i = 1, tracked = 0, n = 0;
    for (auto _ : state) {
        const MarkerObservation o = tracker.track(s.frames[i]);
        tracked += o.tracked;
        ++n;
        i ^= 1;
    }
    accuracy(state, s, dec, true);
    state.counters["tracked"] = n ? static_cast<double>(tracked) / n : 0;
    state.SetLabel(label(w, h, dec) + (tracking ? " tracked" : " full frame"));
}

// The pose from 4 corners through the lens model (IPPE x2 + Gauss-Newton x2).
void BM_PoseSolve(benchmark::State& state) {
    const Scene& s = scene(1280, 720);
    MarkerTracker tracker(s.studio->camera(), s.studio->options().rig, marker_options(2, false));
    const MarkerObservation o = tracker.track(s.frames[0]);
    for (auto _ : state)
        benchmark::DoNotOptimize(solve_marker_pose(s.studio->camera(), o.corners_px, s.studio->options().rig.marker_size_m, &o.pose_raw));
    accuracy(state, s, 2, true);
    state.SetLabel("1280x720 from detected corners");
}

// The sphere from a tag pose tilted by 1 degree about the tag's x axis (a typical rotation
// error of a small or far tag): what the silhouette refinement is for. Accuracy counters
// here are of this tilted pose (not the tracker's): not refined (0), refined across the
// line of sight (1, the default), refined in 3D with fit_depth (2).
void BM_SphereTilted(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const bool refine = state.range(2) != 0;
    const Scene& s = scene(w, h);
    const Rig& rig = s.studio->options().rig;
    const CameraModel& cam = s.studio->camera();
    Mat3 dR;
    cv::Rodrigues(Vec3(deg2rad(1.0), 0, 0), dR);
    SphereOptions so;
    so.refine = refine;
    so.fit_depth = state.range(2) == 2;
    std::vector<Pose> tilted(kFrames);
    for (int i = 0; i < kFrames; ++i) tilted[i] = s.poses[i], tilted[i].R = s.poses[i].R * dR;
    for (auto _ : state) benchmark::DoNotOptimize(locate_sphere(cam, tilted[0], rig, s.frames[0], so));
    std::vector<double> smm, slat, spx;
    for (int i = 0; i < kFrames; ++i) {
        const SphereResult r = locate_sphere(cam, tilted[i], rig, s.frames[i], so);
        const Vec3 S = s.poses[i].to_camera(rig.sphere_center_m), e = r.center_c - S, u = normalized(S);
        smm.push_back(1000 * cv::norm(e));
        slat.push_back(1000 * cv::norm(e - u * e.dot(u)));
        spx.push_back(cv::norm(r.outline.outline_center_px - sphere_outline(cam, S, rig.sphere_radius_m).outline_center_px));
    }
    state.counters["sphere_mm"] = median(smm);
    state.counters["sphere_lat_mm"] = median(slat);
    state.counters["sphere_px"] = median(spx);
    state.SetLabel(std::to_string(w) + "x" + std::to_string(h) +
                   (so.fit_depth ? " tilted 1 deg, refined with fit_depth" : refine ? " tilted 1 deg, refined" : " tilted 1 deg, NoRefine"));
}

// The pose refined on the tag's edges in linear values (after the corner pose).
void BM_EdgeRefine(benchmark::State& state) {
    const Scene& s = scene(1280, 720);
    const Rig& rig = s.studio->options().rig;
    MarkerTracker tracker(s.studio->camera(), rig, marker_options(2, false, false));
    const MarkerObservation o = tracker.track(s.frames[0]);
    for (auto _ : state) {
        Pose p = o.pose_raw;
        benchmark::DoNotOptimize(refine_pose_on_edges(s.studio->camera(), s.frames[0], rig.marker_size_m, Response(), 10, 2.5, 10, p));
    }
    accuracy(state, s, 2, true);
    state.SetLabel("1280x720, 40 edge points");
}

// Sphere: predicted silhouette only, or with the edge refinement.
void BM_SphereLocate(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const bool refine = state.range(2) != 0;
    const Scene& s = scene(w, h);
    MarkerTracker tracker(s.studio->camera(), s.studio->options().rig, marker_options(2, false));
    const MarkerObservation o = tracker.track(s.frames[0]);
    SphereOptions so;
    so.refine = refine;
    for (auto _ : state) benchmark::DoNotOptimize(locate_sphere(s.studio->camera(), o.pose_raw, s.studio->options().rig, s.frames[0], so));
    accuracy(state, s, 2, refine);
    state.SetLabel(std::to_string(w) + "x" + std::to_string(h) + (refine ? " refined" : " NoRefine"));
}

// The target: one tracked frame end to end (track + sphere locate with refinement); the
// 4th argument: 1 pose refined on the edges, 0 corners only.
void BM_TrackedFrame(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const double dec = static_cast<double>(state.range(2));
    const Scene& s = scene(w, h);
    const Rig& rig = s.studio->options().rig;
    MarkerTracker tracker(s.studio->camera(), rig, marker_options(dec, true, state.range(3) != 0));
    tracker.track(s.frames[0]);
    int i = 1;
    for (auto _ : state) {
        const MarkerObservation o = tracker.track(s.frames[i]);
        if (o.found) benchmark::DoNotOptimize(locate_sphere(s.studio->camera(), o.pose_raw, rig, s.frames[i]));
        i ^= 1;
    }
    accuracy(state, s, dec, true, state.range(3) != 0);
    state.SetLabel(label(w, h, dec) + (state.range(3) ? " track+sphere" : " track+sphere, corners only"));
}

void sizes_decimations(benchmark::internal::Benchmark* b) {
    for (auto wh : {std::pair<int, int>{640, 480}, {1280, 720}, {1920, 1080}})
        for (int dec : {1, 2, 4}) b->Args({wh.first, wh.second, dec});
}

void sizes_decimations_tracking(benchmark::internal::Benchmark* b) {
    for (auto wh : {std::pair<int, int>{640, 480}, {1280, 720}, {1920, 1080}})
        for (int dec : {1, 2, 4})
            for (int tracking : {0, 1}) b->Args({wh.first, wh.second, dec, tracking});
}

BENCHMARK(BM_AprilTagDetect)->Apply(sizes_decimations)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectFullFrame)->Apply(sizes_decimations)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Track)->Apply(sizes_decimations_tracking)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoseSolve)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EdgeRefine)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SphereLocate)->Args({640, 480, 0})->Args({640, 480, 1})->Args({1280, 720, 0})->Args({1280, 720, 1})
    ->Args({1920, 1080, 0})->Args({1920, 1080, 1})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SphereTilted)->ArgsProduct({{640}, {480}, {0, 1, 2}})->ArgsProduct({{1280}, {720}, {0, 1, 2}})
    ->ArgsProduct({{1920}, {1080}, {0, 1, 2}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TrackedFrame)->Apply(sizes_decimations_tracking)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
    cv::setNumThreads(1);  // one core: OpenCV's own threads off too (grey conversion)
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
