// Finding the ball in a photo: coarse candidates, a robust fit on the rim, refinement up a
// pyramid to full resolution (ball.hpp).
#include "ball/ball.hpp"
#include "core/edge_search.hpp"
#include "core/error.hpp"
#include "sphere/sphere.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace pt {
namespace {

// The far camera's virtual pinhole for measure_rim: focal length this many image sizes.
constexpr double kVirtualFocalRadii = 100;
// The F statistic above which the ellipse is taken over the circle (2 more parameters).
constexpr double kEllipseSignificance = 20;
// The small-ball pass searches radii up to this many times the smallest (ball.hpp's min_radius_frac).
constexpr double kSmallBallRadii = 4;
// The ball's radius (level pixels) from which a level resolves a thin rim for measure_rim.
constexpr double kMinRimRadiusPx = 40;

double median_of(std::vector<double> v) {
    if (v.empty()) return 0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

// Robust weights: Huber for the first iterations (a wide basin), then Tukey's biweight
// (a stand or a hand crossing the rim gets weight 0), scale from the MAD with a floor.
double robust_weight(double e, double scale, bool tukey) {
    const double a = std::fabs(e);
    if (!tukey) {
        const double k = 1.345 * scale;
        return a <= k ? 1.0 : k / a;
    }
    const double c = 4.685 * scale;
    if (a >= c) return 0;
    const double u = 1 - (a / c) * (a / c);
    return u * u;
}

double mad_scale(const std::vector<double>& e, double floor) {
    std::vector<double> a(e.size());
    for (size_t i = 0; i < e.size(); ++i) a[i] = std::fabs(e[i]);
    return std::max(floor, 1.4826 * median_of(a));
}

struct RobustFit {
    bool ok = false;
    double rms = 0;
    int inliers = 0;
    std::vector<uint8_t> inlier;
};

// The final residuals' inliers (within 2.5 robust sigmas) and their RMS.
RobustFit classified(const std::vector<double>& e, double scale_floor) {
    RobustFit f;
    const double scale = mad_scale(e, scale_floor);
    f.inlier.assign(e.size(), 0);
    double ss = 0;
    for (size_t i = 0; i < e.size(); ++i)
        if (std::fabs(e[i]) <= 2.5 * scale) {
            f.inlier[i] = 1;
            ++f.inliers;
            ss += e[i] * e[i];
        }
    f.rms = f.inliers ? std::sqrt(ss / f.inliers) : 0;
    f.ok = f.inliers >= 5;
    return f;
}

// Circle through edge points, geometric distance, IRLS.
RobustFit fit_circle(const std::vector<cv::Point2d>& p, BallCircle& c, double scale_floor_px) {
    RobustFit f;
    const size_t n = p.size();
    if (n < 5) return f;
    std::vector<double> e(n);
    double scale = 0;
    for (int it = 0; it < 20; ++it) {
        for (size_t i = 0; i < n; ++i) e[i] = std::hypot(p[i].x - c.cx, p[i].y - c.cy) - c.r;
        scale = mad_scale(e, scale_floor_px);
        cv::Matx33d A = cv::Matx33d::zeros();
        cv::Vec3d b(0, 0, 0);
        for (size_t i = 0; i < n; ++i) {
            const double d = std::max(1e-9, std::hypot(p[i].x - c.cx, p[i].y - c.cy));
            const cv::Vec3d J(-(p[i].x - c.cx) / d, -(p[i].y - c.cy) / d, -1);
            const double w = robust_weight(e[i], scale, it >= 4);
            A += w * J * J.t();
            b += w * J * e[i];
        }
        cv::Vec3d step;
        if (!cv::solve(A, -b, step, cv::DECOMP_CHOLESKY)) return f;
        c.cx += step[0];
        c.cy += step[1];
        c.r += step[2];
        if (!(c.r > 1) || !std::isfinite(c.cx + c.cy + c.r)) return f;
        if (cv::norm(step) < 1e-4) break;
    }
    for (size_t i = 0; i < n; ++i) e[i] = std::hypot(p[i].x - c.cx, p[i].y - c.cy) - c.r;
    return classified(e, scale_floor_px);
}

// An ellipse: centre, semi-axes a >= b, the major axis' angle (radians, from +x toward +y).
struct Ellipse {
    cv::Point2d centre;
    double a = 0, b = 0, angle = 0;
};

std::vector<cv::Point2d> ellipse_outline(const Ellipse& e, int n) {
    std::vector<cv::Point2d> p(n);
    const double c = std::cos(e.angle), s = std::sin(e.angle);
    for (int i = 0; i < n; ++i) {
        const double t = 2 * kPi * i / n, u = e.a * std::cos(t), v = e.b * std::sin(t);
        p[i] = e.centre + cv::Point2d(c * u - s * v, s * u + c * v);
    }
    return p;
}

std::vector<cv::Point2d> ellipse_normals(const Ellipse& e, int n) {
    std::vector<cv::Point2d> d(n);
    const double c = std::cos(e.angle), s = std::sin(e.angle);
    for (int i = 0; i < n; ++i) {
        const double t = 2 * kPi * i / n, u = std::cos(t) / e.a, v = std::sin(t) / e.b, k = 1 / std::hypot(u, v);
        d[i] = cv::Point2d((c * u - s * v) * k, (s * u + c * v) * k);
    }
    return d;
}

// Signed distance of p outside e along the ray from its centre (exact on a circle, close on
// the near-circles of a ball's outline).
double ellipse_distance(const Ellipse& e, const cv::Point2d& p) {
    const cv::Point2d d = p - e.centre;
    const double c = std::cos(e.angle), s = std::sin(e.angle);
    const double u = (c * d.x + s * d.y) / e.a, v = (-s * d.x + c * d.y) / e.b;
    const double rho = std::hypot(u, v);
    return rho > 1e-12 ? cv::norm(d) * (1 - 1 / rho) : -std::sqrt(e.a * e.b);
}

// A level of scale s maps x to (x + 0.5) s - 0.5 (pixel centres at integers).
Ellipse scaled(const Ellipse& e, double s) {
    return {cv::Point2d((e.centre.x + 0.5) * s - 0.5, (e.centre.y + 0.5) * s - 0.5), e.a * s, e.b * s, e.angle};
}

// With no camera: a virtual pinhole in which a sphere's outline is `e`. An off-axis ball's
// ellipse is longer along the line from the principal point by 1 / cos(off-axis angle), so
// with the principal point at the image's centre the focal length is d / tan(acos(b / a)), d
// the ellipse centre's distance from it. A near-circle: a far pinhole (focal length
// kVirtualFocalRadii image sizes, its outline a circle to 1e-5 of the radius) centred on the ball.
CameraModel virtual_camera(const Ellipse& e, int W, int H) {
    const cv::Point2d pp(0.5 * (W - 1), 0.5 * (H - 1));
    const cv::Point2d d = e.centre - pp;
    const double dist = cv::norm(d);
    const double theta = std::acos(std::clamp(e.b / e.a, 0.0, 1.0));
    const double along = dist > 0 ? std::fabs(d.x * std::cos(e.angle) + d.y * std::sin(e.angle)) / dist : 0;
    if (theta > deg2rad(4)) {
        const double f = dist / std::tan(theta);
        if (along > std::cos(deg2rad(15)) && dist > e.a && f > 0.2 * std::max(W, H) && f < 20.0 * std::max(W, H))
            return CameraModel("LENSMODEL_PINHOLE", {f, f, pp.x, pp.y}, W, H);
        // A crop: its principal point is lost; one on the major axis at f tan(theta) from the
        // centre (f one image size) gives the ellipse its shape all the same.
        const double g = std::max(W, H);
        const cv::Point2d q = e.centre - cv::Point2d(std::cos(e.angle), std::sin(e.angle)) * (g * std::tan(theta));
        return CameraModel("LENSMODEL_PINHOLE", {g, g, q.x, q.y}, W, H);
    }
    const double f = kVirtualFocalRadii * std::max(W, H);
    return CameraModel("LENSMODEL_PINHOLE", {f, f, e.centre.x, e.centre.y}, W, H);
}

// The sphere of radius 1 (camera frame) whose outline through `cam` has its centre at `c` and
// the equivalent radius r. The centre's projection is not the outline's centre off-axis (tens
// of pixels for a large ball): the sphere is moved until they agree.
bool sphere_for_outline(const CameraModel& cam, const cv::Point2d& c, double r, Vec3& S) {
    Vec3 axis = normalized(cam.unproject(c));
    double alpha = 0;  // the mean angle from the centre's ray to four points of the circle
    for (int k = 0; k < 4; ++k)
        alpha += 0.25 * angle_between(axis, cam.unproject(c + cv::Point2d(r * std::cos(k * kPi / 2), r * std::sin(k * kPi / 2))));
    if (!(alpha > 0 && alpha < kPi / 2)) return false;
    for (int it = 0; it < 5; ++it) {
        const SphereOutline g = sphere_outline(cam, axis * (1 / std::sin(alpha)), 1.0, 64);
        if (!g.valid) break;
        const cv::Point2d shift = c - g.outline_center_px;
        axis = normalized(cam.unproject(cam.project(axis) + shift));
        alpha = std::clamp(std::atan(std::tan(alpha) * r / g.radius_px), 1e-6, kPi / 2 - 1e-3);
        if (cv::norm(shift) < 0.05) break;
    }
    S = axis * (1 / std::sin(alpha));
    return true;
}

// The conic A x^2 + B xy + C y^2 + D x + E y + F = 0 (coordinates centred on c0, scaled by s)
// as an ellipse in pixels; false if it is none.
bool conic_to_ellipse(const cv::Vec6d& q, const cv::Point2d& c0, double s, Ellipse& e) {
    const double A = q[0], B = q[1], C = q[2], D = q[3], E = q[4], F = q[5];
    const double det = 4 * A * C - B * B;
    if (!(det > 1e-12)) return false;
    const double x0 = (B * E - 2 * C * D) / det, y0 = (B * D - 2 * A * E) / det;
    const double F0 = F + 0.5 * (D * x0 + E * y0);
    // Eigenvalues of [[A, B/2], [B/2, C]]: the semi-axes are sqrt(-F0 / lambda).
    const double m = 0.5 * (A + C), d = std::sqrt(0.25 * (A - C) * (A - C) + 0.25 * B * B);
    const double l1 = m - d, l2 = m + d;  // l1 <= l2: l1 along the major axis
    if (!(-F0 / l1 > 0 && -F0 / l2 > 0)) return false;
    e.centre = c0 + cv::Point2d(x0, y0) * s;
    e.a = std::sqrt(-F0 / l1) * s;
    e.b = std::sqrt(-F0 / l2) * s;
    e.angle = d > 1e-15 ? std::atan2(l1 - A, 0.5 * B) : 0;  // eigenvector (B/2, l1 - A)
    if (std::fabs(0.5 * B) < 1e-15 && std::fabs(l1 - A) < 1e-15) e.angle = A <= C ? 0 : 0.5 * kPi;
    return std::isfinite(e.centre.x + e.centre.y + e.a + e.b);
}

// Ellipse through edge points (the outline of an off-axis ball with no camera known):
// gradient-weighted algebraic least squares (Sampson's distance, pixels), IRLS with Huber then
// Tukey weights, starting from `e`; `use` (optional) marks the points taken at all.
RobustFit fit_ellipse(const std::vector<cv::Point2d>& p, const std::vector<uint8_t>* use, Ellipse& e, double scale_floor_px) {
    RobustFit f;
    const cv::Point2d c0 = e.centre;
    const double s = std::max(1.0, std::sqrt(e.a * e.b));
    std::vector<size_t> idx;
    for (size_t i = 0; i < p.size(); ++i)
        if (!use || (*use)[i]) idx.push_back(i);
    if (idx.size() < 8) return f;
    auto terms = [&](const cv::Point2d& q, cv::Vec6d& z, cv::Vec6d& zx, cv::Vec6d& zy) {
        const double x = (q.x - c0.x) / s, y = (q.y - c0.y) / s;
        z = cv::Vec6d(x * x, x * y, y * y, x, y, 1);
        zx = cv::Vec6d(2 * x, y, 0, 1, 0, 0);
        zy = cv::Vec6d(0, x, 2 * y, 0, 1, 0);
    };
    // Start: the conic of `e` in the normalised coordinates.
    cv::Vec6d v;
    {
        const double c = std::cos(e.angle), sn = std::sin(e.angle), ia = s / e.a, ib = s / e.b;
        const double A = c * c * ia * ia + sn * sn * ib * ib, C = sn * sn * ia * ia + c * c * ib * ib;
        const double B = 2 * c * sn * (ia * ia - ib * ib);
        const double x0 = (e.centre.x - c0.x) / s, y0 = (e.centre.y - c0.y) / s;
        v = cv::Vec6d(A, B, C, -2 * A * x0 - B * y0, -2 * C * y0 - B * x0, A * x0 * x0 + B * x0 * y0 + C * y0 * y0 - 1);
    }
    std::vector<double> res(idx.size()), grad2(idx.size());
    auto residuals = [&](const cv::Vec6d& q) {
        for (size_t k = 0; k < idx.size(); ++k) {
            cv::Vec6d z, zx, zy;
            terms(p[idx[k]], z, zx, zy);
            const double g2 = std::max(1e-12, zx.dot(q) * zx.dot(q) + zy.dot(q) * zy.dot(q));
            grad2[k] = g2;
            res[k] = z.dot(q) / std::sqrt(g2) * s;
        }
    };
    for (int it = 0; it < 20; ++it) {
        residuals(v);
        const double scale = mad_scale(res, scale_floor_px);
        cv::Matx<double, 6, 6> M = cv::Matx<double, 6, 6>::zeros();
        for (size_t k = 0; k < idx.size(); ++k) {
            cv::Vec6d z, zx, zy;
            terms(p[idx[k]], z, zx, zy);
            const double w = robust_weight(res[k], scale, it >= 4) / grad2[k];
            M += w * z * z.t();
        }
        cv::Mat evals, evecs;
        cv::eigen(cv::Mat(M), evals, evecs);
        cv::Vec6d next;
        for (int j = 0; j < 6; ++j) next[j] = evecs.at<double>(5, j);  // the smallest eigenvalue's
        if (next.dot(v) < 0) next = -next;
        const double change = cv::norm(next - v / cv::norm(v));
        v = next;
        if (change < 1e-10) break;
    }
    Ellipse out;
    if (!conic_to_ellipse(v, c0, s, out)) return f;
    std::vector<double> all(p.size());
    for (size_t i = 0; i < p.size(); ++i) {
        cv::Vec6d z, zx, zy;
        terms(p[i], z, zx, zy);
        const double g2 = std::max(1e-12, zx.dot(v) * zx.dot(v) + zy.dot(v) * zy.dot(v));
        all[i] = z.dot(v) / std::sqrt(g2) * s;
    }
    f = classified(all, scale_floor_px);
    if (use) {
        double ss = 0;
        for (size_t i = 0; i < p.size(); ++i) {
            if (!(*use)[i]) f.inlier[i] = 0;
            if (f.inlier[i]) ss += all[i] * all[i];
        }
        f.inliers = static_cast<int>(std::count(f.inlier.begin(), f.inlier.end(), 1));
        f.rms = f.inliers ? std::sqrt(ss / f.inliers) : 0;
        f.ok = f.inliers >= 5;
    }
    e = out;
    return f;
}

struct StrongEdge {
    cv::Point2d point;
    double strength;
};

// The strongest colour edge across a closed outline (points and unit outward normals), within
// +-range px of it. The window shrinks near the image's border, so a crop's rim a few pixels
// from it is searched.
std::vector<StrongEdge> outline_edges(const LinearImage& lin, const std::vector<cv::Point2d>& outline,
                                      const std::vector<cv::Point2d>& normals, double range, int width, int height) {
    std::vector<StrongEdge> out;
    for (size_t i = 0; i < outline.size(); ++i) {
        const cv::Point2d& nrm = normals[i];
        const cv::Point2d& p = outline[i];
        double room = range;
        const double margin = 3;  // the side profiles and the parabola's taps
        if (nrm.x > 1e-9) room = std::min(room, (width - 1 - margin - p.x) / nrm.x);
        if (nrm.x < -1e-9) room = std::min(room, (p.x - margin) / -nrm.x);
        if (nrm.y > 1e-9) room = std::min(room, (height - 1 - margin - p.y) / nrm.y);
        if (nrm.y < -1e-9) room = std::min(room, (p.y - margin) / -nrm.y);
        if (room < 1.5) continue;
        EdgeHit hit;
        if (find_edge(lin, p, nrm, room, EdgePick::Strongest, hit)) out.push_back({p + nrm * hit.offset, hit.strength});
    }
    return out;
}

std::vector<StrongEdge> circle_edges(const LinearImage& lin, const BallCircle& c, int n, double range, int width, int height) {
    std::vector<cv::Point2d> pts(n), normals(n);
    for (int i = 0; i < n; ++i) {
        const double a = 2 * kPi * i / n;
        normals[i] = cv::Point2d(std::cos(a), std::sin(a));
        pts[i] = cv::Point2d(c.cx, c.cy) + normals[i] * c.r;
    }
    return outline_edges(lin, pts, normals, range, width, height);
}

// The outermost strong edge's search band: narrow on small balls, whose surroundings crowd the rim.
double rim_band(double r) { return std::clamp(0.04 * r, 1.5, 3.0); }

// What the strongest edge of a window reads where there is no ball: the median over random
// windows of the image, the unit in which a rim's contrast is scored.
double clutter_strength(const LinearImage& lin, int width, int height, double range) {
    cv::RNG rng(7);
    std::vector<double> s;
    for (int k = 0; k < 400; ++k) {
        const double a = rng.uniform(0.0, 2 * kPi);
        // One draw per statement, y before x (GCC's order of a call's arguments, kept): the
        // order of a call's arguments is unspecified (Clang draws x first).
        const double y = rng.uniform(range + 2, height - range - 2);
        const double x = rng.uniform(range + 2, width - range - 2);
        const cv::Point2d p(x, y);
        EdgeHit hit;
        if (find_edge(lin, p, cv::Point2d(std::cos(a), std::sin(a)), range, EdgePick::Strongest, hit)) s.push_back(hit.strength);
    }
    return std::max(1e-6, median_of(s));
}

int samples_for(double r) { return std::clamp(static_cast<int>(2 * kPi * r / 3), 48, 720); }

cv::Mat grey_of(const cv::Mat& rgb8) {
    cv::Mat g;
    cv::cvtColor(rgb8, g, cv::COLOR_RGB2GRAY);
    // A dark exposure of a bracket: stretched so its 99th percentile reads 255 (Canny's
    // thresholds are absolute).
    int hist[256] = {0};
    for (int y = 0; y < g.rows; y += 4)
        for (int x = 0; x < g.cols; x += 4) ++hist[g.at<uint8_t>(y, x)];
    int total = 0, acc = 0, p99 = 255;
    for (int v : hist) total += v;
    for (int v = 0; v < 256; ++v)
        if ((acc += hist[v]) >= 0.99 * total) {
            p99 = std::max(v, 1);
            break;
        }
    if (p99 < 200) g.convertTo(g, CV_8U, 255.0 / p99);
    cv::GaussianBlur(g, g, cv::Size(5, 5), 1.5);
    return g;
}

// Circles of radius min_r..max_r px, the most voted first.
std::vector<cv::Vec3f> hough(const cv::Mat& rgb8, int min_r, int max_r, int accumulator_threshold) {
    const cv::Mat g = grey_of(rgb8);
    std::vector<cv::Vec3f> circles;
    cv::HoughCircles(g, circles, cv::HOUGH_GRADIENT, 1, 2.0 * min_r, 120, accumulator_threshold, min_r, max_r);
    return circles;
}

}  // namespace

BallCircle hough_circle(const cv::Mat& rgb8, double min_radius_frac) {
    require(rgb8.type() == CV_8UC3 && !rgb8.empty(), "image: must be 8-bit RGB");
    const std::vector<cv::Vec3f> c =
        hough(rgb8, std::max(3, static_cast<int>(min_radius_frac * rgb8.cols)), static_cast<int>(0.55 * std::min(rgb8.cols, rgb8.rows)), 30);
    if (c.empty()) return {};
    return {c[0][0], c[0][1], c[0][2]};
}

BallFit find_ball(const cv::Mat& rgb8, const CameraModel* camera, const BallFindOptions& o) {
    require(rgb8.type() == CV_8UC3 && !rgb8.empty(), "image: must be 8-bit RGB");
    if (camera)
        require(camera->width() == rgb8.cols && camera->height() == rgb8.rows,
                "camera: its model is " + std::to_string(camera->width()) + "x" + std::to_string(camera->height()) +
                    ", the image " + std::to_string(rgb8.cols) + "x" + std::to_string(rgb8.rows));
    BallFit res;
    const int W = rgb8.cols, H = rgb8.rows;
    const double s0 = std::min(1.0, static_cast<double>(o.working_max_px) / std::max(W, H));
    auto level_image = [&](double s) {
        if (s >= 1) return rgb8;
        cv::Mat m;
        cv::resize(rgb8, m, cv::Size(), s, s, cv::INTER_AREA);
        return m;
    };
    // Pixel centres at integers: a level of scale s maps x to (x + 0.5) s - 0.5.
    auto to_level = [](const BallCircle& c, double s) { return BallCircle{(c.cx + 0.5) * s - 0.5, (c.cy + 0.5) * s - 0.5, c.r * s}; };

    // A scored candidate, full-resolution pixels; `scale` the level it was scored on.
    struct Scored {
        BallCircle circle;
        Ellipse shape;  // the outline it was scored on
        double score = 0, scale = 1;
    };
    std::vector<Scored> scored;
    // The coarse search on the level of scale s: Hough's circles of radius min_r..max_r (level
    // pixels; the strongest max_candidates), `extra` circles, each scored by its rim.
    auto search_level = [&](double s, int min_r, int max_r, const std::vector<BallCircle>& extra) {
        const cv::Mat coarse = level_image(s);
        const LinearImage lin(coarse, o.response);
        std::vector<BallCircle> candidates = extra;
        if (!o.given)
            for (const cv::Vec3f& c : hough(coarse, min_r, max_r, 20)) {
                candidates.push_back({c[0], c[1], c[2]});
                if (static_cast<int>(candidates.size()) >= o.max_candidates + static_cast<int>(extra.size())) break;
            }
        const size_t first = scored.size();
        const double clutter = clutter_strength(lin, coarse.cols, coarse.rows, 4);
        // The strongest edge near the candidate (the rim, mostly: mirror against background),
        // a robust circle through them, scored by the edges within a pixel of it weighted by
        // their contrast against the image's clutter: any circle finds weak "edges" (noise
        // maxima) near it, only a ball's rim lines strong ones up all around.
        auto score_candidate = [&](BallCircle c) {
            const int n = 72;
            std::vector<cv::Point2d> pts;
            std::vector<double> strength;
            for (const StrongEdge& e : circle_edges(lin, c, n, std::clamp(0.1 * c.r, 3.0, 29.0), coarse.cols, coarse.rows)) {
                pts.push_back(e.point);
                strength.push_back(e.strength);
            }
            BallCircle fitted = c;
            const RobustFit f = fit_circle(pts, fitted, 0.3);
            if (!f.ok || fitted.r < 2 || std::fabs(fitted.r - c.r) > 0.3 * c.r) return;
            auto score_of = [&](const Ellipse& e) {
                double score = 0;
                for (size_t k = 0; k < pts.size(); ++k)
                    if (std::fabs(ellipse_distance(e, pts[k])) < 1.0) score += std::min(1.0, strength[k] / (3 * clutter));
                return score / n;
            };
            // An off-axis ball's outline is an ellipse: at this level 3-4 px off its circle at
            // 20 deg, enough to let a wrong circle outscore it.
            Ellipse e{cv::Point2d(fitted.cx, fitted.cy), fitted.r, fitted.r, 0};
            double score = score_of(e);
            Ellipse ell = e;
            if (fit_ellipse(pts, nullptr, ell, 0.3).ok && ell.b > 0.8 * ell.a && std::fabs(std::sqrt(ell.a * ell.b) - c.r) < 0.3 * c.r) {
                const double se = score_of(ell);
                if (se > score) score = se, e = ell;
            }
            const Ellipse full = scaled(e, 1 / s);
            scored.push_back({BallCircle{full.centre.x, full.centre.y, std::sqrt(full.a * full.b)}, full, score, s});
        };
        for (const BallCircle& c : candidates) score_candidate(c);
        // The mirrored horizon (room against table) draws a circle inside the ball that can
        // score as well as the rim, and Hough often proposes only it: the best candidates are
        // also tried grown, toward a rim outside them. Not a given circle (a click, or the ball
        // of a neighbouring exposure): it is refined where it is, not traded for an outer one.
        if (o.given) return;
        std::vector<Scored> ranked(scored.begin() + first, scored.end());
        std::sort(ranked.begin(), ranked.end(), [](const Scored& a, const Scored& b) { return a.score > b.score; });
        for (size_t k = 0; k < ranked.size() && k < 3; ++k) {
            const BallCircle c = to_level(ranked[k].circle, s);
            for (double g : {1.1, 1.2, 1.3, 1.45}) score_candidate({c.cx, c.cy, c.r * g});
        }
    };
    {
        const cv::Size coarse_size(std::max(1, static_cast<int>(std::lround(W * s0))), std::max(1, static_cast<int>(std::lround(H * s0))));
        std::vector<BallCircle> extra;
        if (o.given) {
            extra.push_back(to_level(*o.given, s0));
        } else {
            // A crop that the ball nearly fills: Hough's accumulator misses circles that touch the frame.
            const double m = 0.5 * std::min(coarse_size.width, coarse_size.height);
            extra.push_back({0.5 * (coarse_size.width - 1), 0.5 * (coarse_size.height - 1), 0.95 * m});
            extra.push_back({0.5 * (coarse_size.width - 1), 0.5 * (coarse_size.height - 1), 0.8 * m});
        }
        const int min_r = std::max(3, static_cast<int>(o.min_radius_frac * coarse_size.width));
        search_level(s0, min_r, static_cast<int>(0.55 * std::min(coarse_size.width, coarse_size.height)), extra);
        // Small balls: Hough's votes grow with the radius, so in a large scene (a 50-Mpx photo,
        // the ball 2% of the width across: 8 px of radius at the coarse level) the strongest
        // circles are all large ones of the background. The radii up to kSmallBallRadii times
        // the smallest are searched again on a level twice as fine, with their own candidates.
        if (!o.given && s0 < 1) {
            const double s1 = std::min(1.0, 2 * s0);
            const int min_r1 = std::max(3, static_cast<int>(o.min_radius_frac * W * s1));
            search_level(s1, min_r1, static_cast<int>(kSmallBallRadii * min_r1), {});
        }
    }
    // Of the good candidates (of every level, or of the coarse one), the outermost one containing the best is
    // the ball; -1: none scores 0.2.
    auto choose = [&](bool any_level) {
        int chosen = -1;
        double best_score = 0.2;
        for (size_t k = 0; k < scored.size(); ++k)
            if ((any_level || scored[k].scale == s0) && scored[k].score >= best_score) {
                if (chosen >= 0 && scored[k].score == best_score) continue;  // the first of equals
                best_score = scored[k].score, chosen = static_cast<int>(k);
            }
        if (chosen < 0) return chosen;
        const BallCircle top = scored[chosen].circle;
        const double slack = 2 / scored[chosen].scale;  // 2 px of the level the best was scored on
        double r = top.r;
        for (size_t k = 0; k < scored.size(); ++k) {
            const BallCircle& c = scored[k].circle;
            if ((any_level || scored[k].scale == s0) && scored[k].score >= 0.75 * best_score && c.r > r &&
                std::hypot(c.cx - top.cx, c.cy - top.cy) + top.r <= 1.1 * c.r + slack && c.r < 1.6 * top.r)
                r = c.r, chosen = static_cast<int>(k);
        }
        return chosen;
    };
    int chosen = choose(true);
    if (chosen < 0) {
        res.why = o.given ? "no circular rim near the given circle" : "no circular rim found";
        return res;
    }
    // The small-ball level only stands in for a ball the coarse search missed: a circle inside
    // the coarse level's ball is mirrored detail of it, and a ball the coarse level finds too
    // (the same circle within a quarter of its radius) is refined from there, as a ball of that
    // size always is.
    if (scored[chosen].scale != s0) {
        const int coarse_choice = choose(false);
        const BallCircle c = scored[chosen].circle;
        if (coarse_choice >= 0) {
            const BallCircle& q = scored[coarse_choice].circle;
            const double d = std::hypot(q.cx - c.cx, q.cy - c.cy);
            if ((d < 0.25 * c.r && std::fabs(q.r - c.r) < 0.25 * c.r) || d + c.r <= 1.1 * q.r) chosen = coarse_choice;
        }
    }
    // The refinement starts on the level the ball was scored on; the pyramid's levels, coarse
    // to full: x4 apart so each pass starts within ~1 px.
    const double sc = scored[chosen].scale;
    const cv::Mat coarse = level_image(sc);
    std::vector<double> scales{sc};
    while (scales.back() < 1) scales.push_back(std::min(1.0, scales.back() * 4));
    if (scales.size() == 1) scales.push_back(1.0);  // the coarse level is the image: refine it once more

    // The outline as an ellipse, refined from the coarse level up the pyramid to the last level
    // below full resolution (an off-axis ball's outline is one, 6% longer than wide at 20 deg:
    // 20 px on a 600-px ball, beyond a circle's search band). Each level's band covers the
    // previous level's error.
    Ellipse shape = scored[chosen].shape;
    double last_scale = sc;
    auto refine_on_level = [&](const cv::Mat& img, Ellipse& e, double band) {
        const LinearImage lin(img, o.response);
        bool ok = false;
        for (int pass = 0; pass < 5; ++pass) {
            const double r = std::sqrt(e.a * e.b);
            const int n = samples_for(r);
            std::vector<cv::Point2d> pts;
            // Wide: the strongest edge (Outermost would take background edges outside the
            // ball); narrow: the outermost strong one (the rim, not the mirrored detail inside).
            if (pass == 0)
                for (const StrongEdge& x : outline_edges(lin, ellipse_outline(e, n), ellipse_normals(e, n), band, img.cols, img.rows))
                    pts.push_back(x.point);
            else
                for (const RimEdge& x : find_rim_edges(lin, ellipse_outline(e, n), rim_band(r))) pts.push_back(x.point);
            Ellipse fitted = e;
            const RobustFit g = fit_ellipse(pts, nullptr, fitted, 0.3);
            if (!g.ok || fitted.b < 0.7 * e.b || fitted.a > 1.3 * e.a) break;
            const double moved = cv::norm(fitted.centre - e.centre) + std::fabs(fitted.a - e.a) + std::fabs(fitted.b - e.b);
            e = fitted;
            ok = true;
            if (pass > 0 && moved < 0.02) break;
        }
        return ok;
    };
    // Mirrored detail inside the ball (a roof line, the horizon) can be a stronger edge than
    // the rim: measure_rim's outermost circle that nearly as many directions support, within
    // 10% of the candidate, is the rim; then the ellipse on the outermost edges around it. On a
    // level where the ball has at least kMinRimRadiusPx of radius (a small ball's coarse level
    // blurs a thin bright rim into the mirrored detail next to it), below full resolution.
    size_t km = 0;
    while (km + 2 < scales.size() && std::sqrt(shape.a * shape.b) * scales[km] < kMinRimRadiusPx) ++km;
    for (size_t k = 0; k < km; ++k) {
        // The levels below it only refine the outline, each band covering the last level's error.
        const double s = scales[k];
        Ellipse e = scaled(shape, s);
        if (k > 0 && refine_on_level(level_image(s), e, std::min(29.0, 2.5 * s / scales[k - 1] + 1))) shape = scaled(e, 1 / s);
    }
    {
        const double s = scales[km];
        const cv::Mat level = km == 0 ? coarse : level_image(s);
        Ellipse e = scaled(shape, s);
        const double r = std::sqrt(e.a * e.b);
        const CameraModel vc = virtual_camera(e, level.cols, level.rows);
        RimOptions rc;
        rc.samples = std::clamp(samples_for(r), 96, 720);
        rc.band_px = std::clamp(0.1 * r, km == 0 ? 3.0 : 2.5 * s / scales[0] + 1, 29.0);
        rc.radius_band_px = rc.band_px;
        rc.fit_depth = true;
        rc.min_inlier_fraction = 0.3;
        rc.max_rms_px = std::max(1.5, 0.01 * r);
        Vec3 S;
        double band = rc.band_px;
        if (sphere_for_outline(vc, e.centre, r, S)) {
            const RimMeasurement mc = measure_rim(vc, LinearImage(level, o.response), S, 1.0, rc);
            const SphereOutline so = mc.ok ? sphere_outline(vc, mc.center_c, 1.0, 96) : SphereOutline();
            if (so.valid) {
                const double k = so.radius_px / r;
                e = {so.outline_center_px, e.a * k, e.b * k, e.angle};
                band = 2;
            }
        }
        if (refine_on_level(level, e, band)) {
            shape = scaled(e, 1 / s);
            last_scale = s;
        }
    }
    for (size_t k = km + 1; k + 1 < scales.size(); ++k) {
        const double s = scales[k];
        Ellipse e = scaled(shape, s);
        if (!refine_on_level(level_image(s), e, std::min(29.0, 2.5 * s / scales[k - 1] + 1)))
            break;  // the full resolution's wider band takes over from the last level that fitted
        shape = scaled(e, 1 / s);
        last_scale = s;
    }
    const BallCircle best{shape.centre.x, shape.centre.y, std::sqrt(shape.a * shape.b)};

    // Full resolution: the rim measured by the sphere stage (measure_rim: polarity-free edges,
    // the outermost circle most directions support, occluded arcs left out), through the camera
    // or, with none, through the virtual pinhole that explains the ellipse (virtual_camera).
    const LinearImage lin(rgb8, o.response);
    const CameraModel& cam = camera ? *camera : virtual_camera(shape, W, H);
    RimOptions ro;
    ro.samples = std::clamp(samples_for(best.r), 96, 720);
    ro.band_px = std::clamp(2.5 / last_scale + 1, 4.0, 40.0);
    if (o.given) ro.band_px = std::max(ro.band_px, 6.0);  // a click a few pixels off
    ro.radius_band_px = ro.band_px;
    ro.fit_depth = true;
    ro.min_inlier_fraction = 0.3;
    ro.max_rms_px = std::max(1.5, 0.01 * best.r);
    RimMeasurement m;
    {
        Vec3 S;
        if (!sphere_for_outline(cam, cv::Point2d(best.cx, best.cy), best.r, S)) {
            res.why = "the coarse circle is not in front of the camera";
            return res;
        }
        m = measure_rim(cam, lin, S, 1.0, ro);
    }
    if (camera) {
        if (!m.ok) {
            res.why = "rim not measured at full resolution: " + m.why;
            return res;
        }
        const SphereOutline so = sphere_outline(cam, m.center_c, 1.0, 360);
        if (!so.valid) {
            res.why = "the fitted sphere is not in front of the camera";
            return res;
        }
        for (const RimEdge& e : m.edges) res.edges_px.push_back(e.point);
        res.edges = static_cast<int>(res.edges_px.size());
        res.edge_inlier = m.inlier;
        res.inliers = m.inliers;
        res.rim_rms_px = m.rms_px;
        // The exact outline: the tangent cone through the lens model.
        res.axis_c = normalized(m.center_c);
        res.angular_radius_rad = std::asin(std::min(1.0, 1.0 / cv::norm(m.center_c)));
        res.centre_px = so.outline_center_px;
        res.radius_px = so.radius_px;
        res.outline_px = so.outline_px;
    } else {
        // No camera: the imaged outline is an ellipse off-axis (an unknown lens's perspective).
        // Two starts, each fitted then to the outermost strong edges around it in a shrinking
        // band: the rim points measure_rim kept (its virtual pinhole's outline is close to the
        // ellipse, not exact), and the pyramid's ellipse refined on the full image; the one
        // that most rim points lie on (within 0.75 px) is the outline.
        auto narrow = [&](Ellipse& e, RobustFit& g, std::vector<cv::Point2d>& pts) {
            for (double band : {3.0, 2.0, rim_band(e.b)}) {
                std::vector<cv::Point2d> q;
                for (const RimEdge& r : find_rim_edges(lin, ellipse_outline(e, ro.samples), band)) q.push_back(r.point);
                Ellipse next = e;
                const RobustFit h = fit_ellipse(q, nullptr, next, 0.3);
                if (!h.ok || next.a > 1.3 * e.a || next.b < 0.75 * e.b) break;  // keep the last good ellipse
                e = next, g = h, pts = q;
            }
        };
        auto on_outline = [&](const Ellipse& e) {
            int close = 0;
            for (const RimEdge& r : find_rim_edges(lin, ellipse_outline(e, ro.samples), rim_band(e.b)))
                close += std::fabs(ellipse_distance(e, r.point)) < 0.75;
            return close;
        };
        struct Start {
            Ellipse e;
            RobustFit g;
            std::vector<cv::Point2d> pts;
            int close = -1;
        };
        std::vector<Start> starts;
        if (m.ok) {
            Start st{shape, {}, {}};
            for (const RimEdge& r : m.edges) st.pts.push_back(r.point);
            st.g = fit_ellipse(st.pts, &m.inlier, st.e, 0.3);
            if (st.g.ok) starts.push_back(st);
        }
        {
            Start st{shape, {}, {}};
            if (refine_on_level(rgb8, st.e, std::clamp(2.5 / last_scale + 1, 3.0, 29.0))) {
                for (const RimEdge& r : find_rim_edges(lin, ellipse_outline(st.e, ro.samples), rim_band(st.e.b))) st.pts.push_back(r.point);
                st.g = fit_ellipse(st.pts, nullptr, st.e, 0.3);
                if (st.g.ok) starts.push_back(st);
            }
        }
        if (starts.empty()) {
            res.why = m.ok ? "the rim points do not fit an ellipse" : "rim not measured at full resolution: " + m.why;
            return res;
        }
        for (Start& st : starts) {
            narrow(st.e, st.g, st.pts);
            st.close = on_outline(st.e);
        }
        const Start& won = *std::max_element(starts.begin(), starts.end(), [](const Start& x, const Start& y) { return x.close < y.close; });
        Ellipse e = won.e;
        RobustFit g = won.g;
        std::vector<cv::Point2d> pts = won.pts;
        // The ellipse's two more parameters only where the rim shows them: its inliers' squared
        // distances must fall below a circle's through them by far more than their noise
        // would (an F test of 2 parameters, kEllipseSignificance), else the circle (a small
        // ball's few points, a stand's edge, let an ellipse follow the noise).
        {
            std::vector<cv::Point2d> in;
            for (size_t k = 0; k < pts.size(); ++k)
                if (g.inlier[k]) in.push_back(pts[k]);
            BallCircle c{e.centre.x, e.centre.y, std::sqrt(e.a * e.b)};
            const RobustFit circle = fit_circle(in, c, 0.3);
            double ss_c = 0;
            for (const cv::Point2d& q : in) ss_c += std::pow(std::hypot(q.x - c.cx, q.y - c.cy) - c.r, 2);
            const double ss_e = g.rms * g.rms * g.inliers, dof = std::max(1, g.inliers - 5);
            if (circle.ok && (ss_c - ss_e) / 2 < kEllipseSignificance * ss_e / dof) e = {cv::Point2d(c.cx, c.cy), c.r, c.r, 0};
        }
        res.centre_px = e.centre;
        res.radius_px = std::sqrt(e.a * e.b);
        res.rim_rms_px = g.rms;
        res.edges = static_cast<int>(pts.size());
        res.edges_px = pts;
        res.edge_inlier = g.inlier;
        res.inliers = g.inliers;
        res.outline_px = ellipse_outline(e, 360);
    }
    const int samples = ro.samples;
    if (res.inliers < std::max(12, samples / 4)) {
        res.why = "only " + std::to_string(res.inliers) + " rim edges fit the outline (of " + std::to_string(samples) + " searched)";
        return res;
    }
    if (res.rim_rms_px > std::max(1.5, 0.01 * res.radius_px)) {
        res.why = "the rim edges scatter by " + std::to_string(res.rim_rms_px) + " px around the fitted outline";
        return res;
    }
    res.found = true;
    return res;
}

}  // namespace pt
