// The C ABI: lighting (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"

namespace {

// What lighting.json and lighting.jsonl hold, from the caller's arrays.
pt::LightingFrame lighting_frame(const double sh9[27], const double ambient_sh9[27], const pt_light* lights, size_t count) {
    pt::LightingFrame f;
    f.sh9 = to_sh9(sh9, "sh9");
    f.ambient_sh9 = to_sh9(ambient_sh9, "ambient_sh9");
    f.lights = to_lights(lights, count);
    return f;
}

}  // namespace

extern "C" {

PT_API void pt_light_options_defaults(pt_light_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::LightOptions d;
    o->method = static_cast<pt_light_method>(d.method);
    o->max_lights = d.max_lights;
    o->paper_height = d.paper_height;
    o->paper_threshold = d.paper_threshold;
    o->median_cut_levels = d.median_cut_levels;
    o->min_share = d.min_share;
    o->region_fraction = d.region_fraction;
    o->max_radius_deg = d.max_radius_deg;
    o->clip_threshold = d.clip_threshold;
}

PT_API pt_status pt_extract_lights(const pt_image* env, const pt_image* clip_mask, const pt_image* weights, const pt_light_options* options,
                                   pt_light* lights_out, size_t capacity, size_t* count_out, double ambient_sh9_out[27]) {
    return guarded([&] {
        const cv::Mat& e = env_of(env);
        need_struct(options, "options");
        need(count_out, "count_out");
        const pt_light_options o = read_struct(options, pt_light_options_defaults);
        const int32_t method = enum_value(o.method);
        pt::require(method >= PT_LIGHT_METHOD_PAPER && method <= PT_LIGHT_METHOD_ADAPTIVE, "options.method: unknown");
        pt::LightOptions l;
        l.method = static_cast<pt::LightMethod>(method);
        l.max_lights = o.max_lights;
        l.paper_height = o.paper_height;
        l.paper_threshold = o.paper_threshold;
        l.median_cut_levels = o.median_cut_levels;
        l.min_share = o.min_share;
        l.region_fraction = o.region_fraction;
        l.max_radius_deg = o.max_radius_deg;
        l.clip_threshold = o.clip_threshold;
        if (clip_mask) l.clip_mask = clip_mask->mat;
        if (weights) l.weights = weights->mat;
        const pt::LightExtraction x = pt::extract_lights(e, l);
        write_lights(x.lights, lights_out, capacity, count_out);
        if (ambient_sh9_out)
            for (int k = 0; k < 9; ++k)
                for (int c = 0; c < 3; ++c) ambient_sh9_out[3 * k + c] = x.ambient_sh9[k][c];
    });
}

PT_API void pt_light_tracker_options_defaults(pt_light_tracker_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::TrackerOptions d;
    o->match_deg = d.match_deg;
    o->smoothing = d.smoothing;
    o->appear_frames = d.appear_frames;
    o->vanish_frames = d.vanish_frames;
}

PT_API pt_status pt_light_tracker_create(const pt_light_tracker_options* options, pt_light_tracker** out) {
    return guarded([&] {
        need_struct(options, "options");
        need(out, "out");
        const pt_light_tracker_options o = read_struct(options, pt_light_tracker_options_defaults);
        pt::TrackerOptions t;
        t.match_deg = o.match_deg;
        t.smoothing = o.smoothing;
        t.appear_frames = o.appear_frames;
        t.vanish_frames = o.vanish_frames;
        *out = new pt_light_tracker{pt::LightTracker(t)};
    });
}

PT_API void pt_light_tracker_destroy(pt_light_tracker* tracker) { delete tracker; }

PT_API pt_status pt_light_tracker_update(pt_light_tracker* tracker, const pt_light* detections, size_t count, pt_light* lights_out,
                                         size_t capacity, size_t* count_out) {
    return guarded([&] {
        need(tracker, "tracker");
        need(count_out, "count_out");
        const std::vector<pt::Light> in = to_lights(detections, count);
        // Check the capacity on a copy, so that a failed call leaves the tracker as it was.
        pt::LightTracker next = tracker->tracker;
        const std::vector<pt::Light> out = next.update(in);
        write_lights(out, lights_out, capacity, count_out);
        tracker->tracker = std::move(next);
    });
}

PT_API pt_status pt_lighting_write_json(const char* path, const double sh9[27], const double ambient_sh9[27], const pt_light* lights,
                                        size_t count) {
    return guarded([&] {
        need(path, "path");
        pt::write_lighting_json(lighting_frame(sh9, ambient_sh9, lights, count), path);
    });
}

PT_API pt_status pt_lighting_append_jsonl(const char* path, double timestamp_s, const double sh9[27], const double ambient_sh9[27],
                                          const pt_light* lights, size_t count) {
    return guarded([&] {
        need(path, "path");
        pt::append_lighting_jsonl(lighting_frame(sh9, ambient_sh9, lights, count), timestamp_s, path);
    });
}

PT_API pt_status pt_lighting_ar_estimate(const double ambient_sh9[27], const pt_light* main_light, float sh_out[27], double direction_out[3],
                                         double intensity_out[3]) {
    return guarded([&] {
        need(sh_out, "sh_out");
        need(direction_out, "direction_out");
        need(intensity_out, "intensity_out");
        pt::LightingFrame f;
        f.ambient_sh9 = to_sh9(ambient_sh9, "ambient_sh9");
        if (main_light) f.lights.push_back(to_light(*main_light, 0));
        const pt::ArLightEstimate ar = pt::ar_light_estimate(f);
        for (int i = 0; i < 27; ++i) sh_out[i] = ar.sh[i];
        for (int c = 0; c < 3; ++c) direction_out[c] = ar.main_light_direction[c], intensity_out[c] = ar.main_light_intensity[c];
    });
}

PT_API pt_status pt_irradiance_map(const pt_image* env, int32_t order, int32_t height, pt_image** out) {
    return guarded([&] {
        const cv::Mat& e = env_of(env);
        need(out, "out");
        pt::require(order >= 0 && order <= pt::kMaxShOrder, "order: must be 0..8");
        pt::require(height >= 1 && height <= 8192, "height: must be 1..8192");
        *out = new pt_image{pt::irradiance_sh(e, order, height)};
    });
}

PT_API pt_status pt_prefilter_chain_create(int32_t env_height, pt_lobe_kind kind, const double* parameters, size_t count,
                                           pt_prefilter_chain** out) {
    return guarded([&] {
        need(parameters, "parameters");
        need(out, "out");
        pt::require(count >= 1 && count <= 32, "count: must be 1..32");
        pt::require(enum_value(kind) == PT_LOBE_PHONG || enum_value(kind) == PT_LOBE_GGX, "kind: unknown");
        pt::require(env_height >= 4 && env_height <= 4096, "env_height: must be a power of two in 4..4096");
        std::vector<pt::Lobe> lobes;
        for (size_t i = 0; i < count; ++i) {
            const double p = parameters[i];
            const std::string name = "parameters[" + std::to_string(i) + "]";
            if (kind == PT_LOBE_PHONG) pt::require(std::isfinite(p) && p >= 0 && p <= 1e5, name + ": shininess must be in 0..1e5");
            else pt::require(p > 0 && p <= 1, name + ": roughness must be in (0, 1]");
            lobes.push_back(kind == PT_LOBE_PHONG ? pt::phong_lobe(p) : pt::ggx_lobe(p));
        }
        *out = new pt_prefilter_chain{pt::PrefilterChain(env_height, lobes)};
    });
}

PT_API void pt_prefilter_chain_destroy(pt_prefilter_chain* chain) { delete chain; }

PT_API pt_status pt_prefilter_chain_level_height(const pt_prefilter_chain* chain, size_t level, int32_t* height_out) {
    return guarded([&] {
        need(chain, "chain");
        need(height_out, "height_out");
        pt::require(level < chain->chain.lobes().size(), "level: out of range");
        *height_out = chain->chain.level_height(static_cast<int>(level));
    });
}

PT_API pt_status pt_prefilter_chain_apply(const pt_prefilter_chain* chain, const pt_image* env, pt_image** levels_out, size_t count) {
    return guarded([&] {
        need(chain, "chain");
        const cv::Mat& e = env_of(env);
        need(levels_out, "levels_out");
        pt::require(count == chain->chain.lobes().size(), "count: the chain has " + std::to_string(chain->chain.lobes().size()) + " levels");
        std::vector<cv::Mat> maps = chain->chain.apply(e);
        std::vector<std::unique_ptr<pt_image>> images;
        for (auto& m : maps) images.push_back(std::make_unique<pt_image>(pt_image{std::move(m)}));
        for (size_t i = 0; i < count; ++i) levels_out[i] = images[i].release();
    });
}

/* ---- calibration */

}  // extern "C"
