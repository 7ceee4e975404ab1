// Diffuse and glossy pre-convolution against the brute-force references, on constant maps
// (white furnace) and on the eight real HDRIs.
#include "core/envmap.hpp"
#include "core/error.hpp"
#include "imageio/imageio.hpp"
#include "lighting/lights.hpp"
#include "lighting/prefilter.hpp"
#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cstdio>
#include <map>

using namespace pt;

namespace {
// The HDRIs at a few sizes, loaded once per suite run.
const cv::Mat& hdri(const std::string& name, int height) {
    static std::map<std::pair<std::string, int>, cv::Mat> cache;
    cv::Mat& m = cache[{name, height}];
    if (m.empty()) {
        static std::map<std::string, cv::Mat> full;
        if (full[name].empty()) full[name] = load_image(fixtures::hdri(name));
        m = envmap_resample(full[name], height);
    }
    return m;
}
}  // namespace

TEST(ShBasis, GenericBasisMatchesTheNineTermsAndIsOrthonormal) {
    for (const Vec3& d : {Vec3(0, 0, 1), normalized(Vec3(1, -2, 0.5)), normalized(Vec3(-0.3, 0.1, -0.9))}) {
        double y[81];
        sh_basis(8, d, y);
        const auto y9 = sh9_basis(d);
        for (int k = 0; k < 9; ++k) EXPECT_NEAR(y[k], y9[k], 1e-5) << k;  // sh9_basis has 6 digits
    }
    // Projecting a map of Y_lm gives 1 at (l,m) and 0 elsewhere: quadrature on 256 rows is
    // good to 1e-3 for l <= 4.
    for (int idx : {0, 3, 6, 13, 20, 24}) {
        cv::Mat env(256, 512, CV_32FC3);
        double y[25];
        for (int v = 0; v < env.rows; ++v)
            for (int u = 0; u < env.cols; ++u) {
                sh_basis(4, envmap_direction(u, v, env.cols, env.rows), y);
                env.at<cv::Vec3f>(v, u) = cv::Vec3f::all(float(y[idx]));
            }
        const ShCoeffs sh = sh_project(env, 4);
        for (int k = 0; k < 25; ++k) EXPECT_NEAR(sh.c[k][0], k == idx ? 1.0 : 0.0, 1e-3) << idx << " " << k;
    }
}

TEST(ShProjection, TabulatedProjectionEqualsTheDirectSum) {
    const cv::Mat& env = hdri("sunset", 64);
    Sh9 direct{};
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) {
            const auto y = sh9_basis(envmap_direction(u, v, env.cols, env.rows));
            const cv::Vec3f L = env.at<cv::Vec3f>(v, u);
            for (int k = 0; k < 9; ++k) direct[k] += cv::Vec3d(L[0], L[1], L[2]) * (y[k] * envmap_texel_solid_angle(v, env.cols, env.rows));
        }
    const Sh9 fast = sh9_project(env);
    // Float row sums against double: 1e-5 of the DC term.
    for (int k = 0; k < 9; ++k)
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(fast[k][c], direct[k][c], 1e-5 * std::abs(direct[0][c])) << k;
}

TEST(ShRotation, RotatedCoefficientsDescribeTheRotatedFunction) {
    const ShCoeffs sh = sh_project(hdri("city", 32), 2);
    const Mat3 R(0, -1, 0, 0, 0, 1, -1, 0, 0);  // a proper rotation
    const ShCoeffs r = sh_rotate(sh, R);
    for (const Vec3& d : {Vec3(0, 0, 1), normalized(Vec3(1, 2, 3)), normalized(Vec3(-1, 0.2, -0.4))})
        EXPECT_NEAR(sh_radiance(r, R * d)[1], sh_radiance(sh, d)[1], 1e-9 + 1e-6 * std::abs(sh.c[0][1]));
}

