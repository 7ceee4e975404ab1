// The C ABI as a user sees it: only probetool.h, statuses and messages.
#include "probetool/probetool.h"

#include "abi_fixtures.hpp"
#include "fixtures.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <iterator>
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

TEST(Abi, MarkerTrackerAndSphereLocateAgainstTheStudio) {
    pt_camera_desc desc;
    pt_camera_desc_defaults(&desc);
    std::strcpy(desc.lensmodel, "LENSMODEL_OPENCV5");
    desc.num_intrinsics = 9;
    const double intr[9] = {512, 512, 322, 237, -0.12, 0.05, 0.0005, -0.0003, -0.01};
    std::memcpy(desc.intrinsics, intr, sizeof intr);
    desc.width = 640;
    desc.height = 480;
    pt_camera* cam = nullptr;
    ASSERT_EQ(pt_camera_create(&desc, &cam), PT_OK) << pt_last_error();
    pt_studio_options so;
    pt_studio_options_defaults(&so);
    const std::string hdri = pt::fixtures::hdri("courtyard");
    so.hdri_path = hdri.c_str();
    // Kept off the table in the mirror and the post: the sphere's rim refinement fails on them
    // (fit status 5, not refined), the faint table-on-table rim (issue 11).
    so.mirror_reflects_table = 0;
    so.support = PT_SUPPORT_NONE;
    // And the constant mirror (fresnel 0): on the rig's default real chrome (Fresnel 1) this
    // view's refinement fails too (fit status 5), the rim's step fainter where the ball reflects
    // at nearly full brightness what lies right behind it: open (README, "The studio's world").
    so.rig.sphere_fresnel = 0;
    pt_studio* studio = nullptr;
    ASSERT_EQ(pt_studio_create(&so, cam, &studio), PT_OK) << pt_last_error();
    const double eye[3] = {0.06, -0.35, 0.33}, target[3] = {0.06, 0, 0.02}, up[3] = {0, 0, 1};
    pt_pose truth;
    ASSERT_EQ(pt_pose_look_at(eye, target, up, &truth), PT_OK);
    pt_image* frame = nullptr;
    // 0.85 s: what Studio::suggested_exposure gives for this HDRI (a white sheet at ~0.5).
    ASSERT_EQ(pt_studio_render(studio, &truth, 0.85, 1, &frame), PT_OK) << pt_last_error();

    pt_marker_tracker* tracker = nullptr;
    EXPECT_EQ(pt_marker_tracker_create(cam, &so.rig, nullptr, nullptr), PT_ERROR_INVALID_ARGUMENT);
    ASSERT_EQ(pt_marker_tracker_create(cam, &so.rig, nullptr, &tracker), PT_OK) << pt_last_error();
    pt_marker_result m{};
    m.struct_size = sizeof m;
    ASSERT_EQ(pt_marker_tracker_track(tracker, frame, &m), PT_OK) << pt_last_error();
    ASSERT_TRUE(m.found);
    // Within the stage's own tolerances (marker_test.cpp): 0.8 mm.
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(m.pose_raw.translation_m[i], truth.translation_m[i], 0.0008);
    EXPECT_LT(m.reprojection_rms_px, 0.5);
    EXPECT_EQ(m.edge_points, 40);

    pt_sphere_result s{};
    s.struct_size = sizeof s;
    ASSERT_EQ(pt_sphere_locate(cam, &m.pose_raw, &so.rig, frame, nullptr, &s), PT_OK) << pt_last_error();
    EXPECT_TRUE(s.valid);
    EXPECT_TRUE(s.refined) << s.fit;
    EXPECT_EQ(s.fit, PT_SPHERE_REFINED);
    // The true centre: R S_m + t; the refined one within 1 mm (the pose's distance error
    // stays, the refinement removes the lateral one).
    for (int i = 0; i < 3; ++i) {
        double c = truth.translation_m[i];
        for (int j = 0; j < 3; ++j) c += truth.rotation[3 * i + j] * so.rig.sphere_center_m[j];
        EXPECT_NEAR(s.center_c_m[i], c, 0.001);
    }
    EXPECT_GT(s.radius_px, 10);

    // No tag: PT_OK and found = 0; a frame of the wrong size: an error naming the frame.
    pt_image* blank = nullptr;
    ASSERT_EQ(pt_image_create(640, 480, 3, PT_PIXEL_U8, &blank), PT_OK);
    ASSERT_EQ(pt_marker_tracker_track(tracker, blank, &m), PT_OK);
    EXPECT_FALSE(m.found);
    pt_sphere_options off;
    pt_sphere_options_defaults(&off);
    ASSERT_EQ(pt_sphere_locate(cam, &truth, &so.rig, blank, &off, &s), PT_OK);
    EXPECT_FALSE(s.refined);
    EXPECT_EQ(s.fit, PT_SPHERE_TOO_FEW_EDGES);
    pt_image* small = nullptr;
    ASSERT_EQ(pt_image_create(64, 48, 3, PT_PIXEL_U8, &small), PT_OK);
    EXPECT_EQ(pt_marker_tracker_track(tracker, small, &m), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("frame"), std::string::npos);
    pt_marker_options mo;
    pt_marker_options_defaults(&mo);
    mo.decimation = 0;
    pt_marker_tracker* bad = nullptr;
    EXPECT_EQ(pt_marker_tracker_create(cam, &so.rig, &mo, &bad), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("decimation"), std::string::npos);
    EXPECT_EQ(bad, nullptr);
    pt_marker_tracker_destroy(nullptr);
    pt_marker_tracker_destroy(tracker);
    pt_image_destroy(small);
    pt_image_destroy(blank);
    pt_image_destroy(frame);
    pt_studio_destroy(studio);
    pt_camera_destroy(cam);
}

