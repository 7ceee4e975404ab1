#pragma once
// Camera intrinsics from board views: chessboard corners with OpenCV's sector-based detector
// or AprilTag-grid corners with libapriltag, the solve with mrcal's C API (mrcal_optimize),
// OpenCV's calibrateCamera as the baseline on the same corners, and lens-model selection by
// cross-validation.
#include "camera/camera_model.hpp"
#include "core/board.hpp"

#include <functional>
#include <string>
#include <vector>

namespace pt {

// One image's board points, in the board's order (core/board.hpp), pixels; NaN where a
// point was not seen (AprilTag grids: the tags not detected).
struct BoardView {
    std::string name;  // the image file, for messages and the report
    std::vector<cv::Point2d> corners;
};

// Sub-pixel corners of the whole board in one 8-bit image (grey or colour), with
// cv::findChessboardCornersSB. Throws pt::Error(NotFound) naming `name` when the board is
// not found whole.
BoardView detect_chessboard(const cv::Mat& image, const Chessboard& board, const std::string& name);

// The corners of an AprilTag grid's tags in one 8-bit image (grey or colour), libapriltag
// at full resolution (marker/detect_all_tags); points of tags not found are NaN. Throws
// pt::Error(NotFound) naming `name` when fewer than half of the tags are found.
BoardView detect_apriltag_grid(const cv::Mat& image, const Chessboard& board, const std::string& name);

// detect_chessboard or detect_apriltag_grid, by the board's kind.
BoardView detect_board(const cv::Mat& image, const Chessboard& board, const std::string& name);

struct IntrinsicsOptions {
    // An mrcal lens model name (LENSMODEL_PINHOLE, _OPENCV4, _OPENCV5, _OPENCV8,
    // _SPLINED_STEREOGRAPHIC_order=3_Nx=..._Ny=..._fov_x_deg=...) or "auto".
    std::string lensmodel = "LENSMODEL_OPENCV5";
    bool reject_outliers = true;   // mrcal's outlier rejection
    int folds = 4;                 // cross-validation folds for "auto"
    double auto_tolerance = 0.05;  // "auto" keeps the simplest model within 5% of the best held-out RMS
    bool opencv_baseline = true;
    // Where along each pixel's ray the projection uncertainty is evaluated, metres; <= 0:
    // infinitely far (mrcal's atinfinity, the default of mrcal-show-projection-uncertainty).
    double uncertainty_distance_m = 0;
    // Throws InvalidArgument naming `where`.field (folds 2..20, auto_tolerance in [0, 1)).
    void validate(const std::string& where) const;
};

struct ViewResidual {
    std::string name;
    double rms_px = 0;  // inliers of this view
    int outliers = 0;
    Pose T_cb;          // the board's solved pose
    std::vector<cv::Point2d> corners, residuals;  // observed corners, projection minus observation (px)
    std::vector<uint8_t> outlier;                 // 1 where mrcal rejected the corner
};

struct ModelCandidate {
    std::string lensmodel;
    double fit_rms_px = 0;      // on all views
    double heldout_rms_px = 0;  // on views left out, poses re-solved with the intrinsics fixed
    double center_sigma_px = 0; // projection uncertainty at the image centre
};

struct ProjectionUncertainty {
    cv::Point2d pixel;
    double sigma_px = 0;  // 1-sigma along the worst image direction
};

// The projection uncertainty over the whole image, at the centres of kCols x kRows cells.
struct UncertaintyGrid {
    static constexpr int kCols = 16, kRows = 12;
    int cols = 0, rows = 0;
    std::vector<double> x, y;      // cell centres, pixels (cols and rows of them)
    std::vector<double> sigma_px;  // rows * cols, row-major: sigma_px[r * cols + c] at (x[c], y[r])
};

struct OpenCvBaseline {
    std::string flags;  // the model OpenCV fitted, in mrcal's name
    double rms_px = 0;  // as cv::calibrateCamera returns it, over every detected corner
    std::vector<double> intrinsics;  // fx fy cx cy k1 k2 p1 p2 [k3 [k4 k5 k6]]
    double time_s = 0;
};

struct IntrinsicsResult {
    CameraModel camera = CameraModel("LENSMODEL_PINHOLE", {1, 1, 0, 0}, 1, 1);
    double rms_px = 0;          // sqrt(mean squared 2D error per inlier point), OpenCV's definition
    double rms_all_px = 0;      // the same over all points, outliers included
    int points = 0, outliers = 0;
    double sigma_px = 0;        // noise estimate per coordinate, from the residuals
    std::vector<ViewResidual> views;
    std::vector<ModelCandidate> candidates;  // filled by "auto"
    std::string selection;      // why this model (one sentence)
    std::vector<ProjectionUncertainty> uncertainty;  // centre, then the four corners inset 5%
    UncertaintyGrid uncertainty_grid;
    std::string uncertainty_method;
    double uncertainty_time_s = 0;  // Var(b) and every point above
    double time_s = 0;          // the whole mrcal calibration of the chosen model (seed included)
    OpenCvBaseline opencv;          // on every corner: compare with rms_all_px
    // calibrateCamera again on only the corners mrcal kept as inliers: the like-for-like
    // comparison with rms_px (OpenCV rejects nothing by itself).
    OpenCvBaseline opencv_inliers;
    std::vector<std::string> rejected;  // "file: why", from calibrate_camera_files
};

// Calibrates one camera from >= 3 views of the board. Throws pt::Error naming the problem.
// progress(fraction, stage), when given, is called before each solve (with "auto": every fold
// and the full fit of every candidate) and returns false to cancel (Status::Cancelled).
IntrinsicsResult calibrate_intrinsics(const std::vector<BoardView>& views, const Chessboard& board, int width,
                                      int height, const IntrinsicsOptions& options = {},
                                      const std::function<bool(double, const char*)>& progress = {});

// The board in each image file, detected in parallel batches: the views found at the image
// size most boards were found at, and "file: why" for every other file (no board, another
// size, not 8-bit). progress(fraction, stage) between batches returns false to cancel.
struct DetectedBoards {
    std::vector<BoardView> views;
    std::vector<std::string> rejected;
    int width = 0, height = 0;
};
DetectedBoards detect_boards(const std::vector<std::string>& paths, const Chessboard& board,
                             const std::function<bool(double, const char*)>& progress = {});

// From image files: detect_boards, at least 3 views, then calibrate_intrinsics.
// progress(fraction, stage) returns false to cancel.
IntrinsicsResult calibrate_camera_files(const std::vector<std::string>& paths, const Chessboard& board,
                                        const IntrinsicsOptions& options = {},
                                        const std::function<bool(double, const char*)>& progress = {});

// report.json (docs/formats.md), with every seen corner's residual: the managed host draws
// the report's plots from it.
void write_intrinsics_report(const IntrinsicsResult& result, const Chessboard& board, const std::string& path);

}  // namespace pt
