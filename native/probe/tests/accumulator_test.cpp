#include "core/envmap.hpp"
#include "core/error.hpp"
#include "fixtures.hpp"
#include "probe/accumulator.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <algorithm>

using namespace pt;

namespace {

constexpr int kH = 32;

UnwrapResult constant_map(float value, float confidence) {
    return {cv::Mat(kH, 2 * kH, CV_32FC3, cv::Scalar::all(value)), cv::Mat(kH, 2 * kH, CV_32F, cv::Scalar(confidence))};
}

// Mean luminance of the map over the texels `mask` holds with confidence >= 0.5.
double mean_over(const cv::Mat& env, const cv::Mat& mask) {
    double s = 0;
    int n = 0;
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u)
            if (mask.at<float>(v, u) >= 0.5f) {
                const cv::Vec3f c = env.at<cv::Vec3f>(v, u);
                s += 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
                ++n;
            }
    return n ? s / n : 0;
}

struct StudioFrame {
    UnwrapResult unwrap;
};

UnwrapResult film_and_unwrap(const std::string& hdri, double env_scale, double exposure, const Pose& pose, int height) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri(hdri);
    o.env_scale = env_scale;
    o.supersampling = 1;
    const Studio studio(o, CameraModel::pinhole_from_fov(480, 360, 40));
    UnwrapOptions u;
    u.env_height = height;
    u.exposure_s = exposure;
    u.response = o.response;
    return unwrap(studio.render(pose, exposure, 11), studio.camera(), o.rig, pose, u);
}

double suggested_exposure(const std::string& hdri) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri(hdri);
    return Studio(o, CameraModel::pinhole_from_fov(16, 12, 40)).suggested_exposure();
}

}  // namespace

TEST(Accumulator, BlendsByConfidence) {
    WorldAccumulator acc(kH);
    acc.blend(constant_map(1.0f, 1.0f));
    acc.blend(constant_map(4.0f, 0.0f));  // no confidence: no effect on the radiance
    EXPECT_FLOAT_EQ(acc.environment().at<cv::Vec3f>(3, 5)[0], 1.0f);
    acc.blend(constant_map(4.0f, 0.5f));
    // (1 a^1 ... ) exact: S = a^2 * 1 + 0.5 * 4, W = a^2 + 0.5.
    const double a = std::pow(0.5, 1.0 / 8);
    EXPECT_NEAR(acc.environment().at<cv::Vec3f>(3, 5)[0], (a * a + 2.0) / (a * a + 0.5), 1e-5);
    EXPECT_NEAR(acc.confidence().at<float>(3, 5), 1.0, 1e-6);  // capped
    EXPECT_NEAR(acc.mean_confidence(), 1.0, 1e-3);             // solid-angle weights sum to 4 pi
}

TEST(Accumulator, RefusesAMapOfAnotherSize) {
    WorldAccumulator acc(kH);
    EXPECT_THROW(acc.blend({cv::Mat(8, 16, CV_32FC3), cv::Mat(8, 16, CV_32F)}), Error);
    AccumulatorOptions bad;
    bad.half_life_frames = 0;
    EXPECT_THROW(WorldAccumulator(kH, bad), Error);
}

TEST(Accumulator, OrbitFillsTheBlindCone) {
    // Four views a quarter turn apart: each misses the cone behind the sphere, together
    // they see it. Scored against the truth map over the covered texels.
    SequenceOptions s;
    s.frame_count = 4;
    s.orbit_start_deg = -110;
    s.orbit_sweep_deg = 270;
    const auto poses = orbit_poses(Rig(), s);
    const double exposure = suggested_exposure("interior");
    WorldAccumulator acc(kH);
    double first_coverage = 0;
    for (size_t i = 0; i < poses.size(); ++i) {
        acc.blend(film_and_unwrap("interior", 1, exposure, poses[i], kH));
        if (i == 0) first_coverage = acc.mean_confidence();
    }
    EXPECT_GT(acc.mean_confidence(), first_coverage + 0.15);
    // The direction straight behind the sphere from the first camera.
    const Vec3 behind = normalized(Rig().sphere_center_m - poses[0].camera_center_m());
    const cv::Point2d q = envmap_texel(behind, 2 * kH, kH);
    EXPECT_GT(acc.confidence().at<float>(static_cast<int>(q.y), static_cast<int>(q.x)), 0.5f);

    StudioOptions o;
    o.hdri_path = fixtures::hdri("interior");
    const cv::Mat truth = Studio(o, CameraModel::pinhole_from_fov(16, 12, 40)).truth_environment(kH);
    // Median relative luminance error over confident, unclipped texels (as unwrap_test):
    // 8-bit frames of a ~33 px ball blended over four views, 10 %.
    const cv::Mat env = acc.environment(), conf = acc.confidence();
    std::vector<double> rel;
    for (int v = 0; v < kH; ++v)
        for (int u = 0; u < 2 * kH; ++u) {
            const double t = luminance(cv::Vec3d(truth.at<cv::Vec3f>(v, u)));
            if (conf.at<float>(v, u) < 0.5f || t * exposure * 0.8 > 0.9) continue;
            rel.push_back(std::abs(luminance(cv::Vec3d(env.at<cv::Vec3f>(v, u))) - t) / std::max(t, 1e-6));
        }
    ASSERT_GT(rel.size(), 500u);
    std::sort(rel.begin(), rel.end());
    std::printf("accumulated orbit vs truth: %zu texels, median %.4f\n", rel.size(), rel[rel.size() / 2]);
    EXPECT_LT(rel[rel.size() / 2], 0.10);
}
TEST(Accumulator, SmallChangeFadesWithTheHalfLife) {
    // env_scale 1 -> 0.8 stays below the refresh thresholds: the half-life alone acts.
    const Pose pose = orbit_poses(Rig(), SequenceOptions())[0];
    const double exposure = suggested_exposure("interior") * 0.7;  // no clipping either way
    const UnwrapResult a = film_and_unwrap("interior", 1.0, exposure, pose, kH);
    const UnwrapResult b = film_and_unwrap("interior", 0.8, exposure, pose, kH);
    WorldAccumulator acc(kH);
    for (int i = 0; i < 120; ++i) ASSERT_EQ(acc.submit(a), AccumulateOutcome::Blended);
    const double la = mean_over(a.env, a.confidence), lb = mean_over(b.env, a.confidence);
    int frames_to_10 = -1, frames_to_50 = -1;
    for (int n = 1; n <= 60 && frames_to_10 < 0; ++n) {
        MapChange change;
        ASSERT_EQ(acc.submit(b, &change), AccumulateOutcome::Blended) << "frame " << n << " median " << change.median_change;
        const double old_fraction = (mean_over(acc.environment(), a.confidence) - lb) / (la - lb);
        if (frames_to_50 < 0 && old_fraction <= 0.5) frames_to_50 = n;
        if (old_fraction <= 0.1) frames_to_10 = n;
    }
    // The header's figures: 8 and 27 frames (exact blend: +-1 frame for noise at the edges).
    EXPECT_NEAR(frames_to_50, 8, 1);
    EXPECT_NEAR(frames_to_10, 27, 1);
    EXPECT_NEAR(AccumulatorOptions().frames_to_fade(0.1), 26.6, 0.05);
}

