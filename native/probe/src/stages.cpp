// The built-in marker and sphere stages (native/marker, native/sphere) behind the probe's
// function objects.
#include "marker/marker.hpp"
#include "probe/probe.hpp"
#include "sphere/sphere.hpp"

#include <memory>

namespace pt {

MarkerFn default_marker_stage(const CameraModel& camera, const Rig& rig, const ProbeOptions& options) {
    // The edge refinement linearises the frame: it needs the camera's response.
    MarkerOptions mo;
    mo.response = options.response;
    return marker_stage(camera, rig, mo);
}

MarkerFn marker_stage(const CameraModel& camera, const Rig& rig, const MarkerOptions& mo) {
    // std::function needs a copyable callable; the tracker is shared by the copies.
    auto tracker = std::make_shared<MarkerTracker>(camera, rig, mo);
    return [tracker](const cv::Mat& rgb) {
        const MarkerObservation o = tracker->track(rgb);
        MarkerReading r;
        r.found = o.found;
        r.pose = o.pose_raw;  // measurement, not the smoothed pose: the unwrap wants no lag
        r.corners_px = o.corners_px;
        r.hamming = o.hamming;
        r.detect_ms = o.detect_ms;
        r.pose_ms = o.pose_ms;
        return r;
    };
}

SphereFn default_sphere_stage(const CameraModel& camera, const Rig& rig, const ProbeOptions& options) {
    SphereOptions so;
    so.refine = options.refine_sphere;
    so.response = options.response;
    return [camera, rig, so](const cv::Mat& rgb, const Pose& T_cm) {
        const SphereResult s = locate_sphere(camera, T_cm, rig, rgb, so);
        SphereReading r;
        r.valid = s.outline.valid;
        r.center_c = s.center_c;
        r.center_px = s.outline.center_px;
        r.radius_px = s.outline.radius_px;
        r.outline_px = s.outline.outline_px;
        r.refined = s.refined;
        // The sphere stage's own call: a conclusive rim contradicts the predicted place (a faint,
        // dim or clipped rim says nothing either way).
        r.misplaced = s.misplaced;
        return r;
    };
}

}  // namespace pt
