#pragma once
// Synthetic chessboard and AprilTag-grid views with known truth, for calibration tests and benchmarks: the
// board's poses, its exactly projected corners, and rendered 8-bit images.
#include "camera/camera_model.hpp"
#include "core/board.hpp"

#include <cstdint>
#include <vector>

namespace pt {

// T_cb for `count` views that tilt the board up to `max_tilt_deg` about both axes and spread
// it over the image at about `distance_m`; the whole board (with a one-square margin) stays
// inside the image. Deterministic for a seed.
std::vector<Pose> board_poses(const CameraModel& camera, const Chessboard& board, int count, uint64_t seed,
                              double max_tilt_deg = 45);

// The board's corners projected through the model, plus isotropic Gaussian noise (px).
std::vector<cv::Point2d> project_board(const CameraModel& camera, const Chessboard& board, const Pose& T_cb,
                                       double noise_px = 0, uint64_t seed = 0);

// The board as the camera films it: black and white squares with a one-square white margin
// on a mid-grey background, `supersampling`^2 exact rays per pixel, Gaussian noise of
// `noise_codes` 8-bit codes. CV_8U, one channel.
cv::Mat render_chessboard(const CameraModel& camera, const Chessboard& board, const Pose& T_cb, int supersampling = 4,
                          double noise_codes = 2.0, uint64_t seed = 0);

// An AprilTag grid (core/board.hpp) as the camera films it, the tags as libapriltag prints
// them (make_tag_pattern), a one-tag-edge white margin around the grid, on mid-grey; the tags
// listed in `hidden` painted over in grey (occlusion). Same sampling and noise as above.
cv::Mat render_apriltag_grid(const CameraModel& camera, const Chessboard& board, const Pose& T_cb,
                             const std::vector<int>& hidden = {}, int supersampling = 4, double noise_codes = 2.0,
                             uint64_t seed = 0);

}  // namespace pt
