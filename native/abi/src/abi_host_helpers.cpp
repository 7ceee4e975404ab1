// The C ABI: host helpers; mirror reflectance (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"

extern "C" {

PT_API pt_status pt_dominant_light(const pt_image* env, double cone_deg, double threshold, double direction_out[3],
                                   double irradiance_out[3], double* solid_angle_sr_out) {
    return guarded([&] {
        const cv::Mat& e = env_of(env);
        pt::require(cone_deg > 0 && cone_deg <= 180, "cone_deg: must be in (0, 180]");
        pt::require(threshold >= 0 && threshold <= 1, "threshold: must be in [0, 1]");
        const pt::DominantLight l = pt::find_dominant_light(e, cone_deg, threshold);
        for (int i = 0; i < 3; ++i) {
            if (direction_out) direction_out[i] = l.direction[i];
            if (irradiance_out) irradiance_out[i] = l.irradiance[i];
        }
        if (solid_angle_sr_out) *solid_angle_sr_out = l.solid_angle_sr;
    });
}

PT_API pt_status pt_dominant_light_confident(const pt_image* env, const pt_image* confidence, double min_confidence, double cone_deg,
                                             double threshold, double direction_out[3], double irradiance_out[3],
                                             double* solid_angle_sr_out) {
    return guarded([&] {
        const cv::Mat& e = env_of(env);
        need(confidence, "confidence");
        pt::require(cone_deg > 0 && cone_deg <= 180, "cone_deg: must be in (0, 180]");
        pt::require(threshold >= 0 && threshold <= 1, "threshold: must be in [0, 1]");
        const pt::DominantLight l = pt::find_dominant_light(e, confidence->mat, min_confidence, cone_deg, threshold);
        for (int i = 0; i < 3; ++i) {
            if (direction_out) direction_out[i] = l.direction[i];
            if (irradiance_out) irradiance_out[i] = l.irradiance[i];
        }
        if (solid_angle_sr_out) *solid_angle_sr_out = l.solid_angle_sr;
    });
}

PT_API pt_status pt_sh_evaluate(const double* coeffs, int32_t order, pt_sh_quantity quantity, const double* directions, size_t n,
                                double* rgb_out, size_t capacity) {
    return guarded([&] {
        need(coeffs, "coeffs");
        pt::require(order >= 0 && order <= pt::kMaxShOrder, "order: must be 0..8");
        pt::require(enum_value(quantity) == PT_SH_RADIANCE || enum_value(quantity) == PT_SH_IRRADIANCE, "quantity: not a pt_sh_quantity");
        if (n) need(directions, "directions"), need(rgb_out, "rgb_out");
        need_capacity(3 * n, capacity, "rgb_out", "doubles");
        pt::ShCoeffs sh;
        sh.order = order;
        for (int k = 0; k < pt::sh_count(order); ++k) {
            sh.c.emplace_back(coeffs[3 * k], coeffs[3 * k + 1], coeffs[3 * k + 2]);
            for (int c = 0; c < 3; ++c)
                if (!std::isfinite(coeffs[3 * k + c])) pt::fail(pt::Status::InvalidArgument, "coeffs: not finite");
        }
        for (size_t i = 0; i < n; ++i) {  // every direction checked before anything is written
            const pt::Vec3 d(directions[3 * i], directions[3 * i + 1], directions[3 * i + 2]);
            if (!(std::abs(cv::norm(d) - 1) < 1e-3)) pt::fail(pt::Status::InvalidArgument, "directions[" + std::to_string(i) + "]: not a unit vector");
        }
        for (size_t i = 0; i < n; ++i) {
            const pt::Vec3 d(directions[3 * i], directions[3 * i + 1], directions[3 * i + 2]);
            const cv::Vec3d v = quantity == PT_SH_RADIANCE ? pt::sh_radiance(sh, d) : pt::sh_irradiance(sh, d);
            for (int c = 0; c < 3; ++c) rgb_out[3 * i + c] = quantity == PT_SH_IRRADIANCE ? std::max(v[c], 0.0) : v[c];
        }
    });
}

PT_API pt_status pt_luminance(const double* rgb, size_t n, double* out, size_t capacity) {
    return guarded([&] {
        if (n) need(rgb, "rgb"), need(out, "out");
        need_capacity(n, capacity, "out", "doubles");
        for (size_t i = 0; i < n; ++i) out[i] = pt::luminance(cv::Vec3d(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]));
    });
}

