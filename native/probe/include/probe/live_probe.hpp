#pragma once
// The probe on a worker thread, for apps that embed it: frames from a source the plugin opens
// (folder, video, camera:N, studio:HDRI) or pushed by the app (an AR session, a webcam library).
// After every processed frame the worker publishes an immutable snapshot: the probe's result
// (state, its reason, age, pose, sphere, timings), the world map and its confidence, SH of the
// order asked for, the lights with stable ids, the clipped share of the map, and what a renderer
// uploads as it is: a GGX split-sum prefiltered chain and the SH irradiance map. The derived maps
// are recomputed only when the map took the frame; other snapshots share them.
//
// Push mode keeps one latest-frame slot: a frame pushed while the previous one waits replaces it
// (dropped and counted), so the worker always takes the newest and memory stays flat (two frame
// buffers, swapped). Threads: push() from any thread (serialised inside); latest() and wait_newer()
// from any thread; stop() and the destructor from one thread, not concurrently with push().
#include "capture/capture.hpp"
#include "lighting/prefilter.hpp"
#include "probe/probe.hpp"
#include "probe/scene_frame.hpp"

#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace pt {

enum class PushFormat { Rgb8 = 0, Rgba8 = 1, Bgr8 = 2, Bgra8 = 3, Gray8 = 4 };

struct LiveProbeOptions {
    int sh_order = 2;                                         // 0..kMaxShOrder
    std::vector<double> ggx_roughness = {0.25, 0.5, 0.75, 1};  // prefiltered levels (empty: none)
    int irradiance_height = 32;                               // rows of the SH irradiance map (0: none)
    bool source_response = true;   // a source that declares its response sets the probe's (unless a response file was given)
    int64_t max_frames = 0;        // source: stop after this many frames (0: the source's end)
    std::string frames_jsonl;      // non-empty: one line per frame (docs/formats.md#framesjsonl)
    std::string scene_jsonl;       // two cameras, non-empty: one line per scene frame (docs/formats.md#scenejsonl)
    // Two cameras: the frames are a fixed camera's (the environment camera) at this pose; the
    // tag is not searched (make_fixed_camera_probe, probe/two_camera.hpp). Empty: tracked.
    std::optional<Pose> fixed_camera_pose;
    void validate() const;
};

enum class LiveState { Running = 0, Finished = 1, Faulted = 2, Stopped = 3 };

struct LiveCounters {
    int64_t received = 0;   // frames read from the source or pushed
    int64_t processed = 0;  // frames the probe ran on
    int64_t dropped = 0;    // pushed frames replaced unprocessed, plus the source's own drops
};

struct LiveSnapshot {
    int64_t sequence = 0;         // 1 for the first
    ProbeResult result;           // the newest processed frame's
    Frame frame_info;             // its index, timestamp, exposure, gain, truth (no image)
    std::string reason;           // why the state is what it is, with the measure behind it
    bool has_map = false;         // a frame went into the map (else the maps below are empty)
    cv::Mat environment, confidence;
    ShCoeffs sh;                  // of the map's radiance, confidence-weighted (order of the options)
    bool has_lighting = false;
    LightingFrame lighting;       // the probe's SH9, ambient SH9 and tracked lights
    double clipped_fraction = 0;  // of the seen texels, those holding only clipped samples
    std::vector<double> ggx_roughness;
    std::vector<cv::Mat> ggx_levels;
    cv::Mat irradiance;           // E(n) from `sh`, equirect
    double derive_ms = 0;         // SH, chain and irradiance of this map (0 when shared)
    int64_t map_sequence = 0;     // the snapshot that derived the maps above (this one's when new)
    LiveCounters counters;        // when it was published
    // Two cameras (a LiveProbe with a SceneStream): the newest scene frame at publication, its
    // pose for rendering and the environment frame it renders with. The fields above stay the
    // environment camera's (its newest frame's result and map).
    bool has_scene = false;
    bool newest_is_scene = false; // published for that scene frame (else for an environment frame after it)
    Frame scene_info;             // its index, timestamp, exposure, gain, truth (no image)
    SceneFrame scene;
};

class SceneCamera;

// Two cameras: the scene camera's stream beside the live probe's own frames (the environment
// camera's, at LiveProbeOptions::fixed_camera_pose). The worker takes both in time order (an
// environment frame before a scene frame of the same time: two_camera_order's rule), so each
// scene frame is matched to the map after every environment frame at or before it.
struct SceneStream {
    CameraModel camera;
    double max_age_s = 0.5;               // its match is stale beyond this age
    std::unique_ptr<FrameSource> source;  // source mode (null in push mode: push_scene)
};

