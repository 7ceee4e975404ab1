#pragma once
// The sphere calibration from image files: the tag detected with libapriltag, its pose,
// the silhouette searched along the predicted outline, then calibrate_sphere.
#include "calibration/sphere.hpp"
#include "core/rig.hpp"

#include <functional>
#include <string>
#include <vector>

namespace pt {

// The tag's four corners (tag_corners_m order) in an 8-bit image, with libapriltag at full
// resolution. Minimal: the marker tracker (native/marker) is the place for anything more.
// Returns false when the rig's tag is not seen.
bool detect_tag_corners(const cv::Mat& image, const Rig& rig, std::vector<cv::Point2d>* corners);

// The tag's four corners (tag_corners_m order) where the marker tracker's pose, refined on the
// tag's edges in linear light (the frame's response: the tracker's default, sRGB) through the
// lens model, projects them: libapriltag's corners, found in 8-bit codes, sit 0.1-0.3 px inside
// the black square on an sRGB frame (more on a blurred one), and through a lens that bends
// straight lines its straight-line corners are off too. `frame` is 8-bit, the camera's size.
// Returns false (corners untouched) when the tracker does not find the tag or its edges do
// not refine.
bool edge_refined_tag_corners(const cv::Mat& frame, const CameraModel& camera, const Rig& rig, std::vector<cv::Point2d>& corners);

struct SphereFramesOptions {
    SphereCalibrationOptions solve;
    int edge_points = 90;
    // The nominal rig is a prior: the rim is searched as far as its centre and radius may be
    // off (a hand guess 2 cm off is ~30 px at 0.45 m), then around the first guess.
    double guess_tolerance_m = 0.025;
    double radius_tolerance_m = 0.004;
    double search_px = 4;         // around the first guess's outline
    // A view whose rim RMS against the sphere all views agree on exceeds
    // max(max_view_rms_px, 4 x the median view's) contradicts it and is refused.
    double max_view_rms_px = 1.0;
    // The first search (band: the guess's tolerance) only seeds the first guess, so a view is
    // refused there only past this rim RMS; around the first guess RimOptions::max_rms_px holds.
    double first_pass_max_rms_px = 2.0;
    // The rim at the grazing reflectance step (RimOptions::rim_reflectance from the nominal
    // rig: the outer edge only). Off by default. Measured on the studio's realistic default it
    // is better on still views of a ball mirroring the table (SphereMirror, post: centre 0.29
    // mm / radius 0.05 mm against 1.15 / 0.25 without), but it has a vertical bias: against
    // the truth outline (the ABI's orbit, 640x480, ball ~36-42 px) its top rim lies +0.1-0.2 px
    // outside on still PNG frames, +0.3-0.6 px with JPEG and motion blur (the faint step's
    // half-way point read on a blurred ramp into the darker mirrored world), its lower rim (the
    // table mirrored over the table, the post) 0.5-1.3 px inside; without it the rim is
    // 0.5-0.7 px inside all round (a radius bias, no centre shift). Each view's outline so
    // rises and the centre with it: +0.6 mm in Z over 21 views of that orbit (3.9 sigma; 0.37
    // mm without); on the ABI's 6 blurred frames 2.7 mm, inside its own 1-sigma of 1.5-1.8 mm
    // per axis (0.82 mm without, sigma 1.8-3.5 mm: that orbit does not determine 1 mm either
    // way). (The view it refused there was the first search's strict RMS, now
    // first_pass_max_rms_px.)
    bool outer_edge_model = false;
    // Each view's rim keeps the arcs that agree on one outline (RimOptions::arc_consensus):
    // where the ball rests on the table it mirrors the table down to its rim, and the arcs
    // without a rim step (its top, its shadowed bottom) show edges inside it.
    bool arc_consensus = true;
    // The rim search's contradictions (RimOptions::outside_px, outside_beyond_spread): an edge
    // outside a circle, beyond 1.5 x the view's edge spread over 6 px, counts against it. On by
    // default since the studio's blur is continuous (README, "The continuous motion blur": it
    // wins on the ball resting on the table and on the blurred JPEG seeds, ties elsewhere);
    // 0 turns it off. The seeds test measures them (PROBETOOL_SPHERE_OUTSIDE_PX=0: off).
    double rim_outside_px = 6;
    double rim_outside_beyond_spread = 1.5;  // RimOptions::outside_beyond_spread
};

struct SphereFramesResult {
    SphereCalibrationResult sphere;
    std::vector<SphereView> views;
    std::vector<std::string> files;     // of the views used, in order
    std::vector<std::string> rejected;  // "file: why"
};

// `nominal` gives the tag and a rough sphere (the rig as printed and placed; a hand guess is
// enough: the silhouette is searched around it). progress(fraction, stage) returns false to
// cancel.
SphereFramesResult calibrate_sphere_frames(const std::vector<std::string>& image_paths, const CameraModel& camera,
                                           const Rig& nominal, const SphereFramesOptions& options,
                                           const std::function<bool(double, const char*)>& progress = {});

// As calibrate_sphere_frames, holding out every `holdout_every`-th usable view (> 0) from the
// solve to score it (heldout_edge_rms_px); 0: none held out. Which views are usable is known
// only after detection, so it detects first, then solves again on the usable files with the
// hold-out set (progress: each pass half).
SphereFramesResult calibrate_sphere_frames_holding_out(const std::vector<std::string>& image_paths, const CameraModel& camera,
                                                       const Rig& nominal, SphereFramesOptions options, int holdout_every,
                                                       const std::function<bool(double, const char*)>& progress = {});

// Two spheres (rig.json second_sphere): both balls' centres and radii from the same views. Each
// ball is calibrated as one ball (calibrate_sphere_frames: its own refusals, sigmas and report)
// on the images where both balls were measured; a view one ball refuses is left out for the
// other too, and both are solved again, until they keep the same views. Data that cannot
// determine either ball throws, naming the ball.
struct TwoSphereFramesResult {
    SphereFramesResult first;   // the rig's sphere
    SphereFramesResult second;  // its second_sphere; the same files, in the same order
};
// `nominal` must have a second_sphere. `options` is the first ball's; the second ball takes the
// same except for its radius: second_radius_m > 0 known, 0 solved. holdout_every > 0 holds out
// the same every n-th view of both.
TwoSphereFramesResult calibrate_two_spheres_frames(const std::vector<std::string>& image_paths, const CameraModel& camera,
                                                   const Rig& nominal, const SphereFramesOptions& options,
                                                   double second_radius_m, int holdout_every,
                                                   const std::function<bool(double, const char*)>& progress = {});

// outline_<file>.png per view in `dir`: the photo with the solved sphere's exact outline (red),
// the rim points used (green), those rejected as contradicting a sphere (orange) and the tag
// corners (blue). Returns the files written.
std::vector<std::string> write_sphere_plots(const SphereFramesResult& result, const CameraModel& camera, const std::string& dir);

}  // namespace pt
