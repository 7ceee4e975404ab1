#pragma once
// What every file of the C ABI shares: the handles behind the opaque pointers of probetool.h and
// the translation helpers (argument checks, struct copy-in/out, exceptions to status). Internal
// to the plugin. The helpers have internal linkage in each file; the last error is one per thread.
#include "probetool/probetool.h"
#include "struct_sizes.hpp"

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
#include "studio/studio_source.hpp"
#include "unwrap/unwrap.hpp"

#include <cstddef>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>
#include <algorithm>

namespace pt_abi {
// pt_last_error()'s text, set by guarded() in whichever file ran the call.
inline thread_local std::string g_last_error;
}  // namespace pt_abi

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

template <typename F>
pt_status guarded(F&& body) {
    try {
        body();
        pt_abi::g_last_error.clear();
        return PT_OK;
    } catch (const pt::Error& e) {
        pt_abi::g_last_error = e.what();
        return static_cast<pt_status>(e.status());
    } catch (const cv::Exception& e) {
        pt_abi::g_last_error = std::string("OpenCV: ") + e.what();
        return PT_ERROR_INTERNAL;
    } catch (const std::bad_alloc&) {
        pt_abi::g_last_error = "out of memory";
        return PT_ERROR_INTERNAL;
    } catch (const std::exception& e) {
        pt_abi::g_last_error = e.what();
        return PT_ERROR_INTERNAL;
    } catch (...) {
        pt_abi::g_last_error = "unknown C++ exception";
        return PT_ERROR_INTERNAL;
    }
}

void need(const void* p, const char* name) {
    if (!p) pt::fail(pt::Status::InvalidArgument, std::string(name) + ": NULL");
}

// The int a caller put in an enum argument or field: C and C# may pass any int32, and reading
// one outside the enumerators as the C++ enum type is undefined (UBSan's "not a valid value
// for type"), so range checks and switches read its bytes instead.
template <typename Enum>
int32_t enum_value(const Enum& e) {
    static_assert(std::is_enum_v<Enum> && sizeof(Enum) == sizeof(int32_t), "a C enum of the header");
    int32_t v;
    std::memcpy(&v, &e, sizeof v);
    return v;
}

template <typename T>
void need_struct(const T* p, const char* name) {
    need(p, name);
    if (!pt_abi::is_known_struct_size<T>(p->struct_size))
        pt::fail(pt::Status::InvalidArgument, std::string(name) + ".struct_size: " + std::to_string(p->struct_size) +
                                                  " matches no layout of this struct (set it to sizeof; known: " +
                                                  pt_abi::known_struct_sizes<T>() + ")");
}

// ---- Copy-in and copy-out: the one way structs, arrays and text cross the ABI.
// A function checks every argument first (need_struct / need_capacity on its outputs), builds
// its whole result in locals, and only then copies it out: a failed call writes nothing.

// Copy-in: a possibly older, smaller caller struct over the defaults (zeros when `defaults` is
// NULL: the fields an older caller does not have are absent).
template <typename T>
T read_struct(const T* p, void (*defaults)(T*)) {
    T out;
    if (defaults) defaults(&out);
    else std::memset(&out, 0, sizeof out);
    std::memcpy(&out, p, std::min<size_t>(p->struct_size, sizeof(T)));
    return out;
}

template <typename T, typename = void>
struct has_struct_size : std::false_type {};
template <typename T>
struct has_struct_size<T, std::void_t<decltype(std::declval<T&>().struct_size)>> : std::true_type {};

// Copy-out of one struct. One that starts with struct_size goes into the caller's layout (the
// current one or an older, smaller one: the fields it has; struct_size keeps the caller's
// value); any other struct is assigned whole.
template <typename T>
void copy_out(const T& value, T* out, const char* name) {
    if constexpr (has_struct_size<T>::value) {
        need_struct(out, name);
        const uint32_t n = std::min<uint32_t>(out->struct_size, sizeof(T));
        std::memcpy(out, &value, n);
        out->struct_size = n;
    } else {
        need(out, name);
        *out = value;
    }
}

// Copy-out of an optional part of rig.json (environment_camera, second_sphere): `of` it, else the zeroed struct (present = 0).
template <typename T, typename Part, typename Of> void copy_optional_out(const std::optional<Part>& part, Of of, T* out, const char* name) {
    copy_out(part ? of(*part) : T{static_cast<uint32_t>(sizeof(T))}, out, name);
}

// The one capacity check of a caller's buffer: PT_ERROR_BUFFER_TOO_SMALL naming the buffer and
// the size it needs (`unit`: "doubles", "lights", ...).
void need_capacity(size_t needed, size_t capacity, const char* name, const char* unit) {
    if (capacity < needed)
        pt::fail(pt::Status::BufferTooSmall, std::string(name) + ": needs " + std::to_string(needed) + " " + unit + ", has " +
                                                 std::to_string(capacity));
}

// What a too small array leaves in *count_out: untouched (like every other output), or the
// number needed (the functions whose header comment promises that size query).
enum class SizeQuery { none, count_needed };