PT_API pt_status pt_envmap_directions(int32_t width, int32_t height, double* directions_out, size_t capacity) {
    return guarded([&] {
        pt::require(height >= 1 && height <= 16384 && width == 2 * height, "width, height: need width = 2 x height, 1..16384 rows");
        const size_t n = static_cast<size_t>(width) * height;
        need(directions_out, "directions_out");
        need_capacity(3 * n, capacity, "directions_out", "doubles");
        for (int v = 0; v < height; ++v)
            for (int u = 0; u < width; ++u) {
                const pt::Vec3 d = pt::envmap_direction(u + 0.5, v + 0.5, width, height);
                for (int c = 0; c < 3; ++c) directions_out[3 * (static_cast<size_t>(v) * width + u) + c] = d[c];
            }
    });
}

PT_API pt_status pt_envmap_texels(int32_t width, int32_t height, const double* directions, size_t n, double* uv_out, size_t capacity) {
    return guarded([&] {
        pt::require(height >= 1 && height <= 16384 && width == 2 * height, "width, height: need width = 2 x height, 1..16384 rows");
        if (n) need(directions, "directions"), need(uv_out, "uv_out");
        need_capacity(2 * n, capacity, "uv_out", "doubles");
        for (size_t i = 0; i < n; ++i) {
            const cv::Point2d q = pt::envmap_texel(pt::Vec3(directions[3 * i], directions[3 * i + 1], directions[3 * i + 2]), width, height);
            uv_out[2 * i] = q.x;
            uv_out[2 * i + 1] = q.y;
        }
    });
}

PT_API pt_status pt_camera_sphere_maps(const pt_image* env, const pt_image* irradiance, const pt_pose* T_cm, int32_t size,
                                       pt_image** mirror_out, pt_image** diffuse_out) {
    return guarded([&] {
        const pt::Pose T = to_pose(T_cm);
        if (mirror_out) need(env, "env");
        if (diffuse_out) need(irradiance, "irradiance");
        cv::Mat mirror, diffuse;
        pt::camera_sphere_maps(mirror_out ? env->mat : cv::Mat(), diffuse_out ? irradiance->mat : cv::Mat(), T.R, size,
                               mirror_out ? &mirror : nullptr, diffuse_out ? &diffuse : nullptr);
        auto m = std::make_unique<pt_image>(pt_image{mirror});
        auto d = std::make_unique<pt_image>(pt_image{diffuse});
        if (mirror_out) *mirror_out = m.release();
        if (diffuse_out) *diffuse_out = d.release();
    });
}

PT_API pt_status pt_poses_load(const char* path, pt_pose_entry* entries_out, size_t capacity, size_t* count_out) {
    return guarded([&] {
        need(path, "path");
        need(count_out, "count_out");
        const std::vector<pt::PoseEntry> poses = pt::load_poses_json(path);
        copy_items_out(poses, entries_out, capacity, count_out, "entries_out", "entries", SizeQuery::count_needed,
                       [&](const pt::PoseEntry& p, size_t i) {
                           if (p.file.size() >= PT_POSE_FILE_CAPACITY)
                               pt::fail(pt::Status::Format, std::string(path) + ": poses[" + std::to_string(i) + "].file: longer than 255 bytes");
                           pt_pose_entry e{};
                           e.T_cm = pose_of(p.T_cm);
                           copy_text(p.file, e.file);
                           return e;
                       });
    });
}

PT_API pt_status pt_source_frame_count(const pt_source* source, int64_t* count_out) {
    return guarded([&] {
        need(source, "source");
        need(count_out, "count_out");
        *count_out = source->source->frame_count();
    });
}

