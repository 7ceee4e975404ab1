#pragma once
// The mirror's reflectance (linear RGB) from the tag's own reflection: the tag's white border
// seen directly and seen in the sphere. The paper is taken as Lambertian (same radiance from
// both directions) and equally lit where both views see it.
#include "camera/camera_model.hpp"
#include "core/rig.hpp"

#include <vector>

namespace pt {

struct ReflectanceResult {
    Vec3 reflectance;          // mirror / direct, per channel
    Vec3 direct_rgb, mirror_rgb;  // mean linear values
    int direct_pixels = 0, mirror_pixels = 0;
};

// `linear` are float RGB frames already linearised (inverse response, divided by exposure and
// gain), with their marker poses. Pixels are used only well inside the white border (a margin
// of a third of a cell from its edges), directly and through the sphere. Throws pt::Error
// when either set is too small (< 20 pixels): then capture views where the tag's reflection
// is larger in the sphere (closer, the camera low over the tag).
ReflectanceResult estimate_reflectance(const std::vector<cv::Mat>& linear, const CameraModel& camera,
                                       const std::vector<Pose>& poses, const Rig& rig);

// Where a camera ray from the camera centre C (in M) along d (unit, in M) meets the sphere
// first; false if it misses.
bool ray_sphere(const Vec3& C, const Vec3& d, const Vec3& center, double radius, Vec3* hit);

}  // namespace pt
