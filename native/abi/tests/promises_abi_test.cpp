// The contract at the top of probetool.h, checked per function family
// (docs/reliability.md#abi-promises): on any error every output is left exactly as the caller
// had it (sentinel bytes and sentinel handles survive), a too-small buffer gives
// PT_ERROR_BUFFER_TOO_SMALL with the size needed in the message, an options struct of an older
// (smaller) caller is honoured while a zero or garbage struct_size is refused, and every
// destroy / release / close accepts NULL.
#include "probetool/probetool.h"

#include "abi_fixtures.hpp"
#include "fixtures.hpp"

#include <cstddef>
#include <cstring>
#include <gtest/gtest.h>
#include <string>
#include <vector>

namespace {

// A handle value no function would write: an error must leave it.
template <typename T>
T* sentinel_handle() {
    return reinterpret_cast<T*>(static_cast<uintptr_t>(0x5A5A5A50));
}

// A struct full of 0xA5 with a valid struct_size: after an error it must be byte for byte the same.
template <typename T>
T sentinel_struct() {
    T s;
    std::memset(&s, 0xA5, sizeof s);
    s.struct_size = sizeof s;
    return s;
}

template <typename T>
bool same_bytes(const T& a, const T& b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

const std::string& missing() {
    static const std::string path = pt::fixtures::scratch("abi-promises-missing") + "/missing";
    return path;
}

}  // namespace

TEST(AbiPromises, ImagesAndPhotosLeaveOutputsOnError) {
    pt_image* img = sentinel_handle<pt_image>();
    EXPECT_EQ(pt_image_create(0, 4, 3, PT_PIXEL_U8, &img), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(img, sentinel_handle<pt_image>());
    pt_load_report report = sentinel_struct<pt_load_report>();
    const pt_load_report report_before = report;
    EXPECT_EQ(pt_image_load((missing() + ".exr").c_str(), &report, &img), PT_ERROR_IO);
    EXPECT_EQ(img, sentinel_handle<pt_image>());
    EXPECT_TRUE(same_bytes(report, report_before));
    pt_photo_info info = sentinel_struct<pt_photo_info>();
    const pt_photo_info info_before = info;
    EXPECT_EQ(pt_photo_info_read((missing() + ".jpg").c_str(), nullptr, &info), PT_ERROR_IO);
    EXPECT_TRUE(same_bytes(info, info_before));
    EXPECT_EQ(pt_photo_load((missing() + ".jpg").c_str(), nullptr, &img, &info), PT_ERROR_IO);
    EXPECT_EQ(img, sentinel_handle<pt_image>());
    EXPECT_TRUE(same_bytes(info, info_before));
}

TEST(AbiPromises, CamerasRigsAndPosesLeaveOutputsOnError) {
    pt_camera* cam = sentinel_handle<pt_camera>();
    EXPECT_EQ(pt_camera_load((missing() + ".cameramodel").c_str(), &cam), PT_ERROR_IO);
    EXPECT_EQ(cam, sentinel_handle<pt_camera>());
    pt_camera_desc desc;
    pt_camera_desc_defaults(&desc);
    desc.width = -3;
    EXPECT_EQ(pt_camera_create(&desc, &cam), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(cam, sentinel_handle<pt_camera>());
    pt_rig rig = sentinel_struct<pt_rig>();
    const pt_rig rig_before = rig;
    EXPECT_NE(pt_rig_load((missing() + ".json").c_str(), &rig), PT_OK);
    EXPECT_TRUE(same_bytes(rig, rig_before));
    pt_pose_entry entries[2];
    std::memset(entries, 0xA5, sizeof entries);
    size_t count = 777;
    EXPECT_NE(pt_poses_load((missing() + ".json").c_str(), entries, 2, &count), PT_OK);
    EXPECT_EQ(count, 777u);
    EXPECT_EQ(reinterpret_cast<const unsigned char*>(entries)[5], 0xA5);
    // Projection into a too-small buffer: the size needed, and the buffer untouched.
    pt_camera* good = pt::fixtures::abi_camera("LENSMODEL_PINHOLE", {100, 100, 79.5, 59.5}, 160, 120);
    ASSERT_NE(good, nullptr);
    const double points[6] = {0, 0, 1, 0.1, 0, 1};
    double pixels[3] = {-9, -9, -9};
    EXPECT_EQ(pt_camera_project(good, points, 2, pixels, 3), PT_ERROR_BUFFER_TOO_SMALL);
    EXPECT_NE(std::string(pt_last_error()).find('4'), std::string::npos) << "the size needed: " << pt_last_error();
    EXPECT_EQ(pixels[0], -9);
    pt_camera_desc out = sentinel_struct<pt_camera_desc>();
    out.struct_size = 0;
    pt_camera_desc out_before = out;
    EXPECT_EQ(pt_camera_describe(good, &out), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(same_bytes(out, out_before));
    pt_camera_destroy(good);
}

TEST(AbiPromises, ProbesSourcesAndLiveProbesLeaveOutputsOnError) {
    pt_camera* cam = pt::fixtures::abi_camera("LENSMODEL_PINHOLE", {100, 100, 79.5, 59.5}, 160, 120);
    ASSERT_NE(cam, nullptr);
    pt_rig rig;
    pt_rig_defaults(&rig);
    pt_probe_options po;
    pt_probe_options_defaults(&po);
    po.env_height = -1;
    pt_probe* probe = sentinel_handle<pt_probe>();
    EXPECT_EQ(pt_probe_create(cam, &rig, &po, &probe), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(probe, sentinel_handle<pt_probe>());
    pt_probe* good = nullptr;
    ASSERT_EQ(pt_probe_create(cam, &rig, nullptr, &good), PT_OK) << pt_last_error();
    pt_image* wrong = nullptr;
    ASSERT_EQ(pt_image_create(64, 48, 3, PT_PIXEL_U8, &wrong), PT_OK);
    pt_probe_result result = sentinel_struct<pt_probe_result>();
    const pt_probe_result result_before = result;
    EXPECT_NE(pt_probe_process(good, wrong, 0, 0.01, 1, &result), PT_OK);
    EXPECT_TRUE(same_bytes(result, result_before));
    pt_image_destroy(wrong);
    pt_probe_destroy(good);

    pt_source* source = sentinel_handle<pt_source>();
    EXPECT_NE(pt_source_open((missing() + "_folder").c_str(), nullptr, &source), PT_OK);
    EXPECT_EQ(source, sentinel_handle<pt_source>());

    pt_live_options lo;
    pt_live_options_defaults(&lo);
    lo.sh_order = 99;
    pt_live_probe* live = sentinel_handle<pt_live_probe>();
    EXPECT_EQ(pt_live_probe_create(cam, &rig, nullptr, &lo, &live), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(live, sentinel_handle<pt_live_probe>());
    pt_live_stats stats = sentinel_struct<pt_live_stats>();
    const pt_live_stats stats_before = stats;
    EXPECT_EQ(pt_live_probe_stats(nullptr, &stats), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(same_bytes(stats, stats_before));
    pt_snapshot* snap = sentinel_handle<pt_snapshot>();
    EXPECT_EQ(pt_live_probe_wait(nullptr, 0, 0.0, &snap), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(snap, sentinel_handle<pt_snapshot>());
    pt_camera_destroy(cam);
}

TEST(AbiPromises, LightingAndHelpersLeaveOutputsAndGiveTheSizeNeeded) {
    // Too-small buffers: the size needed in the message, the buffer as it was.
    const double rgb[6] = {1, 2, 3, 4, 5, 6};
    double lum[1] = {-1};
    EXPECT_EQ(pt_luminance(rgb, 2, lum, 1), PT_ERROR_BUFFER_TOO_SMALL);
    EXPECT_NE(std::string(pt_last_error()).find('2'), std::string::npos) << pt_last_error();
    EXPECT_EQ(lum[0], -1);
    std::vector<double> dirs(10, -1);
    EXPECT_EQ(pt_envmap_directions(8, 4, dirs.data(), dirs.size()), PT_ERROR_BUFFER_TOO_SMALL);
    EXPECT_NE(std::string(pt_last_error()).find("96"), std::string::npos) << "8 x 4 x 3: " << pt_last_error();
    EXPECT_EQ(dirs[0], -1);
    std::vector<float> linear(100, -1);
    const std::string srgb = pt::fixtures::scratch("abi-promises-response") + "/srgb.json";
    FILE* f = std::fopen(srgb.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("{\"kind\": \"srgb\"}\n", f);
    std::fclose(f);
    EXPECT_EQ(pt_hdr_response_load(srgb.c_str(), linear.data(), linear.size()), PT_ERROR_BUFFER_TOO_SMALL);
    EXPECT_NE(std::string(pt_last_error()).find("768"), std::string::npos) << pt_last_error();
    EXPECT_EQ(linear[0], -1);
    // A non-2:1 map: refused, outputs as they were.
    pt_image* env = nullptr;
    ASSERT_EQ(pt_image_create(30, 20, 3, PT_PIXEL_F32, &env), PT_OK);
    double sh[27];
    std::fill(std::begin(sh), std::end(sh), -5.0);
    EXPECT_EQ(pt_sh9_project(env, nullptr, sh), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(sh[0], -5.0);
    pt_light lights[2];
    std::memset(lights, 0xA5, sizeof lights);
    size_t count = 99;
    EXPECT_NE(pt_extract_lights(env, nullptr, nullptr, nullptr, lights, 2, &count, sh), PT_OK);
    EXPECT_EQ(count, 99u);
    EXPECT_EQ(sh[0], -5.0);
    EXPECT_EQ(reinterpret_cast<const unsigned char*>(lights)[3], 0xA5);
    pt_image* irr = sentinel_handle<pt_image>();
    EXPECT_NE(pt_irradiance_map(env, 2, 16, &irr), PT_OK);
    EXPECT_EQ(irr, sentinel_handle<pt_image>());
    pt_image_destroy(env);
    pt_prefilter_chain* chain = sentinel_handle<pt_prefilter_chain>();
    const double roughness[1] = {0.5};
    EXPECT_EQ(pt_prefilter_chain_create(33, PT_LOBE_GGX, roughness, 1, &chain), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(chain, sentinel_handle<pt_prefilter_chain>());
    pt_light_tracker_options lto;
    pt_light_tracker_options_defaults(&lto);
    lto.struct_size = 0;
    pt_light_tracker* tracker = sentinel_handle<pt_light_tracker>();
    EXPECT_EQ(pt_light_tracker_create(&lto, &tracker), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(tracker, sentinel_handle<pt_light_tracker>());
}

TEST(AbiPromises, StructSizeOlderHonouredZeroAndGarbageRefused) {
    pt_camera* cam = pt::fixtures::abi_camera("LENSMODEL_PINHOLE", {100, 100, 79.5, 59.5}, 160, 120);
    ASSERT_NE(cam, nullptr);
    pt_rig rig;
    pt_rig_defaults(&rig);
    for (uint32_t bad : {0u, 1u, 3u, 0xDEADBEEFu, static_cast<uint32_t>(sizeof(pt_probe_options) + 8)}) {
        pt_probe_options po;
        pt_probe_options_defaults(&po);
        po.struct_size = bad;
        pt_probe* probe = nullptr;
        EXPECT_EQ(pt_probe_create(cam, &rig, &po, &probe), PT_ERROR_INVALID_ARGUMENT) << "struct_size " << bad;
        EXPECT_EQ(probe, nullptr);
        EXPECT_NE(std::string(pt_last_error()).find("struct_size"), std::string::npos) << pt_last_error();
        // An output struct of a garbage size: refused, nothing written into (or past) it.
        pt_live_stats stats = sentinel_struct<pt_live_stats>();
        stats.struct_size = bad;
        const pt_live_stats stats_before = stats;
        pt_live_probe* live = nullptr;
        ASSERT_EQ(pt_live_probe_create(cam, &rig, nullptr, nullptr, &live), PT_OK) << pt_last_error();
        if (bad < sizeof(uint32_t) || bad > sizeof(pt_live_stats)) {
            EXPECT_EQ(pt_live_probe_stats(live, &stats), PT_ERROR_INVALID_ARGUMENT) << "struct_size " << bad;
            EXPECT_TRUE(same_bytes(stats, stats_before));
        }
        pt_live_probe_destroy(live);
    }
    // An older caller: a pt_rig without the appended sphere_fresnel is read as it is, and written
    // back no further than its size.
    pt_rig old_rig;
    pt_rig_defaults(&old_rig);
    old_rig.struct_size = offsetof(pt_rig, sphere_fresnel);
    const std::string path = pt::fixtures::scratch("abi-promises-old-rig") + "/rig.json";
    ASSERT_EQ(pt_rig_save(&old_rig, path.c_str()), PT_OK) << pt_last_error();
    struct {
        pt_rig rig;
        double guard;
    } loaded;
    std::memset(&loaded, 0xA5, sizeof loaded);
    loaded.rig.struct_size = offsetof(pt_rig, sphere_fresnel);
    const double guard = loaded.guard;
    ASSERT_EQ(pt_rig_load(path.c_str(), &loaded.rig), PT_OK) << pt_last_error();
    EXPECT_EQ(loaded.rig.struct_size, offsetof(pt_rig, sphere_fresnel));
    EXPECT_EQ(loaded.rig.sphere_radius_m, old_rig.sphere_radius_m);
    const unsigned char* fresnel_bytes = reinterpret_cast<const unsigned char*>(&loaded.rig.sphere_fresnel);
    EXPECT_EQ(fresnel_bytes[0], 0xA5) << "a field past the caller's struct_size was written";
    EXPECT_EQ(std::memcmp(&loaded.guard, &guard, sizeof guard), 0);
    pt_camera_destroy(cam);
}

TEST(AbiPromises, EveryDestroyAcceptsNull) {
    pt_image_destroy(nullptr);
    pt_camera_destroy(nullptr);
    pt_studio_destroy(nullptr);
    pt_marker_tracker_destroy(nullptr);
    pt_probe_destroy(nullptr);
    pt_source_close(nullptr);
    pt_light_tracker_destroy(nullptr);
    pt_prefilter_chain_destroy(nullptr);
    pt_live_probe_stop(nullptr);
    pt_live_probe_destroy(nullptr);
    pt_snapshot_release(nullptr);
    SUCCEED();
}
