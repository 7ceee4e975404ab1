#include "lighting/lights.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace pt {

namespace {

double lum(const cv::Vec3f& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

// Geometry of a map, shared by the methods: per-row solid angle and polar trig, per-column
// azimuth trig (directions are rebuilt from them, not stored per texel).
struct Grid {
    int W, H;
    std::vector<double> omega, sin_t, cos_t, cos_p, sin_p;
    Grid(int w, int h) : W(w), H(h), omega(h), sin_t(h), cos_t(h), cos_p(w), sin_p(w) {
        for (int v = 0; v < h; ++v) {
            omega[v] = envmap_texel_solid_angle(v, w, h);
            const double t = kPi * (v + 0.5) / h;
            sin_t[v] = std::sin(t), cos_t[v] = std::cos(t);
        }
        for (int u = 0; u < w; ++u) {
            const double p = 2 * kPi * (u + 0.5) / w;
            cos_p[u] = std::cos(p), sin_p[u] = std::sin(p);
        }
    }
    Vec3 d(int u, int v) const { return {sin_t[v] * cos_p[u], sin_t[v] * sin_p[u], cos_t[v]}; }
};

// The 8 neighbours of a texel on the sphere: azimuth wraps, and across a pole the row
// continues half a turn around.
template <typename F>
void for_neighbours(int u, int v, int W, int H, F&& f) {
    for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
            if (!du && !dv) continue;
            int nv = v + dv, nu = u + du;
            if (nv < 0 || nv >= H) nv = nv < 0 ? 0 : H - 1, nu += W / 2;
            nu = ((nu % W) + W) % W;
            f(nu, nv);
        }
}

bool is_clipped(const cv::Mat& env, const LightOptions& o, int u, int v) {
    if (!o.clip_mask.empty()) {
        if (o.clip_mask.depth() == CV_8U ? o.clip_mask.at<uint8_t>(v, u) != 0 : o.clip_mask.at<float>(v, u) != 0) return true;
    }
    return o.clip_threshold > 0 && lum(env.at<cv::Vec3f>(v, u)) >= o.clip_threshold;
}

// The fill of a region: the mean radiance of a ring of free texels around it (the local
// surroundings), so that removing the light leaves what was behind it.
cv::Vec3d ring_fill(const cv::Mat& env, const Grid& g, const cv::Mat& labels, const std::vector<cv::Point>& texels, const Vec3& centre) {
    double rho = 0;
    for (const auto& p : texels) rho = std::max(rho, angle_between(centre, g.d(p.x, p.y)));
    const double texel = kPi / g.H, outer = rho + std::max(3 * texel, 0.5 * rho);
    const double theta_c = std::acos(std::clamp(centre[2], -1.0, 1.0)), cos_inner = std::cos(rho + 1e-6),  // the region's own edge stays out
                  cos_outer = std::cos(outer);
    const int v0 = std::max(0, int((theta_c - outer) / kPi * g.H) - 1), v1 = std::min(g.H - 1, int((theta_c + outer) / kPi * g.H) + 1);
    cv::Vec3d sum(0, 0, 0);
    double w = 0;
    for (int v = v0; v <= v1; ++v)
        for (int u = 0; u < g.W; ++u) {
            const double c = centre.dot(g.d(u, v));
            if (c >= cos_inner || c < cos_outer || labels.at<int>(v, u) != 0) continue;
            const cv::Vec3f L = env.at<cv::Vec3f>(v, u);
            sum += cv::Vec3d(L[0], L[1], L[2]) * g.omega[v];
            w += g.omega[v];
        }
    return w > 0 ? sum / w : cv::Vec3d(0, 0, 0);
}

// A light from its texels: energy above the fill, its centroid, its extent. from_core: a
// region grown around one source (the adaptive method) takes its direction from its core;
// otherwise (median cut's regions, which share out the whole map) from its energy centroid.
Light light_from_texels(const cv::Mat& env, const Grid& g, const std::vector<cv::Point>& texels, const cv::Vec3d& fill,
                        const LightOptions& o, bool from_core = false) {
    Light light;
    Vec3 centroid(0, 0, 0), clipped_centroid(0, 0, 0);
    double total = 0, conf = 0;
    for (const auto& p : texels) {
        const cv::Vec3f Lf = env.at<cv::Vec3f>(p.y, p.x);
        const cv::Vec3d L(Lf[0], Lf[1], Lf[2]);
        const double om = g.omega[p.y];
        light.rgb += (L - fill) * om;
        light.solid_angle_sr += om;
        centroid += g.d(p.x, p.y) * (std::max(0.0, luminance(L - fill)) * om);
        total += luminance(L) * om;
        conf += (o.weights.empty() ? 1.0 : std::clamp(double(o.weights.at<float>(p.y, p.x)), 0.0, 1.0)) * om;
        if (is_clipped(env, o, p.x, p.y)) {
            light.clipped = true;
            clipped_centroid += g.d(p.x, p.y) * om;
        }
    }
    for (int c = 0; c < 3; ++c) light.rgb[c] = std::max(0.0, light.rgb[c]);
    light.angular_radius_deg = rad2deg(std::acos(std::clamp(1 - light.solid_angle_sr / (2 * kPi), -1.0, 1.0)));
    light.confidence = total > 0 ? std::clamp(luminance(light.rgb) / total, 0.0, 1.0) * conf / light.solid_angle_sr : 0;
    if (!from_core) {
        light.direction = normalized(centroid);
        return light;
    }
    // The direction from the light's core, the texels above half its peak excess: a wide
    // region also takes in the glow around a source and whatever bright lies beside it (the
    // mirrored table below a low sun), which pull an energy centroid off the source.
    double peak_excess = 0;
    for (const auto& p : texels) peak_excess = std::max(peak_excess, luminance(cv::Vec3d(env.at<cv::Vec3f>(p.y, p.x)) - fill));
    Vec3 core(0, 0, 0);
    for (const auto& p : texels) {
        const double x = luminance(cv::Vec3d(env.at<cv::Vec3f>(p.y, p.x)) - fill);
        if (x >= 0.5 * peak_excess) core += g.d(p.x, p.y) * (x * g.omega[p.y]);
    }
    if (cv::norm(core) > 0) centroid = core;
    // A clipped texel's value is a lower bound: the source behind it may be any number of times
    // brighter, so weighting by the measured values lets the unclipped glow around a clipped
    // sun pull the centroid off it. The clipped core is where the source is.
    light.direction = normalized(light.clipped ? clipped_centroid : centroid);
    return light;
}

void sort_by_luminance(std::vector<Light>& lights) {
    std::stable_sort(lights.begin(), lights.end(), [](const Light& a, const Light& b) { return luminance(a.rgb) > luminance(b.rgb); });
}

// Each region becomes a light; its texels in the ambient take the fill.
void add_region(const cv::Mat& env, const Grid& g, cv::Mat& labels, cv::Mat& ambient, const std::vector<cv::Point>& texels,
                const LightOptions& o, std::vector<Light>& lights, const Vec3* direction_override = nullptr) {
    if (texels.empty()) return;
    Vec3 centre(0, 0, 0);
    for (const auto& p : texels) centre += g.d(p.x, p.y) * (lum(env.at<cv::Vec3f>(p.y, p.x)) * g.omega[p.y]);
    centre = normalized(centre);
    const cv::Vec3d fill = ring_fill(env, g, labels, texels, centre);
    Light light = light_from_texels(env, g, texels, fill, o, /*from_core=*/!direction_override);
    if (direction_override) light.direction = *direction_override;
    const int id = int(lights.size()) + 1;
    for (const auto& p : texels) {
        labels.at<int>(p.y, p.x) = id;
        ambient.at<cv::Vec3f>(p.y, p.x) = cv::Vec3f(float(fill[0]), float(fill[1]), float(fill[2]));
    }
    lights.push_back(light);
}

// ---- (a) the paper: max-filter downscale, threshold, clustering
void paper_method(const cv::Mat& env, const Grid& g, cv::Mat& labels, cv::Mat& ambient, const LightOptions& o, std::vector<Light>& lights) {
    const int hs = std::clamp(o.paper_height, 2, env.rows), ws = 2 * hs;
    cv::Mat small(hs, ws, CV_64F, cv::Scalar(0));
    auto block_rows = [&](int s) { return std::make_pair(s * env.rows / hs, (s + 1) * env.rows / hs); };
    auto block_cols = [&](int s) { return std::make_pair(s * env.cols / ws, (s + 1) * env.cols / ws); };
    double peak = 0;
    for (int sv = 0; sv < hs; ++sv)
        for (int su = 0; su < ws; ++su) {
            double m = 0;
            const auto [v0, v1] = block_rows(sv);
            const auto [u0, u1] = block_cols(su);
            for (int v = v0; v < v1; ++v)
                for (int u = u0; u < u1; ++u) m = std::max(m, lum(env.at<cv::Vec3f>(v, u)));
            small.at<double>(sv, su) = m;
            peak = std::max(peak, m);
        }
    if (peak <= 0) return;
    const double threshold = o.paper_threshold * peak;
    cv::Mat cluster(hs, ws, CV_32S, cv::Scalar(0));
    struct Cluster { std::vector<cv::Point> cells; double energy = 0; };
    std::vector<Cluster> clusters;
    for (int sv = 0; sv < hs; ++sv)
        for (int su = 0; su < ws; ++su) {
            if (small.at<double>(sv, su) < threshold || cluster.at<int>(sv, su)) continue;
            Cluster c;
            std::vector<cv::Point> stack{{su, sv}};
            cluster.at<int>(sv, su) = int(clusters.size()) + 1;
            while (!stack.empty()) {
                const cv::Point p = stack.back();
                stack.pop_back();
                c.cells.push_back(p);
                for_neighbours(p.x, p.y, ws, hs, [&](int nu, int nv) {
                    if (cluster.at<int>(nv, nu) || small.at<double>(nv, nu) < threshold) return;
                    cluster.at<int>(nv, nu) = int(clusters.size()) + 1;
                    stack.push_back({nu, nv});
                });
            }
            for (const auto& p : c.cells) c.energy += small.at<double>(p.y, p.x) * envmap_texel_solid_angle(p.y, ws, hs);
            clusters.push_back(std::move(c));
        }
    std::sort(clusters.begin(), clusters.end(), [](const Cluster& a, const Cluster& b) { return a.energy > b.energy; });
    for (size_t i = 0; i < clusters.size() && int(i) < o.max_lights; ++i) {
        // The paper's direction: the centre of the cluster of the small map.
        Vec3 centre(0, 0, 0);
        std::vector<cv::Point> texels;
        for (const auto& p : clusters[i].cells) {
            centre += envmap_direction(p.x, p.y, ws, hs) * (small.at<double>(p.y, p.x) * envmap_texel_solid_angle(p.y, ws, hs));
            const auto [v0, v1] = block_rows(p.y);
            const auto [u0, u1] = block_cols(p.x);
            for (int v = v0; v < v1; ++v)
                for (int u = u0; u < u1; ++u) texels.push_back({u, v});
        }
        centre = normalized(centre);
        add_region(env, g, labels, ambient, texels, o, lights, &centre);
    }
}

// ---- (b) Debevec's median cut
void median_cut(const cv::Mat& env, const Grid& g, cv::Mat& labels, cv::Mat& ambient, const LightOptions& o, std::vector<Light>& lights) {
    // Summed-area table of luminance x solid angle.
    cv::Mat sat(env.rows + 1, env.cols + 1, CV_64F, cv::Scalar(0));
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u)
            sat.at<double>(v + 1, u + 1) = lum(env.at<cv::Vec3f>(v, u)) * g.omega[v] + sat.at<double>(v, u + 1) + sat.at<double>(v + 1, u) -
                                           sat.at<double>(v, u);
    auto energy = [&](const cv::Rect& r) {
        return sat.at<double>(r.y + r.height, r.x + r.width) - sat.at<double>(r.y, r.x + r.width) - sat.at<double>(r.y + r.height, r.x) +
               sat.at<double>(r.y, r.x);
    };
    std::vector<cv::Rect> regions{{0, 0, env.cols, env.rows}};
    for (int level = 0; level < std::clamp(o.median_cut_levels, 0, 10); ++level) {
        std::vector<cv::Rect> next;
        for (const cv::Rect& r : regions) {
            const double theta = kPi * (r.y + r.height / 2.0) / env.rows;
            const double ang_w = r.width * 2 * kPi / env.cols * std::sin(theta), ang_h = r.height * kPi / env.rows;
            const bool split_u = ang_w >= ang_h ? r.width > 1 : r.height <= 1;
            const int len = split_u ? r.width : r.height;
            if (len <= 1) {
                next.push_back(r);
                continue;
            }
            const double half = energy(r) / 2;
            int cut = 1;
            for (; cut < len - 1; ++cut) {
                const cv::Rect a = split_u ? cv::Rect(r.x, r.y, cut, r.height) : cv::Rect(r.x, r.y, r.width, cut);
                if (energy(a) >= half) break;
            }
            next.push_back(split_u ? cv::Rect(r.x, r.y, cut, r.height) : cv::Rect(r.x, r.y, r.width, cut));
            next.push_back(split_u ? cv::Rect(r.x + cut, r.y, r.width - cut, r.height) : cv::Rect(r.x, r.y + cut, r.width, r.height - cut));
        }
        regions = next;
    }
    // The regions share out the whole map: their lights carry all of it (fill 0).
    for (const cv::Rect& r : regions) {
        std::vector<cv::Point> texels;
        for (int v = r.y; v < r.y + r.height; ++v)
            for (int u = r.x; u < r.x + r.width; ++u) texels.push_back({u, v});
        Light light = light_from_texels(env, g, texels, cv::Vec3d(0, 0, 0), o);
        if (luminance(light.rgb) <= 0) continue;
        const int id = int(lights.size()) + 1;
        for (const auto& p : texels) labels.at<int>(p.y, p.x) = id, ambient.at<cv::Vec3f>(p.y, p.x) = cv::Vec3f(0, 0, 0);
        light.confidence = 1;  // every region is a light by construction
        lights.push_back(light);
    }
}

