#include "calibration/targets.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/number.hpp"
#include "imageio/imageio.hpp"
#include "marker/tag_pattern.hpp"

#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <sstream>

namespace pt {
namespace {

// A page of black rectangles and circle outlines in millimetres, written as SVG and PNG from
// the same list, so both print at the same size.
struct Page {
    double width_mm, height_mm;
    std::vector<cv::Rect2d> boxes;                  // filled black, mm, y down
    std::vector<std::pair<cv::Point2d, double>> circles;  // outlines: centre, radius (mm)
    std::vector<std::pair<cv::Point2d, cv::Point2d>> lines;
    std::string caption;

    void save(const std::string& svg, const std::string& png, double dpi) const {
        // Numbers through format_number/format_fixed: a host's locale would write "210,000mm".
        const auto n = [](double v) { return format_number(v, 6); };
        const std::string w = format_fixed(width_mm, 3), h = format_fixed(height_mm, 3);
        std::ostringstream f;
        f << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "mm\" height=\"" << h << "mm\" viewBox=\"0 0 " << w << " " << h
          << "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
        for (const auto& b : boxes)
            f << "<rect x=\"" << n(b.x) << "\" y=\"" << n(b.y) << "\" width=\"" << n(b.width) << "\" height=\"" << n(b.height) << "\" fill=\"black\"/>\n";
        for (const auto& c : circles)
            f << "<circle cx=\"" << n(c.first.x) << "\" cy=\"" << n(c.first.y) << "\" r=\"" << n(c.second)
              << "\" fill=\"none\" stroke=\"black\" stroke-width=\"0.3\"/>\n";
        for (const auto& l : lines)
            f << "<line x1=\"" << n(l.first.x) << "\" y1=\"" << n(l.first.y) << "\" x2=\"" << n(l.second.x) << "\" y2=\"" << n(l.second.y)
              << "\" stroke=\"black\" stroke-width=\"0.3\"/>\n";
        f << "<text x=\"2\" y=\"" << n(height_mm - 2) << "\" font-size=\"3\" font-family=\"sans-serif\">" << caption << "</text>\n</svg>\n";
        const std::string text = f.str();
        write_file_atomically(svg, text.data(), text.size());
        const double px = dpi / 25.4;
        cv::Mat img(static_cast<int>(std::lround(height_mm * px)), static_cast<int>(std::lround(width_mm * px)), CV_8U, cv::Scalar(255));
        for (const auto& b : boxes)
            cv::rectangle(img, cv::Point(static_cast<int>(std::lround(b.x * px)), static_cast<int>(std::lround(b.y * px))),
                          cv::Point(static_cast<int>(std::lround((b.x + b.width) * px)) - 1,
                                    static_cast<int>(std::lround((b.y + b.height) * px)) - 1),
                          cv::Scalar(0), cv::FILLED);
        const int stroke = std::max(1, static_cast<int>(std::lround(0.3 * px)));
        for (const auto& c : circles)
            cv::circle(img, c.first * px, static_cast<int>(std::lround(c.second * px)), cv::Scalar(0), stroke, cv::LINE_AA);
        for (const auto& l : lines) cv::line(img, l.first * px, l.second * px, cv::Scalar(0), stroke, cv::LINE_AA);
        cv::putText(img, caption, cv::Point(static_cast<int>(2 * px), static_cast<int>((height_mm - 2) * px)), cv::FONT_HERSHEY_SIMPLEX,
                    0.12 * px, cv::Scalar(0), std::max(1, stroke / 2), cv::LINE_AA);
        save_image(img, png);
    }
};

}  // namespace

std::vector<std::string> write_targets(const std::string& out_dir, const Chessboard& board, const Rig& rig, double dpi) {
    board.validate("board");
    rig.validate("rig");
    require(dpi >= 72 && dpi <= 2400, "dpi: must be in [72, 2400]");
    std::filesystem::create_directories(out_dir);
    const std::string d = std::to_string(static_cast<int>(std::lround(dpi)));
    std::vector<std::string> files;

    if (board.is_apriltag()) {
        // The AprilTag grid: each tag as libapriltag prints it (white border included), black
        // squares of edge s spaced s apart, tag 0 at the top left, a 1.5 s white margin.
        const double s = board.square_m * 1e3, margin = 1.5 * s;
        Page p{(board.cols - 1) * s + 2 * margin, (board.rows - 1) * s + 2 * margin + 6, {}, {}, {}, {}};
        for (int id = 0; id < board.tag_count(); ++id) {
            const TagPattern tag = make_tag_pattern(board.family, id);
            const double cell = s / tag.black_cells, half = 0.5 * cell * tag.cells.cols;
            const double cx = margin + (2 * (id % board.tag_cols()) + 0.5) * s, cy = margin + (2 * (id / board.tag_cols()) + 0.5) * s;
            for (int row = 0; row < tag.cells.rows; ++row)
                for (int col = 0; col < tag.cells.cols; ++col)
                    if (!tag.cells.at<uint8_t>(row, col)) p.boxes.emplace_back(cx - half + col * cell, cy - half + row * cell, cell, cell);
        }
        char cap[200];
        std::snprintf(cap, sizeof cap, "%s, ids 0-%d - print at 100%%", board.spec().c_str(), board.tag_count() - 1);
        p.caption = cap;
        files.push_back(out_dir + "/apriltag_grid.svg");
        files.push_back(out_dir + "/apriltag_grid_" + d + "dpi.png");
        p.save(files[0], files[1], dpi);
    } else {
        // The chessboard: (cols + 1) x (rows + 1) squares, a one-square white margin, and room for the caption.
        const double s = board.square_m * 1e3;
        Page p{(board.cols + 3) * s, (board.rows + 3) * s + 6, {}, {}, {}, {}};
        for (int r = 0; r <= board.rows; ++r)
            for (int c = 0; c <= board.cols; ++c)
                if ((r + c) % 2 == 0) p.boxes.emplace_back((c + 1) * s, (r + 1) * s, s, s);
        p.caption = board.spec() + " (inner corners; square " + format_fixed(s, 2) + " mm) - print at 100%";
        files.push_back(out_dir + "/chessboard.svg");
        files.push_back(out_dir + "/chessboard_" + d + "dpi.png");
        p.save(files[0], files[1], dpi);
    }

    // The marker as libapriltag prints it (white border included), and the sphere's footprint:
    // the circle it covers on the table, with a cross where it touches (x, y of its centre).
    {
        const TagPattern tag = make_tag_pattern(rig.marker_family, rig.marker_id);
        const double cell = rig.marker_size_m * 1e3 / tag.black_cells;
        const double half = 0.5 * cell * tag.cells.cols;
        const double r = rig.sphere_radius_m * 1e3;
        const double sx = rig.sphere_center_m[0] * 1e3, sy = rig.sphere_center_m[1] * 1e3;
        const double margin = 10;
        const double x0 = std::min(-half, sx - r) - margin, x1 = std::max(half, sx + r) + margin;
        const double y0 = std::min(-half, sy - r) - margin, y1 = std::max(half, sy + r) + margin;
        Page p{x1 - x0, y1 - y0 + 6, {}, {}, {}, {}};
        auto at = [&](double x, double y) { return cv::Point2d(x - x0, y1 - y); };  // M (y up) to the page (y down)
        for (int row = 0; row < tag.cells.rows; ++row)
            for (int col = 0; col < tag.cells.cols; ++col)
                if (!tag.cells.at<uint8_t>(row, col)) {
                    const cv::Point2d tl = at(-half + col * cell, half - row * cell);
                    p.boxes.emplace_back(tl.x, tl.y, cell, cell);
                }
        p.circles.push_back({at(sx, sy), r});
        p.lines.push_back({at(sx - 3, sy), at(sx + 3, sy)});
        p.lines.push_back({at(sx, sy - 3), at(sx, sy + 3)});
        p.caption = rig.marker_family + " #" + std::to_string(rig.marker_id) + ", black square " + format_fixed(rig.marker_size_m * 1e3, 1) +
                    " mm; sphere r " + format_fixed(r, 1) + " mm at (" + format_fixed(sx, 1) + ", " + format_fixed(sy, 1) + ") mm - print at 100%";
        files.push_back(out_dir + "/marker.svg");
        files.push_back(out_dir + "/marker_" + d + "dpi.png");
        p.save(files[2], files[3], dpi);
    }
    return files;
}

}  // namespace pt
