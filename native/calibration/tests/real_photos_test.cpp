// Real chessboard photos (OpenCV's own sample set, from Debian's opencv-doc): our corners, our
// mrcal solve, and OpenCV's calibrateCamera on exactly the same corners.
#include "calibration/intrinsics.hpp"
#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <filesystem>

using namespace pt;

namespace {

const Chessboard kBoard{9, 6, 0.025};  // the sample's 9x6 inner corners; the square's size only scales poses

IntrinsicsResult solve(const std::vector<BoardView>& views, bool reject_outliers) {
    IntrinsicsOptions o;
    o.lensmodel = "LENSMODEL_OPENCV5";  // OpenCV's default model: the same problem on both sides
    o.reject_outliers = reject_outliers;
    return calibrate_intrinsics(views, kBoard, 640, 480, o);
}

}  // namespace

// One test, so the photos are detected once (the slow part).
TEST(RealPhotos, RmsNoWorseThanOpenCvOnTheSameCorners) {
    const std::vector<std::string> paths = fixtures::opencv_chessboard_photos();
    for (const std::string& path : paths)
        ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing: install Debian's opencv-doc (scripts/install-deps.sh does)";
    const DetectedBoards found = detect_boards(paths, kBoard);
    const std::vector<BoardView>& views = found.views;
    ASSERT_EQ(found.width, 640);
    ASSERT_EQ(found.height, 480);
    // 13 photos; the sector-based detector refuses left05, where the board is cut by the frame.
    EXPECT_GE(views.size(), 12u);

    {
        const IntrinsicsResult r = solve(views, false);
        ASSERT_EQ(r.outliers, 0);
        // Both minimise the same sum of squares over the same corners: mrcal must reach OpenCV's
        // minimum or a lower one (0.1% for the two solvers' stopping rules).
        EXPECT_LE(r.rms_all_px, r.opencv.rms_px * 1.001) << "mrcal " << r.rms_all_px << " OpenCV " << r.opencv.rms_px;
        // And land on the same camera: focal lengths within 0.2%, the centre within 1 px.
        const auto& k = r.camera.intrinsics();
        const auto& c = r.opencv.intrinsics;
        EXPECT_NEAR(k[0], c[0], 0.002 * c[0]);
        EXPECT_NEAR(k[1], c[1], 0.002 * c[1]);
        EXPECT_NEAR(k[2], c[2], 1.0);
        EXPECT_NEAR(k[3], c[3], 1.0);
    }
    {
        const IntrinsicsResult r = solve(views, true);
        // mrcal drops a few percent of the corners as outliers; OpenCV is refitted on the kept ones.
        EXPECT_LT(r.outliers, r.points / 10);
        EXPECT_LE(r.rms_px, r.opencv_inliers.rms_px * 1.001) << "mrcal " << r.rms_px << " OpenCV " << r.opencv_inliers.rms_px;
        // Real corners on a real lens: well under a pixel, or the detector has gone wrong.
        EXPECT_LT(r.rms_px, 0.5);
    }
}
