#pragma once
// Image files: OpenEXR for HDR (float RGB in memory), PNG/JPEG through OpenCV for 8-bit.
// In memory every image is RGB(A) order, row 0 the top row.
#include <opencv2/core.hpp>
#include <cstdint>
#include <map>
#include <string>

namespace pt {

// What loading an HDR file changed so that every value is finite and >= 0.
struct LoadReport {
    int64_t negative_count = 0;  // set to 0
    int64_t nan_count = 0;       // set to 0
    int64_t inf_count = 0;       // +Inf set to 65504, -Inf to 0
    double most_negative = 0.0;
};

// By extension: .exr gives CV_32FC3 (or CV_32FC1 for a single Y channel), anything else
// goes through read_photo (imageio/photo.hpp: JPEG, PNG, TIFF) and must be 8-bit:
// CV_8UC1/3/4. Throws pt::Error naming the file.
cv::Mat load_image(const std::string& path, LoadReport* report = nullptr);

// Makes an HDR image finite and non-negative in place, counting what it changed.
void sanitize_hdr(cv::Mat& image, LoadReport& report);

// .png/.jpg for CV_8U, .exr for CV_32F (half floats with ZIP unless float32), .hdr (Radiance
// RGBE) for CV_32FC3. String `attributes` go into the EXR header (ignored for the others).
// Atomic (core/atomic_file.hpp): a failed save leaves the previous file as it was.
void save_image(const cv::Mat& image, const std::string& path, bool exr_float32 = false,
                const std::map<std::string, std::string>& attributes = {});

// String attributes of an EXR header (for tests and tools).
std::map<std::string, std::string> read_exr_attributes(const std::string& path);

}  // namespace pt
