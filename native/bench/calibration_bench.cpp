// Calibration accuracy and speed against the number of views and the corner noise, on
// synthetic data with known truth, with OpenCV's calibrateCamera on the same corners as the
// baseline. Prints medians over seeds (a table, not Google Benchmark: each cell is an
// accuracy and a time of the same solve). --csv FILE also writes one row per cell of the
// synthetic tables (docs/formats.md), which `probetool chart calibration` draws.
//   pt_calibration_bench [seeds] [--csv FILE]
#include "calibration/intrinsics.hpp"
#include "calibration/sphere.hpp"
#include "core/error.hpp"
#include "sphere/sphere.hpp"
#include "studio/board.hpp"

#include <algorithm>
#include <chrono>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

using namespace pt;

namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

const Chessboard kBoard{10, 7, 0.03};

// The CSV rows: one header for both tables, a table's own columns empty in the other's rows.
FILE* g_csv = nullptr;
const char* kCsvHeader =
    "table,views,noise_px,rms_px,opencv_rms_px,focal_error_px,center_error_px,time_ms,opencv_time_ms,"
    "sphere_center_error_mm,radius_error_mm,sigma_mm,first_guess_error_mm\n";
const CameraModel kTruth("LENSMODEL_OPENCV5", {620, 615, 322, 236, -0.28, 0.12, 0.0008, -0.0005, -0.06}, 640, 480);

