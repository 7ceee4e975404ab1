#include "probe/bracket_merge.hpp"
#include "core/error.hpp"
#include "probe/probe.hpp"  // camera_moved

namespace pt {

BracketDirectionMerge merge_bracket_directions(const std::vector<Exposure>& frames, const std::vector<Pose>& T,
                                               bool poses_exact, const CameraModel& camera, const Rig& rig,
                                               const Response& response, const DirectionMergeOptions& options,
                                               bool find_lights) {
    require(!frames.empty() && T.size() == frames.size(), "merge_bracket_directions: one pose per frame");
    BracketDirectionMerge out;
    out.merged = merge_directions(frames, T, camera, rig, response, options);
    out.static_camera = true;
    for (const Pose& p : T) {
        // From the tag: still when no pose moves the tag's corners in the image by more than
        // kStaticShiftPx (the image-space merge of the shadow recovery needs the frames aligned
        // to that). Not camera_moved's 0.5 deg / 2 mm: the tracker's pose noise on realistic
        // JPEG frames reaches it at some views (a tripod bracket was called moving).
        const bool same = poses_exact ? cv::norm(p.R - T[0].R) < 1e-9 && cv::norm(p.t - T[0].t) < 1e-9
                                      : tag_image_shift_px(camera, rig, T[0], p) <= kStaticShiftPx;
        out.static_camera = out.static_camera && same;
    }
    if (!find_lights) return out;
    out.clipped_lights = find_clipped_lights(out.merged.env, out.merged.clipped, out.merged.confidence);
    if (out.static_camera && !out.clipped_lights.empty())
        out.shadows = recover_from_shadows(out.clipped_lights, out.merged, merge_image(frames, response, options.merge), camera, rig, T[0]);
    return out;
}

}  // namespace pt
