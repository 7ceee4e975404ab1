#include "lighting/sh.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"

#include <map>
#include <memory>
#include <mutex>

namespace pt {

namespace {

// Index of the normalised associated Legendre function N_lm P_l^m, m >= 0.
constexpr int plm_index(int l, int m) { return l * (l + 1) / 2 + m; }
constexpr int plm_count(int order) { return (order + 1) * (order + 2) / 2; }

// N_lm P_l^m(cos t) for all l <= order, 0 <= m <= l (no Condon-Shortley sign; the sqrt(2) of
// the real basis folded in for m > 0).
void legendre(int order, double cos_t, double sin_t, double* out) {
    static const auto norms = [] {
        std::array<double, plm_count(kMaxShOrder)> n{};
        for (int l = 0; l <= kMaxShOrder; ++l)
            for (int m = 0; m <= l; ++m) {
                double ratio = 1;  // (l-m)! / (l+m)!
                for (int k = l - m + 1; k <= l + m; ++k) ratio /= k;
                n[plm_index(l, m)] = std::sqrt((2 * l + 1) / (4 * kPi) * ratio) * (m > 0 ? std::sqrt(2.0) : 1.0);
            }
        return n;
    }();
    double pmm = 1;  // P_m^m = (2m-1)!! sin^m
    for (int m = 0; m <= order; ++m) {
        if (m > 0) pmm *= (2 * m - 1) * sin_t;
        double p2 = pmm, p1 = 0;  // P_{l-1}, P_{l-2}
        out[plm_index(m, m)] = pmm;
        if (m + 1 <= order) {
            p1 = p2;
            p2 = cos_t * (2 * m + 1) * pmm;
            out[plm_index(m + 1, m)] = p2;
        }
        for (int l = m + 2; l <= order; ++l) {
            const double p = ((2 * l - 1) * cos_t * p2 - (l + m - 1) * p1) / (l - m);
            p1 = p2;
            p2 = p;
            out[plm_index(l, m)] = p;
        }
    }
    for (int i = 0; i < plm_count(order); ++i) out[i] *= norms[i];
}

// Per-size tables: per row the Legendre values (and times the row's solid angle), per
// column cos(m phi), sin(m phi) repeated for the 3 channels so the row sums vectorise.
struct ShTable {
    int order, width, height, terms;  // terms = 2 order + 1: 1, cos phi, sin phi, cos 2phi, ...
    std::vector<double> plm, plm_omega;  // height x plm_count
    std::vector<float> trig3;            // terms x (3 width)
};

std::shared_ptr<const ShTable> table_for(int order, int width, int height) {
    static std::mutex mutex;
    static std::map<std::tuple<int, int, int>, std::shared_ptr<const ShTable>> cache;
    std::lock_guard<std::mutex> lock(mutex);
    auto& slot = cache[{order, width, height}];
    if (slot) return slot;
    auto t = std::make_shared<ShTable>();
    t->order = order, t->width = width, t->height = height, t->terms = 2 * order + 1;
    const int np = plm_count(order);
    t->plm.resize(size_t(height) * np);
    t->plm_omega.resize(size_t(height) * np);
    for (int v = 0; v < height; ++v) {
        const double theta = kPi * (v + 0.5) / height;
        legendre(order, std::cos(theta), std::sin(theta), &t->plm[size_t(v) * np]);
        const double omega = envmap_texel_solid_angle(v, width, height);
        for (int i = 0; i < np; ++i) t->plm_omega[size_t(v) * np + i] = t->plm[size_t(v) * np + i] * omega;
    }
    t->trig3.resize(size_t(t->terms) * 3 * width);
    for (int u = 0; u < width; ++u) {
        const double phi = 2 * kPi * (u + 0.5) / width;
        for (int k = 0; k < t->terms; ++k) {
            const int m = (k + 1) / 2;
            const double value = k == 0 ? 1.0 : (k % 2 ? std::cos(m * phi) : std::sin(m * phi));
            for (int c = 0; c < 3; ++c) t->trig3[size_t(k) * 3 * width + 3 * u + c] = static_cast<float>(value);
        }
    }
    if (cache.size() > 64) cache.clear();  // sizes are few; bound the memory anyway
    slot = t;
    return slot;
}

// Coefficient index of (l, m) and of the Fourier term that goes with it.
int sh_index(int l, int m) { return l * l + l + m; }
int trig_term(int m) { return m == 0 ? 0 : (m > 0 ? 2 * m - 1 : -2 * m); }

void check_env(const cv::Mat& env, const char* who) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows && env.rows >= 1,
            std::string(who) + ": env must be RGB float, width 2 x height");
}

}  // namespace

