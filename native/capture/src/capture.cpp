#include "capture/capture.hpp"
#include "core/error.hpp"
#include "core/opencv_io.hpp"
#include "core/json.hpp"
#include "core/parallel.hpp"
#include "core/rgb8.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>  // the CAP_ constants; the code is in libprobetool_cvio.so
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>

namespace pt {
namespace fs = std::filesystem;
namespace {

// Every source hands out 8-bit RGB (core/rgb8.hpp).
Response parse_response(const JsonReader& r) {
    Response out;
    const std::string kind = r.string("response.kind");
    if (kind == "linear") out.kind = Response::Kind::Linear;
    else if (kind == "srgb") out.kind = Response::Kind::Srgb;
    else if (kind == "gamma") {
        out.kind = Response::Kind::Gamma;
        out.gamma = r.number("response.gamma");
        if (!(out.gamma > 0.1 && out.gamma < 10)) fail(Status::Format, r.file() + ": response.gamma must be in (0.1, 10)");
    } else fail(Status::Format, r.file() + ": response.kind must be \"linear\", \"srgb\" or \"gamma\", not \"" + kind + "\"");
    return out;
}

}  // namespace

std::vector<PoseEntry> load_poses_json(const std::string& path) {
    const nlohmann::json pj = read_json_file(path);
    const JsonReader pr(path, pj);
    const auto& list = pr.at("poses");
    if (!list.is_array()) fail(Status::Format, path + ": poses must be an array");
    std::vector<PoseEntry> out;
    for (size_t i = 0; i < list.size(); ++i) {
        const JsonReader e(path + ": poses[" + std::to_string(i) + "]", list[i]);
        PoseEntry p;
        const auto R = e.numbers("R_cm", 9);
        const auto t = e.numbers("t_cm_m", 3);
        for (int k = 0; k < 9; ++k) p.T_cm.R.val[k] = R[k];
        p.T_cm.t = Vec3(t[0], t[1], t[2]);
        if (e.has("file")) p.file = e.string("file");
        out.push_back(p);
    }
    return out;
}

namespace {

class FolderSource : public FrameSource {
public:
    explicit FolderSource(const std::string& folder) : folder_(folder) {
        const std::string list = (fs::path(folder) / "frames.json").string();
        if (!fs::exists(list)) fail(Status::NotFound, folder + ": no frames.json in this folder");
        const nlohmann::json j = read_json_file(list);
        const JsonReader r(list, j);
        const auto& frames = r.at("frames");
        if (!frames.is_array() || frames.empty()) fail(Status::Format, list + ": frames must be a non-empty array");
        if (r.has("response")) response_ = parse_response(r);
        double last_t = -1e300;
        for (size_t i = 0; i < frames.size(); ++i) {
            const JsonReader e(list + ": frames[" + std::to_string(i) + "]", frames[i]);
            Entry entry;
            entry.file = e.string("file");
            const std::optional<double> listed_exposure = e.has("exposure_s") ? std::optional<double>(e.number("exposure_s")) : std::nullopt;
            const std::optional<double> listed_gain = e.has("gain") ? std::optional<double>(e.number("gain")) : std::nullopt;
            if (listed_exposure && !(*listed_exposure > 0)) fail(Status::Format, e.file() + ": exposure_s must be > 0");
            if (listed_gain && !(*listed_gain > 0)) fail(Status::Format, e.file() + ": gain must be > 0");
            // What frames.json leaves out comes from the photo's EXIF (docs/formats.md#framesjson).
            const FrameExposure x = frame_exposure((fs::path(folder) / entry.file).string(), e.file() + ".exposure_s", listed_exposure, listed_gain);
            entry.exposure_s = x.exposure_s;
            entry.gain = x.gain;
            entry.timestamp_s = e.number("timestamp_s");
            if (entry.timestamp_s < last_t) fail(Status::Format, e.file() + ": timestamp_s must not decrease");
            last_t = entry.timestamp_s;
            entries_.push_back(entry);
        }
        // The studio's truth, when the folder came from `probetool simulate`.
        const std::string poses = (fs::path(folder) / "truth" / "poses.json").string();
        if (fs::exists(poses)) {
            std::map<std::string, Pose> by_file;
            for (const PoseEntry& p : load_poses_json(poses)) by_file[p.file] = p.T_cm;
            for (auto& entry : entries_) {
                const auto it = by_file.find(entry.file);
                if (it != by_file.end()) entry.truth = it->second;
            }
        }
    }

