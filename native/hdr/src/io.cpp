// response.json, frames.json folders and the EXR header of merged images.
#include "hdr/hdr.hpp"
#include "core/error.hpp"
#include "core/number.hpp"
#include "core/rgb8.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"

#include <cmath>
#include <filesystem>

namespace pt {

std::string response_kind_name(const Response& r) {
    switch (r.kind) {
    case Response::Kind::Linear: return "linear";
    case Response::Kind::Srgb: return "srgb";
    case Response::Kind::Gamma: return "gamma";
    case Response::Kind::Table: return "table";
    }
    return "table";
}

static nlohmann::json response_json(const Response& r, const nlohmann::json& made_by) {
    nlohmann::json j;
    j["format"] = "probetool.response";
    j["version"] = 1;
    j["kind"] = response_kind_name(r);
    if (r.kind == Response::Kind::Gamma) j["gamma"] = r.gamma;
    j["unit"] = "linear sensor value, full scale (code 255) = 1; radiance = linear / (exposure_s * gain)";
    j["channels"] = {"R", "G", "B"};
    nlohmann::json lin = nlohmann::json::array();
    for (int c = 0; c < 3; ++c) {
        const auto lut = r.inverse_lut(c);
        nlohmann::json row = nlohmann::json::array();
        for (float v : lut) row.push_back(v);
        lin.push_back(row);
    }
    j["linear"] = lin;
    if (!made_by.is_null()) j["made_by"] = made_by;
    return j;
}

void save_response(const Response& r, const std::string& path, const nlohmann::json& made_by) {
    write_json_file(response_json(r, made_by), path);
}

// Reads the "response" object of response.json or frames.json; `where` prefixes field names.
static Response parse_response(const std::string& file, const nlohmann::json& j, const std::string& where) {
    auto bad = [&](const std::string& field, const std::string& why) { fail(Status::Format, file + ": " + where + field + " " + why); };
    if (!j.is_object()) bad("", "must be an object");
    Response r;
    if (j.contains("linear")) {
        const auto& lin = j["linear"];
        if (!lin.is_array() || lin.size() != 3) bad("linear", "must be 3 arrays (R, G, B) of 256 numbers");
        r.kind = Response::Kind::Table;
        for (int c = 0; c < 3; ++c) {
            const std::string f = "linear[" + std::to_string(c) + "]";
            if (!lin[c].is_array() || lin[c].size() != 256) bad(f, "must hold 256 numbers (one per code)");
            for (int z = 0; z < 256; ++z) {
                const auto& v = lin[c][z];
                if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0)
                    bad(f + "[" + std::to_string(z) + "]", "must be a finite number >= 0");
                r.table[c][z] = v.get<float>();
                if (z > 0 && !(r.table[c][z] > r.table[c][z - 1]))
                    bad(f + "[" + std::to_string(z) + "]", "must be larger than the value of the code before (the curve must rise)");
            }
            if (std::fabs(r.table[c][255] - 1.0f) > 1e-3f) bad(f + "[255]", "must be 1 (full scale), is " + std::to_string(r.table[c][255]));
        }
        return r;
    }
    if (!j.contains("kind") || !j["kind"].is_string()) bad("kind", "is missing (or give \"linear\": 3 x 256 values)");
    const std::string kind = j["kind"].get<std::string>();
    if (kind == "linear") r.kind = Response::Kind::Linear;
    else if (kind == "srgb") r.kind = Response::Kind::Srgb;
    else if (kind == "gamma") {
        r.kind = Response::Kind::Gamma;
        if (!j.contains("gamma") || !j["gamma"].is_number()) bad("gamma", "is missing (kind gamma needs it)");
        r.gamma = j["gamma"].get<double>();
        if (!(r.gamma > 0.1 && r.gamma < 10)) bad("gamma", "must be in (0.1, 10)");
    } else bad("kind", "\"" + kind + "\" is not linear, srgb or gamma");
    return r;
}

Response load_response(const std::string& path) {
    const nlohmann::json j = read_json_file(path);
    if (j.is_object() && j.contains("format") && j["format"] != "probetool.response")
        fail(Status::Format, path + ": format must be \"probetool.response\"");
    return parse_response(path, j, "");
}

FrameFolder load_frame_folder(const std::string& dir) {
    namespace fs = std::filesystem;
    if (!fs::is_directory(dir)) fail(Status::IO, dir + ": not a folder");
    const std::string path = (fs::path(dir) / "frames.json").string();
    if (!fs::exists(path)) fail(Status::IO, path + ": not found (the folder needs a frames.json)");
    const nlohmann::json j = read_json_file(path);
    auto bad = [&](const std::string& field, const std::string& why) { fail(Status::Format, path + ": " + field + " " + why); };
    if (!j.is_object() || !j.contains("frames") || !j["frames"].is_array()) bad("frames", "must be an array");
    if (j["frames"].empty()) bad("frames", "is empty");
    FrameFolder out;
    out.dir = dir;
    for (size_t i = 0; i < j["frames"].size(); ++i) {
        const auto& f = j["frames"][i];
        const std::string at = "frames[" + std::to_string(i) + "].";
        if (!f.is_object()) bad(at.substr(0, at.size() - 1), "must be an object");
        if (!f.contains("file") || !f["file"].is_string()) bad(at + "file", "must be a string");
        std::optional<double> listed_exposure, listed_gain;
        if (f.contains("exposure_s")) {
            if (!f["exposure_s"].is_number()) bad(at + "exposure_s", "must be a number (seconds)");
            listed_exposure = f["exposure_s"].get<double>();
            if (!(*listed_exposure > 0) || !std::isfinite(*listed_exposure)) bad(at + "exposure_s", "must be > 0 seconds");
        }
        if (f.contains("gain")) {
            if (!f["gain"].is_number() || !(f["gain"].get<double>() > 0)) bad(at + "gain", "must be a number > 0");
            listed_gain = f["gain"].get<double>();
        }
        const std::string file = (fs::path(dir) / f["file"].get<std::string>()).string();
        // What frames.json leaves out comes from the photo's EXIF (docs/formats.md#framesjson).
        Photo photo = read_photo(file);
        const FrameExposure exposure = frame_exposure(file, path + ": " + at + "exposure_s", listed_exposure, listed_gain, photo.info.metadata);
        Exposure e;
        e.exposure_s = exposure.exposure_s;
        e.gain = exposure.gain;
        // A grey JPEG or a PNG with alpha is a frame too (core/rgb8.hpp); 16 bits are refused.
        e.frame = to_rgb8(photo.image, file + " (" + at + "file)");
        if (!out.frames.empty() && e.frame.size() != out.frames[0].frame.size())
            fail(Status::Format, file + ": size differs from the first frame's (" + at + "file)");
        out.files.push_back(file);
        out.frames.push_back(std::move(e));
    }
    if (j.contains("response")) {
        out.response = parse_response(path, j["response"], "response.");
        out.has_response = true;
    }
    return out;
}

std::map<std::string, std::string> hdr_attributes(const std::vector<Exposure>& bracket, const Response& response) {
    std::string t, g;
    for (size_t i = 0; i < bracket.size(); ++i) {
        t += (i ? "," : "") + format_number(bracket[i].exposure_s, 9);
        g += (i ? "," : "") + format_number(bracket[i].gain, 9);
    }
    return {{"probetool.exposures_s", t},
            {"probetool.gains", g},
            {"probetool.response", response_json(response, nullptr).dump()},
            {"probetool.radiance_unit", "linear sensor value per (second x gain); full scale = 1 (docs/conventions.md#radiance)"}};
}

}  // namespace pt
