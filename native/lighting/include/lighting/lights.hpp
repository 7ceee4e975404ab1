#pragma once
// Light sources from a world map (paper section 4.2.1), their energy split from the ambient
// residual, and identities that stay stable over frames.
#include "core/math.hpp"
#include "lighting/sh.hpp"

#include <opencv2/core.hpp>
#include <vector>

namespace pt {

struct Light {
    int id = -1;                   // stable id from LightTracker; -1 from a single extraction
    Vec3 direction{0, 0, 1};       // unit, marker frame M, toward the light
    cv::Vec3d rgb{0, 0, 0};        // irradiance it gives a surface facing it: sum (L - fill) omega
    double solid_angle_sr = 0;     // the texels it took from the map
    double angular_radius_deg = 0; // of a disc of that solid angle (sets shadow softness)
    double confidence = 0;         // [0,1]: share of its texels' energy above the ambient fill,
                                   // times their mean map confidence when weights are given
    bool clipped = false;          // a texel of it was clipped: rgb is a lower bound
    // Two spheres (lighting/near_field.hpp): the evidence for a position, when a light of the
    // second ball paired with this one; positioned when its parallax is significant.
    bool seen_by_both = false;
    bool positioned = false;
    double parallax_deg = 0, parallax_sigma_deg = 0;  // between the two balls' directions
    Vec3 position_m{0, 0, 0};        // M, where positioned
    Vec3 position_sigma_m{0, 0, 0};  // 1-sigma per axis of M
    // LightTracker: how far its detection moved since the previous update, and whether that is
    // more than the direction can be trusted to (moving: its confidence is lowered by as much).
    double motion_deg = 0;
    bool moving = false;
};

enum class LightMethod {
    Paper,      // max-filter downscale, threshold, connected clusters (the paper)
    MedianCut,  // Debevec's median cut: 2^levels regions of equal energy, one light each
    Adaptive,   // lights added while each explains min_share of what the SH9 ambient cannot
};

struct LightOptions {
    LightMethod method = LightMethod::Adaptive;
    int max_lights = 8;
    // Paper: rows of the max-filtered map, and the threshold as a fraction of its brightest texel.
    int paper_height = 32;
    double paper_threshold = 0.25;
    // Median cut: 2^levels lights.
    int median_cut_levels = 4;
    // Adaptive: stop when the next light adds less than min_share of the energy above the
    // ambient of the whole map; a light is the connected texels around a peak that are
    // brighter than region_fraction x the peak and 2 x the ambient, within max_radius_deg.
    double min_share = 0.05;
    double region_fraction = 0.05;
    double max_radius_deg = 15;
    // Clipping: texels where clip_mask != 0 (CV_8U or CV_32F, map size), or whose luminance
    // is >= clip_threshold (0: off), mark their light as clipped.
    cv::Mat clip_mask;
    double clip_threshold = 0;
    // Optional per-texel confidence (CV_32F, map size, [0,1]).
    cv::Mat weights;
};

struct LightExtraction {
    std::vector<Light> lights;  // sorted by luminance of rgb, brightest first
    cv::Mat ambient;            // the map with the lights' texels replaced by their fill
    Sh9 sh9, ambient_sh9;       // of the whole map and of the ambient
    double explained_share = 0; // of the energy above the whole map's SH9 ambient
};

LightExtraction extract_lights(const cv::Mat& env, const LightOptions& options = {});

// Irradiance at normal n of lights treated as directional: sum rgb max(0, n.d).
cv::Vec3d lights_irradiance(const std::vector<Light>& lights, const Vec3& n);

// Identities over frames: greedy matching by angle, exponential smoothing, hysteresis.
struct TrackerOptions {
    double match_deg = 8;    // a detection within this angle of a track continues it
    double smoothing = 0.25; // weight of the new detection in the running mean
    int appear_frames = 3;   // consecutive detections before a light is reported
    int vanish_frames = 3;   // consecutive misses before a reported light is dropped
    // A light whose detection moves between updates (moving_updates in a row) by more than the direction's
    // uncertainty, max(min_motion_deg, motion_radius_fraction x its angular radius), is moving:
    // flagged, its confidence scaled by uncertainty / motion. min_motion_deg covers a texel of a
    // 128-row map (1.4 deg) and the centroid's drift as the view's coverage changes.
    double min_motion_deg = 2.5;
    double motion_radius_fraction = 0.5;
    // ... in this many consecutive updates: one jump is an estimate settling (a bracket's short
    // member revealing a clipped light's core), a light that moves moves again.
    int moving_updates = 2;
    // A reported light missed in an update continues with an unmatched detection within this
    // angle (a jump past match_deg: a light moving fast), moving, rather than vanishing, if their
    // irradiances are within this factor of each other.
    double jump_deg = 30;
    double jump_brightness_ratio = 2;
};

class LightTracker {
public:
    explicit LightTracker(const TrackerOptions& options = {});
    // Feeds one frame's detections; returns the reported lights with stable ids (sorted by
    // luminance). A light that misses a frame is still reported, unchanged, until it has
    // missed vanish_frames frames in a row.
    std::vector<Light> update(const std::vector<Light>& detections);
    void reset();

private:
    struct Track {
        Light light;
        Vec3 detected{0, 0, 1};  // the last detection's direction (unsmoothed)
        int moved = 0;           // consecutive updates whose detection moved past its uncertainty
        int hits = 0, misses = 0;
        bool reported = false;
    };
    TrackerOptions options_;
    std::vector<Track> tracks_;
    int next_id_ = 1;
};

}  // namespace pt