class LiveProbe {
public:
    // Push mode.
    LiveProbe(const CameraModel& camera, const Rig& rig, const ProbeOptions& probe, const LiveProbeOptions& live);
    // Source mode: the worker reads `source` until its end (or max_frames, or stop()). At the end
    // (the source's or max_frames; not on stop()) frames kept for a bracket's tracked member are merged (Probe::flush) and, if
    // any were, one more snapshot is published before the state turns Finished.
    // `response_given`: probe.response came from a file and wins over the source's.
    LiveProbe(std::unique_ptr<FrameSource> source, const CameraModel& camera, const Rig& rig, ProbeOptions probe,
              const LiveProbeOptions& live, bool response_given);
    // Two cameras, push or source mode as `scene.source` (then `source` too) is null or not; needs
    // live.fixed_camera_pose. The scene camera linearises with the probe's response (its source's
    // if it declares one and none was given, as for the environment source).
    LiveProbe(std::unique_ptr<FrameSource> source, SceneStream scene, const CameraModel& camera, const Rig& rig,
              ProbeOptions probe, const LiveProbeOptions& live, bool response_given);
    ~LiveProbe();
    LiveProbe(const LiveProbe&) = delete;
    LiveProbe& operator=(const LiveProbe&) = delete;

    // Copies (and converts to RGB) a frame of the camera's size into the slot; never blocks on the
    // probe. Throws pt::Error for a wrong size or format, in source mode, or after stop().
    void push(const uint8_t* pixels, int width, int height, size_t stride, PushFormat format, double exposure_s,
              double gain, double timestamp_s);
    // Two cameras, push mode: a scene camera frame (its camera's size), as push().
    void push_scene(const uint8_t* pixels, int width, int height, size_t stride, PushFormat format, double exposure_s,
                    double gain, double timestamp_s);
    bool two_cameras() const { return scene_camera_ != nullptr; }
    std::shared_ptr<const LiveSnapshot> latest() const;
    // The newest snapshot once its sequence exceeds `after` (or the worker ended), else after
    // `timeout_s` whatever is newest (may be null).
    std::shared_ptr<const LiveSnapshot> wait_newer(int64_t after, double timeout_s) const;
    LiveState state() const;
    std::string error() const;  // the worker's failure (Faulted)
    LiveCounters counters() const;
    bool push_mode() const { return !source_ && !scene_source_; }
    void stop();  // joins the worker; the last snapshot stays readable

private:
    void start(int env_height);  // the chain, the frames.jsonl file, the worker
    void run();
    // The next frame and its stream (0 environment, 1 scene), false at the end or on stop().
    bool next_frame(Frame* frames, int& stream);  // into frames[stream]
    bool next_source_frame(Frame* frames, int& stream);
    // `call` and `whose` name the call and the camera in its errors ("push", "the camera model's").
    void copy_into_slot(Frame& slot, bool& full, const char* call, const char* whose, const CameraModel& camera, const uint8_t* pixels, int width, int height,
                        size_t stride, PushFormat format, double exposure_s, double gain, double timestamp_s);
    void publish_scene(const Frame& f);
    void store(std::shared_ptr<LiveSnapshot> s);  // counts it processed and makes it the latest
    // frame_line: append r's frames.jsonl line (false for the end-of-source flush, which read no frame).
    void publish(const ProbeResult& r, const Frame& f, bool frame_line = true);
    std::unique_ptr<FrameSource> source_;
    ThreadedSource* threaded_ = nullptr;
    Probe probe_;
    LiveProbeOptions options_;
    std::unique_ptr<PrefilterChain> chain_;
    mutable std::mutex mutex_;
    mutable std::condition_variable changed_;
    Frame slot_;
    bool slot_full_ = false, stopping_ = false;
    int64_t pushed_[2] = {0, 0};  // frames pushed per camera (environment, scene)
    LiveState state_ = LiveState::Running;
    std::string error_;
    LiveCounters counters_;
    std::shared_ptr<const LiveSnapshot> latest_;
    // Two cameras: the scene camera, its source (source mode) or slot (push mode), and each
    // source's frame read ahead for the time order.
    std::unique_ptr<SceneCamera> scene_camera_;
    std::unique_ptr<FrameSource> scene_source_;
    ThreadedSource* scene_threaded_ = nullptr;
    double scene_max_age_s_ = 0.5;
    Frame scene_slot_;
    bool scene_slot_full_ = false;
    Frame ahead_[2];
    bool ahead_full_[2] = {false, false}, ended_[2] = {false, false};
    std::thread worker_;
};

// Why a probe result's state is what it is ("the tag is not in the frame (pattern match 0.12 < 0.75)").
std::string describe_probe_state(const ProbeResult& r, const ProbeOptions& options);

// One line of DIR/frames.jsonl (docs/formats.md#framesjsonl) for a processed frame and the
// probe's lighting after it (null before the first update).
nlohmann::ordered_json frame_line(const ProbeResult& r, const Frame& info, const LightingFrame* lighting);
void append_frame_line(const ProbeResult& r, const Frame& info, const LightingFrame* lighting, const std::string& path);

// One line of scene.jsonl (docs/formats.md#scenejsonl) for a scene camera frame.
nlohmann::ordered_json scene_frame_line(const SceneFrame& f, const Frame& info);

// The share of the seen texels (confidence > 0) whose only samples were clipped.
double clipped_fraction(const WorldAccumulator& accumulator);

}  // namespace pt
