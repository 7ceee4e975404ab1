// Photographs: every format, every metadata field, every refusal.
#include "core/error.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"
#include "fixtures.hpp"

#include <exiv2/exiv2.hpp>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <tiffio.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <jpeglib.h>

using namespace pt;
namespace fs = std::filesystem;

namespace {

// A smooth colour ramp with some texture: every channel differs, so a swapped R/B shows.
cv::Mat test_rgb8(int w, int h) {
    cv::Mat img(h, w, CV_8UC3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            img.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(40 + 180 * x / w), static_cast<uint8_t>(30 + 150 * y / h),
                                                static_cast<uint8_t>(200 - 100 * x / w));
    return img;
}

PhotoMetadata full_metadata() {
    PhotoMetadata m;
    m.exposure_s = 1.0 / 250;
    m.iso = 400;
    m.f_number = 2.8;
    m.focal_length_mm = 4.25;
    m.focal_length_35mm = 26;
    m.make = "ProbeTool";
    m.model = "Studio Phone";
    m.orientation = 1;
    m.sensor_width_mm = 6.4;
    m.sensor_height_mm = 4.8;
    return m;
}

std::vector<char> bytes_of(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_raw_bytes(const std::string& path, const std::vector<char>& b) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
}

// The pt::Error read_photo throws for `path`, checked to name the file and say `what`.
void expect_refused(const std::string& path, const std::string& what, Status status = Status::Format) {
    try {
        read_photo(path);
        ADD_FAILURE() << path << ": read although it should be refused (" << what << ")";
    } catch (const Error& e) {
        const std::string msg = e.what();
        EXPECT_EQ(e.status(), status) << msg;
        EXPECT_NE(msg.find(path), std::string::npos) << "the message must name the file: " << msg;
        EXPECT_NE(msg.find(what), std::string::npos) << "the message must say \"" << what << "\": " << msg;
    }
}

// Adds EXIF to an existing PNG or TIFF through exiv2, as a photo editor would.
void add_exif(const std::string& path, const PhotoMetadata& m) {
    auto image = Exiv2::ImageFactory::open(path);
    image->readMetadata();
    Exiv2::ExifData exif;
    exif["Exif.Photo.ExposureTime"] = Exiv2::URational(1, 60);
    exif["Exif.Photo.ISOSpeedRatings"] = static_cast<uint16_t>(*m.iso);
    exif["Exif.Photo.FNumber"] = Exiv2::URational(56, 10);
    exif["Exif.Photo.FocalLength"] = Exiv2::URational(50, 1);
    exif["Exif.Photo.FocalLengthIn35mmFilm"] = static_cast<uint16_t>(75);
    exif["Exif.Image.Make"] = *m.make;
    exif["Exif.Image.Model"] = *m.model;
    image->setExifData(exif);
    image->writeMetadata();
}

}  // namespace

TEST(Photo, JpegCarriesEveryExifFieldThroughWriteAndRead) {
    const std::string path = fixtures::scratch("photo-jpeg") + "/phone.jpg";
    const cv::Mat img = test_rgb8(64, 48);
    write_jpeg(path, img, 92, full_metadata());
    const Photo p = read_photo(path);
    EXPECT_EQ(p.info.format, PhotoFormat::Jpeg);
    EXPECT_EQ(p.image.type(), CV_8UC3);
    ASSERT_EQ(p.image.size(), img.size());
    EXPECT_FALSE(p.info.linear);
    // Quality 92 on a smooth ramp: within 3 codes on average (JPEG's loss, measured ~1).
    cv::Mat diff;
    cv::absdiff(p.image, img, diff);
    EXPECT_LT(cv::mean(diff.reshape(1))[0], 3.0);
    const PhotoMetadata& m = p.info.metadata;
    EXPECT_TRUE(m.metadata_error.empty()) << m.metadata_error;
    ASSERT_TRUE(m.exposure_s && m.iso && m.gain && m.f_number && m.focal_length_mm && m.focal_length_35mm);
    EXPECT_DOUBLE_EQ(*m.exposure_s, 1.0 / 250);  // written as the rational 1/250
    EXPECT_DOUBLE_EQ(*m.iso, 400);
    EXPECT_DOUBLE_EQ(*m.gain, 4.0);
    EXPECT_NEAR(*m.f_number, 2.8, 1e-9);
    EXPECT_NEAR(*m.focal_length_mm, 4.25, 1e-9);
    EXPECT_DOUBLE_EQ(*m.focal_length_35mm, 26);
    EXPECT_EQ(m.make.value_or(""), "ProbeTool");
    EXPECT_EQ(m.model.value_or(""), "Studio Phone");
    EXPECT_EQ(m.orientation.value_or(0), 1);
    // Sensor size through FocalPlaneX/YResolution (pixels per cm, rational to 1e-6).
    ASSERT_TRUE(m.sensor_width_mm && m.sensor_height_mm && m.focal_plane_px_per_mm_x);
    EXPECT_NEAR(*m.sensor_width_mm, 6.4, 1e-5);
    EXPECT_NEAR(*m.sensor_height_mm, 4.8, 1e-5);
    EXPECT_NEAR(*m.focal_plane_px_per_mm_x, 64 / 6.4, 1e-6);
}

