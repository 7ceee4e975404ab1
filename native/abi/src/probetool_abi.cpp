// The C ABI: each function converts its arguments, calls the stages, and turns every
// exception into a pt_status plus a thread-local message. Nothing throws past this file.
#include "probetool/probetool.h"

#include "camera/camera_model.hpp"
#include "core/error.hpp"
#include "core/rig.hpp"
#include "hdr/hdr.hpp"
#include "imageio/imageio.hpp"
#include "lighting/sh.hpp"
#include "studio/studio.hpp"
#include "unwrap/unwrap.hpp"

#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <string>

struct pt_image { cv::Mat mat; };
struct pt_camera { pt::CameraModel model; };
struct pt_studio { pt::Studio studio; };

namespace {

thread_local std::string g_last_error;

template <typename F>
pt_status guarded(F&& body) {
    try {
        body();
        g_last_error.clear();
        return PT_OK;
    } catch (const pt::Error& e) {
        g_last_error = e.what();
        return static_cast<pt_status>(e.status());
    } catch (const cv::Exception& e) {
        g_last_error = std::string("OpenCV: ") + e.what();
        return PT_ERROR_INTERNAL;
    } catch (const std::bad_alloc&) {
        g_last_error = "out of memory";
        return PT_ERROR_INTERNAL;
    } catch (const std::exception& e) {
        g_last_error = e.what();
        return PT_ERROR_INTERNAL;
    } catch (...) {
        g_last_error = "unknown C++ exception";
        return PT_ERROR_INTERNAL;
    }
}

void need(const void* p, const char* name) {
    if (!p) pt::fail(pt::Status::InvalidArgument, std::string(name) + ": NULL");
}

template <typename T>
void need_struct(const T* p, const char* name) {
    need(p, name);
    if (p->struct_size < sizeof(uint32_t) || p->struct_size > sizeof(T))
        pt::fail(pt::Status::InvalidArgument, std::string(name) + ".struct_size: " + std::to_string(p->struct_size) +
                                                  " is not a size this library knows (set it to sizeof)");
}

// Copies a possibly older, smaller caller struct over the defaults.
template <typename T>
T read_struct(const T* p, void (*defaults)(T*)) {
    T out;
    defaults(&out);
    std::memcpy(&out, p, p->struct_size);
    return out;
}

int channels_to_cv(int32_t channels, pt_pixel_type type) {
    const int depth = type == PT_PIXEL_U8 ? CV_8U : CV_32F;
    return CV_MAKETYPE(depth, channels);
}

pt::Response to_response(const pt_response& r) {
    pt::Response out;
    if (r.kind < PT_RESPONSE_LINEAR || r.kind > PT_RESPONSE_GAMMA) pt::fail(pt::Status::InvalidArgument, "response.kind: unknown");
    out.kind = static_cast<pt::Response::Kind>(r.kind);
    out.gamma = r.gamma;
    if (out.kind == pt::Response::Kind::Gamma && !(r.gamma > 0.1 && r.gamma < 10))
        pt::fail(pt::Status::InvalidArgument, "response.gamma: must be in (0.1, 10)");
    return out;
}

pt::Rig to_rig(const pt_rig& r) {
    pt::Rig rig;
    rig.marker_family = std::string(r.marker_family, strnlen(r.marker_family, PT_FAMILY_NAME_CAPACITY));
    rig.marker_id = r.marker_id;
    rig.marker_size_m = r.marker_size_m;
    rig.sphere_center_m = pt::Vec3(r.sphere_center_m[0], r.sphere_center_m[1], r.sphere_center_m[2]);
    rig.sphere_radius_m = r.sphere_radius_m;
    rig.sphere_reflectance = pt::Vec3(r.sphere_reflectance[0], r.sphere_reflectance[1], r.sphere_reflectance[2]);
    rig.validate("rig");
    return rig;
}

void from_rig(const pt::Rig& rig, pt_rig* out) {
    std::memset(out, 0, sizeof *out);
    out->struct_size = sizeof *out;
    if (rig.marker_family.size() >= PT_FAMILY_NAME_CAPACITY) pt::fail(pt::Status::Format, "marker.family: name too long");
    std::memcpy(out->marker_family, rig.marker_family.c_str(), rig.marker_family.size() + 1);
    out->marker_id = rig.marker_id;
    out->marker_size_m = rig.marker_size_m;
    for (int i = 0; i < 3; ++i) {
        out->sphere_center_m[i] = rig.sphere_center_m[i];
        out->sphere_reflectance[i] = rig.sphere_reflectance[i];
    }
    out->sphere_radius_m = rig.sphere_radius_m;
}

pt::Pose to_pose(const pt_pose* p) {
    need(p, "pose");
    pt::Pose pose;
    for (int i = 0; i < 9; ++i) pose.R.val[i] = p->rotation[i];
    for (int i = 0; i < 3; ++i) pose.t[i] = p->translation_m[i];
    for (double v : pose.R.val)
        if (!std::isfinite(v)) pt::fail(pt::Status::InvalidArgument, "pose.rotation: not finite");
    const pt::Mat3 should_be_eye = pose.R * pose.R.t();
    if (cv::norm(should_be_eye - pt::Mat3::eye()) > 1e-6 || cv::determinant(pose.R) < 0)
        pt::fail(pt::Status::InvalidArgument, "pose.rotation: not a rotation matrix (R R^T != I or det < 0)");
    return pose;
}

void from_pose(const pt::Pose& p, pt_pose* out) {
    for (int i = 0; i < 9; ++i) out->rotation[i] = p.R.val[i];
    for (int i = 0; i < 3; ++i) out->translation_m[i] = p.t[i];
}

size_t byte_size(const cv::Mat& m) { return m.total() * m.elemSize(); }

}  // namespace

