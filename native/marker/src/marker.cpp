#include "marker/marker.hpp"
#include "core/edge_search.hpp"
#include "core/error.hpp"
#include "marker/tag_family.hpp"

extern "C" {
#include <apriltag/common/zarray.h>
}
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <functional>
#include <cmath>
#include <limits>

namespace pt {
namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Mat3 rodrigues(const Vec3& w) {
    Mat3 R;
    cv::Rodrigues(w, R);
    return R;
}

Vec3 rodrigues(const Mat3& R) {
    Vec3 w;
    cv::Rodrigues(R, w);
    return w;
}

// Residuals (projected - observed), 2 per point.
void residuals(const CameraModel& camera, const Vec3* X, const cv::Point2d* q, size_t n, const Pose& pose, double* r) {
    Vec3 xc[16];
    cv::Point2d p[16];
    for (size_t k = 0; k < n; k += 16) {
        const size_t m = std::min<size_t>(16, n - k);
        for (size_t i = 0; i < m; ++i) xc[i] = pose.to_camera(X[k + i]);
        camera.project(xc, m, p);
        for (size_t i = 0; i < m; ++i) {
            r[2 * (k + i)] = p[i].x - q[k + i].x;
            r[2 * (k + i) + 1] = p[i].y - q[k + i].y;
        }
    }
}

// The pose moved by a 6-vector: rotation increment (left, camera frame) then translation.
Pose perturbed(const Pose& p, const double* d) {
    Pose out;
    out.R = rodrigues(Vec3(d[0], d[1], d[2])) * p.R;
    out.t = p.t + Vec3(d[3], d[4], d[5]);
    return out;
}

}  // namespace

std::array<Vec3, 4> marker_corners_m(double s) {
    const double h = 0.5 * s;
    return {Vec3(-h, -h, 0), Vec3(h, -h, 0), Vec3(h, h, 0), Vec3(-h, h, 0)};
}

void MarkerOptions::validate() const {
    require(decimation >= 1 && decimation <= 16, "marker.decimation: must be in [1, 16]");
    require(sigma >= 0 && sigma <= 10, "marker.sigma: must be in [0, 10] pixels");
    require(threads >= 1 && threads <= 64, "marker.threads: must be 1..64");
    require(decode_sharpening >= 0 && decode_sharpening <= 10, "marker.decode_sharpening: must be in [0, 10]");
    require(max_hamming >= 0 && max_hamming <= 2, "marker.max_hamming: must be 0..2");
    require(roi_margin >= 0 && roi_margin <= 10, "marker.roi_margin: must be in [0, 10]");
    require(roi_min_margin_px >= 0, "marker.roi_min_margin_px: must be >= 0");
    require(roi_max_fraction > 0 && roi_max_fraction <= 1, "marker.roi_max_fraction: must be in (0, 1]");
    require(refine_iterations >= 0 && refine_iterations <= 100, "marker.refine_iterations: must be 0..100");
    require(edge_samples >= 2 && edge_samples <= 64, "marker.edge_samples: must be 2..64");
    require(edge_search_px >= 1 && edge_search_px <= 20, "marker.edge_search_px: must be in [1, 20]");
    require(smoothing_alpha > 0 && smoothing_alpha <= 1, "marker.smoothing_alpha: must be in (0, 1]");
    require(reset_translation_m > 0 && reset_rotation_deg > 0, "marker.reset_translation_m, reset_rotation_deg: must be > 0");
}

double rotation_error_deg(const Mat3& a, const Mat3& b) { return rad2deg(cv::norm(rodrigues(Mat3(a.t() * b)))); }

double reprojection_rms(const CameraModel& camera, const Vec3* X, const cv::Point2d* q, size_t n, const Pose& pose) {
    std::vector<double> r(2 * n);
    residuals(camera, X, q, n, pose, r.data());
    double s = 0;
    for (double v : r) s += v * v;
    return std::sqrt(s / static_cast<double>(n));
}

