#pragma once
// Shared by the native suites: where the real HDRIs are, scratch folders.
#include <cstdlib>
#include <filesystem>
#include <string>

namespace pt::fixtures {

// Debian's blender-data ships these CC0 HDRIs (1024x512, DWAB).
inline std::string hdri(const std::string& name) {
    return "/usr/share/blender/datafiles/studiolights/world/" + name + ".exr";
}

inline const char* kHdris[] = {"city", "courtyard", "forest", "interior", "night", "studio", "sunrise", "sunset"};

// A fresh scratch folder per test name.
inline std::string scratch(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() / ("probetool-tests") / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir.string();
}

}  // namespace pt::fixtures
