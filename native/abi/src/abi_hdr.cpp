// The C ABI: hdr (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"
#include "probe/bracket_merge.hpp"

extern "C" {

PT_API void pt_hdr_calibrate_options_defaults(pt_hdr_calibrate_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::CalibrationOptions d;
    o->smoothness = d.smoothness;
    o->bins = d.bins;
    o->samples_per_bin = d.samples_per_bin;
    o->seed = d.seed;
}

PT_API pt_status pt_hdr_calibrate_response(const char* frames_dir, const pt_hdr_calibrate_options* options,
                                           const char* response_out, pt_hdr_calibration_report* report) {
    return guarded([&] {
        need(frames_dir, "frames_dir");
        need(response_out, "response_out");
        if (report) need_struct(report, "report");
        pt_hdr_calibrate_options o = options_or_defaults(options, pt_hdr_calibrate_options_defaults);
        pt::CalibrationOptions c;
        c.smoothness = o.smoothness;
        c.bins = o.bins;
        c.samples_per_bin = o.samples_per_bin;
        c.seed = o.seed;
        const pt::FrameFolder folder = pt::load_frame_folder(frames_dir);
        pt::CalibrationReport r;
        const pt::Response response = pt::calibrate_response(folder.frames, c, &r);
        nlohmann::json exposures = nlohmann::json::array();
        for (const auto& f : folder.frames) exposures.push_back({{"exposure_s", f.exposure_s}, {"gain", f.gain}});
        pt::save_response(response, response_out,
                          {{"method", "debevec-malik"},
                           {"frames_json", folder.dir + "/frames.json"},
                           {"exposures", exposures},
                           {"smoothness", c.smoothness},
                           {"samples", {r.samples[0], r.samples[1], r.samples[2]}},
                           {"rms_log_residual", {r.rms_log_residual[0], r.rms_log_residual[1], r.rms_log_residual[2]}}});
        if (report) {
            pt_hdr_calibration_report out{};
            out.struct_size = sizeof out;
            out.frame_count = static_cast<int32_t>(folder.frames.size());
            for (int i = 0; i < 3; ++i) out.samples[i] = r.samples[i], out.rms_log_residual[i] = r.rms_log_residual[i];
            copy_out(out, report, "report");
        }
    });
}

PT_API pt_status pt_hdr_response_load(const char* path, float* linear_out, size_t capacity) {
    return guarded([&] {
        need(path, "path");
        need(linear_out, "linear_out");
        need_capacity(768, capacity, "linear_out", "floats (3 x 256)");
        const pt::Response r = pt::load_response(path);
        for (int c = 0; c < 3; ++c) {
            const auto lut = r.inverse_lut(c);
            std::copy(lut.begin(), lut.begin() + 256, linear_out + 256 * c);
        }
    });
}

PT_API void pt_hdr_merge_options_defaults(pt_hdr_merge_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::MergeOptions d;
    o->low_code = d.low_code;
    o->high_code = d.high_code;
    o->exposure_weighting = d.exposure_weighting ? 1 : 0;
    o->threads = d.threads;
}

PT_API pt_status pt_hdr_merge(const char* frames_dir, const char* response_path, const pt_hdr_merge_options* options,
                              const char* exr_out, const char* clipped_out, pt_hdr_merge_report* report) {
    return guarded([&] {
        need(frames_dir, "frames_dir");
        need(exr_out, "exr_out");
        if (report) need_struct(report, "report");
        pt_hdr_merge_options o = options_or_defaults(options, pt_hdr_merge_options_defaults);
        const pt::MergeOptions m = to_merge_options(o);
        const pt::FrameFolder folder = pt::load_frame_folder(frames_dir);
        pt_hdr_response_source source;
        const pt::Response response = choose_response(folder, response_path, source);
        const pt::MergeResult r = pt::merge_image(folder.frames, response, m);
        pt::save_image(r.radiance, exr_out, true, pt::hdr_attributes(folder.frames, response));
        if (clipped_out) {
            cv::Mat bits;
            r.clipped.convertTo(bits, CV_32F);
            pt::save_image(bits, clipped_out, false, {{"probetool.meaning", "bit c (1 R, 2 G, 4 B) set: channel c clipped at every exposure"}});
        }
        if (report) {
            pt_hdr_merge_report out{};
            out.struct_size = sizeof out;
            out.frame_count = static_cast<int32_t>(folder.frames.size());
            out.response_source = source;
            const pt::MergeStatistics st = pt::merge_statistics(folder.frames, r);
            out.min_exposure_s = st.min_exposure_s;
            out.max_exposure_s = st.max_exposure_s;
            out.clipped_pixels = st.clipped_pixels;
            out.unmeasured_pixels = st.unmeasured_pixels;
            out.max_radiance = st.max_radiance;
            copy_out(out, report, "report");
        }
    });
}

PT_API void pt_hdr_direction_merge_options_defaults(pt_hdr_direction_merge_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::DirectionMergeOptions d;
    o->env_height = d.env_height;
    o->min_cos_incidence = d.min_cos_incidence;
    pt_hdr_merge_options_defaults(&o->merge);
}

PT_API pt_status pt_hdr_merge_directions(const char* frames_dir, const char* response_path, const pt_camera* camera,
                                         const pt_rig* rig, const pt_pose* poses, size_t pose_count,
                                         const pt_hdr_direction_merge_options* options, const char* env_out,
                                         const char* confidence_out, pt_hdr_direction_merge_report* report) {
    return guarded([&] {
        need(frames_dir, "frames_dir");
        need(camera, "camera");
        need_struct(rig, "rig");
        if (pose_count > 0) need(poses, "poses");
        need(env_out, "env_out");
        if (report) need_struct(report, "report");
        pt_hdr_direction_merge_options o = options_or_defaults(options, pt_hdr_direction_merge_options_defaults);
        const pt::FrameFolder folder = pt::load_frame_folder(frames_dir);
        if (poses && pose_count != folder.frames.size())
            pt::fail(pt::Status::InvalidArgument, "pose_count: " + std::to_string(pose_count) + " poses for the " +
                                                      std::to_string(folder.frames.size()) + " frames of " + folder.dir + "/frames.json");
        pt_hdr_response_source source;
        const pt::Response response = choose_response(folder, response_path, source);
        std::vector<pt::Pose> T;
        std::vector<bool> tracked;
        if (poses)
            for (size_t i = 0; i < pose_count; ++i) T.push_back(to_pose(&poses[i]));
        else {  // no poses given: the tag tracked in each frame, carried to the frames where it does not read
            std::vector<cv::Mat> images;
            for (const auto& f : folder.frames) images.push_back(f.frame);
            T = pt::bracket_poses_from_tag(images, camera->model, to_rig(read_struct(rig, pt_rig_defaults)), response,
                                           folder.dir + "/frames.json", &tracked);
        }
        pt::DirectionMergeOptions d;
        d.env_height = o.env_height;
        d.min_cos_incidence = o.min_cos_incidence;
        d.merge = to_merge_options(o.merge);
        const pt::Rig r = to_rig(read_struct(rig, pt_rig_defaults));
        const pt::BracketDirectionMerge b = pt::merge_bracket_directions(folder.frames, T, poses != nullptr, camera->model, r,
                                                                           response, d, report != nullptr);
        const pt::DirectionMergeResult& m = b.merged;
        auto attributes = pt::hdr_attributes(folder.frames, response);
        attributes["probetool.frame"] = "M";
        pt::save_image(m.env, env_out, true, attributes);
        if (confidence_out) pt::save_image(m.confidence, confidence_out, false, {{"probetool.frame", "M"}});
        if (!report) return;
        const bool still = b.static_camera;
        const auto& lights = b.clipped_lights;
        const auto& shadows = b.shadows;
        auto out = std::make_unique<pt_hdr_direction_merge_report>();  // large: on the heap
        std::memset(out.get(), 0, sizeof *out);
        out->struct_size = sizeof *out;
        out->frame_count = static_cast<int32_t>(folder.frames.size());
        out->response_source = source;
        out->static_camera = still ? 1 : 0;
        out->coverage = cv::countNonZero(m.confidence > 0) / static_cast<double>(m.confidence.total());
        out->clipped_texels = cv::countNonZero(m.clipped);
        out->clipped_light_count = static_cast<int32_t>(lights.size());
        out->poses_from_tag = poses ? 0 : 1;
        out->tag_tracked_frames = poses ? 0 : static_cast<int32_t>(std::count(tracked.begin(), tracked.end(), true));
        for (size_t k = 0; k < lights.size() && k < PT_HDR_MAX_CLIPPED_LIGHTS; ++k) {
            pt_hdr_clipped_light& l = out->clipped_lights[k];
            for (int i = 0; i < 3; ++i) {
                l.direction[i] = lights[k].direction[i];
                l.irradiance_lower_bound[i] = lights[k].irradiance_lower_bound[i];
            }
            l.solid_angle_sr = lights[k].solid_angle_sr;
            l.texels = lights[k].texels;
            std::string why = "the camera moved during the bracket: no image of the table to compare";
            if (still) {
                const pt::ShadowRecovery& s = shadows[k];
                if (s.ok) {
                    l.recovered = 1;
                    for (int i = 0; i < 3; ++i) l.irradiance_recovered[i] = s.irradiance[i];
                    why.clear();
                } else {
                    why = s.why;
                }
            }
            copy_text(why, l.why_not_recovered);
        }
        copy_out(*out, report, "report");
    });
}

/* ---------------------------------------------------------------- ball */

}  // extern "C"
