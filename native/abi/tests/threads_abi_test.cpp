// The header's thread-safety promise and long runs, through the C ABI (docs/reliability.md):
// const calls on one handle from many threads give what one thread gets; the live probe's
// push mode with readers on other threads; the threaded studio source under the worker; and
// the soak: many frames through push mode with flat memory, no fd or thread leak, and the
// map of a short run where the input repeats. These are the suites `make check-sanitizers`
// runs under TSan.
#include "probetool/probetool.h"

#include "abi_fixtures.hpp"
#include "fixtures.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

using pt::fixtures::film;
using pt::fixtures::kWidth;
using pt::fixtures::kHeight;
using pt::fixtures::Scene;

pt_live_probe* push_probe(const Scene& scene) {
    pt_live_options lo;
    pt_live_options_defaults(&lo);
    pt_live_probe* probe = nullptr;
    EXPECT_EQ(pt_live_probe_create(scene.camera, &scene.rig, nullptr, &lo, &probe), PT_OK) << pt_last_error();
    return probe;
}

// Pushes frame `i` and waits until the worker published its snapshot: no frame is dropped,
// so a run is deterministic in what it processed.
int64_t push_and_wait(pt_live_probe* probe, const Scene& scene, int64_t i, int64_t after) {
    const auto& px = scene.frames[static_cast<size_t>(i) % scene.frames.size()];
    EXPECT_EQ(pt_live_probe_push(probe, px.data(), kWidth, kHeight, kWidth * 3, PT_PUSH_RGB8, 0.85, 1.0, i / 30.0), PT_OK)
        << pt_last_error();
    for (;;) {
        pt_snapshot* snap = nullptr;
        EXPECT_EQ(pt_live_probe_wait(probe, after, 10.0, &snap), PT_OK) << pt_last_error();
        if (!snap) continue;
        pt_snapshot_info info{};
        info.struct_size = sizeof info;
        EXPECT_EQ(pt_snapshot_info_get(snap, &info), PT_OK);
        pt_snapshot_release(snap);
        if (info.sequence > after) return info.sequence;
    }
}

std::vector<float> final_map(pt_live_probe* probe, std::vector<float>* confidence) {
    pt_snapshot* snap = nullptr;
    EXPECT_EQ(pt_live_probe_wait(probe, 0, 1.0, &snap), PT_OK);
    if (!snap) return {};
    pt_snapshot_info info{};
    info.struct_size = sizeof info;
    EXPECT_EQ(pt_snapshot_info_get(snap, &info), PT_OK);
    std::vector<float> rgb;
    if (info.has_map) {
        rgb.resize(static_cast<size_t>(info.env_width) * info.env_height * 3);
        confidence->resize(static_cast<size_t>(info.env_width) * info.env_height);
        EXPECT_EQ(pt_snapshot_maps(snap, rgb.data(), rgb.size(), confidence->data(), confidence->size()), PT_OK);
    }
    pt_snapshot_release(snap);
    return rgb;
}

long resident_kib() {
    std::ifstream statm("/proc/self/statm");
    long size = 0, resident = 0;
    statm >> size >> resident;
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

int count_entries(const char* dir) {
    int n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
    return n;
}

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
    EXPECT_EQ(stats.received, 6);
    pt_live_probe_destroy(probe);  // without stop: destroy stops and joins
}

