#include "calibration/sphere.hpp"
#include "calibration/solver.hpp"
#include "calibration/sphere_costs.hpp"
#include "core/error.hpp"
#include "sphere/sphere.hpp"
#include "core/json.hpp"

#include <ceres/rotation.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <mrcal.h>
}

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

namespace pt {
namespace {

struct PoseParams {
    double v[6];  // angle-axis, translation
};

PoseParams params_of(const Pose& T) {
    cv::Vec3d r;
    cv::Rodrigues(T.R, r);
    return {{r[0], r[1], r[2], T.t[0], T.t[1], T.t[2]}};
}

Pose pose_of(const PoseParams& p) {
    Pose T;
    cv::Rodrigues(cv::Vec3d(p.v[0], p.v[1], p.v[2]), T.R);
    T.t = Vec3(p.v[3], p.v[4], p.v[5]);
    return T;
}

class TagCost : public ceres::SizedCostFunction<2, 6> {
public:
    TagCost(const CameraModel& camera, const Vec3& X, const cv::Point2d& q)
        : intrinsics_(camera.intrinsics()), X_(X), q_(q) {
        if (!mrcal_lensmodel_from_name(&model_, camera.lensmodel().c_str()))
            fail(Status::InvalidArgument, "lensmodel: " + camera.lensmodel());
    }

    bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
        using J = ceres::Jet<double, 6>;
        J r[3], X[3], Xc[3];
        for (int k = 0; k < 3; ++k) {
            r[k] = J(p[0][k], k);
            X[k] = J(X_[k]);
        }
        ceres::AngleAxisRotatePoint(r, X, Xc);
        for (int k = 0; k < 3; ++k) Xc[k] += J(p[0][3 + k], 3 + k);
        if (!(Xc[2].a > 1e-9)) return false;  // behind the camera: reject the step
        const mrcal_point3_t pc{{Xc[0].a, Xc[1].a, Xc[2].a}};
        mrcal_point2_t q;
        mrcal_point3_t dq_dp[2];
        if (!mrcal_project(&q, dq_dp, nullptr, &pc, 1, &model_, intrinsics_.data())) return false;
        residuals[0] = q.x - q_.x;
        residuals[1] = q.y - q_.y;
        if (jacobians && jacobians[0])
            for (int i = 0; i < 2; ++i)
                for (int j = 0; j < 6; ++j)
                    jacobians[0][i * 6 + j] =
                        dq_dp[i].xyz[0] * Xc[0].v[j] + dq_dp[i].xyz[1] * Xc[1].v[j] + dq_dp[i].xyz[2] * Xc[2].v[j];
        return true;
    }

private:
    mrcal_lensmodel_t model_;
    std::vector<double> intrinsics_;
    Vec3 X_;
    cv::Point2d q_;
};

struct EdgeCost {
    Vec3 ray;  // unit, camera frame
    double focal;

