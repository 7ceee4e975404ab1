#include "lighting/near_field.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"

#include <algorithm>
#include <cmath>

namespace pt {
namespace {

// Two unit vectors perpendicular to unit d and to each other.
void tangent_basis(const Vec3& d, Vec3& e1, Vec3& e2) {
    const Vec3 helper = std::fabs(d[2]) < 0.9 ? Vec3(0, 0, 1) : Vec3(1, 0, 0);
    e1 = normalized(helper.cross(d));
    e2 = d.cross(e1);
}

// Midpoint of the closest approach of the rays a + s da and b + t db (unit da, db); s and t.
Vec3 closest_midpoint(const Vec3& a, const Vec3& da, const Vec3& b, const Vec3& db, double* s_out, double* t_out) {
    const Vec3 w0 = a - b;
    const double k = da.dot(db), d = da.dot(w0), e = db.dot(w0);
    const double denom = std::max(1e-15, 1 - k * k);
    const double s = (k * e - d) / denom, t = (e - k * d) / denom;
    if (s_out) *s_out = s;
    if (t_out) *t_out = t;
    return 0.5 * ((a + s * da) + (b + t * db));
}

}  // namespace

double light_direction_sigma(const Light& light, int map_height, const NearFieldOptions& o) {
    require(map_height > 0, "light_direction_sigma: map_height must be > 0");
    const double texel = kPi / map_height / std::sqrt(12.0);
    const double radius = o.direction_sigma_radius_share * deg2rad(light.angular_radius_deg);
    const double floor = deg2rad(o.direction_sigma_floor_deg);
    return std::sqrt(texel * texel + radius * radius + floor * floor);
}

void mask_other_sphere(cv::Mat& confidence, const Vec3& self_center, double self_radius, const Vec3& other_center,
                       double other_radius) {
    require(confidence.type() == CV_32F && confidence.cols == 2 * confidence.rows, "mask_other_sphere: confidence must be a CV_32F equirect map");
    const Vec3 w = other_center - self_center;
    const double dist = cv::norm(w);
    require(dist > self_radius + other_radius, "mask_other_sphere: the spheres overlap");
    const Vec3 axis = w / dist;
    // Seen from any point of the self sphere the other one lies within this angle of the axis,
    // widened by a texel so the texels it touches go too.
    const double texel = kPi / confidence.rows;
    const double cos_limit = std::cos(std::asin(std::min(1.0, (other_radius + self_radius) / dist)) + texel);
    for (int v = 0; v < confidence.rows; ++v) {
        float* row = confidence.ptr<float>(v);
        for (int u = 0; u < confidence.cols; ++u)
            if (envmap_direction(u, v, confidence.cols, confidence.rows).dot(axis) >= cos_limit) row[u] = 0;
    }
}

Triangulation triangulate(const Vec3& ca, const Vec3& dir_a, double sigma_a, const Vec3& cb, const Vec3& dir_b,
                          double sigma_b) {
    const Vec3 da = normalized(dir_a), db = normalized(dir_b), baseline = cb - ca;
    Triangulation out;
    const Vec3 plane = baseline.cross(da);
    if (cv::norm(plane) < 1e-12 * cv::norm(baseline)) {
        // Along the baseline no parallax can be measured.
        out.out_of_plane_rad = angle_between(da, db);
        return out;
    }
    const Vec3 n = normalized(plane);
    out.out_of_plane_rad = std::asin(std::clamp(db.dot(n), -1.0, 1.0));
    const Vec3 db_in_plane = normalized(db - db.dot(n) * n);
    // Seen from b (displaced by the baseline), a point ahead turns away from the baseline.
    const double magnitude = angle_between(da, db_in_plane);
    out.parallax_rad = (db_in_plane - da).dot(baseline) <= 0 ? magnitude : -magnitude;
    double s = 0, t = 0;
    out.position_m = closest_midpoint(ca, da, cb, db, &s, &t);
    out.in_front = s > 0 && t > 0 && out.parallax_rad > 0;
    // The position's 1-sigma: the midpoint's numeric Jacobian in the four tangent angles.
    Vec3 ea1, ea2, eb1, eb2;
    tangent_basis(da, ea1, ea2);
    tangent_basis(db, eb1, eb2);
    const double h = 1e-6;
    Vec3 variance(0, 0, 0);
    const auto add = [&](const Vec3& new_a, const Vec3& new_b, double sigma) {
        const Vec3 p = closest_midpoint(ca, normalized(new_a), cb, normalized(new_b), nullptr, nullptr);
        const Vec3 j = (p - out.position_m) / h;
        for (int i = 0; i < 3; ++i) variance[i] += j[i] * j[i] * sigma * sigma;
    };
    add(da + h * ea1, db, sigma_a);
    add(da + h * ea2, db, sigma_a);
    add(da, db + h * eb1, sigma_b);
    add(da, db + h * eb2, sigma_b);
    for (int i = 0; i < 3; ++i) out.position_sigma_m[i] = std::sqrt(variance[i]);
    return out;
}

std::vector<Light> triangulate_lights(const std::vector<Light>& lights_a, const Vec3& center_a,
                                      const std::vector<Light>& lights_b, const Vec3& center_b, int map_height,
                                      const NearFieldOptions& o) {
    require(o.significance > 0 && o.match_gate_sigma > 0 && o.max_irradiance_ratio >= 1,
            "near field: significance and match_gate_sigma must be > 0, max_irradiance_ratio >= 1");
    std::vector<Light> out = lights_a;
    for (Light& l : out) l.seen_by_both = l.positioned = false, l.parallax_deg = l.parallax_sigma_deg = 0;
    struct Candidate {
        double cost;
        size_t a, b;
        Triangulation tri;
        double sigma_parallax;
    };
    std::vector<Candidate> candidates;
    for (size_t i = 0; i < lights_a.size(); ++i)
        for (size_t j = 0; j < lights_b.size(); ++j) {
            const double sa = light_direction_sigma(lights_a[i], map_height, o);
            const double sb = light_direction_sigma(lights_b[j], map_height, o);
            const double sigma_pair = std::hypot(sa, sb);
            const Triangulation tri = triangulate(center_a, lights_a[i].direction, sa, center_b, lights_b[j].direction, sb);
            // Rays that miss each other out of the epipolar plane, or diverge, are not one light.
            const double miss = tri.out_of_plane_rad / sigma_pair;
            if (std::fabs(miss) > o.match_gate_sigma || tri.parallax_rad < -o.match_gate_sigma * sigma_pair) continue;
            const double ea = luminance(lights_a[i].rgb), eb = luminance(lights_b[j].rgb);
            if (!(ea > 0 && eb > 0)) continue;
            // One light gives the balls irradiances in the ratio of their inverse squared distances
            // to it (1 for a distant light): a fragment of another light rarely does.
            double expected = 1;
            if (tri.in_front) {
                const double da = cv::norm(tri.position_m - center_a), db = cv::norm(tri.position_m - center_b);
                expected = (db * db) / (da * da);
            }
            const double ratio = std::log(ea / eb / expected);
            // A clipped light's irradiance is a lower bound: no ratio test against it.
            const bool comparable = !lights_a[i].clipped && !lights_b[j].clipped;
            if (comparable && std::fabs(ratio) > std::log(o.max_irradiance_ratio)) continue;
            const double cost = miss * miss + (comparable ? std::pow(ratio / std::log(o.max_irradiance_ratio), 2) : 0);
            candidates.push_back({cost, i, j, tri, sigma_pair});
        }
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) { return x.cost < y.cost; });
    std::vector<bool> used_a(lights_a.size()), used_b(lights_b.size());
    for (const Candidate& c : candidates) {
        if (used_a[c.a] || used_b[c.b]) continue;
        used_a[c.a] = used_b[c.b] = true;
        Light& l = out[c.a];
        l.seen_by_both = true;
        l.parallax_deg = rad2deg(c.tri.parallax_rad);
        l.parallax_sigma_deg = rad2deg(c.sigma_parallax);
        l.positioned = c.tri.in_front && c.tri.parallax_rad > o.significance * c.sigma_parallax;
        l.position_m = l.positioned ? c.tri.position_m : Vec3(0, 0, 0);
        l.position_sigma_m = l.positioned ? c.tri.position_sigma_m : Vec3(0, 0, 0);
    }
    return out;
}

}  // namespace pt
