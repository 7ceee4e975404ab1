#pragma once
// The world map over time: each frame's unwrap is blended in by its confidence, with a
// half-life, so that a camera moving around the ball fills the blind cone behind it while
// the map still follows a changing scene.
//
// Per texel: W <- a W + c and S <- a S + c L, a = 0.5^(1 / half_life_frames), env = S / W,
// confidence = min(1, W). A texel seen with the same confidence every frame forgets an old
// value by the factor a per frame.
//
// How fast a switched-off light disappears, with the defaults (half-life 8 frames,
// refresh after 3 frames):
// - A change the refresh detects - the median relative change of the texels both maps hold
//   with confidence >= 0.5 above 35 %, or their energy changing by more than 50 % (a sun or a
//   dominant lamp switched off) - drops the history: the old light is gone from the map on
//   the 3rd changed frame (the two before are held back, not blended: they could be an
//   occluder passing in front of the ball).
// - A small light below those thresholds fades with the half-life: to 50 % of its old
//   radiance after 8 frames and to 10 % after ceil(log 0.1 / log a) = 27 frames (0.9 s at
//   30 Hz), for texels seen at steady confidence.
// Both figures are tested against the studio (accumulator_test.cpp).
//
// HDR (frames of different exposures, e.g. a cycled bracket): per texel and channel the
// accumulator keeps two running weighted means, decayed alike: what its in-range samples measured
// and what its clipped samples bound. When the frame carries its codes (UnwrapResult::code_min/max),
// a sample clipped in any channel, or where a shorter exposure's brightest tap (tap_max) reaches
// this frame's full scale, is a bound in every channel (hdr's clipped_sample, the rule
// merge_directions applies: JPEG's chroma and ringing pull a clipped sun's codes into range); a
// shorter frame that shows an earlier longer one's bright in-range samples so takes them out of the
// measurement (they are kept apart for it, the suspects). An in-range sample is weighted by hdr's
// sample_weight of its four taps (the hat of the worst, or of the brightest where a near-black tap
// sits beside a bright in-range one: the edge of a sun), normalised to 1 at mid-scale, so the
// exposure that sees a texel in range dominates it; a near-black one (at or below hdr_low_code)
// by hdr_fallback_weight only, so that a texel dark in every frame still reads its dark value.
// The map reads the measurement, or the bound where the bound says more (none measured, or the
// bound's mean 25 % above the measured mean: a light that moved in); that channel is then clipped,
// a lower bound (clipped()). Latency:
// a full bracket of N exposures is merged N frames after its first frame; its short
// exposure's weight then decays with the half-life until the cycle brings it again.
// The change test takes the bounds into account, so exposures of one scene agree: a texel
// clipped in the frame (a lower bound) or dim (max code <= compare_low_code: at most
// `dark_bound`, the radiance of that code at the frame's exposure) compares as the map's
// value clamped into what the frame allows; a texel clipped in the map likewise; a texel the map
// holds only from dim samples (dim(): a short exposure's shadows, whose 8-bit steps and JPEG
// errors are tens of per cent) is left out, so a longer exposure that measures it is no change.
//
// The local change test (a light that moved, switched off or on, a door opened: a part of the
// ball too small to move the median or the energy), over the texels both hold with at least
// change_min_confidence (a small ball's texels stay below compare_min_confidence, most of them
// interpolated between its pixels): per texel the log ratio
// r = ln(L_new / L_map) (both floored at 5 % of the map's median), its median m removed (a
// global shift is the refresh's business) and its noise from the frame itself: the robust
// spread s = 1.4826 MAD(r) over the compared texels, with the relative step of the texel's
// 8-bit code, change_code_noise x 2.2 / code (a gamma-2.2-like response), added in quadrature.
// A texel is inconsistent when |r - m| > max(change_min_log, change_sigmas x that noise);
// isolated ones (noise, JPEG's edges) are dropped by a 3 x 3 opening. The remaining texels are
// the change: its solid angle (`changed_sr`) at or above min_changed_sr makes the frame
// `local` (a changed part of the scene), and its texels forget their history: their old
// weight is capped at stale_weight (frames of confidence 1), so the frame's value takes
// ~1 / (1 + stale_weight) of the texel at once instead of 1 / (weight + 1). Texels `exclude`
// marks (the probe's: around the camera's recent directions, where the photographer's own
// reflection moves with the camera) count neither for the test nor forget.
#include "unwrap/unwrap.hpp"

