#include "capture/capture.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "fixtures.hpp"
#include "imageio/photo.hpp"
#include "studio/studio_source.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

using namespace pt;
namespace fs = std::filesystem;

namespace {

std::shared_ptr<Studio> small_studio() {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("city");
    o.supersampling = 1;
    return std::make_shared<Studio>(o, CameraModel::pinhole_from_fov(160, 120, 60));
}

// Runs `body` and returns the pt::Error's message (empty if it did not throw one).
template <typename F>
std::string error_of(F&& body) {
    try {
        body();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(Capture, FolderGivesFramesExposuresTimestampsAndTruth) {
    const auto studio = small_studio();
    const std::string dir = fixtures::scratch("capture-folder");
    SequenceOptions s;
    s.frame_count = 3;
    s.fps = 20;
    s.exposures_s = {0.01, 0.02};
    s.truth_env_height = 16;
    s.jpeg_quality = 0;  // lossless PNG: the source must give back the studio's frame bit for bit
    write_sequence(*studio, s, dir, nullptr);
    const auto poses = orbit_poses(studio->options().rig, s);

    auto src = open_source(dir, {});
    ASSERT_TRUE(src->response());
    EXPECT_EQ(src->response()->kind, Response::Kind::Srgb);
    Frame f;
    for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE(src->read(f));
        EXPECT_EQ(f.index, i);
        EXPECT_EQ(f.image.type(), CV_8UC3);
        EXPECT_EQ(f.image.cols, 160);
        EXPECT_DOUBLE_EQ(f.timestamp_s, i / 20.0);
        EXPECT_DOUBLE_EQ(f.exposure_s, i % 2 ? 0.02 : 0.01);
        ASSERT_TRUE(f.truth_T_cm);
        EXPECT_LT(cv::norm(f.truth_T_cm->t - poses[i].t), 1e-12);
        // The PNG on disk is the studio's RGB frame (white balance drift and motion blur
        // included), same channel order.
        const cv::Mat again = studio->render_frame(sequence_frame(*studio, s, i, i, 1, f.exposure_s));
        EXPECT_EQ(cv::norm(again, f.image, cv::NORM_INF), 0);
    }
    EXPECT_FALSE(src->read(f));
}

TEST(Capture, FolderErrorsNameTheFileAndField) {
    const std::string dir = fixtures::scratch("capture-folder-bad");
    EXPECT_NE(error_of([&] { open_folder(dir); }).find("no frames.json"), std::string::npos);
    write_json_file({{"frames", {{{"file", "a.png"}, {"timestamp_s", 0}}}}}, dir + "/frames.json");
    const std::string msg = error_of([&] { open_folder(dir); });
    EXPECT_NE(msg.find("frames.json: frames[0]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("exposure_s"), std::string::npos) << msg;
    write_json_file({{"frames", {{{"file", "missing.png"}, {"timestamp_s", 0}, {"exposure_s", 0.01}}}}}, dir + "/frames.json");
    auto src = open_folder(dir);
    Frame f;
    EXPECT_NE(error_of([&] { src->read(f); }).find("missing.png"), std::string::npos);
}

TEST(Capture, FolderOfPhoneJpegsTakesExposureAndGainFromExif) {
    const std::string dir = fixtures::scratch("capture-folder-exif");
    for (int i = 0; i < 2; ++i) {
        PhotoMetadata m;
        m.exposure_s = i ? 1.0 / 60 : 1.0 / 1000;
        m.iso = i ? 400 : 50;
        write_jpeg(dir + "/IMG_" + std::to_string(i) + ".jpg", cv::Mat(24, 32, CV_8UC3, cv::Scalar(200, 100, 50)), 85, m);
    }
    write_json_file({{"frames", {{{"file", "IMG_0.jpg"}, {"timestamp_s", 0}}, {{"file", "IMG_1.jpg"}, {"timestamp_s", 0.1}, {"gain", 3}}}}},
                    dir + "/frames.json");
    auto src = open_folder(dir);
    Frame f;
    ASSERT_TRUE(src->read(f));
    EXPECT_DOUBLE_EQ(f.exposure_s, 1.0 / 1000);
    EXPECT_DOUBLE_EQ(f.gain, 0.5);
    EXPECT_EQ(f.image.type(), CV_8UC3);
    EXPECT_NEAR(f.image.at<cv::Vec3b>(10, 10)[0], 200, 3);  // RGB order, JPEG within 3 codes
    ASSERT_TRUE(src->read(f));
    EXPECT_DOUBLE_EQ(f.exposure_s, 1.0 / 60);
    EXPECT_DOUBLE_EQ(f.gain, 3.0);  // frames.json's gain wins over ISO 400
}

TEST(Capture, VideoFileGivesRgbFramesWithTimestamps) {
    const std::string path = fixtures::scratch("capture-video") + "/clip.avi";
    {
        cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(64, 48));
        ASSERT_TRUE(w.isOpened());
        for (int i = 0; i < 5; ++i) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(255, 0, 0)));  // BGR: blue
    }
    auto src = open_source(path, SourceSpecOptions{{}, 0.004, {}});
    Frame f;
    int n = 0;
    while (src->read(f)) {
        EXPECT_EQ(f.index, n);
        // Frame k is shown at k / fps (MJPEG: +-1 ms of rounding).
        EXPECT_NEAR(f.timestamp_s, n / 10.0, 1e-3);
        EXPECT_DOUBLE_EQ(f.exposure_s, 0.004);
        const cv::Vec3b p = f.image.at<cv::Vec3b>(24, 32);
        EXPECT_GT(p[2], 240);  // RGB order: blue is the last channel (JPEG: a few codes off)
        EXPECT_LT(p[0], 15);
        ++n;
    }
    EXPECT_EQ(n, 5);
}

TEST(Capture, SpecErrorsAreClear) {
    register_studio_source();
    EXPECT_NE(error_of([] { open_source("camera:97", {}); }).find("camera:97: no such device"), std::string::npos);
    EXPECT_NE(error_of([] { open_source("camera:x", {}); }).find("device number"), std::string::npos);
    EXPECT_NE(error_of([] { open_source("studio:nosuch", {}); }).find("no such HDRI"), std::string::npos);
    EXPECT_NE(error_of([] { open_source("/nonexistent/dir", {}); }).find("no such folder or file"), std::string::npos);
    EXPECT_NE(error_of([] { open_source("", {}); }).find("empty"), std::string::npos);
    const std::string junk = fixtures::scratch("capture-junk") + "/junk.mp4";
    { std::ofstream(junk) << "not a video"; }
    EXPECT_NE(error_of([&] { open_source(junk, {}); }).find("cannot open this video"), std::string::npos);
}

// Capture knows no scheme but camera:N; one registered from outside gets the spec and the
// part after the colon, and the error for an unknown source lists what is registered.
TEST(Capture, RegisteredSchemeOpensItsSources) {
    std::string seen_spec, seen_argument;
    register_source_scheme("testscheme", [&](const std::string& spec, const std::string& argument, const SourceSpecOptions&) {
        seen_spec = spec;
        seen_argument = argument;
        return open_folder("/nonexistent/testscheme-folder");
    });
    EXPECT_NE(error_of([] { open_source("testscheme:abc", {}); }).find("testscheme-folder"), std::string::npos);
    EXPECT_EQ(seen_spec, "testscheme:abc");
    EXPECT_EQ(seen_argument, "abc");
    const std::string unknown = error_of([] { open_source("otherscheme:abc", {}); });
    EXPECT_NE(unknown.find("no such folder or file"), std::string::npos) << unknown;
    EXPECT_NE(unknown.find("testscheme:"), std::string::npos) << unknown;
    EXPECT_NE(error_of([] { register_source_scheme("a:b", nullptr); }).find("not a scheme name"), std::string::npos);
}

TEST(Capture, StudioSpecFilmsAnOrbitWithTruth) {
    register_studio_source();
    StudioSourceSpec studio;
    studio.camera = CameraModel::pinhole_from_fov(96, 72, 60);
    studio.studio.orbit.frame_count = 2;
    SourceSpecOptions o;
    o.scheme_options["studio"] = studio;
    auto src = open_source("studio:forest", o);
    EXPECT_TRUE(src->live());
    Frame a, b, c;
    ASSERT_TRUE(src->read(a));
    ASSERT_TRUE(src->read(b));
    EXPECT_FALSE(src->read(c));
    ASSERT_TRUE(a.truth_T_cm && b.truth_T_cm);
    EXPECT_GT(cv::norm(a.truth_T_cm->t - b.truth_T_cm->t), 1e-3);  // the camera moves
    EXPECT_GT(a.exposure_s, 0);
    EXPECT_EQ(a.image.size(), cv::Size(96, 72));
}

TEST(Capture, ThreadedLiveSourceKeepsTheNewestFrame) {
    StudioSourceOptions so;
    so.orbit.frame_count = 8;
    so.loop = true;
    ThreadedSource src(open_studio(small_studio(), so));
    Frame f;
    int64_t last = -1, skipped = 0;
    for (int i = 0; i < 6; ++i) {
        ASSERT_TRUE(src.read(f));
        EXPECT_GT(f.index, last);  // always newer
        skipped += f.index - last - 1;
        last = f.index;
        // A slow reader: it waits until the source has overwritten a frame unread, however
        // long the studio takes to render one on a loaded machine (bounded: 30 s).
        const int64_t before = src.dropped();
        for (int w = 0; w < 3000 && src.dropped() == before; ++w)
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    // Each gap in the indices is a frame that was overwritten unread.
    EXPECT_GT(src.dropped(), 0);
    src.stop();
    // Every skipped index was counted (more may drop after the last read).
    EXPECT_GE(src.dropped(), skipped);
    EXPECT_GT(skipped, 0);
}

TEST(Capture, ThreadedFileSourceLosesNothingAndStopsCleanly) {
    const auto studio = small_studio();
    const std::string dir = fixtures::scratch("capture-threaded");
    SequenceOptions s;
    s.frame_count = 4;
    s.truth_env_height = 16;
    write_sequence(*studio, s, dir, nullptr);
    {
        ThreadedSource src(open_folder(dir));
        Frame f;
        for (int i = 0; i < 4; ++i) {
            ASSERT_TRUE(src.read(f));
            EXPECT_EQ(f.index, i);
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        EXPECT_FALSE(src.read(f));
        EXPECT_EQ(src.dropped(), 0);
    }
    // Stopping while the capture thread waits for a reader must not hang.
    ThreadedSource early(open_folder(dir));
    Frame f;
    ASSERT_TRUE(early.read(f));
    early.stop();
}

TEST(Capture, ThreadedSourceHandsOnTheCaptureThreadsError) {
    // The second frame's file is missing: the first frame arrives, then the error, on the
    // reader's thread, naming the file.
    const auto studio = small_studio();
    const std::string dir = fixtures::scratch("capture-threaded-error");
    SequenceOptions s;
    s.frame_count = 2;
    s.truth_env_height = 16;
    write_sequence(*studio, s, dir, nullptr);
    fs::remove(fs::path(dir) / "frame_00001.jpg");
    ThreadedSource src(open_folder(dir));
    Frame f;
    ASSERT_TRUE(src.read(f));
    EXPECT_NE(error_of([&] { src.read(f); }).find("frame_00001.jpg"), std::string::npos);
}