TEST(Accumulator, LargeChangeRefreshesOnTheThirdFrame) {
    // A dimmer scene (env_scale 0.25) and another HDRI: both drop the history on the 3rd
    // changed frame and the map then shows the new scene only.
    const Pose pose = orbit_poses(Rig(), SequenceOptions())[0];
    const double exposure = suggested_exposure("city");
    const UnwrapResult a = film_and_unwrap("city", 1.0, exposure, pose, kH);
    for (const auto& [hdri, scale] : {std::pair<std::string, double>{"city", 0.25}, {"forest", 1.0}}) {
        const UnwrapResult b = film_and_unwrap(hdri, scale, exposure, pose, kH);
        WorldAccumulator acc(kH);
        for (int i = 0; i < 30; ++i) acc.submit(a);
        int shown = -1;
        for (int n = 1; n <= 10 && shown < 0; ++n) {
            const AccumulateOutcome out = acc.submit(b);
            if (out == AccumulateOutcome::Refreshed) shown = n;
            else EXPECT_EQ(out, AccumulateOutcome::Held) << hdri;
        }
        EXPECT_EQ(shown, 3) << hdri;
        const double want = mean_over(b.env, b.confidence);
        EXPECT_NEAR(mean_over(acc.environment(), b.confidence), want, 1e-3 * want) << hdri;
        EXPECT_EQ(acc.frames_blended(), 3);
    }
}

TEST(Accumulator, APassingOccluderIsHeldBackNotBlended) {
    WorldAccumulator acc(kH);
    for (int i = 0; i < 20; ++i) acc.submit(constant_map(1.0f, 1.0f));
    const cv::Mat before = acc.environment();
    EXPECT_EQ(acc.submit(constant_map(0.1f, 1.0f)), AccumulateOutcome::Held);
    EXPECT_EQ(acc.submit(constant_map(0.1f, 1.0f)), AccumulateOutcome::Held);
    EXPECT_EQ(cv::norm(acc.environment(), before, cv::NORM_INF), 0);
    EXPECT_EQ(acc.submit(constant_map(1.0f, 1.0f)), AccumulateOutcome::Blended);  // it went away
    EXPECT_EQ(acc.held_frames(), 0);
    // Flicker (frames that disagree with each other) restarts the count.
    EXPECT_EQ(acc.submit(constant_map(0.1f, 1.0f)), AccumulateOutcome::Held);
    EXPECT_EQ(acc.submit(constant_map(3.0f, 1.0f)), AccumulateOutcome::Held);
    EXPECT_EQ(acc.held_frames(), 1);
}

TEST(Accumulator, ASunSwitchedOffRefreshesByItsEnergy) {
    // 1 % of the texels hold a sun 1000 x the sky: switching it off leaves the median change
    // at 0 but removes ~90 % of the energy, which the refresh catches on the 3rd frame.
    UnwrapResult on = constant_map(1.0f, 1.0f), off = constant_map(1.0f, 1.0f);
    on.env(cv::Rect(10, 3, 4, 5)).setTo(cv::Scalar::all(1000.0));
    WorldAccumulator acc(kH);
    for (int i = 0; i < 20; ++i) acc.submit(on);
    MapChange change;
    EXPECT_EQ(acc.submit(off, &change), AccumulateOutcome::Held);
    EXPECT_EQ(change.median_change, 0);
    EXPECT_GT(change.energy_change, 0.5);
    EXPECT_EQ(acc.submit(off), AccumulateOutcome::Held);
    EXPECT_EQ(acc.submit(off), AccumulateOutcome::Refreshed);
    EXPECT_FLOAT_EQ(acc.environment().at<cv::Vec3f>(5, 11)[0], 1.0f);
}
