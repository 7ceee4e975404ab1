// The header's thread-safety promise and long runs, through the C ABI (docs/reliability.md):
// const calls on one handle from many threads give what one thread gets; the live probe's
// push mode with readers on other threads; the threaded studio source under the worker (the
// long runs are soak_abi_test.cpp). These are the suites `make check-sanitizers` runs under
// TSan.
#include "probetool/probetool.h"

#include "abi_fixtures.hpp"
#include "fixtures.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <gtest/gtest.h>
#include <string>
#include <thread>
#include <vector>

namespace {

using pt::fixtures::film;
using pt::fixtures::push_probe;
using pt::fixtures::kWidth;
using pt::fixtures::kHeight;
using pt::fixtures::Scene;

}  // namespace

TEST(Threads, ConstCallsOnOneHandleFromManyThreadsAgreeWithOneThread) {
    Scene scene;
    film(scene, 1);
    // The camera: projection of the same points.
    std::vector<double> points, expected(2000 * 2);
    for (int i = 0; i < 2000; ++i) points.insert(points.end(), {0.001 * (i % 50) - 0.025, 0.001 * (i / 50) - 0.02, 0.5 + 0.0001 * i});
    ASSERT_EQ(pt_camera_project(scene.camera, points.data(), 2000, expected.data(), expected.size()), PT_OK) << pt_last_error();
    // The studio: the same pose and seed give the same frame.
    const double eye[3] = {0.06, -0.45, 0.33}, target[3] = {0.06, 0, 0.02}, up[3] = {0, 0, 1};
    pt_pose pose;
    ASSERT_EQ(pt_pose_look_at(eye, target, up, &pose), PT_OK);
    pt_image* reference = nullptr;
    ASSERT_EQ(pt_studio_render(scene.studio, &pose, 0.85, 7, &reference), PT_OK);
    std::vector<uint8_t> expected_frame(static_cast<size_t>(kWidth) * kHeight * 3);
    ASSERT_EQ(pt_image_read_pixels(reference, expected_frame.data(), expected_frame.size()), PT_OK);

    std::atomic<int> mismatches{0}, errors{0};
    std::vector<std::thread> threads;
    for (int t = 0; t < 6; ++t)
        threads.emplace_back([&, t] {
            for (int round = 0; round < 20; ++round) {
                std::vector<double> pixels(expected.size());
                if (pt_camera_project(scene.camera, points.data(), 2000, pixels.data(), pixels.size()) != PT_OK) ++errors;
                if (pixels != expected) ++mismatches;
                std::vector<uint8_t> px(expected_frame.size());
                if (pt_image_read_pixels(reference, px.data(), px.size()) != PT_OK) ++errors;
                if (px != expected_frame) ++mismatches;
                if (t < 2 && round < 2) {  // rendering is slow: a few per thread
                    pt_image* frame = nullptr;
                    if (pt_studio_render(scene.studio, &pose, 0.85, 7, &frame) != PT_OK) ++errors;
                    std::vector<uint8_t> rendered(expected_frame.size());
                    if (frame && pt_image_read_pixels(frame, rendered.data(), rendered.size()) == PT_OK && rendered != expected_frame) ++mismatches;
                    pt_image_destroy(frame);
                }
            }
        });
    for (auto& th : threads) th.join();
    EXPECT_EQ(errors.load(), 0);
    EXPECT_EQ(mismatches.load(), 0);
    pt_image_destroy(reference);
}