TEST(Photo, ExposuresThatAreNotShutterFractionsRoundTrip) {
    const std::string dir = fixtures::scratch("photo-exposures");
    for (double t : {1.0 / 3, 0.0123456, 2.5, 30.0, 1.0 / 8000}) {
        PhotoMetadata m;
        m.exposure_s = t;
        m.gain = 1.5;  // no ISO: written as ISO 150
        const std::string path = dir + "/t.jpg";
        write_jpeg(path, test_rgb8(8, 8), 80, m);
        const PhotoMetadata back = read_photo_info(path).metadata;
        ASSERT_TRUE(back.exposure_s);
        EXPECT_NEAR(*back.exposure_s, t, 1e-9 * t) << t;  // a decimal fraction of 9 digits at worst
        EXPECT_DOUBLE_EQ(back.iso.value_or(0), 150);
        EXPECT_DOUBLE_EQ(back.gain.value_or(0), 1.5);
        EXPECT_FALSE(back.f_number);
    }
}

TEST(Photo, JpegWithoutExifHasNoFieldPresent) {
    const std::string path = fixtures::scratch("photo-noexif") + "/plain.jpg";
    cv::imwrite(path, test_rgb8(16, 16));
    const PhotoMetadata m = read_photo(path).info.metadata;
    EXPECT_FALSE(m.exposure_s || m.iso || m.gain || m.f_number || m.focal_length_mm || m.focal_length_35mm || m.make || m.model ||
                 m.orientation || m.sensor_width_mm || m.focal_plane_px_per_mm_x);
}

TEST(Photo, RealJpegsDecodeAsOpenCvDecodesThem) {
    // OpenCV's sample photos (grey chessboards and colour photos): the same libjpeg decode.
    std::vector<std::string> files = fixtures::opencv_chessboard_photos();
    files.push_back("/usr/share/doc/opencv-doc/examples/data/baboon.jpg");
    files.push_back("/usr/share/doc/opencv-doc/examples/data/fruits.jpg");
    for (const std::string& f : files) {
        const Photo p = read_photo(f);
        cv::Mat ref = cv::imread(f, cv::IMREAD_UNCHANGED);
        ASSERT_FALSE(ref.empty()) << f;
        if (ref.channels() == 3) cv::cvtColor(ref, ref, cv::COLOR_BGR2RGB);
        ASSERT_EQ(p.image.size(), ref.size()) << f;
        ASSERT_EQ(p.image.type(), ref.type()) << f;
        // libjpeg-turbo's decode can differ from OpenCV's by its IDCT choice: 1 code at most.
        cv::Mat diff;
        cv::absdiff(p.image, ref, diff);
        double worst;
        cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
        EXPECT_LE(worst, 1.0) << f;
        const PhotoInfo info = read_photo_info(f);
        EXPECT_EQ(info.width, ref.cols) << f;
        EXPECT_EQ(info.channels, ref.channels()) << f;
    }
}

TEST(Photo, RealPhonePhotoExif) {
    // A Motorola phone's photo in Debian's opencv-doc. The values are the file's EXIF as its
    // IFDs hold them (checked with a hand-written IFD dump, not with this reader).
    const std::string path = "/usr/share/doc/opencv-doc/examples/data/ela_modified.jpg";
    const PhotoInfo info = read_photo_info(path);
    EXPECT_EQ(info.width, 897);
    EXPECT_EQ(info.height, 708);
    const PhotoMetadata& m = info.metadata;
    EXPECT_DOUBLE_EQ(m.exposure_s.value_or(0), 1.0 / 15);  // 1/15
    EXPECT_DOUBLE_EQ(m.iso.value_or(0), 1000);
    EXPECT_DOUBLE_EQ(m.gain.value_or(0), 10);
    EXPECT_DOUBLE_EQ(m.f_number.value_or(0), 2.0);          // 20/10
    EXPECT_DOUBLE_EQ(m.focal_length_mm.value_or(0), 4.68);  // 4680/1000
    EXPECT_FALSE(m.focal_length_35mm);
    EXPECT_EQ(m.make.value_or(""), "motorola");
    EXPECT_EQ(m.model.value_or(""), "XT1635-02");
    EXPECT_TRUE(m.metadata_error.empty()) << m.metadata_error;
}

