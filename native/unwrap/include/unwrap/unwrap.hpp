#pragma once
// Exact perspective unwrap of a mirror ball into the world environment map.
//
// For a texel direction d, the sphere point whose normal n bisects d and the direction u
// toward the camera reflects the camera's ray into d. n lies in the plane of d and the
// camera-to-centre axis a. There, with k = r / |C - S| and i the angle of incidence, the
// triangle camera-centre-point gives the angle of d from a in closed form,
//   gamma(i) = 2 i - asin(k sin i),   i in [0, pi/2],
// (the sine law; Alhazen's quartic in disguise), whose slope stays in [2 - k, 2]: Newton's
// method on i is well conditioned everywhere, up to the rim (i = pi/2, gamma = pi - asin k).
// Beyond that is the blind cone behind the sphere. Each texel is divided by the sphere's
// reflectance at its own incidence i (Rig::reflectance_at: constant for a chrome ball,
// Schlick's Fresnel for a black glossy one).
//
// Measured (pt_probe_bench, 1280x720 studio orbit, 256x128 map, one core, CPU medians, the
// earlier solver in the same run): the mirror solve of every texel 6.3 ms with the earlier
// Newton/bisection on the angle of n, 1.3 ms with MirrorSolver warm along rows at 1e-7 rad
// (4.9x; worst 6e-10 rad from the earlier one, one Newton step a texel); the whole unwrap
// 9.1 -> 2.5 ms (BM_Stage/4), the tracked frame 12.5 -> 5.7 ms (BM_Probe).
#include "camera/camera_model.hpp"
#include "core/response.hpp"
#include "core/rig.hpp"

