#include "sphere/sphere.hpp"
#include "core/edge_search.hpp"
#include "core/error.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <array>
#include <cmath>

namespace pt {
namespace {

// An orthonormal pair perpendicular to u, continuous in u near `hint` (so sample i of the
// tangent circle stays the same point as the centre moves a little).
void perpendicular_basis(const Vec3& u, const Vec3& hint, Vec3& e1, Vec3& e2) {
    e1 = hint - u * hint.dot(u);
    if (cv::norm(e1) < 1e-6) e1 = std::fabs(u[0]) < 0.9 ? Vec3(1, 0, 0).cross(u) : Vec3(0, 1, 0).cross(u);
    e1 = normalized(e1);
    e2 = u.cross(e1);
}

// Tangent circle of the cone from the origin, projected. Returns false if the camera is
// inside the sphere or a tangent point is not in front of the camera.
bool project_outline(const CameraModel& camera, const Vec3& S, double r, const Vec3& hint, int n,
                     std::vector<cv::Point2d>& out) {
    const double d2 = S.dot(S);
    if (!(d2 > r * r * (1 + 1e-9))) return false;
    const double d = std::sqrt(d2);
    const Vec3 u = S / d;
    const double tangent = std::sqrt(d2 - r * r);
    const Vec3 c0 = u * (tangent * tangent / d);
    const double rho = r * tangent / d;
    Vec3 e1, e2;
    perpendicular_basis(u, hint, e1, e2);
    std::vector<Vec3> P(n);
    for (int i = 0; i < n; ++i) {
        const double a = 2 * kPi * i / n;
        P[i] = c0 + (e1 * std::cos(a) + e2 * std::sin(a)) * rho;
        if (!(P[i][2] > 1e-6)) return false;
    }
    out.resize(n);
    camera.project(P.data(), P.size(), out.data());
    for (const auto& q : out)
        if (!std::isfinite(q.x) || !std::isfinite(q.y)) return false;
    return true;
}

// Outward unit normals of a closed polyline (from the neighbours of each point).
std::vector<cv::Point2d> outward_normals(const std::vector<cv::Point2d>& p) {
    const int n = static_cast<int>(p.size());
    cv::Point2d mid(0, 0);
    for (const auto& q : p) mid += q;
    mid *= 1.0 / n;
    std::vector<cv::Point2d> normals(n);
    for (int i = 0; i < n; ++i) {
        const cv::Point2d t = p[(i + 1) % n] - p[(i + n - 1) % n];
        cv::Point2d nn(t.y, -t.x);
        const double len = std::hypot(nn.x, nn.y);
        nn = len > 0 ? nn * (1.0 / len) : cv::Point2d(0, 0);
        if (nn.dot(p[i] - mid) < 0) nn = -nn;
        normals[i] = nn;
    }
    return normals;
}

double median_of(std::vector<double> v) {
    if (v.empty()) return 0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

struct ConeFit {
    Vec3 axis = Vec3(0, 0, 1);  // unit, camera frame
    double half_angle = 0;      // radians
    std::vector<double> residual_px;
    std::vector<uint8_t> inlier;
    int inliers = 0;
    double rms_px = 0, scale_px = 0;
    bool ok = false;
};

// The tangent cone (axis and half-angle; the half-angle kept unless fit_alpha) through the
// rays of the rim points, by Gauss-Newton on f x (angle(ray, axis) - half_angle) with robust
// weights: Huber first (convex), then Tukey (outliers get weight 0), scale from the MAD
// floored at 0.1 px (noise-free frames have MAD ~ 0).
ConeFit fit_rim_cone(const std::vector<Vec3>& rays, double focal_px, const Vec3& axis0, double alpha0, bool fit_alpha,
                     int iterations) {
    ConeFit out;
    out.axis = normalized(axis0);
    out.half_angle = alpha0;
    const size_t m = rays.size();
    if (m < 4) return out;
    std::vector<double> res(m), psi(m), w(m);
    auto evaluate = [&] {
        for (size_t k = 0; k < m; ++k) {
            psi[k] = std::acos(std::clamp(rays[k].dot(out.axis), -1.0, 1.0));
            res[k] = focal_px * (psi[k] - out.half_angle);
        }
    };
    evaluate();
    double sigma = 1;
    for (int it = 0; it < iterations + 3; ++it) {
        std::vector<double> a(m);
        for (size_t k = 0; k < m; ++k) a[k] = std::fabs(res[k]);
        sigma = std::max(0.1, 1.4826 * median_of(a));
        for (size_t k = 0; k < m; ++k) {
            const double u = res[k] / sigma;
            if (it < 3) {
                w[k] = std::fabs(u) <= 1.345 ? 1.0 : 1.345 / std::fabs(u);
            } else {
                const double v = u / 4.685;
                w[k] = std::fabs(v) < 1 ? (1 - v * v) * (1 - v * v) : 0.0;
            }
        }
        Vec3 e1, e2;
        perpendicular_basis(out.axis, Vec3(1, 0, 0), e1, e2);
        cv::Matx33d A = cv::Matx33d::zeros();
        cv::Vec3d g(0, 0, 0);
        for (size_t k = 0; k < m; ++k) {
            const double s = std::max(1e-9, std::sin(psi[k]));
            const cv::Vec3d J(-focal_px * rays[k].dot(e1) / s, -focal_px * rays[k].dot(e2) / s, fit_alpha ? -focal_px : 0.0);
            A += w[k] * (J * J.t());
            g += w[k] * res[k] * J;
        }
        if (!fit_alpha) A(2, 2) = 1;
        cv::Vec3d step;
        if (!cv::solve(A, -g, step, cv::DECOMP_CHOLESKY)) return out;
        out.axis = normalized(out.axis + e1 * step[0] + e2 * step[1]);
        out.half_angle = std::clamp(out.half_angle + step[2], 1e-4, kPi / 2 - 1e-4);
        evaluate();
        if (cv::norm(step) < 1e-10 && it >= 4) break;
    }
    double ss = 0;
    out.inlier.assign(m, 0);
    for (size_t k = 0; k < m; ++k)
        if (std::fabs(res[k]) < 3 * sigma) ss += res[k] * res[k], ++out.inliers, out.inlier[k] = 1;
    out.residual_px = res;
    out.scale_px = sigma;
    out.rms_px = out.inliers ? std::sqrt(ss / out.inliers) : 0;
    out.ok = std::isfinite(out.axis[0]) && std::isfinite(out.half_angle);
    return out;
}

// An edge worth taking: a relative step of at least min_contrast, above the noise.
bool is_edge(const EdgeCandidate& e, double min_contrast, double noise_strength) {
    return e.contrast >= min_contrast && e.strength > noise_strength;
}

// The spread of the edge at offset s along the unit ray n from p: the width of its gradient
// peak at half its height (px; the colour gradient over 2 px, as find_edge_candidates). A sharp
// step reads ~2 px; a blurred view's edges, its rim's included, spread wider (at most 24 px).
double gradient_peak_width(const LinearImage& img, const cv::Point2d& p, const cv::Point2d& n, double s) {
    auto gradient = [&](double t) {
        double a[3], b[3];
        if (!profile_sample(img, p, n, t - 1, a) || !profile_sample(img, p, n, t + 1, b)) return -1.0;
        return std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) + (b[2] - a[2]) * (b[2] - a[2]));
    };
    const double peak = gradient(s);
    if (!(peak > 0)) return 0;
    double width = 0;
    for (double side : {-1.0, 1.0}) {
        double t = 0.25;
        for (; t < 12; t += 0.25) {
            const double g = gradient(s + side * t);
            if (g < 0 || g < 0.5 * peak) break;
        }
        width += t;
    }
    return width;
}

// The silhouette's own step along the unit normal n at p, near a gradient edge at offset e.
// At its rim a mirror ball reflects, at grazing incidence, what lies right behind it: just
// inside the silhouette the image is rho x the background just outside (rho: the reflectance
// R0, per channel; a Fresnel ball's rises back to 1 at the silhouette itself, so its half-way
// crossing lies fresnel_rim_shift().half inside, added by the caller). Further in the compressed mirrored world brings steps
// of its own (where the ball stands over the table, the mirrored table's far edge 0.6-2 px
// inside), which pull a gradient maximum inward when they merge with the faint rim step. So
// the silhouette is taken where the profile, coming in from outside, has made half of the
// step background -> rho x background (its projection on that step's colour vector): the
// outer edge only. False (keep e) when that step is too faint to read (rho near 1: a glossy
// dielectric's grazing reflectance), or the profile does not make it inside the window.
bool outer_step(const LinearImage& img, const cv::Point2d& p, const cv::Point2d& n, double e, const Vec3& rho, double& out) {
    Vec3 bg(0, 0, 0);
    int count = 0;
    for (double s = e + 2.5; s <= e + 3.51; s += 0.5, ++count) {
        double v[3];
        if (!profile_sample(img, p, n, s, v)) return false;
        bg += Vec3(v[0], v[1], v[2]);
    }
    bg *= 1.0 / count;
    const Vec3 step((rho[0] - 1) * bg[0], (rho[1] - 1) * bg[1], (rho[2] - 1) * bg[2]);
    const double step2 = step.dot(step);
    if (!(step2 > 0.05 * 0.05 * bg.dot(bg)) || !(step2 > 1e-12)) return false;
    double prev_s = e + 2.5, prev_t = 0;
    for (double s = e + 2.25; s >= e - 2.0; s -= 0.25) {
        double v[3];
        if (!profile_sample(img, p, n, s, v)) return false;
        const double t = (Vec3(v[0], v[1], v[2]) - bg).dot(step) / step2;
        if (t >= 0.5) {
            out = prev_s + (s - prev_s) * (0.5 - prev_t) / (t - prev_t);
            return true;
        }
        prev_s = s, prev_t = t;
    }
    return false;
}

// The global step: the circle (in the predicted outline's shape) that most rays support and
// fewest contradict. A ray supports a circle with an edge on it (+-1.5 px) and contradicts it
// with an edge outside_from_px .. outside_to_px px outside it: the silhouette is the outermost boundary, so
// just outside it lies the world itself, smooth on a table, while a circle inside the ball
// (the mirrored horizon, where the ball mirrors the table down to its rim) or through it (the
// ball's shadow below, crossing its mirrored interior) has the ball's own edges outside it.
// Without the contradictions the dense mirrored interior outvoted a faint rim (RimOptions::
// outside_px, off by default).
struct CircleHypothesis {
    cv::Point2d center;
    double scale = 1;  // of the predicted outline about its centre
    int support = 0;
};

CircleHypothesis search_circle(const cv::Point2d& c0, double rho0, const std::vector<cv::Point2d>& dirs,
                               const std::vector<double>& rho_pred, const std::vector<std::vector<cv::Point2d>>& points,
                               double band_px, double radius_band_px,
                               double outside_from_px, double outside_to_px) {
    const int n = static_cast<int>(dirs.size());
    // The predicted outline's radius against angle about its centre, 360 bins, to normalise a
    // candidate's distance by the shape (an off-axis ball is an ellipse, 10% at 25 deg).
    std::vector<double> shape(360, rho0);
    for (int b = 0; b < 360; ++b) {
        const double a = 2 * kPi * (b + 0.5) / 360;
        int best = 0;
        double best_dot = -2;
        for (int i = 0; i < n; ++i) {
            const double d = dirs[i].x * std::cos(a) + dirs[i].y * std::sin(a);
            if (d > best_dot) best_dot = d, best = i;
        }
        shape[b] = rho_pred[best];
    }
    const int nb = 2 * static_cast<int>(std::ceil(radius_band_px)) + 1;  // 1 px bins of the radius
    const double rb0 = rho0 - std::ceil(radius_band_px);
    const int steps = static_cast<int>(std::ceil(band_px));
    std::vector<uint64_t> bits((nb + 63) / 64), outside((nb + 63) / 64);
    std::vector<int> counts(nb);
    // At most a quarter of the radius: a small ball's own mirrored detail is that close.
    const int outside_bins = static_cast<int>(std::floor(std::min(outside_to_px, 0.25 * rho0)));
    const int outside_first = static_cast<int>(std::ceil(outside_from_px));
    CircleHypothesis best;
    struct Cell { int dx, dy, bin, support; };
    std::vector<Cell> cells;
    for (int dy = -steps; dy <= steps; ++dy)
        for (int dx = -steps; dx <= steps; ++dx) {
            if (dx * dx + dy * dy > steps * steps) continue;
            const cv::Point2d c = c0 + cv::Point2d(dx, dy);
            std::fill(counts.begin(), counts.end(), 0);
            for (int i = 0; i < n; ++i) {
                std::fill(bits.begin(), bits.end(), 0);
                std::fill(outside.begin(), outside.end(), 0);
                bool any = false, any_outside = false;
                for (size_t j = 0; j < points[i].size(); ++j) {
                    const cv::Point2d d = points[i][j] - c;
                    double a = std::atan2(d.y, d.x);
                    if (a < 0) a += 2 * kPi;
                    const double rho = std::hypot(d.x, d.y) * rho0 / shape[std::min(359, static_cast<int>(a * 360 / (2 * kPi)))];
                    const int b = static_cast<int>(std::lround(rho - rb0));
                    // One vote per ray for each bin within +-1 px (1.5 px of tolerance).
                    for (int k = std::max(0, b - 1); k <= std::min(nb - 1, b + 1); ++k) bits[k >> 6] |= uint64_t(1) << (k & 63), any = true;
                    // A circle this edge lies outside_from .. outside_to px outside: the ray contradicts it.
                    for (int k = std::max(0, b - outside_bins); k <= std::min(nb - 1, b - outside_first); ++k)
                            outside[k >> 6] |= uint64_t(1) << (k & 63), any_outside = true;
                }
                if (!any && !any_outside) continue;
                for (int k = 0; k < nb; ++k) {
                    if (bits[k >> 6] >> (k & 63) & 1) ++counts[k];
                    if (outside[k >> 6] >> (k & 63) & 1) --counts[k];
                }
            }
            for (int k = 0; k < nb; ++k)
                if (counts[k] > 0) cells.push_back({dx, dy, k, counts[k]});
        }
    for (const Cell& cl : cells)
        if (cl.support > best.support) best = {c0 + cv::Point2d(cl.dx, cl.dy), (rb0 + cl.bin) / rho0, cl.support};
    if (best.support == 0) return best;
    // The silhouette is the outermost boundary: a circle around the best one that nearly as
    // many rays support is the rim, the best one inside it mirrored detail.
    const double rho_best = best.scale * rho0;
    CircleHypothesis outer = best;
    for (const Cell& cl : cells) {
        if (cl.support < 0.75 * best.support) continue;
        const cv::Point2d c = c0 + cv::Point2d(cl.dx, cl.dy);
        const double rho = rb0 + cl.bin;
        if (rho >= rho_best + cv::norm(c - best.center) + 2.5 && rho > outer.scale * rho0)
            outer = {c, rho / rho0, cl.support};
    }
    return outer;
}

constexpr int kRimArcs = 12;

std::vector<int> arc_of_all(const std::vector<RimEdge>& edges, int samples) {
    std::vector<int> arc(edges.size());
    for (size_t k = 0; k < edges.size(); ++k) arc[k] = edges[k].index * kRimArcs / samples;
    return arc;
}

// Consensus over the 12 arcs of one view's rim (RimOptions::arc_consensus). A sphere's
// silhouette is its outermost boundary, so where an arc shows no rim step its first edge is
// something inside (the mirrored horizon where the ball mirrors the table down to its rim,
// the shadow's end below it, a ring's contact): such arcs lie inside the true outline, never
// outside it. Every outline through three arcs spread around the ball (no half of the outline
// without one, the size within radius_band_px of the current fit's) is scored by its points
// within tol (max(0.75 px, 2 x the fit's robust scale)) less twice those more than 2 tol
// outside it; the best one's arcs are kept and fitted again, except those whose mean residual
// lies more than tol inside it, which are dropped (active = 0).
// Returns the number of arcs dropped.
int consensus_over_arcs(const std::vector<Vec3>& rays, const std::vector<int>& arc, double focal, double alpha0,
                        const RimOptions& options, ConeFit& fit, std::vector<uint8_t>& active, RimMeasurement& out) {
    std::array<std::vector<int>, kRimArcs> members;
    for (size_t k = 0; k < rays.size(); ++k) members[arc[k]].push_back(static_cast<int>(k));
    const double radius_band = options.radius_band_px >= 0 ? options.radius_band_px : 2 + options.band_px / 4;
    // Agreement within the rim's own spread (a blurred or compressed view's edges scatter
    // more), never tighter than 0.75 px.
    const double tol = std::max(0.75, 2 * fit.scale_px);
    auto residual = [&](const ConeFit& f, size_t k) {
        return focal * (std::acos(std::clamp(rays[k].dot(f.axis), -1.0, 1.0)) - f.half_angle);
    };
    auto score = [&](const ConeFit& f) {
        int s = 0;
        for (size_t k = 0; k < rays.size(); ++k) {
            const double r = residual(f, k);
            s += std::fabs(r) < tol ? 1 : r > 2 * tol ? -2 : 0;
        }
        return s;
    };
    int best_score = score(fit);
    ConeFit best = fit;
    std::vector<std::pair<ConeFit, int>> tried{{fit, best_score}};
    std::vector<Vec3> subset;
    for (int a = 0; a < kRimArcs; ++a)
        for (int b = a + 1; b < kRimArcs; ++b)
            for (int c = b + 1; c < kRimArcs; ++c) {
                if (members[a].size() < 2 || members[b].size() < 2 || members[c].size() < 2) continue;
                // Spread: no gap between consecutive chosen arcs of more than half the outline.
                if (std::max({b - a, c - b, a + kRimArcs - c}) > kRimArcs / 2) continue;
                subset.clear();
                for (int m : {a, b, c})
                    for (int k : members[m]) subset.push_back(rays[k]);
                const ConeFit f = fit_rim_cone(subset, focal, fit.axis, fit.half_angle, options.fit_depth, 4);
                if (!f.ok || focal * std::fabs(std::tan(f.half_angle) - std::tan(alpha0)) > radius_band) continue;
                const int sc = score(f);
                tried.push_back({f, sc});
                if (sc > best_score) best_score = sc, best = f;
            }
    // The rival: the best outline more than 1.5 px off the kept one somewhere on the rim.
    out.rival_score = out.rival_mean_px = out.rival_max_px = 0;
    for (const auto& t : tried) {
        double mean = 0, most = 0;
        for (size_t k = 0; k < rays.size(); ++k) {
            const double d = residual(best, k) - residual(t.first, k);  // > 0: the rival outside
            mean += d / rays.size();
            if (std::fabs(d) > std::fabs(most)) most = d;
        }
        const double ratio = best_score > 0 ? static_cast<double>(t.second) / best_score : 0;
        if (std::fabs(most) > 1.5 && ratio > out.rival_score) out.rival_score = ratio, out.rival_mean_px = mean, out.rival_max_px = most;
    }
    std::vector<Vec3> kept;
    std::vector<uint8_t> keep(rays.size(), 0);
    int dropped = 0;
    for (int m = 0; m < kRimArcs; ++m) {
        if (members[m].empty()) continue;
        double sum = 0;
        for (int k : members[m]) sum += residual(best, k);
        if (sum / members[m].size() < -tol) {
            ++dropped;
            continue;
        }
        for (int k : members[m]) keep[k] = 1, kept.push_back(rays[k]);
    }
    if (kept.size() < 8) return 0;
    const ConeFit f = fit_rim_cone(kept, focal, best.axis, best.half_angle, options.fit_depth, options.iterations);
    if (!f.ok) return 0;
    fit = f;
    active = keep;
    return dropped;
}

}  // namespace

