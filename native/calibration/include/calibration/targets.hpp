#pragma once
// Printable targets at exact physical size: the chessboard or the AprilTag grid, and the marker with the sphere's
// footprint (where it touches the table), as SVG (millimetre units) and PNG (at `dpi`).
#include "core/board.hpp"
#include "core/rig.hpp"

#include <string>
#include <vector>

namespace pt {

// Writes chessboard.svg and chessboard_<dpi>dpi.png (apriltag_grid.svg and
// apriltag_grid_<dpi>dpi.png for an AprilTag grid), marker.svg, marker_<dpi>dpi.png into
// `out_dir` (created if missing) and returns their paths.
std::vector<std::string> write_targets(const std::string& out_dir, const Chessboard& board, const Rig& rig, double dpi = 300);

}  // namespace pt
