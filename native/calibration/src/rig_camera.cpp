#include "calibration/rig_camera.hpp"
#include "calibration/solver.hpp"
#include "calibration/sphere.hpp"
#include "calibration/sphere_costs.hpp"
#include "calibration/sphere_frames.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/rgb8.hpp"
#include "imageio/imageio.hpp"
#include "marker/marker.hpp"

#include <ceres/ceres.h>
#include <opencv2/calib3d.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>

namespace pt {
namespace {

// libapriltag fits the tag's edges as straight lines, so through a lens that bends them (any
// model but the pinhole: a fisheye most) its corners are biased (the studio's fisheye
// environment camera 1.76 mm off, sigma 0.15 mm; 0.21 mm with these corners). There the corners
// are taken where the tracker's pose, refined on the tag's edges through the lens model,
// projects them. When the tracker finds no edges to refine on, libapriltag's corners stay only
// if the lens's bias on them (straight_edge_corner_bias_px) is within the shared corner error
// the sigmas allow; else false, `why` saying so: the frame would bias the pose past its sigma.
bool lens_corners(const cv::Mat& frame, const std::string& name, const CameraModel& camera, const Rig& rig, double corner_bias_px,
                  std::vector<cv::Point2d>& pixels, std::string& why) {
    if (camera.lensmodel() == "LENSMODEL_PINHOLE") return true;
    if (edge_refined_tag_corners(frame, camera, rig, pixels)) return true;
    // The tracker's own detection may miss where detect_tag_corners' did not: then gauged at these corners' pose.
    const Pose pose = pose_from_points(camera, tag_corners_m(rig.marker_size_m), pixels, name);
    const std::array<double, 4> bias = straight_edge_corner_bias_px(camera, pose, rig.marker_size_m);
    const double worst = *std::max_element(bias.begin(), bias.end());
    if (worst <= corner_bias_px) return true;
    char m[240];
    std::snprintf(m, sizeof m, ": the tag's edges did not refine through the lens model, and libapriltag's straight-line corners "
                               "are up to %.2f px off through this lens there (the sigmas allow %.2f)", worst, corner_bias_px);
    why = m;
    return false;
}

struct FrameCorners {
    std::string name;
    std::vector<cv::Point2d> pixels;  // tag_corners_m order
};

Mat3 skew(const Vec3& v) { return Mat3(0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0); }

// The pose T = (exp([w]x) R0, t) solved from every frame's corners, w about the camera's axes;
// the frames' corners as residual blocks (one block of 2 per corner, in frame order).
struct Solve {
    Pose T;
    std::vector<double> residuals;  // 8 per frame, plain (no loss)
    cv::Mat jacobian;               // rows as residuals, 6 columns (w, t), at the solution
    std::string summary;
};

Solve solve_pose(const CameraModel& camera, const std::vector<FrameCorners>& frames, const std::vector<Vec3>& corners_m,
                 const Pose& guess, double loss_px) {
    Solve s;
    s.T = guess;
    // Two passes: the second linearises at the first's rotation, so that w is small and the
    // covariance is of a rotation about the camera's own axes.
    for (int pass = 0; pass < 2; ++pass) {
        double p[6] = {0, 0, 0, s.T.t[0], s.T.t[1], s.T.t[2]};
        ceres::Problem problem;
        std::vector<ceres::ResidualBlockId> blocks;
        for (const FrameCorners& f : frames)
            for (size_t k = 0; k < corners_m.size(); ++k)
                blocks.push_back(problem.AddResidualBlock(sphere_costs::tag(camera, s.T.R * corners_m[k], f.pixels[k]),
                                                          new ceres::HuberLoss(loss_px), p));
        const ceres::Solver::Options so = calibration_solver_options(ceres::DENSE_QR, 1e-14);
        ceres::Solver::Summary summary;
        ceres::Solve(so, &problem, &summary);
        s.summary = summary.BriefReport();
        if (!summary.IsSolutionUsable()) fail(Status::Internal, "rig camera: Ceres found no solution: " + s.summary);
        Mat3 dR;
        cv::Rodrigues(cv::Vec3d(p[0], p[1], p[2]), dR);
        s.T.R = dR * s.T.R;
        s.T.t = Vec3(p[3], p[4], p[5]);
        if (pass == 1) {
            // The Jacobian at the solution; w there is ~1e-12 rad after the first pass, so it is
            // the Jacobian about the folded rotation to rounding.
            ceres::Problem::EvaluateOptions eo;
            eo.apply_loss_function = false;
            double cost = 0;
            ceres::CRSMatrix J;
            problem.Evaluate(eo, &cost, &s.residuals, nullptr, &J);
            s.jacobian = cv::Mat::zeros(J.num_rows, 6, CV_64F);
            for (int row = 0; row < J.num_rows; ++row)
                for (int a = J.rows[row]; a < J.rows[row + 1]; ++a) s.jacobian.at<double>(row, J.cols[a]) = J.values[a];
        }
    }
    return s;
}

double frame_rms(const std::vector<double>& r, size_t frame) {
    double sum = 0;
    for (size_t k = 0; k < 8; ++k) sum += r[frame * 8 + k] * r[frame * 8 + k];
    return std::sqrt(sum / 4);  // per 2D corner
}

RigCameraResult calibrate(const std::vector<FrameCorners>& seen, std::vector<std::string> rejected, const CameraModel& camera,
                          const Rig& rig, const RigCameraOptions& o, double t0) {
    if (static_cast<int>(seen.size()) < std::max(1, o.min_frames)) {
        std::string why = "rig camera: the rig's tag (" + rig.marker_family + " #" + std::to_string(rig.marker_id) + ") is seen in " +
                          std::to_string(seen.size()) + " frames, " + std::to_string(std::max(1, o.min_frames)) +
                          " needed; film the tag from the environment camera";
        for (const std::string& r : rejected) why += "\n  " + r;
        fail(Status::NotFound, why);
    }
    const std::vector<Vec3> corners_m = tag_corners_m(rig.marker_size_m);
    std::vector<FrameCorners> fit = seen;
    const Pose guess = pose_from_points(camera, corners_m, fit[0].pixels, fit[0].name);
    Solve s = solve_pose(camera, fit, corners_m, guess, o.loss_px);
    // Frames that disagree with the pose all others agree on: refused, solved again.
    for (int round = 0; round < 2 && fit.size() > 1; ++round) {
        std::vector<double> per(fit.size());
        for (size_t i = 0; i < fit.size(); ++i) per[i] = frame_rms(s.residuals, i);
        std::vector<double> sorted = per;
        std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
        const double limit = std::max(o.max_frame_rms_px, 4 * sorted[sorted.size() / 2]);
        std::vector<FrameCorners> kept;
        for (size_t i = 0; i < fit.size(); ++i) {
            if (per[i] <= limit) {
                kept.push_back(fit[i]);
                continue;
            }
            char m[200];
            std::snprintf(m, sizeof m, ": corner RMS %.2f px against the other frames' pose (limit %.2f): the camera moved or the tag misread",
                          per[i], limit);
            rejected.push_back(fit[i].name + m);
        }
        if (kept.size() == fit.size() || kept.empty()) break;
        fit.swap(kept);
        s = solve_pose(camera, fit, corners_m, s.T, o.loss_px);
    }

    RigCameraResult r;
    r.T_cm = s.T;
    r.summary = s.summary;
    r.rejected = rejected;
    for (const FrameCorners& f : fit) r.files.push_back(f.name);
    double sum = 0;
    for (double v : s.residuals) sum += v * v;
    const double n = static_cast<double>(s.residuals.size());
    r.corner_rms_px = std::sqrt(2 * sum / n);
    // The sensor's noise per coordinate from the residuals (6 of the coordinates' freedoms go to
    // the pose), floored at 0.02 px: a model covariance with it, over every frame's corners.
    r.noise_sigma_px = std::max(0.02, std::sqrt(sum / std::max(1.0, n - 6)));
    const cv::Mat& J = s.jacobian;
    cv::Mat noise_cov, bias_cov;
    cv::invert(J.t() * J, noise_cov, cv::DECOMP_SVD);
    noise_cov *= r.noise_sigma_px * r.noise_sigma_px;
    // The shared corner error: one frame's 8 coordinates with corner_bias_px each.
    const cv::Mat J1 = J.rowRange(0, 8);
    cv::invert(J1.t() * J1, bias_cov, cv::DECOMP_SVD);
    bias_cov *= o.corner_bias_px * o.corner_bias_px;
    const cv::Mat cov = noise_cov + bias_cov;
    for (int i = 0; i < 36; ++i) r.covariance[i] = cov.at<double>(i / 6, i % 6);
    // The camera's centre C = -R^T t: dC = -R^T [t]x w - R^T dt for R = exp([w]x) R_cm (to first order).
    const Mat3 Rt = s.T.R.t(), A = -(Rt * skew(s.T.t));
    cv::Mat Jc(3, 6, CV_64F);
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
            Jc.at<double>(a, b) = A(a, b);
            Jc.at<double>(a, 3 + b) = -Rt(a, b);
        }
    const cv::Mat cov_c = Jc * cov * Jc.t();
    for (int k = 0; k < 3; ++k) {
        r.rotation_sigma_deg[k] = rad2deg(std::sqrt(std::max(0.0, cov.at<double>(k, k))));
        r.position_sigma_mm[k] = 1e3 * std::sqrt(std::max(0.0, cov_c.at<double>(k, k)));
    }
    r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count() - t0;
    return r;
}

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

}  // namespace

