// Speed of the synthetic studio and of the exact unwrap (Google Benchmark; medians over
// repetitions, since these machines are shared).
#include "fixtures.hpp"
#include "studio/studio.hpp"
#include "unwrap/unwrap.hpp"

#include <benchmark/benchmark.h>

using namespace pt;

namespace {

const Studio& studio_for(int width, int height, int supersampling) {
    static std::map<std::tuple<int, int, int>, std::unique_ptr<Studio>> cache;
    auto& s = cache[{width, height, supersampling}];
    if (!s) {
        StudioOptions o;
        o.hdri_path = fixtures::hdri("sunset");
        o.supersampling = supersampling;
        const double f = 0.78 * width;  // ~65 degree horizontal field of view
        s = std::make_unique<Studio>(o, CameraModel("LENSMODEL_OPENCV5",
                                                    {f, f, (width - 1) / 2.0, (height - 1) / 2.0, -0.12, 0.05, 0.0005, -0.0003, -0.01},
                                                    width, height));
    }
    return *s;
}

void BM_StudioRender(benchmark::State& state) {
    const Studio& studio = studio_for(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
    const Pose pose = orbit_poses(studio.options().rig, SequenceOptions())[0];
    for (auto _ : state) benchmark::DoNotOptimize(studio.render(pose, studio.suggested_exposure(), 1));
    state.SetLabel(std::to_string(state.range(0)) + "x" + std::to_string(state.range(1)) + " ss" + std::to_string(state.range(2)));
}
BENCHMARK(BM_StudioRender)->Args({640, 480, 2})->Args({1280, 720, 1})->Args({1280, 720, 2})->Args({1920, 1080, 2})
    ->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_Unwrap(benchmark::State& state) {
    const Studio& studio = studio_for(1280, 720, 2);
    const Pose pose = orbit_poses(studio.options().rig, SequenceOptions())[0];
    const cv::Mat frame = studio.render(pose, studio.suggested_exposure(), 1);
    UnwrapOptions u;
    u.env_height = static_cast<int>(state.range(0));
    u.exposure_s = studio.suggested_exposure();
    u.threads = 1;
    for (auto _ : state) benchmark::DoNotOptimize(unwrap(frame, studio.camera(), studio.options().rig, pose, u));
    state.SetLabel("env " + std::to_string(2 * u.env_height) + "x" + std::to_string(u.env_height) + ", 1 thread");
}
BENCHMARK(BM_Unwrap)->Arg(64)->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