void intrinsics_table(int seeds) {
    std::printf("## Intrinsics (truth LENSMODEL_OPENCV5 640x480, board 10x7, medians over %d seeds)\n\n", seeds);
    std::printf("| views | noise px | mrcal rms px | OpenCV rms px | rms ratio | |df| px | |dc| px | mrcal ms | OpenCV ms | time ratio |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (int views : {3, 5, 8, 12})
        for (double noise : {0.1, 0.3, 1.0}) {
            std::vector<double> rms, cv_rms, ratio, df, dc, t, cv_t, tr;
            for (int s = 0; s < seeds; ++s) {
                const uint64_t seed = 1000 * views + 10 * s + static_cast<int>(noise * 10);
                const std::vector<Pose> poses = board_poses(kTruth, kBoard, views, seed);
                std::vector<BoardView> obs;
                for (int i = 0; i < views; ++i) obs.push_back({"v", project_board(kTruth, kBoard, poses[i], noise, seed * 31 + i)});
                IntrinsicsOptions o;
                o.lensmodel = "LENSMODEL_OPENCV5";
                o.reject_outliers = false;  // OpenCV has none: the same problem on both sides
                const IntrinsicsResult r = calibrate_intrinsics(obs, kBoard, 640, 480, o);
                const auto& k = r.camera.intrinsics();
                const auto& g = kTruth.intrinsics();
                rms.push_back(r.rms_all_px);
                cv_rms.push_back(r.opencv.rms_px);
                ratio.push_back(r.rms_all_px / r.opencv.rms_px);
                df.push_back(std::hypot(k[0] - g[0], k[1] - g[1]));
                dc.push_back(std::hypot(k[2] - g[2], k[3] - g[3]));
                t.push_back(1e3 * r.time_s);
                cv_t.push_back(1e3 * r.opencv.time_s);
                tr.push_back(r.time_s / r.opencv.time_s);
            }
            std::printf("| %d | %.1f | %.4f | %.4f | %.4f | %.2f | %.2f | %.1f | %.1f | %.2f |\n", views, noise, median(rms),
                        median(cv_rms), median(ratio), median(df), median(dc), median(t), median(cv_t), median(tr));
            if (g_csv)
                std::fprintf(g_csv, "intrinsics,%d,%.2f,%.6f,%.6f,%.4f,%.4f,%.3f,%.3f,,,,\n", views, noise, median(rms),
                             median(cv_rms), median(df), median(dc), median(t), median(cv_t));
        }
    std::printf("\n");
}

// The projection uncertainty (mrcal's mean-frames method: Var(b) once, then the five points
// and the 16x12 grid) against the solve it belongs to.
void uncertainty_table(int seeds) {
    std::printf("## Projection uncertainty vs the solve (20 views, 0.3 px, medians over %d seeds)\n\n", seeds);
    std::printf("| model | centre sigma px | corner sigma px | uncertainty ms | solve ms | ratio |\n|---|---|---|---|---|---|\n");
    for (const char* model : {"LENSMODEL_OPENCV5", "LENSMODEL_SPLINED_STEREOGRAPHIC_order=3_Nx=12_Ny=9_fov_x_deg=90"}) {
        std::vector<double> c, k, tu, ts, tr;
        for (int s = 0; s < seeds; ++s) {
            const std::vector<Pose> poses = board_poses(kTruth, kBoard, 20, 4000 + s);
            std::vector<BoardView> obs;
            for (int i = 0; i < 20; ++i) obs.push_back({"v", project_board(kTruth, kBoard, poses[i], 0.3, 4000 * 31 + 20 * s + i)});
            IntrinsicsOptions o;
            o.lensmodel = model;
            o.opencv_baseline = false;
            const IntrinsicsResult r = calibrate_intrinsics(obs, kBoard, 640, 480, o);
            c.push_back(r.uncertainty[0].sigma_px);
            k.push_back(r.uncertainty[1].sigma_px);
            tu.push_back(1e3 * r.uncertainty_time_s);
            ts.push_back(1e3 * r.time_s);
            tr.push_back(r.uncertainty_time_s / r.time_s);
        }
        std::printf("| %s | %.3f | %.3f | %.1f | %.1f | %.3f |\n", model, median(c), median(k), median(tu), median(ts), median(tr));
    }
    std::printf("\n");
}

void sphere_table(int seeds) {
    const CameraModel cam("LENSMODEL_OPENCV5", {610, 605, 322, 238, -0.2, 0.08, 0.0005, -0.0003, -0.01}, 640, 480);
    const Vec3 center(0.12, 0.01, 0.05);
    const double radius = 0.03;
    std::printf("## Sphere centre and radius (Ceres; tag 0.10 m, sphere r = 30 mm at 0.45 m, 60 edge points a view, "
                "medians over %d seeds)\n\n",
                seeds);
    std::printf("| views | noise px | centre error mm | radius error mm | reported 1-sigma mm (max axis) | first-guess error mm | solve ms |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    for (int views : {3, 5, 8, 12})
        for (double noise : {0.1, 0.3, 1.0}) {
            std::vector<double> ec, er, sig, eg, t;
            for (int s = 0; s < seeds; ++s) {
                std::mt19937_64 rng(77 * views + s + static_cast<int>(100 * noise));
                std::normal_distribution<double> n(0, noise);
                std::vector<SphereView> obs;
                for (int i = 0; i < views; ++i) {
                    const double az = deg2rad(-140 + 100.0 * i / (views - 1)), el = deg2rad(35 + 15 * std::sin(1.7 * i + s));
                    const Vec3 target(0.06, 0, 0.02);
                    const Pose T = look_at(target + 0.45 * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)),
                                           target, Vec3(0, 0, 1));
                    SphereView v;
                    v.name = "v" + std::to_string(i);
                    v.tag_points_m = tag_corners_m(0.10);
                    // One draw per declarator, dy before dx: GCC's order of a call's arguments (unspecified; Clang's differs).
                    for (const Vec3& p : v.tag_points_m) {
                        const double dy = n(rng), dx = n(rng);
                        v.tag_pixels.push_back(cam.project(T.to_camera(p)) + cv::Point2d(dx, dy));
                    }
                    for (const cv::Point2d& q : sphere_outline(cam, T.to_camera(center), radius, 60).outline_px) {
                        const double dy = n(rng), dx = n(rng);
                        v.edge_pixels.push_back(q + cv::Point2d(dx, dy));
                    }
                    obs.push_back(v);
                }
                const SphereCalibrationResult r = calibrate_sphere(cam, obs);
                ec.push_back(1e3 * cv::norm(r.center_m - center));
                er.push_back(1e3 * std::abs(r.radius_m - radius));
                sig.push_back(std::max({r.center_sigma_mm[0], r.center_sigma_mm[1], r.center_sigma_mm[2]}));
                eg.push_back(1e3 * cv::norm(r.first_guess.center_m - center));
                t.push_back(1e3 * r.time_s);
            }
            std::printf("| %d | %.1f | %.3f | %.3f | %.3f | %.2f | %.1f |\n", views, noise, median(ec), median(er), median(sig),
                        median(eg), median(t));
            if (g_csv)
                std::fprintf(g_csv, "sphere,%d,%.2f,,,,,%.3f,,%.4f,%.4f,%.4f,%.4f\n", views, noise, median(t), median(ec),
                             median(er), median(sig), median(eg));
        }
    std::printf("\n");
}

