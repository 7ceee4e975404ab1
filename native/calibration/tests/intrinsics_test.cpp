// Intrinsics against the truth of synthetic views: corners projected exactly through a known
// model, plus Gaussian noise; the detector on rendered images.
#include "calibration/intrinsics.hpp"
#include "fixtures.hpp"
#include "studio/board.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace pt;

namespace {

const Chessboard kBoard{10, 7, 0.03};

std::vector<BoardView> synthetic_views(const CameraModel& truth, int count, double noise_px, uint64_t seed) {
    std::vector<BoardView> views;
    const std::vector<Pose> poses = board_poses(truth, kBoard, count, seed);
    for (int i = 0; i < count; ++i)
        views.push_back({"view" + std::to_string(i), project_board(truth, kBoard, poses[i], noise_px, seed * 100 + i)});
    return views;
}

// A lens with distortion that a 4-term model cannot absorb (k3 matters at the corners).
CameraModel opencv5_truth() {
    return CameraModel("LENSMODEL_OPENCV5", {620, 615, 322, 236, -0.28, 0.12, 0.0008, -0.0005, -0.06}, 640, 480);
}

}  // namespace

TEST(Intrinsics, Opencv5RecoversTheTruthAtThirdPixelNoise) {
    const CameraModel truth = opencv5_truth();
    IntrinsicsOptions o;
    o.lensmodel = "LENSMODEL_OPENCV5";
    const IntrinsicsResult r = calibrate_intrinsics(synthetic_views(truth, 20, 0.3, 1), kBoard, 640, 480, o);
    // With 0.3 px noise the RMS is the noise itself (sqrt(2) * 0.3 per point, 2D); 10% slack.
    EXPECT_NEAR(r.rms_px, 0.3 * std::sqrt(2.0), 0.05);
    const auto& k = r.camera.intrinsics();
    const auto& t = truth.intrinsics();
    // Tolerances about 3 sigma of what 20 views of 70 corners at 0.3 px determine (measured
    // spread over seeds): focal length 0.5%, centre 3 px, k1 0.03.
    EXPECT_NEAR(k[0], t[0], 0.005 * t[0]);
    EXPECT_NEAR(k[1], t[1], 0.005 * t[1]);
    EXPECT_NEAR(k[2], t[2], 3.0);
    EXPECT_NEAR(k[3], t[3], 3.0);
    EXPECT_NEAR(k[4], t[4], 0.03);
    // OpenCV on the same corners reaches the same RMS (same cost, same model), within 1%.
    EXPECT_NEAR(r.opencv.rms_px, r.rms_all_px, 0.01 * r.opencv.rms_px);
    EXPECT_GT(r.opencv.time_s, 0);
    ASSERT_EQ(r.uncertainty.size(), 5u);
    for (const auto& u : r.uncertainty) EXPECT_TRUE(u.sigma_px > 0 && u.sigma_px < 5) << u.pixel;
}

TEST(Intrinsics, PinholeRecoversTheTruth) {
    const CameraModel truth("LENSMODEL_PINHOLE", {800, 800, 330, 245}, 640, 480);
    IntrinsicsOptions o;
    o.lensmodel = "LENSMODEL_PINHOLE";
    const IntrinsicsResult r = calibrate_intrinsics(synthetic_views(truth, 12, 0.3, 2), kBoard, 640, 480, o);
    EXPECT_NEAR(r.rms_px, 0.3 * std::sqrt(2.0), 0.05);
    EXPECT_NEAR(r.sigma_px, 0.3, 0.03);  // the noise estimate is the noise, within 10%
    // Focal length within 0.5% and centre within 3 px (about 3 sigma for 12 views).
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(r.camera.intrinsics()[i], truth.intrinsics()[i], 4.0) << i;
    for (int i = 2; i < 4; ++i) EXPECT_NEAR(r.camera.intrinsics()[i], truth.intrinsics()[i], 3.0) << i;
    EXPECT_EQ(r.outliers, 0);
    // The projection uncertainty scales with the noise: a third of the noise, a third of it (10%).
    const IntrinsicsResult low = calibrate_intrinsics(synthetic_views(truth, 12, 0.1, 2), kBoard, 640, 480, o);
    EXPECT_NEAR(low.uncertainty[0].sigma_px / r.uncertainty[0].sigma_px, 1.0 / 3.0, 0.033);
}

