// Lights that clip even at the shortest exposure: what can be proved (a lower bound), and
// what the sphere's shadow on the table recovers.
#include "hdr/hdr.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"
#include "lighting/sh.hpp"

#include <opencv2/imgproc.hpp>
#include <cmath>
#include <numeric>

namespace pt {
namespace {

int find_root(std::vector<int>& parent, int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
}

}  // namespace

std::vector<ClippedLight> find_clipped_lights(const cv::Mat& env, const cv::Mat& clipped, const cv::Mat& confidence) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows, "find_clipped_lights: env must be RGB float, width 2 x height");
    require(clipped.type() == CV_8UC1 && clipped.size() == env.size(), "find_clipped_lights: clipped must be 8-bit, the map's size");
    require(confidence.type() == CV_32F && confidence.size() == env.size(), "find_clipped_lights: confidence must be float, the map's size");
    const int H = env.rows, W = env.cols;
    cv::Mat mask = (clipped != 0) & (confidence > 0);
    cv::Mat labels;
    const int n = cv::connectedComponents(mask, labels, 8, CV_32S);
    // Regions that touch across the azimuth seam are one light.
    std::vector<int> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    for (int v = 0; v < H; ++v)
        for (int dv = -1; dv <= 1; ++dv) {
            const int v2 = v + dv;
            if (v2 < 0 || v2 >= H) continue;
            const int a = labels.at<int>(v, W - 1), b = labels.at<int>(v2, 0);
            if (a > 0 && b > 0) parent[find_root(parent, a)] = find_root(parent, b);
        }
    std::vector<ClippedLight> lights(n);
    std::vector<Vec3> dir_sum(n, Vec3(0, 0, 0));
    for (auto& l : lights) l.radiance_lower_bound = cv::Vec3d(1e300, 1e300, 1e300);
    for (int v = 0; v < H; ++v) {
        const double omega = envmap_texel_solid_angle(v, W, H);
        for (int u = 0; u < W; ++u) {
            const int lab = labels.at<int>(v, u);
            if (lab <= 0) continue;
            const int k = find_root(parent, lab);
            const cv::Vec3f e = env.at<cv::Vec3f>(v, u);
            const cv::Vec3d L(e[0], e[1], e[2]);
            ClippedLight& l = lights[k];
            ++l.texels;
            l.solid_angle_sr += omega;
            l.irradiance_lower_bound += L * omega;
            for (int c = 0; c < 3; ++c) l.radiance_lower_bound[c] = std::min(l.radiance_lower_bound[c], L[c]);
            dir_sum[k] += envmap_direction(u, v, W, H) * (luminance(L) * omega);
        }
    }
    std::vector<ClippedLight> out;
    for (int k = 1; k < n; ++k)
        if (lights[k].texels > 0) {
            lights[k].direction = normalized(dir_sum[k]);
            out.push_back(lights[k]);
        }
    std::sort(out.begin(), out.end(), [](const ClippedLight& a, const ClippedLight& b) {
        return luminance(a.irradiance_lower_bound) > luminance(b.irradiance_lower_bound);
    });
    return out;
}

