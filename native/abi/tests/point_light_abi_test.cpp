// pt_point_light_parse: the one parser of a point light's text (the studio: source's
// point-light option and simulate --point-light through the managed CLI): 5 or 7 numbers,
// errors naming the option, the output untouched on every error.
#include "probetool/probetool.h"

#include <cstring>
#include <gtest/gtest.h>
#include <string>

namespace {

pt_point_light sentinel() {
    pt_point_light p;
    std::memset(&p, 0xA5, sizeof p);
    return p;
}

bool same_bytes(const pt_point_light& a, const pt_point_light& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(PointLightParse, FiveNumbersAreAGreyLampSevenAnRgbOne) {
    pt_point_light p = sentinel();
    ASSERT_EQ(pt_point_light_parse("0.24,-0.18,0.31,0.025,23", "--point-light", &p), PT_OK) << pt_last_error();
    EXPECT_DOUBLE_EQ(p.position_m[0], 0.24);
    EXPECT_DOUBLE_EQ(p.position_m[1], -0.18);
    EXPECT_DOUBLE_EQ(p.position_m[2], 0.31);
    EXPECT_DOUBLE_EQ(p.radius_m, 0.025);
    for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(p.radiance[c], 23);

    ASSERT_EQ(pt_point_light_parse("-0.2,0.1,0.4,2e-2,5,4,3", "--point-light", &p), PT_OK) << pt_last_error();
    EXPECT_DOUBLE_EQ(p.radius_m, 0.02);
    EXPECT_DOUBLE_EQ(p.radiance[0], 5);
    EXPECT_DOUBLE_EQ(p.radiance[1], 4);
    EXPECT_DOUBLE_EQ(p.radiance[2], 3);
}

TEST(PointLightParse, BadTextIsAnErrorNamingTheOptionAndLeavesTheOutput) {
    struct Case {
        const char* text;
        const char* says;
    };
    const Case cases[] = {
        {"0.2,0.1,0.3", "(3 numbers)"},        {"0.2,0.1,0.3,0.01,5,4", "(6 numbers)"},
        {"0.2,0.1,0.3,0.01,bright", "'bright' is not a number"}, {"0.2,,0.3,0.01,5", "'' is not a number"},
        {"0.2,0.1,0.3,0.01,nan", "'nan' is not a number"},      {"0.2,0.1,0.3,0.01,1e999", "'1e999' is not a number"},
        {"", "'' is not a number"},            {"0.2,0.1,0.3,0.01,5,", "'' is not a number"},
    };
    for (const Case& c : cases) {
        const pt_point_light before = sentinel();
        pt_point_light p = before;
        EXPECT_EQ(pt_point_light_parse(c.text, "--point-light", &p), PT_ERROR_INVALID_ARGUMENT) << c.text;
        const std::string message = pt_last_error();
        EXPECT_EQ(message.rfind("--point-light: \"" + std::string(c.text) + "\" is not X,Y,Z,R,L or X,Y,Z,R,LR,LG,LB", 0), 0u) << message;
        EXPECT_NE(message.find(c.says), std::string::npos) << message;
        EXPECT_TRUE(same_bytes(p, before)) << c.text;
    }
}

TEST(PointLightParse, NullArgumentsAreRefusedByName) {
    pt_point_light p = sentinel();
    const pt_point_light before = p;
    EXPECT_EQ(pt_point_light_parse(nullptr, "--point-light", &p), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("text: NULL"), std::string::npos);
    EXPECT_EQ(pt_point_light_parse("0,0,0.3,0.01,5", nullptr, &p), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("name: NULL"), std::string::npos);
    EXPECT_TRUE(same_bytes(p, before));
    EXPECT_EQ(pt_point_light_parse("0,0,0.3,0.01,5", "--point-light", nullptr), PT_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(pt_last_error()).find("out: NULL"), std::string::npos);
}
