// HDR merging, single-threaded, on full 1280x720 studio brackets (5 exposures): ours in image
// space and in direction space against OpenCV's MergeDebevec, MergeRobertson and MergeMertens
// (display only), and the response calibrations. Before the timings, the accuracy tables
// (radiance error against the studio's truth; LDR-only against HDR on three real HDRIs).
// Google Benchmark; report medians (repetitions), since these machines are shared.
#include "core/envmap.hpp"
#include "fixtures.hpp"
#include "hdr/hdr.hpp"
#include "lighting/sh.hpp"
#include "studio/studio.hpp"
#include "unwrap/unwrap.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/photo.hpp>
#include <algorithm>
#include <cstdio>

using namespace pt;

namespace {

const std::vector<double> kStops = {1.0 / 256, 1.0 / 32, 1.0 / 4, 1.0, 4.0};
constexpr int kEnvHeight = 128;

struct Bench {
    std::unique_ptr<Studio> studio;
    Pose pose;
    cv::Mat radiance;
    std::vector<Exposure> bracket;
    std::vector<cv::Mat> images;  // the frames as OpenCV wants them
    std::vector<float> times;
    cv::Mat cv_curve;  // the true inverse response, OpenCV's layout
    Response response;
};

const Bench& bench(const std::string& hdri = "sunset") {
    static std::map<std::string, std::unique_ptr<Bench>> cache;
    auto& b = cache[hdri];
    if (b) return *b;
    b = std::make_unique<Bench>();
    StudioOptions o;
    o.hdri_path = fixtures::hdri(hdri);
    o.supersampling = 2;
    o.threads = 0;  // rendering the truth is not what is timed
    b->studio = std::make_unique<Studio>(o, CameraModel::pinhole_from_fov(1280, 720, 60));
    b->pose = orbit_poses(o.rig, SequenceOptions())[0];
    b->radiance = b->studio->render_radiance(b->pose);
    const double t0 = b->studio->suggested_exposure();
    for (size_t i = 0; i < kStops.size(); ++i) {
        b->bracket.push_back({b->studio->film(b->radiance, t0 * kStops[i], 101 + i), t0 * kStops[i], 1.0});
        b->images.push_back(b->bracket.back().frame);
        b->times.push_back(static_cast<float>(t0 * kStops[i]));
    }
    b->response = o.response;
    const auto lut = b->response.inverse_lut();
    b->cv_curve = cv::Mat(256, 1, CV_32FC3);
    for (int z = 0; z < 256; ++z) b->cv_curve.at<cv::Vec3f>(z) = cv::Vec3f(lut[z], lut[z], lut[z]);
    return *b;
}

MergeOptions single_thread() {
    MergeOptions m;
    m.threads = 1;
    return m;
}

DirectionMergeResult direction_merge(const Bench& b) {
    DirectionMergeOptions d;
    d.env_height = kEnvHeight;
    d.merge = single_thread();
    return merge_directions(b.bracket, std::vector<Pose>(b.bracket.size(), b.pose), b.studio->camera(), b.studio->options().rig,
                            b.response, d);
}

double pct(std::vector<double> v, double p) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

// Relative errors per channel in the sphere (well inside the rim) and on the sun (the sphere's
// pixels brighter than 10% of its brightest), over radiance the bracket measures.
void image_errors(const Bench& b, const cv::Mat& merged, std::vector<double>& sphere, std::vector<double>& sun) {
    const RayGrid rays(b.studio->camera());
    const Rig& rig = b.studio->options().rig;
    const Vec3 C = b.pose.camera_center_m();
    double peak = 0;
    cv::Mat mask(merged.size(), CV_8U, cv::Scalar(0));
    for (int y = 0; y < mask.rows; ++y)
        for (int x = 0; x < mask.cols; ++x) {
            const Vec3 d = b.pose.R.t() * rays.ray(x, y), w = rig.sphere_center_m - C;
            if (w.dot(d) > 0 && cv::norm(w - d * w.dot(d)) < 0.97 * rig.sphere_radius_m) {
                mask.at<uint8_t>(y, x) = 1;
                peak = std::max(peak, luminance(cv::Vec3d(b.radiance.at<cv::Vec3f>(y, x))));
            }
        }
    const double floor = 0.02 / b.bracket.back().exposure_s;
    for (int y = 0; y < mask.rows; ++y)
        for (int x = 0; x < mask.cols; ++x) {
            if (!mask.at<uint8_t>(y, x)) continue;
            const cv::Vec3f t = b.radiance.at<cv::Vec3f>(y, x), m = merged.at<cv::Vec3f>(y, x);
            const bool on_sun = luminance(cv::Vec3d(t)) > 0.1 * peak;
            for (int c = 0; c < 3; ++c) {
                if (t[c] <= floor) continue;
                const double e = std::fabs(m[c] / t[c] - 1);
                sphere.push_back(e);
                if (on_sun) sun.push_back(e);
            }
        }
}

// Relative errors of a world map against the truth over well-seen texels.
std::vector<double> map_errors(const Bench& b, const cv::Mat& env, const cv::Mat& conf) {
    const cv::Mat truth = b.studio->truth_environment(env.rows);
    double best = 0;
    cv::minMaxLoc(conf, nullptr, &best);
    const double floor = 0.02 / b.bracket.back().exposure_s;
    std::vector<double> err;
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) {
            if (conf.at<float>(v, u) < 0.5 * best) continue;
            for (int c = 0; c < 3; ++c) {
                const float t = truth.at<cv::Vec3f>(v, u)[c];
                if (t > floor) err.push_back(std::fabs(env.at<cv::Vec3f>(v, u)[c] / t - 1));
            }
        }
    return err;
}

