#include "probe/live_probe.hpp"
#include "probe/two_camera.hpp"
#include "core/error.hpp"
#include "core/atomic_file.hpp"
#include "core/parallel.hpp"

#include <opencv2/imgproc.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>

namespace pt {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

std::string format(const char* fmt, double a, double b = 0, double c = 0) {
    char buf[256];
    std::snprintf(buf, sizeof buf, fmt, a, b, c);
    return buf;
}

// The live probe's Probe: a fixed camera's (two cameras) or the tag-tracking one.
Probe live_probe_of(const CameraModel& camera, const Rig& rig, const ProbeOptions& probe, const LiveProbeOptions& live) {
    return live.fixed_camera_pose ? make_fixed_camera_probe(camera, rig, *live.fixed_camera_pose, probe) : Probe(camera, rig, probe);
}

ProbeOptions validated(const ProbeOptions& o) {
    o.validate();
    return o;
}

}  // namespace

void LiveProbeOptions::validate() const {
    require(sh_order >= 0 && sh_order <= kMaxShOrder, "live.sh_order: must be 0..8");
    require(ggx_roughness.size() <= 16, "live.ggx_roughness: at most 16 levels");
    for (size_t i = 0; i < ggx_roughness.size(); ++i)
        require(ggx_roughness[i] > 0 && ggx_roughness[i] <= 1, "live.ggx_roughness[" + std::to_string(i) + "]: must be in (0, 1]");
    require(irradiance_height >= 0 && irradiance_height <= 1024, "live.irradiance_height: must be 0..1024");
    require(max_frames >= 0, "live.max_frames: must be >= 0");
}

namespace {
// One camera: no scene camera frames to write.
const LiveProbeOptions& one_camera(const LiveProbeOptions& live) {
    require(live.scene_jsonl.empty(), "live.scene_jsonl: only for two cameras (pt_live_probe_open_two_cameras)");
    return live;
}
}  // namespace

std::string describe_probe_state(const ProbeResult& r, const ProbeOptions& o) {
    switch (r.state) {
        case ProbeState::Tracking:
            if (r.refreshed) return "the frame went into the map, which dropped its history for it (a change of the scene persisted)";
            return r.pose_held ? "the frame went into the map with the pose of the last tracked, longer exposure"
                               : "the frame went into the map";
        case ProbeState::MarkerLost:
            return format("the tag is not in the frame (pattern match %.2f < %.2f)", r.pattern_match, o.min_pattern_match);
        case ProbeState::MarkerPartial:
            return format("the tag is partly hidden or cut by the frame's edge (pattern match %.2f)", r.pattern_match);
        case ProbeState::SpherePartlyOutOfFrame: return "part of the sphere's silhouette is off the image";
        case ProbeState::SphereOutOfFrame: return "the sphere is off the image";
        case ProbeState::SphereHidden:
            return format("the ball does not look like the map (median change %.2f, energy change %.2f): an occluder, or a change being confirmed",
                          r.change.median_change, r.change.energy_change);
        case ProbeState::Blurred:
            return format("the tag's edges are %.1f px wide (> %.1f px): motion or focus blur", r.edge_width_px, o.max_edge_width_px);
        case ProbeState::TooDark:
            return format("%.0f%% of the sphere at or below code %.0f (> %.0f%%)", 100 * r.dark_fraction, o.dark_code,
                          100 * o.max_dark_fraction);
        case ProbeState::SphereMisplaced:
            return "the ball's rim contradicts where the rig puts it (no circle of its size fits there, or one too far away): the rig's sphere offset is wrong, or the ball moved";
        case ProbeState::TooBright:
            return format("%.0f%% of the sphere at or above code %.0f (> %.0f%%)", 100 * r.bright_fraction, o.bright_code,
                          100 * o.max_bright_fraction);
    }
    return "unknown state";
}

