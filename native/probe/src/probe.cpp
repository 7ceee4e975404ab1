#include "probe/probe.hpp"
#include "probe/bracket_merge.hpp"  // kStaticShiftPx
#include "core/error.hpp"
#include "core/envmap.hpp"
#include "lighting/sh.hpp"
#include "marker/marker.hpp"
#include "probe/sphere_map.hpp"
#include "marker/tag_pattern.hpp"
#include "unwrap/unwrap.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

namespace pt {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

bool inside(const cv::Point2d& p, const cv::Size& s, double margin) {
    return p.x >= margin && p.y >= margin && p.x <= s.width - 1 - margin && p.y <= s.height - 1 - margin;
}

cv::Rect bounds(const std::vector<cv::Point2d>& pts, const cv::Size& s, int pad) {
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto& p : pts) {
        x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    if (pts.empty() || !(x1 >= x0)) return {};
    const cv::Rect r(cv::Point(static_cast<int>(std::floor(x0)) - pad, static_cast<int>(std::floor(y0)) - pad),
                     cv::Point(static_cast<int>(std::ceil(x1)) + pad + 1, static_cast<int>(std::ceil(y1)) + pad + 1));
    return r & cv::Rect(0, 0, s.width, s.height);
}

}  // namespace

const char* probe_state_name(ProbeState s) {
    switch (s) {
    case ProbeState::Tracking: return "tracking";
    case ProbeState::MarkerLost: return "marker_lost";
    case ProbeState::MarkerPartial: return "marker_partial";
    case ProbeState::SpherePartlyOutOfFrame: return "sphere_partly_out_of_frame";
    case ProbeState::SphereOutOfFrame: return "sphere_out_of_frame";
    case ProbeState::SphereHidden: return "sphere_hidden";
    case ProbeState::SphereMisplaced: return "sphere_misplaced";
    case ProbeState::Blurred: return "blurred";
    case ProbeState::TooDark: return "too_dark";
    case ProbeState::TooBright: return "too_bright";
    }
    return "unknown";
}

const char* bracket_mode_name(BracketMode m) {
    switch (m) {
    case BracketMode::Auto: return "auto";
    case BracketMode::On: return "on";
    case BracketMode::Off: return "off";
    }
    return "unknown";
}

void ProbeOptions::validate() const {
    require(env_height >= 2 && env_height <= 4096, "probe.env_height: must be 2..4096");
    require(min_cos_incidence >= 0 && min_cos_incidence < 1, "probe.min_cos_incidence: must be in [0, 1)");
    require(threads >= 0, "probe.threads: must be >= 0");
    accumulator.validate();
    require(min_pattern_match > 0.5 && min_pattern_match <= 1, "probe.min_pattern_match: must be in (0.5, 1]");
    require(min_pattern_contrast >= 0 && min_pattern_contrast <= 255, "probe.min_pattern_contrast: must be 0..255");
    require(min_usable_fraction >= 0 && min_usable_fraction <= 1, "probe.min_usable_fraction: must be in [0, 1]");
    require(max_dark_fraction > 0 && max_dark_fraction <= 1, "probe.max_dark_fraction: must be in (0, 1]");
    require(max_bright_fraction > 0 && max_bright_fraction <= 1, "probe.max_bright_fraction: must be in (0, 1]");
    require(dark_code >= 0 && dark_code < bright_code && bright_code <= 255, "probe.dark_code, bright_code: need 0 <= dark < bright <= 255");
    require(max_edge_width_px > 0, "probe.max_edge_width_px: must be > 0");
    require(edge_margin_px >= 0, "probe.edge_margin_px: must be >= 0");
    require(bracket_hold_frames >= 0 && bracket_hold_frames <= 64, "probe.bracket_hold_frames: must be 0..64");
    require(bracket == BracketMode::Auto || bracket == BracketMode::On || bracket == BracketMode::Off,
            "probe.bracket: must be auto (0), on (1) or off (2)");
    exposure_control.validate();
    require(lights.weights.empty() && lights.clip_mask.empty(), "probe.lights: weights and clip_mask are the probe's own");
    require(self_cone_deg >= 0 && self_cone_deg < 180, "probe.self_cone_deg: must be in [0, 180)");
    require(change_min_elevation_deg >= -90 && change_min_elevation_deg <= 90, "probe.change_min_elevation_deg: must be in [-90, 90]");
    require(self_trail_frames >= 1 && self_trail_frames <= 1024, "probe.self_trail_frames: must be 1..1024");
    require(changing_confidence >= 0 && changing_confidence <= 1, "probe.changing_confidence: must be in [0, 1]");
}

