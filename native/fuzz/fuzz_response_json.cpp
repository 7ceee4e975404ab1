// response.json (docs/formats.md#responsejson) through load_response.
#include "fuzz_input.hpp"
#include "hdr/hdr.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = pt::fuzz::write_input(data, size, "response.json");
    pt::fuzz::refusals_allowed([&] {
        const pt::Response response = pt::load_response(path);
        // What the probe does with a loaded curve: invert codes to linear values.
        for (int channel = 0; channel < 3; ++channel) (void)response.inverse_lut(channel);
    });
    return 0;
}