TEST(Intrinsics, OutliersAreRejected) {
    const CameraModel truth = opencv5_truth();
    std::vector<BoardView> views = synthetic_views(truth, 12, 0.3, 3);
    views[2].corners[5] += cv::Point2d(15, -10);  // a wrong corner
    views[7].corners[40] += cv::Point2d(-20, 0);
    const IntrinsicsResult r = calibrate_intrinsics(views, kBoard, 640, 480);
    EXPECT_GE(r.outliers, 2);
    EXPECT_GE(r.views[2].outliers, 1);
    EXPECT_GE(r.views[7].outliers, 1);
    EXPECT_NEAR(r.rms_px, 0.3 * std::sqrt(2.0), 0.06);
    // The planted corners are among the outliers, and their residuals are large.
    EXPECT_TRUE(r.views[2].outlier[5]);
    EXPECT_GT(cv::norm(r.views[2].residuals[5]), 10);
    // The per-corner residuals are the ones the RMS is made of.
    double sum = 0;
    int n = 0;
    for (const auto& v : r.views)
        for (size_t i = 0; i < v.residuals.size(); ++i)
            if (!v.outlier[i]) sum += v.residuals[i].dot(v.residuals[i]), ++n;
    EXPECT_NEAR(std::sqrt(sum / n), r.rms_px, 1e-9);
    // report.json carries them for the managed host's plots: the planted corner is flagged,
    // and the inliers' residuals give rms_px again (to the printed precision, 1e-9).
    const std::string path = fixtures::scratch("calibration-residuals") + "/report.json";
    write_intrinsics_report(r, kBoard, path);
    std::ifstream in(path);
    const nlohmann::json j = nlohmann::json::parse(in);
    const auto& v2 = j["views"][2];
    ASSERT_EQ(v2["corners_px"].size(), static_cast<size_t>(kBoard.corner_count()));
    ASSERT_EQ(v2["residuals_px"].size(), v2["outlier"].size());
    EXPECT_EQ(v2["outlier"][5].get<int>(), 1);
    EXPECT_NEAR(v2["corners_px"][5][0].get<double>(), views[2].corners[5].x, 1e-9);
    double jsum = 0;
    int jn = 0;
    for (const auto& v : j["views"])
        for (size_t i = 0; i < v["outlier"].size(); ++i)
            if (!v["outlier"][i].get<int>()) {
                const double dx = v["residuals_px"][i][0], dy = v["residuals_px"][i][1];
                jsum += dx * dx + dy * dy, ++jn;
            }
    EXPECT_NEAR(std::sqrt(jsum / jn), j["rms_px"].get<double>(), 1e-9);
}

TEST(Intrinsics, AutoPicksTheTrueModelsComplexity) {
    IntrinsicsOptions o;
    o.lensmodel = "auto";
    o.opencv_baseline = false;
    const IntrinsicsResult pin = calibrate_intrinsics(
        synthetic_views(CameraModel("LENSMODEL_PINHOLE", {700, 700, 320, 240}, 640, 480), 10, 0.3, 4), kBoard, 640, 480, o);
    EXPECT_EQ(pin.camera.lensmodel(), "LENSMODEL_PINHOLE") << pin.selection;
    ASSERT_EQ(pin.candidates.size(), 4u);
    // A wide lens with radial and tangential terms: PINHOLE fits it 5x worse, OPENCV5/8 add
    // terms the data does not need.
    const CameraModel wide("LENSMODEL_OPENCV4", {420, 420, 322, 236, -0.25, 0.06, 0.0008, -0.0005}, 640, 480);
    const IntrinsicsResult cv4 = calibrate_intrinsics(synthetic_views(wide, 10, 0.3, 5), kBoard, 640, 480, o);
    EXPECT_EQ(cv4.camera.lensmodel(), "LENSMODEL_OPENCV4") << cv4.selection;
    EXPECT_NE(cv4.selection.find("held-out"), std::string::npos);
    EXPECT_GT(cv4.candidates[0].heldout_rms_px, 2 * cv4.candidates[1].heldout_rms_px);
}

TEST(Intrinsics, CameramodelIsReadByDebiansMrcal) {
    const CameraModel truth = opencv5_truth();
    const IntrinsicsResult r = calibrate_intrinsics(synthetic_views(truth, 10, 0.3, 6), kBoard, 640, 480);
    const std::string dir = fixtures::scratch("calibration-mrcal");
    r.camera.save(dir + "/cam.cameramodel");
    write_intrinsics_report(r, kBoard, dir + "/report.json");
    // mrcal's own Python package (Debian's python3-mrcal, run by the system interpreter).
    const std::string cmd = "/usr/bin/python3 -c \"import mrcal; m = mrcal.cameramodel('" + dir +
                            "/cam.cameramodel'); l, i = m.intrinsics(); print(l, *i, *m.imagersize())\" > " + dir +
                            "/out.txt";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ifstream in(dir + "/out.txt");
    std::string lens;
    in >> lens;
    EXPECT_EQ(lens, "LENSMODEL_OPENCV5");
    for (double v : r.camera.intrinsics()) {
        double x = 0;
        in >> x;
        EXPECT_NEAR(x, v, 1e-9 * std::max(1.0, std::abs(v)));
    }
    int w = 0, h = 0;
    in >> w >> h;
    EXPECT_EQ(w, 640);
    EXPECT_EQ(h, 480);
    std::ifstream rep(dir + "/report.json");
    std::stringstream ss;
    ss << rep.rdbuf();
    EXPECT_NE(ss.str().find("\"rms_px\""), std::string::npos);
}

