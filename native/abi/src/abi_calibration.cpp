// The C ABI: calibration (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"

extern "C" {

PT_API void pt_calibrate_camera_options_defaults(pt_calibrate_camera_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    o->lensmodel = nullptr;
    o->reject_outliers = 1;
    o->folds = 4;
    o->auto_tolerance = 0.05;
    o->opencv_baseline = 1;
}

PT_API pt_status pt_calibrate_camera(const char* const* image_paths, size_t image_count, const char* board,
                                     const pt_calibrate_camera_options* options, const char* camera_out_path,
                                     const char* report_path, pt_progress_fn progress, void* user,
                                     pt_calibrate_camera_result* result_out) {
    return guarded([&] {
        need(image_paths, "image_paths");
        need(board, "board");
        need_struct(options, "options");
        need(camera_out_path, "camera_out_path");
        if (result_out) need_struct(result_out, "result_out");
        std::vector<std::string> paths;
        for (size_t i = 0; i < image_count; ++i) {
            need(image_paths[i], "image_paths[i]");
            paths.emplace_back(image_paths[i]);
        }
        const pt_calibrate_camera_options o = read_struct(options, pt_calibrate_camera_options_defaults);
        pt::IntrinsicsOptions io;
        io.lensmodel = o.lensmodel ? o.lensmodel : "LENSMODEL_OPENCV5";
        io.reject_outliers = o.reject_outliers != 0;
        io.folds = o.folds;
        io.auto_tolerance = o.auto_tolerance;
        io.opencv_baseline = o.opencv_baseline != 0;
        io.validate("options");  // before parsing the board, as the stage does before detecting
        const pt::Chessboard b = pt::parse_board(board);
        const pt::IntrinsicsResult r = pt::calibrate_camera_files(paths, b, io, [&](double f, const char* stage) {
            return !progress || progress(user, f, stage) == 0;
        });
        r.camera.save(camera_out_path);
        if (report_path) pt::write_intrinsics_report(r, b, report_path);
        if (result_out) {
            pt_calibrate_camera_result out{};
            out.struct_size = sizeof out;
            copy_text(r.camera.lensmodel(), out.lensmodel);
            out.views_used = static_cast<int32_t>(r.views.size());
            out.views_rejected = static_cast<int32_t>(r.rejected.size());
            out.points = r.points;
            out.outliers = r.outliers;
            out.rms_px = r.rms_px;
            out.rms_all_px = r.rms_all_px;
            out.opencv_rms_px = r.opencv.intrinsics.empty() ? -1 : r.opencv.rms_px;
            out.time_s = r.time_s;
            out.opencv_time_s = r.opencv.time_s;
            out.center_sigma_px = r.uncertainty.empty() ? -1 : r.uncertainty[0].sigma_px;
            out.opencv_inliers_rms_px = r.opencv.intrinsics.empty() ? -1 : r.opencv_inliers.rms_px;
            copy_out(out, result_out, "result_out");
        }
    });
}

PT_API void pt_calibrate_sphere_options_defaults(pt_calibrate_sphere_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::SphereCalibrationOptions d;
    o->radius_m = d.radius_m;
    o->loss_px = d.loss_px;
    o->min_views = d.min_views;
    o->min_spread_deg = d.min_spread_deg;
    o->min_radius_px = d.min_radius_px;
    o->holdout_every = 0;
    o->guess_tolerance_m = pt::SphereFramesOptions().guess_tolerance_m;
}

}  // extern "C"

