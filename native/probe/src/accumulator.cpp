#include "probe/accumulator.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"
#include "hdr/hdr.hpp"

#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cmath>

namespace pt {
namespace {

// A channel is clipped over its measurement when its bound exceeds it beyond the measurement's
// noise: a bright sample the evidence made a bound (read >= kRingingFloor) measures the texel as
// well as the short member's few codes do, and JPEG's error on those is tens of per cent.
constexpr float kBoundOverMeasured = 1.25f;

float luma(const cv::Vec3f& c) { return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]; }

}  // namespace

void AccumulatorOptions::validate() const {
    require(half_life_frames > 0 && std::isfinite(half_life_frames), "accumulator.half_life_frames: must be > 0");
    require(compare_min_confidence > 0 && compare_min_confidence <= 1, "accumulator.compare_min_confidence: must be in (0, 1]");
    require(change_min_confidence > 0 && change_min_confidence <= 1, "accumulator.change_min_confidence: must be in (0, 1]");
    require(min_compare_texels >= 1, "accumulator.min_compare_texels: must be >= 1");
    require(refresh_median_change > 0, "accumulator.refresh_median_change: must be > 0");
    require(refresh_energy_change > 0, "accumulator.refresh_energy_change: must be > 0");
    require(refresh_frames >= 1 && refresh_frames <= 64, "accumulator.refresh_frames: must be 1..64");
    require(hdr_low_code >= 0 && hdr_low_code + 2 < hdr_high_code && hdr_high_code <= 255,
            "accumulator.hdr_low_code, hdr_high_code: need 0 <= low < high - 2 <= 253");
    require(hdr_fallback_weight > 0 && hdr_fallback_weight < 1, "accumulator.hdr_fallback_weight: must be in (0, 1)");
    require(compare_low_code >= 0 && compare_low_code < hdr_high_code, "accumulator.compare_low_code: must be in [0, hdr_high_code)");
    require(change_sigmas > 0 && std::isfinite(change_sigmas), "accumulator.change_sigmas: must be > 0");
    require(change_min_log >= 0 && std::isfinite(change_min_log), "accumulator.change_min_log: must be >= 0");
    require(change_code_noise >= 0 && std::isfinite(change_code_noise), "accumulator.change_code_noise: must be >= 0");
    require(min_changed_sr > 0 && min_changed_sr <= 4 * kPi, "accumulator.min_changed_sr: must be in (0, 4 pi]");
    require(stale_weight > 0 && std::isfinite(stale_weight), "accumulator.stale_weight: must be > 0");
}

double AccumulatorOptions::frames_to_fade(double fraction) const {
    return std::log(fraction) / std::log(std::pow(0.5, 1.0 / half_life_frames));
}

WorldAccumulator::WorldAccumulator(int env_height, const AccumulatorOptions& options)
    : options_(options), decay_(std::pow(0.5, 1.0 / options.half_life_frames)) {
    options_.validate();
    require(env_height >= 2 && env_height <= 4096, "env_height: must be 2..4096");
    sum_ = cv::Mat(env_height, 2 * env_height, CV_32FC3, cv::Scalar::all(0));
    rweight_ = sum_.clone();
    valid_ = sum_.clone();
    clipw_ = sum_.clone();
    valid_sum_ = sum_.clone();
    clip_sum_ = sum_.clone();
    weight_ = cv::Mat(env_height, 2 * env_height, CV_32F, cv::Scalar(0));
    brightest_ = weight_.clone();
    suspect_sum_ = sum_.clone();
    suspect_weight_ = sum_.clone();
    channel_sum_ = sum_.clone();
    channel_weight_ = sum_.clone();
    valid_full_scale_ = weight_.clone();
    for (int v = 0; v < env_height; ++v) row_omega_.push_back(envmap_texel_solid_angle(v, 2 * env_height, env_height));
}

void WorldAccumulator::reset() {
    for (cv::Mat* m : {&sum_, &rweight_, &valid_, &clipw_, &valid_sum_, &clip_sum_, &weight_, &brightest_, &valid_full_scale_,
                         &suspect_sum_, &suspect_weight_, &channel_sum_, &channel_weight_})
        m->setTo(cv::Scalar::all(0));
    held_.clear();
    frames_ = 0;
}