SphereOutline sphere_outline(const CameraModel& camera, const Vec3& center_c, double radius_m, int samples) {
    require(samples >= 8 && samples <= 4096, "sphere outline: samples must be 8..4096");
    require(radius_m > 0, "sphere.radius_m: must be > 0");
    SphereOutline out;
    out.center_c = center_c;
    if (!project_outline(camera, center_c, radius_m, Vec3(1, 0, 0), samples, out.outline_px)) {
        out.outline_px.clear();
        return out;
    }
    out.valid = true;
    out.center_px = camera.project(center_c);
    // Shoelace: area and centroid of the polygon.
    double area2 = 0, cx = 0, cy = 0;
    const auto& p = out.outline_px;
    for (size_t i = 0; i < p.size(); ++i) {
        const cv::Point2d& a = p[i];
        const cv::Point2d& b = p[(i + 1) % p.size()];
        const double cross = a.x * b.y - b.x * a.y;
        area2 += cross;
        cx += (a.x + b.x) * cross;
        cy += (a.y + b.y) * cross;
    }
    out.radius_px = std::sqrt(std::fabs(area2) * 0.5 / kPi);
    out.outline_center_px = std::fabs(area2) > 0 ? cv::Point2d(cx / (3 * area2), cy / (3 * area2)) : out.center_px;
    double x0 = p[0].x, x1 = p[0].x, y0 = p[0].y, y1 = p[0].y;
    for (const auto& q : p) x0 = std::min(x0, q.x), x1 = std::max(x1, q.x), y0 = std::min(y0, q.y), y1 = std::max(y1, q.y);
    out.bounds_px = cv::Rect2d(x0, y0, x1 - x0, y1 - y0);
    out.inside_frame = x0 >= 0 && y0 >= 0 && x1 <= camera.width() - 1 && y1 <= camera.height() - 1;
    return out;
}

