#pragma once
// Where the mirror ball is in a frame: its centre in the camera from the tag's pose
// (S_c = R S_m + t), its exact silhouette through the lens model, and a per-frame
// refinement of the centre that fits that silhouette to the ball's edge in the image.
//
// The silhouette of a sphere seen from the camera centre is the cone of rays tangent to
// it; they touch the sphere on a circle. Sampling that circle in 3D and projecting the
// points through CameraModel::project gives the conic of the perspective image, then
// distorted by any mrcal lens model - exact, not the paper's camera-facing square.
//
// Why refine: the sphere sits ~0.1 m from the tag's centre, so a rotation error of the tag
// pose of 0.5 deg moves it by ~1 mm - several times what the same error moves the tag.
// The rim is measured by measure_rim (below: a global circle search in the prior's band, then
// the exact outline fitted to the outermost edges, polarity-free, contradicting points and
// occluded stretches rejected), the same search the sphere calibration uses, and the centre
// (radius known) moves across the line of sight only, or along it too with
// SphereOptions::fit_depth. Guards keep the predicted centre when the fit is not to be trusted;
// a fit that passes them is weighed against the tag's prediction by their covariances
// (SphereOptions::fuse_prior): one estimate, SphereResult saying which dominated.
//
// The silhouette fixes the centre's direction well and its distance poorly (radius_px /
// distance px per metre), hence fit_depth off by default. Accuracy from a tilted tag pose and
// from the tracker's pose: native/sphere/tests/sphere_test.cpp (tolerances stated there);
// speed: pt_marker_bench.
#include "camera/camera_model.hpp"
#include "core/edge_search.hpp"
#include "core/math.hpp"
#include "core/response.hpp"
#include "core/rig.hpp"

#include <string>
#include <vector>

