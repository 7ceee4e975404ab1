// Light extraction, energy split, stable ids over frames and lighting.json.
#include "core/envmap.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "imageio/imageio.hpp"
#include "lighting/lighting_json.hpp"
#include "lighting/lights.hpp"
#include "lighting/prefilter.hpp"
#include "studio/studio.hpp"
#include "unwrap/unwrap.hpp"
#include "fixtures.hpp"

#include <gtest/gtest.h>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>

using namespace pt;

namespace {
const cv::Mat& full_hdri(const std::string& name) {
    static std::map<std::string, cv::Mat> cache;
    cv::Mat& m = cache[name];
    if (m.empty()) m = load_image(fixtures::hdri(name));
    return m;
}

// A grey map with discs of known radiance: the truth is exact.
struct Planted {
    cv::Mat env;
    std::vector<Vec3> dirs;
    std::vector<double> energy;  // luminance x solid angle above the background
};
Planted planted() {
    Planted p;
    p.env = cv::Mat(128, 256, CV_32FC3, cv::Scalar::all(0.2));
    p.dirs = {normalized(Vec3(0.4, -0.3, 0.8)), normalized(Vec3(-0.7, 0.5, 0.2))};
    const double radiance[2] = {800, 300}, radius = deg2rad(3);
    p.energy.assign(2, 0);
    for (int v = 0; v < p.env.rows; ++v)
        for (int u = 0; u < p.env.cols; ++u)
            for (int i = 0; i < 2; ++i)
                if (angle_between(envmap_direction(u, v, 256, 128), p.dirs[i]) < radius) {
                    p.env.at<cv::Vec3f>(v, u) = cv::Vec3f::all(float(radiance[i]));
                    p.energy[i] += (radiance[i] - 0.2) * envmap_texel_solid_angle(v, 256, 128);
                }
    return p;
}

double deg_between(const Vec3& a, const Vec3& b) { return rad2deg(angle_between(a, b)); }
}  // namespace

TEST(Lights, EachMethodFindsPlantedLights) {
    const Planted p = planted();
    for (LightMethod m : {LightMethod::Paper, LightMethod::MedianCut, LightMethod::Adaptive}) {
        LightOptions o;
        o.method = m;
        const LightExtraction x = extract_lights(p.env, o);
        ASSERT_GE(x.lights.size(), 2u) << int(m);
        for (size_t i = 1; i < x.lights.size(); ++i) EXPECT_GE(luminance(x.lights[i - 1].rgb), luminance(x.lights[i].rgb));
        if (m == LightMethod::MedianCut) {
            // Median cut spends most of its regions on the two discs: its brightest light lies
            // on the brighter disc (within the disc's 3 degree radius).
            EXPECT_LT(deg_between(x.lights[0].direction, p.dirs[0]), 3.0);
            continue;
        }
        // Paper: the centre of a 32-row max-filtered cluster, within one small texel (5.6 deg).
        // Adaptive: the full-resolution centroid, within 0.5 deg (the disc's own texel
        // centres are off its centre by up to 0.4 deg at 1.4 deg texels); energy above the ring fill
        // within 2% of the planted energy; extent within 15% of the disc's.
        const double tol_deg = m == LightMethod::Paper ? 5.6 : 0.5;
        for (int i = 0; i < 2; ++i) {
            EXPECT_LT(deg_between(x.lights[i].direction, p.dirs[i]), tol_deg) << int(m) << " " << i;
            EXPECT_NEAR(luminance(x.lights[i].rgb), p.energy[i], (m == LightMethod::Paper ? 0.05 : 0.02) * p.energy[i]) << int(m);
            EXPECT_GT(x.lights[i].confidence, 0.9);
            EXPECT_FALSE(x.lights[i].clipped);
            if (m == LightMethod::Adaptive) EXPECT_NEAR(x.lights[i].angular_radius_deg, 3.0, 0.45);
        }
        if (m == LightMethod::Adaptive) EXPECT_EQ(x.lights.size(), 2u);  // nothing else explains 5%
    }
}

