// The C ABI: each function converts its arguments, calls the stages, and turns every
// exception into a pt_status plus a thread-local message. Nothing throws past this file.
#include "probetool/probetool.h"

#include "ball/ball.hpp"
#include "calibration/intrinsics.hpp"
#include "calibration/reflectance.hpp"
#include "calibration/sphere_frames.hpp"
#include "calibration/targets.hpp"
#include "camera/camera_model.hpp"
#include "capture/capture.hpp"
#include "core/error.hpp"
#include "core/rig.hpp"
#include "hdr/hdr.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"
#include "lighting/lighting_json.hpp"
#include "lighting/lights.hpp"
#include "lighting/prefilter.hpp"
#include "lighting/sh.hpp"
#include "marker/marker.hpp"
#include "probe/live_probe.hpp"
#include "probe/probe.hpp"
#include "probe/sphere_map.hpp"
#include "sphere/sphere.hpp"
#include "studio/board.hpp"
#include "studio/studio.hpp"
#include "unwrap/unwrap.hpp"

#include <cstddef>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <new>
#include <optional>
#include <string>

struct pt_image { cv::Mat mat; };
struct pt_camera { pt::CameraModel model; };
struct pt_studio { pt::Studio studio; };
struct pt_marker_tracker { pt::MarkerTracker tracker; };
struct pt_probe {
    pt::Probe probe;
    std::optional<pt::ProbeResult> last;  // the last processed frame's result (frames.jsonl)
    double last_exposure_s = 0;
};
struct pt_source { std::unique_ptr<pt::FrameSource> source; pt::ThreadedSource* threaded = nullptr; };
struct pt_light_tracker { pt::LightTracker tracker; };
struct pt_prefilter_chain { pt::PrefilterChain chain; };
struct pt_live_probe { std::unique_ptr<pt::LiveProbe> live; };
struct pt_snapshot { std::shared_ptr<const pt::LiveSnapshot> s; };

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

// Copies `value` into a caller's struct of `out->struct_size` bytes (possibly an older, smaller
// struct: the fields it has), and says how much was written.
template <typename T>
void write_struct(const T& value, T* out, const char* name) {
    const uint32_t n = std::min<uint32_t>(out->struct_size, sizeof(T));
    if (n < sizeof(uint32_t)) pt::fail(pt::Status::InvalidArgument, std::string(name) + ".struct_size: set it to sizeof");
    std::memcpy(out, &value, n);
    out->struct_size = n;
}

// The caller's options (checked, possibly an older, smaller struct), or the defaults for NULL.
template <typename T>
T options_or_defaults(const T* options, void (*defaults)(T*)) {
    if (!options) {
        T out;
        defaults(&out);
        return out;
    }
    need_struct(options, "options");
    return read_struct(options, defaults);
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
    // An older caller's struct ends before the appended field: the default (constant).
    if (r.struct_size >= offsetof(pt_rig, sphere_fresnel) + sizeof r.sphere_fresnel) rig.sphere_fresnel = r.sphere_fresnel;
    rig.validate("rig");
    return rig;
}

