#include "calibration/reflectance.hpp"
#include "calibration/sphere.hpp"         // pose_from_points, tag_corners_m
#include "calibration/sphere_frames.hpp"  // detect_tag_corners
#include "core/error.hpp"
#include "core/json.hpp"
#include "hdr/hdr.hpp"
#include "marker/tag_pattern.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>

namespace pt {
namespace {

// The tag's white border ring: the outermost cells of libapriltag's image, used at least
// `margin` from the ring's edges. cell_of gives the printed cell a point of the table is in.
struct Ring {
    double inner, outer, margin, cell;
    int cols;
    // -1 outside the ring's usable part, else the cell's index (row x cols + col).
    int cell_of(double x, double y) const {
        const double m = std::max(std::abs(x), std::abs(y));
        if (!(m > inner + margin && m < outer - margin)) return -1;
        const int col = std::clamp(static_cast<int>(std::floor((x + outer) / cell)), 0, cols - 1);
        const int row = std::clamp(static_cast<int>(std::floor((outer - y) / cell)), 0, cols - 1);
        return row * cols + col;
    }
};

// Half the width of the footprint that must lie in the border: the pixel itself.
constexpr double kFootprintPx = 0.5;

// A cell's pixels: their sum and count, and for the mirror's the sum of each pixel's Fresnel
// rise f (R(i) = R0 (1 - f) + f, Rig::reflectance_at) at its incidence.
struct Sum {
    cv::Vec3d rgb = cv::Vec3d(0, 0, 0), rise = cv::Vec3d(0, 0, 0);
    int n = 0;
    void add(const cv::Vec3f& v, const Vec3& f = Vec3(0, 0, 0)) { rgb += cv::Vec3d(v[0], v[1], v[2]), rise += cv::Vec3d(f[0], f[1], f[2]), ++n; }
};

}  // namespace

bool ray_sphere(const Vec3& C, const Vec3& d, const Vec3& center, double radius, Vec3* hit) {
    const Vec3 oc = C - center;
    const double b = oc.dot(d), c = oc.dot(oc) - radius * radius, disc = b * b - c;
    if (disc < 0) return false;
    const double t = -b - std::sqrt(disc);
    if (t <= 0) return false;
    *hit = C + t * d;
    return true;
}

ReflectanceResult estimate_reflectance(const std::vector<cv::Mat>& linear, const CameraModel& camera,
                                       const std::vector<Pose>& poses, const Rig& rig, int min_pixels) {
    require(linear.size() == poses.size() && !linear.empty(), "reflectance: one pose per frame is needed");
    const TagPattern tag = make_tag_pattern(rig.marker_family, rig.marker_id);
    const double cell = rig.marker_size_m / tag.black_cells;
    // The white ring: from the black square's edge out to the printed image's edge.
    const Ring ring{0.5 * rig.marker_size_m, 0.5 * cell * tag.cells.cols, cell / 8, cell, tag.cells.cols};
    require(ring.outer > ring.inner + 2 * ring.margin, "reflectance: the tag family has no white border to measure");
    const int cells = tag.cells.cols * tag.cells.cols;
    const RayGrid rays(camera, 2);
    // The rise f alone is the reflectance of the same ball with R0 = 0.
    Rig rise_only = rig;
    rise_only.sphere_reflectance = Vec3(0, 0, 0);
    // Per cell: the direct view pooled over the frames (the scene is static), the mirror per frame.
    std::vector<Sum> direct(cells);
    std::vector<std::vector<Sum>> mirror(linear.size(), std::vector<Sum>(cells));
    ReflectanceResult r;
    r.views.resize(linear.size());
    for (size_t f = 0; f < linear.size(); ++f) {
        const cv::Mat& img = linear[f];
        require(img.type() == CV_32FC3 && img.cols == camera.width() && img.rows == camera.height(),
                "reflectance: frames must be linear float RGB of the camera's size");
        const Pose& T = poses[f];
        const Vec3 C = T.camera_center_m();
        // The border cell a pixel position sees, and whether through the mirror (and then the
        // Fresnel rise at its incidence); -1: none.
        auto seen = [&](double x, double y, bool* in_mirror, Vec3* rise = nullptr) {
            const Vec3 d = T.direction_to_marker(rays.ray(x, y));
            Vec3 hit;
            *in_mirror = ray_sphere(C, d, rig.sphere_center_m, rig.sphere_radius_m, &hit);
            if (*in_mirror) {
                const Vec3 n = (hit - rig.sphere_center_m) / rig.sphere_radius_m;
                if (rise) *rise = rise_only.reflectance_at(-d.dot(n));
                const Vec3 o = d - 2 * d.dot(n) * n;  // the mirrored ray
                if (o[2] >= -1e-6) return -1;         // goes up: does not see the table
                const Vec3 p = hit + (-hit[2] / o[2]) * o;
                return ring.cell_of(p[0], p[1]);
            }
            if (d[2] >= 0) return -1;
            const Vec3 p = C + (-C[2] / d[2]) * d;
            return ring.cell_of(p[0], p[1]);
        };
        for (int y = 0; y < img.rows; ++y)
            for (int x = 0; x < img.cols; ++x) {
                const cv::Vec3f v = img.at<cv::Vec3f>(y, x);
                if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) continue;
                bool in_mirror;
                Vec3 rise;
                const int k = seen(x, y, &in_mirror, &rise);
                if (k < 0) continue;
                // A pixel's footprint grows in the mirror to a good part of a cell: the whole
                // footprint (corners kFootprintPx out) must see the ring the same way, else it
                // mixes in the black square or the table.
                bool inside = true;
                for (int c = 0; c < 4 && inside; ++c) {
                    bool m;
                    inside = seen(x + (c & 1 ? kFootprintPx : -kFootprintPx), y + (c & 2 ? kFootprintPx : -kFootprintPx), &m) >= 0 &&
                             m == in_mirror;
                }
                if (!inside) continue;
                if (in_mirror)
                    mirror[f][k].add(v, rise), ++r.views[f].mirror_pixels;
                else
                    direct[k].add(v), ++r.views[f].direct_pixels;
            }
    }
    // mirror / direct with the direct cells weighted as the mirror saw them: where the
    // border's light varies, both sides average the same places. A cell of direct radiance L
    // mirrored in n pixels sums L (n R0 + (1 - R0) F), F its pixels' Fresnel rises summed, so
    // R0 = (mirror - rise) / (direct - rise) with rise the sum of L F (0 for a constant mirror).
    auto matched = [&](const std::vector<Sum>& m, cv::Vec3d* mirror_sum, cv::Vec3d* direct_sum, cv::Vec3d* rise_sum, int* mirror_n,
                       int* direct_n, int* used) {
        *mirror_sum = *direct_sum = *rise_sum = cv::Vec3d(0, 0, 0);
        *mirror_n = *direct_n = *used = 0;
        for (int k = 0; k < cells; ++k) {
            if (m[k].n == 0 || direct[k].n < 3) continue;
            const cv::Vec3d L = direct[k].rgb / direct[k].n;
            *mirror_sum += m[k].rgb;
            *direct_sum += direct[k].rgb * (static_cast<double>(m[k].n) / direct[k].n);
            *rise_sum += L.mul(m[k].rise);
            *mirror_n += m[k].n;
            *direct_n += direct[k].n;
            ++*used;
        }
    };
    std::vector<Sum> all(cells);
    for (const auto& m : mirror)
        for (int k = 0; k < cells; ++k) all[k].rgb += m[k].rgb, all[k].rise += m[k].rise, all[k].n += m[k].n;
    cv::Vec3d ms, ds, rs;
    int mn, dn;
    matched(all, &ms, &ds, &rs, &mn, &dn, &r.cells);
    r.mirror_pixels = mn;
    r.direct_pixels = dn;
    if (r.direct_pixels < min_pixels || r.mirror_pixels < min_pixels)
        fail(Status::NotFound, "reflectance: the tag's white border covers " + std::to_string(r.direct_pixels) + " pixels directly and " +
                                   std::to_string(r.mirror_pixels) + " in the mirror where both see the same cells (need " +
                                   std::to_string(min_pixels) + " each): capture views with the camera low over the tag, close to the sphere");
    r.direct_rgb = Vec3(ds[0], ds[1], ds[2]) / mn;
    r.mirror_rgb = Vec3(ms[0], ms[1], ms[2]) / mn;
    for (int c = 0; c < 3; ++c) {
        if (!(r.direct_rgb[c] > 0)) fail(Status::InvalidArgument, "reflectance: the tag's white border reads 0 (under-exposed)");
        r.reflectance[c] = (ms[c] - rs[c]) / (ds[c] - rs[c]);
    }
    for (size_t f = 0; f < mirror.size(); ++f) {
        int used;
        matched(mirror[f], &ms, &ds, &rs, &mn, &dn, &used);
        if (mn < min_pixels || !(ds[0] > rs[0] && ds[1] > rs[1] && ds[2] > rs[2])) continue;
        for (int c = 0; c < 3; ++c) r.views[f].reflectance[c] = (ms[c] - rs[c]) / (ds[c] - rs[c]);
        ++r.views_measured;
    }
    // How much the views that measured alone agree.
    if (r.views_measured >= 2)
        for (int c = 0; c < 3; ++c) {
            double lo = 1e300, hi = -1e300;
            for (const auto& v : r.views)
                if (v.reflectance[0] >= 0) lo = std::min(lo, v.reflectance[c]), hi = std::max(hi, v.reflectance[c]);
            r.view_spread[c] = hi - lo;
        }
    return r;
}

