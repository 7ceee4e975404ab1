#include "core/rig.hpp"
#include "core/error.hpp"
#include "core/json.hpp"

#include <algorithm>
#include <fstream>

namespace pt {

void Rig::validate(const std::string& where) const {
    auto bad = [&](const std::string& field, const std::string& why) { fail(Status::Format, where + ": " + field + " " + why); };
    if (marker_family.empty()) bad("marker.family", "is empty");
    if (marker_id < 0) bad("marker.id", "must be >= 0");
    if (!(marker_size_m > 0 && marker_size_m < 10)) bad("marker.size_m", "must be in (0, 10) metres");
    if (!(sphere_radius_m > 0 && sphere_radius_m < 10)) bad("sphere.radius_m", "must be in (0, 10) metres");
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(sphere_center_m[i])) bad("sphere.center_m", "must be finite");
        if (!(sphere_reflectance[i] > 0 && sphere_reflectance[i] <= 1)) bad("sphere.reflectance", "must be in (0, 1]");
    }
    if (!(sphere_fresnel >= 0 && sphere_fresnel <= 1)) bad("sphere.fresnel", "must be in [0, 1]");
    if (second_sphere) {
        const Sphere& s = *second_sphere;
        if (!(s.radius_m > 0 && s.radius_m < 10)) bad("second_sphere.radius_m", "must be in (0, 10) metres");
        for (int i = 0; i < 3; ++i) {
            if (!std::isfinite(s.center_m[i])) bad("second_sphere.center_m", "must be finite");
            if (!(s.reflectance[i] > 0 && s.reflectance[i] <= 1)) bad("second_sphere.reflectance", "must be in (0, 1]");
        }
        if (!(s.fresnel >= 0 && s.fresnel <= 1)) bad("second_sphere.fresnel", "must be in [0, 1]");
        if (cv::norm(s.center_m - sphere_center_m) <= s.radius_m + sphere_radius_m)
            bad("second_sphere.center_m", "must be farther from sphere.center_m than the two radii (the balls overlap)");
    }
    if (environment_camera) {
        const EnvironmentCamera& e = *environment_camera;
        const Mat3 should_be_eye = e.T_cm.R * e.T_cm.R.t();
        if (cv::norm(should_be_eye - Mat3::eye()) > 1e-6 || cv::determinant(e.T_cm.R) < 0)
            bad("environment_camera.R_cm", "must be a rotation (orthonormal, determinant +1)");
        for (int i = 0; i < 3; ++i)
            if (!std::isfinite(e.T_cm.t[i])) bad("environment_camera.t_cm_m", "must be finite");
        for (int i = 0; i < 3; ++i)
            if (!(e.rotation_sigma_deg[i] >= 0) || !(e.position_sigma_mm[i] >= 0))
                bad("environment_camera.rotation_sigma_deg/position_sigma_mm", "must be >= 0");
        for (double c : e.covariance)
            if (!std::isfinite(c)) bad("environment_camera.covariance", "must be finite");
    }
}

Rig Rig::second_sphere_rig() const {
    require(second_sphere.has_value(), "rig: has no second_sphere");
    Rig out = *this;
    out.sphere_center_m = second_sphere->center_m;
    out.sphere_radius_m = second_sphere->radius_m;
    out.sphere_reflectance = second_sphere->reflectance;
    out.sphere_fresnel = second_sphere->fresnel;
    out.second_sphere.reset();
    return out;
}

Vec3 Rig::reflectance_at(double cos_i) const {
    const double c = std::clamp(cos_i, 0.0, 1.0), m = 1 - c;
    const double rim = sphere_fresnel * (m * m) * (m * m) * m;
    Vec3 out;
    for (int i = 0; i < 3; ++i) out[i] = sphere_reflectance[i] + (1 - sphere_reflectance[i]) * rim;
    return out;
}

