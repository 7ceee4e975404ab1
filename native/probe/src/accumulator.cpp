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
    rows_ = env_height, cols_ = 2 * env_height;
    texels_.assign(static_cast<size_t>(rows_) * cols_, Texel());
    for (int v = 0; v < env_height; ++v) row_omega_.push_back(envmap_texel_solid_angle(v, cols_, rows_));
}

void WorldAccumulator::reset() {
    std::fill(texels_.begin(), texels_.end(), Texel());
    held_.clear();
    frames_ = 0;
}

void WorldAccumulator::blend(const UnwrapResult& f) {
    const cv::Size size(cols_, rows_);
    require(f.env.size() == size && f.env.type() == CV_32FC3 && f.confidence.size() == size && f.confidence.type() == CV_32F,
            "accumulator: the frame's map is not " + std::to_string(cols_) + "x" + std::to_string(rows_));
    const bool codes = !f.code_min.empty() && !f.code_max.empty();
    require(!codes || (f.code_min.size() == size && f.code_min.type() == CV_8UC3 && f.code_max.size() == size &&
                       f.code_max.type() == CV_8UC3),
            "accumulator: the frame's codes are not 8-bit RGB of the map's size");
    const float a = static_cast<float>(decay_);
    const int lo_code = options_.hdr_low_code, hi_code = options_.hdr_high_code;
    const float peak = hat_weight((lo_code + hi_code) / 2, lo_code, hi_code);
    const float fallback = static_cast<float>(options_.hdr_fallback_weight);
    const bool tops = codes && f.tap_max.size() == size && f.tap_max.type() == CV_32F && f.full_scale_radiance > 0;
    const float full_scale = static_cast<float>(f.full_scale_radiance);
    for (int v = 0; v < rows_; ++v) {
        const cv::Vec3f* e = f.env.ptr<cv::Vec3f>(v);
        const float* c = f.confidence.ptr<float>(v);
        const cv::Vec3b* lo = codes ? f.code_min.ptr<cv::Vec3b>(v) : nullptr;
        const cv::Vec3b* hi = codes ? f.code_max.ptr<cv::Vec3b>(v) : nullptr;
        const float* top = tops ? f.tap_max.ptr<float>(v) : nullptr;
        Texel* row = &texels_[static_cast<size_t>(v) * cols_];
        for (int u = 0; u < cols_; ++u) {
            Texel& t = row[u];
            t.coverage = t.coverage * a + c[u];
            for (int k = 0; k < 3; ++k) t.measured[k].decay(a), t.suspect[k].decay(a), t.bound[k].decay(a);
            if (!(c[u] > 0)) {
                if (tops) t.brightest *= a;
                continue;
            }
            if (!codes) {
                for (int k = 0; k < 3; ++k) t.measured[k].add(e[u][k], c[u]);
                continue;
            }
            if (tops) {
                // This frame's brightest tap says the suspect samples (an earlier longer exposure's,
                // read bright) were above full scale there (clipped_sample): they leave the texel; its
                // other samples stay (a shorter member's measurement of the sun it already holds).
                const float evidence = clip_evidence(hi[u], top[u]);
                if (t.suspect_full_scale > 0 && evidence >= t.suspect_full_scale) {
                    for (RunningMean& s : t.suspect) s = RunningMean();
                    t.suspect_full_scale = 0;
                }
                t.brightest = std::max(t.brightest, evidence);
            }
            const bool clipped = clipped_sample(hi[u], hi_code, t.brightest, tops ? f.full_scale_radiance : 0.0);
            // Only a sample that read bright can be a clip JPEG's ringing hid (clipped_sample's
            // kRingingFloor): a dim one is a measurement, whatever a shorter frame shows beside it
            // (a moving camera's carried pose puts the short frame's sun a texel or two off).
            // The suspects are the bright samples of the shortest full scale (the longest exposure)
            // so far: a shorter member's evidence can call them clipped. A shorter one's own bright
            // sample stays a measurement (a moving camera's middle member must not take the
            // shortest one's sun out of the map).
            float h[3];
            bool measured = false;
            for (int k = 0; k < 3; ++k) {
                // hdr's sample weight: a black tap beside a bright one counts.
                h[k] = sample_weight(lo[u][k], hi[u][k], lo_code, hi_code, kDimCode) / peak;
                measured = measured || (!clipped && h[k] > 0);
            }
            const bool bright = std::max({hi[u][0], hi[u][1], hi[u][2]}) >= kRingingFloor;
            const bool suspect = tops && measured && bright && (t.suspect_full_scale <= 0 || full_scale <= t.suspect_full_scale);
            if (suspect && full_scale != t.suspect_full_scale) {
                // A longer exposure than the suspects': they are measurements now, it is the suspect.
                for (int k = 0; k < 3; ++k) t.measured[k].add(t.suspect[k]), t.suspect[k] = RunningMean();
                t.suspect_full_scale = full_scale;
            }
            for (int k = 0; k < 3; ++k) {
                if (clipped) {
                    // A clipped sample leaves a bound in every channel.
                    t.bound[k].add(e[u][k], c[u]);
                    if (h[k] > 0) t.bound_in_range |= static_cast<uint8_t>(1u << k);
                } else if (h[k] > 0) {
                    (suspect ? t.suspect[k] : t.measured[k]).add(e[u][k], c[u] * h[k]);
                } else {
                    // Near black: a texel dark in every frame shows its dark value instead of a hole.
                    t.measured[k].add(e[u][k], c[u] * fallback);
                }
            }
            if (tops) t.brightest *= a;  // forgotten as the samples are (a scene that changes)
        }
    }
    ++frames_;
}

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
    for (int v = 0; v < rows_; ++v) {
        const uint8_t* c = changed.ptr<uint8_t>(v);
        Texel* row = &texels_[static_cast<size_t>(v) * cols_];
        for (int u = 0; u < cols_; ++u) {
            if (!c[u]) continue;
            Texel& t = row[u];
            // A bound is the old world's evidence, not the new one's: a clipped lamp switched off
            // would otherwise stay in the map at its bound (environment() reads at least the bound).
            for (RunningMean& b : t.bound) b = RunningMean();
            t.bound_in_range = 0;
            t.brightest = 0;  // and so is a shorter frame's clip evidence
            if (t.coverage <= cap) continue;
            const float f = cap / t.coverage;
            t.coverage *= f;
            for (int k = 0; k < 3; ++k) t.measured[k].weight *= f, t.suspect[k].weight *= f;
        }
    }
}