nlohmann::ordered_json frame_line(const ProbeResult& r, const Frame& info, const LightingFrame* lighting) {
    nlohmann::ordered_json j;
    j["index"] = info.index;
    j["timestamp_s"] = info.timestamp_s;
    j["exposure_s"] = info.exposure_s;
    j["state"] = probe_state_name(r.state);
    j["updated"] = r.updated;
    j["refreshed"] = r.refreshed;
    j["pose_held"] = r.pose_held;
    j["deferred"] = r.deferred;
    j["deferred_merged"] = r.deferred_merged;
    j["bracket"] = r.bracket;
    j["clipped_fraction"] = r.bright_fraction;
    j["dark_fraction"] = r.dark_fraction;
    if (r.next_exposure_s > 0) j["next_exposure_s"] = r.next_exposure_s;
    j["age_frames"] = r.age_frames;
    j["age_s"] = r.age_s;
    j["confidence"] = r.confidence;
    j["lights_moving"] = r.lights_moving;
    j["map_change"] = r.change.changed_fraction;
    j["map_changing"] = r.map_changing;
    if (r.pose_valid) {
        nlohmann::ordered_json p;
        p["R_cm"] = std::vector<double>(r.pose.R.val, r.pose.R.val + 9);
        p["t_cm_m"] = {r.pose.t[0], r.pose.t[1], r.pose.t[2]};
        j["pose"] = p;
    } else {
        j["pose"] = nullptr;
    }
    if (r.sphere_radius_px > 0) {
        nlohmann::ordered_json s;
        s["center_px"] = {r.sphere_center_px.x, r.sphere_center_px.y};
        s["radius_px"] = r.sphere_radius_px;
        s["refined"] = r.sphere_refined;
        j["sphere"] = s;
    } else {
        j["sphere"] = nullptr;
    }
    const ProbeTimings& t = r.timings;
    nlohmann::ordered_json tm;
    tm["track"] = t.track_ms;
    tm["pose"] = t.pose_ms;
    tm["sphere"] = t.sphere_ms;
    tm["checks"] = t.checks_ms;
    tm["unwrap"] = t.unwrap_ms;
    tm["accumulate"] = t.accumulate_ms;
    tm["lighting"] = t.lighting_ms;
    tm["total"] = t.total_ms;
    j["timings_ms"] = tm;
    if (!lighting) {
        j["sh9"] = nullptr;
        j["lights"] = nullptr;
    } else {
        nlohmann::ordered_json sh = nlohmann::ordered_json::array();
        for (const cv::Vec3d& c : lighting->sh9) sh.push_back({c[0], c[1], c[2]});
        j["sh9"] = sh;
        nlohmann::ordered_json lights = nlohmann::ordered_json::array();
        for (const Light& l : lighting->lights) {
            nlohmann::ordered_json o;
            o["id"] = l.id;
            o["direction"] = {l.direction[0], l.direction[1], l.direction[2]};
            o["rgb"] = {l.rgb[0], l.rgb[1], l.rgb[2]};
            o["angular_radius_deg"] = l.angular_radius_deg;
            o["clipped"] = l.clipped;
            lights.push_back(o);
        }
        j["lights"] = lights;
    }
    return j;  // ordered: the documented field order
}

void append_frame_line(const ProbeResult& r, const Frame& info, const LightingFrame* lighting, const std::string& path) {
    append_line(path, frame_line(r, info, lighting).dump());
}

nlohmann::ordered_json scene_frame_line(const SceneFrame& f, const Frame& info) {
    nlohmann::ordered_json j;
    j["index"] = info.index;
    j["timestamp_s"] = info.timestamp_s;
    j["pose_valid"] = f.pose_valid;
    if (f.pose_valid) {
        j["R_cm"] = std::vector<double>(f.pose.R.val, f.pose.R.val + 9);
        j["t_cm_m"] = {f.pose.t[0], f.pose.t[1], f.pose.t[2]};
    } else {
        j["R_cm"] = j["t_cm_m"] = nullptr;
    }
    j["hamming"] = f.hamming;
    j["environment_index"] = f.match.environment_index;
    if (f.match.has_map) j["environment_age_s"] = f.match.age_s;
    else j["environment_age_s"] = nullptr;
    j["stale"] = f.match.stale;
    j["track_ms"] = f.track_ms;
    return j;
}

