#pragma once
// Mirror-ball photographs without a tag (`probetool ball`): find the ball in each photo, fit
// its outline, unwrap it in the camera's environment frame W, merge the exposures per texel
// in direction space, and write env.exr, env.hdr, angular.exr, confidence.exr, lighting.json,
// ball.json, overlays and a preview (docs/formats.md#ball-outputs).
//
// Geometry. A mirror sphere seen from a camera centre maps view rays to reflected directions
// through the ray to the ball's centre and the ball's angular radius alone (the cone of rays
// tangent to it), so no distance or ball size is needed: the unwrap is the exact perspective
// one of native/unwrap, with a virtual rig (sphere of radius r at the origin of W) seen from
// a distance r / sin(angular radius). With a camera (a .cameramodel, a field of view, or the
// EXIF focal length) the outline is fitted as that cone (an ellipse off-axis) through the lens
// model; without one the outline is a circle and the mapping is the far-camera (orthographic)
// one, as the limit of the same unwrap seen by a virtual pinhole 10^4 radii away.
//
// Frame W (docs/conventions.md#environment-frame-w): +y along the ray to the ball's centre
// (away from the camera), +z the image's up made perpendicular to it, +x = y x z the image's
// right; then turned by `up` (the W direction that is up becomes +z) and `rotate_deg` (about +z).
#include "camera/camera_model.hpp"
#include "core/math.hpp"
#include "core/response.hpp"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace pt {

// ---------------------------------------------------------------- photos
// One photograph as read_photo decodes it (imageio/photo.hpp), as 8-bit RGB codes: JPEG, PNG
// and TIFF as stored (16-bit divided by 257, the same curve), camera RAW's linear data encoded
// through the sRGB curve (linear_source: for finding the ball and the merge's weights), and its
// EXIF. RAW keeps its linear 16-bit data too: the merge takes the radiance from it.
struct BallPhoto {
    std::string file;
    cv::Mat rgb8;              // CV_8UC3
    bool linear_source = false;  // RAW: the codes are the sRGB encoding of linear sensor data
    cv::Mat linear16;          // RAW only: CV_16UC3 linear, 65535 the white level
    double exposure_s = 0;     // 0: unknown
    double iso = 0, f_number = 0, focal_mm = 0, focal_35mm = 0, sensor_width_mm = 0;  // 0: unknown
};
// Throws pt::Error naming the file when it cannot be read.
BallPhoto load_photo(const std::string& path);

// ---------------------------------------------------------------- finding the ball
struct BallCircle {
    double cx = 0, cy = 0, r = 0;  // pixels, (0,0) the centre of the top-left pixel
};

struct BallFindOptions {
    int working_max_px = 800;   // the coarse search's pyramid level: longest side at most this
    int max_candidates = 12;    // circles tried from the coarse level
    double min_radius_frac = 0.008;  // of the image width: a ball 1.6% of the width across
    Response response;          // the photo's: edges are found in linear values
    std::optional<BallCircle> given;  // --ball: skip the search, refine around it
};

struct BallFit {
    bool found = false;
    std::string why;                 // when not found
    cv::Point2d centre_px;           // centre of the imaged outline (an ellipse off-axis)
    double radius_px = 0;            // equivalent radius: sqrt of the semi-axes' product
    double rim_rms_px = 0;           // inlier RMS distance of the rim edges to the outline
    int edges = 0, inliers = 0;
    // The cone of rays tangent to the ball, camera frame (with a camera; else the far-camera
    // virtual one): axis toward the ball's centre and half angle.
    Vec3 axis_c = Vec3(0, 0, 1);
    double angular_radius_rad = 0;
    std::vector<cv::Point2d> edges_px;
    std::vector<uint8_t> edge_inlier;
    std::vector<cv::Point2d> outline_px;  // the fitted outline, for overlays
};