// Levenberg-Marquardt on the 6 pose parameters for m residuals f(pose); central-difference
// Jacobian (projections through the lens model are smooth and cheap). Returns the final
// sum of squares.
double minimise_pose(const std::function<bool(const Pose&, double*)>& f, size_t m, Pose& pose, int iterations) {
    std::vector<double> r(m), rp(m), rm(m), J(m * 6);
    auto cost_of = [&](const Pose& p, std::vector<double>& out) {
        if (!f(p, out.data())) return std::numeric_limits<double>::infinity();
        double c = 0;
        for (double v : out) c += v * v;
        return c;
    };
    double cost = cost_of(pose, r);
    if (!std::isfinite(cost)) return cost;
    double lambda = 1e-6;
    for (int it = 0; it < iterations; ++it) {
        const double h[6] = {1e-6, 1e-6, 1e-6, 1e-7, 1e-7, 1e-7};
        for (int j = 0; j < 6; ++j) {
            double d[6] = {0, 0, 0, 0, 0, 0};
            d[j] = h[j];
            cost_of(perturbed(pose, d), rp);
            d[j] = -h[j];
            cost_of(perturbed(pose, d), rm);
            for (size_t i = 0; i < m; ++i) J[i * 6 + j] = (rp[i] - rm[i]) / (2 * h[j]);
        }
        cv::Matx66d A = cv::Matx66d::zeros();
        cv::Vec6d g(0, 0, 0, 0, 0, 0);
        for (size_t i = 0; i < m; ++i)
            for (int a = 0; a < 6; ++a) {
                g[a] += J[i * 6 + a] * r[i];
                for (int b = 0; b < 6; ++b) A(a, b) += J[i * 6 + a] * J[i * 6 + b];
            }
        bool improved = false, converged = false;
        for (int tries = 0; tries < 8 && !improved; ++tries) {
            cv::Matx66d Ad = A;
            for (int a = 0; a < 6; ++a) Ad(a, a) += lambda * (A(a, a) + 1e-12);
            cv::Vec6d step;
            if (!cv::solve(Ad, -g, step, cv::DECOMP_CHOLESKY)) break;
            const Pose candidate = perturbed(pose, step.val);
            const double c = cost_of(candidate, rp);
            if (std::isfinite(c) && c <= cost) {
                converged = cost - c < 1e-14 + 1e-12 * cost;
                pose = candidate;
                r.swap(rp);
                cost = c;
                lambda = std::max(1e-9, lambda * 0.1);
                improved = true;
            } else {
                lambda *= 10;
            }
        }
        if (!improved || converged) break;
    }
    return cost;
}

double refine_pose(const CameraModel& camera, const Vec3* X, const cv::Point2d* q, size_t n, Pose& pose, int iterations) {
    require(n >= 3, "refine_pose: needs at least 3 points");
    const double cost = minimise_pose(
        [&](const Pose& p, double* r) {
            residuals(camera, X, q, n, p, r);
            return true;
        },
        2 * n, pose, iterations);
    return std::sqrt(cost / static_cast<double>(n));
}

std::array<double, 4> straight_edge_corner_bias_px(const CameraModel& camera, const Pose& pose, double size_m) {
    std::array<double, 4> bias{0, 0, 0, 0};
    if (camera.lensmodel() == "LENSMODEL_PINHOLE") return bias;
    const std::array<Vec3, 4> X = marker_corners_m(size_m);
    // Each edge's total-least-squares line through its projected points (libapriltag fits
    // the boundary's pixels so), as a point on it and its direction.
    constexpr int kSamples = 33;
    std::array<cv::Point2d, 4> point, direction, corner;
    for (int j = 0; j < 4; ++j) {
        std::array<Vec3, kSamples> P;
        for (int k = 0; k < kSamples; ++k) {
            P[k] = pose.to_camera(X[j] + (X[(j + 1) % 4] - X[j]) * (k / (kSamples - 1.0)));
            if (!(P[k][2] > 0)) return bias;
        }
        std::array<cv::Point2d, kSamples> q;
        camera.project(P.data(), kSamples, q.data());
        corner[j] = q[0];
        cv::Point2d mean(0, 0);
        for (const cv::Point2d& p : q) mean += p * (1.0 / kSamples);
        double sxx = 0, sxy = 0, syy = 0;
        for (const cv::Point2d& p : q) {
            const cv::Point2d d = p - mean;
            sxx += d.x * d.x, sxy += d.x * d.y, syy += d.y * d.y;
        }
        const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);  // the principal axis
        point[j] = mean;
        direction[j] = cv::Point2d(std::cos(angle), std::sin(angle));
    }
    // Corner j is where edge j-1 (from corner j-1 to j) meets edge j (from j to j+1).
    for (int j = 0; j < 4; ++j) {
        const int i = (j + 3) % 4;
        const cv::Point2d a = point[i], u = direction[i], b = point[j], v = direction[j];
        const double det = u.x * (-v.y) - u.y * (-v.x);
        if (std::fabs(det) < 1e-12) continue;  // parallel: degenerate view, no estimate
        const cv::Point2d d = b - a;
        const double s = (d.x * (-v.y) - d.y * (-v.x)) / det;
        bias[j] = cv::norm(a + u * s - corner[j]);
    }
    return bias;
}