    template <typename T>
    bool operator()(const T* pose, const T* center, const T* radius, T* residual) const {
        T S[3];
        ceres::AngleAxisRotatePoint(pose, center, S);
        for (int k = 0; k < 3; ++k) S[k] += pose[3 + k];
        const T d = ceres::sqrt(S[0] * S[0] + S[1] * S[1] + S[2] * S[2]);
        if (!(radius[0] < d)) return false;  // camera inside the sphere
        const T cx = T(ray[1]) * S[2] - T(ray[2]) * S[1];
        const T cy = T(ray[2]) * S[0] - T(ray[0]) * S[2];
        const T cz = T(ray[0]) * S[1] - T(ray[1]) * S[0];
        const T angle = ceres::atan2(ceres::sqrt(cx * cx + cy * cy + cz * cz), T(ray[0]) * S[0] + T(ray[1]) * S[1] + T(ray[2]) * S[2]);
        residual[0] = T(focal) * (angle - ceres::asin(radius[0] / d));
        return true;
    }
};

// Cone through unit rays: rays . w = 1 in least squares; axis w/|w|, cos(half angle) 1/|w|.
bool fit_cone(const std::vector<Vec3>& rays, Vec3* axis, double* half_angle) {
    cv::Mat A(static_cast<int>(rays.size()), 3, CV_64F), b(static_cast<int>(rays.size()), 1, CV_64F, cv::Scalar(1));
    for (size_t i = 0; i < rays.size(); ++i)
        for (int k = 0; k < 3; ++k) A.at<double>(static_cast<int>(i), k) = rays[i][k];
    cv::Mat w;
    if (!cv::solve(A, b, w, cv::DECOMP_SVD)) return false;
    const Vec3 v(w.at<double>(0), w.at<double>(1), w.at<double>(2));
    const double n = cv::norm(v);
    if (!(n > 1.0)) return false;
    *axis = v / n;
    *half_angle = std::acos(1.0 / n);
    return true;
}

std::vector<Vec3> unproject_all(const CameraModel& camera, const std::vector<cv::Point2d>& q) {
    std::vector<Vec3> rays(q.size());
    camera.unproject(q.data(), q.size(), rays.data());
    return rays;
}

void check_view(const SphereView& v) {
    require(v.tag_points_m.size() == v.tag_pixels.size(),
            v.name + ": tag_points_m and tag_pixels differ in length");
    require(v.tag_points_m.size() >= 4, v.name + ": fewer than 4 tag corners; the whole tag must be detected");
    require(v.edge_pixels.size() >= 8, v.name + ": " + std::to_string(v.edge_pixels.size()) +
                                           " silhouette points; the sphere's outline must be visible all round (>= 8 points)");
    for (const auto& q : v.tag_pixels) require(std::isfinite(q.x) && std::isfinite(q.y), v.name + ": a tag pixel is not finite");
    for (const auto& q : v.edge_pixels) require(std::isfinite(q.x) && std::isfinite(q.y), v.name + ": an edge pixel is not finite");
}

double rms(const std::vector<double>& r) {
    double s = 0;
    for (double x : r) s += x * x;
    return r.empty() ? 0 : std::sqrt(s / r.size());
}

// The ball touching the tag's plane: its centre one radius above it (z = radius in M).
struct PlaneContactCost {
    template <typename T>
    bool operator()(const T* center, const T* radius, T* residual) const {
        residual[0] = T(1e6) * (center[2] - radius[0]);
        return true;
    }
};

constexpr int kArcs = 12;

// The arc (of 12 about each view's projected centre) each edge block's pixel lies on.
std::vector<int> arcs_of_blocks(const CameraModel& camera, size_t views, const std::vector<PoseParams>& poses, const double* center,
                                const std::vector<std::pair<int, ceres::ResidualBlockId>>& blocks,
                                const std::vector<cv::Point2d>& pixels) {
    std::vector<cv::Point2d> mid(views);
    for (size_t i = 0; i < views; ++i) {
        double S[3];
        ceres::AngleAxisRotatePoint(poses[i].v, center, S);
        mid[i] = camera.project(Vec3(S[0] + poses[i].v[3], S[1] + poses[i].v[4], S[2] + poses[i].v[5]));
    }
    std::vector<int> arc(blocks.size());
    for (size_t k = 0; k < blocks.size(); ++k) {
        const cv::Point2d d = pixels[k] - mid[blocks[k].first];
        arc[k] = std::min(kArcs - 1, static_cast<int>((std::atan2(d.y, d.x) + kPi) / (2 * kPi) * kArcs));
    }
    return arc;
}

// Per edge block: 1 when it is on a stretch of its view's rim (one of 12 arcs about the
// outline's centre, >= 3 points) whose mean residual lies off the outline, inside or outside,
// by more than `limit` px (SphereCalibrationOptions::off_arc_px).
std::vector<uint8_t> arcs_off_outline(const CameraModel& camera, size_t views, const std::vector<PoseParams>& poses,
                                      const double* center, const std::vector<std::pair<int, ceres::ResidualBlockId>>& blocks,
                                      const std::vector<cv::Point2d>& pixels, const std::vector<double>& residuals, double limit) {
    const std::vector<int> arc = arcs_of_blocks(camera, views, poses, center, blocks, pixels);
    std::vector<double> sum(views * kArcs, 0.0);
    std::vector<int> count(views * kArcs, 0);
    for (size_t k = 0; k < blocks.size(); ++k) {
        const size_t a = blocks[k].first * kArcs + arc[k];
        sum[a] += residuals[k], ++count[a];
    }
    std::vector<uint8_t> out(blocks.size(), 0);
    for (size_t k = 0; k < blocks.size(); ++k) {
        const size_t a = blocks[k].first * kArcs + arc[k];
        out[k] = count[a] >= 3 && std::fabs(sum[a] / count[a]) > limit;
    }
    return out;
}

// Per view: the fraction of its 12 arcs holding >= 3 of the kept rim points.
std::vector<double> rim_coverage(const CameraModel& camera, size_t views, const std::vector<PoseParams>& poses, const double* center,
                                 const std::vector<std::pair<int, ceres::ResidualBlockId>>& blocks,
                                 const std::vector<cv::Point2d>& pixels) {
    const std::vector<int> arc = arcs_of_blocks(camera, views, poses, center, blocks, pixels);
    std::vector<int> count(views * kArcs, 0);
    for (size_t k = 0; k < blocks.size(); ++k) ++count[blocks[k].first * kArcs + arc[k]];
    std::vector<double> out(views, 0.0);
    for (size_t i = 0; i < views; ++i)
        for (int a = 0; a < kArcs; ++a) out[i] += count[i * kArcs + a] >= 3 ? 1.0 / kArcs : 0.0;
    return out;
}

}  // namespace

