#include "core/number.hpp"
#include "core/error.hpp"
#include <algorithm>
#include <charconv>
#include <clocale>
#include <cmath>
#include <locale.h>

namespace pt {

std::optional<double> parse_number(std::string_view text) {
    // strtod took a leading '+'; from_chars does not.
    if (text.size() > 1 && text[0] == '+' && text[1] != '-' && text[1] != '+') text.remove_prefix(1);
    double v = 0;
    const char* end = text.data() + text.size();
    const auto [at, error] = std::from_chars(text.data(), end, v);
    if (text.empty() || error != std::errc() || at != end || !std::isfinite(v)) return std::nullopt;
    return v;
}

double parse_number_or_fail(std::string_view text, const std::string& what) {
    const auto v = parse_number(text);
    if (!v) fail(Status::InvalidArgument, what + ": '" + std::string(text) + "' is not a number");
    return *v;
}

std::string format_number(double v) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

std::string format_number(double v, int significant) {
    char buf[128];  // general switches to e-notation beyond `significant` digits: 40 + exponent fit
    const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, std::clamp(significant, 1, 40));
    return std::string(buf, r.ptr);
}

std::string format_fixed(double v, int decimals) {
    char buf[400];  // a double's 309 integer digits and the decimals
    const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, std::clamp(decimals, 0, 40));
    if (r.ec != std::errc()) return format_number(v);
    return std::string(buf, r.ptr);
}

ClassicNumbersInThisThread::ClassicNumbersInThisThread() {
    const locale_t current = uselocale(static_cast<locale_t>(nullptr));
    // newlocale consumes its base: a copy of this thread's locale, numbers turned to "C".
    const locale_t base = duplocale(current);
    const locale_t classic = base ? newlocale(LC_NUMERIC_MASK, "C", base) : static_cast<locale_t>(nullptr);
    if (!classic) {
        if (base) freelocale(base);
        fail(Status::Internal, "cannot create the C numeric locale");
    }
    classic_ = classic;
    previous_ = uselocale(classic);
}

ClassicNumbersInThisThread::~ClassicNumbersInThisThread() {
    uselocale(static_cast<locale_t>(previous_));
    freelocale(static_cast<locale_t>(classic_));
}

}  // namespace pt
