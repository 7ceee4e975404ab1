#include "core/envmap.hpp"
#include "core/error.hpp"
#include "imageio/imageio.hpp"
#include "lighting/sh.hpp"
#include "studio/studio.hpp"
#include "env_measures.hpp"
#include "fixtures.hpp"
#include "unwrap/unwrap.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <random>

using namespace pt;

TEST(Unwrap, MirrorNormalObeysTheLawOfReflection) {
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    int solved = 0;
    for (int i = 0; i < 2000; ++i) {
        const double sy = g(rng), sx = g(rng);  // one draw per declarator: GCC's order of a call's arguments kept
        const Vec3 S(sx * 0.1, sy * 0.1, 0.05);
        const double r = 0.02 + 0.02 * std::abs(g(rng));
        const double distance = g(rng), cz = g(rng), cy = g(rng), cx = g(rng);
        const Vec3 C = S + normalized(Vec3(cx, cy, cz)) * (r * 1.5 + std::abs(distance));
        const double dz = g(rng), dy = g(rng), dx = g(rng);
        const Vec3 d = normalized(Vec3(dx, dy, dz));
        Vec3 n;
        double cos_i;
        if (!mirror_normal(C, S, r, d, n, cos_i)) continue;
        ++solved;
        const Vec3 P = S + n * r;
        const Vec3 v = normalized(P - C);
        const Vec3 reflected = v - n * (2 * v.dot(n));
        EXPECT_LT(angle_between(reflected, d), 1e-9);
        EXPECT_NEAR(cos_i, -v.dot(n), 1e-9);
    }
    EXPECT_GT(solved, 1900);
}

// The fast solver (warm-started along a sequence of neighbouring directions, as the unwrap's
// rows are, and at the unwrap's 1e-7 rad tolerance) against the earlier Newton/bisection solver
// kept as the reference, over random cameras from just outside the sphere (k = r/D up to
// 0.9989; the unwrap accepts up to 0.999) to far away, and directions over the whole sphere,
// with jumps to between 1e-6 and 0.1 rad inside the rim. Tolerance 1e-7 rad on n, the
// solver's: ~1e-5 of a texel at 128 rows (0.012 rad), far below what a bilinear sample
// resolves (measured worst 2.5e-8). Same blind verdict except within 1e-9 rad of the rim,
// where the two round differently.
TEST(Unwrap, FastMirrorSolverAgreesWithTheReference) {
    std::mt19937 rng(11);
    std::normal_distribution<double> g;
    std::uniform_real_distribution<double> uni(0, 1);
    int compared = 0, near_rim = 0;
    double worst = 0;
    for (int cfg = 0; cfg < 300; ++cfg) {
        const double sy = g(rng), sx = g(rng);  // one draw per declarator: GCC's order of a call's arguments kept
        const Vec3 S(sx * 0.1, sy * 0.1, 0.05);
        const double r = 0.02 + 0.02 * std::abs(g(rng));
        const double D = r * (cfg % 3 == 0 ? 1.0011 + 0.2 * uni(rng) : 1.5 + 40 * uni(rng));
        const double cz = g(rng), cy = g(rng), cx = g(rng);
        const Vec3 C = S + normalized(Vec3(cx, cy, cz)) * D;
        const Vec3 ah = normalized(C - S);
        const double rim = kPi - std::asin(r / D);  // gamma of the rim
        MirrorSolver solver(C, S, r, 1e-7);
        // A random walk of directions (neighbours, as in a row), with jumps to the rim.
        const double dz = g(rng), dy = g(rng), dx = g(rng);
        Vec3 d = normalized(Vec3(dx, dy, dz));
        for (int j = 0; j < 200; ++j) {
            if (j % 50 == 49) {
                // Just inside the rim: gamma = rim - eps, eps down to 1e-6 rad.
                const Vec3 e = normalized(d - ah * d.dot(ah));
                const double gam = rim - std::pow(10.0, -6 + 5 * uni(rng));
                d = ah * std::cos(gam) + e * std::sin(gam);
                ++near_rim;
            } else {
                const double sz = g(rng), sy = g(rng), sx = g(rng);
                d = normalized(d + Vec3(sx, sy, sz) * 0.02);
            }
            Vec3 nf, nr;
            double cf = 0, cr = 0;
            const bool okf = solver.solve(d, nf, cf), okr = mirror_normal_reference(C, S, r, d, nr, cr);
            if (std::abs(angle_between(d, ah) - rim) > 1e-9) ASSERT_EQ(okf, okr) << cfg << " " << j;
            if (!okf || !okr) continue;
            ++compared;
            worst = std::max(worst, angle_between(nf, nr));
            EXPECT_LT(angle_between(nf, nr), 1e-7) << cfg << " " << j;
            EXPECT_NEAR(cf, cr, 1e-7);
        }
    }
    EXPECT_GT(compared, 40000);
    EXPECT_GT(near_rim, 1000);
    std::printf("fast vs reference: worst %.6g rad over %d solves\n", worst, compared);
}

