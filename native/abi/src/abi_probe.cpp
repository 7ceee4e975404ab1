// The C ABI: the probe, its brackets and exposure control (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"

extern "C" {

PT_API const char* pt_probe_state_name(pt_probe_state state) {
    const int32_t value = enum_value(state);
    if (value < PT_PROBE_TRACKING || value > PT_PROBE_SPHERE_MISPLACED) return "unknown";
    return pt::probe_state_name(static_cast<pt::ProbeState>(value));
}

PT_API void pt_probe_options_defaults(pt_probe_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::ProbeOptions d;
    o->env_height = d.env_height;
    o->response = {static_cast<pt_response_kind>(d.response.kind), d.response.gamma};
    o->min_cos_incidence = d.min_cos_incidence;
    o->threads = d.threads;
    o->half_life_frames = d.accumulator.half_life_frames;
    o->refresh_median_change = d.accumulator.refresh_median_change;
    o->refresh_energy_change = d.accumulator.refresh_energy_change;
    o->refresh_frames = d.accumulator.refresh_frames;
    o->max_edge_width_px = d.max_edge_width_px;
    o->max_dark_fraction = d.max_dark_fraction;
    o->dark_code = d.dark_code;
    o->max_bright_fraction = d.max_bright_fraction;
    o->bright_code = d.bright_code;
    o->min_pattern_match = d.min_pattern_match;
    o->refine_sphere = d.refine_sphere ? 1 : 0;
    o->response_path = nullptr;
    o->check_exposure = d.check_exposure ? 1 : 0;
    o->hdr_weighting = d.hdr_weighting ? 1 : 0;
    o->lighting = d.lighting ? 1 : 0;
    o->light_method = static_cast<int32_t>(d.lights.method);
    o->bracket_hold_frames = d.bracket_hold_frames;
    o->bracket = static_cast<int32_t>(d.bracket);
    o->min_usable_fraction = d.min_usable_fraction;
    o->auto_exposure = d.auto_exposure ? 1 : 0;
}

PT_API pt_status pt_probe_create(const pt_camera* camera, const pt_rig* rig, const pt_probe_options* options, pt_probe** out) {
    return guarded([&] {
        need(camera, "camera");
        need_struct(rig, "rig");
        need(out, "out");
        const pt::ProbeOptions p = to_probe_options(options);
        *out = new pt_probe{pt::Probe(camera->model, to_rig(read_struct(rig, pt_rig_defaults)), p)};
    });
}

PT_API void pt_probe_destroy(pt_probe* probe) { delete probe; }

PT_API pt_status pt_probe_process(pt_probe* probe, const pt_image* frame, double timestamp_s, double exposure_s, double gain,
                                  pt_probe_result* out) {
    return guarded([&] {
        need(probe, "probe");
        need(frame, "frame");
        need_struct(out, "out");
        const pt::ProbeResult res = probe->probe.process(frame->mat, timestamp_s, exposure_s, gain);
        probe->last = res;
        probe->last_exposure_s = exposure_s;
        copy_out(to_probe_result(res), out, "out");
    });
}

PT_API pt_status pt_probe_environment(const pt_probe* probe, pt_image** env_out) {
    return guarded([&] {
        need(probe, "probe");
        need(env_out, "env_out");
        *env_out = new pt_image{probe->probe.environment()};
    });
}

PT_API pt_status pt_probe_confidence(const pt_probe* probe, pt_image** confidence_out) {
    return guarded([&] {
        need(probe, "probe");
        need(confidence_out, "confidence_out");
        *confidence_out = new pt_image{probe->probe.confidence()};
    });
}

PT_API pt_status pt_probe_sphere_map(const pt_probe* probe, int32_t size, pt_image** map_out) {
    return guarded([&] {
        need(probe, "probe");
        need(map_out, "map_out");
        if (!probe->probe.has_map()) pt::fail(pt::Status::NotFound, "probe: no good frame yet, no map to view");
        *map_out = new pt_image{probe->probe.view_sphere_map(size)};
    });
}

PT_API pt_status pt_probe_reset(pt_probe* probe) {
    return guarded([&] {
        need(probe, "probe");
        probe->probe.reset();
    });
}

/* ---------------------------------------------------------------- sources */

PT_API void pt_source_options_defaults(pt_source_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    o->exposure_s = 0;
    o->gain = -1;
    o->fps = 30;
    o->studio_camera = nullptr;
    pt_rig_defaults(&o->studio_rig);
    o->studio_frame_count = pt::SequenceOptions().frame_count;
    o->studio_loop = 0;
    o->threaded = 1;
    o->studio_second_sphere.struct_size = sizeof o->studio_second_sphere;  // present 0: one ball
}

PT_API pt_status pt_source_open(const char* spec, const pt_source_options* options, pt_source** out) {
    return guarded([&] {
        need(out, "out");
        auto handle = std::make_unique<pt_source>();
        handle->source = open_source_spec(spec, options, nullptr, &handle->threaded);
        *out = handle.release();
    });
}

PT_API pt_status pt_source_read(pt_source* source, pt_image** frame_out, pt_frame_info* info) {
    return guarded([&] {
        need(source, "source");
        need(frame_out, "frame_out");
        if (info) need_struct(info, "info");
        pt::Frame f;
        if (!source->source->read(f)) {
            *frame_out = nullptr;
            return;
        }
        auto frame = std::make_unique<pt_image>(pt_image{std::move(f.image)});
        if (info) {
            pt_frame_info i;
            std::memset(&i, 0, sizeof i);
            i.struct_size = sizeof i;
            i.index = f.index;
            i.timestamp_s = f.timestamp_s;
            i.exposure_s = f.exposure_s;
            i.gain = f.gain;
            i.has_truth = f.truth_T_cm.has_value();
            if (f.truth_T_cm) from_pose(*f.truth_T_cm, &i.truth_T_cm);
            copy_out(i, info, "info");
        }
        *frame_out = frame.release();
    });
}

PT_API pt_status pt_source_response(const pt_source* source, pt_response* out, int32_t* known) {
    return guarded([&] {
        need(source, "source");
        need(out, "out");
        need(known, "known");
        const auto r = source->source->response();
        if (r) copy_out(pt_response{static_cast<pt_response_kind>(r->kind), r->gamma}, out, "out");
        *known = r.has_value();
    });
}

PT_API pt_status pt_source_dropped(const pt_source* source, int64_t* out) {
    return guarded([&] {
        need(source, "source");
        need(out, "out");
        *out = source->threaded ? source->threaded->dropped() : 0;
    });
}

PT_API void pt_source_close(pt_source* source) { delete source; }

/* ---------------------------------------------------------------- probe brackets and exposure control */

PT_API pt_status pt_probe_flush(pt_probe* probe, int32_t* merged_out) {
    return guarded([&] {
        need(probe, "probe");
        const int merged = probe->probe.flush();
        if (merged_out) *merged_out = merged;
    });
}

PT_API pt_status pt_source_set_exposure(pt_source* source, double exposure_s, int32_t* applied) {
    return guarded([&] {
        need(source, "source");
        need(applied, "applied");
        pt::require(exposure_s > 0 && std::isfinite(exposure_s), "exposure_s: must be > 0 seconds");
        *applied = source->source->set_exposure(exposure_s) ? 1 : 0;
    });
}

/* ---------------------------------------------------------------- live probe */

}  // extern "C"
