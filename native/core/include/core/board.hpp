#pragma once
// A planar chessboard target: its inner corners, in the board's own frame B (metres, z = 0
// on the printed face), in mrcal's order: corner (row i, column j) at (j s, i s, 0), index
// i * cols + j. OpenCV's detector reports corners in the same row-major order.
#include "core/error.hpp"
#include "core/math.hpp"
#include <cstdio>
#include <string>

namespace pt {

struct Chessboard {
    int cols = 9, rows = 6;  // inner corners across and down
    double square_m = 0.025;

    int corner_count() const { return cols * rows; }
    Vec3 corner(int index) const { return Vec3((index % cols) * square_m, (index / cols) * square_m, 0.0); }
    void validate(const std::string& where) const {
        require(cols >= 3 && rows >= 3, where + ": a chessboard needs at least 3x3 inner corners");
        require(cols != rows, where + ": use a board with different counts across and down (" + std::to_string(cols) +
                                  "x" + std::to_string(rows) + " is rotation-ambiguous)");
        require(square_m > 0 && std::isfinite(square_m), where + ": square size must be positive, in metres");
    }
};

// "chessboard:COLSxROWS:SQUARE_M" (inner corners), e.g. "chessboard:9x6:0.025".
inline Chessboard parse_chessboard(const std::string& spec) {
    Chessboard b;
    char tail = 0;
    const bool ok = std::sscanf(spec.c_str(), "chessboard:%dx%d:%lf%c", &b.cols, &b.rows, &b.square_m, &tail) == 3;
    require(ok, "board: '" + spec + "' is not chessboard:COLSxROWS:SQUARE_M (inner corners, metres), e.g. chessboard:9x6:0.025");
    b.validate("board '" + spec + "'");
    return b;
}

}  // namespace pt