int refine_pose_on_edges(const CameraModel& camera, const cv::Mat& frame, double size_m, const Response& response,
                         int samples_per_edge, double search_px, int iterations, Pose& pose, double* rms_px) {
    require(samples_per_edge >= 2 && samples_per_edge <= 64, "marker.edge_samples: must be 2..64");
    const LinearImage img(frame, response);
    const std::array<Vec3, 4> X = marker_corners_m(size_m);
    // Points along each edge (clear of the corners, where two edges blur together), their
    // projections and outward image normals, and the edge found along each normal, searched
    // about the edges projected at `at`.
    std::vector<Vec3> P;
    std::vector<cv::Point2d> normals, edges;
    auto search = [&](const Pose& at) {
        P.clear(), normals.clear(), edges.clear();
        int edges_used = 0;
        for (int j = 0; j < 4; ++j) {
            const Vec3 a = X[j], b = X[(j + 1) % 4];
            const Vec3 out = normalized((a + b) * 0.5);  // in the tag's plane, away from its centre
            int found = 0;
            for (int k = 0; k < samples_per_edge; ++k) {
                const Vec3 Pm = a + (b - a) * (0.15 + 0.7 * (k + 0.5) / samples_per_edge);
                const Vec3 pts[3] = {at.to_camera(Pm), at.to_camera(Pm + (b - a) * 1e-3), at.to_camera(Pm + out * 1e-3 * size_m)};
                if (pts[0][2] <= 0) continue;
                cv::Point2d q[3];
                camera.project(pts, 3, q);
                cv::Point2d t = q[1] - q[0];
                const double tl = std::hypot(t.x, t.y);
                if (!(tl > 0)) continue;
                t *= 1.0 / tl;
                cv::Point2d n(-t.y, t.x);
                if (n.dot(q[2] - q[0]) < 0) n = -n;
                EdgeHit hit;
                if (!find_edge(img, q[0], n, search_px, EdgePick::Strongest, hit)) continue;
                P.push_back(Pm);
                normals.push_back(n);
                edges.push_back(q[0] + n * hit.offset);
                ++found;
            }
            if (found >= 3) ++edges_used;
        }
        return edges_used >= 3;
    };
    std::vector<double> w;
    std::vector<Vec3> Pc;
    std::vector<cv::Point2d> q;
    auto distances = [&](const Pose& p, double* r) {
        for (size_t k = 0; k < P.size(); ++k) Pc[k] = p.to_camera(P[k]);
        camera.project(Pc.data(), P.size(), q.data());
        for (size_t k = 0; k < P.size(); ++k) r[k] = normals[k].dot(q[k] - edges[k]);
        return true;
    };
    // Three passes, each searching about the edges the last one found, so that the searches
    // end up starting on their edges: a sub-pixel peak read from samples a fraction of a pixel
    // off it is pulled toward the samples, so one pass kept part of the corners' bias (on the
    // studio, sigma 0.7 px of lens blur: the tag +0.060 % too far in one pass, +0.012 % in
    // three; Marker.EdgeRefinementHoldsTheDepthUnderLensBlur).
    constexpr int kEdgePasses = 3;
    Pose refined = pose;
    std::vector<double> r;
    for (int pass = 0; pass < kEdgePasses; ++pass) {
        if (!search(refined)) return 0;
        const size_t m = P.size();
        w.assign(m, 1.0), Pc.resize(m), q.resize(m), r.resize(m);
        // Huber weights (scale from the MAD) against edge samples spoiled by an occluder or a
        // highlight; each round re-weights and refines.
        for (int round = 0; round < 3; ++round) {
            distances(refined, r.data());
            std::vector<double> a(m);
            for (size_t k = 0; k < m; ++k) a[k] = std::fabs(r[k]);
            std::nth_element(a.begin(), a.begin() + m / 2, a.end());
            const double sigma = std::max(0.05, 1.4826 * a[m / 2]);
            for (size_t k = 0; k < m; ++k) w[k] = std::fabs(r[k]) <= 1.345 * sigma ? 1.0 : 1.345 * sigma / std::fabs(r[k]);
            minimise_pose(
                [&](const Pose& p, double* res) {
                    distances(p, res);
                    for (size_t k = 0; k < m; ++k) res[k] *= std::sqrt(w[k]);
                    return true;
                },
                m, refined, iterations);
        }
    }
    const size_t m = P.size();
    // Guard: the edges correct the corners' bias, not their detection: no corner may move by
    // 2 px or 2.5% of the tag's mean edge in pixels, whichever is more, plus the bias the
    // lens's curvature gives libapriltag's straight-line fit there. Through a fisheye far
    // off-axis its corners are 2-4 px out on a ~150-200 px tag (fisheye_test.cpp; the studio's
    // fisheye environment camera 4.0 px at one corner, past the 3.9 px the first term allows),
    // which the edges do correct.
    const std::array<double, 4> lens_bias = straight_edge_corner_bias_px(camera, pose, size_m);
    std::array<Vec3, 4> c0, c1;
    for (int i = 0; i < 4; ++i) c0[i] = pose.to_camera(X[i]), c1[i] = refined.to_camera(X[i]);
    std::array<cv::Point2d, 4> q0, q1;
    camera.project(c0.data(), 4, q0.data());
    camera.project(c1.data(), 4, q1.data());
    double perimeter = 0;
    for (int i = 0; i < 4; ++i) perimeter += cv::norm(q0[(i + 1) % 4] - q0[i]);
    const double guard_px = std::max(2.0, 0.025 * perimeter / 4);
    for (int i = 0; i < 4; ++i)
        if (!(cv::norm(q0[i] - q1[i]) < guard_px + lens_bias[i])) return 0;
    distances(refined, r.data());
    double ss = 0;
    for (double v : r) ss += v * v;
    if (rms_px) *rms_px = std::sqrt(ss / m);
    pose = refined;
    return static_cast<int>(m);
}

