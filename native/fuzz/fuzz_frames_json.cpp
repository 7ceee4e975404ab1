// frames.json (docs/formats.md#framesjson) through both of its readers: the probe's folder
// source (open_folder, every frame read) and the bracket loader (load_frame_folder). The
// folder holds two small valid frames, a.png and b.png, that a fuzzed list can name.
#include "capture/capture.hpp"
#include "fuzz_input.hpp"
#include "hdr/hdr.hpp"
#include "imageio/imageio.hpp"

#include <opencv2/core.hpp>

namespace {
const std::string& folder() {
    static const std::string dir = [] {
        const std::string d = (pt::fuzz::scratch_dir() / "frames").string();
        std::filesystem::create_directories(d);
        pt::save_image(cv::Mat(6, 8, CV_8UC3, cv::Scalar(40, 90, 200)), d + "/a.png");
        pt::save_image(cv::Mat(6, 8, CV_8UC3, cv::Scalar(10, 20, 30)), d + "/b.png");
        return d;
    }();
    return dir;
}
}  // namespace

// The folder and its two frames (whose PNG writer loads libprobetool_cvio.so, seconds of wall
// time under ASan) are made before the first input, so libFuzzer's per-input timeout (wall time)
// measures the inputs only.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
    folder();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string& dir = folder();
    pt::fuzz::write_input(data, size, "frames/frames.json");
    pt::fuzz::refusals_allowed([&] {
        std::unique_ptr<pt::FrameSource> source = pt::open_folder(dir);
        pt::Frame frame;
        for (int i = 0; i < 16 && source->read(frame); ++i) {
        }
    });
    pt::fuzz::refusals_allowed([&] { pt::load_frame_folder(dir); });
    return 0;
}
