// HDR against the studio's truth: the response curve, image- and direction-space merges,
// the clipped sun and its recovery from the sphere's shadow, response.json and EXR metadata.
#include "hdr/hdr.hpp"
#include "core/envmap.hpp"
#include "comma_locale.hpp"
#include "core/error.hpp"
#include "core/opencv_io.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"
#include "lighting/sh.hpp"
#include "studio/studio.hpp"
#include "unwrap/unwrap.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/photo.hpp>
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

using namespace pt;

namespace {

// Exposure stops around the studio's suggestion (the table's white at ~0.5 linear).
const std::vector<double> kStops = {1.0 / 256, 1.0 / 32, 1.0 / 4, 1.0, 4.0};

struct Scene {
    std::unique_ptr<Studio> studio;
    Pose pose;
    cv::Mat radiance;  // truth, the unit of docs/conventions.md#radiance
    std::vector<Exposure> bracket;
};

Scene make_scene(const std::string& hdri, Response response, const std::vector<double>& stops, int width = 640,
                 int height = 360, double rotation_deg = 0) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri(hdri);
    o.response = response;
    o.supersampling = 1;
    o.env_rotation_deg = rotation_deg;
    Scene s;
    s.studio = std::make_unique<Studio>(o, CameraModel::pinhole_from_fov(width, height, 60));
    s.pose = orbit_poses(o.rig, SequenceOptions())[0];
    s.radiance = s.studio->render_radiance(s.pose);
    const double t0 = s.studio->suggested_exposure();
    for (size_t i = 0; i < stops.size(); ++i)
        s.bracket.push_back({s.studio->film(s.radiance, t0 * stops[i], 11 + i), t0 * stops[i], 1.0});
    return s;
}

Response kind(Response::Kind k, double gamma = 2.2) {
    Response r;
    r.kind = k;
    r.gamma = gamma;
    return r;
}

// Pixels well inside the sphere's silhouette (not within 3% of its radius of the rim).
cv::Mat sphere_mask(const Scene& s) {
    const CameraModel& cam = s.studio->camera();
    const RayGrid rays(cam);
    const Rig& rig = s.studio->options().rig;
    const Vec3 C = s.pose.camera_center_m();
    cv::Mat mask(cam.height(), cam.width(), CV_8U, cv::Scalar(0));
    for (int y = 0; y < mask.rows; ++y)
        for (int x = 0; x < mask.cols; ++x) {
            const Vec3 d = s.pose.R.t() * rays.ray(x, y);
            const Vec3 w = rig.sphere_center_m - C;
            if (w.dot(d) > 0 && cv::norm(w - d * w.dot(d)) < 0.97 * rig.sphere_radius_m) mask.at<uint8_t>(y, x) = 255;
        }
    return mask;
}

// Relative radiance errors |merged / truth - 1| per channel over the mask, leaving out
// clipped channels (their value is a bound, tested separately) and truth below `floor`.
std::vector<double> radiance_errors(const cv::Mat& merged, const cv::Mat& truth, const cv::Mat& mask,
                                    const cv::Mat& clipped = cv::Mat(), double floor = 0) {
    std::vector<double> err;
    for (int y = 0; y < merged.rows; ++y)
        for (int x = 0; x < merged.cols; ++x) {
            if (!mask.empty() && !mask.at<uint8_t>(y, x)) continue;
            const cv::Vec3f a = merged.at<cv::Vec3f>(y, x), t = truth.at<cv::Vec3f>(y, x);
            for (int c = 0; c < 3; ++c) {
                if (!clipped.empty() && (clipped.at<uint8_t>(y, x) & (1 << c))) continue;
                if (t[c] > floor) err.push_back(std::fabs(a[c] / t[c] - 1));
            }
        }
    return err;
}

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