namespace {

// The caller's images and sphere options (checked) as the calibration stage takes them.
std::vector<std::string> sphere_image_paths(const char* const* image_paths, size_t image_count) {
    need(image_paths, "image_paths");
    std::vector<std::string> paths;
    for (size_t i = 0; i < image_count; ++i) {
        need(image_paths[i], "image_paths[i]");
        paths.emplace_back(image_paths[i]);
    }
    if (paths.empty()) pt::fail(pt::Status::InvalidArgument, "image_paths: no images given");
    return paths;
}

pt::SphereFramesOptions sphere_frames_options(const pt_calibrate_sphere_options* options) {
    need_struct(options, "options");
    const pt_calibrate_sphere_options o = read_struct(options, pt_calibrate_sphere_options_defaults);
    if (!(o.radius_m >= 0 && std::isfinite(o.radius_m))) pt::fail(pt::Status::InvalidArgument, "options.radius_m: must be >= 0");
    if (!(o.loss_px > 0)) pt::fail(pt::Status::InvalidArgument, "options.loss_px: must be > 0");
    if (o.min_views < 2) pt::fail(pt::Status::InvalidArgument, "options.min_views: must be >= 2");
    if (!(o.guess_tolerance_m > 0 && o.guess_tolerance_m <= 0.5))
        pt::fail(pt::Status::InvalidArgument, "options.guess_tolerance_m: must be in (0, 0.5] metres");
    pt::SphereFramesOptions so;
    so.solve.radius_m = o.radius_m;
    so.solve.loss_px = o.loss_px;
    so.solve.min_views = o.min_views;
    so.solve.min_spread_deg = o.min_spread_deg;
    so.solve.min_radius_px = o.min_radius_px;
    so.guess_tolerance_m = o.guess_tolerance_m;
    return so;
}

// One ball's report.json and outline plots beside it (report_path may be NULL: none).
void write_sphere_report_and_plots(const pt::SphereFramesResult& r, const pt::CameraModel& camera, const char* report_path) {
    if (!report_path) return;
    pt::write_sphere_report(r.sphere, r.views, report_path, r.rejected);
    pt::write_sphere_plots(r, camera, std::filesystem::path(report_path).parent_path().string());
}

// One ball's result into the caller's struct (result_out may be NULL).
void write_sphere_result(const pt::SphereFramesResult& r, pt_calibrate_sphere_result* result_out, const char* name) {
    if (!result_out) return;
    pt_calibrate_sphere_result out{};
    out.struct_size = sizeof out;
    for (int k = 0; k < 3; ++k) {
        out.center_m[k] = r.sphere.center_m[k];
        out.center_sigma_mm[k] = r.sphere.center_sigma_mm[k];
    }
    out.radius_m = r.sphere.radius_m;
    out.radius_sigma_mm = r.sphere.radius_sigma_mm;
    out.tag_rms_px = r.sphere.tag_rms_px;
    out.edge_rms_px = r.sphere.edge_rms_px;
    out.heldout_edge_rms_px = r.sphere.heldout_edge_rms_px;
    out.spread_deg = r.sphere.spread_deg;
    out.time_s = r.sphere.time_s;
    out.views_used = static_cast<int32_t>(r.views.size());
    out.views_rejected = static_cast<int32_t>(r.rejected.size());
    std::string why;
    for (const std::string& line : r.rejected) why += (why.empty() ? "" : "\n") + line;
    copy_text(why, out.rejected);
    copy_out(out, result_out, name);
}

}  // namespace