cv::Mat linearise_frame(const cv::Mat& frame, const Response& response, double exposure_s, double gain, int low_code, int high_code) {
    require(frame.type() == CV_8UC3, "reflectance: frames must be 8-bit RGB");
    require(exposure_s > 0 && gain > 0, "reflectance: exposure and gain must be > 0");
    std::array<std::array<float, 256>, 3> lut;
    for (int c = 0; c < 3; ++c) {
        const auto inv = response.inverse_lut(c);
        for (int k = 0; k < 256; ++k)
            lut[c][k] = k <= low_code || k >= high_code ? std::numeric_limits<float>::quiet_NaN()
                                                        : static_cast<float>(inv[k] / (exposure_s * gain));
    }
    cv::Mat out(frame.size(), CV_32FC3);
    for (int y = 0; y < frame.rows; ++y) {
        const cv::Vec3b* s = frame.ptr<cv::Vec3b>(y);
        cv::Vec3f* d = out.ptr<cv::Vec3f>(y);
        for (int x = 0; x < frame.cols; ++x)
            for (int c = 0; c < 3; ++c) d[x][c] = lut[c][s[x][c]];
    }
    return out;
}

ReflectanceFramesResult calibrate_reflectance_frames(const FrameFolder& folder, const Response& response,
                                                     const CameraModel& camera, const Rig& rig,
                                                     const ReflectanceFramesOptions& options,
                                                     const std::function<bool(double, const char*)>& progress) {
    rig.validate("rig");
    require(options.low_code >= 0 && options.high_code <= 255 && options.low_code + 2 < options.high_code,
            "options: need 0 <= low_code < high_code <= 255");
    require(options.min_pixels >= 1, "options.min_pixels: must be >= 1");
    const auto start = std::chrono::steady_clock::now();
    auto step = [&](double f, const char* stage) {
        if (progress && !progress(f, stage)) fail(Status::Cancelled, "reflectance calibration cancelled");
    };
    ReflectanceFramesResult out;
    std::vector<cv::Mat> linear;
    for (size_t i = 0; i < folder.frames.size(); ++i) {
        step(0.8 * i / folder.frames.size(), "detecting the tag");
        const std::string& file = folder.files[i];
        const Exposure& e = folder.frames[i];
        if (e.frame.cols != camera.width() || e.frame.rows != camera.height()) {
            out.rejected.push_back(file + ": " + std::to_string(e.frame.cols) + "x" + std::to_string(e.frame.rows) +
                                   ", the camera model is " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
            continue;
        }
        std::vector<cv::Point2d> corners;
        if (!detect_tag_corners(e.frame, rig, &corners)) {
            out.rejected.push_back(file + ": tag " + rig.marker_family + " #" + std::to_string(rig.marker_id) + " not found");
            continue;
        }
        out.poses.push_back(pose_from_points(camera, tag_corners_m(rig.marker_size_m), corners, file));
        out.files.push_back(file);
        linear.push_back(linearise_frame(e.frame, response, e.exposure_s, e.gain, options.low_code, options.high_code));
    }
    if (linear.empty()) fail(Status::NotFound, folder.dir + ": no frame shows tag " + rig.marker_family + " #" + std::to_string(rig.marker_id));
    step(0.85, "measuring the border");
    out.result = estimate_reflectance(linear, camera, out.poses, rig, options.min_pixels);
    out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    step(1.0, "done");
    return out;
}

void write_reflectance_report(const ReflectanceFramesResult& f, const Rig& rig, const std::string& response_source,
                              const std::string& path) {
    using nlohmann::json;
    const ReflectanceResult& r = f.result;
    auto v3 = [](const Vec3& v) { return json::array({v[0], v[1], v[2]}); };
    json j;
    j["reflectance"] = v3(r.reflectance);
    j["previous_reflectance"] = v3(rig.sphere_reflectance);
    j["direct_rgb"] = v3(r.direct_rgb);
    j["mirror_rgb"] = v3(r.mirror_rgb);
    j["direct_pixels"] = r.direct_pixels;
    j["mirror_pixels"] = r.mirror_pixels;
    j["cells"] = r.cells;
    j["response"] = response_source;
    j["time_s"] = f.time_s;
    j["rejected"] = f.rejected;
    j["views_measured"] = r.views_measured;
    j["view_spread"] = r.views_measured >= 2 ? v3(r.view_spread) : json(nullptr);
    j["views"] = json::array();
    for (size_t i = 0; i < r.views.size() && i < f.files.size(); ++i) {
        const ReflectanceView& v = r.views[i];
        json jv = {{"file", std::filesystem::path(f.files[i]).filename().string()},
                   {"direct_pixels", v.direct_pixels},
                   {"mirror_pixels", v.mirror_pixels},
                   {"reflectance", v.reflectance[0] >= 0 ? v3(v.reflectance) : json(nullptr)}};
        std::vector<double> R(f.poses[i].R.val, f.poses[i].R.val + 9);
        jv["R_cm"] = R;
        jv["t_cm_m"] = {f.poses[i].t[0], f.poses[i].t[1], f.poses[i].t[2]};
        j["views"].push_back(jv);
    }
    write_json_file(j, path);
}

}  // namespace pt