// Relative error of a curve (linear value per code) against the truth over codes 10..245,
// after the best common scale in the log domain (shape) or as is (absolute).
double curve_error(const std::array<float, 256>& curve, const Response& truth, bool fit_scale, int channel = 0) {
    for (int z = 32; z <= 245; ++z)
        if (!(curve[z] > 0) || !std::isfinite(curve[z])) return NAN;  // OpenCV's Robertson can give NaN
    double log_ratio = 0;
    int n = 0;
    for (int z = 32; z <= 245; ++z, ++n) log_ratio += std::log(curve[z] / truth.to_linear(z / 255.0, channel));
    const double k = fit_scale ? std::exp(-log_ratio / n) : 1.0;
    double worst = 0;
    for (int z = 32; z <= 245; ++z) worst = std::max(worst, std::fabs(k * curve[z] / truth.to_linear(z / 255.0, channel) - 1));
    return worst;
}

}  // namespace


TEST(HdrCalibration, RecoversTheStudiosCurves) {
    // Tolerances: the worst relative error over codes 32..245 (linear above ~7x the read noise)
    // is below 25% with the full-scale convention alone (no fit to the truth), and the shape
    // (after the best scale) is no worse than OpenCV's CalibrateDebevec on the same frames.
    // (20% until the default ball became real chrome at d2a34bd: its brighter rim changes the
    // scene's pixels, and the blue channel's absolute error measured 0.191 sRGB, 0.213 gamma 2.2,
    // its shape 0.091 / 0.099; the other channels 0.039-0.106.)
    for (const Response truth : {kind(Response::Kind::Srgb), kind(Response::Kind::Gamma, 2.2)}) {
        const Scene s = make_scene("interior", truth, kStops, 480, 270);
        CalibrationReport report;
        const Response r = calibrate_response(s.bracket, {}, &report);
        ASSERT_EQ(r.kind, Response::Kind::Table);
        std::vector<cv::Mat> images;
        std::vector<float> times;
        for (const auto& e : s.bracket) images.push_back(e.frame), times.push_back(static_cast<float>(e.exposure_s));
        cv::Mat deb, rob;
        cv::createCalibrateDebevec()->process(images, deb, times);
        cv::createCalibrateRobertson()->process(images, rob, times);
        for (int c = 0; c < 3; ++c) {
            std::array<float, 256> d{}, b{};
            for (int z = 0; z < 256; ++z) d[z] = deb.at<cv::Vec3f>(z)[c], b[z] = rob.at<cv::Vec3f>(z)[c];
            const double ours_abs = curve_error(r.table[c], truth, false), ours = curve_error(r.table[c], truth, true);
            const double cv_deb = curve_error(d, truth, true), cv_rob = curve_error(b, truth, true);
            std::printf("%s channel %d: worst rel. error ours %.3f (shape %.3f), OpenCV Debevec shape %.3f, Robertson shape %.3f; "
                        "rms log residual %.3f, %d samples\n",
                        truth.kind == Response::Kind::Srgb ? "srgb" : "gamma 2.2", c, ours_abs, ours, cv_deb, cv_rob,
                        report.rms_log_residual[c], report.samples[c]);
            EXPECT_LT(ours_abs, 0.25);
            EXPECT_LE(ours, cv_deb);
            EXPECT_NEAR(r.table[c][255], 1.0f, 1e-6f);
        }
    }
}

TEST(HdrCalibration, RefusesBadBrackets) {
    EXPECT_THROW(calibrate_response({}), Error);
    const cv::Mat flat(64, 64, CV_8UC3, cv::Scalar::all(255));
    EXPECT_THROW(calibrate_response({{flat, 0.01, 1}, {flat, 0.02, 1}}), Error);  // all clipped
    EXPECT_THROW(calibrate_response({{flat, 0.01, 1}, {flat, -1, 1}}), Error);
    EXPECT_THROW(calibrate_response({{flat, 0.01, 1}, {cv::Mat(32, 32, CV_8UC3), 0.02, 1}}), Error);
}

