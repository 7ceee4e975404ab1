// Mirror reflectance from the tag's reflection, on frames traced here with a known
// reflectance: the white border directly, and in the mirror.
#include "calibration/reflectance.hpp"
#include "core/error.hpp"
#include "hdr/hdr.hpp"
#include "studio/studio.hpp"
#include "fixtures.hpp"

#include <chrono>
#include <cstdio>

#include <gtest/gtest.h>

using namespace pt;

namespace {

// Table at z = 0 with the printed tag (white 0.85, black 0.03 times `paper` radiance), an
// environment of constant radiance above, and the sphere mirroring them with the rig's
// reflectance at each pixel's incidence (Rig::reflectance_at: R0 rising toward the rim).
cv::Mat trace(const CameraModel& cam, const Pose& T, const Rig& rig, const Vec3& paper) {
    const TagPattern tag = make_tag_pattern(rig.marker_family, rig.marker_id);
    const double cell = rig.marker_size_m / tag.black_cells, half = 0.5 * cell * tag.cells.cols;
    auto table = [&](const Vec3& p) -> Vec3 {
        const int col = static_cast<int>(std::floor((p[0] + half) / cell)), row = static_cast<int>(std::floor((half - p[1]) / cell));
        if (col < 0 || row < 0 || col >= tag.cells.cols || row >= tag.cells.rows) return 0.4 * paper;
        return (tag.cells.at<uint8_t>(row, col) ? 0.85 : 0.03) * paper;
    };
    const Vec3 sky(2.0, 2.2, 2.5);
    const RayGrid rays(cam, 1);
    const Vec3 C = T.camera_center_m();
    cv::Mat img(cam.height(), cam.width(), CV_32FC3);
    for (int y = 0; y < img.rows; ++y)
        for (int x = 0; x < img.cols; ++x) {
            Vec3 d = T.direction_to_marker(rays.ray(x, y)), o = C, L;
            Vec3 weight(1, 1, 1), hit;
            if (ray_sphere(C, d, rig.sphere_center_m, rig.sphere_radius_m, &hit)) {
                const Vec3 n = normalized(hit - rig.sphere_center_m);
                weight = rig.reflectance_at(-d.dot(n));
                d = d - 2 * d.dot(n) * n;
                o = hit;
            }
            L = d[2] < 0 ? table(o + (-o[2] / d[2]) * d) : sky;
            img.at<cv::Vec3f>(y, x) = cv::Vec3f(weight[0] * L[0], weight[1] * L[1], weight[2] * L[2]);
        }
    return img;
}

}  // namespace

