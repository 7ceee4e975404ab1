// Two spheres, near-field lights: the studio films two balls under the sunset HDRI and a lamp
// (an emitting sphere) at a known place; each ball is unwrapped at the true pose, its lights
// extracted, and the lights both see are triangulated (lighting/near_field.hpp). Scored
// against the studio's truth: the lamp's position, and the sun staying directional.
#include "core/envmap.hpp"
#include "fixtures.hpp"
#include "lighting/lights.hpp"
#include "lighting/near_field.hpp"
#include "studio/studio.hpp"
#include "unwrap/unwrap.hpp"

#include <gtest/gtest.h>
#include <cstdio>

using namespace pt;

namespace {

// Seen from a ball, the lamp's direction; the pair of balls' midpoint is where distances count from.
struct Scene {
    Rig rig;
    PointLight lamp;
    Vec3 sun;
};

// Two chrome balls (or chrome + black glossy) `baseline_m` apart along x, the tag between them;
// the lamp `distance_m` from their midpoint, up and to the camera's right.
Rig two_ball_rig(double baseline_m, bool black_second) {
    Rig rig;
    rig.sphere_center_m = Vec3(0.5 * baseline_m, 0, 0.05);
    Rig::Sphere second;
    second.center_m = Vec3(-0.5 * baseline_m, 0, 0.05);
    second.radius_m = 0.03;
    if (black_second) second.reflectance = Vec3(0.04, 0.04, 0.04), second.fresnel = 1;
    rig.second_sphere = second;
    return rig;
}

Vec3 midpoint(const Rig& rig) { return 0.5 * (rig.sphere_center_m + rig.second_sphere->center_m); }

// The sunset's sun turned to azimuth -60 deg (toward the camera's left, so the camera body does
// not hide its reflection); the lamp's radiance gives the balls half the sun's irradiance.
StudioOptions studio_options(const Rig& rig, double distance_m, double* lamp_truth_irradiance = nullptr) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    o.rig = rig;
    const CameraModel probe_cam = CameraModel::pinhole_from_fov(64, 32, 60);
    const DominantLight sun0 = Studio(o, probe_cam).dominant_light();
    o.env_rotation_deg = -60 - rad2deg(std::atan2(sun0.direction[1], sun0.direction[0]));
    const DominantLight sun = Studio(o, probe_cam).dominant_light();
    PointLight lamp;
    lamp.position_m = midpoint(rig) + distance_m * normalized(Vec3(0.6, -0.45, 0.65));
    lamp.radius_m = 0.025;
    const double share = kPi * lamp.radius_m * lamp.radius_m / (distance_m * distance_m);
    const double L = 2.0 * luminance(sun.irradiance) / share;
    std::printf("sun irradiance %.3g over %.3g sr; lamp radiance %.3g over %.3g sr\n", luminance(sun.irradiance), sun.solid_angle_sr, L, share);
    lamp.radiance = Vec3(L, 0.9 * L, 0.75 * L);  // a warm bulb
    o.point_lights = {lamp};
    if (lamp_truth_irradiance) *lamp_truth_irradiance = L * share;
    return o;
}

struct BallLights {
    std::vector<Light> lights;
    int map_height = 0;
};

// A frame at pose T, each ball unwrapped at the true pose with the other ball masked out. The
// exposure suits a chrome ball; a black glossy one (reflectance ~0.04) is unwrapped from a
// second frame of the same pose exposed longer by the ratio of the reflectances (a bracket).
std::pair<BallLights, BallLights> lights_of_both(const Studio& studio, const Pose& T, double exposure_s, int H) {
    const Rig& rig = studio.options().rig;
    BallLights out[2];
    for (int b = 0; b < 2; ++b) {
        const double reflectance = b == 0 ? rig.sphere_reflectance[1] : rig.second_sphere->reflectance[1];
        const double exposure = exposure_s * std::max(1.0, rig.sphere_reflectance[1] / reflectance);
        const cv::Mat frame = studio.render(T, exposure, 7);
        const Rig own = b == 0 ? rig : rig.second_sphere_rig();
        const Rig other = b == 0 ? rig.second_sphere_rig() : rig;
        UnwrapOptions u;
        u.env_height = H;
        u.exposure_s = exposure;
        u.response = studio.options().response;
        u.want_codes = true;
        UnwrapResult un = unwrap(frame, studio.camera(), own, T, u);
        mask_other_sphere(un.confidence, own.sphere_center_m, own.sphere_radius_m, other.sphere_center_m, other.sphere_radius_m);
        cv::Mat env = un.env.clone();
        env.setTo(cv::Scalar::all(0), un.confidence <= 0);
        LightOptions lo;
        lo.weights = un.confidence;
        std::vector<cv::Mat> maxes;
        cv::split(un.code_max, maxes);
        lo.clip_mask = (cv::max(cv::max(maxes[0], maxes[1]), maxes[2]) >= 250) & (un.confidence > 0);
        out[b].lights = extract_lights(env, lo).lights;

        out[b].map_height = H;
    }
    return {out[0], out[1]};
}