TEST(HdrMerge, ImageSpaceMatchesTheTruthInTheSphere) {
    // Tolerances: median relative error < 3%, 95th percentile < 12% over the sphere's unclipped
    // channels (noise of one 8-bit sample is ~4% at mid codes; the merge averages 2-3).
    const Scene s = make_scene("sunset", kind(Response::Kind::Srgb), kStops);
    const cv::Mat mask = sphere_mask(s);
    ASSERT_GT(cv::countNonZero(mask), 1000);
    const MergeResult m = merge_image(s.bracket, kind(Response::Kind::Srgb));
    // Only radiance the bracket can measure: >= 0.02 linear (10x the read noise) at its longest.
    const double floor = 0.02 / s.bracket.back().exposure_s;
    const auto err = radiance_errors(m.radiance, s.radiance, mask, m.clipped, floor);
    // OpenCV's MergeDebevec with the true curve, for comparison.
    std::vector<cv::Mat> images;
    std::vector<float> times;
    for (const auto& e : s.bracket) images.push_back(e.frame), times.push_back(static_cast<float>(e.exposure_s));
    cv::Mat curve(256, 1, CV_32FC3), cvm;
    const auto lut = kind(Response::Kind::Srgb).inverse_lut();
    for (int z = 0; z < 256; ++z) curve.at<cv::Vec3f>(z) = cv::Vec3f(lut[z], lut[z], lut[z]);
    cv::createMergeDebevec()->process(images, cvm, times, curve);
    const auto cv_err = radiance_errors(cvm, s.radiance, mask, m.clipped, floor);
    std::printf("sphere: ours median %.4f p95 %.4f; OpenCV MergeDebevec median %.4f p95 %.4f\n", percentile(err, 0.5),
                percentile(err, 0.95), percentile(cv_err, 0.5), percentile(cv_err, 0.95));
    EXPECT_LT(percentile(err, 0.5), 0.03);
    EXPECT_LT(percentile(err, 0.95), 0.12);
    EXPECT_LE(percentile(err, 0.5), percentile(cv_err, 0.5));
}

TEST(HdrMerge, CalibratedCurveMergesAsWellAsTheTrueOne) {
    // Tolerance: with the curve calibrated from the same frames, the median error in the
    // sphere stays below 8% (the curve's own error at mid codes is a few %).
    const Scene s = make_scene("sunset", kind(Response::Kind::Gamma, 2.2), kStops);
    const Response r = calibrate_response(s.bracket);
    const MergeResult m = merge_image(s.bracket, r);
    const auto err = radiance_errors(m.radiance, s.radiance, sphere_mask(s), m.clipped, 0.02 / s.bracket.back().exposure_s);
    std::printf("calibrated curve: median %.4f p95 %.4f\n", percentile(err, 0.5), percentile(err, 0.95));
    EXPECT_LT(percentile(err, 0.5), 0.08);
}

TEST(HdrMerge, DifferentExposuresGiveTheSameRadiance) {
    // Absolute scale: two brackets two stops apart agree (median ratio within 2%) wherever both
    // measured a pixel.
    const Scene s = make_scene("courtyard", kind(Response::Kind::Srgb), {1.0 / 16, 1.0 / 4, 1.0, 4.0});
    const MergeResult a = merge_image({s.bracket[0], s.bracket[1]}, kind(Response::Kind::Srgb));
    const MergeResult b = merge_image({s.bracket[2], s.bracket[3]}, kind(Response::Kind::Srgb));
    std::vector<double> ratio;
    for (int y = 0; y < a.radiance.rows; ++y)
        for (int x = 0; x < a.radiance.cols; ++x)
            for (int c = 0; c < 3; ++c)
                if (a.weight.at<cv::Vec3f>(y, x)[c] > 0 && b.weight.at<cv::Vec3f>(y, x)[c] > 0)
                    ratio.push_back(a.radiance.at<cv::Vec3f>(y, x)[c] / b.radiance.at<cv::Vec3f>(y, x)[c]);
    ASSERT_GT(ratio.size(), 1000u);
    EXPECT_NEAR(percentile(ratio, 0.5), 1.0, 0.02);
}

