#include "unwrap/unwrap.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "core/rgb8.hpp"

#include <algorithm>
#include <array>
#include <vector>
#include <cmath>

namespace pt {

MirrorSolver::MirrorSolver(const Vec3& C, const Vec3& S, double r, double tol) : tol_(tol) {
    const Vec3 a = C - S;
    const double D = cv::norm(a);
    ah_ = a / D;
    k_ = r / D;
    cos_blind_ = -std::sqrt(std::max(0.0, 1 - k_ * k_));  // cos(pi - asin k): the rim's direction
}

double MirrorSolver::cos_gamma_limit(double min_cos) const {
    const double i = std::acos(std::clamp(min_cos, 0.0, 1.0));
    return std::cos(2 * i - std::asin(k_ * std::sin(i)));
}

bool MirrorSolver::solve(const Vec3& d, Vec3& n, double& cos_i) {
    const double cg = d.dot(ah_);  // gamma: the angle of d from the axis
    if (cg <= cos_blind_) {
        warm_ = false;
        return false;
    }
    Vec3 e = d - ah_ * cg;
    const double sg = cv::norm(e);
    if (sg < 1e-12) {  // straight back to the camera (the blind case is cg <= cos_blind_ above)
        n = ah_;
        cos_i = 1;
        return true;
    }
    e /= sg;
    // gamma / 2 as a rotation: the solution for a far camera, where asin(k sin i) -> 0.
    const double ch = std::sqrt(0.5 * (1 + cg)), sh = cg < 0 ? std::sqrt(0.5 * (1 - cg)) : sg / (2 * ch);
    if (!warm_) {
        // Cold start: i = gamma/2 + asin(k sin(gamma/2)) / 2, first order in k.
        const double sb = k_ * sh, cb = std::sqrt(1 - sb * sb);
        ceta_ = std::sqrt(0.5 * (1 + cb));
        seta_ = sb / (2 * ceta_);
    }
    double c = ch * ceta_ - sh * seta_, s = sh * ceta_ + ch * seta_;  // (cos i, sin i)
    for (int it = 0; it < 40; ++it) {
        ++iterations_;
        // A = 2 i - beta, beta = asin(k sin i); residual A - gamma, as its sine.
        const double sb = k_ * s, cb = std::sqrt(1 - sb * sb);
        const double c2 = c * c - s * s, s2 = 2 * s * c;
        const double cA = c2 * cb + s2 * sb, sA = s2 * cb - c2 * sb;
        const double res = sA * cg - cA * sg;
        const double slope = 2 - k_ * c / cb;  // gamma'(i), in [2 - k, 2]
        const double step = -res / slope;
        // Turn (c, s) by atan(step) (= step to third order; Newton's convergence is kept).
        const double m = 1 / std::sqrt(1 + step * step);
        const double c1 = (c - s * step) * m, s1 = (s + c * step) * m;
        c = c1, s = s1;
        if (s < 0) c = 1, s = 0;  // i stays in [0, pi/2]
        if (c < 0) c = 0, s = 1;
        // The error left after this step: Newton's (gamma'' / 2 gamma') step^2, plus the
        // third-order terms of the sine residual and the atan turn. Stop once well below tolerance.
        const double curv = k_ * s * (1 - k_ * k_) / (cb * cb * cb) / (2 * slope);
        if (4 * step * step * (curv + std::fabs(step)) < tol_) break;  // 4: margin on the estimate
    }
    ceta_ = c * ch + s * sh, seta_ = s * ch - c * sh;  // i - gamma/2 for the next solve
    warm_ = true;
    // The normal is at phi = gamma - i from the axis.
    const double cphi = cg * c + sg * s, sphi = sg * c - cg * s;
    n = ah_ * cphi + e * sphi;
    cos_i = c;
    return cos_i > 0;
}

bool mirror_normal(const Vec3& C, const Vec3& S, double r, const Vec3& d, Vec3& n, double& cos_i) {
    return MirrorSolver(C, S, r, 1e-13).solve(d, n, cos_i);
}

bool mirror_normal_reference(const Vec3& C, const Vec3& S, double r, const Vec3& d, Vec3& n, double& cos_i) {
    const Vec3 a = C - S;
    const double D = cv::norm(a);
    const Vec3 ah = a / D;
    // In-plane basis: ah, and e perpendicular to it toward d.
    Vec3 e = d - ah * d.dot(ah);
    const double en = cv::norm(e);
    const double gamma = std::atan2(en, d.dot(ah));  // angle of d from ah, in [0, pi]
    if (en < 1e-12) {
        if (gamma > kPi / 2) return false;  // straight behind the sphere: blind
        n = ah;                             // straight back to the camera
        cos_i = 1;
        return true;
    }
    e /= en;
    // n(phi) = cos(phi) ah + sin(phi) e. Toward the camera from that point: angle psi(phi)
    // = atan2(-r sin phi, D - r cos phi). Mirror law: phi - psi = gamma - phi.
    auto f = [&](double phi) { return 2 * phi - std::atan2(-r * std::sin(phi), D - r * std::cos(phi)) - gamma; };
    double lo = 0, hi = gamma / 2;  // f(lo) <= 0 <= f(hi)
    double phi = hi;
    for (int it = 0; it < 50; ++it) {
        const double fv = f(phi);
        if (std::fabs(fv) < 1e-13) break;
        if (fv > 0) hi = phi; else lo = phi;
        // d psi / d phi for the Newton step
        const double s = std::sin(phi), c = std::cos(phi);
        const double den = (D - r * c) * (D - r * c) + r * r * s * s;
        const double dpsi = (-r * c * (D - r * c) + r * s * r * s) / den;
        double next = phi - fv / (2 - dpsi);
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        if (std::fabs(next - phi) < 1e-15) break;
        phi = next;
    }
    n = ah * std::cos(phi) + e * std::sin(phi);
    cos_i = std::cos(gamma - phi);
    return cos_i > 0;
}

cv::Rect sphere_roi(const CameraModel& camera, const Rig& rig, const Pose& T, const cv::Size& size) {
    // Project points of the sphere's outline cone, plus a margin for the lens and bilinear taps.
    const Vec3 C = T.camera_center_m(), S = rig.sphere_center_m;
    const double r = rig.sphere_radius_m, D = cv::norm(C - S);
    const Vec3 a = (C - S) / D;
    Vec3 e1 = a.cross(std::fabs(a[2]) < 0.9 ? Vec3(0, 0, 1) : Vec3(1, 0, 0));
    e1 = normalized(e1);
    const Vec3 e2 = a.cross(e1);
    // The silhouette circle: points where the view ray grazes the sphere.
    const double h = r * r / D, rho = r * std::sqrt(std::max(0.0, 1 - (r / D) * (r / D)));
    std::vector<Vec3> pts;
    for (int k = 0; k < 32; ++k) {
        const double ang = 2 * kPi * k / 32;
        pts.push_back(T.to_camera(S + a * h + (e1 * std::cos(ang) + e2 * std::sin(ang)) * (rho * 1.1)));
    }
    pts.push_back(T.to_camera(S));
    for (const Vec3& p : pts)
        if (p[2] <= 0) return cv::Rect(0, 0, size.width, size.height);  // behind the camera: all
    std::vector<cv::Point2d> q(pts.size());
    camera.project(pts.data(), pts.size(), q.data());
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto& p : q) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) return cv::Rect(0, 0, size.width, size.height);
        x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    const cv::Rect box(cv::Point(static_cast<int>(std::floor(x0)) - 4, static_cast<int>(std::floor(y0)) - 4),
                       cv::Point(static_cast<int>(std::ceil(x1)) + 5, static_cast<int>(std::ceil(y1)) + 5));
    return box & cv::Rect(0, 0, size.width, size.height);
}

