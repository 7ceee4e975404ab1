#pragma once
// The studio as a live frame source: filmed along an orbit, each frame with its true pose.
// The studio registers itself with capture's scheme registry ("studio:<hdri>"), so the
// product's stages never link the studio; only the plugin and the tests that film do.
#include "camera/camera_model.hpp"
#include "capture/capture.hpp"
#include "core/rig.hpp"
#include "studio/studio.hpp"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pt {

struct StudioSourceOptions {
    SequenceOptions orbit;  // frame_count, fps, orbit, exposure cycle, seed
    bool loop = false;      // restart the orbit after the last frame (a live stream)
};
// The studio filmed along an orbit; each frame carries its true pose.
std::unique_ptr<FrameSource> open_studio(std::shared_ptr<const Studio> studio, const StudioSourceOptions& options);

// What "studio:<hdri>[?point-light=X,Y,Z,R,L&...]" films: SourceSpecOptions::scheme_options["studio"]
// holds one (absent: these defaults). <hdri> is a name in Blender's studiolights or an .exr path;
// each point-light option adds a near-field lamp to the scene (docs/formats.md, "The studio source").
struct StudioSourceSpec {
    std::optional<CameraModel> camera;  // default: 640x480 pinhole, 60 deg
    Rig rig;                            // with its second_sphere, if any, filmed on its own post
    std::vector<PointLight> point_lights;  // beside the URI's point-light options
    StudioSourceOptions studio;
    bool ideal = false;  // film StudioOptions::ideal() instead of the realistic world
};

// The URI's part after "studio:": the HDRI and the point lights its options add. Throws
// pt::Error naming `spec` and the option.
struct StudioUri {
    std::string hdri;
    std::vector<PointLight> point_lights;
};
StudioUri parse_studio_uri(const std::string& spec, const std::string& argument);

// One point light as text, "X,Y,Z,R,L" (a grey lamp) or "X,Y,Z,R,LR,LG,LB" (metres in M, linear
// radiance): the URI's point-light option and simulate's --point-light (through the ABI). Only
// the numbers; Studio checks where a light may be. Throws pt::Error (InvalidArgument) whose
// message starts with `where`.
PointLight parse_point_light(const std::string& where, const std::string& value);

// Registers "studio:" with open_source (capture/capture.hpp); idempotent, thread-safe.
void register_studio_source();

}  // namespace pt
