#include "calibration/intrinsics.hpp"
#include "core/parallel.hpp"
#include "imageio/imageio.hpp"
#include "marker/marker.hpp"
#include "marker/tag_family.hpp"
#include "core/json.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <mrcal.h>
#include <suitesparse/cholmod.h>
}

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <optional>
#include <thread>

namespace pt {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

mrcal_lensmodel_t lensmodel_of(const std::string& name) {
    mrcal_lensmodel_t m;
    if (!mrcal_lensmodel_from_name(&m, name.c_str()))
        fail(Status::InvalidArgument, "lensmodel: '" + name + "' is not an mrcal lens model name");
    return m;
}

// A board point the view saw (AprilTag grids leave the points of unseen tags NaN).
bool seen(const cv::Point2d& q) { return std::isfinite(q.x) && std::isfinite(q.y); }

Pose pose_of(const mrcal_pose_t& p) {
    Pose T;
    cv::Rodrigues(cv::Vec3d(p.r.x, p.r.y, p.r.z), T.R);
    T.t = Vec3(p.t.x, p.t.y, p.t.z);
    return T;
}

// The board's pose from corners and (already solved) intrinsics: corners unprojected through
// the lens model to normalised pinhole coordinates, then OpenCV's PnP.
mrcal_pose_t pose_seed(const CameraModel& camera, const Chessboard& board, const BoardView& v) {
    std::vector<Vec3> rays(v.corners.size());
    camera.unproject(v.corners.data(), v.corners.size(), rays.data());
    std::vector<cv::Point2d> normalised;
    std::vector<cv::Point3d> object;
    for (size_t i = 0; i < rays.size(); ++i) {
        if (!seen(v.corners[i]) || rays[i][2] <= 1e-6) continue;
        normalised.emplace_back(rays[i][0] / rays[i][2], rays[i][1] / rays[i][2]);
        const Vec3 b = board.corner(static_cast<int>(i));
        object.emplace_back(b[0], b[1], b[2]);
    }
    require(normalised.size() >= 4, v.name + ": too few corners in front of the camera to place the board");
    cv::Vec3d r, t;
    cv::solvePnP(object, normalised, cv::Matx33d::eye(), cv::noArray(), r, t, false, cv::SOLVEPNP_ITERATIVE);
    mrcal_pose_t p;
    p.r = {{r[0], r[1], r[2]}};
    p.t = {{t[0], t[1], t[2]}};
    return p;
}

// One mrcal problem: one camera at the reference, one frame per view.
struct Solve {
    std::string lensmodel_name;
    mrcal_lensmodel_t lensmodel;
    std::vector<double> intrinsics;
    std::vector<mrcal_pose_t> frames;
    std::vector<mrcal_point3_t> pool;  // (views, rows, cols): x, y, weight (< 0: outlier or missing)
    std::vector<uint8_t> missing;      // 1 where the view did not see the point (mrcal ignores it)
    std::vector<mrcal_observation_board_t> observations;
    int imagersize[2];
};

Solve make_solve(const std::vector<BoardView>& views, const std::string& lensmodel, int width, int height) {
    Solve s;
    s.lensmodel_name = lensmodel;
    s.lensmodel = lensmodel_of(lensmodel);
    s.imagersize[0] = width;
    s.imagersize[1] = height;
    for (size_t i = 0; i < views.size(); ++i) {
        mrcal_observation_board_t o;
        o.icam.intrinsics = 0;
        o.icam.extrinsics = -1;  // the camera is the reference frame
        o.iframe = static_cast<int>(i);
        s.observations.push_back(o);
        for (const cv::Point2d& q : views[i].corners) {
            s.pool.push_back(seen(q) ? mrcal_point3_t{{q.x, q.y, 1.0}} : mrcal_point3_t{{0.0, 0.0, -1.0}});
            s.missing.push_back(seen(q) ? 0 : 1);
        }
    }
    return s;
}

mrcal_problem_selections_t selections(bool core, bool distortions, bool frames, bool regularize, bool outliers) {
    mrcal_problem_selections_t p{};
    p.do_optimize_intrinsics_core = core;
    p.do_optimize_intrinsics_distortions = distortions;
    p.do_optimize_extrinsics = false;
    p.do_optimize_frames = frames;
    p.do_optimize_calobject_warp = false;
    p.do_apply_regularization = regularize;
    p.do_apply_outlier_rejection = outliers;
    return p;
}

bool is_splined(const mrcal_lensmodel_t& m) { return m.type == MRCAL_LENSMODEL_SPLINED_STEREOGRAPHIC; }

void run(Solve& s, const Chessboard& board, mrcal_problem_selections_t sel) {
    const mrcal_problem_constants_t constants{-1.0, -1.0};
    const int n = static_cast<int>(s.frames.size());
    const mrcal_stats_t st = mrcal_optimize(nullptr, 0, nullptr, 0, s.intrinsics.data(), nullptr, s.frames.data(), nullptr,
                                            nullptr, 1, 0, n, 0, 0, s.observations.data(), nullptr, n, 0, s.pool.data(),
                                            &s.lensmodel, s.imagersize, sel, &constants, board.square_m, board.cols,
                                            board.rows, false, false);
    if (!(st.rms_reproj_error__pixels >= 0) || !std::isfinite(st.rms_reproj_error__pixels))
        fail(Status::Internal, "mrcal_optimize failed for " + s.lensmodel_name + " (see mrcal's message on stderr)");
    for (double v : s.intrinsics)
        if (!std::isfinite(v)) fail(Status::Internal, "mrcal_optimize returned non-finite intrinsics for " + s.lensmodel_name);
}

// The whole calibration of one model: a pinhole seed (OpenCV's closed form from the
// homographies, then PnP per view), mrcal on the core and poses, then on everything with
// outlier rejection.
Solve calibrate(const std::vector<BoardView>& views, const Chessboard& board, const std::string& lensmodel, int width,
                int height, bool reject_outliers) {
    Solve s = make_solve(views, lensmodel, width, height);
    std::vector<std::vector<cv::Point3f>> object(views.size());
    std::vector<std::vector<cv::Point2f>> image(views.size());
    for (size_t v = 0; v < views.size(); ++v)
        for (int i = 0; i < board.corner_count(); ++i) {
            if (!seen(views[v].corners[i])) continue;
            const Vec3 b = board.corner(i);
            object[v].emplace_back(static_cast<float>(b[0]), static_cast<float>(b[1]), 0.f);
            image[v].emplace_back(views[v].corners[i]);
        }
    const cv::Mat K = cv::initCameraMatrix2D(object, image, cv::Size(width, height), 1.0);
    const double f = 0.5 * (K.at<double>(0, 0) + K.at<double>(1, 1));
    require(std::isfinite(f) && f > 0, "intrinsics: no focal length fits these views (are the boards all parallel?)");
    const CameraModel seed("LENSMODEL_PINHOLE", {f, f, (width - 1) * 0.5, (height - 1) * 0.5}, width, height);
    for (const BoardView& v : views) s.frames.push_back(pose_seed(seed, board, v));

    s.intrinsics.assign(mrcal_lensmodel_num_params(&s.lensmodel), 0.0);
    // The splined model's core is stereographic; near the axis its focal length is the pinhole one.
    s.intrinsics[0] = s.intrinsics[1] = f;
    s.intrinsics[2] = (width - 1) * 0.5;
    s.intrinsics[3] = (height - 1) * 0.5;
    const bool splined = is_splined(s.lensmodel);
    // Regularisation only where the model needs it (the spline's unobserved knots); it
    // would bias the parametric models' distortion toward zero.
    run(s, board, selections(!splined, splined, true, splined, false));
    run(s, board, selections(!splined, true, true, splined, reject_outliers));
    return s;
}

// Per-point squared errors of a solve (NaN for outliers).
std::vector<double> squared_errors(const Solve& s, const Chessboard& board) {
    const CameraModel cam(s.lensmodel_name, s.intrinsics, s.imagersize[0], s.imagersize[1]);
    const int N = board.corner_count();
    std::vector<double> e(s.pool.size());
    std::vector<Vec3> p(N);
    std::vector<cv::Point2d> q(N);
    for (size_t v = 0; v < s.frames.size(); ++v) {
        const Pose T = pose_of(s.frames[v]);
        for (int i = 0; i < N; ++i) p[i] = T.to_camera(board.corner(i));
        cam.project(p.data(), N, q.data());
        for (int i = 0; i < N; ++i) {
            const mrcal_point3_t& o = s.pool[v * N + i];
            const double dx = q[i].x - o.x, dy = q[i].y - o.y;
            e[v * N + i] = o.z < 0 ? std::nan("") : dx * dx + dy * dy;
        }
    }
    return e;
}

// RMS on views the intrinsics never saw: each view's pose solved with the intrinsics fixed.
double heldout_sum_squares(const Solve& fitted, const std::vector<BoardView>& views, const Chessboard& board,
                           int* count) {
    const CameraModel cam(fitted.lensmodel_name, fitted.intrinsics, fitted.imagersize[0], fitted.imagersize[1]);
    Solve s = make_solve(views, fitted.lensmodel_name, fitted.imagersize[0], fitted.imagersize[1]);
    s.intrinsics = fitted.intrinsics;
    for (const BoardView& v : views) s.frames.push_back(pose_seed(cam, board, v));
    run(s, board, selections(false, false, true, false, true));
    double sum = 0;
    for (double e : squared_errors(s, board))
        if (!std::isnan(e)) sum += e, ++*count;
    return sum;
}

// Var(b), the covariance of the whole solved state, as mrcal 2.2 computes it
// (mrcal.projection_uncertainty): with J mrcal's packed Jacobian at the optimum and J_obs its
// rows from the board observations (the regularisation rows are not measurements, so they
// add no noise), Var(b*) = s^2 (J^T J)^-1 J_obs^T J_obs (J^T J)^-1, unpacked by mrcal's
// state scales D: Var(b) = D Var(b*) D. s is mrcal's observed_pixel_uncertainty: the
// standard deviation of the inlier residual coordinates.
struct StateVariance {
    Eigen::MatrixXd var;       // Nstate x Nstate, in the state's own units
    int i_intrinsics = 0;      // where the solved lens parameters start in the state
    int n_intrinsics = 0;      // how many are solved
    int skip = 0;              // leading lens parameters not solved (the splined model's core)
    std::vector<int> i_frames; // each board pose's (r, t) in the state
    double pixel_sigma = 0;
};

StateVariance state_variance(const Solve& s, const Chessboard& board, bool regularize) {
    const int n = static_cast<int>(s.frames.size());
    const mrcal_problem_selections_t sel = selections(!is_splined(s.lensmodel), true, true, regularize, false);
    const int Nstate = mrcal_num_states(1, 0, n, 0, 0, n, sel, &s.lensmodel);
    const int Nmeas = mrcal_num_measurements(n, 0, board.cols, board.rows, 1, 0, n, 0, 0, sel, &s.lensmodel);
    const int Nobs = mrcal_num_measurements_boards(n, board.cols, board.rows);
    const int Nnz = _mrcal_num_j_nonzero(n, 0, board.cols, board.rows, 1, 0, n, 0, 0, s.observations.data(), nullptr,
                                         sel, &s.lensmodel);
    std::vector<double> b(Nstate), x(Nmeas), Jx(Nnz);
    std::vector<int> Jp(Nmeas + 1), Ji(Nnz);
    cholmod_sparse Jt{};
    Jt.nrow = Nstate;
    Jt.ncol = Nmeas;
    Jt.nzmax = Nnz;
    Jt.p = Jp.data();
    Jt.i = Ji.data();
    Jt.x = Jx.data();
    Jt.stype = 0;
    Jt.itype = CHOLMOD_INT;
    Jt.xtype = CHOLMOD_REAL;
    Jt.dtype = CHOLMOD_DOUBLE;
    Jt.sorted = 1;
    Jt.packed = 1;
    const mrcal_problem_constants_t constants{-1.0, -1.0};
    if (!mrcal_optimizer_callback(b.data(), Nstate * static_cast<int>(sizeof(double)), x.data(),
                                  Nmeas * static_cast<int>(sizeof(double)), &Jt, s.intrinsics.data(), nullptr, s.frames.data(),
                                  nullptr, nullptr, 1, 0, n, 0, 0, s.observations.data(), nullptr, n, 0, s.pool.data(),
                                  &s.lensmodel, s.imagersize, sel, &constants, board.square_m, board.cols, board.rows,
                                  false))
        fail(Status::Internal, "mrcal_optimizer_callback failed");
    // J_obs^T J_obs over the observation rows (the leading Nobs), then J^T J adds the rest.
    auto accumulate = [&](Eigen::MatrixXd& M, int m0, int m1) {
        for (int m = m0; m < m1; ++m)
            for (int a = Jp[m]; a < Jp[m + 1]; ++a)
                for (int c = Jp[m]; c < Jp[m + 1]; ++c) M(Ji[c], Ji[a]) += Jx[a] * Jx[c];
    };
    Eigen::MatrixXd JoJ = Eigen::MatrixXd::Zero(Nstate, Nstate);
    accumulate(JoJ, 0, Nobs);
    Eigen::MatrixXd JtJ = JoJ;
    accumulate(JtJ, Nobs, Nmeas);
    const Eigen::LLT<Eigen::MatrixXd> llt(JtJ);
    if (llt.info() != Eigen::Success)
        fail(Status::InvalidArgument, "intrinsics: " + s.lensmodel_name +
                                          " is not determined by these views (J^T J is singular); capture more views, tilted "
                                          "and spread over the image");
    StateVariance v;
    if (Nobs == Nmeas) {
        v.var = llt.solve(Eigen::MatrixXd::Identity(Nstate, Nstate));
    } else {
        const Eigen::MatrixXd X = llt.solve(JoJ);  // (J^T J)^-1 J_obs^T J_obs
        v.var = llt.solve(X.transpose());           // ... (J^T J)^-1, both sides symmetric
    }
    // observed_pixel_uncertainty: the population standard deviation of the inlier residuals (x, y together).
    double sum = 0, sum2 = 0;
    int count = 0;
    for (size_t p = 0; p < s.pool.size(); ++p)
        if (s.pool[p].z > 0)
            for (int k = 0; k < 2; ++k) sum += x[2 * p + k], sum2 += x[2 * p + k] * x[2 * p + k], count++;
    require(count > 0, "intrinsics: no inlier to estimate the noise from");
    const double mean = sum / count;
    v.pixel_sigma = std::sqrt(std::max(0.0, sum2 / count - mean * mean));
    std::vector<double> D(Nstate, 1.0);
    mrcal_unpack_solver_state_vector(D.data(), 1, 0, n, 0, 0, sel, &s.lensmodel);
    const Eigen::Map<const Eigen::VectorXd> d(D.data(), Nstate);
    v.var = (v.pixel_sigma * v.pixel_sigma) * d.asDiagonal() * v.var * d.asDiagonal();
    v.i_intrinsics = mrcal_state_index_intrinsics(0, 1, 0, n, 0, 0, n, sel, &s.lensmodel);
    v.n_intrinsics = mrcal_num_states_intrinsics(1, sel, &s.lensmodel);
    v.skip = mrcal_lensmodel_num_params(&s.lensmodel) - v.n_intrinsics;
    for (int i = 0; i < n; ++i) v.i_frames.push_back(mrcal_state_index_frames(i, 1, 0, n, 0, 0, n, sel, &s.lensmodel));
    return v;
}

// The worst-direction 1-sigma of the projection at pixel q, mrcal 2.2's "mean-frames" way:
// the point p on q's ray (at distance_m, or infinitely far when distance_m <= 0: rotations
// only) is fixed in the camera (= reference) frame, carried into every board frame with the
// solved poses, brought back with perturbed ones, averaged, and projected with perturbed
// intrinsics. So dq/db = [dq/dintrinsics, dq/dp * dp_ref/dframe_i / N], and
// Var(q) = dq/db Var(b) dq/db^T.
double projection_sigma(const Solve& s, const StateVariance& V, const cv::Point2d& q, double distance_m) {
    const CameraModel cam(s.lensmodel_name, s.intrinsics, s.imagersize[0], s.imagersize[1]);
    const Vec3 ray = cam.unproject(q);
    const bool infinite = !(distance_m > 0);
    const mrcal_point3_t p{{ray[0] * (infinite ? 1 : distance_m), ray[1] * (infinite ? 1 : distance_m),
                            ray[2] * (infinite ? 1 : distance_m)}};
    const int Nlens = mrcal_lensmodel_num_params(&s.lensmodel);
    std::vector<double> dq_di(2 * Nlens);
    mrcal_point2_t out;
    mrcal_point3_t dq_dp[2];
    if (!mrcal_project(&out, dq_dp, dq_di.data(), &p, 1, &s.lensmodel, s.intrinsics.data()))
        fail(Status::Internal, "mrcal_project failed");
    Eigen::Matrix<double, 2, Eigen::Dynamic> G = Eigen::MatrixXd::Zero(2, V.var.rows());
    for (int k = 0; k < 2; ++k)
        for (int i = 0; i < V.n_intrinsics; ++i) G(k, V.i_intrinsics + i) = dq_di[k * Nlens + V.skip + i];
    const double N = static_cast<double>(s.frames.size());
    for (size_t f = 0; f < s.frames.size(); ++f) {
        const double* rt = s.frames[f].r.xyz;  // mrcal_pose_t is (r, t), contiguous
        double pf[3], back[3], J[18];
        if (infinite) {
            mrcal_rotate_point_r_inverted(pf, nullptr, nullptr, rt, p.xyz);
            mrcal_rotate_point_r(back, J, nullptr, rt, pf);  // J: 3x3, d p_ref / d r
        } else {
            mrcal_transform_point_rt_inverted(pf, nullptr, nullptr, rt, p.xyz);
            mrcal_transform_point_rt(back, J, nullptr, rt, pf);  // J: 3x6, d p_ref / d (r, t)
        }
        const int cols = infinite ? 3 : 6;
        for (int k = 0; k < 2; ++k)
            for (int c = 0; c < cols; ++c) {
                double d = 0;
                for (int j = 0; j < 3; ++j) d += dq_dp[k].xyz[j] * J[j * cols + c];
                G(k, V.i_frames[f] + c) = d / N;
            }
    }
    // Only the columns the point depends on: the spline's nearby knots and the frames.
    std::vector<int> used;
    for (int i = 0; i < G.cols(); ++i)
        if (G(0, i) != 0 || G(1, i) != 0) used.push_back(i);
    const Eigen::MatrixXd Gu = G(Eigen::all, used);
    const Eigen::Matrix2d S = Gu * V.var(used, used) * Gu.transpose();
    const double a = S(0, 0), bb = S(0, 1), c = S(1, 1);
    return std::sqrt(std::max(0.0, 0.5 * (a + c) + std::sqrt(0.25 * (a - c) * (a - c) + bb * bb)));
}

struct Evaluated {
    Solve solve;
    double rms = 0, rms_all = 0, sigma = 0;
    int inliers = 0;
};

Evaluated evaluate(Solve s, const Chessboard& board, const std::vector<BoardView>& views) {
    Evaluated e;
    const std::vector<double> err = squared_errors(s, board);
    double sum = 0;
    for (double x : err)
        if (!std::isnan(x)) sum += x, ++e.inliers;
    require(e.inliers > 0, "intrinsics: every point was rejected as an outlier");
    e.rms = std::sqrt(sum / e.inliers);
    // All points, outliers included, at the solved parameters.
    Solve all = s;
    for (size_t i = 0; i < all.pool.size(); ++i)
        if (!all.missing[i]) all.pool[i].z = 1.0;
    double sum_all = 0;
    int seen_points = 0;
    for (double x : squared_errors(all, board))
        if (!std::isnan(x)) sum_all += x, ++seen_points;
    e.rms_all = std::sqrt(sum_all / std::max(1, seen_points));
    const int nstate = mrcal_lensmodel_num_params(&s.lensmodel) + 6 * static_cast<int>(views.size());
    e.sigma = std::sqrt(sum / std::max(1, 2 * e.inliers - nstate));
    e.solve = std::move(s);
    return e;
}

std::vector<double> opencv_intrinsics(const cv::Mat& K, const cv::Mat& dist, int nd) {
    std::vector<double> v{K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2)};
    for (int i = 0; i < nd; ++i) v.push_back(dist.at<double>(i));
    return v;
}

