// AprilTag-grid calibration against the studio's truth: grids rendered through a known
// OPENCV5 lens, the tags found by libapriltag, the corners mapped to the regular grid and
// solved by the same mrcal problem as chessboards.
#include "calibration/intrinsics.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "studio/board.hpp"

#include <gtest/gtest.h>
#include <cstdio>
#include <fstream>
#include <sstream>

using namespace pt;

namespace {

const Chessboard kGrid = parse_board("apriltag:5x4:0.03");  // 10x8 points, 0.03 m apart
const Chessboard kChess{10, 7, 0.03};

CameraModel truth_model() {
    return CameraModel("LENSMODEL_OPENCV5", {620, 615, 322, 236, -0.28, 0.12, 0.0008, -0.0005, -0.06}, 640, 480);
}

struct Errors {
    double rms = 0, max = 0;
    int seen = 0;
};

Errors corner_errors(const BoardView& found, const std::vector<cv::Point2d>& exact) {
    Errors e;
    double sum = 0;
    for (size_t i = 0; i < exact.size(); ++i) {
        if (!std::isfinite(found.corners[i].x)) continue;
        const double d = cv::norm(found.corners[i] - exact[i]);
        sum += d * d, e.max = std::max(e.max, d), ++e.seen;
    }
    e.rms = std::sqrt(sum / std::max(1, e.seen));
    return e;
}

double max_core_error(const CameraModel& a, const CameraModel& b, int i0, int i1) {
    double m = 0;
    for (int i = i0; i < i1; ++i) m = std::max(m, std::abs(a.intrinsics()[i] - b.intrinsics()[i]));
    return m;
}

// The largest projection difference between two models (px) over the rays of a grid of
// pixels covering the central `fraction` of the image (the image corners are extrapolation
// for a handful of views).
double max_projection_difference(const CameraModel& a, const CameraModel& b, double fraction = 0.8) {
    double m = 0;
    const double w = a.width() - 1, h = a.height() - 1;
    for (double v = -0.5; v <= 0.5001; v += 0.05)
        for (double u = -0.5; u <= 0.5001; u += 0.05) {
            const cv::Point2d q(0.5 * w + fraction * u * w, 0.5 * h + fraction * v * h);
            m = std::max(m, cv::norm(b.project(a.unproject(q)) - q));
        }
    return m;
}

// Both boards from the same number of views with the same pose sampler (8, seed 21, tilt
// up to 40 degrees), the same lens, render and noise. The chessboard is the reference the
// grid is compared with in the printed figures.
IntrinsicsResult calibrate_rendered(const Chessboard& board, const std::vector<std::vector<int>>& hidden = {}) {
    const CameraModel truth = truth_model();
    const int n = 8;
    const std::vector<Pose> poses = board_poses(truth, board, n, 21, 40);
    std::vector<BoardView> views;
    for (int v = 0; v < n; ++v) {
        const std::string name = "view" + std::to_string(v);
        views.push_back(board.is_apriltag()
                            ? detect_board(render_apriltag_grid(truth, board, poses[v], hidden.empty() ? std::vector<int>{} : hidden[v], 4, 2.0, v), board, name)
                            : detect_board(render_chessboard(truth, board, poses[v], 4, 2.0, v), board, name));
    }
    IntrinsicsOptions o;
    o.lensmodel = "LENSMODEL_OPENCV5";
    const IntrinsicsResult r = calibrate_intrinsics(views, board, 640, 480, o);
    std::printf("%s, %d views: %d points, %d outliers, rms %.4f px (OpenCV %.4f px), |df| %.3f px, |dc| %.3f px, k1 %+.4f "
                "(truth %+.4f); projection vs truth, max over the central 60%% / 80%% / whole image: %.3f / %.3f / %.3f px\n",
                board.spec().c_str(), n, r.points, r.outliers, r.rms_px, r.opencv.rms_px, max_core_error(r.camera, truth, 0, 2),
                max_core_error(r.camera, truth, 2, 4), r.camera.intrinsics()[4], truth.intrinsics()[4],
                max_projection_difference(r.camera, truth, 0.6), max_projection_difference(r.camera, truth, 0.8),
                max_projection_difference(r.camera, truth, 1.0));
    return r;
}

}  // namespace