extern "C" {

PT_API void pt_version(int* major, int* minor, int* patch) {
    if (major) *major = PT_VERSION_MAJOR;
    if (minor) *minor = PT_VERSION_MINOR;
    if (patch) *patch = PT_VERSION_PATCH;
}

PT_API const char* pt_last_error(void) { return g_last_error.c_str(); }

PT_API const char* pt_status_name(pt_status s) {
    switch (s) {
    case PT_OK: return "PT_OK";
    case PT_ERROR_INVALID_ARGUMENT: return "PT_ERROR_INVALID_ARGUMENT";
    case PT_ERROR_IO: return "PT_ERROR_IO";
    case PT_ERROR_FORMAT: return "PT_ERROR_FORMAT";
    case PT_ERROR_BUFFER_TOO_SMALL: return "PT_ERROR_BUFFER_TOO_SMALL";
    case PT_ERROR_NOT_FOUND: return "PT_ERROR_NOT_FOUND";
    case PT_ERROR_CANCELLED: return "PT_ERROR_CANCELLED";
    case PT_ERROR_INTERNAL: return "PT_ERROR_INTERNAL";
    }
    return "PT_ERROR_UNKNOWN";
}

/* ---------------------------------------------------------------- images */

PT_API pt_status pt_image_create(int32_t width, int32_t height, int32_t channels, pt_pixel_type type, pt_image** out) {
    return guarded([&] {
        need(out, "out");
        pt::require(width > 0 && height > 0 && width <= 65536 && height <= 65536, "width, height: must be 1..65536");
        pt::require(channels == 1 || channels == 3 || channels == 4, "channels: must be 1, 3 or 4");
        pt::require(type == PT_PIXEL_U8 || type == PT_PIXEL_F32, "type: must be PT_PIXEL_U8 or PT_PIXEL_F32");
        *out = new pt_image{cv::Mat(height, width, channels_to_cv(channels, type), cv::Scalar::all(0))};
    });
}

PT_API pt_status pt_image_load(const char* path, pt_load_report* report, pt_image** out) {
    return guarded([&] {
        need(path, "path");
        need(out, "out");
        if (report) need_struct(report, "report");
        pt::LoadReport r;
        cv::Mat m = pt::load_image(path, &r);
        if (report) {
            const uint32_t size = report->struct_size;
            pt_load_report full{sizeof(pt_load_report), r.negative_count, r.nan_count, r.inf_count, r.most_negative};
            std::memcpy(report, &full, size);
            report->struct_size = size;
        }
        *out = new pt_image{std::move(m)};
    });
}

PT_API pt_status pt_image_save(const pt_image* image, const char* path, int exr_float32) {
    return guarded([&] {
        need(image, "image");
        need(path, "path");
        pt::save_image(image->mat, path, exr_float32 != 0);
    });
}

PT_API void pt_image_destroy(pt_image* image) { delete image; }

PT_API pt_status pt_image_get_info(const pt_image* image, pt_image_info* out) {
    return guarded([&] {
        need(image, "image");
        need(out, "out");
        out->width = image->mat.cols;
        out->height = image->mat.rows;
        out->channels = image->mat.channels();
        out->type = image->mat.depth() == CV_8U ? PT_PIXEL_U8 : PT_PIXEL_F32;
    });
}

PT_API pt_status pt_image_read_pixels(const pt_image* image, void* buffer, size_t capacity) {
    return guarded([&] {
        need(image, "image");
        need(buffer, "buffer");
        const size_t n = byte_size(image->mat);
        if (capacity < n) pt::fail(pt::Status::BufferTooSmall, "buffer: needs " + std::to_string(n) + " bytes, has " + std::to_string(capacity));
        const cv::Mat m = image->mat.isContinuous() ? image->mat : image->mat.clone();
        std::memcpy(buffer, m.data, n);
    });
}

PT_API pt_status pt_image_write_pixels(pt_image* image, const void* buffer, size_t size) {
    return guarded([&] {
        need(image, "image");
        need(buffer, "buffer");
        const size_t n = byte_size(image->mat);
        if (size != n) pt::fail(pt::Status::InvalidArgument, "size_bytes: the image holds " + std::to_string(n) + " bytes, got " + std::to_string(size));
        std::memcpy(image->mat.data, buffer, n);
    });
}

/* ---------------------------------------------------------------- cameras */

PT_API void pt_camera_desc_defaults(pt_camera_desc* d) {
    if (!d) return;
    std::memset(d, 0, sizeof *d);
    d->struct_size = sizeof *d;
    const pt::CameraModel m = pt::CameraModel::pinhole_from_fov(1280, 720, 60);
    std::strcpy(d->lensmodel, m.lensmodel().c_str());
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
        d.struct_size = out->struct_size;
        std::strcpy(d.lensmodel, m.lensmodel().c_str());
        d.num_intrinsics = static_cast<int32_t>(m.intrinsics().size());
        for (size_t i = 0; i < m.intrinsics().size(); ++i) d.intrinsics[i] = m.intrinsics()[i];
        d.width = m.width();
        d.height = m.height();
        std::memcpy(out, &d, out->struct_size);
    });
}

