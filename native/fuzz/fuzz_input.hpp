#pragma once
// What every fuzz target shares: the loaders take paths, so each input is written to a file of
// this process's own scratch folder (under TMPDIR), then read through the real code path.
// A pt::Error is the expected refusal of a bad file; anything else that escapes (another
// exception type, a crash, a sanitizer report) is a finding.
#include "core/error.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace pt::fuzz {

inline const std::filesystem::path& scratch_dir() {
    static const std::filesystem::path dir = [] {
        const char* tmp = std::getenv("TMPDIR");
        std::filesystem::path d = std::filesystem::path(tmp && *tmp ? tmp : "/tmp") /
                                  ("probetool-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        return d;
    }();
    return dir;
}

// Writes the input as scratch_dir()/name and returns its path.
inline std::string write_input(const uint8_t* data, size_t size, const std::string& name) {
    const std::filesystem::path path = scratch_dir() / name;
    std::filesystem::create_directories(path.parent_path());
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return path.string();
}

// Runs one load; a pt::Error (the loader's refusal, naming the file) is fine.
template <class Load>
void refusals_allowed(Load&& load) {
    try {
        load();
    } catch (const pt::Error&) {
    }
}

}  // namespace pt::fuzz
