#include "core/error.hpp"
#include "studio/studio.hpp"

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>
}

#include <cstdlib>

namespace pt {
namespace {

struct FamilyEntry {
    const char* name;
    apriltag_family_t* (*create)();
    void (*destroy)(apriltag_family_t*);
};

const FamilyEntry kFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag36h10", tag36h10_create, tag36h10_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
};

}  // namespace

TagPattern make_tag_pattern(const std::string& family, int id) {
    const FamilyEntry* entry = nullptr;
    std::string known;
    for (const auto& f : kFamilies) {
        if (family == f.name) entry = &f;
        known += std::string(known.empty() ? "" : ", ") + f.name;
    }
    if (!entry) fail(Status::InvalidArgument, "marker.family: '" + family + "' is not a libapriltag family (" + known + ")");
    apriltag_family_t* fam = entry->create();
    TagPattern pattern;
    if (id < 0 || static_cast<uint32_t>(id) >= fam->ncodes) {
        const uint32_t n = fam->ncodes;
        entry->destroy(fam);
        fail(Status::InvalidArgument, "marker.id: " + std::to_string(id) + " is not in " + family + " (0.." + std::to_string(n - 1) + ")");
    }
    pattern.black_cells = fam->width_at_border;
    // libapriltag draws the printed tag; its first row is the tag's top edge (DESIGN.md).
    image_u8_t* img = apriltag_to_image(fam, id);
    pattern.cells.create(img->height, img->width, CV_8U);
    for (int32_t y = 0; y < img->height; ++y)
        for (int32_t x = 0; x < img->width; ++x) pattern.cells.at<uint8_t>(y, x) = img->buf[y * img->stride + x] > 127 ? 1 : 0;
    // image_u8_destroy is not exported by Debian's build: the image is two calloc'd blocks.
    std::free(img->buf);
    std::free(img);
    entry->destroy(fam);
    return pattern;
}

}  // namespace pt
