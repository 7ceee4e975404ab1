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

std::vector<ShadowRecovery> recover_from_shadows(const std::vector<ClippedLight>& lights, const DirectionMergeResult& m,
                                                 const MergeResult& image, const CameraModel& camera, const Rig& rig, const Pose& T) {
    const size_t N = lights.size();
    std::vector<ShadowRecovery> out(N);
    if (N == 0) return out;
    const Vec3 S = rig.sphere_center_m;
    const double r = rig.sphere_radius_m;
    const int H = m.env.rows, W = m.env.cols;
    std::vector<double> radius(N);  // angular radius of each light's clipped region
    for (size_t k = 0; k < N; ++k) radius[k] = std::sqrt(lights[k].solid_angle_sr / kPi);

    // Texels of the clipped lights (within a light's radius plus two texels) are the unknowns;
    // everything else seen in the upper hemisphere is known sky.
    cv::Mat unknown(H, W, CV_8U, cv::Scalar(0));
    for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
            if (!m.clipped.at<uint8_t>(v, u)) continue;
            const Vec3 d = envmap_direction(u, v, W, H);
            for (size_t k = 0; k < N; ++k)
                if (angle_between(d, lights[k].direction) <= radius[k] + 2 * kPi / H) unknown.at<uint8_t>(v, u) = 1;
        }
    // Known sky on the table, all of it (no cap) or the cap the sphere hides from x.
    auto sky = [&](const Vec3* x) {
        Vec3 axis(0, 0, 1);
        double cap_cos = -2;
        if (x) {
            const Vec3 w = S - *x;
            const double dist = cv::norm(w);
            axis = w / dist;
            cap_cos = std::sqrt(1 - std::pow(r / dist, 2));
        }
        cv::Vec3d e(0, 0, 0);
        for (int v = 0; v < H / 2; ++v) {
            const double omega = envmap_texel_solid_angle(v, W, H);
            for (int u = 0; u < W; ++u) {
                const Vec3 d = envmap_direction(u, v, W, H);
                if (d.dot(axis) < cap_cos || m.confidence.at<float>(v, u) <= 0 || unknown.at<uint8_t>(v, u)) continue;
                const cv::Vec3f L = m.env.at<cv::Vec3f>(v, u);
                e += cv::Vec3d(L[0], L[1], L[2]) * (omega * d[2]);
            }
        }
        return e;
    };
    // How much of light j a table point x sees past the sphere: 0 inside its shadow, 1 clear.
    auto visible = [&](size_t j, const Vec3& x) {
        const Vec3 w = S - x;
        const double hidden = std::asin(std::min(1.0, r / cv::norm(w)));
        const double a = angle_between(w, lights[j].direction);
        return std::clamp((a - (hidden - radius[j])) / std::max(1e-9, 2 * radius[j]), 0.0, 1.0);
    };
    const double tag_half = 0.5 * rig.marker_size_m * 10.0 / 8.0 + 0.01;
    auto on_tag = [&](const Vec3& x) { return std::fabs(x[0]) < tag_half && std::fabs(x[1]) < tag_half; };
    // Mean merged radiance over 5x5 pixels around x's image, all measured, where the camera
    // sees the table past the sphere (with a margin of 3 pixels at the sphere for the window).
    const Vec3 C = T.camera_center_m();
    auto sample = [&](const Vec3& x, cv::Point2d& px, cv::Vec3d& L) {
        const Vec3 xc = T.to_camera(x);
        if (xc[2] <= 0) return false;
        const Vec3 ray = x - C;
        const double along = std::clamp((S - C).dot(ray) / ray.dot(ray), 0.0, 1.0);
        if (cv::norm(C + ray * along - S) < r + 3 * cv::norm(S - C) / camera.focal_length_px()) return false;
        px = camera.project(xc);
        if (!std::isfinite(px.x) || !std::isfinite(px.y)) return false;
        const int x0 = static_cast<int>(std::lround(px.x)) - 2, y0 = static_cast<int>(std::lround(px.y)) - 2;
        if (x0 < 0 || y0 < 0 || x0 + 5 > image.radiance.cols || y0 + 5 > image.radiance.rows) return false;
        L = cv::Vec3d(0, 0, 0);
        for (int y = y0; y < y0 + 5; ++y)
            for (int xx = x0; xx < x0 + 5; ++xx) {
                if (image.clipped.at<uint8_t>(y, xx)) return false;
                const cv::Vec3f w = image.weight.at<cv::Vec3f>(y, xx);
                if (w[0] <= 0 || w[1] <= 0 || w[2] <= 0) return false;
                const cv::Vec3f v = image.radiance.at<cv::Vec3f>(y, xx);
                L += cv::Vec3d(v[0], v[1], v[2]) / 25.0;
            }
        return true;
    };

    // Each light's shadow centre: where the ray from the light through the sphere's centre meets
    // the table. Usable when the light is high enough, narrower than the shadow cone, the shadow
    // is off the tag, in the frame and measured.
    std::vector<Vec3> xs(N);
    std::vector<cv::Vec3d> Ls(N);
    std::vector<size_t> usable;
    for (size_t k = 0; k < N; ++k) {
        const Vec3 s = lights[k].direction;
        ShadowRecovery& o = out[k];
        if (s[2] < 0.05) {
            o.why = "the light is " + std::string(s[2] <= 0 ? "below" : "too near") + " the horizon: no usable shadow on the table";
            continue;
        }
        // The shadow's centre, or the nearest point of the umbra that the camera sees clear of
        // the sphere's silhouette (a high light's shadow hugs the sphere).
        const Vec3 centre = S - s * (S[2] / s[2]);
        if (radius[k] >= std::asin(r / cv::norm(S - centre))) {
            o.why = "the light is wider than the sphere's shadow cone: it is never fully hidden";
            continue;
        }
        if (on_tag(centre)) {
            o.why = "the sphere's shadow falls on the printed tag";
            continue;
        }
        const Vec3 along = normalized(Vec3(-s[0], -s[1], 0)), across = Vec3(-along[1], along[0], 0);
        bool found = false;
        for (int step = 0; step <= 10 && !found; ++step)
            for (const Vec3& dir : {along, across, -across, -along}) {
                const Vec3 x = centre + dir * (0.1 * step * r);
                if (visible(k, x) > 0 || on_tag(x) || !sample(x, o.shadow_px, Ls[k])) continue;
                xs[k] = x, found = true;
                break;
            }
        if (!found) {
            o.why = "the sphere's shadow is outside the frame, behind the sphere or not measured";
            continue;
        }
        usable.push_back(k);
    }
    if (usable.empty()) return out;
    // One lit reference that every clipped light reaches: beside a shadow, across its long axis.
    Vec3 xl;
    cv::Vec3d Ll;
    cv::Point2d lit_px;
    bool have_lit = false;
    for (size_t k : usable) {
        const Vec3 across = normalized(Vec3(-lights[k].direction[1], lights[k].direction[0], 0));
        for (double f : {4.0, -4.0, 6.0, -6.0}) {
            const Vec3 x = xs[k] + across * (f * r);
            bool all = !on_tag(x);
            for (size_t j = 0; j < N && all; ++j) all = visible(j, x) >= 1;
            if (all && sample(x, lit_px, Ll)) {
                xl = x, have_lit = true;
                break;
            }
        }
        if (have_lit) break;
    }
    if (!have_lit) {
        for (size_t k : usable) out[k].why = "no lit table beside the shadows in the frame";
        return out;
    }
    // With K the known sky on the table, C(x) the known sky the sphere hides from x, X_j the
    // unknown light j gives the table and rho_k = L(shadow k) / L(lit) (albedo cancels):
    //   rho_k (K + sum_j X_j - C(lit)) = K + sum_j X_j v_j(shadow k) - C(shadow k),
    // one equation per usable shadow. Lights without one stay at their bound (known side).
    const cv::Vec3d K = sky(nullptr), Cl = sky(&xl);
    const int n = static_cast<int>(usable.size());
    std::vector<cv::Vec3d> Cs(N);
    for (size_t k : usable) Cs[k] = sky(&xs[k]);
    std::vector<cv::Vec3d> X(N);
    bool separable = true;
    for (int c = 0; c < 3; ++c) {
        cv::Mat A(n, n, CV_64F), b(n, 1, CV_64F);
        for (int i = 0; i < n; ++i) {
            const size_t k = usable[i];
            const double rho = Ls[k][c] / std::max(1e-30, Ll[c]);
            double rhs = K[c] * (1 - rho) - Cs[k][c] + rho * Cl[c];
            for (size_t j = 0; j < N; ++j) {
                const double coeff = rho - visible(j, xs[k]);  // j == k: rho (hidden)
                const auto it = std::find(usable.begin(), usable.end(), j);
                if (it != usable.end()) A.at<double>(i, static_cast<int>(it - usable.begin())) = coeff;
                else rhs -= coeff * lights[j].irradiance_lower_bound[c] * std::max(0.0, lights[j].direction[2]);
            }
            b.at<double>(i) = rhs;
        }
        // When the ratios only fix the lights' shares, not their size (A nearly singular: the
        // lights outshine the known sky), the solve would amplify any error: refuse it.
        cv::Mat sv;
        cv::SVD::compute(A, sv, cv::SVD::NO_UV);
        separable = separable && sv.at<double>(n - 1) > 0.05 * sv.at<double>(0);
        cv::Mat x;
        if (!cv::solve(A, b, x, cv::DECOMP_SVD)) x = cv::Mat::zeros(n, 1, CV_64F);
        for (int i = 0; i < n; ++i) X[usable[i]][c] = x.at<double>(i);
    }
    for (size_t k : usable) {
        ShadowRecovery& o = out[k];
        o.lit_px = lit_px;
        if (!separable) {
            o.why = "the shadows of the clipped lights do not separate them (ill-conditioned): not trusted";
            continue;
        }
        o.ratio = luminance(Ls[k]) / std::max(1e-30, luminance(Ll));
        const cv::Vec3d facing = X[k] / lights[k].direction[2];
        bool sane = o.ratio < 1;
        for (int c = 0; c < 3; ++c) sane = sane && std::isfinite(facing[c]) && facing[c] >= lights[k].irradiance_lower_bound[c] * 0.5;
        if (!sane) {
            o.why = "the shadow's depth contradicts the bound (ratio " + std::to_string(o.ratio) + "): not trusted";
            continue;
        }
        // The bound holds whatever the shadow says.
        for (int c = 0; c < 3; ++c) o.irradiance[c] = std::max(facing[c], lights[k].irradiance_lower_bound[c]);
        o.ok = true;
    }
    return out;
}

}  // namespace pt