// The fitted axis' covariance from the inliers' scatter, rms^2 (J^T J)^-1 (the half-angle
// marginalised out when it was fitted), and the inliers' mean signed residual.
static void rim_uncertainty(const std::vector<Vec3>& rays, const std::vector<uint8_t>& inlier, const Vec3& axis, double alpha,
                     double focal, bool fit_alpha, RimMeasurement& out) {
    Vec3 e1, e2;
    perpendicular_basis(axis, Vec3(1, 0, 0), e1, e2);
    cv::Matx33d A = cv::Matx33d::zeros();
    double sum = 0;
    int count = 0;
    for (size_t k = 0; k < rays.size(); ++k) {
        if (!inlier[k]) continue;
        const double psi = std::acos(std::clamp(rays[k].dot(axis), -1.0, 1.0)), s = std::max(1e-9, std::sin(psi));
        const cv::Vec3d J(-focal * rays[k].dot(e1) / s, -focal * rays[k].dot(e2) / s, fit_alpha ? -focal : 0.0);
        A += J * J.t();
        sum += focal * (psi - alpha);
        ++count;
    }
    if (count < 4) return;
    out.mean_residual_px = sum / count;
    if (!fit_alpha) A(2, 2) = 1;
    cv::Matx33d inv;
    if (cv::invert(A, inv, cv::DECOMP_SVD) == 0) return;
    const double var = std::max(out.rms_px * out.rms_px, 0.01);  // a noise-free rim still has ~0.1 px of sampling error
    const cv::Matx22d c(inv(0, 0) * var, inv(0, 1) * var, inv(1, 0) * var, inv(1, 1) * var);
    const cv::Matx<double, 3, 2> E(e1[0], e2[0], e1[1], e2[1], e1[2], e2[2]);
    out.axis_covariance = E * c * E.t();
}