Rig load_rig(const std::string& path) {
    const nlohmann::json j = read_json_file(path);
    Rig rig;
    JsonReader r(path, j);
    rig.marker_family = r.string("marker.family");
    rig.marker_id = r.integer("marker.id");
    rig.marker_size_m = r.number("marker.size_m");
    rig.sphere_center_m = r.vec3("sphere.center_m");
    rig.sphere_radius_m = r.number("sphere.radius_m");
    rig.sphere_reflectance = r.has("sphere.reflectance") ? r.vec3("sphere.reflectance") : Rig().sphere_reflectance;
    rig.sphere_fresnel = r.has("sphere.fresnel") ? r.number("sphere.fresnel") : Rig().sphere_fresnel;
    if (r.has("second_sphere")) {
        Rig::Sphere s;
        s.center_m = r.vec3("second_sphere.center_m");
        s.radius_m = r.number("second_sphere.radius_m");
        if (r.has("second_sphere.reflectance")) s.reflectance = r.vec3("second_sphere.reflectance");
        if (r.has("second_sphere.fresnel")) s.fresnel = r.number("second_sphere.fresnel");
        rig.second_sphere = s;
    }
    if (r.has("environment_camera")) {
        Rig::EnvironmentCamera e;
        const std::vector<double> R = r.numbers("environment_camera.R_cm", 9);
        for (int i = 0; i < 9; ++i) e.T_cm.R.val[i] = R[i];
        e.T_cm.t = r.vec3("environment_camera.t_cm_m");
        if (r.has("environment_camera.rotation_sigma_deg")) e.rotation_sigma_deg = r.vec3("environment_camera.rotation_sigma_deg");
        if (r.has("environment_camera.position_sigma_mm")) e.position_sigma_mm = r.vec3("environment_camera.position_sigma_mm");
        if (r.has("environment_camera.covariance")) {
            const std::vector<double> c = r.numbers("environment_camera.covariance", 36);
            std::copy(c.begin(), c.end(), e.covariance.begin());
        }
        if (r.has("environment_camera.camera_model")) e.camera_model = r.string("environment_camera.camera_model");
        rig.environment_camera = e;
    }
    rig.validate(path);
    return rig;
}

void save_rig(const Rig& rig, const std::string& path) {
    rig.validate(path);
    nlohmann::json j;
    j["marker"] = {{"family", rig.marker_family}, {"id", rig.marker_id}, {"size_m", rig.marker_size_m}};
    j["sphere"] = {{"center_m", {rig.sphere_center_m[0], rig.sphere_center_m[1], rig.sphere_center_m[2]}},
                   {"radius_m", rig.sphere_radius_m},
                   {"reflectance", {rig.sphere_reflectance[0], rig.sphere_reflectance[1], rig.sphere_reflectance[2]}},
                   {"fresnel", rig.sphere_fresnel}};
    if (const auto& s = rig.second_sphere)
        j["second_sphere"] = {{"center_m", {s->center_m[0], s->center_m[1], s->center_m[2]}},
                              {"radius_m", s->radius_m},
                              {"reflectance", {s->reflectance[0], s->reflectance[1], s->reflectance[2]}},
                              {"fresnel", s->fresnel}};
    if (const auto& e = rig.environment_camera) {
        nlohmann::json ej = {{"R_cm", std::vector<double>(e->T_cm.R.val, e->T_cm.R.val + 9)},
                             {"t_cm_m", {e->T_cm.t[0], e->T_cm.t[1], e->T_cm.t[2]}},
                             {"rotation_sigma_deg", {e->rotation_sigma_deg[0], e->rotation_sigma_deg[1], e->rotation_sigma_deg[2]}},
                             {"position_sigma_mm", {e->position_sigma_mm[0], e->position_sigma_mm[1], e->position_sigma_mm[2]}},
                             {"covariance", e->covariance}};
        if (!e->camera_model.empty()) ej["camera_model"] = e->camera_model;
        j["environment_camera"] = ej;
    }
    write_json_file(j, path);
}

}  // namespace pt