static cv::Mat sh_map(const ShCoeffs& sh, int height, bool irradiance);

std::array<double, 9> sh9_basis(const Vec3& d) {
    const double x = d[0], y = d[1], z = d[2];
    return {0.282095,
            0.488603 * y, 0.488603 * z, 0.488603 * x,
            1.092548 * x * y, 1.092548 * y * z, 0.315392 * (3 * z * z - 1), 1.092548 * x * z,
            0.546274 * (x * x - y * y)};
}

void sh_basis(int order, const Vec3& d, double* out) {
    require(order >= 0 && order <= kMaxShOrder, "sh_basis: order must be 0.." + std::to_string(kMaxShOrder));
    const Vec3 n = normalized(d);
    const double sin_t = std::hypot(n[0], n[1]);
    const double phi = std::atan2(n[1], n[0]);
    double p[plm_count(kMaxShOrder)];
    legendre(order, n[2], sin_t, p);
    for (int l = 0; l <= order; ++l)
        for (int m = -l; m <= l; ++m) {
            const double pl = p[plm_index(l, std::abs(m))];
            out[sh_index(l, m)] = m == 0 ? pl : (m > 0 ? pl * std::cos(m * phi) : pl * std::sin(-m * phi));
        }
}

ShCoeffs sh_project(const cv::Mat& env_in, int order, const cv::Mat& weights) {
    check_env(env_in, "sh_project");
    require(order >= 0 && order <= kMaxShOrder, "sh_project: order must be 0.." + std::to_string(kMaxShOrder));
    const bool weighted = !weights.empty();
    require(!weighted || (weights.type() == CV_32F && weights.size() == env_in.size()),
            "sh_project: weights must be 1-channel float of the map's size");
    const int W = env_in.cols, H = env_in.rows;
    const auto t = table_for(order, W, H);
    const int np = plm_count(order), terms = t->terms;
    ShCoeffs sh;
    sh.order = order;
    sh.c.assign(sh_count(order), cv::Vec3d(0, 0, 0));
    std::vector<float> masked(weighted ? 3 * W : 0);
    std::vector<cv::Vec3d> fourier(terms);
    double covered = 0;
    for (int v = 0; v < H; ++v) {
        const float* row = env_in.ptr<float>(v);
        if (weighted) {
            const float* w = weights.ptr<float>(v);
            int n = 0;
            for (int u = 0; u < W; ++u) {
                const float keep = w[u] > 0 ? 1.0f : 0.0f;
                n += w[u] > 0;
                for (int c = 0; c < 3; ++c) masked[3 * u + c] = row[3 * u + c] * keep;
            }
            covered += n * envmap_texel_solid_angle(v, W, H);
            row = masked.data();
        }
        // Fourier sums of the row: 12 accumulators (4 texels x 3 channels) vectorise.
        for (int k = 0; k < terms; ++k) {
            const float* trig = &t->trig3[size_t(k) * 3 * W];
            float acc[12] = {0};
            int i = 0;
            for (; i + 12 <= 3 * W; i += 12)
                for (int j = 0; j < 12; ++j) acc[j] += row[i + j] * trig[i + j];
            for (; i < 3 * W; ++i) acc[i % 3] += row[i] * trig[i];
            for (int c = 0; c < 3; ++c) fourier[k][c] = double(acc[c]) + acc[c + 3] + acc[c + 6] + acc[c + 9];
        }
        const double* p = &t->plm_omega[size_t(v) * np];
        for (int l = 0; l <= order; ++l)
            for (int m = -l; m <= l; ++m) sh.c[sh_index(l, m)] += fourier[trig_term(m)] * p[plm_index(l, std::abs(m))];
    }
    if (weighted) {
        require(covered > 0, "sh_project: every texel has zero weight");
        for (auto& c : sh.c) c *= 4 * kPi / covered;
    }
    return sh;
}

