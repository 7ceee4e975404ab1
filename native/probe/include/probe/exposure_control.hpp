#pragma once
// The probe's exposure loop for live sources whose exposure the host sets (a V4L2 camera, the
// studio's live source): from each frame's sphere pixels it proposes the next frame's exposure,
// as a camera's auto exposure would, but metering the ball instead of the whole frame, and it
// brackets when the ball's range exceeds one exposure.
//
// - The base exposure puts the ball's median code (max channel) at target_code (mid-grey):
//   linearised through the response, so one step lands near the target; a median clipped
//   (>= 250) or black (<= 5) says only "far off", and the step is max_step. Steps smaller than
//   deadband_stops are not taken (noise would make the loop hunt).
// - Bracket: when the base exposure is within 1 stop of its target and still clips at least
//   bracket_min_clipped_pixels of the ball (a sun, a lamp, a bright window), the cycle becomes
//   base, base / 16, ... (bracket_step_stops apart): a shorter member is added while the
//   shortest still clips or its brightest pixel reads above headroom_code (a sun at the edge of
//   clipping loses its rim taps to the clip; up to max_bracket members), the shortest is
//   dropped when the one before it has that headroom, and the bracket ends when the base
//   itself no longer clips.
// - Before the sphere is located (the tag unreadable because the exposure is far off) the
//   frame's median code is metered instead.
// Each frame's measures are attributed to the member whose exposure it carries (a camera that
// applies an exposure late reports the old one): frames matching no member move nothing.
#include "core/response.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pt {

struct ExposureControlOptions {
    int target_code = 118;               // the ball's median at mid-grey (sRGB 0.18)
    double max_step = 8;                 // largest change per frame, factor
    double deadband_stops = 0.25;        // smaller corrections are not made
    int bracket_min_clipped_pixels = 1;  // the base clipping this many of the ball's pixels brackets
    int headroom_code = 200;             // the shortest member's brightest pixel above this: one shorter
    double bracket_step_stops = 4;
    int max_bracket = 5;                 // members, base included
    double min_exposure_s = 1e-6, max_exposure_s = 1;

    void validate() const;
};

// What a frame says about its exposure (ProbeResult's measures).
struct ExposureMeasure {
    double exposure_s = 0;      // the exposure the frame carries
    bool ball = false;          // the sphere's pixels were measured
    int median_code = 0;        // of the ball's pixels (max channel), or the frame's without a ball
    int64_t clipped_pixels = 0; // of the ball (>= bright code)
    int max_code = 0;           // the ball's brightest pixel (max channel)
};

class ExposureController {
public:
    ExposureController(const Response& response, const ExposureControlOptions& options = {});
    // The exposure for the next frame. `member` (may be null): the cycle's member this frame
    // was attributed to (0 the base), -1 when its exposure matches none.
    double update(const ExposureMeasure& m, int* member = nullptr);
    const std::vector<double>& cycle() const { return cycle_; }  // base first, then shorter
    bool bracketing() const { return cycle_.size() > 1; }
    // |log2(exposure / target)| of the base's last measure: 0 on target (infinity before one).
    double base_error_stops() const { return base_error_stops_; }

private:
    void rebuild(size_t members);
    Response response_;
    ExposureControlOptions options_;
    std::vector<double> cycle_;
    std::vector<int> max_code_;  // the last brightest code per member (-1: not measured yet)
    size_t next_ = 0;
    double base_error_stops_;
};

}  // namespace pt
