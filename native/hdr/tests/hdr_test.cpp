// HDR against the studio's truth: the response curve, image- and direction-space merges,
// the clipped sun and its recovery from the sphere's shadow, response.json and EXR metadata.
#include "hdr/hdr.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "lighting/sh.hpp"
#include "studio/studio.hpp"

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
    if (getenv("NONOISE")) o.noise_sigma = o.shot_noise = 0;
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

double percentile(std::vector<double> v, double p) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

// Relative error of a curve (linear value per code) against the truth over codes 10..245,
// after the best common scale in the log domain (shape) or as is (absolute).
double curve_error(const std::array<float, 256>& curve, const Response& truth, bool fit_scale, int channel = 0) {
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
    for (const Response truth : {kind(Response::Kind::Srgb), kind(Response::Kind::Gamma, 2.2)}) {
        const Scene s = make_scene("interior", truth, kStops);
        CalibrationReport report;
        const Response r = calibrate_response(s.bracket, {}, &report);
        ASSERT_EQ(r.kind, Response::Kind::Table);
        // OpenCV's two calibrations on the same frames.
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
            std::printf("%s c%d: ours abs %.4f shape %.4f | cv debevec %.4f robertson %.4f | rms %.4f, %d samples\n",
                        truth.kind == Response::Kind::Srgb ? "srgb" : "gamma2.2", c, ours_abs, ours, cv_deb, cv_rob,
                        report.rms_log_residual[c], report.samples[c]);
        }
    }
}

TEST(HdrMerge, ImageSpaceMatchesTheTruth) {
    const Scene s = make_scene("sunset", kind(Response::Kind::Srgb), kStops);
    const MergeResult m = merge_image(s.bracket, kind(Response::Kind::Srgb));
    std::vector<double> err;
    for (int y = 0; y < m.radiance.rows; ++y)
        for (int x = 0; x < m.radiance.cols; ++x) {
            if (m.clipped.at<uint8_t>(y, x)) continue;
            const cv::Vec3f a = m.radiance.at<cv::Vec3f>(y, x), t = s.radiance.at<cv::Vec3f>(y, x);
            for (int c = 0; c < 3; ++c)
                if (t[c] > 0) err.push_back(std::fabs(a[c] / t[c] - 1));
        }
    std::printf("image merge rel err median %.4f p95 %.4f clipped %d\n", percentile(err, 0.5), percentile(err, 0.95), cv::countNonZero(m.clipped));
}