// The soak (docs/reliability.md#soak): PROBETOOL_SOAK_FRAMES frames (default 400 here; the
// documented run uses 10000) of 8 repeating views pushed one at a time. Resident memory after
// warm-up grows by less than 1 MiB per 1,000 frames; the process holds the same number of
// open files and threads after destroy as before create; the map equals a short run's over the
// same 8 views (the accumulator's mean of identical inputs: median relative difference < 2 %,
// where both saw the texel). PROBETOOL_SOAK_CSV names a CSV of frame,rss_kib,fds,threads.
TEST(Threads, SoakPushModeHasFlatMemoryNoLeaksAndTheShortRunsMap) {
    const char* frames_env = std::getenv("PROBETOOL_SOAK_FRAMES");
    const int64_t frames = frames_env ? std::max<int64_t>(100, std::atoll(frames_env)) : 400;
    Scene scene;
    film(scene, 8);
    const int fds_before = count_entries("/proc/self/fd"), threads_before = count_entries("/proc/self/task");

    // The short run: each view once.
    std::vector<float> short_map, short_conf;
    {
        pt_live_probe* probe = push_probe(scene);
        ASSERT_NE(probe, nullptr);
        int64_t seq = 0;
        for (int64_t i = 0; i < 8; ++i) seq = push_and_wait(probe, scene, i, seq);
        short_map = final_map(probe, &short_conf);
        pt_live_probe_destroy(probe);
    }

    pt_live_probe* probe = push_probe(scene);
    ASSERT_NE(probe, nullptr);
    const char* csv_path = std::getenv("PROBETOOL_SOAK_CSV");
    std::ofstream csv;
    if (csv_path) {
        csv.open(csv_path);
        csv << "frame,rss_kib,fds,threads\n";
    }
    // Memory is sampled every 50 frames; warm-up ends at a sample.
    const int64_t warm_up = std::max<int64_t>(100, frames / 5 / 50 * 50);
    long rss_after_warm_up = 0, rss_peak_after_warm_up = 0;
    int64_t seq = 0;
    for (int64_t i = 0; i < frames; ++i) {
        seq = push_and_wait(probe, scene, i, seq);
        if ((i + 1) % 50 == 0) {
            const long rss = resident_kib();
            if (csv_path) csv << i + 1 << "," << rss << "," << count_entries("/proc/self/fd") << "," << count_entries("/proc/self/task") << "\n";
            if (i + 1 == warm_up) rss_after_warm_up = rss;
            if (i + 1 > warm_up) rss_peak_after_warm_up = std::max(rss_peak_after_warm_up, rss);
        }
    }
    pt_live_stats stats{};
    stats.struct_size = sizeof stats;
    ASSERT_EQ(pt_live_probe_stats(probe, &stats), PT_OK);
    EXPECT_EQ(stats.state, PT_LIVE_RUNNING) << stats.error;
    EXPECT_EQ(stats.processed, frames);
    EXPECT_EQ(stats.dropped, 0);
    std::vector<float> long_conf;
    const std::vector<float> long_map = final_map(probe, &long_conf);
    pt_live_probe_destroy(probe);
    if (csv_path) csv.close();  // opened after fds_before was counted

    const double growth_kib_per_1000 = 1000.0 * std::max(0L, rss_peak_after_warm_up - rss_after_warm_up) / double(frames - warm_up);
    std::printf("soak: %lld frames, rss after warm-up %ld KiB, peak after %ld KiB, growth %.1f KiB per 1000 frames\n",
                static_cast<long long>(frames), rss_after_warm_up, rss_peak_after_warm_up, growth_kib_per_1000);
    EXPECT_LT(growth_kib_per_1000, 1024.0);
    EXPECT_EQ(count_entries("/proc/self/fd"), fds_before);
    EXPECT_EQ(count_entries("/proc/self/task"), threads_before);

    ASSERT_EQ(long_map.size(), short_map.size());
    ASSERT_FALSE(short_map.empty()) << "the short run built no map: the scene does not give the probe a pose";
    std::vector<double> rel;
    for (size_t t = 0; t < short_conf.size(); ++t) {
        if (!(short_conf[t] > 0 && long_conf[t] > 0)) continue;
        for (int c = 0; c < 3; ++c) {
            const double a = short_map[3 * t + c], b = long_map[3 * t + c];
            rel.push_back(std::fabs(a - b) / std::max(1e-3, std::fabs(a)));
        }
    }
    ASSERT_FALSE(rel.empty());
    std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
    EXPECT_LT(rel[rel.size() / 2], 0.02);
}