double tag_edge_width_px(const cv::Mat& grey, const std::array<cv::Point2d, 4>& c, double cell_px) {
    const cv::Point2d mid = 0.25 * (c[0] + c[1] + c[2] + c[3]);
    const double reach = std::clamp(0.9 * cell_px, 2.0, 8.0), step = 0.25;
    auto at = [&](const cv::Point2d& p) {  // bilinear, clamped to the frame
        const double x = std::clamp(p.x, 0.0, grey.cols - 1.001), y = std::clamp(p.y, 0.0, grey.rows - 1.001);
        const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
        const double fx = x - x0, fy = y - y0;
        const uint8_t* r0 = grey.ptr<uint8_t>(y0);
        const uint8_t* r1 = grey.ptr<uint8_t>(std::min(y0 + 1, grey.rows - 1));
        const int x1 = std::min(x0 + 1, grey.cols - 1);
        return (r0[x0] * (1 - fx) + r0[x1] * fx) * (1 - fy) + (r1[x0] * (1 - fx) + r1[x1] * fx) * fy;
    };
    double widest = 0;
    std::vector<double> profile;
    for (int k = 0; k < 4; ++k) {
        const cv::Point2d a = c[k], b = c[(k + 1) % 4];
        cv::Point2d n(-(b - a).y, (b - a).x);
        n *= 1.0 / std::max(1e-9, cv::norm(n));
        if (n.dot(0.5 * (a + b) - mid) < 0) n = -n;  // outward: from the black border to the white one
        std::vector<double> widths;
        for (int j = 1; j <= 7; ++j) {
            const cv::Point2d p = a + (b - a) * (0.125 * j);
            profile.clear();
            for (double s = -reach; s <= reach + 1e-9; s += step) profile.push_back(at(p + n * s));
            const auto [lo_it, hi_it] = std::minmax_element(profile.begin(), profile.end());
            const double lo = *lo_it, hi = *hi_it;
            if (hi - lo < 12) continue;  // no contrast here (occluded, flat)
            // From the 50 % crossing nearest the edge's predicted place, walk inward to the
            // 10 % level and outward to the 90 % level (interpolated): noise in the flat
            // parts further away does not count.
            const double l10 = lo + 0.1 * (hi - lo), l50 = 0.5 * (lo + hi), l90 = lo + 0.9 * (hi - lo);
            const int mid_i = static_cast<int>(profile.size() / 2);
            int i50 = -1;
            for (int d = 0; d < mid_i && i50 < 0; ++d)
                for (int i : {mid_i + d, mid_i - d})
                    if (i >= 1 && i < static_cast<int>(profile.size()) && profile[i - 1] < l50 && profile[i] >= l50) {
                        i50 = i;
                        break;
                    }
            if (i50 < 0) continue;
            int a10 = i50 - 1, a90 = i50;
            while (a10 > 0 && profile[a10] > l10) --a10;
            while (a90 + 1 < static_cast<int>(profile.size()) && profile[a90] < l90) ++a90;
            if (profile[a10] > l10 || profile[a90] < l90) continue;  // the edge runs past the window
            const double s10 = (a10 + (l10 - profile[a10]) / (profile[a10 + 1] - profile[a10])) * step;
            const double s90 = (a90 - 1 + (l90 - profile[a90 - 1]) / (profile[a90] - profile[a90 - 1])) * step;
            if (s90 >= s10) widths.push_back(s90 - s10);
        }
        if (widths.size() < 3) continue;
        std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
        widest = std::max(widest, widths[widths.size() / 2]);
    }
    return widest;
}

Probe::Probe(const CameraModel& camera, const Rig& rig, const ProbeOptions& options, MarkerFn marker, SphereFn sphere)
    : camera_(camera), rig_(rig), options_(options), accumulator_(options.env_height, options.accumulator),
      tracker_(options.tracker) {
    options_.validate();
    rig_.validate("rig");
    marker_ = marker ? std::move(marker) : default_marker_stage(camera_, rig_, options_);
    sphere_ = sphere ? std::move(sphere) : default_sphere_stage(camera_, rig_, options_);
    const TagPattern tag = make_tag_pattern(rig_.marker_family, rig_.marker_id);
    const int border = (tag.cells.cols - tag.black_cells) / 2;
    pattern_ = tag.cells(cv::Rect(border, border, tag.black_cells, tag.black_cells)).clone();
    if (options_.auto_exposure) exposure_controller_ = std::make_unique<ExposureController>(options_.response, options_.exposure_control);
    if (rig_.second_sphere) second_accumulator_ = std::make_unique<WorldAccumulator>(options_.env_height, options_.accumulator);
}

