#include "probe/exposure_control.hpp"
#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pt {

void ExposureControlOptions::validate() const {
    require(target_code > 5 && target_code < 250, "exposure_control.target_code: must be in (5, 250)");
    require(max_step > 1 && std::isfinite(max_step), "exposure_control.max_step: must be > 1");
    require(deadband_stops >= 0 && deadband_stops < 2, "exposure_control.deadband_stops: must be in [0, 2)");
    require(bracket_min_clipped_pixels >= 1, "exposure_control.bracket_min_clipped_pixels: must be >= 1");
    require(headroom_code > 5 && headroom_code < 250, "exposure_control.headroom_code: must be in (5, 250)");
    require(bracket_step_stops >= 1 && bracket_step_stops <= 8, "exposure_control.bracket_step_stops: must be 1..8");
    require(max_bracket >= 1 && max_bracket <= 8, "exposure_control.max_bracket: must be 1..8");
    require(min_exposure_s > 0 && min_exposure_s < max_exposure_s, "exposure_control.min_exposure_s, max_exposure_s: need 0 < min < max");
}

ExposureController::ExposureController(const Response& response, const ExposureControlOptions& options)
    : response_(response), options_(options), base_error_stops_(std::numeric_limits<double>::infinity()) {
    options_.validate();
}

void ExposureController::rebuild(size_t members) {
    const double base = cycle_.front(), step = std::exp2(options_.bracket_step_stops);
    cycle_.resize(members);
    max_code_.resize(members, -1);
    for (size_t k = 1; k < members; ++k) cycle_[k] = std::max(options_.min_exposure_s, cycle_[k - 1] / step);
    cycle_.front() = base;
    if (next_ >= members) next_ = 0;
}

double ExposureController::update(const ExposureMeasure& m, int* member_out) {
    require(m.exposure_s > 0 && std::isfinite(m.exposure_s), "exposure control: the frame's exposure must be > 0");
    if (cycle_.empty()) {
        cycle_ = {std::clamp(m.exposure_s, options_.min_exposure_s, options_.max_exposure_s)};
        max_code_ = {-1};
    }
    // The member this frame was taken at.
    size_t member = 0;
    double best = 1e300;
    for (size_t k = 0; k < cycle_.size(); ++k) {
        const double d = std::fabs(std::log(m.exposure_s / cycle_[k]));
        if (d < best) best = d, member = k;
    }
    const bool matches = best < std::log(1.15);
    if (member_out) *member_out = matches ? static_cast<int>(member) : -1;
    if (matches && m.ball) max_code_[member] = m.max_code;
    if (matches && member == 0) {
        const int code = m.median_code;
        double factor;
        if (code >= 250) factor = 1 / options_.max_step;
        else if (code <= 5) factor = options_.max_step;
        else
            factor = std::clamp(response_.to_linear(options_.target_code / 255.0) / std::max(1e-9, response_.to_linear(code / 255.0)),
                                1 / options_.max_step, options_.max_step);
        base_error_stops_ = std::fabs(std::log2(factor));
        if (base_error_stops_ > options_.deadband_stops)
            cycle_.front() = std::clamp(m.exposure_s * factor, options_.min_exposure_s, options_.max_exposure_s);
        size_t members = cycle_.size();
        if (m.ball && m.clipped_pixels < options_.bracket_min_clipped_pixels) members = 1;  // one exposure holds the ball
        else if (m.ball && members == 1 && base_error_stops_ < 1 && options_.max_bracket > 1) members = 2;
        rebuild(members);
    } else if (matches && m.ball && member + 1 == cycle_.size()) {
        // The shortest member: shorter still while it lacks headroom; dropped when the one before has it.
        const int headroom = options_.headroom_code;
        if (m.max_code > headroom && static_cast<int>(cycle_.size()) < options_.max_bracket && cycle_.back() > options_.min_exposure_s)
            rebuild(cycle_.size() + 1);
        else if (cycle_.size() > 2 && max_code_[member - 1] >= 0 && max_code_[member - 1] <= headroom)
            rebuild(cycle_.size() - 1);
    }
    next_ = (next_ + 1) % cycle_.size();
    return cycle_[next_];
}

}  // namespace pt
