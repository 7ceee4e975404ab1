#pragma once
// A planar calibration target whose points form a regular grid, in the board's own frame B
// (metres, z = 0 on the printed face, x to the right and y down the printed page): point
// (row i, column j) at (j s, i s, 0), index i * cols + j, mrcal's order. Two kinds:
// - a chessboard: the inner corners (OpenCV's detector reports them in this order);
// - an AprilTag grid of tag_cols() x tag_rows() tags, ids 0..N-1 row-major from the top
//   left, each black square of edge s and a gap of s between squares (pitch 2 s): the tags'
//   corners are a regular (2 tag_cols) x (2 tag_rows) grid of spacing s. Tag (r, c) has its
//   top-left corner at point (2r, 2c). Points of tags not seen are missing (NaN) in a view.
#include "core/error.hpp"
#include "core/math.hpp"
#include "core/number.hpp"
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>

namespace pt {

struct Chessboard {
    int cols = 9, rows = 6;  // grid points across and down (chessboard: inner corners)
    double square_m = 0.025; // grid spacing (chessboard: square; AprilTag grid: tag edge)
    enum class Kind { Chessboard, AprilTagGrid } kind = Kind::Chessboard;
    std::string family = "tag36h11";  // AprilTag grid only

    bool is_apriltag() const { return kind == Kind::AprilTagGrid; }
    int tag_cols() const { return cols / 2; }
    int tag_rows() const { return rows / 2; }
    int tag_count() const { return is_apriltag() ? tag_cols() * tag_rows() : 0; }
    // The point indices of tag `id`'s corners in marker-frame order (marker.hpp: bottom-left,
    // bottom-right, top-right, top-left as printed).
    std::array<int, 4> tag_corner_indices(int id) const {
        const int i = 2 * (id / tag_cols()), j = 2 * (id % tag_cols());
        return {(i + 1) * cols + j, (i + 1) * cols + j + 1, i * cols + j + 1, i * cols + j};
    }

    int corner_count() const { return cols * rows; }
    Vec3 corner(int index) const { return Vec3((index % cols) * square_m, (index / cols) * square_m, 0.0); }
    void validate(const std::string& where) const {
        if (is_apriltag()) {
            require(cols % 2 == 0 && rows % 2 == 0 && cols >= 4 && rows >= 4,
                    where + ": an AprilTag grid needs at least 2x2 tags");
            require(!family.empty(), where + ": the AprilTag family is empty");
        } else {
            require(cols >= 3 && rows >= 3, where + ": a chessboard needs at least 3x3 inner corners");
            require(cols != rows, where + ": use a board with different counts across and down (" + std::to_string(cols) +
                                      "x" + std::to_string(rows) + " is rotation-ambiguous)");
        }
        require(square_m > 0 && std::isfinite(square_m), where + ": square size must be positive, in metres");
    }
    // The spec that parses back to this board.
    std::string spec() const {
        char s[160];
        if (is_apriltag())
            std::snprintf(s, sizeof s, "apriltag:%dx%d:%s:%s", tag_cols(), tag_rows(), format_number(square_m, 6).c_str(), family.c_str());
        else
            std::snprintf(s, sizeof s, "chessboard:%dx%d:%s", cols, rows, format_number(square_m, 6).c_str());
        return s;
    }
};

// "chessboard:COLSxROWS:SQUARE_M" (inner corners), e.g. "chessboard:9x6:0.025".
inline Chessboard parse_chessboard(const std::string& spec) {
    Chessboard b;
    int used = 0;
    std::optional<double> square;
    if (std::sscanf(spec.c_str(), "chessboard:%dx%d:%n", &b.cols, &b.rows, &used) == 2 && used > 0)
        square = parse_number(std::string_view(spec).substr(static_cast<size_t>(used)));
    if (square) b.square_m = *square;
    require(square.has_value(), "board: '" + spec + "' is not chessboard:COLSxROWS:SQUARE_M (inner corners, metres), e.g. chessboard:9x6:0.025");
    b.validate("board '" + spec + "'");
    return b;
}

// "apriltag:COLSxROWS:TAG_M[:FAMILY]" (tags across and down, black-square edge in metres,
// tag36h11 by default), e.g. "apriltag:6x4:0.03:tag36h11". Errors name the field.
inline Chessboard parse_apriltag_grid(const std::string& spec) {
    const std::string form = "board: '" + spec + "' is not apriltag:COLSxROWS:TAG_M[:FAMILY], e.g. apriltag:6x4:0.03:tag36h11";
    Chessboard b;
    b.kind = Chessboard::Kind::AprilTagGrid;
    int cols = 0, rows = 0, used = 0;
    if (std::sscanf(spec.c_str(), "apriltag:%dx%d%n", &cols, &rows, &used) != 2) fail(Status::InvalidArgument, form + " (COLSxROWS)");
    require(cols >= 2 && rows >= 2, form + " (COLSxROWS: at least 2x2 tags, got " + std::to_string(cols) + "x" + std::to_string(rows) + ")");
    std::string rest = spec.substr(used);
    require(rest.size() > 1 && rest[0] == ':', form + " (TAG_M missing)");
    rest = rest.substr(1);
    const size_t colon = rest.find(':');
    const std::string size = rest.substr(0, colon);
    b.square_m = parse_number(size).value_or(0);
    require(b.square_m > 0,
            form + " (TAG_M: '" + size + "' is not a positive size in metres)");
    if (colon != std::string::npos) {
        b.family = rest.substr(colon + 1);
        require(!b.family.empty() && b.family.find(':') == std::string::npos, form + " (FAMILY: '" + b.family + "')");
    }
    b.cols = 2 * cols;
    b.rows = 2 * rows;
    b.validate("board '" + spec + "'");
    return b;
}

// Either spec, by its prefix.
inline Chessboard parse_board(const std::string& spec) {
    if (spec.rfind("apriltag:", 0) == 0) return parse_apriltag_grid(spec);
    if (spec.rfind("chessboard:", 0) == 0) return parse_chessboard(spec);
    fail(Status::InvalidArgument, "board: '" + spec + "' must start with chessboard: or apriltag: "
                                  "(chessboard:COLSxROWS:SQUARE_M or apriltag:COLSxROWS:TAG_M[:FAMILY])");
}

}  // namespace pt
