#pragma once
// Mirror-ball photographs with known truth, from the studio, with what real ones have: a
// post holding the ball (crossing its rim), the photographer reflected near its centre,
// vignetting, hand-held shake between exposures and hand-cut crops. Shared by the ball suite
// and its bench.
#include "ball/ball.hpp"
#include "core/envmap.hpp"
#include "imageio/imageio.hpp"
#include "sphere/sphere.hpp"
#include "studio/studio.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <random>

namespace pt::ball_scene {

struct Shot {
    cv::Mat rgb8;
    double exposure_s = 0;
    CameraModel camera;        // of this image (a crop shifts the principal point)
    Pose T_cm;                 // the studio's pose
    Vec3 center_c;             // the ball's centre, camera frame
    SphereOutline outline;     // the true silhouette in this image
    cv::Point crop_origin{0, 0};
};

struct Realism {
    bool post = true;          // a dark post from the ball down, crossing the bottom of the rim
    bool photographer = true;  // a dark figure mirrored just below the ball's centre
    double vignetting = 0.25;  // radiance falls by this at the image's corners
};

// The studio looking at the ball from `distance_m`, the ball `off_axis_deg` right of the
// optical axis (the camera turned left), the camera at `elevation_deg` above the table.
inline Pose camera_pose(const Rig& rig, double distance_m, double azimuth_deg, double elevation_deg, double off_axis_deg,
                        double shake_deg = 0, std::mt19937* rng = nullptr) {
    const double az = deg2rad(azimuth_deg), el = deg2rad(elevation_deg);
    const Vec3 S = rig.sphere_center_m;
    const Vec3 eye = S + Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)) * distance_m;
    Pose T = look_at(eye, S, Vec3(0, 0, 1));
    // Turn the camera about its own y (down) axis: the ball moves right in the image.
    cv::Matx33d turn;
    double yaw = deg2rad(-off_axis_deg), pitch = 0, roll = 0;
    if (rng && shake_deg > 0) {
        std::normal_distribution<double> n(0, deg2rad(shake_deg));
        yaw += n(*rng), pitch += n(*rng), roll += 0.3 * n(*rng);
    }
    cv::Rodrigues(cv::Matx31d(pitch, yaw, roll), turn);
    const Vec3 C = T.camera_center_m();
    T.R = turn * T.R;
    T.t = -(T.R * C);
    return T;
}

inline cv::Mat direction_coded_hdri(int height) {
    cv::Mat env(height, 2 * height, CV_32FC3);
    for (int v = 0; v < height; ++v)
        for (int u = 0; u < 2 * height; ++u) {
            const Vec3 d = envmap_direction(u, v, 2 * height, height);
            env.at<cv::Vec3f>(v, u) = cv::Vec3f(0.1f + 0.4f * static_cast<float>(d[0] + 1), 0.1f + 0.4f * static_cast<float>(d[1] + 1),
                                               0.1f + 0.4f * static_cast<float>(d[2] + 1));
        }
    return env;
}
inline Vec3 decode_direction(const cv::Vec3f& c) {
    return normalized(Vec3((c[0] - 0.1) / 0.4 - 1, (c[1] - 0.1) / 0.4 - 1, (c[2] - 0.1) / 0.4 - 1));
}

