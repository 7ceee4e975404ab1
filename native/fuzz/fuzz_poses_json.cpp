// truth/poses.json (docs/formats.md#truth) through load_poses_json.
#include "capture/capture.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = pt::fuzz::write_input(data, size, "poses.json");
    pt::fuzz::refusals_allowed([&] { pt::load_poses_json(path); });
    return 0;
}