TEST(WhiteFurnace, ConstantMapGivesPiLEverywhereByEveryMethod) {
    const float L = 2.5f;
    const cv::Mat env(32, 64, CV_32FC3, cv::Scalar::all(L));
    const double E = kPi * L;
    // SH at orders 2 and 4, evaluated and as maps: the quadrature of 32 rows is good to 1e-3.
    for (int order : {2, 4}) {
        const ShCoeffs sh = sh_project(env, order);
        for (const Vec3& n : {Vec3(0, 0, 1), normalized(Vec3(1, -2, 3)), Vec3(0, -1, 0)}) EXPECT_NEAR(sh_irradiance(sh, n)[0], E, 1e-3 * E);
        cv::Mat m = sh_irradiance_map(sh, 16);
        double lo, hi;
        cv::minMaxLoc(m.reshape(1), &lo, &hi);
        EXPECT_NEAR(lo, E, 2e-3 * E);
        EXPECT_NEAR(hi, E, 2e-3 * E);
    }
    for (const cv::Mat& m : {irradiance_brute_force(env, 8), irradiance_downscale_blur(env, 8)}) {
        double lo, hi;
        cv::minMaxLoc(m.reshape(1), &lo, &hi);
        EXPECT_NEAR(lo, E, 2e-3 * E);  // the quadrature of the cosine over 32 rows
        EXPECT_NEAR(hi, E, 2e-3 * E);
    }
    // Normalised lobes return L itself.
    const PrefilterChain phong(32, default_phong_lobes()), ggx(32, default_ggx_lobes());
    std::vector<cv::Mat> maps = phong.apply(env);
    for (const cv::Mat& m : ggx.apply(env)) maps.push_back(m);
    maps.push_back(prefilter_brute_force(env, phong_lobe(64), 8));
    maps.push_back(prefilter_brute_force(env, ggx_lobe(0.5), 8));
    maps.push_back(radial_blur_3axis(env, phong_lobe(16)));
    for (const cv::Mat& m : maps) {
        double lo, hi;
        cv::minMaxLoc(m.reshape(1), &lo, &hi);
        EXPECT_NEAR(lo, L, 1e-4 * L);
        EXPECT_NEAR(hi, L, 1e-4 * L);
    }
}

// Ramamoorthi and Hanrahan report 9 terms within about 1% on average and 5% at worst of
// the irradiance. On these HDRIs that holds only where no small bright source dominates:
// a sun's clamped cosine needs more bands. What holds on all eight maps (measured, with
// margin): order 2 within 10% mean and 30% worst (both relative to the mean irradiance);
// order 8 within 2% mean. The sun-free residual (the ambient after light extraction) meets
// their 1% / 5% on city and sunset (night's residual measured 1.6% / 5.5%).
TEST(ShIrradiance, NineTermsAgainstBruteForceOnTheHdris) {
    for (const char* name : fixtures::kHdris) {
        const cv::Mat& env = hdri(name, 64);
        const cv::Mat ref = irradiance_brute_force(env, 16);
        const MapError e2 = map_error(irradiance_sh(env, 2, 16), ref);
        const MapError e8 = map_error(irradiance_sh(env, 8, 16), ref);
        EXPECT_LT(e2.mean, 0.10) << name;
        EXPECT_LT(e2.max, 0.30) << name;
        EXPECT_LT(e8.mean, 0.02) << name;
        EXPECT_LT(e8.mean, e2.mean) << name;
        // The paper's downscale-and-blur is worse than 9 terms on every map.
        EXPECT_GT(map_error(irradiance_downscale_blur(env, 16), ref).mean, e2.mean) << name;
    }
    for (const char* name : {"city", "sunset"}) {
        const cv::Mat ambient = extract_lights(hdri(name, 256)).ambient;
        const cv::Mat small = envmap_resample(ambient, 64);
        const MapError e = map_error(irradiance_sh(small, 2, 16), irradiance_brute_force(small, 16));
        EXPECT_LT(e.mean, 0.015) << name;
        EXPECT_LT(e.max, 0.05) << name;
    }
}

TEST(ShIrradiance, OrderForABudgetIsTheLowestThatMeetsIt) {
    for (const char* name : {"sunset", "studio"}) {
        const cv::Mat& env = hdri(name, 64);
        const cv::Mat ref = irradiance_brute_force(env, 16);
        const ShOrderChoice c = sh_order_for_budget(env, ref, 0.01);
        ASSERT_TRUE(c.met || c.order == 8) << name;
        if (c.met) EXPECT_LE(c.error.mean, 0.01);
        // The next lower candidate misses the budget.
        const int lower = c.order == 1 ? 0 : (c.order == 2 ? 1 : c.order - 2);
        if (lower >= 1 && c.met) EXPECT_GT(map_error(irradiance_sh(env, lower, 16), ref).mean, 0.01) << name;
    }
}