TEST(Lights, ClipThresholdAndMaskMarkClippedLights) {
    const Planted p = planted();
    LightOptions o;
    o.clip_threshold = 500;  // only the 800 disc reaches it
    LightExtraction x = extract_lights(p.env, o);
    ASSERT_EQ(x.lights.size(), 2u);
    EXPECT_TRUE(x.lights[0].clipped);
    EXPECT_FALSE(x.lights[1].clipped);
    o.clip_threshold = 0;
    o.clip_mask = cv::Mat(p.env.size(), CV_8U, cv::Scalar(0));
    const cv::Point2d t = envmap_texel(p.dirs[1], 256, 128);
    o.clip_mask.at<uint8_t>(int(t.y), int(t.x)) = 255;
    x = extract_lights(p.env, o);
    EXPECT_FALSE(x.lights[0].clipped);
    EXPECT_TRUE(x.lights[1].clipped);
}

TEST(Lights, BadInputIsAnErrorAndNanIsIgnored) {
    EXPECT_THROW(extract_lights(cv::Mat(16, 16, CV_32FC3)), Error);
    LightOptions o;
    o.clip_mask = cv::Mat(3, 3, CV_8U);
    EXPECT_THROW(extract_lights(cv::Mat(16, 32, CV_32FC3, cv::Scalar::all(1)), o), Error);
    Planted p = planted();
    p.env.at<cv::Vec3f>(5, 5) = cv::Vec3f(NAN, NAN, NAN);
    const LightExtraction x = extract_lights(p.env);
    ASSERT_EQ(x.lights.size(), 2u);
    for (const Light& l : x.lights) EXPECT_TRUE(std::isfinite(l.rgb[0]) && std::isfinite(l.direction[0]));
    EXPECT_TRUE(std::isfinite(x.ambient_sh9[0][0]));
}

// Truth: the HDRI's brightest cluster centroid at full resolution (find_dominant_light, what
// the studio reports). The extraction runs on the map at 512x256. Target 0.5 degrees on the
// HDRIs with a sun (measured 0.02-0.33: the light's direction is its core's, the truth a 4
// degree cone's centroid); forest's sun is scattered by leaves and the two cluster definitions
// (4 degree cone vs connected region) disagree by 0.63 degrees there, so 1 degree.
TEST(Lights, DominantLightWithinHalfADegreeOnTheSunHdris) {
    for (const char* name : {"city", "night", "sunrise", "sunset", "forest"}) {
        const DominantLight truth = find_dominant_light(full_hdri(name));
        const LightExtraction x = extract_lights(envmap_resample(full_hdri(name), 256));
        ASSERT_FALSE(x.lights.empty()) << name;
        EXPECT_LT(deg_between(x.lights[0].direction, truth.direction), std::string(name) == "forest" ? 1.0 : 0.5) << name;
        std::printf("[ sun ] %-8s %.3f deg, rgb %.3g vs %.3g, radius %.2f deg\n", name, deg_between(x.lights[0].direction, truth.direction),
                    luminance(x.lights[0].rgb), luminance(truth.irradiance), x.lights[0].angular_radius_deg);
        EXPECT_NEAR(luminance(x.lights[0].rgb), luminance(truth.irradiance), 0.25 * luminance(truth.irradiance)) << name;
    }
}

// Lights (directional, rgb at their centroid) plus the ambient's irradiance against the
// whole map's, brute force at 64 rows, on all eight HDRIs at 512x256. The rgb is energy above
// the fill, so energy is conserved exactly; what remains is the point approximation.
// Stated tolerance: adaptive 1.5% mean, 6% worst; paper 2.5% mean, 10% worst (of the mean).
TEST(EnergySplit, LightsPlusAmbientGiveTheWholeMapsIrradiance) {
    for (const char* name : fixtures::kHdris) {
        const cv::Mat env = envmap_resample(full_hdri(name), 256);
        const cv::Mat ref = irradiance_brute_force(envmap_resample(env, 64), 16);
        for (LightMethod m : {LightMethod::Adaptive, LightMethod::Paper}) {
            LightOptions o;
            o.method = m;
            const LightExtraction x = extract_lights(env, o);
            cv::Mat sum = irradiance_brute_force(envmap_resample(x.ambient, 64), 16);
            for (int v = 0; v < sum.rows; ++v)
                for (int u = 0; u < sum.cols; ++u) {
                    const cv::Vec3d e = lights_irradiance(x.lights, envmap_direction(u, v, sum.cols, sum.rows));
                    sum.at<cv::Vec3f>(v, u) += cv::Vec3f(float(e[0]), float(e[1]), float(e[2]));
                }
            const MapError e = map_error(sum, ref);
            const bool adaptive = m == LightMethod::Adaptive;
            std::printf("[ split ] %-9s %-8s %zu lights, explained %.0f%%: mean %.2f%%, max %.2f%%\n", name, adaptive ? "adaptive" : "paper",
                        x.lights.size(), 100 * x.explained_share, 100 * e.mean, 100 * e.max);
            EXPECT_LT(e.mean, adaptive ? 0.015 : 0.025) << name << " " << int(m);
            EXPECT_LT(e.max, adaptive ? 0.06 : 0.10) << name << " " << int(m);
        }
    }
}

