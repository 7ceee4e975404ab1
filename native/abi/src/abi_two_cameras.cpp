// The C ABI's "two cameras" section (probetool.h): the environment camera in rig.json, the
// fixed-camera probe, the scene frame's match, `calibrate rig-camera` and the studio's
// environment camera. Translation only: the stages compute.
#include "abi_internal.hpp"
#include "calibration/rig_camera.hpp"
#include "probe/two_camera.hpp"

struct pt_scene_camera { pt::SceneCamera scene; };

namespace {

pt_scene_match scene_match_of(const pt::SceneMatch& m) {
    pt_scene_match r{};
    r.struct_size = sizeof r;
    r.has_map = m.has_map;
    r.environment_index = m.environment_index;
    r.environment_timestamp_s = m.environment_timestamp_s;
    r.age_s = m.age_s;
    r.stale = m.stale;
    return r;
}

pt_scene_frame scene_frame_of(const pt::SceneFrame& f) {
    pt_scene_frame r{};
    r.struct_size = sizeof r;
    r.pose_valid = f.pose_valid;
    r.hamming = f.hamming;
    from_pose(f.pose, &r.pose);
    from_pose(f.pose_raw, &r.pose_raw);
    r.track_ms = f.track_ms;
    r.match = scene_match_of(f.match);
    return r;
}

void check_match_arguments(double scene_timestamp_s, double max_age_s) {
    if (!std::isfinite(scene_timestamp_s)) pt::fail(pt::Status::InvalidArgument, "scene_timestamp_s: not finite");
    if (!(max_age_s > 0)) pt::fail(pt::Status::InvalidArgument, "max_age_s: must be > 0 seconds");
}

// pt_scene_camera_process(_live): the checks, `process` of the frame (against the probe or the
// live probe's newest snapshot), the copy-out.
template <typename Environment, typename Process>
void process_scene_frame(const pt_scene_camera* scene, const pt_image* frame, double timestamp_s, const Environment* environment_probe,
                         double max_age_s, pt_scene_frame* out, Process process) {
    need(scene, "scene");
    need(frame, "frame");
    need(environment_probe, "environment_probe");
    need_struct(out, "out");
    check_match_arguments(timestamp_s, max_age_s);
    copy_out(scene_frame_of(process(frame->mat)), out, "out");
}

// pt_studio_(fisheye_)environment_camera_defaults: that camera's pose for the rig and its model.
template <typename PoseOf, typename ModelOf>
void environment_camera_defaults(const pt_rig* rig, pt_environment_camera_options* options, pt_camera** camera_out, PoseOf pose_of,
                                 ModelOf model_of) {
    need_struct(rig, "rig");
    need_struct(options, "options");
    pt_environment_camera_options o{};
    o.struct_size = sizeof o;
    const pt::EnvironmentCameraOptions d;
    from_pose(pose_of(to_rig(read_struct(rig, pt_rig_defaults))), &o.T_cm);
    o.fps = d.fps;
    o.time_offset_s = d.time_offset_s;
    o.frame_count = d.frame_count;
    copy_out(o, options, "options");
    if (camera_out) *camera_out = new pt_camera{model_of()};
}

pt_environment_camera environment_camera_of(const pt::Rig::EnvironmentCamera& e) {
    pt_environment_camera out{};
    out.struct_size = sizeof out;
    out.present = 1;
    from_pose(e.T_cm, &out.T_cm);
    std::copy(e.covariance.begin(), e.covariance.end(), out.covariance);
    for (int k = 0; k < 3; ++k) out.rotation_sigma_deg[k] = e.rotation_sigma_deg[k], out.position_sigma_mm[k] = e.position_sigma_mm[k];
    if (e.camera_model.size() >= sizeof out.camera_model)
        pt::fail(pt::Status::BufferTooSmall, "environment_camera.camera_model: longer than " +
                                                 std::to_string(sizeof out.camera_model - 1) + " bytes");
    copy_text(e.camera_model, out.camera_model);
    return out;
}

std::optional<pt::Rig::EnvironmentCamera> to_environment_camera(const pt_environment_camera* in) {
    need_struct(in, "camera");
    const pt_environment_camera c = read_struct(in, +[](pt_environment_camera* d) { *d = pt_environment_camera{}, d->struct_size = sizeof *d; });
    if (!c.present) return std::nullopt;
    pt::Rig::EnvironmentCamera e;
    e.T_cm = to_pose(&c.T_cm);
    std::copy(c.covariance, c.covariance + 36, e.covariance.begin());
    for (int k = 0; k < 3; ++k) e.rotation_sigma_deg[k] = c.rotation_sigma_deg[k], e.position_sigma_mm[k] = c.position_sigma_mm[k];
    if (!std::memchr(c.camera_model, 0, sizeof c.camera_model)) pt::fail(pt::Status::InvalidArgument, "camera.camera_model: not NUL-terminated");
    e.camera_model = c.camera_model;
    return e;
}

// pt_live_probe_open_two_cameras and _create_two_cameras: both sources, or neither (push mode).
pt_live_probe* create_two_camera_probe(std::unique_ptr<pt::FrameSource> scene_source, std::unique_ptr<pt::FrameSource> environment_source,
                                       const pt_camera* scene_camera, const pt_camera* environment_camera, const pt_rig* rig,
                                       const pt_pose* environment_T_cm, double max_age_s, const pt_probe_options* probe_options,
                                       const pt_live_options* live_options, pt_live_probe** out) {
    need(scene_camera, "scene_camera");
    need(environment_camera, "environment_camera");
    need_struct(rig, "rig");
    need(environment_T_cm, "environment_T_cm");
    need(out, "out");
    if (!(max_age_s > 0) || !std::isfinite(max_age_s)) pt::fail(pt::Status::InvalidArgument, "max_age_s: must be > 0 seconds");
    bool response_given = false;
    const pt::ProbeOptions p = to_probe_options(probe_options, &response_given);
    pt::LiveProbeOptions l = to_live_options(live_options);
    l.fixed_camera_pose = to_pose(environment_T_cm);
    const pt::Rig r = to_rig(read_struct(rig, pt_rig_defaults));
    r.validate("rig");
    pt::SceneStream scene{scene_camera->model, max_age_s, std::move(scene_source)};
    auto handle = std::make_unique<pt_live_probe>();
    handle->live = std::make_unique<pt::LiveProbe>(std::move(environment_source), std::move(scene), environment_camera->model, r, p, l,
                                                   response_given);
    return handle.release();
}

}  // namespace