cv::Mat Probe::self_mask(const Pose& T_cm) {
    if (texel_dirs_.empty()) {
        const int h = options_.env_height;
        texel_dirs_ = cv::Mat(h, 2 * h, CV_32FC3);
        for (int v = 0; v < h; ++v)
            for (int u = 0; u < 2 * h; ++u) {
                const Vec3 d = envmap_direction(u, v, 2 * h, h);
                texel_dirs_.at<cv::Vec3f>(v, u) = cv::Vec3f(float(d[0]), float(d[1]), float(d[2]));
            }
    }
    const Vec3 camera_m = T_cm.R.t() * (-T_cm.t);
    camera_trail_.push_back(normalized(camera_m - rig_.sphere_center_m));
    if (static_cast<int>(camera_trail_.size()) > options_.self_trail_frames) camera_trail_.erase(camera_trail_.begin());
    const float cos_cone = static_cast<float>(std::cos(deg2rad(options_.self_cone_deg)));
    const float sin_horizon = static_cast<float>(std::sin(deg2rad(options_.change_min_elevation_deg)));
    cv::Mat mask(texel_dirs_.size(), CV_8U, cv::Scalar(0));
    for (int v = 0; v < mask.rows; ++v) {
        const cv::Vec3f* d = texel_dirs_.ptr<cv::Vec3f>(v);
        uint8_t* m = mask.ptr<uint8_t>(v);
        for (int u = 0; u < mask.cols; ++u) {
            if (d[u][2] < sin_horizon) {
                m[u] = 1;
                continue;
            }
            for (const Vec3& c : camera_trail_)
                if (d[u][0] * c[0] + d[u][1] * c[1] + d[u][2] * c[2] > cos_cone) {
                    m[u] = 1;
                    break;
                }
        }
    }
    return mask;
}

void Probe::reset() {
    camera_trail_.clear();
    accumulator_.reset();
    if (second_accumulator_) second_accumulator_->reset();
    tracker_.reset();
    tracked_ = previous_ = metered_ = Tracked();
    deferred_.clear();
    provisional_ = Provisional();
    lighting_ = LightingFrame();
    have_lighting_ = false;
    last_good_ = ProbeResult();
    have_good_ = false;
}

ProbeState Probe::marker_failure(const cv::Mat& grey, ProbeResult& r) const {
    if (!have_good_) return ProbeState::MarkerLost;
    // Where the last good pose puts the tag's cells: does the printed pattern still show?
    const int n = pattern_.cols;
    const double cell = rig_.marker_size_m / n, half = 0.5 * rig_.marker_size_m;
    std::vector<Vec3> pts;
    for (int row = 0; row < n; ++row)
        for (int col = 0; col < n; ++col)
            pts.push_back(last_good_.pose.to_camera(Vec3(-half + (col + 0.5) * cell, half - (row + 0.5) * cell, 0)));
    std::vector<cv::Point2d> q(pts.size());
    camera_.project(pts.data(), pts.size(), q.data());
    std::vector<int> values, expected;
    for (size_t i = 0; i < q.size(); ++i) {
        if (pts[i][2] <= 0 || !inside(q[i], grey.size(), 0)) continue;
        values.push_back(grey.at<uint8_t>(static_cast<int>(std::lround(q[i].y)), static_cast<int>(std::lround(q[i].x))));
        expected.push_back(pattern_.at<uint8_t>(static_cast<int>(i) / n, static_cast<int>(i) % n));
    }
    if (values.size() < q.size() / 2) return ProbeState::MarkerLost;
    std::vector<int> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    const int lo = sorted[sorted.size() / 10], hi = sorted[sorted.size() * 9 / 10];
    if (hi - lo < options_.min_pattern_contrast) return ProbeState::MarkerLost;
    const double threshold = 0.5 * (lo + hi);
    int match = 0;
    for (size_t i = 0; i < values.size(); ++i) match += (values[i] > threshold) == (expected[i] != 0);
    r.pattern_match = static_cast<double>(match) / values.size();
    if (r.pattern_match < options_.min_pattern_match) return ProbeState::MarkerLost;
    std::array<cv::Point2d, 4> corners;
    const auto corners_m = marker_corners_m(rig_.marker_size_m);
    for (int k = 0; k < 4; ++k) corners[k] = camera_.project(last_good_.pose.to_camera(corners_m[k]));
    r.edge_width_px = tag_edge_width_px(grey, corners, cv::norm(corners[1] - corners[0]) / n);
    return r.edge_width_px > options_.max_edge_width_px ? ProbeState::Blurred : ProbeState::MarkerPartial;
}

void Probe::note_exposure(double exposure) {
    recent_exposures_.push_back(exposure);
    if (recent_exposures_.size() > static_cast<size_t>(kBracketWindow)) recent_exposures_.erase(recent_exposures_.begin());
    std::vector<double> levels;  // distinct exposures, 10 % apart
    for (double e : recent_exposures_)
        if (std::none_of(levels.begin(), levels.end(), [&](double l) { return std::fabs(std::log(e / l)) < std::log(1.1); }))
            levels.push_back(e);
    const auto [lo, hi] = std::minmax_element(recent_exposures_.begin(), recent_exposures_.end());
    const bool spread = *hi / *lo > std::exp2(1.0 / 3);
    bracket_ = options_.bracket == BracketMode::On || (options_.bracket == BracketMode::Auto && spread);
    bracket_length_ = bracket_ ? std::max<int>(2, static_cast<int>(levels.size())) : 1;
}

int Probe::hold_window() const {
    if (!bracket_) return 0;
    return options_.bracket_hold_frames > 0 ? options_.bracket_hold_frames : bracket_length_ - 1;
}

