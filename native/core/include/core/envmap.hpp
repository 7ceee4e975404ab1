#pragma once
// The world environment map of docs/conventions.md: equirectangular in the marker frame, width =
// 2 x height, row 0 the zenith (+z), azimuth from +x toward +y, RGB float (CV_32FC3).
#include "core/math.hpp"
#include <opencv2/core.hpp>
#include <vector>

namespace pt {

// Direction of the centre of texel (u, v) of a W x H map.
Vec3 envmap_direction(double u, double v, int width, int height);
// Continuous texel coordinates (u, v) of a direction; texel centres at integer + 0.5.
cv::Point2d envmap_texel(const Vec3& d, int width, int height);
// Solid angle of one texel of row v, steradians.
double envmap_texel_solid_angle(int v, int width, int height);
// Bilinear sample of a map at direction d (wraps in azimuth, clamps at the poles).
cv::Vec3f envmap_bilinear(const cv::Mat& env, const Vec3& d);
// Solid-angle weighted downsample of a map to `height` rows (an exact box filter when the
// sizes divide).
cv::Mat envmap_resample(const cv::Mat& env, int height);

// A mip pyramid of an equirect map whose levels are solid-angle weighted means, so each
// level holds the same energy. Sampling with a footprint (the ray bundle's angular size)
// keeps a sun smaller than a pixel's footprint from being missed.
class EnvPyramid {
public:
    explicit EnvPyramid(const cv::Mat& env);
    // Mean radiance over a cone of angular size `footprint_rad` around direction d.
    cv::Vec3f sample(const Vec3& d, double footprint_rad) const;
    // Bilinear sample of one level (wraps in azimuth, clamps at the poles).
    cv::Vec3f sample_level(const Vec3& d, int level) const;
    int levels() const { return static_cast<int>(levels_.size()); }
    const cv::Mat& level(int i) const { return levels_[i]; }

private:
    std::vector<cv::Mat> levels_;
};

}  // namespace pt
