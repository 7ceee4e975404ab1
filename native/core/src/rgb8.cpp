#include "core/rgb8.hpp"
#include "core/error.hpp"

#include <opencv2/imgproc.hpp>

namespace pt {

cv::Mat to_rgb8(const cv::Mat& m, const std::string& where) {
    if (m.empty()) fail(Status::Format, where + ": empty image");
    if (m.depth() != CV_8U)
        fail(Status::Format, where + ": must be an 8-bit image (grey, RGB or RGBA), this one has " + std::to_string(8 * m.elemSize1()) +
                                 " bits per channel");
    cv::Mat out;
    if (m.channels() == 3) return m;
    if (m.channels() == 1) cv::cvtColor(m, out, cv::COLOR_GRAY2RGB);
    else if (m.channels() == 4) cv::cvtColor(m, out, cv::COLOR_RGBA2RGB);
    else fail(Status::Format, where + ": must have 1, 3 or 4 channels");
    return out;
}

}  // namespace pt