PoseSolution solve_marker_pose(const CameraModel& camera, const Corners& corners, double size_m, const Pose* previous,
                               int refine_iterations, double same_motion_deg) {
    require(size_m > 0, "marker.size_m: must be > 0");
    const std::array<Vec3, 4> X = marker_corners_m(size_m);
    // Distortion removed through the model: normalized coordinates x/z, y/z of each ray.
    std::array<Vec3, 4> rays;
    camera.unproject(corners.data(), 4, rays.data());
    std::vector<cv::Point2d> normalized_px(4);
    for (int i = 0; i < 4; ++i) {
        if (!(rays[i][2] > 1e-9)) fail(Status::NotFound, "marker pose: a corner's ray points behind the camera");
        normalized_px[i] = {rays[i][0] / rays[i][2], rays[i][1] / rays[i][2]};
    }
    std::vector<cv::Point3d> object(X.begin(), X.end());
    std::vector<cv::Mat> rvecs, tvecs;
    cv::solvePnPGeneric(object, normalized_px, cv::Matx33d::eye(), cv::noArray(), rvecs, tvecs, false, cv::SOLVEPNP_IPPE);

    struct Candidate {
        Pose pose;
        double rms;
    };
    std::vector<Candidate> c;
    for (size_t k = 0; k < rvecs.size(); ++k) {
        Candidate cand;
        cand.pose.R = rodrigues(Vec3(rvecs[k].ptr<double>()));
        cand.pose.t = Vec3(tvecs[k].ptr<double>());
        bool in_front = true;
        for (const Vec3& x : X) in_front = in_front && cand.pose.to_camera(x)[2] > 0;
        if (!in_front) continue;
        cand.rms = refine_pose(camera, X.data(), corners.data(), 4, cand.pose, refine_iterations);
        if (std::isfinite(cand.rms)) c.push_back(cand);
    }
    if (c.empty()) fail(Status::NotFound, "marker pose: no planar solution puts the tag in front of the camera");
    // Refinement can carry the mirrored start into the same minimum: then there is one.
    if (c.size() == 2 && rotation_error_deg(c[0].pose.R, c[1].pose.R) < 0.5) {
        if (c[1].rms < c[0].rms) std::swap(c[0], c[1]);
        c.pop_back();
    }

    size_t best = 0;
    if (c.size() == 2 && c[1].rms < c[0].rms) best = 1;
    PoseSolution out;
    if (c.size() == 2 && previous) {
        // The previous pose decides only when this is plausibly the same motion (the nearer
        // solution within same_motion_deg of it) and the nearer one does not fit the corners
        // clearly worse; otherwise the previous pose belongs to another view (a folder of
        // unrelated frames, a cut) or is stale, and the image decides.
        const double d0 = rotation_error_deg(c[0].pose.R, previous->R), d1 = rotation_error_deg(c[1].pose.R, previous->R);
        const size_t near = d0 <= d1 ? 0 : 1;
        if (std::min(d0, d1) <= same_motion_deg && c[near].rms <= 2 * c[1 - near].rms + 0.5) {
            out.chosen_by_previous = true;
            best = near;
        }
    }
    out.pose = c[best].pose;
    out.rms_px = c[best].rms;
    const size_t other = c.size() == 2 ? 1 - best : best;
    out.alternative = c[other].pose;
    out.alternative_rms_px = c.size() == 2 ? c[other].rms : std::numeric_limits<double>::infinity();
    return out;
}