namespace pt {

struct SphereOutline {
    Vec3 center_c = Vec3(0, 0, 0);
    bool valid = false;              // camera outside the sphere and the whole silhouette in front
    cv::Point2d center_px;           // projection of the centre (not the silhouette's middle)
    cv::Point2d outline_center_px;   // centroid of the silhouette's area
    double radius_px = 0;            // equivalent radius: sqrt(silhouette area / pi)
    cv::Rect2d bounds_px;            // bounding box of the silhouette
    bool inside_frame = false;       // silhouette fully inside the image
    std::vector<cv::Point2d> outline_px;  // `samples` points, evenly spaced on the tangent circle
};

// Silhouette of a sphere of `radius_m` centred at `center_c` (camera frame).
SphereOutline sphere_outline(const CameraModel& camera, const Vec3& center_c, double radius_m, int samples = 96);

struct RimEdge {
    int index;          // the outline sample it was searched from
    cv::Point2d point;  // sub-pixel edge, pixels
};

// The outermost strong colour edge (linear values, EdgePick::Outermost) along the outward
// normal of each point of a closed `outline`, within +-range px; edges far weaker than the
// typical one are dropped as noise. A narrow search around an outline already close to the
// rim (the ball stage's refinement); measure_rim below finds the rim from a rough guess.
std::vector<RimEdge> find_rim_edges(const LinearImage& image, const std::vector<cv::Point2d>& outline, double range);

// The ball's rim, measured in one frame around a predicted outline, against any background.
//
// A sphere's silhouette is the outermost boundary of its image: inside it the mirror shows
// the world compressed toward the rim (the table, the mirrored horizon: often stronger edges
// than the rim), outside it the world itself. Where the ball mirrors what is right behind it
// (the table behind its lower rim) the rim is a faint step of either polarity, so edges are
// taken by their relative contrast (polarity-free, the same on a bright or a dark
// background), not by being the strongest. The search:
//  1. edges along rays from the predicted centre, within +-band_px of the predicted outline
//     (the prior's uncertainty: a guess 2 cm off is ~30 px at 0.45 m);
//  2. a global search over circles (centre within the band, radius within +-radius_band_px of
//     the predicted one, shape normalised by the predicted outline so ellipses count): the one
//     most directions support (an edge on it), less those that contradict it when outside_px
//     is set (an edge just outside it: the silhouette is the outermost boundary), or the
//     outermost circle around it that nearly as many do;
//  3. refinement: the exact outline of the sphere (through the lens model) fitted to the
//     outermost edge within a shrinking band (3, 2, fine_px) of the last fit, the points that
//     contradict a sphere rejected (Huber then Tukey weights, scale from the MAD).
// A rim that cannot be measured is refused (`why`): too few directions with an edge (the rim
// hidden, or against a background of its own brightness), no circle of the expected size,
// too few points on the fitted outline, or points scattered about it.
struct RimOptions {
    int samples = 96;              // outline points, one search each
    double band_px = 8;            // the prior: the rim within +-band_px of the predicted outline
    double radius_band_px = -1;    // its radius within +-this of the predicted one (< 0: 2 + band_px / 4)
    double min_contrast = 0.025;   // weakest step taken for an edge (EdgeCandidate::contrast)
    // The global search's contradiction window: an edge 2 .. outside_px px outside a circle
    // counts against it (< 2: off, the default; SphereFramesOptions::rim_outside_px). Measured on a ball resting on
    // the table, the first search of the calibration (guess 2 cm off, 4 seeds, 32 views): off,
    // the mirrored horizon inside the ball or the shadow below it won in 14 views (the centre
    // 3-54 px off); at 6 px 2 views were 3-4 px off. Off here; the calibration turns it on
    // with outside_beyond_spread (SphereFramesOptions: 6 px beyond 1.5 x the spread, README,
    // "The continuous motion blur").
    double outside_px = 0;
    // With outside_px: the window starts at max(2, this x the view's edge spread) instead of 2
    // px, the same length (RimMeasurement::edge_spread_px: the median width at half height of
    // the gradient peaks the first search found), so a blurred rim's outer spread would not
    // contradict it. 0: off. Measured at 1.5 with outside_px 6 (README): the table 0.72 mm
    // (median, against 0.82 at 2 px); on the studio's continuous blur the blurred JPEG seeds
    // 1.55 / 2.0 mm (median / p95, against 1.95 / 5.5 off) and the ABI orbit 1.98 mm (1.97 off).
    double outside_beyond_spread = 0;
    double fine_px = 1.5;          // the last search, around the fitted outline
    bool fit_depth = true;         // the outline's size is solved; false: the predicted distance is kept
    double min_inlier_fraction = 0.35;
    double max_rms_px = 1.0;
    int iterations = 8;            // Gauss-Newton iterations per fit
    // Each refinement keeps only the arcs (12 of the outline) that agree on one outline: the
    // best of those through any three arcs spread around the ball, scored by its points within
    // tol = max(0.75 px, 2 x the fit's robust scale: a blurred view's edges spread more), less
    // twice those more than 2 tol outside it (the silhouette is the outermost boundary). An arc
    // whose mean lies more than tol inside it (no rim step there: its first edge is something
    // the ball mirrors or holds) is dropped, its points not inliers; an arc outside it is kept
    // (nothing but the rim lies outside the silhouette). Off: one stretch of 1-5 arcs may be
    // left out (an occluder).
    bool arc_consensus = false;
    // The ball's reflectance at normal incidence (R0, Rig::sphere_reflectance): each rim edge
    // is then moved to the silhouette's own step, background -> this x background, where the
    // profile makes half of it coming in from outside (the outer edge, not a merge with the
    // mirrored world's edges just inside). < 0: off, the gradient maximum is the rim.
    Vec3 rim_reflectance = Vec3(-1, -1, -1);
    // The ball's Fresnel weight w (Rig::sphere_fresnel): a real metal's reflectance rises to 1
    // at grazing incidence, so just inside the silhouette the ball shows the background at
    // nearly its own brightness and the rim's edge (gradient maximum or outer step) reads
    // inside the silhouette, by fresnel_rim_shift: each edge is moved out by that much.
    // 0 (a constant reflectance, the studio's default): no shift.
    double rim_fresnel = 0;

