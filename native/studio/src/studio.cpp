#include "studio/studio.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "imageio/imageio.hpp"

#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

namespace pt {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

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

// The camera and the person behind it, as ellipsoids. Offsets in metres: the camera body in
// its own frame (flat, 15 x 8 cm, just behind the lens); the head 35 cm behind the camera along
// its axis, the torso 30 cm below the head and 5 cm further back (world vertical).
struct BodyPart {
    Vec3 centre_m;    // marker frame
    Mat3 to_local;    // marker -> the ellipsoid's axes
    Vec3 semi_axes_m;
    double albedo;
};

std::array<BodyPart, 3> camera_body_parts(const Pose& T) {
    const Vec3 C = T.camera_center_m();
    const Vec3 forward = T.R.t() * Vec3(0, 0, 1);
    const Vec3 head = C - 0.35 * forward;
    Vec3 back(forward[0], forward[1], 0);
    const double nb = cv::norm(back);
    back = nb > 1e-9 ? back * (-1.0 / nb) : Vec3(0, 0, 0);
    const Vec3 torso = head + Vec3(0, 0, -0.30) + 0.05 * back;
    return {{{C + T.R.t() * Vec3(0, 0, -0.006), T.R, Vec3(0.075, 0.04, 0.005), 0.03},
             {head, Mat3::eye(), Vec3(0.10, 0.10, 0.11), 0.06},
             {torso, Mat3::eye(), Vec3(0.20, 0.20, 0.28), 0.06}}};
}

// Nearest t > 0 where o + t d meets the ellipsoid, +inf if it does not; the outward normal.
double ellipsoid_hit(const BodyPart& e, const Vec3& o, const Vec3& d, Vec3* normal) {
    const Vec3 ol = e.to_local * (o - e.centre_m), dl = e.to_local * d;
    const Vec3 q(ol[0] / e.semi_axes_m[0], ol[1] / e.semi_axes_m[1], ol[2] / e.semi_axes_m[2]);
    const Vec3 s(dl[0] / e.semi_axes_m[0], dl[1] / e.semi_axes_m[1], dl[2] / e.semi_axes_m[2]);
    const double a = s.dot(s), b = q.dot(s), c = q.dot(q) - 1;
    const double disc = b * b - a * c;
    if (disc <= 0) return kInf;
    double t = (-b - std::sqrt(disc)) / a;
    if (t <= 1e-9) t = (-b + std::sqrt(disc)) / a;
    if (t <= 1e-9) return kInf;
    const Vec3 p = q + s * t;
    const Vec3 nl(p[0] / e.semi_axes_m[0], p[1] / e.semi_axes_m[1], p[2] / e.semi_axes_m[2]);
    *normal = e.to_local.t() * nl;
    *normal = *normal / cv::norm(*normal);
    return t;
}

cv::Vec3f to_vec3f(const Vec3& v) { return cv::Vec3f(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])); }

}  // namespace

const char* support_name(Support s) {
    switch (s) {
        case Support::None: return "none";
        case Support::Post: return "post";
        case Support::Ring: return "ring";
    }
    return "unknown";
}

StudioOptions& StudioOptions::ideal() {
    mirror_reflects_table = false;
    support = Support::None;
    camera_body = false;
    vignetting = 0;
    chromatic_aberration = 0;
    lens_blur_px = 0;
    white_balance_drift = 0;
    motion_blur = false;
    return *this;
}

double StudioOptions::support_radius() const {
    if (support == Support::None) return 0;
    if (support_radius_m > 0) return support_radius_m;
    return support == Support::Post ? 0.004 : 0.8 * rig.sphere_radius_m;
}