TEST(Photo, PngAndTiffAt8And16BitsAreExact) {
    const std::string dir = fixtures::scratch("photo-png-tiff");
    cv::Mat rgb8 = test_rgb8(33, 17), rgb16;
    rgb8.convertTo(rgb16, CV_16UC3, 257.0);
    rgb16.at<cv::Vec3w>(3, 4) = cv::Vec3w(65535, 1, 40000);  // values 8 bits cannot hold
    cv::Mat grey16(9, 7, CV_16UC1);
    cv::randu(grey16, 0, 65535);
    for (const char* ext : {".png", ".tif"}) {
        for (const cv::Mat* src : {&rgb8, &rgb16, &grey16}) {
            const std::string path = dir + "/img" + std::to_string(src->type()) + ext;
            cv::Mat bgr;
            if (src->channels() == 3) cv::cvtColor(*src, bgr, cv::COLOR_RGB2BGR);
            else bgr = *src;
            ASSERT_TRUE(cv::imwrite(path, bgr)) << path;
            const Photo p = read_photo(path);
            EXPECT_EQ(p.info.format, std::string(ext) == ".png" ? PhotoFormat::Png : PhotoFormat::Tiff);
            ASSERT_EQ(p.image.type(), src->type()) << path;
            EXPECT_EQ(cv::norm(p.image, *src, cv::NORM_INF), 0.0) << path;
            EXPECT_EQ(p.info.bits, src->depth() == CV_16U ? 16 : 8);
            const PhotoInfo info = read_photo_info(path);
            EXPECT_EQ(info.width, src->cols);
            EXPECT_EQ(info.height, src->rows);
            EXPECT_EQ(info.channels, src->channels()) << path;
            EXPECT_EQ(info.bits, p.info.bits) << path;
        }
    }
}

TEST(Photo, PngAndTiffExifIsReadThroughExiv2) {
    const std::string dir = fixtures::scratch("photo-png-tiff-exif");
    for (const char* ext : {".png", ".tif"}) {
        const std::string path = dir + "/edited" + ext;
        cv::Mat bgr;
        cv::cvtColor(test_rgb8(20, 10), bgr, cv::COLOR_RGB2BGR);
        cv::imwrite(path, bgr);
        add_exif(path, full_metadata());
        const Photo p = read_photo(path);
        const PhotoMetadata& m = p.info.metadata;
        EXPECT_TRUE(m.metadata_error.empty()) << m.metadata_error;
        EXPECT_DOUBLE_EQ(m.exposure_s.value_or(0), 1.0 / 60) << ext;
        EXPECT_DOUBLE_EQ(m.iso.value_or(0), 400) << ext;
        EXPECT_DOUBLE_EQ(m.gain.value_or(0), 4) << ext;
        EXPECT_DOUBLE_EQ(m.f_number.value_or(0), 5.6) << ext;
        EXPECT_DOUBLE_EQ(m.focal_length_mm.value_or(0), 50) << ext;
        EXPECT_DOUBLE_EQ(m.focal_length_35mm.value_or(0), 75) << ext;
        EXPECT_EQ(m.make.value_or(""), "ProbeTool") << ext;
        EXPECT_EQ(m.model.value_or(""), "Studio Phone") << ext;
        // The pixels are untouched by the metadata edit.
        EXPECT_EQ(cv::norm(p.image, test_rgb8(20, 10), cv::NORM_INF), 0.0) << ext;
    }
}

TEST(Photo, OrientationTurnsThePixelsOnlyWhenAsked) {
    const std::string path = fixtures::scratch("photo-orientation") + "/portrait.jpg";
    cv::Mat img(40, 80, CV_8UC3, cv::Scalar(0, 0, 0));
    img(cv::Rect(0, 0, 16, 16)).setTo(cv::Scalar(255, 255, 255));  // a white block top-left
    PhotoMetadata m;
    m.orientation = 6;  // the sensor's top-left shows at the top-right (rotate 90 deg clockwise)
    write_jpeg(path, img, 95, m);
    const Photo stored = read_photo(path);
    EXPECT_EQ(stored.image.size(), cv::Size(80, 40));
    PhotoReadOptions turn;
    turn.apply_orientation = true;
    const Photo shown = read_photo(path, turn);
    ASSERT_EQ(shown.image.size(), cv::Size(40, 80));
    EXPECT_GT(shown.image.at<cv::Vec3b>(5, 34)[0], 200);  // top-right is white
    EXPECT_LT(shown.image.at<cv::Vec3b>(5, 5)[0], 50);
    const PhotoInfo info = read_photo_info(path, turn);
    EXPECT_EQ(info.width, 40);
    EXPECT_EQ(info.height, 80);
    EXPECT_EQ(info.metadata.orientation.value_or(0), 6);
}

