// The synthetic boards are the same on every compiler: board_poses and project_board take their
// random draws one per statement, in a stated order, not as a call's arguments (whose order is
// unspecified: GCC evaluates them right to left, Clang left to right, so the ASan build (Clang)
// once calibrated from other poses than the normal build (GCC) and missed the tests' limits).
#include "studio/board.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <random>

using namespace pt;

namespace {

const CameraModel kCamera("LENSMODEL_OPENCV5", {620, 615, 322, 236, -0.28, 0.12, 0.0008, -0.0005, -0.06}, 640, 480);
const Chessboard kBoard{10, 7, 0.03};

Mat3 rotation_about(const Vec3& axis_angle) {
    Mat3 R;
    cv::Rodrigues(axis_angle, R);
    return R;
}

}  // namespace

TEST(Board, PosesDrawSpinTiltYTiltXDistanceDownAcrossInThatOrder) {
    const uint64_t seed = 21;
    const double tilt_deg = 40;
    const std::vector<Pose> poses = board_poses(kCamera, kBoard, 3, seed, tilt_deg);
    // Replay the draws: six per attempt; every returned pose must be the rotation of one
    // attempt's first three draws, in order, and the attempts that fit come out in order.
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uni(-1, 1);
    size_t matched = 0;
    for (int attempt = 0; attempt < 20000 && matched < poses.size(); ++attempt) {
        const double spin = uni(rng), tilt_y = uni(rng), tilt_x = uni(rng);  // one declaration: sequenced
        for (int k = 0; k < 3; ++k) uni(rng);                                // distance, down, across
        const Mat3 R = rotation_about(Vec3(0, 0, deg2rad(15 * spin))) * rotation_about(Vec3(0, deg2rad(tilt_deg * tilt_y), 0)) *
                       rotation_about(Vec3(deg2rad(tilt_deg * tilt_x), 0, 0));
        if (cv::norm(R - poses[matched].R, cv::NORM_INF) < 1e-12) ++matched;  // the same arithmetic: rounding only
    }
    EXPECT_EQ(matched, poses.size()) << "board_poses no longer draws in the stated order";
}

TEST(Board, CornerNoiseDrawsYThenXForEachCorner) {
    const Pose T = board_poses(kCamera, kBoard, 1, 5, 30)[0];
    const double sigma = 0.3;
    const uint64_t seed = 77;
    const std::vector<cv::Point2d> exact = project_board(kCamera, kBoard, T), noisy = project_board(kCamera, kBoard, T, sigma, seed);
    ASSERT_EQ(noisy.size(), exact.size());
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n(0, sigma);
    for (size_t i = 0; i < exact.size(); ++i) {
        const double dy = n(rng);
        const double dx = n(rng);
        // Pixel coordinates of a few hundred, so the subtraction leaves ~1e-13 px of rounding.
        EXPECT_NEAR(noisy[i].x - exact[i].x, dx, 1e-9) << "corner " << i;
        EXPECT_NEAR(noisy[i].y - exact[i].y, dy, 1e-9) << "corner " << i;
    }
}
