#pragma once
// Exact perspective unwrap of a mirror ball into the world environment map.
//
// For a texel direction d, the sphere point whose normal n bisects d and the direction u
// toward the camera reflects the camera's ray into d. n lies in the plane of d and the
// camera-to-centre axis; there the condition is one equation in one angle, which has one
// root that Newton's method brackets and finds to machine precision.
#include "camera/camera_model.hpp"
#include "core/response.hpp"
#include "core/rig.hpp"

namespace pt {

struct UnwrapOptions {
    int env_height = 128;
    Response response;
    double exposure_s = 1, gain = 1;
    double min_cos_incidence = 0.1;  // ~84 deg: more grazing texels get no confidence
    int threads = 0;
    bool want_codes = false;  // also give the codes each texel's sample mixed (for HDR merging)
};

struct UnwrapResult {
    cv::Mat env;         // CV_32FC3 radiance, 0 where confidence is 0
    cv::Mat confidence;  // CV_32F in [0,1]
    // With want_codes: per channel, the smallest and largest of the four 8-bit codes the
    // bilinear sample mixed (CV_8UC3, 0 where confidence is 0).
    cv::Mat code_min, code_max;
};

// The frame's pixels that the sphere (plus a margin for the lens and the bilinear taps)
// covers at pose T; all of the frame if the sphere is partly behind the camera.
cv::Rect sphere_roi(const CameraModel& camera, const Rig& rig, const Pose& T, const cv::Size& size);

// Where the sphere reflects the camera (at C_m, marker frame) toward direction d: the unit
// normal n of that sphere point, and the cosine of the incidence angle. Returns false in the
// blind direction (d pointing straight away from the camera through the sphere).
bool mirror_normal(const Vec3& camera_m, const Vec3& center_m, double radius_m, const Vec3& d, Vec3& n,
                   double& cos_incidence);

UnwrapResult unwrap(const cv::Mat& frame_rgb8, const CameraModel& camera, const Rig& rig, const Pose& T_cm,
                    const UnwrapOptions& options);
// The same for a linear radiance image (CV_32FC3, already divided by exposure and gain, as an
// HDR merge gives): response, exposure_s and gain of `options` are not used.
UnwrapResult unwrap_radiance(const cv::Mat& radiance, const CameraModel& camera, const Rig& rig, const Pose& T_cm,
                             const UnwrapOptions& options);

}  // namespace pt