// Finds the ball: coarse candidates on a downscaled level (OpenCV's HoughCircles plus the
// circle a crop's ball nearly fills), each scored by how much of a circle its rim edges make;
// the best refined up the pyramid, then measured at full resolution by the sphere stage's
// measure_rim (polarity-free edges, occluded arcs left out) through `camera` (the tangent
// cone) or, with none, a virtual far pinhole; with no camera the outline is then fitted as an
// ellipse (an off-axis ball through an unknown lens), centre_px its centre and radius_px
// sqrt(a b), on the outermost strong edges around it (find_rim_edges), Tukey-weighted.
BallFit find_ball(const cv::Mat& rgb8, const CameraModel* camera, const BallFindOptions& options = {});

// The baseline: OpenCV's HoughCircles on the full image, its strongest circle (r = 0: none).
BallCircle hough_circle(const cv::Mat& rgb8, double min_radius_frac = 0.008);

// ---------------------------------------------------------------- the whole job
struct BallOptions {
    std::vector<std::string> images;       // one set (a bracket), the ball seen from one side
    // Optional second set from another side: fills the blind spot. Without it, `images` whose
    // exposures start again are tried as two views (BallReport::views).
    std::vector<std::string> back_images;
    std::vector<double> exposures_s;       // per image of `images` then `back_images`; empty: EXIF
    std::vector<BallCircle> circles;       // none, one for all, or one per image
    std::string camera_path;               // .cameramodel (full frames of that size)
    double fov_deg = 0;                    // horizontal field of view of a pinhole; 0: not given
    std::string response;                  // response.json, "srgb", "linear", "gamma:G", "recover"; "": auto
    double rotate_deg = 0;                 // azimuth turn about +z of W
    Vec3 up = Vec3(0, 0, 1);               // the direction of W that is up
    int env_height = 256;
    double reflectance = 0.8;              // the ball's (chrome); the map is divided by it
    double min_cos_incidence = 0.1;
    int overlay_max_px = 1600;
    int threads = 0;
    std::function<bool(double, const char*)> progress;  // false: cancel
};

struct BallImageReport {
    std::string file;
    int set = 0;  // 0 front, 1 back
    int width = 0, height = 0;
    BallFit fit;
    double exposure_s = 0, gain = 1;
    std::string exposure_source;  // "exif", "--exposure-s", "assumed 1 s"
    std::string camera;           // "camera model", "fov", "exif focal", "far camera"
    bool used = false;
    std::string why;
};

struct BallReport {
    std::vector<BallImageReport> images;
    std::string mapping;          // "perspective" or "far-camera (orthographic)"
    std::string response_source;  // what linearised the codes
    double coverage = 0;          // fraction of the sphere of directions with confidence > 0
    int64_t clipped_texels = 0;   // clipped at every exposure: lower bounds
    double clipped_solid_angle_sr = 0;
    std::string blind_spot;       // "empty (zero confidence)" or "filled from the second set ..."
    // How the sets were formed: "" (as given), or whether one --images held two views (its
    // exposures repeat, and the groups' maps are turned apart).
    std::string views;
    Mat3 back_rotation = Mat3::eye();  // W of the second set to W of the first (when used)
    double back_alignment_residual = 0;  // robust (Geman-McClure, 0..1) log-luminance residual on the overlap
    Vec3 dominant_direction = Vec3(0, 0, 1);  // of the brightest light, W
    int light_count = 0;
};

// Writes the outputs into out_dir (created). Throws pt::Error naming the file or option at
// fault; an image where the ball is not found is reported (used = false) unless none is usable.
BallReport process_ball(const BallOptions& options, const std::string& out_dir);

// The W frame of a fitted cone: columns ex, ey, ez in camera coordinates, before the user's turn.
Mat3 ball_frame(const Vec3& axis_c);
// The user's turn: the rotation Q with x_w = Q x_raw (up to +z, then azimuth about +z).
Mat3 user_turn(const Vec3& up, double rotate_deg);

}  // namespace pt
