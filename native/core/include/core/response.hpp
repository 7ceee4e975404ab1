#pragma once
// Camera response curves: linear sensor value in [0,1] <-> code in [0,1].
// Parametric (linear, sRGB, gamma) or a calibrated table: the linear value of each 8-bit
// code, per channel, with code 255 (full scale) at 1 (docs/formats.md#responsejson).
#include <array>

namespace pt {

struct Response {
    enum class Kind { Linear = 0, Srgb = 1, Gamma = 2, Table = 3 } kind = Kind::Srgb;
    double gamma = 2.2;
    // Kind::Table: table[channel][code] = linear value, increasing in code.
    std::array<std::array<float, 256>, 3> table{};

    double to_code(double linear, int channel = 0) const;  // clips to [0,1]
    double to_linear(double code, int channel = 0) const;  // code in [0,1]
    // Linear value of each 8-bit code: linearise before interpolating.
    std::array<float, 256> inverse_lut(int channel = 0) const;
};

}  // namespace pt
