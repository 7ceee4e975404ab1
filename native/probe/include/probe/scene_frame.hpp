#pragma once
// Two cameras: what a scene camera frame gives (its pose for rendering, the environment frame
// it renders with). Apart from two_camera.hpp so that the live probe's snapshots carry it.
#include "core/math.hpp"

#include <cstdint>

namespace pt {

struct SceneMatch {
    bool has_map = false;            // an environment frame went into the map at or before t
    int64_t environment_index = -1;  // the newest such frame's index in the environment stream
    double environment_timestamp_s = 0;
    double age_s = 0;                // t - its timestamp
    bool stale = false;              // age_s > max_age_s, or no map yet
};
// A scene camera frame: the tag's pose for rendering and the environment frame it renders with.
struct SceneFrame {
    bool pose_valid = false;  // the tag was found (hamming may be > 0: partly hidden)
    Pose pose;                // smoothed, for rendering
    Pose pose_raw;            // unsmoothed, for measuring
    int hamming = 0;
    double track_ms = 0;
    SceneMatch match;
};

}  // namespace pt
