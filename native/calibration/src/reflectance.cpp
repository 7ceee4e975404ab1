#include "calibration/reflectance.hpp"
#include "core/error.hpp"
#include "studio/studio.hpp"  // make_tag_pattern: the printed tag's cells

namespace pt {
namespace {

// True when the point (x, y) of the table plane lies in the tag's white border ring, at least
// `margin` from its edges. The ring is the outermost cells of libapriltag's image.
struct Ring {
    double inner, outer, margin;
    bool contains(double x, double y) const {
        const double m = std::max(std::abs(x), std::abs(y));
        return m > inner + margin && m < outer - margin;
    }
};

}  // namespace

bool ray_sphere(const Vec3& C, const Vec3& d, const Vec3& center, double radius, Vec3* hit) {
    const Vec3 oc = C - center;
    const double b = oc.dot(d), c = oc.dot(oc) - radius * radius, disc = b * b - c;
    if (disc < 0) return false;
    const double t = -b - std::sqrt(disc);
    if (t <= 0) return false;
    *hit = C + t * d;
    return true;
}

ReflectanceResult estimate_reflectance(const std::vector<cv::Mat>& linear, const CameraModel& camera,
                                       const std::vector<Pose>& poses, const Rig& rig) {
    require(linear.size() == poses.size() && !linear.empty(), "reflectance: one pose per frame is needed");
    const TagPattern tag = make_tag_pattern(rig.marker_family, rig.marker_id);
    const double cell = rig.marker_size_m / tag.black_cells;
    // The white ring: from the black square's edge out to the printed image's edge.
    const Ring ring{0.5 * rig.marker_size_m, 0.5 * cell * tag.cells.cols, cell / 3};
    require(ring.outer > ring.inner + 2 * ring.margin, "reflectance: the tag family has no white border to measure");
    const RayGrid rays(camera, 2);
    ReflectanceResult r;
    cv::Vec3d direct(0, 0, 0), mirror(0, 0, 0);
    for (size_t f = 0; f < linear.size(); ++f) {
        const cv::Mat& img = linear[f];
        require(img.type() == CV_32FC3 && img.cols == camera.width() && img.rows == camera.height(),
                "reflectance: frames must be linear float RGB of the camera's size");
        const Pose& T = poses[f];
        const Vec3 C = T.camera_center_m();
        for (int y = 0; y < img.rows; ++y)
            for (int x = 0; x < img.cols; ++x) {
                const Vec3 d = T.direction_to_marker(rays.ray(x, y));
                const cv::Vec3f v = img.at<cv::Vec3f>(y, x);
                Vec3 hit;
                if (ray_sphere(C, d, rig.sphere_center_m, rig.sphere_radius_m, &hit)) {
                    const Vec3 n = (hit - rig.sphere_center_m) / rig.sphere_radius_m;
                    const Vec3 o = d - 2 * d.dot(n) * n;  // the mirrored ray
                    if (o[2] >= -1e-6) continue;          // goes up: does not see the table
                    const double t = -hit[2] / o[2];
                    const Vec3 p = hit + t * o;
                    // A pixel's footprint grows in the mirror: only the ring's middle counts.
                    if (ring.contains(p[0], p[1])) mirror += cv::Vec3d(v[0], v[1], v[2]), ++r.mirror_pixels;
                } else if (d[2] < 0) {
                    const Vec3 p = C + (-C[2] / d[2]) * d;
                    if (ring.contains(p[0], p[1])) direct += cv::Vec3d(v[0], v[1], v[2]), ++r.direct_pixels;
                }
            }
    }
    if (r.direct_pixels < 20 || r.mirror_pixels < 20)
        fail(Status::NotFound, "reflectance: the tag's white border covers " + std::to_string(r.direct_pixels) + " pixels directly and " +
                                   std::to_string(r.mirror_pixels) +
                                   " in the mirror (need 20 each): capture views with the camera low over the tag, close to the sphere");
    r.direct_rgb = Vec3(direct[0], direct[1], direct[2]) / r.direct_pixels;
    r.mirror_rgb = Vec3(mirror[0], mirror[1], mirror[2]) / r.mirror_pixels;
    for (int c = 0; c < 3; ++c) {
        require(r.direct_rgb[c] > 0, "reflectance: the tag's white border reads 0 (under-exposed)");
        r.reflectance[c] = r.mirror_rgb[c] / r.direct_rgb[c];
    }
    return r;
}

}  // namespace pt