TEST(Photo, DngLinearRadianceRoundTripsThroughLibRaw) {
    const std::string path = fixtures::scratch("photo-dng") + "/bracket_0.dng";
    // Known linear radiance: a ramp per channel plus a bright patch near full scale.
    cv::Mat radiance(48, 64, CV_16UC3);
    for (int y = 0; y < radiance.rows; ++y)
        for (int x = 0; x < radiance.cols; ++x)
            radiance.at<cv::Vec3w>(y, x) = cv::Vec3w(static_cast<uint16_t>(500 + 900 * x), static_cast<uint16_t>(1000 + 1200 * y),
                                                     static_cast<uint16_t>(30000 + 300 * (x - y)));
    radiance(cv::Rect(50, 2, 10, 10)).setTo(cv::Scalar(60000, 60000, 60000));
    PhotoMetadata m;
    m.exposure_s = 1.0 / 125;
    m.iso = 200;
    m.f_number = 8;
    m.focal_length_mm = 35;
    m.model = "ProbeTool Test Camera";
    write_dng(path, radiance, m);

    const Photo p = read_photo(path);
    EXPECT_EQ(p.info.format, PhotoFormat::Raw);
    EXPECT_TRUE(p.info.linear);
    ASSERT_EQ(p.image.type(), CV_16UC3);
    ASSERT_EQ(p.image.size(), radiance.size());
    // LibRaw's linear decode of LinearRaw with an sRGB colour matrix, neutral balance and white
    // 65535 gives the radiance back within 2 codes of 65535 per pixel (its float colour
    // conversion truncates; measured 1), and within 1 code on average.
    cv::Mat a, b;
    p.image.convertTo(a, CV_64FC3);
    radiance.convertTo(b, CV_64FC3);
    cv::Mat diff = cv::abs(a - b);
    double worst;
    cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
    EXPECT_LE(worst, 2.0) << "worst pixel differs by " << worst;
    EXPECT_LT(cv::mean(diff.reshape(1))[0], 1.0);
    const PhotoMetadata& back = p.info.metadata;
    EXPECT_DOUBLE_EQ(back.exposure_s.value_or(0), 1.0 / 125);
    EXPECT_DOUBLE_EQ(back.iso.value_or(0), 200);
    EXPECT_DOUBLE_EQ(back.gain.value_or(0), 2);
    EXPECT_DOUBLE_EQ(back.f_number.value_or(0), 8);
    EXPECT_DOUBLE_EQ(back.focal_length_mm.value_or(0), 35);
    EXPECT_EQ(back.model.value_or(""), "ProbeTool Test Camera");
    const PhotoInfo info = read_photo_info(path);
    EXPECT_TRUE(info.linear);
    EXPECT_EQ(info.width, 64);
    EXPECT_EQ(info.height, 48);
    EXPECT_EQ(info.bits, 16);
}

TEST(Photo, BayerDngIsDemosaicedByLibRaw) {
    const std::string path = fixtures::scratch("photo-dng-bayer") + "/bayer.dng";
    // Smooth radiance, as a lens delivers it to the mosaic: planes and a gentle curve.
    cv::Mat radiance(64, 96, CV_16UC3);
    for (int y = 0; y < radiance.rows; ++y)
        for (int x = 0; x < radiance.cols; ++x)
            radiance.at<cv::Vec3w>(y, x) = cv::Vec3w(static_cast<uint16_t>(3000 + 400 * x), static_cast<uint16_t>(5000 + 300 * y + 200 * x),
                                                     static_cast<uint16_t>(20000 + 3 * (x - 48) * (x - 48)));
    PhotoMetadata m;
    m.exposure_s = 1.0 / 30;
    m.iso = 800;
    write_dng(path, radiance, m, DngLayout::BayerRggb);
    const Photo p = read_photo(path);
    EXPECT_TRUE(p.info.linear);
    ASSERT_EQ(p.image.size(), radiance.size());
    // Away from the border (where demosaicing lacks neighbours), each pixel's three colours are
    // interpolated from the mosaic: within 0.5% of full scale on this smooth scene.
    const cv::Rect inner(4, 4, radiance.cols - 8, radiance.rows - 8);
    cv::Mat a, b;
    p.image(inner).convertTo(a, CV_64FC3);
    radiance(inner).convertTo(b, CV_64FC3);
    const cv::Mat diff = cv::abs(a - b);
    double worst;
    cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
    EXPECT_LT(worst, 0.005 * 65535) << "worst interior pixel differs by " << worst;
    EXPECT_DOUBLE_EQ(p.info.metadata.exposure_s.value_or(0), 1.0 / 30);
    EXPECT_DOUBLE_EQ(p.info.metadata.gain.value_or(0), 8);
    // Half size: one RGB pixel per 2x2 block.
    PhotoReadOptions half;
    half.raw_half_size = true;
    EXPECT_EQ(read_photo(path, half).image.size(), cv::Size(48, 32));
    EXPECT_EQ(read_photo_info(path, half).width, 48);
}

