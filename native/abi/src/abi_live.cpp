// The C ABI: the live probe (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"

extern "C" {

PT_API void pt_live_options_defaults(pt_live_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::LiveProbeOptions d;
    o->sh_order = d.sh_order;
    o->ggx_count = static_cast<int32_t>(d.ggx_roughness.size());
    for (size_t i = 0; i < d.ggx_roughness.size(); ++i) o->ggx_roughness[i] = d.ggx_roughness[i];
    o->irradiance_height = d.irradiance_height;
    o->use_source_response = d.source_response ? 1 : 0;
    o->max_frames = d.max_frames;
    o->frames_jsonl_path = nullptr;
    o->scene_jsonl_path = nullptr;
}

}  // extern "C"

namespace {

// pt_live_probe_create(_two_spheres): `second` NULL for one ball.
void create_live_probe(const pt_camera* camera, const pt_rig* rig, const pt_second_sphere* second,
                       const pt_probe_options* probe_options, const pt_live_options* live_options, pt_live_probe** out) {
    need(camera, "camera");
    need_struct(rig, "rig");
    need(out, "out");
    const pt::ProbeOptions p = to_probe_options(probe_options);
    const pt::LiveProbeOptions l = to_live_options(live_options);
    pt::Rig r = to_rig(read_struct(rig, pt_rig_defaults));
    if (second) r.second_sphere = to_second_sphere(second);
    r.validate("rig");
    auto handle = std::make_unique<pt_live_probe>();
    handle->live = std::make_unique<pt::LiveProbe>(camera->model, r, p, l);
    *out = handle.release();
}

}  // namespace