PT_API pt_status pt_camera_project(const pt_camera* camera, const double* points, size_t n, double* pixels, size_t capacity) {
    return guarded([&] {
        need(camera, "camera");
        need(points, "points");
        need(pixels, "pixels_out");
        if (capacity < 2 * n) pt::fail(pt::Status::BufferTooSmall, "pixels_out: needs " + std::to_string(2 * n) + " doubles");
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
        if (capacity < 3 * n) pt::fail(pt::Status::BufferTooSmall, "rays_out: needs " + std::to_string(3 * n) + " doubles");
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
        from_pose(pt::look_at({eye[0], eye[1], eye[2]}, {target[0], target[1], target[2]}, {up[0], up[1], up[2]}), out);
    });
}

PT_API void pt_rig_defaults(pt_rig* rig) {
    if (rig) from_rig(pt::Rig(), rig);
}

PT_API pt_status pt_rig_load(const char* path, pt_rig* out) {
    return guarded([&] {
        need(path, "path");
        need(out, "out");
        from_rig(pt::load_rig(path), out);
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
    o->sphere_fresnel = d.sphere_fresnel;
    o->gain = d.gain;
    o->response = {static_cast<pt_response_kind>(d.response.kind), d.response.gamma};
    o->noise_sigma = d.noise_sigma;
    o->shot_noise = d.shot_noise;
    o->supersampling = d.supersampling;
    o->threads = d.threads;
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
        s.sphere_fresnel = o.sphere_fresnel;
        s.gain = o.gain;
        s.response = to_response(o.response);
        s.noise_sigma = o.noise_sigma;
        s.shot_noise = o.shot_noise;
        s.supersampling = o.supersampling;
        s.threads = o.threads;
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
}

PT_API pt_status pt_studio_write_sequence(const pt_studio* studio, const pt_sequence_options* options, const char* out_dir,
                                          pt_progress_fn progress, void* user) {
    return guarded([&] {
        need(studio, "studio");
        need_struct(options, "options");
        need(out_dir, "out_dir");
        const pt_sequence_options o = read_struct(options, pt_sequence_options_defaults);
        pt::require(o.exposure_count >= 0 && o.exposure_count <= 8, "options.exposure_count: must be 0..8");
        pt::SequenceOptions s;
        s.frame_count = o.frame_count;
        s.fps = o.fps;
        s.exposures_s.assign(o.exposures_s, o.exposures_s + o.exposure_count);
        s.orbit_radius_m = o.orbit_radius_m;
        s.orbit_height_m = o.orbit_height_m;
        s.orbit_start_deg = o.orbit_start_deg;
        s.orbit_sweep_deg = o.orbit_sweep_deg;
        s.seed = o.seed;
        s.truth_env_height = o.truth_env_height;
        pt::write_sequence(studio->studio, s, out_dir, [&](double f, const char* stage) {
            return !progress || progress(user, f, stage) == 0;
        });
    });
}

/* ---------------------------------------------------------------- unwrap and lighting */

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


/* ---------------------------------------------------------------- hdr */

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
        pt_hdr_calibrate_options o;
        pt_hdr_calibrate_options_defaults(&o);
        if (options) {
            need_struct(options, "options");
            o = read_struct(options, pt_hdr_calibrate_options_defaults);
        }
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
            const uint32_t size = report->struct_size;
            pt_hdr_calibration_report out{};
            out.struct_size = size;
            out.frame_count = static_cast<int32_t>(folder.frames.size());
            for (int i = 0; i < 3; ++i) out.samples[i] = r.samples[i], out.rms_log_residual[i] = r.rms_log_residual[i];
            std::memcpy(report, &out, size);
        }
    });
}