namespace {

// The unwrap's mirror-point tolerance: 1e-7 rad is ~1e-5 of a texel at 128 rows, ~1e-4 at 4096.
constexpr double kUnwrapToleranceRad = 1e-7;
// At most this many sub-rays a side per texel (a map far coarser than the ball's pixels).
constexpr int kMaxSubRays = 8;

void check_inputs(const cv::Mat& frame, const CameraModel& camera, const Rig& rig, const Pose& T, const UnwrapOptions& o) {
    require(frame.cols == camera.width() && frame.rows == camera.height(),
            "frame: " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) + " does not match the camera's imager " +
                std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
    require(o.env_height >= 2 && o.env_height <= 4096, "env_height: must be 2..4096");
    require(o.exposure_s > 0 && o.gain > 0, "exposure_s and gain: must be > 0");
    require(o.min_cos_incidence >= 0 && o.min_cos_incidence < 1, "min_cos_incidence: must be in [0, 1)");
    require(o.ray_spacing_px == 0 || (o.ray_spacing_px >= 0.125 && o.ray_spacing_px <= 1), "ray_spacing_px: must be 0 or in [0.125, 1]");
    rig.validate("rig");
    require(cv::norm(T.camera_center_m() - rig.sphere_center_m) > rig.sphere_radius_m * 1.001, "pose: the camera is inside the sphere");
}

// The exact unwrap of a linear image (the radiance the sphere sends to the camera) that
// holds the frame's pixels from `origin` on (the sphere's ROI, or all of the frame). Each
// texel is divided by the sphere's reflectance at its own incidence (rig.reflectance_at).
// `codes` (the 8-bit frame, may be null) gives code_min/code_max.
UnwrapResult sample_sphere(const cv::Mat& linear, cv::Point origin, const cv::Mat* codes, const CameraModel& camera,
                           const Rig& rig, const Pose& T, const UnwrapOptions& o) {
    const int H = o.env_height, W = 2 * H;
    const Vec3 C = T.camera_center_m();
    const Vec3 S = rig.sphere_center_m;
    const double r = rig.sphere_radius_m;
    const double dist = cv::norm(C - S);
    // One image pixel reflects into a solid angle (2 t / (f r))^2 (t: distance to the point).
    const double f = camera.focal_length_px();
    const double cos_full = std::min(1.0, o.min_cos_incidence + 0.15);
    // Pixels within about a pixel of the silhouette mix sphere and background (antialiasing
    // and the bilinear sample): none within 1.5 px of the silhouette, full from 2.5 px in.
    const double apparent_radius = std::asin(r / dist);

    UnwrapResult res;
    res.env = cv::Mat(H, W, CV_32FC3, cv::Scalar::all(0));
    res.confidence = cv::Mat(H, W, CV_32F, cv::Scalar(0));
    if (codes) {
        res.code_min = cv::Mat(H, W, CV_8UC3, cv::Scalar::all(0));
        res.code_max = cv::Mat(H, W, CV_8UC3, cv::Scalar::all(0));
        res.tap_max = cv::Mat(H, W, CV_32F, cv::Scalar(0));
    }
    // Directions: the azimuth's cos/sin once per column, the polar angle's once per row.
    std::vector<double> cos_az(W), sin_az(W);
    for (int u = 0; u < W; ++u) {
        const Vec3 d = envmap_direction(u, 0, W, H);
        const double s = std::hypot(d[0], d[1]);
        cos_az[u] = d[0] / s, sin_az[u] = d[1] / s;
    }
    const MirrorSolver prototype(C, S, r, kUnwrapToleranceRad);
    // Texels beyond this angle from the camera axis are too grazing (or blind): not solved.
    const double cos_gamma_min = prototype.cos_gamma_limit(o.min_cos_incidence) - 1e-9;
    const Vec3 axis = prototype.axis();
    // Sphere points seen more than 2.5 px inside the silhouette have edge weight 1: a dot
    // product decides, the exact angle is taken only near the rim.
    const double inner = apparent_radius - 2.5 / f;
    const double cos_inner = inner > 0 ? std::cos(inner) : 2.0;
    // Area weighting (ray_spacing_px > 0) alone casts several rays a texel and keeps per-texel
    // sums; without it each texel's one ray is stored as it is sampled.
    const bool area = o.ray_spacing_px > 0;
    parallel_for(H, o.threads, [&](int v0, int v1) {
        // One entry per ray: a texel's centre, or (area weighting) one of its n x n sub-rays where
        // it spans more than a pixel of the ball (the texel then averages every pixel it covers).
        std::vector<Vec3> pts;
        std::vector<cv::Point2d> q;
        std::vector<float> weight;       // grazing x edge of the ray (x the texel's density for its one ray)
        std::vector<cv::Vec3f> inv_rho;  // 1 / reflectance at each point's incidence
        std::vector<int> at;             // the texel of each ray
        pts.reserve(W), weight.reserve(W), inv_rho.reserve(W), at.reserve(W);
        // Area weighting, per texel: sum of weight x radiance, sum of weight, density, rays cast,
        // and (with codes) the sum of the sampled rays' smallest codes and their count.
        const int per_texel = area ? W : 0;
        std::vector<cv::Vec3f> sum(per_texel);
        std::vector<float> wsum(per_texel), density(per_texel), rays(per_texel);
        std::vector<cv::Vec3i> min_sum(codes ? per_texel : 0);
        std::vector<int> sampled(codes ? per_texel : 0);
        MirrorSolver solver = prototype;
        for (int v = v0; v < v1; ++v) {
            const double texel_omega = envmap_texel_solid_angle(v, W, H);
            pts.clear(), weight.clear(), inv_rho.clear(), at.clear();
            solver.reset();  // warm starts within a row only: the same result on any thread split
            const Vec3 dv = envmap_direction(0, v, W, H);
            const double cos_pol = dv[2], sin_pol = std::hypot(dv[0], dv[1]);
            // The texel's extent in the polar angle, and in azimuth at its widest edge.
            const double polar_rad = kPi / H;
            const double azimuth_rad = 2 * kPi / W * std::max(std::sin(kPi * v / H), std::sin(kPi * (v + 1) / H));
            // A ray of texel u toward the sphere normal ns (incidence cos ci): kept with its
            // grazing and edge weight times `scale`, or dropped (counted in rays[u] either way).
            // P: the sphere point, toward = P - C, t = |toward|.
            auto add_ray = [&](int u, double ci, const Vec3& P, const Vec3& toward, double t, double scale) {
                if (ci <= o.min_cos_incidence) return;
                const Vec3 Pc = T.to_camera(P);
                if (Pc[2] <= 0) return;
                const double grazing = std::clamp((ci - o.min_cos_incidence) / (cos_full - o.min_cos_incidence), 0.0, 1.0);
                double edge = 1;
                if (toward.dot(S - C) < cos_inner * t * dist) {
                    const double rim_px = f * (apparent_radius - angle_between(toward, S - C));
                    edge = std::clamp(rim_px - 1.5, 0.0, 1.0);
                }
                const float w = static_cast<float>(scale * grazing * edge);
                if (w <= 0) return;
                const Vec3 rho = rig.reflectance_at(ci);
                pts.push_back(Pc), weight.push_back(w), at.push_back(u);
                inv_rho.emplace_back(static_cast<float>(1 / rho[0]), static_cast<float>(1 / rho[1]), static_cast<float>(1 / rho[2]));
            };
            for (int u = 0; u < W; ++u) {
                if (area) rays[u] = 0;
                const Vec3 d(sin_pol * cos_az[u], sin_pol * sin_az[u], cos_pol);
                if (d.dot(axis) < cos_gamma_min) continue;
                Vec3 n;
                double cos_i = 0;
                if (!solver.solve(d, n, cos_i)) continue;
                const Vec3 P = S + n * r, toward = P - C;
                const double t = cv::norm(toward);
                const double pixel_omega = (2 * t / (f * r)) * (2 * t / (f * r));
                const double texel_density = std::min(1.0, texel_omega / pixel_omega);
                if (!area) {
                    add_ray(u, cos_i, P, toward, t, texel_density);
                    continue;
                }
                density[u] = static_cast<float>(texel_density);
                // Sub-rays along each side: as many as the texel spans pixels there, judged at its
                // centre (a texel near a pole is far longer in the polar angle than in azimuth).
                const double pixel_rad = std::sqrt(pixel_omega) * o.ray_spacing_px;
                const auto rays_along = [&](double extent_rad) {
                    return std::clamp(static_cast<int>(std::ceil(extent_rad / pixel_rad - 1e-6)), 1, kMaxSubRays);
                };
                const int sub_v = rays_along(polar_rad), sub_u = rays_along(azimuth_rad);
                if (sub_u * sub_v == 1) {
                    rays[u] = 1;
                    add_ray(u, cos_i, P, toward, t, texel_density);
                    continue;
                }
                rays[u] = static_cast<float>(sub_u * sub_v);
                for (int b = 0; b < sub_v; ++b)
                    for (int a = 0; a < sub_u; ++a) {
                        const Vec3 ds = envmap_direction(u + (a + 0.5) / sub_u - 0.5, v + (b + 0.5) / sub_v - 0.5, W, H);
                        Vec3 ns;
                        double ci = 0;
                        if (ds.dot(axis) < cos_gamma_min || !solver.solve(ds, ns, ci)) continue;
                        const Vec3 Ps = S + ns * r, toward_s = Ps - C;
                        add_ray(u, ci, Ps, toward_s, cv::norm(toward_s), 1.0);
                    }
            }
            const int count = static_cast<int>(pts.size());
            if (count == 0 || linear.cols < 2 || linear.rows < 2) continue;  // nothing to sample
            q.resize(count);
            camera.project(pts.data(), count, q.data());
            cv::Vec3b* lo_row = codes ? res.code_min.ptr<cv::Vec3b>(v) : nullptr;
            cv::Vec3b* hi_row = codes ? res.code_max.ptr<cv::Vec3b>(v) : nullptr;
            float* top_row = codes ? res.tap_max.ptr<float>(v) : nullptr;
            if (area) {
                std::fill(sum.begin(), sum.end(), cv::Vec3f(0, 0, 0));
                std::fill(wsum.begin(), wsum.end(), 0.0f);
                std::fill(min_sum.begin(), min_sum.end(), cv::Vec3i(0, 0, 0));
                std::fill(sampled.begin(), sampled.end(), 0);
            }
            cv::Vec3f* env_row = res.env.ptr<cv::Vec3f>(v);
            float* conf_row = res.confidence.ptr<float>(v);
            for (int j = 0; j < count; ++j) {
                const int u = at[j];
                const double x = q[j].x - origin.x, y = q[j].y - origin.y;
                if (!(x >= 0 && y >= 0 && x <= linear.cols - 1.0 && y <= linear.rows - 1.0)) continue;
                const int x0 = std::min(static_cast<int>(x), linear.cols - 2), y0 = std::min(static_cast<int>(y), linear.rows - 2);
                const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
                const cv::Vec3f* r0 = linear.ptr<cv::Vec3f>(y0);
                const cv::Vec3f* r1 = linear.ptr<cv::Vec3f>(y0 + 1);
                const cv::Vec3f L = ((r0[x0] * (1 - fx) + r0[x0 + 1] * fx) * (1 - fy) + (r1[x0] * (1 - fx) + r1[x0 + 1] * fx) * fy).mul(inv_rho[j]);
                const bool single = !area || rays[u] == 1;  // the texel's one ray: its sample as it is
                if (single) {
                    env_row[u] = L;
                    conf_row[u] = weight[j];
                } else {
                    sum[u] += L * weight[j];
                    wsum[u] += weight[j];
                }
                if (codes) {
                    // The codes the bilinear sample mixed: a clipped or black tap taints the texel.
                    const cv::Vec3b* c0 = codes->ptr<cv::Vec3b>(y0 + origin.y) + origin.x;
                    const cv::Vec3b* c1 = codes->ptr<cv::Vec3b>(y0 + origin.y + 1) + origin.x;
                    cv::Vec3b& lo = lo_row[u];
                    cv::Vec3b& hi = hi_row[u];
                    float top = 0;
                    cv::Vec3b lo4, hi4;
                    for (int c = 0; c < 3; ++c) {
                        const uint8_t a = c0[x0][c], b = c0[x0 + 1][c], e = c1[x0][c], g = c1[x0 + 1][c];
                        lo4[c] = std::min(std::min(a, b), std::min(e, g));
                        hi4[c] = std::max(std::max(a, b), std::max(e, g));
                        top = std::max({top, r0[x0][c], r0[x0 + 1][c], r1[x0][c], r1[x0 + 1][c]});
                    }
                    if (single) {
                        lo = lo4, hi = hi4, top_row[u] = top;
                    } else {
                        // Over the texel's area: any clipped tap clips it (code_max, tap_max); its
                        // darkness is its rays' mean smallest code, not the darkest pixel it covers
                        // (a dim texel over a few black pixels is measured, not near-black).
                        for (int c = 0; c < 3; ++c) hi[c] = std::max(hi[c], hi4[c]), min_sum[u][c] += lo4[c];
                        top_row[u] = std::max(top_row[u], top);
                        ++sampled[u];
                    }
                }
            }
            if (!area) continue;
            for (int u = 0; u < W; ++u) {
                if (rays[u] <= 1 || !(wsum[u] > 0)) continue;
                env_row[u] = sum[u] / wsum[u];
                conf_row[u] = density[u] * wsum[u] / rays[u];
                if (codes && sampled[u] > 0)
                    for (int c = 0; c < 3; ++c) lo_row[u][c] = static_cast<uint8_t>(min_sum[u][c] / sampled[u]);
            }
        }
    });
    return res;
}

}  // namespace