TEST(Intrinsics, DetectorFindsRenderedCornersSubPixel) {
    const CameraModel truth = opencv5_truth();
    const std::vector<Pose> poses = board_poses(truth, kBoard, 1, 7, 30);
    for (int v = 0; v < 1; ++v) {
        const cv::Mat img = render_chessboard(truth, kBoard, poses[v], 4, 2.0, v);
        const BoardView found = detect_chessboard(img, kBoard, "rendered.png");
        const std::vector<cv::Point2d> exact = project_board(truth, kBoard, poses[v]);
        // The detector may start from either end of the board (180 degree ambiguity).
        double same = 0, flipped = 0;
        const int n = kBoard.corner_count();
        for (int i = 0; i < n; ++i) {
            same += cv::norm(found.corners[i] - exact[i]);
            flipped += cv::norm(found.corners[i] - exact[n - 1 - i]);
        }
        const double mean = std::min(same, flipped) / n;
        EXPECT_LT(mean, 0.15);  // sub-pixel: mean corner error under 0.15 px on a 4x4-supersampled render
    }
}

TEST(Intrinsics, MissingBoardIsReportedPerFile) {
    const cv::Mat blank(480, 640, CV_8U, cv::Scalar(128));
    try {
        detect_chessboard(blank, kBoard, "empty.png");
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::NotFound);
        EXPECT_NE(std::string(e.what()).find("empty.png"), std::string::npos);
    }
    EXPECT_THROW(calibrate_intrinsics(synthetic_views(opencv5_truth(), 2, 0.3, 8), kBoard, 640, 480), Error);
    EXPECT_THROW(parse_chessboard("chessboard:9x:0.02"), Error);
    EXPECT_EQ(parse_chessboard("chessboard:9x6:0.025").cols, 9);
}

TEST(Intrinsics, SplinedModelFitsToTheNoise) {
    // A wide lens fitted with mrcal's splined stereographic model (core fixed, knots solved,
    // mrcal's regularisation on): the residual is the noise, and no worse than OpenCV's
    // 8-term rational model on the same corners.
    const CameraModel truth("LENSMODEL_OPENCV5", {420, 420, 322, 236, -0.25, 0.06, 0.0008, -0.0005, -0.01}, 640, 480);
    IntrinsicsOptions o;
    o.lensmodel = "LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx=12_Ny=9_fov_x_deg=90";
    const IntrinsicsResult r = calibrate_intrinsics(synthetic_views(truth, 20, 0.3, 3), kBoard, 640, 480, o);
    EXPECT_NEAR(r.rms_px, 0.3 * std::sqrt(2.0), 0.03);  // within 7% of the noise
    EXPECT_EQ(r.opencv.flags, "LENSMODEL_OPENCV8");
    EXPECT_LE(r.rms_all_px, r.opencv.rms_px * 1.001);
    EXPECT_EQ(r.camera.lensmodel(), o.lensmodel);
}

TEST(Intrinsics, AutoReportsEverySolveAndCanBeCancelled) {
    const auto views = synthetic_views(opencv5_truth(), 8, 0.3, 5);
    IntrinsicsOptions o;
    o.lensmodel = "auto";
    std::vector<double> fractions;
    std::vector<std::string> stages;
    calibrate_intrinsics(views, kBoard, 640, 480, o, [&](double f, const char* stage) {
        fractions.push_back(f);
        stages.push_back(stage);
        return true;
    });
    // 4 candidates x (4 folds + the full fit) + the chosen model's solve.
    ASSERT_EQ(fractions.size(), 21u);
    for (size_t i = 1; i < fractions.size(); ++i) EXPECT_GT(fractions[i], fractions[i - 1]);
    EXPECT_GE(fractions.front(), 0.0);
    EXPECT_LT(fractions.back(), 1.0);
    EXPECT_EQ(stages.front(), "cross-validating LENSMODEL_PINHOLE, fold 1 of 4");
    EXPECT_EQ(stages.back().rfind("solving LENSMODEL_", 0), 0u) << stages.back();
    int calls = 0;
    try {
        calibrate_intrinsics(views, kBoard, 640, 480, o, [&](double, const char*) { return ++calls < 3; });
        FAIL() << "not cancelled";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::Cancelled);
        EXPECT_EQ(calls, 3);  // stopped at the callback that said no, before that solve
    }
}
