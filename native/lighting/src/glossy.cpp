#include "lighting/prefilter.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

namespace pt {

namespace {

void check_env(const cv::Mat& env, const char* who) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows && env.rows >= 1,
            std::string(who) + ": env must be RGB float, width 2 x height");
}

// Source texels as flat arrays (direction, omega, L omega) for the brute-force loops.
struct Texels {
    std::vector<float> x, y, z, omega, r, g, b;
};
Texels flatten(const cv::Mat& env) {
    Texels t;
    const size_t n = env.total();
    for (auto* a : {&t.x, &t.y, &t.z, &t.omega, &t.r, &t.g, &t.b}) a->reserve(n);
    for (int v = 0; v < env.rows; ++v) {
        const double omega = envmap_texel_solid_angle(v, env.cols, env.rows);
        for (int u = 0; u < env.cols; ++u) {
            const Vec3 d = envmap_direction(u, v, env.cols, env.rows);
            const cv::Vec3f L = env.at<cv::Vec3f>(v, u);
            t.x.push_back(float(d[0])), t.y.push_back(float(d[1])), t.z.push_back(float(d[2]));
            t.omega.push_back(float(omega));
            t.r.push_back(float(L[0] * omega)), t.g.push_back(float(L[1] * omega)), t.b.push_back(float(L[2] * omega));
        }
    }
    return t;
}

Mat3 rotation_about(int axis, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    Mat3 R = Mat3::eye();
    R(a, a) = c, R(a, b) = -s, R(b, a) = s, R(b, b) = c;
    return R;
}

int log2_int(int x) {
    int l = 0;
    while ((1 << (l + 1)) <= x) ++l;
    return l;
}

}  // namespace

double Lobe::weight(double c) const {
    if (c <= 0) return 0;
    if (kind == Kind::Phong) return std::pow(c, param);
    const double a2 = std::max(param * param, 1e-4) * std::max(param * param, 1e-4);
    const double cos2_h = (1 + c) / 2;  // the half vector is at half the angle
    const double t = cos2_h * (a2 - 1) + 1;
    return a2 / (kPi * t * t) * c;
}

double Lobe::width_rad() const {
    if (kind == Kind::Phong) return std::min(1.0, 1.0 / std::sqrt(std::max(param, 1e-6)));
    return std::min(1.0, std::sqrt(2.0) * std::max(param * param, 1e-2));
}

double Lobe::support_rad() const {
    // The last angle where the weight is still 1e-3 of the peak (1e-4 for GGX, whose long
    // tail holds more energy); lobes fall monotonically.
    const double peak = weight(1.0), cut = kind == Kind::Phong ? 1e-3 : 1e-4;
    double last = 0;
    for (int i = 1; i <= 2000; ++i) {
        const double a = kPi / 2 * i / 2000;
        if (weight(std::cos(a)) >= cut * peak) last = a;
    }
    return std::min(kPi / 2, last + kPi / 4000);
}

Lobe phong_lobe(double n) {
    require(n >= 0 && std::isfinite(n), "phong_lobe: shininess must be >= 0");
    return {Lobe::Kind::Phong, n};
}

Lobe ggx_lobe(double roughness) {
    require(roughness > 0 && roughness <= 1, "ggx_lobe: roughness must be in (0, 1]");
    return {Lobe::Kind::Ggx, roughness};
}

std::vector<Lobe> default_phong_lobes() {
    return {phong_lobe(4), phong_lobe(16), phong_lobe(64), phong_lobe(256), phong_lobe(1024)};
}
std::vector<Lobe> default_ggx_lobes() { return {ggx_lobe(0.25), ggx_lobe(0.5), ggx_lobe(0.75), ggx_lobe(1.0)}; }