    int64_t frame_count() const override { return static_cast<int64_t>(entries_.size()); }

    bool read(Frame& out) override {
        if (next_ >= entries_.size()) return false;
        const Entry& e = entries_[next_];
        const std::string path = (fs::path(folder_) / e.file).string();
        out.image = to_rgb8(load_image(path), path);
        // As written: two folders recorded on one clock (two cameras) keep their offset.
        out.timestamp_s = e.timestamp_s;
        out.exposure_s = e.exposure_s;
        out.gain = e.gain;
        out.index = static_cast<int64_t>(next_++);
        out.truth_T_cm = e.truth;
        return true;
    }
    std::optional<Response> response() const override { return response_; }
    std::string describe() const override { return folder_ + " (" + std::to_string(entries_.size()) + " frames)"; }

private:
    struct Entry {
        std::string file;
        double exposure_s = 0, gain = 1, timestamp_s = 0;
        std::optional<Pose> truth;
    };
    std::string folder_;
    std::vector<Entry> entries_;
    std::optional<Response> response_;
    size_t next_ = 0;
};

class VideoSource : public FrameSource {
public:
    VideoSource(const std::string& path, double exposure_s, const std::vector<double>& cycle)
        : path_(path), exposure_s_(exposure_s), cycle_(cycle) {
        for (double e : cycle_)
            if (!(e > 0) || !std::isfinite(e)) fail(Status::InvalidArgument, path + ": exposure cycle: every exposure must be > 0 s");
        if (!fs::exists(path)) fail(Status::NotFound, path + ": no such video file");
        if (!capture_.open(path) || !capture_.isOpened())
            fail(Status::Format, path + ": OpenCV cannot open this video (unknown container or codec)");
    }
    bool read(Frame& out) override {
        cv::Mat bgr;
        if (!capture_.read(bgr) || bgr.empty()) return false;
        cv::Mat rgb;
        if (bgr.channels() == 3) cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
        else rgb = to_rgb8(bgr, path_);
        out.image = rgb;
        out.timestamp_s = capture_.get(cv::CAP_PROP_POS_MSEC) / 1000.0;
        out.exposure_s = cycle_.empty() ? exposure_s_ : cycle_[static_cast<size_t>(index_) % cycle_.size()];
        out.gain = 1;
        out.index = index_++;
        out.truth_T_cm.reset();
        return true;
    }
    std::string describe() const override { return path_; }

private:
    std::string path_;
    double exposure_s_;
    std::vector<double> cycle_;
    cvio::VideoCapture capture_;  // OpenCV's videoio, loaded on first use
    int64_t index_ = 0;
};

class CameraSource : public FrameSource {
public:
    CameraSource(int device, const CameraCaptureOptions& o) : name_("camera:" + std::to_string(device)) {
        const std::string node = "/dev/video" + std::to_string(device);
        if (!fs::exists(node)) fail(Status::NotFound, name_ + ": no such device (" + node + " does not exist)");
        if (!capture_.open(device, cv::CAP_V4L2) || !capture_.isOpened())
            fail(Status::IO, name_ + ": " + node + " exists but V4L2 cannot open it (busy, or not a capture device)");
        if (o.width > 0) capture_.set(cv::CAP_PROP_FRAME_WIDTH, o.width);
        if (o.height > 0) capture_.set(cv::CAP_PROP_FRAME_HEIGHT, o.height);
        if (o.fps > 0) capture_.set(cv::CAP_PROP_FPS, o.fps);
        for (double e : o.exposures_s)
            if (!(e > 0)) fail(Status::InvalidArgument, name_ + ": exposure cycle: every exposure must be > 0 s");
        cycle_ = o.exposures_s;
        if (!cycle_.empty()) {
            capture_.set(cv::CAP_PROP_AUTO_EXPOSURE, 1);
        } else if (o.exposure_s > 0) {
            // V4L2: auto exposure "manual" is 1; exposure_absolute counts 100 us. Drivers that
            // refuse keep auto exposure, and the frames then report the exposure they read back.
            capture_.set(cv::CAP_PROP_AUTO_EXPOSURE, 1);
            manual_exposure_ = capture_.set(cv::CAP_PROP_EXPOSURE, o.exposure_s * 1e4);
        }
        if (o.gain >= 0) capture_.set(cv::CAP_PROP_GAIN, o.gain);
        start_ = std::chrono::steady_clock::now();
    }
    bool read(Frame& out) override {
        double requested = 0;
        {
            std::lock_guard<std::mutex> lock(requested_mutex_);
            std::swap(requested, requested_);
        }
        if (requested > 0) {  // set_exposure: manual exposure, the cycle dropped
            cycle_.clear();
            capture_.set(cv::CAP_PROP_AUTO_EXPOSURE, 1);
            manual_exposure_ = capture_.set(cv::CAP_PROP_EXPOSURE, requested * 1e4);
        }
        double stepped = 0;
        if (!cycle_.empty()) {  // the next exposure of the cycle, set before the frame is grabbed
            stepped = cycle_[static_cast<size_t>(index_) % cycle_.size()];
            if (!capture_.set(cv::CAP_PROP_EXPOSURE, stepped * 1e4)) stepped = 0;
        }
        cv::Mat bgr;
        if (!capture_.read(bgr) || bgr.empty()) fail(Status::IO, name_ + ": the device stopped delivering frames");
        cv::cvtColor(to_rgb8(bgr, name_), out.image, cv::COLOR_BGR2RGB);
        out.timestamp_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        const double e = capture_.get(cv::CAP_PROP_EXPOSURE);
        out.exposure_s = !cycle_.empty() ? stepped : manual_exposure_ && e > 0 ? e * 1e-4 : 0;
        out.gain = 1;
        out.index = index_++;
        out.truth_T_cm.reset();
        return true;
    }
    bool live() const override { return true; }
    std::string describe() const override { return name_; }
    bool set_exposure(double exposure_s) override {
        if (!(exposure_s > 0) || !std::isfinite(exposure_s)) fail(Status::InvalidArgument, name_ + ": exposure must be > 0 s");
        std::lock_guard<std::mutex> lock(requested_mutex_);
        requested_ = exposure_s;  // applied before the next grab, on the capture thread
        return true;
    }

private:
    std::string name_;
    std::mutex requested_mutex_;
    double requested_ = 0;
    cvio::VideoCapture capture_;  // OpenCV's videoio, loaded on first use
    bool manual_exposure_ = false;
    std::vector<double> cycle_;
    std::chrono::steady_clock::time_point start_;
    int64_t index_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> open_folder(const std::string& folder) { return std::make_unique<FolderSource>(folder); }
std::unique_ptr<FrameSource> open_video(const std::string& path, double exposure_s, const std::vector<double>& exposures_s) {
    require(exposure_s >= 0, "video exposure_s: must be >= 0");
    return std::make_unique<VideoSource>(path, exposure_s, exposures_s);
}
std::unique_ptr<FrameSource> open_camera(int device, const CameraCaptureOptions& o) {
    require(device >= 0, "camera: device number must be >= 0");
    return std::make_unique<CameraSource>(device, o);
}
// The registered schemes; registration happens once at start-up, lookups after.
std::mutex& schemes_mutex() {
    static std::mutex m;
    return m;
}
std::map<std::string, SourceFactory>& schemes() {
    static std::map<std::string, SourceFactory> m;
    return m;
}

void register_source_scheme(const std::string& scheme, SourceFactory factory) {
    require(!scheme.empty() && scheme.find(':') == std::string::npos, "register_source_scheme: \"" + scheme + "\" is not a scheme name");
    require(static_cast<bool>(factory), "register_source_scheme: " + scheme + ": no factory");
    std::lock_guard<std::mutex> lock(schemes_mutex());
    schemes()[scheme] = std::move(factory);
}

std::vector<std::string> registered_source_schemes() {
    std::lock_guard<std::mutex> lock(schemes_mutex());
    std::vector<std::string> out;
    for (const auto& entry : schemes()) out.push_back(entry.first);
    return out;
}

std::unique_ptr<FrameSource> open_source(const std::string& spec, const SourceSpecOptions& o) {
    if (spec.empty()) fail(Status::InvalidArgument, "source: empty (give camera:N, a registered scheme such as studio:HDRI, a folder or a video file)");
    if (spec.rfind("camera:", 0) == 0) {
        const std::string n = spec.substr(7);
        size_t used = 0;
        int device = -1;
        try {
            device = std::stoi(n, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (n.empty() || used != n.size() || device < 0)
            fail(Status::InvalidArgument, "source \"" + spec + "\": camera:N needs a device number N >= 0");
        return open_camera(device, o.camera);
    }
    // A registered scheme (the studio's "studio:"): its factory gets what follows the colon.
    if (const size_t colon = spec.find(':'); colon != std::string::npos && colon > 0) {
        SourceFactory factory;
        {
            std::lock_guard<std::mutex> lock(schemes_mutex());
            const auto it = schemes().find(spec.substr(0, colon));
            if (it != schemes().end()) factory = it->second;
        }
        if (factory) return factory(spec, spec.substr(colon + 1), o);
    }
    std::error_code ec;
    if (fs::is_directory(spec, ec)) return open_folder(spec);
    if (fs::is_regular_file(spec, ec)) return open_video(spec, o.video_exposure_s, o.camera.exposures_s);
    std::string schemes_known = "camera:N";
    for (const std::string& scheme : registered_source_schemes()) schemes_known += ", " + scheme + ":...";
    fail(Status::NotFound, "source \"" + spec + "\": no such folder or file (give " + schemes_known + ", a folder or a video file)");
}

ThreadedSource::ThreadedSource(std::unique_ptr<FrameSource> source)
    : source_(std::move(source)), response_(source_->response()), live_(source_->live()), description_(source_->describe()),
      frame_count_(source_->frame_count()) {
    thread_ = std::thread([this] {
        name_this_thread("pt source");
        run();
    });
}

ThreadedSource::~ThreadedSource() { stop(); }

void ThreadedSource::run() {
    try {
        for (;;) {
            Frame f;
            if (!source_->read(f)) break;
            std::unique_lock<std::mutex> lock(mutex_);
            // Files wait for the reader; live sources overwrite an unread frame.
            if (!live_) changed_.wait(lock, [&] { return !slot_ || stopping_; });
            if (stopping_) break;
            if (slot_) ++dropped_;
            slot_ = std::move(f);
            changed_.notify_all();
        }
    } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        error_ = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
    changed_.notify_all();
}

bool ThreadedSource::read(Frame& out) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return slot_ || finished_; });
    if (slot_) {
        out = std::move(*slot_);
        slot_.reset();
        changed_.notify_all();
        return true;
    }
    if (error_) std::rethrow_exception(error_);
    return false;
}

void ThreadedSource::stop() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stopping_ = true;
        changed_.notify_all();
    }
    if (thread_.joinable()) thread_.join();
}

int64_t ThreadedSource::dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
}

}  // namespace pt