// Luminance of an SH9 ambient: smooth (l <= 2), so evaluated on at most 64 rows and read
// at the nearest small texel.
struct AmbientLum {
    cv::Mat small;  // CV_32F
    int W, H;
    AmbientLum(const Sh9& sh, int w, int h) : W(w), H(h) {
        const cv::Mat rgb = sh_radiance_map(from_sh9(sh), std::min(h, 64));
        small.create(rgb.size(), CV_32F);
        for (int v = 0; v < rgb.rows; ++v)
            for (int u = 0; u < rgb.cols; ++u) small.at<float>(v, u) = float(lum(rgb.at<cv::Vec3f>(v, u)));
    }
    double at(int u, int v) const { return small.at<float>(v * small.rows / H, u * small.cols / W); }
};

// Energy above an ambient.
double excess_energy(const cv::Mat& env, const AmbientLum& amb, const Grid& g) {
    double e = 0;
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) e += std::max(0.0, lum(env.at<cv::Vec3f>(v, u)) - amb.at(u, v)) * g.omega[v];
    return e;
}

// ---- (c) adaptive: lights while each explains enough of what the SH9 ambient cannot
double adaptive(const cv::Mat& env, const Grid& g, cv::Mat& labels, cv::Mat& ambient, const LightOptions& o, std::vector<Light>& lights) {
    const double total = excess_energy(env, AmbientLum(sh9_project(env), env.cols, env.rows), g);
    if (total <= 0) return 0;
    cv::Mat seen(env.size(), CV_8U, cv::Scalar(0));
    const double cos_max = std::cos(deg2rad(o.max_radius_deg));
    double explained = 0;
    while (int(lights.size()) < o.max_lights) {
        const AmbientLum amb(sh9_project(ambient), env.cols, env.rows);
        // The brightest texel above the ambient that no light has taken.
        double best = 0;
        cv::Point peak(-1, -1);
        for (int v = 0; v < env.rows; ++v)
            for (int u = 0; u < env.cols; ++u) {
                if (labels.at<int>(v, u)) continue;
                const double x = lum(ambient.at<cv::Vec3f>(v, u)) - amb.at(u, v);
                if (x > best) best = x, peak = {u, v};
            }
        if (peak.x < 0) break;
        const double peak_lum = lum(ambient.at<cv::Vec3f>(peak.y, peak.x));
        const Vec3 pd = g.d(peak.x, peak.y);
        auto inside = [&](int u, int v) {
            const double l = lum(ambient.at<cv::Vec3f>(v, u));
            return !labels.at<int>(v, u) && l >= o.region_fraction * peak_lum && l >= 2 * amb.at(u, v) &&
                   pd.dot(g.d(u, v)) >= cos_max;
        };
        std::vector<cv::Point> texels, stack{peak};
        seen.at<uint8_t>(peak.y, peak.x) = 1;
        while (!stack.empty()) {
            const cv::Point p = stack.back();
            stack.pop_back();
            texels.push_back(p);
            for_neighbours(p.x, p.y, env.cols, env.rows, [&](int nu, int nv) {
                if (seen.at<uint8_t>(nv, nu) || !inside(nu, nv)) return;
                seen.at<uint8_t>(nv, nu) = 1;
                stack.push_back({nu, nv});
            });
        }
        for (const auto& p : texels) seen.at<uint8_t>(p.y, p.x) = 0;
        // Measure before committing: a light that explains too little ends the search.
        Vec3 centre(0, 0, 0);
        for (const auto& p : texels) centre += g.d(p.x, p.y) * (lum(ambient.at<cv::Vec3f>(p.y, p.x)) * g.omega[p.y]);
        const cv::Vec3d fill = ring_fill(ambient, g, labels, texels, normalized(centre));
        const Light light = light_from_texels(ambient, g, texels, fill, o, /*from_core=*/true);
        const double share = luminance(light.rgb) / total;
        if (share < o.min_share) break;
        explained += share;
        add_region(ambient, g, labels, ambient, texels, o, lights);  // reads all before it writes
    }
    return explained;
}

}  // namespace

