// write_atomically / append_line: the previous file survives a writer that fails, and no
// temporary is left behind.
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "fixtures.hpp"

#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <sstream>
#include <thread>
#include <vector>

using namespace pt;
namespace fs = std::filesystem;

namespace {
std::string contents(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

int temporaries_in(const std::string& dir) {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string().find(".tmp-") != std::string::npos;
    return n;
}
}  // namespace

TEST(AtomicFile, ReplacesTheFileAndKeepsTheExtensionOfTheTemporary) {
    const std::string dir = fixtures::scratch("atomic-replace");
    const std::string path = dir + "/out.exr";
    write_file_atomically(path, "first", 5);
    std::string seen_temporary;
    write_atomically(path, [&](const std::string& temporary) {
        seen_temporary = temporary;
        EXPECT_EQ(contents(path), "first") << "the old file must stay in place while the new one is written";
        std::ofstream(temporary) << "second";
    });
    EXPECT_EQ(contents(path), "second");
    EXPECT_EQ(fs::path(seen_temporary).parent_path(), fs::path(dir));
    EXPECT_EQ(fs::path(seen_temporary).extension(), ".exr");  // encoders choose the format by it
    EXPECT_EQ(temporaries_in(dir), 0);
}

TEST(AtomicFile, AFailedWriterLeavesThePreviousFileAndNoTemporary) {
    const std::string dir = fixtures::scratch("atomic-fail");
    const std::string path = dir + "/report.json";
    write_file_atomically(path, "{\"ok\": 1}\n", 10);
    try {
        write_atomically(path, [&](const std::string& temporary) {
            std::ofstream(temporary) << "{\"half";
            fail(Status::IO, temporary + ": disk full");
        });
        FAIL() << "the writer's error must propagate";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::IO);
        // The message names the file the caller asked for, not the temporary.
        EXPECT_EQ(std::string(e.what()), path + ": disk full");
    }
    EXPECT_EQ(contents(path), "{\"ok\": 1}\n");
    EXPECT_EQ(temporaries_in(dir), 0);
}

TEST(AtomicFile, MissingFolderIsAnIoErrorNamingThePath) {
    const std::string dir = fixtures::scratch("atomic-missing");
    try {
        write_file_atomically(dir + "/no/such/out.png", "x", 1);
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::IO);
        EXPECT_NE(std::string(e.what()).find(dir + "/no/such/out.png"), std::string::npos) << e.what();
    }
}

TEST(AtomicFile, ConcurrentWritersOfOneFileLeaveOneWholeVersion) {
    const std::string dir = fixtures::scratch("atomic-concurrent");
    const std::string path = dir + "/map.json";
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&, t] {
            const std::string text(4096, static_cast<char>('a' + t));
            for (int i = 0; i < 25; ++i) write_file_atomically(path, text.data(), text.size());
        });
    for (auto& th : threads) th.join();
    const std::string final_text = contents(path);
    ASSERT_EQ(final_text.size(), 4096u);
    EXPECT_EQ(final_text, std::string(4096, final_text[0]));  // one writer's version, not a mix
    EXPECT_EQ(temporaries_in(dir), 0);
}

TEST(AppendLine, AppendsWholeLines) {
    const std::string dir = fixtures::scratch("append-line");
    const std::string path = dir + "/frames.jsonl";
    append_line(path, "{\"a\": 1}");
    append_line(path, "{\"b\": 2}");
    EXPECT_EQ(contents(path), "{\"a\": 1}\n{\"b\": 2}\n");
    try {
        append_line(dir + "/missing/frames.jsonl", "x");
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), Status::IO);
        EXPECT_NE(std::string(e.what()).find("missing/frames.jsonl"), std::string::npos);
    }
}