Sh9 to_sh9(const ShCoeffs& sh) {
    Sh9 out{};
    for (int k = 0; k < 9 && k < int(sh.c.size()); ++k) out[k] = sh.c[k];
    return out;
}

ShCoeffs from_sh9(const Sh9& sh) {
    ShCoeffs out;
    out.order = 2;
    out.c.assign(sh.begin(), sh.end());
    return out;
}

Sh9 sh9_project(const cv::Mat& env, const cv::Mat& weights) {
    check_env(env, "sh9_project");
    return to_sh9(sh_project(env, 2, weights));
}

double sh_cosine_lobe(int l) {
    if (l == 0) return kPi;
    if (l == 1) return 2 * kPi / 3;
    if (l % 2) return 0;
    double f = 1;  // l! / (2^l ((l/2)!)^2)
    for (int k = 1; k <= l; ++k) f *= k / 2.0;
    for (int k = 1; k <= l / 2; ++k) f /= double(k) * k;
    return 2 * kPi * ((l / 2 - 1) % 2 ? -1 : 1) / ((l + 2) * (l - 1)) * f;
}

cv::Vec3d sh9_irradiance(const Sh9& sh, const Vec3& n) {
    static const double A[9] = {kPi, 2 * kPi / 3, 2 * kPi / 3, 2 * kPi / 3, kPi / 4, kPi / 4, kPi / 4, kPi / 4, kPi / 4};
    const auto y = sh9_basis(n);
    cv::Vec3d e(0, 0, 0);
    for (int k = 0; k < 9; ++k) e += sh[k] * (A[k] * y[k]);
    return e;
}

cv::Vec3d sh_radiance(const ShCoeffs& sh, const Vec3& d) {
    double y[sh_count(kMaxShOrder)];
    sh_basis(sh.order, d, y);
    cv::Vec3d e(0, 0, 0);
    for (int k = 0; k < sh_count(sh.order); ++k) e += sh.c[k] * y[k];
    return e;
}

cv::Vec3d sh_irradiance(const ShCoeffs& sh, const Vec3& n) {
    double y[sh_count(kMaxShOrder)];
    sh_basis(sh.order, n, y);
    cv::Vec3d e(0, 0, 0);
    for (int l = 0; l <= sh.order; ++l)
        for (int m = -l; m <= l; ++m) e += sh.c[sh_index(l, m)] * (sh_cosine_lobe(l) * y[sh_index(l, m)]);
    return e;
}

cv::Mat sh_irradiance_map(const ShCoeffs& sh, int height) { return sh_map(sh, height, true); }
cv::Mat sh_radiance_map(const ShCoeffs& sh, int height) { return sh_map(sh, height, false); }

static cv::Mat sh_map(const ShCoeffs& sh, int height, bool irradiance) {
    require(height >= 1, "sh_irradiance_map: height must be >= 1");
    require(sh.order >= 0 && sh.order <= kMaxShOrder && int(sh.c.size()) == sh_count(sh.order),
            "sh_irradiance_map: coefficients do not match their order");
    const int W = 2 * height, H = height;
    const auto t = table_for(sh.order, W, H);
    const int np = plm_count(sh.order), terms = t->terms;
    cv::Mat out(H, W, CV_32FC3);
    std::vector<float> a(3 * terms);
    for (int v = 0; v < H; ++v) {
        // E(theta, phi) = sum over Fourier terms of a_k(theta) trig_k(phi).
        std::fill(a.begin(), a.end(), 0.0f);
        const double* p = &t->plm[size_t(v) * np];
        for (int l = 0; l <= sh.order; ++l) {
            const double A = irradiance ? sh_cosine_lobe(l) : 1.0;
            if (A == 0) continue;
            for (int m = -l; m <= l; ++m)
                for (int c = 0; c < 3; ++c)
                    a[3 * trig_term(m) + c] += static_cast<float>(A * p[plm_index(l, std::abs(m))] * sh.c[sh_index(l, m)][c]);
        }
        float* o = out.ptr<float>(v);
        std::fill(o, o + 3 * W, 0.0f);
        for (int k = 0; k < terms; ++k) {
            const float a0 = a[3 * k], a1 = a[3 * k + 1], a2 = a[3 * k + 2];
            const float* trig = &t->trig3[size_t(k) * 3 * W];
            for (int i = 0; i < 3 * W; i += 3) {
                o[i] += a0 * trig[i];
                o[i + 1] += a1 * trig[i + 1];
                o[i + 2] += a2 * trig[i + 2];
            }
        }
    }
    return out;
}

