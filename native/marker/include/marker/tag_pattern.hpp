#pragma once
// The tag's printed image, as libapriltag draws it: what the marker looks like on paper. The
// calibrations match it against what they see (targets, reflectance); the studio films it.
#include <opencv2/core.hpp>

#include <string>

namespace pt {

// The tag's printed pattern: cells of the family's image (white border included), row 0 the
// tag's top edge (+y), 1 = white.
struct TagPattern {
    cv::Mat cells;        // CV_8U, 0 or 1
    int black_cells = 0;  // cells across the black square (the marker size)
};
TagPattern make_tag_pattern(const std::string& family, int id);

}  // namespace pt