TEST(HdrMerge, ClippedPixelsAreMarkedWithALowerBound) {
    const Scene s = make_scene("city", kind(Response::Kind::Srgb), {1.0 / 4, 1.0});
    const MergeResult m = merge_image(s.bracket, kind(Response::Kind::Srgb));
    int clipped = 0;
    for (int y = 0; y < m.radiance.rows; ++y)
        for (int x = 0; x < m.radiance.cols; ++x)
            for (int c = 0; c < 3; ++c)
                if (m.clipped.at<uint8_t>(y, x) & (1 << c)) {
                    ++clipped;
                    // A bound: never above the truth (beyond the read noise).
                    EXPECT_LE(m.radiance.at<cv::Vec3f>(y, x)[c], s.radiance.at<cv::Vec3f>(y, x)[c] * 1.05 + 0.01);
                    EXPECT_EQ(m.weight.at<cv::Vec3f>(y, x)[c], 0.0f);
                }
    EXPECT_GT(clipped, 0);
}

namespace {

// A moving bracket: the camera sweeps `sweep_deg` while the exposure steps through `stops`.
struct MovingBracket {
    std::unique_ptr<Studio> studio;
    std::vector<Exposure> bracket;
    std::vector<Pose> poses;
    std::vector<cv::Mat> radiance;
};

MovingBracket moving_bracket(const std::string& hdri, const std::vector<double>& stops, double sweep_deg, int width = 640,
                             int height = 360) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri(hdri);
    o.supersampling = 1;
    MovingBracket m;
    m.studio = std::make_unique<Studio>(o, CameraModel::pinhole_from_fov(width, height, 60));
    SequenceOptions seq;
    seq.frame_count = static_cast<int>(stops.size());
    seq.orbit_sweep_deg = sweep_deg;
    m.poses = orbit_poses(o.rig, seq);
    const double t0 = m.studio->suggested_exposure();
    for (size_t i = 0; i < stops.size(); ++i) {
        m.radiance.push_back(m.studio->render_radiance(m.poses[i]));
        m.bracket.push_back({m.studio->film(m.radiance.back(), t0 * stops[i], 21 + i), t0 * stops[i], 1.0});
    }
    return m;
}

// Relative error of a map against the truth over texels of confidence >= half the best,
// unclipped, truth above `floor`.
std::vector<double> map_errors(const cv::Mat& env, const cv::Mat& conf, const cv::Mat& clipped, const cv::Mat& truth,
                               double floor) {
    std::vector<double> err;
    double best = 0;
    cv::minMaxLoc(conf, nullptr, &best);
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) {
            if (conf.at<float>(v, u) < 0.5 * best || (!clipped.empty() && clipped.at<uint8_t>(v, u))) continue;
            for (int c = 0; c < 3; ++c) {
                const float t = truth.at<cv::Vec3f>(v, u)[c];
                if (t > floor) err.push_back(std::fabs(env.at<cv::Vec3f>(v, u)[c] / t - 1));
            }
        }
    return err;
}

}  // namespace

