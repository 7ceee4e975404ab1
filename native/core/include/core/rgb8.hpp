#pragma once
// A frame as the stages take it, CV_8UC3 RGB, from what the photo reader gives.
#include <opencv2/core.hpp>
#include <string>

namespace pt {

// Grey (a grey JPEG) made RGB, alpha (a PNG with transparency) dropped, RGB as it is (no
// copy). Anything else (16-bit, float, 2 channels) is pt::Error(Format) "WHERE: must be an
// 8-bit image ...".
cv::Mat to_rgb8(const cv::Mat& image, const std::string& where);

}  // namespace pt
