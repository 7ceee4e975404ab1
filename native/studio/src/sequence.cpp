#include "core/error.hpp"
#include "core/json.hpp"
#include "imageio/imageio.hpp"
#include "studio/studio.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>

namespace pt {

std::vector<Pose> orbit_poses(const Rig& rig, const SequenceOptions& o) {
    require(o.frame_count >= 1, "frame_count: must be >= 1");
    require(o.orbit_radius_m > 0, "orbit_radius_m: must be > 0");
    const Vec3 target = 0.5 * (Vec3(0, 0, 0) + Vec3(rig.sphere_center_m[0], rig.sphere_center_m[1], 0));
    std::vector<Pose> poses;
    for (int i = 0; i < o.frame_count; ++i) {
        const double f = o.frame_count > 1 ? static_cast<double>(i) / (o.frame_count - 1) : 0.0;
        const double a = deg2rad(o.orbit_start_deg + o.orbit_sweep_deg * f);
        const Vec3 eye = target + Vec3(o.orbit_radius_m * std::cos(a), o.orbit_radius_m * std::sin(a), o.orbit_height_m);
        poses.push_back(look_at(eye, target, Vec3(0, 0, 1)));
    }
    return poses;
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
    std::error_code ec;
    fs::create_directories(fs::path(out_dir) / "truth", ec);
    if (ec) fail(Status::IO, out_dir + ": cannot create folder: " + ec.message());
    std::vector<double> exposures = o.exposures_s;
    for (double& e : exposures)
        if (!(e > 0)) e = studio.suggested_exposure();
    if (exposures.empty()) exposures.push_back(studio.suggested_exposure());

    const std::vector<Pose> poses = orbit_poses(studio.options().rig, o);
    nlohmann::json frames = nlohmann::json::array(), truth_poses = nlohmann::json::array();
    for (int i = 0; i < o.frame_count; ++i) {
        if (progress && !progress(static_cast<double>(i) / o.frame_count, "render")) fail(Status::Cancelled, "cancelled while rendering frames");
        char name[32];
        std::snprintf(name, sizeof name, "frame_%05d.png", i);
        const double exposure = exposures[i % exposures.size()];
        const cv::Mat frame = studio.render(poses[i], exposure, o.seed * 1000003ull + i);
        save_image(frame, (fs::path(out_dir) / name).string());
        frames.push_back({{"file", name}, {"exposure_s", exposure}, {"gain", studio.options().gain}, {"timestamp_s", i / o.fps}});
        truth_poses.push_back(pose_json(poses[i], name));
    }
    if (progress && !progress(0.99, "truth")) fail(Status::Cancelled, "cancelled while writing the truth");
    const Response& resp = studio.options().response;
    const char* resp_name = resp.kind == Response::Kind::Linear ? "linear" : resp.kind == Response::Kind::Srgb ? "srgb" : "gamma";
    nlohmann::json response = {{"kind", resp_name}};
    if (resp.kind == Response::Kind::Gamma) response["gamma"] = resp.gamma;
    write_json_file({{"frames", frames}, {"response", response}}, (fs::path(out_dir) / "frames.json").string());
    studio.camera().save((fs::path(out_dir) / "camera.cameramodel").string());
    save_rig(studio.options().rig, (fs::path(out_dir) / "rig.json").string());
    write_json_file({{"poses", truth_poses}}, (fs::path(out_dir) / "truth" / "poses.json").string());
    save_image(studio.truth_environment(o.truth_env_height), (fs::path(out_dir) / "truth" / "env.exr").string(), true,
               {{"probetool.frame", "M"}, {"probetool.hdri", studio.options().hdri_path}});
    const DominantLight light = studio.dominant_light();
    const auto& so = studio.options();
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
    if (progress) progress(1.0, "done");
}

}  // namespace pt