void accuracy_tables() {
    const Bench& b = bench();
    std::printf("\n== radiance error against the truth, sunset, 1280x720, 5 exposures (%.4g .. %.4g s), sRGB ==\n",
                b.bracket.front().exposure_s, b.bracket.back().exposure_s);
    std::printf("%-26s %14s %14s %14s\n", "merge", "sphere median", "sphere p95", "sun median");
    auto row = [&](const char* name, const cv::Mat& merged) {
        std::vector<double> sphere, sun;
        image_errors(b, merged, sphere, sun);
        std::printf("%-26s %14.4f %14.4f %14.4f\n", name, pct(sphere, 0.5), pct(sphere, 0.95), pct(sun, 0.5));
    };
    const MergeResult ours = merge_image(b.bracket, b.response, single_thread());
    row("ours (image space)", ours.radiance);
    MergeOptions hat_only = single_thread();
    hat_only.exposure_weighting = false;
    row("ours, hat only", merge_image(b.bracket, b.response, hat_only).radiance);
    cv::Mat deb, rob;
    cv::createMergeDebevec()->process(b.images, deb, b.times, b.cv_curve);
    row("OpenCV MergeDebevec", deb);
    cv::createMergeRobertson()->process(b.images, rob, b.times, b.cv_curve);
    row("OpenCV MergeRobertson", rob);
    std::printf("%-26s %14s %14s %14s\n", "OpenCV MergeMertens", "display only", "-", "-");

    std::printf("\n== world map (%dx%d) against the truth, same bracket, static camera ==\n", 2 * kEnvHeight, kEnvHeight);
    UnwrapOptions u;
    u.env_height = kEnvHeight;
    u.threads = 1;
    const DirectionMergeResult dm = direction_merge(b);
    const auto e_dir = map_errors(b, dm.env, dm.confidence);
    const UnwrapResult ud = unwrap_radiance(deb, b.studio->camera(), b.studio->options().rig, b.pose, u);
    const auto e_deb = map_errors(b, ud.env, ud.confidence);
    const UnwrapResult uo = unwrap_radiance(ours.radiance, b.studio->camera(), b.studio->options().rig, b.pose, u);
    const auto e_ours = map_errors(b, uo.env, uo.confidence);
    std::printf("%-40s %10s %10s\n", "", "median", "p95");
    std::printf("%-40s %10.4f %10.4f\n", "ours, direction space", pct(e_dir, 0.5), pct(e_dir, 0.95));
    std::printf("%-40s %10.4f %10.4f\n", "ours image space, then unwrap", pct(e_ours, 0.5), pct(e_ours, 0.95));
    std::printf("%-40s %10.4f %10.4f\n", "OpenCV MergeDebevec, then unwrap", pct(e_deb, 0.5), pct(e_deb, 0.95));

    // The same exposures while the camera sweeps 12 degrees: image-space merges ghost.
    {
        SequenceOptions seq;
        seq.frame_count = static_cast<int>(kStops.size());
        seq.orbit_sweep_deg = 12;
        const std::vector<Pose> poses = orbit_poses(b.studio->options().rig, seq);
        std::vector<Exposure> moving;
        std::vector<cv::Mat> images;
        for (size_t i = 0; i < kStops.size(); ++i) {
            moving.push_back({b.studio->film(b.studio->render_radiance(poses[i]), b.bracket[i].exposure_s, 201 + i), b.bracket[i].exposure_s, 1.0});
            images.push_back(moving.back().frame);
        }
        DirectionMergeOptions d;
        d.env_height = kEnvHeight;
        d.merge = single_thread();
        const DirectionMergeResult mm = merge_directions(moving, poses, b.studio->camera(), b.studio->options().rig, b.response, d);
        const auto m_dir = map_errors(b, mm.env, mm.confidence);
        const Pose& mid = poses[poses.size() / 2];
        const UnwrapResult mo = unwrap_radiance(merge_image(moving, b.response, single_thread()).radiance, b.studio->camera(),
                                                b.studio->options().rig, mid, u);
        const auto m_ours = map_errors(b, mo.env, mo.confidence);
        cv::Mat mdeb;
        cv::createMergeDebevec()->process(images, mdeb, b.times, b.cv_curve);
        const UnwrapResult md = unwrap_radiance(mdeb, b.studio->camera(), b.studio->options().rig, mid, u);
        const auto m_deb = map_errors(b, md.env, md.confidence);
        std::printf("moving camera (12 deg sweep over the bracket):\n");
        std::printf("%-40s %10.4f %10.4f\n", "ours, direction space", pct(m_dir, 0.5), pct(m_dir, 0.95));
        std::printf("%-40s %10.4f %10.4f\n", "ours image space, unwrap at mid pose", pct(m_ours, 0.5), pct(m_ours, 0.95));
        std::printf("%-40s %10.4f %10.4f\n", "OpenCV MergeDebevec, unwrap at mid pose", pct(m_deb, 0.5), pct(m_deb, 0.95));
    }

    std::printf("\n== LDR only (one exposure, the studio's suggestion) against HDR (the 5-exposure bracket, direction space) ==\n");
    std::printf("light = the dominant light's irradiance; sky = irradiance of the upper hemisphere on the table;\n"
                "shadow = the light's share of the table's irradiance (how dark the sphere's shadow is). got / truth:\n");
    std::printf("%-10s %10s %10s %10s | %10s %10s %10s | %s\n", "hdri", "LDR light", "LDR sky", "LDR shadow", "HDR light", "HDR sky",
                "HDR shadow", "clipped light from the table shadow");
    for (const char* name : {"sunrise", "sunset", "interior"}) {
        const Bench& h = bench(name);
        // The truth at the map's resolution, so the light's cone holds the same texels.
        const cv::Mat truth_env = h.studio->truth_environment(kEnvHeight);
        const DominantLight truth = find_dominant_light(truth_env);
        auto table = [&](const cv::Mat& env, const cv::Mat& conf) {
            // Irradiance on the +z table from the seen part of the upper hemisphere, renormalised.
            double e = 0, seen = 0, all = 0;
            for (int v = 0; v < env.rows / 2; ++v) {
                const double w = envmap_texel_solid_angle(v, env.cols, env.rows) * std::cos(kPi * (v + 0.5) / env.rows);
                for (int x = 0; x < env.cols; ++x) {
                    all += w;
                    if (!conf.empty() && conf.at<float>(v, x) <= 0) continue;
                    e += luminance(cv::Vec3d(env.at<cv::Vec3f>(v, x))) * w;
                    seen += w;
                }
            }
            return seen > 0 ? e * all / seen : 0.0;
        };
        auto light = [&](const cv::Mat& env) { return find_dominant_light(env); };
        const double sky_truth = table(truth_env, cv::Mat());
        const double share_truth = luminance(truth.irradiance) * truth.direction[2] / sky_truth;
        // LDR: the exposure nearest the studio's suggestion (stop 1), sRGB, one unwrap.
        UnwrapOptions lu;
        lu.env_height = kEnvHeight;
        lu.exposure_s = h.bracket[3].exposure_s;
        lu.threads = 1;
        const UnwrapResult ldr = unwrap(h.bracket[3].frame, h.studio->camera(), h.studio->options().rig, h.pose, lu);
        const DirectionMergeResult hdr = direction_merge(h);
        auto report = [&](const cv::Mat& env, const cv::Mat& conf, double out[3]) {
            const DominantLight l = light(env);
            const double sky = table(env, conf);
            out[0] = luminance(l.irradiance) / luminance(truth.irradiance);
            out[1] = sky / sky_truth;
            out[2] = (luminance(l.irradiance) * l.direction[2] / sky) / share_truth;
        };
        double a[3], c[3];
        report(ldr.env, ldr.confidence, a);
        report(hdr.env, hdr.confidence, c);
        // Where the light clips even at the shortest exposure: its bound, and the table's shadow.
        std::string recovered = "none clipped";
        const auto clipped = find_clipped_lights(hdr.env, hdr.clipped, hdr.confidence);
        if (!clipped.empty()) {
            const MergeResult image = merge_image(h.bracket, h.response, single_thread());
            const auto shadows = recover_from_shadows(clipped, hdr, image, h.studio->camera(), h.studio->options().rig, h.pose);
            // The clipped light nearest the true dominant light, against the truth of its texels.
            size_t k = 0;
            for (size_t j = 1; j < clipped.size(); ++j)
                if (angle_between(clipped[j].direction, truth.direction) < angle_between(clipped[k].direction, truth.direction)) k = j;
            const ClippedLight& l = clipped[k];
            const ShadowRecovery& r = shadows[k];
            const double radius = std::sqrt(l.solid_angle_sr / kPi) + 2 * kPi / kEnvHeight;
            double region = 0;
            for (int v = 0; v < kEnvHeight; ++v)
                for (int x = 0; x < 2 * kEnvHeight; ++x)
                    if (hdr.clipped.at<uint8_t>(v, x) &&
                        angle_between(envmap_direction(x, v, 2 * kEnvHeight, kEnvHeight), l.direction) <= radius)
                        region += luminance(cv::Vec3d(truth_env.at<cv::Vec3f>(v, x))) * envmap_texel_solid_angle(v, 2 * kEnvHeight, kEnvHeight);
            char buf[300];
            if (r.ok)
                std::snprintf(buf, sizeof buf, "bound %.3f; shadow %.3f (of its clipped texels' truth: bound %.3f, shadow %.3f)",
                              luminance(l.irradiance_lower_bound) / luminance(truth.irradiance), luminance(r.irradiance) / luminance(truth.irradiance),
                              luminance(l.irradiance_lower_bound) / region, luminance(r.irradiance) / region);
            else
                std::snprintf(buf, sizeof buf, "bound %.3f; shadow: %s", luminance(l.irradiance_lower_bound) / luminance(truth.irradiance), r.why.c_str());
            recovered = buf;
        }
        std::printf("%-10s %10.3f %10.3f %10.3f | %10.3f %10.3f %10.3f | %s\n", name, a[0], a[1], a[2], c[0], c[1], c[2], recovered.c_str());
    }
    std::printf("\n");
}

