// Loads libprobetool_cvio.so (core/opencv_io.hpp) from the folder of the binary this code is
// linked into: libprobetool.so's, or a test program's.
#include "core/opencv_io.hpp"

#include "core/error.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

namespace pt::cvio {
namespace {

// PROBETOOL_CVIO_PATH, else beside the binary holding this code (libprobetool.so installed or
// packed), else where the build tree built it, else the loader's search path.
std::string module_path() {
    if (const char* p = std::getenv("PROBETOOL_CVIO_PATH"); p && *p) return p;
    Dl_info info{};
    if (dladdr(reinterpret_cast<void*>(&module_path), &info) && info.dli_fname) {
        const std::filesystem::path beside = std::filesystem::path(info.dli_fname).parent_path() / kModuleFile;
        if (std::filesystem::exists(beside)) return beside.string();
    }
#ifdef PROBETOOL_CVIO_BUILD_PATH
    if (std::filesystem::exists(PROBETOOL_CVIO_BUILD_PATH)) return PROBETOOL_CVIO_BUILD_PATH;
#endif
    return kModuleFile;
}

const Api* load(std::string& why) {
    const std::string path = module_path();
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        const char* e = dlerror();
        why = path + ": cannot load OpenCV's image codecs and video I/O (" + (e ? e : "unknown error") +
              "; set PROBETOOL_CVIO_PATH to the module's file)";
        return nullptr;
    }
    using Entry = const Api* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(handle, "pt_cvio_api"));
    const Api* table = entry ? entry() : nullptr;
    if (!table || table->version != kApiVersion) {
        why = path + ": not a libprobetool_cvio of API version " + std::to_string(kApiVersion);
        return nullptr;
    }
    return table;  // never unloaded: the process keeps it, as it kept the linked libraries before
}

}  // namespace

const Api& api() {
    static std::once_flag once;
    static const Api* table = nullptr;
    static std::string why;
    std::call_once(once, [] { table = load(why); });
    if (!table) fail(Status::IO, why);
    return *table;
}

}  // namespace pt::cvio
