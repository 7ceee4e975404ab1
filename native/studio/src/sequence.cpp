#include "core/error.hpp"
#include "core/json.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"
#include "studio/studio.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

namespace pt {

// The EXIF a studio frame carries: the lens's f-number and, for the focal length in mm, a
// 1/2.3-inch phone sensor 6.17 mm wide (docs/formats.md).
constexpr double kStudioFNumber = 1.8, kStudioSensorWidthMm = 6.17;

Pose orbit_pose(const Rig& rig, const SequenceOptions& o, double position) {
    const Vec3 target = 0.5 * (Vec3(0, 0, 0) + Vec3(rig.sphere_center_m[0], rig.sphere_center_m[1], 0));
    const double f = o.frame_count > 1 ? position / (o.frame_count - 1) : 0.0;
    const double a = deg2rad(o.orbit_start_deg + o.orbit_sweep_deg * f);
    const Vec3 eye = target + Vec3(o.orbit_radius_m * std::cos(a), o.orbit_radius_m * std::sin(a), o.orbit_height_m);
    return look_at(eye, target, Vec3(0, 0, 1));
}

std::vector<Pose> orbit_poses(const Rig& rig, const SequenceOptions& o) {
    require(o.frame_count >= 1, "frame_count: must be >= 1");
    require(o.orbit_radius_m > 0, "orbit_radius_m: must be > 0");
    std::vector<Pose> poses;
    for (int i = 0; i < o.frame_count; ++i) poses.push_back(orbit_pose(rig, o, i));
    return poses;
}

double motion_blur_span_frames(double exposure_s, double fps) { return std::min(exposure_s, 0.25 / fps) * fps; }

FrameSpec sequence_frame(const Studio& studio, const SequenceOptions& o, int64_t index, double position, double direction,
                         double exposure_s) {
    FrameSpec f;
    f.exposure_s = exposure_s;
    f.seed = o.seed * 1000003ull + static_cast<uint64_t>(index);
    f.white_balance = studio.white_balance_gains(index, o.seed);
    const StudioOptions& so = studio.options();
    // The exposure centred on the frame's time (the truth pose is the middle of the blur), at
    // most a quarter of the frame interval: a 90-degree shutter, as video in daylight.
    const double span_frames = motion_blur_span_frames(exposure_s, o.fps);
    f.poses = studio.exposure_poses([&](double s) { return orbit_pose(so.rig, o, position + direction * span_frames * s); });
    return f;
}

static nlohmann::json pose_json(const Pose& p, const std::string& file) {
    nlohmann::json R = nlohmann::json::array(), t = nlohmann::json::array();
    for (int i = 0; i < 9; ++i) R.push_back(p.R.val[i]);
    for (int i = 0; i < 3; ++i) t.push_back(p.t[i]);
    return {{"file", file}, {"R_cm", R}, {"t_cm_m", t}};
}

void write_sequence(const Studio& studio, const SequenceOptions& o, const std::string& out_dir,
                    const std::function<bool(double, const char*)>& progress) {
    namespace fs = std::filesystem;
    require(!out_dir.empty(), "out_dir: empty");
    require(o.fps > 0, "fps: must be > 0");
    require(o.jpeg_quality >= 0 && o.jpeg_quality <= 100, "jpeg_quality: must be 0 (PNG) or 1..100");
    std::error_code ec;
    fs::create_directories(fs::path(out_dir) / "truth", ec);
    if (ec) fail(Status::IO, out_dir + ": cannot create folder: " + ec.message());
    std::vector<double> exposures = o.exposures_s;
    for (double& e : exposures)
        if (!(e > 0)) e = studio.suggested_exposure();
    if (exposures.empty()) exposures.push_back(studio.suggested_exposure());

    const auto& so = studio.options();
    const std::vector<Pose> poses = orbit_poses(so.rig, o);
    // What a phone writes: ISO 100 x gain, the lens's f-number and focal length.
    const CameraModel& cam = studio.camera();
    PhotoMetadata frame_exif;
    frame_exif.iso = 100 * so.gain;
    frame_exif.f_number = kStudioFNumber;
    frame_exif.focal_length_mm = cam.focal_length_px() * kStudioSensorWidthMm / cam.width();
    frame_exif.focal_length_35mm = cam.focal_length_px() * 36.0 / cam.width();
    frame_exif.make = "ProbeTool";
    frame_exif.model = "studio";
    nlohmann::json frames = nlohmann::json::array(), truth_poses = nlohmann::json::array(), effect_frames = nlohmann::json::array();
    for (int i = 0; i < o.frame_count; ++i) {
        if (progress && !progress(static_cast<double>(i) / o.frame_count, "render")) fail(Status::Cancelled, "cancelled while rendering frames");
        char name[32];
        std::snprintf(name, sizeof name, o.jpeg_quality > 0 ? "frame_%05d.jpg" : "frame_%05d.png", i);
        const double exposure = exposures[i % exposures.size()];
        const FrameSpec spec = sequence_frame(studio, o, i, i, 1, exposure);
        const cv::Mat frame = studio.render_frame(spec);
        const std::string path = (fs::path(out_dir) / name).string();
        if (o.jpeg_quality > 0) {
            PhotoMetadata exif = frame_exif;
            exif.exposure_s = exposure;
            write_jpeg(path, frame, o.jpeg_quality, exif);
        } else {
            save_image(frame, path);
        }
        frames.push_back({{"file", name}, {"exposure_s", exposure}, {"gain", so.gain}, {"timestamp_s", i / o.fps}});
        truth_poses.push_back(pose_json(poses[i], name));
        effect_frames.push_back({{"file", name},
                                 {"white_balance_rgb", {spec.white_balance[0], spec.white_balance[1], spec.white_balance[2]}},
                                 {"blur_poses", spec.poses.size()},
                                 {"blur_span_frames", spec.poses.size() > 1 ? motion_blur_span_frames(exposure, o.fps) : 0.0}});
    }
    if (progress && !progress(0.99, "truth")) fail(Status::Cancelled, "cancelled while writing the truth");
    const Response& resp = so.response;
    const char* resp_name = resp.kind == Response::Kind::Linear ? "linear" : resp.kind == Response::Kind::Srgb ? "srgb" : "gamma";
    nlohmann::json response = {{"kind", resp_name}};
    if (resp.kind == Response::Kind::Gamma) response["gamma"] = resp.gamma;
    write_json_file({{"frames", frames}, {"response", response}}, (fs::path(out_dir) / "frames.json").string());
    studio.camera().save((fs::path(out_dir) / "camera.cameramodel").string());
    save_rig(so.rig, (fs::path(out_dir) / "rig.json").string());
    write_json_file({{"poses", truth_poses}}, (fs::path(out_dir) / "truth" / "poses.json").string());
    save_image(studio.truth_environment(o.truth_env_height), (fs::path(out_dir) / "truth" / "env.exr").string(), true,
               {{"probetool.frame", "M"}, {"probetool.hdri", so.hdri_path}});
    if (so.rig.second_sphere)
        save_image(studio.truth_environment_second_sphere(o.truth_env_height),
                   (fs::path(out_dir) / "truth" / "env_second_sphere.exr").string(), true,
                   {{"probetool.frame", "M"}, {"probetool.hdri", so.hdri_path}});
    if (!so.point_lights.empty()) {
        nlohmann::json lights = nlohmann::json::array();
        for (const PointLight& p : so.point_lights)
            lights.push_back({{"position_m", {p.position_m[0], p.position_m[1], p.position_m[2]}},
                              {"radius_m", p.radius_m},
                              {"radiance_rgb", {p.radiance[0], p.radiance[1], p.radiance[2]}}});
        write_json_file({{"point_lights", lights}}, (fs::path(out_dir) / "truth" / "point_lights.json").string());
    }
    const DominantLight light = studio.dominant_light();
    write_json_file({{"direction", {light.direction[0], light.direction[1], light.direction[2]}},
                     {"irradiance_rgb", {light.irradiance[0], light.irradiance[1], light.irradiance[2]}},
                     {"solid_angle_sr", light.solid_angle_sr},
                     {"hdri", so.hdri_path},
                     {"env_rotation_deg", so.env_rotation_deg},
                     {"env_scale", so.env_scale},
                     {"noise_sigma", so.noise_sigma},
                     {"shot_noise", so.shot_noise},
                     {"supersampling", so.supersampling},
                     {"mirror_reflects_table", so.mirror_reflects_table}},
                    (fs::path(out_dir) / "truth" / "light.json").string());
    nlohmann::json effects = {
        {"mirror_reflects_table", so.mirror_reflects_table},
        {"support", support_name(so.support)},
        {"support_radius_m", so.support_radius()},
        {"support_albedo", {so.support_albedo[0], so.support_albedo[1], so.support_albedo[2]}},
        {"camera_body", so.camera_body},
        {"vignetting", so.vignetting},
        {"chromatic_aberration", so.chromatic_aberration},
        {"lens_blur_px", so.lens_blur_px},
        {"white_balance_drift", so.white_balance_drift},
        {"white_balance_period_frames", so.white_balance_period_frames},
        {"motion_blur", so.motion_blur},
        {"jpeg_quality", o.jpeg_quality},
        {"exif", {{"f_number", *frame_exif.f_number},
                  {"focal_length_mm", *frame_exif.focal_length_mm},
                  {"focal_length_35mm", *frame_exif.focal_length_35mm},
                  {"iso", *frame_exif.iso},
                  {"sensor_width_mm", kStudioSensorWidthMm}}},
        {"frames", effect_frames}};
    write_json_file(effects, (fs::path(out_dir) / "truth" / "effects.json").string());
    if (progress) progress(1.0, "done");
}

CameraModel default_environment_camera_model() { return CameraModel::pinhole_from_fov(640, 480, 60); }

Pose default_environment_camera_pose(const Rig& rig) {
    // The default orbit runs at azimuths -110..-70 deg about the rig's middle: the webcam sits
    // across the table from it, at +100 deg about the ball, where ball and tag stand side by side
    // in its view (from further round the ball hides the tag's border and libapriltag misses it).
    const Vec3 ball = rig.sphere_center_m;
    const double a = deg2rad(100);
    const Vec3 eye(ball[0] + 0.30 * std::cos(a), ball[1] + 0.30 * std::sin(a), 0.22);
    const Vec3 target = 0.5 * (Vec3(0, 0, 0) + Vec3(ball[0], ball[1], 0)) + Vec3(0.02, 0, 0.02);
    return look_at(eye, target, Vec3(0, 0, 1));
}

CameraModel fisheye_environment_camera_model() {
    constexpr int w = 1280, h = 960;
    const double f = 0.5 * w / (2 * std::tan(deg2rad(170) / 4));  // 170 deg across the width
    return CameraModel("LENSMODEL_STEREOGRAPHIC", {f, f, (w - 1) * 0.5, (h - 1) * 0.5}, w, h);
}

Pose fisheye_environment_camera_pose(const Rig& rig, double height_m) {
    const Vec3 ball = rig.sphere_center_m;
    const double a = deg2rad(100);  // the webcam's side, away from the default orbit
    const Vec3 eye(ball[0] + 0.16 * std::cos(a), ball[1] + 0.16 * std::sin(a), height_m);
    return look_at(eye, ball, Vec3(0, 0, 1));  // the ball on the lens's axis (least vignetting), the tag ~40 deg off it
}

void write_environment_camera(const Studio& env_studio, const EnvironmentCameraOptions& c, const SequenceOptions& o,
                              const std::string& out_dir, const std::function<bool(double, const char*)>& progress) {
    namespace fs = std::filesystem;
    require(!out_dir.empty(), "out_dir: empty");
    require(c.fps > 0, "environment camera fps: must be > 0");
    require(o.fps > 0, "fps: must be > 0");
    require(c.frame_count >= 0, "environment camera frame_count: must be >= 0");
    require(o.jpeg_quality >= 0 && o.jpeg_quality <= 100, "jpeg_quality: must be 0 (PNG) or 1..100");
    const fs::path dir = fs::path(out_dir) / "env";
    std::error_code ec;
    fs::create_directories(dir, ec);
    fs::create_directories(fs::path(out_dir) / "truth", ec);
    if (ec) fail(Status::IO, dir.string() + ": cannot create folder: " + ec.message());
    // Frames that cover the scene's duration (its last frame's time included).
    const double duration_s = (o.frame_count - 1) / o.fps;
    const int count = c.frame_count > 0 ? c.frame_count
                                        : std::max(1, static_cast<int>(std::floor((duration_s - c.time_offset_s) * c.fps)) + 1);
    std::vector<double> exposures = o.exposures_s;
    for (double& e : exposures)
        if (!(e > 0)) e = env_studio.suggested_exposure();
    if (exposures.empty()) exposures.push_back(env_studio.suggested_exposure());
    const auto& so = env_studio.options();
    nlohmann::json frames = nlohmann::json::array();
    for (int i = 0; i < count; ++i) {
        if (progress && !progress(static_cast<double>(i) / count, "render environment camera"))
            fail(Status::Cancelled, "cancelled while rendering the environment camera's frames");
        char name[32];
        std::snprintf(name, sizeof name, o.jpeg_quality > 0 ? "frame_%05d.jpg" : "frame_%05d.png", i);
        FrameSpec spec;
        spec.poses = {c.T_cm};  // fixed: no motion blur
        spec.exposure_s = exposures[i % exposures.size()];
        spec.seed = (o.seed + 7919) * 1000003ull + static_cast<uint64_t>(i);  // its own sensor's noise
        spec.white_balance = env_studio.white_balance_gains(i, o.seed + 7919);
        const cv::Mat frame = env_studio.render_frame(spec);
        const std::string path = (dir / name).string();
        if (o.jpeg_quality > 0) {
            PhotoMetadata exif;
            exif.exposure_s = spec.exposure_s;
            exif.iso = 100 * so.gain;
            write_jpeg(path, frame, o.jpeg_quality, exif);
        } else {
            save_image(frame, path);
        }
        frames.push_back({{"file", name}, {"exposure_s", spec.exposure_s}, {"gain", so.gain}, {"timestamp_s", c.time_offset_s + i / c.fps}});
    }
    const Response& resp = so.response;
    const char* resp_name = resp.kind == Response::Kind::Linear ? "linear" : resp.kind == Response::Kind::Srgb ? "srgb" : "gamma";
    nlohmann::json response = {{"kind", resp_name}};
    if (resp.kind == Response::Kind::Gamma) response["gamma"] = resp.gamma;
    write_json_file({{"frames", frames}, {"response", response}}, (dir / "frames.json").string());
    env_studio.camera().save((dir / "camera.cameramodel").string());
    nlohmann::json truth = pose_json(c.T_cm, "env");
    truth.erase("file");
    truth["fps"] = c.fps;
    truth["time_offset_s"] = c.time_offset_s;
    truth["camera_center_m"] = {c.T_cm.camera_center_m()[0], c.T_cm.camera_center_m()[1], c.T_cm.camera_center_m()[2]};
    write_json_file(truth, (fs::path(out_dir) / "truth" / "env_camera.json").string());
    if (progress) progress(1.0, "done");
}

}  // namespace pt
