#include "studio/studio_source.hpp"
#include "core/error.hpp"
#include "core/number.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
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

}  // namespace

// "X,Y,Z,R,L" (a grey lamp) or "X,Y,Z,R,LR,LG,LB": simulate --point-light's numbers (studio_source.hpp).
PointLight parse_point_light(const std::string& where, const std::string& value) {
    const std::string form = where + ": \"" + value + "\" is not X,Y,Z,R,L or X,Y,Z,R,LR,LG,LB (metres, linear radiance)";
    std::vector<double> v;
    size_t at = 0;
    while (at <= value.size()) {
        const size_t comma = std::min(value.find(',', at), value.size());
        const std::string item = value.substr(at, comma - at);
        const auto x = parse_number(item);
        require(x.has_value(), form + " ('" + item + "' is not a number)");
        v.push_back(*x);
        at = comma + 1;
    }
    require(v.size() == 5 || v.size() == 7, form + " (" + std::to_string(v.size()) + " numbers)");
    PointLight l;
    l.position_m = Vec3(v[0], v[1], v[2]);
    l.radius_m = v[3];
    l.radiance = v.size() == 5 ? Vec3(v[4], v[4], v[4]) : Vec3(v[4], v[5], v[6]);
    return l;
}

namespace {

std::unique_ptr<FrameSource> open_studio_spec(const std::string& spec, const std::string& argument, const SourceSpecOptions& o) {
    const StudioUri uri = parse_studio_uri(spec, argument);
    StudioSourceSpec studio_spec;
    if (const auto it = o.scheme_options.find("studio"); it != o.scheme_options.end()) {
        const auto* given = std::any_cast<StudioSourceSpec>(&it->second);
        if (!given) fail(Status::InvalidArgument, "source \"" + spec + "\": scheme_options[\"studio\"] is not a StudioSourceSpec");
        studio_spec = *given;
    }
    StudioOptions so;
    if (studio_spec.ideal) so.ideal();
    so.hdri_path = uri.hdri;
    so.rig = studio_spec.rig;
    so.point_lights = studio_spec.point_lights;
    so.point_lights.insert(so.point_lights.end(), uri.point_lights.begin(), uri.point_lights.end());
    const CameraModel camera = studio_spec.camera ? *studio_spec.camera : CameraModel::pinhole_from_fov(640, 480, 60);
    std::shared_ptr<const Studio> studio;
    try {
        studio = std::make_shared<Studio>(so, camera);
    } catch (const Error& e) {
        // A lamp inside a ball, a second ball in the table: say which source asked for it.
        fail(e.status(), "source \"" + spec + "\": " + e.what());
    }
    return open_studio(std::move(studio), studio_spec.studio);
}

}  // namespace

std::unique_ptr<FrameSource> open_studio(std::shared_ptr<const Studio> studio, const StudioSourceOptions& o) {
    require(studio != nullptr, "studio source: no studio");
    return std::make_unique<StudioSource>(std::move(studio), o);
}

StudioUri parse_studio_uri(const std::string& spec, const std::string& argument) {
    const size_t query = argument.find('?');
    StudioUri uri;
    uri.hdri = argument.substr(0, query);
    if (uri.hdri.empty()) fail(Status::InvalidArgument, "source \"" + spec + "\": studio: needs an HDRI name or an .exr path");
    if (uri.hdri.find('/') == std::string::npos && uri.hdri.find('.') == std::string::npos)
        uri.hdri = "/usr/share/blender/datafiles/studiolights/world/" + uri.hdri + ".exr";
    if (query != std::string::npos) {
        const std::string options = argument.substr(query + 1);
        size_t at = 0;
        while (at <= options.size()) {
            const size_t amp = std::min(options.find('&', at), options.size());
            const std::string option = options.substr(at, amp - at);
            const size_t eq = option.find('=');
            const std::string key = option.substr(0, eq);
            const std::string where = "source \"" + spec + "\": " + key;
            if (key == "point-light" && eq != std::string::npos)
                uri.point_lights.push_back(parse_point_light(where, option.substr(eq + 1)));
            else
                fail(Status::InvalidArgument, "source \"" + spec + "\": option \"" + option +
                                                  "\" is not point-light=X,Y,Z,R,L (the only option of studio:)");
            at = amp + 1;
        }
    }
    if (!fs::exists(uri.hdri)) fail(Status::NotFound, "source \"" + spec + "\": " + uri.hdri + ": no such HDRI");
    return uri;
}

void register_studio_source() {
    static std::once_flag once;
    std::call_once(once, [] { register_source_scheme("studio", open_studio_spec); });
}

}  // namespace pt