TEST(AprilTagGrid, SpecParsesAndErrorsNameTheField) {
    const Chessboard g = parse_board("apriltag:6x4:0.025:tag36h11");
    EXPECT_TRUE(g.is_apriltag());
    EXPECT_EQ(g.cols, 12);
    EXPECT_EQ(g.rows, 8);
    EXPECT_EQ(g.tag_count(), 24);
    EXPECT_EQ(g.spec(), "apriltag:6x4:0.025:tag36h11");
    EXPECT_EQ(parse_board("apriltag:3x2:0.05").family, "tag36h11");
    EXPECT_FALSE(parse_board("chessboard:9x6:0.025").is_apriltag());
    auto message = [](const std::string& spec) {
        try {
            parse_board(spec);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message("apriltag:6:0.03").find("COLSxROWS"), std::string::npos);
    EXPECT_NE(message("apriltag:1x4:0.03").find("COLSxROWS"), std::string::npos);
    EXPECT_NE(message("apriltag:6x4").find("TAG_M"), std::string::npos);
    EXPECT_NE(message("apriltag:6x4:-1").find("TAG_M"), std::string::npos);
    EXPECT_NE(message("apriltag:6x4:0.03x").find("TAG_M"), std::string::npos);
    EXPECT_NE(message("apriltag:6x4:0.03:").find("FAMILY"), std::string::npos);
    EXPECT_NE(message("grid:6x4:0.03").find("chessboard: or apriltag:"), std::string::npos);
    // An unknown family is reported when it is used, naming the family field.
    const cv::Mat img(480, 640, CV_8U, cv::Scalar(128));
    try {
        detect_board(img, parse_board("apriltag:3x2:0.03:tag99h1"), "x.png");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("family"), std::string::npos) << e.what();
    }
    // More tags than the family has ids (tag16h5: 30).
    try {
        detect_board(img, parse_board("apriltag:8x4:0.03:tag16h5"), "x.png");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("COLSxROWS: 32 tags, tag16h5 has 30 ids"), std::string::npos) << e.what();
    }
}

TEST(AprilTagGrid, TagCornersMapToTheGrid) {
    // Tag 0's top-left corner is point 0; tag 1 starts two points to the right; marker order
    // is bottom-left, bottom-right, top-right, top-left as printed (y down the page).
    const std::array<int, 4> t0 = kGrid.tag_corner_indices(0), t6 = kGrid.tag_corner_indices(6);
    EXPECT_EQ(t0, (std::array<int, 4>{10, 11, 1, 0}));
    EXPECT_EQ(t6, (std::array<int, 4>{32, 33, 23, 22}));  // row 1, column 1: points (2,2)..(3,3)
}

TEST(AprilTagGrid, DetectedCornersAreWithinAFifthOfAPixel) {
    const CameraModel truth = truth_model();
    const std::vector<Pose> poses = board_poses(truth, kGrid, 3, 11, 35);
    for (int v = 0; v < 3; ++v) {
        const cv::Mat img = render_apriltag_grid(truth, kGrid, poses[v], {}, 4, 2.0, v);
        const BoardView found = detect_board(img, kGrid, "grid.png");
        const Errors e = corner_errors(found, project_board(truth, kGrid, poses[v]));
        std::printf("view %d: %d of %d points, corner error rms %.4f px, max %.4f px\n", v, e.seen, kGrid.corner_count(),
                    e.rms, e.max);
        EXPECT_EQ(e.seen, kGrid.corner_count());  // every tag found on a clean render
        EXPECT_LT(e.rms, 0.2);                    // the brief's bound, on a 4x4-supersampled render, 2 codes of noise
        EXPECT_LT(e.max, 0.5);
    }
}

TEST(AprilTagGrid, EightViewsRecoverTheOpencv5Model) {
    const CameraModel truth = truth_model();
    const IntrinsicsResult g = calibrate_rendered(kGrid);
    // Tolerances (8 views; measured about a third of each): focal length 0.2%, centre 1 px,
    // the projection within 1 px over the central 80% of the image (the corners are
    // extrapolation), residuals of libapriltag's corner noise, a few corners rejected.
    EXPECT_LT(max_core_error(g.camera, truth, 0, 2), 0.002 * truth.intrinsics()[0]);
    EXPECT_LT(max_core_error(g.camera, truth, 2, 4), 1.0);
    EXPECT_LT(max_projection_difference(g.camera, truth), 1.0);
    EXPECT_LT(g.rms_px, 0.15);
    EXPECT_LE(g.outliers, g.points / 50);
}