double clipped_fraction(const WorldAccumulator& accumulator) {
    const cv::Mat seen = accumulator.confidence() > 0;
    const int n = cv::countNonZero(seen);
    if (n == 0) return 0;
    cv::Mat clipped = accumulator.clipped() != 0;
    clipped &= seen;
    return cv::countNonZero(clipped) / static_cast<double>(n);
}

LiveProbe::LiveProbe(const CameraModel& camera, const Rig& rig, const ProbeOptions& probe, const LiveProbeOptions& live)
    : probe_(live_probe_of(camera, rig, validated(probe), live)), options_(one_camera(live)) {
    options_.validate();
    start(probe.env_height);
}

namespace {
ProbeOptions with_source_response(ProbeOptions probe, const FrameSource& source, const LiveProbeOptions& live, bool given) {
    if (live.source_response && !given)
        if (const auto r = source.response()) probe.response = *r;
    return probe;
}
}  // namespace

LiveProbe::LiveProbe(std::unique_ptr<FrameSource> source, const CameraModel& camera, const Rig& rig, ProbeOptions probe,
                     const LiveProbeOptions& live, bool response_given)
    : source_(std::move(source)),
      probe_(live_probe_of(camera, rig, validated(with_source_response(probe, *source_, live, response_given)), live)),
      options_(one_camera(live)) {
    options_.validate();
    threaded_ = dynamic_cast<ThreadedSource*>(source_.get());
    start(probe.env_height);
}

LiveProbe::LiveProbe(std::unique_ptr<FrameSource> source, SceneStream scene, const CameraModel& camera, const Rig& rig,
                     ProbeOptions probe, const LiveProbeOptions& live, bool response_given)
    : source_(std::move(source)),
      probe_(live_probe_of(camera, rig, validated(source_ ? with_source_response(probe, *source_, live, response_given) : probe), live)),
      options_(live) {
    options_.validate();
    require(live.fixed_camera_pose.has_value(), "two cameras: the environment camera's pose is needed");
    require(scene.max_age_s > 0 && std::isfinite(scene.max_age_s), "max_age_s: must be > 0 seconds");
    require(!source_ == !scene.source, "two cameras: give both cameras' sources, or neither (push mode)");
    threaded_ = dynamic_cast<ThreadedSource*>(source_.get());
    scene_source_ = std::move(scene.source);
    scene_threaded_ = dynamic_cast<ThreadedSource*>(scene_source_.get());
    scene_max_age_s_ = scene.max_age_s;
    const ProbeOptions scene_options = scene_source_ ? with_source_response(probe, *scene_source_, live, response_given) : probe;
    scene_camera_ = std::make_unique<SceneCamera>(scene.camera, rig, scene_options);
    start(probe.env_height);
}

void LiveProbe::start(int env_height) {
    if (!options_.ggx_roughness.empty()) {
        std::vector<Lobe> lobes;
        for (double r : options_.ggx_roughness) lobes.push_back(ggx_lobe(r));
        chain_ = std::make_unique<PrefilterChain>(env_height, lobes);
    }
    for (const std::string& path : {options_.frames_jsonl, options_.scene_jsonl})
        if (!path.empty() && !std::ofstream(path, std::ios::trunc)) fail(Status::IO, path + ": cannot be created");
    worker_ = std::thread([this] {
        name_this_thread("pt live probe");
        run();
    });
}

LiveProbe::~LiveProbe() { stop(); }

void LiveProbe::stop() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stopping_ = true;
    }
    changed_.notify_all();
    if (threaded_) threaded_->stop();  // unblocks a read waiting on a live capture
    if (scene_threaded_) scene_threaded_->stop();
    if (worker_.joinable()) worker_.join();
    std::lock_guard<std::mutex> lock(mutex_);
    if (state_ == LiveState::Running) state_ = LiveState::Stopped;
}

