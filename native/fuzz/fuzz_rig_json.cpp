// rig.json (docs/formats.md#rigjson) through load_rig.
#include "core/rig.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = pt::fuzz::write_input(data, size, "rig.json");
    pt::fuzz::refusals_allowed([&] { pt::load_rig(path); });
    return 0;
}