// The chain against the brute force over a finer map (2x the chain's finest source), at
// each level's texel centres. Tolerance 2% mean error (of the mean) per level, on a map with
// a sun (sunset) and on the interior, whose lamp is brighter per texel than any sun here:
// without the hot-texel points its sub-texel position alone cost 3.5% at n = 16.
TEST(GlossyChain, PhongLevelsMatchBruteForce) {
    for (const char* name : {"sunset", "interior"}) {
        const cv::Mat& env = hdri(name, 64);
        const std::vector<Lobe> lobes = {phong_lobe(4), phong_lobe(16), phong_lobe(64)};
        ChainOptions o;
        o.min_src_height = 32;
        const PrefilterChain chain(64, lobes, o);
        const auto levels = chain.apply(env);
        for (size_t i = 0; i < lobes.size(); ++i) {
            ASSERT_EQ(levels[i].rows, chain.level_height(int(i)));
            const MapError e = map_error(levels[i], prefilter_brute_force(env, lobes[i], levels[i].rows));
            EXPECT_LT(e.mean, 0.02) << name << " n=" << lobes[i].param;
        }
    }
}

TEST(GlossyChain, GgxLevelsMatchBruteForce) {
    const cv::Mat& env = hdri("city", 64);
    ChainOptions o;
    o.min_src_height = 32;
    const PrefilterChain chain(64, default_ggx_lobes(), o);
    const auto levels = chain.apply(env);
    for (size_t i = 0; i < levels.size(); ++i) {
        // The chain drops the tail below 1e-4 of the peak: 1.5% mean error allowed.
        const MapError e = map_error(levels[i], prefilter_brute_force(env, chain.lobes()[i], levels[i].rows));
        EXPECT_LT(e.mean, 0.015) << "roughness " << chain.lobes()[i].param;
    }
}

TEST(GlossyChain, ThreeAxisRadialBlurIsTheLessExactBaseline) {
    const cv::Mat& env = hdri("sunset", 64);
    const Lobe lobe = phong_lobe(16);
    const cv::Mat ref = prefilter_brute_force(env, lobe, 16);
    const cv::Mat chain = PrefilterChain(64, {lobe}).apply(env)[0];
    ASSERT_EQ(chain.rows, 16);
    const MapError blur = map_error(radial_blur_3axis(envmap_resample(env, 16), lobe), ref);
    EXPECT_LT(map_error(chain, ref).mean, blur.mean);
}

TEST(GlossyChain, RefusesBadInput) {
    EXPECT_THROW(PrefilterChain(48, default_phong_lobes()), Error);  // not a power of two
    EXPECT_THROW(PrefilterChain(64, {}), Error);
    const PrefilterChain chain(32, {phong_lobe(8)});
    EXPECT_THROW(chain.apply(cv::Mat(16, 32, CV_32FC3, cv::Scalar::all(1))), Error);
    EXPECT_THROW(ggx_lobe(0), Error);
    EXPECT_THROW(sh_project(cv::Mat(16, 16, CV_32FC3), 2), Error);
    EXPECT_THROW(sh_project(cv::Mat(16, 32, CV_32FC3), 9), Error);
}

