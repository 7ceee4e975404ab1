#pragma once
// The synthetic studio: what a camera sees of a mirrored sphere beside an AprilTag on a
// table under a real HDRI, with every quantity known, so each stage can be scored.
//
// By default it films a plausible world (each effect an option, docs/formats.md): the mirror
// shows the table, the tag and its own shadow; a post holds the ball; the camera and the
// person behind it are mirrored near the ball's centre; the lens vignettes and shows lateral
// chromatic aberration; white balance drifts from frame to frame; frames of a sequence are
// motion-blurred along the orbit (and written as JPEG, SequenceOptions); the rig's default ball
// is real chrome (Rig::sphere_fresnel 1: its reflectance rises toward the rim). StudioOptions::
// ideal() turns every effect off; the rig is the scene's, not an effect, and stays as given: with
// a rig at fresnel 0 (a constant mirror) it films the idealised studio of before, bit for bit.
//
// Simplifications, stated: the environment is infinitely distant. The truth environment is
// what the sphere's centre sees: the HDRI, the table (with the tag and the sphere's shadow)
// below the horizon and the support at the nadir; not the camera body, which moves with the
// camera. The table is Lambertian, sees the upper hemisphere (not the sphere's reflection,
// nor the support), and the sphere's shadow on it is the cap that the sphere covers, at the
// cap's mean radiance. The support and the camera body are Lambertian, lit by the HDRI's
// irradiance (SH9) without occlusion; nothing casts a shadow but the sphere.
#include "camera/camera_model.hpp"
#include "core/envmap.hpp"
#include "core/response.hpp"
#include "core/rig.hpp"
#include "lighting/sh.hpp"
#include "marker/tag_pattern.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pt {

// What holds the ball: nothing (it floats, or rests on the table when sphere.center_m z equals
// its radius), a thin post, or a ring (a short wide tube the ball sits in). Either is a dark
// vertical cylinder from the table up to where it meets the ball, under the sphere's centre.
enum class Support { None = 0, Post = 1, Ring = 2 };
const char* support_name(Support support);  // "none", "post", "ring"

// A near-field light (a desk lamp's bulb): an emitting sphere of uniform radiance at a known
// place in M. Rays that meet it see its radiance; it lights the table (1/d^2, shadowed by the
// balls), not the support nor the camera body (those see the HDRI's SH9 only).
struct PointLight {
    Vec3 position_m;
    double radius_m = 0.02;
    Vec3 radiance = Vec3(1, 1, 1);  // linear, the unit of docs/conventions.md
};

struct StudioOptions {
    std::string hdri_path;
    double env_rotation_deg = 0;
    double env_scale = 1;
    Rig rig;
    Vec3 table_albedo = Vec3(0.45, 0.45, 0.45);
    double table_half_extent_m = 0.6;
    double gain = 1;
    Response response;
    double noise_sigma = 0.002;
    double shot_noise = 0.0005;
    int supersampling = 2;
    int threads = 0;

