#pragma once
// Camera response curves: linear sensor value in [0,1] <-> code in [0,1].
#include <array>

namespace pt {

struct Response {
    enum class Kind { Linear = 0, Srgb = 1, Gamma = 2 } kind = Kind::Srgb;
    double gamma = 2.2;

    double to_code(double linear) const;   // clips to [0,1]
    double to_linear(double code) const;   // code in [0,1]
    // Linear value of each 8-bit code: linearise before interpolating.
    std::array<float, 256> inverse_lut() const;
};

}  // namespace pt