cv::Mat prefilter_brute_force(const cv::Mat& env, const Lobe& lobe, int out_height, int threads) {
    check_env(env, "prefilter_brute_force");
    require(out_height >= 1, "prefilter_brute_force: out_height must be >= 1");
    const Texels t = flatten(env);
    const int W = 2 * out_height, H = out_height;
    cv::Mat out(H, W, CV_32FC3);
    const bool phong = lobe.kind == Lobe::Kind::Phong;
    parallel_for(H, threads, [&](int v0, int v1) {
        std::vector<double> w(t.x.size());
        for (int v = v0; v < v1; ++v)
            for (int u = 0; u < W; ++u) {
                const Vec3 n = envmap_direction(u, v, W, H);
                double sw = 0, r = 0, g = 0, b = 0;
                for (size_t i = 0; i < t.x.size(); ++i) {
                    const double c = n[0] * t.x[i] + n[1] * t.y[i] + n[2] * t.z[i];
                    if (c <= 0) continue;
                    const double wi = phong ? std::exp(lobe.param * std::log(c)) : lobe.weight(c);
                    sw += wi * t.omega[i], r += wi * t.r[i], g += wi * t.g[i], b += wi * t.b[i];
                }
                out.at<cv::Vec3f>(v, u) = cv::Vec3f(float(r / sw), float(g / sw), float(b / sw));
            }
    });
    return out;
}

cv::Mat radial_blur_3axis(const cv::Mat& env, const Lobe& lobe, int steps) {
    check_env(env, "radial_blur_3axis");
    require(steps >= 1, "radial_blur_3axis: steps must be >= 1");
    const double support = lobe.support_rad();
    std::vector<double> weights(steps), angles(steps);
    for (int k = 0; k < steps; ++k) {
        angles[k] = -support + (k + 0.5) * 2 * support / steps;
        weights[k] = lobe.weight(std::cos(angles[k]));
    }
    double sum = 0;
    for (double w : weights) sum += w;
    cv::Mat cur = env;
    for (int axis = 0; axis < 3; ++axis) {
        std::vector<Mat3> R(steps);
        for (int k = 0; k < steps; ++k) R[k] = rotation_about(axis, angles[k]);
        cv::Mat next(env.size(), CV_32FC3);
        for (int v = 0; v < env.rows; ++v)
            for (int u = 0; u < env.cols; ++u) {
                const Vec3 d = envmap_direction(u, v, env.cols, env.rows);
                cv::Vec3f acc(0, 0, 0);
                for (int k = 0; k < steps; ++k) acc += envmap_bilinear(cur, R[k] * d) * float(weights[k] / sum);
                next.at<cv::Vec3f>(v, u) = acc;
            }
        cur = next;
    }
    return cur;
}

// ---- the tabulated chain
//
// Equirect texels shrink in azimuth toward the poles, so near them a lobe covers many more
// texels. Each output row is therefore computed at width W/g (g ~ 1/sin theta, about square
// output texels) and each source row is read box-averaged in azimuth by f ~ 1/sin theta
// (exact in energy: a row's texels have equal solid angle). Output texel i of a row sees the
// same taps as texel 0, shifted by `step` (decimated) source columns.

namespace {
struct Tap {
    int buf;     // which prepared source run
    int offset;  // run index of output texel 0
    float w;
};
struct RunKey {
    int row, f, g, phase;
    bool operator<(const RunKey& o) const { return std::tie(row, f, g, phase) < std::tie(o.row, o.f, o.g, o.phase); }
};
struct Run {
    RunKey key;
    int step = 1, pad = 0, length = 0;  // run[i] = decimated_row[(step i + phase) mod width], i in [-pad, length - pad)
    size_t start = 0;
};
int pow2_floor(double x) {
    int p = 1;
    while (2.0 * p <= x) p *= 2;
    return p;
}
}  // namespace

struct PrefilterChain::Level {
    int pyramid_index = 0;
    int out_h = 0, out_w = 0, src_h = 0, src_w = 0;
    std::vector<int> g;                  // per output row: width divisor
    std::vector<double> row_sum;         // per output row: sum of w omega (the normaliser)
    Lobe lobe;
    double support = 0;
    std::vector<std::vector<Tap>> rows;  // per output row, weights normalised
    std::vector<Run> runs;
    std::vector<std::pair<int, int>> decimations;  // (source row, f) needed
    size_t buf_size = 0;
};