// Copy-out of an array of records: `convert(item)` of each item into the caller's `out` of
// `capacity` records (NULL allowed when there is nothing to write), their number to *count_out
// (`count_out` may be NULL where the caller knows the number).
template <typename Item, typename Out, typename Convert>
void copy_items_out(const std::vector<Item>& items, Out* out, size_t capacity, size_t* count_out, const char* name,
                    const char* unit, SizeQuery query, Convert convert) {
    if (query == SizeQuery::count_needed && count_out && items.size() > capacity) *count_out = items.size();
    need_capacity(items.size(), capacity, name, unit);
    if (!items.empty()) need(out, name);
    std::vector<Out> converted;
    converted.reserve(items.size());
    for (size_t i = 0; i < items.size(); ++i) converted.push_back(convert(items[i], i));  // may fail: nothing written yet
    std::copy(converted.begin(), converted.end(), out);
    if (count_out) *count_out = items.size();
}

// Copy-out of text into a fixed char array of a result struct: NUL-terminated, cut to fit,
// the rest zero (a name that must not be cut is checked by its caller first).
template <size_t N>
void copy_text(const std::string& text, char (&out)[N]) {
    std::memset(out, 0, N);
    std::memcpy(out, text.data(), std::min(text.size(), N - 1));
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
    // An older caller's struct ends before the appended field: the constant it was written for (0), not Rig's default.
    rig.sphere_fresnel = r.struct_size >= offsetof(pt_rig, sphere_fresnel) + sizeof r.sphere_fresnel ? r.sphere_fresnel : 0;
    rig.validate("rig");
    return rig;
}

// A caller's second ball (present or not) as the rig holds it.
std::optional<pt::Rig::Sphere> to_second_sphere(const pt_second_sphere* second, const char* name = "second") {
    need_struct(second, name);
    if (!second->present) return std::nullopt;
    // Filled here and moved in, not emplace()d: Clang evaluates optional<Rig::Sphere>'s
    // default-constructible check inside Rig, before the nested struct's member initialisers
    // exist, and refuses emplace() (GCC accepts it).
    pt::Rig::Sphere s;
    s.center_m = pt::Vec3(second->center_m[0], second->center_m[1], second->center_m[2]);
    s.radius_m = second->radius_m;
    s.reflectance = pt::Vec3(second->reflectance[0], second->reflectance[1], second->reflectance[2]);
    s.fresnel = second->fresnel;
    return s;
}

// The lights' near-field evidence into the caller's array (capacity and errors as write_lights,
// with the size query: a too-small array gets the count needed).
void write_lights_near_field(const std::vector<pt::Light>& lights, pt_light_near_field* out, size_t capacity, size_t* count_out) {
    need(count_out, "count_out");
    copy_items_out(lights, out, capacity, count_out, "out", "lights", SizeQuery::count_needed, [](const pt::Light& l, size_t) {
        pt_light_near_field o{};
        o.id = l.id;
        o.model = l.positioned ? PT_LIGHT_POINT : l.seen_by_both ? PT_LIGHT_DIRECTIONAL : PT_LIGHT_UNPAIRED;
        o.parallax_deg = l.parallax_deg;
        o.parallax_sigma_deg = l.parallax_sigma_deg;
        for (int c = 0; c < 3; ++c) o.position_m[c] = l.position_m[c], o.position_sigma_m[c] = l.position_sigma_m[c];
        return o;
    });
}

// The rig's second ball as the caller's struct (present).
pt_second_sphere second_sphere_of(const pt::Rig::Sphere& s) {
    pt_second_sphere out{};
    out.struct_size = sizeof out;
    out.present = 1;
    for (int i = 0; i < 3; ++i) out.center_m[i] = s.center_m[i], out.reflectance[i] = s.reflectance[i];
    out.radius_m = s.radius_m;
    out.fresnel = s.fresnel;
    return out;
}