    // The realistic world; ideal() turns all of these off.
    // Rays the sphere reflects onto the table (within its extent) see the table, tag and the
    // sphere's shadow, times the reflectance; off: the HDRI, as if the table were not there.
    bool mirror_reflects_table = true;
    Support support = Support::Post;
    double support_radius_m = 0;  // 0: the kind's default, post 4 mm, ring 0.8 x sphere radius
    Vec3 support_albedo = Vec3(0.05, 0.05, 0.05);
    // The camera (a flat 15 x 8 cm body) and the person holding it (head and torso ellipsoids
    // behind it), albedo 0.04-0.06, which reflected rays can meet; never in the truth.
    bool camera_body = true;
    // Vignetting: each pixel's radiance x (1 - s (1 - cos^4 a)), a its ray's angle from the
    // optical axis, s this strength in [0, 1] (1: the full cos^4 law).
    double vignetting = 0.4;
    // Lateral chromatic aberration: the red image magnified by (1 + k), the blue by (1 - k),
    // about the principal point; k this value, |k| <= 0.02.
    double chromatic_aberration = 0.0008;
    // Optical blur (the lens's PSF, demosaicing): the radiance image convolved with a Gaussian
    // of this sigma in pixels, in linear light before exposure and encoding, as a real lens
    // blurs; in [0, 5]; 0: none (the default for now).
    double lens_blur_px = 0;
    // Auto white balance drift: frame i's red and blue gains are 1 + a sin(2 pi i / P + phase),
    // a this amplitude in [0, 0.5], P white_balance_period_frames, the phases from the
    // sequence's seed (white_balance_gains). Applied by render_frame; render() is neutral.
    double white_balance_drift = 0.03;
    double white_balance_period_frames = 150;
    // Motion blur, continuous (distribution ray tracing): a frame averages the camera's
    // motion over its exposure, at most a quarter of the frame interval. exposure_poses
    // samples the motion at evenly spaced times, as many as keep neighbouring poses' images
    // within 0.25 px; each of a pixel's n x n rays then looks from the pose at its own time,
    // stratified over the exposure with a per-pixel offset (R2, render_radiance), so an
    // edge moving w px reads as a linear ramp w px wide, not as n x n sharp copies. No extra
    // rays: the cost is a still frame's; the price is noise on a moving edge's ramp (0.11 of
    // the edge's contrast RMS per pixel at supersampling 2, measured; none on a flat region,
    // StudioWorld.MotionBlurIsALinearRampNotCopies). Supersampling 1
    // films no blur (one ray cannot average a motion). Off: the pose at the frame's time only.
    bool motion_blur = true;

    // Scene content, not an effect (ideal() keeps them): near-field lights, and the rig's
    // second_sphere (if any) filmed as the first ball is, on its own support.
    std::vector<PointLight> point_lights;

    // Every effect above off: the idealised studio (the HDRI alone in the mirror, nothing
    // holding the ball, no camera body, a perfect lens, neutral white balance, no blur). The
    // rig is left as it is (a black glossy ball keeps its Fresnel); the studio of before is
    // ideal() with rig.sphere_fresnel = 0.
    StudioOptions& ideal();
    // The support's radius, its default resolved; 0 when there is none.
    double support_radius() const;
};

// One frame of a sequence: the camera's poses over the exposure (evenly spaced in time, one
// for a still frame: Studio::exposure_poses), the exposure, the noise's seed and the white
// balance's RGB gains.
struct FrameSpec {
    std::vector<Pose> poses;
    double exposure_s = 0;
    uint64_t seed = 0;
    Vec3 white_balance = Vec3(1, 1, 1);
};

class Studio {
public:
    Studio(const StudioOptions& options, const CameraModel& camera);

    // Linear radiance (RGB float) reaching each pixel through an ideal lens, before exposure
    // and film. Several poses (evenly spaced over the exposure): each ray of a pixel takes the
    // pose at its own stratified, per-pixel jittered time (motion blur).
    cv::Mat render_radiance(const Pose& T_cm) const;
    cv::Mat render_radiance(const std::vector<Pose>& T_cm_over_exposure) const;
    // The one place a frame's motion blur is sampled: the camera's poses over an exposure,
    // pose_at(s) for s in [-1/2, 1/2] the time across it (0: the frame's time), at n evenly
    // spaced times (the centres of n equal intervals), n odd (the middle pose is pose_at(0))
    // and large enough that neighbouring poses' images are at most 0.25 px apart
    // (blur_extent_px / n <= 0.25; up to 63 px of blur, kMaxExposurePoses). Motion blur off,
    // supersampling 1, or under 0.25 px of motion: {pose_at(0)}.
    std::vector<Pose> exposure_poses(const std::function<Pose(double)>& pose_at) const;
    static constexpr int kMaxExposurePoses = 255;
    // How far the image moves from pose a through `mid` to pose b, in px: the most that any
    // of 9 sample pixels' scene points (the table where their ray meets it, else the distant
    // background) or a ball's centre (while the ball can be in the frame) moves, as the camera
    // model projects them.
    double blur_extent_px(const Pose& a, const Pose& mid, const Pose& b) const;
    // Optical blur, vignetting and lateral chromatic aberration applied to a radiance image.
    cv::Mat apply_lens(const cv::Mat& radiance) const;
    // The filmed frame: 8-bit RGB after the lens, exposure, gain, noise, white balance,
    // clipping and response. render() is a still frame at neutral white balance.
    cv::Mat render(const Pose& T_cm, double exposure_s, uint64_t seed) const;
    cv::Mat render_frame(const FrameSpec& frame) const;
    cv::Mat film(const cv::Mat& radiance, double exposure_s, uint64_t seed, const Vec3& white_balance = Vec3(1, 1, 1)) const;
    // Frame i's white balance gains (R, G = 1, B) for a sequence seeded with `seed`.
    Vec3 white_balance_gains(int64_t frame_index, uint64_t seed) const;
    // The lens's vignetting factor at a pixel, in (0, 1].
    double vignetting_at(double x, double y) const;