namespace pt {

struct UnwrapOptions {
    int env_height = 128;
    Response response;
    double exposure_s = 1, gain = 1;
    double min_cos_incidence = 0.1;  // ~84 deg: more grazing texels get no confidence
    int threads = 0;
    // Area weighting: a texel whose solid angle spans more than this many of the ball's pixels
    // on a side averages n x n rays over its area, n = ceil(sqrt(texel / pixel) / spacing) (at
    // most 8), so that every pixel counts by the solid angle it reflects: a small source (a
    // sun one pixel wide) keeps its energy on a map coarser than the ball. 1: one ray a pixel
    // (a map at env_height_for_sphere's size or finer: one ray a texel); 0.5 halves the sampling
    // error of one pixel's energy (AreaWeightingKeepsAOnePixelSourcesEnergy) at up to 4x the rays.
    // 0 (the default for now): one ray a texel everywhere, as before, on the lean path (no
    // per-texel sums). Not yet the default: with 1, BallFormats.DngIsMergedAtSixteenBits (a
    // 64-row map of a ball that asks 256) measured median errors 0.589 / 0.578 against 0.071 /
    // 0.078 at one ray a texel. Most of it was code_min: the darkest of the ~16 pixels a texel
    // covered, so a dim texel over one black pixel weighed 0 in the merge and read 0; with
    // code_min the rays' mean smallest code, 0.245 / 0.250. The rest is not yet diagnosed.
    double ray_spacing_px = 0;
    bool want_codes = false;  // also give the codes each texel's sample mixed (for HDR merging)
};

struct UnwrapResult {
    cv::Mat env;         // CV_32FC3 radiance, 0 where confidence is 0
    cv::Mat confidence;  // CV_32F in [0,1]
    // With want_codes: per channel, the smallest and largest of the four 8-bit codes the
    // bilinear sample mixed (CV_8UC3, 0 where confidence is 0). A texel of several rays (area
    // weighting) has the largest over all its rays, and the mean over its rays of each one's smallest.
    cv::Mat code_min, code_max;
    // With want_codes: the brightest linear value among those taps in any channel, in radiance
    // units before the reflectance division (CV_32F), and the radiance that reads full scale
    // (code 255) in this frame, 1 / (exposure_s gain) (0 for unwrap_radiance). A texel whose
    // tap_max in a shorter exposure reaches a longer one's full_scale_radiance must have clipped
    // there, whatever its codes say (hdr.hpp, clipped_by_brighter).
    cv::Mat tap_max;
    double full_scale_radiance = 0;
};

// The frame's pixels that the sphere (plus a margin for the lens and the bilinear taps)
// covers at pose T; all of the frame if the sphere is partly behind the camera.
cv::Rect sphere_roi(const CameraModel& camera, const Rig& rig, const Pose& T, const cv::Size& size);

// Solves the mirror point for direction after direction, without trigonometry in the
// iterations: the state is (cos i, sin i), turned by each Newton step. Each solve starts from
// the previous one's offset i - gamma/2 (neighbouring texels have neighbouring mirror
// points); reset() forgets it, so a caller that resets at each row start gets results that do
// not depend on how rows are split between threads. Not thread safe: one per thread.
class MirrorSolver {
public:
    // tolerance_rad: a solve stops once the error left in i after a Newton step, estimated
    // from that step (quadratic convergence), is below it. 1e-7 rad is ~1e-5 of a texel at 128 rows.
    MirrorSolver(const Vec3& camera_m, const Vec3& center_m, double radius_m, double tolerance_rad = 1e-7);
    // The unit normal n of the sphere point that reflects the camera toward the unit direction
    // d, and the cosine of the incidence angle. False in the blind cone.
    bool solve(const Vec3& d, Vec3& n, double& cos_incidence);
    void reset() { warm_ = false; }
    // cos of the largest angle of d from the camera axis (C - S) whose incidence is still at most
    // acos(min_cos_incidence): directions with d . axis() below it can be skipped unsolved.
    double cos_gamma_limit(double min_cos_incidence) const;
    const Vec3& axis() const { return ah_; }
    int iterations() const { return iterations_; }  // Newton steps taken so far (for tests)

private:
    Vec3 ah_;
    double k_, cos_blind_, tol_;
    bool warm_ = false;
    double ceta_ = 1, seta_ = 0;  // the last solve's i - gamma/2, as a rotation
    int iterations_ = 0;
};

// Where the sphere reflects the camera (at C_m, marker frame) toward direction d: the unit
// normal n of that sphere point, and the cosine of the incidence angle. Returns false in the
// blind direction (d pointing away from the camera through the sphere). Solved to ~1e-13 rad.
bool mirror_normal(const Vec3& camera_m, const Vec3& center_m, double radius_m, const Vec3& d, Vec3& n,
                   double& cos_incidence);
// The same by the earlier solver (Newton with bisection on the angle of n, atan2 and sincos
// in every step): the reference that tests and benchmarks compare MirrorSolver with.
bool mirror_normal_reference(const Vec3& camera_m, const Vec3& center_m, double radius_m, const Vec3& d, Vec3& n,
                             double& cos_incidence);

// The map size rule: the smallest map height that holds every direction the ball's image
// resolves. At the centre of the ball's image (its finest sampling of directions) one pixel
// turns the normal by 1 / radius_px rad and the reflected direction by twice that; a map of
// height H has texels of pi / H rad. So H = the smallest power of two (16..1024) with
// pi / H <= 2 / radius_px: a larger map only interpolates between the pixels it is made of,
// a smaller one throws resolved detail away. Throws InvalidArgument for radius_px <= 0.
int env_height_for_sphere(double radius_px);

// `frame_rgb8`: 8-bit RGB; grey and RGBA are taken as core/rgb8.hpp's to_rgb8 makes them RGB.
UnwrapResult unwrap(const cv::Mat& frame_rgb8, const CameraModel& camera, const Rig& rig, const Pose& T_cm,
                    const UnwrapOptions& options);
// The same for a linear radiance image (CV_32FC3, already divided by exposure and gain, as an
// HDR merge gives): response, exposure_s and gain of `options` are not used.
UnwrapResult unwrap_radiance(const cv::Mat& radiance, const CameraModel& camera, const Rig& rig, const Pose& T_cm,
                             const UnwrapOptions& options);
// The same for linear 16-bit data (CV_16UC3, 65535 the white level: camera RAW), sampled at
// its full precision divided by exposure and gain (options.response is not used), and with
// want_codes the codes of `codes_rgb8` (the same frame's 8-bit encoding, its size) for the
// merge's weights and clipping.
UnwrapResult unwrap_linear16(const cv::Mat& linear16, const cv::Mat& codes_rgb8, const CameraModel& camera, const Rig& rig,
                             const Pose& T_cm, const UnwrapOptions& options);

}  // namespace pt
