#include "core/response.hpp"

#include <algorithm>
#include <cmath>

namespace pt {

double Response::to_code(double linear) const {
    const double x = std::clamp(linear, 0.0, 1.0);
    switch (kind) {
    case Kind::Linear: return x;
    case Kind::Gamma: return std::pow(x, 1.0 / gamma);
    case Kind::Srgb: return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
    }
    return x;
}

double Response::to_linear(double code) const {
    const double c = std::clamp(code, 0.0, 1.0);
    switch (kind) {
    case Kind::Linear: return c;
    case Kind::Gamma: return std::pow(c, gamma);
    case Kind::Srgb: return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    }
    return c;
}

std::array<float, 256> Response::inverse_lut() const {
    std::array<float, 256> lut{};
    for (int i = 0; i < 256; ++i) lut[i] = static_cast<float>(to_linear(i / 255.0));
    return lut;
}

}  // namespace pt