    cv::Mat truth_environment(int height) const;  // in M, docs/conventions.md
    // What the rig's second ball's centre sees (the same world, the point lights from there).
    cv::Mat truth_environment_second_sphere(int height) const;
    DominantLight dominant_light() const;
    // An exposure at which a white sheet on the table reads about 0.5 linear.
    double suggested_exposure() const;
    double table_irradiance() const { return table_irradiance_; }

    const StudioOptions& options() const { return options_; }
    const CameraModel& camera() const { return camera_; }

private:
    cv::Vec3f environment(const Vec3& d_m, double footprint_rad) const;
    Vec3 table_albedo(const Vec3& x_m) const;
    cv::Vec3d table_irradiance_at(const Vec3& x_m) const;
    // Where the ray from o along d meets the table (z = 0, within its extent), if it does.
    bool table_hit(const Vec3& o, const Vec3& d, Vec3* x_m) const;
    // The Lambertian table's radiance at x under irradiance e: what any ray meeting it sees.
    Vec3 table_radiance(const Vec3& x_m, const cv::Vec3d& e) const;
    // The nearest distance along a ray (unit d) to a support's side, or +inf; its normal.
    double support_hit(const Vec3& o, const Vec3& d, Vec3* normal) const;
    // The nearest distance along a ray (unit d) to a point light, or +inf; its radiance.
    double point_light_hit(const Vec3& o, const Vec3& d, Vec3* radiance) const;
    // The nearest distance along a ray (unit d) to a ball other than `skip`, or +inf; which.
    double ball_hit(const Vec3& o, const Vec3& d, int skip, int* which) const;
    cv::Mat truth_environment_from(int height, int ball) const;
    // A Lambertian surface of albedo a facing n, lit by the HDRI.
    Vec3 lambert_radiance(const Vec3& albedo, const Vec3& n) const;
    // What a ray reflected off ball `from` at p along d sees, the camera at pose T; `bounces`
    // more reflections off the other ball are followed.
    cv::Vec3f reflected_radiance(const Vec3& p, const Vec3& d, double footprint, const Pose& T, int from = 0,
                                 int bounces = 1) const;

    // The balls filmed: the rig's sphere, then its second_sphere; each with its support.
    struct Ball {
        Rig rig;  // sphere_* are this ball's
        double support_radius = 0, support_top_z = 0;
    };
    std::vector<Ball> balls_;

    StudioOptions options_;
    CameraModel camera_;
    RayGrid rays_;
    cv::Mat env_m_;  // the HDRI rotated into M, scaled
    std::unique_ptr<EnvPyramid> pyramid_;
    Sh9 env_sh_;     // the HDRI's SH9, for the support's and the camera body's shading
    TagPattern tag_;
    double table_irradiance_ = 0;  // luminance, for exposure
    cv::Vec3d table_irradiance_rgb_;
    cv::Mat vignetting_;  // CV_32F per pixel, empty when off
};

