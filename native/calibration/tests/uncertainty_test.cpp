// Projection uncertainty: ours against mrcal's own (Debian's python3-mrcal 2.2,
// mrcal.projection_uncertainty) on the same problem, and against the spread of re-solves
// with fresh noise.
#include "calibration/intrinsics.hpp"
#include "fixtures.hpp"
#include "studio/board.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>

using namespace pt;

namespace {

const Chessboard kBoard{10, 7, 0.03};

CameraModel opencv5_truth() {
    return CameraModel("LENSMODEL_OPENCV5", {620, 615, 322, 236, -0.28, 0.12, 0.0008, -0.0005, -0.06}, 640, 480);
}

std::vector<BoardView> views_at(const CameraModel& truth, const std::vector<Pose>& poses, double noise_px, uint64_t seed) {
    std::vector<BoardView> views;
    for (size_t i = 0; i < poses.size(); ++i)
        views.push_back({"view" + std::to_string(i), project_board(truth, kBoard, poses[i], noise_px, seed * 100 + i)});
    return views;
}

IntrinsicsOptions options(const std::string& lensmodel, double distance_m = 0) {
    IntrinsicsOptions o;
    o.lensmodel = lensmodel;
    o.reject_outliers = false;  // mrcal's side re-solves without it, so both see every point
    o.opencv_baseline = false;
    o.uncertainty_distance_m = distance_m;
    return o;
}

// Every pixel the result holds a sigma for: the five points, then the grid row by row.
std::vector<std::pair<cv::Point2d, double>> all_sigmas(const IntrinsicsResult& r) {
    std::vector<std::pair<cv::Point2d, double>> out;
    for (const auto& u : r.uncertainty) out.push_back({u.pixel, u.sigma_px});
    const UncertaintyGrid& g = r.uncertainty_grid;
    for (int y = 0; y < g.rows; ++y)
        for (int x = 0; x < g.cols; ++x) out.push_back({{g.x[x], g.y[y]}, g.sigma_px[y * g.cols + x]});
    return out;
}

// mrcal's answer on the same problem: the observations, our solved state as the seed, the
// same selections, through tests/native/mrcal_uncertainty.py. Fails (never skips) without
// Debian's python3-mrcal.
nlohmann::json mrcal_says(const IntrinsicsResult& r, const std::vector<BoardView>& views, bool splined, double distance_m,
                          const std::string& name) {
    const std::string python = "/usr/bin/python3";
    if (std::system((python + " -c 'import mrcal' 2> /dev/null").c_str()) != 0) {
        ADD_FAILURE() << python << " cannot import mrcal: install Debian's python3-mrcal (the 'mrcal' package, "
                      << "scripts/install-deps.sh)";
        return {};
    }
    using nlohmann::json;
    json p;
    p["lensmodel"] = r.camera.lensmodel();
    p["imagersize"] = {r.camera.width(), r.camera.height()};
    p["intrinsics"] = r.camera.intrinsics();
    p["rows"] = kBoard.rows;
    p["cols"] = kBoard.cols;
    p["spacing"] = kBoard.square_m;
    // The splined model's core is fixed and its knots regularised, as calibrate_intrinsics does.
    p["do_optimize_intrinsics_core"] = !splined;
    p["do_apply_regularization"] = splined;
    p["distance_m"] = distance_m;
    for (const auto& v : r.views) {
        cv::Vec3d rv;
        cv::Rodrigues(v.T_cb.R, rv);
        p["frames_rt_toref"].push_back({rv[0], rv[1], rv[2], v.T_cb.t[0], v.T_cb.t[1], v.T_cb.t[2]});
    }
    for (const auto& v : views)
        for (const auto& q : v.corners) p["observations"].push_back({q.x, q.y, 1.0});
    for (const auto& [q, s] : all_sigmas(r)) p["pixels"].push_back({q.x, q.y});
    const std::string dir = fixtures::scratch("uncertainty-" + name);
    std::ofstream(dir + "/problem.json") << p.dump();
    const char* src = std::getenv("PROBETOOL_SOURCE_DIR");
    const std::string cmd = python + " " + (src ? src : ".") + "/tests/native/mrcal_uncertainty.py " + dir +
                            "/problem.json > " + dir + "/mrcal.json";
    if (std::system(cmd.c_str()) != 0) {
        ADD_FAILURE() << cmd;
        return {};
    }
    return json::parse(std::ifstream(dir + "/mrcal.json"));
}

// Ours within `tolerance` (relative) of mrcal's at every pixel, the figures printed.
void expect_matches_mrcal(const IntrinsicsResult& r, const std::vector<BoardView>& views, bool splined, double distance_m,
                          const std::string& name, double tolerance) {
    const nlohmann::json m = mrcal_says(r, views, splined, distance_m, name);
    ASSERT_TRUE(m.contains("sigma_px"));
    // mrcal re-solving from our optimum stays there: the same problem, so the same state.
    const auto& ours = r.camera.intrinsics();
    const std::vector<double> theirs = m["intrinsics"];
    ASSERT_EQ(theirs.size(), ours.size());
    for (size_t i = 0; i < ours.size(); ++i) EXPECT_NEAR(theirs[i], ours[i], 1e-6 * std::max(1.0, std::abs(ours[i]))) << i;
    const auto sig = all_sigmas(r);
    const std::vector<double> theirs_sigma = m["sigma_px"];
    ASSERT_EQ(theirs_sigma.size(), sig.size());
    double worst = 0;
    for (size_t i = 0; i < sig.size(); ++i) {
        const double ratio = sig[i].second / theirs_sigma[i];
        worst = std::max(worst, std::abs(ratio - 1));
        EXPECT_NEAR(ratio, 1.0, tolerance) << name << " at " << sig[i].first << ": ours " << sig[i].second << " px, mrcal "
                                           << theirs_sigma[i] << " px";
    }
    std::printf("%s: ours/mrcal at centre %.6f, corners %.6f %.6f %.6f %.6f; worst |ratio-1| over %zu pixels %.2e; "
                "mrcal's noise %.5f px; uncertainty %.4f s, solve %.4f s\n",
                name.c_str(), sig[0].second / theirs_sigma[0], sig[1].second / theirs_sigma[1],
                sig[2].second / theirs_sigma[2], sig[3].second / theirs_sigma[3], sig[4].second / theirs_sigma[4],
                sig.size(), worst, m["observed_pixel_uncertainty"].get<double>(), r.uncertainty_time_s, r.time_s);
}

}  // namespace