extern "C" {

PT_API pt_status pt_live_probe_open(const char* spec, const pt_source_options* source_options, const pt_camera* camera,
                                    const pt_rig* rig, const pt_probe_options* probe_options,
                                    const pt_live_options* live_options, pt_live_probe** out) {
    return guarded([&] { *out = open_live_probe(spec, source_options, camera, rig, nullptr, nullptr, probe_options, live_options, out); });
}

PT_API pt_status pt_live_probe_create(const pt_camera* camera, const pt_rig* rig, const pt_probe_options* probe_options,
                                      const pt_live_options* live_options, pt_live_probe** out) {
    return guarded([&] { create_live_probe(camera, rig, nullptr, probe_options, live_options, out); });
}

PT_API pt_status pt_live_probe_push(pt_live_probe* probe, const void* pixels, int32_t width, int32_t height, size_t stride_bytes,
                                    pt_push_format format, double exposure_s, double gain, double timestamp_s) {
    return guarded([&] {
        need(probe, "probe");
        probe->live->push(static_cast<const uint8_t*>(pixels), width, height, stride_bytes, static_cast<pt::PushFormat>(enum_value(format)),
                          exposure_s, gain, timestamp_s);
    });
}

PT_API pt_status pt_live_probe_stats(const pt_live_probe* probe, pt_live_stats* out) {
    return guarded([&] {
        need(probe, "probe");
        need_struct(out, "out");
        pt_live_stats st;
        std::memset(&st, 0, sizeof st);
        st.struct_size = sizeof st;
        st.state = static_cast<pt_live_state>(probe->live->state());
        const pt::LiveCounters c = probe->live->counters();
        st.received = c.received;
        st.processed = c.processed;
        st.dropped = c.dropped;
        copy_text(probe->live->error(), st.error);
        copy_out(st, out, "out");
    });
}

PT_API pt_status pt_live_probe_wait(const pt_live_probe* probe, int64_t after_sequence, double timeout_s, pt_snapshot** out) {
    return guarded([&] {
        need(probe, "probe");
        need(out, "out");
        pt::require(std::isfinite(timeout_s) && timeout_s >= 0, "timeout_s: must be >= 0");
        auto s = probe->live->wait_newer(after_sequence, timeout_s);
        *out = s ? new pt_snapshot{std::move(s)} : nullptr;
    });
}

PT_API void pt_live_probe_stop(pt_live_probe* probe) {
    if (probe) probe->live->stop();
}

PT_API void pt_live_probe_destroy(pt_live_probe* probe) { delete probe; }

PT_API pt_status pt_snapshot_info_get(const pt_snapshot* snapshot, pt_snapshot_info* out) {
    return guarded([&] {
        const pt::LiveSnapshot& s = snapshot_of(snapshot);
        need_struct(out, "out");
        auto i = std::make_unique<pt_snapshot_info>();
        std::memset(i.get(), 0, sizeof *i);
        i->struct_size = sizeof *i;
        i->sequence = s.sequence;
        i->frame_index = s.frame_info.index;
        i->exposure_s = s.frame_info.exposure_s;
        i->gain = s.frame_info.gain;
        i->has_truth = s.frame_info.truth_T_cm.has_value();
        if (s.frame_info.truth_T_cm) from_pose(*s.frame_info.truth_T_cm, &i->truth_T_cm);
        copy_text(s.reason, i->reason);
        i->has_map = s.has_map;
        i->env_width = s.environment.cols;
        i->env_height = s.environment.rows;
        i->sh_order = s.has_map ? s.sh.order : 0;
        i->has_lighting = s.has_lighting;
        i->light_count = static_cast<int32_t>(s.lighting.lights.size());
        i->clipped_fraction = s.clipped_fraction;
        i->ggx_count = static_cast<int32_t>(s.ggx_levels.size());
        i->irradiance_height = s.irradiance.rows;
        i->derive_ms = s.derive_ms;
        i->map_sequence = s.map_sequence;
        i->received = s.counters.received;
        i->processed = s.counters.processed;
        i->dropped = s.counters.dropped;
        i->result = to_probe_result(s.result);
        copy_out(*i, out, "out");
    });
}

PT_API pt_status pt_snapshot_maps(const pt_snapshot* snapshot, float* rgb, size_t rgb_capacity, float* confidence,
                                  size_t confidence_capacity) {
    return guarded([&] {
        const pt::LiveSnapshot& s = snapshot_of(snapshot);
        if (!s.has_map) pt::fail(pt::Status::NotFound, "snapshot: no frame went into the map yet");
        // Both capacities checked before either buffer is written.
        if (rgb) need_capacity(s.environment.total() * s.environment.channels(), rgb_capacity, "rgb", "floats");
        if (confidence) need_capacity(s.confidence.total() * s.confidence.channels(), confidence_capacity, "confidence", "floats");
        if (rgb) copy_floats(s.environment, rgb, rgb_capacity, "rgb");
        if (confidence) copy_floats(s.confidence, confidence, confidence_capacity, "confidence");
    });
}

PT_API pt_status pt_snapshot_sh(const pt_snapshot* snapshot, double* coeffs, size_t capacity, double sh9_out[27],
                                double ambient_sh9_out[27]) {
    return guarded([&] {
        const pt::LiveSnapshot& s = snapshot_of(snapshot);
        if (!s.has_map) pt::fail(pt::Status::NotFound, "snapshot: no frame went into the map yet");
        if (coeffs) need_capacity(3 * s.sh.c.size(), capacity, "coeffs", "doubles");
        if ((sh9_out || ambient_sh9_out) && !s.has_lighting)
            pt::fail(pt::Status::NotFound, "snapshot: no lighting (lighting is off)");
        if (coeffs)
            for (size_t k = 0; k < s.sh.c.size(); ++k)
                for (int c = 0; c < 3; ++c) coeffs[3 * k + c] = s.sh.c[k][c];
        for (int k = 0; k < 9; ++k)
            for (int c = 0; c < 3; ++c) {
                if (sh9_out) sh9_out[3 * k + c] = s.lighting.sh9[k][c];
                if (ambient_sh9_out) ambient_sh9_out[3 * k + c] = s.lighting.ambient_sh9[k][c];
            }
    });
}

PT_API pt_status pt_snapshot_lights(const pt_snapshot* snapshot, pt_light* lights_out, size_t capacity, size_t* count_out) {
    return guarded([&] {
        const pt::LiveSnapshot& s = snapshot_of(snapshot);
        need(count_out, "count_out");
        write_lights(s.lighting.lights, lights_out, capacity, count_out);
    });
}

PT_API pt_status pt_snapshot_irradiance(const pt_snapshot* snapshot, float* rgb, size_t capacity) {
    return guarded([&] {
        const pt::LiveSnapshot& s = snapshot_of(snapshot);
        need(rgb, "rgb");
        if (s.irradiance.empty()) pt::fail(pt::Status::NotFound, "snapshot: no irradiance map (no map yet, or irradiance_height 0)");
        copy_floats(s.irradiance, rgb, capacity, "rgb");
    });
}

PT_API pt_status pt_snapshot_ggx_level(const pt_snapshot* snapshot, size_t level, double* roughness_out, int32_t* height_out,
                                       float* rgb, size_t capacity) {
    return guarded([&] {
        const pt::LiveSnapshot& s = snapshot_of(snapshot);
        pt::require(level < s.ggx_levels.size(), "level: the snapshot has " + std::to_string(s.ggx_levels.size()) + " GGX levels");
        if (rgb) copy_floats(s.ggx_levels[level], rgb, capacity, "rgb");
        if (roughness_out) *roughness_out = s.ggx_roughness[level];
        if (height_out) *height_out = s.ggx_levels[level].rows;
    });
}

PT_API pt_status pt_snapshot_write_lighting_json(const pt_snapshot* snapshot, const char* path) {
    return guarded([&] {
        const pt::LiveSnapshot& s = snapshot_of(snapshot);
        need(path, "path");
        if (!s.has_lighting) pt::fail(pt::Status::NotFound, "snapshot: no lighting yet (no frame went into the map, or lighting is off)");
        pt::write_lighting_json(s.lighting, path);
    });
}

PT_API void pt_snapshot_release(pt_snapshot* snapshot) { delete snapshot; }

/* ---- two spheres: the live probe */

PT_API pt_status pt_live_probe_open_two_spheres(const char* spec, const pt_source_options* source_options, const pt_camera* camera,
                                                const pt_rig* rig, const pt_second_sphere* second,
                                                const pt_probe_options* probe_options, const pt_live_options* live_options,
                                                pt_live_probe** out) {
    return guarded([&] { *out = open_live_probe(spec, source_options, camera, rig, second, nullptr, probe_options, live_options, out); });
}

PT_API pt_status pt_live_probe_create_two_spheres(const pt_camera* camera, const pt_rig* rig, const pt_second_sphere* second,
                                                  const pt_probe_options* probe_options, const pt_live_options* live_options,
                                                  pt_live_probe** out) {
    return guarded([&] { create_live_probe(camera, rig, second, probe_options, live_options, out); });
}

PT_API pt_status pt_snapshot_lights_near_field(const pt_snapshot* snapshot, pt_light_near_field* out, size_t capacity,
                                               size_t* count_out) {
    return guarded([&] { write_lights_near_field(snapshot_of(snapshot).lighting.lights, out, capacity, count_out); });
}

/* ---------------------------------------------------------------- lighting */

}  // extern "C"