// The whole chain on rendered images (4x4 supersampled, 2 codes of noise): corners detected
// by findChessboardCornersSB, then mrcal and OpenCV on the same corners.
// Detected corners, both ways: mrcal's inlier RMS against OpenCV refitted on the same inliers,
// and every corner against OpenCV on every corner.
const char* kDetectedHeader =
    "| model | views | mrcal rms_px (inliers) | OpenCV, same inliers | ratio | outliers | mrcal all points | OpenCV all points "
    "| ratio | mrcal ms | OpenCV ms | against the truth |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";

void detected_row(const char* model, const IntrinsicsResult& r, size_t views, const std::string& truth) {
    std::printf("| %s -> %s | %zu | %.4f | %.4f | %.4f | %d | %.4f | %.4f | %.4f | %.1f | %.1f | %s |\n", model,
                r.camera.lensmodel().c_str(), views, r.rms_px, r.opencv_inliers.rms_px, r.rms_px / r.opencv_inliers.rms_px,
                r.outliers, r.rms_all_px, r.opencv.rms_px, r.rms_all_px / r.opencv.rms_px, 1e3 * r.time_s, 1e3 * r.opencv.time_s,
                truth.c_str());
}

// OpenCV's own sample photos (Debian's opencv-doc): left01..14, 9x6 inner corners.
void real_photos_table() {
    std::vector<std::string> paths;
    for (int i = 1; i <= 14; ++i) {
        char p[96];
        std::snprintf(p, sizeof p, "/usr/share/doc/opencv-doc/examples/data/left%02d.jpg", i);
        if (i != 10) paths.push_back(p);
    }
    std::printf("## Real photos (OpenCV's left01..14.jpg from Debian's opencv-doc, 640x480, 9x6 corners)\n\n");
    const Chessboard board{9, 6, 0.025};
    try {
        const std::vector<BoardView> views = detect_boards(paths, board).views;  // detection, once
        std::printf("%s", kDetectedHeader);
        for (const char* model : {"LENSMODEL_OPENCV5", "LENSMODEL_OPENCV5 kept outliers", "auto"}) {
            IntrinsicsOptions m;
            m.lensmodel = std::string(model).rfind("auto", 0) == 0 ? "auto" : "LENSMODEL_OPENCV5";
            m.reject_outliers = std::string(model).find("kept") == std::string::npos;
            detected_row(model, calibrate_intrinsics(views, board, 640, 480, m), views.size(), "unknown (real lens)");
        }
    } catch (const Error& e) {
        std::printf("not run: %s (install opencv-doc)\n", e.what());
    }
    std::printf("\n");
}

void rendered_table() {
    std::printf("## Rendered chessboard views (truth OPENCV5, 12 views, detector corners)\n\n");
    std::printf("%s", kDetectedHeader);
    const std::vector<Pose> poses = board_poses(kTruth, kBoard, 12, 99, 35);
    std::vector<BoardView> views;
    for (size_t i = 0; i < poses.size(); ++i) {
        try {
            views.push_back(detect_chessboard(render_chessboard(kTruth, kBoard, poses[i], 4, 2.0, i), kBoard, "r" + std::to_string(i)));
        } catch (const Error&) {
        }
    }
    for (const char* model : {"LENSMODEL_OPENCV5", "auto"}) {
        IntrinsicsOptions o;
        o.lensmodel = model;
        const IntrinsicsResult r = calibrate_intrinsics(views, kBoard, 640, 480, o);
        const auto& k = r.camera.intrinsics();
        const auto& g = kTruth.intrinsics();
        char truth[80];
        std::snprintf(truth, sizeof truth, "focal off %.2f px, centre off %.2f px", std::hypot(k[0] - g[0], k[1] - g[1]),
                      std::hypot(k[2] - g[2], k[3] - g[3]));
        detected_row(model, r, views.size(), truth);
    }
    std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
    int seeds = 7;
    const char* csv = nullptr;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--csv" && i + 1 < argc)
            csv = argv[++i];
        else if (std::isdigit(static_cast<unsigned char>(a[0])))
            seeds = std::max(1, std::atoi(a.c_str()));
        else {
            std::fprintf(stderr, "usage: %s [seeds] [--csv FILE]\n", argv[0]);
            return 2;
        }
    }
    if (csv) {
        g_csv = std::fopen(csv, "w");
        if (!g_csv) {
            std::fprintf(stderr, "--csv %s: cannot write\n", csv);
            return 2;
        }
        std::fputs(kCsvHeader, g_csv);
    }
    intrinsics_table(seeds);
    uncertainty_table(seeds);
    sphere_table(seeds);
    rendered_table();
    real_photos_table();
    if (g_csv && std::fclose(g_csv) != 0) {
        std::fprintf(stderr, "--csv %s: write failed\n", csv);
        return 1;
    }
    return 0;
}
