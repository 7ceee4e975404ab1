// *.cameramodel (docs/formats.md#cameramodel) through CameraModel::load (mrcal's parser), then
// a projection as the pipeline makes one, so a model that loads must also be usable.
#include "camera/camera_model.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = pt::fuzz::write_input(data, size, "camera.cameramodel");
    pt::fuzz::refusals_allowed([&] {
        const pt::CameraModel model = pt::CameraModel::load(path);
        (void)model.project(pt::Vec3{0.01, -0.02, 1.0});
    });
    return 0;
}