void Probe::carry(const Tracked& ref, const Pose& pose, MarkerReading& mk, SphereReading& sp) const {
    mk = ref.marker;
    mk.detect_ms = mk.pose_ms = 0;
    sp = ref.sphere;
    sp.misplaced = false;  // located on another frame: no evidence about this one
    const Pose& b = ref.marker.pose;
    const Vec3 S_m = b.R.t() * (ref.sphere.center_c - b.t);
    mk.pose = pose;
    sp.center_c = pose.to_camera(S_m);
    const cv::Point2d moved = camera_.project(sp.center_c) - ref.sphere.center_px;
    sp.center_px += moved;
    for (auto& p : sp.outline_px) p += moved;
    for (auto& c : mk.corners_px) c += moved;
}

namespace {

// The pose at frame i on the constant-velocity path through a (frame ia) and b (frame ib),
// ia != ib: interpolated between them, extrapolated beyond. The rotation at constant angular
// velocity, the camera-frame position of `pivot_m` (a point in M) along a straight line: about
// the ball, which a camera orbiting it keeps nearly still in view. Measured on a fast orbit
// (ProbeHdr.MovingCameraBracketKeepsTheSun): the map's sun 0.75-1.41 deg off against 0.46-2.41,
// growing frame by frame, pivoting at the tag's origin; the carried sphere's own error about the
// same either way (1.2-1.3 mm at the shortest member: the tracked poses' noise, extrapolated).
Pose pose_along(const Pose& a, int64_t ia, const Pose& b, int64_t ib, int64_t i, const Vec3& pivot_m) {
    const double k = static_cast<double>(i - ib) / static_cast<double>(ib - ia);
    cv::Mat rvec, step;
    cv::Rodrigues(cv::Mat(b.R * a.R.t()), rvec);
    cv::Rodrigues(rvec * k, step);
    Pose out;
    out.R = Mat3(step) * b.R;
    const Vec3 pa = a.to_camera(pivot_m), pb = b.to_camera(pivot_m);
    out.t = pb + (pb - pa) * k - out.R * pivot_m;
    return out;
}

}  // namespace

bool camera_moved(const Pose& a, const Pose& b) {
    cv::Mat rvec;
    cv::Rodrigues(cv::Mat(b.R * a.R.t()), rvec);
    return cv::norm(rvec) > deg2rad(0.5) || cv::norm(b.t - a.t) > 2e-3;
}

double tag_image_shift_px(const CameraModel& camera, const Rig& rig, const Pose& a, const Pose& b) {
    double widest = 0;
    for (const Vec3& p : marker_corners_m(rig.marker_size_m)) {
        const Vec3 pa = a.to_camera(p), pb = b.to_camera(p);
        if (pa[2] <= 0 || pb[2] <= 0) return std::numeric_limits<double>::infinity();  // behind one of them: moved
        widest = std::max(widest, cv::norm(camera.project(pa) - camera.project(pb)));
    }
    return widest;
}

namespace {

// Between two tracked poses (probe.hpp: the tag's corners in the image, not camera_moved).
bool moved(const CameraModel& camera, const Rig& rig, const Pose& a, const Pose& b) {
    return tag_image_shift_px(camera, rig, a, b) > kStaticShiftPx;
}

}  // namespace

Probe::BallCodes Probe::ball_codes(const cv::Mat& rgb, const SphereReading& sp, ProbeResult& r) const {
    BallCodes b;
    for (const auto& p : sp.outline_px)
        if (!inside(p, rgb.size(), options_.edge_margin_px)) return b;
    if (!sp.valid || sp.outline_px.empty()) return b;
    const cv::Rect box = bounds(sp.outline_px, rgb.size(), 0);
    cv::Mat mask(box.size(), CV_8U, cv::Scalar(0));
    std::vector<cv::Point> poly;
    for (const auto& p : sp.outline_px) poly.emplace_back(static_cast<int>(std::lround(p.x)) - box.x, static_cast<int>(std::lround(p.y)) - box.y);
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255));
    for (int y = 0; y < box.height; ++y) {
        const cv::Vec3b* px = rgb.ptr<cv::Vec3b>(box.y + y) + box.x;
        const uint8_t* m = mask.ptr<uint8_t>(y);
        for (int x = 0; x < box.width; ++x) {
            if (!m[x]) continue;
            const int v = std::max({px[x][0], px[x][1], px[x][2]});
            ++b.count;
            ++b.histogram[v];
            b.dark += v <= options_.dark_code;
            b.bright += v >= options_.bright_code;
        }
    }
    const int64_t count = b.count;
    r.ball_pixels = count;
    r.dark_fraction = count ? static_cast<double>(b.dark) / count : 0;
    r.bright_fraction = count ? static_cast<double>(b.bright) / count : 0;
    for (int64_t seen = 0, v = 0; v < 256 && count > 0; ++v) {
        const int64_t before = seen;
        seen += b.histogram[v];
        if (before * 2 < count && seen * 2 >= count) r.ball_median_code = static_cast<int>(v);
        if (before * 100 < count * 99 && seen * 100 >= count * 99) r.ball_p99_code = static_cast<int>(v);
        if (b.histogram[v] > 0) r.ball_max_code = static_cast<int>(v);
    }
    return b;
}