FresnelRimShift fresnel_rim_shift(double radius_px, double fresnel) {
    FresnelRimShift out;
    if (!(fresnel > 0) || !(radius_px > 2)) return out;
    // t(u) on a fine grid; the kernel (box x tent) on the same grid, support +-1.5 px.
    const double h = 0.01;
    auto share = [&](double u) {
        if (u <= 0) return 0.0;
        const double a = 1 - std::min(u / radius_px, 1.0), m = 1 - std::sqrt(1 - a * a);
        return 1 - fresnel * (m * m) * (m * m) * m;
    };
    const int kh = 150;
    std::vector<double> kernel(2 * kh + 1);
    double ksum = 0;
    for (int j = -kh; j <= kh; ++j) {
        double k = 0;  // the tent integrated over the pixel's box
        for (double z = -0.5 + h / 2; z < 0.5; z += h) k += std::max(0.0, 1 - std::fabs(j * h - z));
        kernel[j + kh] = k;
        ksum += k;
    }
    // The blurred profile P(u) for u in [-4, 8] px; t(u) tabulated once on the grid the
    // convolution reads (grid index m = i - j), not once per kernel tap.
    const int u0 = -400, u1 = 800;
    std::vector<double> shares(u1 - u0 + 2 * kh + 1);
    for (int m = u0 - kh; m <= u1 + kh; ++m) shares[m - (u0 - kh)] = share((m + 0.5) * h);
    std::vector<double> blurred(u1 - u0 + 1);
    for (int i = u0; i <= u1; ++i) {
        double v = 0;
        for (int j = -kh; j <= kh; ++j) v += kernel[j + kh] * shares[i - j - (u0 - kh)];
        blurred[i - u0] = v / ksum;
    }
    auto at = [&](double u) {  // linear interpolation, u in [-4, 8]
        const double x = std::clamp(u / h - u0, 0.0, static_cast<double>(u1 - u0) - 1e-9);
        const int i = static_cast<int>(x);
        return blurred[i] + (blurred[i + 1] - blurred[i]) * (x - i);
    };
    for (int i = u0; i < u1; ++i)
        if (blurred[i + 1 - u0] >= 0.5) {
            const double a = blurred[i - u0], b = blurred[i + 1 - u0];
            out.half = (i + (b > a ? (0.5 - a) / (b - a) : 0)) * h;
            break;
        }
    // The gradient over 2 px sampled at u = phase + k, its largest sample refined by a parabola.
    const int phases = 50;
    double sum = 0;
    for (int q = 0; q < phases; ++q) {
        const double phase = (q + 0.5) / phases;
        double best = -1, where = 0, g[3];
        for (int k = -2; k <= 5; ++k) {
            for (int d = -1; d <= 1; ++d) g[d + 1] = at(phase + k + d + 1) - at(phase + k + d - 1);
            if (g[1] > best && g[1] >= g[0] && g[1] > g[2]) best = g[1], where = phase + k + parabola_offset(g[0], g[1], g[2]);
        }
        sum += where;
    }
    out.peak = sum / phases;
    return out;
}

void set_rim_model(RimOptions& options, const Rig& rig, bool outer_edge_model) {
    options.rim_fresnel = rig.sphere_fresnel;
    if (outer_edge_model) options.rim_reflectance = rig.sphere_reflectance;
}