TEST(HdrMerge, DirectionSpaceDoesNotGhost) {
    // A 12 degree sweep over 4 exposures. Merging in image space and unwrapping at the middle
    // pose mixes different parts of the sphere; merging the unwrapped maps does not.
    // Tolerances: direction-space median error < 10% (point samples of a 640x360 frame against
    // the box-filtered truth), within 1.25x of the same bracket without motion, and below the
    // image-space merge's (median and 95th percentile).
    const MovingBracket m = moving_bracket("sunset", {1.0 / 16, 1.0 / 4, 1.0, 4.0}, 12);
    const Rig& rig = m.studio->options().rig;
    const Response srgb = kind(Response::Kind::Srgb);
    DirectionMergeOptions d;
    d.env_height = 64;
    const DirectionMergeResult dm = merge_directions(m.bracket, m.poses, m.studio->camera(), rig, srgb, d);
    const cv::Mat truth = m.studio->truth_environment(64);
    const double floor = 0.02 / m.bracket.back().exposure_s;  // measurable by the bracket
    const auto dir_err = map_errors(dm.env, dm.confidence, dm.clipped, truth, floor);
    // The same exposures without motion: what the unwrap itself costs.
    std::vector<Exposure> still_bracket = m.bracket;
    const cv::Mat still_radiance = m.studio->render_radiance(m.poses[2]);
    for (size_t i = 0; i < still_bracket.size(); ++i) still_bracket[i].frame = m.studio->film(still_radiance, m.bracket[i].exposure_s, 31 + i);
    const DirectionMergeResult still = merge_directions(still_bracket, std::vector<Pose>(4, m.poses[2]), m.studio->camera(), rig, srgb, d);
    const auto still_err = map_errors(still.env, still.confidence, still.clipped, truth, floor);
    std::printf("static: median %.4f p95 %.4f\n", percentile(still_err, 0.5), percentile(still_err, 0.95));

    const MergeResult im = merge_image(m.bracket, srgb);
    UnwrapOptions u;
    u.env_height = 64;
    const UnwrapResult iu = unwrap_radiance(im.radiance, m.studio->camera(), rig, m.poses[2], u);
    const auto img_err = map_errors(iu.env, iu.confidence, cv::Mat(), truth, floor);
    std::printf("moving bracket: direction space median %.4f p95 %.4f; image space median %.4f p95 %.4f\n",
                percentile(dir_err, 0.5), percentile(dir_err, 0.95), percentile(img_err, 0.5), percentile(img_err, 0.95));
    ASSERT_GT(dir_err.size(), 1000u);
    EXPECT_LT(percentile(dir_err, 0.5), 0.10);
    EXPECT_LT(percentile(dir_err, 0.5), 1.25 * percentile(still_err, 0.5));  // motion costs (almost) nothing
    EXPECT_LT(percentile(dir_err, 0.5), percentile(img_err, 0.5));
    EXPECT_LT(percentile(dir_err, 0.95), percentile(img_err, 0.95));
}

namespace {

// A static bracket of the city HDRI whose sun clips even at the shortest exposure.
struct SunScene {
    Scene scene;
    DirectionMergeResult env;
    MergeResult image;
    std::vector<ClippedLight> lights;
};

SunScene sun_scene() {
    SunScene s{make_scene("city", kind(Response::Kind::Srgb), {1.0 / 16, 1.0 / 4, 1.0, 4.0}, 960, 540), {}, {}, {}};
    const std::vector<Pose> poses(s.scene.bracket.size(), s.scene.pose);
    DirectionMergeOptions d;
    d.env_height = 128;
    const Response srgb = kind(Response::Kind::Srgb);
    s.env = merge_directions(s.scene.bracket, poses, s.scene.studio->camera(), s.scene.studio->options().rig, srgb, d);
    s.image = merge_image(s.scene.bracket, srgb);
    s.lights = find_clipped_lights(s.env.env, s.env.clipped, s.env.confidence);
    return s;
}

}  // namespace

TEST(HdrClipped, SunIsFoundWithAProvableLowerBound) {
    // Tolerances: the brightest clipped region lies within 3 degrees of the true sun, and its
    // bound does not exceed the sun's true irradiance.
    const SunScene s = sun_scene();
    ASSERT_FALSE(s.lights.empty());
    const DominantLight truth = s.scene.studio->dominant_light();
    const ClippedLight& sun = s.lights[0];
    std::printf("clipped lights: %zu; sun %.2f deg off, bound %.4g of true irradiance %.4g (%d texels)\n", s.lights.size(),
                rad2deg(angle_between(sun.direction, truth.direction)), luminance(sun.irradiance_lower_bound),
                luminance(truth.irradiance), sun.texels);
    EXPECT_LT(rad2deg(angle_between(sun.direction, truth.direction)), 3.0);
    EXPECT_GT(luminance(sun.irradiance_lower_bound), 0);
    EXPECT_LE(luminance(sun.irradiance_lower_bound), luminance(truth.irradiance));
}

