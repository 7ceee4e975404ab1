#include "studio/studio_source.hpp"
#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>

namespace pt {
namespace fs = std::filesystem;
namespace {

class StudioSource : public FrameSource {
public:
    StudioSource(std::shared_ptr<const Studio> studio, const StudioSourceOptions& o)
        : studio_(std::move(studio)), options_(o), poses_(orbit_poses(studio_->options().rig, o.orbit)) {
        require(o.orbit.fps > 0, "studio source: fps must be > 0");
        exposures_ = o.orbit.exposures_s;
        for (double& e : exposures_)
            if (!(e > 0)) e = studio_->suggested_exposure();
        if (exposures_.empty()) exposures_.push_back(studio_->suggested_exposure());
    }
    bool read(Frame& out) override {
        const int64_t n = static_cast<int64_t>(poses_.size());
        if (index_ >= n && !options_.loop) return false;
        // A loop runs the orbit back and forth so that the camera never jumps.
        const int64_t period = std::max<int64_t>(1, 2 * n - 2);
        int64_t k = index_ % (options_.loop ? period : n);
        const bool backward = k >= n;
        if (backward) k = period - k;
        out.truth_T_cm = poses_[static_cast<size_t>(k)];
        {
            std::lock_guard<std::mutex> lock(exposure_mutex_);
            out.exposure_s = exposures_[static_cast<size_t>(index_) % exposures_.size()];
        }
        out.gain = studio_->options().gain;
        // The studio's sequence frame: white balance drift and motion blur along the way it moves.
        out.image = studio_->render_frame(sequence_frame(*studio_, options_.orbit, index_, static_cast<double>(k), backward ? -1.0 : 1.0, out.exposure_s));
        out.timestamp_s = index_ / options_.orbit.fps;
        out.index = index_++;
        return true;
    }
    std::optional<Response> response() const override { return studio_->options().response; }
    bool live() const override { return true; }
    std::string describe() const override { return "studio:" + studio_->options().hdri_path; }
    // As a camera: the frames after this one are filmed at this exposure.
    bool set_exposure(double exposure_s) override {
        if (!(exposure_s > 0) || !std::isfinite(exposure_s)) fail(Status::InvalidArgument, "studio source: exposure must be > 0 s");
        std::lock_guard<std::mutex> lock(exposure_mutex_);
        exposures_.assign(1, exposure_s);
        return true;
    }

private:
    std::mutex exposure_mutex_;
    std::shared_ptr<const Studio> studio_;
    StudioSourceOptions options_;
    std::vector<Pose> poses_;
    std::vector<double> exposures_;
    int64_t index_ = 0;
};

std::unique_ptr<FrameSource> open_studio_spec(const std::string& spec, const std::string& argument, const SourceSpecOptions& o) {
    std::string hdri = argument;
    if (hdri.empty()) fail(Status::InvalidArgument, "source \"" + spec + "\": studio: needs an HDRI name or an .exr path");
    if (hdri.find('/') == std::string::npos && hdri.find('.') == std::string::npos)
        hdri = "/usr/share/blender/datafiles/studiolights/world/" + hdri + ".exr";
    if (!fs::exists(hdri)) fail(Status::NotFound, "source \"" + spec + "\": " + hdri + ": no such HDRI");
    StudioSourceSpec studio_spec;
    if (const auto it = o.scheme_options.find("studio"); it != o.scheme_options.end()) {
        const auto* given = std::any_cast<StudioSourceSpec>(&it->second);
        if (!given) fail(Status::InvalidArgument, "source \"" + spec + "\": scheme_options[\"studio\"] is not a StudioSourceSpec");
        studio_spec = *given;
    }
    StudioOptions so;
    if (studio_spec.ideal) so.ideal();
    so.hdri_path = hdri;
    so.rig = studio_spec.rig;
    const CameraModel camera = studio_spec.camera ? *studio_spec.camera : CameraModel::pinhole_from_fov(640, 480, 60);
    return open_studio(std::make_shared<Studio>(so, camera), studio_spec.studio);
}

}  // namespace

std::unique_ptr<FrameSource> open_studio(std::shared_ptr<const Studio> studio, const StudioSourceOptions& o) {
    require(studio != nullptr, "studio source: no studio");
    return std::make_unique<StudioSource>(std::move(studio), o);
}

void register_studio_source() {
    static std::once_flag once;
    std::call_once(once, [] { register_source_scheme("studio", open_studio_spec); });
}

}  // namespace pt