// The same method on the same problem gives the same numbers: mrcal re-solves from our
// optimum and stays there, so the ratios are 1 up to rounding (measured within 3e-12); 1e-6
// leaves room for the re-solve's convergence and still catches any change of method (leaving
// the regularisation rows in J_obs moves the splined corners by a factor 1.5-4).
TEST(Uncertainty, Opencv5MatchesMrcalAtInfinity) {
    const CameraModel truth = opencv5_truth();
    const std::vector<BoardView> views = views_at(truth, board_poses(truth, kBoard, 20, 11), 0.3, 11);
    const IntrinsicsResult r = calibrate_intrinsics(views, kBoard, 640, 480, options("LENSMODEL_OPENCV5"));
    ASSERT_EQ(r.uncertainty.size(), 5u);
    ASSERT_EQ(r.uncertainty_grid.sigma_px.size(), size_t(UncertaintyGrid::kCols * UncertaintyGrid::kRows));
    expect_matches_mrcal(r, views, false, 0, "opencv5-infinity", 1e-6);
    // report.json carries the grid as docs/formats.md says.
    const std::string path = fixtures::scratch("uncertainty-report") + "/report.json";
    write_intrinsics_report(r, kBoard, path);
    const nlohmann::json u = nlohmann::json::parse(std::ifstream(path))["uncertainty"];
    EXPECT_EQ(u["points"].size(), 5u);
    EXPECT_EQ(u["grid"]["cols"], 16);
    EXPECT_EQ(u["grid"]["rows"], 12);
    EXPECT_EQ(u["grid"]["x"].size(), 16u);
    EXPECT_EQ(u["grid"]["y"].size(), 12u);
    EXPECT_DOUBLE_EQ(u["grid"]["x"][0].get<double>(), 19.5);    // cell centres: (c + 0.5) * 640 / 16 - 0.5
    EXPECT_DOUBLE_EQ(u["grid"]["y"][11].get<double>(), 459.5);  // (11 + 0.5) * 480 / 12 - 0.5
    ASSERT_EQ(u["grid"]["sigma_px"].size(), 192u);
    for (size_t i = 0; i < 192; ++i) EXPECT_DOUBLE_EQ(u["grid"]["sigma_px"][i].get<double>(), r.uncertainty_grid.sigma_px[i]);
    EXPECT_NE(u["method"].get<std::string>().find("mean-frames"), std::string::npos);
}

