// A black glossy (dielectric) probe sphere instead of the chrome ball: R0 = 0.04 grey with
// Schlick's Fresnel rise toward the rim. The studio films it with Rig::reflectance_at, the
// unwrap divides each texel by it; these tests measure what it costs against the chrome ball
// filmed by the same camera, from the same pose, at the same exposure.
#include "core/envmap.hpp"
#include "core/error.hpp"
#include "lighting/sh.hpp"
#include "studio/studio.hpp"
#include "env_measures.hpp"
#include "fixtures.hpp"
#include "unwrap/unwrap.hpp"

#include <gtest/gtest.h>
#include <algorithm>
#include <cstdio>

using namespace pt;

namespace {

// The reference ball: constant 0.8, an idealised mirror (the rig's default is real chrome,
// Fresnel 1; these figures compare the black ball's model with the constant one).
Rig chrome_rig() {
    Rig r;
    r.sphere_fresnel = 0;
    return r;
}

Rig black_rig() {
    Rig r;
    r.sphere_reflectance = Vec3(0.04, 0.04, 0.04);
    r.sphere_fresnel = 1;
    return r;
}

// ideal: the reflectance model alone (the camera body hides the sun's reflection from views
// opposite it, and the table's parallax and the lens's falloff are not the Fresnel's); false:
// the studio's realistic default world, for the companion tests that measure the whole.
Studio make_studio(const std::string& hdri, const Rig& rig, bool ideal = true) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri(hdri);
    o.rig = rig;
    if (ideal) o.ideal();
    return Studio(o, CameraModel::pinhole_from_fov(1280, 720, 60));
}

UnwrapResult unwrap_with(const Studio& studio, const Rig& rig, const Pose& pose, double exposure, int H, uint64_t seed = 3) {
    const cv::Mat frame = studio.render(pose, exposure, seed);
    UnwrapOptions u;
    u.env_height = H;
    u.exposure_s = exposure;
    u.response = studio.options().response;
    u.want_codes = true;
    return unwrap(frame, studio.camera(), rig, pose, u);
}

struct Errors {
    size_t count = 0;
    double median = 0, p95 = 0;
};

Errors summarize(std::vector<double> rel) {
    Errors e;
    e.count = rel.size();
    if (rel.empty()) return e;
    std::sort(rel.begin(), rel.end());
    e.median = rel[rel.size() / 2], e.p95 = rel[rel.size() * 95 / 100];
    return e;
}

// Texels the sphere shows well (confidence >= 0.5 of its best) with no tap clipped (code 255)
// or black (code 0), as the existing unwrap tests compare.
cv::Mat usable(const UnwrapResult& r) {
    double best = 0;
    cv::minMaxLoc(r.confidence, nullptr, &best);
    cv::Mat ok(r.confidence.size(), CV_8U, cv::Scalar(0));
    for (int v = 0; v < ok.rows; ++v)
        for (int u = 0; u < ok.cols; ++u) {
            const cv::Vec3b lo = r.code_min.at<cv::Vec3b>(v, u), hi = r.code_max.at<cv::Vec3b>(v, u);
            ok.at<uint8_t>(v, u) = r.confidence.at<float>(v, u) >= 0.5 * best && std::max({hi[0], hi[1], hi[2]}) < 255 &&
                                   std::min({lo[0], lo[1], lo[2]}) > 0;
        }
    return ok;
}

// Relative luminance error over the texels of `mask` whose incidence passes keep(cos_i).
template <typename Keep>
Errors relative_errors(const UnwrapResult& r, const cv::Mat& mask, const cv::Mat& truth, const Pose& pose, const Rig& rig, Keep keep) {
    const Vec3 C = pose.camera_center_m();
    std::vector<double> rel;
    for (int v = 0; v < truth.rows; ++v)
        for (int u = 0; u < truth.cols; ++u) {
            if (!mask.at<uint8_t>(v, u)) continue;
            Vec3 n;
            double cos_i = 0;
            if (!mirror_normal(C, rig.sphere_center_m, rig.sphere_radius_m, envmap_direction(u, v, truth.cols, truth.rows), n, cos_i))
                continue;
            if (!keep(cos_i)) continue;
            const double t = luminance(cv::Vec3d(truth.at<cv::Vec3f>(v, u)));
            const double got = luminance(cv::Vec3d(r.env.at<cv::Vec3f>(v, u)));
            rel.push_back(std::abs(got - t) / std::max(t, 1e-6));
        }
    return summarize(rel);
}

const auto all_texels = [](double) { return true; };

using fixtures::sun_energy;

