#pragma once
// DIR/lighting.json (docs/formats.md#lightingjson): the whole map's SH9, the ambient's SH9
// and the lights, plus the ARCore / WebXR layout for apps that expect it.
#include "lighting/lights.hpp"

#include <array>
#include <nlohmann/json.hpp>
#include <string>

namespace pt {

struct LightingFrame {
    Sh9 sh9{};          // radiance of the whole map, marker frame M
    Sh9 ambient_sh9{};  // radiance of the ambient (lights removed)
    std::vector<Light> lights;
};

// ARCore's environmental HDR / WebXR light estimate layout: 27 floats (9 RGB radiance
// coefficients, coefficient-major) of the ambient in a y-up frame (x_xr = x_M, y_xr = z_M,
// z_xr = -y_M), the main light's direction toward it in that frame, and its rgb.
struct ArLightEstimate {
    std::array<float, 27> sh{};
    Vec3 main_light_direction{0, 1, 0};
    cv::Vec3d main_light_intensity{0, 0, 0};
};
Mat3 marker_to_y_up();
ArLightEstimate ar_light_estimate(const LightingFrame& frame);

nlohmann::json lighting_to_json(const LightingFrame& frame);
// Reads what lighting_to_json wrote; errors name the file and the field.
LightingFrame lighting_from_json(const nlohmann::json& j, const std::string& file);
void write_lighting_json(const LightingFrame& frame, const std::string& path);
// Appends the frame as one line (the lighting.json object plus "timestamp_s") to a JSON
// Lines history such as DIR/frames.jsonl.
void append_lighting_jsonl(const LightingFrame& frame, double timestamp_s, const std::string& path);
LightingFrame read_lighting_json(const std::string& path);

}  // namespace pt