/* ---- probe */

TEST(Abi, ProbeOnAStudioSourceTracksAndFillsTheMap) {
    // The studio as a live source, the probe on its frames: every frame tracked, the pose
    // within 1 deg / 5 mm of the source's truth, a map with confidence.
    pt_camera_desc desc;
    pt_camera_desc_defaults(&desc);
    desc.intrinsics[0] = desc.intrinsics[1] = 554.3;  // 640x480, 60 deg
    desc.intrinsics[2] = 319.5;
    desc.intrinsics[3] = 239.5;
    desc.width = 640;
    desc.height = 480;
    pt_camera* camera = nullptr;
    ASSERT_EQ(pt_camera_create(&desc, &camera), PT_OK) << pt_last_error();
    pt_source_options so;
    pt_source_options_defaults(&so);
    so.studio_camera = camera;
    so.studio_frame_count = 3;
    pt_source* source = nullptr;
    ASSERT_EQ(pt_source_open("studio:interior", &so, &source), PT_OK) << pt_last_error();
    pt_response response{};
    int32_t known = 0;
    ASSERT_EQ(pt_source_response(source, &response, &known), PT_OK);
    EXPECT_EQ(known, 1);

    pt_probe_options po;
    pt_probe_options_defaults(&po);
    po.env_height = 32;
    po.response = response;
    // The source's 3 frames sweep 40 deg (20 deg a frame): its motion blur smears the tag
    // beyond the blur check's 3 px, rightly; this test is about tracking.
    po.max_edge_width_px = 50;
    pt_rig rig;
    pt_rig_defaults(&rig);
    pt_probe* probe = nullptr;
    ASSERT_EQ(pt_probe_create(camera, &rig, &po, &probe), PT_OK) << pt_last_error();
    pt_image* map = nullptr;
    EXPECT_EQ(pt_probe_sphere_map(probe, 32, &map), PT_ERROR_NOT_FOUND);

    int frames = 0;
    for (;;) {
        pt_image* frame = nullptr;
        pt_frame_info info;
        info.struct_size = sizeof info;
        ASSERT_EQ(pt_source_read(source, &frame, &info), PT_OK) << pt_last_error();
        if (!frame) break;
        ASSERT_EQ(info.has_truth, 1);
        pt_probe_result r;
        r.struct_size = sizeof r;
        ASSERT_EQ(pt_probe_process(probe, frame, info.timestamp_s, info.exposure_s, info.gain, &r), PT_OK) << pt_last_error();
        EXPECT_EQ(r.state, PT_PROBE_TRACKING) << pt_probe_state_name(r.state);
        EXPECT_EQ(r.updated, 1);
        double dt = 0, trace = 0;
        for (int i = 0; i < 3; ++i) dt += std::pow(r.pose.translation_m[i] - info.truth_T_cm.translation_m[i], 2);
        for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 3; ++k) trace += r.pose.rotation[3 * i + k] * info.truth_T_cm.rotation[3 * i + k];
        EXPECT_LT(std::sqrt(dt), 0.005);
        EXPECT_GT(trace, 1 + 2 * std::cos(1.0 * 3.14159265 / 180));  // rotation error < 1 deg
        EXPECT_GT(r.sphere_radius_px, 10);
        EXPECT_GT(r.timings.total_ms, 0);
        pt_image_destroy(frame);
        ++frames;
    }
    EXPECT_EQ(frames, 3);

    pt_image *env = nullptr, *conf = nullptr;
    ASSERT_EQ(pt_probe_environment(probe, &env), PT_OK);
    ASSERT_EQ(pt_probe_confidence(probe, &conf), PT_OK);
    pt_image_info ei{}, ci{};
    pt_image_get_info(env, &ei);
    pt_image_get_info(conf, &ci);
    EXPECT_EQ(ei.width, 64);
    EXPECT_EQ(ei.channels, 3);
    EXPECT_EQ(ci.channels, 1);
    std::vector<float> w(64 * 32);
    ASSERT_EQ(pt_image_read_pixels(conf, w.data(), w.size() * 4), PT_OK);
    EXPECT_GT(std::count_if(w.begin(), w.end(), [](float x) { return x > 0.5f; }), 300);
    ASSERT_EQ(pt_probe_sphere_map(probe, 32, &map), PT_OK) << pt_last_error();
    pt_image_destroy(map);
    pt_image_destroy(env);
    pt_image_destroy(conf);
    pt_probe_destroy(probe);
    pt_source_close(source);
    pt_camera_destroy(camera);
}

