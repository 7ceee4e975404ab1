#include "marker/tag_pattern.hpp"

#include "core/error.hpp"
#include "marker/tag_family.hpp"

#include <cstdlib>

namespace pt {

TagPattern make_tag_pattern(const std::string& family, int id) {
    const std::shared_ptr<apriltag_family_t> fam = make_tag_family(family);
    TagPattern pattern;
    if (id < 0 || static_cast<uint32_t>(id) >= fam->ncodes)
        fail(Status::InvalidArgument, "marker.id: " + std::to_string(id) + " is not in " + family + " (0.." +
                                          std::to_string(fam->ncodes - 1) + ")");
    pattern.black_cells = fam->width_at_border;
    // libapriltag draws the printed tag; its first row is the tag's top edge (docs/conventions.md).
    image_u8_t* img = apriltag_to_image(fam.get(), id);
    pattern.cells.create(img->height, img->width, CV_8U);
    for (int32_t y = 0; y < img->height; ++y)
        for (int32_t x = 0; x < img->width; ++x) pattern.cells.at<uint8_t>(y, x) = img->buf[y * img->stride + x] > 127 ? 1 : 0;
    // image_u8_destroy is not exported by Debian's build: the image is two calloc'd blocks.
    std::free(img->buf);
    std::free(img);
    return pattern;
}

}  // namespace pt