OpenCvBaseline opencv_baseline(const std::vector<BoardView>& views, const Chessboard& board, int width, int height,
                               const std::string& lensmodel) {
    OpenCvBaseline b;
    int flags = 0, nd = 0;
    if (lensmodel == "LENSMODEL_PINHOLE") {
        flags = cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3;
        b.flags = "LENSMODEL_PINHOLE";
    } else if (lensmodel == "LENSMODEL_OPENCV4") {
        flags = cv::CALIB_FIX_K3, nd = 4;
        b.flags = lensmodel;
    } else if (lensmodel == "LENSMODEL_OPENCV5") {
        nd = 5;
        b.flags = lensmodel;
    } else {  // OPENCV8, and the closest OpenCV has to a splined model
        flags = cv::CALIB_RATIONAL_MODEL, nd = 8;
        b.flags = "LENSMODEL_OPENCV8";
    }
    std::vector<std::vector<cv::Point3f>> object(views.size());
    std::vector<std::vector<cv::Point2f>> image(views.size());
    for (size_t v = 0; v < views.size(); ++v)
        for (int i = 0; i < board.corner_count(); ++i) {
            if (!seen(views[v].corners[i])) continue;
            const Vec3 p = board.corner(i);
            object[v].emplace_back(static_cast<float>(p[0]), static_cast<float>(p[1]), 0.f);
            image[v].emplace_back(views[v].corners[i]);
        }
    cv::Mat K, dist;
    std::vector<cv::Mat> rvecs, tvecs;
    const auto t0 = Clock::now();
    b.rms_px = cv::calibrateCamera(object, image, cv::Size(width, height), K, dist, rvecs, tvecs, flags,
                                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, DBL_EPSILON));
    b.time_s = seconds_since(t0);
    b.intrinsics = opencv_intrinsics(K, dist, nd);
    return b;
}