Pose camera_pose(const Rig& rig) {
    const Vec3 m = midpoint(rig);
    return look_at(m + Vec3(0, -0.6, 0.35), m + Vec3(0, 0, -0.01), Vec3(0, 0, 1));
}

// The positioned light nearest to p, or null.
const Light* nearest_positioned(const std::vector<Light>& lights, const Vec3& p) {
    const Light* best = nullptr;
    for (const Light& l : lights)
        if (l.positioned && (!best || cv::norm(l.position_m - p) < cv::norm(best->position_m - p))) best = &l;
    return best;
}

const Light* nearest_direction(const std::vector<Light>& lights, const Vec3& d) {
    const Light* best = nullptr;
    for (const Light& l : lights)
        if (!best || angle_between(l.direction, d) < angle_between(best->direction, d)) best = &l;
    return best;
}

}  // namespace

// Exact directions toward a point from two centres, turned by known small angles: the midpoint
// moves within the reported 1-sigma's scale, and an exact pair lands on the point.
TEST(NearField, TriangulationOfExactAndPerturbedRays) {
    const Vec3 a(0.12, 0, 0.05), b(-0.12, 0, 0.05), P(0.1, -0.2, 0.4);
    const Triangulation exact = triangulate(a, P - a, 0.005, b, P - b, 0.005);
    EXPECT_TRUE(exact.in_front);
    EXPECT_LT(cv::norm(exact.position_m - P), 1e-9);
    EXPECT_NEAR(exact.out_of_plane_rad, 0, 1e-12);
    EXPECT_NEAR(exact.parallax_rad, angle_between(P - a, P - b), 1e-9);
    // A distant light: parallel rays, no parallax, not in front.
    const Triangulation far = triangulate(a, Vec3(0.3, -0.2, 0.9), 0.005, b, Vec3(0.3, -0.2, 0.9), 0.005);
    EXPECT_NEAR(far.parallax_rad, 0, 1e-12);
    EXPECT_FALSE(far.in_front);
    // Rays turned by 1 sigma (0.005 rad) away from each other in the plane: the point moves
    // along the line of sight by about its reported sigma there (within a factor 2).
    const Vec3 n = normalized((b - a).cross(P - a));
    const Vec3 turn_a = normalized(P - a) + 0.005 * normalized(n.cross(normalized(P - a)));
    const Triangulation moved = triangulate(a, turn_a, 0.005, b, P - b, 0.005);
    const double shift = cv::norm(moved.position_m - P), sigma = cv::norm(exact.position_sigma_m);
    std::printf("1-sigma turn: shift %.4f m, reported sigma %.4f m\n", shift, sigma);
    EXPECT_GT(shift, 0.5 * sigma / std::sqrt(2.0));
    EXPECT_LT(shift, 2.0 * sigma);
}

// A lamp (a 2.5 cm bulb giving the balls twice the sun's irradiance) 40 cm from the balls'
// midpoint, balls 24 cm apart, the realistic studio, one 1280x720 still frame at 0.01 s (the sun
// clips, the lamp does not). Measured: the lamp 1.2 cm off with a reported sigma (norm) of
// 1.4 cm, parallax 27 +- 0.9 deg; the sun's parallax 0.1 +- 1.4 deg. Tolerances: the lamp
// within 3 cm and within 3.5 of its sigma; the sun paired and directional, its direction within
// 5 deg (the adaptive light's centroid takes in the glow above the sunset's sun: 3.8 deg here,
// the extraction's, not the pairing's).
TEST(NearField, LampPositionedSunStaysDirectional) {
    const Rig rig = two_ball_rig(0.24, false);
    const StudioOptions o = studio_options(rig, 0.40);
    const Studio studio(o, CameraModel::pinhole_from_fov(1280, 720, 60));
    const int H = 256;
    const auto [a, b] = lights_of_both(studio, camera_pose(rig), 0.01, H);
    const std::vector<Light> lights = triangulate_lights(a.lights, rig.sphere_center_m, b.lights, rig.second_sphere->center_m, H);
    for (const Light& l : lights)
        std::printf("light dir (%.3f %.3f %.3f) lum %.3g clipped %d both %d positioned %d parallax %.2f +- %.2f deg pos (%.3f %.3f %.3f) +- (%.3f %.3f %.3f)\n",
                    l.direction[0], l.direction[1], l.direction[2], luminance(l.rgb), l.clipped, l.seen_by_both, l.positioned,
                    l.parallax_deg, l.parallax_sigma_deg, l.position_m[0], l.position_m[1], l.position_m[2], l.position_sigma_m[0],
                    l.position_sigma_m[1], l.position_sigma_m[2]);
    for (const Light& l : b.lights)
        std::printf("ball B light dir (%.3f %.3f %.3f) lum %.3g\n", l.direction[0], l.direction[1], l.direction[2], luminance(l.rgb));
    const Vec3 lamp = o.point_lights[0].position_m;
    const Light* found = nearest_positioned(lights, lamp);
    ASSERT_NE(found, nullptr);
    const double error = cv::norm(found->position_m - lamp);
    std::printf("lamp at %.2f m: error %.4f m, sigma %.4f m\n", cv::norm(lamp - midpoint(rig)), error, cv::norm(found->position_sigma_m));
    EXPECT_LT(error, 0.03);
    EXPECT_LT(error, 3.5 * cv::norm(found->position_sigma_m));
    const Vec3 sun = studio.dominant_light().direction;
    const Light* s = nearest_direction(lights, sun);
    ASSERT_NE(s, nullptr);
    EXPECT_LT(rad2deg(angle_between(s->direction, sun)), 5.0);
    EXPECT_TRUE(s->seen_by_both);
    EXPECT_FALSE(s->positioned) << "parallax " << s->parallax_deg << " +- " << s->parallax_sigma_deg;
}

