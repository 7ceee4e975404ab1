// Numbers read and written the same under a host's locale with a decimal comma (de_DE): the
// board specs (sscanf "%lf" and strtod before), the number helpers, and JSON files.
#include "comma_locale.hpp"
#include "core/board.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/number.hpp"
#include "fixtures.hpp"

#include <clocale>
#include <cstdlib>
#include <fstream>
#include <gtest/gtest.h>
#include <sstream>
#include <thread>

using namespace pt;

TEST(Number, ParsesWholeFiniteNumbersOnly) {
    EXPECT_EQ(parse_number("0.025"), 0.025);
    EXPECT_EQ(parse_number("-1e-3"), -1e-3);
    EXPECT_EQ(parse_number("+2"), 2.0);
    EXPECT_EQ(parse_number("7"), 7.0);
    for (const char* bad : {"", " 1", "1 ", "0,025", "1.5x", "inf", "nan", "+", "+-1", "--1", "1e999", "0x10"})
        EXPECT_FALSE(parse_number(bad).has_value()) << "'" << bad << "'";
    try {
        parse_number_or_fail("2,2", "--response gamma");
        FAIL() << "accepted 2,2";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), "--response gamma: '2,2' is not a number");
    }
}

TEST(Number, FormatsRoundTripAndLikePrintfInTheCLocale) {
    for (double v : {0.025, 1.0 / 3.0, 1e-7, 1234567.125, -0.0042, 1e300})
        EXPECT_EQ(parse_number(format_number(v)), v) << format_number(v);
    EXPECT_EQ(format_number(0.025), "0.025");
    EXPECT_EQ(format_number(0.03, 6), "0.03");
    EXPECT_EQ(format_number(1.0 / 3.0, 9), "0.333333333");
    EXPECT_EQ(format_fixed(210.0, 3), "210.000");
    EXPECT_EQ(format_fixed(-1.25, 1), "-1.2");  // printf's round-half-even on the binary value
}

TEST(Number, CommaLocaleChangesNothing) {
    ASSERT_COMMA_LOCALE(locale);
    EXPECT_EQ(parse_number("0.025"), 0.025);
    EXPECT_FALSE(parse_number("0,025").has_value());
    EXPECT_EQ(format_number(0.025), "0.025");
    EXPECT_EQ(format_number(1.5, 6), "1.5");
    EXPECT_EQ(format_fixed(210.0, 3), "210.000");
}

TEST(Number, BoardSpecsUnderACommaLocale) {
    ASSERT_COMMA_LOCALE(locale);
    const Chessboard chess = parse_board("chessboard:9x6:0.025");
    EXPECT_EQ(chess.square_m, 0.025);
    EXPECT_EQ(chess.spec(), "chessboard:9x6:0.025");
    const Chessboard grid = parse_board("apriltag:6x4:0.03:tag36h11");
    EXPECT_EQ(grid.square_m, 0.03);
    EXPECT_EQ(grid.spec(), "apriltag:6x4:0.03:tag36h11");
    EXPECT_EQ(parse_board(grid.spec()).square_m, grid.square_m);
    // The comma is not a decimal point in a spec, under any locale.
    EXPECT_THROW(parse_board("chessboard:9x6:0,025"), Error);
    EXPECT_THROW(parse_board("apriltag:6x4:0,03"), Error);
}

TEST(Number, BoardSpecRefusalsStillNameTheField) {
    for (const char* bad : {"chessboard:9x6:", "chessboard:9x6:0.025mm", "chessboard:9x6:x"}) {
        try {
            parse_board(bad);
            FAIL() << "accepted " << bad;
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("SQUARE_M"), std::string::npos) << e.what();
        }
    }
    try {
        parse_board("apriltag:6x4:0.03m");
        FAIL() << "accepted 0.03m";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("TAG_M: '0.03m'"), std::string::npos) << e.what();
    }
}

// nlohmann's reader and writer follow no locale; kept here so a change of JSON library is caught.
TEST(Number, JsonFilesUnderACommaLocale) {
    ASSERT_COMMA_LOCALE(locale);
    const std::string path = fixtures::scratch("number-json") + "/rig.json";
    write_json_file(nlohmann::json{{"sphere_radius_m", 0.0254}, {"marker_size_m", 0.05}}, path);
    std::ifstream in(path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("0.0254"), std::string::npos) << text;
    const nlohmann::json j = read_json_file(path);
    JsonReader r(path, j);
    EXPECT_EQ(r.number("sphere_radius_m"), 0.0254);
    EXPECT_EQ(r.number("marker_size_m"), 0.05);
}

// What a C library reading numbers with strtod sees inside ClassicNumbersInThisThread: the C
// locale in this thread only, and the host's comma again after.
TEST(Number, ClassicNumbersInThisThreadIsPerThreadAndScoped) {
    ASSERT_COMMA_LOCALE(locale);
    EXPECT_EQ(std::strtod("2.5", nullptr), 2.0);  // the host's locale stops at the '.'
    {
        const ClassicNumbersInThisThread classic;
        EXPECT_EQ(std::strtod("2.5", nullptr), 2.5);
        double other_thread = 0;
        std::thread([&] { other_thread = std::strtod("2.5", nullptr); }).join();
        EXPECT_EQ(other_thread, 2.0);
    }
    EXPECT_EQ(std::strtod("2.5", nullptr), 2.0);
}
