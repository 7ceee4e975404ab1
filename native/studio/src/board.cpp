#include "studio/board.hpp"
#include "core/parallel.hpp"
#include "studio/studio.hpp"  // make_tag_pattern

#include <algorithm>

#include <opencv2/calib3d.hpp>

#include <random>

namespace pt {
namespace {

Mat3 rotation_xyz(double ax, double ay, double az) {
    Mat3 Rx, Ry, Rz;
    cv::Rodrigues(cv::Vec3d(ax, 0, 0), Rx);
    cv::Rodrigues(cv::Vec3d(0, ay, 0), Ry);
    cv::Rodrigues(cv::Vec3d(0, 0, az), Rz);
    return Rz * Ry * Rx;
}

bool board_inside(const CameraModel& camera, const Chessboard& board, const Pose& T) {
    const double s = board.square_m;
    const double x0 = -s, y0 = -s, x1 = board.cols * s, y1 = board.rows * s;
    for (double u = 0; u <= 1.0001; u += 0.25)
        for (const Vec3& p : {Vec3(x0 + u * (x1 - x0), y0, 0), Vec3(x0 + u * (x1 - x0), y1, 0),
                              Vec3(x0, y0 + u * (y1 - y0), 0), Vec3(x1, y0 + u * (y1 - y0), 0)}) {
            const Vec3 c = T.to_camera(p);
            if (c[2] <= 0.05) return false;
            const cv::Point2d q = camera.project(c);
            if (!(q.x > 4 && q.y > 4 && q.x < camera.width() - 5 && q.y < camera.height() - 5)) return false;
        }
    return true;
}

}  // namespace

std::vector<Pose> board_poses(const CameraModel& camera, const Chessboard& board, int count, uint64_t seed,
                              double max_tilt_deg) {
    require(count > 0, "board_poses: count must be positive");
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uni(-1, 1);
    const double f = camera.focal_length_px();
    const double w = board.cols * board.square_m, h = board.rows * board.square_m;
    // A distance at which the board fills about 60% of the image width.
    const double dist = f * (w + 2 * board.square_m) / (0.6 * camera.width());
    std::vector<Pose> poses;
    for (int attempt = 0; static_cast<int>(poses.size()) < count; ++attempt) {
        require(attempt < 20000, "board_poses: the board does not fit the image at any sampled pose");
        // One draw per statement: the order in which a call's arguments are evaluated is
        // unspecified (GCC goes right to left, Clang left to right), and the poses must not
        // depend on the compiler. This is the order GCC builds have always drawn in.
        const double spin = uni(rng);
        const double tilt_y = uni(rng);
        const double tilt_x = uni(rng);
        Pose T;
        T.R = rotation_xyz(deg2rad(max_tilt_deg * tilt_x), deg2rad(max_tilt_deg * tilt_y), deg2rad(15 * spin));
        const double z = dist * (1.0 + 0.25 * uni(rng));
        // Put the board's middle at a random place of the central 70% of the image.
        const double down = uni(rng);
        const double across = uni(rng);
        const cv::Point2d q(camera.width() * (0.5 + 0.35 * across), camera.height() * (0.5 + 0.35 * down));
        const Vec3 ray = camera.unproject(q);
        const Vec3 mid = ray * (z / ray[2]);
        T.t = mid - T.R * Vec3(0.5 * (w - board.square_m), 0.5 * (h - board.square_m), 0);
        if (board_inside(camera, board, T)) poses.push_back(T);
    }
    return poses;
}

std::vector<cv::Point2d> project_board(const CameraModel& camera, const Chessboard& board, const Pose& T_cb,
                                       double noise_px, uint64_t seed) {
    std::vector<Vec3> p(board.corner_count());
    for (int i = 0; i < board.corner_count(); ++i) p[i] = T_cb.to_camera(board.corner(i));
    std::vector<cv::Point2d> q(p.size());
    camera.project(p.data(), p.size(), q.data());
    if (noise_px > 0) {
        std::mt19937_64 rng(seed);
        std::normal_distribution<double> n(0, noise_px);
        for (auto& x : q) {
            const double dy = n(rng);  // drawn in GCC's order, on every compiler (board_poses)
            x += cv::Point2d(n(rng), dy);
        }
    }
    return q;
}

namespace {

// The board plane as the camera films it: `shade(b)` (0..1, b in the board frame) where the
// ray meets the plane in front of the camera, mid-grey elsewhere; `supersampling`^2 exact rays
// per pixel, Gaussian noise of `noise_codes` 8-bit codes.
template <class Shade>
cv::Mat render_plane(const CameraModel& camera, const Pose& T_cb, int supersampling, double noise_codes, uint64_t seed,
                     const Shade& shade) {
    require(supersampling >= 1, "render board: supersampling must be >= 1");
    const RayGrid rays(camera, 1);  // exact rays on the pixel grid, interpolated between
    const Vec3 n = T_cb.R * Vec3(0, 0, 1);
    const double nt = n.dot(T_cb.t);
    cv::Mat out(camera.height(), camera.width(), CV_8U);
    parallel_for(camera.height(), 0, [&](int y0, int y1) {
      for (int y = y0; y < y1; ++y) {
        std::mt19937_64 rng(seed * 1000003u + static_cast<uint64_t>(y));
        std::normal_distribution<double> noise(0, noise_codes);
        for (int x = 0; x < camera.width(); ++x) {
            double sum = 0;
            for (int sy = 0; sy < supersampling; ++sy)
                for (int sx = 0; sx < supersampling; ++sx) {
                    const Vec3 d = rays.ray(x + (sx + 0.5) / supersampling - 0.5, y + (sy + 0.5) / supersampling - 0.5);
                    const double dn = n.dot(d);
                    double v = 0.5;  // background
                    if (std::abs(dn) > 1e-9 && nt / dn > 0) v = shade(T_cb.R.t() * (d * (nt / dn) - T_cb.t));
                    sum += v;
                }
            const double code = 255.0 * sum / (supersampling * supersampling) + noise(rng);
            out.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(code);
        }
      }
    });
    return out;
}

}  // namespace

cv::Mat render_chessboard(const CameraModel& camera, const Chessboard& board, const Pose& T_cb, int supersampling,
                          double noise_codes, uint64_t seed) {
    require(!board.is_apriltag(), "render_chessboard: " + board.spec() + " is not a chessboard");
    const double s = board.square_m;
    return render_plane(camera, T_cb, supersampling, noise_codes, seed, [&](const Vec3& b) {
        // Square (a, c) spans [a s, (a+1) s): corner (0,0) is where four squares meet.
        const double a = std::floor(b[0] / s + 1), c = std::floor(b[1] / s + 1);
        if (a >= 0 && c >= 0 && a <= board.cols && c <= board.rows) return (static_cast<long>(a + c) % 2 == 0) ? 0.05 : 0.95;
        if (a >= -1 && c >= -1 && a <= board.cols + 1 && c <= board.rows + 1) return 0.95;  // white margin
        return 0.5;
    });
}

cv::Mat render_apriltag_grid(const CameraModel& camera, const Chessboard& board, const Pose& T_cb,
                             const std::vector<int>& hidden, int supersampling, double noise_codes, uint64_t seed) {
    require(board.is_apriltag(), "render_apriltag_grid: " + board.spec() + " is not an AprilTag grid");
    std::vector<TagPattern> tags;
    for (int id = 0; id < board.tag_count(); ++id) tags.push_back(make_tag_pattern(board.family, id));
    std::vector<uint8_t> painted(board.tag_count(), 0);
    for (int id : hidden)
        if (id >= 0 && id < board.tag_count()) painted[id] = 1;
    const double s = board.square_m, cell = s / tags[0].black_cells, half = 0.5 * cell * tags[0].cells.cols;
    return render_plane(camera, T_cb, supersampling, noise_codes, seed, [&](const Vec3& b) {
        if (b[0] < -s || b[1] < -s || b[0] > board.cols * s || b[1] > board.rows * s) return 0.5;
        // The nearest tag; its black square spans [2c s, (2c+1) s] across, the same down.
        const int c = std::clamp(static_cast<int>(std::floor((b[0] + 0.5 * s) / (2 * s))), 0, board.tag_cols() - 1);
        const int r = std::clamp(static_cast<int>(std::floor((b[1] + 0.5 * s) / (2 * s))), 0, board.tag_rows() - 1);
        const double lx = b[0] - (2 * c + 0.5) * s, ly = b[1] - (2 * r + 0.5) * s;
        const int id = r * board.tag_cols() + c;
        if (std::abs(lx) >= half || std::abs(ly) >= half) return 0.95;
        if (painted[id]) return 0.3;  // painted over: grey, nothing to decode
        // The pattern's first row is the tag's top edge, the top of the printed page (y down).
        const cv::Mat& cells = tags[id].cells;
        const int col = std::clamp(static_cast<int>((lx + half) / cell), 0, cells.cols - 1);
        const int row = std::clamp(static_cast<int>((ly + half) / cell), 0, cells.rows - 1);
        return cells.at<uint8_t>(row, col) ? 0.95 : 0.05;
    });
}

}  // namespace pt