void WorldAccumulator::blend(const UnwrapResult& f) {
    require(f.env.size() == sum_.size() && f.env.type() == CV_32FC3 && f.confidence.size() == weight_.size() &&
                f.confidence.type() == CV_32F,
            "accumulator: the frame's map is not " + std::to_string(sum_.cols) + "x" + std::to_string(sum_.rows));
    const bool codes = !f.code_min.empty() && !f.code_max.empty();
    require(!codes || (f.code_min.size() == sum_.size() && f.code_min.type() == CV_8UC3 && f.code_max.size() == sum_.size() &&
                       f.code_max.type() == CV_8UC3),
            "accumulator: the frame's codes are not 8-bit RGB of the map's size");
    const float a = static_cast<float>(decay_);
    const int lo_code = options_.hdr_low_code, hi_code = options_.hdr_high_code;
    const float peak = hat_weight((lo_code + hi_code) / 2, lo_code, hi_code);
    const float fallback = static_cast<float>(options_.hdr_fallback_weight);
    const int dim_code = kDimCode;
    const bool tops = codes && f.tap_max.size() == sum_.size() && f.tap_max.type() == CV_32F && f.full_scale_radiance > 0;
    const float full_scale = static_cast<float>(f.full_scale_radiance);
    for (int v = 0; v < sum_.rows; ++v) {
        cv::Vec3f* s = sum_.ptr<cv::Vec3f>(v);
        cv::Vec3f* rw = rweight_.ptr<cv::Vec3f>(v);
        cv::Vec3f* vw = valid_.ptr<cv::Vec3f>(v);
        cv::Vec3f* cw = clipw_.ptr<cv::Vec3f>(v);
        float* w = weight_.ptr<float>(v);
        const cv::Vec3f* e = f.env.ptr<cv::Vec3f>(v);
        const float* c = f.confidence.ptr<float>(v);
        const cv::Vec3b* lo = codes ? f.code_min.ptr<cv::Vec3b>(v) : nullptr;
        const cv::Vec3b* hi = codes ? f.code_max.ptr<cv::Vec3b>(v) : nullptr;
        const float* top = tops ? f.tap_max.ptr<float>(v) : nullptr;
        cv::Vec3f* vs = valid_sum_.ptr<cv::Vec3f>(v);
        cv::Vec3f* cs = clip_sum_.ptr<cv::Vec3f>(v);
        float* seen = brightest_.ptr<float>(v);
        float* vfs = valid_full_scale_.ptr<float>(v);
        cv::Vec3f* ss = suspect_sum_.ptr<cv::Vec3f>(v);
        cv::Vec3f* sw = suspect_weight_.ptr<cv::Vec3f>(v);
        cv::Vec3f* chs = channel_sum_.ptr<cv::Vec3f>(v);
        cv::Vec3f* chw = channel_weight_.ptr<cv::Vec3f>(v);
        for (int u = 0; u < sum_.cols; ++u) {
            bool clipped = false;
            if (codes && c[u] > 0) {
                if (tops) {
                    // This frame's brightest tap says the suspect samples (an earlier longer
                    // exposure's, full scale vfs, read bright) were above full scale there
                    // (clipped_sample): they leave the texel; its other samples stay (a shorter
                    // member's measurement of the sun it already holds).
                    const float evidence = clip_evidence(hi[u], top[u]);
                    if (vfs[u] > 0 && evidence >= vfs[u]) {
                        // A weight left at rounding's level is none (its mean would be noise).
                        const auto take_out = [](float& sum, float& weight, float suspect_sum, float suspect_weight) {
                            weight -= suspect_weight, sum -= suspect_sum;
                            if (weight <= 1e-5f * suspect_weight || sum < 0) weight = sum = 0;
                        };
                        for (int k = 0; k < 3; ++k) {
                            take_out(s[u][k], rw[u][k], ss[u][k], sw[u][k]);
                            take_out(vs[u][k], vw[u][k], ss[u][k], sw[u][k]);
                            take_out(chs[u][k], chw[u][k], ss[u][k], sw[u][k]);
                        }
                        ss[u] = sw[u] = cv::Vec3f(0, 0, 0);
                        vfs[u] = 0;
                    }
                    seen[u] = std::max(seen[u], evidence);
                }
                clipped = clipped_sample(hi[u], hi_code, seen[u], tops ? f.full_scale_radiance : 0.0);
            }
            w[u] = w[u] * a + c[u];
            bool measured = false;
            cv::Vec3f sample_valid(0, 0, 0);
            for (int k = 0; k < 3; ++k) {
                float wk = c[u], valid = c[u], clip = 0, own = c[u];
                if (codes) {
                    // hdr's sample weight: a clipped sample leaves a bound, a black tap beside a bright one counts.
                    const float h_channel = sample_weight(lo[u][k], hi[u][k], lo_code, hi_code, dim_code) / peak;
                    const float h = clipped ? 0.0f : h_channel;
                    own = c[u] * h_channel;
                    valid = c[u] * h;
                    wk = h > 0 ? valid : c[u] * fallback;
                    clip = clipped ? c[u] * fallback : 0.0f;
                    measured = measured || h > 0;
                }
                s[u][k] = s[u][k] * a + e[u][k] * wk;
                rw[u][k] = rw[u][k] * a + wk;
                vw[u][k] = vw[u][k] * a + valid;
                cw[u][k] = cw[u][k] * a + clip;
                vs[u][k] = vs[u][k] * a + e[u][k] * valid;
                cs[u][k] = cs[u][k] * a + e[u][k] * clip;
                ss[u][k] *= a, sw[u][k] *= a;
                chs[u][k] = chs[u][k] * a + e[u][k] * own;
                chw[u][k] = chw[u][k] * a + own;
                sample_valid[k] = codes ? valid : 0.0f;
            }
            if (tops) {
                seen[u] *= a;  // forgotten as the samples are (a scene that changes)
                // Only a sample that read bright can be a clip JPEG's ringing hid (clipped_sample's
                // kRingingFloor): a dim one is a measurement, whatever a shorter frame shows beside it
                // (a moving camera's carried pose puts the short frame's sun a texel or two off).
                const bool bright = std::max({hi[u][0], hi[u][1], hi[u][2]}) >= kRingingFloor;
                // The suspects are the bright samples of the shortest full scale (the longest
                // exposure) so far: a shorter member's evidence can call them clipped. A shorter
                // one's own bright sample stays a measurement (a moving camera's middle member must
                // not take the shortest one's sun out of the map).
                if (measured && bright && (vfs[u] <= 0 || full_scale <= vfs[u])) {
                    if (full_scale < vfs[u] || vfs[u] <= 0) ss[u] = sw[u] = cv::Vec3f(0, 0, 0), vfs[u] = full_scale;
                    ss[u] += e[u].mul(sample_valid);
                    sw[u] += sample_valid;
                }
            }
        }
    }
    ++frames_;
}