void RimOptions::validate() const {
    require(samples >= 16 && samples <= 4096, "rim.samples: must be 16..4096");
    require(band_px >= 1 && band_px <= 400, "rim.band_px: must be in [1, 400]");
    require(min_contrast > 0 && min_contrast < 1, "rim.min_contrast: must be in (0, 1)");
    require(outside_px >= 0 && outside_px <= 50, "rim.outside_px: must be in [0, 50]");
    require(outside_beyond_spread >= 0 && outside_beyond_spread <= 10, "rim.outside_beyond_spread: must be in [0, 10]");
    require(fine_px >= 0.5 && fine_px <= 50, "rim.fine_px: must be in [0.5, 50]");
    require(min_inlier_fraction >= 0 && min_inlier_fraction <= 1, "rim.min_inlier_fraction: must be in [0, 1]");
    require(max_rms_px > 0, "rim.max_rms_px: must be > 0");
    require(iterations >= 1 && iterations <= 100, "rim.iterations: must be 1..100");
    require(rim_fresnel >= 0 && rim_fresnel <= 1, "rim.rim_fresnel: must be in [0, 1]");
}

RimMeasurement measure_rim(const CameraModel& camera, const LinearImage& img, const Vec3& predicted, double r,
                           const RimOptions& options) {
    options.validate();
    RimMeasurement out;
    out.center_c = predicted;
    const int n = options.samples;
    char why[300];
    const SphereOutline o = sphere_outline(camera, predicted, r, n);
    const cv::Rect2d image(0, 0, camera.width(), camera.height());
    if (!o.valid || (o.bounds_px & image).area() <= 0) {
        out.fit = SphereFit::OutOfView;
        out.why = "the predicted outline is behind the camera or off the image";
        return out;
    }
    // 1. Edges along rays from the predicted centre, within the band around the outline.
    const cv::Point2d c0 = o.outline_center_px;
    const double rho0 = o.radius_px, band = options.band_px;
    std::vector<cv::Point2d> dirs(n);
    std::vector<double> rho_pred(n);
    std::vector<std::vector<EdgeCandidate>> found(n);
    std::vector<double> gradients;
    for (int i = 0; i < n; ++i) {
        const cv::Point2d d = o.outline_px[i] - c0;
        rho_pred[i] = std::max(1e-6, std::hypot(d.x, d.y));
        dirs[i] = d * (1.0 / rho_pred[i]);
        find_edge_candidates(img, c0, dirs[i], std::max(0.25 * rho_pred[i], rho_pred[i] - band), rho_pred[i] + band, found[i],
                             &gradients);
    }
    // Noise: most of a wide band is smooth, so its lower gradients are the noise's.
    double noise = 0;
    if (!gradients.empty()) {
        std::nth_element(gradients.begin(), gradients.begin() + gradients.size() / 4, gradients.end());
        noise = 4 * gradients[gradients.size() / 4];
    }
    std::vector<std::vector<cv::Point2d>> points(n);
    int with_edges = 0;
    for (int i = 0; i < n; ++i) {
        for (const EdgeCandidate& e : found[i])
            if (is_edge(e, options.min_contrast, noise)) points[i].push_back(c0 + dirs[i] * e.offset);
        with_edges += !points[i].empty();
    }
    const int need = std::max(8, static_cast<int>(std::ceil(options.min_inlier_fraction * n)));
    out.edge_fraction = static_cast<double>(with_edges) / n;
    if (with_edges < need) {
        std::snprintf(why, sizeof why, "no rim edge within %.0f px of the predicted outline in %d of %d directions (rim hidden, or "
                      "against a background as bright as the ball's edge)", band, n - with_edges, n);
        out.fit = SphereFit::TooFewEdges;
        out.why = why;
        return out;
    }
    // 2. The circle most directions support (the outermost of nearly equal ones).
    const double radius_band = options.radius_band_px >= 0 ? options.radius_band_px : 2 + band / 4;
    // The contradiction window starts beyond the view's own edge spread (outside_beyond_spread):
    // a blurred rim's outer spread and ghost copies lie that far outside it.
    double outside_from = 2, outside_to = options.outside_px;
    if (options.outside_px >= 2 && options.outside_beyond_spread > 0) {
        std::vector<double> widths;
        for (int i = 0; i < n; ++i)
            for (const cv::Point2d& q : points[i]) widths.push_back(gradient_peak_width(img, c0, dirs[i], (q - c0).dot(dirs[i])));
        out.edge_spread_px = median_of(widths);
        outside_from = std::max(2.0, options.outside_beyond_spread * out.edge_spread_px);
        outside_to = outside_from + options.outside_px - 2;
    }
    const CircleHypothesis h = search_circle(c0, rho0, dirs, rho_pred, points, band, radius_band, outside_from, outside_to);
    out.support = static_cast<double>(h.support) / n;
    if (h.support < need) {
        std::snprintf(why, sizeof why, "no circle of the sphere's size (%.1f +- %.1f px) fits the edges: the best is on %d of %d "
                      "directions, less those with an edge just outside it", rho0, radius_band, h.support, n);
        out.fit = SphereFit::PoorFit;
        out.why = why;
        return out;
    }
    // 3. The exact outline fitted to the outermost edge near the last fit, the band shrinking.
    // Initial sphere: the circle's shift and scale applied to the predicted one (the centre's
    // projection keeps its offset from the outline's middle, scaled).
    const cv::Point2d shift = h.center - c0;
    const cv::Point2d centre_px = o.center_px + shift + (o.center_px - c0) * (h.scale - 1);
    Vec3 axis = normalized(camera.unproject(centre_px));
    const double d0 = cv::norm(predicted);
    double alpha = std::asin(std::min(0.999, r / d0));
    if (options.fit_depth) alpha = std::clamp(std::atan(std::tan(alpha) * h.scale), 1e-4, kPi / 2 - 1e-3);
    const double focal = camera.focal_length_px();
    const double widths[3] = {3.0, 2.0, options.fine_px};
    ConeFit fit;
    std::vector<uint8_t> active;  // edges not on an arc that contradicts the sphere
    std::vector<Vec3> last_rays;
    for (double w : widths) {
        const Vec3 S = axis * (r / std::sin(alpha));
        std::vector<cv::Point2d> outline;
        if (!project_outline(camera, S, r, Vec3(1, 0, 0), n, outline)) {
            out.fit = SphereFit::OutOfView;
        out.why = "the fitted outline left the image";
            return out;
        }
        const std::vector<cv::Point2d> normals = outward_normals(outline);
        // The Fresnel rim's edges read inside the silhouette by an amount that grows with the
        // ball's image radius: this outline's mean radius.
        FresnelRimShift fresnel;
        if (options.rim_fresnel > 0) {
            cv::Point2d mid(0, 0);
            for (const cv::Point2d& q : outline) mid += q * (1.0 / n);
            double radius = 0;
            for (const cv::Point2d& q : outline) radius += cv::norm(q - mid) / n;
            fresnel = fresnel_rim_shift(radius, options.rim_fresnel);
        }
        out.edges.clear();
        cv::Point2d model_shift(0, 0);  // first harmonic of (outer step - gradient maximum)
        std::vector<EdgeCandidate> cands;
        for (int i = 0; i < n; ++i) {
            find_edge_candidates(img, outline[i], normals[i], -w, w, cands);
            for (auto e = cands.rbegin(); e != cands.rend(); ++e)
                if (is_edge(*e, options.min_contrast, noise)) {
                    double offset = e->offset + fresnel.peak, outer = 0;
                    if (options.rim_reflectance[0] >= 0 &&
                        outer_step(img, outline[i], normals[i], e->offset, options.rim_reflectance, outer)) {
                        offset = outer + fresnel.half;
                        model_shift += normals[i] * (offset - e->offset);
                    }
                    out.edges.push_back({i, outline[i] + normals[i] * offset});
                    break;
                }
        }
        out.edge_model_shift_px = out.edges.empty() ? 0 : cv::norm(model_shift) * (2.0 / out.edges.size());
        if (static_cast<int>(out.edges.size()) < need) {
            std::snprintf(why, sizeof why, "the rim shows on only %zu of %d directions around the fitted outline (need %d)",
                          out.edges.size(), n, need);
            out.fit = SphereFit::TooFewEdges;
        out.why = why;
            return out;
        }
        std::vector<cv::Point2d> q(out.edges.size());
        for (size_t k = 0; k < q.size(); ++k) q[k] = out.edges[k].point;
        std::vector<Vec3> rays(q.size());
        camera.unproject(q.data(), q.size(), rays.data());
        for (Vec3& v : rays) v = normalized(v);
        // An occluder in front of the ball (a post, a ring, a hand) replaces a stretch of the rim
        // by its own edge, inside the silhouette and all off to one side, which point-wise
        // weights cannot tell from the rim when the stretch is long. So the fit is also tried
        // without each stretch of 1 to 5 of 12 arcs, and the one that puts the most points
        // within 0.75 px of its outline wins (ties: the fewest left out).
        const int arcs = 12;
        auto arc_of = [&](size_t k) { return out.edges[k].index * arcs / n; };
        auto count_close = [&](const ConeFit& f) {
            int c = 0;
            for (size_t k = 0; k < rays.size(); ++k)
                c += std::fabs(focal * (std::acos(std::clamp(rays[k].dot(f.axis), -1.0, 1.0)) - f.half_angle)) < 0.75;
            return c;
        };
        active.assign(rays.size(), 1);
        fit = fit_rim_cone(rays, focal, axis, alpha, options.fit_depth, options.iterations);
        int best_close = fit.ok ? count_close(fit) : -1;
        for (int gap = 1; gap <= 5 && fit.ok; ++gap)
            for (int start = 0; start < arcs; ++start) {
                std::vector<uint8_t> subset(rays.size());
                std::vector<Vec3> kept;
                for (size_t k = 0; k < rays.size(); ++k) {
                    subset[k] = (arc_of(k) - start + arcs) % arcs >= gap;
                    if (subset[k]) kept.push_back(rays[k]);
                }
                if (static_cast<int>(kept.size()) < need) continue;
                const ConeFit f = fit_rim_cone(kept, focal, axis, alpha, options.fit_depth, options.iterations);
                if (!f.ok) continue;
                const int close = count_close(f);
                if (close > best_close) best_close = close, fit = f, active = subset;
            }
        out.arcs_dropped = options.arc_consensus && fit.ok ? consensus_over_arcs(rays, arc_of_all(out.edges, n), focal, alpha, options, fit, active, out) : 0;
        // Points of the left-out stretch that lie on the outline are the rim all the same.
        for (size_t k = 0; k < rays.size(); ++k)
            if (std::fabs(focal * (std::acos(std::clamp(rays[k].dot(fit.axis), -1.0, 1.0)) - fit.half_angle)) < 0.75) active[k] = 1;
        if (!fit.ok) {
            out.fit = SphereFit::PoorFit;
            out.why = "the rim points do not fit a sphere outline";
            return out;
        }
        axis = fit.axis;
        alpha = fit.half_angle;
        last_rays = rays;
    }
    out.center_c = axis * (r / std::sin(alpha));
    out.inlier.assign(out.edges.size(), 0);
    double ss = 0;
    for (size_t k = 0; k < out.edges.size(); ++k) {
        const double res = focal * (std::acos(std::clamp(last_rays[k].dot(axis), -1.0, 1.0)) - alpha);
        if (active[k] && std::fabs(res) < 3 * fit.scale_px) out.inlier[k] = 1, ++out.inliers, ss += res * res;
    }
    out.rms_px = out.inliers ? std::sqrt(ss / out.inliers) : 0;
    rim_uncertainty(last_rays, out.inlier, axis, alpha, focal, options.fit_depth, out);
    if (out.inliers < need) {
        std::snprintf(why, sizeof why, "only %d of %d rim points fit a sphere outline (need %d; %d of 12 arcs dropped as inside the "
                      "outline the others agree on): the rim is hidden, cluttered or shows no step against its background",
                      out.inliers, n, need, out.arcs_dropped);
        out.fit = SphereFit::TooFewEdges;
        out.why = why;
        return out;
    }
    if (out.rms_px > options.max_rms_px) {
        std::snprintf(why, sizeof why, "the rim points scatter by %.2f px about the fitted outline (allowed %.2f)", out.rms_px,
                      options.max_rms_px);
        out.fit = SphereFit::PoorFit;
        out.why = why;
        return out;
    }
    out.ok = true;
    out.fit = SphereFit::Refined;
    return out;
}

