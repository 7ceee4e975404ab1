#include "core/envmap.hpp"
#include "core/error.hpp"
#include "imageio/imageio.hpp"
#include "lighting/sh.hpp"
#include "fixtures.hpp"

#include <gtest/gtest.h>

using namespace pt;

TEST(Sh9, WhiteEnvironmentIntegratesToPi) {
    const cv::Mat env(64, 128, CV_32FC3, cv::Scalar::all(1.0));
    const Sh9 sh = sh9_project(env);
    EXPECT_NEAR(sh[0][0], 2 * std::sqrt(kPi), 1e-4);
    // 64 rows of texels integrate (3z^2-1) to 0 within 1e-3.
    for (int k = 1; k < 9; ++k) EXPECT_NEAR(sh[k][0], 0, 2e-3);
    for (const Vec3& n : {Vec3(0, 0, 1), Vec3(1, 0, 0), normalized(Vec3(1, -2, 3))})
        EXPECT_NEAR(sh9_irradiance(sh, n)[1], kPi, 1e-3);
}

// Brute-force cosine convolution, the reference the SH must approach.
static cv::Vec3d brute_irradiance(const cv::Mat& env, const Vec3& n) {
    cv::Vec3d e(0, 0, 0);
    for (int v = 0; v < env.rows; ++v) {
        const double omega = envmap_texel_solid_angle(v, env.cols, env.rows);
        for (int u = 0; u < env.cols; ++u) {
            const double c = envmap_direction(u, v, env.cols, env.rows).dot(n);
            if (c <= 0) continue;
            const cv::Vec3f L = env.at<cv::Vec3f>(v, u);
            e += cv::Vec3d(L[0], L[1], L[2]) * (c * omega);
        }
    }
    return e;
}

TEST(Sh9, IrradianceOfARealHdriMatchesBruteForce) {
    // Ramamoorthi and Hanrahan: 9 terms give irradiance within a few percent of its mean
    // on natural light. Tolerance: every normal within 10% of the mean irradiance, the
    // average error within 3%, on the interior HDRI (a window, no sun).
    const cv::Mat env = envmap_resample(load_image(fixtures::hdri("interior")), 32);
    const Sh9 sh = sh9_project(env);
    std::vector<double> ref, got;
    for (int i = 0; i < 40; ++i) {
        const Vec3 n = envmap_direction(i * 3 % 64, i * 7 % 32, 64, 32);
        ref.push_back(luminance(brute_irradiance(env, n)));
        got.push_back(luminance(sh9_irradiance(sh, n)));
    }
    double mean = 0, err = 0;
    for (size_t i = 0; i < ref.size(); ++i) mean += ref[i] / ref.size();
    for (size_t i = 0; i < ref.size(); ++i) {
        EXPECT_LT(std::abs(got[i] - ref[i]) / mean, 0.10) << i;
        err += std::abs(got[i] - ref[i]) / mean / ref.size();
    }
    EXPECT_LT(err, 0.03);
}

TEST(Sh9, WeightsRenormaliseOverTheCoveredPart) {
    const cv::Mat env(32, 64, CV_32FC3, cv::Scalar::all(3.0));
    cv::Mat w(32, 64, CV_32F, cv::Scalar(1.0));
    w.rowRange(20, 32).setTo(0);
    EXPECT_NEAR(sh9_project(env, w)[0][0], 3 * 2 * std::sqrt(kPi), 1e-3);
}

TEST(DominantLight, FindsThePlantedSun) {
    cv::Mat env(256, 512, CV_32FC3, cv::Scalar::all(0.5));
    const Vec3 d = normalized(Vec3(0.3, -0.5, 0.6));
    const cv::Point2d t = envmap_texel(d, 512, 256);
    env.at<cv::Vec3f>(static_cast<int>(t.y), static_cast<int>(t.x)) = cv::Vec3f(5e4f, 5e4f, 5e4f);
    const DominantLight l = find_dominant_light(env);
    EXPECT_LT(rad2deg(angle_between(l.direction, d)), 0.5);
}

TEST(DominantLight, UnsureTexelsAreNoLight) {
    // The case `probetool demo --width 320 --height 180 --frames 1 --env-height 64` measured on
    // the realistic studio: a rim texel at (3, 35) of confidence 0.017 reads 11.1 (a short
    // exposure's near-floor code read as radiance), the JPEG-smeared sun peaks at 4.9 over a
    // few texels of confidence ~0.11 155 deg away. Without confidence the rim texel is the light;
    // with it (floor kDominantLightMinConfidence) the sun is, within half a texel (1.4 deg).
    cv::Mat env(64, 128, CV_32FC3, cv::Scalar::all(0.3));
    cv::Mat confidence(64, 128, CV_32F, cv::Scalar(0.6));
    env.at<cv::Vec3f>(35, 3) = cv::Vec3f(11.1f, 11.1f, 11.1f);
    confidence.at<float>(35, 3) = 0.017f;
    const Vec3 rim = envmap_direction(3, 35, 128, 64);
    // The sun: 155 deg from the rim texel, in the plane of the rim texel and the zenith.
    const Vec3 side = normalized(Vec3(0, 0, 1) - rim * rim[2]);
    const Vec3 sun = normalized(rim * std::cos(deg2rad(155)) + side * std::sin(deg2rad(155)));
    const cv::Point2d at = envmap_texel(sun, 128, 64);
    for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
            const int v = static_cast<int>(at.y) + dv, u = (static_cast<int>(at.x) + du + 128) % 128;
            const float l = du == 0 && dv == 0 ? 4.9f : 2.0f;
            env.at<cv::Vec3f>(v, u) = cv::Vec3f(l, l, l);
            confidence.at<float>(v, u) = 0.11f;
        }
    const double blind = rad2deg(angle_between(find_dominant_light(env).direction, sun));
    const DominantLight sure = find_dominant_light(env, confidence, kDominantLightMinConfidence);
    const double off = rad2deg(angle_between(sure.direction, sun));
    std::printf("the dominant light %.1f deg from the sun without confidence, %.2f deg with it\n", blind, off);
    EXPECT_GT(blind, 150);  // the fault this guards against is real in this map
    EXPECT_LT(off, 1.4);
    // Only unsure texels: no light at all, not a guess.
    EXPECT_EQ(cv::norm(find_dominant_light(env, cv::Mat(64, 128, CV_32F, cv::Scalar(0.01)), 0.05).direction), 0);
    EXPECT_THROW(find_dominant_light(env, cv::Mat(32, 64, CV_32F, cv::Scalar(1)), 0.05), Error);
}