// "Model no more than a scene needs": the SH order each HDRI needs for 1% mean irradiance
// error (64-row maps, brute force at 16 rows), for the whole map and for its ambient after
// light extraction. Printed for the report; asserted: each choice meets the budget (or is the
// highest order), and the ambient never needs more bands than the whole map.
TEST(ShIrradiance, OrderEachHdriNeedsWithAndWithoutItsLights) {
    for (const char* name : fixtures::kHdris) {
        const cv::Mat& env = hdri(name, 64);
        const ShOrderChoice whole = sh_order_for_budget(env, irradiance_brute_force(env, 16), 0.01);
        const cv::Mat ambient = envmap_resample(extract_lights(hdri(name, 256)).ambient, 64);
        const ShOrderChoice amb = sh_order_for_budget(ambient, irradiance_brute_force(ambient, 16), 0.01);
        std::printf("[ order ] %-9s whole map: l=%d (%.2f%% mean, %.2f%% max)  ambient: l=%d (%.2f%% mean, %.2f%% max)\n", name,
                    whole.order, 100 * whole.error.mean, 100 * whole.error.max, amb.order, 100 * amb.error.mean, 100 * amb.error.max);
        EXPECT_TRUE(whole.met || whole.order == kMaxShOrder) << name;
        EXPECT_TRUE(amb.met || amb.order == kMaxShOrder) << name;
        EXPECT_LE(amb.order, whole.order) << name;
    }
}

// The sharp levels (n = 256 and 1024, 64 rows out from 64- and 128-row sources) against the
// brute-force sum over the whole 256x128 map, at 400 texels: 300 spread over the map and 100
// around each map's brightest texel, where the lobe's slope makes errors largest. Tolerance
// 2% mean error relative to the mean of the sampled references, on a sun map and the interior.
TEST(GlossyChain, SharpPhongLevelsMatchBruteForceAtSampledTexels) {
    for (const char* name : {"sunrise", "interior"}) {
        const cv::Mat& env = hdri(name, 128);
        const std::vector<Lobe> lobes = {phong_lobe(256), phong_lobe(1024)};
        const PrefilterChain chain(128, lobes);
        const auto levels = chain.apply(env);
        cv::Point peak;
        cv::Mat lum;
        cv::cvtColor(env, lum, cv::COLOR_RGB2GRAY);
        cv::minMaxLoc(lum, nullptr, nullptr, nullptr, &peak);
        const Vec3 sun = envmap_direction(peak.x, peak.y, env.cols, env.rows);
        std::vector<Vec3> dirs;
        std::vector<double> omegas;
        std::vector<cv::Vec3d> radiance;
        for (int v = 0; v < env.rows; ++v)
            for (int u = 0; u < env.cols; ++u) {
                dirs.push_back(envmap_direction(u, v, env.cols, env.rows));
                omegas.push_back(envmap_texel_solid_angle(v, env.cols, env.rows));
                const cv::Vec3f L = env.at<cv::Vec3f>(v, u);
                radiance.emplace_back(L[0], L[1], L[2]);
            }
        for (size_t i = 0; i < lobes.size(); ++i) {
            const cv::Mat& m = levels[i];
            std::vector<cv::Point> texels;
            for (int k = 0; k < 300; ++k) texels.push_back({(k * 37) % m.cols, (k * 11) % m.rows});
            const cv::Point2d s = envmap_texel(sun, m.cols, m.rows);
            for (int k = 0; k < 100; ++k)
                texels.push_back({((int(s.x) + k % 10 - 5) % m.cols + m.cols) % m.cols, std::clamp(int(s.y) + k / 10 - 5, 0, m.rows - 1)});
            double sum_ref = 0, sum_err = 0;
            for (const cv::Point& t : texels) {
                const Vec3 n = envmap_direction(t.x, t.y, m.cols, m.rows);
                cv::Vec3d acc(0, 0, 0);
                double sw = 0;
                for (size_t k = 0; k < dirs.size(); ++k) {
                    const double c = n.dot(dirs[k]);
                    if (c <= 0) continue;
                    const double w = lobes[i].weight(c) * omegas[k];
                    acc += radiance[k] * w;
                    sw += w;
                }
                const double ref = luminance(acc / sw);
                const cv::Vec3f got = m.at<cv::Vec3f>(t.y, t.x);
                sum_ref += ref;
                sum_err += std::abs(luminance({got[0], got[1], got[2]}) - ref);
            }
            EXPECT_LT(sum_err / sum_ref, 0.02) << name << " n=" << lobes[i].param;
            std::printf("[ sharp ] %-9s n=%-5g %dx%d from %d rows: %.2f%% mean error at sampled texels\n", name, lobes[i].param, m.cols, m.rows,
                        chain.source_height(int(i)), 100 * sum_err / sum_ref);
        }
    }
}