TEST(Photo, DngRadianceScalesWithExposure) {
    // Two exposures of one scene a stop apart decode to values a factor 2 apart: linear, no
    // auto-brightening (which would bring both to the same level).
    const std::string dir = fixtures::scratch("photo-dng-stops");
    cv::Mat scene(32, 32, CV_16UC3, cv::Scalar(4000, 8000, 12000));  // LibRaw refuses under 22 px
    cv::Mat brighter = scene * 2;
    write_dng(dir + "/a.dng", scene);
    write_dng(dir + "/b.dng", brighter);
    const cv::Scalar ma = cv::mean(read_photo(dir + "/a.dng").image), mb = cv::mean(read_photo(dir + "/b.dng").image);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mb[c] / ma[c], 2.0, 1e-3) << c;
    EXPECT_NEAR(ma[0], 4000, 2);  // and at the level written (2 codes)
}

TEST(Photo, TiffBasedRawExtensionsGoToLibRaw) {
    // CR2, NEF and ARW are TIFF inside, told from a plain TIFF by their extension; LibRaw then
    // recognises the content. No camera's file is on this machine: a DNG under each name
    // checks the routing (LibRaw reads DNG content whatever the name).
    const std::string dir = fixtures::scratch("photo-raw-names");
    PhotoMetadata m;
    m.exposure_s = 0.01;
    write_dng(dir + "/shot.dng", cv::Mat(32, 32, CV_16UC3, cv::Scalar(1000, 2000, 3000)), m);
    for (const char* ext : {".cr2", ".NEF", ".arw"}) {
        const std::string path = dir + "/shot" + ext;
        fs::copy_file(dir + "/shot.dng", path);
        const Photo p = read_photo(path);
        EXPECT_EQ(p.info.format, PhotoFormat::Raw) << ext;
        EXPECT_TRUE(p.info.linear) << ext;
        EXPECT_DOUBLE_EQ(p.info.metadata.exposure_s.value_or(0), 0.01) << ext;
    }
    // The same bytes named .tif are a TIFF, and a LinearRaw TIFF is refused with the way out.
    fs::copy_file(dir + "/shot.dng", dir + "/shot.tif");
    expect_refused(dir + "/shot.tif", "name it .dng");
}

TEST(Photo, LoadImageReadsJpegThroughThePhotoReader) {
    const std::string dir = fixtures::scratch("photo-load-image");
    write_jpeg(dir + "/f.jpg", test_rgb8(32, 24), 90, full_metadata());
    const cv::Mat m = load_image(dir + "/f.jpg");
    EXPECT_EQ(m.type(), CV_8UC3);
    // 16-bit photos are refused by the 8-bit loader, naming the file.
    cv::Mat deep(4, 4, CV_16UC3, cv::Scalar::all(1000));
    cv::imwrite(dir + "/deep.png", deep);
    try {
        load_image(dir + "/deep.png");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("deep.png"), std::string::npos) << e.what();
    }
}

// ------------------------------------------------------------------ refusals

TEST(PhotoRefusal, EmptyFile) {
    const std::string dir = fixtures::scratch("photo-empty");
    for (const char* name : {"/empty.jpg", "/empty.png", "/empty.dng"}) {
        const std::string path = dir + name;
        write_raw_bytes(path, {});
        expect_refused(path, "empty file");
    }
}

TEST(PhotoRefusal, MissingFileAndFolder) {
    expect_refused("/nonexistent/photo.jpg", "no such file", Status::IO);
    const std::string dir = fixtures::scratch("photo-folder");
    expect_refused(dir, "is a folder", Status::IO);
}

TEST(PhotoRefusal, TruncatedJpeg) {
    const std::string dir = fixtures::scratch("photo-truncated-jpeg");
    write_jpeg(dir + "/whole.jpg", test_rgb8(128, 96), 90, full_metadata());
    const std::vector<char> whole = bytes_of(dir + "/whole.jpg");
    // Cut in the image data: libjpeg would fill the rest with grey and only warn.
    std::vector<char> cut(whole.begin(), whole.begin() + static_cast<long>(whole.size() * 3 / 4));
    write_raw_bytes(dir + "/cut.jpg", cut);
    expect_refused(dir + "/cut.jpg", "truncated JPEG");
    // Cut inside the header: no image at all.
    write_raw_bytes(dir + "/header.jpg", std::vector<char>(whole.begin(), whole.begin() + 20));
    expect_refused(dir + "/header.jpg", "corrupt JPEG");
}

TEST(PhotoRefusal, TruncatedPngAndTiff) {
    const std::string dir = fixtures::scratch("photo-truncated");
    cv::Mat noise(64, 64, CV_8UC3);
    cv::randu(noise, 0, 255);  // incompressible, so half the file is half the pixels
    for (const char* ext : {".png", ".tif"}) {
        const std::string whole = dir + "/whole" + ext, cut = dir + "/cut" + ext;
        cv::imwrite(whole, noise);
        const std::vector<char> b = bytes_of(whole);
        write_raw_bytes(cut, std::vector<char>(b.begin(), b.begin() + static_cast<long>(b.size() / 2)));
        try {
            read_photo(cut);
            ADD_FAILURE() << cut << " was read";
        } catch (const Error& e) {
            EXPECT_EQ(e.status(), Status::Format) << e.what();
            EXPECT_NE(std::string(e.what()).find(cut), std::string::npos) << e.what();
        }
    }
}