PoseFilter::PoseFilter(double alpha, double reset_translation_m, double reset_rotation_deg)
    : alpha_(alpha), reset_t_(reset_translation_m), reset_r_(reset_rotation_deg) {}

Pose PoseFilter::update(const Pose& z, bool* reset) {
    const bool jump = !have_ || cv::norm(z.t - state_.t) > reset_t_ || rotation_error_deg(state_.R, z.R) > reset_r_;
    if (reset) *reset = jump;
    if (jump) {
        state_ = z;
        have_ = true;
        return state_;
    }
    // Rotation: along the geodesic in the tangent space at the state.
    state_.R = state_.R * rodrigues(Vec3(rodrigues(Mat3(state_.R.t() * z.R)) * alpha_));
    state_.t += (z.t - state_.t) * alpha_;
    return state_;
}

// libapriltag's detector with one family, set up from the options; owns both.
struct MarkerTracker::Detector {
    std::shared_ptr<apriltag_family_t> family;
    apriltag_detector_t* td = nullptr;
    Detector(const std::string& family_name, const MarkerOptions& options) : family(make_tag_family(family_name)) {
        td = apriltag_detector_create();
        if (!td) fail(Status::Internal, "apriltag_detector_create failed");
        apriltag_detector_add_family_bits(td, family.get(), options.max_hamming);
        td->quad_decimate = options.decimation;
        td->quad_sigma = options.sigma;
        td->nthreads = options.threads;
        td->refine_edges = options.refine_edges;
        td->decode_sharpening = options.decode_sharpening;
    }
    ~Detector() {
        if (td) apriltag_detector_destroy(td);
    }
    Detector(const Detector&) = delete;
    Detector& operator=(const Detector&) = delete;