// The warm start pays: along an unwrap row a solve needs about one Newton step.
TEST(Unwrap, FastMirrorSolverNeedsFewSteps) {
    const Vec3 S(0, 0, 0.05), C(0.3, -0.4, 0.25);
    MirrorSolver solver(C, S, 0.03, 1e-7);
    int solved = 0;
    for (int v = 0; v < 128; ++v) {
        solver.reset();
        for (int u = 0; u < 256; ++u) {
            Vec3 n;
            double ci;
            solved += solver.solve(envmap_direction(u, v, 256, 128), n, ci);
        }
    }
    // Measured 1.00 steps a solve; 1.5 would mean the warm start or the stopping rule went wrong.
    const double steps = static_cast<double>(solver.iterations()) / solved;
    std::printf("%.2f Newton steps a solve over %d texels\n", steps, solved);
    EXPECT_LT(steps, 1.5);
}

namespace {

struct Capture {
    cv::Mat frame;
    UnwrapResult result;
    cv::Mat truth;
    Studio* studio;
};

StudioOptions sunset_options() {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    // The unwrap against the HDRI it inverts: no camera body, table parallax or lens falloff,
    // which no unwrap can undo (the demo measures them).
    o.ideal();
    return o;
}

UnwrapResult unwrap_frame(const Studio& studio, const Pose& pose, double exposure, int height, uint64_t seed = 3) {
    const cv::Mat frame = studio.render(pose, exposure, seed);
    UnwrapOptions u;
    u.env_height = height;
    u.exposure_s = exposure;
    u.response = studio.options().response;
    return unwrap(frame, studio.camera(), studio.options().rig, pose, u);
}

}  // namespace

TEST(Unwrap, WhiteFurnaceGivesConstantRadiance) {
    const std::string hdri = fixtures::scratch("unwrap-furnace") + "/white.exr";
    save_image(cv::Mat(64, 128, CV_32FC3, cv::Scalar::all(2.0)), hdri, true);
    StudioOptions o;
    o.hdri_path = hdri;
    o.noise_sigma = o.shot_noise = 0;
    o.ideal();  // the unwrap's geometry and radiometry alone: nothing but the HDRI in the mirror, a perfect lens
    o.response.kind = Response::Kind::Linear;
    const Studio studio(o, CameraModel::pinhole_from_fov(640, 480, 50));
    const Pose pose = orbit_poses(o.rig, SequenceOptions())[0];
    const double exposure = 0.25;  // 2.0 * 0.8 * 0.25 = 0.4 linear: no clipping
    const UnwrapResult r = unwrap_frame(studio, pose, exposure, 64);
    int covered = 0;
    for (int v = 0; v < 64; ++v)
        for (int u = 0; u < 128; ++u) {
            if (r.confidence.at<float>(v, u) <= 0) continue;
            ++covered;
            // 8-bit quantisation of 0.4: half a code in 102 is 0.5%.
            EXPECT_NEAR(r.env.at<cv::Vec3f>(v, u)[0], 2.0, 0.02) << u << "," << v;
        }
    EXPECT_GT(covered, 64 * 128 * 0.8);
}

