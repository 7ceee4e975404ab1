// The soak (docs/reliability.md#soak), through the C ABI: many frames through the live probe,
// fed two ways: pushed one at a time (push mode, as an app embeds it) and read by the live
// pipeline itself from a folder whose frames.json repeats the same views (source, decoder,
// worker, snapshots). Each run checks that resident memory is flat after warm-up (less than
// 1 MiB per 1,000 frames), that the process holds as many open files and threads after
// destroy as before create, and that the map equals a short run's over the same views (the
// accumulator's mean of identical inputs: median relative difference < 2 % where both saw the
// texel). PROBETOOL_SOAK_FRAMES sets the length (default 400, the documented run 10000);
// PROBETOOL_SOAK_CSV=PREFIX writes PREFIX-push.csv and PREFIX-folder.csv with
// frame,rss_kib,fds,threads every 50 frames (`probetool chart soak` draws them).
#include "probetool/probetool.h"

#include "abi_fixtures.hpp"
#include "fixtures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

using pt::fixtures::film;
using pt::fixtures::push_probe;
using pt::fixtures::kHeight;
using pt::fixtures::kWidth;
using pt::fixtures::Scene;

int64_t soak_frames() {
    const char* frames_env = std::getenv("PROBETOOL_SOAK_FRAMES");
    return frames_env ? std::max<int64_t>(100, std::atoll(frames_env)) : 400;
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

// Samples resident memory, open files and threads every 50 frames into an optional CSV; the
// growth is the highest sample after warm-up (the first fifth, at least 100 frames) over the
// sample at its end, per 1,000 frames.
class SoakMeter {
public:
    SoakMeter(int64_t frames, const char* run) : frames_(frames), warm_up_(std::max<int64_t>(100, frames / 5 / 50 * 50)) {
        if (const char* prefix = std::getenv("PROBETOOL_SOAK_CSV")) {
            csv_.open(std::string(prefix) + "-" + run + ".csv");
            csv_ << "frame,rss_kib,fds,threads\n";
        }
    }
    // Call with the number of frames processed so far; samples when it passed the next 50.
    void at(int64_t processed) {
        if (processed < next_) return;
        next_ = (processed / 50 + 1) * 50;
        const long rss = resident_kib();
        if (csv_.is_open())
            csv_ << processed << "," << rss << "," << count_entries("/proc/self/fd") << "," << count_entries("/proc/self/task") << "\n";
        if (processed <= warm_up_) rss_after_warm_up_ = rss;
        else rss_peak_after_warm_up_ = std::max(rss_peak_after_warm_up_, rss);
    }
    void close() {
        if (csv_.is_open()) csv_.close();
    }
    double growth_kib_per_1000() const {
        return 1000.0 * std::max(0L, rss_peak_after_warm_up_ - rss_after_warm_up_) / double(frames_ - warm_up_);
    }
    void print(const char* run) const {
        std::printf("soak %s: %lld frames, rss after warm-up %ld KiB, peak after %ld KiB, growth %.1f KiB per 1000 frames\n", run,
                    static_cast<long long>(frames_), rss_after_warm_up_, rss_peak_after_warm_up_, growth_kib_per_1000());
    }

private:
    int64_t frames_, warm_up_, next_ = 50;
    long rss_after_warm_up_ = 0, rss_peak_after_warm_up_ = 0;
    std::ofstream csv_;
};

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

pt_live_stats stats_of(pt_live_probe* probe) {
    pt_live_stats stats{};
    stats.struct_size = sizeof stats;
    EXPECT_EQ(pt_live_probe_stats(probe, &stats), PT_OK);
    return stats;
}

struct Map {
    std::vector<float> rgb, confidence;
};

Map final_map(pt_live_probe* probe) {
    Map map;
    pt_snapshot* snap = nullptr;
    EXPECT_EQ(pt_live_probe_wait(probe, 0, 1.0, &snap), PT_OK);
    if (!snap) return map;
    pt_snapshot_info info{};
    info.struct_size = sizeof info;
    EXPECT_EQ(pt_snapshot_info_get(snap, &info), PT_OK);
    if (info.has_map) {
        map.rgb.resize(static_cast<size_t>(info.env_width) * info.env_height * 3);
        map.confidence.resize(static_cast<size_t>(info.env_width) * info.env_height);
        EXPECT_EQ(pt_snapshot_maps(snap, map.rgb.data(), map.rgb.size(), map.confidence.data(), map.confidence.size()), PT_OK);
    }
    pt_snapshot_release(snap);
    return map;
}

// The median relative difference of the long run's map from the short run's, over the texels
// both saw.
void expect_same_map(const Map& short_run, const Map& long_run) {
    ASSERT_FALSE(short_run.rgb.empty()) << "the short run built no map: the scene does not give the probe a pose";
    ASSERT_EQ(long_run.rgb.size(), short_run.rgb.size());
    std::vector<double> rel;
    for (size_t t = 0; t < short_run.confidence.size(); ++t) {
        if (!(short_run.confidence[t] > 0 && long_run.confidence[t] > 0)) continue;
        for (int c = 0; c < 3; ++c) {
            const double a = short_run.rgb[3 * t + c], b = long_run.rgb[3 * t + c];
            rel.push_back(std::fabs(a - b) / std::max(1e-3, std::fabs(a)));
        }
    }
    ASSERT_FALSE(rel.empty());
    std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
    EXPECT_LT(rel[rel.size() / 2], 0.02);
}

// The scene's views as PNGs and a frames.json that names them `frames` times in turn.
std::string write_repeating_folder(const Scene& scene, const std::string& dir, int64_t frames) {
    for (size_t i = 0; i < scene.frames.size(); ++i) {
        pt_image* img = nullptr;
        EXPECT_EQ(pt_image_create(kWidth, kHeight, 3, PT_PIXEL_U8, &img), PT_OK);
        EXPECT_EQ(pt_image_write_pixels(img, scene.frames[i].data(), scene.frames[i].size()), PT_OK);
        EXPECT_EQ(pt_image_save(img, (dir + "/view_" + std::to_string(i) + ".png").c_str(), 0), PT_OK) << pt_last_error();
        pt_image_destroy(img);
    }
    std::ofstream list(dir + "/frames.json");
    list << "{\"frames\": [";
    for (int64_t i = 0; i < frames; ++i)
        list << (i ? ",\n" : "") << "{\"file\": \"view_" << i % static_cast<int64_t>(scene.frames.size())
             << ".png\", \"exposure_s\": 0.85, \"timestamp_s\": " << i / 30.0 << "}";
    list << "]}\n";
    return dir;
}

// Runs the live probe on the folder to its end, calling meter->at(processed) while it runs.
Map run_folder(const Scene& scene, const std::string& dir, int64_t frames, SoakMeter* meter) {
    pt_live_probe* probe = nullptr;
    EXPECT_EQ(pt_live_probe_open(dir.c_str(), nullptr, scene.camera, &scene.rig, nullptr, nullptr, &probe), PT_OK) << pt_last_error();
    if (!probe) return {};
    pt_live_stats stats = stats_of(probe);
    // 60 s without a new snapshot is a hang, not a slow machine.
    for (int idle = 0; stats.state == PT_LIVE_RUNNING && idle < 60;) {
        pt_snapshot* snap = nullptr;
        EXPECT_EQ(pt_live_probe_wait(probe, stats.processed, 1.0, &snap), PT_OK);
        pt_snapshot_release(snap);
        const int64_t before = stats.processed;
        stats = stats_of(probe);
        idle = stats.processed > before ? 0 : idle + 1;
        if (meter) meter->at(stats.processed);
    }
    EXPECT_EQ(stats.state, PT_LIVE_FINISHED) << stats.error;
    EXPECT_EQ(stats.received, frames);
    EXPECT_EQ(stats.processed, frames);  // a folder is read at the worker's pace: nothing dropped
    Map map = final_map(probe);
    pt_live_probe_destroy(probe);
    return map;
}

}  // namespace