// The black sphere and the chrome ball filmed at the scene's exposure from the first orbit
// pose, unwrapped into 64 rows and scored over the texels usable in both frames.
void black_sphere_unwraps(bool ideal, double median_below, double p95_below) {
    for (const char* hdri : {"courtyard", "sunset"}) {
        const Studio chrome = make_studio(hdri, chrome_rig(), ideal), black = make_studio(hdri, black_rig(), ideal);
        const Pose pose = orbit_poses(chrome_rig(), SequenceOptions())[0];
        const double exposure = chrome.suggested_exposure();
        const int H = 64;
        const cv::Mat truth = chrome.truth_environment(H);
        const UnwrapResult rc = unwrap_with(chrome, chrome_rig(), pose, exposure, H), rb = unwrap_with(black, black_rig(), pose, exposure, H);
        const cv::Mat mc = usable(rc), mb = usable(rb), both = mc & mb;
        const Errors ec = relative_errors(rc, both, truth, pose, chrome_rig(), all_texels);
        const Errors eb = relative_errors(rb, both, truth, pose, black_rig(), all_texels);
        std::printf("%s%s: usable chrome %d black %d both %zu; chrome median %.4f p95 %.4f | black median %.4f p95 %.4f\n",
                    ideal ? "" : "realistic world, ", hdri, cv::countNonZero(mc), cv::countNonZero(mb), ec.count, ec.median, ec.p95,
                    eb.median, eb.p95);
        ASSERT_GT(eb.count, 1000u) << hdri;
        EXPECT_LT(eb.median, median_below) << hdri;
        EXPECT_LT(eb.p95, p95_below) << hdri;
    }
}

// The sunset's sun in one 8-bit frame from 0.5 m, the camera azimuth_deg from the sun's side
// of the ball (0: its reflection at the ball's centre): the energy ratio to the HDRI's sun at
// 0.003 s (both within short_tolerance), 0.048 s (black within 10%, chrome below 0.5) and the
// scene's exposure (black at least 0.2 more).
void black_sphere_keeps_the_sun(bool ideal, double azimuth_deg, double short_tolerance) {
    const Studio chrome = make_studio("sunset", chrome_rig(), ideal), black = make_studio("sunset", black_rig(), ideal);
    const DominantLight sun = chrome.dominant_light();
    const Vec3 S = chrome_rig().sphere_center_m;
    const double az = std::atan2(sun.direction[1], sun.direction[0]) + deg2rad(azimuth_deg);
    const Pose pose = look_at(S + normalized(Vec3(std::cos(az), std::sin(az), 0.6)) * 0.5, S, Vec3(0, 0, 1));
    const int H = 256;
    const double truth = sun_energy(chrome.truth_environment(H), sun.direction);
    auto ratios = [&](double exposure) {
        const double rc = sun_energy(unwrap_with(chrome, chrome_rig(), pose, exposure, H).env, sun.direction) / truth;
        const double rb = sun_energy(unwrap_with(black, black_rig(), pose, exposure, H).env, sun.direction) / truth;
        std::printf("%ssun energy ratio at exposure %.4g s: chrome %.3f, black %.3f\n", ideal ? "" : "realistic world, ", exposure, rc, rb);
        return std::make_pair(rc, rb);
    };
    const auto both = ratios(0.003);
    EXPECT_NEAR(both.first, 1.0, short_tolerance);
    EXPECT_NEAR(both.second, 1.0, short_tolerance);
    const auto kept = ratios(0.048);
    EXPECT_NEAR(kept.second, 1.0, 0.10);
    EXPECT_LT(kept.first, 0.5);
    const auto scene = ratios(chrome.suggested_exposure());
    EXPECT_GT(scene.second, scene.first + 0.2);
}

}  // namespace

TEST(Rig, ReflectanceAtIsSchlickOrConstant) {
    const Rig black = black_rig(), chrome = chrome_rig();
    EXPECT_NEAR(black.reflectance_at(1)[0], 0.04, 1e-12);                               // normal incidence: R0
    EXPECT_NEAR(black.reflectance_at(0.5)[1], 0.04 + 0.96 * std::pow(0.5, 5), 1e-12);  // 60 deg: 0.07
    EXPECT_NEAR(black.reflectance_at(0)[2], 1.0, 1e-12);                                // grazing: 1
    EXPECT_NEAR(black.reflectance_at(-0.3)[0], 1.0, 1e-12);                             // clamped
    for (double c : {0.0, 0.3, 1.0}) EXPECT_EQ(chrome.reflectance_at(c)[0], 0.8);
    Rig bad = black;
    bad.sphere_fresnel = 1.5;
    EXPECT_THROW(bad.validate("rig.json"), Error);
}

