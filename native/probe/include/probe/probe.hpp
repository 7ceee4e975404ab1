#pragma once
// The live probe: per frame, track the tag -> pose -> locate and refine the sphere -> check
// the frame -> unwrap with that pose -> accumulate into the world map.
//
// A frame that fails a check leaves the map untouched (never garbage) and says why in its
// state; the probe keeps its last good map, pose and sphere, reports their age and a
// confidence that decays with it, and recovers by itself on the next good frame.
//
// Checks, in order (the first that fails names the state):
//   marker      not found: if the tag's printed pattern still shows where the last good pose
//               puts it (>= min_pattern_match of its cells) the tag is partly hidden, or
//               blurred if that region is blurred; else it is lost. Found with corrected
//               bits (hamming > 0) or corners at the frame's edge: partly hidden.
//   sphere      its silhouette (through the lens model) entirely off the image: out of frame;
//               partly off: partly out of frame.
//   exposure    more than max_dark_fraction of the sphere's pixels nearly black (max channel
//               <= dark_code, where 8-bit steps exceed ~8 % of the value): too dark; more than
//               max_bright_fraction saturated (>= bright_code): too bright.
//   blur        the width of the tag's outer edges: 10-90 % rise distance of intensity
//               profiles across each edge (median of 7 per edge, the widest edge counts, so
//               motion along one axis shows). Sharp studio edges measure ~1 px; a Gaussian of
//               sigma s gives 2.56 s. Above max_edge_width_px: blurred. (A variance of the
//               Laplacian was tried first: on 8-bit noisy frames the noise dominates it once
//               the edges soften, and it fell again for stronger blur.)
//   change      the unwrap differs from the map beyond the refresh thresholds: the ball is
//               hidden (held back; after refresh_frames agreeing frames it is taken as a
//               change of the scene and the history is dropped - see accumulator.hpp).
//               Limitations: an occluder held still in front of the ball for that long is
//               taken for the scene; before the map holds a frame there is nothing to compare
//               with, so the first good frame is taken as it is.
//
// HDR: every unwrap carries its codes, so the accumulator weights each channel by the hat of
// its codes (accumulator.hpp): frames of different exposures (a cycled bracket) merge in
// direction space, a full bracket of N exposures N frames after its first. For a bracket, turn
// check_exposure off: the short exposure is meant to be dark and the long one bright. The tag
// does not read in a short exposure: with bracket_hold_frames = N > 0, a frame shorter
// (exposure x gain) than the last one the tag was tracked in, at most N frames later, is
// unwrapped with that frame's pose carried on at the velocity between the last two tracked
// frames (constant velocity), and the sphere where that pose puts it (pose_held in the result;
// the blur check is skipped; not before two frames were tracked: the first bracket's short
// exposures are marker_lost). Exact for a static camera or a steady motion; a camera that
// changes its motion within a bracket ghosts by the change.
//
// Lighting: after each frame that went into the map, the map's SH9 (texels weighted by
// confidence), its lights (extract_lights, adaptive by default, weighted by confidence,
// clipped where the accumulator holds only clipped samples) through a LightTracker (stable
// ids), and the ambient's SH9: lighting(), as DIR/lighting.json has them.
#include "camera/camera_model.hpp"
#include "core/rig.hpp"
#include "lighting/lighting_json.hpp"
#include "lighting/lights.hpp"
#include "probe/accumulator.hpp"

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pt {

enum class ProbeState {
    Tracking = 0,                // the frame went into the map
    MarkerLost = 1,
    MarkerPartial = 2,           // the tag is partly hidden (or cut by the frame's edge)
    SpherePartlyOutOfFrame = 3,
    SphereOutOfFrame = 4,
    SphereHidden = 5,            // the ball does not look like the map (occluder, or a change being confirmed)
    Blurred = 6,
    TooDark = 7,
    TooBright = 8,
};
const char* probe_state_name(ProbeState s);  // "tracking", "marker_lost", ...

// What the marker stage gives for a frame (the tracker behind it is swappable).
struct MarkerReading {
    bool found = false;
    Pose pose;                                // T_cm
    std::array<cv::Point2d, 4> corners_px{};  // pixels, mrcal convention
    int hamming = 0;
    double detect_ms = 0, pose_ms = 0;
};
// Called with the camera frame (8-bit RGB); the built-in tracker converts only its search crop.
using MarkerFn = std::function<MarkerReading(const cv::Mat& rgb)>;

// What the sphere stage gives for a frame and a pose.
struct SphereReading {
    bool valid = false;                   // in front of the camera
    Vec3 center_c = Vec3(0, 0, 0);        // refined centre in the camera frame
    cv::Point2d center_px;
    double radius_px = 0;
    std::vector<cv::Point2d> outline_px;  // silhouette through the lens model
    bool refined = false;
};
using SphereFn = std::function<SphereReading(const cv::Mat& rgb, const Pose& T_cm)>;

struct ProbeOptions {
    int env_height = 128;
    Response response;               // of the frames' codes
    double min_cos_incidence = 0.1;  // unwrap's
    int threads = 1;                 // unwrap's (0: all cores)
    AccumulatorOptions accumulator;
    double min_pattern_match = 0.75;
    int min_pattern_contrast = 40;   // codes between the tag's dark and light cells
    double max_dark_fraction = 0.6;
    int dark_code = 16;
    double max_bright_fraction = 0.6;
    int bright_code = 250;
    double max_edge_width_px = 3.0;  // ~ a Gaussian blur of sigma 1.2 px
    double edge_margin_px = 1;       // corners and silhouette must be this far inside the image
    bool refine_sphere = true;       // the sphere stage's refinement
    bool check_exposure = true;      // the too dark / too bright checks (off for a bracket)
    int bracket_hold_frames = 0;     // see above (a bracket of n exposures: n - 1)
    bool hdr_weighting = true;       // hat-weighted merge of the codes (accumulator.hpp)
    bool lighting = true;            // SH9 and lights after each update
    LightOptions lights;             // weights and clip_mask are the probe's
    TrackerOptions tracker;

    void validate() const;
};

struct ProbeTimings {
    double track_ms = 0, pose_ms = 0, sphere_ms = 0, checks_ms = 0, unwrap_ms = 0, accumulate_ms = 0, total_ms = 0;
    double lighting_ms = 0;  // SH9, lights and tracking after an update
};

struct ProbeResult {
    int64_t index = 0;            // frames processed before this one
    double timestamp_s = 0;
    ProbeState state = ProbeState::MarkerLost;
    bool updated = false;         // the map took this frame
    bool refreshed = false;       // ... and dropped its history for it
    bool pose_valid = false;      // pose and sphere below are this frame's
    Pose pose;
    cv::Point2d sphere_center_px;
    double sphere_radius_px = 0;
    Vec3 sphere_center_c = Vec3(0, 0, 0);
    bool sphere_refined = false;
    bool pose_held = false;       // pose and sphere are those of an earlier, longer exposure
    // Measures behind the checks (0 when not reached).
    double pattern_match = 0, dark_fraction = 0, bright_fraction = 0, edge_width_px = 0;
    MapChange change;
    // Since the last frame that went into the map (-1 / 0 before the first).
    int64_t age_frames = -1;
    double age_s = 0;
    double confidence = 0;        // map coverage x 0.5^(age / half-life), [0, 1]
    ProbeTimings timings;
};

class Probe {
public:
    // Empty `marker` / `sphere` use the built-in stages (MarkerTracker, locate_sphere).
    Probe(const CameraModel& camera, const Rig& rig, const ProbeOptions& options = ProbeOptions(), MarkerFn marker = {},
          SphereFn sphere = {});

    // One frame: 8-bit RGB of the camera's size, its capture time, exposure and gain.
    ProbeResult process(const cv::Mat& rgb, double timestamp_s, double exposure_s, double gain = 1);

    cv::Mat environment() const { return accumulator_.environment(); }
    cv::Mat confidence() const { return accumulator_.confidence(); }
    // The paper's view-space sphere map from the last good camera direction.
    cv::Mat view_sphere_map(int size) const;
    const ProbeResult& last_good() const { return last_good_; }
    bool has_map() const { return have_good_; }
    const WorldAccumulator& accumulator() const { return accumulator_; }
    // The newest lighting (after the last update; empty before the first or with lighting off).
    const LightingFrame& lighting() const { return lighting_; }
    bool has_lighting() const { return have_lighting_; }
    const CameraModel& camera() const { return camera_; }
    const Rig& rig() const { return rig_; }
    const ProbeOptions& options() const { return options_; }
    void reset();

private:
    ProbeState marker_failure(const cv::Mat& grey, ProbeResult& r) const;
    void update_lighting();
    CameraModel camera_;
    Rig rig_;
    ProbeOptions options_;
    MarkerFn marker_;
    SphereFn sphere_;
    WorldAccumulator accumulator_;
    LightTracker tracker_;
    LightingFrame lighting_;
    bool have_lighting_ = false;
    struct Tracked {  // the last frame whose tag and sphere were found
        MarkerReading marker;
        SphereReading sphere;
        int64_t index = -1;
        double exposure = 0;
    } tracked_, previous_;
    cv::Mat pattern_;              // the tag's cells (1 white), black square only
    ProbeResult last_good_;
    bool have_good_ = false;
    int64_t frames_ = 0;
};

// The built-in stages, as the function objects above.
MarkerFn default_marker_stage(const CameraModel& camera, const Rig& rig, const ProbeOptions& options);
SphereFn default_sphere_stage(const CameraModel& camera, const Rig& rig, const ProbeOptions& options);

// Width (10-90 % rise, pixels) of the widest outer edge of a tag whose black square has
// these corners (any order around the square) in a grey frame; `cell_px` bounds the
// profiles to the tag's white border. 0 when no edge had contrast.
double tag_edge_width_px(const cv::Mat& grey, const std::array<cv::Point2d, 4>& corners, double cell_px);

}  // namespace pt
