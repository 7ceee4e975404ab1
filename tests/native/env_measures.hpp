#pragma once
// Measures of environment maps shared by the suites that score an unwrap against the truth.
#include "core/envmap.hpp"
#include "lighting/sh.hpp"

#include <cmath>

namespace pt::fixtures {

// Energy (luminance x solid angle) within a cone of `cone_deg` around a direction.
inline double cone_energy(const cv::Mat& env, const Vec3& axis, double cone_deg) {
    double e = 0;
    const double c = std::cos(deg2rad(cone_deg));
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u)
            if (envmap_direction(u, v, env.cols, env.rows).dot(axis) >= c)
                e += luminance(cv::Vec3d(env.at<cv::Vec3f>(v, u))) * envmap_texel_solid_angle(v, env.cols, env.rows);
    return e;
}

// The sun's energy: a 3 degree cone around it, minus the same cone's sky at 6..9 degrees.
inline double sun_energy(const cv::Mat& env, const Vec3& sun) {
    const double ring = (cone_energy(env, sun, 9) - cone_energy(env, sun, 6)) / (std::cos(deg2rad(6)) - std::cos(deg2rad(9)));
    return cone_energy(env, sun, 3) - ring * (1 - std::cos(deg2rad(3)));
}

}  // namespace pt::fixtures
