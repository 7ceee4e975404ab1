#include "lighting/lighting_json.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/atomic_file.hpp"

#include <cmath>
#include <fstream>

namespace pt {

Mat3 marker_to_y_up() { return Mat3(1, 0, 0, 0, 0, 1, 0, -1, 0); }

ArLightEstimate ar_light_estimate(const LightingFrame& frame) {
    ArLightEstimate ar;
    const ShCoeffs rotated = sh_rotate(from_sh9(frame.ambient_sh9), marker_to_y_up());
    for (int k = 0; k < 9; ++k)
        for (int c = 0; c < 3; ++c) ar.sh[3 * k + c] = static_cast<float>(rotated.c[k][c]);
    if (!frame.lights.empty()) {
        ar.main_light_direction = marker_to_y_up() * frame.lights[0].direction;
        ar.main_light_intensity = frame.lights[0].rgb;
    }
    return ar;
}

namespace {
nlohmann::json sh_json(const Sh9& sh) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& c : sh) a.push_back({c[0], c[1], c[2]});
    return a;
}
nlohmann::json vec(const cv::Vec3d& v) { return {v[0], v[1], v[2]}; }
}  // namespace

nlohmann::json lighting_to_json(const LightingFrame& frame) {
    for (const Light& l : frame.lights)
        for (double x : {l.direction[0], l.direction[1], l.direction[2], l.rgb[0], l.rgb[1], l.rgb[2], l.solid_angle_sr,
                         l.angular_radius_deg, l.confidence, l.motion_deg, l.parallax_deg, l.parallax_sigma_deg, l.position_m[0], l.position_m[1],
                         l.position_m[2], l.position_sigma_m[0], l.position_sigma_m[1], l.position_sigma_m[2]})
            require(std::isfinite(x), "lighting.json: a light holds a value that is not finite");
    std::vector<Light> lights = frame.lights;
    std::stable_sort(lights.begin(), lights.end(), [](const Light& a, const Light& b) { return luminance(a.rgb) > luminance(b.rgb); });
    nlohmann::json j;
    j["frame"] = "M";
    j["sh9"] = sh_json(frame.sh9);
    j["ambient_sh9"] = sh_json(frame.ambient_sh9);
    j["lights"] = nlohmann::json::array();
    for (const Light& l : lights) {
        nlohmann::json light = {{"id", l.id},
                                {"direction", vec(l.direction)},
                                {"rgb", vec(l.rgb)},
                                {"solid_angle_sr", l.solid_angle_sr},
                                {"angular_radius_deg", l.angular_radius_deg},
                                {"confidence", l.confidence},
                                {"clipped", l.clipped},
                                {"moving", l.moving},
                                {"motion_deg", l.motion_deg}};
        // Two spheres: the model chosen and its evidence (lighting/near_field.hpp).
        if (l.seen_by_both) {
            light["model"] = l.positioned ? "point" : "directional";
            light["parallax_deg"] = l.parallax_deg;
            light["parallax_sigma_deg"] = l.parallax_sigma_deg;
            if (l.positioned) {
                light["position_m"] = vec(l.position_m);
                light["position_sigma_m"] = vec(l.position_sigma_m);
            }
        }
        j["lights"].push_back(light);
    }
    LightingFrame sorted = frame;
    sorted.lights = lights;
    const ArLightEstimate ar = ar_light_estimate(sorted);
    j["ar"] = {{"frame", "y_up"},
               {"spherical_harmonics", std::vector<float>(ar.sh.begin(), ar.sh.end())},
               {"main_light_direction", vec(ar.main_light_direction)},
               {"main_light_intensity", vec(ar.main_light_intensity)}};
    return j;
}

LightingFrame lighting_from_json(const nlohmann::json& j, const std::string& file) {
    const JsonReader r(file, j);
    LightingFrame f;
    for (const char* field : {"sh9", "ambient_sh9"}) {
        const auto& a = r.at(field);
        if (!a.is_array() || a.size() != 9) fail(Status::Format, file + ": " + field + " must be an array of 9 [r, g, b] triples");
        Sh9& sh = std::string(field) == "sh9" ? f.sh9 : f.ambient_sh9;
        for (int k = 0; k < 9; ++k) {
            const auto& c = a[k];
            const bool ok = c.is_array() && c.size() == 3 && c[0].is_number() && c[1].is_number() && c[2].is_number();
            if (!ok) fail(Status::Format, file + ": " + field + "[" + std::to_string(k) + "] must be 3 numbers");
            sh[k] = cv::Vec3d(c[0].get<double>(), c[1].get<double>(), c[2].get<double>());
        }
    }
    const auto& lights = r.at("lights");
    if (!lights.is_array()) fail(Status::Format, file + ": lights must be an array");
    for (size_t i = 0; i < lights.size(); ++i) {
        const JsonReader l(file + ": lights[" + std::to_string(i) + "]", lights[i]);
        Light light;
        light.id = l.integer("id");
        light.direction = l.vec3("direction");
        const auto rgb = l.numbers("rgb", 3);
        light.rgb = cv::Vec3d(rgb[0], rgb[1], rgb[2]);
        light.solid_angle_sr = l.number("solid_angle_sr");
        light.angular_radius_deg = l.number("angular_radius_deg");
        light.confidence = l.number("confidence");
        if (!l.at("clipped").is_boolean()) fail(Status::Format, l.file() + ": clipped must be true or false");
        light.clipped = l.at("clipped").get<bool>();
        if (l.has("moving")) {  // written since the tracker flags moving lights; older files lack it
            if (!l.at("moving").is_boolean()) fail(Status::Format, l.file() + ": moving must be true or false");
            light.moving = l.at("moving").get<bool>();
            light.motion_deg = l.number("motion_deg");
            if (!(light.motion_deg >= 0)) fail(Status::Format, l.file() + ": motion_deg must be >= 0");
        }
        if (std::abs(cv::norm(light.direction) - 1) > 1e-3) fail(Status::Format, l.file() + ": direction must be a unit vector");
        if (l.has("model")) {
            const std::string model = l.string("model");
            if (model != "point" && model != "directional") fail(Status::Format, l.file() + ": model must be \"point\" or \"directional\"");
            light.seen_by_both = true;
            light.positioned = model == "point";
            light.parallax_deg = l.number("parallax_deg");
            light.parallax_sigma_deg = l.number("parallax_sigma_deg");
            if (light.positioned) {
                light.position_m = l.vec3("position_m");
                light.position_sigma_m = l.vec3("position_sigma_m");
                for (int k = 0; k < 3; ++k)
                    if (!(light.position_sigma_m[k] >= 0)) fail(Status::Format, l.file() + ": position_sigma_m must be >= 0");
            }
        }
        f.lights.push_back(light);
    }
    return f;
}

void write_lighting_json(const LightingFrame& frame, const std::string& path) { write_json_file(lighting_to_json(frame), path); }

void append_lighting_jsonl(const LightingFrame& frame, double timestamp_s, const std::string& path) {
    require(std::isfinite(timestamp_s), "frames.jsonl: timestamp_s must be finite");
    nlohmann::json j = lighting_to_json(frame);
    j["timestamp_s"] = timestamp_s;
    append_line(path, j.dump());
}

LightingFrame read_lighting_json(const std::string& path) { return lighting_from_json(read_json_file(path), path); }

}  // namespace pt