TEST(Threads, LivePushWithReadersOnOtherThreads) {
    Scene scene;
    film(scene, 4);
    pt_live_probe* probe = push_probe(scene);
    ASSERT_NE(probe, nullptr);
    std::atomic<bool> done{false};
    std::atomic<int> errors{0};
    std::vector<std::thread> readers;
    for (int r = 0; r < 3; ++r)
        readers.emplace_back([&] {
            int64_t seen = 0;
            while (!done) {
                pt_live_stats stats{};
                stats.struct_size = sizeof stats;
                if (pt_live_probe_stats(probe, &stats) != PT_OK) ++errors;
                pt_snapshot* snap = nullptr;
                if (pt_live_probe_wait(probe, seen, 0.05, &snap) != PT_OK) ++errors;
                if (!snap) continue;
                pt_snapshot_info info{};
                info.struct_size = sizeof info;
                if (pt_snapshot_info_get(snap, &info) != PT_OK) ++errors;
                seen = info.sequence;
                if (info.has_map) {
                    std::vector<float> rgb(static_cast<size_t>(info.env_width) * info.env_height * 3);
                    if (pt_snapshot_maps(snap, rgb.data(), rgb.size(), nullptr, 0) != PT_OK) ++errors;
                    if (std::any_of(rgb.begin(), rgb.end(), [](float v) { return !std::isfinite(v) || v < 0; })) ++errors;
                }
                pt_snapshot_release(snap);
            }
        });
    // Two pushing threads at once: pushes may come from any thread (the slot keeps the newest).
    std::vector<std::thread> pushers;
    for (int p = 0; p < 2; ++p)
        pushers.emplace_back([&, p] {
            for (int i = 0; i < 40; ++i) {
                const auto& px = scene.frames[static_cast<size_t>(i + p) % scene.frames.size()];
                if (pt_live_probe_push(probe, px.data(), kWidth, kHeight, kWidth * 3, PT_PUSH_RGB8, 0.85, 1.0, i / 30.0) != PT_OK) ++errors;
                std::this_thread::yield();
            }
        });
    for (auto& th : pushers) th.join();
    pt_snapshot* last = nullptr;
    pt_live_stats stats{};
    stats.struct_size = sizeof stats;
    // Drain: the last push is processed (or was replaced) once processed + dropped = received.
    for (int tries = 0; tries < 1000; ++tries) {
        ASSERT_EQ(pt_live_probe_stats(probe, &stats), PT_OK);
        if (stats.processed + stats.dropped >= stats.received) break;
        ASSERT_EQ(pt_live_probe_wait(probe, stats.processed, 0.1, &last), PT_OK);
        pt_snapshot_release(last);
        last = nullptr;
    }
    done = true;
    for (auto& th : readers) th.join();
    EXPECT_EQ(errors.load(), 0);
    EXPECT_EQ(stats.state, PT_LIVE_RUNNING) << stats.error;
    EXPECT_EQ(stats.received, 80);
    EXPECT_EQ(stats.processed + stats.dropped, stats.received);
    pt_live_probe_stop(probe);
    pt_live_probe_destroy(probe);
}

TEST(Threads, LiveProbeOnTheThreadedStudioSourceFinishes) {
    Scene scene;
    film(scene, 1);
    pt_source_options so;
    pt_source_options_defaults(&so);
    so.studio_camera = scene.camera;
    so.studio_rig = scene.rig;
    so.studio_frame_count = 6;
    so.threaded = 1;
    pt_live_options lo;
    pt_live_options_defaults(&lo);
    pt_live_probe* probe = nullptr;
    const std::string spec = "studio:" + pt::fixtures::hdri("courtyard");
    ASSERT_EQ(pt_live_probe_open(spec.c_str(), &so, scene.camera, &scene.rig, nullptr, &lo, &probe), PT_OK) << pt_last_error();
    pt_live_stats stats{};
    stats.struct_size = sizeof stats;
    for (int tries = 0; tries < 600; ++tries) {
        ASSERT_EQ(pt_live_probe_stats(probe, &stats), PT_OK);
        if (stats.state != PT_LIVE_RUNNING) break;
        pt_snapshot* snap = nullptr;
        ASSERT_EQ(pt_live_probe_wait(probe, stats.processed, 0.5, &snap), PT_OK);
        pt_snapshot_release(snap);
    }
    EXPECT_EQ(stats.state, PT_LIVE_FINISHED) << stats.error;
    // The studio source is live: when the worker lags (it does under ASan), the threaded source
    // overwrites the unread frame and counts it dropped, by design (capture.hpp). So every one of
    // the 6 frames is either received or dropped.
    EXPECT_EQ(stats.received + stats.dropped, 6) << stats.received << " received, " << stats.dropped << " dropped";
    EXPECT_GE(stats.received, 1);
    pt_live_probe_destroy(probe);  // without stop: destroy stops and joins
}