TEST(HdrClipped, SunRecoveredFromTheTableShadow) {
    // Tolerance: the sun's irradiance from the ratio of shadowed to lit table is within 40% of
    // the studio's dominant light. Not tighter: the studio darkens its shadow by the mip-filtered
    // mean radiance of the hidden cap (a 26 degree cone here), not by a geometric umbra, and the
    // estimate X = (K - C_s) / rho - K + C_l amplifies a ratio error by K / (rho X) ~ 3.
    const SunScene s = sun_scene();
    ASSERT_FALSE(s.lights.empty());
    const ShadowRecovery r = recover_from_shadows(s.lights, s.env, s.image, s.scene.studio->camera(),
                                                  s.scene.studio->options().rig, s.scene.pose)[0];
    ASSERT_TRUE(r.ok) << r.why;
    const DominantLight truth = s.scene.studio->dominant_light();
    std::printf("shadow: ratio %.3f at (%.0f,%.0f) vs lit (%.0f,%.0f); sun irradiance %.4g, truth %.4g, bound %.4g\n", r.ratio,
                r.shadow_px.x, r.shadow_px.y, r.lit_px.x, r.lit_px.y, luminance(r.irradiance), luminance(truth.irradiance),
                luminance(s.lights[0].irradiance_lower_bound));
    EXPECT_NEAR(luminance(r.irradiance) / luminance(truth.irradiance), 1.0, 0.40);
    EXPECT_GE(luminance(r.irradiance), luminance(s.lights[0].irradiance_lower_bound));
}

TEST(HdrIo, ResponseJsonRoundTrip) {
    const std::string dir = fixtures::scratch("hdr-response");
    Response r = kind(Response::Kind::Gamma, 2.2);
    r.kind = Response::Kind::Table;
    r.table = {kind(Response::Kind::Srgb).inverse_lut(), kind(Response::Kind::Gamma, 2.2).inverse_lut(),
               kind(Response::Kind::Linear).inverse_lut()};
    r.table[0][0] = r.table[2][0] = 0;
    save_response(r, dir + "/response.json", {{"method", "test"}});
    const Response back = load_response(dir + "/response.json");
    ASSERT_EQ(back.kind, Response::Kind::Table);
    for (int c = 0; c < 3; ++c)
        for (int z = 0; z < 256; ++z) EXPECT_FLOAT_EQ(back.table[c][z], r.table[c][z]);
    // Forward and inverse agree on a table.
    EXPECT_NEAR(back.to_code(back.to_linear(100 / 255.0, 1), 1), 100 / 255.0, 1e-6);
}

TEST(HdrIo, ResponseJsonErrorsNameTheField) {
    const std::string dir = fixtures::scratch("hdr-response-bad");
    auto expect_message = [&](const std::string& text, const std::string& needle) {
        std::ofstream(dir + "/r.json") << text;
        try {
            load_response(dir + "/r.json");
            ADD_FAILURE() << "no error for " << text;
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("r.json"), std::string::npos) << e.what();
        }
    };
    expect_message("{\"linear\": [[1,2],[3],[4]]}", "linear[0]");
    expect_message("{\"kind\": \"log\"}", "kind");
    expect_message("{\"kind\": \"gamma\"}", "gamma");
    expect_message("[1, 2", "not valid JSON");
    std::string decreasing = "{\"linear\": [";
    for (int c = 0; c < 3; ++c) {
        decreasing += c ? ",[" : "[";
        for (int z = 0; z < 256; ++z) decreasing += (z ? "," : "") + std::to_string(z == 7 ? 0.0 : z / 255.0);
        decreasing += "]";
    }
    expect_message(decreasing + "]}", "linear[0][7]");
}

TEST(HdrIo, FrameFolderErrorsNameTheField) {
    const std::string dir = fixtures::scratch("hdr-folder");
    EXPECT_THROW(load_frame_folder(dir), Error);  // no frames.json
    save_image(cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(100)), dir + "/a.png");
    std::ofstream(dir + "/frames.json") << R"({"frames": [{"file": "a.png", "exposure_s": -1}]})";
    try {
        load_frame_folder(dir);
        ADD_FAILURE();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("frames[0].exposure_s"), std::string::npos) << e.what();
    }
    std::ofstream(dir + "/frames.json") << R"({"frames": [{"file": "a.png", "exposure_s": 0.01, "gain": 2}], "response": {"kind": "gamma", "gamma": 2.2}})";
    const FrameFolder f = load_frame_folder(dir);
    ASSERT_EQ(f.frames.size(), 1u);
    EXPECT_EQ(f.frames[0].gain, 2.0);
    EXPECT_TRUE(f.has_response);
    EXPECT_EQ(f.response.kind, Response::Kind::Gamma);
}