    // All detections in `view` (a grey crop at `offset` in the frame), mrcal's pixel convention.
    std::vector<TagDetection> detect(const cv::Mat& view_in, cv::Point offset, const MarkerOptions& options) const {
        cv::Mat view = view_in;
        // libapriltag blurs in place when it does not decimate: never blur the caller's frame.
        if (options.sigma != 0 && options.decimation <= 1) view = view.clone();
        image_u8_t img{view.cols, view.rows, static_cast<int32_t>(view.step), view.data};
        zarray_t* found = apriltag_detector_detect(td, &img);
        if (!found) fail(Status::Internal, "apriltag_detector_detect failed");
        std::vector<TagDetection> out(zarray_size(found));
        for (int i = 0; i < zarray_size(found); ++i) {
            apriltag_detection_t* d = nullptr;
            zarray_get(found, i, &d);
            out[i].id = d->id;
            out[i].hamming = d->hamming;
            out[i].decision_margin = d->decision_margin;
            // libapriltag: pixel centres at +0.5; ProbeTool (mrcal): at integers.
            for (int k = 0; k < 4; ++k) out[i].corners_px[k] = {d->p[k][0] - 0.5 + offset.x, d->p[k][1] - 0.5 + offset.y};
        }
        apriltag_detections_destroy(found);
        return out;
    }
};

std::vector<TagDetection> detect_all_tags(const cv::Mat& grey, const std::string& family, const MarkerOptions& options) {
    require(grey.type() == CV_8UC1, "tag detection: frame must be 8-bit grey");
    options.validate();
    const MarkerTracker::Detector detector(family, options);
    return detector.detect(grey, {0, 0}, options);
}

MarkerTracker::MarkerTracker(const CameraModel& camera, const Rig& rig, const MarkerOptions& options)
    : camera_(camera),
      rig_(rig),
      options_(options),
      filter_(options.smoothing_alpha, options.reset_translation_m, options.reset_rotation_deg) {
    rig_.validate("rig");
    options_.validate();
    detector_ = std::make_unique<Detector>(rig_.marker_family, options_);
    if (static_cast<uint32_t>(rig_.marker_id) >= detector_->family->ncodes)
        fail(Status::InvalidArgument, "marker.id: " + std::to_string(rig_.marker_id) + " is not in " + rig_.marker_family +
                                          " (0.." + std::to_string(detector_->family->ncodes - 1) + ")");
}

MarkerTracker::~MarkerTracker() = default;

void MarkerTracker::reset() {
    have_last_ = false;
    filter_.clear();
}

bool MarkerTracker::detect(const cv::Mat& grey, const cv::Rect& region_in, Corners& corners, int* hamming,
                           double* decision_margin) {
    require(grey.type() == CV_8UC1, "marker detect: frame must be 8-bit grey");
    const cv::Rect full(0, 0, grey.cols, grey.rows);
    const cv::Rect region = region_in.empty() ? full : (region_in & full);
    if (region.width < 8 || region.height < 8) return false;
    const TagDetection* best = nullptr;
    const std::vector<TagDetection> found = detector_->detect(grey(region), region.tl(), options_);
    for (const TagDetection& d : found)
        if (d.id == rig_.marker_id && (!best || d.decision_margin > best->decision_margin)) best = &d;
    if (best) {
        corners = best->corners_px;
        if (hamming) *hamming = best->hamming;
        if (decision_margin) *decision_margin = best->decision_margin;
    }
    return best != nullptr;
}

// The least distance from a crop's border at which a tag's corner found in the crop is
// believed (libapriltag's quads need a pixel or two of the border cell's outside).
constexpr double kCropBorderPx = 3;

