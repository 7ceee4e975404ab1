#pragma once
// JSON files with errors that name the file and the field (a dotted path).
#include "core/math.hpp"
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace pt {

nlohmann::json read_json_file(const std::string& path);
void write_json_file(const nlohmann::json& j, const std::string& path);

// Typed field access: each getter throws pt::Error(Format) "FILE: FIELD must be ...".
class JsonReader {
public:
    JsonReader(std::string file, const nlohmann::json& root) : file_(std::move(file)), root_(root) {}
    bool has(const std::string& field) const;
    const nlohmann::json& at(const std::string& field) const;
    double number(const std::string& field) const;
    int integer(const std::string& field) const;
    std::string string(const std::string& field) const;
    Vec3 vec3(const std::string& field) const;
    std::vector<double> numbers(const std::string& field, size_t count) const;
    const std::string& file() const { return file_; }

private:
    [[noreturn]] void bad(const std::string& field, const std::string& what) const;
    std::string file_;
    const nlohmann::json& root_;
};

}  // namespace pt
