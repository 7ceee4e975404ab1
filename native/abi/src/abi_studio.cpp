// The C ABI: the synthetic studio (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"

extern "C" {

PT_API void pt_studio_options_defaults(pt_studio_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::StudioOptions d;
    o->hdri_path = nullptr;
    o->env_rotation_deg = d.env_rotation_deg;
    o->env_scale = d.env_scale;
    pt_rig_defaults(&o->rig);
    for (int i = 0; i < 3; ++i) o->table_albedo[i] = d.table_albedo[i];
    o->table_half_extent_m = d.table_half_extent_m;
    o->gain = d.gain;
    o->response = {static_cast<pt_response_kind>(d.response.kind), d.response.gamma};
    o->noise_sigma = d.noise_sigma;
    o->shot_noise = d.shot_noise;
    o->supersampling = d.supersampling;
    o->threads = d.threads;
    o->mirror_reflects_table = d.mirror_reflects_table ? 1 : 0;
    o->support = static_cast<int32_t>(d.support);
    o->support_radius_m = d.support_radius_m;
    for (int i = 0; i < 3; ++i) o->support_albedo[i] = d.support_albedo[i];
    o->camera_body = d.camera_body ? 1 : 0;
    o->vignetting = d.vignetting;
    o->chromatic_aberration = d.chromatic_aberration;
    o->white_balance_drift = d.white_balance_drift;
    o->white_balance_period_frames = d.white_balance_period_frames;
    o->motion_blur = d.motion_blur ? 1 : 0;
    o->lens_blur_px = d.lens_blur_px;
}

PT_API pt_status pt_studio_create(const pt_studio_options* options, const pt_camera* camera, pt_studio** out) {
    return guarded([&] {
        need_struct(options, "options");
        need(camera, "camera");
        need(out, "out");
        const pt_studio_options o = read_struct(options, pt_studio_options_defaults);
        need(o.hdri_path, "options.hdri_path");
        pt::StudioOptions s;
        s.hdri_path = o.hdri_path;
        s.env_rotation_deg = o.env_rotation_deg;
        s.env_scale = o.env_scale;
        s.rig = to_rig(o.rig);
        s.table_albedo = pt::Vec3(o.table_albedo[0], o.table_albedo[1], o.table_albedo[2]);
        s.table_half_extent_m = o.table_half_extent_m;
        s.gain = o.gain;
        s.response = to_response(o.response);
        s.noise_sigma = o.noise_sigma;
        s.shot_noise = o.shot_noise;
        s.supersampling = o.supersampling;
        s.threads = o.threads;
        s.mirror_reflects_table = o.mirror_reflects_table != 0;
        pt::require(o.support >= PT_SUPPORT_NONE && o.support <= PT_SUPPORT_RING, "options.support: must be PT_SUPPORT_NONE, _POST or _RING");
        s.support = static_cast<pt::Support>(o.support);
        s.support_radius_m = o.support_radius_m;
        s.support_albedo = pt::Vec3(o.support_albedo[0], o.support_albedo[1], o.support_albedo[2]);
        s.camera_body = o.camera_body != 0;
        s.vignetting = o.vignetting;
        s.chromatic_aberration = o.chromatic_aberration;
        s.white_balance_drift = o.white_balance_drift;
        s.white_balance_period_frames = o.white_balance_period_frames;
        s.motion_blur = o.motion_blur != 0;
        s.lens_blur_px = o.lens_blur_px;
        *out = new pt_studio{pt::Studio(s, camera->model)};
    });
}

PT_API void pt_studio_destroy(pt_studio* studio) { delete studio; }

PT_API pt_status pt_studio_render(const pt_studio* studio, const pt_pose* T_cm, double exposure_s, uint64_t seed, pt_image** frame_out) {
    return guarded([&] {
        need(studio, "studio");
        need(frame_out, "frame_out");
        const pt::Pose pose = to_pose(T_cm);
        *frame_out = new pt_image{studio->studio.render(pose, exposure_s, seed)};
    });
}

PT_API pt_status pt_studio_truth_environment(const pt_studio* studio, int32_t height, pt_image** env_out) {
    return guarded([&] {
        need(studio, "studio");
        need(env_out, "env_out");
        *env_out = new pt_image{studio->studio.truth_environment(height)};
    });
}

PT_API pt_status pt_studio_dominant_light(const pt_studio* studio, double direction[3], double irradiance[3]) {
    return guarded([&] {
        need(studio, "studio");
        const pt::DominantLight l = studio->studio.dominant_light();
        for (int i = 0; i < 3; ++i) {
            if (direction) direction[i] = l.direction[i];
            if (irradiance) irradiance[i] = l.irradiance[i];
        }
    });
}

PT_API pt_status pt_studio_create_two_spheres(const pt_studio_options* options, const pt_camera* camera,
                                              const pt_second_sphere* second_sphere, const pt_point_light* lights,
                                              size_t light_count, pt_studio** out) {
    return guarded([&] {
        need(out, "out");
        if (light_count) need(lights, "lights");
        // The plain studio's options as pt_studio_create reads them, then the scene's content.
        pt_studio* plain = nullptr;
        if (const pt_status st = pt_studio_create(options, camera, &plain); st != PT_OK)
            pt::fail(static_cast<pt::Status>(st), pt_abi::g_last_error);
        pt::StudioOptions s = plain->studio.options();
        delete plain;
        if (second_sphere) s.rig.second_sphere = to_second_sphere(second_sphere);
        for (size_t i = 0; i < light_count; ++i) {
            pt::PointLight l;
            l.position_m = pt::Vec3(lights[i].position_m[0], lights[i].position_m[1], lights[i].position_m[2]);
            l.radius_m = lights[i].radius_m;
            l.radiance = pt::Vec3(lights[i].radiance[0], lights[i].radiance[1], lights[i].radiance[2]);
            s.point_lights.push_back(l);
        }
        *out = new pt_studio{pt::Studio(s, camera->model)};
    });
}

PT_API pt_status pt_point_light_parse(const char* text, const char* name, pt_point_light* out) {
    return guarded([&] {
        need(text, "text");
        need(name, "name");
        need(out, "out");
        const pt::PointLight l = pt::parse_point_light(name, text);
        pt_point_light p{};
        for (int i = 0; i < 3; ++i) {
            p.position_m[i] = l.position_m[i];
            p.radiance[i] = l.radiance[i];
        }
        p.radius_m = l.radius_m;
        *out = p;
    });
}

PT_API void pt_sequence_options_defaults(pt_sequence_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::SequenceOptions d;
    o->frame_count = d.frame_count;
    o->fps = d.fps;
    o->exposure_count = 0;  // 0: the studio's suggested exposure
    o->orbit_radius_m = d.orbit_radius_m;
    o->orbit_height_m = d.orbit_height_m;
    o->orbit_start_deg = d.orbit_start_deg;
    o->orbit_sweep_deg = d.orbit_sweep_deg;
    o->seed = d.seed;
    o->truth_env_height = d.truth_env_height;
    o->jpeg_quality = d.jpeg_quality;
}

PT_API pt_status pt_studio_write_sequence(const pt_studio* studio, const pt_sequence_options* options, const char* out_dir,
                                          pt_progress_fn progress, void* user) {
    return guarded([&] {
        need(studio, "studio");
        need_struct(options, "options");
        need(out_dir, "out_dir");
        const pt::SequenceOptions s = to_sequence_options(read_struct(options, pt_sequence_options_defaults));
        pt::write_sequence(studio->studio, s, out_dir, [&](double f, const char* stage) {
            return !progress || progress(user, f, stage) == 0;
        });
    });
}

/* ---------------------------------------------------------------- unwrap and lighting */

}  // extern "C"
