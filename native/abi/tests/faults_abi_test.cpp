// Faults while running (docs/reliability.md#faults): a source that dies mid-stream (a
// truncated frame), a frame of the wrong size in the middle of a folder, and a process killed
// (SIGTERM, SIGKILL) while it writes. The live probe stops with PT_LIVE_FAULTED and a message
// naming what failed, its last snapshot still holds the last good map, and every output on
// disk is either the previous version or the new one, never half of one.
#include "probetool/probetool.h"

#include "abi_fixtures.hpp"
#include "fixtures.hpp"

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;
using pt::fixtures::kHeight;
using pt::fixtures::kWidth;

namespace {

// Writes the scene's frames as PNGs with frames.json; `replace` may swap frame k's file for
// something else (what the fault is).
std::string write_folder(const pt::fixtures::Scene& scene, const std::string& dir) {
    std::string list = "{\"frames\": [";
    for (size_t i = 0; i < scene.frames.size(); ++i) {
        pt_image* img = nullptr;
        EXPECT_EQ(pt_image_create(kWidth, kHeight, 3, PT_PIXEL_U8, &img), PT_OK);
        EXPECT_EQ(pt_image_write_pixels(img, scene.frames[i].data(), scene.frames[i].size()), PT_OK);
        const std::string name = "frame_" + std::to_string(i) + ".png";
        EXPECT_EQ(pt_image_save(img, (dir + "/" + name).c_str(), 0), PT_OK) << pt_last_error();
        pt_image_destroy(img);
        list += std::string(i ? ", " : "") + "{\"file\": \"" + name + "\", \"exposure_s\": 0.85, \"timestamp_s\": " + std::to_string(i / 30.0) + "}";
    }
    std::ofstream(dir + "/frames.json") << list << "]}\n";
    return dir;
}

struct Outcome {
    pt_live_stats stats{};
    pt_snapshot_info last{};
};

// Runs a live probe on the folder to its end and gives its final state and last snapshot.
Outcome run_folder(const pt::fixtures::Scene& scene, const std::string& dir) {
    Outcome o;
    o.stats.struct_size = sizeof o.stats;
    o.last.struct_size = sizeof o.last;
    pt_live_probe* probe = nullptr;
    EXPECT_EQ(pt_live_probe_open(dir.c_str(), nullptr, scene.camera, &scene.rig, nullptr, nullptr, &probe), PT_OK) << pt_last_error();
    if (!probe) return o;
    for (int tries = 0; tries < 1200; ++tries) {
        EXPECT_EQ(pt_live_probe_stats(probe, &o.stats), PT_OK);
        if (o.stats.state != PT_LIVE_RUNNING) break;
        pt_snapshot* s = nullptr;
        EXPECT_EQ(pt_live_probe_wait(probe, o.stats.processed, 0.5, &s), PT_OK);
        pt_snapshot_release(s);
    }
    pt_snapshot* s = nullptr;
    EXPECT_EQ(pt_live_probe_wait(probe, 0, 1.0, &s), PT_OK);
    if (s) {
        EXPECT_EQ(pt_snapshot_info_get(s, &o.last), PT_OK);
        if (o.last.has_map) {
            std::vector<float> rgb(static_cast<size_t>(o.last.env_width) * o.last.env_height * 3);
            EXPECT_EQ(pt_snapshot_maps(s, rgb.data(), rgb.size(), nullptr, 0), PT_OK);
            for (float v : rgb) EXPECT_TRUE(std::isfinite(v) && v >= 0);
        }
        pt_snapshot_release(s);
    }
    pt_live_probe_destroy(probe);
    return o;
}

}  // namespace

TEST(Faults, SourceDyingMidStreamKeepsTheLastGoodMapAndSaysWhy) {
    pt::fixtures::Scene scene;
    pt::fixtures::film(scene, 4);
    const std::string dir = write_folder(scene, pt::fixtures::scratch("abi-fault-truncated"));
    // Frame 2 is cut short, as a copy interrupted or a camera unplugged mid-write leaves it.
    const std::string victim = dir + "/frame_2.png";
    fs::resize_file(victim, fs::file_size(victim) / 3);
    const Outcome o = run_folder(scene, dir);
    EXPECT_EQ(o.stats.state, PT_LIVE_FAULTED);
    EXPECT_NE(std::string(o.stats.error).find("frame_2.png"), std::string::npos) << o.stats.error;
    EXPECT_EQ(o.stats.processed, 2);  // frames 0 and 1
    EXPECT_EQ(o.last.sequence, 2);
    EXPECT_EQ(o.last.frame_index, 1);
}

