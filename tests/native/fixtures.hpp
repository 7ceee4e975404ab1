#pragma once
// Shared by the native suites: where the real HDRIs and photos are, scratch folders.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace pt::fixtures {

// Debian's blender-data ships these CC0 HDRIs (1024x512, DWAB).
inline std::string hdri(const std::string& name) {
    return "/usr/share/blender/datafiles/studiolights/world/" + name + ".exr";
}

inline const char* kHdris[] = {"city", "courtyard", "forest", "interior", "night", "studio", "sunrise", "sunset"};

// Real chessboard photos: OpenCV's sample set left01..left14 (no 10; 640x480 grey, 9x6 inner
// corners), from Debian's opencv-doc, which scripts/install-deps.sh installs.
inline std::vector<std::string> opencv_chessboard_photos() {
    std::vector<std::string> paths;
    for (int i = 1; i <= 14; ++i) {
        if (i == 10) continue;
        char name[96];
        std::snprintf(name, sizeof name, "/usr/share/doc/opencv-doc/examples/data/left%02d.jpg", i);
        paths.push_back(name);
    }
    return paths;
}

// A fresh scratch folder per test name.
inline std::string scratch(const std::string& name) {
#ifdef PROBETOOL_TEST_SCRATCH
    const auto dir = std::filesystem::path(PROBETOOL_TEST_SCRATCH) / name;
#else
    const auto dir = std::filesystem::temp_directory_path() / "probetool-tests" / name;
#endif
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir.string();
}

}  // namespace pt::fixtures
