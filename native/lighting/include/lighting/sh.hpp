#pragma once
// Real spherical harmonics up to l = 2 (Ramamoorthi and Hanrahan's irradiance environment
// maps): order (0,0) (1,-1) (1,0) (1,1) (2,-2) (2,-1) (2,0) (2,1) (2,2), Y00 = 0.282095.
#include "core/math.hpp"
#include <array>
#include <opencv2/core.hpp>

namespace pt {

using Sh9 = std::array<cv::Vec3d, 9>;

std::array<double, 9> sh9_basis(const Vec3& d);
// Radiance of the map projected on the basis. With `weights` (CV_32F, same size), texels of
// zero weight do not count and the rest are renormalised to the full sphere.
Sh9 sh9_project(const cv::Mat& env, const cv::Mat& weights = cv::Mat());
// Irradiance E(n) = sum A_l L_lm Y_lm(n), A = pi, 2pi/3, pi/4.
cv::Vec3d sh9_irradiance(const Sh9& sh, const Vec3& n);

// The brightest compact light of a map: direction (unit, toward the light), the irradiance
// it alone gives a surface facing it, and its solid angle.
struct DominantLight {
    Vec3 direction;
    cv::Vec3d irradiance;
    double solid_angle_sr = 0;
};
// Light = the texels within `cone_deg` of the brightest texel that are brighter than
// `threshold` x its luminance.
DominantLight find_dominant_light(const cv::Mat& env, double cone_deg = 4.0, double threshold = 0.05);

double luminance(const cv::Vec3d& rgb);  // Rec. 709 weights

}  // namespace pt