Rig::EnvironmentCamera RigCameraResult::environment_camera(const std::string& camera_model_path) const {
    Rig::EnvironmentCamera e;
    e.T_cm = T_cm;
    e.covariance = covariance;
    e.rotation_sigma_deg = rotation_sigma_deg;
    e.position_sigma_mm = position_sigma_mm;
    e.camera_model = camera_model_path;
    return e;
}

RigCameraResult calibrate_rig_camera(const std::vector<cv::Mat>& frames, const std::vector<std::string>& names,
                                     const CameraModel& camera, const Rig& rig, const RigCameraOptions& o,
                                     const std::function<bool(double, const char*)>& progress) {
    require(frames.size() == names.size(), "calibrate_rig_camera: one name per frame");
    require(o.loss_px > 0, "options.loss_px: must be > 0");
    require(o.corner_bias_px >= 0, "options.corner_bias_px: must be >= 0");
    const double t0 = now_s();
    std::vector<FrameCorners> seen;
    std::vector<std::string> rejected;
    for (size_t i = 0; i < frames.size(); ++i) {
        if (progress && !progress(0.9 * i / frames.size(), "detect")) fail(Status::Cancelled, "cancelled while detecting the tag");
        if (frames[i].cols != camera.width() || frames[i].rows != camera.height()) {
            rejected.push_back(names[i] + ": " + std::to_string(frames[i].cols) + "x" + std::to_string(frames[i].rows) +
                               " does not match the camera model's " + std::to_string(camera.width()) + "x" +
                               std::to_string(camera.height()));
            continue;
        }
        FrameCorners f{names[i], {}};
        std::string why;
        if (!detect_tag_corners(frames[i], rig, &f.pixels)) {
            rejected.push_back(names[i] + ": the rig's tag is not seen");
        } else if (!lens_corners(frames[i], names[i], camera, rig, o.corner_bias_px, f.pixels, why)) {
            rejected.push_back(names[i] + why);
        } else {
            seen.push_back(f);
        }
    }
    RigCameraResult r = calibrate(seen, rejected, camera, rig, o, t0);
    if (progress) progress(1.0, "done");
    return r;
}

