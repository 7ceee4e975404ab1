#pragma once
// Two cameras (the paper's setup with a camera dedicated to the ball): an environment camera
// fixed near the ball feeds the map, its pose in M fixed (rig.json's environment_camera, from
// `calibrate rig-camera`); the scene camera moves freely and only its pose is tracked, for
// rendering. The map keeps updating when the ball is out of the scene camera's view or
// covered in it.
//
// Timestamps (the two cameras run unsynchronised on one clock): frames are taken in time
// order, an environment frame before a scene frame of the same time. A scene frame at time t
// renders with the map as it is after every environment frame at or before t (the latest
// rule: causal, what a live host has); its match says which environment frame last went
// into the map and how old it is, stale beyond max_environment_age_s.
#include "probe/live_probe.hpp"
#include "probe/scene_frame.hpp"
#include "probe/probe.hpp"

namespace pt {

class MarkerTracker;

// A marker stage for a camera that does not move: the tag is not searched; every frame reads
// `T_cm` with the tag's corners where that pose projects them (so the probe's corner checks
// hold while the tag is in the camera's view, even when it is covered in the frame).
MarkerFn fixed_pose_marker_stage(const CameraModel& camera, const Rig& rig, const Pose& T_cm);

// The probe of a fixed camera: the marker stage above, the blur check off (a fixed camera's
// frames do not blur with its motion, and the tag's edges may be covered without the pose
// changing). Throws InvalidArgument when the tag's corners fall outside the camera's image
// (the environment camera must see the tag's place: it is calibrated from that view).
Probe make_fixed_camera_probe(const CameraModel& camera, const Rig& rig, const Pose& T_cm, ProbeOptions options);

// The match of a scene frame at `scene_timestamp_s` against the environment probe's state
// (the newest frame that went into its map).
SceneMatch match_scene_frame(const Probe& environment_probe, double scene_timestamp_s, double max_age_s);
// The same against a live probe's newest snapshot (null: none yet). The live worker runs on its
// own: the newest map is taken (the latest rule), its age may be negative when the environment
// frame is newer than the scene frame.
SceneMatch match_scene_frame(const LiveSnapshot* environment, double scene_timestamp_s, double max_age_s);

// The scene camera: tracks the rig's tag (the marker stage's tracker, its smoothing on) and
// matches each frame to the environment probe. It never unwraps: the map is the environment
// camera's, so the ball may be out of its view or covered.
class SceneCamera {
public:
    SceneCamera(const CameraModel& camera, const Rig& rig, const ProbeOptions& options);
    ~SceneCamera();
    SceneCamera(SceneCamera&&) noexcept;
    SceneFrame process(const cv::Mat& rgb, double timestamp_s, const Probe& environment_probe, double max_age_s);
    SceneFrame process(const cv::Mat& rgb, double timestamp_s, const LiveSnapshot* environment, double max_age_s);
    const CameraModel& camera() const { return camera_; }

private:
    SceneFrame track(const cv::Mat& rgb);
    CameraModel camera_;
    std::unique_ptr<MarkerTracker> tracker_;
};

// The processing order of two recorded streams by the rule above: (0 scene | 1 environment,
// index) pairs; ties put the environment frame first.
std::vector<std::pair<int, int64_t>> two_camera_order(const std::vector<double>& scene_timestamps_s,
                                                       const std::vector<double>& environment_timestamps_s);

}  // namespace pt
