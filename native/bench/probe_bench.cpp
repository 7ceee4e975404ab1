// The live probe end to end, one thread, at three frame sizes: median time of each stage per
// frame and its ratio to the 8 ms target (a tracked 1280x720 frame, four times the paper's
// 30 Hz), with the tracker's full-frame search as the baseline measured in the same run, and
// the accuracy reached against the studio's truth (pose, sphere centre, map).
// Stage counters are wall-clock medians (ms); cpu_ms is the median CPU time of the whole
// frame on the calling thread, which stays honest when other jobs share the cores.
#include "core/envmap.hpp"
#include "fixtures.hpp"
#include "marker/marker.hpp"
#include "probe/probe.hpp"
#include "sphere/sphere.hpp"
#include "studio/studio.hpp"
#include "unwrap/unwrap.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <ctime>
#include <map>

using namespace pt;

namespace {

constexpr double kTargetMs = 8.0;

// Frames along a slow orbit (1 degree a frame), played back and forth so the tracker never
// sees a jump; rendered once per size.
struct Clip {
    std::unique_ptr<Studio> studio;
    std::vector<Pose> poses;
    std::vector<cv::Mat> frames;
    double exposure = 0;
};

const Clip& clip_for(int width, int height) {
    static std::map<std::pair<int, int>, Clip> cache;
    Clip& c = cache[{width, height}];
    if (!c.studio) {
        StudioOptions o;
        o.hdri_path = fixtures::hdri("interior");
        o.supersampling = 1;
        c.studio = std::make_unique<Studio>(o, CameraModel::pinhole_from_fov(width, height, 60));
        SequenceOptions s;
        s.frame_count = 6;
        s.orbit_sweep_deg = 5;
        c.poses = orbit_poses(o.rig, s);
        c.exposure = c.studio->suggested_exposure();
        for (size_t i = 0; i < c.poses.size(); ++i) c.frames.push_back(c.studio->render(c.poses[i], c.exposure, 100 + i));
    }
    return c;
}

// CPU time of this thread, ms: on a shared machine the wall clock also counts other jobs.
double thread_cpu_ms() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

// args: width, height, env_height, tracking (1: search around the last tag first; 0: full frame)
void BM_Probe(benchmark::State& state) {
    const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
    const Clip& clip = clip_for(width, height);
    const Rig& rig = clip.studio->options().rig;
    const CameraModel& camera = clip.studio->camera();
    ProbeOptions po;
    po.env_height = static_cast<int>(state.range(2));
    po.threads = 1;
    MarkerOptions mo;
    mo.tracking = state.range(3) != 0;
    mo.threads = 1;
    Probe probe(camera, rig, po, marker_stage(camera, rig, mo));

    std::vector<double> track, pose, sphere, checks, unwrap_ms, accumulate, total, cpu, rot_deg, t_mm, centre_px;
    size_t k = 0;
    int64_t tracked = 0, n = 0;
    const size_t period = 2 * clip.frames.size() - 2;
    for (auto _ : state) {
        size_t i = k++ % period;
        if (i >= clip.frames.size()) i = period - i;
        const double c0 = thread_cpu_ms();
        const ProbeResult r = probe.process(clip.frames[i], n / 30.0, clip.exposure);
        const double c1 = thread_cpu_ms();
        ++n;
        state.PauseTiming();
        cpu.push_back(c1 - c0);
        track.push_back(r.timings.track_ms);
        pose.push_back(r.timings.pose_ms);
        sphere.push_back(r.timings.sphere_ms);
        checks.push_back(r.timings.checks_ms);
        unwrap_ms.push_back(r.timings.unwrap_ms);
        accumulate.push_back(r.timings.accumulate_ms);
        total.push_back(r.timings.total_ms);
        if (r.state == ProbeState::Tracking) {
            ++tracked;
            const Pose& truth = clip.poses[i];
            rot_deg.push_back(rotation_error_deg(r.pose.R, truth.R));
            t_mm.push_back(1000 * cv::norm(r.pose.t - truth.t));
            centre_px.push_back(cv::norm(r.sphere_center_px - camera.project(truth.to_camera(rig.sphere_center_m))));
        }
        state.ResumeTiming();
    }
    // The map against the truth: median relative luminance error over confident, unclipped texels.
    const cv::Mat truth = clip.studio->truth_environment(po.env_height), env = probe.environment(), conf = probe.confidence();
    std::vector<double> rel;
    for (int v = 0; v < truth.rows; ++v)
        for (int u = 0; u < truth.cols; ++u) {
            const double t = luminance(cv::Vec3d(truth.at<cv::Vec3f>(v, u)));
            if (conf.at<float>(v, u) < 0.5f || t * clip.exposure * 0.8 > 0.9 || t <= 0) continue;
            rel.push_back(std::abs(luminance(cv::Vec3d(env.at<cv::Vec3f>(v, u))) - t) / t);
        }
    state.counters["track_ms"] = median(track);
    state.counters["pose_ms"] = median(pose);
    state.counters["sphere_ms"] = median(sphere);
    state.counters["checks_ms"] = median(checks);
    state.counters["unwrap_ms"] = median(unwrap_ms);
    state.counters["accum_ms"] = median(accumulate);
    state.counters["total_ms"] = median(total);
    state.counters["cpu_ms"] = median(cpu);
    state.counters["x_target"] = median(cpu) / kTargetMs;  // CPU time against the target
    state.counters["tracked"] = n ? static_cast<double>(tracked) / n : 0;
    state.counters["rot_deg"] = median(rot_deg);
    state.counters["t_mm"] = median(t_mm);
    state.counters["centre_px"] = median(centre_px);
    state.counters["env_err"] = median(rel);
    state.SetLabel(std::to_string(width) + "x" + std::to_string(height) + " env " + std::to_string(2 * po.env_height) + "x" +
                   std::to_string(po.env_height) + (mo.tracking ? " tracking" : " full-frame"));
}
BENCHMARK(BM_Probe)
    ->Args({640, 480, 128, 1})->Args({1280, 720, 128, 1})->Args({1920, 1080, 128, 1})
    ->Args({1280, 720, 128, 0})->Args({1280, 720, 64, 1})->Args({1280, 720, 256, 1})
    ->Unit(benchmark::kMillisecond)->Iterations(40)->Repetitions(3)->ReportAggregatesOnly(true);

// The stages one by one on the same 1280x720 frames, for their CPU time (the column
// "CPU"): what BM_Probe's wall-clock stage counters cannot give on a shared machine.
// arg: 0 grey conversion, 1 track (tracking), 2 track (full frame), 3 sphere, 4 unwrap, 5 accumulate,
// and the parts of the unwrap: 6 the mirror solve for every texel as the unwrap does it (plus
// envmap_direction's trigonometry, which the unwrap hoists out), 7 a LUT over every pixel of
// the frame (the unwrap linearises only the sphere's ROI), 8 projecting every texel's sphere
// point (mrcal). BM_MirrorNormal gives the solve alone against the earlier solver.
void BM_Stage(benchmark::State& state) {
    const Clip& clip = clip_for(1280, 720);
    const Rig& rig = clip.studio->options().rig;
    const CameraModel& camera = clip.studio->camera();
    const int stage = static_cast<int>(state.range(0));
    std::vector<cv::Mat> grey(clip.frames.size());
    for (size_t i = 0; i < grey.size(); ++i) cv::cvtColor(clip.frames[i], grey[i], cv::COLOR_RGB2GRAY);
    MarkerOptions mo;
    mo.tracking = stage != 2;
    MarkerTracker tracker(camera, rig, mo);
    UnwrapOptions u;
    u.env_height = 128;
    u.exposure_s = clip.exposure;
    u.threads = 1;
    const UnwrapResult un = unwrap(clip.frames[0], camera, rig, clip.poses[0], u);
    WorldAccumulator acc(128);
    const auto lut = Response().inverse_lut();
    std::vector<Vec3> sphere_points;
    for (int v = 0; v < 128; ++v)
        for (int uu = 0; uu < 256; ++uu)
            sphere_points.push_back(clip.poses[0].to_camera(rig.sphere_center_m + envmap_direction(uu, v, 256, 128) * rig.sphere_radius_m));
    std::vector<cv::Point2d> pixels(sphere_points.size());
    const size_t period = 2 * clip.frames.size() - 2;
    size_t k = 0;
    cv::Mat g;
    for (auto _ : state) {
        size_t i = k++ % period;
        if (i >= clip.frames.size()) i = period - i;
        switch (stage) {
        case 0: cv::cvtColor(clip.frames[i], g, cv::COLOR_RGB2GRAY); break;
        case 1: case 2: benchmark::DoNotOptimize(tracker.track(grey[i])); break;
        case 3: benchmark::DoNotOptimize(locate_sphere(camera, clip.poses[i], rig, clip.frames[i])); break;
        case 4: benchmark::DoNotOptimize(unwrap(clip.frames[i], camera, rig, clip.poses[i], u)); break;
        case 5: acc.submit(un); break;
        case 6: {
            // As the unwrap solves: warm starts along each row, 1e-7 rad.
            MirrorSolver solver(clip.poses[i].camera_center_m(), rig.sphere_center_m, rig.sphere_radius_m, 1e-7);
            double sum = 0;
            for (int v = 0; v < 128; ++v) {
                solver.reset();
                for (int uu = 0; uu < 256; ++uu) {
                    Vec3 n;
                    double ci;
                    if (solver.solve(envmap_direction(uu, v, 256, 128), n, ci)) sum += ci;
                }
            }
            benchmark::DoNotOptimize(sum);
            break;
        }
        case 7: {
            cv::Mat linear(clip.frames[i].size(), CV_32FC3);
            for (int y = 0; y < linear.rows; ++y) {
                const cv::Vec3b* src = clip.frames[i].ptr<cv::Vec3b>(y);
                cv::Vec3f* dst = linear.ptr<cv::Vec3f>(y);
                for (int x = 0; x < linear.cols; ++x)
                    for (int c = 0; c < 3; ++c) dst[x][c] = lut[src[x][c]] * 1.25f;
            }
            benchmark::DoNotOptimize(linear.data);
            break;
        }
        case 8: camera.project(sphere_points.data(), sphere_points.size(), pixels.data()); break;
        }
    }
    static const char* names[] = {"grey conversion", "track (tracking)", "track (full frame)", "sphere locate+refine",
                                  "unwrap env 256x128", "accumulate env 256x128", "unwrap part: mirror solve x 32768 (fast)",
                                  "unwrap part: linearise the frame", "unwrap part: project 32768 points"};
    state.SetLabel(std::string("1280x720 ") + names[stage]);
}
BENCHMARK(BM_Stage)->DenseRange(0, 8)->Unit(benchmark::kMillisecond)->Iterations(40)->Repetitions(3)->ReportAggregatesOnly(true);

// The mirror point of every texel of a 256x128 map (the directions precomputed), by
// arg 0: the earlier solver (Newton/bisection on the angle of n, atan2 and sincos in each
// step; the baseline), 1: mirror_normal (MirrorSolver, cold, to ~1e-13 rad), 2: MirrorSolver as
// the unwrap uses it (warm along rows, 1e-7 rad). Counter max_err_rad: the largest angle
// between its normal and the baseline's over the texels both solve.
void BM_MirrorNormal(benchmark::State& state) {
    const Clip& clip = clip_for(1280, 720);
    const Rig& rig = clip.studio->options().rig;
    const int which = static_cast<int>(state.range(0));
    std::vector<Vec3> dirs;
    for (int v = 0; v < 128; ++v)
        for (int uu = 0; uu < 256; ++uu) dirs.push_back(envmap_direction(uu, v, 256, 128));
    std::vector<Vec3> normals(dirs.size());
    std::vector<char> ok(dirs.size());
    const Vec3 S = rig.sphere_center_m;
    const double r = rig.sphere_radius_m;
    auto run = [&](const Vec3& C) {
        MirrorSolver solver(C, S, r, 1e-7);
        for (size_t j = 0; j < dirs.size(); ++j) {
            double ci;
            if (j % 256 == 0) solver.reset();
            ok[j] = which == 0   ? mirror_normal_reference(C, S, r, dirs[j], normals[j], ci)
                    : which == 1 ? mirror_normal(C, S, r, dirs[j], normals[j], ci)
                                 : solver.solve(dirs[j], normals[j], ci);
        }
    };
    const size_t period = 2 * clip.frames.size() - 2;
    size_t k = 0;
    for (auto _ : state) {
        size_t i = k++ % period;
        if (i >= clip.frames.size()) i = period - i;
        run(clip.poses[i].camera_center_m());
        benchmark::DoNotOptimize(normals.data());
    }
    const Vec3 C = clip.poses[0].camera_center_m();
    run(C);
    const std::vector<Vec3> mine = normals;
    const std::vector<char> mine_ok = ok;
    double worst = 0;
    for (size_t j = 0; j < dirs.size(); ++j) {
        Vec3 n;
        double ci;
        if (mine_ok[j] && mirror_normal_reference(C, S, r, dirs[j], n, ci)) worst = std::max(worst, angle_between(n, mine[j]));
    }
    state.counters["max_err_rad"] = worst;
    static const char* names[] = {"reference (Newton/bisection, atan2)", "mirror_normal (cold, 1e-13)", "MirrorSolver (warm rows, 1e-7)"};
    state.SetLabel(std::string("256x128 texels, ") + names[which]);
}
BENCHMARK(BM_MirrorNormal)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->Iterations(40)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

int main(int argc, char** argv) {
    cv::setNumThreads(1);  // one core: OpenCV's own threads off too
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
