#pragma once
// The sphere's centre in the marker frame M and its radius, from views of the tag and the
// sphere: one Ceres problem over the centre, the radius and every view's marker pose, with
// the tag corners and the sphere's silhouette edge points as observations.
#include "camera/camera_model.hpp"
#include "core/response.hpp"
#include "sphere/sphere.hpp"

#include <string>
#include <vector>

namespace pt {

// The marker pose T_cm from points of M seen at pixels, through the lens model (pixels
// unprojected exactly, then OpenCV's PnP on the normalised coordinates).
Pose pose_from_points(const CameraModel& camera, const std::vector<Vec3>& points_m, const std::vector<cv::Point2d>& pixels,
                      const std::string& where);

// The tag's four corners in M (marker_size_m the black square's edge), in libapriltag's
// detection order for the printed image: bottom-left, bottom-right, top-right, top-left
// as seen from the front (x right, y up).
std::vector<Vec3> tag_corners_m(double marker_size_m);

struct SphereView {
    std::string name;
    std::vector<Vec3> tag_points_m;       // points of M (the tag's corners) ...
    std::vector<cv::Point2d> tag_pixels;  // ... and where they are seen
    std::vector<cv::Point2d> edge_pixels; // points of the sphere's silhouette, sub-pixel
    std::vector<cv::Point2d> rejected_edge_pixels;  // found but contradicting a sphere (not fitted; for display)
    int rim_arcs_inside = 0;  // of the rim's 12 arcs, dropped as lying inside the outline the others agree on (measure_rim)
    double rim_rival_score = 0, rim_rival_mean_px = 0, rim_rival_max_px = 0;  // RimMeasurement::rival_*
};

// The sphere's rim in an 8-bit image (grey, RGB or RGBA, codes through `response`): the
// sphere stage's measure_rim around the exactly projected outline of the sphere
// (center_m, radius_m) at T_cm, the outline's size solved. `rim.band_px` is the prior's
// uncertainty in pixels. RimMeasurement::why says why a rim cannot be measured.
RimMeasurement measure_sphere_rim(const cv::Mat& image, const CameraModel& camera, const Pose& T_cm, const Vec3& center_m,
                                  double radius_m, const RimOptions& rim, const Response& response = Response());

struct SphereCalibrationOptions {
    double radius_m = 0;      // > 0: known (fixed) radius; 0: solved
    double radius_guess_m = 0; // > 0: the first guess uses it; 0: from the views' cone axes
    double loss_px = 1.0;     // Huber loss scale, pixels
    int min_views = 3;
    double min_spread_deg = 20;  // directions from the sphere to the cameras
    double min_radius_px = 15;
    std::vector<int> holdout;  // views left out of the fit and used to validate it
    // The rim's location may be biased by this much in every view alike (the edge's profile
    // skewed by what the mirror shows just inside the rim: 0.1-0.15 px measured on rendered
    // mirror-ball frames, SphereMirror.ErrorsOverSeedsStayWithinThreeSigma); the sigmas include it.
    double rim_bias_px = 0.15;
    // Where a view's rim shows no step (the ball mirrors the table right down to its rim), the
    // first edge found is what the mirror shows just inside it; the kept arcs then lie on one
    // side, so their common bias moves the centre as well as the radius. Seen from elevation e
    // above the tag's plane, a mirror ball shows the horizon behind it R (1 - cos(e / 2)) inside
    // the top of its rim (R its radius in px; reflection doubles the angle): the shallowest
    // stand-in, which no consensus tells from the rim. In a view whose rim search dropped arcs
    // as lying inside the outline (SphereView::rim_arcs_inside, the evidence of such stand-ins),
    // the bias grows by that depth x the fraction of its 12 arcs with no rim point kept, inward
    // in every view alike (calibrate_sphere). Off: the common rim_bias_px alone. Measured over
    // 25 seeds per support (README).
    bool coverage_bias = true;
    // A ball resting on the tag's plane (the solved centre less than resting_gap_m above one
    // radius over it, or rests_on_tag_plane) mirrors the table right down to its rim all round,
    // so no view's rim step can be taken for shown: with coverage_bias, every view gets the
    // stand-in term, not only those whose rim search dropped arcs. Measured over 25 seeds of a
    // ball resting on the table (README): the kept outline of the views of the seeds outside
    // 3 sigma lies 1-2 px inside the true rim all round, in agreement across views, with no
    // arc dropped (the mirrored table's far edge taken for the rim). 0: off.
    double resting_gap_m = 0.003;
    // The ball rests on the plane the tag lies on (a ball on the table beside a tag printed on
    // it): it touches the plane, so its centre is one radius above it (z = radius in M, whose
    // z leaves the tag's face). Off: the centre and radius are free. Measured on a ball resting
    // on the table (8 seeds, README, with RimOptions::outside_px then on): centre median
    // 0.78 -> 0.62 mm, the radius unchanged.
    bool rests_on_tag_plane = false;
    // A stretch of one view's rim (one of 12 arcs of its outline, >= 3 points) whose points lie
    // off the outline all views agree on by more than this (px, their mean) and by 3 of the
    // rim's robust sigmas is not the rim, and is dropped: inside, an occluder's edge (a ring, a
    // post) or the mirrored world's edge where the rim itself shows no step (a ball on the
    // table mirrors the table right down to its rim); outside, the background's (the ball's
    // shadow on the table it rests on).
    double off_arc_px = 0.5;
};

struct SphereFirstGuess {
    Vec3 center_m;
    double radius_m = 0;
    std::vector<Pose> poses;
};

// Poses from the tags; centre from the views' silhouette cones (each cone fitted linearly to
// the unprojected edge rays, the axes intersected in M); radius known or from the cones.
// With a known radius, one view suffices.
SphereFirstGuess guess_sphere(const CameraModel& camera, const std::vector<SphereView>& views, double radius_m);

struct SphereCalibrationResult {
    Vec3 center_m;
    double radius_m = 0;
    // 1-sigma per axis of M: the larger of the weighted model covariance and the view-clustered
    // (sandwich) one, each observation kind weighted by its own residual scale (calibrate_sphere).
    Vec3 center_sigma_mm;
    double radius_sigma_mm = 0;
    double edge_sigma_px = 0, tag_sigma_px = 0;  // the noise the sigmas assume
    int edge_outliers = 0;     // rim points dropped as contradicting the joint sphere
    std::vector<Pose> poses;   // T_cm of every view (held-out views: from their tag alone)
    double tag_rms_px = 0, edge_rms_px = 0;  // fitted views
    double heldout_edge_rms_px = -1;         // views left out (< 0: none)
    std::vector<double> view_edge_rms_px;
    std::vector<double> view_edge_mean_px;  // kept rim points' mean signed distance to the outline (< 0: inside)
    std::vector<double> view_tag_rms_px;  // per 2D corner; held-out views: against their own pose
    std::vector<uint8_t> view_heldout;    // 1 for a view left out of the fit
    std::vector<std::vector<cv::Point2d>> view_dropped_edge_px;  // rim points the joint fit dropped, per view
    std::vector<double> view_rim_coverage;  // fraction of the 12 arcs of the outline with rim points kept (held out: 0)
    std::vector<double> view_rim_bias_px;   // the rim bias the sigmas assume per view (coverage_bias)
    bool resting = false;  // the stand-in term applied to every view: the ball rests on the tag's plane (resting_gap_m)
    double spread_deg = 0;
    double time_s = 0;
    std::string summary;       // Ceres' brief report
    SphereFirstGuess first_guess;
};

// Throws pt::Error with what to capture next when the data cannot determine the sphere.
SphereCalibrationResult calibrate_sphere(const CameraModel& camera, const std::vector<SphereView>& views,
                              const SphereCalibrationOptions& options = {});

// report.json of the sphere (docs/formats.md); `rejected` lists "file: why".
void write_sphere_report(const SphereCalibrationResult& result, const std::vector<SphereView>& views, const std::string& path,
                         const std::vector<std::string>& rejected = {});

}  // namespace pt
