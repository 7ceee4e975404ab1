#pragma once
// OpenCV's image codecs and video I/O, loaded on first use. libopencv_imgcodecs and
// libopencv_videoio pull in ~200 shared libraries (GDAL, GStreamer, FFmpeg, ...) that a process
// loading libprobetool.so would otherwise map at start-up, also for commands that never read a
// PNG or a video. They live in libprobetool_cvio.so beside libprobetool.so (or the program that
// links the stages), which the first call here dlopens; a missing module or dependency is a
// pt::Error naming the file and the loader's message.
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace pt::cvio {

// The module's entry point (libprobetool_cvio.so exports pt_cvio_api, returning this table).
struct Api {
    int version;  // kApiVersion
    bool (*imwrite)(const std::string& file, const cv::Mat& image, const std::vector<int>& params);
    cv::Mat (*imdecode)(const std::vector<unsigned char>& bytes, int flags);
    bool (*imencode)(const std::string& extension, const cv::Mat& image, std::vector<unsigned char>& out,
                     const std::vector<int>& params);
    void* (*video_open_file)(const std::string& path);  // a capture, opened or not (video_is_opened)
    void* (*video_open_device)(int device, int api);
    bool (*video_is_opened)(void* capture);
    bool (*video_read)(void* capture, cv::Mat& frame);
    double (*video_get)(void* capture, int property);
    bool (*video_set)(void* capture, int property, double value);
    void (*video_close)(void* capture);
};
constexpr int kApiVersion = 1;
constexpr const char* kModuleFile = "libprobetool_cvio.so";

// The loaded module's table (loaded once, thread-safe); fails with Status::IO when it cannot load.
const Api& api();

inline bool imwrite(const std::string& file, const cv::Mat& image, const std::vector<int>& params = {}) {
    return api().imwrite(file, image, params);
}
inline cv::Mat imdecode(const std::vector<unsigned char>& bytes, int flags) { return api().imdecode(bytes, flags); }
inline bool imencode(const std::string& extension, const cv::Mat& image, std::vector<unsigned char>& out,
                     const std::vector<int>& params = {}) {
    return api().imencode(extension, image, out, params);
}

// cv::VideoCapture's part the capture sources use, through the module.
class VideoCapture {
public:
    VideoCapture() = default;
    VideoCapture(const VideoCapture&) = delete;
    VideoCapture& operator=(const VideoCapture&) = delete;
    ~VideoCapture() { close(); }
    bool open(const std::string& path) { return reopen(api().video_open_file(path)); }
    bool open(int device, int api_preference) { return reopen(api().video_open_device(device, api_preference)); }
    bool isOpened() const { return capture_ && api().video_is_opened(capture_); }
    bool read(cv::Mat& frame) { return capture_ && api().video_read(capture_, frame); }
    double get(int property) const { return capture_ ? api().video_get(capture_, property) : 0; }
    bool set(int property, double value) { return capture_ && api().video_set(capture_, property, value); }

private:
    bool reopen(void* capture) {
        close();
        capture_ = capture;
        return isOpened();
    }
    void close() {
        if (capture_) api().video_close(capture_);
        capture_ = nullptr;
    }
    void* capture_ = nullptr;
};

}  // namespace pt::cvio
