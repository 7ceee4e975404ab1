#include "lighting/sh.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"

namespace pt {

std::array<double, 9> sh9_basis(const Vec3& d) {
    const double x = d[0], y = d[1], z = d[2];
    return {0.282095,
            0.488603 * y, 0.488603 * z, 0.488603 * x,
            1.092548 * x * y, 1.092548 * y * z, 0.315392 * (3 * z * z - 1), 1.092548 * x * z,
            0.546274 * (x * x - y * y)};
}

Sh9 sh9_project(const cv::Mat& env, const cv::Mat& weights) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows, "sh9_project: env must be RGB float, width 2 x height");
    const bool weighted = !weights.empty();
    require(!weighted || (weights.type() == CV_32F && weights.size() == env.size()),
            "sh9_project: weights must be 1-channel float of the map's size");
    Sh9 sh{};
    double covered = 0;
    for (int v = 0; v < env.rows; ++v) {
        const double omega = envmap_texel_solid_angle(v, env.cols, env.rows);
        const cv::Vec3f* row = env.ptr<cv::Vec3f>(v);
        const float* wrow = weighted ? weights.ptr<float>(v) : nullptr;
        for (int u = 0; u < env.cols; ++u) {
            const double w = omega * (wrow ? (wrow[u] > 0 ? 1.0 : 0.0) : 1.0);
            if (w == 0) continue;
            covered += w;
            const auto y = sh9_basis(envmap_direction(u, v, env.cols, env.rows));
            const cv::Vec3d L(row[u][0], row[u][1], row[u][2]);
            for (int k = 0; k < 9; ++k) sh[k] += L * (y[k] * w);
        }
    }
    if (weighted) {
        require(covered > 0, "sh9_project: every texel has zero weight");
        for (auto& c : sh) c *= 4 * kPi / covered;
    }
    return sh;
}

cv::Vec3d sh9_irradiance(const Sh9& sh, const Vec3& n) {
    static const double A[9] = {kPi, 2 * kPi / 3, 2 * kPi / 3, 2 * kPi / 3, kPi / 4, kPi / 4, kPi / 4, kPi / 4, kPi / 4};
    const auto y = sh9_basis(n);
    cv::Vec3d e(0, 0, 0);
    for (int k = 0; k < 9; ++k) e += sh[k] * (A[k] * y[k]);
    return e;
}

double luminance(const cv::Vec3d& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

DominantLight find_dominant_light(const cv::Mat& env, double cone_deg, double threshold) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows, "find_dominant_light: env must be RGB float, width 2 x height");
    // The brightest texel by radiance: a sun is far brighter per steradian than anything else.
    double best = -1;
    cv::Point best_at;
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) {
            const cv::Vec3f c = env.at<cv::Vec3f>(v, u);
            const double l = luminance(cv::Vec3d(c[0], c[1], c[2]));
            if (l > best) best = l, best_at = {u, v};
        }
    const Vec3 peak = envmap_direction(best_at.x, best_at.y, env.cols, env.rows);
    const double cos_cone = std::cos(deg2rad(cone_deg));
    DominantLight light;
    Vec3 sum(0, 0, 0);
    for (int v = 0; v < env.rows; ++v) {
        const double omega = envmap_texel_solid_angle(v, env.cols, env.rows);
        for (int u = 0; u < env.cols; ++u) {
            const Vec3 d = envmap_direction(u, v, env.cols, env.rows);
            if (d.dot(peak) < cos_cone) continue;
            const cv::Vec3f c = env.at<cv::Vec3f>(v, u);
            const cv::Vec3d L(c[0], c[1], c[2]);
            if (luminance(L) < threshold * best) continue;
            light.irradiance += L * omega;
            light.solid_angle_sr += omega;
            sum += d * (luminance(L) * omega);
        }
    }
    light.direction = normalized(sum);
    return light;
}

}  // namespace pt