PT_API pt_status pt_hdr_response_load(const char* path, float* linear_out, size_t capacity) {
    return guarded([&] {
        need(path, "path");
        need(linear_out, "linear_out");
        if (capacity < 768) pt::fail(pt::Status::BufferTooSmall, "linear_out: needs 768 floats (3 x 256), capacity " + std::to_string(capacity));
        const pt::Response r = pt::load_response(path);
        for (int c = 0; c < 3; ++c) {
            const auto lut = r.inverse_lut(c);
            std::memcpy(linear_out + 256 * c, lut.data(), 256 * sizeof(float));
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

namespace {

// The response of a merge: the file given, else frames.json's, else sRGB.
pt::Response choose_response(const pt::FrameFolder& folder, const char* response_path, pt_hdr_response_source& source) {
    if (response_path) {
        source = PT_HDR_RESPONSE_FILE;
        return pt::load_response(response_path);
    }
    if (folder.has_response) {
        source = PT_HDR_RESPONSE_FRAMES_JSON;
        return folder.response;
    }
    source = PT_HDR_RESPONSE_ASSUMED_SRGB;
    return pt::Response();  // sRGB
}

pt::MergeOptions to_merge_options(const pt_hdr_merge_options& o) {
    pt::require(o.threads >= 0, "options.threads: must be >= 0");
    pt::MergeOptions m;
    m.low_code = o.low_code;
    m.high_code = o.high_code;
    m.exposure_weighting = o.exposure_weighting != 0;
    m.threads = o.threads;
    return m;
}

}  // namespace

PT_API pt_status pt_hdr_merge(const char* frames_dir, const char* response_path, const pt_hdr_merge_options* options,
                              const char* exr_out, const char* clipped_out, pt_hdr_merge_report* report) {
    return guarded([&] {
        need(frames_dir, "frames_dir");
        need(exr_out, "exr_out");
        if (report) need_struct(report, "report");
        pt_hdr_merge_options o;
        pt_hdr_merge_options_defaults(&o);
        if (options) {
            need_struct(options, "options");
            o = read_struct(options, pt_hdr_merge_options_defaults);
        }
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
            const uint32_t size = report->struct_size;
            pt_hdr_merge_report out{};
            out.struct_size = size;
            out.frame_count = static_cast<int32_t>(folder.frames.size());
            out.response_source = source;
            out.min_exposure_s = out.max_exposure_s = folder.frames[0].exposure_s;
            for (const auto& f : folder.frames) {
                out.min_exposure_s = std::min(out.min_exposure_s, f.exposure_s);
                out.max_exposure_s = std::max(out.max_exposure_s, f.exposure_s);
            }
            out.clipped_pixels = cv::countNonZero(r.clipped);
            cv::Mat w1;
            cv::extractChannel(r.weight, w1, 0);
            cv::Mat none = (w1 <= 0);
            for (int c = 1; c < 3; ++c) {
                cv::extractChannel(r.weight, w1, c);
                none |= (w1 <= 0);
            }
            none &= (r.clipped == 0);
            out.unmeasured_pixels = cv::countNonZero(none);
            double mx = 0;
            cv::minMaxLoc(r.radiance.reshape(1), nullptr, &mx);
            out.max_radiance = mx;
            std::memcpy(report, &out, size);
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
        need(poses, "poses");
        need(env_out, "env_out");
        if (report) need_struct(report, "report");
        pt_hdr_direction_merge_options o;
        pt_hdr_direction_merge_options_defaults(&o);
        if (options) {
            need_struct(options, "options");
            o = read_struct(options, pt_hdr_direction_merge_options_defaults);
        }
        const pt::FrameFolder folder = pt::load_frame_folder(frames_dir);
        if (pose_count != folder.frames.size())
            pt::fail(pt::Status::InvalidArgument, "pose_count: " + std::to_string(pose_count) + " poses for the " +
                                                      std::to_string(folder.frames.size()) + " frames of " + folder.dir + "/frames.json");
        std::vector<pt::Pose> T;
        for (size_t i = 0; i < pose_count; ++i) T.push_back(to_pose(&poses[i]));
        pt_hdr_response_source source;
        const pt::Response response = choose_response(folder, response_path, source);
        pt::DirectionMergeOptions d;
        d.env_height = o.env_height;
        d.min_cos_incidence = o.min_cos_incidence;
        d.merge = to_merge_options(o.merge);
        const pt::Rig r = to_rig(read_struct(rig, pt_rig_defaults));
        const pt::DirectionMergeResult m = pt::merge_directions(folder.frames, T, camera->model, r, response, d);
        auto attributes = pt::hdr_attributes(folder.frames, response);
        attributes["probetool.frame"] = "M";
        pt::save_image(m.env, env_out, true, attributes);
        if (confidence_out) pt::save_image(m.confidence, confidence_out, false, {{"probetool.frame", "M"}});
        if (!report) return;
        bool still = true;
        for (const pt::Pose& p : T) still = still && cv::norm(p.R - T[0].R) < 1e-9 && cv::norm(p.t - T[0].t) < 1e-9;
        const auto lights = pt::find_clipped_lights(m.env, m.clipped, m.confidence);
        std::vector<pt::ShadowRecovery> shadows;
        if (still && !lights.empty())
            shadows = pt::recover_from_shadows(lights, m, pt::merge_image(folder.frames, response, d.merge), camera->model, r, T[0]);
        const uint32_t size = report->struct_size;
        auto out = std::make_unique<pt_hdr_direction_merge_report>();
        std::memset(out.get(), 0, sizeof *out);
        out->struct_size = size;
        out->frame_count = static_cast<int32_t>(folder.frames.size());
        out->response_source = source;
        out->static_camera = still ? 1 : 0;
        out->coverage = cv::countNonZero(m.confidence > 0) / static_cast<double>(m.confidence.total());
        out->clipped_texels = cv::countNonZero(m.clipped);
        out->clipped_light_count = static_cast<int32_t>(lights.size());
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
            std::snprintf(l.why_not_recovered, PT_HDR_WHY_CAPACITY, "%s", why.c_str());
        }
        std::memcpy(report, out.get(), size);
    });
}

}  // extern "C"
