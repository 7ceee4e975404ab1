#include "core/envmap.hpp"
#include "core/error.hpp"

#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cmath>

namespace pt {

Vec3 envmap_direction(double u, double v, int width, int height) {
    const double theta = kPi * (v + 0.5) / height;
    const double phi = 2.0 * kPi * (u + 0.5) / width;
    return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

cv::Point2d envmap_texel(const Vec3& d, int width, int height) {
    const double theta = std::acos(std::clamp(d[2] / cv::norm(d), -1.0, 1.0));
    double phi = std::atan2(d[1], d[0]);
    if (phi < 0) phi += 2.0 * kPi;
    return {phi / (2.0 * kPi) * width, theta / kPi * height};
}

double envmap_texel_solid_angle(int v, int width, int height) {
    const double t0 = kPi * v / height, t1 = kPi * (v + 1) / height;
    return (2.0 * kPi / width) * (std::cos(t0) - std::cos(t1));
}

// Per-row solid angles as a CV_32F column broadcast to the map's width.
static cv::Mat solid_angle_image(int width, int height) {
    cv::Mat omega(height, width, CV_32F);
    for (int v = 0; v < height; ++v) omega.row(v).setTo(envmap_texel_solid_angle(v, width, height));
    return omega;
}

cv::Mat envmap_resample(const cv::Mat& env, int height) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows, "envmap_resample: not an RGB float map of width 2 x height");
    require(height >= 1, "envmap_resample: height must be >= 1");
    if (height == env.rows) return env.clone();
    const cv::Size target(2 * height, height);
    const cv::Mat omega = solid_angle_image(env.cols, env.rows);
    cv::Mat omega3, weighted;
    cv::merge(std::vector<cv::Mat>{omega, omega, omega}, omega3);
    cv::multiply(env, omega3, weighted);
    cv::Mat weighted_small, omega_small;
    // INTER_AREA is an exact box filter for integer ratios; LINEAR when upsampling.
    const int interp = height < env.rows ? cv::INTER_AREA : cv::INTER_LINEAR;
    cv::resize(weighted, weighted_small, target, 0, 0, interp);
    cv::resize(omega3, omega_small, target, 0, 0, interp);
    cv::Mat out;
    cv::divide(weighted_small, omega_small, out);
    return out;
}

EnvPyramid::EnvPyramid(const cv::Mat& env) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows && env.rows >= 1,
            "EnvPyramid: not an RGB float map of width 2 x height");
    levels_.push_back(env);
    while (levels_.back().rows >= 2) levels_.push_back(envmap_resample(levels_.back(), levels_.back().rows / 2));
}

cv::Vec3f EnvPyramid::sample_level(const Vec3& d, int level) const {
    return envmap_bilinear(levels_[std::clamp(level, 0, levels() - 1)], d);
}

cv::Vec3f envmap_bilinear(const cv::Mat& m, const Vec3& d) {
    const cv::Point2d t = envmap_texel(d, m.cols, m.rows);
    const double x = t.x - 0.5, y = std::clamp(t.y - 0.5, 0.0, m.rows - 1.0);
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    const int y1 = std::min(y0 + 1, m.rows - 1);
    const int xa = ((x0 % m.cols) + m.cols) % m.cols, xb = (xa + 1) % m.cols;
    const cv::Vec3f* r0 = m.ptr<cv::Vec3f>(y0);
    const cv::Vec3f* r1 = m.ptr<cv::Vec3f>(y1);
    const float wx = static_cast<float>(fx), wy = static_cast<float>(fy);
    return (r0[xa] * (1 - wx) + r0[xb] * wx) * (1 - wy) + (r1[xa] * (1 - wx) + r1[xb] * wx) * wy;
}

cv::Vec3f EnvPyramid::sample(const Vec3& d, double footprint_rad) const {
    const double texel0 = kPi / levels_[0].rows;
    const double lod = std::clamp(std::log2(std::max(footprint_rad, 1e-12) / texel0), 0.0, levels() - 1.0);
    const int l0 = static_cast<int>(lod);
    const float f = static_cast<float>(lod - l0);
    if (f <= 0.0f || l0 + 1 >= levels()) return sample_level(d, l0);
    return sample_level(d, l0) * (1 - f) + sample_level(d, l0 + 1) * f;
}

}  // namespace pt
