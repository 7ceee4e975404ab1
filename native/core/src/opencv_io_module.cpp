// libprobetool_cvio.so: the only code that links OpenCV's imgcodecs and videoio (their ~200
// dependencies load only when a PNG, JPEG, TIFF or video is first touched; core/opencv_io.hpp).
#include "core/opencv_io.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

namespace {

cv::VideoCapture& capture(void* c) { return *static_cast<cv::VideoCapture*>(c); }

const pt::cvio::Api kApi = {
    pt::cvio::kApiVersion,
    [](const std::string& file, const cv::Mat& image, const std::vector<int>& params) { return cv::imwrite(file, image, params); },
    [](const std::vector<unsigned char>& bytes, int flags) { return cv::imdecode(bytes, flags); },
    [](const std::string& extension, const cv::Mat& image, std::vector<unsigned char>& out, const std::vector<int>& params) {
        return cv::imencode(extension, image, out, params);
    },
    [](const std::string& path) -> void* { return new cv::VideoCapture(path); },
    [](int device, int api) -> void* { return new cv::VideoCapture(device, api); },
    [](void* c) { return capture(c).isOpened(); },
    [](void* c, cv::Mat& frame) { return capture(c).read(frame); },
    [](void* c, int property) { return capture(c).get(property); },
    [](void* c, int property, double value) { return capture(c).set(property, value); },
    [](void* c) { delete static_cast<cv::VideoCapture*>(c); },
};

}  // namespace

extern "C" __attribute__((visibility("default"))) const pt::cvio::Api* pt_cvio_api() { return &kApi; }
