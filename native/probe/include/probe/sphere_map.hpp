#pragma once
// The paper's view-space sphere map, for renderers that want one: the mirror ball as an
// orthographic view from the current camera direction, filled from the world map (so it
// has no blind cone and no perspective distortion).
//
// Pixel (x, y) of the size x size image is the disc point (s, t) = ((x + 0.5) / size * 2 - 1,
// 1 - (y + 0.5) / size * 2); inside the disc the ball's normal is n = s e_x + t e_y +
// sqrt(1 - s^2 - t^2) w, with w the direction from the ball toward the camera and e_x, e_y the
// camera's right and up directions made orthogonal to w, all in M. The pixel holds the world
// map's radiance toward the reflection 2 (n.w) n - w. Outside the disc: 0.
#include "core/math.hpp"

#include <opencv2/core.hpp>

namespace pt {

// `env` (and `confidence`, CV_32F, optional) in M; T_cm gives the camera direction and its
// image axes; `sphere_center_m` is where the ball is. Outputs CV_32FC3 (and CV_32F).
cv::Mat view_sphere_map(const cv::Mat& env, const Pose& T_cm, const Vec3& sphere_center_m, int size,
                        const cv::Mat& confidence = cv::Mat(), cv::Mat* confidence_out = nullptr);

// The world direction a pixel of that map reflects (false outside the disc); the map's inverse
// in tests and for renderers that look directions up.
bool view_sphere_direction(const Pose& T_cm, const Vec3& sphere_center_m, int size, double x, double y, Vec3& d_m);

// The paper's sphere maps as a renderer looks them up (orthographic along the camera's +z, OpenCV
// axes, row 0 the top): texel (col, row) holds the ball's normal m = (x, y, -sqrt(1 - x^2 - y^2)) in
// the camera frame, x = 2 (col + 0.5) / size - 1, y likewise with row (outside the disc: the rim's
// normal). `mirror_out` holds the radiance of `env` toward r = 2 (m.e) m - e, e = (0, 0, -1);
// `diffuse_out` holds `irradiance` (an E(n) map) at m, divided by pi. Both bilinear; R is T_cm's
// rotation. Either output may be null.
void camera_sphere_maps(const cv::Mat& env, const cv::Mat& irradiance, const Mat3& R, int size, cv::Mat* mirror_out,
                        cv::Mat* diffuse_out);

}  // namespace pt
