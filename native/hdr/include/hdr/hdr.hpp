#pragma once
// HDR from exposure brackets: response-curve calibration (Debevec and Malik), merging into
// linear radiance in image space (static camera) and in the world map's direction space
// (moving camera), clipped lights and their recovery from the sphere's shadow on the table.
//
// Radiance unit (docs/conventions.md#radiance, docs/formats.md#responsejson): a pixel of
// exposure t seconds and gain g reads the linear sensor value L * t * g, full scale 1 (the
// code 255), before the response curve. So L = inverse_response(code) / (t * g), and maps
// merged from any exposures agree.
#include "camera/camera_model.hpp"
#include "core/json.hpp"
#include "core/response.hpp"
#include "core/rig.hpp"

#include <algorithm>
#include <map>
#include <string>
#include <vector>

namespace pt {

// One frame of a bracket: 8-bit RGB and how it was taken.
struct Exposure {
    cv::Mat frame;  // CV_8UC3
    double exposure_s = 0;
    double gain = 1;
    // Optional, merge_directions: the frame's linear 16-bit data (CV_16UC3, camera RAW, 65535
    // the white level) whose 8-bit encoding `frame` is: its values are merged at full precision
    // (no response applies), `frame`'s codes give the weights and the clipping.
    cv::Mat linear16;
};

// Debevec and Malik's hat over [low, high]: 0 at and beyond the ends, peak in the middle.
inline float hat_weight(int code, int low, int high) {
    const int w = std::min(code - low, high - code);
    return w > 0 ? static_cast<float>(w) : 0.0f;
}

// The weight of a bilinear sample from the smallest and largest of the codes it mixed: the hat
// of the worse of the two, except that a near-black tap (<= low) beside a bright in-range one
// (>= dim, well above the noise; the edge of a small bright source such as the sun in a short
// exposure) errs by less than code low's value, small against the bright tap: such a sample
// counts by its brightest tap. A clipped tap (>= high) leaves only a bound: 0.
inline float sample_weight(int code_min, int code_max, int low, int high, int dim) {
    const float h_max = hat_weight(code_max, low, high);
    if (code_min <= low && code_max >= dim && h_max > 0) return h_max;
    return std::min(hat_weight(code_min, low, high), h_max);
}
// Whether a frame's sample of a texel is clipped although its codes may read in range: a tap at
// or above `high` in any channel (a camera's colour matrix, and JPEG's 4:2:0 chroma, mix the
// channels, so a channel clipped before them leaves the others wrong: measured on a JPEG
// bracket's sun, a clipped red pulled green from 255 to 222), or a brighter exposure's evidence:
// `brightest_seen` (the largest clip_evidence of the texel in any frame) at or above
// this frame's `full_scale_radiance` says its pixels there were above full scale, and JPEG's
// ringing pulled them below `high` (measured: a clipped sun read 249, 219, 183 at q85).
// The evidence counts only where this frame reads bright itself (>= kRingingFloor): ringing pulls
// a clipped area down by tens of codes, not to mid-grey, and a hand-held bracket's shake (a
// shorter frame's bright tap beside, not on, this texel) must not turn good samples into bounds.
constexpr int kRingingFloor = 128;
inline bool clipped_sample(const cv::Vec3b& code_max, int high, float brightest_seen, double full_scale_radiance) {
    const int top = std::max({code_max[0], code_max[1], code_max[2]});
    return top >= high || (full_scale_radiance > 0 && brightest_seen >= full_scale_radiance && top >= kRingingFloor);
}
constexpr int kDimCode = 64;  // a bright tap: well above the noise (reads up to ~24) and its steps (< 2 % of the value)
// A frame's brightest tap as evidence for clipped_sample's brightest_seen: only a bright one
// (>= kDimCode); a near-black tap's noise, scaled to a far longer exposure, would "clip" it everywhere.
inline float clip_evidence(const cv::Vec3b& code_max, float tap_max) {
    return std::max({code_max[0], code_max[1], code_max[2]}) >= kDimCode ? tap_max : 0.0f;
}

// ---------------------------------------------------------------- calibration
struct CalibrationOptions {
    double smoothness = 256;   // weight of the second-difference term against the data
    int bins = 32;             // code bins that the sample pixels are spread over
    int samples_per_bin = 12;  // per bin and per frame of the bracket
    int max_local_contrast = 12;  // 3x3 code ranges up to this count as smooth (preferred)
    uint64_t seed = 1;
};

struct CalibrationReport {
    int samples[3] = {0, 0, 0};         // sample pixels used per channel
    double rms_log_residual[3] = {0, 0, 0};  // weighted rms of g(z) - ln(E t g), per channel
};

// Recovers g = ln(inverse response) per channel from a static bracket (>= 2 exposures of one
// scene), as a Kind::Table response normalised so that code 255 (full scale) reads 1.
Response calibrate_response(const std::vector<Exposure>& bracket, const CalibrationOptions& options = {},
                            CalibrationReport* report = nullptr);

// response.json (docs/formats.md#responsejson). `provenance` is stored as is under "made_by".
void save_response(const Response& response, const std::string& path, const nlohmann::json& made_by = {});
Response load_response(const std::string& path);

// ---------------------------------------------------------------- brackets on disk
// A folder with frames.json (docs/formats.md#framesjson) and its frames.
struct FrameFolder {
    std::string dir;
    std::vector<std::string> files;
    std::vector<Exposure> frames;
    bool has_response = false;  // frames.json named the response
    Response response;          // else sRGB
};
FrameFolder load_frame_folder(const std::string& dir);

// ---------------------------------------------------------------- merging
struct MergeOptions {
    int low_code = 5;     // samples at or below are near-black: excluded
    int high_code = 250;  // samples at or above are clipped: excluded
    bool exposure_weighting = true;  // hat x (t g): longer exposures are less noisy
    int threads = 1;
};

struct MergeResult {
    cv::Mat radiance;  // CV_32FC3; where clipped, the lower bound from the shortest exposure
    cv::Mat clipped;   // CV_8UC1, bit c set where channel c clipped at every exposure
    cv::Mat weight;    // CV_32FC3, sum of the weights used (0: no valid sample)
};

// Static camera: per pixel and channel, the weighted mean of inverse(code) / (t g) with
// weight hat(code) (x t g with exposure_weighting).
MergeResult merge_image(const std::vector<Exposure>& bracket, const Response& response, const MergeOptions& options = {});

// What a merge reports: the bracket's exposure range and the pixels the merge could not measure.
struct MergeStatistics {
    int frame_count = 0;
    double min_exposure_s = 0, max_exposure_s = 0;
    int64_t clipped_pixels = 0;     // clipped at every exposure in some channel
    int64_t unmeasured_pixels = 0;  // some channel without a valid sample, not clipped
    double max_radiance = 0;        // the largest channel value of the merged radiance
};
MergeStatistics merge_statistics(const std::vector<Exposure>& bracket, const MergeResult& merged);

struct DirectionMergeOptions {
    int env_height = 128;
    double min_cos_incidence = 0.1;
    MergeOptions merge;
};

struct DirectionMergeResult {
    cv::Mat env;         // CV_32FC3 world map, radiance; where clipped, a lower bound
    cv::Mat confidence;  // CV_32F, the largest unwrap confidence among the frames
    cv::Mat clipped;     // CV_8UC1, bit c set where channel c clipped in every frame that saw it
};

// Moving camera: each frame unwrapped at its own pose (linearised with the response before
// interpolation), then merged texel by texel with weight confidence x hat(code).
DirectionMergeResult merge_directions(const std::vector<Exposure>& bracket, const std::vector<Pose>& poses,
                                      const CameraModel& camera, const Rig& rig, const Response& response,
                                      const DirectionMergeOptions& options = {});
// The same with a camera per frame: photos of different sizes (hand-cut crops), or each with
// its own virtual camera.
DirectionMergeResult merge_directions(const std::vector<Exposure>& bracket, const std::vector<Pose>& poses,
                                      const std::vector<CameraModel>& cameras, const Rig& rig, const Response& response,
                                      const DirectionMergeOptions& options = {});

// ---------------------------------------------------------------- clipped lights
struct ClippedLight {
    Vec3 direction;               // unit, in M: luminance-weighted centroid of the clipped texels
    double solid_angle_sr = 0;    // of the clipped texels
    int texels = 0;
    cv::Vec3d radiance_lower_bound;    // smallest per-texel bound of the region
    cv::Vec3d irradiance_lower_bound;  // sum of bound x solid angle: the light gives at least this
};

// Connected regions (8-neighbours, wrapping in azimuth) of texels clipped in any channel,
// brightest bound first.
std::vector<ClippedLight> find_clipped_lights(const cv::Mat& env, const cv::Mat& clipped, const cv::Mat& confidence);

// Clipped lights recovered from the sphere's shadows on the Lambertian table (a static camera's
// image-space merge `image` at pose T_cm, and the direction-space merge `env` of the same
// bracket). With K the irradiance of the unclipped sky on the table, C(x) the sky the sphere
// hides at table point x, X_j what light j gives the table and rho_k = L(shadow of k) / L(lit):
//   rho_k (K + sum_j X_j - C(lit)) = K + sum_j X_j visible_j(shadow of k) - C(shadow of k),
// one linear equation per light whose shadow is usable (albedo cancels); the others stay at
// their bound. Facing the light: X_k / cos(zenith). One result per light, in order.
struct ShadowRecovery {
    bool ok = false;
    std::string why;              // when not ok
    cv::Vec3d irradiance;         // of the light alone on a surface facing it (>= its bound)
    double ratio = 0;             // luminance of shadow / lit
    cv::Point2d shadow_px, lit_px;
};
std::vector<ShadowRecovery> recover_from_shadows(const std::vector<ClippedLight>& lights, const DirectionMergeResult& env,
                                                 const MergeResult& image, const CameraModel& camera, const Rig& rig,
                                                 const Pose& T_cm);

// ---------------------------------------------------------------- EXR metadata
// Header attributes describing a merge: probetool.exposures_s, probetool.gains,
// probetool.response (the response.json text), probetool.radiance_unit.
std::map<std::string, std::string> hdr_attributes(const std::vector<Exposure>& bracket, const Response& response);

std::string response_kind_name(const Response& response);

}  // namespace pt