int env_height_for_sphere(double radius_px) {
    require(std::isfinite(radius_px) && radius_px > 0, "env_height_for_sphere: radius_px must be > 0");
    const double needed = kPi * radius_px / 2;  // pi / H <= 2 / r
    int h = 16;
    while (h < needed && h < 1024) h *= 2;
    return h;
}

UnwrapResult unwrap(const cv::Mat& frame_as_read, const CameraModel& camera, const Rig& rig, const Pose& T,
                    const UnwrapOptions& o) {
    // A grey JPEG or an RGBA PNG (unwrap --frame) is a frame too; RGB is not copied.
    const cv::Mat frame = to_rgb8(frame_as_read, "frame");
    check_inputs(frame, camera, rig, T, o);
    // Linearise before interpolating: small bright sources would be lost otherwise.
    // Only the sphere's bounding box of the frame is read, so only it is linearised.
    const cv::Rect roi = sphere_roi(camera, rig, T, frame.size());
    std::array<std::array<float, 256>, 3> lut;
    for (int c = 0; c < 3; ++c) {
        lut[c] = o.response.inverse_lut(c);
        const float k = static_cast<float>(1.0 / (o.exposure_s * o.gain));
        for (float& v : lut[c]) v *= k;
    }
    cv::Mat linear(roi.size(), CV_32FC3);
    for (int y = 0; y < roi.height; ++y) {
        const cv::Vec3b* s = frame.ptr<cv::Vec3b>(roi.y + y) + roi.x;
        cv::Vec3f* d = linear.ptr<cv::Vec3f>(y);
        for (int x = 0; x < roi.width; ++x)
            for (int c = 0; c < 3; ++c) d[x][c] = lut[c][s[x][c]];
    }
    UnwrapResult res = sample_sphere(linear, roi.tl(), o.want_codes ? &frame : nullptr, camera, rig, T, o);
    res.full_scale_radiance = 1.0 / (o.exposure_s * o.gain);
    return res;
}

