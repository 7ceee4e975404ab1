#pragma once
// A host app's locale with a decimal comma, for the time of one test: setlocale(LC_ALL) (what
// strtod, sscanf and printf follow) and std::locale::global (what new streams follow), both put
// back after. scripts/install-deps.sh generates de_DE.UTF-8.
#include <gtest/gtest.h>

#include <clocale>
#include <cstdio>
#include <locale>
#include <string>

namespace pt::fixtures {

class CommaDecimalLocale {
public:
    CommaDecimalLocale() : previous_c_(std::setlocale(LC_ALL, nullptr)), previous_cpp_(std::locale()) {
        for (const char* name : {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "nl_NL.UTF-8"}) {
            try {
                std::locale::global(std::locale(name));  // sets the C locale too (a named locale)
                name_ = name;
                break;
            } catch (const std::runtime_error&) {
            }
        }
        char probe[32];
        std::snprintf(probe, sizeof probe, "%.1f", 0.5);
        active_ = !name_.empty() && std::string(probe) == "0,5";
    }
    ~CommaDecimalLocale() {
        std::locale::global(previous_cpp_);
        std::setlocale(LC_ALL, previous_c_.c_str());
    }
    CommaDecimalLocale(const CommaDecimalLocale&) = delete;
    CommaDecimalLocale& operator=(const CommaDecimalLocale&) = delete;

    // False when the machine has no such locale: the test then fails, it does not pass vacuously.
    bool active() const { return active_; }
    const std::string& name() const { return name_; }

private:
    std::string previous_c_;
    std::locale previous_cpp_;
    std::string name_;
    bool active_ = false;
};

// ASSERT_COMMA_LOCALE(var): a test's first line.
#define ASSERT_COMMA_LOCALE(var)                 \
    ::pt::fixtures::CommaDecimalLocale var;      \
    ASSERT_TRUE(var.active()) << "no locale with a decimal comma: run scripts/install-deps.sh (it generates de_DE.UTF-8)"

}  // namespace pt::fixtures
