// The C ABI: unwrap, SH projection, marker and sphere (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"

extern "C" {

PT_API void pt_unwrap_options_defaults(pt_unwrap_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::UnwrapOptions d;
    o->env_height = d.env_height;
    o->response = {static_cast<pt_response_kind>(d.response.kind), d.response.gamma};
    o->exposure_s = d.exposure_s;
    o->gain = d.gain;
    o->min_cos_incidence = d.min_cos_incidence;
}

PT_API pt_status pt_unwrap(const pt_image* frame, const pt_camera* camera, const pt_rig* rig, const pt_pose* T_cm,
                           const pt_unwrap_options* options, pt_image** env_out, pt_image** confidence_out) {
    return guarded([&] {
        need(frame, "frame");
        need(camera, "camera");
        need_struct(rig, "rig");
        need_struct(options, "options");
        need(env_out, "env_out");
        const pt_unwrap_options o = read_struct(options, pt_unwrap_options_defaults);
        pt::UnwrapOptions u;
        u.env_height = o.env_height;
        u.response = to_response(o.response);
        u.exposure_s = o.exposure_s;
        u.gain = o.gain;
        u.min_cos_incidence = o.min_cos_incidence;
        pt::UnwrapResult r = pt::unwrap(frame->mat, camera->model, to_rig(read_struct(rig, pt_rig_defaults)), to_pose(T_cm), u);
        *env_out = new pt_image{std::move(r.env)};
        if (confidence_out) *confidence_out = new pt_image{std::move(r.confidence)};
    });
}

PT_API pt_status pt_sh9_project(const pt_image* env, const pt_image* weights, double coeffs[27]) {
    return guarded([&] {
        need(env, "env");
        need(coeffs, "coeffs_out");
        const pt::Sh9 sh = pt::sh9_project(env->mat, weights ? weights->mat : cv::Mat());
        for (int k = 0; k < 9; ++k)
            for (int c = 0; c < 3; ++c) coeffs[3 * k + c] = sh[k][c];
    });
}

/* ---------------------------------------------------------------- marker and sphere */

PT_API void pt_marker_options_defaults(pt_marker_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::MarkerOptions d;
    o->decimation = d.decimation;
    o->sigma = d.sigma;
    o->threads = d.threads;
    o->refine_edges = d.refine_edges;
    o->decode_sharpening = d.decode_sharpening;
    o->max_hamming = d.max_hamming;
    o->tracking = d.tracking;
    o->roi_margin = d.roi_margin;
    o->roi_min_margin_px = d.roi_min_margin_px;
    o->roi_max_fraction = d.roi_max_fraction;
    o->refine_iterations = d.refine_iterations;
    o->smoothing_alpha = d.smoothing_alpha;
    o->reset_translation_m = d.reset_translation_m;
    o->reset_rotation_deg = d.reset_rotation_deg;
    o->edge_refine = d.edge_refine;
    o->response = {static_cast<pt_response_kind>(d.response.kind), d.response.gamma};
    o->edge_samples = d.edge_samples;
    o->edge_search_px = d.edge_search_px;
}

PT_API pt_status pt_marker_tracker_create(const pt_camera* camera, const pt_rig* rig, const pt_marker_options* options,
                                          pt_marker_tracker** out) {
    return guarded([&] {
        need(camera, "camera");
        need_struct(rig, "rig");
        need(out, "out");
        pt_marker_options o = options_or_defaults(options, pt_marker_options_defaults);
        pt::MarkerOptions m;
        m.decimation = o.decimation;
        m.sigma = o.sigma;
        m.threads = o.threads;
        m.refine_edges = o.refine_edges != 0;
        m.decode_sharpening = o.decode_sharpening;
        m.max_hamming = o.max_hamming;
        m.tracking = o.tracking != 0;
        m.roi_margin = o.roi_margin;
        m.roi_min_margin_px = o.roi_min_margin_px;
        m.roi_max_fraction = o.roi_max_fraction;
        m.refine_iterations = o.refine_iterations;
        m.smoothing_alpha = o.smoothing_alpha;
        m.reset_translation_m = o.reset_translation_m;
        m.reset_rotation_deg = o.reset_rotation_deg;
        m.edge_refine = o.edge_refine != 0;
        m.response = to_response(o.response);
        m.edge_samples = o.edge_samples;
        m.edge_search_px = o.edge_search_px;
        *out = new pt_marker_tracker{pt::MarkerTracker(camera->model, to_rig(read_struct(rig, pt_rig_defaults)), m)};
    });
}

PT_API void pt_marker_tracker_destroy(pt_marker_tracker* tracker) { delete tracker; }

PT_API pt_status pt_marker_tracker_reset(pt_marker_tracker* tracker) {
    return guarded([&] {
        need(tracker, "tracker");
        tracker->tracker.reset();
    });
}

PT_API pt_status pt_marker_tracker_track(pt_marker_tracker* tracker, const pt_image* frame, pt_marker_result* out) {
    return guarded([&] {
        need(tracker, "tracker");
        need(frame, "frame");
        need_struct(out, "out");
        const pt::MarkerObservation obs = tracker->tracker.track(frame->mat);
        pt_marker_result r;
        std::memset(&r, 0, sizeof r);
        r.struct_size = sizeof r;
        r.found = obs.found;
        r.tracked = obs.tracked;
        r.fell_back = obs.fell_back;
        r.search_region[0] = obs.search_region.x;
        r.search_region[1] = obs.search_region.y;
        r.search_region[2] = obs.search_region.width;
        r.search_region[3] = obs.search_region.height;
        r.detect_ms = obs.detect_ms;
        r.pose_ms = obs.pose_ms;
        if (obs.found) {
            for (int i = 0; i < 4; ++i) {
                r.corners_px[2 * i] = obs.corners_px[i].x;
                r.corners_px[2 * i + 1] = obs.corners_px[i].y;
            }
            from_pose(obs.pose, &r.pose);
            from_pose(obs.pose_raw, &r.pose_raw);
            r.reprojection_rms_px = obs.reprojection_rms_px;
            r.alternative_rms_px = obs.alternative_rms_px;
            r.hamming = obs.hamming;
            r.decision_margin = obs.decision_margin;
            r.filter_reset = obs.filter_reset;
            r.edge_points = obs.edge_points;
            r.edge_rms_px = obs.edge_rms_px;
        }
        copy_out(r, out, "out");
    });
}

PT_API void pt_sphere_options_defaults(pt_sphere_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::SphereOptions d;
    o->refine = d.refine;
    o->samples = d.samples;
    o->search_px = d.search_px;
    o->second_search_px = d.second_search_px;
    o->iterations = d.iterations;
    o->fit_depth = d.fit_depth;
    o->response = {static_cast<pt_response_kind>(d.response.kind), d.response.gamma};
    o->min_edge_points = d.min_edge_points;
    o->min_edge_fraction = d.min_edge_fraction;
    o->max_correction_radii = d.max_correction_radii;
    o->max_rms_px = d.max_rms_px;
}

PT_API pt_status pt_sphere_locate(const pt_camera* camera, const pt_pose* T_cm, const pt_rig* rig, const pt_image* frame,
                                  const pt_sphere_options* options, pt_sphere_result* out) {
    return guarded([&] {
        need(camera, "camera");
        need_struct(rig, "rig");
        need(frame, "frame");
        need_struct(out, "out");
        pt_sphere_options o = options_or_defaults(options, pt_sphere_options_defaults);
        pt::SphereOptions so;
        so.refine = o.refine != 0;
        so.samples = o.samples;
        so.search_px = o.search_px;
        so.second_search_px = o.second_search_px;
        so.iterations = o.iterations;
        so.fit_depth = o.fit_depth != 0;
        so.response = to_response(o.response);
        so.min_edge_points = o.min_edge_points;
        so.min_edge_fraction = o.min_edge_fraction;
        so.max_correction_radii = o.max_correction_radii;
        so.max_rms_px = o.max_rms_px;
        const pt::SphereResult res =
            pt::locate_sphere(camera->model, to_pose(T_cm), to_rig(read_struct(rig, pt_rig_defaults)), frame->mat, so);
        pt_sphere_result r;
        std::memset(&r, 0, sizeof r);
        r.struct_size = sizeof r;
        for (int i = 0; i < 3; ++i) {
            r.center_c_m[i] = res.center_c[i];
            r.predicted_center_c_m[i] = res.predicted_center_c[i];
        }
        const pt::SphereOutline& ol = res.outline;
        if (ol.valid) {
            r.center_px[0] = ol.outline_center_px.x;
            r.center_px[1] = ol.outline_center_px.y;
            r.projected_center_px[0] = ol.center_px.x;
            r.projected_center_px[1] = ol.center_px.y;
            r.radius_px = ol.radius_px;
            r.bounds_px[0] = ol.bounds_px.x;
            r.bounds_px[1] = ol.bounds_px.y;
            r.bounds_px[2] = ol.bounds_px.width;
            r.bounds_px[3] = ol.bounds_px.height;
        }
        r.valid = ol.valid;
        r.inside_frame = ol.inside_frame;
        r.refined = res.refined;
        r.fit = static_cast<pt_sphere_fit>(res.fit);
        r.edge_points = res.edge_points;
        r.inliers = res.inliers;
        r.fit_rms_px = res.fit_rms_px;
        r.correction_m = res.correction_m;
        copy_out(r, out, "out");
    });
}

/* ---------------------------------------------------------------- probe */

}  // extern "C"
