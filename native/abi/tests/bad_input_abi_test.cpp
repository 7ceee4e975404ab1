// The bad-input catalogue (docs/reliability.md#bad-input): every kind of broken file the
// loaders meet, through the C ABI as a user calls it. Each case must give its status (never
// PT_OK, never a crash or a hang), a message naming the file and, where there is one, the
// field, and leave the output handle NULL. Also: unwritable outputs and a full disk (a file
// size limit) leave the previous output intact and no temporary behind.
#include "probetool/probetool.h"

#include "abi_fixtures.hpp"
#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <sys/resource.h>
#include <vector>

namespace fs = std::filesystem;

namespace {

void write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::vector<char> read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::vector<char>& bytes) {
    std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

uint32_t crc32(const unsigned char* p, size_t n) {
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return ~c;
}

// A PNG whose IHDR claims width x height (valid CRC) and holds no image data.
std::vector<char> png_header(uint32_t width, uint32_t height) {
    std::vector<unsigned char> b = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
    for (uint32_t v : {width, height})
        for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<unsigned char>(v >> s));
    for (unsigned char v : {8, 2, 0, 0, 0}) b.push_back(v);  // 8-bit RGB, deflate, no interlace
    const uint32_t crc = crc32(b.data() + 12, 17);
    for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<unsigned char>(crc >> s));
    return std::vector<char>(b.begin(), b.end());
}

pt_image* u8_image(int w, int h) {
    pt_image* img = nullptr;
    EXPECT_EQ(pt_image_create(w, h, 3, PT_PIXEL_U8, &img), PT_OK);
    std::vector<uint8_t> px(static_cast<size_t>(w) * h * 3);
    for (size_t i = 0; i < px.size(); ++i) px[i] = static_cast<uint8_t>((i * 37) % 251);
    EXPECT_EQ(pt_image_write_pixels(img, px.data(), px.size()), PT_OK);
    return img;
}

pt_image* f32_image(int w, int h, float value) {
    pt_image* img = nullptr;
    EXPECT_EQ(pt_image_create(w, h, 3, PT_PIXEL_F32, &img), PT_OK);
    std::vector<float> px(static_cast<size_t>(w) * h * 3);
    for (size_t i = 0; i < px.size(); ++i) px[i] = value + 0.001f * static_cast<float>(i % 97);
    EXPECT_EQ(pt_image_write_pixels(img, px.data(), px.size() * sizeof(float)), PT_OK);
    return img;
}

// What one bad input must produce.
struct Expect {
    pt_status status;
    std::vector<std::string> message_has;  // substrings: the file, the field
};

void expect_refused(const char* what, pt_status got, const Expect& e) {
    const std::string message = pt_last_error();
    EXPECT_EQ(got, e.status) << what << ": " << message;
    for (const std::string& s : e.message_has) EXPECT_NE(message.find(s), std::string::npos) << what << ": \"" << message << "\" lacks \"" << s << "\"";
}

// pt_image_load of `path`: refused as `e`, the out handle left NULL.
void image_load_refused(const char* what, const std::string& path, const Expect& e) {
    pt_image* out = nullptr;
    expect_refused(what, pt_image_load(path.c_str(), nullptr, &out), e);
    EXPECT_EQ(out, nullptr) << what;
    pt_image_destroy(out);
}

class BadInput : public ::testing::Test {
protected:
    void SetUp() override {
        dir = pt::fixtures::scratch(std::string("abi-bad-input-") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
        pt_image* img = u8_image(64, 48);
        ASSERT_EQ(pt_image_save(img, (dir + "/good.png").c_str(), 0), PT_OK) << pt_last_error();
        ASSERT_EQ(pt_photo_write_jpeg(img, (dir + "/good.jpg").c_str(), 90, nullptr), PT_OK) << pt_last_error();
        pt_image_destroy(img);
        pt_image* hdr = f32_image(64, 32, 0.5f);
        ASSERT_EQ(pt_image_save(hdr, (dir + "/good.exr").c_str(), 0), PT_OK) << pt_last_error();
        pt_image_destroy(hdr);
    }
    std::string dir;
};

}  // namespace

