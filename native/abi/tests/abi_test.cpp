// The C ABI as a user sees it: only probetool.h, statuses and messages.
#include "probetool/probetool.h"
#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

TEST(Abi, VersionMatchesTheHeader) {
    int major = -1, minor = -1, patch = -1;
    pt_version(&major, &minor, &patch);
    EXPECT_EQ(major, PT_VERSION_MAJOR);
    EXPECT_EQ(minor, PT_VERSION_MINOR);
    EXPECT_EQ(patch, PT_VERSION_PATCH);
    pt_version(nullptr, nullptr, nullptr);  // NULLs are allowed
}

TEST(Abi, DestroyAcceptsNull) {
    pt_image_destroy(nullptr);
    pt_camera_destroy(nullptr);
    pt_studio_destroy(nullptr);
}

TEST(Abi, BadArgumentGivesStatusAndMessage) {
    pt_image* img = nullptr;
    EXPECT_EQ(pt_image_create(-1, 4, 3, PT_PIXEL_U8, &img), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(img, nullptr);
    EXPECT_NE(std::string(pt_last_error()).find("width"), std::string::npos) << pt_last_error();
    EXPECT_STREQ(pt_status_name(PT_ERROR_INVALID_ARGUMENT), "PT_ERROR_INVALID_ARGUMENT");
    EXPECT_EQ(pt_image_create(4, 4, 3, PT_PIXEL_U8, nullptr), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("out"), std::string::npos);
    // A success clears the message.
    ASSERT_EQ(pt_image_create(4, 4, 3, PT_PIXEL_U8, &img), PT_OK);
    EXPECT_STREQ(pt_last_error(), "");
    pt_image_destroy(img);
}

TEST(Abi, LastErrorIsPerThread) {
    pt_image* img = nullptr;
    pt_image_create(0, 0, 3, PT_PIXEL_U8, &img);
    std::string other = "unset";
    std::thread([&] { other = pt_last_error(); }).join();
    EXPECT_EQ(other, "");
    EXPECT_NE(std::string(pt_last_error()), "");
}

TEST(Abi, PixelsRoundTripAndCapacitiesAreChecked) {
    pt_image* img = nullptr;
    ASSERT_EQ(pt_image_create(3, 2, 1, PT_PIXEL_F32, &img), PT_OK);
    pt_image_info info{};
    ASSERT_EQ(pt_image_get_info(img, &info), PT_OK);
    EXPECT_EQ(info.width, 3);
    EXPECT_EQ(info.type, PT_PIXEL_F32);
    std::vector<float> px = {1, 2, 3, 4, 5, 6}, back(6);
    ASSERT_EQ(pt_image_write_pixels(img, px.data(), 24), PT_OK);
    EXPECT_EQ(pt_image_read_pixels(img, back.data(), 20), PT_ERROR_BUFFER_TOO_SMALL);
    EXPECT_NE(std::string(pt_last_error()).find("24"), std::string::npos);
    ASSERT_EQ(pt_image_read_pixels(img, back.data(), 24), PT_OK);
    EXPECT_EQ(back, px);
    EXPECT_EQ(pt_image_write_pixels(img, px.data(), 23), PT_ERROR_INVALID_ARGUMENT);
    pt_image_destroy(img);
}

TEST(Abi, CorruptFilesAreStatusesNotCrashes) {
    const std::string dir = pt::fixtures::scratch("abi-corrupt");
    std::ofstream(dir + "/bad.exr") << "this is not an EXR file at all";
    pt_image* img = nullptr;
    pt_load_report report{sizeof(pt_load_report)};
    EXPECT_EQ(pt_image_load((dir + "/bad.exr").c_str(), &report, &img), PT_ERROR_IO);
    EXPECT_NE(std::string(pt_last_error()).find("bad.exr"), std::string::npos);
    EXPECT_EQ(img, nullptr);
    pt_camera* cam = nullptr;
    EXPECT_EQ(pt_camera_load((dir + "/none.cameramodel").c_str(), &cam), PT_ERROR_IO);
    pt_rig rig;
    std::ofstream(dir + "/rig.json") << R"({"marker":{"family":"tag36h11","id":0,"size_m":0.1},"sphere":{"center_m":[0,0],"radius_m":0.03}})";
    EXPECT_EQ(pt_rig_load((dir + "/rig.json").c_str(), &rig), PT_ERROR_FORMAT);
    EXPECT_NE(std::string(pt_last_error()).find("sphere.center_m"), std::string::npos) << pt_last_error();
}

TEST(Abi, OptionsStructSizeIsChecked) {
    pt_camera_desc desc;
    pt_camera_desc_defaults(&desc);
    EXPECT_EQ(desc.struct_size, sizeof desc);
    pt_camera* cam = nullptr;
    desc.struct_size = 100000;
    EXPECT_EQ(pt_camera_create(&desc, &cam), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("struct_size"), std::string::npos);
    desc.struct_size = sizeof desc;
    ASSERT_EQ(pt_camera_create(&desc, &cam), PT_OK);
    double p[3] = {0.1, -0.05, 1.0}, q[2], ray[3];
    ASSERT_EQ(pt_camera_project(cam, p, 1, q, 2), PT_OK);
    ASSERT_EQ(pt_camera_unproject(cam, q, 1, ray, 3), PT_OK);
    EXPECT_NEAR(ray[0] / ray[2], 0.1, 1e-9);
    EXPECT_EQ(pt_camera_project(cam, p, 1, q, 1), PT_ERROR_BUFFER_TOO_SMALL);
    pt_camera_destroy(cam);
}

TEST(Abi, UnwrapRefusesANonRotation) {
    pt_camera_desc desc;
    pt_camera_desc_defaults(&desc);
    pt_camera* cam = nullptr;
    ASSERT_EQ(pt_camera_create(&desc, &cam), PT_OK);
    pt_image* frame = nullptr;
    ASSERT_EQ(pt_image_create(desc.width, desc.height, 3, PT_PIXEL_U8, &frame), PT_OK);
    pt_rig rig;
    pt_rig_defaults(&rig);
    pt_unwrap_options o;
    pt_unwrap_options_defaults(&o);
    pt_pose pose{{2, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 1}};
    pt_image* env = nullptr;
    EXPECT_EQ(pt_unwrap(frame, cam, &rig, &pose, &o, &env, nullptr), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("pose.rotation"), std::string::npos);
    EXPECT_EQ(env, nullptr);
    pt_image_destroy(frame);
    pt_camera_destroy(cam);
}
