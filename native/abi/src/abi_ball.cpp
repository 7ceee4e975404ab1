// The C ABI: ball; probe lighting, response and exposure cycles (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"

extern "C" {

PT_API void pt_ball_options_defaults(pt_ball_options* o) {
    if (!o) return;
    const pt::BallOptions d;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    o->up[0] = d.up[0], o->up[1] = d.up[1], o->up[2] = d.up[2];
    o->env_height = d.env_height;
    o->reflectance = d.reflectance;
    o->threads = d.threads;
}

PT_API pt_status pt_ball_process(const char* const* images, size_t image_count, const char* const* back_images,
                                 size_t back_count, const pt_ball_options* options, const char* out_dir,
                                 pt_progress_fn progress, void* user, pt_ball_report* report,
                                 pt_ball_image_report* image_reports, size_t image_report_capacity) {
    return guarded([&] {
        need(images, "images");
        need(out_dir, "out_dir");
        if (back_count) need(back_images, "back_images");
        if (report) need_struct(report, "report");
        const size_t total = image_count + back_count;
        if (image_reports) need_capacity(total, image_report_capacity, "image_reports", "reports");
        const pt_ball_options o = options_or_defaults(options, pt_ball_options_defaults);
        pt::BallOptions b;
        for (size_t i = 0; i < image_count; ++i) {
            need(images[i], "images[i]");
            b.images.emplace_back(images[i]);
        }
        for (size_t i = 0; i < back_count; ++i) {
            need(back_images[i], "back_images[i]");
            b.back_images.emplace_back(back_images[i]);
        }
        if (o.exposure_count) need(o.exposures_s, "options.exposures_s");
        b.exposures_s.assign(o.exposures_s, o.exposures_s + o.exposure_count);
        if (o.circle_count) need(o.circles, "options.circles");
        for (size_t i = 0; i < o.circle_count; ++i) b.circles.push_back({o.circles[3 * i], o.circles[3 * i + 1], o.circles[3 * i + 2]});
        if (o.camera_path) b.camera_path = o.camera_path;
        b.fov_deg = o.fov_deg;
        if (o.response) b.response = o.response;
        b.rotate_deg = o.rotate_deg;
        b.up = pt::Vec3(o.up[0], o.up[1], o.up[2]);
        b.env_height = o.env_height;
        b.reflectance = o.reflectance;
        b.threads = o.threads;
        b.progress = [&](double f, const char* stage) { return !progress || progress(user, f, stage) == 0; };
        const pt::BallReport r = pt::process_ball(b, out_dir);
        if (image_reports)
            copy_items_out(r.images, image_reports, image_report_capacity, nullptr, "image_reports", "reports", SizeQuery::none,
                           [](const pt::BallImageReport& s, size_t) {
                pt_ball_image_report d;
                std::memset(&d, 0, sizeof d);
                d.set = s.set;
                d.width = s.width;
                d.height = s.height;
                d.used = s.used ? 1 : 0;
                d.centre_px[0] = s.fit.centre_px.x;
                d.centre_px[1] = s.fit.centre_px.y;
                d.radius_px = s.fit.radius_px;
                d.rim_rms_px = s.fit.rim_rms_px;
                d.rim_edges = s.fit.edges;
                d.rim_inliers = s.fit.inliers;
                d.exposure_s = s.exposure_s;
                d.gain = s.gain;
                d.angular_radius_deg = s.camera == "far camera" ? 0 : pt::rad2deg(s.fit.angular_radius_rad);
                copy_text(s.camera, d.camera);
                copy_text(s.exposure_source, d.exposure_source);
                copy_text(s.why, d.why);
                return d;
            });
        if (!report) return;
        pt_ball_report out{};
        out.struct_size = sizeof out;
        out.image_count = static_cast<int32_t>(r.images.size());
        out.perspective = r.mapping == "perspective" ? 1 : r.mapping.rfind("far", 0) == 0 ? 0 : 2;
        copy_text(r.mapping, out.mapping);
        copy_text(r.response_source, out.response_source);
        copy_text(r.blind_spot, out.blind_spot);
        out.coverage = r.coverage;
        out.clipped_texels = r.clipped_texels;
        out.clipped_solid_angle_sr = r.clipped_solid_angle_sr;
        out.back_used = r.blind_spot.rfind("filled", 0) == 0 ? 1 : 0;
        for (int i = 0; i < 9; ++i) out.back_rotation[i] = r.back_rotation.val[i];
        out.back_alignment_residual = r.back_alignment_residual;
        for (int i = 0; i < 3; ++i) out.dominant_direction[i] = r.dominant_direction[i];
        out.light_count = r.light_count;
        copy_out(out, report, "report");
    });
}

/* ---------------------------------------------------------------- probe lighting */

PT_API pt_status pt_probe_lighting(const pt_probe* probe, pt_light* lights_out, size_t capacity, size_t* count_out,
                                   double sh9_out[27], double ambient_sh9_out[27]) {
    return guarded([&] {
        need(count_out, "count_out");
        const pt::LightingFrame& l = probe_lighting(probe);
        write_lights(l.lights, lights_out, capacity, count_out, SizeQuery::count_needed);  // first: it is the check
        for (int k = 0; k < 9; ++k)
            for (int c = 0; c < 3; ++c) {
                if (sh9_out) sh9_out[3 * k + c] = l.sh9[k][c];
                if (ambient_sh9_out) ambient_sh9_out[3 * k + c] = l.ambient_sh9[k][c];
            }
    });
}

PT_API pt_status pt_probe_write_lighting_json(const pt_probe* probe, const char* path) {
    return guarded([&] {
        need(path, "path");
        pt::write_lighting_json(probe_lighting(probe), path);
    });
}

PT_API pt_status pt_probe_append_lighting_jsonl(const pt_probe* probe, const char* path, double timestamp_s) {
    return guarded([&] {
        need(path, "path");
        pt::append_lighting_jsonl(probe_lighting(probe), timestamp_s, path);
    });
}

/* ---------------------------------------------------------------- host helpers */

/* ---- two spheres */

PT_API pt_status pt_rig_load_second_sphere(const char* path, pt_second_sphere* out) {
    return guarded([&] {
        need(path, "path");
        need_struct(out, "out");
        copy_optional_out(pt::load_rig(path).second_sphere, second_sphere_of, out, "out");
    });
}

PT_API pt_status pt_rig_save_second_sphere(const char* path, const pt_second_sphere* second) {
    return guarded([&] {
        need(path, "path");
        pt::Rig rig = pt::load_rig(path);
        rig.second_sphere = to_second_sphere(second);
        pt::save_rig(rig, path);
    });
}

PT_API pt_status pt_probe_set_second_sphere(pt_probe* probe, const pt_second_sphere* second) {
    return guarded([&] {
        need(probe, "probe");
        probe->probe.set_second_sphere(to_second_sphere(second));
    });
}

PT_API pt_status pt_probe_lights_near_field(const pt_probe* probe, pt_light_near_field* out, size_t capacity,
                                            size_t* count_out) {
    return guarded([&] {
        need(count_out, "count_out");
        write_lights_near_field(probe_lighting(probe).lights, out, capacity, count_out);
    });
}

}  // extern "C"
