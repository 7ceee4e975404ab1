#pragma once
// `calibrate rig-camera`: the pose in M of an environment camera fixed near the ball, from its
// own frames of the tag. One Ceres problem over that single pose with every frame's tag
// corners as observations (the camera does not move, so every frame sees the same pose).
#include "camera/camera_model.hpp"
#include "core/rig.hpp"

#include <array>
#include <functional>
#include <string>
#include <vector>

namespace pt {

struct RigCameraOptions {
    double loss_px = 1.0;  // Huber loss scale, pixels
    int min_frames = 1;
    // A corner's location error shared by every frame of a fixed camera (the lens's blur,
    // vignetting and colour fringes at the tag's edges are the same in each): averaging frames
    // removes the sensor's noise, not this. The sigmas add it as one frame's corners with this
    // error. 0.15 px: on the realistic studio the pose's error is the same over noise seeds (a
    // bias: 0.78 mm, 0.07 deg for the default webcam), which 0.1 px covered at 3.05 sigma only
    // (RigCamera.PoseErrorWithinReportedSigma).
    double corner_bias_px = 0.15;
    // A frame whose corner RMS against the joint pose exceeds max(this, 4 x the median frame's)
    // is refused (the camera was knocked, or the tag misread).
    double max_frame_rms_px = 1.0;
};

struct RigCameraResult {
    Pose T_cm;                        // marker -> environment camera
    // Of (w, t_cm): w the rotation in the camera frame (R = exp([w]x) R_cm, rad), t_cm in m; 6x6 row-major.
    std::array<double, 36> covariance{};
    Vec3 rotation_sigma_deg = Vec3(0, 0, 0);  // about the camera's x, y, z
    Vec3 position_sigma_mm = Vec3(0, 0, 0);   // of the camera's centre along M's x, y, z
    double corner_rms_px = 0;         // per 2D corner, over the frames used
    double noise_sigma_px = 0;        // per coordinate, from the residuals
    std::vector<std::string> files;   // the frames used
    std::vector<std::string> rejected;  // "file: why"
    double time_s = 0;
    std::string summary;              // Ceres' brief report

    Rig::EnvironmentCamera environment_camera(const std::string& camera_model_path = "") const;
};

// From frames of the tag (image paths, 8-bit) filmed by the fixed camera. Throws NotFound
// naming the files when fewer than options.min_frames see the rig's tag.
RigCameraResult calibrate_rig_camera(const std::vector<std::string>& image_paths, const CameraModel& camera, const Rig& rig,
                                     const RigCameraOptions& options = {},
                                     const std::function<bool(double, const char*)>& progress = {});

// The same from frames already in memory (`names` label them in messages).
RigCameraResult calibrate_rig_camera(const std::vector<cv::Mat>& frames, const std::vector<std::string>& names,
                                     const CameraModel& camera, const Rig& rig, const RigCameraOptions& options = {},
                                     const std::function<bool(double, const char*)>& progress = {});

// report.json of the rig camera (docs/formats.md).
void write_rig_camera_report(const RigCameraResult& result, const std::string& path);

}  // namespace pt