PT_API pt_status pt_probe_append_frame_jsonl(const pt_probe* probe, int64_t frame_index, const char* path) {
    return guarded([&] {
        need(probe, "probe");
        need(path, "path");
        if (!probe->last) pt::fail(pt::Status::NotFound, "probe: no frame processed yet");
        pt::Frame info;
        info.index = frame_index;
        info.timestamp_s = probe->last->timestamp_s;
        info.exposure_s = probe->last_exposure_s;
        pt::append_frame_line(*probe->last, info, probe->probe.has_lighting() ? &probe->probe.lighting() : nullptr, path);
    });
}

/* ---------------------------------------------------------------- mirror reflectance */

PT_API void pt_calibrate_reflectance_options_defaults(pt_calibrate_reflectance_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::ReflectanceFramesOptions d;
    o->low_code = d.low_code;
    o->high_code = d.high_code;
    o->min_pixels = d.min_pixels;
}

PT_API pt_status pt_calibrate_reflectance(const char* frames_dir, const char* response_path, const pt_camera* camera,
                                          const pt_rig* rig, const pt_calibrate_reflectance_options* options,
                                          const char* report_path, pt_progress_fn progress, void* user, pt_rig* rig_out,
                                          pt_calibrate_reflectance_result* result_out) {
    return guarded([&] {
        need(frames_dir, "frames_dir");
        need(camera, "camera");
        need_struct(rig, "rig");
        need(rig_out, "rig_out");
        if (result_out) need_struct(result_out, "result_out");
        const pt_calibrate_reflectance_options o = options_or_defaults(options, pt_calibrate_reflectance_options_defaults);
        pt::ReflectanceFramesOptions ro;
        ro.low_code = o.low_code;
        ro.high_code = o.high_code;
        ro.min_pixels = o.min_pixels;
        if (!(o.low_code >= 0 && o.high_code <= 255 && o.low_code + 2 < o.high_code))
            pt::fail(pt::Status::InvalidArgument, "options.low_code/high_code: need 0 <= low_code < high_code - 2, high_code <= 255");
        if (o.min_pixels < 1) pt::fail(pt::Status::InvalidArgument, "options.min_pixels: must be >= 1");
        pt::Rig r = to_rig(read_struct(rig, pt_rig_defaults));
        const pt::FrameFolder folder = pt::load_frame_folder(frames_dir);
        pt_hdr_response_source source;
        const pt::Response response = choose_response(folder, response_path, source);
        const pt::ReflectanceFramesResult f = pt::calibrate_reflectance_frames(folder, response, camera->model, r, ro,
            [&](double x, const char* stage) { return !progress || progress(user, x, stage) == 0; });
        if (report_path) {
            const char* names[] = {"file", "frames.json", "assumed sRGB"};
            pt::write_reflectance_report(f, r, names[source], report_path);
        }
        r.sphere_reflectance = f.result.reflectance;
        copy_out(rig_of(r), rig_out, "rig_out");
        if (result_out) {
            pt_calibrate_reflectance_result out{};
            out.struct_size = sizeof out;
            const pt::ReflectanceResult& m = f.result;
            for (int c = 0; c < 3; ++c) {
                out.reflectance[c] = m.reflectance[c];
                out.direct_rgb[c] = m.direct_rgb[c];
                out.mirror_rgb[c] = m.mirror_rgb[c];
                out.view_spread[c] = m.view_spread[c];
            }
            out.direct_pixels = m.direct_pixels;
            out.mirror_pixels = m.mirror_pixels;
            out.cells = m.cells;
            out.views_used = static_cast<int32_t>(f.files.size());
            out.views_rejected = static_cast<int32_t>(f.rejected.size());
            out.views_measured = m.views_measured;
            out.time_s = f.time_s;
            out.response_source = source;
            copy_out(out, result_out, "result_out");
        }
    });
}

}  // extern "C"