ShadowRecovery recover_from_shadow(const ClippedLight& light, const DirectionMergeResult& m, const MergeResult& image,
                                   const CameraModel& camera, const Rig& rig, const Pose& T) {
    ShadowRecovery out;
    const Vec3 s = light.direction, S = rig.sphere_center_m;
    const double r = rig.sphere_radius_m;
    if (s[2] < 0.05) {
        out.why = "the light is " + std::string(s[2] <= 0 ? "below" : "too near") + " the horizon: no usable shadow on the table";
        return out;
    }
    const int H = m.env.rows, W = m.env.cols;
    // Texels of this light: clipped and within its angular radius (plus two texels).
    const double light_radius = std::sqrt(light.solid_angle_sr / kPi) + 2 * kPi / H;
    auto in_light = [&](int u, int v, const Vec3& d) {
        return m.clipped.at<uint8_t>(v, u) != 0 && angle_between(d, s) <= light_radius;
    };
    // K: the table's irradiance from everything but the light; C(x): the part the sphere hides.
    auto sky = [&](const Vec3* cap_axis, double cap_cos) {
        cv::Vec3d e(0, 0, 0);
        for (int v = 0; v < H / 2; ++v) {
            const double omega = envmap_texel_solid_angle(v, W, H);
            for (int u = 0; u < W; ++u) {
                const Vec3 d = envmap_direction(u, v, W, H);
                if (cap_axis && d.dot(*cap_axis) < cap_cos) continue;
                if (m.confidence.at<float>(v, u) <= 0 || in_light(u, v, d)) continue;
                const cv::Vec3f L = m.env.at<cv::Vec3f>(v, u);
                e += cv::Vec3d(L[0], L[1], L[2]) * (omega * d[2]);
            }
        }
        return e;
    };
    auto cap = [&](const Vec3& x) {
        const Vec3 w = S - x;
        const double dist = cv::norm(w);
        const Vec3 axis = w / dist;
        return sky(&axis, std::sqrt(1 - std::pow(r / dist, 2)));
    };
    // The shadow's centre: where the ray from the light through the sphere's centre meets z = 0.
    const Vec3 xs = S - s * (S[2] / s[2]);
    const double hidden = std::asin(r / cv::norm(S - xs));
    if (std::sqrt(light.solid_angle_sr / kPi) >= hidden) {
        out.why = "the light is wider than the sphere's shadow cone: it is never fully hidden";
        return out;
    }
    // A lit reference beside the shadow, across its long axis, off the printed tag.
    const double tag_half = 0.5 * rig.marker_size_m * 10.0 / 8.0 + 0.01;
    auto on_tag = [&](const Vec3& x) { return std::fabs(x[0]) < tag_half && std::fabs(x[1]) < tag_half; };
    const Vec3 across = normalized(Vec3(-s[1], s[0], 0));
    auto sample = [&](const Vec3& x, cv::Point2d& px, cv::Vec3d& L) {
        const Vec3 xc = T.to_camera(x);
        if (xc[2] <= 0) return false;
        px = camera.project(xc);
        const int x0 = static_cast<int>(std::lround(px.x)) - 2, y0 = static_cast<int>(std::lround(px.y)) - 2;
        if (x0 < 0 || y0 < 0 || x0 + 5 > image.radiance.cols || y0 + 5 > image.radiance.rows) return false;
        L = cv::Vec3d(0, 0, 0);
        for (int y = y0; y < y0 + 5; ++y)
            for (int x = x0; x < x0 + 5; ++x) {
                if (image.clipped.at<uint8_t>(y, x)) return false;
                const cv::Vec3f w = image.weight.at<cv::Vec3f>(y, x);
                if (w[0] <= 0 || w[1] <= 0 || w[2] <= 0) return false;
                const cv::Vec3f v = image.radiance.at<cv::Vec3f>(y, x);
                L += cv::Vec3d(v[0], v[1], v[2]) / 25.0;
            }
        return true;
    };
    if (on_tag(xs)) {
        out.why = "the sphere's shadow falls on the printed tag";
        return out;
    }
    cv::Vec3d Ls, Ll;
    if (!sample(xs, out.shadow_px, Ls)) {
        out.why = "the sphere's shadow is outside the frame or not measured in it";
        return out;
    }
    bool have_lit = false;
    Vec3 xl;
    for (double side : {1.0, -1.0}) {
        xl = xs + across * (side * 4 * r);
        if (!on_tag(xl) && sample(xl, out.lit_px, Ll)) {
            have_lit = true;
            break;
        }
    }
    if (!have_lit) {
        out.why = "no lit table beside the shadow in the frame";
        return out;
    }
    out.ratio = luminance(Ls) / std::max(1e-30, luminance(Ll));
    const cv::Vec3d K = sky(nullptr, 0), Cs = cap(xs), Cl = cap(xl);
    for (int c = 0; c < 3; ++c) {
        const double rho = Ls[c] / std::max(1e-30, Ll[c]);
        if (!(rho > 1e-4 && rho < 1)) {
            out.why = "the shadow is not darker than the lit table (ratio " + std::to_string(rho) + ")";
            return out;
        }
        out.irradiance[c] = ((K[c] - Cs[c]) / rho - K[c] + Cl[c]) / s[2];
    }
    out.ok = true;
    return out;
}

}  // namespace pt
