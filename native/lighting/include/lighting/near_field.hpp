#pragma once
// Two spheres at known places: a light both balls see is triangulated. Its direction from each
// ball's centre differs by the parallax the baseline between the balls gives it; a distant light
// (a sun, a far window) has none. Each light stays directional unless its parallax is
// significant against the parallax its direction errors alone would give, and then it gets a
// position in M with a 1-sigma per axis, propagated from those direction errors.
#include "core/math.hpp"
#include "lighting/lights.hpp"

#include <opencv2/core.hpp>
#include <vector>

namespace pt {

struct NearFieldOptions {
    // A light's direction error (1-sigma per tangent axis): the centroid's quantisation over
    // the map's texels, a share of the light's own angular radius (its region's asymmetry)
    // and a floor for the pose and the sphere's centre.
    double direction_sigma_floor_deg = 0.25;
    double direction_sigma_radius_share = 0.1;
    // Positioned when the parallax exceeds this many of its sigma.
    double significance = 3;
    // A pair is one light when its rays meet within this many sigma out of the plane through
    // both centres and the first ball's direction (the epipolar plane) ...
    double match_gate_sigma = 4;
    // ... and its irradiance differs by at most this factor between the balls from the ratio of
    // inverse squared distances its triangulated position predicts (1 for a distant light);
    // clipped lights (lower bounds) skip this test. Measured: the lamp 1.18 off its predicted
    // ratio, fragments of the sunset's glow paired by chance 1.45.
    double max_irradiance_ratio = 1.3;
};

// The 1-sigma of a light's direction (radians, per tangent axis) from a map of map_height rows.
double light_direction_sigma(const Light& light, int map_height, const NearFieldOptions& options = {});

// Zeroes in `confidence` (CV_32F equirect in M) the directions in which a ball at self_center
// sees the other ball (a cone widened by its own radius: the mirror point is off its centre).
void mask_other_sphere(cv::Mat& confidence, const Vec3& self_center, double self_radius, const Vec3& other_center,
                       double other_radius);

// The geometry of one pair of directions (toward the same light from centres a and b).
struct Triangulation {
    double parallax_rad = 0;        // the in-plane angle between the rays; > 0 converging
    double out_of_plane_rad = 0;    // how far the rays miss each other, as an angle
    bool in_front = false;          // the closest point is ahead of both centres
    Vec3 position_m{0, 0, 0};       // midpoint of the rays' closest approach
    Vec3 position_sigma_m{0, 0, 0}; // from the directions' 1-sigma, per axis
};
Triangulation triangulate(const Vec3& center_a, const Vec3& dir_a, double sigma_a, const Vec3& center_b,
                          const Vec3& dir_b, double sigma_b);

// The lights of ball A (the rig's sphere) with their near-field evidence, paired greedily with
// the lights of ball B (its second_sphere) by how well their rays meet and their irradiance
// agrees. Unpaired lights keep seen_by_both = false (directional, nothing measured).
std::vector<Light> triangulate_lights(const std::vector<Light>& lights_a, const Vec3& center_a,
                                      const std::vector<Light>& lights_b, const Vec3& center_b, int map_height,
                                      const NearFieldOptions& options = {});

}  // namespace pt
