#include "probe/two_camera.hpp"
#include "core/error.hpp"
#include "marker/marker.hpp"

#include <chrono>
#include <limits>

namespace pt {

MarkerFn fixed_pose_marker_stage(const CameraModel& camera, const Rig& rig, const Pose& T_cm) {
    MarkerReading reading;
    reading.found = true;
    reading.pose = T_cm;
    const auto corners_m = marker_corners_m(rig.marker_size_m);
    for (int k = 0; k < 4; ++k) reading.corners_px[k] = camera.project(T_cm.to_camera(corners_m[k]));
    return [reading](const cv::Mat&) { return reading; };
}

Probe make_fixed_camera_probe(const CameraModel& camera, const Rig& rig, const Pose& T_cm, ProbeOptions options) {
    const auto corners_m = marker_corners_m(rig.marker_size_m);
    for (int k = 0; k < 4; ++k) {
        const Vec3 c = T_cm.to_camera(corners_m[k]);
        const cv::Point2d q = c[2] > 0 ? camera.project(c) : cv::Point2d(-1, -1);
        if (!(c[2] > 0 && q.x >= 0 && q.y >= 0 && q.x <= camera.width() - 1 && q.y <= camera.height() - 1))
            fail(Status::InvalidArgument,
                 "environment_camera: the tag's corner " + std::to_string(k) +
                     " is outside the environment camera's image at its pose (the camera must see the tag's place)");
    }
    options.max_edge_width_px = std::numeric_limits<double>::infinity();
    return Probe(camera, rig, options, fixed_pose_marker_stage(camera, rig, T_cm));
}

SceneMatch match_scene_frame(const Probe& environment_probe, double t, double max_age_s) {
    require(max_age_s > 0, "max_age_s: must be > 0");
    SceneMatch m;
    m.has_map = environment_probe.has_map();
    if (!m.has_map) {
        m.stale = true;
        return m;
    }
    const ProbeResult& good = environment_probe.last_good();
    m.environment_index = good.index;
    m.environment_timestamp_s = good.timestamp_s;
    m.age_s = t - good.timestamp_s;
    m.stale = m.age_s > max_age_s;
    return m;
}

SceneCamera::SceneCamera(const CameraModel& camera, const Rig& rig, const ProbeOptions& options) : camera_(camera) {
    MarkerOptions mo;
    mo.response = options.response;  // the edge refinement linearises the frame
    tracker_ = std::make_unique<MarkerTracker>(camera_, rig, mo);
}

SceneCamera::~SceneCamera() = default;
SceneCamera::SceneCamera(SceneCamera&&) noexcept = default;

SceneFrame SceneCamera::process(const cv::Mat& rgb, double t, const Probe& environment_probe, double max_age_s) {
    SceneFrame f = track(rgb);
    f.match = match_scene_frame(environment_probe, t, max_age_s);
    return f;
}

SceneFrame SceneCamera::process(const cv::Mat& rgb, double t, const LiveSnapshot* environment, double max_age_s) {
    SceneFrame f = track(rgb);
    f.match = match_scene_frame(environment, t, max_age_s);
    return f;
}

SceneFrame SceneCamera::track(const cv::Mat& rgb) {
    if (rgb.cols != camera_.width() || rgb.rows != camera_.height())
        fail(Status::InvalidArgument, "scene frame: " + std::to_string(rgb.cols) + "x" + std::to_string(rgb.rows) +
                                          " does not match the scene camera's " + std::to_string(camera_.width()) + "x" +
                                          std::to_string(camera_.height()));
    SceneFrame f;
    const auto t0 = std::chrono::steady_clock::now();
    const MarkerObservation o = tracker_->track(rgb);
    f.track_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    f.pose_valid = o.found;
    if (o.found) {
        f.pose = o.pose;
        f.pose_raw = o.pose_raw;
        f.hamming = o.hamming;
    }
    return f;
}

SceneMatch match_scene_frame(const LiveSnapshot* environment, double t, double max_age_s) {
    require(max_age_s > 0, "max_age_s: must be > 0");
    SceneMatch m;
    m.has_map = environment && environment->has_map && environment->result.age_frames >= 0;
    if (!m.has_map) {
        m.stale = true;
        return m;
    }
    // The newest snapshot's frame, and how far back the last frame that went into the map was.
    const ProbeResult& r = environment->result;
    m.environment_index = r.index - r.age_frames;
    m.environment_timestamp_s = r.timestamp_s - r.age_s;
    m.age_s = t - m.environment_timestamp_s;
    m.stale = m.age_s > max_age_s;
    return m;
}

std::vector<std::pair<int, int64_t>> two_camera_order(const std::vector<double>& scene, const std::vector<double>& env) {
    std::vector<std::pair<int, int64_t>> order;
    size_t i = 0, j = 0;
    while (i < scene.size() || j < env.size()) {
        if (j < env.size() && (i >= scene.size() || env[j] <= scene[i]))
            order.push_back({1, static_cast<int64_t>(j++)});
        else
            order.push_back({0, static_cast<int64_t>(i++)});
    }
    return order;
}

}  // namespace pt
