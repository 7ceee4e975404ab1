#include "core/error.hpp"
#include "core/rig.hpp"
#include "fixtures.hpp"

#include <fstream>
#include <gtest/gtest.h>

using namespace pt;

TEST(Rig, SaveLoadRoundTrip) {
    const std::string path = fixtures::scratch("rig") + "/rig.json";
    Rig rig;
    rig.marker_id = 7;
    rig.sphere_center_m = Vec3(0.1, -0.02, 0.04);
    save_rig(rig, path);
    const Rig back = load_rig(path);
    EXPECT_EQ(back.marker_family, "tag36h11");
    EXPECT_EQ(back.marker_id, 7);
    EXPECT_EQ(back.sphere_center_m, rig.sphere_center_m);
}

TEST(Rig, ErrorsNameTheFileAndTheField) {
    const std::string path = fixtures::scratch("rig-bad") + "/rig.json";
    std::ofstream(path) << R"({"marker":{"family":"tag36h11","id":0,"size_m":"big"},"sphere":{"center_m":[0,0,0.05],"radius_m":0.03}})";
    try {
        load_rig(path);
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::Format);
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("marker.size_m"), std::string::npos) << e.what();
    }
    std::ofstream(path) << "{ not json";
    EXPECT_THROW(load_rig(path), Error);
    EXPECT_THROW(load_rig(path + ".missing"), Error);
}

TEST(Pose, LookAtPutsTheTargetOnTheOpticalAxis) {
    const Pose p = look_at(Vec3(0.5, -0.3, 0.4), Vec3(0.05, 0, 0), Vec3(0, 0, 1));
    const Vec3 t = p.to_camera(Vec3(0.05, 0, 0));
    EXPECT_NEAR(t[0], 0, 1e-12);
    EXPECT_NEAR(t[1], 0, 1e-12);
    EXPECT_GT(t[2], 0);
    // World up (+z) points up the image (-y in OpenCV's camera).
    EXPECT_LT((p.R * Vec3(0, 0, 1))[1], 0);
    EXPECT_NEAR(cv::norm(p.camera_center_m() - Vec3(0.5, -0.3, 0.4)), 0, 1e-12);
}

// A second_sphere in rig.json: read, written, and refused where it overlaps the first ball,
// naming the field.
TEST(Rig, SecondSphereRoundTripAndOverlapRefused) {
    const std::string dir = fixtures::scratch("two_spheres_rig");
    Rig rig;
    Rig::Sphere second;
    second.center_m = Vec3(-0.12, 0.02, 0.04);
    second.radius_m = 0.025;
    second.reflectance = Vec3(0.04, 0.04, 0.04);
    second.fresnel = 1;
    rig.second_sphere = second;
    save_rig(rig, dir + "/rig.json");
    const Rig back = load_rig(dir + "/rig.json");
    ASSERT_TRUE(back.second_sphere.has_value());
    EXPECT_LT(cv::norm(back.second_sphere->center_m - second.center_m), 1e-12);
    EXPECT_EQ(back.second_sphere->radius_m, 0.025);
    EXPECT_EQ(back.second_sphere->fresnel, 1);
    EXPECT_EQ(back.second_sphere->reflectance, second.reflectance);
    const Rig as_first = back.second_sphere_rig();
    EXPECT_EQ(as_first.sphere_radius_m, 0.025);
    EXPECT_FALSE(as_first.second_sphere.has_value());
    Rig overlapping = rig;
    overlapping.second_sphere->center_m = rig.sphere_center_m + Vec3(0.03, 0, 0);
    try {
        save_rig(overlapping, dir + "/bad.json");
        FAIL() << "overlapping balls were accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("second_sphere.center_m"), std::string::npos) << e.what();
    }
}

// A real ball's reflectance rises toward grazing incidence: the default (Rig's, the second
// ball's too) is Schlick's Fresnel at full weight, and a rig.json that leaves "fresnel" out
// (either ball) reads as that default, not as a constant mirror.
TEST(Rig, FresnelDefaultsToARealBallAlsoWhenRigJsonLeavesItOut) {
    EXPECT_EQ(Rig().sphere_fresnel, 1.0);
    EXPECT_EQ(Rig::Sphere().fresnel, Rig().sphere_fresnel);
    const std::string path = fixtures::scratch("rig-no-fresnel") + "/rig.json";
    std::ofstream(path) << R"({"marker":{"family":"tag36h11","id":0,"size_m":0.1},)"
                        << R"("sphere":{"center_m":[0.12,0,0.05],"radius_m":0.03,"reflectance":[0.6,0.6,0.6]},)"
                        << R"("second_sphere":{"center_m":[-0.12,0,0.05],"radius_m":0.03}})";
    const Rig back = load_rig(path);
    EXPECT_EQ(back.sphere_fresnel, 1.0);
    ASSERT_TRUE(back.second_sphere.has_value());
    EXPECT_EQ(back.second_sphere->fresnel, 1.0);
    // R0 at normal incidence, 1 at grazing, Schlick's (1 - cos)^5 between (exact arithmetic).
    EXPECT_DOUBLE_EQ(back.reflectance_at(1)[0], 0.6);
    EXPECT_DOUBLE_EQ(back.reflectance_at(0)[0], 1.0);
    EXPECT_DOUBLE_EQ(back.reflectance_at(0.5)[0], 0.6 + 0.4 / 32);
    // An explicit 0 is kept: the idealised constant mirror.
    std::ofstream(path) << R"({"marker":{"family":"tag36h11","id":0,"size_m":0.1},)"
                        << R"("sphere":{"center_m":[0.12,0,0.05],"radius_m":0.03,"fresnel":0}})";
    EXPECT_EQ(load_rig(path).sphere_fresnel, 0.0);
}