// The black sphere filmed at the chrome ball's exposure (the camera set for the scene, the
// studio's suggested exposure), 1280x720, 60 deg, the first orbit pose, one 8-bit sRGB frame
// with the studio's noise (read 0.002, shot 0.0005), a 64-row map (as
// Unwrap.StudioFrameAgainstTheTruth). Both compared over the texels usable in both frames
// (the black sphere loses its darkest texels to code 0). Measured (usable texels chrome /
// black / both; median, p95 relative luminance error chrome | black):
//   courtyard: 4988 / 2324 / 1484; chrome 0.044, 0.28 | black 0.128, 0.55
//   sunset:       5409 / 5337 / 4662; chrome 0.021, 0.14 | black 0.086, 0.36
// Tolerances: black median 0.20, p95 0.80 (~1.5x the measured: the noise and the 8-bit steps
// are up to 20x larger in radiance units behind R0 = 0.04 than behind 0.8).
TEST(GlossySphere, BlackSphereUnwrapsToTheTruth) { black_sphere_unwraps(true, 0.20, 0.80); }

// Without noise and 8-bit steps (unwrap_radiance of the studio's radiance image) the
// black sphere's unwrap is the chrome ball's: the Fresnel model itself costs nothing.
// Courtyard, first orbit pose, 64 rows, texels with confidence >= 0.5 of the best. Measured:
// chrome median 0.037 p95 0.50, black 0.038 / 0.50 (6093 texels; the p95 is the HDRI's edges).
// Tolerance: median and p95 within 0.01 (absolute) of the chrome ball's.
TEST(GlossySphere, NoiseFreeBlackSphereMatchesTheChromeBall) {
    const int H = 64;
    const Pose pose = orbit_poses(chrome_rig(), SequenceOptions())[0];
    auto errors = [&](const Rig& rig) {
        const Studio studio = make_studio("courtyard", rig);
        UnwrapOptions u;
        u.env_height = H;
        const UnwrapResult r = unwrap_radiance(studio.render_radiance(pose), studio.camera(), rig, pose, u);
        double best = 0;
        cv::minMaxLoc(r.confidence, nullptr, &best);
        const cv::Mat mask = r.confidence >= 0.5 * best;
        return relative_errors(r, mask, studio.truth_environment(H), pose, rig, all_texels);
    };
    const Errors ec = errors(chrome_rig()), eb = errors(black_rig());
    std::printf("noise-free: chrome median %.4f p95 %.4f | black median %.4f p95 %.4f (%zu texels)\n", ec.median, ec.p95,
                eb.median, eb.p95, eb.count);
    ASSERT_GT(eb.count, 1000u);
    EXPECT_NEAR(eb.median, ec.median, 0.01);
    EXPECT_NEAR(eb.p95, ec.p95, 0.01);
}

// Dividing by R0 alone (a rig.json that forgets "fresnel") at the grazing texels (incidence
// beyond 60 deg, where Schlick's R is 0.07 to 0.5): the error there is at least the Fresnel
// rise, 1.75x and more. Courtyard, the first orbit pose, the scene's exposure, one frame, a
// 128-row map. Measured over 2058 grazing texels: median 0.12 (p95 1.0) with R(theta), 2.33
// (p95 6.7) with the constant. Tolerances: with R(theta) the grazing median below 20%; with
// the constant above 60% and at least 4x worse.
TEST(GlossySphere, ConstantReflectanceIsClearlyWorseAtGrazingTexels) {
    const Studio black = make_studio("courtyard", black_rig());
    const Pose pose = orbit_poses(black_rig(), SequenceOptions())[0];
    const double exposure = black.suggested_exposure();
    const int H = 128;
    const cv::Mat truth = black.truth_environment(H);
    Rig constant = black_rig();
    constant.sphere_fresnel = 0;
    const auto grazing = [](double cos_i) { return cos_i < 0.5; };
    const UnwrapResult rf = unwrap_with(black, black_rig(), pose, exposure, H), rk = unwrap_with(black, constant, pose, exposure, H);
    const cv::Mat mask = usable(rf);  // the same frame: the same codes, the same texels
    const Errors ef = relative_errors(rf, mask, truth, pose, black_rig(), grazing);
    const Errors ek = relative_errors(rk, mask, truth, pose, black_rig(), grazing);
    std::printf("grazing (> 60 deg): %zu texels, Fresnel median %.4f p95 %.4f | constant median %.4f p95 %.4f\n", ef.count,
                ef.median, ef.p95, ek.median, ek.p95);
    ASSERT_GT(ef.count, 1000u);
    EXPECT_LT(ef.median, 0.20);
    EXPECT_GT(ek.median, 0.60);
    EXPECT_GT(ek.median, 4 * ef.median);
}