namespace {
struct HotTexel {
    int row, col;
    cv::Vec3f radiance;  // the texel's value in its level
    cv::Vec3d energy;    // radiance x solid angle
    Vec3 direction;      // energy centroid at the finest level
};

// The brightest texels of level `index` that each hold at least `share` of the map's energy.
std::vector<HotTexel> hot_texels(const EnvPyramid& pyramid, int index, int max_count, double share) {
    std::vector<HotTexel> hot;
    if (max_count <= 0) return hot;
    const cv::Mat& m = pyramid.level(index);
    const double total = luminance(cv::Vec3d(cv::sum(pyramid.level(pyramid.levels() - 1))[0], cv::sum(pyramid.level(pyramid.levels() - 1))[1],
                                             cv::sum(pyramid.level(pyramid.levels() - 1))[2])) * 4 * kPi / pyramid.level(pyramid.levels() - 1).total();
    if (total <= 0) return hot;
    for (int v = 0; v < m.rows; ++v) {
        const double omega = envmap_texel_solid_angle(v, m.cols, m.rows);
        const cv::Vec3f* row = m.ptr<cv::Vec3f>(v);
        for (int u = 0; u < m.cols; ++u) {
            const cv::Vec3d e = cv::Vec3d(row[u][0], row[u][1], row[u][2]) * omega;
            if (luminance(e) >= share * total) hot.push_back({v, u, row[u], e, Vec3()});
        }
    }
    std::sort(hot.begin(), hot.end(), [](const HotTexel& a, const HotTexel& b) { return luminance(a.energy) > luminance(b.energy); });
    if (int(hot.size()) > max_count) hot.resize(max_count);
    const cv::Mat& fine = pyramid.level(0);
    const int f = fine.rows / m.rows;
    for (HotTexel& h : hot) {
        Vec3 c(0, 0, 0);
        for (int v = h.row * f; v < (h.row + 1) * f; ++v) {
            const double omega = envmap_texel_solid_angle(v, fine.cols, fine.rows);
            for (int u = h.col * f; u < (h.col + 1) * f; ++u) {
                const cv::Vec3f L = fine.at<cv::Vec3f>(v, u);
                c += envmap_direction(u, v, fine.cols, fine.rows) * (luminance(cv::Vec3d(L[0], L[1], L[2])) * omega);
            }
        }
        h.direction = cv::norm(c) > 0 ? normalized(c) : envmap_direction(h.col, h.row, m.cols, m.rows);
    }
    return hot;
}
}  // namespace

// Adds a point of `energy` at direction d to a level, with the rows' own normalisers.
void PrefilterChain::add_point(cv::Mat& level, const Level& L, const Vec3& d, const cv::Vec3d& energy) {
    const double theta = std::acos(std::clamp(d[2], -1.0, 1.0)), cos_support = std::cos(L.support);
    const int v0 = std::max(0, int((theta - L.support) / kPi * L.out_h) - 1);
    const int v1 = std::min(L.out_h - 1, int((theta + L.support) / kPi * L.out_h) + 1);
    const double phi = std::atan2(d[1], d[0]);
    for (int v = v0; v <= v1; ++v) {
        cv::Vec3f* row = level.ptr<cv::Vec3f>(v);
        // Only the columns whose azimuth can be within the support: cos(dphi) >= this.
        const double tv = kPi * (v + 0.5) / L.out_h;
        const double den = std::sin(tv) * std::sin(theta);
        const double need = den > 1e-12 ? (cos_support - std::cos(tv) * std::cos(theta)) / den : -2;
        if (need > 1) continue;
        const double half = need <= -1 ? kPi : std::acos(need);
        const int span = std::min(L.out_w, int(std::ceil(half / (2 * kPi) * L.out_w)) + 1);
        const int centre = int(std::floor((phi < 0 ? phi + 2 * kPi : phi) / (2 * kPi) * L.out_w));
        for (int k = -span; k <= span && k - (-span) < L.out_w; ++k) {
            const int u = ((centre + k) % L.out_w + L.out_w) % L.out_w;
            const double c = envmap_direction(u, v, L.out_w, L.out_h).dot(d);
            if (c < cos_support) continue;
            const cv::Vec3d add = energy * (L.lobe.weight(c) / L.row_sum[v]);
            row[u] += cv::Vec3f(float(add[0]), float(add[1]), float(add[2]));
        }
    }
}