void SphereOptions::validate() const {
    require(samples >= 8 && samples <= 4096, "sphere.samples: must be 8..4096");
    require(search_px >= 1 && search_px <= 200, "sphere.search_px: must be in [1, 200]");
    require(second_search_px >= 0 && second_search_px <= 200, "sphere.second_search_px: must be in [0, 200] (0: one pass)");
    require(iterations >= 1 && iterations <= 100, "sphere.iterations: must be 1..100");
    require(min_edge_points >= 4, "sphere.min_edge_points: must be >= 4");
    require(min_edge_fraction >= 0 && min_edge_fraction <= 1, "sphere.min_edge_fraction: must be in [0, 1]");
    require(max_correction_radii > 0, "sphere.max_correction_radii: must be > 0");
    require(max_rms_px > 0, "sphere.max_rms_px: must be > 0");
    require(tag_corner_sigma_px > 0 && tag_corner_sigma_px <= 100, "sphere.tag_corner_sigma_px: must be in (0, 100]");
    require(offset_sigma_m >= 0 && offset_sigma_m <= 1, "sphere.offset_sigma_m: must be in [0, 1]");
    require(rim_bias_floor_px > 0 && rim_bias_floor_px <= 100, "sphere.rim_bias_floor_px: must be in (0, 100]");
    require(prior_gate > 0, "sphere.prior_gate: must be > 0");
    require(conclusive_readable >= 0 && conclusive_readable <= 1, "sphere.conclusive_readable: must be in [0, 1]");
    require(conclusive_low_code >= 0 && conclusive_low_code <= conclusive_high_code && conclusive_high_code <= 255,
            "sphere.conclusive_low_code, conclusive_high_code: must be 0 <= low <= high <= 255");
    require(conclusive_inliers >= 0 && conclusive_inliers <= 1, "sphere.conclusive_inliers: must be in [0, 1]");
    require(conclusive_rms_px > 0, "sphere.conclusive_rms_px: must be > 0");
}