TEST(PhotoRefusal, TruncatedDng) {
    const std::string dir = fixtures::scratch("photo-truncated-dng");
    cv::Mat scene(64, 64, CV_16UC3, cv::Scalar(1000, 2000, 3000));
    write_dng(dir + "/whole.dng", scene);
    const std::vector<char> b = bytes_of(dir + "/whole.dng");
    write_raw_bytes(dir + "/cut.dng", std::vector<char>(b.begin(), b.begin() + static_cast<long>(b.size() / 2)));
    try {
        read_photo(dir + "/cut.dng");
        ADD_FAILURE() << "a DNG cut in half was read";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::Format) << e.what();
        EXPECT_NE(std::string(e.what()).find("cut.dng: truncated or corrupt RAW data"), std::string::npos) << e.what();
    }
}

// fuzz_dng's input from a long run at nice 19 (native/fuzz/regressions/fuzz_dng/): libFuzzer
// stopped it as a timeout inside LibRaw's OpenMP barrier, but it replays in the CPU time of the
// seed bayer.dng: the fuzzer was starved of CPU (docs/reliability.md#fuzzing). A 22 x 22
// uncompressed CFA DNG with odd tags that LibRaw reads; kept so that what it reads stays whole:
// the image is the size the header says, linear 16-bit RGB; load_image (8-bit frames only) refuses
// it by name.
TEST(Photo, FuzzDngInputFromAStarvedRunReadsAtTheSizeItsHeaderSays) {
    const std::string input = "native/fuzz/regressions/fuzz_dng/openmp-barrier-starved-under-load.dng";
    const PhotoInfo info = read_photo_info(input);
    const Photo photo = read_photo(input);
    EXPECT_EQ(photo.info.format, PhotoFormat::Raw);
    EXPECT_EQ(info.width, 22);  // ImageWidth and ImageLength
    EXPECT_EQ(info.height, 22);
    EXPECT_EQ(photo.image.cols, info.width);
    EXPECT_EQ(photo.image.rows, info.height);
    EXPECT_EQ(photo.image.type(), CV_16UC3);
    EXPECT_TRUE(info.linear);
    try {
        load_image(input);
        ADD_FAILURE() << "load_image read a 16-bit RAW";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(input + ": only 8-bit images are read here"), std::string::npos) << e.what();
    }
}

TEST(PhotoRefusal, ContentThatIsNotWhatTheExtensionSays) {
    const std::string dir = fixtures::scratch("photo-wrong-ext");
    write_raw_bytes(dir + "/notes.jpg", {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd', '\n'});
    expect_refused(dir + "/notes.jpg", "not a photo");
    cv::imwrite(dir + "/real.png", test_rgb8(8, 8));
    fs::copy_file(dir + "/real.png", dir + "/renamed.jpg");
    expect_refused(dir + "/renamed.jpg", "the extension says JPEG but the content is PNG");
    // A JPEG named .dng: not a RAW file either.
    write_jpeg(dir + "/phone.jpg", test_rgb8(8, 8), 90);
    fs::copy_file(dir + "/phone.jpg", dir + "/phone.dng");
    expect_refused(dir + "/phone.dng", "the extension says camera RAW but the content is JPEG");
}

TEST(PhotoRefusal, HugeDimensionsInTheHeaderAllocateNothing) {
    const std::string dir = fixtures::scratch("photo-huge");
    // PNG: IHDR says 100000 x 100000 (40 Gbytes as RGBA).
    cv::imwrite(dir + "/small.png", test_rgb8(8, 8));
    std::vector<char> png = bytes_of(dir + "/small.png");
    for (int at : {16, 20}) {
        const uint32_t v = 100000;
        png[at] = char(v >> 24), png[at + 1] = char(v >> 16), png[at + 2] = char(v >> 8), png[at + 3] = char(v);
    }
    write_raw_bytes(dir + "/huge.png", png);
    expect_refused(dir + "/huge.png", "100000x100000 pixels");
    EXPECT_THROW(read_photo_info(dir + "/huge.png"), Error);
    // JPEG: a SOF that says 60000 x 60000 (3.6 Gpx; libjpeg itself stops at 65500).
    write_jpeg(dir + "/small.jpg", test_rgb8(8, 8), 90);
    std::vector<char> jpg = bytes_of(dir + "/small.jpg");
    bool patched = false;
    for (size_t i = 2; i + 9 < jpg.size() && !patched; ++i) {
        if (uint8_t(jpg[i]) == 0xFF && (uint8_t(jpg[i + 1]) == 0xC0 || uint8_t(jpg[i + 1]) == 0xC2)) {
            for (size_t k : {i + 5, i + 7}) jpg[k] = char(0xEA), jpg[k + 1] = char(0x60);
            patched = true;
        }
    }
    ASSERT_TRUE(patched);
    write_raw_bytes(dir + "/huge.jpg", jpg);
    expect_refused(dir + "/huge.jpg", "60000x60000 pixels");
    // TIFF: a directory that says 100000 x 100000 over one short strip.
    {
        TIFF* tif = TIFFOpen((dir + "/huge.tif").c_str(), "w");
        ASSERT_NE(tif, nullptr);
        TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, 100000u);
        TIFFSetField(tif, TIFFTAG_IMAGELENGTH, 100000u);
        TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 8);
        TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
        TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
        TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, 1u);
        std::vector<uint8_t> row(100000, 7);
        TIFFWriteScanline(tif, row.data(), 0, 0);
        TIFFClose(tif);
    }
    expect_refused(dir + "/huge.tif", "100000x100000 pixels");
    // A limit of the caller's own, below the photo's size.
    PhotoReadOptions tight;
    tight.max_pixels = 50;
    EXPECT_THROW(read_photo(dir + "/small.jpg", tight), Error);
}