#include <opencv2/core.hpp>
#include <vector>

namespace pt {

struct AccumulatorOptions {
    double half_life_frames = 8;
    double compare_min_confidence = 0.5;  // texels compared must be this sure in both maps
    int min_compare_texels = 64;          // fewer in common: no comparison (accept the frame)
    double refresh_median_change = 0.35;  // median of |L_new - L_old| / L_old (luminance)
    double refresh_energy_change = 0.5;   // |E_new - E_old| / max(E_new, E_old), solid-angle weighted
    int refresh_frames = 3;               // consecutive changed frames, agreeing with each other
    // HDR weighting of frames that carry codes (see above); hdr's MergeOptions defaults.
    int hdr_low_code = 5, hdr_high_code = 250;
    double hdr_fallback_weight = 1e-3;    // < the hat's smallest (1 / 122.5)
    int compare_low_code = 24;            // 8-bit steps below this exceed ~5 % of the value
    // The local change test (see above).
    double change_min_confidence = 0.05;  // texels it compares: both at least this sure (a small ball's are ~0.1-0.3)
    double change_sigmas = 3;             // a texel is inconsistent beyond this many noise sigmas
    double change_min_log = 0.15;         // ... and beyond this |log ratio| (16 %)
    double change_code_noise = 2;         // codes of noise in a sample (sensor and JPEG)
    double min_changed_sr = 0.006;        // a changed part this large (sr, a disc of ~2.5 deg) is a change
    double stale_weight = 0.25;           // a changed texel's old weight is capped at this

    void validate() const;
    // Frames after which a texel keeps `fraction` of an old value: log(fraction) / log(a).
    double frames_to_fade(double fraction) const;
};

// How a frame's unwrap differs from the map, over the texels both hold with confidence.
struct MapChange {
    int texels = 0;              // compared
    bool comparable = false;     // texels >= min_compare_texels
    double median_change = 0;    // median relative luminance change
    double energy_change = 0;    // relative change of the solid-angle weighted luminance sum
    bool large = false;          // above either refresh threshold
    // The local change test (see above), over the compared texels `exclude` leaves.
    double noise = 0;            // the robust spread of the log ratio, s
    double changed_sr = 0;       // solid angle of the changed texels
    double changed_fraction = 0; // ... of the compared solid angle
    double changed_energy = 0;   // their |L_new - L_map| over the compared max(L_new, L_map), solid-angle weighted
    bool local = false;          // changed_sr >= min_changed_sr: a part of the scene changed
};

enum class AccumulateOutcome {
    Blended = 0,    // the frame is in the map
    Held = 1,       // a large change: held back until it persists (or is an occluder passing)
    Refreshed = 2,  // the change persisted: history dropped, the map is the held frames
};

class WorldAccumulator {
public:
    WorldAccumulator(int env_height, const AccumulatorOptions& options = AccumulatorOptions());

    // Compares, then blends, holds or refreshes (see AccumulateOutcome).
    // `dark_bound` (radiance, 0: none) as above, for frames with codes.
    // `exclude` (CV_8U of the map's size, may be empty): texels the local change test leaves out.
    // A blended frame whose change is `local` makes its changed texels forget (see above).
    AccumulateOutcome submit(const UnwrapResult& frame, MapChange* change = nullptr, double dark_bound = 0,
                             const cv::Mat& exclude = cv::Mat());
    // The plain blend (no change test).
    void blend(const UnwrapResult& frame);
    // `changed` (may be null): CV_8U, 1 on the changed texels of the local test.
    MapChange compare(const UnwrapResult& frame, double dark_bound = 0, const cv::Mat& exclude = cv::Mat(),
                      cv::Mat* changed = nullptr) const;
    void reset();

