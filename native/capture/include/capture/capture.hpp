#pragma once
// Frame sources, one interface for all: a folder of images with frames.json, a video file, a
// V4L2 camera, and any source registered by scheme from outside (the synthetic studio
// registers "studio:", studio/studio_source.hpp; capture does not know it). ThreadedSource
// runs any of them on its own thread.
#include "core/math.hpp"
#include "core/response.hpp"

#include <opencv2/core.hpp>
#include <any>
#include <functional>
#include <map>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace pt {

struct Frame {
    cv::Mat image;             // CV_8UC3, RGB
    double timestamp_s = 0;    // capture time, seconds (a folder: as frames.json has it; else from the first frame)
    double exposure_s = 0;     // exposure time; 0 when the source cannot tell
    double gain = 1;           // linear sensor gain
    int64_t index = 0;         // 0, 1, 2, ... in capture order (gaps show dropped frames)
    std::optional<Pose> truth_T_cm;  // the studio's (or truth/poses.json's) pose, if known
};

class FrameSource {
public:
    virtual ~FrameSource() = default;
    // The next frame; false at the end of a finite source. Throws pt::Error on a bad frame.
    virtual bool read(Frame& out) = 0;
    // The camera's response curve if the source knows it (frames.json, the studio).
    virtual std::optional<Response> response() const { return std::nullopt; }
    // Live sources (camera, studio) drop frames when the reader lags; files never do.
    virtual bool live() const { return false; }
    virtual std::string describe() const = 0;
    // Sets the exposure of the frames to come (seconds; auto exposure off, an exposure cycle
    // replaced), as a camera's driver would: the next frame read may still carry the old one,
    // and frames report what they were taken at. False where the source cannot (files).
    // Callable from another thread than read().
    virtual bool set_exposure(double exposure_s) {
        (void)exposure_s;
        return false;
    }
    // Frames a finite source holds (a folder's frames.json), -1 when it cannot tell.
    virtual int64_t frame_count() const { return -1; }
};

// DIR/truth/poses.json or any poses.json (docs/formats.md#truth): T_cm per entry, "file" optional
// ("" when absent). Errors name the file and the field.
struct PoseEntry {
    std::string file;
    Pose T_cm;
};
std::vector<PoseEntry> load_poses_json(const std::string& path);

// frames.json in `folder` (docs/formats.md). truth/poses.json beside it, if present, gives
// each frame's true pose (matched by file name).
std::unique_ptr<FrameSource> open_folder(const std::string& folder);
// Any file cv::VideoCapture reads. Timestamps from CAP_PROP_POS_MSEC; the container does not
// carry the exposure, so every frame gets `exposure_s` (0: unknown), or, with a non-empty
// `exposures_s` (a bracket filmed as a video), frame i gets exposures_s[i mod size].
std::unique_ptr<FrameSource> open_video(const std::string& path, double exposure_s, const std::vector<double>& exposures_s = {});

struct CameraCaptureOptions {
    int width = 0, height = 0;  // 0: the driver's default
    double fps = 0;
    double exposure_s = 0;      // > 0: auto exposure off, this exposure (where the driver allows)
    double gain = -1;           // >= 0: this gain in the driver's units
    // Non-empty: an exposure cycle (seconds), auto exposure off, stepped before each frame
    // (overrides exposure_s). Frames report the value set; drivers that apply a new
    // exposure a frame late will mislabel frames (not testable here: no camera).
    std::vector<double> exposures_s;
};
// V4L2 device N (/dev/videoN). Throws pt::Error(NotFound) when there is no such device.
std::unique_ptr<FrameSource> open_camera(int device, const CameraCaptureOptions& options);

// What open_source needs beside the string.
struct SourceSpecOptions {
    CameraCaptureOptions camera;
    double video_exposure_s = 0;
    // A registered scheme's own options, by scheme name ("studio": a StudioSourceSpec,
    // studio/studio_source.hpp); capture passes them through without knowing their type.
    std::map<std::string, std::any> scheme_options;
};

// A source that lives outside capture. `spec` is the whole string, `argument` what follows
// "scheme:". Throws pt::Error naming the spec.
using SourceFactory =
    std::function<std::unique_ptr<FrameSource>(const std::string& spec, const std::string& argument, const SourceSpecOptions& options)>;
// Makes open_source hand "scheme:..." to `factory` (a second registration replaces the first).
void register_source_scheme(const std::string& scheme, SourceFactory factory);
std::vector<std::string> registered_source_schemes();

// "camera:N", "<scheme>:..." of a registered scheme (the studio's "studio:<hdri>"), a folder
// (with frames.json) or a video file. Throws pt::Error naming the spec.
std::unique_ptr<FrameSource> open_source(const std::string& spec, const SourceSpecOptions& options);

// Captures on its own thread into a one-frame mailbox. Live sources: the newest frame wins
// when the reader lags (dropped() counts what was overwritten). Files: the capture thread
// waits for the reader, so no frame is lost. stop() (or the destructor) joins the thread.
class ThreadedSource : public FrameSource {
public:
    explicit ThreadedSource(std::unique_ptr<FrameSource> source);
    ~ThreadedSource() override;
    bool read(Frame& out) override;  // blocks; rethrows the capture thread's error
    std::optional<Response> response() const override { return response_; }
    bool live() const override { return live_; }
    std::string describe() const override { return description_; }
    bool set_exposure(double exposure_s) override { return source_->set_exposure(exposure_s); }
    int64_t frame_count() const override { return frame_count_; }
    void stop();
    int64_t dropped() const;

private:
    void run();
    std::unique_ptr<FrameSource> source_;
    std::optional<Response> response_;
    bool live_;
    std::string description_;
    int64_t frame_count_;
    mutable std::mutex mutex_;
    std::condition_variable changed_;
    std::optional<Frame> slot_;
    bool finished_ = false, stopping_ = false;
    std::exception_ptr error_;
    int64_t dropped_ = 0;
    std::thread thread_;
};

}  // namespace pt
