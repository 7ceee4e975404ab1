#include "sphere/sphere.hpp"
#include "core/edge_search.hpp"
#include "core/error.hpp"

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

struct FitResult {
    Vec3 S;
    std::vector<uint8_t> inlier;
    int inliers = 0;
    double rms_px = 0;
    bool ok = false;
};

// Gauss-Newton with robust weights on the signed normal distances of the edges to the
// outline projected from centre S; central differences through the model. The centre moves
// across the line of sight (2 parameters) and, with fit_depth, along it (3).
FitResult fit_center(const CameraModel& camera, const Vec3& S0, double r, const Vec3& hint, int n,
                     const std::vector<RimEdge>& edges, int iterations, bool fit_depth) {
    FitResult out;
    out.S = S0;
    const double distance = cv::norm(S0);
    const int np = fit_depth ? 3 : 2;
    const size_t m = edges.size();
    std::vector<cv::Point2d> o;
    auto distances = [&](const Vec3& S, std::vector<double>& d) {
        if (!project_outline(camera, S, r, hint, n, o)) return false;
        const std::vector<cv::Point2d> normals = outward_normals(o);
        d.resize(m);
        for (size_t k = 0; k < m; ++k) d[k] = normals[edges[k].index].dot(o[edges[k].index] - edges[k].point);
        return true;
    };
    std::vector<double> res, rp, rm, w(m);
    std::vector<cv::Vec3d> J(m, cv::Vec3d(0, 0, 0));
    if (!distances(out.S, res)) return out;
    double sigma = 1;
    for (int it = 0; it < iterations; ++it) {
        // Scale from the MAD, floored at a tenth of a pixel (noise-free frames have MAD ~ 0).
        std::vector<double> a(m);
        for (size_t k = 0; k < m; ++k) a[k] = std::fabs(res[k]);
        sigma = std::max(0.1, 1.4826 * median_of(a));
        for (size_t k = 0; k < m; ++k) {
            const double u = res[k] / sigma;
            if (it < 3) {
                w[k] = std::fabs(u) <= 1.345 ? 1.0 : 1.345 / std::fabs(u);  // Huber first: convex
            } else {
                const double v = u / 4.685;  // then Tukey: outliers get weight 0
                w[k] = std::fabs(v) < 1 ? (1 - v * v) * (1 - v * v) : 0.0;
            }
        }
        Vec3 basis[3];
        basis[2] = normalized(out.S);
        perpendicular_basis(basis[2], hint, basis[0], basis[1]);
        const double h = 1e-6 * distance;
        for (int j = 0; j < np; ++j) {
            if (!distances(out.S + basis[j] * h, rp) || !distances(out.S - basis[j] * h, rm)) return out;
            for (size_t k = 0; k < m; ++k) J[k][j] = (rp[k] - rm[k]) / (2 * h);
        }
        cv::Matx33d A = cv::Matx33d::zeros();
        cv::Vec3d g(0, 0, 0);
        for (size_t k = 0; k < m; ++k) {
            A += w[k] * (J[k] * J[k].t());
            g += w[k] * res[k] * J[k];
        }
        if (!fit_depth) A(2, 2) = 1;  // the unused parameter: zero step
        cv::Vec3d step;
        if (!cv::solve(A, -g, step, cv::DECOMP_CHOLESKY)) return out;
        Vec3 S = out.S + basis[0] * step[0] + basis[1] * step[1] + basis[2] * step[2];
        if (!fit_depth) S = normalized(S) * distance;
        out.S = S;
        if (!distances(out.S, res)) return out;
        if (cv::norm(step) < 1e-9 * distance && it >= 3) break;
    }
    double ss = 0;
    int count = 0;
    out.inlier.assign(m, 0);
    for (size_t k = 0; k < m; ++k)
        if (std::fabs(res[k]) < 3 * sigma) ss += res[k] * res[k], ++count, out.inlier[k] = 1;
    out.inliers = count;
    out.rms_px = count ? std::sqrt(ss / count) : 0;
    out.ok = std::isfinite(out.S[0]) && std::isfinite(out.S[1]) && std::isfinite(out.S[2]);
    return out;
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

void SphereOptions::validate() const {
    require(samples >= 8 && samples <= 4096, "sphere.samples: must be 8..4096");
    require(search_px >= 1 && search_px <= 200, "sphere.search_px: must be in [1, 200]");
    require(second_search_px >= 0 && second_search_px <= 200, "sphere.second_search_px: must be in [0, 200] (0: one pass)");
    require(iterations >= 1 && iterations <= 100, "sphere.iterations: must be 1..100");
    require(min_edge_points >= 4, "sphere.min_edge_points: must be >= 4");
    require(min_edge_fraction >= 0 && min_edge_fraction <= 1, "sphere.min_edge_fraction: must be in [0, 1]");
    require(max_correction_radii > 0, "sphere.max_correction_radii: must be > 0");
    require(max_rms_px > 0, "sphere.max_rms_px: must be > 0");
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
    const LinearImage img(frame, options.response);
    const Vec3 hint(1, 0, 0);  // the camera x axis: never near a visible centre direction
    const int need = std::max(options.min_edge_points, static_cast<int>(std::ceil(options.min_edge_fraction * options.samples)));
    Vec3 S = res.center_c;
    std::vector<cv::Point2d> outline = res.outline.outline_px;
    FitResult fit;
    const int passes = options.second_search_px > 0 ? 2 : 1;
    for (int pass = 0; pass < passes; ++pass) {
        const std::vector<RimEdge> edges = find_rim_edges(img, outline, pass == 0 ? options.search_px : options.second_search_px);
        res.edge_points = static_cast<int>(edges.size());
        if (static_cast<int>(edges.size()) < need) {
            res.fit = SphereFit::TooFewEdges;
            return res;
        }
        fit = fit_center(camera, S, r, hint, options.samples, edges, options.iterations, options.fit_depth);
        res.edges_px.clear();
        for (const RimEdge& e : edges) res.edges_px.push_back(e.point);
        res.edge_inlier = fit.inlier;
        res.inliers = fit.inliers;
        res.fit_rms_px = fit.rms_px;
        if (!fit.ok || !project_outline(camera, fit.S, r, hint, options.samples, outline)) {
            res.fit = SphereFit::PoorFit;
            return res;
        }
        S = fit.S;
    }
    res.correction_m = cv::norm(S - res.predicted_center_c);
    if (fit.inliers < need) res.fit = SphereFit::TooFewEdges;
    else if (res.correction_m > options.max_correction_radii * r) res.fit = SphereFit::CorrectionTooLarge;
    else if (fit.rms_px > options.max_rms_px) res.fit = SphereFit::PoorFit;
    else res.fit = SphereFit::Refined;
    if (res.fit != SphereFit::Refined) return res;
    res.refined = true;
    res.center_c = S;
    res.outline = sphere_outline(camera, S, r, options.samples);
    return res;
}

}  // namespace pt