TEST(PhotoRefusal, WriterRefusesWhatEXIFCannotHold) {
    const std::string dir = fixtures::scratch("photo-writer");
    PhotoMetadata bad;
    bad.exposure_s = -1;
    EXPECT_THROW(write_jpeg(dir + "/a.jpg", test_rgb8(8, 8), 90, bad), Error);
    EXPECT_THROW(write_jpeg(dir + "/a.jpg", test_rgb8(8, 8), 0), Error);
    EXPECT_THROW(write_jpeg(dir + "/a.jpg", cv::Mat(8, 8, CV_16UC3), 90), Error);
    EXPECT_THROW(write_jpeg("/nonexistent/dir/a.jpg", test_rgb8(8, 8), 90), Error);
    EXPECT_THROW(write_dng(dir + "/a.dng", test_rgb8(32, 32)), Error);                          // 8-bit
    EXPECT_THROW(write_dng(dir + "/a.dng", cv::Mat(16, 16, CV_16UC3, cv::Scalar::all(1))), Error);  // under 22 px
    EXPECT_THROW(write_dng(dir + "/a.dng", cv::Mat(33, 32, CV_16UC3, cv::Scalar::all(1)), {}, DngLayout::BayerRggb), Error);  // odd
}

// ------------------------------------------------------------------ what phones and cameras write

namespace {

// A JPEG as OpenCV writes it (no EXIF), then the EXIF fields `fill` sets, through exiv2.
std::string jpeg_with_exif(const std::string& path, const std::function<void(Exiv2::ExifData&)>& fill) {
    cv::Mat bgr;
    cv::cvtColor(test_rgb8(16, 12), bgr, cv::COLOR_RGB2BGR);
    cv::imwrite(path, bgr);
    auto image = Exiv2::ImageFactory::open(path);
    image->readMetadata();
    Exiv2::ExifData exif;
    fill(exif);
    image->setExifData(exif);
    image->writeMetadata();
    return path;
}

}  // namespace

// ExposureTime is a rational: 1/250 and 4/1000 (how some phones write 0.004 s) both read as the
// double nearest the fraction.
TEST(Photo, ExposureTimeAsAShutterFractionOrADecimalFraction) {
    const std::string dir = fixtures::scratch("photo-exposure-fraction");
    for (const std::pair<unsigned, unsigned> fraction : {std::pair{1u, 250u}, std::pair{4u, 1000u}, std::pair{10u, 2500u}}) {
        // Named copies, not a structured binding: Clang before 16 cannot capture those in a lambda.
        const unsigned num = fraction.first, den = fraction.second;
        const std::string path = jpeg_with_exif(dir + "/t.jpg", [&](Exiv2::ExifData& e) { e["Exif.Photo.ExposureTime"] = Exiv2::URational(num, den); });
        EXPECT_EQ(read_photo_info(path).metadata.exposure_s.value_or(0), static_cast<double>(num) / den) << num << "/" << den;
    }
    // A zero denominator is no exposure time, never infinity.
    const std::string zero = jpeg_with_exif(dir + "/zero.jpg", [](Exiv2::ExifData& e) { e["Exif.Photo.ExposureTime"] = Exiv2::URational(1, 0); });
    EXPECT_FALSE(read_photo_info(zero).metadata.exposure_s);
}

