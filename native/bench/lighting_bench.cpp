// Speed of the lighting stage against its baselines, single-threaded, at map sizes 64x32 to
// 1024x512 (brute force on the small sizes only), with the error against brute force as
// counters: err_mean / err_max are irradiance (or lobe) errors relative to the mean, computed
// once outside the timing. Report medians over repetitions (these machines are shared).
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "lighting/lights.hpp"
#include "lighting/prefilter.hpp"

#include <benchmark/benchmark.h>
#include <map>

using namespace pt;

namespace {

const char* kMap = "sunset";  // a real sun of ~3e4 x the median

const cv::Mat& full() {
    static const cv::Mat m = load_image(fixtures::hdri(kMap));
    return m;
}
const cv::Mat& env_at(int height) {
    static std::map<int, cv::Mat> cache;
    cv::Mat& m = cache[height];
    if (m.empty()) m = envmap_resample(full(), height);
    return m;
}
// The irradiance reference: brute force over the map at (at most) 128x64, 32x16 out.
const cv::Mat& irradiance_reference() {
    static const cv::Mat r = irradiance_brute_force(env_at(64), 16, 0);
    return r;
}
void error_counters(benchmark::State& state, const MapError& e) {
    state.counters["err_mean"] = e.mean;
    state.counters["err_max"] = e.max;
}
void label(benchmark::State& state) {
    const int h = int(state.range(0));
    state.SetLabel(std::to_string(2 * h) + "x" + std::to_string(h));
}

#define SIZES ->Arg(32)->Arg(64)->Arg(128)->Arg(256)->Arg(512)
#define REPS ->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true)

// ---- diffuse
void BM_Sh9Project(benchmark::State& state) {
    const cv::Mat& env = env_at(int(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(sh9_project(env));
    error_counters(state, map_error(irradiance_sh(env, 2, 16), irradiance_reference()));
    label(state);
}
BENCHMARK(BM_Sh9Project) SIZES REPS;

void BM_Sh25Project(benchmark::State& state) {
    const cv::Mat& env = env_at(int(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(sh_project(env, 4));
    error_counters(state, map_error(irradiance_sh(env, 4, 16), irradiance_reference()));
    label(state);
}
BENCHMARK(BM_Sh25Project) SIZES REPS;

// SH9 projection plus the irradiance map at the map's own size.
void BM_IrradianceMapSh9(benchmark::State& state) {
    const cv::Mat& env = env_at(int(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(irradiance_sh(env, 2, env.rows));
    error_counters(state, map_error(irradiance_sh(env, 2, 16), irradiance_reference()));
    label(state);
}
BENCHMARK(BM_IrradianceMapSh9) SIZES REPS;

// The paper: downscale to 32x16, three-axis radial blur, back to the map's size.
void BM_IrradianceDownscaleBlur(benchmark::State& state) {
    const cv::Mat& env = env_at(int(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(irradiance_downscale_blur(env, env.rows));
    error_counters(state, map_error(irradiance_downscale_blur(env, 16), irradiance_reference()));
    label(state);
}
BENCHMARK(BM_IrradianceDownscaleBlur) SIZES REPS;

void BM_IrradianceBruteForce(benchmark::State& state) {
    const cv::Mat& env = env_at(int(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(irradiance_brute_force(env, env.rows, 1));
    label(state);
}
BENCHMARK(BM_IrradianceBruteForce)->Arg(32)->Arg(64)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

// ---- glossy: the default chains (Phong n = 4..1024, GGX roughness 0.25..1), pyramid
// included. err_wide: mean lobe error of the levels of <= 32 rows against brute force over
// the map at <= 128 rows (the sharper levels are checked in the tests).
MapError chain_error(const PrefilterChain& chain, const std::vector<cv::Mat>& levels, int height) {
    const cv::Mat& ref_env = env_at(std::min(height, 64));
    MapError worst;
    for (size_t i = 0; i < levels.size(); ++i) {
        if (levels[i].rows > 32) continue;
        const MapError e = map_error(levels[i], prefilter_brute_force(ref_env, chain.lobes()[i], levels[i].rows, 0));
        worst.mean = std::max(worst.mean, e.mean);
        worst.max = std::max(worst.max, e.max);
    }
    return worst;
}

void chain_bench(benchmark::State& state, const std::vector<Lobe>& lobes) {
    const int h = int(state.range(0));
    const cv::Mat& env = env_at(h);
    const PrefilterChain chain(h, lobes);
    for (auto _ : state) benchmark::DoNotOptimize(chain.apply(env));
    if (h <= 128) error_counters(state, chain_error(chain, chain.apply(env), h));
    state.counters["taps_M"] = chain.taps() / 1e6;
    label(state);
}
void BM_PhongChain(benchmark::State& state) { chain_bench(state, default_phong_lobes()); }
BENCHMARK(BM_PhongChain) SIZES REPS;
void BM_GgxChain(benchmark::State& state) { chain_bench(state, default_ggx_lobes()); }
BENCHMARK(BM_GgxChain) SIZES REPS;

// The paper's chain: per level, the map at that level's size, three-axis radial blur.
void BM_PhongRadialBlurChain(benchmark::State& state) {
    const int h = int(state.range(0));
    const cv::Mat& env = env_at(h);
    const PrefilterChain chain(h, default_phong_lobes());
    auto run = [&] {
        std::vector<cv::Mat> out;
        for (size_t i = 0; i < chain.lobes().size(); ++i)
            out.push_back(radial_blur_3axis(envmap_resample(env, chain.level_height(int(i))), chain.lobes()[i]));
        return out;
    };
    for (auto _ : state) benchmark::DoNotOptimize(run());
    if (h <= 128) error_counters(state, chain_error(chain, run(), h));
    label(state);
}
BENCHMARK(BM_PhongRadialBlurChain) SIZES REPS;

void BM_PhongBruteForceChain(benchmark::State& state) {
    const int h = int(state.range(0));
    const cv::Mat& env = env_at(h);
    const PrefilterChain chain(h, default_phong_lobes());
    for (auto _ : state)
        for (size_t i = 0; i < chain.lobes().size(); ++i)
            benchmark::DoNotOptimize(prefilter_brute_force(env, chain.lobes()[i], chain.level_height(int(i)), 1));
    label(state);
}
BENCHMARK(BM_PhongBruteForceChain)->Arg(32)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

// ---- lights: dir_err_deg is the brightest light against the full-resolution cluster
// centroid; split_err the energy split (lights + ambient vs the whole map's irradiance).
void lights_bench(benchmark::State& state, LightMethod method) {
    const cv::Mat& env = env_at(int(state.range(0)));
    LightOptions o;
    o.method = method;
    for (auto _ : state) benchmark::DoNotOptimize(extract_lights(env, o));
    const LightExtraction x = extract_lights(env, o);
    const DominantLight truth = find_dominant_light(full());
    state.counters["dir_err_deg"] = x.lights.empty() ? -1 : rad2deg(angle_between(x.lights[0].direction, truth.direction));
    state.counters["lights"] = double(x.lights.size());
    cv::Mat sum = irradiance_brute_force(envmap_resample(x.ambient, std::min(64, env.rows)), 16, 0);
    for (int v = 0; v < sum.rows; ++v)
        for (int u = 0; u < sum.cols; ++u) {
            const cv::Vec3d e = lights_irradiance(x.lights, envmap_direction(u, v, sum.cols, sum.rows));
            sum.at<cv::Vec3f>(v, u) += cv::Vec3f(float(e[0]), float(e[1]), float(e[2]));
        }
    state.counters["split_err"] = map_error(sum, irradiance_brute_force(env_at(std::min(64, env.rows)), 16, 0)).mean;
    label(state);
}
void BM_LightsPaper(benchmark::State& state) { lights_bench(state, LightMethod::Paper); }
void BM_LightsMedianCut(benchmark::State& state) { lights_bench(state, LightMethod::MedianCut); }
void BM_LightsAdaptive(benchmark::State& state) { lights_bench(state, LightMethod::Adaptive); }
BENCHMARK(BM_LightsPaper) SIZES REPS;
BENCHMARK(BM_LightsMedianCut) SIZES REPS;
BENCHMARK(BM_LightsAdaptive) SIZES REPS;

}  // namespace

BENCHMARK_MAIN();
