// Brackets and the exposure loop through the C ABI: the appended options and results, the
// source's settable exposure, the probe's flush.
#include "probetool/probetool.h"
#include "abi_fixtures.hpp"
#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <string>

TEST(AbiBracket, ExposureLoopSetsTheStudiosExposure) {
    pt_camera* camera = pt::fixtures::abi_camera("LENSMODEL_PINHOLE", {554.0, 554.0, 319.5, 239.5});
    ASSERT_NE(camera, nullptr);
    pt_source_options so;
    pt_source_options_defaults(&so);
    so.studio_camera = camera;
    so.studio_frame_count = 4;
    so.exposure_s = 8.0;  // far too long for the interior (its suggestion is ~0.6 s)
    so.threaded = 0;
    pt_source* source = nullptr;
    ASSERT_EQ(pt_source_open("studio:interior", &so, &source), PT_OK) << pt_last_error();

    pt_probe_options po;
    pt_probe_options_defaults(&po);
    EXPECT_EQ(po.bracket, PT_PROBE_BRACKET_AUTO);
    EXPECT_EQ(po.auto_exposure, 0);
    EXPECT_GT(po.min_usable_fraction, 0);
    EXPECT_EQ(po.max_bright_fraction, 1.0);
    po.env_height = 32;
    po.auto_exposure = 1;
    pt_rig rig;
    pt_rig_defaults(&rig);
    pt_probe* probe = nullptr;
    po.bracket = 7;
    EXPECT_EQ(pt_probe_create(camera, &rig, &po, &probe), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("options.bracket"), std::string::npos) << pt_last_error();
    po.bracket = PT_PROBE_BRACKET_AUTO;
    ASSERT_EQ(pt_probe_create(camera, &rig, &po, &probe), PT_OK) << pt_last_error();

    double previous = 0;
    for (int i = 0; i < 2; ++i) {
        pt_image* frame = nullptr;
        pt_frame_info info{};
        info.struct_size = sizeof info;
        ASSERT_EQ(pt_source_read(source, &frame, &info), PT_OK) << pt_last_error();
        ASSERT_NE(frame, nullptr);
        // The first frame at the exposure asked for; the second at the one the loop set.
        EXPECT_DOUBLE_EQ(info.exposure_s, i == 0 ? 8.0 : previous);
        pt_probe_result r{};
        r.struct_size = sizeof r;
        ASSERT_EQ(pt_probe_process(probe, frame, info.timestamp_s, info.exposure_s, info.gain, &r), PT_OK) << pt_last_error();
        EXPECT_GT(r.next_exposure_s, 0);
        if (i == 0) EXPECT_LT(r.next_exposure_s, 8.0);  // shorter: the frame is over-exposed
        int32_t applied = 0;
        ASSERT_EQ(pt_source_set_exposure(source, r.next_exposure_s, &applied), PT_OK) << pt_last_error();
        EXPECT_EQ(applied, 1);
        previous = r.next_exposure_s;
        pt_image_destroy(frame);
    }
    int32_t applied = 1;
    EXPECT_EQ(pt_source_set_exposure(source, -1, &applied), PT_ERROR_INVALID_ARGUMENT);
    int32_t merged = -1;
    ASSERT_EQ(pt_probe_flush(probe, &merged), PT_OK) << pt_last_error();
    EXPECT_EQ(merged, 0);  // nothing kept: every frame tracked or was refused
    EXPECT_EQ(pt_probe_flush(nullptr, &merged), PT_ERROR_INVALID_ARGUMENT);
    pt_probe_destroy(probe);
    pt_source_close(source);
    pt_camera_destroy(camera);
}