TEST(Soak, PushModeHasFlatMemoryNoLeaksAndTheShortRunsMap) {
    const int64_t frames = soak_frames();
    Scene scene;
    film(scene, 8);
    const int fds_before = count_entries("/proc/self/fd"), threads_before = count_entries("/proc/self/task");

    Map short_run;  // each view once
    {
        pt_live_probe* probe = push_probe(scene);
        ASSERT_NE(probe, nullptr);
        int64_t seq = 0;
        for (int64_t i = 0; i < 8; ++i) seq = push_and_wait(probe, scene, i, seq);
        short_run = final_map(probe);
        pt_live_probe_destroy(probe);
    }

    pt_live_probe* probe = push_probe(scene);
    ASSERT_NE(probe, nullptr);
    SoakMeter meter(frames, "push");
    int64_t seq = 0;
    for (int64_t i = 0; i < frames; ++i) {
        seq = push_and_wait(probe, scene, i, seq);
        meter.at(i + 1);
    }
    const pt_live_stats stats = stats_of(probe);
    EXPECT_EQ(stats.state, PT_LIVE_RUNNING) << stats.error;
    EXPECT_EQ(stats.processed, frames);
    EXPECT_EQ(stats.dropped, 0);
    const Map long_run = final_map(probe);
    pt_live_probe_destroy(probe);
    meter.close();  // opened after fds_before was counted

    meter.print("push");
    EXPECT_LT(meter.growth_kib_per_1000(), 1024.0);
    EXPECT_EQ(count_entries("/proc/self/fd"), fds_before);
    EXPECT_EQ(count_entries("/proc/self/task"), threads_before);
    expect_same_map(short_run, long_run);
}

TEST(Soak, LivePipelineOnARepeatingFolderHasFlatMemoryNoLeaksAndTheShortRunsMap) {
    const int64_t frames = soak_frames();
    Scene scene;
    film(scene, 8);
    const std::string short_dir = write_repeating_folder(scene, pt::fixtures::scratch("abi-soak-folder-short"), 8);
    const std::string long_dir = write_repeating_folder(scene, pt::fixtures::scratch("abi-soak-folder-long"), frames);
    const int fds_before = count_entries("/proc/self/fd"), threads_before = count_entries("/proc/self/task");

    const Map short_run = run_folder(scene, short_dir, 8, nullptr);
    SoakMeter meter(frames, "folder");
    const Map long_run = run_folder(scene, long_dir, frames, &meter);
    meter.close();

    meter.print("folder");
    EXPECT_LT(meter.growth_kib_per_1000(), 1024.0);
    EXPECT_EQ(count_entries("/proc/self/fd"), fds_before);
    EXPECT_EQ(count_entries("/proc/self/task"), threads_before);
    expect_same_map(short_run, long_run);
}
