#pragma once
// A camera's intrinsics and lens model as mrcal defines them; projection and unprojection
// are mrcal's own, so every lens model mrcal supports works here.
#include "core/math.hpp"
#include <opencv2/core.hpp>
#include <memory>
#include <string>
#include <vector>

namespace pt {

class CameraModel {
public:
    // `lensmodel` is an mrcal name ("LENSMODEL_OPENCV8"); intrinsics fx, fy, cx, cy, then
    // the distortion terms. Throws pt::Error when they do not fit together.
    CameraModel(const std::string& lensmodel, std::vector<double> intrinsics, int width, int height);
    static CameraModel pinhole_from_fov(int width, int height, double horizontal_fov_deg);
    static CameraModel load(const std::string& path);
    void save(const std::string& path) const;

    const std::string& lensmodel() const { return lensmodel_name_; }
    const std::vector<double>& intrinsics() const { return intrinsics_; }
    int width() const { return width_; }
    int height() const { return height_; }
    double focal_length_px() const { return 0.5 * (intrinsics_[0] + intrinsics_[1]); }

    // Camera-frame points to pixels, distortion included.
    void project(const Vec3* points, size_t n, cv::Point2d* pixels) const;
    cv::Point2d project(const Vec3& p) const;
    // Pixels to unit rays in the camera frame (mrcal's iterative solve: slow per call).
    void unproject(const cv::Point2d* pixels, size_t n, Vec3* rays) const;
    Vec3 unproject(const cv::Point2d& q) const;

private:
    std::string lensmodel_name_;
    std::vector<double> intrinsics_;
    int width_, height_;
    std::shared_ptr<const void> lensmodel_;  // mrcal_lensmodel_t, kept opaque here
};

// Unit rays for every point of the image, precomputed on a coarse grid with mrcal and
// bilinearly interpolated: renderers ask for millions of rays a frame.
class RayGrid {
public:
    RayGrid(const CameraModel& camera, int step_px = 4);
    Vec3 ray(double x, double y) const;  // pixel coordinates, may be slightly off the image

private:
    int step_, cols_, rows_;
    double origin_;
    std::vector<cv::Vec3f> rays_;
};

}  // namespace pt