// Light position error against the distance to the lamp and the baseline between the balls
// (chrome + chrome, and chrome + black glossy at 24 cm), one 1280x720 still frame each as in
// the test above. Tolerances: a positioned lamp within 3.5 of its reported sigma (norm) and
// within 10% of its distance; up to 60 cm with a 24 cm baseline the lamp is positioned; the
// sun is never positioned. The table it prints is the README's figure. Measured (chrome pair):
// 24 cm apart, the lamp at 0.3 / 0.6 / 1.2 / 2.4 m: 1.4 / 1.1 / 4.7 / 42 cm off, reported sigma
// 0.9 / 2.7 / 8.8 / 42 cm; 12 cm apart at 0.3 / 0.6 / 1.2 m: 1.3 / 1.1 / 4.8 cm, sigma 1.7 /
// 5.1 / 18.5 cm; the sun's parallax 0.05-0.56 deg against a sigma of 1.4 deg.
TEST(NearField, PositionErrorAgainstDistanceAndBaseline) {
    struct Case {
        double baseline_m, distance_m;
        bool black_second;
    };
    const Case cases[] = {{0.24, 0.3, false}, {0.24, 0.6, false}, {0.24, 1.2, false}, {0.24, 2.4, false},
                          {0.12, 0.3, false}, {0.12, 0.6, false}, {0.12, 1.2, false}, {0.24, 0.6, true}};
    const int H = 256;
    std::printf("baseline_m distance_m second   model      error_m  sigma_m  parallax_deg  sun\n");
    for (const Case& c : cases) {
        const Rig rig = two_ball_rig(c.baseline_m, c.black_second);
        const StudioOptions o = studio_options(rig, c.distance_m);
        const Studio studio(o, CameraModel::pinhole_from_fov(1280, 720, 60));
        const auto [a, b] = lights_of_both(studio, camera_pose(rig), 0.01, H);
        const std::vector<Light> lights = triangulate_lights(a.lights, rig.sphere_center_m, b.lights, rig.second_sphere->center_m, H);
        const Vec3 lamp = o.point_lights[0].position_m;
        const Vec3 lamp_dir = normalized(lamp - rig.sphere_center_m);
        const Light* l = nearest_direction(lights, lamp_dir);
        ASSERT_NE(l, nullptr);
        const Vec3 sun = studio.dominant_light().direction;
        const Light* s = nearest_direction(lights, sun);
        ASSERT_NE(s, nullptr);
        const double error = l->positioned ? cv::norm(l->position_m - lamp) : -1;
        std::printf("%10.2f %10.2f %-8s %-10s %8.4f %8.4f %6.2f+-%.2f  %s %.2f+-%.2f\n", c.baseline_m, c.distance_m,
                    c.black_second ? "black" : "chrome", l->positioned ? "point" : (l->seen_by_both ? "directional" : "unpaired"),
                    error, cv::norm(l->position_sigma_m), l->parallax_deg, l->parallax_sigma_deg,
                    s->positioned ? "point" : "directional", s->parallax_deg, s->parallax_sigma_deg);
        EXPECT_FALSE(s->positioned) << c.baseline_m << " " << c.distance_m;
        if (c.baseline_m >= 0.24 && c.distance_m <= 0.6) EXPECT_TRUE(l->positioned) << c.distance_m;
        if (l->positioned) {
            EXPECT_LT(error, 3.5 * cv::norm(l->position_sigma_m)) << c.baseline_m << " " << c.distance_m;
            if (c.distance_m <= 1.2) EXPECT_LT(error, 0.1 * c.distance_m) << c.baseline_m << " " << c.distance_m;
        }
    }
}
