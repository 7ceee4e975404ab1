#include "core/json.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"

#include <cmath>
#include <fstream>

namespace pt {

nlohmann::json read_json_file(const std::string& path) {
    std::ifstream in(path);
    if (!in) fail(Status::IO, path + ": cannot open");
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
        // parse_error, and out_of_range for a number too large for a double (fuzz_response_json).
        fail(Status::Format, path + ": not valid JSON (" + e.what() + ")");
    }
}

void write_json_file(const nlohmann::json& j, const std::string& path) {
    const std::string text = j.dump(2) + "\n";
    write_file_atomically(path, text.data(), text.size());
}

void JsonReader::bad(const std::string& field, const std::string& what) const {
    fail(Status::Format, file_ + ": " + field + " " + what);
}

bool JsonReader::has(const std::string& field) const {
    const nlohmann::json* node = &root_;
    size_t start = 0;
    while (start <= field.size()) {
        const size_t dot = field.find('.', start);
        const std::string key = field.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
        if (!node->is_object() || !node->contains(key)) return false;
        node = &(*node)[key];
        if (dot == std::string::npos) break;
        start = dot + 1;
    }
    return true;
}

const nlohmann::json& JsonReader::at(const std::string& field) const {
    const nlohmann::json* node = &root_;
    size_t start = 0;
    for (;;) {
        const size_t dot = field.find('.', start);
        const std::string key = field.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
        if (!node->is_object() || !node->contains(key)) bad(field, "is missing");
        node = &(*node)[key];
        if (dot == std::string::npos) return *node;
        start = dot + 1;
    }
}

double JsonReader::number(const std::string& field) const {
    const auto& v = at(field);
    if (!v.is_number()) bad(field, "must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) bad(field, "must be finite");
    return d;
}

int JsonReader::integer(const std::string& field) const {
    const auto& v = at(field);
    if (!v.is_number_integer()) bad(field, "must be an integer");
    return v.get<int>();
}

std::string JsonReader::string(const std::string& field) const {
    const auto& v = at(field);
    if (!v.is_string()) bad(field, "must be a string");
    return v.get<std::string>();
}

std::vector<double> JsonReader::numbers(const std::string& field, size_t count) const {
    const auto& v = at(field);
    if (!v.is_array() || v.size() != count) bad(field, "must be an array of " + std::to_string(count) + " numbers");
    std::vector<double> out;
    for (const auto& e : v) {
        if (!e.is_number() || !std::isfinite(e.get<double>())) bad(field, "must hold finite numbers only");
        out.push_back(e.get<double>());
    }
    return out;
}

Vec3 JsonReader::vec3(const std::string& field) const {
    const auto v = numbers(field, 3);
    return {v[0], v[1], v[2]};
}

}  // namespace pt