ShCoeffs sh_rotate(const ShCoeffs& sh, const Mat3& R) {
    // Rotation keeps each band; fit the rotated function on well spread directions.
    const int n = sh_count(sh.order), samples = 4 * n + 16;
    cv::Mat B(samples, n, CV_64F), rhs(samples, 3, CV_64F);
    double y[sh_count(kMaxShOrder)];
    for (int s = 0; s < samples; ++s) {
        const double z = 1 - (2 * s + 1.0) / samples, r = std::sqrt(1 - z * z), phi = s * 2.399963229728653;
        const Vec3 x(r * std::cos(phi), r * std::sin(phi), z);
        sh_basis(sh.order, x, y);
        for (int k = 0; k < n; ++k) B.at<double>(s, k) = y[k];
        const cv::Vec3d f = sh_radiance(sh, R.t() * x);
        for (int c = 0; c < 3; ++c) rhs.at<double>(s, c) = f[c];
    }
    cv::Mat sol;
    cv::solve(B, rhs, sol, cv::DECOMP_SVD);
    ShCoeffs out;
    out.order = sh.order;
    out.c.resize(n);
    for (int k = 0; k < n; ++k) out.c[k] = cv::Vec3d(sol.at<double>(k, 0), sol.at<double>(k, 1), sol.at<double>(k, 2));
    return out;
}

double luminance(const cv::Vec3d& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

namespace {

// find_dominant_light over the texels whose confidence (null: all) reaches min_confidence.
DominantLight dominant_light(const cv::Mat& env, const cv::Mat* confidence, double min_confidence, double cone_deg, double threshold) {
    const auto counts = [&](int v, int u) { return !confidence || confidence->at<float>(v, u) >= min_confidence; };
    // The brightest texel by radiance: a sun is far brighter per steradian than anything else.
    double best = -1;
    cv::Point best_at;
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) {
            if (!counts(v, u)) continue;
            const cv::Vec3f c = env.at<cv::Vec3f>(v, u);
            const double l = luminance(cv::Vec3d(c[0], c[1], c[2]));
            if (l > best) best = l, best_at = {u, v};
        }
    DominantLight light;
    if (best < 0) return light;  // no texel sure enough: no light (direction 0)
    const Vec3 peak = envmap_direction(best_at.x, best_at.y, env.cols, env.rows);
    const double cos_cone = std::cos(deg2rad(cone_deg));
    Vec3 sum(0, 0, 0);
    for (int v = 0; v < env.rows; ++v) {
        const double omega = envmap_texel_solid_angle(v, env.cols, env.rows);
        for (int u = 0; u < env.cols; ++u) {
            const Vec3 d = envmap_direction(u, v, env.cols, env.rows);
            if (d.dot(peak) < cos_cone || !counts(v, u)) continue;
            const cv::Vec3f c = env.at<cv::Vec3f>(v, u);
            const cv::Vec3d L(c[0], c[1], c[2]);
            if (luminance(L) < threshold * best) continue;
            light.irradiance += L * omega;
            light.solid_angle_sr += omega;
            sum += d * (luminance(L) * omega);
        }
    }
    light.direction = normalized(sum);
    return light;
}

}  // namespace

DominantLight find_dominant_light(const cv::Mat& env, double cone_deg, double threshold) {
    check_env(env, "find_dominant_light");
    return dominant_light(env, nullptr, 0, cone_deg, threshold);
}

DominantLight find_dominant_light(const cv::Mat& env, const cv::Mat& confidence, double min_confidence, double cone_deg, double threshold) {
    check_env(env, "find_dominant_light");
    require(confidence.type() == CV_32F && confidence.size() == env.size(),
            "find_dominant_light: confidence must be CV_32F of the map's size");
    require(min_confidence >= 0 && min_confidence <= 1, "find_dominant_light: min_confidence must be in [0, 1]");
    return dominant_light(env, &confidence, min_confidence, cone_deg, threshold);
}

}  // namespace pt
