#include "core/error.hpp"
#include "core/math.hpp"

namespace pt {

Pose look_at(const Vec3& eye, const Vec3& target, const Vec3& up) {
    const Vec3 z = normalized(target - eye);  // optical axis
    require(cv::norm(target - eye) > 0, "look_at: eye and target coincide");
    // OpenCV camera: +y points down the image, so image-up is -y.
    Vec3 x = z.cross(up);
    require(cv::norm(x) > 1e-9, "look_at: up is parallel to the viewing direction");
    x = normalized(x);
    const Vec3 y = z.cross(x);
    Pose p;
    p.R = Mat3(x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]);
    p.t = -(p.R * eye);
    return p;
}

}  // namespace pt