TEST(HdrIo, FrameFolderTakesWhatFramesJsonLeavesOutFromExif) {
    const std::string dir = fixtures::scratch("hdr-folder-exif");
    for (int i = 0; i < 3; ++i) {
        PhotoMetadata m;
        m.exposure_s = 0.001 * (1 << (2 * i));  // 2 stops apart
        m.iso = 100 * (i + 1);
        write_jpeg(dir + "/shot" + std::to_string(i) + ".jpg", cv::Mat(16, 16, CV_8UC3, cv::Scalar::all(40 + 60 * i)), 90, m);
    }
    // Frame 0: all from EXIF; frame 1: the listed exposure wins, gain from EXIF; frame 2: the listed gain wins.
    std::ofstream(dir + "/frames.json") << R"({"frames": [{"file": "shot0.jpg"}, {"file": "shot1.jpg", "exposure_s": 0.5},
                                                          {"file": "shot2.jpg", "gain": 7}]})";
    const FrameFolder f = load_frame_folder(dir);
    ASSERT_EQ(f.frames.size(), 3u);
    EXPECT_DOUBLE_EQ(f.frames[0].exposure_s, 0.001);
    EXPECT_DOUBLE_EQ(f.frames[0].gain, 1.0);
    EXPECT_DOUBLE_EQ(f.frames[1].exposure_s, 0.5);
    EXPECT_DOUBLE_EQ(f.frames[1].gain, 2.0);
    EXPECT_DOUBLE_EQ(f.frames[2].exposure_s, 0.016);
    EXPECT_DOUBLE_EQ(f.frames[2].gain, 7.0);
    EXPECT_EQ(f.frames[2].frame.type(), CV_8UC3);
    // A PNG has no EXIF: leaving exposure_s out is an error naming the entry and the file.
    save_image(cv::Mat(16, 16, CV_8UC3, cv::Scalar::all(100)), dir + "/plain.png");
    std::ofstream(dir + "/frames.json") << R"({"frames": [{"file": "plain.png"}]})";
    try {
        load_frame_folder(dir);
        ADD_FAILURE();
    } catch (const Error& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("frames[0].exposure_s is missing"), std::string::npos) << msg;
        EXPECT_NE(msg.find("plain.png has no EXIF ExposureTime"), std::string::npos) << msg;
    }
}

TEST(HdrIo, MergedExrCarriesExposuresAndResponse) {
    const std::string dir = fixtures::scratch("hdr-exr");
    const std::vector<Exposure> bracket = {{cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(60)), 0.01, 1},
                                           {cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(120)), 0.04, 2}};
    const Response srgb = kind(Response::Kind::Srgb);
    const MergeResult m = merge_image(bracket, srgb);
    save_image(m.radiance, dir + "/merged.exr", true, hdr_attributes(bracket, srgb));
    const auto attrs = read_exr_attributes(dir + "/merged.exr");
    ASSERT_TRUE(attrs.count("probetool.exposures_s"));
    EXPECT_EQ(attrs.at("probetool.exposures_s"), "0.01,0.04");
    EXPECT_EQ(attrs.at("probetool.gains"), "1,2");
    // The stored response parses back to the curve used.
    const std::string rpath = dir + "/r.json";
    std::ofstream(rpath) << attrs.at("probetool.response");
    const Response back = load_response(rpath);
    EXPECT_NEAR(back.to_linear(0.5), srgb.to_linear(0.5), 1e-5);  // float32 table
}