pt_rig rig_of(const pt::Rig& rig) {
    pt_rig out;
    std::memset(&out, 0, sizeof out);
    out.struct_size = sizeof out;
    if (rig.marker_family.size() >= PT_FAMILY_NAME_CAPACITY) pt::fail(pt::Status::Format, "marker.family: name too long");
    copy_text(rig.marker_family, out.marker_family);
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

pt::SequenceOptions to_sequence_options(const pt_sequence_options& o) {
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
    return s;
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

pt_pose pose_of(const pt::Pose& p) {
    pt_pose out{};
    from_pose(p, &out);
    return out;
}

size_t byte_size(const cv::Mat& m) { return m.total() * m.elemSize(); }

}  // namespace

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
    copy_text(v.value_or(std::string()), out);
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
    const pt_photo_metadata m = read_struct<pt_photo_metadata>(&in, nullptr);  // an older struct: the rest absent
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

// The probe's result as the ABI has it (copy_out fits it to the caller's layout).
pt_probe_result to_probe_result(const pt::ProbeResult& res) {
    pt_probe_result r;
    std::memset(&r, 0, sizeof r);
    r.struct_size = sizeof r;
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
    r.map_change = res.change.changed_fraction;
    r.map_changing = res.map_changing ? 1 : 0;
    return r;
}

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
    pt::StudioSourceSpec studio;
    if (o.studio_camera) studio.camera = o.studio_camera->model;
    else if (default_camera) studio.camera = default_camera->model;
    studio.rig = to_rig(o.studio_rig);
    // The rig's second ball, filmed beside the first (the studio validates the two).
    if (o.studio_second_sphere.present) studio.rig.second_sphere = to_second_sphere(&o.studio_second_sphere, "options.studio_second_sphere");
    studio.studio.orbit.frame_count = o.studio_frame_count;
    studio.studio.orbit.fps = o.fps;
    studio.studio.loop = o.studio_loop != 0;
    studio.ideal = o.studio_ideal != 0;
    pt::require(o.exposure_cycle_count >= 0 && o.exposure_cycle_count <= 64, "options.exposure_cycle_count: must be 0..64");
    if (o.exposure_cycle_count > 0) need(o.exposure_cycle_s, "options.exposure_cycle_s");
    for (int32_t i = 0; i < o.exposure_cycle_count; ++i)
        pt::require(o.exposure_cycle_s[i] > 0 && std::isfinite(o.exposure_cycle_s[i]),
                    "options.exposure_cycle_s[" + std::to_string(i) + "]: must be > 0 seconds");
    if (o.exposure_cycle_count > 0) {
        so.camera.exposures_s.assign(o.exposure_cycle_s, o.exposure_cycle_s + o.exposure_cycle_count);
        studio.studio.orbit.exposures_s = so.camera.exposures_s;
    } else if (o.exposure_s > 0) {
        studio.studio.orbit.exposures_s = {o.exposure_s};
    }
    so.scheme_options["studio"] = studio;
    pt::register_studio_source();  // the plugin ships the studio's "studio:" source
    auto source = pt::open_source(spec, so);
    if (threaded_out) *threaded_out = nullptr;
    if (!o.threaded) return source;
    auto threaded = std::make_unique<pt::ThreadedSource>(std::move(source));
    if (threaded_out) *threaded_out = threaded.get();
    return threaded;
}

}  // namespace

namespace {

void write_lights(const std::vector<pt::Light>& lights, pt_light* out, size_t capacity, size_t* count_out,
                  SizeQuery query = SizeQuery::none);  // below, with the lighting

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
    if (o.scene_jsonl_path) l.scene_jsonl = o.scene_jsonl_path;
    l.validate();
    return l;
}

// pt_live_probe_open's work: `second` NULL for one ball (two spheres), `fixed_pose` NULL when
// the tag is tracked (non-NULL: a fixed environment camera, two cameras). `out` is checked here;
// the caller stores the result in it.
pt_live_probe* open_live_probe(const char* spec, const pt_source_options* source_options, const pt_camera* camera, const pt_rig* rig,
                               const pt_second_sphere* second, const pt_pose* fixed_pose, const pt_probe_options* probe_options,
                               const pt_live_options* live_options, pt_live_probe** out) {
    need(camera, "camera");
    need_struct(rig, "rig");
    need(out, "out");
    bool response_given = false;
    const pt::ProbeOptions p = to_probe_options(probe_options, &response_given);
    pt::LiveProbeOptions l = to_live_options(live_options);
    if (fixed_pose) l.fixed_camera_pose = to_pose(fixed_pose);
    pt::Rig r = to_rig(read_struct(rig, pt_rig_defaults));
    if (second) r.second_sphere = to_second_sphere(second);
    r.validate("rig");
    auto source = open_source_spec(spec, source_options, camera, nullptr);
    auto handle = std::make_unique<pt_live_probe>();
    handle->live = std::make_unique<pt::LiveProbe>(std::move(source), camera->model, r, p, l, response_given);
    return handle.release();
}

const pt::LiveSnapshot& snapshot_of(const pt_snapshot* snapshot) {
    need(snapshot, "snapshot");
    return *snapshot->s;
}

void copy_floats(const cv::Mat& m, float* out, size_t capacity, const char* name) {
    const size_t n = m.total() * m.channels();
    need_capacity(n, capacity, name, "floats");
    const cv::Mat c = m.isContinuous() ? m : m.clone();
    std::memcpy(out, c.ptr<float>(), n * sizeof(float));
}

}  // namespace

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

void write_lights(const std::vector<pt::Light>& lights, pt_light* out, size_t capacity, size_t* count_out, SizeQuery query) {
    copy_items_out(lights, out, capacity, count_out, "lights_out", "lights", query,
                   [](const pt::Light& l, size_t) { return from_light(l); });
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

namespace {

const pt::LightingFrame& probe_lighting(const pt_probe* probe) {
    need(probe, "probe");
    if (!probe->probe.has_lighting())
        pt::fail(pt::Status::NotFound, "probe: no lighting yet (no frame went into the map, or lighting is off)");
    return probe->probe.lighting();
}

}  // namespace
