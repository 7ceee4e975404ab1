#pragma once
// Shared by the ABI suite: objects built through the C ABI only, as a user builds them.
#include "probetool/probetool.h"

#include <gtest/gtest.h>
#include <cstdio>
#include <initializer_list>

namespace pt::fixtures {

// A camera of `lensmodel` with these intrinsics (fx fy cx cy, then distortion), or NULL after a
// test failure. The caller destroys it.
inline pt_camera* abi_camera(const char* lensmodel, std::initializer_list<double> intrinsics, int width = 640, int height = 480) {
    pt_camera_desc desc;
    pt_camera_desc_defaults(&desc);
    std::snprintf(desc.lensmodel, sizeof desc.lensmodel, "%s", lensmodel);
    desc.num_intrinsics = static_cast<int32_t>(intrinsics.size());
    int i = 0;
    for (double k : intrinsics) desc.intrinsics[i++] = k;
    desc.width = width, desc.height = height;
    pt_camera* camera = nullptr;
    EXPECT_EQ(pt_camera_create(&desc, &camera), PT_OK) << pt_last_error();
    return camera;
}

}  // namespace pt::fixtures