// The parametric candidates of "auto", simplest first.
const std::vector<std::string> kAutoModels = {"LENSMODEL_PINHOLE", "LENSMODEL_OPENCV4", "LENSMODEL_OPENCV5",
                                              "LENSMODEL_OPENCV8"};

cv::Mat grey_of(const cv::Mat& image, const std::string& name) {
    require(!image.empty(), name + ": empty image");
    cv::Mat grey;
    if (image.channels() == 3)
        cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    else if (image.channels() == 4)
        cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
    else
        grey = image;
    if (grey.depth() != CV_8U) fail(Status::InvalidArgument, name + ": board images must be 8-bit");
    return grey;
}

}  // namespace

BoardView detect_chessboard(const cv::Mat& image, const Chessboard& board, const std::string& name) {
    require(!board.is_apriltag(), "board: " + board.spec() + " is not a chessboard");
    const cv::Mat grey = grey_of(image, name);
    std::vector<cv::Point2f> corners;
    const bool found = cv::findChessboardCornersSB(grey, cv::Size(board.cols, board.rows), corners,
                                                   cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
    if (!found || static_cast<int>(corners.size()) != board.corner_count())
        fail(Status::NotFound, name + ": no whole " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
                                   " chessboard (inner corners) found; the whole board must be in view and sharp");
    BoardView v;
    v.name = name;
    v.corners.assign(corners.begin(), corners.end());
    return v;
}

BoardView detect_apriltag_grid(const cv::Mat& image, const Chessboard& board, const std::string& name) {
    require(board.is_apriltag(), "board: " + board.spec() + " is not an AprilTag grid");
    const cv::Mat grey = grey_of(image, name);
    // Full resolution: the corners are the measurement here, not a tracking aid.
    MarkerOptions o;
    o.decimation = 1;
    std::vector<TagDetection> found;
    try {
        const uint32_t codes = make_tag_family(board.family)->ncodes;
        if (static_cast<uint32_t>(board.tag_count()) > codes)
            fail(Status::InvalidArgument, "COLSxROWS: " + std::to_string(board.tag_count()) + " tags, " + board.family + " has " +
                                              std::to_string(codes) + " ids");
        found = detect_all_tags(grey, board.family, o);
    } catch (const Error& e) {
        fail(e.status(), "board: " + board.spec() + ": " + e.what());
    }
    BoardView v;
    v.name = name;
    v.corners.assign(board.corner_count(), cv::Point2d(std::nan(""), std::nan("")));
    // An id seen twice (a reflection, a second print) is ambiguous: neither is used.
    std::vector<int> count(board.tag_count(), 0);
    for (const TagDetection& d : found)
        if (d.id >= 0 && d.id < board.tag_count()) ++count[d.id];
    int tags = 0;
    for (const TagDetection& d : found) {
        if (d.id < 0 || d.id >= board.tag_count() || count[d.id] != 1) continue;
        const std::array<int, 4> idx = board.tag_corner_indices(d.id);
        for (int k = 0; k < 4; ++k) v.corners[idx[k]] = d.corners_px[k];
        ++tags;
    }
    if (2 * tags < board.tag_count())
        fail(Status::NotFound, name + ": " + std::to_string(tags) + " of the " + std::to_string(board.tag_count()) + " " +
                                   board.family + " tags (ids 0.." + std::to_string(board.tag_count() - 1) +
                                   ") found; at least half must be seen, sharp and unoccluded");
    return v;
}

BoardView detect_board(const cv::Mat& image, const Chessboard& board, const std::string& name) {
    return board.is_apriltag() ? detect_apriltag_grid(image, board, name) : detect_chessboard(image, board, name);
}

IntrinsicsResult calibrate_intrinsics(const std::vector<BoardView>& views, const Chessboard& board, int width,
                                      int height, const IntrinsicsOptions& options,
                                      const std::function<bool(double, const char*)>& progress) {
    // One step per solve: every fold and the full fit of each candidate, then the chosen model.
    int step = 0, steps = 1;
    auto report = [&](const std::string& stage) {
        if (progress && !progress(static_cast<double>(step++) / steps, stage.c_str())) fail(Status::Cancelled, "calibration cancelled");
    };
    board.validate("board");
    require(width > 0 && height > 0, "intrinsics: image size must be positive");
    require(views.size() >= 3, "intrinsics: " + std::to_string(views.size()) +
                                   " board views; capture at least 3 (10-20 recommended), tilted and spread over the image");
    for (const BoardView& v : views) {
        require(static_cast<int>(v.corners.size()) == board.corner_count(),
                v.name + ": " + std::to_string(v.corners.size()) + " corners, the board has " +
                    std::to_string(board.corner_count()));
        int n = 0;
        for (const auto& q : v.corners) {
            // NaN marks a point not seen; anything else must be a finite pixel.
            require(seen(q) || (std::isnan(q.x) && std::isnan(q.y)), v.name + ": a corner is not finite");
            n += seen(q);
        }
        require(n >= 8, v.name + ": " + std::to_string(n) + " board points seen, at least 8 are needed");
    }

    IntrinsicsResult result;
    std::string chosen = options.lensmodel;
    if (options.lensmodel == "auto") {
        const int folds = std::min<int>(options.folds, static_cast<int>(views.size()));
        require(folds >= 2 && views.size() >= 6, "intrinsics: --lensmodel auto needs at least 6 views to cross-validate");
        steps += static_cast<int>(kAutoModels.size()) * (folds + 1);
        for (const std::string& model : kAutoModels) {
            ModelCandidate c;
            c.lensmodel = model;
            double sum = 0;
            int count = 0;
            for (int k = 0; k < folds; ++k) {
                report("cross-validating " + model + ", fold " + std::to_string(k + 1) + " of " + std::to_string(folds));
                std::vector<BoardView> fit, held;
                for (size_t i = 0; i < views.size(); ++i) (static_cast<int>(i) % folds == k ? held : fit).push_back(views[i]);
                const Solve s = calibrate(fit, board, model, width, height, options.reject_outliers);
                sum += heldout_sum_squares(s, held, board, &count);
            }
            c.heldout_rms_px = std::sqrt(sum / std::max(1, count));
            report("fitting " + model + " to every view");
            const Evaluated e = evaluate(calibrate(views, board, model, width, height, options.reject_outliers), board, views);
            c.fit_rms_px = e.rms;
            try {
                c.center_sigma_px = projection_sigma(e.solve, state_variance(e.solve, board, false),
                                                     {(width - 1) * 0.5, (height - 1) * 0.5}, options.uncertainty_distance_m);
            } catch (const Error& x) {
                if (x.status() != Status::InvalidArgument) throw;
                c.center_sigma_px = -1;  // these views do not determine this model
            }
            result.candidates.push_back(c);
        }
        // The simplest model that predicts held-out views about as well as the best one and
        // whose projection uncertainty these views determine (J^T J not singular).
        const ModelCandidate* best_c = &*std::min_element(
            result.candidates.begin(), result.candidates.end(),
            [](const ModelCandidate& a, const ModelCandidate& b) { return a.heldout_rms_px < b.heldout_rms_px; });
        const double best = best_c->heldout_rms_px;
        const ModelCandidate* pick = nullptr;
        for (const ModelCandidate& c : result.candidates)
            if (c.heldout_rms_px <= best * (1 + options.auto_tolerance) && c.center_sigma_px > 0) {
                pick = &c;
                break;
            }
        require(pick != nullptr, "intrinsics: --lensmodel auto: no candidate model is determined by these views; "
                                 "capture more views, tilted and spread over the whole image");
        chosen = pick->lensmodel;
        char why[600];
        std::snprintf(why, sizeof why,
                      "%s is the simplest model whose held-out RMS (%.4f px, %d-fold cross-validation) is within %.0f%% of "
                      "the best (%.4f px, %s) and whose projection uncertainty is determined (%.3f px at the centre",
                      pick->lensmodel.c_str(), pick->heldout_rms_px, folds, 100 * options.auto_tolerance, best,
                      best_c->lensmodel.c_str(), pick->center_sigma_px);
        std::string reason = why;
        if (best_c != pick && best_c->center_sigma_px > 0) {
            std::snprintf(why, sizeof why, "; %s: %.3f px", best_c->lensmodel.c_str(), best_c->center_sigma_px);
            reason += why;
        }
        reason += ")";
        if (pick != &result.candidates.front()) {
            const ModelCandidate& simpler = *(pick - 1);
            std::snprintf(why, sizeof why, "; the next simpler, %s, holds out at %.4f px", simpler.lensmodel.c_str(),
                          simpler.heldout_rms_px);
            reason += why;
        }
        result.selection = reason;
    } else {
        lensmodel_of(chosen);
        result.selection = "requested";
    }

    const auto t0 = Clock::now();
    report("solving " + chosen);
    const Evaluated e = evaluate(calibrate(views, board, chosen, width, height, options.reject_outliers), board, views);
    result.time_s = seconds_since(t0);
    const Solve& s = e.solve;
    result.camera = CameraModel(chosen, s.intrinsics, width, height);
    result.rms_px = e.rms;
    result.rms_all_px = e.rms_all;
    result.sigma_px = e.sigma;
    result.points = static_cast<int>(std::count(s.missing.begin(), s.missing.end(), 0));
    result.outliers = result.points - e.inliers;
    const std::vector<double> err = squared_errors(s, board);
    const int N = board.corner_count();
    for (size_t v = 0; v < views.size(); ++v) {
        ViewResidual r;
        r.name = views[v].name;
        r.T_cb = pose_of(s.frames[v]);
        double sum = 0;
        int n = 0;
        for (int i = 0; i < N; ++i)
            if (s.missing[v * N + i])
                continue;
            else if (std::isnan(err[v * N + i]))
                ++r.outliers;
            else
                sum += err[v * N + i], ++n;
        r.rms_px = n ? std::sqrt(sum / n) : 0;
        std::vector<Vec3> p(N);
        for (int i = 0; i < N; ++i) p[i] = r.T_cb.to_camera(board.corner(i));
        std::vector<cv::Point2d> q(N);
        result.camera.project(p.data(), N, q.data());
        for (int i = 0; i < N; ++i) {
            r.corners.push_back(views[v].corners[i]);
            r.residuals.push_back(q[i] - views[v].corners[i]);
            r.outlier.push_back(std::isnan(err[v * N + i]) && !s.missing[v * N + i] ? 1 : 0);
        }
        result.views.push_back(r);
    }

    // One Var(b) serves every pixel (a 2 x Nstate gradient each).
    const auto t1 = Clock::now();
    const StateVariance V = state_variance(s, board, is_splined(s.lensmodel));
    const double d = options.uncertainty_distance_m;
    const double w = width - 1, h = height - 1, m = 0.05;  // corners inset by 5%
    for (const cv::Point2d q : {cv::Point2d(0.5 * w, 0.5 * h), cv::Point2d(m * w, m * h), cv::Point2d((1 - m) * w, m * h),
                                cv::Point2d(m * w, (1 - m) * h), cv::Point2d((1 - m) * w, (1 - m) * h)})
        result.uncertainty.push_back({q, projection_sigma(s, V, q, d)});
    UncertaintyGrid& g = result.uncertainty_grid;
    g.cols = UncertaintyGrid::kCols, g.rows = UncertaintyGrid::kRows;
    for (int c = 0; c < g.cols; ++c) g.x.push_back((c + 0.5) * width / g.cols - 0.5);
    for (int r = 0; r < g.rows; ++r) g.y.push_back((r + 0.5) * height / g.rows - 0.5);
    for (int r = 0; r < g.rows; ++r)
        for (int c = 0; c < g.cols; ++c) g.sigma_px.push_back(projection_sigma(s, V, {g.x[c], g.y[r]}, d));
    result.uncertainty_time_s = seconds_since(t1);
    char noise[32], distance[48];
    std::snprintf(noise, sizeof noise, "%.4f", V.pixel_sigma);
    std::snprintf(distance, sizeof distance, "%g m away", d);
    result.uncertainty_method =
        std::string("mrcal 2.2's mean-frames method (mrcal.projection_uncertainty, worst direction), checked against it: "
                    "Var(b) = s^2 (J^T J)^-1 J_obs^T J_obs (J^T J)^-1 from mrcal's Jacobian at the optimum (regularisation "
                    "rows excluded from J_obs), s = ") +
        noise + " px the standard deviation of the inlier residuals; the point on each pixel's ray " +
        (d > 0 ? distance : "infinitely far (rotations only)") +
        ", fixed in the camera frame, goes into every board frame and back through the perturbed poses, averaged, then "
        "through the perturbed intrinsics";

    if (options.opencv_baseline) {
        result.opencv = opencv_baseline(views, board, width, height, chosen);
        std::vector<BoardView> inliers = views;
        for (size_t v = 0; v < views.size(); ++v)
            for (size_t i = 0; i < inliers[v].corners.size(); ++i)
                if (result.views[v].outlier[i]) inliers[v].corners[i] = cv::Point2d(NAN, NAN);
        result.opencv_inliers = opencv_baseline(inliers, board, width, height, chosen);
    }
    return result;
}

DetectedBoards detect_boards(const std::vector<std::string>& paths, const Chessboard& board,
                             const std::function<bool(double, const char*)>& progress) {
    board.validate("board");
    require(!paths.empty(), "images: no files given");
    // Detection is the slow part (about 0.3 s an image): batches of images run in parallel,
    // progress is reported between batches on the calling thread.
    struct Found {
        std::optional<BoardView> view;
        std::string why;
        int width = 0, height = 0;
    };
    std::vector<Found> found(paths.size());
    const int batch = std::max(1u, std::thread::hardware_concurrency());
    for (size_t b0 = 0; b0 < paths.size(); b0 += batch) {
        if (progress && !progress(static_cast<double>(b0) / paths.size(), "detecting corners"))
            fail(Status::Cancelled, "calibration cancelled");
        const int n = static_cast<int>(std::min<size_t>(batch, paths.size() - b0));
        parallel_for(n, n, [&](int i0, int i1) {
            for (int i = i0; i < i1; ++i) {
                Found& f = found[b0 + i];
                const std::string& path = paths[b0 + i];
                const cv::Mat img = load_image(path);
                f.width = img.cols, f.height = img.rows;
                if (img.depth() != CV_8U) {
                    f.why = path + ": not an 8-bit image";
                    continue;
                }
                try {
                    f.view = detect_board(img, board, path);
                } catch (const Error& e) {
                    if (e.status() != Status::NotFound) throw;
                    f.why = e.what();
                }
            }
        });
    }
    DetectedBoards d;
    // One camera, one image size: the size most boards were found at (a stray image of another
    // size, with or without a board, must not decide it).
    std::map<std::pair<int, int>, int> sizes;
    for (const Found& f : found)
        if (f.view) ++sizes[{f.width, f.height}];
    d.width = found[0].width, d.height = found[0].height;
    int most = 0;
    for (size_t i = 0; i < found.size(); ++i) {
        const int n = found[i].view ? sizes[{found[i].width, found[i].height}] : 0;
        if (n > most) most = n, d.width = found[i].width, d.height = found[i].height;
    }
    for (size_t i = 0; i < found.size(); ++i) {
        if (found[i].view && (found[i].width != d.width || found[i].height != d.height))
            d.rejected.push_back(paths[i] + ": " + std::to_string(found[i].width) + "x" + std::to_string(found[i].height) +
                                 ", while the boards were found in " + std::to_string(d.width) + "x" + std::to_string(d.height) +
                                 " images: one camera, one image size");
        else if (found[i].view)
            d.views.push_back(*found[i].view);
        else
            d.rejected.push_back(found[i].why);
    }
    return d;
}

void IntrinsicsOptions::validate(const std::string& where) const {
    if (!(folds >= 2 && folds <= 20)) fail(Status::InvalidArgument, where + ".folds: must be in 2..20");
    if (!(auto_tolerance >= 0 && auto_tolerance < 1)) fail(Status::InvalidArgument, where + ".auto_tolerance: must be in [0, 1)");
}

IntrinsicsResult calibrate_camera_files(const std::vector<std::string>& paths, const Chessboard& board,
                                        const IntrinsicsOptions& options,
                                        const std::function<bool(double, const char*)>& progress) {
    options.validate("options");
    // Detection takes the first 80%, the solves share the rest.
    const auto detecting = [&](double f, const char* stage) { return !progress || progress(0.8 * f, stage); };
    const DetectedBoards d = detect_boards(paths, board, detecting);
    if (d.views.size() < 3) {
        std::string why;
        for (const auto& r : d.rejected) why += "\n  " + r;
        fail(Status::NotFound, "images: the board was found in " + std::to_string(d.views.size()) + " of " +
                                   std::to_string(paths.size()) + " images, at least 3 are needed" + why);
    }
    const auto solving = [&](double f, const char* stage) { return !progress || progress(0.8 + 0.2 * f, stage); };
    IntrinsicsResult r = calibrate_intrinsics(d.views, board, d.width, d.height, options, solving);
    r.rejected = d.rejected;
    if (progress) progress(1.0, "done");
    return r;
}

void write_intrinsics_report(const IntrinsicsResult& r, const Chessboard& board, const std::string& path) {
    using nlohmann::json;
    json j;
    j["lensmodel"] = r.camera.lensmodel();
    j["intrinsics"] = r.camera.intrinsics();
    j["imagersize"] = {r.camera.width(), r.camera.height()};
    j["board"] = {{"spec", board.spec()}, {"cols", board.cols}, {"rows", board.rows}, {"square_m", board.square_m}};
    j["rms_px"] = r.rms_px;
    j["rms_all_points_px"] = r.rms_all_px;
    j["noise_sigma_px"] = r.sigma_px;
    j["points"] = r.points;
    j["outliers"] = r.outliers;
    j["selection"] = r.selection;
    j["solve_time_s"] = r.time_s;
    j["rejected"] = r.rejected;
    for (const auto& v : r.views) {
        std::vector<double> R(v.T_cb.R.val, v.T_cb.R.val + 9);
        // The seen points (pixel, residual, outlier flag) for the managed report's plots.
        json px = json::array(), res = json::array(), out = json::array();
        for (size_t i = 0; i < v.corners.size(); ++i)
            if (seen(v.corners[i])) {
                px.push_back({v.corners[i].x, v.corners[i].y});
                res.push_back({v.residuals[i].x, v.residuals[i].y});
                out.push_back(static_cast<int>(v.outlier[i]));
            }
        j["views"].push_back({{"file", v.name}, {"rms_px", v.rms_px}, {"outliers", v.outliers}, {"R_cb", R},
                              {"t_cb_m", {v.T_cb.t[0], v.T_cb.t[1], v.T_cb.t[2]}},
                              {"corners_px", px}, {"residuals_px", res}, {"outlier", out}});
    }
    j["candidates"] = json::array();
    for (const auto& c : r.candidates)
        j["candidates"].push_back({{"lensmodel", c.lensmodel}, {"fit_rms_px", c.fit_rms_px},
                                   {"heldout_rms_px", c.heldout_rms_px}, {"center_sigma_px", c.center_sigma_px}});
    for (const auto& u : r.uncertainty)
        j["uncertainty"]["points"].push_back({{"pixel", {u.pixel.x, u.pixel.y}}, {"sigma_px", u.sigma_px}});
    const UncertaintyGrid& g = r.uncertainty_grid;
    j["uncertainty"]["grid"] = {{"cols", g.cols}, {"rows", g.rows}, {"x", g.x}, {"y", g.y}, {"sigma_px", g.sigma_px}};
    j["uncertainty"]["method"] = r.uncertainty_method;
    j["uncertainty"]["time_s"] = r.uncertainty_time_s;
    if (!r.opencv.intrinsics.empty()) {
        std::vector<double> diff;
        const auto& a = r.camera.intrinsics();
        const size_t n = r.opencv.flags == r.camera.lensmodel() ? a.size() : 4;  // other models: the core only
        for (size_t i = 0; i < std::min(n, r.opencv.intrinsics.size()); ++i) diff.push_back(a[i] - r.opencv.intrinsics[i]);
        j["opencv"] = {{"lensmodel", r.opencv.flags},       {"rms_px", r.opencv.rms_px},
                       {"intrinsics", r.opencv.intrinsics}, {"time_s", r.opencv.time_s},
                       {"intrinsics_minus_opencv", diff},   {"rms_ratio_mrcal_over_opencv", r.rms_all_px / r.opencv.rms_px},
                       {"inliers", {{"rms_px", r.opencv_inliers.rms_px},
                                    {"intrinsics", r.opencv_inliers.intrinsics},
                                    {"time_s", r.opencv_inliers.time_s},
                                    {"rms_ratio_mrcal_over_opencv", r.rms_px / r.opencv_inliers.rms_px}}}};
    }
    write_json_file(j, path);
}

}  // namespace pt
