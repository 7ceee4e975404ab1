// The probe on a rig of two balls (rig.json second_sphere): each ball has its own map from the
// same frames and poses, and the lights both see are triangulated (lighting/near_field.hpp).
// The studio's realistic world, the real tag tracker, against the studio's lamp and sun.
#include "core/envmap.hpp"
#include "fixtures.hpp"
#include "lighting/lighting_json.hpp"
#include "lighting/near_field.hpp"
#include "probe/live_probe.hpp"
#include "probe/probe.hpp"
#include "studio/studio.hpp"
#include "studio/studio_source.hpp"

#include <gtest/gtest.h>
#include <algorithm>
#include <cstdio>

using namespace pt;

namespace {

// The scene of the tests below, filmed with both balls on the table whichever rig the probe is given.
struct TwoBallScene {
    Rig rig;  // both balls
    StudioOptions studio;
    DominantLight sun;
    PointLight lamp;
};

TwoBallScene two_ball_scene() {
    TwoBallScene s;
    s.rig.sphere_center_m = Vec3(0.12, 0, 0.05);
    Rig::Sphere second;
    second.center_m = Vec3(-0.12, 0, 0.05);
    s.rig.second_sphere = second;
    StudioOptions& o = s.studio;
    o.hdri_path = fixtures::hdri("sunset");
    o.rig = s.rig;
    const DominantLight sun0 = Studio(o, CameraModel::pinhole_from_fov(64, 32, 60)).dominant_light();
    o.env_rotation_deg = -60 - rad2deg(std::atan2(sun0.direction[1], sun0.direction[0]));
    s.sun = Studio(o, CameraModel::pinhole_from_fov(64, 32, 60)).dominant_light();
    s.lamp.position_m = Vec3(0, 0, 0.05) + 0.40 * normalized(Vec3(0.6, -0.45, 0.65));
    s.lamp.radius_m = 0.025;
    const double share = kPi * s.lamp.radius_m * s.lamp.radius_m / (0.40 * 0.40);
    const double L = 2.0 * luminance(s.sun.irradiance) / share;
    s.lamp.radiance = Vec3(L, 0.9 * L, 0.75 * L);
    o.point_lights = {s.lamp};
    return s;
}

// The k-th of the 6 frames: poses a few cm apart, an exposure cycle 0.01 / 0.04 s.
Pose frame_pose(int k) { return look_at(Vec3(0.03 * (k % 3 - 1), -0.6, 0.35 + 0.02 * (k / 3)), Vec3(0, 0, 0.04), Vec3(0, 0, 1)); }
double frame_exposure(int k) { return k % 2 == 0 ? 0.01 : 0.04; }

ProbeOptions two_ball_probe_options(const StudioOptions& o) {
    ProbeOptions po;
    po.env_height = 256;
    po.response = o.response;
    po.check_exposure = false;  // an exposure cycle
    po.tracker.appear_frames = 2;
    return po;
}

}  // namespace