ProbeState Probe::merge_frame(const cv::Mat& rgb, const cv::Mat& grey, double exposure_s, double gain, const MarkerReading& mk,
                              const SphereReading& sp, bool carried, ProbeResult& r, const BallCodes* known) {
    r.sphere_center_px = sp.center_px;
    r.sphere_radius_px = sp.radius_px;
    r.sphere_center_c = sp.center_c;
    r.sphere_refined = sp.refined;
    const cv::Size size = rgb.size();
    auto t = Clock::now();
    size_t in_frame = 0;
    for (const auto& p : sp.outline_px) in_frame += inside(p, size, options_.edge_margin_px);
    if (!sp.valid || in_frame == 0) {
        r.timings.checks_ms = ms_since(t);
        return ProbeState::SphereOutOfFrame;
    }
    if (in_frame < sp.outline_px.size()) {
        r.timings.checks_ms = ms_since(t);
        return ProbeState::SpherePartlyOutOfFrame;
    }
    // Exposure over the silhouette's pixels.
    const BallCodes ball = known ? *known : ball_codes(rgb, sp, r);
    const int64_t count = ball.count, dark = ball.dark, bright = ball.bright;
    const std::array<int64_t, 256>& histogram = ball.histogram;
    // The sphere stage decides from the rim's own sufficiency (SphereResult::misplaced: a dim or
    // clipped rim is no evidence); a carried sphere (a held pose) was not located on this frame.
    if (sp.misplaced) {
        r.timings.checks_ms = ms_since(t);
        return ProbeState::SphereMisplaced;
    }
    if (options_.check_exposure) {
        // Refused only when too little is usable. In a bracket a short exposure may hold only the
        // sun, a pixel or two that JPEG smears below dark_code: usable there is what the
        // accumulator measures (codes strictly inside its hdr_low_code..hdr_high_code), one pixel enough.
        int64_t usable = count - dark - bright, needed = 1;
        if (bracket_) {
            usable = 0;
            for (int v = options_.accumulator.hdr_low_code + 1; v < options_.accumulator.hdr_high_code; ++v) usable += histogram[v];
        } else {
            needed = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(options_.min_usable_fraction * count)));
        }
        const bool too_dark = r.dark_fraction > options_.max_dark_fraction, too_bright = r.bright_fraction > options_.max_bright_fraction;
        if (usable < needed || too_dark || too_bright) {
            r.timings.checks_ms = ms_since(t);
            if (too_dark != too_bright) return too_dark ? ProbeState::TooDark : ProbeState::TooBright;
            return dark >= bright ? ProbeState::TooDark : ProbeState::TooBright;
        }
    }
    if (!carried)  // a carried frame's tag is too dark to measure
        r.edge_width_px = tag_edge_width_px(grey, mk.corners_px, cv::norm(mk.corners_px[1] - mk.corners_px[0]) / pattern_.cols);
    r.timings.checks_ms = ms_since(t);
    if (r.edge_width_px > options_.max_edge_width_px) return ProbeState::Blurred;

    // Unwrap about the refined centre: the rig's sphere moved to where the image says it is.
    t = Clock::now();
    Rig rig = rig_;
    rig.sphere_center_m = mk.pose.R.t() * (sp.center_c - mk.pose.t);
    UnwrapOptions u;
    u.env_height = options_.env_height;
    u.response = options_.response;
    u.exposure_s = exposure_s > 0 ? exposure_s : 1.0;
    u.gain = gain;
    u.min_cos_incidence = options_.min_cos_incidence;
    u.threads = options_.threads;
    u.want_codes = options_.hdr_weighting;
    UnwrapResult un = unwrap(rgb, camera_, rig, mk.pose, u);
    // The brightest radiance a dim texel (codes <= compare_low_code) can hide at this exposure.
    const double min_reflectance = std::min({rig.sphere_reflectance[0], rig.sphere_reflectance[1], rig.sphere_reflectance[2]});
    const double dark_bound = options_.hdr_weighting
                                  ? options_.response.to_linear(options_.accumulator.compare_low_code / 255.0) /
                                        (u.exposure_s * gain * std::max(1e-6, min_reflectance))
                                  : 0.0;
    if (second_accumulator_) merge_second_sphere(rgb, u, mk.pose, dark_bound, un);
    r.timings.unwrap_ms = ms_since(t);

    t = Clock::now();
    const AccumulateOutcome outcome = accumulator_.submit(un, &r.change, dark_bound, self_mask(mk.pose));
    r.timings.accumulate_ms = ms_since(t);
    if (outcome == AccumulateOutcome::Held) return ProbeState::SphereHidden;
    r.updated = true;
    r.map_changing = outcome == AccumulateOutcome::Blended && r.change.local;
    r.refreshed = outcome == AccumulateOutcome::Refreshed;
    return ProbeState::Tracking;
}

const Probe::Tracked& Probe::sphere_reference(const Tracked& member) const {
    return metered_.index >= 0 && std::abs(member.index - metered_.index) <= 4 * std::max(1, hold_window()) ? metered_ : member;
}

