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

std::vector<cv::Point2d> circle_outline(const BallCircle& c, int n) {
    std::vector<cv::Point2d> p(n);
    for (int i = 0; i < n; ++i) {
        const double a = 2 * kPi * i / n;
        p[i] = cv::Point2d(c.cx + c.r * std::cos(a), c.cy + c.r * std::sin(a));
    }
    return p;
}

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

void tangent_basis(const Vec3& a, Vec3& e1, Vec3& e2) {
    e1 = normalized(std::fabs(a[0]) < 0.9 ? Vec3(1, 0, 0).cross(a) : Vec3(0, 1, 0).cross(a));
    e2 = a.cross(e1);
}

// The cone of rays tangent to the ball: axis and half angle, through the unprojected edge
// rays, angular residual (scaled by the focal length to pixels for the weights and the RMS).
RobustFit fit_cone(const std::vector<Vec3>& rays, double focal_px, Vec3& axis, double& alpha) {
    RobustFit f;
    const size_t n = rays.size();
    if (n < 5) return f;
    std::vector<double> e(n);
    for (int it = 0; it < 20; ++it) {
        for (size_t i = 0; i < n; ++i) e[i] = (angle_between(rays[i], axis) - alpha) * focal_px;
        const double scale = mad_scale(e, 0.1);
        Vec3 e1, e2;
        tangent_basis(axis, e1, e2);
        cv::Matx33d A = cv::Matx33d::zeros();
        cv::Vec3d b(0, 0, 0);
        for (size_t i = 0; i < n; ++i) {
            const double s = std::max(1e-9, std::sin(angle_between(rays[i], axis)));
            const cv::Vec3d J(-rays[i].dot(e1) / s * focal_px, -rays[i].dot(e2) / s * focal_px, -focal_px);
            const double w = robust_weight(e[i], scale, it >= 4);
            A += w * J * J.t();
            b += w * J * e[i];
        }
        cv::Vec3d step;
        if (!cv::solve(A, -b, step, cv::DECOMP_CHOLESKY)) return f;
        axis = normalized(axis + e1 * step[0] + e2 * step[1]);
        alpha += step[2];
        if (!(alpha > 0 && alpha < kPi / 2)) return f;
        if (cv::norm(step) < 1e-10) break;
    }
    for (size_t i = 0; i < n; ++i) e[i] = (angle_between(rays[i], axis) - alpha) * focal_px;
    return classified(e, 0.1);
}

struct StrongEdge {
    cv::Point2d point;
    double strength;
};