TEST(Abi, ProbeAndSourceErrors) {
    pt_probe_destroy(nullptr);
    pt_source_close(nullptr);
    pt_source* source = nullptr;
    EXPECT_EQ(pt_source_open("camera:7", nullptr, &source), PT_ERROR_NOT_FOUND);
    EXPECT_NE(std::string(pt_last_error()).find("camera:7: no such device"), std::string::npos) << pt_last_error();
    EXPECT_EQ(source, nullptr);
    EXPECT_EQ(pt_source_open("/no/such/folder", nullptr, &source), PT_ERROR_NOT_FOUND);
    EXPECT_EQ(pt_source_open(nullptr, nullptr, &source), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_STREQ(pt_probe_state_name(PT_PROBE_BLURRED), "blurred");
    EXPECT_STREQ(pt_probe_state_name(static_cast<pt_probe_state>(99)), "unknown");

    pt_camera_desc desc;
    pt_camera_desc_defaults(&desc);
    pt_camera* camera = nullptr;
    ASSERT_EQ(pt_camera_create(&desc, &camera), PT_OK);
    pt_rig rig;
    pt_rig_defaults(&rig);
    pt_probe_options po;
    pt_probe_options_defaults(&po);
    po.half_life_frames = -1;
    pt_probe* probe = nullptr;
    EXPECT_EQ(pt_probe_create(camera, &rig, &po, &probe), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("half_life_frames"), std::string::npos) << pt_last_error();
    ASSERT_EQ(pt_probe_create(camera, &rig, nullptr, &probe), PT_OK) << pt_last_error();
    pt_image* small = nullptr;
    ASSERT_EQ(pt_image_create(64, 48, 3, PT_PIXEL_U8, &small), PT_OK);
    pt_probe_result r;
    r.struct_size = sizeof r;
    EXPECT_EQ(pt_probe_process(probe, small, 0, 0.01, 1, &r), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("does not match"), std::string::npos) << pt_last_error();
    // An older caller's smaller result struct (a released layout, released_struct_sizes.inc)
    // gets only its fields; a size that matches no layout is refused.
    pt_image* black = nullptr;
    ASSERT_EQ(pt_image_create(1280, 720, 3, PT_PIXEL_U8, &black), PT_OK);
    const uint32_t released_size = 320;  // pt_probe_result before its last appended fields
    ASSERT_LT(released_size, sizeof(pt_probe_result));
    pt_probe_result older;
    std::memset(&older, 0xab, sizeof older);
    older.struct_size = released_size;
    ASSERT_EQ(pt_probe_process(probe, black, 0, 0.01, 1, &older), PT_OK) << pt_last_error();
    EXPECT_EQ(older.state, PT_PROBE_MARKER_LOST);
    EXPECT_EQ(older.struct_size, released_size);
    EXPECT_EQ(reinterpret_cast<unsigned char*>(&older)[released_size], 0xab);
    pt_probe_result unreleased;
    unreleased.struct_size = offsetof(pt_probe_result, pose_valid);
    EXPECT_EQ(pt_probe_process(probe, black, 0, 0.01, 1, &unreleased), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("matches no layout"), std::string::npos) << pt_last_error();
    pt_image_destroy(black);
    pt_image_destroy(small);
    pt_probe_destroy(probe);
    pt_camera_destroy(camera);
}


// ---- lighting

namespace {
// A 128x64 map of radiance 0.1 with a 4 degree disc of radiance 1000 toward `sun`.
pt_image* planted_env(const double sun[3]) {
    const int W = 128, H = 64;
    std::vector<float> px(size_t(W) * H * 3, 0.1f);
    for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
            const double t = 3.14159265358979 * (v + 0.5) / H, p = 2 * 3.14159265358979 * (u + 0.5) / W;
            const double c = std::sin(t) * std::cos(p) * sun[0] + std::sin(t) * std::sin(p) * sun[1] + std::cos(t) * sun[2];
            if (c > std::cos(4 * 3.14159265358979 / 180))
                for (int k = 0; k < 3; ++k) px[(size_t(v) * W + u) * 3 + k] = 1000.0f;
        }
    pt_image* img = nullptr;
    EXPECT_EQ(pt_image_create(W, H, 3, PT_PIXEL_F32, &img), PT_OK);
    EXPECT_EQ(pt_image_write_pixels(img, px.data(), px.size() * 4), PT_OK);
    return img;
}
}  // namespace

