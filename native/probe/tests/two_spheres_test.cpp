// The probe on a rig of two balls (rig.json second_sphere): each ball has its own map from the
// same frames and poses, and the lights both see are triangulated (lighting/near_field.hpp).
// The studio's realistic world, the real tag tracker, against the studio's lamp and sun.
#include "fixtures.hpp"
#include "lighting/lighting_json.hpp"
#include "probe/probe.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <cstdio>

using namespace pt;

// Two chrome balls 24 cm apart, the tag between them; the sunset's sun turned to the camera's
// left; a lamp (2.5 cm bulb, twice the sun's irradiance at the balls) 40 cm from their midpoint.
// 6 frames 1280x720 (JPEG-free stills) from poses a few cm apart, an exposure cycle 0.01 /
// 0.04 s (a bracket: the sun clips in both, the lamp in neither at 0.01 s). Tolerances: the
// lamp's position within 3 cm and 3.5 of its reported sigma (norm), the sun directional, as in
// the lighting stage's NearField tests (measured there: 1.2 cm, sigma 1.4 cm).
TEST(TwoSpheres, ProbeTriangulatesTheLampAndKeepsTheSunDirectional) {
    Rig rig;
    rig.sphere_center_m = Vec3(0.12, 0, 0.05);
    Rig::Sphere second;
    second.center_m = Vec3(-0.12, 0, 0.05);
    rig.second_sphere = second;
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    o.rig = rig;
    const CameraModel camera = CameraModel::pinhole_from_fov(1280, 720, 60);
    const DominantLight sun0 = Studio(o, CameraModel::pinhole_from_fov(64, 32, 60)).dominant_light();
    o.env_rotation_deg = -60 - rad2deg(std::atan2(sun0.direction[1], sun0.direction[0]));
    const DominantLight sun = Studio(o, CameraModel::pinhole_from_fov(64, 32, 60)).dominant_light();
    PointLight lamp;
    lamp.position_m = Vec3(0, 0, 0.05) + 0.40 * normalized(Vec3(0.6, -0.45, 0.65));
    lamp.radius_m = 0.025;
    const double share = kPi * lamp.radius_m * lamp.radius_m / (0.40 * 0.40);
    const double L = 2.0 * luminance(sun.irradiance) / share;
    lamp.radiance = Vec3(L, 0.9 * L, 0.75 * L);
    o.point_lights = {lamp};
    const Studio studio(o, camera);

    ProbeOptions po;
    po.env_height = 256;
    po.response = o.response;
    po.check_exposure = false;  // an exposure cycle
    po.tracker.appear_frames = 2;
    Probe probe(camera, rig, po);
    ASSERT_TRUE(probe.has_second_sphere());
    const double exposures[] = {0.01, 0.04};
    int tracked = 0;
    for (int k = 0; k < 6; ++k) {
        const Vec3 eye = Vec3(0.03 * (k % 3 - 1), -0.6, 0.35 + 0.02 * (k / 3));
        const Pose pose = look_at(eye, Vec3(0, 0, 0.04), Vec3(0, 0, 1));
        const double exposure = exposures[k % 2];
        const ProbeResult r = probe.process(studio.render(pose, exposure, 11 + k), k / 30.0, exposure);
        tracked += r.state == ProbeState::Tracking;
    }
    // The cycle's frames go in as a bracket: some are held or deferred rather than tracked.
    EXPECT_GE(tracked, 3);
    ASSERT_TRUE(probe.has_lighting());
    EXPECT_GT(probe.second_accumulator().mean_confidence(), 0.1);
    const LightingFrame& lighting = probe.lighting();
    const Light* near = nullptr;
    const Light* far = nullptr;
    {
        LightOptions second = po.lights;
        second.weights = probe.second_accumulator().confidence();
        second.clip_mask = probe.second_accumulator().clipped();
        for (const Light& l : extract_lights(probe.second_accumulator().environment(), second).lights)
            std::printf("second ball: dir (%.3f %.3f %.3f) lum %.3g clipped %d\n", l.direction[0], l.direction[1], l.direction[2],
                        luminance(l.rgb), l.clipped);
    }
    for (const Light& l : lighting.lights) {
        std::printf("light %d dir (%.3f %.3f %.3f) lum %.3g clipped %d both %d positioned %d parallax %.2f +- %.2f pos (%.3f %.3f %.3f) +- (%.3f %.3f %.3f)\n",
                    l.id, l.direction[0], l.direction[1], l.direction[2], luminance(l.rgb), l.clipped, l.seen_by_both, l.positioned, l.parallax_deg,
                    l.parallax_sigma_deg, l.position_m[0], l.position_m[1], l.position_m[2], l.position_sigma_m[0],
                    l.position_sigma_m[1], l.position_sigma_m[2]);
        if (l.positioned && (!near || cv::norm(l.position_m - lamp.position_m) < cv::norm(near->position_m - lamp.position_m))) near = &l;
        if (!far || angle_between(l.direction, sun.direction) < angle_between(far->direction, sun.direction)) far = &l;
    }
    ASSERT_NE(near, nullptr);
    const double error = cv::norm(near->position_m - lamp.position_m);
    std::printf("lamp: error %.4f m, sigma %.4f m\n", error, cv::norm(near->position_sigma_m));
    EXPECT_LT(error, 0.03);
    EXPECT_LT(error, 3.5 * cv::norm(near->position_sigma_m));
    ASSERT_NE(far, nullptr);
    // The adaptive light's centroid takes in the glow above the sunset's sun (5.0 deg here).
    EXPECT_LT(rad2deg(angle_between(far->direction, sun.direction)), 6.0);
    EXPECT_TRUE(far->seen_by_both);
    EXPECT_FALSE(far->positioned);

    // lighting.json carries the model and its evidence, and reads back.
    const nlohmann::json j = lighting_to_json(lighting);
    bool wrote_position = false;
    for (const auto& l : j["lights"])
        if (l.contains("position_m")) wrote_position = l["model"] == "point" && l.contains("position_sigma_m") && l.contains("parallax_deg");
    EXPECT_TRUE(wrote_position);
    const LightingFrame back = lighting_from_json(j, "lighting.json");
    ASSERT_EQ(back.lights.size(), lighting.lights.size());
    int positioned = 0;
    for (const Light& l : back.lights) positioned += l.positioned;
    EXPECT_EQ(positioned, 1);
}