TEST(Unwrap, StudioFrameAgainstTheTruth) {
    // Radiance error over the directions the sphere shows well (confidence >= 0.5 of its
    // best), texels not clipped. Tolerances: median 5%, 95th percentile 35% (edges of bright
    // objects move by a fraction of a texel between the box-filtered truth and the frame).
    const Studio studio(sunset_options(), CameraModel("LENSMODEL_OPENCV5",
                                                      {1000, 1000, 639.5, 359.5, -0.12, 0.05, 0.0005, -0.0003, -0.01}, 1280, 720));
    const Pose pose = orbit_poses(studio.options().rig, SequenceOptions())[0];
    const double exposure = studio.suggested_exposure();
    const int H = 64;
    const UnwrapResult r = unwrap_frame(studio, pose, exposure, H);
    const cv::Mat truth = studio.truth_environment(H);
    double best = 0;
    cv::minMaxLoc(r.confidence, nullptr, &best);
    std::vector<double> rel;
    for (int v = 0; v < H; ++v)
        for (int u = 0; u < 2 * H; ++u) {
            if (r.confidence.at<float>(v, u) < 0.5 * best) continue;
            const double t = luminance(cv::Vec3d(truth.at<cv::Vec3f>(v, u)));
            if (t * exposure * 0.8 > 0.9) continue;  // clipped in the frame
            const double got = luminance(cv::Vec3d(r.env.at<cv::Vec3f>(v, u)));
            rel.push_back(std::abs(got - t) / std::max(t, 1e-6));
        }
    ASSERT_GT(rel.size(), 1000u);
    std::sort(rel.begin(), rel.end());
    const double median = rel[rel.size() / 2], p95 = rel[rel.size() * 95 / 100];
    RecordProperty("median_relative_error", std::to_string(median));
    RecordProperty("p95_relative_error", std::to_string(p95));
    std::printf("unwrap vs truth: %zu texels, median %.4f, p95 %.4f\n", rel.size(), median, p95);
    EXPECT_LT(median, 0.05);
    EXPECT_LT(p95, 0.35);
}


TEST(Unwrap, SunDirectionAndEnergyMatchTheHdri) {
    // A short exposure keeps the sun unclipped. Then the unwrapped sun must sit where the
    // HDRI's is (tolerance 0.5 deg) and carry its energy (tolerance 10%): the studio's
    // footprint filtering must not lose a sun smaller than a pixel's footprint.
    const Studio studio(sunset_options(), CameraModel::pinhole_from_fov(1280, 720, 60));
    const DominantLight truth = studio.dominant_light();
    // Look from where the sun's reflection is well inside the sphere: camera opposite the sun.
    const Vec3 S = studio.options().rig.sphere_center_m;
    const Vec3 toward = normalized(Vec3(truth.direction[0], truth.direction[1], 0));
    const Vec3 eye = S + normalized(toward + Vec3(0, 0, 0.6)) * 0.5;
    const Pose pose = look_at(eye, S, Vec3(0, 0, 1));
    double peak = 0;
    cv::minMaxLoc(studio.truth_environment(512).reshape(1), nullptr, &peak);
    const double exposure = 0.8 / (peak * 0.8);
    const UnwrapResult r = unwrap_frame(studio, pose, exposure, 256);
    const DominantLight got = find_dominant_light(r.env);
    const double err_deg = rad2deg(angle_between(got.direction, truth.direction));
    const cv::Mat truth_env = studio.truth_environment(256);
    const double ratio = fixtures::sun_energy(r.env, truth.direction) / fixtures::sun_energy(truth_env, truth.direction);
    std::printf("sun: direction error %.3f deg, energy ratio %.3f\n", err_deg, ratio);
    EXPECT_LT(err_deg, 0.5);
    EXPECT_NEAR(ratio, 1.0, 0.10);
}