MapChange WorldAccumulator::compare(const UnwrapResult& f, double dark_bound, const cv::Mat& exclude, cv::Mat* changed) const {
    cv::Mat env, clipped_map, dim_map;
    read_maps(&env, &clipped_map, &dim_map);
    return compare_maps(env, confidence(), clipped_map, dim_map, f, dark_bound, exclude, changed);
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

bool WorldAccumulator::bound_over_measured(const RunningMean& measured, const RunningMean& bound) {
    if (!(bound.weight > 0)) return false;
    return !(measured.weight > 0) || bound.mean > kBoundOverMeasured * measured.mean;
}

WorldAccumulator::RunningMean WorldAccumulator::measurement(const Texel& t, int k) {
    RunningMean m = t.measured[k];
    m.add(t.suspect[k]);
    return m;
}

void WorldAccumulator::read_maps(cv::Mat* env, cv::Mat* clipped, cv::Mat* dim) const {
    const cv::Size size(cols_, rows_);
    if (env) *env = cv::Mat(size, CV_32FC3, cv::Scalar::all(0));
    if (clipped) *clipped = cv::Mat(size, CV_8U, cv::Scalar(0));
    if (dim) *dim = cv::Mat(size, CV_8U, cv::Scalar(0));
    // dim(): the texel's mean normalised hat (its in-range weight over its coverage) below that of compare_low_code.
    const int lo = options_.hdr_low_code, hi = options_.hdr_high_code;
    const float dim_limit = hat_weight(options_.compare_low_code, lo, hi) / hat_weight((lo + hi) / 2, lo, hi);
    for (int v = 0; v < rows_; ++v) {
        const Texel* row = &texels_[static_cast<size_t>(v) * cols_];
        cv::Vec3f* e = env ? env->ptr<cv::Vec3f>(v) : nullptr;
        uint8_t* cl = clipped ? clipped->ptr<uint8_t>(v) : nullptr;
        uint8_t* dm = dim ? dim->ptr<uint8_t>(v) : nullptr;
        for (int u = 0; u < cols_; ++u) {
            const Texel& t = row[u];
            if (!(t.coverage > 1e-6f)) continue;
            float in_range = 0;
            for (int k = 0; k < 3; ++k) {
                const RunningMean m = measurement(t, k);
                in_range = std::max(in_range, m.weight);
                if (!bound_over_measured(m, t.bound[k])) {
                    if (e) e[u][k] = m.mean;
                    continue;
                }
                // Clipped over its measurement (a light moved in, brighter than what was measured),
                // or never measured: the bound. A channel in range only where another clipped is
                // merge_directions' channel-wise value, not clipped.
                if (e) e[u][k] = t.bound[k].mean;
                const bool channel_wise = !(m.weight > 0) && (t.bound_in_range & (1u << k));
                if (cl && !channel_wise) cl[u] |= static_cast<uint8_t>(1u << k);
            }
            if (dm) dm[u] = in_range < dim_limit * t.coverage;
        }
    }
}

cv::Mat WorldAccumulator::environment() const {
    cv::Mat env;
    read_maps(&env, nullptr, nullptr);
    return env;
}

cv::Mat WorldAccumulator::clipped() const {
    cv::Mat out;
    read_maps(nullptr, &out, nullptr);
    return out;
}

cv::Mat WorldAccumulator::dim() const {
    cv::Mat out;
    read_maps(nullptr, nullptr, &out);
    return out;
}

cv::Mat WorldAccumulator::confidence() const {
    cv::Mat out(rows_, cols_, CV_32F);
    for (int v = 0; v < rows_; ++v) {
        float* o = out.ptr<float>(v);
        for (int u = 0; u < cols_; ++u) o[u] = std::min(1.0f, texels_[static_cast<size_t>(v) * cols_ + u].coverage);
    }
    return out;
}

double WorldAccumulator::mean_confidence() const {
    double sum = 0;
    for (int v = 0; v < rows_; ++v)
        for (int u = 0; u < cols_; ++u) sum += std::min(1.0f, texels_[static_cast<size_t>(v) * cols_ + u].coverage) * row_omega_[v];
    return sum / (4 * kPi);
}

}  // namespace pt