void LiveProbe::push(const uint8_t* pixels, int width, int height, size_t stride, PushFormat format, double exposure_s,
                     double gain, double timestamp_s) {
    require(!source_, "push: this probe reads its own source");
    copy_into_slot(slot_, slot_full_, "push", "the camera model's", probe_.camera(), pixels, width, height, stride, format, exposure_s,
                   gain, timestamp_s);
}

void LiveProbe::push_scene(const uint8_t* pixels, int width, int height, size_t stride, PushFormat format, double exposure_s,
                           double gain, double timestamp_s) {
    require(scene_camera_ != nullptr, "push_scene: this probe has no scene camera (two cameras)");
    require(!scene_source_, "push_scene: this probe reads its own scene source");
    copy_into_slot(scene_slot_, scene_slot_full_, "push_scene", "the scene camera model's", scene_camera_->camera(), pixels, width,
                   height, stride, format, exposure_s, gain, timestamp_s);
}

void LiveProbe::copy_into_slot(Frame& slot, bool& full, const char* call, const char* whose, const CameraModel& camera,
                               const uint8_t* pixels, int width, int height, size_t stride, PushFormat format, double exposure_s, double gain, double timestamp_s) {
    if (!pixels) fail(Status::InvalidArgument, "pixels: NULL");
    const cv::Size size(camera.width(), camera.height());
    if (width != size.width || height != size.height)
        fail(Status::InvalidArgument, std::string(call) + ": the frame is " + std::to_string(width) + "x" + std::to_string(height) +
                                          ", " + whose + " is " + std::to_string(size.width) + "x" + std::to_string(size.height));
    int channels = 0, code = -1;
    switch (format) {
        case PushFormat::Rgb8: channels = 3; break;
        case PushFormat::Rgba8: channels = 4, code = cv::COLOR_RGBA2RGB; break;
        case PushFormat::Bgr8: channels = 3, code = cv::COLOR_BGR2RGB; break;
        case PushFormat::Bgra8: channels = 4, code = cv::COLOR_BGRA2RGB; break;
        case PushFormat::Gray8: channels = 1, code = cv::COLOR_GRAY2RGB; break;
        default: fail(Status::InvalidArgument, "format: not a pt_push_format");
    }
    if (stride < static_cast<size_t>(width) * channels)
        fail(Status::InvalidArgument, "stride_bytes: " + std::to_string(stride) + " is less than a row (" +
                                          std::to_string(width * channels) + " bytes)");
    require(std::isfinite(exposure_s) && exposure_s >= 0, "exposure_s: must be >= 0 (0: unknown)");
    require(std::isfinite(gain) && gain > 0, "gain: must be > 0");
    require(std::isfinite(timestamp_s), "timestamp_s: must be finite");
    const cv::Mat in(height, width, CV_MAKETYPE(CV_8U, channels), const_cast<uint8_t*>(pixels), stride);
    std::unique_lock<std::mutex> lock(mutex_);
    require(!stopping_ && state_ == LiveState::Running, std::string(call) + ": the probe has stopped" + (error_.empty() ? "" : ": " + error_));
    // Into the slot's own buffer (reused: same size every time), so memory stays flat.
    if (code < 0) in.copyTo(slot.image);
    else cv::cvtColor(in, slot.image, code);
    slot.timestamp_s = timestamp_s;
    slot.exposure_s = exposure_s;
    slot.gain = gain;
    slot.index = (&slot == &slot_ ? pushed_[0] : pushed_[1])++;  // each camera's own push count
    ++counters_.received;
    if (full) ++counters_.dropped;
    full = true;
    lock.unlock();
    changed_.notify_all();
}

bool LiveProbe::next_frame(Frame* frames, int& stream) {
    stream = 0;
    if (source_ && scene_source_) return next_source_frame(frames, stream);
    Frame& f = frames[0];
    if (source_) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            if (stopping_) return false;
            if (options_.max_frames > 0 && counters_.received >= options_.max_frames) return false;
        }
        if (!source_->read(f)) return false;
        std::lock_guard<std::mutex> lock(mutex_);
        ++counters_.received;
        return !stopping_;
    }
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return slot_full_ || scene_slot_full_ || stopping_; });
    if (stopping_) return false;
    // Two cameras with both slots full: the older first, the environment frame on a tie.
    stream = slot_full_ && (!scene_slot_full_ || slot_.timestamp_s <= scene_slot_.timestamp_s) ? 0 : 1;
    std::swap(frames[stream], stream == 0 ? slot_ : scene_slot_);  // the worker's buffer becomes the next slot
    (stream == 0 ? slot_full_ : scene_slot_full_) = false;
    return true;
}

