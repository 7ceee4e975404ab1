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
//               partly off: partly out of frame. Its rim, searched where the pose and the rig
//               put it, contradicts that place: the edges there fit no circle of the ball's
//               size (SphereFit::PoorFit) or fit one farther than the refinement may move it
//               (CorrectionTooLarge): misplaced, the frame is refused (unwrapped about the rig's
//               place it would spoil the map: the rig's sphere offset is wrong, or the ball
//               moved on its support). Only a conclusive rim is evidence (the sphere stage's
//               SphereResult::misplaced: readable, pixels either side in range, and fitted
//               closely): a rim too faint to measure (TooFewEdges), a ball near black or
//               clipped, or a carried sphere refuses nothing.
//   exposure    a frame is refused only when too little of the sphere is usable: fewer than
//               min_usable_fraction of its pixels in range (max channel above dark_code,
//               where 8-bit steps exceed ~8 % of the value, and below bright_code), or, in a
//               bracket, not one pixel the accumulator measures (max channel strictly between
//               its hdr_low_code and hdr_high_code: a short exposure may hold only the sun,
//               which JPEG smears to codes below dark_code): too dark or
//               too bright, whichever fills more of the sphere. A frame that passes goes into
//               the map with every pixel: in-range texels measured, clipped ones as lower
//               bounds and near-black ones as upper bounds (accumulator.hpp); dark_fraction
//               and bright_fraction say how much of the sphere was which. max_dark_fraction /
//               max_bright_fraction (default 1: off) refuse a frame stricter, by either alone.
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
//   map change  a frame that goes into the map but disagrees with it beyond its noise over a
//               part of the ball (accumulator.hpp's local test: a light moved, switched off or
//               on, a door opened) keeps `tracking`, sets `map_changing` and makes the changed
//               texels forget their history; while the map follows, the confidence is scaled
//               by changing_confidence. The directions within self_cone_deg of the camera's
//               last self_trail_frames positions (seen from the ball) are left out: the
//               photographer's and the camera's own reflection moves with the camera. So are
//               the directions below change_min_elevation_deg over the tag's plane: the table the
//               rig stands on, near the ball, which the distant-environment unwrap places by
//               parallax differently from each view, and its edge against the horizon.
//
// HDR: every unwrap carries its codes, so the accumulator weights each channel by the hat of
// its codes (accumulator.hpp): frames of different exposures (a bracket, cycled live or
// recorded) merge in direction space, a full bracket of N exposures N frames after its first.
//
// Brackets (`bracket`): Auto recognises one from the frames' exposures (exposure x gain
// spread over more than 1/3 stop among the last kBracketWindow frames; its length, the hold
// window, is the number of distinct exposures there, unless bracket_hold_frames > 0 sets the
// window); On forces it; Off never. In a bracket the tag does not read in the short
// exposures, so a frame whose tag is not found (and shorter, exposure x gain, than the
// tracked frame it is carried from) takes a carried pose:
//   - held: two tracked frames at most 2 windows apart show how the camera moves, the last at
//     most `window` frames before: its pose carried on at that velocity (constant velocity;
//     held still when the two differ by less than the tracker's noise: see below),
//     the sphere where that pose puts it (pose_held in the result);
//   - deferred: else (one tracked frame, or none yet: a recording's first bracket, shortest or
//     longest first) the frame is kept (state marker_lost, `deferred`) and merged when a frame
//     tracks at most `window` frames from it: with the pose on the path through the last two
//     tracked frames (constant velocity; that frame's pose when they did not move apart), its
//     result counting them in `deferred_merged`. flush() (the end of a recording) merges what
//     is still kept with the last tracked pose. Kept frames out of every window are dropped.
//     Auto keeps a lost frame before a bracket is recognised (a recording's first frames).
//     A still camera's kept frames go in provisionally: when the next frame is a better-metered
//     member (shortest first, the first tracked member is a dim one whose tag reads noisier),
//     the map from before them is restored and they go in again at its pose and sphere (not
//     counted again in deferred_merged); any other frame into the map makes them final.
// The camera moved between two tracked frames when the tag's corners moved in the image by more
// than kStaticShiftPx (bracket_merge.hpp), as merge --directions decides: not camera_moved's
// 0.5 deg / 2 mm, which a dim JPEG tag's depth noise exceeds (q70: 2.6 mm at the x256 member,
// 0.47 px in the image), while a pan under 0.5 deg, ~10 px at 1280x720 and 60 deg, passes it as
// still. A motion under 1 px between two tracked members is taken as still.
// The blur check is skipped for carried poses. Exact for a static camera or a steady motion;
// a camera that changes its motion within a bracket ghosts by the change.
//
// Auto exposure (`auto_exposure`, for live sources whose exposure the host can set): an
// ExposureController (exposure_control.hpp) proposes the next frame's exposure from the
// sphere's codes (next_exposure_s in the result): the ball's median at mid-grey, and a
// bracket of shorter exposures, 4 stops apart, when the ball's range exceeds one exposure.
//
// Lighting: after each frame that went into the map, the map's SH9 (texels weighted by
// confidence), its lights (extract_lights, adaptive by default, weighted by confidence,
// clipped where the accumulator holds only clipped samples) through a LightTracker (stable
// ids), and the ambient's SH9: lighting(), as DIR/lighting.json has them.
#include "camera/camera_model.hpp"
#include "core/rig.hpp"
#include "lighting/lighting_json.hpp"
#include "lighting/lights.hpp"
#include "lighting/near_field.hpp"
#include "probe/accumulator.hpp"
#include "probe/exposure_control.hpp"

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
    SphereMisplaced = 9,         // the ball's rim is found, fitting well, too far from where the rig puts it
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
    bool misplaced = false;               // the rim contradicts the predicted place (see above)
};
using SphereFn = std::function<SphereReading(const cv::Mat& rgb, const Pose& T_cm)>;