// EXIF 2.3 phones: PhotographicSensitivity (ISOSpeedRatings, 0x8827) 65535 for "more than that"
// and the real value in the tag SensitivityType names; or only ISOSpeed (0x8833), with or without
// SensitivityType (writers leave it out).
TEST(Photo, IsoFromTheSensitivityTagsPhonesWrite) {
    const std::string dir = fixtures::scratch("photo-iso-tags");
    struct Case {
        const char* what;
        std::function<void(Exiv2::ExifData&)> fill;
        double iso;
    };
    const std::vector<Case> cases = {
        {"ISOSpeedRatings", [](Exiv2::ExifData& e) { e["Exif.Photo.ISOSpeedRatings"] = uint16_t(320); }, 320},
        {"ISOSpeed with SensitivityType 3",
         [](Exiv2::ExifData& e) {
             e["Exif.Photo.SensitivityType"] = uint16_t(3);
             e["Exif.Photo.ISOSpeed"] = uint32_t(800);
         },
         800},
        {"ISOSpeed alone", [](Exiv2::ExifData& e) { e["Exif.Photo.ISOSpeed"] = uint32_t(1250); }, 1250},
        {"65535 and RecommendedExposureIndex",
         [](Exiv2::ExifData& e) {
             e["Exif.Photo.ISOSpeedRatings"] = uint16_t(65535);
             e["Exif.Photo.SensitivityType"] = uint16_t(2);
             e["Exif.Photo.RecommendedExposureIndex"] = uint32_t(102400);
         },
         102400},
        {"StandardOutputSensitivity alone", [](Exiv2::ExifData& e) { e["Exif.Photo.StandardOutputSensitivity"] = uint32_t(640); }, 640},
    };
    for (const Case& c : cases) {
        const std::string path = jpeg_with_exif(dir + "/iso.jpg", [&](Exiv2::ExifData& e) {
            e["Exif.Photo.ExposureTime"] = Exiv2::URational(1, 100);
            c.fill(e);
        });
        const PhotoMetadata m = read_photo_info(path).metadata;
        EXPECT_EQ(m.iso.value_or(0), c.iso) << c.what;
        EXPECT_EQ(m.gain.value_or(0), c.iso / 100) << c.what;
    }
}

// Progressive JPEG (what many phones and web exports write): the same pixels as OpenCV's decode,
// and cut short it is refused like a baseline one, never decoded half-grey.
TEST(Photo, ProgressiveJpegDecodesAndTruncatedIsRefused) {
    const std::string dir = fixtures::scratch("photo-progressive");
    cv::Mat bgr;
    cv::cvtColor(test_rgb8(96, 64), bgr, cv::COLOR_RGB2BGR);
    const std::string path = dir + "/progressive.jpg";
    ASSERT_TRUE(cv::imwrite(path, bgr, {cv::IMWRITE_JPEG_PROGRESSIVE, 1, cv::IMWRITE_JPEG_QUALITY, 90}));
    const Photo p = read_photo(path);
    cv::Mat ref = cv::imread(path, cv::IMREAD_COLOR);
    cv::cvtColor(ref, ref, cv::COLOR_BGR2RGB);
    ASSERT_EQ(p.image.size(), ref.size());
    EXPECT_LE(cv::norm(p.image, ref, cv::NORM_INF), 1.0);  // libjpeg-turbo's IDCT choice: 1 code at most
    // Cut anywhere: in a scan ("truncated JPEG") or in the Huffman tables between scans ("corrupt JPEG").
    const std::vector<char> whole = bytes_of(path);
    for (double part : {0.3, 0.5, 0.67, 0.9, 0.98}) {
        const std::string cut = dir + "/cut" + std::to_string(static_cast<int>(100 * part)) + ".jpg";
        write_raw_bytes(cut, std::vector<char>(whole.begin(), whole.begin() + static_cast<long>(whole.size() * part)));
        expect_refused(cut, " JPEG");
    }
}

// A CMYK JPEG (print workflows, some scanners) is refused naming the file, not read as RGB.
TEST(PhotoRefusal, CmykJpeg) {
    const std::string path = fixtures::scratch("photo-cmyk") + "/cmyk.jpg";
    jpeg_compress_struct cinfo;
    jpeg_error_mgr jerr;
    cinfo.err = jpeg_std_error(&jerr);
    jpeg_create_compress(&cinfo);
    unsigned char* buffer = nullptr;
    unsigned long size = 0;
    jpeg_mem_dest(&cinfo, &buffer, &size);
    cinfo.image_width = 16;
    cinfo.image_height = 8;
    cinfo.input_components = 4;
    cinfo.in_color_space = JCS_CMYK;
    jpeg_set_defaults(&cinfo);
    jpeg_start_compress(&cinfo, TRUE);
    std::vector<unsigned char> row(16 * 4, 90);
    while (cinfo.next_scanline < cinfo.image_height) {
        JSAMPROW r = row.data();
        jpeg_write_scanlines(&cinfo, &r, 1);
    }
    jpeg_finish_compress(&cinfo);
    jpeg_destroy_compress(&cinfo);
    write_raw_bytes(path, std::vector<char>(buffer, buffer + size));
    std::free(buffer);
    expect_refused(path, "4 colour components (CMYK?)");
}
