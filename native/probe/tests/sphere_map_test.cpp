#include "fixtures.hpp"
#include "probe/sphere_map.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <algorithm>

using namespace pt;

TEST(SphereMap, CentreReflectsTowardTheCameraAndRimGoesBehind) {
    const Pose T = look_at(Vec3(0.5, -0.3, 0.4), Vec3(0.12, 0, 0.05), Vec3(0, 0, 1));
    const Vec3 S(0.12, 0, 0.05);
    const Vec3 w = normalized(T.camera_center_m() - S);
    Vec3 d;
    ASSERT_TRUE(view_sphere_direction(T, S, 101, 50, 50, d));
    EXPECT_LT(angle_between(d, w), 1e-9);
    ASSERT_TRUE(view_sphere_direction(T, S, 101, 50, 0, d));  // top edge: nearly behind
    EXPECT_GT(rad2deg(angle_between(d, w)), 160);  // 2 asin(0.99) = 163.8 deg
    EXPECT_FALSE(view_sphere_direction(T, S, 101, 0, 0, d));  // a corner is off the disc
}

TEST(SphereMap, MatchesAFarAwayCameraFilmingTheBall) {
    // A camera 20 m away with a long lens sees the ball almost orthographically; its
    // radiance image, divided by the reflectance, is the view-space sphere map.
    StudioOptions o;
    o.hdri_path = fixtures::hdri("interior");
    o.supersampling = 2;
    const Vec3 S = o.rig.sphere_center_m;
    const double r = o.rig.sphere_radius_m, D = 20.0;
    const int N = 96;
    const double f = 0.5 * N * std::sqrt(D * D - r * r) / r;  // silhouette radius = N / 2
    const CameraModel cam("LENSMODEL_PINHOLE", {f, f, (N - 1) / 2.0, (N - 1) / 2.0}, N, N);
    const Pose T = look_at(S + normalized(Vec3(0.6, -0.5, 0.5)) * D, S, Vec3(0, 0, 1));
    const Studio studio(o, cam);
    const cv::Mat radiance = studio.render_radiance(T);
    const cv::Mat map = view_sphere_map(studio.truth_environment(256), T, S, N);
    // Median relative luminance error over the inner disc (the rim is squeezed), against the
    // same map mirrored left-right: the test fails on a wrong orientation.
    auto median_error = [&](const cv::Mat& m) {
        std::vector<double> rel;
        for (int y = 0; y < N; ++y)
            for (int x = 0; x < N; ++x) {
                const double s = (x + 0.5) / N * 2 - 1, t = 1 - (y + 0.5) / N * 2;
                if (s * s + t * t > 0.8) continue;
                const double seen = luminance(cv::Vec3d(radiance.at<cv::Vec3f>(y, x))) / 0.8;
                rel.push_back(std::abs(luminance(cv::Vec3d(m.at<cv::Vec3f>(y, x))) - seen) / std::max(seen, 1e-6));
            }
        std::sort(rel.begin(), rel.end());
        return rel[rel.size() / 2];
    };
    cv::Mat flipped;
    cv::flip(map, flipped, 1);
    const double err = median_error(map), err_flipped = median_error(flipped);
    std::printf("view sphere map vs far camera: median %.4f (mirrored: %.4f)\n", err, err_flipped);
    // Different filters (the renderer's footprint pyramid, a 256-row box filter): 5 %.
    EXPECT_LT(err, 0.05);
    EXPECT_GT(err_flipped, 3 * err);
}