enum class BracketMode { Auto = 0, On = 1, Off = 2 };
const char* bracket_mode_name(BracketMode m);  // "auto", "on", "off"

// Frames whose exposures the bracket recognition looks at.
constexpr int kBracketWindow = 16;

struct ProbeOptions {
    int env_height = 128;
    Response response;               // of the frames' codes
    double min_cos_incidence = 0.1;  // unwrap's
    int threads = 1;                 // unwrap's (0: all cores)
    AccumulatorOptions accumulator;
    double min_pattern_match = 0.75;
    int min_pattern_contrast = 40;   // codes between the tag's dark and light cells
    double min_usable_fraction = 0.02;  // of the sphere's pixels in range, else refused (see above)
    double max_dark_fraction = 1;    // stricter: refuse above this fraction near black (1: off)
    int dark_code = 16;
    double max_bright_fraction = 1;  // stricter: refuse above this fraction saturated (1: off)
    int bright_code = 250;
    double max_edge_width_px = 3.0;  // ~ a Gaussian blur of sigma 1.2 px
    double edge_margin_px = 1;       // corners and silhouette must be this far inside the image
    bool refine_sphere = true;       // the sphere stage's refinement
    bool check_exposure = true;      // the too dark / too bright checks (off: every frame is taken)
    BracketMode bracket = BracketMode::Auto;  // see above
    int bracket_hold_frames = 0;     // > 0: the hold window (a bracket of n exposures: n - 1); 0: from the bracket
    bool auto_exposure = false;      // propose next_exposure_s (see above)
    ExposureControlOptions exposure_control;
    bool hdr_weighting = true;       // hat-weighted merge of the codes (accumulator.hpp)
    bool lighting = true;            // SH9 and lights after each update
    LightOptions lights;             // weights and clip_mask are the probe's
    NearFieldOptions near_field;     // two spheres: the pairing and the significance test
    TrackerOptions tracker;
    // The map change test (see above).
    double self_cone_deg = 35;       // the camera body and the person behind it, seen from the ball
    int self_trail_frames = 24;      // the camera's recent directions whose cone is left out
    double changing_confidence = 0.25;  // the confidence's factor on a frame whose map changed
    double change_min_elevation_deg = 5;  // below (the table the rig stands on, its edge at the horizon): left out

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
    bool pose_held = false;       // pose and sphere carried from a tracked frame of another exposure
    bool deferred = false;        // the tag did not read: kept to be merged with a later tracked member
    int deferred_merged = 0;      // kept frames merged with this frame's pose
    bool bracket = false;         // a bracket is recognised (or forced)
    int bracket_length = 1;       // its distinct exposures (1 without a bracket)
    // The sphere's pixels (max channel codes): median and 99th percentile; 0 when not located.
    // Before the sphere is located, the median of the whole frame (frame_median_code).
    int ball_median_code = 0, ball_p99_code = 0, ball_max_code = 0, frame_median_code = 0;
    int exposure_member = -1;     // auto_exposure: the controller's cycle member of this frame (0 the base; -1 none)
    int64_t ball_pixels = 0;
    double next_exposure_s = 0;   // auto_exposure: the exposure proposed for the next frame (0: none)
    // Measures behind the checks (0 when not reached).
    double pattern_match = 0, dark_fraction = 0, bright_fraction = 0, edge_width_px = 0;
    MapChange change;
    // Since the last frame that went into the map (-1 / 0 before the first).
    int64_t age_frames = -1;
    double age_s = 0;
    double confidence = 0;        // map coverage x 0.5^(age / half-life), [0, 1]
    // The newest lighting's lights flagged moving (Light::moving): the map lags a light moving
    // faster than it settles, so its lights (and the map over them) are not to be trusted.
    int lights_moving = 0;
    // This frame's unwrap disagreed with the map beyond its noise over a part of the ball
    // (change.local, change.changed_fraction): the map is following a change of the scene.
    bool map_changing = false;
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
    // Two spheres (the rig's second_sphere): the second ball's own map, unwrapped from the same
    // frames at the same pose, each ball's map without the directions where it sees the other.
    // Its lights pair with the first ball's to give the lighting's near-field evidence.
    bool has_second_sphere() const { return second_accumulator_ != nullptr; }
    const WorldAccumulator& second_accumulator() const;
    // Gives the rig a second ball (or none), before the first frame.
    void set_second_sphere(const std::optional<Rig::Sphere>& second);
    // The end of a source: frames still kept for a bracket's tracked member (see above) are
    // merged with the last tracked pose. Returns how many went into the map.
    int flush();
    int deferred_frames() const { return static_cast<int>(deferred_.size()); }
    // The newest lighting (after the last update; empty before the first or with lighting off).
    const LightingFrame& lighting() const { return lighting_; }
    bool has_lighting() const { return have_lighting_; }
    const CameraModel& camera() const { return camera_; }
    const Rig& rig() const { return rig_; }
    const ProbeOptions& options() const { return options_; }
    void reset();

private:
    struct Tracked;
    ProbeState marker_failure(const cv::Mat& grey, ProbeResult& r) const;
    struct BallCodes;
    // The checks from the sphere on, the unwrap and the blend of one frame at a pose. `ball`:
    // this frame's ball_codes when the caller has them already (else computed here).
    ProbeState merge_frame(const cv::Mat& rgb, const cv::Mat& grey, double exposure_s, double gain, const MarkerReading& mk,
                           const SphereReading& sp, bool carried, ProbeResult& r, const BallCodes* ball = nullptr);
    // Bracket recognition over the recent exposures; the hold window.
    void note_exposure(double exposure);
    int hold_window() const;
    // The tracked frame whose sphere a frame carried from `member` takes: metered_ when recent.
    const Tracked& sphere_reference(const Tracked& member) const;
    // The pose a still camera's frame carried from `member` takes: `ref`'s (sphere_reference), unless it moved.
    Pose carried_pose(const Tracked& ref, const Tracked& member) const;
    // `ref`'s reading moved to `pose` (the sphere fixed in M).
    void carry(const Tracked& ref, const Pose& pose, MarkerReading& mk, SphereReading& sp) const;
    void merge_deferred(const Tracked& member, ProbeResult& r);
    // The provisional kept frames (see above) again at metered_'s pose, when it is this frame's.
    void remerge_provisional();
    struct BallCodes {  // the max channel codes of the sphere's pixels
        int64_t count = 0, dark = 0, bright = 0;
        std::array<int64_t, 256> histogram{};
    };
    // Over the silhouette (none when part of it leaves the frame); fills r's ball_* measures.
    BallCodes ball_codes(const cv::Mat& rgb, const SphereReading& sp, ProbeResult& r) const;
    void update_lighting();
    // The second ball of this frame into its own map; the first ball's unwrap loses the
    // directions where it sees the second.
    void merge_second_sphere(const cv::Mat& rgb, const UnwrapOptions& u, const Pose& pose, double dark_bound,
                             UnwrapResult& first);
    CameraModel camera_;
    Rig rig_;
    ProbeOptions options_;
    MarkerFn marker_;
    SphereFn sphere_;
    WorldAccumulator accumulator_;
    std::unique_ptr<WorldAccumulator> second_accumulator_;
    LightTracker tracker_;
    LightingFrame lighting_;
    bool have_lighting_ = false;
    struct Tracked {  // a frame whose tag and sphere were found
        MarkerReading marker;
        SphereReading sphere;
        int64_t index = -1;
        double exposure = 0;
        double in_range = 0;  // of the ball's pixels, neither dark nor clipped
    } tracked_, previous_;
    // Of the recent tracked frames, the one whose ball is best exposed (most pixels in range): a
    // bracket's carried frames take its sphere, fixed in M, since a dim or clipped ball's rim
    // fits worse (a 2-3 px move on a ball of 56 px at the sunset's middle exposure).
    Tracked metered_;
    struct Deferred {  // a frame whose tag did not read, waiting for its bracket's tracked member
        cv::Mat rgb;
        double timestamp_s = 0, exposure_s = 0, gain = 1, exposure = 0;
        int64_t index = 0;
    };
    std::vector<Deferred> deferred_;
    struct Provisional {  // kept frames merged at a tracked member's pose, until a better one comes
        std::vector<Deferred> frames;
        std::unique_ptr<WorldAccumulator> before, second_before;  // the maps before them
        Pose ref_pose;                                            // the pose they took
    } provisional_;
    std::vector<double> recent_exposures_;  // the last kBracketWindow frames' exposure x gain
    // The map change test's left-out texels: around the camera's recent directions from the ball.
    cv::Mat self_mask(const Pose& T_cm);
    std::vector<Vec3> camera_trail_;        // unit, in M, newest last (self_trail_frames)
    cv::Mat texel_dirs_;                    // CV_32FC3, each map texel's direction
    bool bracket_ = false;
    int bracket_length_ = 1;
    std::unique_ptr<ExposureController> exposure_controller_;
    cv::Mat pattern_;              // the tag's cells (1 white), black square only
    ProbeResult last_good_;
    bool have_good_ = false;
    int64_t frames_ = 0;
};

