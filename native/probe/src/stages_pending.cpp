// Until native/marker and native/sphere are merged: no built-in stages.
#include "core/error.hpp"
#include "probe/probe.hpp"

namespace pt {
MarkerFn default_marker_stage(const CameraModel&, const Rig&) {
    fail(Status::Internal, "probe: no built-in marker tracker in this build");
}
SphereFn default_sphere_stage(const CameraModel&, const Rig&, const ProbeOptions&) {
    fail(Status::Internal, "probe: no built-in sphere locator in this build");
}
}  // namespace pt