namespace {
// A static scene with sensor noise: the truth map times (1 + 2% Gaussian) plus a read noise
// of 0.2% of the mean radiance, per texel, per frame.
cv::Mat noisy(const cv::Mat& truth, std::mt19937& rng) {
    std::normal_distribution<float> n(0, 1);
    const float read = 0.002f * float(cv::mean(truth)[1]);
    cv::Mat out = truth.clone();
    for (auto it = out.begin<cv::Vec3f>(); it != out.end<cv::Vec3f>(); ++it)
        for (int c = 0; c < 3; ++c) {
            // One draw per declarator (the operands of + are unsequenced; GCC drew the gain first).
            const float gain = n(rng), read_noise = n(rng);
            (*it)[c] = std::max(0.0f, (*it)[c] * (1 + 0.02f * gain) + read * read_noise);
        }
    return out;
}
}  // namespace

// 60 frames of the city at 256x128: zero id changes and jitter (largest angle of a reported
// direction from its mean) under 0.1 degrees. Then the sun is switched off (the sun and its
// glow, 8 degrees around it, scaled to 0): it must be gone within vanish_frames (3) frames, and nothing takes
// its id.
TEST(LightTracker, StaticNoisyScenesKeepIdsAndAnOffLightVanishes) {
    const cv::Mat truth = envmap_resample(full_hdri("city"), 128);
    std::mt19937 rng(7);
    LightTracker tracker;
    std::map<int, std::vector<Vec3>> seen;
    int sun_id = -1, id_changes = 0;
    for (int f = 0; f < 60; ++f) {
        const std::vector<Light> lights = tracker.update(extract_lights(noisy(truth, rng)).lights);
        if (f < 2) {
            EXPECT_TRUE(lights.empty());  // appear_frames = 3
            continue;
        }
        ASSERT_FALSE(lights.empty()) << f;
        if (sun_id < 0) sun_id = lights[0].id;
        id_changes += lights[0].id != sun_id;
        for (const Light& l : lights) {
            seen[l.id].push_back(l.direction);
            EXPECT_FALSE(l.moving) << "a still light flagged moving: light " << l.id << ", " << l.motion_deg << " deg, frame " << f;
        }
    }
    EXPECT_EQ(id_changes, 0);
    for (const auto& [id, dirs] : seen) {
        Vec3 mean(0, 0, 0);
        for (const Vec3& d : dirs) mean += d;
        mean = normalized(mean);
        double jitter = 0;
        for (const Vec3& d : dirs) jitter = std::max(jitter, deg_between(d, mean));
        EXPECT_LT(jitter, 0.1) << "light " << id;
        std::printf("[ track ] light %d: %zu frames, jitter %.4f deg\n", id, dirs.size(), jitter);
    }
    // Switch the sun off.
    const Vec3 sun = normalized(seen[sun_id].back());
    cv::Mat off = truth.clone();
    for (int v = 0; v < off.rows; ++v)
        for (int u = 0; u < off.cols; ++u)
            if (deg_between(envmap_direction(u, v, off.cols, off.rows), sun) < 8) off.at<cv::Vec3f>(v, u) = cv::Vec3f(0, 0, 0);
    int gone_after = -1;
    for (int f = 1; f <= 10; ++f) {
        const std::vector<Light> lights = tracker.update(extract_lights(noisy(off, rng)).lights);
        bool present = false;
        for (const Light& l : lights) present = present || l.id == sun_id || deg_between(l.direction, sun) < 3;
        if (!present && gone_after < 0) gone_after = f;
        if (gone_after > 0) EXPECT_FALSE(present) << f;
    }
    std::printf("[ track ] %d id changes; the switched-off sun gone after %d frames\n", id_changes, gone_after);
    EXPECT_GE(gone_after, 1);
    EXPECT_LE(gone_after, 3);
}