MarkerObservation MarkerTracker::track(const cv::Mat& frame) {
    require(frame.depth() == CV_8U && (frame.channels() == 1 || frame.channels() == 3 || frame.channels() == 4),
            "frame: must be 8-bit grey, RGB or RGBA");
    require(frame.cols == camera_.width() && frame.rows == camera_.height(),
            "frame: " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) + " is not the camera's " +
                std::to_string(camera_.width()) + "x" + std::to_string(camera_.height()));
    const auto t0 = std::chrono::steady_clock::now();
    // Grey of a region only: in tracking mode the rest of the frame is never converted.
    auto detect_in = [&](const cv::Rect& r, MarkerObservation& o) {
        cv::Mat grey;
        if (frame.channels() == 1)
            grey = frame(r);
        else
            cv::cvtColor(frame(r), grey, frame.channels() == 3 ? cv::COLOR_RGB2GRAY : cv::COLOR_RGBA2GRAY);
        if (!detect(grey, cv::Rect(), o.corners_px, &o.hamming, &o.decision_margin)) return false;
        for (auto& c : o.corners_px) c += cv::Point2d(r.x, r.y);
        return true;
    };

    MarkerObservation obs;
    const cv::Rect full(0, 0, frame.cols, frame.rows);
    bool searched_crop = false;
    if (options_.tracking && have_last_) {
        cv::Rect2d box = cv::boundingRect(std::vector<cv::Point2f>(last_corners_.begin(), last_corners_.end()));
        const double mx = std::max<double>(options_.roi_min_margin_px, options_.roi_margin * box.width);
        const double my = std::max<double>(options_.roi_min_margin_px, options_.roi_margin * box.height);
        const cv::Rect crop = cv::Rect(cv::Point(static_cast<int>(std::floor(box.x - mx)), static_cast<int>(std::floor(box.y - my))),
                                       cv::Point(static_cast<int>(std::ceil(box.x + box.width + mx)),
                                                 static_cast<int>(std::ceil(box.y + box.height + my)))) &
                              full;
        if (crop.width >= 8 && crop.height >= 8 && crop.area() < options_.roi_max_fraction * full.area()) {
            searched_crop = true;
            obs.search_region = crop;
            obs.found = obs.tracked = detect_in(crop, obs);
            // A tag the crop cuts can still decode, its quad closed along the crop's border
            // (issue 11: a folder of unrelated views, the next tag 7 px past the last one's
            // crop, its corners 3 px RMS off the square): only corners clear of the border
            // count, else the full frame is searched.
            const cv::Rect2d inner(crop.x + kCropBorderPx, crop.y + kCropBorderPx, crop.width - 1 - 2 * kCropBorderPx,
                                   crop.height - 1 - 2 * kCropBorderPx);
            for (const cv::Point2d& c : obs.corners_px)
                if (obs.found && !inner.contains(c)) obs.found = obs.tracked = false;
        }
    }
    if (!obs.found) {
        obs.fell_back = searched_crop;
        obs.search_region = full;
        obs.found = detect_in(full, obs);
    }
    obs.detect_ms = ms_since(t0);
    if (!obs.found) {
        reset();
        return obs;
    }

    const auto t1 = std::chrono::steady_clock::now();
    PoseSolution s;
    try {
        s = solve_marker_pose(camera_, obs.corners_px, rig_.marker_size_m, have_last_ ? &last_pose_ : nullptr,
                              options_.refine_iterations, options_.reset_rotation_deg);
    } catch (const Error& e) {
        if (e.status() != Status::NotFound) throw;
        obs.found = false;
        reset();
        obs.pose_ms = ms_since(t1);
        return obs;
    }
    if (options_.edge_refine) {
        // The window stays inside the black border cell on either side of the edge.
        double side = 0;
        for (int i = 0; i < 4; ++i) side += 0.25 * cv::norm(obs.corners_px[i] - obs.corners_px[(i + 1) % 4]);
        const double cell = side / detector_->family->width_at_border;
        const double range = std::max(1.0, std::min(options_.edge_search_px, 0.45 * cell));
        obs.edge_points = refine_pose_on_edges(camera_, frame, rig_.marker_size_m, options_.response, options_.edge_samples,
                                               range, options_.refine_iterations, s.pose, &obs.edge_rms_px);
    }
    obs.pose_raw = s.pose;
    obs.reprojection_rms_px = s.rms_px;
    obs.alternative_rms_px = s.alternative_rms_px;
    obs.pose = filter_.update(s.pose, &obs.filter_reset);
    obs.pose_ms = ms_since(t1);
    have_last_ = true;
    last_corners_ = obs.corners_px;
    last_pose_ = s.pose;
    return obs;
}

}  // namespace pt
