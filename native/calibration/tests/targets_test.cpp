// Printed targets: exact physical size, and the printed patterns are what the detectors find.
#include "calibration/intrinsics.hpp"
#include "calibration/sphere_frames.hpp"
#include "calibration/targets.hpp"
#include "comma_locale.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"

#include <gtest/gtest.h>
#include <fstream>
#include <sstream>

using namespace pt;

TEST(Targets, ChessboardAndMarkerAtExactSizeAndDetectable) {
    const std::string dir = fixtures::scratch("calibration-targets");
    const Chessboard board{9, 6, 0.025};
    const Rig rig;
    const std::vector<std::string> files = write_targets(dir, board, rig, 75);
    ASSERT_EQ(files.size(), 4u);
    // SVG in millimetres: (cols + 3) squares across.
    std::ifstream svg(files[0]);
    std::stringstream ss;
    ss << svg.rdbuf();
    EXPECT_NE(ss.str().find("width=\"300.000mm\""), std::string::npos) << ss.str().substr(0, 200);
    // PNG at 75 dpi: 300 mm = 885.8 px.
    const cv::Mat png = load_image(files[1]);
    EXPECT_EQ(png.cols, 886);
    // The printed board is found whole; a row of corners spans 8 squares (200 mm = 590.6 px at
    // 75 dpi) within a pixel (square edges are rounded to whole pixels).
    const BoardView v = detect_chessboard(png, board, files[1]);
    EXPECT_NEAR(cv::norm(v.corners[8] - v.corners[0]), 0.2 / 0.0254 * 75, 1.0);
    // The marker page: the tag is detected, its black square is marker.size_m across.
    const cv::Mat marker = load_image(files[3]);
    std::vector<cv::Point2d> corners;
    ASSERT_TRUE(detect_tag_corners(marker, rig, &corners));
    // Within 1.5 px of 295.3 px (cell edges rounded to whole pixels, the detector's own error).
    EXPECT_NEAR(cv::norm(corners[1] - corners[0]), rig.marker_size_m / 0.0254 * 75, 1.5);
    // Corner order: bottom-left, bottom-right (x right), top-right (y up on the page = image up).
    EXPECT_GT(corners[1].x, corners[0].x);
    EXPECT_LT(corners[2].y, corners[1].y);
}

TEST(Targets, AprilTagGridAtExactSizeAndDetectable) {
    const std::string dir = fixtures::scratch("calibration-targets-grid");
    const Chessboard grid = parse_board("apriltag:4x3:0.02");
    const std::vector<std::string> files = write_targets(dir, grid, Rig(), 150);
    ASSERT_EQ(files.size(), 4u);
    EXPECT_NE(files[0].find("apriltag_grid.svg"), std::string::npos);
    // SVG in millimetres: 7 spacings of 20 mm between the outer corners plus 2 x 30 mm margin.
    std::ifstream svg(files[0]);
    std::stringstream ss;
    ss << svg.rdbuf();
    EXPECT_NE(ss.str().find("width=\"200.000mm\""), std::string::npos) << ss.str().substr(0, 200);
    // Every tag found on the printed page, the outer corners of a row 7 x 20 mm apart
    // (826.8 px at 150 dpi) within 1.5 px (cells rounded to whole pixels, detector error).
    const BoardView v = detect_board(load_image(files[1]), grid, files[1]);
    for (const auto& q : v.corners) ASSERT_TRUE(std::isfinite(q.x));
    EXPECT_NEAR(cv::norm(v.corners[grid.cols - 1] - v.corners[0]), 0.14 / 0.0254 * 150, 1.5);
    EXPECT_GT(v.corners[1].x, v.corners[0].x);          // x to the right on the page
    EXPECT_GT(v.corners[grid.cols].y, v.corners[0].y);  // y down the page
}

// A host's decimal comma (de_DE): printf and the stream wrote width="300,000mm" and x="25,5".
TEST(Targets, SvgUnderACommaLocaleIsTheSame) {
    const std::string dir = fixtures::scratch("calibration-targets-locale");
    const Chessboard board{9, 6, 0.0255};
    const Rig rig;
    const auto read = [](const std::string& path) {
        std::ifstream in(path);
        return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    };
    const std::vector<std::string> c = write_targets(dir + "/c", board, rig, 75);
    std::vector<std::string> comma;
    {
        ASSERT_COMMA_LOCALE(locale);
        comma = write_targets(dir + "/comma", board, rig, 75);
    }
    ASSERT_EQ(comma.size(), c.size());
    EXPECT_EQ(read(comma[0]), read(c[0]));  // chessboard.svg
    EXPECT_EQ(read(comma[2]), read(c[2]));  // marker.svg
    EXPECT_NE(read(c[0]).find("width=\"306.000mm\""), std::string::npos) << read(c[0]).substr(0, 200);
    EXPECT_NE(read(c[0]).find("chessboard:9x6:0.0255 (inner corners; square 25.50 mm)"), std::string::npos);
}