namespace {
// A dim sky (0.1) with one lamp, a disc of 5 deg radius and radiance 50 at 30 deg elevation and
// the given azimuth, 128 rows.
cv::Mat sky_with_lamp(double azimuth_deg) {
    cv::Mat env(128, 256, CV_32FC3, cv::Scalar(0.1, 0.1, 0.1));
    const double el = deg2rad(30), az = deg2rad(azimuth_deg);
    const Vec3 lamp(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u)
            if (deg_between(envmap_direction(u, v, env.cols, env.rows), lamp) < 5) env.at<cv::Vec3f>(v, u) = cv::Vec3f(50, 50, 50);
    return env;
}
}  // namespace

// A lamp (5 deg radius) held still for 4 updates, then moving `step` deg per update for 6: at
// 1 deg per update (under the direction's uncertainty, max(2.5, 0.5 x 5) deg) never flagged; at
// 5, 10 and 20 (past match_deg, 8: a jump the tracker continues) flagged moving from the second
// moving update on (moving_updates = 2), its motion within a texel (1.4 deg) of the step, its confidence scaled
// by uncertainty / motion, its direction the newest detection's (within a texel of the lamp),
// one id throughout.
TEST(LightTracker, AMovingLightIsFlaggedAndKeepsItsId) {
    for (double step : {1.0, 5.0, 10.0, 20.0}) {
        LightTracker tracker;
        int id = -1, flagged = 0;
        for (int f = 0; f < 10; ++f) {
            const double az = f < 4 ? 0 : (f - 3) * step;
            const std::vector<Light> lights = tracker.update(extract_lights(sky_with_lamp(az)).lights);
            if (f < 2) continue;  // appear_frames = 3
            ASSERT_EQ(lights.size(), 1u) << step << " deg/update, frame " << f;
            const Light& l = lights[0];
            if (id < 0) id = l.id;
            EXPECT_EQ(l.id, id) << step << " deg/update, frame " << f;
            flagged += l.moving;
            if (f < 5 || step < 2) {  // moving_updates = 2: flagged from the second moving update
                EXPECT_FALSE(l.moving) << step << " deg/update, frame " << f << ": " << l.motion_deg << " deg";
                continue;
            }
            EXPECT_TRUE(l.moving) << step << " deg/update, frame " << f << ": " << l.motion_deg << " deg";
            const double expected_motion = rad2deg(2 * std::asin(std::cos(deg2rad(30)) * std::sin(deg2rad(step) / 2)));
            EXPECT_NEAR(l.motion_deg, expected_motion, 1.4) << step;
            // The detection's confidence (<= 1) x uncertainty / motion; the uncertainty from its own radius (~5 deg).
            EXPECT_LE(l.confidence, std::max(2.5, 0.5 * 1.2 * l.angular_radius_deg) / l.motion_deg) << step;
            const double el = deg2rad(30), at = deg2rad(az);
            EXPECT_LT(deg_between(l.direction, Vec3(std::cos(el) * std::cos(at), std::cos(el) * std::sin(at), std::sin(el))), 1.4) << step;
        }
        std::printf("[ track ] lamp at %4.0f deg/update: flagged moving on %d of 6 moving updates (the first not: moving_updates)\n", step, flagged);
    }
}