struct SequenceOptions {
    int frame_count = 12;
    double fps = 30;
    std::vector<double> exposures_s;  // cycle; empty or <= 0: the studio's suggestion
    double orbit_radius_m = 0.55;
    double orbit_height_m = 0.35;
    double orbit_start_deg = -110, orbit_sweep_deg = 40;
    uint64_t seed = 1;
    int truth_env_height = 256;
    // Frames as JPEG of this quality (1..100), with EXIF (exposure, ISO, f-number, focal
    // length) as phones write them; 0: lossless PNG.
    int jpeg_quality = 85;
};

// Writes frames, frames.json, camera.cameramodel, rig.json and truth/ (docs/formats.md).
// progress(fraction, stage) returns false to cancel.
void write_sequence(const Studio& studio, const SequenceOptions& options, const std::string& out_dir,
                    const std::function<bool(double, const char*)>& progress);

// The camera poses of a sequence: an orbit around the middle of tag and sphere.
std::vector<Pose> orbit_poses(const Rig& rig, const SequenceOptions& options);
// The orbit's pose at a fractional frame position (frame_count - 1 is the last frame).
Pose orbit_pose(const Rig& rig, const SequenceOptions& options, double frame_position);
// What frame `index` of the sequence films: at orbit position `position` (index itself, or
// where a looping source is), moving `direction` (+1 or -1) frames per frame, exposure
// `exposure_s`. With motion blur, the poses span the exposure centred on the frame's time,
// at most a quarter of the frame interval (motion_blur_span_frames), sampled by
// Studio::exposure_poses.
double motion_blur_span_frames(double exposure_s, double fps);  // min(exposure_s, 0.25 / fps) x fps
FrameSpec sequence_frame(const Studio& studio, const SequenceOptions& options, int64_t index, double position,
                         double direction, double exposure_s);

// Two cameras: an environment camera fixed near the ball (a webcam on a bracket) films the
// same world as the moving scene camera, with its own lens. `env_studio` is the studio built
// with that camera's model; its frames are still (the camera does not move: no motion blur),
// timestamped i / fps + time_offset_s (the two cameras are not synchronised).
struct EnvironmentCameraOptions {
    Pose T_cm;                 // its fixed pose, marker -> environment camera
    double fps = 15;           // a webcam's rate, below the scene camera's
    double time_offset_s = 0.013;  // its first frame's time on the scene camera's clock
    int frame_count = 0;       // 0: as many as cover the scene sequence's duration
};
// The studio's default environment camera: a 640x480 pinhole webcam of 60 deg horizontal field
// of view, 0.30 m from the ball on the side away from the scene camera's default orbit, 0.22 m
// above the table, looking at the point between the ball and the tag (it sees both).
CameraModel default_environment_camera_model();
Pose default_environment_camera_pose(const Rig& rig);
// The fisheye environment camera (the paper's fisheye at the ball): a 1280x960 mrcal
// LENSMODEL_STEREOGRAPHIC lens (r = 2 f tan(theta/2)), 170 deg across, low beside the ball (its
// centre `height_m` above the table, 0.16 m from the ball on the webcam's side), looking at the
// ball (on its axis, where the lens vignettes least; the tag ~40 deg off the axis). Lower than
// the webcam: the ball fills more of its view, the tag is seen at a shallower angle.
CameraModel fisheye_environment_camera_model();
Pose fisheye_environment_camera_pose(const Rig& rig, double height_m = 0.08);
// Writes out_dir/env/: frames, frames.json, camera.cameramodel, and out_dir/truth/env_camera.json
// (its true pose) (docs/formats.md). The scene sequence's options give the exposures, the
// seed, the JPEG quality and (with frame_count 0) the duration.
void write_environment_camera(const Studio& env_studio, const EnvironmentCameraOptions& camera, const SequenceOptions& scene,
                              const std::string& out_dir, const std::function<bool(double, const char*)>& progress = {});

}  // namespace pt
