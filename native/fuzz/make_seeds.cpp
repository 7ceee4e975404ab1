// Writes the fuzz targets' seed corpora: one or two small valid files per format, made by the
// project's own writers so the seeds track the formats. Usage: make_fuzz_seeds CORPUS_DIR
#include "camera/camera_model.hpp"
#include "core/json.hpp"
#include "core/rig.hpp"
#include "hdr/hdr.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"
#include "lighting/lighting_json.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace {
std::string in(const fs::path& root, const std::string& target, const std::string& file) {
    fs::create_directories(root / target);
    return (root / target / file).string();
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// A small image with structure (a gradient and a block) so the codecs' paths are exercised.
cv::Mat pattern8(int width, int height) {
    cv::Mat m(height, width, CV_8UC3);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) m.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(x * 17), uchar(y * 29), uchar((x ^ y) * 11));
    return m;
}
}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: make_fuzz_seeds CORPUS_DIR\n");
        return 2;
    }
    const fs::path root = argv[1];
    pt::save_rig(pt::Rig{}, in(root, "fuzz_rig_json", "rig.json"));

    pt::Response table;
    table.kind = pt::Response::Kind::Table;
    for (int c = 0; c < 3; ++c)
        for (int code = 0; code < 256; ++code) table.table[c][code] = static_cast<float>(pt::Response{}.to_linear(code / 255.0));
    pt::save_response(table, in(root, "fuzz_response_json", "table.json"));
    pt::save_response(pt::Response{}, in(root, "fuzz_response_json", "srgb.json"));

    pt::LightingFrame lighting;
    lighting.sh9[0] = cv::Vec3d(0.5, 0.4, 0.3);
    pt::Light sun;
    sun.id = 1;
    sun.direction = pt::Vec3(0.3, 0.2, 0.93);
    sun.rgb = cv::Vec3d(5, 4, 3);
    sun.solid_angle_sr = 0.01;
    sun.confidence = 0.9;
    lighting.lights.push_back(sun);
    pt::write_lighting_json(lighting, in(root, "fuzz_lighting_json", "lighting.json"));

    write_text(in(root, "fuzz_poses_json", "poses.json"),
               R"({"poses": [{"file": "frame_0000.png", "R_cm": [1,0,0,0,1,0,0,0,1], "t_cm_m": [0.01,0.02,0.5]},)"
               R"( {"R_cm": [0,-1,0,1,0,0,0,0,1], "t_cm_m": [0,0,1]}]})"
               "\n");

    pt::CameraModel::pinhole_from_fov(64, 48, 60).save(in(root, "fuzz_cameramodel", "pinhole.cameramodel"));
    pt::CameraModel("LENSMODEL_OPENCV8", {50, 51, 32, 24, 0.01, -0.02, 0.001, 0.002, 0.0, 0.0, 0.0, 0.0}, 64, 48)
        .save(in(root, "fuzz_cameramodel", "opencv8.cameramodel"));

    write_text(in(root, "fuzz_frames_json", "frames.json"),
               R"({"frames": [{"file": "a.png", "exposure_s": 0.01, "gain": 1}, {"file": "b.png", "exposure_s": 0.04}],)"
               R"( "response": {"kind": "srgb"}})"
               "\n");
    write_text(in(root, "fuzz_frames_json", "minimal.json"), R"({"frames": [{"file": "b.png", "exposure_s": 0.5}]})" "\n");

    cv::Mat hdr(6, 8, CV_32FC3);
    for (int y = 0; y < hdr.rows; ++y)
        for (int x = 0; x < hdr.cols; ++x) hdr.at<cv::Vec3f>(y, x) = cv::Vec3f(0.1f * x, 2.0f * y, 100.0f);
    pt::save_image(hdr, in(root, "fuzz_exr", "half.exr"));
    pt::save_image(hdr, in(root, "fuzz_exr", "float.exr"), true, {{"probetool.note", "seed"}});
    pt::save_image(pattern8(8, 6), in(root, "fuzz_png", "rgb.png"));
    {
        cv::Mat rgba;
        cv::cvtColor(pattern8(8, 6), rgba, cv::COLOR_RGB2RGBA);
        pt::save_image(rgba, in(root, "fuzz_png", "rgba.png"));
    }
    pt::PhotoMetadata exif;
    exif.exposure_s = 1.0 / 125;
    exif.iso = 200;
    exif.f_number = 2.8;
    exif.focal_length_mm = 4.2;
    exif.make = "ProbeTool";
    exif.model = "seed";
    exif.orientation = 6;
    pt::write_jpeg(in(root, "fuzz_jpeg", "exif.jpg"), pattern8(16, 8), 90, exif);
    pt::write_jpeg(in(root, "fuzz_jpeg", "plain.jpg"), pattern8(8, 8), 50);
    cv::imwrite(in(root, "fuzz_tiff", "rgb8.tif"), pattern8(8, 6));
    {
        cv::Mat sixteen;
        pattern8(8, 6).convertTo(sixteen, CV_16UC3, 257);
        cv::imwrite(in(root, "fuzz_tiff", "rgb16.tif"), sixteen);
    }
    cv::Mat linear16;
    pattern8(22, 22).convertTo(linear16, CV_16UC3, 257);
    pt::write_dng(in(root, "fuzz_dng", "linear.dng"), linear16, exif, pt::DngLayout::LinearRaw);
    pt::write_dng(in(root, "fuzz_dng", "bayer.dng"), linear16, exif, pt::DngLayout::BayerRggb);
    {
        cv::Mat bgr;
        cv::cvtColor(hdr, bgr, cv::COLOR_RGB2BGR);
        cv::imwrite(in(root, "fuzz_hdr", "env.hdr"), bgr);
    }
    std::printf("seeds written under %s\n", root.string().c_str());
    return 0;
}