TEST_F(BadInput, ImageFiles) {
    image_load_refused("missing", dir + "/missing.png", {PT_ERROR_IO, {"missing.png"}});
    write_text(dir + "/empty.png", "");
    image_load_refused("empty", dir + "/empty.png", {PT_ERROR_FORMAT, {"empty.png", "empty"}});
    for (const char* name : {"good.png", "good.jpg", "good.exr"}) {
        const std::vector<char> bytes = read_bytes(dir + "/" + name);
        const std::string cut = dir + "/truncated_" + name;
        write_bytes(cut, std::vector<char>(bytes.begin(), bytes.begin() + static_cast<long>(bytes.size() / 2)));
        pt_image* out = nullptr;
        const pt_status s = pt_image_load(cut.c_str(), nullptr, &out);
        EXPECT_TRUE(s == PT_ERROR_FORMAT || s == PT_ERROR_IO) << name << ": " << pt_last_error();
        EXPECT_NE(std::string(pt_last_error()).find("truncated_"), std::string::npos) << pt_last_error();
        EXPECT_EQ(out, nullptr);
        // A flipped byte in the middle: refused, or decoded to an image of the right size; never a crash.
        std::vector<char> flipped = bytes;
        for (size_t i = bytes.size() / 3; i < bytes.size() / 3 + 16 && i < flipped.size(); ++i) flipped[i] = static_cast<char>(~flipped[i]);
        const std::string bad = dir + "/flipped_" + name;
        write_bytes(bad, flipped);
        pt_image* decoded = nullptr;
        if (pt_image_load(bad.c_str(), nullptr, &decoded) == PT_OK) {
            pt_image_info info{};
            ASSERT_EQ(pt_image_get_info(decoded, &info), PT_OK);
            EXPECT_EQ(info.width, 64) << name;
        } else {
            EXPECT_NE(std::string(pt_last_error()).find("flipped_"), std::string::npos) << pt_last_error();
            EXPECT_EQ(decoded, nullptr);
        }
        pt_image_destroy(decoded);
    }
    // 100,000 x 100,000: refused from the header, before any pixel buffer is allocated.
    write_bytes(dir + "/huge.png", png_header(100000, 100000));
    image_load_refused("huge header", dir + "/huge.png", {PT_ERROR_FORMAT, {"huge.png", "100000"}});
    pt_photo_info info{};
    info.struct_size = sizeof info;
    expect_refused("huge header info", pt_photo_info_read((dir + "/huge.png").c_str(), nullptr, &info), {PT_ERROR_FORMAT, {"huge.png"}});
    // Wrong type: a PNG named .jpg; text named .exr and .png; a folder.
    fs::copy_file(dir + "/good.png", dir + "/png_named.jpg");
    image_load_refused("png named jpg", dir + "/png_named.jpg", {PT_ERROR_FORMAT, {"png_named.jpg", "PNG", "JPEG"}});
    write_text(dir + "/text.exr", "this is not an OpenEXR file\n");
    {
        pt_image* out = nullptr;
        const pt_status s = pt_image_load((dir + "/text.exr").c_str(), nullptr, &out);
        EXPECT_TRUE(s == PT_ERROR_FORMAT || s == PT_ERROR_IO) << pt_last_error();
        EXPECT_NE(std::string(pt_last_error()).find("text.exr"), std::string::npos) << pt_last_error();
        EXPECT_EQ(out, nullptr);
    }
    write_text(dir + "/text.png", "this is not a PNG\n");
    image_load_refused("text named png", dir + "/text.png", {PT_ERROR_FORMAT, {"text.png"}});
    fs::create_directories(dir + "/folder.png");
    image_load_refused("folder", dir + "/folder.png", {PT_ERROR_IO, {"folder.png", "folder"}});
}

