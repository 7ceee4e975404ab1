#pragma once
// The physical rig: an AprilTag and a sphere at a fixed place beside it (rig.json, see
// docs/formats.md). Lengths in metres, in the marker frame.
#include "core/math.hpp"
#include <array>
#include <optional>
#include <string>

namespace pt {

struct Rig {
    std::string marker_family = "tag36h11";
    int marker_id = 0;
    double marker_size_m = 0.10;  // edge of the black square
    Vec3 sphere_center_m = Vec3(0.12, 0.0, 0.05);
    double sphere_radius_m = 0.03;
    Vec3 sphere_reflectance = Vec3(0.8, 0.8, 0.8);  // linear RGB at normal incidence
    // How the reflectance grows toward grazing incidence (reflectance_at): 1 Schlick's Fresnel,
    // as a real ball's does (a chrome ball's metal rises from R0 toward 1 at the rim, a black
    // glossy dielectric's from R0 ~ 0.04), 0 a constant (an idealised mirror). The default (also
    // the second ball's, and rig.json's when "fresnel" is left out) is a real ball's.
    static constexpr double kDefaultFresnel = 1;
    double sphere_fresnel = kDefaultFresnel;

    // Two spheres (rig.json "second_sphere"): a second ball at a known place, chrome or black
    // glossy, so that a light both balls see is triangulated (lighting/near_field.hpp).
    struct Sphere {
        Vec3 center_m;
        double radius_m = 0.03;
        Vec3 reflectance = Vec3(0.8, 0.8, 0.8);
        double fresnel = kDefaultFresnel;
    };
    std::optional<Sphere> second_sphere;
    // The rig with the second ball in the first one's place (and no second ball): what films,
    // unwraps and locates the second ball with the one-ball code.
    Rig second_sphere_rig() const;

    // Two cameras (rig.json "environment_camera"): a camera fixed near the ball whose frames
    // feed the map while the scene camera moves freely. Its pose in M comes from
    // `calibrate rig-camera` (calibration/rig_camera.hpp), with the solve's uncertainty.
    struct EnvironmentCamera {
        Pose T_cm;                        // marker -> environment camera
        // Covariance of (rotation vector of R_cm in rad, t_cm in m), row-major 6x6, from the solve.
        std::array<double, 36> covariance{};
        Vec3 rotation_sigma_deg = Vec3(0, 0, 0);  // 1-sigma about the camera's x, y, z axes
        Vec3 position_sigma_mm = Vec3(0, 0, 0);   // 1-sigma of the camera's centre along M's x, y, z
        std::string camera_model;         // optional: its .cameramodel, relative to rig.json's folder
    };
    std::optional<EnvironmentCamera> environment_camera;

    // The sphere's reflectance at an incidence of cos_i (clamped to [0, 1]), per channel:
    // R0 + (1 - R0) w (1 - cos_i)^5 with w = sphere_fresnel. The studio films with it and
    // the unwrap divides by it.
    Vec3 reflectance_at(double cos_i) const;

    void validate(const std::string& where) const;  // throws naming the field
};

Rig load_rig(const std::string& path);
void save_rig(const Rig& rig, const std::string& path);

}  // namespace pt