bool LiveProbe::next_source_frame(Frame* frames, int& stream) {
    FrameSource* sources[2] = {source_.get(), scene_source_.get()};
    for (int k = 0; k < 2; ++k) {
        if (ahead_full_[k] || ended_[k]) continue;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            if (stopping_) return false;
            ended_[k] = options_.max_frames > 0 && counters_.received >= options_.max_frames;
            if (ended_[k]) continue;
        }
        ended_[k] = !sources[k]->read(ahead_[k]);
        if (ended_[k]) continue;
        std::lock_guard<std::mutex> lock(mutex_);
        ++counters_.received;
        if (stopping_) return false;
        ahead_full_[k] = true;
    }
    if (!ahead_full_[0] && !ahead_full_[1]) return false;
    // The older frame first, the environment frame on a tie (two_camera_order's rule).
    stream = ahead_full_[0] && (!ahead_full_[1] || ahead_[0].timestamp_s <= ahead_[1].timestamp_s) ? 0 : 1;
    std::swap(frames[stream], ahead_[stream]);
    ahead_full_[stream] = false;
    return true;
}

void LiveProbe::run() {
    Frame frames[2];  // the environment camera's, the scene camera's (two cameras)
    int stream = 0;
    bool have_frame = false;  // frames[stream] is the frame that failed (else the source failed reading the next one)
    try {
        ProbeResult last;
        while (next_frame(frames, stream)) {
            have_frame = true;
            const Frame& f = frames[stream];
            if (stream == 1) {
                publish_scene(f);
            } else {
                last = probe_.process(f.image, f.timestamp_s, f.exposure_s, f.gain);
                publish(last, f);
            }
            have_frame = false;
        }
        // The end of a finite source (a recording): frames kept for their bracket's tracked member
        // take its pose now, as `probetool probe` does; published as the last frame's snapshot with
        // the merged count (no frames.jsonl line: no frame was read).
        bool ended = false;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            ended = source_ && !stopping_ && counters_.processed > 0;
        }
        if (ended) {
            const int merged = probe_.flush();
            if (merged > 0) {
                last.deferred_merged += merged;
                publish(last, frames[0], false);
            }
        }
        std::lock_guard<std::mutex> lock(mutex_);
        state_ = stopping_ ? LiveState::Stopped : LiveState::Finished;
    } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex_);
        state_ = LiveState::Faulted;
        // The frame's 0-based index, as pt_frame_info and the snapshots give it.
        const int64_t index = have_frame ? frames[stream].index : counters_.received;
        FrameSource* source = stream == 1 && scene_source_ ? scene_source_.get() : source_.get();
        error_ = (source ? source->describe() + ": " : std::string()) + (stream == 1 ? "scene frame " : "frame ") +
                 std::to_string(index) + ": " + e.what();
    }
    changed_.notify_all();
}