TEST(Faults, WrongSizeFrameInTheMiddleOfAFolderKeepsTheLastGoodMapAndSaysWhy) {
    pt::fixtures::Scene scene;
    pt::fixtures::film(scene, 4);
    const std::string dir = write_folder(scene, pt::fixtures::scratch("abi-fault-size"));
    pt_image* small = nullptr;
    ASSERT_EQ(pt_image_create(kWidth / 2, kHeight / 2, 3, PT_PIXEL_U8, &small), PT_OK);
    ASSERT_EQ(pt_image_save(small, (dir + "/frame_2.png").c_str(), 0), PT_OK);
    pt_image_destroy(small);
    const Outcome o = run_folder(scene, dir);
    EXPECT_EQ(o.stats.state, PT_LIVE_FAULTED);
    const std::string error = o.stats.error;
    EXPECT_NE(error.find("frame 2"), std::string::npos) << error;
    EXPECT_NE(error.find(std::to_string(kWidth / 2)), std::string::npos) << "the message gives the size: " << error;
    EXPECT_EQ(o.stats.processed, 2);
    EXPECT_EQ(o.last.frame_index, 1);
}

// A child process saves a large EXR and a JSON file over and over; the parent kills it at
// varying moments (SIGTERM and SIGINT, Ctrl+C, whose default actions end the process mid-call,
// and SIGKILL).
// After each kill the files load as a whole: the old version or the new one.
TEST(Faults, KilledWhileWritingLeavesReadableOutputs) {
    const std::string dir = pt::fixtures::scratch("abi-fault-kill");
    const std::string exr = dir + "/env.exr", json = dir + "/rig.json";
    for (int round = 0; round < 6; ++round) {
        const pid_t child = fork();
        ASSERT_GE(child, 0);
        if (child == 0) {
            pt_image* img = nullptr;
            if (pt_image_create(1024, 512, 3, PT_PIXEL_F32, &img) != PT_OK) _exit(3);
            std::vector<float> px(1024 * 512 * 3);
            pt_rig rig;
            pt_rig_defaults(&rig);
            for (int i = 0;; ++i) {
                for (size_t k = 0; k < px.size(); ++k) px[k] = static_cast<float>((k * 13 + i) % 1000) / 100.0f;
                pt_image_write_pixels(img, px.data(), px.size() * sizeof(float));
                if (pt_image_save(img, exr.c_str(), 1) != PT_OK) _exit(4);
                rig.marker_id = i % 500;
                if (pt_rig_save(&rig, json.c_str()) != PT_OK) _exit(5);
            }
        }
        // Let it write a few times (the first save must have landed), then kill it mid-stream.
        while (!fs::exists(exr) || !fs::exists(json)) usleep(2000);
        usleep(static_cast<useconds_t>(20000 + 37000 * round));
        const int signals[] = {SIGTERM, SIGKILL, SIGINT};
        kill(child, signals[round % 3]);
        int wstatus = 0;
        ASSERT_EQ(waitpid(child, &wstatus, 0), child);
        ASSERT_TRUE(WIFSIGNALED(wstatus)) << "the writer exited by itself with " << WEXITSTATUS(wstatus);
        pt_image* back = nullptr;
        EXPECT_EQ(pt_image_load(exr.c_str(), nullptr, &back), PT_OK) << "round " << round << ": " << pt_last_error();
        pt_image_destroy(back);
        pt_rig rig{};
        rig.struct_size = sizeof rig;
        EXPECT_EQ(pt_rig_load(json.c_str(), &rig), PT_OK) << "round " << round << ": " << pt_last_error();
    }
    // A killed writer may leave its temporary (never the file itself half-written).
    int temporaries = 0;
    for (const auto& e : fs::directory_iterator(dir)) temporaries += e.path().filename().string().find(".tmp-") != std::string::npos;
    EXPECT_LE(temporaries, 12);
}