// ---------------------------------------------------------------- timings

void BM_MergeOursImage(benchmark::State& state) {
    const Bench& b = bench();
    for (auto _ : state) benchmark::DoNotOptimize(merge_image(b.bracket, b.response, single_thread()));
}
BENCHMARK(BM_MergeOursImage)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_MergeOursDirections(benchmark::State& state) {
    const Bench& b = bench();
    for (auto _ : state) benchmark::DoNotOptimize(direction_merge(b));
    state.SetLabel("5 unwraps + merge, env 256x128");
}
BENCHMARK(BM_MergeOursDirections)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_OpenCvMergeDebevec(benchmark::State& state) {
    const Bench& b = bench();
    auto m = cv::createMergeDebevec();
    cv::Mat out;
    for (auto _ : state) m->process(b.images, out, b.times, b.cv_curve);
}
BENCHMARK(BM_OpenCvMergeDebevec)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_OpenCvMergeRobertson(benchmark::State& state) {
    const Bench& b = bench();
    auto m = cv::createMergeRobertson();
    cv::Mat out;
    for (auto _ : state) m->process(b.images, out, b.times, b.cv_curve);
}
BENCHMARK(BM_OpenCvMergeRobertson)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_OpenCvMergeMertens(benchmark::State& state) {
    const Bench& b = bench();
    auto m = cv::createMergeMertens();
    cv::Mat out;
    for (auto _ : state) m->process(b.images, out);
    state.SetLabel("display only (no radiance)");
}
BENCHMARK(BM_OpenCvMergeMertens)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_CalibrateOurs(benchmark::State& state) {
    const Bench& b = bench();
    for (auto _ : state) benchmark::DoNotOptimize(calibrate_response(b.bracket));
}
BENCHMARK(BM_CalibrateOurs)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_OpenCvCalibrateDebevec(benchmark::State& state) {
    const Bench& b = bench();
    auto c = cv::createCalibrateDebevec();
    cv::Mat out;
    for (auto _ : state) c->process(b.images, out, b.times);
}
BENCHMARK(BM_OpenCvCalibrateDebevec)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_OpenCvCalibrateRobertson(benchmark::State& state) {
    const Bench& b = bench();
    auto c = cv::createCalibrateRobertson();
    cv::Mat out;
    for (auto _ : state) c->process(b.images, out, b.times);
}
BENCHMARK(BM_OpenCvCalibrateRobertson)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    accuracy_tables();
    cv::setNumThreads(0);  // OpenCV sequential too: every timing is single-threaded
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