TEST(LightingJson, RoundTripSortedWithTheArLayout) {
    const LightExtraction x = extract_lights(planted().env);
    LightingFrame f;
    f.sh9 = x.sh9;
    f.ambient_sh9 = x.ambient_sh9;
    f.lights = {x.lights[1], x.lights[0]};  // unsorted on purpose
    f.lights[0].id = 7, f.lights[1].id = 3;
    f.lights[1].moving = true, f.lights[1].motion_deg = 6.5;  // the brighter: moving
    const std::string path = fixtures::scratch("lighting-json") + "/lighting.json";
    write_lighting_json(f, path);
    const nlohmann::json j = read_json_file(path);
    ASSERT_EQ(j["lights"].size(), 2u);
    EXPECT_EQ(j["lights"][0]["id"], 3);  // the brighter first
    EXPECT_EQ(j["sh9"].size(), 9u);
    EXPECT_EQ(j["ar"]["spherical_harmonics"].size(), 27u);
    const LightingFrame back = read_lighting_json(path);
    EXPECT_NEAR(back.lights[0].direction.dot(x.lights[0].direction), 1, 1e-12);
    EXPECT_TRUE(back.lights[0].moving);
    EXPECT_EQ(back.lights[0].motion_deg, 6.5);
    EXPECT_FALSE(back.lights[1].moving);
    EXPECT_NEAR(back.sh9[4][1], x.sh9[4][1], 1e-12);
    // The AR layout is the ambient in the y-up frame: same radiance along mapped directions.
    const ArLightEstimate ar = ar_light_estimate(back);
    ShCoeffs yup;
    yup.order = 2;
    for (int k = 0; k < 9; ++k) yup.c.push_back(cv::Vec3d(ar.sh[3 * k], ar.sh[3 * k + 1], ar.sh[3 * k + 2]));
    for (const Vec3& d : {Vec3(0, 0, 1), normalized(Vec3(1, -1, 0.3))})
        EXPECT_NEAR(sh_radiance(yup, marker_to_y_up() * d)[0], sh_radiance(from_sh9(back.ambient_sh9), d)[0], 1e-4);
    EXPECT_NEAR((marker_to_y_up() * x.lights[0].direction).dot(ar.main_light_direction), 1, 1e-9);
    EXPECT_NEAR(ar.main_light_direction[1], x.lights[0].direction[2], 1e-9);  // M's up is y
}

TEST(LightingJson, ErrorsNameTheFileAndTheField) {
    const std::string dir = fixtures::scratch("lighting-json-bad");
    std::ofstream(dir + "/l.json") << R"({"sh9": [], "ambient_sh9": [], "lights": []})";
    try {
        read_lighting_json(dir + "/l.json");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("l.json: sh9"), std::string::npos) << e.what();
    }
    LightingFrame f;
    f.lights.resize(1);
    f.lights[0].id = 1;
    write_lighting_json(f, dir + "/ok.json");
    nlohmann::json j = read_json_file(dir + "/ok.json");
    j["lights"][0]["direction"] = {0, 0};
    write_json_file(j, dir + "/bad.json");
    try {
        read_lighting_json(dir + "/bad.json");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("lights[0]: direction"), std::string::npos) << e.what();
    }
}

// On a studio capture: the city rendered at 1/100 of the suggested exposure (the sun does
// not clip: what an HDR merge of brackets gives), unwrapped at 256x128, lights extracted with
// the unwrap's confidence as weights. Truth: the studio's dominant light. Measured 0.33 deg (the
// light's direction from its core, the texels above half its peak, of 1.4 deg; 0.04 from its
// region's energy centroid, which a glow or a bright neighbour pulls off the source); tolerance 0.5 deg. (At the suggested exposure the sun clips in 8 bits and no light
// explains 5% of the map: the HDR stage has to come first.)
TEST(Lights, DominantLightOfAStudioCapture) {
    StudioOptions so;
    so.hdri_path = fixtures::hdri("city");
    const Studio studio(so, CameraModel("LENSMODEL_OPENCV5", {1000, 1000, 639.5, 359.5, -0.12, 0.05, 0.0005, -0.0003, -0.01}, 1280, 720));
    const Pose pose = orbit_poses(studio.options().rig, SequenceOptions())[0];
    const double exposure = studio.suggested_exposure() * 0.01;
    UnwrapOptions u;
    u.env_height = 128;
    u.exposure_s = exposure;
    u.response = studio.options().response;
    const UnwrapResult r = unwrap(studio.render(pose, exposure, 3), studio.camera(), studio.options().rig, pose, u);
    LightOptions o;
    o.weights = r.confidence;
    o.clip_threshold = 0.98 / (exposure * studio.options().gain * 0.8);  // code 250 through the 0.8 mirror
    const LightExtraction x = extract_lights(r.env, o);
    ASSERT_FALSE(x.lights.empty());
    EXPECT_LT(deg_between(x.lights[0].direction, studio.dominant_light().direction), 0.5);
    std::printf("[ sun ] studio capture of city: %.3f deg\n", deg_between(x.lights[0].direction, studio.dominant_light().direction));
    EXPECT_FALSE(x.lights[0].clipped);
}
