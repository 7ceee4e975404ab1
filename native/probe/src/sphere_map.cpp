#include "probe/sphere_map.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"

#include <cmath>

namespace pt {
namespace {

struct ViewBasis {
    Vec3 w, ex, ey;
};

ViewBasis basis(const Pose& T, const Vec3& S) {
    ViewBasis b;
    b.w = normalized(T.camera_center_m() - S);
    const Vec3 right(T.R(0, 0), T.R(0, 1), T.R(0, 2));  // camera +x in M
    const Vec3 down(T.R(1, 0), T.R(1, 1), T.R(1, 2));   // camera +y in M
    b.ex = right - b.w * right.dot(b.w);
    if (cv::norm(b.ex) < 1e-9) b.ex = b.w.cross(down);
    b.ex = normalized(b.ex);
    b.ey = b.w.cross(b.ex);  // up, completing a right-handed (ex, ey, w)
    return b;
}

// Bilinear sample of an equirect map (wraps in azimuth, clamps at the poles).
template <typename T>
T sample(const cv::Mat& m, const Vec3& d) {
    const cv::Point2d q = envmap_texel(d, m.cols, m.rows);
    const double x = q.x - 0.5, y = std::clamp(q.y - 0.5, 0.0, m.rows - 1.0);
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    const int xa = ((x0 % m.cols) + m.cols) % m.cols, xb = (xa + 1) % m.cols, y1 = std::min(y0 + 1, m.rows - 1);
    const T a = m.at<T>(y0, xa) * (1 - fx) + m.at<T>(y0, xb) * fx;
    const T b = m.at<T>(y1, xa) * (1 - fx) + m.at<T>(y1, xb) * fx;
    return a * (1 - fy) + b * fy;
}

}  // namespace

bool view_sphere_direction(const Pose& T, const Vec3& S, int size, double x, double y, Vec3& d) {
    const ViewBasis b = basis(T, S);
    const double s = (x + 0.5) / size * 2 - 1, t = 1 - (y + 0.5) / size * 2;
    const double rr = s * s + t * t;
    if (rr > 1) return false;
    const Vec3 n = b.ex * s + b.ey * t + b.w * std::sqrt(1 - rr);
    d = n * (2 * n.dot(b.w)) - b.w;
    return true;
}

cv::Mat view_sphere_map(const cv::Mat& env, const Pose& T, const Vec3& S, int size, const cv::Mat& conf, cv::Mat* conf_out) {
    require(env.type() == CV_32FC3 && env.cols == 2 * env.rows && env.rows >= 2, "env: must be an RGB float equirect map (W = 2 H)");
    require(conf.empty() || (conf.type() == CV_32F && conf.size() == env.size()), "confidence: must be 1-channel float, the map's size");
    require(size >= 2 && size <= 8192, "size: must be 2..8192");
    require(cv::norm(T.camera_center_m() - S) > 1e-9, "pose: the camera is at the sphere's centre");
    cv::Mat out(size, size, CV_32FC3, cv::Scalar::all(0));
    if (conf_out) *conf_out = cv::Mat(size, size, CV_32F, cv::Scalar(0));
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            Vec3 d;
            if (!view_sphere_direction(T, S, size, x, y, d)) continue;
            out.at<cv::Vec3f>(y, x) = sample<cv::Vec3f>(env, d);
            if (conf_out && !conf.empty()) conf_out->at<float>(y, x) = sample<float>(conf, d);
        }
    return out;
}

void camera_sphere_maps(const cv::Mat& env, const cv::Mat& irradiance, const Mat3& R, int size, cv::Mat* mirror_out,
                        cv::Mat* diffuse_out) {
    require(size >= 1 && size <= 8192, "size: must be 1..8192");
    if (mirror_out) require(env.type() == CV_32FC3 && env.cols == 2 * env.rows, "env: must be an RGB float equirect map (W = 2 H)");
    if (diffuse_out)
        require(irradiance.type() == CV_32FC3 && irradiance.cols == 2 * irradiance.rows, "irradiance: must be an RGB float equirect map (W = 2 H)");
    if (mirror_out) *mirror_out = cv::Mat(size, size, CV_32FC3);
    if (diffuse_out) *diffuse_out = cv::Mat(size, size, CV_32FC3);
    const Mat3 Rt = R.t();  // camera -> marker
    for (int row = 0; row < size; ++row)
        for (int col = 0; col < size; ++col) {
            double x = 2 * (col + 0.5) / size - 1, y = 2 * (row + 0.5) / size - 1;
            double rr = x * x + y * y;
            if (rr > 1) x /= std::sqrt(rr), y /= std::sqrt(rr), rr = 1;
            const Vec3 m(x, y, -std::sqrt(1 - rr)), e(0, 0, -1);
            const Vec3 r = m * (2 * m.dot(e)) - e;
            if (mirror_out) {
                const cv::Vec3f c = sample<cv::Vec3f>(env, Rt * r);
                mirror_out->at<cv::Vec3f>(row, col) = cv::Vec3f(std::max(c[0], 0.f), std::max(c[1], 0.f), std::max(c[2], 0.f));
            }
            if (diffuse_out) diffuse_out->at<cv::Vec3f>(row, col) = sample<cv::Vec3f>(irradiance, Rt * m) * static_cast<float>(1 / kPi);
        }
}

}  // namespace pt