pt_rig rig_of(const pt::Rig& rig) {
    pt_rig out;
    std::memset(&out, 0, sizeof out);
    out.struct_size = sizeof out;
    if (rig.marker_family.size() >= PT_FAMILY_NAME_CAPACITY) pt::fail(pt::Status::Format, "marker.family: name too long");
    std::memcpy(out.marker_family, rig.marker_family.c_str(), rig.marker_family.size() + 1);
    out.marker_id = rig.marker_id;
    out.marker_size_m = rig.marker_size_m;
    for (int i = 0; i < 3; ++i) {
        out.sphere_center_m[i] = rig.sphere_center_m[i];
        out.sphere_reflectance[i] = rig.sphere_reflectance[i];
    }
    out.sphere_radius_m = rig.sphere_radius_m;
    out.sphere_fresnel = rig.sphere_fresnel;
    return out;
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

/* ---------------------------------------------------------------- photographs */

// C++ helpers of this block (templates cannot have C linkage).
extern "C++" {
namespace {

template <typename T>
void put(const std::optional<T>& v, int32_t& has, T& out) {
    has = v.has_value() ? 1 : 0;
    out = v.value_or(T{});
}

template <typename T>
std::optional<T> take(int32_t has, T v) {
    return has ? std::optional<T>(v) : std::nullopt;
}

void put_text(const std::optional<std::string>& v, int32_t& has, char (&out)[PT_PHOTO_TEXT_CAPACITY]) {
    has = v.has_value() ? 1 : 0;
    std::memset(out, 0, sizeof out);
    if (v) std::memcpy(out, v->data(), std::min(v->size(), sizeof out - 1));
}

pt_photo_metadata photo_metadata_of(const pt::PhotoMetadata& m) {
    pt_photo_metadata out;
    std::memset(&out, 0, sizeof out);
    out.struct_size = sizeof out;
    put(m.exposure_s, out.has_exposure_s, out.exposure_s);
    put(m.iso, out.has_iso, out.iso);
    put(m.gain, out.has_gain, out.gain);
    put(m.f_number, out.has_f_number, out.f_number);
    put(m.focal_length_mm, out.has_focal_length_mm, out.focal_length_mm);
    put(m.focal_length_35mm, out.has_focal_length_35mm, out.focal_length_35mm);
    put(m.focal_plane_px_per_mm_x, out.has_focal_plane_px_per_mm_x, out.focal_plane_px_per_mm_x);
    put(m.focal_plane_px_per_mm_y, out.has_focal_plane_px_per_mm_y, out.focal_plane_px_per_mm_y);
    put(m.sensor_width_mm, out.has_sensor_width_mm, out.sensor_width_mm);
    put(m.sensor_height_mm, out.has_sensor_height_mm, out.sensor_height_mm);
    put(m.orientation, out.has_orientation, out.orientation);
    put_text(m.make, out.has_make, out.make);
    put_text(m.model, out.has_model, out.model);
    return out;
}

pt::PhotoMetadata photo_metadata_from(const pt_photo_metadata& in) {
    pt_photo_metadata m;
    std::memset(&m, 0, sizeof m);
    std::memcpy(&m, &in, std::min<size_t>(in.struct_size, sizeof m));  // an older struct: the rest absent
    pt::PhotoMetadata out;
    out.exposure_s = take(m.has_exposure_s, m.exposure_s);
    out.iso = take(m.has_iso, m.iso);
    out.gain = take(m.has_gain, m.gain);
    out.f_number = take(m.has_f_number, m.f_number);
    out.focal_length_mm = take(m.has_focal_length_mm, m.focal_length_mm);
    out.focal_length_35mm = take(m.has_focal_length_35mm, m.focal_length_35mm);
    out.focal_plane_px_per_mm_x = take(m.has_focal_plane_px_per_mm_x, m.focal_plane_px_per_mm_x);
    out.focal_plane_px_per_mm_y = take(m.has_focal_plane_px_per_mm_y, m.focal_plane_px_per_mm_y);
    out.sensor_width_mm = take(m.has_sensor_width_mm, m.sensor_width_mm);
    out.sensor_height_mm = take(m.has_sensor_height_mm, m.sensor_height_mm);
    out.orientation = take(m.has_orientation, m.orientation);
    if (m.has_make) out.make = std::string(m.make, strnlen(m.make, sizeof m.make));
    if (m.has_model) out.model = std::string(m.model, strnlen(m.model, sizeof m.model));
    return out;
}

pt_photo_info photo_info_of(const pt::PhotoInfo& i) {
    pt_photo_info out;
    std::memset(&out, 0, sizeof out);
    out.struct_size = sizeof out;
    out.format = static_cast<pt_photo_format>(i.format);
    out.width = i.width;
    out.height = i.height;
    out.channels = i.channels;
    out.bits = i.bits;
    out.linear = i.linear ? 1 : 0;
    out.metadata = photo_metadata_of(i.metadata);
    return out;
}

pt::PhotoReadOptions photo_options(const pt_photo_options* options) {
    const pt_photo_options o = options_or_defaults(options, pt_photo_options_defaults);
    pt::require(o.max_pixels > 0, "options.max_pixels: must be > 0");
    pt::PhotoReadOptions out;
    out.max_pixels = o.max_pixels;
    out.apply_orientation = o.apply_orientation != 0;
    out.raw_half_size = o.raw_half_size != 0;
    return out;
}

}  // namespace
}  // extern "C++"

PT_API void pt_photo_options_defaults(pt_photo_options* options) {
    if (!options) return;
    const pt::PhotoReadOptions d;
    options->struct_size = sizeof *options;
    options->max_pixels = d.max_pixels;
    options->apply_orientation = d.apply_orientation ? 1 : 0;
    options->raw_half_size = d.raw_half_size ? 1 : 0;
}

PT_API pt_status pt_photo_info_read(const char* path, const pt_photo_options* options, pt_photo_info* out) {
    return guarded([&] {
        need(path, "path");
        need_struct(out, "out");
        write_struct(photo_info_of(pt::read_photo_info(path, photo_options(options))), out, "out");
    });
}

PT_API pt_status pt_photo_load(const char* path, const pt_photo_options* options, pt_image** image_out, pt_photo_info* info_out) {
    return guarded([&] {
        need(path, "path");
        need(image_out, "image_out");
        if (info_out) need_struct(info_out, "info_out");
        pt::Photo photo = pt::read_photo(path, photo_options(options));
        cv::Mat m = std::move(photo.image);
        if (m.depth() == CV_16U) m.convertTo(m, CV_MAKETYPE(CV_32F, m.channels()), 1.0 / 65535.0);
        if (info_out) write_struct(photo_info_of(photo.info), info_out, "info_out");
        *image_out = new pt_image{std::move(m)};
    });
}

PT_API pt_status pt_photo_write_jpeg(const pt_image* rgb8, const char* path, int32_t quality, const pt_photo_metadata* metadata) {
    return guarded([&] {
        need(rgb8, "rgb8");
        need(path, "path");
        if (metadata) need_struct(metadata, "metadata");
        pt::write_jpeg(path, rgb8->mat, quality, metadata ? photo_metadata_from(*metadata) : pt::PhotoMetadata{});
    });
}

PT_API pt_status pt_photo_write_dng(const pt_image* linear_rgb, const char* path, const pt_photo_metadata* metadata) {
    return guarded([&] {
        need(linear_rgb, "linear_rgb");
        need(path, "path");
        if (metadata) need_struct(metadata, "metadata");
        const cv::Mat& m = linear_rgb->mat;
        pt::require(m.type() == CV_32FC3, std::string(path) + ": pt_photo_write_dng needs a PT_PIXEL_F32 RGB image");
        double lo, hi;
        cv::minMaxLoc(m.reshape(1), &lo, &hi);
        pt::require(lo >= 0 && hi <= 1 && std::isfinite(hi), std::string(path) + ": DNG values must be in [0,1] (1 = white level), they span " +
                                                                 std::to_string(lo) + ".." + std::to_string(hi));
        cv::Mat u16;
        m.convertTo(u16, CV_16UC3, 65535.0);
        pt::write_dng(path, u16, metadata ? photo_metadata_from(*metadata) : pt::PhotoMetadata{});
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
    if (rig) *rig = rig_of(pt::Rig());
}

PT_API pt_status pt_rig_load(const char* path, pt_rig* out) {
    return guarded([&] {
        need(path, "path");
        need(out, "out");
        const pt_rig loaded = rig_of(pt::load_rig(path));
        write_struct(loaded, out, "out");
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

namespace {

std::optional<pt::Rig::Sphere> to_second_sphere(const pt_second_sphere* second) {
    need(second, "second");
    if (second->struct_size < sizeof(pt_second_sphere)) pt::fail(pt::Status::InvalidArgument, "second.struct_size: too small");
    std::optional<pt::Rig::Sphere> s;
    if (second->present) {
        s.emplace();
        s->center_m = pt::Vec3(second->center_m[0], second->center_m[1], second->center_m[2]);
        s->radius_m = second->radius_m;
        s->reflectance = pt::Vec3(second->reflectance[0], second->reflectance[1], second->reflectance[2]);
        s->fresnel = second->fresnel;
    }
    return s;
}

}  // namespace

PT_API pt_status pt_studio_create_two_spheres(const pt_studio_options* options, const pt_camera* camera,
                                              const pt_second_sphere* second_sphere, const pt_point_light* lights,
                                              size_t light_count, pt_studio** out) {
    return guarded([&] {
        need(out, "out");
        if (light_count) need(lights, "lights");
        // The plain studio's options as pt_studio_create reads them, then the scene's content.
        pt_studio* plain = nullptr;
        if (const pt_status st = pt_studio_create(options, camera, &plain); st != PT_OK) pt::fail(static_cast<pt::Status>(st), g_last_error);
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
        s.jpeg_quality = o.jpeg_quality;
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
        r.struct_size = out->struct_size;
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
        std::memcpy(out, &r, out->struct_size);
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
        r.struct_size = out->struct_size;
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
        std::memcpy(out, &r, out->struct_size);
    });
}

/* ---------------------------------------------------------------- probe */

PT_API const char* pt_probe_state_name(pt_probe_state state) {
    if (state < PT_PROBE_TRACKING || state > PT_PROBE_TOO_BRIGHT) return "unknown";
    return pt::probe_state_name(static_cast<pt::ProbeState>(state));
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

namespace {

// pt_probe_options -> the probe's; `response_given`: a response file replaced the curve.
pt::ProbeOptions to_probe_options(const pt_probe_options* options, bool* response_given = nullptr) {
    pt_probe_options o = options_or_defaults(options, pt_probe_options_defaults);
    pt::ProbeOptions p;
    p.env_height = o.env_height;
    p.response = to_response(o.response);
    p.min_cos_incidence = o.min_cos_incidence;
    p.threads = o.threads;
    p.accumulator.half_life_frames = o.half_life_frames;
    p.accumulator.refresh_median_change = o.refresh_median_change;
    p.accumulator.refresh_energy_change = o.refresh_energy_change;
    p.accumulator.refresh_frames = o.refresh_frames;
    p.max_edge_width_px = o.max_edge_width_px;
    p.max_dark_fraction = o.max_dark_fraction;
    p.dark_code = o.dark_code;
    p.max_bright_fraction = o.max_bright_fraction;
    p.bright_code = o.bright_code;
    p.min_pattern_match = o.min_pattern_match;
    p.refine_sphere = o.refine_sphere != 0;
    if (o.response_path) p.response = pt::load_response(o.response_path);
    if (response_given) *response_given = o.response_path != nullptr;
    p.check_exposure = o.check_exposure != 0;
    p.hdr_weighting = o.hdr_weighting != 0;
    p.lighting = o.lighting != 0;
    if (o.light_method < PT_LIGHT_METHOD_PAPER || o.light_method > PT_LIGHT_METHOD_ADAPTIVE)
        pt::fail(pt::Status::InvalidArgument, "options.light_method: " + std::to_string(o.light_method) + " is not a pt_light_method");
    p.lights.method = static_cast<pt::LightMethod>(o.light_method);
    p.bracket_hold_frames = o.bracket_hold_frames;
    if (o.bracket < PT_PROBE_BRACKET_AUTO || o.bracket > PT_PROBE_BRACKET_OFF)
        pt::fail(pt::Status::InvalidArgument, "options.bracket: " + std::to_string(o.bracket) + " is not a pt_probe_bracket");
    p.bracket = static_cast<pt::BracketMode>(o.bracket);
    p.min_usable_fraction = o.min_usable_fraction;
    p.auto_exposure = o.auto_exposure != 0;
    return p;
}

// The probe's result as the ABI has it, for a caller struct of `struct_size` bytes.
pt_probe_result to_probe_result(const pt::ProbeResult& res, uint32_t struct_size) {
    pt_probe_result r;
    std::memset(&r, 0, sizeof r);
    r.struct_size = struct_size;
    r.index = res.index;
    r.timestamp_s = res.timestamp_s;
    r.state = static_cast<pt_probe_state>(res.state);
    r.updated = res.updated;
    r.refreshed = res.refreshed;
    r.pose_valid = res.pose_valid;
    if (res.pose_valid) from_pose(res.pose, &r.pose);
    r.sphere_center_px[0] = res.sphere_center_px.x;
    r.sphere_center_px[1] = res.sphere_center_px.y;
    r.sphere_radius_px = res.sphere_radius_px;
    for (int i = 0; i < 3; ++i) r.sphere_center_c_m[i] = res.sphere_center_c[i];
    r.sphere_refined = res.sphere_refined;
    r.age_frames = res.age_frames;
    r.age_s = res.age_s;
    r.confidence = res.confidence;
    r.pattern_match = res.pattern_match;
    r.dark_fraction = res.dark_fraction;
    r.bright_fraction = res.bright_fraction;
    r.edge_width_px = res.edge_width_px;
    r.median_change = res.change.median_change;
    r.energy_change = res.change.energy_change;
    const pt::ProbeTimings& t = res.timings;
    r.timings = {t.track_ms, t.pose_ms, t.sphere_ms, t.checks_ms, t.unwrap_ms, t.accumulate_ms, t.total_ms, t.lighting_ms};
    r.pose_held = res.pose_held;
    r.deferred = res.deferred;
    r.deferred_merged = res.deferred_merged;
    r.bracket = res.bracket;
    r.bracket_length = res.bracket_length;
    r.ball_median_code = res.ball_median_code;
    r.next_exposure_s = res.next_exposure_s;
    return r;
}

}  // namespace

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
        const pt_probe_result r = to_probe_result(res, out->struct_size);
        std::memcpy(out, &r, out->struct_size);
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
}

namespace {

// Opens a source as pt_source_open does; `threaded` (may be NULL) receives the capture thread.
std::unique_ptr<pt::FrameSource> open_source_spec(const char* spec, const pt_source_options* options, const pt_camera* default_camera,
                                                  pt::ThreadedSource** threaded_out) {
    need(spec, "spec");
    pt_source_options o = options_or_defaults(options, pt_source_options_defaults);
    pt::require(o.fps > 0, "options.fps: must be > 0");
    pt::require(o.exposure_s >= 0, "options.exposure_s: must be >= 0");
    pt::require(o.studio_frame_count >= 1, "options.studio_frame_count: must be >= 1");
    pt::SourceSpecOptions so;
    so.camera.width = o.width;
    so.camera.height = o.height;
    so.camera.fps = o.fps;
    so.camera.exposure_s = o.exposure_s;
    so.camera.gain = o.gain;
    so.video_exposure_s = o.exposure_s;
    if (o.studio_camera) so.studio_camera = o.studio_camera->model;
    else if (default_camera) so.studio_camera = default_camera->model;
    so.studio_rig = to_rig(o.studio_rig);
    so.studio.orbit.frame_count = o.studio_frame_count;
    so.studio.orbit.fps = o.fps;
    so.studio.loop = o.studio_loop != 0;
    so.studio_ideal = o.studio_ideal != 0;
    pt::require(o.exposure_cycle_count >= 0 && o.exposure_cycle_count <= 64, "options.exposure_cycle_count: must be 0..64");
    if (o.exposure_cycle_count > 0) need(o.exposure_cycle_s, "options.exposure_cycle_s");
    for (int32_t i = 0; i < o.exposure_cycle_count; ++i)
        pt::require(o.exposure_cycle_s[i] > 0 && std::isfinite(o.exposure_cycle_s[i]),
                    "options.exposure_cycle_s[" + std::to_string(i) + "]: must be > 0 seconds");
    if (o.exposure_cycle_count > 0) {
        so.camera.exposures_s.assign(o.exposure_cycle_s, o.exposure_cycle_s + o.exposure_cycle_count);
        so.studio.orbit.exposures_s = so.camera.exposures_s;
    } else if (o.exposure_s > 0) {
        so.studio.orbit.exposures_s = {o.exposure_s};
    }
    auto source = pt::open_source(spec, so);
    if (threaded_out) *threaded_out = nullptr;
    if (!o.threaded) return source;
    auto threaded = std::make_unique<pt::ThreadedSource>(std::move(source));
    if (threaded_out) *threaded_out = threaded.get();
    return threaded;
}

}  // namespace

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
        if (info) {
            pt_frame_info i;
            std::memset(&i, 0, sizeof i);
            i.struct_size = info->struct_size;
            i.index = f.index;
            i.timestamp_s = f.timestamp_s;
            i.exposure_s = f.exposure_s;
            i.gain = f.gain;
            i.has_truth = f.truth_T_cm.has_value();
            if (f.truth_T_cm) from_pose(*f.truth_T_cm, &i.truth_T_cm);
            std::memcpy(info, &i, info->struct_size);
        }
        *frame_out = new pt_image{std::move(f.image)};
    });
}

PT_API pt_status pt_source_response(const pt_source* source, pt_response* out, int32_t* known) {
    return guarded([&] {
        need(source, "source");
        need(out, "out");
        need(known, "known");
        const auto r = source->source->response();
        *known = r.has_value();
        if (r) *out = {static_cast<pt_response_kind>(r->kind), r->gamma};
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

namespace {

void write_lights(const std::vector<pt::Light>& lights, pt_light* out, size_t capacity, size_t* count_out);  // below, with the lighting

pt::LiveProbeOptions to_live_options(const pt_live_options* options) {
    pt_live_options o = options_or_defaults(options, pt_live_options_defaults);
    pt::LiveProbeOptions l;
    l.sh_order = o.sh_order;
    pt::require(o.ggx_count >= 0 && o.ggx_count <= PT_LIVE_MAX_GGX_LEVELS, "live_options.ggx_count: must be 0..16");
    l.ggx_roughness.assign(o.ggx_roughness, o.ggx_roughness + o.ggx_count);
    l.irradiance_height = o.irradiance_height;
    l.source_response = o.use_source_response != 0;
    l.max_frames = o.max_frames;
    if (o.frames_jsonl_path) l.frames_jsonl = o.frames_jsonl_path;
    l.validate();
    return l;
}

const pt::LiveSnapshot& snapshot_of(const pt_snapshot* snapshot) {
    need(snapshot, "snapshot");
    return *snapshot->s;
}

void copy_floats(const cv::Mat& m, float* out, size_t capacity, const char* name) {
    const size_t n = m.total() * m.channels();
    if (capacity < n) pt::fail(pt::Status::BufferTooSmall, std::string(name) + ": needs " + std::to_string(n) + " floats, has " + std::to_string(capacity));
    const cv::Mat c = m.isContinuous() ? m : m.clone();
    std::memcpy(out, c.ptr<float>(), n * sizeof(float));
}

}  // namespace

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
}

PT_API pt_status pt_live_probe_open(const char* spec, const pt_source_options* source_options, const pt_camera* camera,
                                    const pt_rig* rig, const pt_probe_options* probe_options,
                                    const pt_live_options* live_options, pt_live_probe** out) {
    return guarded([&] {
        need(camera, "camera");
        need_struct(rig, "rig");
        need(out, "out");
        bool response_given = false;
        const pt::ProbeOptions p = to_probe_options(probe_options, &response_given);
        const pt::LiveProbeOptions l = to_live_options(live_options);
        const pt::Rig r = to_rig(read_struct(rig, pt_rig_defaults));
        auto source = open_source_spec(spec, source_options, camera, nullptr);
        auto handle = std::make_unique<pt_live_probe>();
        handle->live = std::make_unique<pt::LiveProbe>(std::move(source), camera->model, r, p, l, response_given);
        *out = handle.release();
    });
}

PT_API pt_status pt_live_probe_create(const pt_camera* camera, const pt_rig* rig, const pt_probe_options* probe_options,
                                      const pt_live_options* live_options, pt_live_probe** out) {
    return guarded([&] {
        need(camera, "camera");
        need_struct(rig, "rig");
        need(out, "out");
        const pt::ProbeOptions p = to_probe_options(probe_options);
        const pt::LiveProbeOptions l = to_live_options(live_options);
        auto handle = std::make_unique<pt_live_probe>();
        handle->live = std::make_unique<pt::LiveProbe>(camera->model, to_rig(read_struct(rig, pt_rig_defaults)), p, l);
        *out = handle.release();
    });
}

PT_API pt_status pt_live_probe_push(pt_live_probe* probe, const void* pixels, int32_t width, int32_t height, size_t stride_bytes,
                                    pt_push_format format, double exposure_s, double gain, double timestamp_s) {
    return guarded([&] {
        need(probe, "probe");
        probe->live->push(static_cast<const uint8_t*>(pixels), width, height, stride_bytes, static_cast<pt::PushFormat>(format),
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
        std::snprintf(st.error, sizeof st.error, "%s", probe->live->error().c_str());
        write_struct(st, out, "out");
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
        std::snprintf(i->reason, sizeof i->reason, "%s", s.reason.c_str());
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
        i->result = to_probe_result(s.result, sizeof(pt_probe_result));
        write_struct(*i, out, "out");
    });
}

PT_API pt_status pt_snapshot_maps(const pt_snapshot* snapshot, float* rgb, size_t rgb_capacity, float* confidence,
                                  size_t confidence_capacity) {
    return guarded([&] {
        const pt::LiveSnapshot& s = snapshot_of(snapshot);
        if (!s.has_map) pt::fail(pt::Status::NotFound, "snapshot: no frame went into the map yet");
        if (rgb) copy_floats(s.environment, rgb, rgb_capacity, "rgb");
        if (confidence) copy_floats(s.confidence, confidence, confidence_capacity, "confidence");
    });
}

PT_API pt_status pt_snapshot_sh(const pt_snapshot* snapshot, double* coeffs, size_t capacity, double sh9_out[27],
                                double ambient_sh9_out[27]) {
    return guarded([&] {
        const pt::LiveSnapshot& s = snapshot_of(snapshot);
        if (!s.has_map) pt::fail(pt::Status::NotFound, "snapshot: no frame went into the map yet");
        if (coeffs) {
            if (capacity < 3 * s.sh.c.size())
                pt::fail(pt::Status::BufferTooSmall, "coeffs: needs " + std::to_string(3 * s.sh.c.size()) + " doubles");
            for (size_t k = 0; k < s.sh.c.size(); ++k)
                for (int c = 0; c < 3; ++c) coeffs[3 * k + c] = s.sh.c[k][c];
        }
        if ((sh9_out || ambient_sh9_out) && !s.has_lighting)
            pt::fail(pt::Status::NotFound, "snapshot: no lighting (lighting is off)");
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

PT_API void pt_snapshot_release(pt_snapshot* snapshot) { delete snapshot; }


/* ---------------------------------------------------------------- lighting */

namespace {

pt::Light to_light(const pt_light& l, size_t i) {
    pt::Light out;
    out.id = l.id;
    out.direction = pt::Vec3(l.direction[0], l.direction[1], l.direction[2]);
    out.rgb = cv::Vec3d(l.rgb[0], l.rgb[1], l.rgb[2]);
    out.solid_angle_sr = l.solid_angle_sr;
    out.angular_radius_deg = l.angular_radius_deg;
    out.confidence = l.confidence;
    out.clipped = l.clipped != 0;
    const std::string name = "lights[" + std::to_string(i) + "]";
    for (double v : {l.direction[0], l.direction[1], l.direction[2], l.rgb[0], l.rgb[1], l.rgb[2], l.solid_angle_sr,
                     l.angular_radius_deg, l.confidence})
        if (!std::isfinite(v)) pt::fail(pt::Status::InvalidArgument, name + ": a value is not finite");
    if (std::abs(cv::norm(out.direction) - 1) > 1e-6) pt::fail(pt::Status::InvalidArgument, name + ".direction: not a unit vector");
    return out;
}

pt_light from_light(const pt::Light& l) {
    pt_light out{};
    out.id = l.id;
    for (int c = 0; c < 3; ++c) out.direction[c] = l.direction[c], out.rgb[c] = l.rgb[c];
    out.solid_angle_sr = l.solid_angle_sr;
    out.angular_radius_deg = l.angular_radius_deg;
    out.confidence = l.confidence;
    out.clipped = l.clipped ? 1 : 0;
    return out;
}

std::vector<pt::Light> to_lights(const pt_light* lights, size_t count) {
    if (count) need(lights, "lights");
    std::vector<pt::Light> out;
    for (size_t i = 0; i < count; ++i) out.push_back(to_light(lights[i], i));
    return out;
}

void write_lights(const std::vector<pt::Light>& lights, pt_light* out, size_t capacity, size_t* count_out) {
    if (lights.size() > capacity)
        pt::fail(pt::Status::BufferTooSmall, "lights_out: needs " + std::to_string(lights.size()) + " lights, has " + std::to_string(capacity));
    if (!lights.empty()) need(out, "lights_out");
    for (size_t i = 0; i < lights.size(); ++i) out[i] = from_light(lights[i]);
    *count_out = lights.size();
}

pt::Sh9 to_sh9(const double* c, const char* name) {
    need(c, name);
    pt::Sh9 sh;
    for (int k = 0; k < 9; ++k) {
        sh[k] = cv::Vec3d(c[3 * k], c[3 * k + 1], c[3 * k + 2]);
        for (int i = 0; i < 3; ++i)
            if (!std::isfinite(c[3 * k + i])) pt::fail(pt::Status::InvalidArgument, std::string(name) + ": not finite");
    }
    return sh;
}

const cv::Mat& env_of(const pt_image* env) {
    need(env, "env");
    if (env->mat.type() != CV_32FC3 || env->mat.cols != 2 * env->mat.rows)
        pt::fail(pt::Status::InvalidArgument, "env: must be a float RGB image of width 2 x height");
    return env->mat;
}

}  // namespace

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
        pt::require(o.method >= PT_LIGHT_METHOD_PAPER && o.method <= PT_LIGHT_METHOD_ADAPTIVE, "options.method: unknown");
        pt::LightOptions l;
        l.method = static_cast<pt::LightMethod>(o.method);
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
        if (x.lights.size() > capacity)
            pt::fail(pt::Status::BufferTooSmall, "lights_out: needs " + std::to_string(x.lights.size()) + " lights, has " + std::to_string(capacity));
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
        pt::LightingFrame f;
        f.sh9 = to_sh9(sh9, "sh9");
        f.ambient_sh9 = to_sh9(ambient_sh9, "ambient_sh9");
        f.lights = to_lights(lights, count);
        pt::write_lighting_json(f, path);
    });
}

PT_API pt_status pt_lighting_append_jsonl(const char* path, double timestamp_s, const double sh9[27], const double ambient_sh9[27],
                                          const pt_light* lights, size_t count) {
    return guarded([&] {
        need(path, "path");
        pt::LightingFrame f;
        f.sh9 = to_sh9(sh9, "sh9");
        f.ambient_sh9 = to_sh9(ambient_sh9, "ambient_sh9");
        f.lights = to_lights(lights, count);
        pt::append_lighting_jsonl(f, timestamp_s, path);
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
        pt::require(kind == PT_LOBE_PHONG || kind == PT_LOBE_GGX, "kind: unknown");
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
        if (!(io.folds >= 2 && io.folds <= 20)) pt::fail(pt::Status::InvalidArgument, "options.folds: must be in 2..20");
        if (!(io.auto_tolerance >= 0 && io.auto_tolerance < 1))
            pt::fail(pt::Status::InvalidArgument, "options.auto_tolerance: must be in [0, 1)");
        const pt::Chessboard b = pt::parse_board(board);
        const pt::IntrinsicsResult r = pt::calibrate_camera_files(paths, b, io, [&](double f, const char* stage) {
            return !progress || progress(user, f, stage) == 0;
        });
        r.camera.save(camera_out_path);
        if (report_path) pt::write_intrinsics_report(r, b, report_path);
        if (result_out) {
            pt_calibrate_camera_result out{};
            out.struct_size = sizeof out;
            std::snprintf(out.lensmodel, sizeof out.lensmodel, "%s", r.camera.lensmodel().c_str());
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
            write_struct(out, result_out, "result_out");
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

PT_API pt_status pt_calibrate_sphere(const char* const* image_paths, size_t image_count, const pt_camera* camera,
                                     const pt_rig* nominal, const pt_calibrate_sphere_options* options,
                                     const char* report_path, pt_progress_fn progress, void* user, pt_rig* rig_out,
                                     pt_calibrate_sphere_result* result_out) {
    return guarded([&] {
        need(image_paths, "image_paths");
        need(camera, "camera");
        need_struct(nominal, "nominal");
        need_struct(options, "options");
        need(rig_out, "rig_out");
        std::vector<std::string> paths;
        for (size_t i = 0; i < image_count; ++i) {
            need(image_paths[i], "image_paths[i]");
            paths.emplace_back(image_paths[i]);
        }
        if (paths.empty()) pt::fail(pt::Status::InvalidArgument, "image_paths: no images given");
        const pt_calibrate_sphere_options o = read_struct(options, pt_calibrate_sphere_options_defaults);
        if (!(o.radius_m >= 0 && std::isfinite(o.radius_m))) pt::fail(pt::Status::InvalidArgument, "options.radius_m: must be >= 0");
        if (!(o.loss_px > 0)) pt::fail(pt::Status::InvalidArgument, "options.loss_px: must be > 0");
        if (o.min_views < 2) pt::fail(pt::Status::InvalidArgument, "options.min_views: must be >= 2");
        if (!(o.guess_tolerance_m > 0 && o.guess_tolerance_m <= 0.5))
            pt::fail(pt::Status::InvalidArgument, "options.guess_tolerance_m: must be in (0, 0.5] metres");
        pt::Rig rig = to_rig(read_struct(nominal, pt_rig_defaults));
        pt::SphereFramesOptions so;
        so.solve.radius_m = o.radius_m;
        so.solve.loss_px = o.loss_px;
        so.solve.min_views = o.min_views;
        so.solve.min_spread_deg = o.min_spread_deg;
        so.solve.min_radius_px = o.min_radius_px;
        so.guess_tolerance_m = o.guess_tolerance_m;
        pt::SphereFramesResult r;
        if (o.holdout_every > 0) {
            // Which views are usable is known only after detection: detect, then hold out.
            r = pt::calibrate_sphere_frames(paths, camera->model, rig, so, [&](double f, const char* stage) {
                return !progress || progress(user, 0.5 * f, stage) == 0;
            });
            for (int i = o.holdout_every - 1; i < static_cast<int>(r.views.size()); i += o.holdout_every) so.solve.holdout.push_back(i);
            const std::vector<std::string> rejected = r.rejected;
            r = pt::calibrate_sphere_frames(r.files, camera->model, rig, so, [&](double f, const char* stage) {
                return !progress || progress(user, 0.5 + 0.5 * f, stage) == 0;
            });
            r.rejected = rejected;
        } else {
            r = pt::calibrate_sphere_frames(paths, camera->model, rig, so, [&](double f, const char* stage) {
                return !progress || progress(user, f, stage) == 0;
            });
        }
        if (report_path) {
            pt::write_sphere_report(r.sphere, r.views, report_path, r.rejected);
            pt::write_sphere_plots(r, camera->model, std::filesystem::path(report_path).parent_path().string());
        }
        rig.sphere_center_m = r.sphere.center_m;
        rig.sphere_radius_m = r.sphere.radius_m;
        write_struct(rig_of(rig), rig_out, "rig_out");
        if (result_out) {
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
            std::snprintf(out.rejected, sizeof out.rejected, "%s", why.c_str());
            write_struct(out, result_out, "result_out");
        }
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
        pt::require(capacity >= static_cast<size_t>(count), "capacity: " + std::to_string(capacity) + " < count " + std::to_string(count));
        pt::require(max_tilt_deg >= 0 && max_tilt_deg < 80, "max_tilt_deg: must be in [0, 80) (0: 45)");
        const auto poses = pt::board_poses(camera->model, pt::parse_board(board), count, seed, max_tilt_deg > 0 ? max_tilt_deg : 45);
        for (int i = 0; i < count; ++i) from_pose(poses[i], &poses_out[i]);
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
        const pt::DirectionMergeResult m = pt::merge_directions(folder.frames, T, camera->model, r, response, d);
        auto attributes = pt::hdr_attributes(folder.frames, response);
        attributes["probetool.frame"] = "M";
        pt::save_image(m.env, env_out, true, attributes);
        if (confidence_out) pt::save_image(m.confidence, confidence_out, false, {{"probetool.frame", "M"}});
        if (!report) return;
        bool still = true;
        // Poses from the tag: still when they differ by less than the tracker's noise.
        for (const pt::Pose& p : T)
            still = still && (poses ? cv::norm(p.R - T[0].R) < 1e-9 && cv::norm(p.t - T[0].t) < 1e-9 : !pt::camera_moved(T[0], p));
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
            std::snprintf(l.why_not_recovered, PT_HDR_WHY_CAPACITY, "%s", why.c_str());
        }
        std::memcpy(report, out.get(), size);
    });
}

/* ---------------------------------------------------------------- ball */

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
        if (image_reports && image_report_capacity < total)
            pt::fail(pt::Status::BufferTooSmall, "image_reports: capacity " + std::to_string(image_report_capacity) + ", " +
                                                     std::to_string(total) + " needed");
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
            for (size_t i = 0; i < r.images.size(); ++i) {
                const pt::BallImageReport& s = r.images[i];
                pt_ball_image_report& d = image_reports[i];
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
                std::snprintf(d.camera, sizeof d.camera, "%s", s.camera.c_str());
                std::snprintf(d.exposure_source, sizeof d.exposure_source, "%s", s.exposure_source.c_str());
                std::snprintf(d.why, sizeof d.why, "%s", s.why.c_str());
            }
        if (!report) return;
        pt_ball_report out{};
        out.struct_size = sizeof out;
        out.image_count = static_cast<int32_t>(r.images.size());
        out.perspective = r.mapping == "perspective" ? 1 : r.mapping.rfind("far", 0) == 0 ? 0 : 2;
        std::snprintf(out.mapping, sizeof out.mapping, "%s", r.mapping.c_str());
        std::snprintf(out.response_source, sizeof out.response_source, "%s", r.response_source.c_str());
        std::snprintf(out.blind_spot, sizeof out.blind_spot, "%s", r.blind_spot.c_str());
        out.coverage = r.coverage;
        out.clipped_texels = r.clipped_texels;
        out.clipped_solid_angle_sr = r.clipped_solid_angle_sr;
        out.back_used = r.blind_spot.rfind("filled", 0) == 0 ? 1 : 0;
        for (int i = 0; i < 9; ++i) out.back_rotation[i] = r.back_rotation.val[i];
        out.back_alignment_residual = r.back_alignment_residual;
        for (int i = 0; i < 3; ++i) out.dominant_direction[i] = r.dominant_direction[i];
        out.light_count = r.light_count;
        write_struct(out, report, "report");
    });
}

/* ---------------------------------------------------------------- probe lighting */

namespace {

const pt::LightingFrame& probe_lighting(const pt_probe* probe) {
    need(probe, "probe");
    if (!probe->probe.has_lighting())
        pt::fail(pt::Status::NotFound, "probe: no lighting yet (no frame went into the map, or lighting is off)");
    return probe->probe.lighting();
}

}  // namespace

PT_API pt_status pt_probe_lighting(const pt_probe* probe, pt_light* lights_out, size_t capacity, size_t* count_out,
                                   double sh9_out[27], double ambient_sh9_out[27]) {
    return guarded([&] {
        need(count_out, "count_out");
        const pt::LightingFrame& l = probe_lighting(probe);
        *count_out = l.lights.size();  // also when the buffer is too small: the number needed
        for (int k = 0; k < 9; ++k)
            for (int c = 0; c < 3; ++c) {
                if (sh9_out) sh9_out[3 * k + c] = l.sh9[k][c];
                if (ambient_sh9_out) ambient_sh9_out[3 * k + c] = l.ambient_sh9[k][c];
            }
        write_lights(l.lights, lights_out, capacity, count_out);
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

/* ---- two spheres */

PT_API pt_status pt_rig_load_second_sphere(const char* path, pt_second_sphere* out) {
    return guarded([&] {
        need(path, "path");
        need(out, "out");
        if (out->struct_size < sizeof(pt_second_sphere)) pt::fail(pt::Status::InvalidArgument, "out.struct_size: too small");
        const pt::Rig rig = pt::load_rig(path);
        *out = pt_second_sphere{};
        out->struct_size = sizeof(pt_second_sphere);
        out->present = rig.second_sphere ? 1 : 0;
        if (!rig.second_sphere) return;
        const pt::Rig::Sphere& s = *rig.second_sphere;
        for (int i = 0; i < 3; ++i) out->center_m[i] = s.center_m[i], out->reflectance[i] = s.reflectance[i];
        out->radius_m = s.radius_m;
        out->fresnel = s.fresnel;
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
        const std::vector<pt::Light>& lights = probe_lighting(probe).lights;
        *count_out = lights.size();
        if (lights.size() > capacity)
            pt::fail(pt::Status::BufferTooSmall, "out: needs " + std::to_string(lights.size()) + " lights, has " + std::to_string(capacity));
        if (!lights.empty()) need(out, "out");
        for (size_t i = 0; i < lights.size(); ++i) {
            const pt::Light& l = lights[i];
            pt_light_near_field& o = out[i];
            o = pt_light_near_field{};
            o.id = l.id;
            o.model = l.positioned ? PT_LIGHT_POINT : l.seen_by_both ? PT_LIGHT_DIRECTIONAL : PT_LIGHT_UNPAIRED;
            o.parallax_deg = l.parallax_deg;
            o.parallax_sigma_deg = l.parallax_sigma_deg;
            for (int c = 0; c < 3; ++c) o.position_m[c] = l.position_m[c], o.position_sigma_m[c] = l.position_sigma_m[c];
        }
    });
}

/* ---------------------------------------------------------------- host helpers */

PT_API pt_status pt_dominant_light(const pt_image* env, double cone_deg, double threshold, double direction_out[3],
                                   double irradiance_out[3], double* solid_angle_sr_out) {
    return guarded([&] {
        const cv::Mat& e = env_of(env);
        pt::require(cone_deg > 0 && cone_deg <= 180, "cone_deg: must be in (0, 180]");
        pt::require(threshold >= 0 && threshold <= 1, "threshold: must be in [0, 1]");
        const pt::DominantLight l = pt::find_dominant_light(e, cone_deg, threshold);
        for (int i = 0; i < 3; ++i) {
            if (direction_out) direction_out[i] = l.direction[i];
            if (irradiance_out) irradiance_out[i] = l.irradiance[i];
        }
        if (solid_angle_sr_out) *solid_angle_sr_out = l.solid_angle_sr;
    });
}

PT_API pt_status pt_sh_evaluate(const double* coeffs, int32_t order, pt_sh_quantity quantity, const double* directions, size_t n,
                                double* rgb_out, size_t capacity) {
    return guarded([&] {
        need(coeffs, "coeffs");
        pt::require(order >= 0 && order <= pt::kMaxShOrder, "order: must be 0..8");
        pt::require(quantity == PT_SH_RADIANCE || quantity == PT_SH_IRRADIANCE, "quantity: not a pt_sh_quantity");
        if (n) need(directions, "directions"), need(rgb_out, "rgb_out");
        if (capacity < 3 * n) pt::fail(pt::Status::BufferTooSmall, "rgb_out: needs " + std::to_string(3 * n) + " doubles");
        pt::ShCoeffs sh;
        sh.order = order;
        for (int k = 0; k < pt::sh_count(order); ++k) {
            sh.c.emplace_back(coeffs[3 * k], coeffs[3 * k + 1], coeffs[3 * k + 2]);
            for (int c = 0; c < 3; ++c)
                if (!std::isfinite(coeffs[3 * k + c])) pt::fail(pt::Status::InvalidArgument, "coeffs: not finite");
        }
        for (size_t i = 0; i < n; ++i) {
            const pt::Vec3 d(directions[3 * i], directions[3 * i + 1], directions[3 * i + 2]);
            if (!(std::abs(cv::norm(d) - 1) < 1e-3)) pt::fail(pt::Status::InvalidArgument, "directions[" + std::to_string(i) + "]: not a unit vector");
            const cv::Vec3d v = quantity == PT_SH_RADIANCE ? pt::sh_radiance(sh, d) : pt::sh_irradiance(sh, d);
            for (int c = 0; c < 3; ++c) rgb_out[3 * i + c] = quantity == PT_SH_IRRADIANCE ? std::max(v[c], 0.0) : v[c];
        }
    });
}

PT_API pt_status pt_luminance(const double* rgb, size_t n, double* out, size_t capacity) {
    return guarded([&] {
        if (n) need(rgb, "rgb"), need(out, "out");
        if (capacity < n) pt::fail(pt::Status::BufferTooSmall, "out: needs " + std::to_string(n) + " doubles");
        for (size_t i = 0; i < n; ++i) out[i] = pt::luminance(cv::Vec3d(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]));
    });
}

PT_API pt_status pt_envmap_directions(int32_t width, int32_t height, double* directions_out, size_t capacity) {
    return guarded([&] {
        pt::require(height >= 1 && height <= 16384 && width == 2 * height, "width, height: need width = 2 x height, 1..16384 rows");
        const size_t n = static_cast<size_t>(width) * height;
        need(directions_out, "directions_out");
        if (capacity < 3 * n) pt::fail(pt::Status::BufferTooSmall, "directions_out: needs " + std::to_string(3 * n) + " doubles");
        for (int v = 0; v < height; ++v)
            for (int u = 0; u < width; ++u) {
                const pt::Vec3 d = pt::envmap_direction(u + 0.5, v + 0.5, width, height);
                for (int c = 0; c < 3; ++c) directions_out[3 * (static_cast<size_t>(v) * width + u) + c] = d[c];
            }
    });
}

PT_API pt_status pt_envmap_texels(int32_t width, int32_t height, const double* directions, size_t n, double* uv_out, size_t capacity) {
    return guarded([&] {
        pt::require(height >= 1 && height <= 16384 && width == 2 * height, "width, height: need width = 2 x height, 1..16384 rows");
        if (n) need(directions, "directions"), need(uv_out, "uv_out");
        if (capacity < 2 * n) pt::fail(pt::Status::BufferTooSmall, "uv_out: needs " + std::to_string(2 * n) + " doubles");
        for (size_t i = 0; i < n; ++i) {
            const cv::Point2d q = pt::envmap_texel(pt::Vec3(directions[3 * i], directions[3 * i + 1], directions[3 * i + 2]), width, height);
            uv_out[2 * i] = q.x;
            uv_out[2 * i + 1] = q.y;
        }
    });
}

PT_API pt_status pt_camera_sphere_maps(const pt_image* env, const pt_image* irradiance, const pt_pose* T_cm, int32_t size,
                                       pt_image** mirror_out, pt_image** diffuse_out) {
    return guarded([&] {
        const pt::Pose T = to_pose(T_cm);
        if (mirror_out) need(env, "env");
        if (diffuse_out) need(irradiance, "irradiance");
        cv::Mat mirror, diffuse;
        pt::camera_sphere_maps(mirror_out ? env->mat : cv::Mat(), diffuse_out ? irradiance->mat : cv::Mat(), T.R, size,
                               mirror_out ? &mirror : nullptr, diffuse_out ? &diffuse : nullptr);
        auto m = std::make_unique<pt_image>(pt_image{mirror});
        auto d = std::make_unique<pt_image>(pt_image{diffuse});
        if (mirror_out) *mirror_out = m.release();
        if (diffuse_out) *diffuse_out = d.release();
    });
}

PT_API pt_status pt_poses_load(const char* path, pt_pose_entry* entries_out, size_t capacity, size_t* count_out) {
    return guarded([&] {
        need(path, "path");
        need(count_out, "count_out");
        const std::vector<pt::PoseEntry> poses = pt::load_poses_json(path);
        if (poses.size() > capacity) {
            *count_out = poses.size();
            pt::fail(pt::Status::BufferTooSmall, "entries_out: needs " + std::to_string(poses.size()) + " entries, has " + std::to_string(capacity));
        }
        if (!poses.empty()) need(entries_out, "entries_out");
        for (size_t i = 0; i < poses.size(); ++i) {
            if (poses[i].file.size() >= PT_POSE_FILE_CAPACITY)
                pt::fail(pt::Status::Format, std::string(path) + ": poses[" + std::to_string(i) + "].file: longer than 255 bytes");
            pt_pose_entry e{};
            from_pose(poses[i].T_cm, &e.T_cm);
            std::memcpy(e.file, poses[i].file.c_str(), poses[i].file.size() + 1);
            entries_out[i] = e;
        }
        *count_out = poses.size();
    });
}

PT_API pt_status pt_source_frame_count(const pt_source* source, int64_t* count_out) {
    return guarded([&] {
        need(source, "source");
        need(count_out, "count_out");
        *count_out = source->source->frame_count();
    });
}

PT_API pt_status pt_probe_append_frame_jsonl(const pt_probe* probe, int64_t frame_index, const char* path) {
    return guarded([&] {
        need(probe, "probe");
        need(path, "path");
        if (!probe->last) pt::fail(pt::Status::NotFound, "probe: no frame processed yet");
        pt::Frame info;
        info.index = frame_index;
        info.timestamp_s = probe->last->timestamp_s;
        info.exposure_s = probe->last_exposure_s;
        pt::append_frame_line(*probe->last, info, probe->probe.has_lighting() ? &probe->probe.lighting() : nullptr, path);
    });
}

}  // extern "C"

/* ---------------------------------------------------------------- mirror reflectance */

PT_API void pt_calibrate_reflectance_options_defaults(pt_calibrate_reflectance_options* o) {
    if (!o) return;
    std::memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    const pt::ReflectanceFramesOptions d;
    o->low_code = d.low_code;
    o->high_code = d.high_code;
    o->min_pixels = d.min_pixels;
}

PT_API pt_status pt_calibrate_reflectance(const char* frames_dir, const char* response_path, const pt_camera* camera,
                                          const pt_rig* rig, const pt_calibrate_reflectance_options* options,
                                          const char* report_path, pt_progress_fn progress, void* user, pt_rig* rig_out,
                                          pt_calibrate_reflectance_result* result_out) {
    return guarded([&] {
        need(frames_dir, "frames_dir");
        need(camera, "camera");
        need_struct(rig, "rig");
        need(rig_out, "rig_out");
        if (result_out && result_out->struct_size < sizeof(uint32_t))
            pt::fail(pt::Status::InvalidArgument, "result_out.struct_size: set it to sizeof");
        const pt_calibrate_reflectance_options o = options_or_defaults(options, pt_calibrate_reflectance_options_defaults);
        pt::ReflectanceFramesOptions ro;
        ro.low_code = o.low_code;
        ro.high_code = o.high_code;
        ro.min_pixels = o.min_pixels;
        if (!(o.low_code >= 0 && o.high_code <= 255 && o.low_code + 2 < o.high_code))
            pt::fail(pt::Status::InvalidArgument, "options.low_code/high_code: need 0 <= low_code < high_code - 2, high_code <= 255");
        if (o.min_pixels < 1) pt::fail(pt::Status::InvalidArgument, "options.min_pixels: must be >= 1");
        pt::Rig r = to_rig(read_struct(rig, pt_rig_defaults));
        const pt::FrameFolder folder = pt::load_frame_folder(frames_dir);
        pt_hdr_response_source source;
        const pt::Response response = choose_response(folder, response_path, source);
        const pt::ReflectanceFramesResult f = pt::calibrate_reflectance_frames(folder, response, camera->model, r, ro,
            [&](double x, const char* stage) { return !progress || progress(user, x, stage) == 0; });
        if (report_path) {
            const char* names[] = {"file", "frames.json", "assumed sRGB"};
            pt::write_reflectance_report(f, r, names[source], report_path);
        }
        r.sphere_reflectance = f.result.reflectance;
        write_struct(rig_of(r), rig_out, "rig_out");
        if (result_out) {
            pt_calibrate_reflectance_result out{};
            out.struct_size = sizeof out;
            const pt::ReflectanceResult& m = f.result;
            for (int c = 0; c < 3; ++c) {
                out.reflectance[c] = m.reflectance[c];
                out.direct_rgb[c] = m.direct_rgb[c];
                out.mirror_rgb[c] = m.mirror_rgb[c];
                out.view_spread[c] = m.view_spread[c];
            }
            out.direct_pixels = m.direct_pixels;
            out.mirror_pixels = m.mirror_pixels;
            out.cells = m.cells;
            out.views_used = static_cast<int32_t>(f.files.size());
            out.views_rejected = static_cast<int32_t>(f.rejected.size());
            out.views_measured = m.views_measured;
            out.time_s = f.time_s;
            out.response_source = source;
            write_struct(out, result_out, "result_out");
        }
    });
}