void LiveProbe::publish(const ProbeResult& r, const Frame& f, bool frame_line) {
    std::shared_ptr<const LiveSnapshot> previous = latest();
    auto s = std::make_shared<LiveSnapshot>();
    s->sequence = previous ? previous->sequence + 1 : 1;
    s->result = r;
    s->frame_info.timestamp_s = f.timestamp_s;
    s->frame_info.exposure_s = f.exposure_s;
    s->frame_info.gain = f.gain;
    s->frame_info.index = f.index;
    s->frame_info.truth_T_cm = f.truth_T_cm;
    s->reason = describe_probe_state(r, probe_.options());
    s->has_map = probe_.has_map();
    const bool map_changed = r.updated || r.deferred_merged > 0 || !frame_line;
    if (s->has_map && (map_changed || !previous || !previous->has_map)) {
        const auto t = Clock::now();
        s->environment = probe_.environment();
        s->confidence = probe_.confidence();
        s->sh = sh_project(s->environment, options_.sh_order, s->confidence);
        s->clipped_fraction = clipped_fraction(probe_.accumulator());
        s->ggx_roughness = options_.ggx_roughness;
        if (chain_) s->ggx_levels = chain_->apply(s->environment);
        if (options_.irradiance_height > 0) s->irradiance = sh_irradiance_map(s->sh, options_.irradiance_height);
        s->derive_ms = ms_since(t);
        s->map_sequence = s->sequence;
    } else if (previous) {  // the map did not change: share its maps (cv::Mat is reference-counted, never written)
        s->environment = previous->environment;
        s->confidence = previous->confidence;
        s->sh = previous->sh;
        s->clipped_fraction = previous->clipped_fraction;
        s->ggx_roughness = previous->ggx_roughness;
        s->ggx_levels = previous->ggx_levels;
        s->irradiance = previous->irradiance;
        s->map_sequence = previous->map_sequence;
    }
    s->has_lighting = probe_.has_lighting();
    if (s->has_lighting) s->lighting = probe_.lighting();
    if (previous) {  // two cameras: the newest scene frame stays with the newer map
        s->has_scene = previous->has_scene;
        s->scene_info = previous->scene_info;
        s->scene = previous->scene;
    }
    if (frame_line && !options_.frames_jsonl.empty()) append_frame_line(r, f, s->has_lighting ? &s->lighting : nullptr, options_.frames_jsonl);
    store(std::move(s));
}

void LiveProbe::publish_scene(const Frame& f) {
    std::shared_ptr<const LiveSnapshot> previous = latest();
    // The scene frame matched to the newest environment frame processed: with both streams in time
    // order, every environment frame at or before it (the latest rule).
    const SceneFrame scene = scene_camera_->process(f.image, f.timestamp_s, previous.get(), scene_max_age_s_);
    // Everything else is the environment camera's, as it was (its maps shared).
    auto s = previous ? std::make_shared<LiveSnapshot>(*previous) : std::make_shared<LiveSnapshot>();
    s->sequence = previous ? previous->sequence + 1 : 1;
    if (!previous) s->reason = "no environment camera frame yet";
    s->derive_ms = 0;
    s->has_scene = s->newest_is_scene = true;
    s->scene_info.timestamp_s = f.timestamp_s;
    s->scene_info.exposure_s = f.exposure_s;
    s->scene_info.gain = f.gain;
    s->scene_info.index = f.index;
    s->scene_info.truth_T_cm = f.truth_T_cm;
    s->scene = scene;
    if (!options_.scene_jsonl.empty()) append_line(options_.scene_jsonl, scene_frame_line(scene, s->scene_info).dump());
    store(std::move(s));
}

void LiveProbe::store(std::shared_ptr<LiveSnapshot> s) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        ++counters_.processed;
        s->counters = counters_;
        if (threaded_) s->counters.dropped += threaded_->dropped();
        if (scene_threaded_) s->counters.dropped += scene_threaded_->dropped();
        latest_ = std::move(s);
    }
    changed_.notify_all();
}

std::shared_ptr<const LiveSnapshot> LiveProbe::latest() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return latest_;
}

std::shared_ptr<const LiveSnapshot> LiveProbe::wait_newer(int64_t after, double timeout_s) const {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait_for(lock, std::chrono::duration<double>(std::max(0.0, timeout_s)), [&] {
        return (latest_ && latest_->sequence > after) || state_ != LiveState::Running || stopping_;
    });
    return latest_;
}

LiveState LiveProbe::state() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return state_;
}

std::string LiveProbe::error() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return error_;
}

LiveCounters LiveProbe::counters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    LiveCounters c = counters_;
    if (threaded_) c.dropped += threaded_->dropped();
    if (scene_threaded_) c.dropped += scene_threaded_->dropped();
    return c;
}

}  // namespace pt
