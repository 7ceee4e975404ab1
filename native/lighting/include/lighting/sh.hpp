#pragma once
// Real spherical harmonics (Ramamoorthi and Hanrahan's irradiance environment maps).
// Order l <= kMaxShOrder, coefficient index l*l + l + m, so the first nine are
// (0,0) (1,-1) (1,0) (1,1) (2,-2) (2,-1) (2,0) (2,1) (2,2), Y00 = 0.282095; m < 0 uses
// sin(|m| phi), m > 0 cos(m phi), no Condon-Shortley sign (Y11 = +0.488603 x).
#include "core/math.hpp"
#include <array>
#include <opencv2/core.hpp>
#include <vector>

namespace pt {

constexpr int kMaxShOrder = 8;
constexpr int sh_count(int order) { return (order + 1) * (order + 1); }

using Sh9 = std::array<cv::Vec3d, 9>;

// Radiance coefficients of one order (RGB per coefficient).
struct ShCoeffs {
    int order = 2;
    std::vector<cv::Vec3d> c;  // sh_count(order)
};

std::array<double, 9> sh9_basis(const Vec3& d);
// All sh_count(order) basis values at d into out.
void sh_basis(int order, const Vec3& d, double* out);

// Radiance of the map projected on the basis, by per-row tables (Legendre x solid angle)
// and per-row Fourier sums, so a 256x128 map costs about 15 multiply-adds per texel at
// order 2. With `weights` (CV_32F, same size), texels of zero weight do not count and the
// rest are renormalised to the full sphere.
ShCoeffs sh_project(const cv::Mat& env, int order, const cv::Mat& weights = cv::Mat());
Sh9 sh9_project(const cv::Mat& env, const cv::Mat& weights = cv::Mat());
Sh9 to_sh9(const ShCoeffs& sh);
ShCoeffs from_sh9(const Sh9& sh);

// The clamped-cosine convolution weights A_l (pi, 2pi/3, pi/4, 0, -pi/24, 0, pi/64, ...).
double sh_cosine_lobe(int l);
// Irradiance E(n) = sum A_l L_lm Y_lm(n).
cv::Vec3d sh9_irradiance(const Sh9& sh, const Vec3& n);
cv::Vec3d sh_irradiance(const ShCoeffs& sh, const Vec3& n);
// Radiance reconstructed from the coefficients (no convolution), e.g. to fill holes.
cv::Vec3d sh_radiance(const ShCoeffs& sh, const Vec3& d);
// The irradiance map (equirect, `height` rows) of the coefficients, row by row.
cv::Mat sh_irradiance_map(const ShCoeffs& sh, int height);
// The radiance the coefficients reconstruct, as a map.
cv::Mat sh_radiance_map(const ShCoeffs& sh, int height);

// The coefficients of the same function in a rotated frame: out(R d) = in(d).
ShCoeffs sh_rotate(const ShCoeffs& sh, const Mat3& R);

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
// The same on a measured map and its confidence (CV_32F, the map's size; a probe's or an
// unwrap's): texels below `min_confidence` take no part, neither as the peak nor in the light.
// A probe's rim texel seen once, grazing, in a short exposure (confidence ~0.02) can read a
// near-black code as a radiance brighter than a sun JPEG has smeared over a few pixels.
DominantLight find_dominant_light(const cv::Mat& env, const cv::Mat& confidence, double min_confidence, double cone_deg = 4.0,
                                  double threshold = 0.05);
constexpr double kDominantLightMinConfidence = 0.05;  // a texel's sure enough to be a light's (the sun's rim texels ~0.1)

double luminance(const cv::Vec3d& rgb);  // Rec. 709 weights

}  // namespace pt
