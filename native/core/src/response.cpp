#include "core/response.hpp"

#include <algorithm>
#include <cmath>

namespace pt {

double Response::to_code(double linear, int channel) const {
    const double x = std::clamp(linear, 0.0, 1.0);
    switch (kind) {
    case Kind::Linear: return x;
    case Kind::Gamma: return std::pow(x, 1.0 / gamma);
    case Kind::Srgb: return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
    case Kind::Table: {
        // Piecewise-linear inverse of the table (it increases with the code).
        const auto& t = table[std::clamp(channel, 0, 2)];
        const auto it = std::lower_bound(t.begin(), t.end(), static_cast<float>(x));
        if (it == t.begin()) return 0.0;
        if (it == t.end()) return 1.0;
        const int hi = static_cast<int>(it - t.begin());
        const double a = t[hi - 1], b = t[hi];
        const double f = b > a ? (x - a) / (b - a) : 1.0;
        return (hi - 1 + f) / 255.0;
    }
    }
    return x;
}

double Response::to_linear(double code, int channel) const {
    const double c = std::clamp(code, 0.0, 1.0);
    switch (kind) {
    case Kind::Linear: return c;
    case Kind::Gamma: return std::pow(c, gamma);
    case Kind::Srgb: return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    case Kind::Table: {
        const auto& t = table[std::clamp(channel, 0, 2)];
        const double z = c * 255.0;
        const int z0 = std::min(static_cast<int>(z), 254);
        return t[z0] + (t[z0 + 1] - t[z0]) * (z - z0);
    }
    }
    return c;
}

std::array<float, 256> Response::inverse_lut(int channel) const {
    if (kind == Kind::Table) return table[std::clamp(channel, 0, 2)];
    std::array<float, 256> lut{};
    for (int i = 0; i < 256; ++i) lut[i] = static_cast<float>(to_linear(i / 255.0));
    return lut;
}

}  // namespace pt