Studio::Studio(const StudioOptions& options, const CameraModel& camera)
    : options_(options), camera_(camera), rays_(camera) {
    options_.rig.validate("studio rig");
    require(options_.supersampling >= 1 && options_.supersampling <= 4, "supersampling: must be 1..4");
    require(options_.env_scale > 0, "env_scale: must be > 0");
    require(options_.gain > 0, "gain: must be > 0");
    require(options_.noise_sigma >= 0 && options_.shot_noise >= 0, "noise: must be >= 0");
    require(options_.table_half_extent_m > 0, "table_half_extent_m: must be > 0");
    require(options_.support == Support::None || options_.support == Support::Post || options_.support == Support::Ring,
            "support: must be none, post or ring");
    require(options_.support_radius_m >= 0 && options_.support_radius_m < options_.rig.sphere_radius_m,
            "support_radius_m: must be >= 0 (0: the default) and below the sphere's radius");
    for (int c = 0; c < 3; ++c) require(options_.support_albedo[c] >= 0 && options_.support_albedo[c] <= 1, "support_albedo: must be in [0, 1]");
    require(options_.vignetting >= 0 && options_.vignetting <= 1, "vignetting: must be in [0, 1]");
    require(std::fabs(options_.chromatic_aberration) <= 0.02, "chromatic_aberration: must be in [-0.02, 0.02]");
    require(options_.lens_blur_px >= 0 && options_.lens_blur_px <= 5, "lens_blur_px: must be in [0, 5] pixels");
    require(options_.white_balance_drift >= 0 && options_.white_balance_drift <= 0.5, "white_balance_drift: must be in [0, 0.5]");
    require(options_.white_balance_period_frames > 0, "white_balance_period_frames: must be > 0");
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

    // The support: from the table up to where it meets the sphere (none if the ball rests on
    // the table).
    // Each ball on its own support, of the same kind (a ring's default radius is its ball's).
    balls_.push_back({rig, 0, 0});
    if (rig.second_sphere) {
        const Rig second = rig.second_sphere_rig();
        require(second.sphere_center_m[2] >= second.sphere_radius_m,
                "second_sphere.center_m: the sphere must not sink into the table (z >= radius)");
        require(options_.support_radius_m < second.sphere_radius_m,
                "support_radius_m: must be below the second sphere's radius");
        balls_.push_back({second, 0, 0});
    }
    bool any_support = false;
    for (Ball& ball : balls_) {
        StudioOptions own = options_;
        own.rig = ball.rig;
        const double a = own.support_radius();
        const Rig& br = ball.rig;
        if (a > 0) {
            const double top = br.sphere_center_m[2] - std::sqrt(br.sphere_radius_m * br.sphere_radius_m - a * a);
            if (top > 0) ball.support_radius = a, ball.support_top_z = top, any_support = true;
        }
    }
    for (const PointLight& light : options_.point_lights) {
        require(light.radius_m > 0 && light.radius_m < 1, "point_lights: radius_m must be in (0, 1) metres");
        for (int c = 0; c < 3; ++c) {
            require(std::isfinite(light.position_m[c]), "point_lights: position_m must be finite");
            require(light.radiance[c] >= 0 && std::isfinite(light.radiance[c]), "point_lights: radiance must be >= 0");
        }
        require(light.position_m[2] > light.radius_m, "point_lights: a light must be above the table (z > radius)");
        for (const Ball& ball : balls_)
            require(cv::norm(light.position_m - ball.rig.sphere_center_m) > light.radius_m + ball.rig.sphere_radius_m,
                    "point_lights: a light must not overlap a ball");
    }
    if (any_support || options_.camera_body) env_sh_ = sh9_project(env_m_);
    if (options_.vignetting > 0) {
        vignetting_.create(camera_.height(), camera_.width(), CV_32F);
        for (int y = 0; y < camera_.height(); ++y)
            for (int x = 0; x < camera_.width(); ++x) vignetting_.at<float>(y, x) = static_cast<float>(vignetting_at(x, y));
    }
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
    // Irradiance minus the cap of sky each sphere covers, at that cap's mean radiance.
    cv::Vec3d e = table_irradiance_rgb_;
    for (const Ball& ball : balls_) {
        const Rig& rig = ball.rig;
        const Vec3 w = rig.sphere_center_m - x;
        const double dist = cv::norm(w);
        if (dist > rig.sphere_radius_m) {
            const Vec3 c = w / dist;
            const double cos_a = std::sqrt(1.0 - std::pow(rig.sphere_radius_m / dist, 2));
            const double omega = 2 * kPi * (1 - cos_a);
            const cv::Vec3f l = environment(c, std::sqrt(omega));
            e -= cv::Vec3d(l[0], l[1], l[2]) * (omega * std::max(0.0, c[2]));
        }
    }
    for (int i = 0; i < 3; ++i) e[i] = std::max(0.0, e[i]);
    // A point light: L pi r^2 cos / d^2 (a sphere seen from afar), unless a ball hides its centre.
    for (const PointLight& light : options_.point_lights) {
        const Vec3 w = light.position_m - x;
        const double d2 = w.dot(w), dist = std::sqrt(d2);
        const Vec3 dir = w / dist;
        if (dir[2] <= 0) continue;
        int which = -1;
        if (ball_hit(x, dir, -1, &which) < dist) continue;
        const double k = kPi * light.radius_m * light.radius_m / d2 * dir[2];
        for (int i = 0; i < 3; ++i) e[i] += light.radiance[i] * k;
    }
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

double Studio::support_hit(const Vec3& o, const Vec3& d, Vec3* normal) const {
    double best = kInf;
    for (const Ball& ball : balls_) {
        const double radius = ball.support_radius;
        if (radius <= 0) continue;
        const Vec3& S = ball.rig.sphere_center_m;
        const double ox = o[0] - S[0], oy = o[1] - S[1];
        const double a = d[0] * d[0] + d[1] * d[1];
        if (a < 1e-18) continue;
        const double b = ox * d[0] + oy * d[1], c = ox * ox + oy * oy - radius * radius;
        const double disc = b * b - a * c;
        if (disc <= 0 || c <= 0) continue;  // missed, or starting inside the cylinder
        const double t = (-b - std::sqrt(disc)) / a;
        if (t <= 1e-9 || t >= best) continue;
        const double z = o[2] + t * d[2];
        if (z < 0 || z > ball.support_top_z) continue;
        best = t;
        *normal = Vec3(ox + t * d[0], oy + t * d[1], 0) / radius;
    }
    return best;
}

// Nearest t > 1e-9 where o + t d (unit d) meets the sphere (S, r), +inf if it does not.
static double sphere_hit(const Vec3& o, const Vec3& d, const Vec3& S, double r) {
    const Vec3 oc = o - S;
    const double b = oc.dot(d), c = oc.dot(oc) - r * r;
    const double disc = b * b - c;
    if (disc <= 0) return kInf;
    const double q = std::sqrt(disc);
    const double t = -b - q > 1e-9 ? -b - q : -b + q;
    return t > 1e-9 ? t : kInf;
}

double Studio::point_light_hit(const Vec3& o, const Vec3& d, Vec3* radiance) const {
    double best = kInf;
    for (const PointLight& light : options_.point_lights)
        if (const double t = sphere_hit(o, d, light.position_m, light.radius_m); t < best) best = t, *radiance = light.radiance;
    return best;
}

double Studio::ball_hit(const Vec3& o, const Vec3& d, int skip, int* which) const {
    double best = kInf;
    for (int i = 0; i < static_cast<int>(balls_.size()); ++i) {
        if (i == skip) continue;
        const Rig& rig = balls_[i].rig;
        if (const double t = sphere_hit(o, d, rig.sphere_center_m, rig.sphere_radius_m); t < best) best = t, *which = i;
    }
    return best;
}

Vec3 Studio::lambert_radiance(const Vec3& albedo, const Vec3& n) const {
    const cv::Vec3d e = sh9_irradiance(env_sh_, n);
    return Vec3(albedo[0] * std::max(0.0, e[0]), albedo[1] * std::max(0.0, e[1]), albedo[2] * std::max(0.0, e[2])) / kPi;
}

cv::Vec3f Studio::reflected_radiance(const Vec3& p, const Vec3& d, double footprint, const Pose& T, int from,
                                     int bounces) const {
    // The nearest of the support, the camera body, a point light, the other ball and the
    // table, else the HDRI.
    double best = kInf;
    Vec3 n, best_n;
    double best_albedo = -1;
    if (const double t = support_hit(p, d, &n); t < best) best = t, best_n = n, best_albedo = -1;
    bool body = false;
    if (options_.camera_body)
        for (const BodyPart& part : camera_body_parts(T))
            if (const double t = ellipsoid_hit(part, p, d, &n); t < best) best = t, best_n = n, best_albedo = part.albedo, body = true;
    if (!options_.point_lights.empty() || balls_.size() > 1) {
        Vec3 emitted;
        const double t_light = point_light_hit(p, d, &emitted);
        int other = -1;
        const double t_ball = ball_hit(p, d, from, &other);
        Vec3 X_table;
        const double t_table = options_.mirror_reflects_table && table_hit(p, d, &X_table) ? -p[2] / d[2] : kInf;
        if (t_light < best && t_light < t_ball && t_light < t_table) return to_vec3f(emitted);
        if (t_ball < best && t_ball < t_table) {
            if (bounces <= 0) return cv::Vec3f(0, 0, 0);
            // The other ball's mirror, its footprint grown by its curvature.
            const Rig& rig = balls_[other].rig;
            const Vec3 q = p + d * t_ball, nb = (q - rig.sphere_center_m) / rig.sphere_radius_m;
            const Vec3 refl = d - nb * (2 * d.dot(nb));
            const cv::Vec3f L = reflected_radiance(q, refl, footprint + 2 * t_ball * footprint / rig.sphere_radius_m, T,
                                                   other, bounces - 1);
            const Vec3 rho = rig.reflectance_at(-d.dot(nb));
            return cv::Vec3f(static_cast<float>(rho[0] * L[0]), static_cast<float>(rho[1] * L[1]), static_cast<float>(rho[2] * L[2]));
        }
    }
    Vec3 X;
    if (options_.mirror_reflects_table && table_hit(p, d, &X) && -p[2] / d[2] < best)
        // The reflected bundle is wide: irradiance per ray, not per pixel.
        return to_vec3f(table_radiance(X, table_irradiance_at(X)));
    if (best < kInf)
        return to_vec3f(body ? lambert_radiance(Vec3(best_albedo, best_albedo, best_albedo), best_n)
                             : lambert_radiance(options_.support_albedo, best_n));
    return environment(d, footprint);
}

cv::Mat Studio::render_radiance(const Pose& T) const { return render_radiance(std::vector<Pose>{T}); }

double Studio::blur_extent_px(const Pose& a, const Pose& mid, const Pose& b) const {
    // Scene points seen at 9 pixels from the middle pose: where the ray meets the table, else
    // a direction (the distant background, which only the camera's turn moves).
    std::vector<Vec3> points, directions;
    const double w = camera_.width() - 1, h = camera_.height() - 1;
    const Vec3 C = mid.camera_center_m();
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const Vec3 d = mid.R.t() * rays_.ray(0.5 * i * w, 0.5 * j * h);
            Vec3 X;
            if (table_hit(C, d, &X))
                points.push_back(X);
            else
                directions.push_back(d);
        }
    // A point's image path a -> mid -> b, if it is in front of each camera and its image from
    // the middle pose is within `margin` px of the frame.
    const auto path_px = [this](const Vec3& pa, const Vec3& pm, const Vec3& pb, double margin) {
        if (pa[2] <= 0 || pm[2] <= 0 || pb[2] <= 0) return 0.0;
        const cv::Point2d qa = camera_.project(pa), qm = camera_.project(pm), qb = camera_.project(pb);
        if (qm.x < -margin || qm.y < -margin || qm.x > camera_.width() + margin || qm.y > camera_.height() + margin) return 0.0;
        return cv::norm(qm - qa) + cv::norm(qb - qm);
    };
    double most = 0;
    for (const Vec3& X : points) most = std::max(most, path_px(a.to_camera(X), mid.to_camera(X), b.to_camera(X), 0.5));
    for (const Vec3& d : directions) most = std::max(most, path_px(a.R * d, mid.R * d, b.R * d, 0.5));
    // A ball's centre, while any of the ball can be in the frame (its image radius as margin).
    for (const Ball& ball : balls_) {
        const Vec3 X = ball.rig.sphere_center_m, pm = mid.to_camera(X);
        const double margin = pm[2] > 0 ? camera_.focal_length_px() * ball.rig.sphere_radius_m / pm[2] : 0.0;
        most = std::max(most, path_px(a.to_camera(X), pm, b.to_camera(X), margin));
    }
    return most;
}