    void validate() const;
};

// The rim model of a rig's ball in `options`: rim_fresnel from the rig, and with
// outer_edge_model rim_reflectance (R0) too. The live refinement and the calibration both set it here.
void set_rim_model(RimOptions& options, const Rig& rig, bool outer_edge_model);

// How far inside the silhouette (px) the rim's edges read on a ball of image radius radius_px
// whose reflectance rises as R(i) = R0 + (1 - R0) w (1 - cos i)^5: the point u px inside the
// silhouette has cos i = sqrt(1 - (1 - u / radius_px)^2), so the profile, as a share of the step
// background -> R0 x background, is t(u) = 1 - w (1 - cos i)^5 (the same for any R0 and colour),
// 0 outside. Blurred by the pixel (a 1 px box) and the bilinear sampling (a 2 px tent), it
// crosses one half `half` px inside (RimOptions::rim_reflectance's outer step), and its 2 px
// gradient, sampled at integer steps and refined by a parabola as find_edge_candidates does,
// peaks `peak` px inside (the mean over the sampling phase). Both 0 for w = 0 (a step: symmetric).
struct FresnelRimShift {
    double half = 0;
    double peak = 0;
};
FresnelRimShift fresnel_rim_shift(double radius_px, double fresnel);

enum class SphereFit {
    NotRequested = 0,      // refine = false
    Refined = 1,
    OutOfView = 2,         // silhouette behind the camera or off the image: nothing to fit
    TooFewEdges = 3,
    CorrectionTooLarge = 4,
    PoorFit = 5,
};
const char* sphere_fit_name(SphereFit fit);

struct RimMeasurement {
    bool ok = false;
    SphereFit fit = SphereFit::NotRequested;  // Refined when ok, else why not
    std::string why;                 // when not ok: what the frame lacks, in words
    Vec3 center_c = Vec3(0, 0, 0);   // the sphere (the given radius) whose outline fits the rim
    std::vector<RimEdge> edges;      // the last search's edge points
    std::vector<uint8_t> inlier;     // 1: kept by the robust fit
    int inliers = 0;
    double rms_px = 0;               // inlier RMS distance edge - outline (px, f x angle)
    double support = 0;              // fraction of the directions on the global search's circle, less those contradicting it
    double edge_fraction = 0;        // fraction of the directions with any edge in the first search's band (reported)
    double edge_spread_px = 0;       // the view's edge spread (RimOptions::outside_beyond_spread), when measured
    int arcs_dropped = 0;            // of the 12 arcs, dropped by RimOptions::arc_consensus in the last search
    // The consensus's rival (RimOptions::arc_consensus, the last search): the best-scoring
    // outline through three arcs that differs from the one kept by more than 1.5 px somewhere
    // on the rim, its score as a fraction of the kept one's (0: none), and how far it lies
    // outside the kept outline, mean and largest over the rim points (px; < 0: inside).
    double rival_score = 0;
    double rival_mean_px = 0;
    double rival_max_px = 0;
    // The fit's own uncertainty, for weighing it against a prior (locate_sphere):
    // axis_covariance: of the fitted centre's direction (unit vector, camera frame, rad^2) from
    // the inliers' scatter, rms^2 (J^T J)^-1; it shrinks with the point count, a systematic
    // error of the rim does not, hence mean_residual_px: the inliers' mean signed distance
    // edge - outline (< 0: the edges inside the outline, a radius short for the pose's
    // distance; with fit_depth the size absorbs it and it is ~0).
    Mat3 axis_covariance = Mat3::zeros();
    double mean_residual_px = 0;
    // How far the outer-edge model (rim_reflectance) moved the centre from where the gradient
    // maxima put it (px, the first harmonic of the per-point shifts): ~0 on a clean single
    // step, large where the rim's profile has two steps: the size of the systematic doubt.
    double edge_model_shift_px = 0;
};

RimMeasurement measure_rim(const CameraModel& camera, const LinearImage& image, const Vec3& predicted_center_c, double radius_m,
                           const RimOptions& options);

struct SphereOptions {
    bool refine = true;
    int samples = 96;              // outline points (and edge searches)
    double search_px = 8;          // first pass: edge searched within +-search_px of the outline
    double second_search_px = 3;   // second pass, around the first fit
    int iterations = 8;            // Gauss-Newton iterations per pass
    // The silhouette fixes the centre's direction well (f / distance pixels per metre of
    // lateral motion) but its distance poorly (radius_px / distance px per metre: 0.1 px of
    // rim bias is 1.5 mm at 0.5 m for a 3 cm ball), worse than the tag pose's distance.
    // So by default the refinement moves the centre across the line of sight only and keeps
    // the pose's distance; fit_depth = true solves all 3 coordinates from the silhouette.
    bool fit_depth = false;
    Response response;             // the frame's response: the edge is found in linear values
    // Guards: keep the predicted centre (refined = false) when fewer than
    // max(min_edge_points, min_edge_fraction x samples) inlier edges remain, when the
    // correction exceeds max_correction_radii x the radius, or when the inlier RMS distance
    // of the edges to the fitted outline exceeds max_rms_px.
    int min_edge_points = 16;
    double min_edge_fraction = 0.35;
    double max_correction_radii = 0.5;
    double max_rms_px = 1.5;   // a faint rim (the ball mirroring the table) scatters ~1 px at 640x480
    // One estimate from two: the tag's prediction and the rim, each weighed by its uncertainty
    // across the line of sight (information form; fuse_prior = false: the rim alone).
    // The prediction's: the tag pose's covariance from its corners (tag_corner_sigma_px each,
    // through the lens model: the tracker's edge-refined pose expressed as corner noise; 0.2 px
    // is on the safe side of what the tests measure, tracked predictions 0.02-0.2 px off where
    // it claims ~0.3 px) carried to the sphere 0.1 m away, plus the rig's sphere offset
    // (offset_sigma_m per axis). The rim's: its scatter (RimMeasurement::axis_covariance) plus a
    // systematic part that more points do not remove: sqrt(rim_bias_floor_px^2 +
    // edge_model_shift_px^2) per axis (where the ball mirrors the table the rim's faint step
    // has the mirrored table's edge just inside it: the two edge models then disagree, and
    // by how much is the doubt). Where the two disagree by more than prior_gate sigma
    // (combined) the prediction is taken for wrong (a bad pose) and the rim is used alone.
    bool outer_edge_model = true;  // RimOptions::rim_reflectance from the rig (set_rim_model; false: off)
    bool fuse_prior = true;
    double tag_corner_sigma_px = 0.2;
    double offset_sigma_m = 0.0001;
    double rim_bias_floor_px = 0.15;
    double prior_gate = 3.0;
    // When is the rim evidence against the prediction (SphereResult::rim_conclusive)? It must
    // be readable (at least conclusive_readable of the predicted outline's directions have the
    // pixels just inside and just outside it in range, codes conclusive_low_code ..
    // conclusive_high_code: a ball near black or clipped has no rim step to measure), and,
    // where it was fitted, at least conclusive_inliers x samples points within
    // conclusive_rms_px. A rim that disagrees past prior_gate but is not conclusive is not
    // taken alone: the prediction is kept (refined = false) and nothing is called misplaced.
    // Measured at 640x480 to 1280x720: a rim against the world fits 0.8-0.98 of the points at
    // 0.15-0.3 px; a ball painted black 0.49 at 1.2 px; a bracket's dim member 0.4 at 1 px.
    double conclusive_readable = 0.6;
    int conclusive_low_code = 24;
    int conclusive_high_code = 250;
    double conclusive_inliers = 0.7;
    double conclusive_rms_px = 0.6;