namespace sphere_costs {

ceres::CostFunction* tag(const CameraModel& camera, const Vec3& point_m, const cv::Point2d& pixel) {
    return new TagCost(camera, point_m, pixel);
}

ceres::CostFunction* edge(const CameraModel& camera, const cv::Point2d& pixel) {
    return new ceres::AutoDiffCostFunction<EdgeCost, 1, 6, 3, 1>(new EdgeCost{camera.unproject(pixel), camera.focal_length_px()});
}

}  // namespace sphere_costs

Pose pose_from_points(const CameraModel& camera, const std::vector<Vec3>& points_m, const std::vector<cv::Point2d>& pixels,
                      const std::string& where) {
    require(points_m.size() == pixels.size() && points_m.size() >= 4, where + ": need >= 4 point correspondences for a pose");
    const std::vector<Vec3> rays = unproject_all(camera, pixels);
    std::vector<cv::Point2d> normalised;
    std::vector<cv::Point3d> object;
    for (size_t i = 0; i < rays.size(); ++i) {
        if (rays[i][2] <= 1e-6) continue;
        normalised.emplace_back(rays[i][0] / rays[i][2], rays[i][1] / rays[i][2]);
        object.emplace_back(points_m[i][0], points_m[i][1], points_m[i][2]);
    }
    require(normalised.size() >= 4, where + ": too few points in front of the camera for a pose");
    cv::Vec3d r, t;
    const bool planar = [&] {
        cv::Mat m(static_cast<int>(object.size()), 3, CV_64F, object.data());
        cv::Mat z = m.col(2);
        double lo, hi;
        cv::minMaxLoc(z, &lo, &hi);
        return hi - lo < 1e-12;
    }();
    if (planar && object.size() == 4)
        cv::solvePnP(object, normalised, cv::Matx33d::eye(), cv::noArray(), r, t, false, cv::SOLVEPNP_IPPE);
    cv::solvePnP(object, normalised, cv::Matx33d::eye(), cv::noArray(), r, t, planar && object.size() == 4,
                 cv::SOLVEPNP_ITERATIVE);
    Pose T;
    cv::Rodrigues(r, T.R);
    T.t = t;
    for (double v : {r[0], r[1], r[2], t[0], t[1], t[2]}) require(std::isfinite(v), where + ": no pose fits the points");
    return T;
}

std::vector<Vec3> tag_corners_m(double s) {
    const double h = 0.5 * s;
    return {Vec3(-h, -h, 0), Vec3(h, -h, 0), Vec3(h, h, 0), Vec3(-h, h, 0)};
}

RimMeasurement measure_sphere_rim(const cv::Mat& image, const CameraModel& camera, const Pose& T_cm, const Vec3& center_m,
                                  double radius_m, const RimOptions& rim, const Response& response) {
    require(!image.empty() && image.depth() == CV_8U, "measure_sphere_rim: an 8-bit image is required");
    RimOptions o = rim;
    o.fit_depth = true;
    return measure_rim(camera, LinearImage(image, response), T_cm.to_camera(center_m), radius_m, o);
}