    cv::Mat environment() const;  // CV_32FC3, 0 where nothing was seen
    cv::Mat confidence() const;   // CV_32F, min(1, W)
    // CV_8U, bit c set where channel c's clipped samples say more than its measured ones: none
    // measured, or the mean of its bounds 25 % above the mean of its measured values (a measurement
    // at or above its bounds satisfies them, however many frames clipped there: in a bracket
    // most members are bounds at the sun that the short one measures). A channel in range only
    // in samples another channel clipped reads its bound and is not clipped (merge_directions'
    // channel-wise fallback). The radiance where clipped is a lower bound.
    cv::Mat clipped() const;
    // CV_8U, 1 where the texel's samples were all dim (their mean HDR weight below that of
    // compare_low_code: a short exposure's shadows): the change test leaves it out.
    cv::Mat dim() const;
    // Solid-angle weighted mean of confidence() over the sphere of directions, [0, 1].
    double mean_confidence() const;
    int64_t frames_blended() const { return frames_; }
    int held_frames() const { return static_cast<int>(held_.size()); }
    int height() const { return rows_; }
    const AccumulatorOptions& options() const { return options_; }

private:
    // A running weighted mean, kept as its mean and weight: decay scales the weight only.
    struct RunningMean {
        float mean = 0, weight = 0;
        void add(float value, float w) {
            if (!(w > 0)) return;
            weight += w;
            mean += (value - mean) * (w / weight);
        }
        void add(const RunningMean& other) { add(other.mean, other.weight); }
        // A weight at float's floor is none (its texel unseen for ~800 half-lives): no denormals.
        void decay(float a) { weight = weight * a >= 1e-30f ? weight * a : 0.0f; }
    };
    // One texel's state, per channel: what its in-range samples measured (`measured`: weight c x
    // hat; a near-black sample only hdr_fallback_weight x c, so that a texel dark in every frame
    // shows its dark value), the part of that measurement from the suspect samples (`suspect`,
    // held apart so that a shorter frame's evidence drops them whole), and what its clipped
    // samples bound (`bound`: weight c). The brightest evidence seen (UnwrapResult::tap_max, decayed
    // with the samples) makes a sample clipped where it reaches the sample's full scale (hdr's
    // clipped_sample); the suspects are the in-range samples that read bright (>= kRingingFloor) at
    // the smallest full scale so far (suspect_full_scale, 0: none), and leave the texel when a later
    // shorter frame's evidence reaches it. `bound_in_range`: bit c set where a clipped sample read
    // channel c in range (another channel or the evidence clipped it): an unmeasured channel there
    // takes its bound as its value and is not clipped (merge_directions' channel-wise fallback).
    struct Texel {
        float coverage = 0;  // sum of c
        RunningMean measured[3], suspect[3], bound[3];
        float brightest = 0, suspect_full_scale = 0;
        uint8_t bound_in_range = 0;
    };
    // The one decision environment() and clipped() share: channel k's bound says more than its
    // measurement (none, or the bound's mean above kBoundOverMeasured x the measured mean).
    static bool bound_over_measured(const RunningMean& measured, const RunningMean& bound);
    static RunningMean measurement(const Texel& t, int k);  // measured and suspect together
    // environment(), clipped(), dim() in one pass (each may be null).
    void read_maps(cv::Mat* env, cv::Mat* clipped, cv::Mat* dim) const;
    // a: the reference (clipped_a: its clip bits, may be empty); b: the newcomer, whose codes
    // (if any) and dark_bound bound its values.
    MapChange compare_maps(const cv::Mat& env_a, const cv::Mat& conf_a, const cv::Mat& clipped_a, const cv::Mat& dim_a,
                           const UnwrapResult& b, double dark_bound, const cv::Mat& exclude = cv::Mat(),
                           cv::Mat* changed = nullptr) const;
    // Caps the old weight of the `changed` texels at stale_weight.
    void forget(const cv::Mat& changed);
    AccumulatorOptions options_;
    double decay_;
    int rows_, cols_;
    std::vector<Texel> texels_;  // row-major, rows_ x cols_
    std::vector<double> row_omega_;
    std::vector<UnwrapResult> held_;
    int64_t frames_ = 0;
};

}  // namespace pt