TEST(Unwrap, DirectionCodedEnvironmentGivesPerTexelDirectionError) {
    // The environment's colour encodes its direction: L(d) = 0.5 + 0.4 d (per channel x, y, z).
    // Decoding the unwrapped colour gives the direction the unwrap actually sampled, so the
    // angle to the texel's own direction is the unwrap's direction error at every texel the
    // sphere shows well. Lens: OPENCV5. Noise off, 8-bit codes on. Tolerances (8-bit
    // quantisation of a colour that changes 0.4 per radian gives ~0.3 deg): median 0.5 deg,
    // 95th percentile 1.5 deg.
    const int H = 64;
    const std::string hdri = fixtures::scratch("unwrap-coded") + "/coded.exr";
    cv::Mat coded(256, 512, CV_32FC3);
    for (int v = 0; v < coded.rows; ++v)
        for (int u = 0; u < coded.cols; ++u) {
            const Vec3 d = envmap_direction(u, v, coded.cols, coded.rows);
            coded.at<cv::Vec3f>(v, u) = cv::Vec3f(0.5 + 0.4 * d[0], 0.5 + 0.4 * d[1], 0.5 + 0.4 * d[2]);
        }
    save_image(coded, hdri, true);
    StudioOptions o;
    o.hdri_path = hdri;
    o.noise_sigma = o.shot_noise = 0;
    o.ideal();  // the unwrap's geometry and radiometry alone: nothing but the HDRI in the mirror, a perfect lens
    o.rig.sphere_reflectance = Vec3(1, 1, 1);
    const Studio studio(o, CameraModel("LENSMODEL_OPENCV5",
                                       {1000, 1000, 639.5, 359.5, -0.12, 0.05, 0.0005, -0.0003, -0.01}, 1280, 720));
    const Pose pose = orbit_poses(o.rig, SequenceOptions())[0];
    const double exposure = 1.0;  // linear values up to 0.9: no clipping
    const UnwrapResult r = unwrap_frame(studio, pose, exposure, H);
    double best = 0;
    cv::minMaxLoc(r.confidence, nullptr, &best);
    std::vector<double> err;
    for (int v = 0; v < H; ++v)
        for (int u = 0; u < 2 * H; ++u) {
            if (r.confidence.at<float>(v, u) < 0.5 * best) continue;
            const cv::Vec3f c = r.env.at<cv::Vec3f>(v, u);
            const Vec3 sampled = normalized(Vec3((c[0] - 0.5) / 0.4, (c[1] - 0.5) / 0.4, (c[2] - 0.5) / 0.4));
            err.push_back(rad2deg(angle_between(sampled, envmap_direction(u, v, 2 * H, H))));
        }
    ASSERT_GT(err.size(), 1000u);
    std::sort(err.begin(), err.end());
    const double median = err[err.size() / 2], p95 = err[err.size() * 95 / 100];
    RecordProperty("median_direction_error_deg", std::to_string(median));
    RecordProperty("p95_direction_error_deg", std::to_string(p95));
    std::printf("unwrap direction error: %zu texels, median %.3f deg, p95 %.3f deg\n", err.size(), median, p95);
    EXPECT_LT(median, 0.5);
    EXPECT_LT(p95, 1.5);
}