Pose Probe::carried_pose(const Tracked& ref, const Tracked& member) const {
    // A camera that stands still between them: the reference's own pose. Its tag read as well-exposed
    // as its ball (a shorter member's darker tag is noisier: measured on a JPEG q85 bracket, the x256
    // member's pose 0.8 mm off against the x4096 one's 0.1 mm, the carried sun's energy 0.833 against
    // 0.858 of the truth at the reference's pose).
    return moved(camera_, rig_, ref.marker.pose, member.marker.pose) ? member.marker.pose : ref.marker.pose;
}

void Probe::merge_deferred(const Tracked& member, ProbeResult& r) {
    const int window = hold_window();
    // Two tracked frames, moving: each kept frame's pose on the path through them.
    const bool along = previous_.index >= 0 && previous_.index != member.index && moved(camera_, rig_, previous_.marker.pose, member.marker.pose);
    const Tracked& ref = sphere_reference(member);
    // Still: the reference's pose with its sphere (carried_pose), provisionally (remerge_provisional).
    Provisional provisional;
    if (!along) provisional.ref_pose = carried_pose(ref, member);
    for (const Deferred& d : deferred_) {
        if (std::abs(member.index - d.index) > window || !(d.exposure < member.exposure / 1.05)) continue;
        if (!along && !provisional.before) {  // the maps as they were, copied only when a frame goes in
            provisional.before = std::make_unique<WorldAccumulator>(accumulator_);
            if (second_accumulator_) provisional.second_before = std::make_unique<WorldAccumulator>(*second_accumulator_);
        }
        const Pose pose = along ? pose_along(previous_.marker.pose, previous_.index, member.marker.pose, member.index, d.index, rig_.sphere_center_m)
                                : provisional.ref_pose;
        MarkerReading mk;
        SphereReading sp;
        carry(ref, pose, mk, sp);
        ProbeResult scratch;
        merge_frame(d.rgb, cv::Mat(), d.exposure_s, d.gain, mk, sp, true, scratch);
        r.deferred_merged += scratch.updated;
        if (!along) provisional.frames.push_back(d);
    }
    deferred_.clear();
    if (!provisional.frames.empty()) provisional_ = std::move(provisional);
}

void Probe::remerge_provisional() {
    Provisional p = std::move(provisional_);
    provisional_ = Provisional();
    // A better-metered member of the same still camera: the maps as they were before the
    // provisional frames, and those frames again at its pose and sphere.
    if (!p.before || metered_.index != tracked_.index || moved(camera_, rig_, p.ref_pose, metered_.marker.pose)) return;
    accumulator_ = std::move(*p.before);
    if (second_accumulator_ && p.second_before) *second_accumulator_ = std::move(*p.second_before);
    for (const Deferred& d : p.frames) {
        MarkerReading mk;
        SphereReading sp;
        carry(metered_, metered_.marker.pose, mk, sp);
        ProbeResult scratch;
        merge_frame(d.rgb, cv::Mat(), d.exposure_s, d.gain, mk, sp, true, scratch);
    }
}

int Probe::flush() {
    ProbeResult r;
    if (tracked_.index >= 0 && !deferred_.empty()) merge_deferred(tracked_, r);
    deferred_.clear();
    provisional_ = Provisional();  // no later member: final
    if (r.deferred_merged > 0) {
        if (options_.lighting) update_lighting();
        have_good_ = true;
    }
    return r.deferred_merged;
}