SphereFirstGuess guess_sphere(const CameraModel& camera, const std::vector<SphereView>& views, double radius_m) {
    require(!views.empty(), "sphere: no views");
    SphereFirstGuess g;
    Mat3 A = Mat3::zeros();
    Vec3 b(0, 0, 0), sum(0, 0, 0);
    std::vector<Vec3> centers, axes;
    std::vector<double> alphas;
    for (const SphereView& v : views) {
        check_view(v);
        const Pose T = pose_from_points(camera, v.tag_points_m, v.tag_pixels, v.name);
        g.poses.push_back(T);
        Vec3 axis;
        double alpha;
        if (!fit_cone(unproject_all(camera, v.edge_pixels), &axis, &alpha))
            fail(Status::InvalidArgument, v.name + ": the silhouette points do not lie on a circle-like outline");
        const Vec3 C = T.camera_center_m(), a = T.direction_to_marker(axis);
        centers.push_back(C);
        axes.push_back(a);
        alphas.push_back(alpha);
        const Mat3 P = Mat3::eye() - Mat3(a[0] * a[0], a[0] * a[1], a[0] * a[2], a[1] * a[0], a[1] * a[1], a[1] * a[2],
                                          a[2] * a[0], a[2] * a[1], a[2] * a[2]);
        A += P;
        b += P * C;
        if (radius_m > 0) sum += C + a * (radius_m / std::sin(alpha));
    }
    if (radius_m > 0) {
        g.center_m = sum / static_cast<double>(views.size());
        g.radius_m = radius_m;
        return g;
    }
    require(views.size() >= 2, "sphere: with an unknown radius the first guess needs 2 views from different directions");
    require(cv::determinant(A) > 1e-6, "sphere: the views' lines of sight to the sphere are parallel; view it from other directions");
    g.center_m = A.inv() * b;
    double r = 0;
    for (size_t i = 0; i < centers.size(); ++i) r += cv::norm(g.center_m - centers[i]) * std::sin(alphas[i]);
    g.radius_m = r / centers.size();
    return g;
}

