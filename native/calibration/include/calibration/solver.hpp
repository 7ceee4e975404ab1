#pragma once
// The calibration stage's Ceres settings: one owner for its solves (rig_camera.cpp, sphere.cpp).
#include <ceres/ceres.h>

namespace pt {

// Dense `linear_solver` (the problems hold tens of parameters), one thread (the caller owns
// the plugin's threads), at most 100 iterations, function and parameter tolerances `tolerance`.
inline ceres::Solver::Options calibration_solver_options(ceres::LinearSolverType linear_solver, double tolerance) {
    ceres::Solver::Options o;
    o.linear_solver_type = linear_solver;
    o.max_num_iterations = 100;
    o.function_tolerance = tolerance;
    o.parameter_tolerance = tolerance;
    o.num_threads = 1;
    return o;
}

}  // namespace pt