TEST(Uncertainty, Opencv5MatchesMrcalAtOneMetre) {
    const CameraModel truth = opencv5_truth();
    const std::vector<BoardView> views = views_at(truth, board_poses(truth, kBoard, 20, 12), 0.3, 12);
    const IntrinsicsResult r = calibrate_intrinsics(views, kBoard, 640, 480, options("LENSMODEL_OPENCV5", 1.0));
    expect_matches_mrcal(r, views, false, 1.0, "opencv5-1m", 1e-6);
}

TEST(Uncertainty, SplinedMatchesMrcal) {
    // A wide lens; the spline's core fixed, its knots regularised: Var(b) uses the observation
    // rows of the Jacobian only.
    const CameraModel truth("LENSMODEL_OPENCV5", {420, 420, 322, 236, -0.25, 0.06, 0.0008, -0.0005, -0.01}, 640, 480);
    const std::vector<BoardView> views = views_at(truth, board_poses(truth, kBoard, 20, 13), 0.3, 13);
    const IntrinsicsResult r =
        calibrate_intrinsics(views, kBoard, 640, 480, options("LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx=12_Ny=9_fov_x_deg=90"));
    expect_matches_mrcal(r, views, true, 0, "splined-infinity", 1e-6);
}

// What the prediction claims: recalibrating with fresh noise moves the projection of a point
// fixed in the camera frame by sigma (worst direction). mrcal's reference frame is the
// boards' mean pose, so, as mrcal does, the point (infinitely far) is carried into every board
// frame with the TRUE poses, back with each re-solve's poses, averaged, and projected with the
// re-solved intrinsics. 100 re-solves at 0.3 px: the sample's worst-direction stdev has a
// relative spread of about 1/sqrt(2*99) = 7%, so 30% is 4 of those. (The five points share the
// re-solves, so their ratios move together: 60 re-solves reached 1.34 at a corner, 300 with
// other seeds gave 0.93-1.04; the noise estimate from the residuals is about 3% low.) The old
// simplification (the ray held fixed in the camera frame, printed for contrast) spreads 2-8
// times more here, so this would catch a fall back to it.
TEST(Uncertainty, MonteCarloSpreadMatchesThePrediction) {
    const CameraModel truth = opencv5_truth();
    const std::vector<Pose> poses = board_poses(truth, kBoard, 20, 21);
    const int runs = 100;
    const int points = 5;
    std::vector<std::vector<cv::Point2d>> moved(points), naive(points);
    std::vector<double> predicted(points, 0.0);
    std::vector<cv::Point2d> pixels;
    for (int k = 0; k < runs; ++k) {
        const IntrinsicsResult r = calibrate_intrinsics(views_at(truth, poses, 0.3, 500 + k), kBoard, 640, 480,
                                                        options("LENSMODEL_OPENCV5"));
        for (int j = 0; j < points; ++j) {
            const cv::Point2d q = r.uncertainty[j].pixel;
            predicted[j] += r.uncertainty[j].sigma_px / runs;
            const Vec3 p = truth.unproject(q);
            Vec3 mean(0, 0, 0);
            for (size_t i = 0; i < poses.size(); ++i) mean += r.views[i].T_cb.R * (poses[i].R.t() * p);
            moved[j].push_back(r.camera.project(mean) - q);
            naive[j].push_back(r.camera.project(p) - q);
        }
    }
    // Worst-direction stdev of a sample of 2D offsets (about the sample mean).
    auto worst_stdev = [](const std::vector<cv::Point2d>& d) {
        cv::Point2d m(0, 0);
        for (const auto& v : d) m += v / static_cast<double>(d.size());
        double a = 0, b = 0, c = 0;
        for (const auto& v : d) {
            const cv::Point2d e = v - m;
            a += e.x * e.x, b += e.x * e.y, c += e.y * e.y;
        }
        const double n = static_cast<double>(d.size() - 1);
        a /= n, b /= n, c /= n;
        return std::sqrt(0.5 * (a + c) + std::sqrt(0.25 * (a - c) * (a - c) + b * b));
    };
    for (int j = 0; j < points; ++j) {
        const double spread = worst_stdev(moved[j]);
        std::printf("point %d: predicted %.4f px, re-solve spread %.4f px (ratio %.3f); ray fixed in the camera %.4f px\n", j,
                    predicted[j], spread, spread / predicted[j], worst_stdev(naive[j]));
        EXPECT_NEAR(spread / predicted[j], 1.0, 0.3) << "point " << j;
    }
}