TEST_F(BadInput, NanAndInfPixels) {
    // (NaN and Inf read from an EXR are made finite and counted: imageio's LoadReport tests.)
    pt_image* img = f32_image(8, 4, 1.0f);
    std::vector<float> px(8 * 4 * 3, 1.0f);
    ASSERT_EQ(pt_image_read_pixels(img, px.data(), px.size() * sizeof(float)), PT_OK);
    // Out: saving NaN is refused naming the pixel, and the previous file stays.
    px[0] = std::nanf("");
    ASSERT_EQ(pt_image_write_pixels(img, px.data(), px.size() * sizeof(float)), PT_OK);
    const std::vector<char> before = read_bytes(dir + "/good.exr");
    expect_refused("NaN pixel saved", pt_image_save(img, (dir + "/good.exr").c_str(), 1), {PT_ERROR_INVALID_ARGUMENT, {"good.exr", "pixel (0,0)"}});
    EXPECT_EQ(read_bytes(dir + "/good.exr"), before);
    pt_image_destroy(img);
}

TEST_F(BadInput, JsonFiles) {
    pt_rig rig;
    pt_rig_defaults(&rig);
    const pt_rig untouched = rig;
    auto rig_refused = [&](const char* what, const std::string& text, const Expect& e) {
        write_text(dir + "/rig.json", text);
        pt_rig out = untouched;
        expect_refused(what, pt_rig_load((dir + "/rig.json").c_str(), &out), e);
        EXPECT_EQ(std::memcmp(&out, &untouched, sizeof out), 0) << what << ": the output was written on error";
    };
    rig_refused("empty", "", {PT_ERROR_FORMAT, {"rig.json"}});
    rig_refused("truncated", R"({"marker": {"family": "tag36h11", "id": 0, "size)", {PT_ERROR_FORMAT, {"rig.json", "JSON"}});
    rig_refused("not an object", "[1, 2, 3]", {PT_ERROR_FORMAT, {"rig.json", "marker"}});
    rig_refused("wrong type", R"({"marker": {"family": "tag36h11", "id": "zero", "size_m": 0.1}, "sphere": {"center_m": [0.12, 0, 0.05], "radius_m": 0.03}})",
                {PT_ERROR_FORMAT, {"rig.json", "marker.id"}});
    rig_refused("wrong size", R"({"marker": {"family": "tag36h11", "id": 0, "size_m": 0.1}, "sphere": {"center_m": [0.12, 0], "radius_m": 0.03}})",
                {PT_ERROR_FORMAT, {"rig.json", "sphere.center_m"}});
    rig_refused("Inf", R"({"marker": {"family": "tag36h11", "id": 0, "size_m": 1e999}, "sphere": {"center_m": [0.12, 0, 0.05], "radius_m": 0.03}})",
                {PT_ERROR_FORMAT, {"rig.json", "overflow"}});  // 1e999 is no double: refused by the parser
    rig_refused("negative radius", R"({"marker": {"family": "tag36h11", "id": 0, "size_m": 0.1}, "sphere": {"center_m": [0.12, 0, 0.05], "radius_m": -0.03}})",
                {PT_ERROR_FORMAT, {"rig.json", "sphere.radius_m"}});
    // A family libapriltag does not have: rig.json itself is well formed (the family is a
    // string), so it loads; whatever needs the family (tracker, probe) refuses it by name.
    write_text(dir + "/rig.json", R"({"marker": {"family": "tag99h99", "id": 0, "size_m": 0.1}, "sphere": {"center_m": [0.12, 0, 0.05], "radius_m": 0.03}})");
    {
        pt_rig wrong_family = untouched;
        ASSERT_EQ(pt_rig_load((dir + "/rig.json").c_str(), &wrong_family), PT_OK) << pt_last_error();
        pt_camera* cam = pt::fixtures::abi_camera("LENSMODEL_PINHOLE", {100, 100, 79.5, 59.5}, 160, 120);
        pt_probe* probe = nullptr;
        expect_refused("wrong tag family", pt_probe_create(cam, &wrong_family, nullptr, &probe),
                       {PT_ERROR_INVALID_ARGUMENT, {"marker.family", "tag99h99", "tag36h11"}});
        EXPECT_EQ(probe, nullptr);
        pt_camera_destroy(cam);
    }
    {
        pt_rig out = untouched;
        expect_refused("missing file", pt_rig_load((dir + "/no_rig.json").c_str(), &out), {PT_ERROR_IO, {"no_rig.json"}});
        EXPECT_EQ(std::memcmp(&out, &untouched, sizeof out), 0);
    }

    std::vector<float> linear(768, -7.0f);
    auto response_refused = [&](const char* what, const std::string& text, const Expect& e) {
        write_text(dir + "/response.json", text);
        expect_refused(what, pt_hdr_response_load((dir + "/response.json").c_str(), linear.data(), linear.size()), e);
        EXPECT_EQ(linear[0], -7.0f) << what << ": the output was written on error";
    };
    response_refused("short table", R"({"format": "probetool.response", "kind": "table", "linear": [[0, 1], [0, 1], [0, 1]]})",
                     {PT_ERROR_FORMAT, {"response.json", "linear"}});
    response_refused("unknown kind", R"({"kind": "cubic"})", {PT_ERROR_FORMAT, {"response.json", "kind"}});
    response_refused("wrong format", R"({"format": "something.else", "kind": "srgb"})", {PT_ERROR_FORMAT, {"response.json", "format"}});

    pt_pose_entry entries[2];
    std::memset(entries, 0x5A, sizeof entries);
    size_t count = 12345;
    write_text(dir + "/poses.json", R"({"poses": [{"R_cm": [1,0,0,0,1,0,0,0], "t_cm_m": [0,0,1]}]})");
    expect_refused("poses R_cm of 8", pt_poses_load((dir + "/poses.json").c_str(), entries, 2, &count), {PT_ERROR_FORMAT, {"poses.json", "R_cm"}});
    EXPECT_EQ(count, 12345u);
    EXPECT_EQ(reinterpret_cast<const unsigned char*>(entries)[0], 0x5A);

    write_text(dir + "/camera.cameramodel", "{ 'lensmodel': 'LENSMODEL_PINHOLE', 'intrinsics': [ 500, 500, 320, ");
    pt_camera* camera = nullptr;
    expect_refused("broken cameramodel", pt_camera_load((dir + "/camera.cameramodel").c_str(), &camera), {PT_ERROR_FORMAT, {"camera.cameramodel"}});
    EXPECT_EQ(camera, nullptr);
    write_text(dir + "/camera2.cameramodel", "{ 'lensmodel': 'LENSMODEL_PINHOLE', 'intrinsics': [ 500, 500, 320 ], 'imagersize': [640, 480] }\n");
    expect_refused("cameramodel with 3 intrinsics", pt_camera_load((dir + "/camera2.cameramodel").c_str(), &camera), {PT_ERROR_FORMAT, {"camera2.cameramodel"}});
    EXPECT_EQ(camera, nullptr);
}