// Two chrome balls 24 cm apart, the tag between them; the sunset's sun turned to the camera's
// left; a lamp (2.5 cm bulb, twice the sun's irradiance at the balls) 40 cm from their midpoint.
// 6 frames 1280x720 (JPEG-free stills) from poses a few cm apart, an exposure cycle 0.01 /
// 0.04 s (a bracket: the sun clips in both, the lamp in neither at 0.01 s). Tolerances: the
// lamp's position within 3 cm and 3.5 of its reported sigma (norm), the sun directional, as in
// the lighting stage's NearField tests (measured there: 1.2 cm, sigma 1.4 cm).
TEST(TwoSpheres, ProbeTriangulatesTheLampAndKeepsTheSunDirectional) {
    const TwoBallScene scene = two_ball_scene();
    const Rig& rig = scene.rig;
    const StudioOptions& o = scene.studio;
    const DominantLight& sun = scene.sun;
    const PointLight& lamp = scene.lamp;
    const CameraModel camera = CameraModel::pinhole_from_fov(1280, 720, 60);
    const Studio studio(o, camera);

    const ProbeOptions po = two_ball_probe_options(o);
    Probe probe(camera, rig, po);
    ASSERT_TRUE(probe.has_second_sphere());
    int tracked = 0;
    for (int k = 0; k < 6; ++k) {
        const ProbeResult r = probe.process(studio.render(frame_pose(k), frame_exposure(k), 11 + k), k / 30.0, frame_exposure(k));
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

// The two-sphere setup against the single-ball one on the same frames of the same scene (both balls
// on the table, the probe told of one or of both): the first ball's map coverage and radiance error
// against the studio's truth, the lamp's direction and position error, where a 5 cm ball 15 cm above
// the table puts its shadow (its centre projected from the light onto z = 0) against where the lamp
// puts it, and the probe's time per frame. Enforced: the lamp's position within 3 cm (as above), the
// shadow's error at least 3x smaller with two balls; the rest is printed (README, "Two spheres").
TEST(TwoSpheres, AgainstTheSingleBallOnTheSameFrames) {
    const TwoBallScene scene = two_ball_scene();
    const CameraModel camera = CameraModel::pinhole_from_fov(1280, 720, 60);
    const Studio studio(scene.studio, camera);
    std::vector<cv::Mat> frames;
    for (int k = 0; k < 6; ++k) frames.push_back(studio.render(frame_pose(k), frame_exposure(k), 11 + k));
    const ProbeOptions po = two_ball_probe_options(scene.studio);
    const cv::Mat truth = studio.truth_environment(po.env_height);
    const Vec3 caster(0.0, -0.12, 0.15);
    const auto on_table = [&](const Vec3& from, const Vec3& through) { return from + (through - from) * (from[2] / (from[2] - through[2])); };
    const Vec3 true_shadow = on_table(scene.lamp.position_m, caster);
    double shadow_error[2] = {0, 0};
    for (int balls = 1; balls <= 2; ++balls) {
        Rig rig = scene.rig;
        if (balls == 1) rig.second_sphere.reset();
        Probe probe(camera, rig, po);
        std::vector<double> ms;
        for (int k = 0; k < 6; ++k) {
            const ProbeResult r = probe.process(frames[k], k / 30.0, frame_exposure(k));
            if (r.updated) ms.push_back(r.timings.total_ms);
        }
        ASSERT_TRUE(probe.has_lighting());
        ASSERT_FALSE(ms.empty());
        std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
        // Coverage (solid angle with confidence > 0) and the median relative luminance error where seen well.
        const cv::Mat env = probe.accumulator().environment(), conf = probe.accumulator().confidence();
        const cv::Mat clipped = probe.accumulator().clipped();
        double seen = 0;
        std::vector<double> errors;
        for (int v = 0; v < env.rows; ++v)
            for (int u = 0; u < env.cols; ++u) {
                const float c = conf.at<float>(v, u);
                if (c > 0) seen += envmap_texel_solid_angle(v, env.cols, env.rows);
                const double t = luminance(truth.at<cv::Vec3f>(v, u));
                if (c > 0.2 && !clipped.at<uint8_t>(v, u) && t > 0)
                    errors.push_back(std::abs(luminance(env.at<cv::Vec3f>(v, u)) - t) / t);
            }
        ASSERT_EQ(truth.size(), env.size());
        ASSERT_FALSE(errors.empty()) << "no texel seen well";
        std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
        // The light nearest the lamp's true direction from the first ball.
        const Vec3 lamp_dir = normalized(scene.lamp.position_m - rig.sphere_center_m);
        const Light* lamp = nullptr;
        for (const Light& l : probe.lighting().lights)
            if (!lamp || angle_between(l.direction, lamp_dir) < angle_between(lamp->direction, lamp_dir)) lamp = &l;
        ASSERT_NE(lamp, nullptr);
        // A directional light casts along its direction; a point light from its position.
        const Vec3 shadow = lamp->positioned ? on_table(lamp->position_m, caster) : on_table(caster + lamp->direction, caster);
        shadow_error[balls - 1] = cv::norm(shadow - true_shadow);
        char position[64] = "none (directional)";
        if (lamp->positioned)
            std::snprintf(position, sizeof position, "%.1f cm off (sigma %.1f cm)", 100 * cv::norm(lamp->position_m - scene.lamp.position_m),
                          100 * cv::norm(lamp->position_sigma_m));
        std::printf("%s: coverage %.1f %%, radiance error (median) %.1f %%, lamp direction error %.2f deg, position %s, "
                    "shadow on the table %.1f cm off, %.0f ms per frame (median)\n",
                    balls == 1 ? "one ball" : "two balls", 100 * seen / (4 * kPi), 100 * errors[errors.size() / 2],
                    rad2deg(angle_between(lamp->direction, lamp_dir)), position, 100 * shadow_error[balls - 1], ms[ms.size() / 2]);
        if (balls == 2) {
            ASSERT_TRUE(lamp->positioned);
            EXPECT_LT(cv::norm(lamp->position_m - scene.lamp.position_m), 0.03);
        } else {
            EXPECT_FALSE(lamp->seen_by_both);
        }
    }
    EXPECT_LT(3 * shadow_error[1], shadow_error[0]);
}

// A two-ball rig live from the studio: the "studio:" source films the rig's second ball and the
// URI's lamp (samples/two_spheres: two chrome balls 24 cm apart, the sunset as the HDRI has it, a
// 2.5 cm bulb at (0.24, -0.18, 0.31) m), through the live probe worker as a camera runs. 6 frames
// 1280x720 on the sample's orbit, an exposure cycle 0.01 / 0.04 s. Against the studio's truth:
// the lamp positioned within 3 cm (as the folder tests above) and 3.5 of its sigma (norm), its
// parallax within 3.5 sigma of the parallax its true directions from both centres give (and
// above the 3 sigma that positions it); the sun seen by both, directional, its parallax within
// 3.5 sigma of 0.
TEST(TwoSpheres, LiveStudioSourceTriangulatesTheLampAndKeepsTheSunDirectional) {
    register_studio_source();
    Rig rig;
    rig.sphere_center_m = Vec3(0.12, 0, 0.05);
    Rig::Sphere second;
    second.center_m = Vec3(-0.12, 0, 0.05);
    rig.second_sphere = second;
    const Vec3 lamp(0.24, -0.18, 0.31);
    const std::string spec = "studio:" + fixtures::hdri("sunset") + "?point-light=0.24,-0.18,0.31,0.025,23";
    const CameraModel camera = CameraModel::pinhole_from_fov(1280, 720, 60);
    StudioSourceSpec studio;
    studio.camera = camera;
    studio.rig = rig;
    SequenceOptions& orbit = studio.studio.orbit;
    orbit.frame_count = 6;
    orbit.orbit_radius_m = 0.6, orbit.orbit_height_m = 0.35, orbit.orbit_start_deg = -100, orbit.orbit_sweep_deg = 10;
    orbit.exposures_s = {0.01, 0.04};
    SourceSpecOptions so;
    so.scheme_options["studio"] = studio;
    auto source = open_source(spec, so);
    // The sun of the same world without the lamp (the brightest light there).
    StudioOptions world;
    world.hdri_path = fixtures::hdri("sunset");
    world.rig = rig;
    const DominantLight sun = Studio(world, CameraModel::pinhole_from_fov(64, 32, 60)).dominant_light();

    const ProbeOptions po = two_ball_probe_options(world);
    LiveProbeOptions lo;
    lo.ggx_roughness.clear();
    lo.irradiance_height = 0;
    LiveProbe live(std::move(source), camera, rig, po, lo, true);
    int64_t seen = 0;
    int truths = 0;
    while (live.state() == LiveState::Running)
        if (const auto s = live.wait_newer(seen, 5.0)) {
            if (s->sequence > seen) truths += s->frame_info.truth_T_cm.has_value();
            seen = s->sequence;
        }
    ASSERT_EQ(live.state(), LiveState::Finished) << live.error();
    EXPECT_GT(truths, 0) << "the studio's frames carry their true pose";
    const auto last = live.latest();
    ASSERT_TRUE(last && last->has_lighting);

    const Light* near = nullptr;
    const Light* far = nullptr;
    for (const Light& l : last->lighting.lights) {
        std::printf("live light %d dir (%.3f %.3f %.3f) both %d positioned %d parallax %.2f +- %.2f pos (%.3f %.3f %.3f) +- (%.3f %.3f %.3f)\n",
                    l.id, l.direction[0], l.direction[1], l.direction[2], l.seen_by_both, l.positioned, l.parallax_deg,
                    l.parallax_sigma_deg, l.position_m[0], l.position_m[1], l.position_m[2], l.position_sigma_m[0],
                    l.position_sigma_m[1], l.position_sigma_m[2]);
        if (l.positioned && (!near || cv::norm(l.position_m - lamp) < cv::norm(near->position_m - lamp))) near = &l;
        if (!far || angle_between(l.direction, sun.direction) < angle_between(far->direction, sun.direction)) far = &l;
    }
    ASSERT_NE(near, nullptr) << "the lamp 40 cm from the balls is positioned";
    const double error = cv::norm(near->position_m - lamp);
    const Triangulation truth = triangulate(rig.sphere_center_m, normalized(lamp - rig.sphere_center_m), 0, second.center_m,
                                            normalized(lamp - second.center_m), 0);
    std::printf("live lamp: %.1f cm off (sigma %.1f cm), parallax %.2f +- %.2f deg (true %.2f); sun %.2f deg off, parallax %.2f +- %.2f\n",
                100 * error, 100 * cv::norm(near->position_sigma_m), near->parallax_deg, near->parallax_sigma_deg,
                rad2deg(truth.parallax_rad), far ? rad2deg(angle_between(far->direction, sun.direction)) : -1.0,
                far ? far->parallax_deg : 0.0, far ? far->parallax_sigma_deg : 0.0);
    EXPECT_LT(error, 0.03);
    EXPECT_LT(error, 3.5 * cv::norm(near->position_sigma_m));
    EXPECT_GT(near->parallax_deg, 3 * near->parallax_sigma_deg);
    EXPECT_LT(std::abs(near->parallax_deg - rad2deg(truth.parallax_rad)), 3.5 * near->parallax_sigma_deg);
    ASSERT_NE(far, nullptr);
    // The adaptive light's centroid takes in the glow above the sunset's sun (as above: 6 deg).
    EXPECT_LT(rad2deg(angle_between(far->direction, sun.direction)), 6.0);
    EXPECT_TRUE(far->seen_by_both);
    EXPECT_FALSE(far->positioned);
    EXPECT_LT(std::abs(far->parallax_deg), 3.5 * far->parallax_sigma_deg);
}