LightExtraction extract_lights(const cv::Mat& env, const LightOptions& o) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows && env.rows >= 2, "extract_lights: env must be RGB float, width 2 x height");
    require(o.max_lights >= 0 && o.max_lights <= 256, "extract_lights: max_lights must be 0..256");
    require(o.clip_mask.empty() || (o.clip_mask.size() == env.size() && (o.clip_mask.type() == CV_8U || o.clip_mask.type() == CV_32F)),
            "extract_lights: clip_mask must be 1-channel 8-bit or float of the map's size");
    require(o.weights.empty() || (o.weights.size() == env.size() && o.weights.type() == CV_32F),
            "extract_lights: weights must be 1-channel float of the map's size");
    require(o.min_share > 0 && o.min_share <= 1, "extract_lights: min_share must be in (0, 1]");
    require(o.paper_threshold > 0 && o.paper_threshold <= 1, "extract_lights: paper_threshold must be in (0, 1]");
    cv::Mat clean;
    cv::patchNaNs(clean = env.clone(), 0);
    clean = cv::max(clean, 0);
    const Grid g(env.cols, env.rows);
    cv::Mat labels(env.size(), CV_32S, cv::Scalar(0));
    LightExtraction out;
    out.ambient = clean.clone();
    out.sh9 = sh9_project(clean);
    switch (o.method) {
    case LightMethod::Paper: paper_method(clean, g, labels, out.ambient, o, out.lights); break;
    case LightMethod::MedianCut: median_cut(clean, g, labels, out.ambient, o, out.lights); break;
    case LightMethod::Adaptive: out.explained_share = adaptive(clean, g, labels, out.ambient, o, out.lights); break;
    }
    // Keep the brightest max_lights; the texels of the others go back into the ambient.
    std::vector<int> order(out.lights.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return luminance(out.lights[a].rgb) > luminance(out.lights[b].rgb); });
    std::vector<bool> dropped(out.lights.size() + 1, false);
    std::vector<Light> kept;
    for (size_t i = 0; i < order.size(); ++i) {
        if (int(i) < o.max_lights) kept.push_back(out.lights[order[i]]);
        else dropped[order[i] + 1] = true;
    }
    if (kept.size() < out.lights.size())
        for (int v = 0; v < env.rows; ++v)
            for (int u = 0; u < env.cols; ++u)
                if (dropped[labels.at<int>(v, u)]) out.ambient.at<cv::Vec3f>(v, u) = clean.at<cv::Vec3f>(v, u);
    out.lights = std::move(kept);
    if (o.method != LightMethod::Adaptive) {
        const double total = excess_energy(clean, AmbientLum(out.sh9, env.cols, env.rows), g);
        double e = 0;
        for (const Light& l : out.lights) e += luminance(l.rgb);
        out.explained_share = total > 0 ? e / total : 0;
    }

    out.ambient_sh9 = sh9_project(out.ambient);
    return out;
}