std::vector<Pose> Studio::exposure_poses(const std::function<Pose(double)>& pose_at) const {
    const Pose mid = pose_at(0);
    // One ray per pixel cannot average a motion (it would film a dithered copy): still, as before.
    if (!options_.motion_blur || options_.supersampling < 2) return {mid};
    const double extent = blur_extent_px(pose_at(-0.5), mid, pose_at(0.5));
    // Neighbours at most 0.25 px apart, so that a ray's pose is at most 0.125 px from where
    // its time would put the camera; odd, so that the middle pose is the frame's time.
    int n = std::min(kMaxExposurePoses, static_cast<int>(std::ceil(4 * extent)));
    if (n % 2 == 0) ++n;
    if (n <= 1) return {mid};
    std::vector<Pose> poses;
    for (int j = 0; j < n; ++j) poses.push_back(pose_at((j + 0.5) / n - 0.5));
    return poses;
}

cv::Mat Studio::render_radiance(const std::vector<Pose>& poses) const {
    require(!poses.empty(), "render_radiance: no pose");
    const int W = camera_.width(), H = camera_.height(), ss = options_.supersampling;
    const Rig& rig = options_.rig;
    const Vec3 S = rig.sphere_center_m;
    const double r = rig.sphere_radius_m, r2 = r * r;
    // Angular size of one sub-pixel ray bundle.
    const double delta = 1.0 / (camera_.focal_length_px() * ss);
    // Per pose: the camera centre, its rotation to M, and the sphere's quadratic terms.
    struct View {
        Pose T;
        Vec3 C, oc;
        Mat3 Rt;
        double c_term;
    };
    std::vector<View> views;
    for (const Pose& T : poses) {
        const Vec3 C = T.camera_center_m(), oc = C - S;
        views.push_back({T, C, oc, T.R.t(), oc.dot(oc) - r2});
    }
    // Motion blur: ray k of a pixel's n rays looks at time frac(v + k / n) of the exposure, one
    // in each of n strata, v the pixel's offset; the pose is the one whose interval holds that
    // time. v is the R2 low-discrepancy sequence over the pixel grid (M. Roberts, 2018) shifted
    // per frame (seeded by the first pose): neighbouring pixels' times interleave, so the
    // sampling's noise is of high spatial frequency and a few pixels average it out.
    const int rays = ss * ss;
    uint64_t pose_seed = 0;
    for (int i = 0; i < 3; ++i) {
        uint64_t bits = 0;
        std::memcpy(&bits, &poses.front().t[i], sizeof bits);
        pose_seed = splitmix64(pose_seed ^ bits);
    }
    const double frame_offset = uniform01(pose_seed);
    constexpr double kR2x = 0.7548776662466927, kR2y = 0.5698402909980532;  // 1 / g, 1 / g^2, g^3 = g + 1
    cv::Mat out(H, W, CV_32FC3);
    parallel_for(H, options_.threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            cv::Vec3f* row = out.ptr<cv::Vec3f>(y);
            for (int x = 0; x < W; ++x) {
                cv::Vec3f acc(0, 0, 0);
                const double v = frame_offset + kR2x * x + kR2y * y;
                const double pixel_time = v - std::floor(v);
                // The table's irradiance varies slowly: once per pixel, the albedo per ray.
                bool have_irradiance = false;
                cv::Vec3d table_e;
                for (int sy = 0; sy < ss; ++sy)
                    for (int sx = 0; sx < ss; ++sx) {
                        const double t = pixel_time + static_cast<double>(sy * ss + sx) / rays;
                        const double time = t - std::floor(t);
                        const View& view = views[std::min(views.size() - 1, static_cast<size_t>(time * views.size()))];
                        const Vec3& C = view.C;
                        const double qx = x + (sx + 0.5) / ss - 0.5, qy = y + (sy + 0.5) / ss - 0.5;
                        const Vec3 dir = view.Rt * rays_.ray(qx, qy);
                        const double b = view.oc.dot(dir);
                        const double disc = b * b - view.c_term;
                        Vec3 support_n;
                        double t_support = support_hit(C, dir, &support_n);
                        // The second ball, a point light: nearer than the support they hide it.
                        int second = -1;
                        const double t_second = balls_.size() > 1 ? ball_hit(C, dir, 0, &second) : kInf;
                        Vec3 emitted;
                        const double t_light = options_.point_lights.empty() ? kInf : point_light_hit(C, dir, &emitted);
                        const double t_first = disc > 0 && -b - std::sqrt(disc) > 0 ? -b - std::sqrt(disc) : kInf;
                        if (t_light < t_support && t_light < t_first && t_light < t_second) {
                            acc += to_vec3f(emitted);
                            continue;
                        }
                        if (t_second < t_support && t_second < t_first) {
                            const Rig& rig2 = balls_[second].rig;
                            const double r2nd = rig2.sphere_radius_m;
                            const Vec3 n = (C + dir * t_second - rig2.sphere_center_m) / r2nd;
                            const Vec3 refl = dir - n * (2 * dir.dot(n));
                            const cv::Vec3f L = reflected_radiance(C + dir * t_second, refl, 2 * t_second * delta / r2nd, view.T, second);
                            const Vec3 rho = rig2.reflectance_at(-dir.dot(n));
                            for (int c = 0; c < 3; ++c) acc[c] += static_cast<float>(rho[c] * L[c]);
                            continue;
                        }
                        if (t_first < kInf && t_first < t_support) {
                            const double t = -b - std::sqrt(disc);
                            const Vec3 n = (C + dir * t - S) / r;
                            const Vec3 refl = dir - n * (2 * dir.dot(n));
                            // A pixel of width t*delta on the sphere spreads the reflected
                            // bundle over a solid angle (2 t delta / r)^2 at any incidence.
                            const double footprint = 2 * t * delta / r;
                            const cv::Vec3f L = reflected_radiance(C + dir * t, refl, footprint, view.T);
                            const Vec3 rho = rig.reflectance_at(-dir.dot(n));
                            for (int c = 0; c < 3; ++c) acc[c] += static_cast<float>(rho[c] * L[c]);
                            continue;
                        }
                        if (t_support < kInf) {
                            acc += to_vec3f(lambert_radiance(options_.support_albedo, support_n));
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

double Studio::vignetting_at(double x, double y) const {
    const Vec3 ray = rays_.ray(x, y);
    const double cos_a = std::clamp(ray[2] / cv::norm(ray), 0.0, 1.0);
    return 1.0 - options_.vignetting * (1.0 - std::pow(cos_a, 4));
}

cv::Mat Studio::apply_lens(const cv::Mat& radiance) const {
    require(radiance.type() == CV_32FC3 && radiance.cols == camera_.width() && radiance.rows == camera_.height(),
            "apply_lens: the radiance must be the camera's size, float RGB");
    const double k = options_.chromatic_aberration;
    if (k == 0 && vignetting_.empty() && options_.lens_blur_px == 0) return radiance;
    cv::Mat out = radiance.clone();
    // The PSF first, in linear light: it blurs the scene before the lens's colour shifts.
    if (options_.lens_blur_px > 0)
        cv::GaussianBlur(radiance, out, cv::Size(), options_.lens_blur_px, options_.lens_blur_px, cv::BORDER_REPLICATE);
    if (k != 0) {
        // The red image magnified by 1 + k, the blue by 1 - k, about the principal point:
        // output pixel p takes the channel at c + (p - c) / scale.
        const double cx = camera_.intrinsics()[2], cy = camera_.intrinsics()[3];
        cv::Mat channels[3];
        cv::split(out, channels);
        for (int c : {0, 2}) {
            const double scale = c == 0 ? 1 + k : 1 - k;
            cv::Mat mx(radiance.size(), CV_32F), my(radiance.size(), CV_32F);
            for (int y = 0; y < radiance.rows; ++y)
                for (int x = 0; x < radiance.cols; ++x) {
                    mx.at<float>(y, x) = static_cast<float>(cx + (x - cx) / scale);
                    my.at<float>(y, x) = static_cast<float>(cy + (y - cy) / scale);
                }
            const cv::Mat source = channels[c].clone();
            cv::remap(source, channels[c], mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
        }
        cv::merge(channels, 3, out);
    }
    if (!vignetting_.empty())
        for (int y = 0; y < out.rows; ++y) {
            cv::Vec3f* row = out.ptr<cv::Vec3f>(y);
            const float* v = vignetting_.ptr<float>(y);
            for (int x = 0; x < out.cols; ++x) row[x] *= v[x];
        }
    return out;
}

cv::Mat Studio::film(const cv::Mat& radiance, double exposure_s, uint64_t seed, const Vec3& white_balance) const {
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
                    // White balance: gains on the sensor's values, before the response.
                    v *= white_balance[c];
                    const double code = options_.response.to_code(v, c);
                    dst[x][c] = static_cast<uint8_t>(std::lround(code * 255.0));
                }
            }
        }
    });
    return out;
}

cv::Mat Studio::render(const Pose& T_cm, double exposure_s, uint64_t seed) const {
    return film(apply_lens(render_radiance(T_cm)), exposure_s, seed);
}

cv::Mat Studio::render_frame(const FrameSpec& f) const {
    // Without motion blur only the pose at the frame's time counts.
    const std::vector<Pose> poses = options_.motion_blur || f.poses.size() <= 1
                                        ? f.poses
                                        : std::vector<Pose>{f.poses[f.poses.size() / 2]};
    return film(apply_lens(render_radiance(poses)), f.exposure_s, f.seed, f.white_balance);
}

Vec3 Studio::white_balance_gains(int64_t frame_index, uint64_t seed) const {
    const double a = options_.white_balance_drift;
    if (a == 0) return Vec3(1, 1, 1);
    uint64_t state = splitmix64(seed ^ 0x5742A11Bull);
    const double phase_r = 2 * kPi * uniform01(state), phase_b = 2 * kPi * uniform01(state);
    const double w = 2 * kPi * static_cast<double>(frame_index) / options_.white_balance_period_frames;
    return Vec3(1 + a * std::sin(w + phase_r), 1, 1 + a * std::sin(w + phase_b));
}

cv::Mat Studio::truth_environment(int height) const { return truth_environment_from(height, 0); }

cv::Mat Studio::truth_environment_second_sphere(int height) const {
    require(balls_.size() > 1, "truth_environment_second_sphere: the rig has no second_sphere");
    return truth_environment_from(height, 1);
}

cv::Mat Studio::truth_environment_from(int height, int ball) const {
    require(height >= 1 && height <= env_m_.rows, "height: must be 1.." + std::to_string(env_m_.rows) + " (the HDRI's)");
    cv::Mat out = envmap_resample(env_m_, height);
    const Rig& rig = balls_[ball].rig;
    const Vec3& S = rig.sphere_center_m;
    const double support_radius = balls_[ball].support_radius;
    // The point lights as the centre sees them: n x n directions per texel near each.
    const int W = out.cols, n = 4;
    for (const PointLight& light : options_.point_lights) {
        const Vec3 w = light.position_m - S;
        const double dist = cv::norm(w);
        const double reach = std::asin(std::min(1.0, light.radius_m / dist)) + 2 * kPi / height;
        for (int v = 0; v < height; ++v)
            for (int u = 0; u < W; ++u) {
                if (envmap_direction(u, v, W, height).dot(w / dist) < std::cos(reach)) continue;
                Vec3 acc(0, 0, 0);
                int hits = 0;
                for (int i = 0; i < n; ++i)
                    for (int j = 0; j < n; ++j) {
                        const Vec3 d = envmap_direction(u + (j + 0.5) / n - 0.5, v + (i + 0.5) / n - 0.5, W, height);
                        if (sphere_hit(S, d, light.position_m, light.radius_m) < kInf) acc += light.radiance, ++hits;
                    }
                cv::Vec3f& texel = out.at<cv::Vec3f>(v, u);
                for (int c = 0; c < 3; ++c) texel[c] = static_cast<float>((acc[c] + (n * n - hits) * texel[c]) / (n * n));
            }
    }
    if (!options_.mirror_reflects_table && support_radius <= 0) return out;
    // What the sphere's centre sees below the horizon: the support in a cone around the nadir
    // (the sphere's contact circle), else the table within its extent. n x n directions per
    // texel; the texels none of them meet keep the HDRI.
    const double support_cos = support_radius > 0 ? std::sqrt(1 - std::pow(support_radius / rig.sphere_radius_m, 2)) : 2.0;
    parallel_for(height - height / 2, options_.threads, [&](int r0, int r1) {
        for (int v = height / 2 + r0; v < height / 2 + r1; ++v) {
            cv::Vec3f* row = out.ptr<cv::Vec3f>(v);
            for (int u = 0; u < W; ++u) {
                Vec3 acc(0, 0, 0);
                int hits = 0;
                for (int i = 0; i < n; ++i)
                    for (int j = 0; j < n; ++j) {
                        const Vec3 d = envmap_direction(u + (j + 0.5) / n - 0.5, v + (i + 0.5) / n - 0.5, W, height);
                        Vec3 X;
                        if (-d[2] >= support_cos) {
                            // The support's side facing this azimuth.
                            const double h = std::hypot(d[0], d[1]);
                            acc += lambert_radiance(options_.support_albedo, h > 1e-9 ? Vec3(d[0] / h, d[1] / h, 0) : Vec3(1, 0, 0));
                            ++hits;
                        } else if (options_.mirror_reflects_table && table_hit(S, d, &X)) {
                            acc += table_radiance(X, table_irradiance_at(X));
                            ++hits;
                        }
                    }
                if (hits == 0) continue;
                const cv::Vec3f hdri = row[u];
                for (int c = 0; c < 3; ++c) row[u][c] = static_cast<float>((acc[c] + (n * n - hits) * hdri[c]) / (n * n));
            }
        }
    });
    return out;
}

DominantLight Studio::dominant_light() const { return find_dominant_light(env_m_); }

double Studio::suggested_exposure() const {
    return 0.5 / (0.85 * table_irradiance_ / kPi * options_.gain);
}

}  // namespace pt