// A host's std::locale::global with a decimal comma: the stream wrote "0,01,0,04".
TEST(HdrIo, ExrAttributesUnderACommaLocale) {
    ASSERT_COMMA_LOCALE(locale);
    const std::vector<Exposure> bracket = {{cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(60)), 0.01, 1},
                                           {cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(120)), 1.0 / 3.0, 2.5}};
    const auto attrs = hdr_attributes(bracket, kind(Response::Kind::Srgb));
    EXPECT_EQ(attrs.at("probetool.exposures_s"), "0.01,0.333333333");
    EXPECT_EQ(attrs.at("probetool.gains"), "1,2.5");
}

// What phones and editors write, in frames.json: a grey JPEG (channels made equal), a PNG with
// alpha (dropped), a portrait JPEG (EXIF Orientation 6: read as the sensor stored it, never
// turned, as the calibrated camera's pixel grid is); a 16-bit PNG is refused naming the file.
TEST(HdrIo, FrameFolderReadsGreyAlphaAndPortraitFramesAsTheSensorStoredThem) {
    const std::string dir = fixtures::scratch("hdr-folder-real-files");
    cv::Mat grey(12, 20, CV_8UC1);
    for (int y = 0; y < grey.rows; ++y)
        for (int x = 0; x < grey.cols; ++x) grey.at<uint8_t>(y, x) = static_cast<uint8_t>(20 + 10 * x);
    ASSERT_TRUE(cvio::imwrite(dir + "/grey.jpg", grey, {cv::IMWRITE_JPEG_QUALITY, 100}));
    cv::Mat bgra(12, 20, CV_8UC4, cv::Scalar(30, 90, 200, 0));  // fully transparent: alpha must not matter
    ASSERT_TRUE(cvio::imwrite(dir + "/alpha.png", bgra));
    cv::Mat portrait(12, 20, CV_8UC3, cv::Scalar::all(0));
    portrait(cv::Rect(0, 0, 6, 6)).setTo(cv::Scalar::all(255));  // a white block at the sensor's top-left
    PhotoMetadata m;
    m.exposure_s = 0.01;
    m.orientation = 6;
    write_jpeg(dir + "/portrait.jpg", portrait, 95, m);
    std::ofstream(dir + "/frames.json") << R"({"frames": [{"file": "grey.jpg", "exposure_s": 0.01}, {"file": "alpha.png", "exposure_s": 0.02},
                                                          {"file": "portrait.jpg"}]})";
    const FrameFolder f = load_frame_folder(dir);
    ASSERT_EQ(f.frames.size(), 3u);
    for (const Exposure& e : f.frames) {
        EXPECT_EQ(e.frame.type(), CV_8UC3);
        EXPECT_EQ(e.frame.size(), cv::Size(20, 12));
    }
    const cv::Vec3b g = f.frames[0].frame.at<cv::Vec3b>(6, 10);
    EXPECT_NEAR(g[0], 120, 2);  // JPEG q100 of a grey ramp: within 2 codes
    EXPECT_EQ(g[0], g[1]);
    EXPECT_EQ(g[1], g[2]);
    EXPECT_EQ(f.frames[1].frame.at<cv::Vec3b>(6, 10), cv::Vec3b(200, 90, 30));  // RGB of the BGRA written
    EXPECT_GT(f.frames[2].frame.at<cv::Vec3b>(2, 2)[0], 200);                  // still top-left: not turned
    EXPECT_LT(f.frames[2].frame.at<cv::Vec3b>(2, 17)[0], 50);
    EXPECT_DOUBLE_EQ(f.frames[2].exposure_s, 0.01);
    cv::Mat deep(12, 20, CV_16UC3, cv::Scalar::all(30000));
    ASSERT_TRUE(cvio::imwrite(dir + "/deep.png", deep));
    std::ofstream(dir + "/frames.json") << R"({"frames": [{"file": "deep.png", "exposure_s": 0.01}]})";
    try {
        load_frame_folder(dir);
        ADD_FAILURE() << "a 16-bit PNG was read as a frame";
    } catch (const Error& e) {
        const std::string msg = e.what();
        EXPECT_EQ(e.status(), Status::Format) << msg;
        EXPECT_NE(msg.find("deep.png (frames[0].file): must be an 8-bit image"), std::string::npos) << msg;
    }
}
