#pragma once
// The residuals of the sphere problem, exposed for the derivative check.
#include "camera/camera_model.hpp"
#include <ceres/ceres.h>

namespace pt::sphere_costs {

// Residual (2, px): the tag point's projection minus its pixel. Parameters: the marker pose
// (angle-axis 3, translation 3). Analytic Jacobian: mrcal's projection gradient chained with
// the pose's (the rotation differentiated by ceres::Jet).
ceres::CostFunction* tag(const CameraModel& camera, const Vec3& point_m, const cv::Point2d& pixel);

// Residual (1, px): focal * (angle(ray, S_c) - asin(r / |S_c|)), the angle between the edge
// pixel's unprojected ray and the tangent cone around the sphere's centre S_c (exact, smooth,
// the lens model included through the ray). Parameters: pose (6), centre in M (3), radius (1).
// Automatic differentiation.
ceres::CostFunction* edge(const CameraModel& camera, const cv::Point2d& pixel);

}  // namespace pt::sphere_costs
