#include "core/envmap.hpp"
#include "core/response.hpp"

#include <gtest/gtest.h>
#include <random>

using namespace pt;

TEST(EnvMap, TexelDirectionRoundTrip) {
    const int W = 64, H = 32;
    for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
            const cv::Point2d t = envmap_texel(envmap_direction(u, v, W, H), W, H);
            EXPECT_NEAR(t.x, u + 0.5, 1e-9);
            EXPECT_NEAR(t.y, v + 0.5, 1e-9);
        }
}

TEST(EnvMap, ConventionZenithAndAzimuth) {
    // Row 0 is the zenith, azimuth runs from +x toward +y.
    EXPECT_GT(envmap_direction(0, 0, 64, 32)[2], 0.99);
    const Vec3 quarter = envmap_direction(16 - 0.5, 16 - 0.5, 64, 32);
    EXPECT_NEAR(quarter[1], 1.0, 1e-9);
}

TEST(EnvMap, SolidAnglesSumToFourPi) {
    double sum = 0;
    for (int v = 0; v < 37; ++v) sum += 74 * envmap_texel_solid_angle(v, 74, 37);
    EXPECT_NEAR(sum, 4 * kPi, 1e-9);
}

static cv::Vec3d energy(const cv::Mat& env) {
    cv::Vec3d e(0, 0, 0);
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) {
            const cv::Vec3f c = env.at<cv::Vec3f>(v, u);
            e += cv::Vec3d(c[0], c[1], c[2]) * envmap_texel_solid_angle(v, env.cols, env.rows);
        }
    return e;
}

TEST(EnvMap, PyramidLevelsKeepTheEnergy) {
    // A one-texel "sun" 1e4 x brighter than the sky: every level holds the same energy.
    cv::Mat env(128, 256, CV_32FC3, cv::Scalar::all(1.0));
    env.at<cv::Vec3f>(40, 77) = cv::Vec3f(1e4f, 2e4f, 3e4f);
    const EnvPyramid pyr(env);
    ASSERT_EQ(pyr.levels(), 8);
    const cv::Vec3d e0 = energy(env);
    for (int l = 1; l < pyr.levels(); ++l) {
        const cv::Vec3d el = energy(pyr.level(l));
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(el[c] / e0[c], 1.0, 1e-5) << "level " << l;
    }
}

TEST(EnvMap, FootprintSamplingIsAConstantForAConstantMap) {
    const cv::Mat env(64, 128, CV_32FC3, cv::Scalar::all(2.5));
    const EnvPyramid pyr(env);
    std::mt19937 rng(3);
    std::normal_distribution<double> g;
    for (int i = 0; i < 200; ++i) {
        const double z = g(rng), y = g(rng), x = g(rng);  // one draw per declarator, GCC's order of a call's arguments
        const Vec3 d = normalized(Vec3(x, y, z));
        const cv::Vec3f s = pyr.sample(d, std::pow(10.0, -3 + 3.0 * i / 200));
        EXPECT_NEAR(s[0], 2.5, 1e-5);
    }
}

TEST(Response, InverseUndoesForward) {
    for (auto kind : {Response::Kind::Linear, Response::Kind::Srgb, Response::Kind::Gamma}) {
        Response r;
        r.kind = kind;
        for (double x = 0; x <= 1.0; x += 0.01) EXPECT_NEAR(r.to_linear(r.to_code(x)), x, 1e-12);
    }
    Response srgb;
    EXPECT_NEAR(srgb.to_code(0.18), 0.4614, 1e-3);  // 18% grey is code ~118
}