// The whole unwrap samples where the reference solver says: on a radiance image whose pixel
// (x, y) holds (x, y, 1), a bilinear sample returns its own position, so each confident
// texel tells where it sampled. Against the projection of the reference solver's sphere
// point: within 1e-3 px (float storage of ~1000 px is 6e-5 px; the solver's 1e-7 rad moves a
// point ~1e-5 px for a 30 mm ball at 0.4 m). No texel the reference solves clear of the
// thresholds is left out; the result is the same on any split of the rows between threads.
TEST(Unwrap, SamplesWhereTheReferenceSolverSays) {
    const CameraModel camera = CameraModel::pinhole_from_fov(1280, 720, 60);
    Rig rig;
    rig.sphere_fresnel = 0;  // the constant 0.8 the coordinates are multiplied by, so they divide out exactly
    const Pose T = orbit_poses(rig, SequenceOptions())[0];
    cv::Mat coords(720, 1280, CV_32FC3);
    for (int y = 0; y < coords.rows; ++y)
        for (int x = 0; x < coords.cols; ++x) coords.at<cv::Vec3f>(y, x) = cv::Vec3f(x, y, 1) * 0.8f;  // x reflectance
    UnwrapOptions o;
    o.env_height = 128;
    o.threads = 1;
    const UnwrapResult a = unwrap_radiance(coords, camera, rig, T, o);
    o.threads = 3;
    const UnwrapResult b = unwrap_radiance(coords, camera, rig, T, o);
    EXPECT_EQ(cv::norm(a.env, b.env, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(a.confidence, b.confidence, cv::NORM_INF), 0);
    const Vec3 C = T.camera_center_m();
    int confident = 0, mismatched = 0;
    double worst = 0;
    for (int v = 0; v < 128; ++v)
        for (int u = 0; u < 256; ++u) {
            Vec3 n;
            double ci = 0;
            const bool ref = mirror_normal_reference(C, rig.sphere_center_m, rig.sphere_radius_m, envmap_direction(u, v, 256, 128), n, ci) &&
                             ci > o.min_cos_incidence;
            const bool got = a.confidence.at<float>(v, u) > 0;
            if (!got) {
                // Clear of the incidence threshold and of the rim's 1.5 px band (+0.01 px):
                // the unwrap must have taken it.
                const Vec3 P = rig.sphere_center_m + n * rig.sphere_radius_m;
                const double rim_px = camera.focal_length_px() *
                                      (std::asin(rig.sphere_radius_m / cv::norm(C - rig.sphere_center_m)) -
                                       angle_between(P - C, rig.sphere_center_m - C));
                mismatched += ref && ci > o.min_cos_incidence + 1e-6 && rim_px > 1.51;
                continue;
            }
            ++confident;
            ASSERT_TRUE(ref) << u << "," << v;
            const cv::Point2d p = camera.project(T.to_camera(rig.sphere_center_m + n * rig.sphere_radius_m));
            const cv::Vec3f s = a.env.at<cv::Vec3f>(v, u);
            worst = std::max(worst, std::hypot(s[0] - p.x, s[1] - p.y));
        }
    EXPECT_GT(confident, 20000);
    EXPECT_LT(worst, 1e-3);
    EXPECT_EQ(mismatched, 0);
    std::printf("%d confident texels, worst %.3g px from the reference; %d left out\n",
                confident, worst, mismatched);
}

TEST(Unwrap, MapSizeRuleHoldsWhatTheBallResolves) {
    // pi / H <= 2 / r at the smallest power of two: r = 56 px (the 1280x720 studio's ball)
    // needs H >= 88 -> 128; r = 28 px needs 44 -> 64; a map one step smaller breaks the rule.
    EXPECT_EQ(env_height_for_sphere(56), 128);
    EXPECT_EQ(env_height_for_sphere(28), 64);
    for (double r : {3.0, 10.0, 28.0, 56.0, 150.0, 300.0}) {
        const int h = env_height_for_sphere(r);
        EXPECT_LE(kPi / h, 2 / r + 1e-12) << r;
        if (h > 16) EXPECT_GT(kPi / (h / 2), 2 / r) << r;
    }
    EXPECT_EQ(env_height_for_sphere(1), 16);     // the smallest map
    EXPECT_EQ(env_height_for_sphere(5000), 1024);  // the largest
    EXPECT_THROW(env_height_for_sphere(0), Error);
    EXPECT_THROW(env_height_for_sphere(std::nan("")), Error);
}

namespace {

// The energy a map holds: sum of radiance x texel solid angle (luminance-free: channel 0).
double map_energy(const cv::Mat& env) {
    double e = 0;
    for (int v = 0; v < env.rows; ++v) {
        const double omega = envmap_texel_solid_angle(v, env.cols, env.rows);
        for (int u = 0; u < env.cols; ++u) e += env.at<cv::Vec3f>(v, u)[0] * omega;
    }
    return e;
}

}  // namespace

TEST(Unwrap, AreaWeightingKeepsAOnePixelSourcesEnergy) {
    // A one-pixel source on the ball (radiance L at one pixel, 0 elsewhere) reflects the solid
    // angle its pixel's reflected rays span (computed here from the rays through the pixel,
    // ray-sphere intersection and the law of reflection): the map must hold L / reflectance x
    // that, whatever the map's size. Maps
    // coarser than the ball's pixels (16..64 rows for this ball of 56 px, whose size rule asks
    // 128) average each texel's sub-rays; finer ones sample the bilinear tent at less than a
    // pixel's spacing. The bilinear tent integrates to one pixel, so the sum is exact up to the
    // sampling of that tent. Measured, rays 1 px apart: worst source 0.177 off at
    // 16 rows (texels of 11 deg: whether a texel is solved at all is decided at its centre),
    // 0.096-0.116 at 32-128, 0.017 at 256; the mean over the 24 sources 0.985-1.006. At 0.5 px
    // 0.020-0.067 at 32-128. Tolerances: a source within 20 % at 16 rows, 13 % at 32-256 (1 px)
    // and 8 % (0.5 px at 32-256); the mean within 2.5 %. Point sampling at one ray a texel
    // (before) hits or misses such a source on a map coarser than the ball.
    const CameraModel camera = CameraModel::pinhole_from_fov(1280, 720, 60);
    const Rig rig;
    const Pose T = orbit_poses(rig, SequenceOptions())[0];
    const Vec3 C = T.camera_center_m(), S = rig.sphere_center_m;
    const double r = rig.sphere_radius_m;
    const cv::Point2d centre = camera.project(T.to_camera(S));
    const double L = 1000;
    for (const double spacing : {1.0, 0.5})
    for (const int height : {16, 32, 64, 128, 256}) {
        double sum_ratio = 0, worst = 0;
        int sources = 0;
        // Pixels across the ball: the centre out to 0.8 of its image radius (56 px), several azimuths.
        for (const double rho : {0.0, 12.0, 25.0, 33.0, 40.0, 45.0})
            for (const double az : {0.3, 1.9, 3.7, 5.1}) {
                const cv::Point px(static_cast<int>(std::lround(centre.x + rho * std::cos(az))),
                                   static_cast<int>(std::lround(centre.y + rho * std::sin(az))));
                // The sphere point a point of the image sees (the ray from C through it), the
                // direction it reflects that ray into, and its incidence.
                const auto reflected = [&](double x, double y, double* cos_i) {
                    const Vec3 ray = T.direction_to_marker(camera.unproject(cv::Point2d(x, y)));
                    const double b = ray.dot(C - S), disc = b * b - ((C - S).dot(C - S) - r * r);
                    EXPECT_GT(disc, 0) << "pixel " << px << " is off the ball";
                    const Vec3 n = normalized(C + ray * (-b - std::sqrt(std::max(0.0, disc))) - S);
                    if (cos_i) *cos_i = -ray.dot(n);
                    return Vec3(ray - n * (2 * ray.dot(n)));
                };
                // The pixel's reflected solid angle by central differences (a quarter pixel).
                double cos_i = 0;
                reflected(px.x, px.y, &cos_i);
                const double h = 0.25;
                const Vec3 dx = reflected(px.x + h, px.y, nullptr) - reflected(px.x - h, px.y, nullptr);
                const Vec3 dy = reflected(px.x, px.y + h, nullptr) - reflected(px.x, px.y - h, nullptr);
                const double pixel_omega = cv::norm(dx.cross(dy)) / (4 * h * h);
                const double expected = L / rig.reflectance_at(cos_i)[0] * pixel_omega;
                cv::Mat radiance(720, 1280, CV_32FC3, cv::Scalar::all(0));
                radiance.at<cv::Vec3f>(px) = cv::Vec3f(L, L, L);
                UnwrapOptions o;
                o.env_height = height;
                o.ray_spacing_px = spacing;
                const double ratio = map_energy(unwrap_radiance(radiance, camera, rig, T, o).env) / expected;
                sum_ratio += ratio, worst = std::max(worst, std::fabs(ratio - 1)), ++sources;
                EXPECT_NEAR(ratio, 1, height == 16 ? 0.20 : spacing == 1 ? 0.13 : 0.08) << height << " rows, pixel " << px;
            }
        std::printf("rays %.1f px apart, %d rows: a one-pixel source's energy in the map / its truth: mean %.3f, worst %.3f off\n", spacing,
                    height, sum_ratio / sources, worst);
        EXPECT_NEAR(sum_ratio / sources, 1, 0.025) << height << " rows";
    }
}

TEST(Unwrap, AreaWeightedUniformBallGivesAUniformMap) {
    // A ball of one radiance everywhere: every texel the unwrap fills, at any map size (16 rows:
    // up to 8 x 8 sub-rays a texel; 256: one), reads that radiance / reflectance, exactly up to
    // float rounding (tolerance 1e-4 relative), with confidence in (0, 1]. The ball a constant
    // mirror (fresnel 0): a Fresnel ball's uniform image would not be a uniform world.
    const CameraModel camera = CameraModel::pinhole_from_fov(1280, 720, 60);
    Rig rig;
    rig.sphere_fresnel = 0;
    const Pose T = orbit_poses(rig, SequenceOptions())[0];
    const cv::Mat radiance(720, 1280, CV_32FC3, cv::Scalar::all(0.8 * 3.0));  // 3.0 after the chrome's 0.8
    for (const int height : {16, 32, 128, 256}) {
        UnwrapOptions o;
        o.env_height = height;
        o.ray_spacing_px = 1;
        const UnwrapResult res = unwrap_radiance(radiance, camera, rig, T, o);
        int filled = 0;
        double worst = 0;
        for (int v = 0; v < height; ++v)
            for (int u = 0; u < 2 * height; ++u) {
                const float c = res.confidence.at<float>(v, u);
                ASSERT_LE(c, 1.0f);
                if (c <= 0) continue;
                ++filled;
                worst = std::max(worst, std::fabs(res.env.at<cv::Vec3f>(v, u)[0] / 3.0 - 1));
            }
        std::printf("%d rows: %d texels filled, worst %.2g off the ball's radiance\n", height, filled, worst);
        EXPECT_GT(filled, height * height);  // more than half of the map: the ball shows ~3/4 of the sphere
        EXPECT_LT(worst, 1e-4) << height << " rows";
    }
}

// unwrap --frame of a grey JPEG or an RGBA PNG: the map of the same pixels as RGB, exactly; a
// 16-bit frame is refused naming the frame. The studio's realistic default world.
TEST(Unwrap, GreyAndRgbaFramesUnwrapAsTheirRgb) {
    StudioOptions so;
    so.hdri_path = fixtures::hdri("sunset");
    const Studio studio(so, CameraModel::pinhole_from_fov(640, 360, 60));
    const Pose pose = orbit_poses(studio.options().rig, SequenceOptions())[0];
    const double exposure = studio.suggested_exposure();
    const cv::Mat rgb = studio.render(pose, exposure, 3);
    UnwrapOptions u;
    u.env_height = 32;
    u.exposure_s = exposure;
    u.response = studio.options().response;
    cv::Mat grey, grey_as_rgb, rgba;
    cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
    cv::cvtColor(grey, grey_as_rgb, cv::COLOR_GRAY2RGB);
    cv::cvtColor(rgb, rgba, cv::COLOR_RGB2RGBA);
    const auto map = [&](const cv::Mat& frame) { return unwrap(frame, studio.camera(), studio.options().rig, pose, u).env; };
    const cv::Mat from_rgb = map(rgb);
    EXPECT_EQ(cv::norm(map(grey), map(grey_as_rgb), cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(map(rgba), from_rgb, cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(from_rgb, cv::NORM_INF), 0.0);
    cv::Mat deep;
    rgb.convertTo(deep, CV_16UC3, 257);
    try {
        map(deep);
        ADD_FAILURE() << "a 16-bit frame was unwrapped";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::Format);
        EXPECT_NE(std::string(e.what()).find("frame: must be an 8-bit image"), std::string::npos) << e.what();
    }
}