// The strongest colour edge across a circle at n points, within +-range px of it.
// The window shrinks near the image's border, so a crop's rim a few pixels from it is searched.
std::vector<StrongEdge> circle_edges(const LinearImage& lin, const BallCircle& c, int n, double range, int width, int height) {
    std::vector<StrongEdge> out;
    for (int i = 0; i < n; ++i) {
        const double a = 2 * kPi * i / n;
        const cv::Point2d nrm(std::cos(a), std::sin(a));
        const cv::Point2d p(c.cx + c.r * nrm.x, c.cy + c.r * nrm.y);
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

// The outermost strong edge's search band: narrow on small balls, whose surroundings crowd the rim.
double rim_band(double r) { return std::clamp(0.04 * r, 1.5, 3.0); }

// What the strongest edge of a window reads where there is no ball: the median over random
// windows of the image, the unit in which a rim's contrast is scored.
double clutter_strength(const LinearImage& lin, int width, int height, double range) {
    cv::RNG rng(7);
    std::vector<double> s;
    for (int k = 0; k < 400; ++k) {
        const double a = rng.uniform(0.0, 2 * kPi);
        const cv::Point2d p(rng.uniform(range + 2, width - range - 2), rng.uniform(range + 2, height - range - 2));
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

std::vector<cv::Vec3f> hough(const cv::Mat& rgb8, double min_radius_frac, int accumulator_threshold) {
    const cv::Mat g = grey_of(rgb8);
    const int min_r = std::max(3, static_cast<int>(min_radius_frac * rgb8.cols));
    const int max_r = static_cast<int>(0.55 * std::min(rgb8.cols, rgb8.rows));
    std::vector<cv::Vec3f> circles;
    cv::HoughCircles(g, circles, cv::HOUGH_GRADIENT, 1, 2.0 * min_r, 120, accumulator_threshold, min_r, max_r);
    return circles;
}

}  // namespace

BallCircle hough_circle(const cv::Mat& rgb8, double min_radius_frac) {
    require(rgb8.type() == CV_8UC3 && !rgb8.empty(), "image: must be 8-bit RGB");
    const std::vector<cv::Vec3f> c = hough(rgb8, min_radius_frac, 30);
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
    // The pyramid's levels, coarse to full: x4 apart so each pass starts within ~1 px.
    std::vector<double> scales{s0};
    while (scales.back() < 1) scales.push_back(std::min(1.0, scales.back() * 4));
    if (scales.size() == 1) scales.push_back(1.0);  // the coarse level is the image: refine it once more
    auto level_image = [&](double s) {
        if (s >= 1) return rgb8;
        cv::Mat m;
        cv::resize(rgb8, m, cv::Size(), s, s, cv::INTER_AREA);
        return m;
    };
    // Pixel centres at integers: a level of scale s maps x to (x + 0.5) s - 0.5.
    auto to_level = [](const BallCircle& c, double s) { return BallCircle{(c.cx + 0.5) * s - 0.5, (c.cy + 0.5) * s - 0.5, c.r * s}; };
    auto from_level = [](const BallCircle& c, double s) { return BallCircle{(c.cx + 0.5) / s - 0.5, (c.cy + 0.5) / s - 0.5, c.r / s}; };

    BallCircle best;
    double best_score = -1;
    cv::Mat coarse = level_image(s0);
    std::vector<std::pair<BallCircle, double>> scored;
    {
        const LinearImage lin(coarse, o.response);
        std::vector<BallCircle> candidates;
        if (o.given) {
            candidates.push_back(to_level(*o.given, s0));
        } else {
            for (const cv::Vec3f& c : hough(coarse, o.min_radius_frac, 20)) {
                candidates.push_back({c[0], c[1], c[2]});
                if (static_cast<int>(candidates.size()) >= o.max_candidates) break;
            }
            // A crop that the ball nearly fills: Hough's accumulator misses circles that touch the frame.
            const double m = 0.5 * std::min(coarse.cols, coarse.rows);
            candidates.push_back({0.5 * (coarse.cols - 1), 0.5 * (coarse.rows - 1), 0.95 * m});
            candidates.push_back({0.5 * (coarse.cols - 1), 0.5 * (coarse.rows - 1), 0.8 * m});
        }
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
            double score = 0;
            for (size_t k = 0; k < pts.size(); ++k)
                if (std::fabs(std::hypot(pts[k].x - fitted.cx, pts[k].y - fitted.cy) - fitted.r) < 1.0)
                    score += std::min(1.0, strength[k] / (3 * clutter));
            scored.push_back({fitted, score / n});
        };
        for (const BallCircle& c : candidates) score_candidate(c);
        // The mirrored horizon (room against table) draws a circle inside the ball that can
        // score as well as the rim, and Hough often proposes only it: the best candidates are
        // also tried grown, toward a rim outside them.
        std::vector<std::pair<BallCircle, double>> ranked = scored;
        std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
        for (size_t k = 0; k < ranked.size() && k < 3; ++k)
            for (double g : {1.1, 1.2, 1.3, 1.45})
                score_candidate({ranked[k].first.cx, ranked[k].first.cy, ranked[k].first.r * g});
    }
    // Of the good candidates, the outermost one containing the best is the ball.
    for (const auto& [c, score] : scored)
        if (score > best_score) best_score = score, best = c;
    const BallCircle top = best;
    for (const auto& [c, score] : scored)
        if (score >= 0.75 * best_score && c.r > best.r && std::hypot(c.cx - top.cx, c.cy - top.cy) + top.r <= 1.1 * c.r + 2 &&
            c.r < 1.6 * top.r)
            best = c;
    if (best_score < 0.2) {
        res.why = o.given ? "no circular rim near the given circle" : "no circular rim found";
        return res;
    }
    best = from_level(best, s0);

    // Up the pyramid: each level's search band covers the previous level's error.
    RobustFit f;
    std::vector<cv::Point2d> pts;
    for (size_t k = 1; k < scales.size(); ++k) {
        const double s = scales[k];
        const cv::Mat img = k + 1 == scales.size() ? rgb8 : level_image(s);
        const LinearImage lin(img, o.response);
        BallCircle c = to_level(best, s);
        const double band = std::min(29.0, 2.5 * s / scales[k - 1] + 1);
        for (int pass = 0; pass < 5; ++pass) {
            pts.clear();
            // Wide: the strongest edge (Outermost would take background edges outside the
            // ball); narrow: the outermost strong one (the rim, not the mirrored detail inside).
            if (pass == 0)
                for (const StrongEdge& e : circle_edges(lin, c, samples_for(c.r), band, img.cols, img.rows)) pts.push_back(e.point);
            else
                for (const RimEdge& e : find_rim_edges(lin, circle_outline(c, samples_for(c.r)), rim_band(c.r))) pts.push_back(e.point);
            BallCircle fitted = c;
            RobustFit g = fit_circle(pts, fitted, 0.3);
            if (!g.ok) break;
            const double moved = std::hypot(fitted.cx - c.cx, fitted.cy - c.cy) + std::fabs(fitted.r - c.r);
            c = fitted;
            f = g;
            if (pass > 0 && moved < 0.02) break;
        }
        best = from_level(c, s);
    }
    if (!f.ok) {
        res.why = "too few rim edges at full resolution";
        return res;
    }
    res.centre_px = cv::Point2d(best.cx, best.cy);
    res.radius_px = best.r;
    res.rim_rms_px = f.rms;
    res.edges = static_cast<int>(pts.size());
    res.inliers = f.inliers;
    res.edges_px = pts;
    res.edge_inlier = f.inlier;
    res.outline_px = circle_outline(best, 360);

    if (camera) {
        // The exact outline: the tangent cone through the lens model, refined on the rim.
        std::vector<cv::Point2d> q = pts;
        Vec3 axis = camera->unproject(res.centre_px);
        double alpha = 0;
        std::vector<Vec3> rays(q.size());
        camera->unproject(q.data(), q.size(), rays.data());
        for (const Vec3& r : rays) alpha += angle_between(r, axis) / rays.size();
        RobustFit g = fit_cone(rays, camera->focal_length_px(), axis, alpha);
        if (g.ok) {
            const SphereOutline so = sphere_outline(*camera, axis, std::sin(alpha), samples_for(best.r));
            if (so.valid) {
                const LinearImage lin(rgb8, o.response);
                q.clear();
                for (const RimEdge& e : find_rim_edges(lin, so.outline_px, rim_band(best.r))) q.push_back(e.point);
                rays.resize(q.size());
                camera->unproject(q.data(), q.size(), rays.data());
                RobustFit h = fit_cone(rays, camera->focal_length_px(), axis, alpha);
                if (h.ok) g = h;
                else q = pts;
            }
        }
        if (!g.ok) {
            res.why = "the rim does not fit the outline of a sphere through this camera";
            return res;
        }
        const SphereOutline so = sphere_outline(*camera, axis, std::sin(alpha), 360);
        if (!so.valid) {
            res.why = "the fitted sphere is not in front of the camera";
            return res;
        }
        res.axis_c = axis;
        res.angular_radius_rad = alpha;
        res.centre_px = so.outline_center_px;
        res.radius_px = so.radius_px;
        res.rim_rms_px = g.rms;
        res.edges = static_cast<int>(q.size());
        res.inliers = g.inliers;
        res.edges_px = q;
        res.edge_inlier = g.inlier;
        res.outline_px = so.outline_px;
    }
    const int samples = samples_for(res.radius_px);
    if (res.inliers < std::max(12, samples / 4)) {
        res.why = "only " + std::to_string(res.inliers) + " rim edges fit a circle (of " + std::to_string(samples) + " searched)";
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