// A held frame's own bounds, from its codes: clipped (bit per channel at or above high_code) and
// dim (every channel at or below compare_low_code), as the map's clipped() and dim() say them.
static void code_bounds(const UnwrapResult& f, const AccumulatorOptions& o, cv::Mat& clipped, cv::Mat& dim) {
    clipped.release(), dim.release();
    if (f.code_max.empty()) return;
    clipped = cv::Mat(f.code_max.size(), CV_8U, cv::Scalar(0));
    dim = clipped.clone();
    for (int v = 0; v < f.code_max.rows; ++v) {
        const cv::Vec3b* hi = f.code_max.ptr<cv::Vec3b>(v);
        for (int u = 0; u < f.code_max.cols; ++u) {
            for (int k = 0; k < 3; ++k)
                if (hi[u][k] >= o.hdr_high_code) clipped.at<uint8_t>(v, u) |= static_cast<uint8_t>(1u << k);
            dim.at<uint8_t>(v, u) = std::max({hi[u][0], hi[u][1], hi[u][2]}) <= o.compare_low_code;
        }
    }
}

MapChange WorldAccumulator::compare_maps(const cv::Mat& env_a, const cv::Mat& conf_a, const cv::Mat& clipped_a, const cv::Mat& dim_a,
                                         const UnwrapResult& b, double dark_bound, const cv::Mat& exclude, cv::Mat* changed) const {
    const cv::Mat& env_b = b.env;
    const cv::Mat& conf_b = b.confidence;
    const bool codes = !b.code_min.empty() && !b.code_max.empty();
    // env_a/conf_a: the reference (W for the map); env_b/conf_b: the newcomer.
    MapChange out;
    if (changed) *changed = cv::Mat(env_a.size(), CV_8U, cv::Scalar(0));
    require(exclude.empty() || (exclude.size() == env_a.size() && exclude.type() == CV_8U),
            "accumulator: the exclude mask is not 8-bit of the map's size");
    std::vector<float> la, lb;
    std::vector<double> omega;
    std::vector<int> where, code;  // texel index v * cols + u; the newcomer's top code (-1: none)
    std::vector<uint8_t> strong;   // both confident enough for the refresh's figures
    const float cmin = static_cast<float>(options_.compare_min_confidence);
    const float lmin = std::min(cmin, static_cast<float>(options_.change_min_confidence));
    for (int v = 0; v < env_a.rows; ++v) {
        const cv::Vec3f* ea = env_a.ptr<cv::Vec3f>(v);
        const cv::Vec3f* eb = env_b.ptr<cv::Vec3f>(v);
        const float* ca = conf_a.ptr<float>(v);
        const float* cb = conf_b.ptr<float>(v);
        const uint8_t* clip_a = clipped_a.empty() ? nullptr : clipped_a.ptr<uint8_t>(v);
        const uint8_t* dark_a = dim_a.empty() ? nullptr : dim_a.ptr<uint8_t>(v);
        const cv::Vec3b* hi = codes ? b.code_max.ptr<cv::Vec3b>(v) : nullptr;
        for (int u = 0; u < env_a.cols; ++u) {
            if (ca[u] < lmin || cb[u] < lmin) continue;
            // Only dim samples in the reference (a short exposure's shadows): its 8-bit steps and
            // JPEG's near-black errors exceed the thresholds, so it says nothing about change.
            if (dark_a && dark_a[u] && !(clip_a && clip_a[u])) continue;
            double a_l = luma(ea[u]), b_l = luma(eb[u]);
            // What the newcomer allows: [b, inf) clipped, [0, max(b, dark_bound)] dim, else b.
            if (hi) {
                const int top = std::max({hi[u][0], hi[u][1], hi[u][2]});
                if (top >= options_.hdr_high_code) b_l = std::max(b_l, a_l);
                else if (dark_bound > 0 && top <= options_.compare_low_code) b_l = std::min(a_l, std::max(b_l, dark_bound));
            }
            if (clip_a && clip_a[u] && b_l > a_l) a_l = b_l;  // the map holds a lower bound there
            la.push_back(static_cast<float>(a_l));
            lb.push_back(static_cast<float>(b_l));
            omega.push_back(row_omega_[v]);
            where.push_back(v * env_a.cols + u);
            strong.push_back(ca[u] >= cmin && cb[u] >= cmin);
            code.push_back(hi ? std::max({hi[u][0], hi[u][1], hi[u][2]}) : -1);
        }
    }
    // The refresh's figures over the texels both hold with compare_min_confidence; the local
    // test below over every texel both hold with change_min_confidence.
    std::vector<float> strong_a, strong_b;
    std::vector<double> strong_omega;
    for (size_t i = 0; i < la.size(); ++i)
        if (strong[i]) strong_a.push_back(la[i]), strong_b.push_back(lb[i]), strong_omega.push_back(omega[i]);
    out.texels = static_cast<int>(strong_a.size());
    out.comparable = out.texels >= options_.min_compare_texels;
    if (static_cast<int>(la.size()) < options_.min_compare_texels) return out;
    // Relative change against the old value, floored at 5 % of the old median so that
    // noise in black texels does not count as change.
    auto floor_of = [](std::vector<float> values) {
        std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
        return 0.05 * values[values.size() / 2] + 1e-9;
    };
    if (out.comparable) {
        const double floor = floor_of(strong_a);
        std::vector<float> rel(strong_a.size());
        double ea_sum = 0, eb_sum = 0;
        for (size_t i = 0; i < strong_a.size(); ++i) {
            rel[i] = static_cast<float>(std::fabs(strong_b[i] - strong_a[i]) / std::max<double>(strong_a[i], floor));
            ea_sum += strong_a[i] * strong_omega[i];
            eb_sum += strong_b[i] * strong_omega[i];
        }
        std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
        out.median_change = rel[rel.size() / 2];
        out.energy_change = std::fabs(eb_sum - ea_sum) / std::max({ea_sum, eb_sum, 1e-12});
        out.large = out.median_change > options_.refresh_median_change || out.energy_change > options_.refresh_energy_change;
    }
    const double floor = floor_of(la);

    // The local test (accumulator.hpp): log ratios against their median, over their own noise.
    std::vector<float> r(la.size());
    for (size_t i = 0; i < la.size(); ++i)
        r[i] = static_cast<float>(std::log(std::max<double>(lb[i], floor) / std::max<double>(la[i], floor)));
    std::vector<float> dev = r;
    std::nth_element(dev.begin(), dev.begin() + dev.size() / 2, dev.end());
    const double m = dev[dev.size() / 2];
    for (size_t i = 0; i < r.size(); ++i) dev[i] = static_cast<float>(std::fabs(r[i] - m));
    std::nth_element(dev.begin(), dev.begin() + dev.size() / 2, dev.end());
    out.noise = 1.4826 * dev[dev.size() / 2];
    // A texel's deviation is its distance to the other map's 3 x 3 range (log, median removed),
    // the smaller of both ways: an edge the pose's jitter moves by a texel is no change.
    const float big = 1e30f;
    cv::Mat a_lo(env_a.size(), CV_32F, cv::Scalar(big)), a_hi(env_a.size(), CV_32F, cv::Scalar(-big));
    cv::Mat b_lo = a_lo.clone(), b_hi = a_hi.clone();
    for (size_t i = 0; i < r.size(); ++i) {
        const float la_log = static_cast<float>(std::log(std::max<double>(la[i], floor)) + m);
        const float lb_log = static_cast<float>(std::log(std::max<double>(lb[i], floor)));
        reinterpret_cast<float*>(a_lo.data)[where[i]] = reinterpret_cast<float*>(a_hi.data)[where[i]] = la_log;
        reinterpret_cast<float*>(b_lo.data)[where[i]] = reinterpret_cast<float*>(b_hi.data)[where[i]] = lb_log;
    }
    const cv::Mat box = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
    for (cv::Mat* lo : {&a_lo, &b_lo}) cv::erode(*lo, *lo, box);
    for (cv::Mat* hi : {&a_hi, &b_hi}) cv::dilate(*hi, *hi, box);
    auto outside = [](float x, float lo, float hi) { return x < lo ? lo - x : (x > hi ? x - hi : 0.0f); };
    cv::Mat inconsistent(env_a.size(), CV_8U, cv::Scalar(0));
    for (size_t i = 0; i < r.size(); ++i) {
        const int k = where[i];
        const float la_log = static_cast<float>(std::log(std::max<double>(la[i], floor)) + m);
        const float lb_log = static_cast<float>(std::log(std::max<double>(lb[i], floor)));
        const float dev_i = std::min(outside(lb_log, reinterpret_cast<float*>(a_lo.data)[k], reinterpret_cast<float*>(a_hi.data)[k]),
                                     outside(la_log, reinterpret_cast<float*>(b_lo.data)[k], reinterpret_cast<float*>(b_hi.data)[k]));
        const double step = code[i] >= 0 ? options_.change_code_noise * 2.2 / std::max(1, code[i]) : 0.0;
        const double limit = std::max(options_.change_min_log, options_.change_sigmas * std::hypot(out.noise, step));
        if (dev_i > limit) inconsistent.data[k] = 1;
    }
    cv::Mat opened;
    cv::morphologyEx(inconsistent, opened, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    double compared_sr = 0, compared_energy = 0, changed_energy = 0;
    for (size_t i = 0; i < r.size(); ++i) {
        if (!exclude.empty() && exclude.data[where[i]]) continue;
        compared_sr += omega[i];
        compared_energy += omega[i] * std::max(la[i], lb[i]);
        if (!opened.data[where[i]]) continue;
        out.changed_sr += omega[i];
        changed_energy += omega[i] * std::fabs(lb[i] - la[i]);
    }
    out.changed_fraction = compared_sr > 0 ? out.changed_sr / compared_sr : 0;
    out.changed_energy = compared_energy > 0 ? changed_energy / compared_energy : 0;
    out.local = out.changed_sr >= options_.min_changed_sr;
    if (changed) {
        if (!exclude.empty()) opened.setTo(0, exclude);
        *changed = opened;
    }
    return out;
}

void WorldAccumulator::forget(const cv::Mat& changed) {
    const float cap = static_cast<float>(options_.stale_weight);
    for (int v = 0; v < weight_.rows; ++v) {
        const uint8_t* c = changed.ptr<uint8_t>(v);
        float* w = weight_.ptr<float>(v);
        for (int u = 0; u < weight_.cols; ++u) {
            if (!c[u]) continue;
            // A bound is the old world's evidence, not the new one's: a clipped lamp switched off
            // would otherwise stay in the map at its bound (environment() reads at least the bound).
            clipw_.at<cv::Vec3f>(v, u) = clip_sum_.at<cv::Vec3f>(v, u) = cv::Vec3f(0, 0, 0);
            brightest_.at<float>(v, u) = 0;  // and so is a shorter frame's clip evidence
            if (w[u] <= cap) continue;
            const float f = cap / w[u];
            w[u] *= f;
            for (cv::Mat* m : {&sum_, &rweight_, &valid_, &valid_sum_, &suspect_sum_, &suspect_weight_, &channel_sum_, &channel_weight_}) m->at<cv::Vec3f>(v, u) *= f;
        }
    }
}

MapChange WorldAccumulator::compare(const UnwrapResult& f, double dark_bound, const cv::Mat& exclude, cv::Mat* changed) const {
    return compare_maps(environment(), confidence(), clipped(), dim(), f, dark_bound, exclude, changed);
}

AccumulateOutcome WorldAccumulator::submit(const UnwrapResult& f, MapChange* change, double dark_bound, const cv::Mat& exclude) {
    cv::Mat changed;
    const MapChange c = compare(f, dark_bound, exclude, &changed);
    if (change) *change = c;
    if (!c.comparable || !c.large) {
        held_.clear();
        if (c.local) forget(changed);
        blend(f);
        return AccumulateOutcome::Blended;
    }
    // A large change counts only while the held frames agree with each other; an occluder
    // that moves, or flicker, starts the count again.
    if (!held_.empty()) {
        cv::Mat held_clipped, held_dim;
        code_bounds(held_.back(), options_, held_clipped, held_dim);
        if (compare_maps(held_.back().env, held_.back().confidence, held_clipped, held_dim, f, dark_bound).large) held_.clear();
    }
    UnwrapResult held;
    held.env = f.env.clone();
    held.confidence = f.confidence.clone();
    held.code_min = f.code_min.clone();
    held.code_max = f.code_max.clone();
    held.tap_max = f.tap_max.clone();  // clipped_sample's evidence, when the refresh blends it
    held.full_scale_radiance = f.full_scale_radiance;
    held_.push_back(std::move(held));
    if (static_cast<int>(held_.size()) < options_.refresh_frames) return AccumulateOutcome::Held;
    std::vector<UnwrapResult> frames = std::move(held_);
    reset();
    for (const auto& h : frames) blend(h);
    return AccumulateOutcome::Refreshed;
}

cv::Mat WorldAccumulator::environment() const {
    cv::Mat env(sum_.size(), CV_32FC3, cv::Scalar::all(0));
    for (int v = 0; v < sum_.rows; ++v) {
        const cv::Vec3f* s = sum_.ptr<cv::Vec3f>(v);
        const cv::Vec3f* w = rweight_.ptr<cv::Vec3f>(v);
        const float* c = weight_.ptr<float>(v);
        const cv::Vec3f* vw = valid_.ptr<cv::Vec3f>(v);
        const cv::Vec3f* cw = clipw_.ptr<cv::Vec3f>(v);
        const cv::Vec3f* cs = clip_sum_.ptr<cv::Vec3f>(v);
        const cv::Vec3f* vs = valid_sum_.ptr<cv::Vec3f>(v);
        const cv::Vec3f* chs = channel_sum_.ptr<cv::Vec3f>(v);
        const cv::Vec3f* chw = channel_weight_.ptr<cv::Vec3f>(v);
        cv::Vec3f* e = env.ptr<cv::Vec3f>(v);
        for (int u = 0; u < sum_.cols; ++u)
            if (c[u] > 1e-6f)
                for (int k = 0; k < 3; ++k) {
                    if (w[u][k] > 0) e[u][k] = s[u][k] / w[u][k];
                    // No sample measured the texel in every channel, this channel was in range in some
                    // (another one clipped there): the channel-wise mean, never below the bound.
                    if (!(vw[u][k] > 0) && chw[u][k] > 0 && cw[u][k] > 0)
                        e[u][k] = std::max(chs[u][k] / chw[u][k], cs[u][k] / cw[u][k]);
                    // Clipped over a measurement (clipped(): a light moved in, brighter than what
                    // was measured): at least the bound, not the old value its small weight leaves.
                    else if (vw[u][k] > 0 && cw[u][k] > 0 && cs[u][k] * vw[u][k] > kBoundOverMeasured * vs[u][k] * cw[u][k])
                        e[u][k] = std::max(e[u][k], cs[u][k] / cw[u][k]);
                }
    }
    return env;
}

cv::Mat WorldAccumulator::clipped() const {
    cv::Mat out(sum_.size(), CV_8U, cv::Scalar(0));
    for (int v = 0; v < sum_.rows; ++v) {
        const cv::Vec3f* vw = valid_.ptr<cv::Vec3f>(v);
        const cv::Vec3f* cw = clipw_.ptr<cv::Vec3f>(v);
        const cv::Vec3f* vs = valid_sum_.ptr<cv::Vec3f>(v);
        const cv::Vec3f* cs = clip_sum_.ptr<cv::Vec3f>(v);
        const cv::Vec3f* chw = channel_weight_.ptr<cv::Vec3f>(v);
        uint8_t* o = out.ptr<uint8_t>(v);
        for (int u = 0; u < sum_.cols; ++u)
            for (int k = 0; k < 3; ++k) {
                if (!(cw[u][k] > 0)) continue;
                // Measured at or above the bound (means compared: bound / measured, cross-multiplied): no
                // clip; measured only where another channel clipped: the channel-wise value, never
                // below the bound (environment()), as merge_directions' fallback.
                const bool measured = vw[u][k] > 0 ? cs[u][k] * vw[u][k] <= kBoundOverMeasured * vs[u][k] * cw[u][k] : chw[u][k] > 0;
                if (!measured) o[u] |= static_cast<uint8_t>(1u << k);
            }
    }
    return out;
}

cv::Mat WorldAccumulator::dim() const {
    // The mean normalised hat of a texel's samples (valid / coverage) below that of compare_low_code.
    const int lo = options_.hdr_low_code, hi = options_.hdr_high_code;
    const float limit = hat_weight(options_.compare_low_code, lo, hi) / hat_weight((lo + hi) / 2, lo, hi);
    cv::Mat out(sum_.size(), CV_8U, cv::Scalar(0));
    for (int v = 0; v < sum_.rows; ++v) {
        const cv::Vec3f* vw = valid_.ptr<cv::Vec3f>(v);
        const float* w = weight_.ptr<float>(v);
        uint8_t* o = out.ptr<uint8_t>(v);
        for (int u = 0; u < sum_.cols; ++u)
            o[u] = w[u] > 1e-6f && std::max({vw[u][0], vw[u][1], vw[u][2]}) < limit * w[u];
    }
    return out;
}

cv::Mat WorldAccumulator::confidence() const { return cv::min(weight_, 1.0); }

double WorldAccumulator::mean_confidence() const {
    double sum = 0;
    for (int v = 0; v < weight_.rows; ++v) {
        const float* w = weight_.ptr<float>(v);
        for (int u = 0; u < weight_.cols; ++u) sum += std::min(1.0f, w[u]) * row_omega_[v];
    }
    return sum / (4 * kPi);
}

}  // namespace pt