    void validate() const;
};

// The covariance (camera frame, m^2) of the sphere centre R S_m + t predicted from a tag pose
// whose four corners carry corner_sigma_px of noise each (the pose's covariance, first order,
// through `camera`) and from a rig offset S_m known to offset_sigma_m per axis.
Mat3 predicted_center_covariance(const CameraModel& camera, const Pose& T_cm, const Rig& rig, double corner_sigma_px,
                                 double offset_sigma_m);


struct SphereResult {
    Vec3 center_c = Vec3(0, 0, 0);            // the answer: refined if `refined`, else predicted
    Vec3 predicted_center_c = Vec3(0, 0, 0);  // R S_m + t
    SphereOutline outline;                    // silhouette of center_c
    bool refined = false;
    SphereFit fit = SphereFit::NotRequested;  // why (not) refined
    std::string why;                          // in words, when the rim was not measured
    int edge_points = 0;                      // edges found in the last pass
    int inliers = 0;                          // edges kept by the robust fit
    double fit_rms_px = 0;                    // inlier RMS distance edge - outline, pixels
    double correction_m = 0;                  // |refined - predicted| (also when rejected)
    std::vector<cv::Point2d> edges_px;        // edge points of the last pass (for display)
    std::vector<uint8_t> edge_inlier;         // 1 if the robust fit kept edges_px[i]
    Vec3 rim_center_c = Vec3(0, 0, 0);        // the rim's own sphere (when measured)
    // The fusion (SphereOptions::fuse_prior), 1-sigma across the line of sight, px (the RMS of
    // the two axes): the prediction's, the rim's (scatter and systematic part); the share of
    // the prediction in the answer (0: the rim alone, 1: the prediction kept; > 0.5: the
    // prediction dominated); their disagreement in combined sigma (> prior_gate: the prior
    // was dropped, prior_weight 0).
    double predicted_sigma_px = 0;
    double rim_sigma_px = 0;
    double rim_mean_residual_px = 0;     // RimMeasurement::mean_residual_px
    double rim_edge_model_shift_px = 0;  // RimMeasurement::edge_model_shift_px
    double prior_weight = 0;
    double disagreement_sigma = 0;
    bool prior_dominated() const { return prior_weight > 0.5; }
    // The rim's own sufficiency (SphereOptions::conclusive_*): the fraction of the predicted
    // outline's directions readable (in range either side), the inliers' share of the samples,
    // and whether the rim is evidence enough to overrule the prediction. misplaced: a
    // conclusive rim contradicts the predicted place (CorrectionTooLarge, or a readable rim
    // where no circle of the ball's size fits: PoorFit); what the probe refuses.
    double rim_readable_fraction = 0;
    double rim_inlier_fraction = 0;
    bool rim_conclusive = false;
    bool misplaced = false;
};

// The sphere of `rig` seen at pose T_cm in `frame` (8-bit grey, RGB or RGBA, the camera's
// size). Never throws for a sphere that is absent or unfit: `fit` says so.
SphereResult locate_sphere(const CameraModel& camera, const Pose& T_cm, const Rig& rig, const cv::Mat& frame,
                           const SphereOptions& options = SphereOptions());

}  // namespace pt