PrefilterChain::PrefilterChain(int env_height, std::vector<Lobe> lobes, const ChainOptions& options)
    : env_height_(env_height), lobes_(std::move(lobes)), options_(options) {
    require(env_height >= 4 && (env_height & (env_height - 1)) == 0, "PrefilterChain: env_height must be a power of two >= 4");
    require(!lobes_.empty(), "PrefilterChain: no lobes");
    const int top = log2_int(env_height);
    for (const Lobe& lobe : lobes_) {
        auto L = std::make_unique<Level>();
        const double width = lobe.width_rad(), support = lobe.support_rad();
        // Resolutions: nearest power of two in log scale to the wanted texel counts.
        // Output: nearest power of two (log scale) to the wanted texel count; source: the next
        // power of two up, and never coarser than min_src_height, since a sun's sub-texel
        // position moves the result by the source texel even for wide lobes.
        auto log_for = [&](double texels_per_width, bool up) {
            const double l = std::log2(std::max(texels_per_width * kPi / width, 1.0));
            return std::clamp(int(up ? std::ceil(l - 1e-9) : std::lround(l)), 2, top);
        };
        const int out_log = std::min(log_for(options.out_texels_per_width, false), log2_int(std::max(4, options.max_out_height)));
        const int src_log = std::min(top, std::max({log_for(options.src_texels_per_width, true), out_log,
                                                    log2_int(std::max(4, options.min_src_height))}));
        L->out_h = 1 << out_log, L->out_w = 2 * L->out_h;
        L->src_h = 1 << src_log, L->src_w = 2 * L->src_h;
        L->pyramid_index = top - src_log;
        const int k = L->src_w / L->out_w;
        L->rows.resize(L->out_h);
        L->g.resize(L->out_h);
        L->row_sum.resize(L->out_h);
        L->lobe = lobe;
        L->support = support;
        std::map<RunKey, int> run_index;
        std::set<std::pair<int, int>> decimations;
        const double cos_support = std::cos(support);
        for (int v = 0; v < L->out_h; ++v) {
            const double theta_v = kPi * (v + 0.5) / L->out_h;
            const int g = std::min(pow2_floor(1 / std::sin(theta_v)), std::max(1, L->out_w / 8));
            L->g[v] = g;
            const int wg = L->out_w / g;
            const Vec3 n0 = envmap_direction(0, v, wg, L->out_h);
            double sum = 0;
            auto& taps = L->rows[v];
            for (int r = 0; r < L->src_h; ++r) {
                const double theta_r = kPi * (r + 0.5) / L->src_h;
                if (std::abs(theta_r - theta_v) > support + kPi / L->src_h) continue;
                const int f = std::min({pow2_floor(1 / std::sin(theta_r)), k * g, L->src_w / 8});
                const int ws = L->src_w / f, step = k * g / f;
                const double omega = envmap_texel_solid_angle(r, ws, L->src_h);
                for (int j = -ws / 2; j < ws / 2; ++j) {
                    const int col = ((j % ws) + ws) % ws;
                    const double c = n0.dot(envmap_direction(col, r, ws, L->src_h));
                    if (c < cos_support) continue;
                    const double w = lobe.weight(c) * omega;
                    if (w <= 0) continue;
                    const int phase = ((j % step) + step) % step, offset = (j - phase) / step;
                    const RunKey key{r, f, g, phase};
                    auto it = run_index.find(key);
                    if (it == run_index.end()) {
                        it = run_index.emplace(key, int(L->runs.size())).first;
                        Run run;
                        run.key = key;
                        run.step = step;
                        L->runs.push_back(run);
                        decimations.insert({r, f});
                    }
                    Run& run = L->runs[it->second];
                    run.pad = std::max(run.pad, std::abs(offset) + 1);
                    taps.push_back({it->second, offset, float(w)});
                    sum += w;
                }
            }
            require(sum > 0, "PrefilterChain: a lobe found no texel (lobe too narrow for the map)");
            for (Tap& t : taps) t.w = float(t.w / sum);
            L->row_sum[v] = sum;
        }
        for (Run& run : L->runs) {
            run.length = L->out_w / run.key.g + 2 * run.pad;
            run.start = L->buf_size;
            L->buf_size += size_t(3) * run.length;
        }
        L->decimations.assign(decimations.begin(), decimations.end());
        levels_.push_back(std::move(L));
    }
}

PrefilterChain::~PrefilterChain() = default;