UnwrapResult unwrap_linear16(const cv::Mat& linear16, const cv::Mat& codes_rgb8, const CameraModel& camera, const Rig& rig,
                             const Pose& T, const UnwrapOptions& o) {
    require(linear16.type() == CV_16UC3, "frame: must be 16-bit linear RGB");
    require(codes_rgb8.type() == CV_8UC3 && codes_rgb8.size() == linear16.size(), "codes: must be 8-bit RGB of the frame's size");
    check_inputs(linear16, camera, rig, T, o);
    const cv::Rect roi = sphere_roi(camera, rig, T, linear16.size());
    cv::Mat linear;
    linear16(roi).convertTo(linear, CV_32FC3, 1.0 / (65535.0 * o.exposure_s * o.gain));
    UnwrapResult res = sample_sphere(linear, roi.tl(), o.want_codes ? &codes_rgb8 : nullptr, camera, rig, T, o);
    res.full_scale_radiance = 1.0 / (o.exposure_s * o.gain);
    return res;
}

UnwrapResult unwrap_radiance(const cv::Mat& radiance, const CameraModel& camera, const Rig& rig, const Pose& T,
                             const UnwrapOptions& o) {
    require(radiance.type() == CV_32FC3, "radiance: must be float RGB");
    check_inputs(radiance, camera, rig, T, o);
    return sample_sphere(radiance, cv::Point(0, 0), nullptr, camera, rig, T, o);
}

}  // namespace pt