// The sunset's sun in one 8-bit frame, seen near the sphere's centre (camera opposite the sun,
// as Unwrap.SunDirectionAndEnergyMatchTheHdri): energy ratio to the HDRI's sun (3 deg cone
// minus the sky ring). Measured over exposures 0.003 * 2^k s: the chrome ball keeps it within
// 12% up to 0.006 s (0.63 at 0.012, 0.32 at 0.048), the black sphere (R0 = 0.04 there) within
// 5% up to 0.096 s (0.69 at 0.192): 16x longer. At the scene's exposure (the studio's
// suggestion, 0.84 s) both clip it: chrome -0.004 (nothing left above the sky), black 0.37.
// Tolerances: at 0.003 s both within 10%; at 0.048 s black within 10%, chrome below 0.5; at
// the scene's exposure the black sphere keeps at least 0.2 more.
TEST(GlossySphere, BlackSphereKeepsTheSunTheChromeBallClips) { black_sphere_keeps_the_sun(true, 0, 0.10); }

// Noise amplification: two frames of the same view with different noise seeds; the median
// |difference| of a texel's luminance (radiance units) over the well-covered texels, black
// over chrome (courtyard, scene exposure, 128 rows). Read noise alone would grow 20x (0.8 /
// 0.04); shot noise, which dominates the chrome ball's brighter pixels, grows only
// sqrt(20) ~ 4.5x. Measured: chrome 0.0030, black 0.0264, 8.75x.
// Tolerance: between 3x and 20x.
TEST(GlossySphere, NoiseGrowsBehindTheSmallReflectance) {
    const int H = 128;
    auto median_noise = [&](const Rig& rig) {
        const Studio studio = make_studio("courtyard", rig);
        const Pose pose = orbit_poses(rig, SequenceOptions())[0];
        const double exposure = make_studio("courtyard", chrome_rig()).suggested_exposure();
        const UnwrapResult a = unwrap_with(studio, rig, pose, exposure, H, 3), b = unwrap_with(studio, rig, pose, exposure, H, 4);
        double best = 0;
        cv::minMaxLoc(a.confidence, nullptr, &best);
        std::vector<double> d;
        for (int v = 0; v < H; ++v)
            for (int u = 0; u < 2 * H; ++u)
                if (a.confidence.at<float>(v, u) >= 0.5 * best)
                    d.push_back(std::abs(luminance(cv::Vec3d(a.env.at<cv::Vec3f>(v, u))) - luminance(cv::Vec3d(b.env.at<cv::Vec3f>(v, u)))));
        std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
        return d[d.size() / 2];
    };
    const double nc = median_noise(chrome_rig()), nb = median_noise(black_rig());
    std::printf("median |frame difference|: chrome %.5f, black %.5f, ratio %.2f\n", nc, nb, nb / nc);
    EXPECT_GT(nb / nc, 3);
    EXPECT_LT(nb / nc, 20);
}

// The realistic default world (the table, the tag and the ball's shadow in the mirror, the
// post, the camera body and its holder, vignetting, chromatic aberration) and the sun
// reflected off the ball's centre, where the camera body is not: the camera stands 60 deg in
// azimuth from the sun, 0.5 m from the ball. Same energy measure as the ideal test above.
// Measured: at 0.003 s chrome 0.911, black 0.866 (the same pose on the ideal studio 0.898,
// 0.888: off the ball's centre the sun's image spreads past the 3 deg cone, the world's
// effects move it by 2%); at 0.048 s chrome 0.233, black 0.943; at the scene's exposure
// chrome 0.003, black 0.257 (ideal studio, this pose: 0.235). Tolerances: at 0.003 s both
// within 15% (10% at the ball's centre); at 0.048 s black within 10%, chrome below 0.5; at the
// scene's exposure black keeps at least 0.2 more.
TEST(GlossySphere, BlackSphereKeepsTheSunOnTheRealisticWorld) { black_sphere_keeps_the_sun(false, 60, 0.15); }

// The black sphere's unwrap against the truth on the realistic default world, as
// BlackSphereUnwrapsToTheTruth (first orbit pose, the scene's exposure, 64 rows, texels usable
// in both frames). The truth is what the ball's centre sees; the unwrap takes the world as
// distant, so the mirrored table below the ball (~3 cm of parallax), the post and the camera
// body (not in the truth) cost both balls alike. Measured (median, p95 chrome | black):
// courtyard 0.053, 0.59 | 0.120, 0.68 (2922 texels, 1484 on the ideal studio); sunset 0.030,
// 0.35 | 0.085, 0.43 (5068). Tolerances: black median 0.20, p95 1.0 (the ideal test's median;
// its p95 0.80 grows with the near world's texels).
TEST(GlossySphere, BlackSphereUnwrapsOnTheRealisticWorld) { black_sphere_unwraps(false, 0.20, 1.0); }