TEST(AbiLighting, ExtractsThePlantedLightAndChecksCapacity) {
    const double sun[3] = {0.6, 0.0, 0.8};
    pt_image* env = planted_env(sun);
    pt_light_options o;
    pt_light_options_defaults(&o);
    pt_light lights[8];
    size_t count = 99;
    double ambient[27];
    ASSERT_EQ(pt_extract_lights(env, nullptr, nullptr, &o, lights, 8, &count, ambient), PT_OK) << pt_last_error();
    ASSERT_EQ(count, 1u);
    // The disc's texel-centre centroid at 2.8 degree texels: within 1 degree.
    const double dot = lights[0].direction[0] * sun[0] + lights[0].direction[1] * sun[1] + lights[0].direction[2] * sun[2];
    EXPECT_GT(dot, std::cos(1.0 * 3.14159265358979 / 180));
    EXPECT_EQ(lights[0].id, -1);
    EXPECT_EQ(lights[0].clipped, 0);
    EXPECT_NEAR(ambient[1], 0.1 * 2 * std::sqrt(3.14159265358979), 0.01);  // the ambient is the 0.1 background
    // Too small a buffer: status, message with the size needed, count untouched.
    size_t untouched = 42;
    EXPECT_EQ(pt_extract_lights(env, nullptr, nullptr, &o, lights, 0, &untouched, nullptr), PT_ERROR_BUFFER_TOO_SMALL);
    EXPECT_NE(std::string(pt_last_error()).find("needs 1"), std::string::npos) << pt_last_error();
    EXPECT_EQ(untouched, 42u);
    o.method = static_cast<pt_light_method>(7);
    EXPECT_EQ(pt_extract_lights(env, nullptr, nullptr, &o, lights, 8, &count, nullptr), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(pt_extract_lights(env, nullptr, nullptr, nullptr, lights, 8, &count, nullptr), PT_ERROR_INVALID_ARGUMENT);
    pt_image_destroy(env);
}

TEST(AbiLighting, TrackerReportsAfterThreeFramesWithAStableId) {
    pt_light_tracker_options o;
    pt_light_tracker_options_defaults(&o);
    pt_light_tracker* tracker = nullptr;
    ASSERT_EQ(pt_light_tracker_create(&o, &tracker), PT_OK);
    pt_light det{};
    det.id = -1;
    det.direction[2] = 1;
    det.rgb[0] = det.rgb[1] = det.rgb[2] = 2;
    pt_light out[4];
    size_t n = 0;
    for (int f = 0; f < 2; ++f) {
        ASSERT_EQ(pt_light_tracker_update(tracker, &det, 1, out, 4, &n), PT_OK);
        EXPECT_EQ(n, 0u);  // appear_frames = 3
    }
    ASSERT_EQ(pt_light_tracker_update(tracker, &det, 1, out, 4, &n), PT_OK);
    ASSERT_EQ(n, 1u);
    const int id = out[0].id;
    EXPECT_GE(id, 1);
    ASSERT_EQ(pt_light_tracker_update(tracker, &det, 1, out, 4, &n), PT_OK);
    EXPECT_EQ(out[0].id, id);
    det.direction[2] = 2;  // not a unit vector
    EXPECT_EQ(pt_light_tracker_update(tracker, &det, 1, out, 4, &n), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("lights[0].direction"), std::string::npos) << pt_last_error();
    pt_light_tracker_destroy(tracker);
    pt_light_tracker_destroy(nullptr);
}

TEST(AbiLighting, WritesLightingJsonAndTheArLayout) {
    const std::string dir = pt::fixtures::scratch("abi-lighting");
    double sh[27] = {0}, amb[27] = {0};
    sh[0] = sh[1] = sh[2] = 1;
    amb[0] = amb[1] = amb[2] = 0.5;
    pt_light l{};
    l.id = 4;
    l.direction[1] = 1;
    l.rgb[0] = 3;
    ASSERT_EQ(pt_lighting_write_json((dir + "/lighting.json").c_str(), sh, amb, &l, 1), PT_OK) << pt_last_error();
    std::ifstream in(dir + "/lighting.json");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("\"ambient_sh9\""), std::string::npos);
    EXPECT_NE(text.find("\"angular_radius_deg\""), std::string::npos);
    float ar[27];
    double d[3], i[3];
    ASSERT_EQ(pt_lighting_ar_estimate(amb, &l, ar, d, i), PT_OK);
    EXPECT_NEAR(ar[0], 0.5f, 1e-5);               // the constant term does not rotate
    EXPECT_NEAR(d[2], -1, 1e-9);                  // +y of M is -z of the y-up frame
    EXPECT_EQ(i[0], 3);
    EXPECT_EQ(pt_lighting_write_json((dir + "/x.json").c_str(), nullptr, amb, &l, 1), PT_ERROR_INVALID_ARGUMENT);
    // The history: one line per call.
    for (int k = 0; k < 3; ++k) ASSERT_EQ(pt_lighting_append_jsonl((dir + "/frames.jsonl").c_str(), k / 30.0, sh, amb, &l, 1), PT_OK);
    std::ifstream hist(dir + "/frames.jsonl");
    int lines = 0;
    for (std::string line; std::getline(hist, line);) {
        EXPECT_NE(line.find("\"timestamp_s\""), std::string::npos);
        ++lines;
    }
    EXPECT_EQ(lines, 3);
}