const char* sphere_fit_name(SphereFit fit) {
    switch (fit) {
    case SphereFit::NotRequested: return "not requested";
    case SphereFit::Refined: return "refined";
    case SphereFit::OutOfView: return "out of view";
    case SphereFit::TooFewEdges: return "too few edge points";
    case SphereFit::CorrectionTooLarge: return "correction implausibly large";
    case SphereFit::PoorFit: return "edges do not fit a sphere outline";
    }
    return "unknown";
}

Mat3 predicted_center_covariance(const CameraModel& camera, const Pose& T_cm, const Rig& rig, double corner_sigma_px,
                                 double offset_sigma_m) {
    // Pose parameters: a rotation w in the marker frame (R exp([w]x)) and t. The corners'
    // Jacobian by central differences through the lens model, the pose's covariance
    // sigma^2 (J^T J)^-1, carried to S = R exp([w]x) S_m + t: dS/dw = -R [S_m]x, dS/dt = I.
    const double h = rig.marker_size_m / 2;
    const Vec3 corners[4] = {Vec3(-h, h, 0), Vec3(h, h, 0), Vec3(h, -h, 0), Vec3(-h, -h, 0)};
    auto project = [&](const cv::Vec<double, 6>& p, cv::Point2d out[4]) {
        Mat3 dR;
        cv::Rodrigues(Vec3(p[0], p[1], p[2]), dR);
        Vec3 X[4];
        for (int i = 0; i < 4; ++i) X[i] = T_cm.R * (dR * corners[i]) + T_cm.t + Vec3(p[3], p[4], p[5]);
        camera.project(X, 4, out);
    };
    cv::Matx<double, 8, 6> J;
    for (int j = 0; j < 6; ++j) {
        const double step = j < 3 ? 1e-6 : 1e-7;
        cv::Vec<double, 6> plus, minus;
        plus[j] = step, minus[j] = -step;
        cv::Point2d a[4], b[4];
        project(plus, a);
        project(minus, b);
        for (int i = 0; i < 4; ++i) {
            J(2 * i, j) = (a[i].x - b[i].x) / (2 * step);
            J(2 * i + 1, j) = (a[i].y - b[i].y) / (2 * step);
        }
    }
    cv::Matx66d pose_cov;
    cv::invert(J.t() * J, pose_cov, cv::DECOMP_SVD);
    pose_cov *= corner_sigma_px * corner_sigma_px;
    const Vec3& m = rig.sphere_center_m;
    const Mat3 skew(0, -m[2], m[1], m[2], 0, -m[0], -m[1], m[0], 0);
    const Mat3 dw = -(T_cm.R * skew);
    cv::Matx<double, 3, 6> JS;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) JS(r, c) = dw(r, c), JS(r, c + 3) = r == c ? 1.0 : 0.0;
    return JS * pose_cov * JS.t() + Mat3::eye() * (offset_sigma_m * offset_sigma_m);
}

namespace {

// The prediction and the rim, one estimate (SphereOptions::fuse_prior): both as directions
// across the line of sight, in the tangent plane at the prediction's (px: focal x angle),
// weighed by their inverse covariances. Sets center_c and the fusion's figures of `res`.
void fuse_with_prediction(const CameraModel& camera, const Pose& T_cm, const Rig& rig, const RimMeasurement& rim,
                          const SphereOptions& options, SphereResult& res) {
    const double f = camera.focal_length_px();
    const Vec3 S_p = res.predicted_center_c;
    const double d = cv::norm(S_p);
    const Vec3 u = S_p / d;
    Vec3 e1, e2;
    perpendicular_basis(u, Vec3(1, 0, 0), e1, e2);
    const cv::Matx<double, 3, 2> E(e1[0], e2[0], e1[1], e2[1], e1[2], e2[2]);
    const Mat3 Cs = predicted_center_covariance(camera, T_cm, rig, options.tag_corner_sigma_px, options.offset_sigma_m);
    const cv::Matx22d P = E.t() * Cs * E * (f * f / (d * d));
    // The systematic part: the floor and the doubt between the two edge models (a mean residual
    // is a bias of the size, which the pose's distance fixes, not of the centre).
    const double bias2 = options.rim_bias_floor_px * options.rim_bias_floor_px + rim.edge_model_shift_px * rim.edge_model_shift_px;
    const cv::Matx22d R = E.t() * rim.axis_covariance * E * (f * f) + cv::Matx22d::eye() * bias2;
    const Vec3 ur = normalized(rim.center_c);
    const cv::Vec2d x_r(f * ur.dot(e1) / ur.dot(u), f * ur.dot(e2) / ur.dot(u));  // gnomonic: straight lines stay straight
    res.predicted_sigma_px = std::sqrt(0.5 * (P(0, 0) + P(1, 1)));
    res.rim_sigma_px = std::sqrt(0.5 * (R(0, 0) + R(1, 1)));
    cv::Matx22d S_inv;
    cv::invert(P + R, S_inv, cv::DECOMP_SVD);
    res.disagreement_sigma = std::sqrt(std::max(0.0, (x_r.t() * S_inv * x_r)(0)));
    cv::Vec2d x = x_r;
    res.prior_weight = 0;
    if (res.disagreement_sigma <= options.prior_gate) {
        const cv::Matx22d K = P * S_inv;  // the rim's gain: x = K x_r, the prediction at 0
        x = K * x_r;
        res.prior_weight = std::clamp(1 - 0.5 * (K(0, 0) + K(1, 1)), 0.0, 1.0);
    }
    const Vec3 dir = normalized(u + (e1 * x[0] + e2 * x[1]) * (1.0 / f));
    res.center_c = dir * (options.fit_depth ? cv::norm(rim.center_c) : d);
}

// The fraction of the outline's points where the frame's pixels 2 px inside and 2 px outside
// (max channel, nearest pixel) are both within low..high: where a rim step can be measured at
// all. A ball near black or clipped, or a background that is, has none to give.
double readable_fraction(const cv::Mat& frame, const std::vector<cv::Point2d>& outline, int low, int high) {
    if (outline.empty()) return 0;
    const std::vector<cv::Point2d> normals = outward_normals(outline);
    auto in_range = [&](const cv::Point2d& p) {
        const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
        if (x < 0 || y < 0 || x >= frame.cols || y >= frame.rows) return false;
        const uint8_t* px = frame.ptr<uint8_t>(y) + x * frame.channels();
        int v = px[0];
        for (int c = 1; c < std::min(3, frame.channels()); ++c) v = std::max<int>(v, px[c]);
        return v >= low && v <= high;
    };
    int readable = 0;
    for (size_t i = 0; i < outline.size(); ++i)
        readable += in_range(outline[i] - normals[i] * 2.0) && in_range(outline[i] + normals[i] * 2.0);
    return static_cast<double>(readable) / outline.size();
}

}  // namespace

