// lighting.json (docs/formats.md#lightingjson) through read_lighting_json.
#include "fuzz_input.hpp"
#include "lighting/lighting_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = pt::fuzz::write_input(data, size, "lighting.json");
    pt::fuzz::refusals_allowed([&] { pt::read_lighting_json(path); });
    return 0;
}
