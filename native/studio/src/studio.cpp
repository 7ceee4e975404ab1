#include "studio/studio.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "imageio/imageio.hpp"

#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cmath>

namespace pt {
namespace {

// Counter-based random numbers: the same (seed, pixel) gives the same noise on any thread.
uint64_t splitmix64(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

double uniform01(uint64_t& state) {
    state = splitmix64(state);
    return ((state >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double gaussian(uint64_t& state) {
    const double u1 = uniform01(state), u2 = uniform01(state);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

// Rotates an equirect map about +z by whole and fractional columns (energy preserving).
cv::Mat rotate_about_z(const cv::Mat& env, double degrees) {
    const double shift = degrees / 360.0 * env.cols;
    if (std::fabs(shift) < 1e-9) return env.clone();
    cv::Mat out(env.size(), env.type());
    const int whole = static_cast<int>(std::floor(shift));
    const float frac = static_cast<float>(shift - whole);
    for (int v = 0; v < env.rows; ++v) {
        const cv::Vec3f* src = env.ptr<cv::Vec3f>(v);
        cv::Vec3f* dst = out.ptr<cv::Vec3f>(v);
        for (int u = 0; u < env.cols; ++u) {
            // A direction at azimuth p in M came from azimuth p - rotation in the HDRI.
            const int a = ((u - whole) % env.cols + env.cols) % env.cols;
            const int b = (a - 1 + env.cols) % env.cols;
            dst[u] = src[a] * (1 - frac) + src[b] * frac;
        }
    }
    return out;
}

}  // namespace

Studio::Studio(const StudioOptions& options, const CameraModel& camera)
    : options_(options), camera_(camera), rays_(camera) {
    options_.rig.validate("studio rig");
    require(options_.supersampling >= 1 && options_.supersampling <= 4, "supersampling: must be 1..4");
    require(options_.env_scale > 0, "env_scale: must be > 0");
    require(options_.gain > 0, "gain: must be > 0");
    require(options_.noise_sigma >= 0 && options_.shot_noise >= 0, "noise: must be >= 0");
    require(options_.table_half_extent_m > 0, "table_half_extent_m: must be > 0");
    const Rig& rig = options_.rig;
    require(rig.sphere_center_m[2] >= rig.sphere_radius_m, "sphere.center_m: the sphere must not sink into the table (z >= radius)");
    cv::Mat hdri = load_image(options_.hdri_path);
    if (hdri.type() != CV_32FC3 || hdri.cols != 2 * hdri.rows)
        fail(Status::Format, options_.hdri_path + ": the HDRI must be an RGB equirect EXR of width 2 x height");
    env_m_ = rotate_about_z(hdri, options_.env_rotation_deg) * options_.env_scale;
    pyramid_ = std::make_unique<EnvPyramid>(env_m_);
    tag_ = make_tag_pattern(rig.marker_family, rig.marker_id);

    // The table (normal +z) sees the upper hemisphere; its irradiance is the same everywhere
    // but where the sphere hides part of the sky.
    cv::Vec3d e(0, 0, 0);
    for (int v = 0; v < env_m_.rows / 2; ++v) {
        const double omega = envmap_texel_solid_angle(v, env_m_.cols, env_m_.rows);
        const double cos_t = std::cos(kPi * (v + 0.5) / env_m_.rows);
        const cv::Vec3f* row = env_m_.ptr<cv::Vec3f>(v);
        for (int u = 0; u < env_m_.cols; ++u) e += cv::Vec3d(row[u][0], row[u][1], row[u][2]) * (omega * cos_t);
    }
    table_irradiance_rgb_ = e;
    table_irradiance_ = luminance(e);
}

cv::Vec3f Studio::environment(const Vec3& d, double footprint_rad) const { return pyramid_->sample(d, footprint_rad); }

Vec3 Studio::table_albedo(const Vec3& x) const {
    // The printed tag, cell by cell, else the table.
    const double cell = options_.rig.marker_size_m / tag_.black_cells;
    const double half = 0.5 * cell * tag_.cells.cols;
    if (std::fabs(x[0]) < half && std::fabs(x[1]) < half) {
        const int col = std::clamp(static_cast<int>((x[0] + half) / cell), 0, tag_.cells.cols - 1);
        const int row = std::clamp(static_cast<int>((half - x[1]) / cell), 0, tag_.cells.rows - 1);
        const double a = tag_.cells.at<uint8_t>(row, col) ? 0.85 : 0.03;
        return Vec3(a, a, a);
    }
    return options_.table_albedo;
}

cv::Vec3d Studio::table_irradiance_at(const Vec3& x) const {
    // Irradiance minus the cap of sky the sphere covers, at that cap's mean radiance.
    const Rig& rig = options_.rig;
    cv::Vec3d e = table_irradiance_rgb_;
    const Vec3 w = rig.sphere_center_m - x;
    const double dist = cv::norm(w);
    if (dist > rig.sphere_radius_m) {
        const Vec3 c = w / dist;
        const double cos_a = std::sqrt(1.0 - std::pow(rig.sphere_radius_m / dist, 2));
        const double omega = 2 * kPi * (1 - cos_a);
        const cv::Vec3f l = environment(c, std::sqrt(omega));
        e -= cv::Vec3d(l[0], l[1], l[2]) * (omega * std::max(0.0, c[2]));
    }
    for (int i = 0; i < 3; ++i) e[i] = std::max(0.0, e[i]);
    return e;
}

bool Studio::table_hit(const Vec3& o, const Vec3& d, Vec3* x) const {
    if (!(d[2] < 0) || o[2] <= 0) return false;
    *x = o + d * (-o[2] / d[2]);
    const double h = options_.table_half_extent_m;
    return std::fabs((*x)[0]) < h && std::fabs((*x)[1]) < h;
}

Vec3 Studio::table_radiance(const Vec3& x, const cv::Vec3d& e) const {
    const Vec3 a = table_albedo(x);
    return Vec3(a[0] * e[0], a[1] * e[1], a[2] * e[2]) / kPi;
}

cv::Mat Studio::render_radiance(const Pose& T) const {
    const int W = camera_.width(), H = camera_.height(), ss = options_.supersampling;
    const Rig& rig = options_.rig;
    const Vec3 C = T.camera_center_m();
    const Vec3 S = rig.sphere_center_m;
    const double r = rig.sphere_radius_m, r2 = r * r;
    // Angular size of one sub-pixel ray bundle.
    const double delta = 1.0 / (camera_.focal_length_px() * ss);
    const Mat3 Rt = T.R.t();
    const Vec3 oc = C - S;
    const double c_term = oc.dot(oc) - r2;
    cv::Mat out(H, W, CV_32FC3);
    parallel_for(H, options_.threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            cv::Vec3f* row = out.ptr<cv::Vec3f>(y);
            for (int x = 0; x < W; ++x) {
                cv::Vec3f acc(0, 0, 0);
                // The table's irradiance varies slowly: once per pixel, the albedo per ray.
                bool have_irradiance = false;
                cv::Vec3d table_e;
                for (int sy = 0; sy < ss; ++sy)
                    for (int sx = 0; sx < ss; ++sx) {
                        const double qx = x + (sx + 0.5) / ss - 0.5, qy = y + (sy + 0.5) / ss - 0.5;
                        const Vec3 dir = Rt * rays_.ray(qx, qy);
                        const double b = oc.dot(dir);
                        const double disc = b * b - c_term;
                        if (disc > 0 && -b - std::sqrt(disc) > 0) {
                            const double t = -b - std::sqrt(disc);
                            const Vec3 n = (C + dir * t - S) / r;
                            const Vec3 refl = dir - n * (2 * dir.dot(n));
                            // A pixel of width t*delta on the sphere spreads the reflected
                            // bundle over a solid angle (2 t delta / r)^2 at any incidence.
                            const double footprint = 2 * t * delta / r;
                            Vec3 X;
                            cv::Vec3f L;
                            if (options_.mirror_reflects_table && table_hit(C + dir * t, refl, &X)) {
                                // The reflected bundle is wide: irradiance per ray, not per pixel.
                                const Vec3 l = table_radiance(X, table_irradiance_at(X));
                                L = cv::Vec3f(static_cast<float>(l[0]), static_cast<float>(l[1]), static_cast<float>(l[2]));
                            } else {
                                L = environment(refl, footprint);
                            }
                            const Vec3 rho = rig.reflectance_at(-dir.dot(n));
                            for (int c = 0; c < 3; ++c) acc[c] += static_cast<float>(rho[c] * L[c]);
                            continue;
                        }
                        Vec3 X;
                        if (table_hit(C, dir, &X)) {
                            if (!have_irradiance) table_e = table_irradiance_at(X), have_irradiance = true;
                            const Vec3 l = table_radiance(X, table_e);
                            for (int c = 0; c < 3; ++c) acc[c] += static_cast<float>(l[c]);
                            continue;
                        }
                        acc += environment(dir, delta);
                    }
                row[x] = acc * (1.0f / (ss * ss));
            }
        }
    });
    return out;
}

cv::Mat Studio::film(const cv::Mat& radiance, double exposure_s, uint64_t seed) const {
    require(exposure_s > 0 && std::isfinite(exposure_s), "exposure_s: must be > 0");
    const double k = exposure_s * options_.gain;
    cv::Mat out(radiance.size(), CV_8UC3);
    parallel_for(radiance.rows, options_.threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            const cv::Vec3f* src = radiance.ptr<cv::Vec3f>(y);
            cv::Vec3b* dst = out.ptr<cv::Vec3b>(y);
            for (int x = 0; x < radiance.cols; ++x) {
                uint64_t state = splitmix64(seed ^ splitmix64(static_cast<uint64_t>(y) * radiance.cols + x));
                for (int c = 0; c < 3; ++c) {
                    double v = src[x][c] * k;
                    const double sigma = std::sqrt(options_.noise_sigma * options_.noise_sigma + options_.shot_noise * std::max(0.0, v));
                    if (sigma > 0) v += sigma * gaussian(state);
                    const double code = options_.response.to_code(v, c);
                    dst[x][c] = static_cast<uint8_t>(std::lround(code * 255.0));
                }
            }
        }
    });
    return out;
}

cv::Mat Studio::render(const Pose& T_cm, double exposure_s, uint64_t seed) const {
    return film(render_radiance(T_cm), exposure_s, seed);
}

cv::Mat Studio::truth_environment(int height) const {
    require(height >= 1 && height <= env_m_.rows, "height: must be 1.." + std::to_string(env_m_.rows) + " (the HDRI's)");
    return envmap_resample(env_m_, height);
}

DominantLight Studio::dominant_light() const { return find_dominant_light(env_m_); }

double Studio::suggested_exposure() const {
    return 0.5 / (0.85 * table_irradiance_ / kPi * options_.gain);
}

}  // namespace pt
