#pragma once
// Pre-convolution of a world map for diffuse and glossy shading (paper sections 2.1, 2.2,
// 3.2.2, 3.2.3): each filter as the paper does it, a faster or more exact one, and the
// brute-force reference. All filtering is in direction space with solid-angle weights; no
// plain 2D blur of the equirect map.
#include "core/envmap.hpp"
#include "lighting/sh.hpp"

#include <memory>
#include <vector>

namespace pt {

// ---- error of a map against a reference of the same size (luminance, solid-angle weighted)
struct MapError {
    double mean = 0;      // mean |a - ref| / mean ref
    double max = 0;       // max |a - ref| / mean ref
    double max_rel = 0;   // max |a - ref| / ref (per texel, where ref > 1e-3 mean)
};
MapError map_error(const cv::Mat& approx, const cv::Mat& reference);

// ---- diffuse
// Reference: per output texel, the sum over all input texels of L cos+ omega (threads: 0 all).
cv::Mat irradiance_brute_force(const cv::Mat& env, int out_height, int threads = 0);
// The paper's baseline: the map downscaled (solid-angle box filter) to `small_height` rows,
// blurred by the three-axis radial blur with a cosine kernel over +-90 degrees, times pi,
// and sampled back at `out_height` rows.
cv::Mat irradiance_downscale_blur(const cv::Mat& env, int out_height, int small_height = 16, int steps = 16);
// Irradiance map from SH of `order` (the fast path).
cv::Mat irradiance_sh(const cv::Mat& env, int order, int out_height);

// The lowest SH order (1, 2, 4, 6 or 8: odd orders above 1 add nothing to irradiance) whose
// irradiance map is within `mean_budget` mean error of `reference` (irradiance_brute_force
// of the same map); kMaxShOrder when none is.
struct ShOrderChoice {
    int order = 2;
    MapError error;
    bool met = false;
};
ShOrderChoice sh_order_for_budget(const cv::Mat& env, const cv::Mat& reference, double mean_budget = 0.01);

// ---- glossy
// An isotropic lobe around the reflection direction R: weight of a direction at cos angle c.
struct Lobe {
    enum class Kind { Phong, Ggx };
    Kind kind = Kind::Phong;
    double param = 64;  // Phong shininess n, or GGX roughness (alpha = roughness^2)
    double weight(double cos_angle) const;
    double width_rad() const;    // about one standard deviation of the lobe
    double support_rad() const;  // weights beyond it are < 1e-3 (GGX 1e-4) of the peak: dropped
};
Lobe phong_lobe(double shininess);  // cos^n, normalised (n+1)/(2 pi)
// Split-sum prefiltered radiance with n = v = R: weight D_ggx(h) (n.l), h = (R + l)/|R + l|.
Lobe ggx_lobe(double roughness);

// Reference: per output texel, sum over all input texels of w L omega / sum w omega.
cv::Mat prefilter_brute_force(const cv::Mat& env, const Lobe& lobe, int out_height, int threads = 0);

// The paper's three-axis radial blur (section 3.2.2): the map averaged over `steps`
// rotations about x, then y, then z, each weighted by the lobe at the rotation angle.
cv::Mat radial_blur_3axis(const cv::Mat& env, const Lobe& lobe, int steps = 16);

// A chain of prefiltered levels, one per lobe. Each level has its own resolution (texel about
// the lobe's width; source level from the energy-conserving EnvPyramid at half that) and is an
// exact quadrature of the lobe over the source texels: per output row, a table of taps (source
// row, column offset, w omega) that azimuthal symmetry shares along the row. The tables are
// built once per (input size, lobes); apply() only multiplies and adds.
struct ChainOptions {
    double out_texels_per_width = 1.0;  // output texel ~ width / this
    double src_texels_per_width = 1.25;  // source texel <= width / this
    int min_src_height = 32;
    int max_out_height = 64;
    // Texels holding >= hot_share of the map's energy (at most hot_texels of them) are
    // filtered as points at their energy centroid from the finest level.
    int hot_texels = 16;
    double hot_share = 0.002;
    int threads = 1;
};
class PrefilterChain {
public:
    PrefilterChain(int env_height, std::vector<Lobe> lobes, const ChainOptions& options = {});
    ~PrefilterChain();
    // env: `env_height` rows. Returns one map per lobe.
    std::vector<cv::Mat> apply(const cv::Mat& env) const;
    std::vector<cv::Mat> apply(const EnvPyramid& pyramid) const;
    int level_height(int i) const;
    int source_height(int i) const;
    size_t taps() const;  // total taps of all tables (the cost)
    const std::vector<Lobe>& lobes() const { return lobes_; }

private:
    struct Level;
    static void add_point(cv::Mat& level, const Level& L, const Vec3& d, const cv::Vec3d& energy);
    int env_height_;
    std::vector<Lobe> lobes_;
    ChainOptions options_;
    std::vector<std::unique_ptr<Level>> levels_;
};

// The shininess and roughness lists of the default chains.
std::vector<Lobe> default_phong_lobes();  // n = 4, 16, 64, 256, 1024
std::vector<Lobe> default_ggx_lobes();    // roughness 0.25, 0.5, 0.75, 1

}  // namespace pt