cv::Vec3d lights_irradiance(const std::vector<Light>& lights, const Vec3& n) {
    cv::Vec3d e(0, 0, 0);
    for (const Light& l : lights) e += l.rgb * std::max(0.0, n.dot(l.direction));
    return e;
}

// ---- tracker

LightTracker::LightTracker(const TrackerOptions& options) : options_(options) {
    require(options.match_deg > 0 && options.smoothing > 0 && options.smoothing <= 1 && options.appear_frames >= 1 &&
                options.vanish_frames >= 1,
            "LightTracker: match_deg > 0, smoothing in (0,1], appear_frames and vanish_frames >= 1");
    require(options.min_motion_deg > 0 && options.motion_radius_fraction >= 0 && options.jump_deg >= 0 &&
                options.jump_brightness_ratio >= 1 && options.moving_updates >= 1,
            "LightTracker: min_motion_deg > 0, motion_radius_fraction >= 0, jump_deg >= 0, jump_brightness_ratio >= 1, moving_updates >= 1");
}

void LightTracker::reset() { tracks_.clear(); }

std::vector<Light> LightTracker::update(const std::vector<Light>& detections) {
    // Greedy matching, closest pairs first.
    struct Pair { double angle; size_t track, det; };
    std::vector<Pair> pairs;
    const double max_angle = deg2rad(options_.match_deg);
    for (size_t t = 0; t < tracks_.size(); ++t)
        for (size_t d = 0; d < detections.size(); ++d) {
            const double a = angle_between(tracks_[t].light.direction, detections[d].direction);
            if (a <= max_angle) pairs.push_back({a, t, d});
        }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.angle < b.angle; });
    std::vector<bool> track_used(tracks_.size()), det_used(detections.size());
    const double s = options_.smoothing;
    auto continue_track = [&](size_t track, size_t det) {
        track_used[track] = det_used[det] = true;
        Track& t = tracks_[track];
        const Light& d = detections[det];
        Light& l = t.light;
        l.direction = normalized(l.direction * (1 - s) + d.direction * s);
        l.rgb = l.rgb * (1 - s) + d.rgb * s;
        l.solid_angle_sr = l.solid_angle_sr * (1 - s) + d.solid_angle_sr * s;
        l.angular_radius_deg = l.angular_radius_deg * (1 - s) + d.angular_radius_deg * s;
        l.confidence = l.confidence * (1 - s) + d.confidence * s;
        l.clipped = d.clipped;
        // Moving: the detection moved more than its direction's uncertainty since the last update.
        l.motion_deg = rad2deg(angle_between(t.detected, d.direction));
        const double uncertainty = std::max(options_.min_motion_deg, options_.motion_radius_fraction * d.angular_radius_deg);
        t.moved = l.motion_deg > uncertainty ? t.moved + 1 : 0;
        l.moving = t.moved >= options_.moving_updates;
        if (l.moving) {
            l.direction = d.direction;  // where it is now: the running mean lags a moving light
            l.confidence = d.confidence * uncertainty / l.motion_deg;
        }
        t.detected = d.direction;
        ++t.hits;
        t.misses = 0;
        if (t.hits >= options_.appear_frames) t.reported = true;
    };
    for (const Pair& p : pairs)
        if (!track_used[p.track] && !det_used[p.det]) continue_track(p.track, p.det);
    // A reported light that jumped past match_deg: the nearest unmatched detection within jump_deg
    // of about its brightness (a switched-off light's id is not taken by a dimmer neighbour).
    pairs.clear();
    for (size_t t = 0; t < tracks_.size(); ++t)
        for (size_t d = 0; d < detections.size(); ++d) {
            if (track_used[t] || det_used[d] || !tracks_[t].reported) continue;
            const double ratio = luminance(detections[d].rgb) / std::max(1e-12, luminance(tracks_[t].light.rgb));
            if (!(ratio >= 1 / options_.jump_brightness_ratio && ratio <= options_.jump_brightness_ratio)) continue;
            const double a = angle_between(tracks_[t].detected, detections[d].direction);
            if (a <= deg2rad(options_.jump_deg)) pairs.push_back({a, t, d});
        }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.angle < b.angle; });
    for (const Pair& p : pairs)
        if (!track_used[p.track] && !det_used[p.det]) continue_track(p.track, p.det);
    for (size_t i = 0; i < tracks_.size(); ++i)
        if (!track_used[i]) {
            ++tracks_[i].misses;
            if (!tracks_[i].reported) tracks_[i].hits = 0;  // a tentative light must be seen in a row
        }
    tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(),
                                 [&](const Track& t) { return t.reported ? t.misses >= options_.vanish_frames : t.misses > 0; }),
                  tracks_.end());
    for (size_t d = 0; d < detections.size(); ++d)
        if (!det_used[d]) {
            Track t;
            t.light = detections[d];
            t.light.id = next_id_++;
            t.detected = detections[d].direction;
            t.hits = 1;
            t.reported = options_.appear_frames <= 1;
            tracks_.push_back(t);
        }
    std::vector<Light> out;
    for (const Track& t : tracks_)
        if (t.reported) out.push_back(t.light);
    sort_by_luminance(out);
    return out;
}

}  // namespace pt