TEST(AprilTagGrid, ChessboardOnTheSameViewCountForComparison) {
    const CameraModel truth = truth_model();
    const IntrinsicsResult c = calibrate_rendered(kChess);
    EXPECT_LT(max_core_error(c.camera, truth, 0, 2), 0.002 * truth.intrinsics()[0]);
    EXPECT_LT(max_projection_difference(c.camera, truth), 1.0);
}

TEST(AprilTagGrid, OccludedTagsAreMissingAndStillCalibrate) {
    const CameraModel truth = truth_model();
    const int n = 8;
    // Three to five distinct tags painted over in every view, a different set each time.
    std::vector<std::vector<int>> hidden(n);
    int missing = 0;
    for (int v = 0; v < n; ++v) {
        for (int k = 0; k < 3 + v % 3; ++k) hidden[v].push_back((v * 7 + k * 3) % kGrid.tag_count());
        missing += 4 * static_cast<int>(hidden[v].size());
    }
    const std::vector<Pose> poses = board_poses(truth, kGrid, n, 21, 40);
    const BoardView one = detect_board(render_apriltag_grid(truth, kGrid, poses[0], hidden[0], 4, 2.0, 0), kGrid, "o0");
    for (int id : hidden[0])
        for (int i : kGrid.tag_corner_indices(id)) EXPECT_TRUE(std::isnan(one.corners[i].x)) << "tag " << id;
    const IntrinsicsResult r = calibrate_rendered(kGrid, hidden);
    EXPECT_EQ(r.points, n * kGrid.corner_count() - missing);  // missing points are not points
    EXPECT_LE(r.outliers, r.points / 50);                                       // ... nor outliers
    EXPECT_LT(r.rms_px, 0.15);
    EXPECT_LT(max_projection_difference(r.camera, truth), 1.0);  // the whole grid's tolerance
    // Over half of the tags hidden: the view is refused, saying how many were seen.
    std::vector<int> most;
    for (int id = 0; id < 11; ++id) most.push_back(id);
    try {
        detect_board(render_apriltag_grid(truth, kGrid, poses[0], most, 2, 2.0, 0), kGrid, "hidden.png");
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::NotFound);
        EXPECT_NE(std::string(e.what()).find("hidden.png: 9 of the 20"), std::string::npos) << e.what();
    }
}

TEST(AprilTagGrid, FilesReportTheRejectedPhotoAndTheSpec) {
    const CameraModel truth = truth_model();
    const std::string dir = fixtures::scratch("calibration-apriltag-files");
    const std::vector<Pose> poses = board_poses(truth, kGrid, 6, 41, 35);
    std::vector<std::string> files;
    for (int v = 0; v < 6; ++v) {
        std::vector<int> hidden;
        if (v == 5)  // most tags painted over: refused
            for (int id = 0; id < 15; ++id) hidden.push_back(id);
        files.push_back(dir + "/grid_" + std::to_string(v) + ".png");
        save_image(render_apriltag_grid(truth, kGrid, poses[v], hidden, 2, 2.0, v), files.back());
    }
    IntrinsicsOptions o;
    o.lensmodel = "LENSMODEL_OPENCV4";
    const IntrinsicsResult r = calibrate_camera_files(files, kGrid, o);
    EXPECT_EQ(r.views.size(), 5u);
    ASSERT_EQ(r.rejected.size(), 1u);
    EXPECT_NE(r.rejected[0].find("grid_5.png: 5 of the 20 tag36h11 tags"), std::string::npos) << r.rejected[0];
    EXPECT_LT(r.rms_px, 0.2);  // libapriltag's corner noise, as above
    write_intrinsics_report(r, kGrid, dir + "/report.json");
    std::ifstream f(dir + "/report.json");
    std::stringstream ss;
    ss << f.rdbuf();
    EXPECT_NE(ss.str().find("\"spec\": \"apriltag:5x4:0.03:tag36h11\""), std::string::npos);
}