TEST_F(BadInput, FrameFolders) {
    pt_source* source = nullptr;
    const std::string frames = dir + "/frames";
    fs::create_directories(frames);
    expect_refused("no frames.json", pt_source_open(frames.c_str(), nullptr, &source), {PT_ERROR_NOT_FOUND, {"frames.json"}});
    EXPECT_EQ(source, nullptr);
    write_text(frames + "/frames.json", R"({"frames": [{"file": "a.png", "exposure_s": "fast", "timestamp_s": 0}]})");
    fs::copy_file(dir + "/good.png", frames + "/a.png");
    pt_status s = pt_source_open(frames.c_str(), nullptr, &source);
    if (s == PT_OK) {  // the folder source may check entries when it reads them
        pt_image* frame = nullptr;
        pt_frame_info info{};
        info.struct_size = sizeof info;
        s = pt_source_read(source, &frame, &info);
        EXPECT_EQ(frame, nullptr);
        pt_source_close(source);
    } else {
        EXPECT_EQ(source, nullptr);
    }
    EXPECT_EQ(s, PT_ERROR_FORMAT) << pt_last_error();
    EXPECT_NE(std::string(pt_last_error()).find("exposure_s"), std::string::npos) << pt_last_error();
    // A frame naming a file that is not there.
    write_text(frames + "/frames.json", R"({"frames": [{"file": "a.png", "exposure_s": 0.01, "timestamp_s": 0}, {"file": "gone.png", "exposure_s": 0.02, "timestamp_s": 0.1}]})");
    ASSERT_EQ(pt_source_open(frames.c_str(), nullptr, &source), PT_OK) << pt_last_error();
    pt_image* frame = nullptr;
    pt_frame_info info{};
    info.struct_size = sizeof info;
    ASSERT_EQ(pt_source_read(source, &frame, &info), PT_OK) << pt_last_error();
    pt_image_destroy(frame);
    frame = nullptr;
    expect_refused("missing frame", pt_source_read(source, &frame, &info), {PT_ERROR_IO, {"gone.png"}});
    EXPECT_EQ(frame, nullptr);
    pt_source_close(source);
}