SphereResult locate_sphere(const CameraModel& camera, const Pose& T_cm, const Rig& rig, const cv::Mat& frame,
                           const SphereOptions& options) {
    options.validate();
    require(frame.depth() == CV_8U && (frame.channels() == 1 || frame.channels() == 3 || frame.channels() == 4),
            "frame: must be 8-bit grey, RGB or RGBA");
    require(frame.cols == camera.width() && frame.rows == camera.height(), "frame: size is not the camera's");
    SphereResult res;
    const double r = rig.sphere_radius_m;
    res.predicted_center_c = res.center_c = T_cm.to_camera(rig.sphere_center_m);
    res.outline = sphere_outline(camera, res.center_c, r, options.samples);
    if (!options.refine) return res;
    const cv::Rect2d image(0, 0, camera.width(), camera.height());
    if (!res.outline.valid || (res.outline.bounds_px & image).area() <= 0) {
        res.fit = SphereFit::OutOfView;
        return res;
    }
    RimOptions ro;
    ro.samples = options.samples;
    ro.band_px = options.search_px;
    ro.fine_px = options.second_search_px > 0 ? options.second_search_px : 1.5;
    ro.fit_depth = options.fit_depth;
    ro.min_inlier_fraction = options.min_edge_fraction;
    ro.max_rms_px = options.max_rms_px;
    ro.iterations = options.iterations;
    // The live refinement starts from the tag's prediction, a few px off: no contradictions
    // (with them a dim member of an exposure cycle was called misplaced,
    // ProbeHdr.ExposureCycleRecoversTheClippedSun).
    ro.outside_px = 0;
    set_rim_model(ro, rig, options.outer_edge_model);
    const RimMeasurement rim = measure_rim(camera, LinearImage(frame, options.response), res.center_c, r, ro);
    res.edge_points = static_cast<int>(rim.edges.size());
    for (const RimEdge& e : rim.edges) res.edges_px.push_back(e.point);
    res.edge_inlier = rim.inlier;
    res.inliers = rim.inliers;
    res.fit_rms_px = rim.rms_px;
    res.rim_mean_residual_px = rim.mean_residual_px;
    res.rim_edge_model_shift_px = rim.edge_model_shift_px;
    res.fit = rim.fit;
    res.why = rim.why;
    const Vec3 S = rim.center_c;
    res.correction_m = cv::norm(S - res.predicted_center_c);
    if (rim.ok && rim.inliers < options.min_edge_points) {
        res.fit = SphereFit::TooFewEdges;
        res.why = "only " + std::to_string(rim.inliers) + " rim points fit (need " + std::to_string(options.min_edge_points) + ")";
    } else if (rim.ok && res.correction_m > options.max_correction_radii * r) {
        res.fit = SphereFit::CorrectionTooLarge;
        char m[160];
        std::snprintf(m, sizeof m, "the rim moves the sphere by %.1f mm, more than %.2f radii", res.correction_m * 1e3,
                      options.max_correction_radii);
        res.why = m;
    }
    // The rim's sufficiency: evidence against the prediction only where it can be read and was
    // fitted closely by most of its points (a PoorFit, edges that fit no outline, needs only to
    // be readable: a readable rim that fits nowhere near the prediction contradicts it).
    res.rim_readable_fraction = readable_fraction(frame, res.outline.outline_px, options.conclusive_low_code, options.conclusive_high_code);
    res.rim_inlier_fraction = static_cast<double>(rim.inliers) / options.samples;
    const bool readable = res.rim_readable_fraction >= options.conclusive_readable;
    const bool fitted = res.rim_inlier_fraction >= options.conclusive_inliers && rim.rms_px <= options.conclusive_rms_px;
    res.rim_conclusive = readable && (rim.ok ? fitted : res.fit == SphereFit::PoorFit);
    // A PoorFit whose outline was fitted (its points scatter past max_rms_px about it) near the
    // prediction is a noisy rim, not a ball elsewhere: only a rim that fits no outline, or one
    // fitted far off, contradicts the tag.
    const bool noisy_near = rim.inliers > 0 && res.correction_m <= options.max_correction_radii * r;
    res.misplaced = res.rim_conclusive && (res.fit == SphereFit::CorrectionTooLarge || (res.fit == SphereFit::PoorFit && !noisy_near));
    if (res.fit != SphereFit::Refined) return res;
    res.rim_center_c = S;
    if (options.fuse_prior) {
        fuse_with_prediction(camera, T_cm, rig, rim, options, res);
        if (res.disagreement_sigma > options.prior_gate && !res.rim_conclusive) {
            // The rim disagrees past the gate but is too weak to overrule the tag: kept as predicted.
            char m[200];
            std::snprintf(m, sizeof m, "the rim (%d of %d points, %.2f px RMS, %.0f %% readable) disagrees with the tag's prediction by "
                          "%.1f sigma but is too weak to overrule it", rim.inliers, options.samples, rim.rms_px,
                          100 * res.rim_readable_fraction, res.disagreement_sigma);
            res.center_c = res.predicted_center_c;
            res.fit = SphereFit::PoorFit;
            res.why = m;
            return res;
        }
    } else {
        res.center_c = S;
    }
    res.refined = true;
    res.correction_m = cv::norm(res.center_c - res.predicted_center_c);
    res.outline = sphere_outline(camera, res.center_c, r, options.samples);
    return res;
}

std::vector<RimEdge> find_rim_edges(const LinearImage& img, const std::vector<cv::Point2d>& outline, double range) {
    const std::vector<cv::Point2d> normals = outward_normals(outline);
    std::vector<RimEdge> edges;
    std::vector<double> peaks;
    for (size_t i = 0; i < outline.size(); ++i) {
        EdgeHit hit;
        if (!find_edge(img, outline[i], normals[i], range, EdgePick::Outermost, hit)) continue;
        edges.push_back({static_cast<int>(i), outline[i] + normals[i] * hit.offset});
        peaks.push_back(hit.strength);
    }
    if (!peaks.empty()) {
        std::vector<double> sorted = peaks;
        std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
        const double typical = sorted[sorted.size() / 2];
        std::vector<RimEdge> kept;
        for (size_t k = 0; k < edges.size(); ++k)
            if (peaks[k] >= 0.1 * typical) kept.push_back(edges[k]);
        edges.swap(kept);
    }
    return edges;
}

}  // namespace pt