extern "C" {

PT_API pt_status pt_calibrate_sphere(const char* const* image_paths, size_t image_count, const pt_camera* camera,
                                     const pt_rig* nominal, const pt_calibrate_sphere_options* options,
                                     const char* report_path, pt_progress_fn progress, void* user, pt_rig* rig_out,
                                     pt_calibrate_sphere_result* result_out) {
    return guarded([&] {
        need(camera, "camera");
        need_struct(nominal, "nominal");
        need(rig_out, "rig_out");
        if (result_out) need_struct(result_out, "result_out");
        const std::vector<std::string> paths = sphere_image_paths(image_paths, image_count);
        const pt::SphereFramesOptions so = sphere_frames_options(options);
        const int holdout_every = std::max(0, read_struct(options, pt_calibrate_sphere_options_defaults).holdout_every);
        pt::Rig rig = to_rig(read_struct(nominal, pt_rig_defaults));
        const pt::SphereFramesResult r = pt::calibrate_sphere_frames_holding_out(
            paths, camera->model, rig, so, holdout_every,
            [&](double f, const char* stage) { return !progress || progress(user, f, stage) == 0; });
        write_sphere_report_and_plots(r, camera->model, report_path);
        rig.sphere_center_m = r.sphere.center_m;
        rig.sphere_radius_m = r.sphere.radius_m;
        copy_out(rig_of(rig), rig_out, "rig_out");
        write_sphere_result(r, result_out, "result_out");
    });
}

/* ---- two spheres: calibration */

PT_API pt_status pt_calibrate_two_spheres(const char* const* image_paths, size_t image_count, const pt_camera* camera,
                                          const pt_rig* nominal, const pt_second_sphere* nominal_second,
                                          const pt_calibrate_sphere_options* options, double second_radius_m,
                                          const char* report_path, const char* second_report_path, pt_progress_fn progress,
                                          void* user, pt_rig* rig_out, pt_second_sphere* second_out,
                                          pt_calibrate_sphere_result* result_out, pt_calibrate_sphere_result* second_result_out) {
    return guarded([&] {
        need(camera, "camera");
        need_struct(nominal, "nominal");
        need(rig_out, "rig_out");
        need_struct(second_out, "second_out");
        if (result_out) need_struct(result_out, "result_out");
        if (second_result_out) need_struct(second_result_out, "second_result_out");
        const std::vector<std::string> paths = sphere_image_paths(image_paths, image_count);
        const pt::SphereFramesOptions so = sphere_frames_options(options);
        const int holdout_every = std::max(0, read_struct(options, pt_calibrate_sphere_options_defaults).holdout_every);
        if (!(second_radius_m >= 0 && std::isfinite(second_radius_m)))
            pt::fail(pt::Status::InvalidArgument, "second_radius_m: must be >= 0 (0: solved)");
        pt::Rig rig = to_rig(read_struct(nominal, pt_rig_defaults));
        rig.second_sphere = to_second_sphere(nominal_second);
        if (!rig.second_sphere) pt::fail(pt::Status::InvalidArgument, "nominal_second: present must be nonzero (two spheres)");
        const pt::TwoSphereFramesResult r = pt::calibrate_two_spheres_frames(
            paths, camera->model, rig, so, second_radius_m, holdout_every,
            [&](double f, const char* stage) { return !progress || progress(user, f, stage) == 0; });
        write_sphere_report_and_plots(r.first, camera->model, report_path);
        write_sphere_report_and_plots(r.second, camera->model, second_report_path);
        pt::Rig::Sphere second = *rig.second_sphere;
        second.center_m = r.second.sphere.center_m;
        second.radius_m = r.second.sphere.radius_m;
        rig.second_sphere.reset();
        rig.sphere_center_m = r.first.sphere.center_m;
        rig.sphere_radius_m = r.first.sphere.radius_m;
        copy_out(rig_of(rig), rig_out, "rig_out");
        copy_out(second_sphere_of(second), second_out, "second_out");
        write_sphere_result(r.first, result_out, "result_out");
        write_sphere_result(r.second, second_result_out, "second_result_out");
    });
}

PT_API pt_status pt_write_targets(const char* out_dir, const char* board, const pt_rig* rig, double dpi) {
    return guarded([&] {
        need(out_dir, "out_dir");
        need(board, "board");
        need_struct(rig, "rig");
        pt::write_targets(out_dir, pt::parse_board(board), to_rig(read_struct(rig, pt_rig_defaults)), dpi);
    });
}

PT_API pt_status pt_board_poses(const pt_camera* camera, const char* board, int32_t count, uint64_t seed,
                                double max_tilt_deg, pt_pose* poses_out, size_t capacity) {
    return guarded([&] {
        need(camera, "camera");
        need(board, "board");
        need(poses_out, "poses_out");
        pt::require(count > 0, "count: must be > 0");
        // A capacity below `count` is a wrong argument (InvalidArgument, as documented), not a size query.
        pt::require(capacity >= static_cast<size_t>(count), "capacity: " + std::to_string(capacity) + " < count " + std::to_string(count));
        pt::require(max_tilt_deg >= 0 && max_tilt_deg < 80, "max_tilt_deg: must be in [0, 80) (0: 45)");
        const auto poses = pt::board_poses(camera->model, pt::parse_board(board), count, seed, max_tilt_deg > 0 ? max_tilt_deg : 45);
        copy_items_out(poses, poses_out, capacity, nullptr, "poses_out", "poses", SizeQuery::none,
                       [](const pt::Pose& p, size_t) { return pose_of(p); });
    });
}

PT_API pt_status pt_board_render(const pt_camera* camera, const char* board, const pt_pose* T_cb, int32_t supersampling,
                                 double noise_codes, uint64_t seed, pt_image** image_out) {
    return guarded([&] {
        need(camera, "camera");
        need(board, "board");
        need(image_out, "image_out");
        pt::require(supersampling >= 1 && supersampling <= 8, "supersampling: must be in 1..8");
        pt::require(noise_codes >= 0 && std::isfinite(noise_codes), "noise_codes: must be >= 0");
        const pt::Chessboard b = pt::parse_board(board);
        const pt::Pose pose = to_pose(T_cb);
        *image_out = new pt_image{b.is_apriltag()
                                      ? pt::render_apriltag_grid(camera->model, b, pose, {}, supersampling, noise_codes, seed)
                                      : pt::render_chessboard(camera->model, b, pose, supersampling, noise_codes, seed)};
    });
}

/* ---------------------------------------------------------------- hdr */

}  // extern "C"