RigCameraResult calibrate_rig_camera(const std::vector<std::string>& image_paths, const CameraModel& camera, const Rig& rig,
                                     const RigCameraOptions& o, const std::function<bool(double, const char*)>& progress) {
    require(!image_paths.empty(), "image_paths: no images given");
    std::vector<cv::Mat> frames;
    for (const std::string& p : image_paths) frames.push_back(to_rgb8(load_image(p), p));
    return calibrate_rig_camera(frames, image_paths, camera, rig, o, progress);
}

void write_rig_camera_report(const RigCameraResult& r, const std::string& path) {
    nlohmann::json j = {{"R_cm", std::vector<double>(r.T_cm.R.val, r.T_cm.R.val + 9)},
                        {"t_cm_m", {r.T_cm.t[0], r.T_cm.t[1], r.T_cm.t[2]}},
                        {"camera_center_m", {r.T_cm.camera_center_m()[0], r.T_cm.camera_center_m()[1], r.T_cm.camera_center_m()[2]}},
                        {"rotation_sigma_deg", {r.rotation_sigma_deg[0], r.rotation_sigma_deg[1], r.rotation_sigma_deg[2]}},
                        {"position_sigma_mm", {r.position_sigma_mm[0], r.position_sigma_mm[1], r.position_sigma_mm[2]}},
                        {"covariance", r.covariance},
                        {"corner_rms_px", r.corner_rms_px},
                        {"noise_sigma_px", r.noise_sigma_px},
                        {"frames_used", r.files},
                        {"rejected", r.rejected},
                        {"time_s", r.time_s},
                        {"summary", r.summary}};
    write_json_file(j, path);
}

}  // namespace pt
