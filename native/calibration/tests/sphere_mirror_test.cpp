// The sphere calibration on frames of a ball that mirrors the table, as a real chrome ball
// does: its lower half shows the table, so its rim against the table is faint, and the
// strongest circular edge is inside the ball (where the mirrored room meets the mirrored
// table). From a rig guess 2 cm off, 8 views, against the studio's truth.
#include "calibration/sphere_frames.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <algorithm>
#include <cstdio>
#include <random>

using namespace pt;

namespace {

const CameraModel kCamera("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0}, 640, 480);

struct MirrorCase {
    StudioOptions studio;
    std::vector<Pose> poses;
    Rig nominal;  // the user's guess of the rig: the centre 2 cm off, the radius 2 mm off
};

// Seed s: an HDRI, 8 views around the ball at varied heights and distances, and a guess 2 cm
// off in a random direction with the radius 2 mm too large or too small.
MirrorCase mirror_case(uint64_t seed, int views = 8) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    MirrorCase c;
    c.studio.hdri_path = fixtures::hdri(fixtures::kHdris[seed % 8]);
    c.studio.env_rotation_deg = 360 * u(rng);
    c.studio.mirror_reflects_table = true;
    c.studio.supersampling = 2;
    const Rig& rig = c.studio.rig;
    const Vec3 target = 0.5 * Vec3(rig.sphere_center_m[0], rig.sphere_center_m[1], 0);
    const double start = -170 + 40 * u(rng);
    for (int i = 0; i < views; ++i) {
        const double az = deg2rad(start + 100.0 * i / (views - 1) + 6 * (u(rng) - 0.5));
        const double el = deg2rad(30 + 25 * u(rng)), d = 0.38 + 0.1 * u(rng);
        c.poses.push_back(look_at(target + d * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)),
                                  target, Vec3(0, 0, 1)));
    }
    c.nominal = rig;
    const double a = 2 * kPi * u(rng), z = 2 * u(rng) - 1;
    const Vec3 dir(std::sqrt(1 - z * z) * std::cos(a), std::sqrt(1 - z * z) * std::sin(a), z);
    c.nominal.sphere_center_m += 0.020 * dir;
    c.nominal.sphere_radius_m += u(rng) < 0.5 ? -0.002 : 0.002;
    return c;
}

std::vector<std::string> render_case(const MirrorCase& c, const std::string& dir, uint64_t seed) {
    const Studio studio(c.studio, kCamera);
    std::vector<std::string> files;
    for (size_t i = 0; i < c.poses.size(); ++i) {
        char name[64];
        std::snprintf(name, sizeof name, "/view_%02zu.png", i);
        files.push_back(dir + name);
        save_image(studio.render(c.poses[i], studio.suggested_exposure(), seed * 100 + i), files.back());
    }
    return files;
}

}  // namespace

TEST(SphereMirror, EightViewsOfABallThatMirrorsTheTableFromAGuessTwoCentimetresOff) {
    const MirrorCase c = mirror_case(1);
    const std::string dir = fixtures::scratch("sphere-mirror-8");
    const std::vector<std::string> files = render_case(c, dir, 1);
    const SphereFramesResult r = calibrate_sphere_frames(files, kCamera, c.nominal, SphereFramesOptions());
    const Rig& truth = c.studio.rig;
    const double centre_mm = cv::norm(r.sphere.center_m - truth.sphere_center_m) * 1e3;
    const double radius_mm = std::abs(r.sphere.radius_m - truth.sphere_radius_m) * 1e3;
    std::printf("centre error %.3f mm (sigma %.3f %.3f %.3f), radius error %.3f mm (sigma %.3f), %zu views, %zu rejected\n",
                centre_mm, r.sphere.center_sigma_mm[0], r.sphere.center_sigma_mm[1], r.sphere.center_sigma_mm[2], radius_mm,
                r.sphere.radius_sigma_mm, r.views.size(), r.rejected.size());
    for (const std::string& why : r.rejected) std::printf("  rejected %s\n", why.c_str());
    write_sphere_plots(r, kCamera, dir);
    // The target: centre within 1 mm, radius within 0.5 mm.
    EXPECT_LT(centre_mm, 1.0);
    EXPECT_LT(radius_mm, 0.5);
}