extern "C" {

/* ---------------------------------------------------------------- two cameras */

PT_API pt_status pt_rig_load_environment_camera(const char* path, pt_environment_camera* out) {
    return guarded([&] {
        need(path, "path");
        need_struct(out, "out");
        copy_optional_out(pt::load_rig(path).environment_camera, environment_camera_of, out, "out");
    });
}

PT_API pt_status pt_rig_save_environment_camera(const char* path, const pt_environment_camera* camera) {
    return guarded([&] {
        need(path, "path");
        pt::Rig rig = pt::load_rig(path);
        rig.environment_camera = to_environment_camera(camera);
        pt::save_rig(rig, path);
    });
}

PT_API pt_status pt_probe_create_fixed_camera(const pt_camera* camera, const pt_rig* rig, const pt_pose* T_cm,
                                              const pt_probe_options* options, pt_probe** out) {
    return guarded([&] {
        need(camera, "camera");
        need_struct(rig, "rig");
        need(out, "out");
        const pt::Pose pose = to_pose(T_cm);
        *out = new pt_probe{pt::make_fixed_camera_probe(camera->model, to_rig(read_struct(rig, pt_rig_defaults)), pose,
                                                        to_probe_options(options))};
    });
}

PT_API pt_status pt_probe_match_scene_frame(const pt_probe* environment_probe, double scene_timestamp_s, double max_age_s,
                                            pt_scene_match* out) {
    return guarded([&] {
        need(environment_probe, "environment_probe");
        need_struct(out, "out");
        check_match_arguments(scene_timestamp_s, max_age_s);
        copy_out(scene_match_of(pt::match_scene_frame(environment_probe->probe, scene_timestamp_s, max_age_s)), out, "out");
    });
}

PT_API pt_status pt_scene_camera_create(const pt_camera* camera, const pt_rig* rig, const pt_probe_options* options,
                                        pt_scene_camera** out) {
    return guarded([&] {
        need(camera, "camera");
        need_struct(rig, "rig");
        need(out, "out");
        *out = new pt_scene_camera{pt::SceneCamera(camera->model, to_rig(read_struct(rig, pt_rig_defaults)), to_probe_options(options))};
    });
}

PT_API void pt_scene_camera_destroy(pt_scene_camera* scene) { delete scene; }

PT_API pt_status pt_scene_camera_process(pt_scene_camera* scene, const pt_image* frame, double timestamp_s,
                                         const pt_probe* environment_probe, double max_age_s, pt_scene_frame* out) {
    return guarded([&] {
        process_scene_frame(scene, frame, timestamp_s, environment_probe, max_age_s, out, [&](const cv::Mat& rgb) {
            return scene->scene.process(rgb, timestamp_s, environment_probe->probe, max_age_s);
        });
    });
}

PT_API pt_status pt_scene_camera_process_live(pt_scene_camera* scene, const pt_image* frame, double timestamp_s,
                                              const pt_live_probe* environment_probe, double max_age_s, pt_scene_frame* out) {
    return guarded([&] {
        process_scene_frame(scene, frame, timestamp_s, environment_probe, max_age_s, out, [&](const cv::Mat& rgb) {
            const std::shared_ptr<const pt::LiveSnapshot> newest = environment_probe->live->latest();
            return scene->scene.process(rgb, timestamp_s, newest.get(), max_age_s);
        });
    });
}

PT_API pt_status pt_live_probe_open_fixed_camera(const char* spec, const pt_source_options* source_options, const pt_camera* camera,
                                                 const pt_rig* rig, const pt_pose* T_cm, const pt_probe_options* probe_options,
                                                 const pt_live_options* live_options, pt_live_probe** out) {
    return guarded([&] {
        need(T_cm, "T_cm");
        *out = open_live_probe(spec, source_options, camera, rig, nullptr, T_cm, probe_options, live_options, out);
    });
}

PT_API pt_status pt_live_probe_open_two_cameras(const char* scene_spec, const char* environment_spec,
                                                const pt_source_options* source_options, const pt_camera* scene_camera,
                                                const pt_camera* environment_camera, const pt_rig* rig,
                                                const pt_pose* environment_T_cm, double max_age_s,
                                                const pt_probe_options* probe_options, const pt_live_options* live_options,
                                                pt_live_probe** out) {
    return guarded([&] {
        need(scene_camera, "scene_camera");
        need(environment_camera, "environment_camera");
        *out = create_two_camera_probe(open_source_spec(scene_spec, source_options, scene_camera, nullptr),
                                       open_source_spec(environment_spec, source_options, environment_camera, nullptr), scene_camera,
                                       environment_camera, rig, environment_T_cm, max_age_s, probe_options, live_options, out);
    });
}

PT_API pt_status pt_live_probe_create_two_cameras(const pt_camera* scene_camera, const pt_camera* environment_camera,
                                                  const pt_rig* rig, const pt_pose* environment_T_cm, double max_age_s,
                                                  const pt_probe_options* probe_options, const pt_live_options* live_options,
                                                  pt_live_probe** out) {
    return guarded([&] {
        *out = create_two_camera_probe(nullptr, nullptr, scene_camera, environment_camera, rig, environment_T_cm, max_age_s,
                                       probe_options, live_options, out);
    });
}

PT_API pt_status pt_live_probe_push_scene(pt_live_probe* probe, const void* pixels, int32_t width, int32_t height,
                                          size_t stride_bytes, pt_push_format format, double exposure_s, double gain,
                                          double timestamp_s) {
    return guarded([&] {
        need(probe, "probe");
        probe->live->push_scene(static_cast<const uint8_t*>(pixels), width, height, stride_bytes,
                                static_cast<pt::PushFormat>(enum_value(format)), exposure_s, gain, timestamp_s);
    });
}

PT_API pt_status pt_snapshot_scene_get(const pt_snapshot* snapshot, pt_snapshot_scene* out) {
    return guarded([&] {
        const pt::LiveSnapshot& s = snapshot_of(snapshot);
        need_struct(out, "out");
        pt_snapshot_scene r{};
        r.struct_size = sizeof r;
        if (s.has_scene) {
            r.has_scene = 1;
            r.newest_is_scene = s.newest_is_scene;
            r.scene_index = s.scene_info.index;
            r.scene_timestamp_s = s.scene_info.timestamp_s;
            r.has_truth = s.scene_info.truth_T_cm.has_value();
            if (s.scene_info.truth_T_cm) from_pose(*s.scene_info.truth_T_cm, &r.truth_T_cm);
            r.frame = scene_frame_of(s.scene);
        }
        copy_out(r, out, "out");
    });
}

PT_API void pt_calibrate_rig_camera_options_defaults(pt_calibrate_rig_camera_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::RigCameraOptions d;
    o->loss_px = d.loss_px;
    o->min_frames = d.min_frames;
    o->corner_bias_px = d.corner_bias_px;
    o->max_frame_rms_px = d.max_frame_rms_px;
}

PT_API pt_status pt_calibrate_rig_camera(const char* const* image_paths, size_t image_count, const pt_camera* camera,
                                         const pt_rig* rig, const pt_calibrate_rig_camera_options* options,
                                         const char* report_path, pt_progress_fn progress, void* user,
                                         pt_calibrate_rig_camera_result* result_out) {
    return guarded([&] {
        need(image_paths, "image_paths");
        need(camera, "camera");
        need_struct(rig, "rig");
        need_struct(result_out, "result_out");
        std::vector<std::string> paths;
        for (size_t i = 0; i < image_count; ++i) {
            need(image_paths[i], "image_paths[i]");
            paths.emplace_back(image_paths[i]);
        }
        if (paths.empty()) pt::fail(pt::Status::InvalidArgument, "image_paths: no images given");
        const pt_calibrate_rig_camera_options o = options_or_defaults(options, pt_calibrate_rig_camera_options_defaults);
        if (!(o.loss_px > 0)) pt::fail(pt::Status::InvalidArgument, "options.loss_px: must be > 0");
        if (o.min_frames < 1) pt::fail(pt::Status::InvalidArgument, "options.min_frames: must be >= 1");
        if (!(o.corner_bias_px >= 0)) pt::fail(pt::Status::InvalidArgument, "options.corner_bias_px: must be >= 0");
        if (!(o.max_frame_rms_px > 0)) pt::fail(pt::Status::InvalidArgument, "options.max_frame_rms_px: must be > 0");
        pt::RigCameraOptions ro;
        ro.loss_px = o.loss_px;
        ro.min_frames = o.min_frames;
        ro.corner_bias_px = o.corner_bias_px;
        ro.max_frame_rms_px = o.max_frame_rms_px;
        const pt::RigCameraResult r = pt::calibrate_rig_camera(paths, camera->model, to_rig(read_struct(rig, pt_rig_defaults)), ro,
                                                               [&](double f, const char* stage) { return !progress || progress(user, f, stage) == 0; });
        if (report_path) pt::write_rig_camera_report(r, report_path);
        pt_calibrate_rig_camera_result out{};
        out.struct_size = sizeof out;
        out.camera = environment_camera_of(r.environment_camera());
        out.corner_rms_px = r.corner_rms_px;
        out.noise_sigma_px = r.noise_sigma_px;
        out.time_s = r.time_s;
        out.frames_used = static_cast<int32_t>(r.files.size());
        out.frames_rejected = static_cast<int32_t>(r.rejected.size());
        std::string why;
        for (const std::string& line : r.rejected) why += (why.empty() ? "" : "\n") + line;
        copy_text(why, out.rejected);
        copy_out(out, result_out, "result_out");
    });
}

PT_API pt_status pt_studio_environment_camera_defaults(const pt_rig* rig, pt_environment_camera_options* options,
                                                       pt_camera** camera_out) {
    return guarded([&] {
        environment_camera_defaults(rig, options, camera_out, pt::default_environment_camera_pose, pt::default_environment_camera_model);
    });
}

PT_API pt_status pt_studio_fisheye_environment_camera_defaults(const pt_rig* rig, pt_environment_camera_options* options,
                                                               pt_camera** camera_out) {
    return guarded([&] {
        environment_camera_defaults(
            rig, options, camera_out, [](const pt::Rig& r) { return pt::fisheye_environment_camera_pose(r); },
            pt::fisheye_environment_camera_model);
    });
}

PT_API pt_status pt_studio_write_environment_camera(const pt_studio* studio, const pt_environment_camera_options* options,
                                                    const pt_sequence_options* scene, const char* out_dir,
                                                    pt_progress_fn progress, void* user) {
    return guarded([&] {
        need(studio, "studio");
        need_struct(options, "options");
        need_struct(scene, "scene");
        need(out_dir, "out_dir");
        const pt_environment_camera_options& o = *options;
        pt::EnvironmentCameraOptions c;
        c.T_cm = to_pose(&o.T_cm);
        c.fps = o.fps;
        c.time_offset_s = o.time_offset_s;
        c.frame_count = o.frame_count;
        pt::write_environment_camera(studio->studio, c, to_sequence_options(read_struct(scene, pt_sequence_options_defaults)), out_dir,
                                     [&](double f, const char* stage) { return !progress || progress(user, f, stage) == 0; });
    });
}

}  // extern "C"
