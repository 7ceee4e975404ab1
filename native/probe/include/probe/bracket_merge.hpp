#pragma once
// A recorded bracket merged into the world map, with what a report needs: whether the camera
// stood still and, if it did, the clipped lights recovered from the table's shadows (one owner
// for the decision; the ABI only copies it out).
#include "hdr/hdr.hpp"

#include <vector>

namespace pt {

// Poses from the tag closer than this in the image (pixels) are one camera position.
constexpr double kStaticShiftPx = 1.0;

struct BracketDirectionMerge {
    DirectionMergeResult merged;
    // Still: exact poses all equal, or poses from the tag that move the tag's corners in the
    // image by at most kStaticShiftPx (tag_image_shift_px).
    bool static_camera = false;
    std::vector<ClippedLight> clipped_lights;
    std::vector<ShadowRecovery> shadows;  // one per clipped light when static_camera, else empty
};

// `T_cm` per frame; `poses_exact`: the caller gave them (compared exactly), else they came from
// the tag (bracket_poses_from_tag). The shadow recovery needs the image-space merge of a
// still camera; a moving one has no single image of the table to compare. `find_lights` false:
// the merge and static_camera only (no report wanted).
BracketDirectionMerge merge_bracket_directions(const std::vector<Exposure>& frames, const std::vector<Pose>& T_cm,
                                               bool poses_exact, const CameraModel& camera, const Rig& rig,
                                               const Response& response, const DirectionMergeOptions& options,
                                               bool find_lights = true);

}  // namespace pt