ProbeResult Probe::process(const cv::Mat& rgb, double timestamp_s, double exposure_s, double gain) {
    const auto t_start = Clock::now();
    require(rgb.type() == CV_8UC3, "frame: must be 8-bit RGB");
    require(rgb.cols == camera_.width() && rgb.rows == camera_.height(),
            "frame: " + std::to_string(rgb.cols) + "x" + std::to_string(rgb.rows) + " does not match the camera's imager " +
                std::to_string(camera_.width()) + "x" + std::to_string(camera_.height()));
    require(std::isfinite(timestamp_s), "timestamp_s: must be finite");
    require(exposure_s >= 0 && std::isfinite(exposure_s), "exposure_s: must be >= 0 (0: unknown, taken as 1)");
    require(gain > 0 && std::isfinite(gain), "gain: must be > 0");

    ProbeResult r;
    r.index = frames_++;
    r.timestamp_s = timestamp_s;
    const double exposure = (exposure_s > 0 ? exposure_s : 1.0) * gain;
    note_exposure(exposure);
    r.bracket = bracket_;
    r.bracket_length = bracket_length_;
    cv::Mat grey;
    // Every exit goes through here: the state, the age of the map, the last good frame and
    // the exposure proposed for the next frame.
    const auto finish = [&](ProbeState state) {
        r.state = state;
        if (r.updated) have_good_ = true;
        if (have_good_) {
            r.age_frames = r.updated ? 0 : r.index - last_good_.index;
            r.age_s = r.updated ? 0 : timestamp_s - last_good_.timestamp_s;
            r.confidence = accumulator_.mean_confidence() * std::pow(0.5, r.age_frames / options_.accumulator.half_life_frames);
            if (r.map_changing) r.confidence *= options_.changing_confidence;
        }
        if (have_lighting_)
            r.lights_moving = static_cast<int>(std::count_if(lighting_.lights.begin(), lighting_.lights.end(), [](const Light& l) { return l.moving; }));
        if (exposure_controller_) {
            if (r.ball_pixels == 0) {  // no ball to meter: the frame's median
                cv::Mat small;
                cv::resize(grey, small, cv::Size(), 0.25, 0.25, cv::INTER_NEAREST);
                std::vector<uint8_t> v(small.begin<uint8_t>(), small.end<uint8_t>());
                std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
                r.frame_median_code = v[v.size() / 2];
            }
            ExposureMeasure m;
            m.exposure_s = exposure_s > 0 ? exposure_s : 1.0;
            m.ball = r.ball_pixels > 0;
            m.median_code = m.ball ? r.ball_median_code : r.frame_median_code;
            m.clipped_pixels = static_cast<int64_t>(std::lround(r.bright_fraction * r.ball_pixels));
            m.max_code = r.ball_max_code;
            r.next_exposure_s = exposure_controller_->update(m, &r.exposure_member);
        }
        r.timings.total_ms = ms_since(t_start);
        if (r.updated) last_good_ = r;
        return r;
    };

    auto t = Clock::now();
    cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
    MarkerReading mk = marker_(rgb);  // the tracker greys only its crop
    const int window = hold_window();
    deferred_.erase(std::remove_if(deferred_.begin(), deferred_.end(),
                                   [&](const Deferred& d) { return r.index - d.index > std::max(1, window); }),
                    deferred_.end());
    // A short exposure of a bracket after tracked frames that show how the camera moves: the
    // last one's pose and sphere, carried on at that velocity (held still if it did not move).
    const bool velocity_known = previous_.index >= 0 && tracked_.index - previous_.index <= 2 * std::max(1, window);
    const bool hold = !mk.found && bracket_ && velocity_known && r.index - tracked_.index <= window &&
                      exposure < tracked_.exposure / 1.05;
    SphereReading held_sphere;
    if (hold) {
        const Tracked& ref = sphere_reference(tracked_);
        const Pose pose = moved(camera_, rig_, previous_.marker.pose, tracked_.marker.pose)
                              ? pose_along(previous_.marker.pose, previous_.index, tracked_.marker.pose, tracked_.index, r.index, rig_.sphere_center_m)
                              : carried_pose(ref, tracked_);
        carry(ref, pose, mk, held_sphere);
        r.pose_held = true;
    }
    const double marker_ms = ms_since(t);
    // The tracker's own split when it has one; colour conversion counts as tracking.
    r.timings.pose_ms = mk.pose_ms;
    r.timings.track_ms = std::max(0.0, marker_ms - mk.pose_ms);

    t = Clock::now();
    if (!mk.found) {
        const ProbeState s = marker_failure(grey, r);
        // Kept for the bracket's tracked member, if one comes (a recording's first bracket).
        if (s == ProbeState::MarkerLost && options_.bracket != BracketMode::Off) {
            if (deferred_.size() >= static_cast<size_t>(kBracketWindow / 2)) deferred_.erase(deferred_.begin());
            deferred_.push_back({rgb.clone(), timestamp_s, exposure_s, gain, exposure, r.index});
            r.deferred = true;
        }
        r.timings.checks_ms = ms_since(t);
        return finish(s);
    }
    const cv::Size size = rgb.size();
    bool corners_inside = true;
    for (const auto& c : mk.corners_px) corners_inside = corners_inside && inside(c, size, options_.edge_margin_px);
    r.pose = mk.pose;
    r.pose_valid = true;
    if (!corners_inside || mk.hamming > 0) {
        r.timings.checks_ms = ms_since(t);
        return finish(ProbeState::MarkerPartial);
    }

    t = Clock::now();
    const SphereReading sp = hold ? held_sphere : sphere_(rgb, mk.pose);
    r.timings.sphere_ms = ms_since(t);
    std::optional<BallCodes> ball;  // measured once: for metering here, for exposure in merge_frame
    if (!hold && sp.valid) {
        previous_ = tracked_;
        tracked_ = {mk, sp, r.index, exposure};
        ball = ball_codes(rgb, sp, r);
        if (ball->count > 0) {
            tracked_.in_range = 1 - static_cast<double>(ball->dark + ball->bright) / ball->count;
            const bool stale = metered_.index < 0 || r.index - metered_.index > 4 * std::max(1, hold_window());
            if (stale || tracked_.in_range >= metered_.in_range - 0.02) metered_ = tracked_;
        }
        if (provisional_.before) remerge_provisional();
    }
    provisional_ = Provisional();  // this frame goes into the map after them: they are final
    const ProbeState state = merge_frame(rgb, grey, exposure_s, gain, mk, sp, hold, r, ball ? &*ball : nullptr);
    if (state == ProbeState::Tracking && !hold && !deferred_.empty()) merge_deferred(tracked_, r);
    if ((r.updated || r.deferred_merged > 0) && options_.lighting) {
        t = Clock::now();
        update_lighting();
        r.timings.lighting_ms = ms_since(t);
    }
    return finish(state);
}

