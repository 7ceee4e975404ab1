#pragma once
// Numbers in files and on command lines, read and written with a '.' whatever the process's
// locale: strtod, sscanf("%lf"), printf("%g") follow LC_NUMERIC (a host app may call setlocale;
// de_DE reads "0.025" as 0) and ostream << double follows std::locale::global. These use
// std::from_chars / std::to_chars, which follow no locale.
#include <optional>
#include <string>
#include <string_view>

namespace pt {

// The whole of `text` as a finite number ("0.025", "-1e-3", "+2"), or nothing: no spaces, no
// trailing characters, no "inf"/"nan", no comma for a decimal point.
std::optional<double> parse_number(std::string_view text);

// parse_number or pt::Error(InvalidArgument) "WHAT: 'TEXT' is not a number".
double parse_number_or_fail(std::string_view text, const std::string& what);

// The shortest text that reads back to exactly `v` ("0.025", "1e-07").
std::string format_number(double v);

// printf's "%.{significant}g" with a '.' whatever the locale (formats meant for people: "0.03").
std::string format_number(double v, int significant);

// printf's "%.{decimals}f" with a '.' whatever the locale ("210.000").
std::string format_fixed(double v, int decimals);

// While alive, this thread reads and writes numbers in the "C" locale: for C libraries that
// parse text with strtod (mrcal's .cameramodel parser refuses "1000.5" under de_DE). Per thread
// (uselocale), so other threads and the host's own locale are untouched.
class ClassicNumbersInThisThread {
public:
    ClassicNumbersInThisThread();
    ~ClassicNumbersInThisThread();
    ClassicNumbersInThisThread(const ClassicNumbersInThisThread&) = delete;
    ClassicNumbersInThisThread& operator=(const ClassicNumbersInThisThread&) = delete;

private:
    void* classic_ = nullptr;   // locale_t
    void* previous_ = nullptr;  // locale_t
};

}  // namespace pt