// A real chrome ball (the rig's default Fresnel 1): R0 comes back, the rise toward the rim
// taken out at each mirrored pixel's incidence.
TEST(Reflectance, FromTheTagsWhiteBorderDirectAndMirrored) {
    const CameraModel cam("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0}, 640, 480);
    Rig rig;
    rig.sphere_center_m = Vec3(0.12, 0, 0.03);  // resting on the table
    const Vec3 rho(0.62, 0.58, 0.55), paper(1.0, 0.9, 0.8);
    rig.sphere_reflectance = rho;
    std::vector<cv::Mat> frames;
    std::vector<Pose> poses;
    for (double az : {-160.0, -130.0}) {
        // Low over the tag, looking at the sphere: the tag's reflection is large in it.
        const double a = deg2rad(az);
        const Vec3 eye = rig.sphere_center_m + 0.3 * Vec3(std::cos(a) * 0.9, std::sin(a) * 0.9, 0.45);
        poses.push_back(look_at(eye, Vec3(0.06, 0, 0.02), Vec3(0, 0, 1)));
        frames.push_back(trace(cam, poses.back(), rig, paper));
    }
    const ReflectanceResult r = estimate_reflectance(frames, cam, poses, rig);
    EXPECT_GT(r.mirror_pixels, 20);
    // Within 2% per channel: only pixels whose footprint is inside the border count, so the
    // rest is the 2-pixel ray grid's interpolation at the ring's edges.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.reflectance[c], rho[c], 0.02 * rho[c]) << c;
    // Read as a constant mirror (fresnel 0, what the estimator took every ball for), the same
    // frames give the mean R(i) over the mirrored border, above R0: by little, the border being
    // mirrored away from the rim, where the rise is small (measured 0.6212 0.5813 0.5514, x1.0019-1.0025;
    // the Fresnel read 0.6200 0.5800 0.5500). Asserted: above 1.001 x R0, and the Fresnel read nearer.
    Rig constant = rig;
    constant.sphere_fresnel = 0;
    const ReflectanceResult k = estimate_reflectance(frames, cam, poses, constant);
    std::printf("fresnel ball: R0 %.4f %.4f %.4f (truth %.2f %.2f %.2f); read as constant %.4f %.4f %.4f\n", r.reflectance[0],
                r.reflectance[1], r.reflectance[2], rho[0], rho[1], rho[2], k.reflectance[0], k.reflectance[1], k.reflectance[2]);
    for (int c = 0; c < 3; ++c) {
        EXPECT_GT(k.reflectance[c], 1.001 * rho[c]) << c;
        EXPECT_LT(std::abs(r.reflectance[c] - rho[c]), std::abs(k.reflectance[c] - rho[c])) << c;
    }
    // Seen from high above, the reflection of the border is too small: refused, with advice.
    const Pose top = look_at(Vec3(0.06, -0.05, 0.8), Vec3(0.06, 0, 0), Vec3(0, 1, 0));
    EXPECT_THROW(estimate_reflectance({trace(cam, top, rig, paper)}, cam, {top}, rig), Error);
}

namespace {

// The studio under a real HDRI with the table in the mirror and a sphere that is not grey.
StudioOptions mirror_studio() {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("courtyard");
    o.rig.sphere_reflectance = Vec3(0.80, 0.72, 0.60);
    // The table in the mirror alone: vignetting differs between the border seen directly and in
    // the mirror, and the close orbit's motion blur smears the tag (none is the reflectance's).
    o.ideal();
    o.mirror_reflects_table = true;
    return o;
}

// Low over the tag, looking at the sphere (as calibration/README.md tells to capture).
std::vector<Pose> low_views(const Rig& rig) {
    std::vector<Pose> poses;
    for (double az : {-160.0, -130.0}) {
        const double a = deg2rad(az);
        const Vec3 eye = rig.sphere_center_m + 0.3 * Vec3(std::cos(a) * 0.9, std::sin(a) * 0.9, 0.45);
        poses.push_back(look_at(eye, Vec3(0.06, 0, 0.02), Vec3(0, 0, 1)));
    }
    return poses;
}

}  // namespace

// The studio's linear radiance, true poses: what remains is the estimator's own error (pixels
// at the cells' edges, the shadow's variation within a cell).
TEST(Reflectance, StudioRadianceWithTheTableInTheMirror) {
    const StudioOptions o = mirror_studio();
    const CameraModel cam("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0}, 640, 480);
    const Studio studio(o, cam);
    const std::vector<Pose> poses = low_views(o.rig);
    std::vector<cv::Mat> frames;
    for (const Pose& p : poses) frames.push_back(studio.render_radiance(p));
    const ReflectanceResult r = estimate_reflectance(frames, cam, poses, o.rig);
    std::printf("studio radiance: reflectance %.4f %.4f %.4f (truth 0.80 0.72 0.60), %d direct, %d mirror pixels, %d cells\n",
                r.reflectance[0], r.reflectance[1], r.reflectance[2], r.direct_pixels, r.mirror_pixels, r.cells);
    EXPECT_GT(r.mirror_pixels, 100);
    // Within 1% per channel (0.0% measured): exact radiance and poses; what is left is the
    // ray grid's interpolation where a footprint touches the ring's edges.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.reflectance[c], o.rig.sphere_reflectance[c], 0.01 * o.rig.sphere_reflectance[c]) << c;
    ASSERT_EQ(r.views.size(), 2u);
    for (const auto& v : r.views) EXPECT_GT(v.mirror_pixels, 0);
}

// End to end as a user runs it: a filmed folder (8-bit sRGB frames with noise, frames.json),
// poses from the tag with libapriltag, frames linearised with frames.json's response.
TEST(Reflectance, StudioFramesFolderFromTheTag) {
    StudioOptions o = mirror_studio();
    const CameraModel cam("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0}, 640, 480);
    const Studio studio(o, cam);
    SequenceOptions s;
    s.frame_count = 3;
    s.orbit_radius_m = 0.22, s.orbit_height_m = 0.16;
    s.orbit_start_deg = -160, s.orbit_sweep_deg = 40;
    s.truth_env_height = 16;
    s.jpeg_quality = 0;  // PNG: JPEG's 4:2:0 chroma blurs the thin border's blue (0.582 for 0.600)
    const std::string dir = fixtures::scratch("reflectance-folder");
    write_sequence(studio, s, dir, {});
    EXPECT_TRUE(read_json_file(dir + "/truth/light.json")["mirror_reflects_table"].get<bool>());  // the truth says so
    const FrameFolder folder = load_frame_folder(dir);
    ASSERT_TRUE(folder.has_response);
    const auto t0 = std::chrono::steady_clock::now();
    const ReflectanceFramesResult f = calibrate_reflectance_frames(folder, folder.response, cam, o.rig, {});
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const Vec3 rho = f.result.reflectance;
    std::printf("studio frames: reflectance %.4f %.4f %.4f (truth 0.80 0.72 0.60), %d direct, %d mirror pixels, %zu views, %.0f ms\n",
                rho[0], rho[1], rho[2], f.result.direct_pixels, f.result.mirror_pixels, f.files.size(), ms);
    EXPECT_EQ(f.files.size(), 3u);
    EXPECT_TRUE(f.rejected.empty());
    // Within 3% per channel: 8-bit codes with noise, and poses from four tag corners (a pose
    // error moves where the mirrored pixels land; the margin inside the border absorbs most).
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(rho[c], o.rig.sphere_reflectance[c], 0.03 * o.rig.sphere_reflectance[c]) << c;
    const std::string report = dir + "/report.json";
    write_reflectance_report(f, o.rig, "frames.json", report);
    const nlohmann::json j = read_json_file(report);
    EXPECT_NEAR(j["reflectance"][1].get<double>(), rho[1], 1e-12);
    EXPECT_EQ(j["views"].size(), 3u);
}