TEST_F(BadInput, UnwritableOutputs) {
    pt_image* img = u8_image(16, 12);
    expect_refused("missing folder", pt_image_save(img, (dir + "/no/such/folder/out.png").c_str(), 0), {PT_ERROR_IO, {"out.png"}});
    // A path through a regular file: no folder can be made there, whoever runs the test (root included).
    expect_refused("folder is a file", pt_image_save(img, (dir + "/good.png/out.png").c_str(), 0), {PT_ERROR_IO, {"out.png"}});
    expect_refused("json into missing folder", pt_rig_save(nullptr, (dir + "/x/rig.json").c_str()), {PT_ERROR_INVALID_ARGUMENT, {}});
    pt_rig rig;
    pt_rig_defaults(&rig);
    expect_refused("rig into missing folder", pt_rig_save(&rig, (dir + "/x/rig.json").c_str()), {PT_ERROR_IO, {"rig.json"}});
    pt_image_destroy(img);
}

// A full disk: a real one when PROBETOOL_FULL_DISK_DIR names an empty small tmpfs
// (scripts/check-full-disk.sh mounts 1 MiB there; the test fills it, so writes fail with
// ENOSPC), else a file-size limit (RLIMIT_FSIZE; SIGXFSZ ignored so the write fails with EFBIG
// instead of killing the process). Every writer fails with PT_ERROR_IO naming the file, the
// previous output is byte for byte as it was, and no temporary is left in the folder.
TEST_F(BadInput, FullDiskKeepsThePreviousOutputs) {
    const char* tmpfs = std::getenv("PROBETOOL_FULL_DISK_DIR");
    if (tmpfs) {
        for (const char* name : {"good.exr", "good.png", "good.jpg"}) write_bytes(std::string(tmpfs) + "/" + name, read_bytes(dir + "/" + name));
        dir = tmpfs;
    }
    pt_image* big_hdr = f32_image(512, 256, 3.0f);
    pt_image* big_png = u8_image(512, 256);
    pt_rig rig;
    pt_rig_defaults(&rig);
    ASSERT_EQ(pt_rig_save(&rig, (dir + "/rig.json").c_str()), PT_OK);
    const double sh9[27] = {1, 0.5, 0.25};
    ASSERT_EQ(pt_lighting_append_jsonl((dir + "/frames.jsonl").c_str(), 0.0, sh9, sh9, nullptr, 0), PT_OK) << pt_last_error();
    const auto before_exr = read_bytes(dir + "/good.exr"), before_png = read_bytes(dir + "/good.png"),
               before_jpg = read_bytes(dir + "/good.jpg"), before_rig = read_bytes(dir + "/rig.json"),
               before_jsonl = read_bytes(dir + "/frames.jsonl");

    struct rlimit saved {};
    ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
    void (*old_handler)(int) = std::signal(SIGXFSZ, SIG_IGN);
    const std::string filler = dir + "/filler";
    if (tmpfs) {
        // Fills what is left of the tmpfs, 4 KiB at a time, until the disk says no.
        std::FILE* f = std::fopen(filler.c_str(), "wb");
        ASSERT_NE(f, nullptr) << filler;
        const std::vector<char> block(4096, 'x');
        size_t filled = 0;
        while (std::fwrite(block.data(), 1, block.size(), f) == block.size() && std::fflush(f) == 0) filled += block.size();
        std::fclose(f);
        ASSERT_GT(filled, 0u) << "the tmpfs was full before the test";
        ASSERT_LT(filled, size_t(64) << 20) << dir << " does not fill up: not a small tmpfs";
    } else {
        struct rlimit small = saved;
        small.rlim_cur = static_cast<rlim_t>(before_jsonl.size() + 200);  // every good file here is larger than this
        ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
    }
    const pt_status exr = pt_image_save(big_hdr, (dir + "/good.exr").c_str(), 1);
    const std::string exr_message = pt_last_error();
    const pt_status png = pt_image_save(big_png, (dir + "/good.png").c_str(), 0);
    const std::string png_message = pt_last_error();
    const pt_status jpg = pt_photo_write_jpeg(big_png, (dir + "/good.jpg").c_str(), 100, nullptr);
    const std::string jpg_message = pt_last_error();
    pt_status jsonl = PT_OK;
    for (int i = 0; i < 20 && jsonl == PT_OK; ++i)  // appends until the limit is reached
        jsonl = pt_lighting_append_jsonl((dir + "/frames.jsonl").c_str(), 1.0 + i, sh9, sh9, nullptr, 0);
    const std::string jsonl_message = pt_last_error();
    setrlimit(RLIMIT_FSIZE, &saved);
    std::signal(SIGXFSZ, old_handler);
    if (tmpfs) fs::remove(filler);

    EXPECT_EQ(exr, PT_ERROR_IO) << exr_message;
    EXPECT_NE(exr_message.find("good.exr"), std::string::npos) << exr_message;
    EXPECT_EQ(exr_message.find(".tmp-"), std::string::npos) << "the message names the temporary: " << exr_message;
    EXPECT_EQ(png, PT_ERROR_IO) << png_message;
    EXPECT_NE(png_message.find("good.png"), std::string::npos) << png_message;
    EXPECT_EQ(jpg, PT_ERROR_IO) << jpg_message;
    EXPECT_NE(jpg_message.find("good.jpg"), std::string::npos) << jpg_message;
    EXPECT_EQ(jsonl, PT_ERROR_IO) << jsonl_message;
    EXPECT_NE(jsonl_message.find("frames.jsonl"), std::string::npos) << jsonl_message;
    EXPECT_EQ(read_bytes(dir + "/good.exr"), before_exr);
    EXPECT_EQ(read_bytes(dir + "/good.png"), before_png);
    EXPECT_EQ(read_bytes(dir + "/good.jpg"), before_jpg);
    EXPECT_EQ(read_bytes(dir + "/rig.json"), before_rig);
    // The log holds whole lines only: what was there plus the appends that fitted.
    const auto after_jsonl = read_bytes(dir + "/frames.jsonl");
    ASSERT_GE(after_jsonl.size(), before_jsonl.size());
    EXPECT_TRUE(std::equal(before_jsonl.begin(), before_jsonl.end(), after_jsonl.begin()));
    EXPECT_EQ(after_jsonl.back(), '\n');
    for (const auto& entry : fs::directory_iterator(dir))
        EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << "left behind: " << entry.path();
    // Still readable.
    pt_image* back = nullptr;
    EXPECT_EQ(pt_image_load((dir + "/good.exr").c_str(), nullptr, &back), PT_OK) << pt_last_error();
    pt_image_destroy(back);
    pt_image_destroy(big_hdr);
    pt_image_destroy(big_png);
}