// Paints the post, the photographer and vignetting into the linear radiance of a frame.
inline void add_realism(cv::Mat& radiance, const SphereOutline& o, const Realism& r) {
    const double R = o.radius_px;
    const cv::Point2d c = o.outline_center_px;
    if (r.post) {
        const int half = std::max(2, static_cast<int>(0.12 * R));
        cv::rectangle(radiance, cv::Point(static_cast<int>(c.x) - half, static_cast<int>(c.y + 0.75 * R)),
                      cv::Point(static_cast<int>(c.x) + half, radiance.rows), cv::Scalar(0.02, 0.02, 0.025), cv::FILLED);
    }
    if (r.photographer) {
        cv::Mat mask(radiance.size(), CV_8U, cv::Scalar(0));
        cv::ellipse(mask, cv::Point(static_cast<int>(c.x), static_cast<int>(c.y + 0.12 * R)),
                    cv::Size(std::max(1, static_cast<int>(0.08 * R)), std::max(1, static_cast<int>(0.16 * R))), 0, 0, 360, 255, cv::FILLED);
        radiance.setTo(cv::Scalar(0.03, 0.025, 0.02), mask);
    }
    if (r.vignetting > 0) {
        const double cx = 0.5 * (radiance.cols - 1), cy = 0.5 * (radiance.rows - 1), rho2 = cx * cx + cy * cy;
        for (int y = 0; y < radiance.rows; ++y) {
            cv::Vec3f* p = radiance.ptr<cv::Vec3f>(y);
            for (int x = 0; x < radiance.cols; ++x) {
                const float k = static_cast<float>(1 - r.vignetting * ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / rho2);
                p[x] *= k;
            }
        }
    }
}

// One shot: rendered, made real, filmed, optionally cropped around the ball with `margin_px`
// (+ random jitter up to `jitter_px` per side).
inline Shot shoot(const Studio& studio, const Pose& T, double exposure_s, uint64_t seed, const Realism& realism,
                  int crop_margin_px = -1, int jitter_px = 0, std::mt19937* rng = nullptr) {
    Shot s{cv::Mat(), exposure_s, studio.camera(), T, T.to_camera(studio.options().rig.sphere_center_m), {}};
    s.outline = sphere_outline(studio.camera(), s.center_c, studio.options().rig.sphere_radius_m, 256);
    cv::Mat L = studio.render_radiance(T);
    add_realism(L, s.outline, realism);
    s.rgb8 = studio.film(L, exposure_s, seed);
    if (crop_margin_px >= 0) {
        std::uniform_int_distribution<int> j(0, std::max(0, jitter_px));
        auto jit = [&] { return rng ? j(*rng) : 0; };
        const cv::Rect2d b = s.outline.bounds_px;
        // One draw per statement, top before left: a call's arguments are evaluated in an
        // unspecified order (GCC right to left, Clang left to right), and the crops must not
        // depend on the compiler (docs/reliability.md); this is the order GCC builds drew in.
        const int top_jitter = jit();
        const int left_jitter = jit();
        cv::Rect roi(static_cast<int>(b.x) - crop_margin_px - left_jitter, static_cast<int>(b.y) - crop_margin_px - top_jitter, 0, 0);
        roi.width = static_cast<int>(b.x + b.width) + crop_margin_px + jit() - roi.x;
        roi.height = static_cast<int>(b.y + b.height) + crop_margin_px + jit() - roi.y;
        roi &= cv::Rect(0, 0, s.rgb8.cols, s.rgb8.rows);
        s.rgb8 = s.rgb8(roi).clone();
        s.crop_origin = roi.tl();
        std::vector<double> k = studio.camera().intrinsics();
        k[2] -= roi.x;
        k[3] -= roi.y;
        s.camera = CameraModel(studio.camera().lensmodel(), k, roi.width, roi.height);
        s.outline = sphere_outline(s.camera, s.center_c, studio.options().rig.sphere_radius_m, 256);
    }
    return s;
}

// The truth environment in the W frame of a ball seen at T (before any user turn).
inline cv::Mat truth_in_w(const cv::Mat& env_m, const Pose& T, const Vec3& center_c, int height) {
    const Mat3 B = ball_frame(center_c);
    const Mat3 M = T.R.t() * B;  // W -> M
    cv::Mat out(height, 2 * height, CV_32FC3);
    for (int v = 0; v < height; ++v)
        for (int u = 0; u < 2 * height; ++u)
            out.at<cv::Vec3f>(v, u) = envmap_bilinear(env_m, M * envmap_direction(u, v, 2 * height, height));
    return out;
}

}  // namespace pt::ball_scene
