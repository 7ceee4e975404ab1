// Image files through load_image, the one entry every frame, HDRI and photo comes through
// (imageio.hpp: EXR by OpenEXR, the 8-bit formats through read_photo), and read_photo itself
// with its header-only twin. PROBETOOL_FUZZ_EXTENSION names the file as the format of the
// target's corpus (.exr, .png, .jpg, .tif, .dng, .hdr); the content still decides the decoder.
#include "core/opencv_io.hpp"
#include "fuzz_input.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"

#ifndef PROBETOOL_FUZZ_EXTENSION
#error "PROBETOOL_FUZZ_EXTENSION must name the file extension"
#endif

// libprobetool_cvio.so (OpenCV's codecs and ~200 libraries behind them) is loaded before the
// first input: its dlopen takes seconds of wall time under ASan on a cold or loaded machine, which
// libFuzzer's per-input timeout (wall time) would otherwise charge to whichever input first
// reaches an OpenCV decoder.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pt::cvio::api();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = pt::fuzz::write_input(data, size, std::string("input") + PROBETOOL_FUZZ_EXTENSION);
    // Small limits keep a forged header from spending the fuzzer's time on one huge decode;
    // the refusal path is the one under test.
    pt::PhotoReadOptions options;
    options.max_pixels = 4'000'000;
    pt::fuzz::refusals_allowed([&] { pt::read_photo_info(path, options); });
    pt::fuzz::refusals_allowed([&] { pt::read_photo(path, options); });
    pt::fuzz::refusals_allowed([&] {
        pt::LoadReport report;
        pt::load_image(path, &report);
    });
    return 0;
}