// The built-in stages, as the function objects above.
MarkerFn default_marker_stage(const CameraModel& camera, const Rig& rig, const ProbeOptions& options);
// The tracker with other options (decimation, tracking off: the benchmarks' variants).
struct MarkerOptions;
MarkerFn marker_stage(const CameraModel& camera, const Rig& rig, const MarkerOptions& marker_options);
SphereFn default_sphere_stage(const CameraModel& camera, const Rig& rig, const ProbeOptions& options);

// Did the camera move more than the tag tracker's noise between two poses (0.5 deg or 2 mm: the
// tracker's frame-to-frame noise at 640x480 with a margin)?
bool camera_moved(const Pose& a, const Pose& b);

// The largest move in the image, pixels, of the tag's corners between the camera at pose a and
// at pose b. The tracker fits the pose to those corners, so its noise in depth and rotation
// (millimetres and tenths of a degree on a JPEG frame, which move the sphere's centre off the
// tag's plane by up to a pixel) moves them by about the corners' own noise (~0.1 px).
double tag_image_shift_px(const CameraModel& camera, const Rig& rig, const Pose& a, const Pose& b);

// The poses of a recorded bracket's frames (in order) from the rig's tag, tracked as the probe
// tracks it (default_marker_stage): a frame whose tag does not read takes the pose on the
// constant-velocity path through the tracked frames on either side of it (interpolated; the
// nearest tracked frame's pose beyond the first or the last), as the probe carries poses.
// `tracked` (may be null) gets, per frame, whether its own tag read. Throws NotFound naming
// `where` when the tag reads in no frame.
std::vector<Pose> bracket_poses_from_tag(const std::vector<cv::Mat>& frames, const CameraModel& camera, const Rig& rig,
                                         const Response& response, const std::string& where, std::vector<bool>* tracked = nullptr);

// Width (10-90 % rise, pixels) of the widest outer edge of a tag whose black square has
// these corners (any order around the square) in a grey frame; `cell_px` bounds the
// profiles to the tag's white border. 0 when no edge had contrast.
double tag_edge_width_px(const cv::Mat& grey, const std::array<cv::Point2d, 4>& corners, double cell_px);

}  // namespace pt
