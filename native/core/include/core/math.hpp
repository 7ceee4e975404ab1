#pragma once
// Small geometry shared by the stages: OpenCV's fixed-size types, plus the pose convention of
// docs/conventions.md (x_c = R x_m + t).
#include <opencv2/core.hpp>
#include <cmath>

namespace pt {

using Vec3 = cv::Vec3d;
using Mat3 = cv::Matx33d;

constexpr double kPi = 3.14159265358979323846;

inline double deg2rad(double d) { return d * kPi / 180.0; }
inline double rad2deg(double r) { return r * 180.0 / kPi; }

inline Vec3 normalized(const Vec3& v) {
    const double n = cv::norm(v);
    return n > 0 ? v / n : v;
}

// Angle between two directions, radians, stable for small and large angles.
inline double angle_between(const Vec3& a, const Vec3& b) {
    return std::atan2(cv::norm(a.cross(b)), a.dot(b));
}

// Marker-to-camera rigid transform.
struct Pose {
    Mat3 R = Mat3::eye();
    Vec3 t = Vec3(0, 0, 0);

    Vec3 to_camera(const Vec3& x_m) const { return R * x_m + t; }
    Vec3 camera_center_m() const { return -(R.t() * t); }
    Vec3 direction_to_marker(const Vec3& d_c) const { return R.t() * d_c; }
};

// Camera at eye looking at target, image-up near `up` (OpenCV camera: +y down).
Pose look_at(const Vec3& eye, const Vec3& target, const Vec3& up);

}  // namespace pt
