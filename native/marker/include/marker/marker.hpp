#pragma once
// Marker tracking and pose: libapriltag finds the rig's tag, the pose comes from its four
// corners through the calibrated lens model (any mrcal model), both planar solutions are
// weighed, the kept one is refined in the distorted image and smoothed over time.
//
// Corner order (the one every ProbeTool API uses): corner i is marker_corners_m(size)[i],
//   0 = (-s/2, -s/2, 0)  bottom-left      1 = (+s/2, -s/2, 0)  bottom-right
//   2 = (+s/2, +s/2, 0)  top-right        3 = (-s/2, +s/2, 0)  top-left
// in the marker frame of docs/conventions.md (+x right, +y toward the top edge = first row of
// apriltag_to_image's image, +z out of the face; s = edge of the black square). That is
// counter-clockwise seen from +z, and it is exactly libapriltag's p[0..3] (tested against
// the studio's truth in marker_test.cpp), so no reordering happens.
//
// Pixel convention: mrcal's (integer coordinates at pixel centres). libapriltag puts pixel
// centres at +0.5; the tracker subtracts that half pixel, so corners, poses and the C ABI
// all speak mrcal's convention.
//
// Measured (pt_marker_bench, studio orbit at ~0.65 m, OPENCV5 lens, 65 deg h-FOV, one core,
// CPU-time medians on this shared 2-core machine), decimation 2:
//   size        full frame   tracked   libapriltag alone   pose error (raw)
//   640x480        9.5 ms    0.77 ms        11.1 ms        0.07 deg 0.44 mm
//   1280x720      30.7 ms    2.1 ms         39.6 ms        0.04 deg 0.09 mm
//   1920x1080     74.1 ms    5.7 ms         86.3 ms        0.01 deg 0.09 mm
// (track(): grey conversion, detection, corner pose 0.10 ms, edge refinement 0.18 ms).
// Re-measured on branch tag (c50c072) against its base (77a2eae) on the same machine, single
// runs, `pt_marker_bench --benchmark_filter='BM_EdgeRefine|BM_Track/.*/2/1'` (the studio's
// realistic default now): the edge refinement's three passes 0.30 ms (one pass 0.10 ms);
// tracked 640x480 0.75 ms, 0.068 deg 0.26 mm (one pass 0.57 ms, 0.067 deg 0.59 mm); 1280x720
// 1.94 ms, 0.048 deg 0.13 mm (1.81 ms, 0.044 deg 0.20 mm); 1920x1080 4.04 ms, 0.018 deg
// 0.17 mm (3.81 ms, 0.015 deg 0.24 mm).
// Corners alone (edge_refine = false) leave 2.5 / 0.8 / 0.7 mm of depth error from the sRGB
// corner bias. Decimation 1 / 4 at 1280x720, tracked: 8.5 / 0.66 ms, 0.05 deg 0.07 / 0.12 mm.
#include "camera/camera_model.hpp"
#include "core/math.hpp"
#include "core/response.hpp"
#include "core/rig.hpp"

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace pt {

using Corners = std::array<cv::Point2d, 4>;

// The tag's corners in the marker frame, in the order above.
std::array<Vec3, 4> marker_corners_m(double size_m);

struct MarkerOptions {
    // libapriltag's detector (apriltag_detector_t fields of the same meaning).
    float decimation = 2.0f;   // quad_decimate: quads found at 1/decimation resolution
    float sigma = 0.0f;        // quad_sigma: Gaussian blur (px) before segmentation
    int threads = 1;           // nthreads
    bool refine_edges = true;  // snap decimated quad edges to the full-resolution gradient
    double decode_sharpening = 0.25;
    int max_hamming = 1;       // bits corrected (libapriltag allows 0..2; 2 costs memory)

    // Tracking mode: search a crop around the last corners first, expanded on every side
    // by roi_margin x the corners' bounding-box size (at least roi_min_margin_px), and fall
    // back to the full frame when the crop finds nothing. Crops larger than
    // roi_max_fraction of the frame are not worth it: the full frame is searched instead.
    bool tracking = true;
    double roi_margin = 0.5;
    int roi_min_margin_px = 24;
    double roi_max_fraction = 0.6;

    // Pose refinement: Gauss-Newton on the 6 pose parameters minimising the corner
    // reprojection error through CameraModel::project (distortion included).
    int refine_iterations = 10;

    // Edge refinement: the pose is refined once more on the black square's four edges,
    // found in linear values (the response inverted, core/edge_search.hpp). libapriltag
    // works on 8-bit codes, where a gamma curve moves an antialiased edge toward the dark
    // side: with sRGB its corners sit 0.1-0.2 px inside the square, the tag looks smaller
    // and farther, 2-3 mm of depth at 0.65 m (640x480). The edges remove that bias (three
    // passes, each searching about the edges the last found: refine_pose_on_edges).
    bool edge_refine = true;
    Response response;           // the frame's response curve (sRGB by default)
    int edge_samples = 10;       // points per edge
    double edge_search_px = 2.5; // search window (capped at 0.45 of a tag cell)

    // Temporal smoothing: exponential smoothing of translation and of rotation in the
    // tangent space, x_s <- x_s + alpha (x - x_s). For a marker moving at constant velocity
    // the smoothed pose lags by (1 - alpha) / alpha frames (alpha 0.6: 0.67 frames;
    // alpha 1: no smoothing, no lag). A jump larger than reset_translation_m or
    // reset_rotation_deg between frames resets the filter to the new pose (no smear across a
    // cut or a re-detection).
    double smoothing_alpha = 0.6;
    double reset_translation_m = 0.03;
    double reset_rotation_deg = 8.0;  // also the most the previous pose may be from a planar
                                      // solution to pick it (solve_marker_pose)

    void validate() const;  // throws pt::Error naming the field
};

// The two planar pose solutions of four corners and the one kept.
struct PoseSolution {
    Pose pose;                        // kept, refined
    Pose alternative;                 // the other planar solution, refined (= pose if IPPE gave one)
    double rms_px = 0;                // corner reprojection error of `pose`, pixels
    double alternative_rms_px = 0;    // of `alternative` (refined); +inf if there is one solution only
    bool chosen_by_previous = false;  // a previous pose decided (else the lower error did)
};

// Pose of a tag of edge `size_m` from its corners (pixels, order above), any lens model:
// corners are unprojected through the model, OpenCV's IPPE gives both planar solutions on
// the normalized points, each is refined by Gauss-Newton through CameraModel::project, and
// the one of lower reprojection error is kept, unless `previous` (if given) is plausibly the
// same motion: the solution nearer its rotation is within `same_motion_deg` of it (the
// tracker passes MarkerOptions::reset_rotation_deg, the jump that also restarts its filter)
// and fits the corners no worse than 2 x the other's error + 0.5 px; then that one is kept.
// A previous pose from an unrelated view (a folder of frames, a cut) never decides. Throws
// pt::Error(NotFound) if no solution puts the tag in front of the camera.
PoseSolution solve_marker_pose(const CameraModel& camera, const Corners& corners_px, double size_m,
                               const Pose* previous = nullptr, int refine_iterations = 10, double same_motion_deg = 8.0);

// Refines a pose by Gauss-Newton so that the marker points project onto `pixels` through
// the camera model (distortion included). Returns the RMS reprojection error, pixels.
double refine_pose(const CameraModel& camera, const Vec3* points_m, const cv::Point2d* pixels, size_t n, Pose& pose,
                   int iterations = 10);
double reprojection_rms(const CameraModel& camera, const Vec3* points_m, const cv::Point2d* pixels, size_t n,
                        const Pose& pose);

// The exponential pose filter described in MarkerOptions.
class PoseFilter {
public:
    PoseFilter(double alpha, double reset_translation_m, double reset_rotation_deg);
    // Feeds a new measurement; returns the smoothed pose. `reset` tells if it restarted.
    Pose update(const Pose& measured, bool* reset = nullptr);
    void clear() { have_ = false; }
    bool empty() const { return !have_; }

private:
    double alpha_, reset_t_, reset_r_;
    bool have_ = false;
    Pose state_;
};

// Refines `pose` on the tag's black-square edges in `frame` (8-bit, 1/3/4 channels): edge
// points searched along the projected edges' normals within +-search_px in linear values,
// then Gauss-Newton with Huber weights on their distances to the projected edges through
// the lens model. Returns the number of edge points used, 0 if fewer than 3 edges had 3
// points or the result moved a corner by 2 px or 2.5% of the tag's mean edge (whichever is
// more) plus that corner's straight_edge_corner_bias_px, or further (then `pose` is left
// untouched).
int refine_pose_on_edges(const CameraModel& camera, const cv::Mat& frame, double size_m, const Response& response,
                         int samples_per_edge, double search_px, int iterations, Pose& pose, double* rms_px = nullptr);

// How far libapriltag's corners fall from the true ones through a lens that bends the tag's
// edges: it fits each edge as a straight line, so its corners are where the lines fitted to
// the curved projected edges meet. Per corner (order above), the distance in pixels from that
// meeting point to the corner's projection at `pose`; 0 through the pinhole, and for a tag
// partly behind the camera.
std::array<double, 4> straight_edge_corner_bias_px(const CameraModel& camera, const Pose& pose, double size_m);

// Rotation angle between two rotations (degrees) and translation distance (metres).
double rotation_error_deg(const Mat3& a, const Mat3& b);

struct MarkerObservation {
    bool found = false;
    bool tracked = false;     // found inside the tracking crop
    bool fell_back = false;   // the crop missed, the full frame was searched
    cv::Rect search_region;   // the region the tag was (last) searched in, pixels
    Corners corners_px{};     // libapriltag's, order above, mrcal pixel convention
    int hamming = 0;
    double decision_margin = 0;
    Pose pose;                // smoothed (use for rendering)
    Pose pose_raw;            // refined, unsmoothed (use for measurement)
    double reprojection_rms_px = 0; // corners (libapriltag's) vs the corner-fitted pose
    double alternative_rms_px = 0;  // the other planar solution's error (+inf: none)
    int edge_points = 0;            // edge points the pose was refined on (0: corners only)
    double edge_rms_px = 0;         // their RMS distance to the projected edges
    bool filter_reset = false;
    double detect_ms = 0, pose_ms = 0;
};

// Every tag of `family` in an 8-bit grey frame (calibration grids): id and corners in the
// order above, mrcal's pixel convention, with libapriltag set up from `options` as the
// tracker sets it up (decimation, sigma, threads, edge refinement, sharpening, hamming).
struct TagDetection {
    int id = 0;
    Corners corners_px{};
    int hamming = 0;
    double decision_margin = 0;
};
std::vector<TagDetection> detect_all_tags(const cv::Mat& grey, const std::string& family,
                                          const MarkerOptions& options = MarkerOptions());

// Finds and follows the rig's tag (family, id and size from the Rig) frame after frame.
// Not thread-safe: one tracker per video stream. Frames may change size only with reset().
class MarkerTracker {
public:
    MarkerTracker(const CameraModel& camera, const Rig& rig, const MarkerOptions& options = MarkerOptions());
    ~MarkerTracker();
    MarkerTracker(const MarkerTracker&) = delete;
    MarkerTracker& operator=(const MarkerTracker&) = delete;

    // One frame: 8-bit grey (CV_8UC1), RGB (CV_8UC3) or RGBA (CV_8UC4) of the camera's
    // size. found = false (not an exception) when the tag is not in the frame; the tracker
    // then forgets its crop and its filter state.
    MarkerObservation track(const cv::Mat& frame);
    // Only the detection, in `region` of a grey frame (whole frame if empty): corners in
    // the order above. Returns false if the rig's tag is not there.
    bool detect(const cv::Mat& grey, const cv::Rect& region, Corners& corners, int* hamming = nullptr,
                double* decision_margin = nullptr);
    // Forgets the last corners, pose and filter state.
    void reset();

    const MarkerOptions& options() const { return options_; }
    const CameraModel& camera() const { return camera_; }
    const Rig& rig() const { return rig_; }

private:
    struct Detector;
    friend std::vector<TagDetection> detect_all_tags(const cv::Mat&, const std::string&, const MarkerOptions&);
    CameraModel camera_;
    Rig rig_;
    MarkerOptions options_;
    std::unique_ptr<Detector> detector_;
    PoseFilter filter_;
    bool have_last_ = false;
    Corners last_corners_{};
    Pose last_pose_;
};

}  // namespace pt