std::vector<Pose> bracket_poses_from_tag(const std::vector<cv::Mat>& frames, const CameraModel& camera, const Rig& rig,
                                         const Response& response, const std::string& where, std::vector<bool>* tracked) {
    ProbeOptions po;
    po.response = response;  // the tag's edge refinement linearises the frame
    const MarkerFn marker = default_marker_stage(camera, rig, po);
    std::vector<std::optional<Pose>> seen(frames.size());
    std::vector<int64_t> found;
    for (size_t i = 0; i < frames.size(); ++i) {
        const MarkerReading m = marker(frames[i]);
        if (m.found && m.hamming == 0) {
            seen[i] = m.pose;
            found.push_back(static_cast<int64_t>(i));
        }
    }
    if (found.empty()) fail(Status::NotFound, where + ": the rig's tag reads in none of the " + std::to_string(frames.size()) + " frames");
    std::vector<Pose> out(frames.size());
    for (size_t i = 0; i < frames.size(); ++i) {
        if (seen[i]) {
            out[i] = *seen[i];
            continue;
        }
        const auto next = std::upper_bound(found.begin(), found.end(), static_cast<int64_t>(i));
        if (next == found.begin()) out[i] = *seen[static_cast<size_t>(*next)];
        else if (next == found.end()) out[i] = *seen[static_cast<size_t>(found.back())];
        else {
            const int64_t a = *(next - 1), b = *next;
            out[i] = moved(camera, rig, *seen[a], *seen[b]) ? pose_along(*seen[a], a, *seen[b], b, static_cast<int64_t>(i), rig.sphere_center_m) : *seen[b];
        }
    }
    if (tracked) {
        tracked->assign(frames.size(), false);
        for (int64_t i : found) (*tracked)[static_cast<size_t>(i)] = true;
    }
    return out;
}

void Probe::update_lighting() {
    const cv::Mat env = accumulator_.environment(), conf = accumulator_.confidence();
    LightOptions lo = options_.lights;
    lo.weights = conf;
    lo.clip_mask = accumulator_.clipped();
    const LightExtraction x = extract_lights(env, lo);
    // Unseen texels do not count: the SH of what the probe saw, renormalised to the sphere.
    lighting_.sh9 = sh9_project(env, conf);
    lighting_.ambient_sh9 = sh9_project(x.ambient, conf);
    lighting_.lights = tracker_.update(x.lights);
    if (second_accumulator_) {
        // The second ball's lights (untracked: its map is as stable as the first's) give each
        // tracked light its parallax, and a position where that is significant.
        LightOptions second = options_.lights;
        second.weights = second_accumulator_->confidence();
        second.clip_mask = second_accumulator_->clipped();
        const LightExtraction y = extract_lights(second_accumulator_->environment(), second);
        lighting_.lights = triangulate_lights(lighting_.lights, rig_.sphere_center_m, y.lights,
                                              rig_.second_sphere->center_m, options_.env_height, options_.near_field);
    }
    have_lighting_ = true;
}

void Probe::set_second_sphere(const std::optional<Rig::Sphere>& second) {
    require(frames_ == 0, "set_second_sphere: the probe has taken frames already");
    Rig rig = rig_;
    rig.second_sphere = second;
    rig.validate("rig");
    rig_ = rig;
    second_accumulator_ = second ? std::make_unique<WorldAccumulator>(options_.env_height, options_.accumulator) : nullptr;
}

const WorldAccumulator& Probe::second_accumulator() const {
    require(second_accumulator_ != nullptr, "second_accumulator: the rig has no second_sphere");
    return *second_accumulator_;
}

void Probe::merge_second_sphere(const cv::Mat& rgb, const UnwrapOptions& u, const Pose& pose, double dark_bound,
                                UnwrapResult& first) {
    const Rig second_rig = rig_.second_sphere_rig();
    UnwrapResult second = unwrap(rgb, camera_, second_rig, pose, u);
    mask_other_sphere(first.confidence, rig_.sphere_center_m, rig_.sphere_radius_m, second_rig.sphere_center_m,
                      second_rig.sphere_radius_m);
    mask_other_sphere(second.confidence, second_rig.sphere_center_m, second_rig.sphere_radius_m, rig_.sphere_center_m,
                      rig_.sphere_radius_m);
    // Its own occluders (a hand on it, out of the frame) only hold its own map.
    second_accumulator_->submit(second, nullptr, dark_bound);
}

cv::Mat Probe::view_sphere_map(int size) const {
    require(have_good_, "view_sphere_map: the probe has no map yet");
    const Vec3 S = last_good_.pose.R.t() * (last_good_.sphere_center_c - last_good_.pose.t);
    return pt::view_sphere_map(accumulator_.environment(), last_good_.pose, S, size);
}

}  // namespace pt