SphereCalibrationResult calibrate_sphere(const CameraModel& camera, const std::vector<SphereView>& all, const SphereCalibrationOptions& options) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<SphereView> fit, held;
    std::vector<int> fit_index, held_index;
    for (int i = 0; i < static_cast<int>(all.size()); ++i) {
        check_view(all[i]);
        const bool out = std::find(options.holdout.begin(), options.holdout.end(), i) != options.holdout.end();
        (out ? held : fit).push_back(all[i]);
        (out ? held_index : fit_index).push_back(i);
    }
    if (static_cast<int>(fit.size()) < options.min_views)
        fail(Status::InvalidArgument,
             "sphere: " + std::to_string(fit.size()) + " views to fit; capture at least " +
                 std::to_string(options.min_views - static_cast<int>(fit.size())) +
                 " more, each seeing the whole tag and the whole sphere, from directions at least " +
                 std::to_string(static_cast<int>(options.min_spread_deg)) + " degrees apart");
    SphereCalibrationResult result;
    const double known = options.radius_m;
    result.first_guess = guess_sphere(camera, fit, known > 0 ? known : options.radius_guess_m);
    const SphereFirstGuess& g = result.first_guess;
    require(g.radius_m > 0 && std::isfinite(g.radius_m) && std::isfinite(g.center_m[0]),
            "sphere: no first guess fits the silhouettes; check the tag and the outline points");

    // Refuse what cannot determine the sphere, saying what to capture.
    std::vector<Vec3> dirs;
    for (size_t i = 0; i < fit.size(); ++i) {
        const Vec3 S = g.poses[i].to_camera(g.center_m);
        const double rpx = std::asin(std::min(1.0, g.radius_m / cv::norm(S))) * camera.focal_length_px();
        if (rpx < options.min_radius_px) {
            char m[300];
            std::snprintf(m, sizeof m, "%s: the sphere is %.1f px in radius, need >= %.0f: move the camera closer", fit[i].name.c_str(),
                          rpx, options.min_radius_px);
            fail(Status::InvalidArgument, m);
        }
        dirs.push_back(normalized(g.poses[i].camera_center_m() - g.center_m));
    }
    for (size_t i = 0; i < dirs.size(); ++i)
        for (size_t j = i + 1; j < dirs.size(); ++j) result.spread_deg = std::max(result.spread_deg, rad2deg(angle_between(dirs[i], dirs[j])));
    if (result.spread_deg < options.min_spread_deg) {
        char m[300];
        std::snprintf(m, sizeof m,
                      "sphere: the views see the sphere from directions only %.1f degrees apart; capture views from "
                      "directions at least %.0f degrees apart (walk around the sphere, or change the height)",
                      result.spread_deg, options.min_spread_deg);
        fail(Status::InvalidArgument, m);
    }

    std::vector<PoseParams> poses;
    for (const Pose& T : g.poses) poses.push_back(params_of(T));
    double center[3] = {g.center_m[0], g.center_m[1], g.center_m[2]};
    double radius = g.radius_m;
    ceres::Problem problem;
    const double loss = options.loss_px;
    std::vector<std::pair<int, ceres::ResidualBlockId>> tag_blocks, edge_blocks;
    std::vector<cv::Point2d> edge_px;  // the pixel of each edge block, in order
    for (size_t i = 0; i < fit.size(); ++i) {
        for (size_t k = 0; k < fit[i].tag_pixels.size(); ++k)
            tag_blocks.push_back({static_cast<int>(i), problem.AddResidualBlock(sphere_costs::tag(camera, fit[i].tag_points_m[k], fit[i].tag_pixels[k]),
                                                                               new ceres::HuberLoss(loss), poses[i].v)});
        for (const cv::Point2d& q : fit[i].edge_pixels) {
            edge_blocks.push_back({static_cast<int>(i), problem.AddResidualBlock(sphere_costs::edge(camera, q), new ceres::HuberLoss(loss),
                                                                                poses[i].v, center, &radius)});
            edge_px.push_back(q);
        }
    }
    if (known > 0)
        problem.SetParameterBlockConstant(&radius);
    else
        problem.SetParameterLowerBound(&radius, 0, 1e-4);
    ceres::ResidualBlockId contact = nullptr;
    if (options.rests_on_tag_plane) {
        // Touching the plane: z - radius = 0, held to a micrometre (residual 1 per micrometre).
        contact = problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PlaneContactCost, 1, 3, 1>(new PlaneContactCost), nullptr,
                                           center, &radius);
        center[2] = radius;
    }
    const ceres::Solver::Options so = calibration_solver_options(ceres::DENSE_SCHUR, 1e-12);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    // Plain residuals (no loss) of a set of blocks; per_view sums their squares by view.
    auto residuals_of = [&](const std::vector<std::pair<int, ceres::ResidualBlockId>>& blocks, std::vector<double>* per_view) {
        std::vector<double> out;
        for (const auto& b : blocks) {
            double r[2];
            double cost;
            problem.EvaluateResidualBlock(b.second, false, &cost, r, nullptr);
            const int n = problem.GetCostFunctionForResidualBlock(b.second)->num_residuals();
            for (int k = 0; k < n; ++k) {
                out.push_back(r[k]);
                if (per_view) (*per_view)[b.first] += r[k] * r[k];
            }
        }
        return out;
    };
    // Rim points that contradict the sphere all views agree on (beyond 3 robust sigma), and
    // stretches of a view's rim that lie off its outline, are dropped and the rest solved again.
    std::vector<std::vector<cv::Point2d>> dropped(fit.size());
    for (int round = 0; round < 3 && summary.IsSolutionUsable(); ++round) {
        const std::vector<double> re = residuals_of(edge_blocks, nullptr);
        std::vector<double> a(re.size());
        for (size_t k = 0; k < re.size(); ++k) a[k] = std::fabs(re[k]);
        std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
        const double limit = 3 * std::max(0.05, 1.4826 * a[a.size() / 2]);
        const std::vector<uint8_t> off_arc = arcs_off_outline(camera, fit.size(), poses, center, edge_blocks, edge_px, re,
                                                              std::max(options.off_arc_px, limit));
        std::vector<std::pair<int, ceres::ResidualBlockId>> kept;
        std::vector<cv::Point2d> kept_px;
        for (size_t k = 0; k < re.size(); ++k) {
            if (std::fabs(re[k]) <= limit && !off_arc[k]) kept.push_back(edge_blocks[k]), kept_px.push_back(edge_px[k]);
            else problem.RemoveResidualBlock(edge_blocks[k].second), ++result.edge_outliers, dropped[edge_blocks[k].first].push_back(edge_px[k]);
        }
        if (kept.size() == edge_blocks.size()) break;
        edge_blocks.swap(kept);
        edge_px.swap(kept_px);
        ceres::Solve(so, &problem, &summary);
    }
    result.summary = summary.BriefReport();
    if (!summary.IsSolutionUsable()) fail(Status::Internal, "sphere: Ceres found no solution: " + result.summary);

    // The residuals' statistics at the solution: per view, and the RMS over all.
    std::vector<double> per_view_tag, per_view, per_view_sum, rt, re;
    std::vector<int> per_view_edges;
    auto measure_residuals = [&]() {
        result.center_m = Vec3(center[0], center[1], center[2]);
        result.radius_m = radius;
        per_view_tag.assign(fit.size(), 0.0), per_view.assign(fit.size(), 0.0), per_view_sum.assign(fit.size(), 0.0);
        per_view_edges.assign(fit.size(), 0);
        rt = residuals_of(tag_blocks, &per_view_tag);
        re = residuals_of(edge_blocks, &per_view);
        for (size_t k = 0; k < edge_blocks.size(); ++k) ++per_view_edges[edge_blocks[k].first], per_view_sum[edge_blocks[k].first] += re[k];
        result.tag_rms_px = std::sqrt(2.0) * rms(rt);  // per 2D point
        result.edge_rms_px = rms(re);
    };
    measure_residuals();

    // 1-sigma. Each kind of observation weighted by its own noise: the rim's from its
    // residuals, the tag corners' from theirs over the 2 degrees of freedom a view's 8
    // coordinates leave its pose (conservative: the rim pins the pose too), floored at
    // 0.05 px. Then the larger of the model's covariance and the view-clustered (sandwich)
    // one: rim points of one view share errors (blur, the background's contrast, the tag
    // pose), which the model's covariance takes for independent; plus a rim bias common to
    // all views (SphereCalibrationOptions::rim_bias_px), in quadrature.
    const double sigma_edge = std::max(0.02, rms(re) * std::sqrt(re.size() / std::max(1.0, re.size() - 3.0 * fit.size())));
    const double sigma_tag = std::max(0.05, std::sqrt(std::pow(rms(rt), 2) * rt.size() / std::max(1.0, 2.0 * fit.size())));
    result.edge_sigma_px = sigma_edge;
    result.tag_sigma_px = sigma_tag;
    cv::Mat shift;  // of every parameter, the stand-in half-shift of a resting ball (below)
    {
        ceres::Problem::EvaluateOptions eo;
        for (PoseParams& p : poses) eo.parameter_blocks.push_back(p.v);
        eo.parameter_blocks.push_back(center);
        if (known <= 0) eo.parameter_blocks.push_back(&radius);
        std::vector<int> view_of, kind_of;  // per residual row
        for (const auto& b : tag_blocks) eo.residual_blocks.push_back(b.second), view_of.insert(view_of.end(), 2, b.first), kind_of.insert(kind_of.end(), 2, 0);
        for (const auto& b : edge_blocks) eo.residual_blocks.push_back(b.second), view_of.push_back(b.first), kind_of.push_back(1);
        if (contact) eo.residual_blocks.push_back(contact), view_of.push_back(-1), kind_of.push_back(2);  // already scaled
        eo.apply_loss_function = false;
        double cost = 0;
        std::vector<double> res;
        ceres::CRSMatrix J;
        problem.Evaluate(eo, &cost, &res, nullptr, &J);
        // Each view's rim bias: the common one, plus, where its rim search found arcs inside the
        // outline, the depth of the mirrored horizon at the rim's top, R (1 - cos(e / 2)), times
        // the fraction of its arcs with no rim kept (SphereCalibrationOptions::coverage_bias).
        const std::vector<double> coverage = rim_coverage(camera, fit.size(), poses, center, edge_blocks, edge_px);
        std::vector<double> view_bias(fit.size(), options.rim_bias_px);
        // Resting on the tag's plane, the ball mirrors the table down to its rim in every view.
        result.resting = options.coverage_bias && (options.rests_on_tag_plane ||
                                                   (options.resting_gap_m > 0 && center[2] - radius < options.resting_gap_m));
        for (size_t i = 0; i < fit.size() && options.coverage_bias; ++i) {
            const Vec3 to_camera = pose_of(poses[i]).camera_center_m() - result.center_m;
            const double d = cv::norm(to_camera), elevation = std::asin(std::clamp(to_camera[2] / d, 0.0, 1.0));
            const double radius_px = camera.focal_length_px() * std::asin(std::min(1.0, radius / d));
            view_bias[i] += (fit[i].rim_arcs_inside > 0 || result.resting ? 1 - coverage[i] : 0.0) * radius_px * (1 - std::cos(elevation / 2));
        }
        const int np = J.num_cols, shared = known <= 0 ? 4 : 3;
        cv::Mat H = cv::Mat::zeros(np, np, CV_64F), G = cv::Mat::zeros(static_cast<int>(fit.size()), np, CV_64F);
        // B: J^T W b of the common rim bias; B_stand of the stand-in term alone.
        cv::Mat B = cv::Mat::zeros(np, 1, CV_64F), B_stand = cv::Mat::zeros(np, 1, CV_64F);
        for (int row = 0; row < J.num_rows; ++row) {
            const double w = kind_of[row] == 2 ? 1.0 : 1.0 / std::pow(kind_of[row] ? sigma_edge : sigma_tag, 2);
            for (int a = J.rows[row]; a < J.rows[row + 1]; ++a) {
                if (view_of[row] >= 0) G.at<double>(view_of[row], J.cols[a]) += w * J.values[a] * res[row];
                if (kind_of[row] == 1) B.at<double>(J.cols[a]) += w * J.values[a] * options.rim_bias_px,
                                       B_stand.at<double>(J.cols[a]) += w * J.values[a] * (view_bias[view_of[row]] - options.rim_bias_px);
                for (int b = J.rows[row]; b < J.rows[row + 1]; ++b) H.at<double>(J.cols[a], J.cols[b]) += w * J.values[a] * J.values[b];
            }
        }
        cv::Mat Hi;
        const bool invertible = cv::invert(H, Hi, cv::DECOMP_SVD) > 1e-14;
        const double views = static_cast<double>(fit.size());
        const cv::Mat cluster = Hi * (G.t() * G) * Hi * (views / std::max(1.0, views - 1));
        // A rim located each view's bias outward in every view at once (an edge's profile skewed
        // by what the mirror shows just inside it; the edge found is inside the silhouette in
        // every view alike) moves the solution by Hi J^T W b: no number of views averages it out.
        // Resting on the tag's plane every view's rim is taken as a stand-in lying 0 .. b inside
        // the silhouette (one-sided: nothing but the rim lies outside it): the solution moves
        // by half the shift that b causes, and the other half stays in the sigma. Elsewhere the
        // stand-in term is a sigma only (it applies to the views with arcs dropped).
        const double moved = result.resting && invertible ? 0.5 : 0.0;
        const cv::Mat bias = Hi * (B + (1 - moved) * B_stand);
        shift = moved * (Hi * B_stand);
        for (int k = 0; k < shared && invertible; ++k) {
            const int c = np - shared + k;
            const double sd = 1e3 * std::sqrt(std::max({0.0, Hi.at<double>(c, c), cluster.at<double>(c, c)}) +
                                              std::pow(bias.at<double>(c), 2));
            if (k < 3) result.center_sigma_mm[k] = sd;
            else result.radius_sigma_mm = sd;
        }
        if (!invertible) result.center_sigma_mm = Vec3(-1, -1, -1), result.radius_sigma_mm = -1;
        result.view_rim_coverage.assign(all.size(), 0.0);
        result.view_rim_bias_px.assign(all.size(), 0.0);
        for (size_t i = 0; i < fit.size(); ++i)
            result.view_rim_coverage[fit_index[i]] = coverage[i], result.view_rim_bias_px[fit_index[i]] = view_bias[i];
    }
    if (!shift.empty() && cv::norm(shift) > 0) {
        // The stand-in half-shift (above): the estimate was truth + Hi J^T W b, so it moves back.
        // The parameters in the Jacobian's order: the poses, the centre, the radius when solved.
        for (size_t i = 0; i < fit.size(); ++i)
            for (int k = 0; k < 6; ++k) poses[i].v[k] -= shift.at<double>(static_cast<int>(6 * i) + k);
        const int c = static_cast<int>(6 * fit.size());
        for (int k = 0; k < 3; ++k) center[k] -= shift.at<double>(c + k);
        if (known <= 0) radius -= shift.at<double>(c + 3);
        measure_residuals();
    }

    // Every view's pose, and the held-out views scored against the fitted sphere: each pose
    // from its own tag only, so the sphere had no say in it.
    result.poses.resize(all.size());
    result.view_edge_rms_px.assign(all.size(), 0.0);
    result.view_tag_rms_px.assign(all.size(), 0.0);
    result.view_heldout.assign(all.size(), 0);
    result.view_edge_mean_px.assign(all.size(), 0.0);
    result.view_dropped_edge_px.assign(all.size(), {});
    for (size_t i = 0; i < fit.size(); ++i) {
        result.view_dropped_edge_px[fit_index[i]] = dropped[i];
        result.poses[fit_index[i]] = pose_of(poses[i]);
        result.view_edge_rms_px[fit_index[i]] = std::sqrt(per_view[i] / std::max(1, per_view_edges[i]));
        result.view_edge_mean_px[fit_index[i]] = per_view_sum[i] / std::max(1, per_view_edges[i]);
        result.view_tag_rms_px[fit_index[i]] = std::sqrt(per_view_tag[i] / fit[i].tag_pixels.size());
    }
    if (!held.empty()) {
        double sum = 0;
        int count = 0;
        for (size_t i = 0; i < held.size(); ++i) {
            PoseParams p = params_of(pose_from_points(camera, held[i].tag_points_m, held[i].tag_pixels, held[i].name));
            ceres::Problem pp;
            for (size_t k = 0; k < held[i].tag_pixels.size(); ++k)
                pp.AddResidualBlock(sphere_costs::tag(camera, held[i].tag_points_m[k], held[i].tag_pixels[k]),
                                    new ceres::HuberLoss(loss), p.v);
            ceres::Solver::Summary ps;
            ceres::Solve(so, &pp, &ps);
            const Pose T = pose_of(p);
            double tag = 0;
            for (size_t k = 0; k < held[i].tag_pixels.size(); ++k) {
                const cv::Point2d d = camera.project(T.to_camera(held[i].tag_points_m[k])) - held[i].tag_pixels[k];
                tag += d.dot(d);
            }
            result.view_tag_rms_px[held_index[i]] = std::sqrt(tag / held[i].tag_pixels.size());
            result.view_heldout[held_index[i]] = 1;
            double s = 0;
            for (const cv::Point2d& q : held[i].edge_pixels) {
                EdgeCost e{camera.unproject(q), camera.focal_length_px()};
                double r = 0;
                e(p.v, center, &radius, &r);
                s += r * r;
            }
            result.poses[held_index[i]] = T;
            result.view_edge_rms_px[held_index[i]] = std::sqrt(s / held[i].edge_pixels.size());
            sum += s;
            count += static_cast<int>(held[i].edge_pixels.size());
        }
        result.heldout_edge_rms_px = std::sqrt(sum / count);
    }
    result.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

