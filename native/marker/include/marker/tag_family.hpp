#pragma once
// libapriltag's tag families by name (the names rig.json uses). Internal to the native
// stages: this header exposes libapriltag's types.
extern "C" {
#include <apriltag/apriltag.h>
}
#include <memory>
#include <string>

namespace pt {

// The family called `name` ("tag36h11", "tagStandard41h12", ...), destroyed with the last
// shared_ptr. Throws pt::Error(InvalidArgument) "marker.family: ..." listing the known names.
std::shared_ptr<apriltag_family_t> make_tag_family(const std::string& name);

}  // namespace pt
