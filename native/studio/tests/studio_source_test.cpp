// The studio as a live source ("studio:<hdri>[?point-light=...]"): the rig's second ball and the
// URI's lamps are filmed, frame for frame the studio's own sequence frames; bad options are
// refused naming the source and the option.
#include "core/error.hpp"
#include "comma_locale.hpp"
#include "fixtures.hpp"
#include "studio/studio_source.hpp"

#include <gtest/gtest.h>
#include <functional>

using namespace pt;

namespace {

std::string error_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

Rig two_ball_rig() {
    Rig rig;
    rig.sphere_center_m = Vec3(0.12, 0, 0.05);
    Rig::Sphere second;
    second.center_m = Vec3(-0.12, 0, 0.05);
    second.reflectance = Vec3(0.04, 0.04, 0.04);
    second.fresnel = 1;
    rig.second_sphere = second;
    return rig;
}

SourceSpecOptions spec_options(const Rig& rig) {
    StudioSourceSpec studio;
    studio.camera = CameraModel::pinhole_from_fov(160, 90, 60);
    studio.rig = rig;
    studio.studio.orbit.frame_count = 2;
    SourceSpecOptions o;
    o.scheme_options["studio"] = studio;
    return o;
}

}  // namespace

// Both frames of the source are the studio's sequence frames of the world with the second ball
// and the lamps (bit for bit: the same renderer, poses and seeds), and differ from the one-ball
// rig's under the same lamps: the second ball is in the picture.
TEST(StudioSource, FilmsTheRigsSecondBallAndTheUrisLamps) {
    register_studio_source();
    const Rig rig = two_ball_rig();
    const std::string hdri = fixtures::hdri("sunset");
    const std::string spec = "studio:" + hdri + "?point-light=0.24,-0.18,0.31,0.025,23&point-light=-0.2,0.1,0.4,0.02,5,4,3";
    const StudioUri uri = parse_studio_uri(spec, spec.substr(7));
    EXPECT_EQ(uri.hdri, hdri);
    ASSERT_EQ(uri.point_lights.size(), 2u);
    EXPECT_EQ(uri.point_lights[1].radiance, Vec3(5, 4, 3));
    EXPECT_EQ(uri.point_lights[0].radiance, Vec3(23, 23, 23));
    EXPECT_EQ(uri.point_lights[0].position_m, Vec3(0.24, -0.18, 0.31));
    EXPECT_DOUBLE_EQ(uri.point_lights[0].radius_m, 0.025);
    // A name resolves in Blender's studiolights, options or not.
    EXPECT_EQ(parse_studio_uri("studio:sunset?point-light=0,0,1,0.1,1", "sunset?point-light=0,0,1,0.1,1").hdri, hdri);

    StudioOptions world;
    world.hdri_path = hdri;
    world.rig = rig;
    world.point_lights = uri.point_lights;
    const SourceSpecOptions o = spec_options(rig);
    const StudioSourceSpec& given = std::any_cast<const StudioSourceSpec&>(o.scheme_options.at("studio"));
    const Studio studio(world, *given.camera);
    auto source = open_source(spec, o);
    Rig one_ball = rig;
    one_ball.second_sphere.reset();
    auto plain = open_source(spec, spec_options(one_ball));
    for (int i = 0; i < 2; ++i) {
        Frame f, p;
        ASSERT_TRUE(source->read(f));
        ASSERT_TRUE(plain->read(p));
        const cv::Mat expected = studio.render_frame(sequence_frame(studio, given.studio.orbit, i, i, 1, f.exposure_s));
        EXPECT_EQ(cv::norm(f.image, expected, cv::NORM_INF), 0) << "frame " << i;
        EXPECT_GT(cv::norm(f.image, p.image, cv::NORM_L1), 0) << "frame " << i << ": the second ball is filmed";
    }
}

TEST(StudioSource, BadOptionsNameTheSourceAndTheOption) {
    register_studio_source();
    const std::string hdri = fixtures::hdri("sunset");
    const SourceSpecOptions o = spec_options(two_ball_rig());
    const auto open = [&](const std::string& query) { return error_of([&] { open_source("studio:" + hdri + query, o); }); };
    const std::string few = open("?point-light=0.2,0.1,0.3");
    EXPECT_NE(few.find("point-light: \"0.2,0.1,0.3\" is not X,Y,Z,R,L"), std::string::npos) << few;
    EXPECT_NE(few.find("(3 numbers)"), std::string::npos) << few;
    EXPECT_NE(few.find("source \"studio:" + hdri), std::string::npos) << few;
    const std::string text = open("?point-light=0.2,0.1,x,0.02,5");
    EXPECT_NE(text.find("'x' is not a number"), std::string::npos) << text;
    const std::string unknown = open("?lamp=0.2,0.1,0.3,0.02,5");
    EXPECT_NE(unknown.find("option \"lamp=0.2,0.1,0.3,0.02,5\" is not point-light="), std::string::npos) << unknown;
    EXPECT_NE(open("?").find("option \"\" is not point-light="), std::string::npos);
    // The studio's own checks, with the source named: a lamp inside the second ball, one under the table.
    const std::string inside = open("?point-light=-0.12,0,0.05,0.01,5");
    EXPECT_NE(inside.find("must not overlap a ball"), std::string::npos) << inside;
    EXPECT_NE(inside.find("source \"studio:"), std::string::npos) << inside;
    EXPECT_NE(open("?point-light=0.3,0.3,0.01,0.02,5").find("above the table"), std::string::npos);
    EXPECT_NE(error_of([] { open_source("studio:?point-light=0,0,1,0.1,1", {}); }).find("needs an HDRI"), std::string::npos);
    EXPECT_NE(error_of([] { open_source("studio:nosuch?point-light=0,0,1,0.1,1", {}); }).find("no such HDRI"), std::string::npos);
}

// A host's decimal comma (de_DE): strtod read "0.24" as 0 there and refused the lamp.
TEST(StudioSource, PointLightUnderACommaLocale) {
    ASSERT_COMMA_LOCALE(locale);
    const PointLight l = parse_point_light("--point-light", "0.24,-0.18,0.31,0.025,2.5");
    EXPECT_EQ(l.position_m, Vec3(0.24, -0.18, 0.31));
    EXPECT_EQ(l.radius_m, 0.025);
    EXPECT_EQ(l.radiance, Vec3(2.5, 2.5, 2.5));
    EXPECT_NE(error_of([] { parse_point_light("--point-light", "0.2,0.1,0.3,0.02,1x"); }).find("'1x' is not a number"), std::string::npos);
}