void write_sphere_report(const SphereCalibrationResult& r, const std::vector<SphereView>& views, const std::string& path,
                         const std::vector<std::string>& rejected) {
    using nlohmann::json;
    json j;
    j["sphere"] = {{"center_m", {r.center_m[0], r.center_m[1], r.center_m[2]}},
                   {"radius_m", r.radius_m},
                   {"center_sigma_mm", {r.center_sigma_mm[0], r.center_sigma_mm[1], r.center_sigma_mm[2]}},
                   {"radius_sigma_mm", r.radius_sigma_mm}};
    j["first_guess"] = {{"center_m", {r.first_guess.center_m[0], r.first_guess.center_m[1], r.first_guess.center_m[2]}},
                        {"radius_m", r.first_guess.radius_m}};
    j["edge_sigma_px"] = r.edge_sigma_px;
    j["tag_sigma_px"] = r.tag_sigma_px;
    j["edge_outliers"] = r.edge_outliers;
    j["resting_on_tag_plane"] = r.resting;
    j["tag_rms_px"] = r.tag_rms_px;
    j["edge_rms_px"] = r.edge_rms_px;
    j["heldout_edge_rms_px"] = r.heldout_edge_rms_px;
    j["spread_deg"] = r.spread_deg;
    j["solve_time_s"] = r.time_s;
    j["ceres"] = r.summary;
    j["rejected"] = rejected;
    for (size_t i = 0; i < views.size() && i < r.poses.size(); ++i) {
        std::vector<double> R(r.poses[i].R.val, r.poses[i].R.val + 9);
        j["views"].push_back({{"name", views[i].name}, {"edge_rms_px", r.view_edge_rms_px[i]},
                              {"tag_rms_px", i < r.view_tag_rms_px.size() ? r.view_tag_rms_px[i] : 0.0},
                              {"heldout", i < r.view_heldout.size() && r.view_heldout[i]}, {"R_cm", R},
                              {"t_cm_m", {r.poses[i].t[0], r.poses[i].t[1], r.poses[i].t[2]}}});
    }
    write_json_file(j, path);
}

}  // namespace pt
