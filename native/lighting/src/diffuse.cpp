#include "lighting/prefilter.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"

#include <algorithm>
#include <cmath>

namespace pt {

MapError map_error(const cv::Mat& a, const cv::Mat& ref) {
    require(a.type() == CV_32FC3 && ref.type() == CV_32FC3 && a.size() == ref.size() && ref.cols == 2 * ref.rows,
            "map_error: maps must be RGB float equirect maps of the same size");
    double sw = 0, sref = 0, sdiff = 0, max_abs = 0;
    for (int v = 0; v < ref.rows; ++v) {
        const double omega = envmap_texel_solid_angle(v, ref.cols, ref.rows);
        for (int u = 0; u < ref.cols; ++u) {
            const cv::Vec3f x = a.at<cv::Vec3f>(v, u), y = ref.at<cv::Vec3f>(v, u);
            const double ly = luminance({y[0], y[1], y[2]}), d = std::abs(luminance({x[0], x[1], x[2]}) - ly);
            sw += omega, sref += ly * omega, sdiff += d * omega;
            max_abs = std::max(max_abs, d);
        }
    }
    MapError e;
    const double mean = sref / sw;
    require(mean > 0, "map_error: the reference is black");
    e.mean = sdiff / sw / mean;
    e.max = max_abs / mean;
    for (int v = 0; v < ref.rows; ++v)
        for (int u = 0; u < ref.cols; ++u) {
            const cv::Vec3f x = a.at<cv::Vec3f>(v, u), y = ref.at<cv::Vec3f>(v, u);
            const double ly = luminance({y[0], y[1], y[2]});
            if (ly > 1e-3 * mean) e.max_rel = std::max(e.max_rel, std::abs(luminance({x[0], x[1], x[2]}) - ly) / ly);
        }
    return e;
}

cv::Mat irradiance_brute_force(const cv::Mat& env, int out_height, int threads) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows, "irradiance_brute_force: env must be RGB float, width 2 x height");
    require(out_height >= 1, "irradiance_brute_force: out_height must be >= 1");
    // Flat arrays of direction and L omega.
    const size_t n = env.total();
    std::vector<float> x(n), y(n), z(n), r(n), g(n), b(n);
    size_t i = 0;
    for (int v = 0; v < env.rows; ++v) {
        const double omega = envmap_texel_solid_angle(v, env.cols, env.rows);
        for (int u = 0; u < env.cols; ++u, ++i) {
            const Vec3 d = envmap_direction(u, v, env.cols, env.rows);
            const cv::Vec3f L = env.at<cv::Vec3f>(v, u);
            x[i] = float(d[0]), y[i] = float(d[1]), z[i] = float(d[2]);
            r[i] = float(L[0] * omega), g[i] = float(L[1] * omega), b[i] = float(L[2] * omega);
        }
    }
    const int W = 2 * out_height, H = out_height;
    cv::Mat out(H, W, CV_32FC3);
    parallel_for(H, threads, [&](int v0, int v1) {
        for (int v = v0; v < v1; ++v)
            for (int u = 0; u < W; ++u) {
                const Vec3 nd = envmap_direction(u, v, W, H);
                const float nx = float(nd[0]), ny = float(nd[1]), nz = float(nd[2]);
                double er = 0, eg = 0, eb = 0;
                for (size_t k = 0; k < n; ++k) {
                    const float c = std::max(0.0f, nx * x[k] + ny * y[k] + nz * z[k]);
                    er += c * r[k], eg += c * g[k], eb += c * b[k];
                }
                out.at<cv::Vec3f>(v, u) = cv::Vec3f(float(er), float(eg), float(eb));
            }
    });
    return out;
}

cv::Mat irradiance_downscale_blur(const cv::Mat& env, int out_height, int small_height, int steps) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows, "irradiance_downscale_blur: env must be RGB float, width 2 x height");
    require(out_height >= 1 && small_height >= 2, "irradiance_downscale_blur: heights must be >= 1 (out), >= 2 (small)");
    const cv::Mat small = envmap_resample(env, std::min(small_height, env.rows));
    // The cosine-weighted mean over the hemisphere, times pi, is the irradiance.
    const cv::Mat blurred = radial_blur_3axis(small, phong_lobe(1), steps);
    cv::Mat out(out_height, 2 * out_height, CV_32FC3);
    for (int v = 0; v < out.rows; ++v)
        for (int u = 0; u < out.cols; ++u)
            out.at<cv::Vec3f>(v, u) = envmap_bilinear(blurred, envmap_direction(u, v, out.cols, out.rows)) * float(kPi);
    return out;
}

cv::Mat irradiance_sh(const cv::Mat& env, int order, int out_height) {
    return sh_irradiance_map(sh_project(env, order), out_height);
}

ShOrderChoice sh_order_for_budget(const cv::Mat& env, const cv::Mat& reference, double mean_budget) {
    require(mean_budget > 0, "sh_order_for_budget: budget must be > 0");
    ShOrderChoice choice;
    for (int order : {1, 2, 4, 6, 8}) {
        choice.order = order;
        choice.error = map_error(irradiance_sh(env, order, reference.rows), reference);
        if (choice.error.mean <= mean_budget) {
            choice.met = true;
            break;
        }
    }
    return choice;
}

}  // namespace pt