int PrefilterChain::level_height(int i) const { return levels_.at(i)->out_h; }
int PrefilterChain::source_height(int i) const { return levels_.at(i)->src_h; }
size_t PrefilterChain::taps() const {
    size_t n = 0;
    for (const auto& L : levels_)
        for (size_t v = 0; v < L->rows.size(); ++v) n += L->rows[v].size() * L->out_w / L->g[v];
    return n;
}

std::vector<cv::Mat> PrefilterChain::apply(const cv::Mat& env) const {
    check_env(env, "PrefilterChain::apply");
    require(env.rows == env_height_, "PrefilterChain::apply: env has " + std::to_string(env.rows) + " rows, the chain was built for " +
                                         std::to_string(env_height_));
    return apply(EnvPyramid(env));
}

std::vector<cv::Mat> PrefilterChain::apply(const EnvPyramid& pyramid) const {
    require(pyramid.level(0).rows == env_height_, "PrefilterChain::apply: pyramid of the wrong size");
    std::vector<cv::Mat> out;
    std::vector<float> buf;
    std::map<std::pair<int, int>, std::vector<cv::Vec3f>> decimated;
    for (const auto& Lp : levels_) {
        const Level& L = *Lp;
        const cv::Mat& src = pyramid.level(L.pyramid_index);
        decimated.clear();
        for (const auto& [r, f] : L.decimations) {
            std::vector<cv::Vec3f>& d = decimated[{r, f}];
            const cv::Vec3f* s = src.ptr<cv::Vec3f>(r);
            d.assign(L.src_w / f, cv::Vec3f(0, 0, 0));
            for (int c = 0; c < L.src_w; ++c) d[c / f] += s[c];
            for (auto& x : d) x *= 1.0f / f;
        }
        // Hot texels (a sun, a lamp) hold much of the energy in less than a texel: where in
        // the texel it lies moves the result by up to the lobe's slope x half a texel. Their
        // energy leaves the texel and comes back at its centroid from the finest level.
        const std::vector<HotTexel> hot = hot_texels(pyramid, L.pyramid_index, options_.hot_texels, options_.hot_share);
        for (const HotTexel& h : hot) {
            for (auto& [key, d] : decimated)
                if (key.first == h.row) d[h.col / key.second] -= h.radiance * (1.0f / key.second);
        }
        buf.resize(L.buf_size);
        for (const Run& run : L.runs) {
            const std::vector<cv::Vec3f>& d = decimated[{run.key.row, run.key.f}];
            const int ws = int(d.size());
            float* b = &buf[run.start];
            for (int i = -run.pad; i < run.length - run.pad; ++i) {
                const cv::Vec3f& x = d[((run.step * i + run.key.phase) % ws + ws) % ws];
                *b++ = x[0], *b++ = x[1], *b++ = x[2];
            }
        }
        cv::Mat level(L.out_h, L.out_w, CV_32FC3);
        parallel_for(L.out_h, options_.threads, [&](int v0, int v1) {
            std::vector<float> acc;
            for (int v = v0; v < v1; ++v) {
                const int wg = L.out_w / L.g[v], n = 3 * wg;
                acc.assign(n, 0.0f);
                float* o = acc.data();
                for (const Tap& t : L.rows[v]) {
                    const Run& run = L.runs[t.buf];
                    const float* s = &buf[run.start + 3 * (run.pad + t.offset)];
                    const float w = t.w;
                    for (int i = 0; i < n; ++i) o[i] += w * s[i];
                }
                cv::Vec3f* dst = level.ptr<cv::Vec3f>(v);
                if (L.g[v] == 1) {
                    for (int u = 0; u < L.out_w; ++u) dst[u] = cv::Vec3f(o[3 * u], o[3 * u + 1], o[3 * u + 2]);
                    continue;
                }
                // Back to full width: linear in azimuth, periodic.
                for (int u = 0; u < L.out_w; ++u) {
                    const double x = (u + 0.5) / L.g[v] - 0.5;
                    const int i0 = int(std::floor(x));
                    const float fx = float(x - i0);
                    const int a = (i0 % wg + wg) % wg, b = (a + 1) % wg;
                    for (int c = 0; c < 3; ++c) dst[u][c] = o[3 * a + c] * (1 - fx) + o[3 * b + c] * fx;
                }
            }
        });
        for (const HotTexel& h : hot) add_point(level, L, h.direction, h.energy);
        out.push_back(level);
    }
    return out;
}

}  // namespace pt
