#pragma once
// The mirror's reflectance (linear RGB) from the tag's own reflection: the tag's white border
// seen directly and seen in the sphere. The paper is taken as Lambertian (same radiance from
// both directions); the light on it may vary (the sphere's shadow), so the border is compared
// cell by cell: each cell's mirrored pixels against the same cell seen directly.
#include "camera/camera_model.hpp"
#include "core/response.hpp"
#include "core/rig.hpp"

#include <functional>
#include <string>
#include <vector>

namespace pt {

struct FrameFolder;

struct ReflectanceView {
    Vec3 reflectance = Vec3(-1, -1, -1);  // this view alone; -1 when it has too few pixels
    int direct_pixels = 0, mirror_pixels = 0;
};

struct ReflectanceResult {
    Vec3 reflectance;             // R0: mirror / direct, per channel, cell-matched, the rig's Fresnel rise at each mirrored pixel's incidence taken out
    Vec3 direct_rgb, mirror_rgb;  // mean linear values (direct: weighted as the mirror sees the cells)
    int direct_pixels = 0, mirror_pixels = 0;
    int cells = 0;                // border cells seen both ways
    std::vector<ReflectanceView> views;  // per frame
    int views_measured = 0;               // views with enough pixels to measure alone
    Vec3 view_spread = Vec3(-1, -1, -1);  // max - min of their values; -1 with fewer than 2
};

// `linear` are float RGB frames already linearised (inverse response, divided by exposure and
// gain; non-finite where a code was clipped or near-black: such pixels are skipped), with
// their marker poses. Pixels are used only inside the white border, an eighth of a cell from
// its edges (pose and sphere errors), with their whole footprint (+-0.5 px) seeing it the
// same way (in the mirror a pixel spans a good part of a cell), directly and through the sphere. Throws pt::Error (NotFound)
// when either set is too small (< min_pixels): then capture views where the tag's reflection
// is larger in the sphere (closer, the camera low over the tag).
ReflectanceResult estimate_reflectance(const std::vector<cv::Mat>& linear, const CameraModel& camera,
                                       const std::vector<Pose>& poses, const Rig& rig, int min_pixels = 20);

// Where a camera ray from the camera centre C (in M) along d (unit, in M) meets the sphere
// first; false if it misses.
bool ray_sphere(const Vec3& C, const Vec3& d, const Vec3& center, double radius, Vec3* hit);

// An 8-bit RGB frame as linear radiance: inverse response / (exposure x gain); NaN where the
// code is <= low_code or >= high_code (unmeasured or clipped).
cv::Mat linearise_frame(const cv::Mat& frame, const Response& response, double exposure_s, double gain, int low_code,
                        int high_code);

struct ReflectanceFramesOptions {
    int low_code = 5, high_code = 250;
    int min_pixels = 20;
};

struct ReflectanceFramesResult {
    ReflectanceResult result;
    std::vector<std::string> files;     // of the views used, in order (result.views)
    std::vector<Pose> poses;            // from the tag, per view used
    std::vector<std::string> rejected;  // "file: why"
    double time_s = 0;
};

// A frames folder (docs/formats.md#framesjson): each frame's tag detected with libapriltag and
// its pose solved (as the sphere calibration does), the frame linearised with `response`, then
// estimate_reflectance with the rig's sphere. progress(fraction, stage) returns false to cancel.
ReflectanceFramesResult calibrate_reflectance_frames(const FrameFolder& folder, const Response& response,
                                                     const CameraModel& camera, const Rig& rig,
                                                     const ReflectanceFramesOptions& options,
                                                     const std::function<bool(double, const char*)>& progress = {});

// report.json (docs/formats.md#reflectance-reportjson). `response_source` says where the
// response came from ("file", "frames.json", "assumed sRGB").
void write_reflectance_report(const ReflectanceFramesResult& r, const Rig& rig, const std::string& response_source,
                              const std::string& path);

}  // namespace pt