TEST(AbiLighting, GlossyChainAndIrradianceMapPassTheWhiteFurnace) {
    pt_image* env = nullptr;
    ASSERT_EQ(pt_image_create(128, 64, 3, PT_PIXEL_F32, &env), PT_OK);
    std::vector<float> px(128 * 64 * 3, 2.0f);
    ASSERT_EQ(pt_image_write_pixels(env, px.data(), px.size() * 4), PT_OK);
    const double n[2] = {16, 256};
    pt_prefilter_chain* chain = nullptr;
    ASSERT_EQ(pt_prefilter_chain_create(64, PT_LOBE_PHONG, n, 2, &chain), PT_OK) << pt_last_error();
    pt_image* levels[2] = {nullptr, nullptr};
    EXPECT_EQ(pt_prefilter_chain_apply(chain, env, levels, 1), PT_ERROR_INVALID_ARGUMENT);
    ASSERT_EQ(pt_prefilter_chain_apply(chain, env, levels, 2), PT_OK) << pt_last_error();
    for (size_t k = 0; k < 2; ++k) {
        int32_t h = 0;
        ASSERT_EQ(pt_prefilter_chain_level_height(chain, k, &h), PT_OK);
        pt_image_info info{};
        ASSERT_EQ(pt_image_get_info(levels[k], &info), PT_OK);
        EXPECT_EQ(info.height, h);
        std::vector<float> out(size_t(info.width) * info.height * 3);
        ASSERT_EQ(pt_image_read_pixels(levels[k], out.data(), out.size() * 4), PT_OK);
        for (float x : out) EXPECT_NEAR(x, 2.0f, 1e-3f);  // a normalised lobe returns L
        pt_image_destroy(levels[k]);
    }
    pt_prefilter_chain_destroy(chain);
    pt_prefilter_chain_destroy(nullptr);
    const double bad[1] = {0};
    EXPECT_EQ(pt_prefilter_chain_create(64, PT_LOBE_GGX, bad, 1, &chain), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(pt_prefilter_chain_create(48, PT_LOBE_PHONG, n, 2, &chain), PT_ERROR_INVALID_ARGUMENT);
    pt_image* irr = nullptr;
    ASSERT_EQ(pt_irradiance_map(env, 2, 8, &irr), PT_OK);
    std::vector<float> e(16 * 8 * 3);
    ASSERT_EQ(pt_image_read_pixels(irr, e.data(), e.size() * 4), PT_OK);
    for (float x : e) EXPECT_NEAR(x, 2 * 3.14159265f, 0.01f);  // pi L, 64-row quadrature
    pt_image_destroy(irr);
    pt_image_destroy(env);
}

// The appended pt_rig.sphere_fresnel: saved to and loaded from rig.json ("sphere.fresnel"); a
// caller struct that ends before it (an older pt_rig) gets the constant reflectance it was
// written for, not today's default (a real ball's Fresnel, 1); out of [0, 1] is refused naming
// the field.
TEST(Abi, RigFresnelRoundTripsAndOldStructsGetTheConstant) {
    const std::string dir = pt::fixtures::scratch("abi-rig-fresnel");
    pt_rig rig;
    pt_rig_defaults(&rig);
    EXPECT_EQ(rig.sphere_fresnel, 1.0);  // the default: a real chrome ball
    for (double& r : rig.sphere_reflectance) r = 0.04;
    rig.sphere_fresnel = 1;
    ASSERT_EQ(pt_rig_save(&rig, (dir + "/rig.json").c_str()), PT_OK) << pt_last_error();
    pt_rig back;
    back.struct_size = sizeof back;
    ASSERT_EQ(pt_rig_load((dir + "/rig.json").c_str(), &back), PT_OK) << pt_last_error();
    EXPECT_EQ(back.sphere_fresnel, 1.0);
    EXPECT_EQ(back.sphere_reflectance[1], 0.04);
    pt_rig old = rig;
    old.struct_size = offsetof(pt_rig, sphere_fresnel);
    ASSERT_EQ(pt_rig_save(&old, (dir + "/old.json").c_str()), PT_OK) << pt_last_error();
    ASSERT_EQ(pt_rig_load((dir + "/old.json").c_str(), &back), PT_OK);
    EXPECT_EQ(back.sphere_fresnel, 0.0);
    // A caller built against the older, smaller pt_rig gets its fields and nothing beyond them.
    pt_rig small;
    small.struct_size = offsetof(pt_rig, sphere_fresnel);
    small.sphere_fresnel = -123;  // stands for the caller's next variable
    ASSERT_EQ(pt_rig_load((dir + "/rig.json").c_str(), &small), PT_OK) << pt_last_error();
    EXPECT_EQ(small.struct_size, offsetof(pt_rig, sphere_fresnel));
    EXPECT_EQ(small.sphere_reflectance[2], 0.04);
    EXPECT_EQ(small.sphere_fresnel, -123);
    pt_rig unset;
    unset.struct_size = 0;
    EXPECT_EQ(pt_rig_load((dir + "/rig.json").c_str(), &unset), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("struct_size"), std::string::npos) << pt_last_error();
    rig.sphere_fresnel = 2;
    EXPECT_EQ(pt_rig_save(&rig, (dir + "/bad.json").c_str()), PT_ERROR_FORMAT);
    EXPECT_NE(std::string(pt_last_error()).find("sphere.fresnel"), std::string::npos) << pt_last_error();
}

// The realistic world is on by default through the ABI too; a caller built against the
// struct before these fields gets the defaults for them; a bad support is refused by name.
TEST(Abi, StudioEffectsAreOnByDefaultAndOldStructsGetThem) {
    pt_studio_options so;
    pt_studio_options_defaults(&so);
    EXPECT_EQ(so.mirror_reflects_table, 1);
    EXPECT_EQ(so.support, PT_SUPPORT_POST);
    EXPECT_EQ(so.camera_body, 1);
    EXPECT_EQ(so.motion_blur, 1);
    EXPECT_GT(so.vignetting, 0);
    EXPECT_GT(so.chromatic_aberration, 0);
    EXPECT_GT(so.white_balance_drift, 0);
    pt_sequence_options seq;
    pt_sequence_options_defaults(&seq);
    EXPECT_EQ(seq.jpeg_quality, 85);
    const std::string hdri = pt::fixtures::hdri("sunset");
    so.hdri_path = hdri.c_str();
    pt_camera* cam = pt::fixtures::abi_camera("LENSMODEL_PINHOLE", {100, 100, 79.5, 59.5}, 160, 120);
    ASSERT_NE(cam, nullptr);
    pt_studio* studio = nullptr;
    pt_studio_options old = so;
    old.struct_size = offsetof(pt_studio_options, mirror_reflects_table);  // released before the realistic world
    old.support = 99;  // beyond the old struct: ignored, the default applies
    ASSERT_EQ(pt_studio_create(&old, cam, &studio), PT_OK) << pt_last_error();
    pt_studio_destroy(studio);
    so.support = 7;
    EXPECT_EQ(pt_studio_create(&so, cam, &studio), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("support"), std::string::npos) << pt_last_error();
    pt_camera_destroy(cam);
}
