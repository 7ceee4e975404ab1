// `probetool ball` on 12-Mpx photos (4000x3000, ball 6% of the width across... 30%): the time
// of each stage (decode a JPEG, find the ball, unwrap it) against OpenCV's HoughCircles on the
// same image, and, before the timings, the accuracy of both against the studio's truth.
// Google Benchmark; report medians (repetitions), since these machines are shared.
#include "ball/ball.hpp"
#include "ball_scene.hpp"
#include "core/rig.hpp"
#include "fixtures.hpp"
#include "unwrap/unwrap.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>

using namespace pt;
using namespace pt::ball_scene;

namespace {

const int kW = 4000, kH = 3000;

struct Bench {
    std::unique_ptr<Studio> studio;
    std::unique_ptr<Shot> shot;
    std::string jpeg;
};

Shot make_shot(const Studio& studio, double radius_frac, double off_axis_deg, uint64_t seed) {
    const Rig& rig = studio.options().rig;
    const double D = studio.camera().focal_length_px() * rig.sphere_radius_m / (radius_frac * kW);
    return shoot(studio, camera_pose(rig, D, 0, 15, off_axis_deg), studio.suggested_exposure(), seed, Realism{});
}

const Bench& bench() {
    static std::unique_ptr<Bench> b;
    if (b) return *b;
    b = std::make_unique<Bench>();
    StudioOptions o;
    o.ideal();  // ball_scene.hpp paints its own post, photographer and vignetting
    o.rig.sphere_fresnel = 0;  // the constant mirror the `ball` command models (ball_test.cpp's studio_options)
    o.hdri_path = fixtures::hdri("sunset");
    o.supersampling = 1;
    o.threads = 0;
    b->studio = std::make_unique<Studio>(o, CameraModel::pinhole_from_fov(kW, kH, 60));
    b->shot = std::make_unique<Shot>(make_shot(*b->studio, 0.06, 10, 1));
    const std::string dir = fixtures::scratch("ball_bench");
    b->jpeg = dir + "/ball.jpg";
    cv::Mat bgr;
    cv::cvtColor(b->shot->rgb8, bgr, cv::COLOR_RGB2BGR);
    cv::imwrite(b->jpeg, bgr, {cv::IMWRITE_JPEG_QUALITY, 92});
    return *b;
}

// The virtual rig process_ball unwraps a fitted ball with: the sphere at the origin of W, seen
// along the fit's cone (rig's centre set to the origin).
Pose virtual_pose(const BallFit& f, Rig& rig) {
    rig.sphere_center_m = Vec3(0, 0, 0);
    Pose T;
    T.R = ball_frame(f.axis_c);
    T.t = f.axis_c * (rig.sphere_radius_m / std::sin(f.angular_radius_rad));
    return T;
}

void accuracy_table() {
    const Bench& b = bench();
    std::printf("ball finding on %dx%d photos with a post, the photographer and vignetting (error vs the true outline):\n", kW, kH);
    std::printf("| ball radius | off-axis | no camera (ellipse): centre, radius (px) | through the camera (cone): centre, radius (px) | "
                "HoughCircles: centre, radius (px) |\n|---|---|---|---|---|\n");
    struct Case { double frac, off; };
    int seed = 10;
    for (const Case c : {Case{0.03, 0}, Case{0.06, 10}, Case{0.15, 20}}) {
        const Shot s = c.frac == 0.06 ? *b.shot : make_shot(*b.studio, c.frac, c.off, ++seed);
        const BallFit f = find_ball(s.rgb8, nullptr), g = find_ball(s.rgb8, &b.studio->camera());
        const BallCircle h = hough_circle(s.rgb8);
        const cv::Point2d t = s.outline.outline_center_px;
        std::printf("| %.0f px | %.0f deg | %.3f, %+.3f | %.3f, %+.3f | %.2f, %+.2f |\n", s.outline.radius_px, c.off,
                    f.found ? cv::norm(f.centre_px - t) : -1.0, f.found ? f.radius_px - s.outline.radius_px : 0.0,
                    g.found ? cv::norm(g.centre_px - t) : -1.0, g.found ? g.radius_px - s.outline.radius_px : 0.0,
                    h.r > 0 ? std::hypot(h.cx - t.x, h.cy - t.y) : -1.0, h.r - s.outline.radius_px);
    }
}

void BM_Decode(benchmark::State& state) {
    const Bench& b = bench();
    for (auto _ : state) benchmark::DoNotOptimize(load_photo(b.jpeg));
}
BENCHMARK(BM_Decode)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

void BM_FindCircle(benchmark::State& state) {
    const Bench& b = bench();
    for (auto _ : state) benchmark::DoNotOptimize(find_ball(b.shot->rgb8, nullptr));
}
BENCHMARK(BM_FindCircle)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

void BM_FindCone(benchmark::State& state) {
    const Bench& b = bench();
    for (auto _ : state) benchmark::DoNotOptimize(find_ball(b.shot->rgb8, &b.studio->camera()));
}
BENCHMARK(BM_FindCone)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

void BM_HoughCircles(benchmark::State& state) {
    const Bench& b = bench();
    for (auto _ : state) benchmark::DoNotOptimize(hough_circle(b.shot->rgb8));
}
BENCHMARK(BM_HoughCircles)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

// The unwrap of the fitted ball as process_ball does it: the virtual rig seen through the camera.
void BM_Unwrap(benchmark::State& state) {
    const Bench& b = bench();
    const CameraModel& cam = b.studio->camera();
    const BallFit f = find_ball(b.shot->rgb8, &cam);
    Rig rig;
    const Pose T = virtual_pose(f, rig);
    UnwrapOptions u;
    u.env_height = static_cast<int>(state.range(0));
    u.threads = 1;
    u.want_codes = true;
    for (auto _ : state) benchmark::DoNotOptimize(unwrap(b.shot->rgb8, cam, rig, T, u));
}
BENCHMARK(BM_Unwrap)->Arg(256)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

// One 12-Mpx photo end to end (decode the JPEG, find the ball without a camera, unwrap it as
// process_ball does, one thread), the median of 3 runs of each stage, and each stage's share.
void per_photo_table() {
    const Bench& b = bench();
    const CameraModel& cam = b.studio->camera();
    auto median_ms = [](const std::function<void()>& f) {
        std::vector<double> t;
        for (int k = 0; k < 3; ++k) {
            const auto t0 = std::chrono::steady_clock::now();
            f();
            t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        }
        std::sort(t.begin(), t.end());
        return t[1];
    };
    BallFit fit;
    const double decode = median_ms([&] { benchmark::DoNotOptimize(load_photo(b.jpeg)); });
    const double find = median_ms([&] { fit = find_ball(b.shot->rgb8, &cam); });
    Rig rig;
    const Pose T = virtual_pose(fit, rig);
    UnwrapOptions u;
    u.env_height = 256;
    u.threads = 1;
    u.want_codes = true;
    const double unwrap_ms = median_ms([&] { benchmark::DoNotOptimize(unwrap(b.shot->rgb8, cam, rig, T, u)); });
    const double hough = median_ms([&] { benchmark::DoNotOptimize(hough_circle(b.shot->rgb8)); });
    const double total = decode + find + unwrap_ms;
    std::printf("one %dx%d photo, medians of 3 (ms, share): decode %.0f (%.0f%%), find %.0f (%.0f%%), unwrap to 256 rows %.0f (%.0f%%), "
                "total %.0f; OpenCV HoughCircles on the same image %.0f\n",
                kW, kH, decode, 100 * decode / total, find, 100 * find / total, unwrap_ms, 100 * unwrap_ms / total, total, hough);
}

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    accuracy_table();
    per_photo_table();
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
