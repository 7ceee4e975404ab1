// read_json_file: every way a file can fail to be JSON is a pt::Error(Format) naming the file.
#include "core/error.hpp"
#include "core/json.hpp"
#include "fixtures.hpp"

#include <fstream>
#include <gtest/gtest.h>

using namespace pt;

// Found by fuzz_response_json (native/fuzz/regressions/fuzz_response_json/number-overflow.json):
// a number beyond a double's range made nlohmann throw out_of_range, which escaped as another
// exception type without the file's name.
TEST(JsonFile, NumberOverflowIsAFormatErrorNamingTheFile) {
    const std::string path = fixtures::scratch("json-overflow") + "/response.json";
    std::ofstream(path) << R"({"kind": "gamma", "gamma": 0.1247e181851863861})";
    try {
        read_json_file(path);
        FAIL() << "a number that overflows a double must be refused";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::Format);
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("overflow"), std::string::npos) << e.what();
    }
}

TEST(JsonFile, TruncatedAndEmptyFilesAreFormatErrors) {
    const std::string dir = fixtures::scratch("json-truncated");
    for (const char* text : {"", "{\"a\": [1, 2", "\xff\xfe not json"}) {
        const std::string path = dir + "/f.json";
        std::ofstream(path) << text;
        try {
            read_json_file(path);
            FAIL() << "accepted: " << text;
        } catch (const Error& e) {
            EXPECT_EQ(e.status(), Status::Format);
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
        }
    }
}
