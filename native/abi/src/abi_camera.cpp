// The C ABI: camera models; poses, rigs, responses (probetool.h's section of that name). It only translates:
// argument checks, struct copy-in/out, exceptions to status (abi_internal.hpp).
#include "abi_internal.hpp"

extern "C" {

PT_API void pt_camera_desc_defaults(pt_camera_desc* d) {
    if (!d) return;
    std::memset(d, 0, sizeof *d);
    d->struct_size = sizeof *d;
    const pt::CameraModel m = pt::CameraModel::pinhole_from_fov(1280, 720, 60);
    copy_text(m.lensmodel(), d->lensmodel);
    d->num_intrinsics = static_cast<int32_t>(m.intrinsics().size());
    for (size_t i = 0; i < m.intrinsics().size(); ++i) d->intrinsics[i] = m.intrinsics()[i];
    d->width = m.width();
    d->height = m.height();
}

PT_API pt_status pt_camera_create(const pt_camera_desc* desc, pt_camera** out) {
    return guarded([&] {
        need_struct(desc, "desc");
        need(out, "out");
        const pt_camera_desc d = read_struct(desc, pt_camera_desc_defaults);
        pt::require(d.num_intrinsics > 0 && d.num_intrinsics <= PT_MAX_INTRINSICS, "desc.num_intrinsics: must be 1..64");
        const std::string name(d.lensmodel, strnlen(d.lensmodel, PT_LENSMODEL_NAME_CAPACITY));
        *out = new pt_camera{pt::CameraModel(name, std::vector<double>(d.intrinsics, d.intrinsics + d.num_intrinsics), d.width, d.height)};
    });
}

PT_API pt_status pt_camera_load(const char* path, pt_camera** out) {
    return guarded([&] {
        need(path, "path");
        need(out, "out");
        *out = new pt_camera{pt::CameraModel::load(path)};
    });
}

PT_API pt_status pt_camera_save(const pt_camera* camera, const char* path) {
    return guarded([&] {
        need(camera, "camera");
        need(path, "path");
        camera->model.save(path);
    });
}

PT_API void pt_camera_destroy(pt_camera* camera) { delete camera; }

PT_API pt_status pt_camera_describe(const pt_camera* camera, pt_camera_desc* out) {
    return guarded([&] {
        need(camera, "camera");
        need_struct(out, "out");
        const auto& m = camera->model;
        pt::require(m.lensmodel().size() < PT_LENSMODEL_NAME_CAPACITY && m.intrinsics().size() <= PT_MAX_INTRINSICS,
                    "camera: lens model too large for pt_camera_desc");
        pt_camera_desc d;
        std::memset(&d, 0, sizeof d);
        d.struct_size = sizeof d;
        copy_text(m.lensmodel(), d.lensmodel);  // fits: checked above
        d.num_intrinsics = static_cast<int32_t>(m.intrinsics().size());
        for (size_t i = 0; i < m.intrinsics().size(); ++i) d.intrinsics[i] = m.intrinsics()[i];
        d.width = m.width();
        d.height = m.height();
        copy_out(d, out, "out");
    });
}

PT_API pt_status pt_camera_project(const pt_camera* camera, const double* points, size_t n, double* pixels, size_t capacity) {
    return guarded([&] {
        need(camera, "camera");
        need(points, "points");
        need(pixels, "pixels_out");
        need_capacity(2 * n, capacity, "pixels_out", "doubles");
        std::vector<pt::Vec3> p(n);
        for (size_t i = 0; i < n; ++i) p[i] = pt::Vec3(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
        std::vector<cv::Point2d> q(n);
        camera->model.project(p.data(), n, q.data());
        for (size_t i = 0; i < n; ++i) {
            const bool front = p[i][2] > 0;
            pixels[2 * i] = front ? q[i].x : NAN;
            pixels[2 * i + 1] = front ? q[i].y : NAN;
        }
    });
}

PT_API pt_status pt_camera_unproject(const pt_camera* camera, const double* pixels, size_t n, double* rays, size_t capacity) {
    return guarded([&] {
        need(camera, "camera");
        need(pixels, "pixels");
        need(rays, "rays_out");
        need_capacity(3 * n, capacity, "rays_out", "doubles");
        std::vector<cv::Point2d> q(n);
        for (size_t i = 0; i < n; ++i) q[i] = {pixels[2 * i], pixels[2 * i + 1]};
        std::vector<pt::Vec3> v(n);
        camera->model.unproject(q.data(), n, v.data());
        for (size_t i = 0; i < n; ++i)
            for (int c = 0; c < 3; ++c) rays[3 * i + c] = v[i][c];
    });
}

/* ---------------------------------------------------------------- poses and rigs */

PT_API pt_status pt_pose_look_at(const double eye[3], const double target[3], const double up[3], pt_pose* out) {
    return guarded([&] {
        need(eye, "eye_m");
        need(target, "target_m");
        need(up, "up");
        need(out, "out");
        copy_out(pose_of(pt::look_at({eye[0], eye[1], eye[2]}, {target[0], target[1], target[2]}, {up[0], up[1], up[2]})), out, "out");
    });
}

PT_API void pt_rig_defaults(pt_rig* rig) {
    if (rig) *rig = rig_of(pt::Rig());
}

PT_API pt_status pt_rig_load(const char* path, pt_rig* out) {
    return guarded([&] {
        need(path, "path");
        need(out, "out");  // its struct_size is checked by copy_out, after the file (as it always was)
        copy_out(rig_of(pt::load_rig(path)), out, "out");
    });
}

PT_API pt_status pt_rig_save(const pt_rig* rig, const char* path) {
    return guarded([&] {
        need_struct(rig, "rig");
        need(path, "path");
        pt::save_rig(to_rig(read_struct(rig, pt_rig_defaults)), path);
    });
}

/* ---------------------------------------------------------------- studio */

}  // extern "C"
