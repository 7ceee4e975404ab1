#include "core/edge_search.hpp"
#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace pt {

LinearImage::LinearImage(const cv::Mat& frame, const Response& response)
    : frame_(frame), channels_(std::min(3, frame.channels())), lut_(response.inverse_lut()) {
    require(frame.depth() == CV_8U && frame.channels() >= 1 && frame.channels() <= 4, "frame: must be 8-bit, 1 to 4 channels");
    max_x_ = frame.cols - 1.001;
    max_y_ = frame.rows - 1.001;
}

void LinearImage::sample(double x, double y, double* out) const {
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const double fx = x - x0, fy = y - y0;
    const double w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
    const int step = frame_.channels();
    const uint8_t* r0 = frame_.ptr<uint8_t>(y0) + x0 * step;
    const uint8_t* r1 = frame_.ptr<uint8_t>(y0 + 1) + x0 * step;
    for (int c = 0; c < channels_; ++c)
        out[c] = w[0] * lut_[r0[c]] + w[1] * lut_[r0[step + c]] + w[2] * lut_[r1[c]] + w[3] * lut_[r1[step + c]];
}

bool profile_sample(const LinearImage& img, const cv::Point2d& p, const cv::Point2d& n, double s, double* v) {
    const cv::Point2d t(-n.y, n.x);
    v[0] = v[1] = v[2] = 0;
    for (int o = -1; o <= 1; ++o) {
        const cv::Point2d q = p + n * s + t * o;
        if (!img.inside(q.x, q.y)) return false;
        double c[3];
        img.sample(q.x, q.y, c);
        for (int k = 0; k < img.channels(); ++k) v[k] += c[k];
    }
    return true;
}

double parabola_offset(double a, double b, double c) {
    const double den = a - 2 * b + c;
    return den < 0 ? std::clamp(0.5 * (a - c) / den, -0.5, 0.5) : 0.0;
}

bool find_edge(const LinearImage& img, const cv::Point2d& p, const cv::Point2d& n, double range, EdgePick pick, EdgeHit& hit) {
    const int half = static_cast<int>(std::ceil(range)) + 1, len = 2 * half + 1, nc = img.channels();
    double prof[64 * 3];
    if (len > 64) fail(Status::InvalidArgument, "find_edge: range must be < 30 px");
    for (int k = 0; k < len; ++k)
        if (!profile_sample(img, p, n, k - half, &prof[k * 3])) return false;
    double grad[64];
    double strongest = 0;
    int best = -1;
    for (int k = 1; k < len - 1; ++k) {
        double g2 = 0;
        for (int c = 0; c < nc; ++c) g2 += std::pow(prof[(k + 1) * 3 + c] - prof[(k - 1) * 3 + c], 2);
        grad[k] = std::sqrt(g2);
        if (std::abs(k - half) <= range && grad[k] > strongest) strongest = grad[k], best = k;
    }
    if (!(strongest > 0)) return false;
    if (pick == EdgePick::Outermost) {
        best = -1;
        for (int k = len - 3; k >= 2; --k)
            if (std::abs(k - half) <= range && grad[k] >= grad[k - 1] && grad[k] > grad[k + 1] && grad[k] >= strongest / 3) {
                best = k;
                break;
            }
    }
    if (best <= 1 || best >= len - 2) return false;  // the maximum must be interior
    hit.offset = best - half + parabola_offset(grad[best - 1], grad[best], grad[best + 1]);
    hit.strength = grad[best];
    return true;
}

void find_edge_candidates(const LinearImage& img, const cv::Point2d& p, const cv::Point2d& n, double from, double to,
                          std::vector<EdgeCandidate>& out, std::vector<double>* gradients) {
    out.clear();
    const int k0 = static_cast<int>(std::floor(from)) - 2, k1 = static_cast<int>(std::ceil(to)) + 2, nc = img.channels();
    if (k1 - k0 < 4) return;
    std::vector<double> prof(3 * (k1 - k0 + 1));
    std::vector<uint8_t> in(k1 - k0 + 1);
    for (int k = k0; k <= k1; ++k) in[k - k0] = profile_sample(img, p, n, k, &prof[3 * (k - k0)]);
    auto at = [&](int k) { return &prof[3 * (k - k0)]; };
    std::vector<double> grad(k1 - k0 + 1, -1.0);  // < 0: not computed (a neighbour outside)
    for (int k = k0 + 1; k < k1; ++k) {
        if (!in[k - 1 - k0] || !in[k + 1 - k0]) continue;
        double g2 = 0;
        for (int c = 0; c < nc; ++c) g2 += std::pow(at(k + 1)[c] - at(k - 1)[c], 2);
        grad[k - k0] = std::sqrt(g2);
        if (gradients && k >= from && k <= to) gradients->push_back(grad[k - k0]);
    }
    for (int k = std::max(k0 + 2, static_cast<int>(std::ceil(from))); k <= std::min(k1 - 2, static_cast<int>(std::floor(to))); ++k) {
        const double a = grad[k - 1 - k0], b = grad[k - k0], c = grad[k + 1 - k0];
        if (a < 0 || c < 0 || !(b > 0) || b < a || b <= c) continue;
        EdgeCandidate e;
        e.offset = k + parabola_offset(a, b, c);
        e.strength = b;
        double diff = 0, sum_lo = 0, sum_hi = 0;
        for (int ch = 0; ch < nc; ++ch) {
            diff += std::pow(at(k + 2)[ch] - at(k - 2)[ch], 2);
            sum_lo += at(k - 2)[ch] * at(k - 2)[ch];
            sum_hi += at(k + 2)[ch] * at(k + 2)[ch];
        }
        const double level = std::sqrt(sum_lo) + std::sqrt(sum_hi);
        if (!in[k - 2 - k0] || !in[k + 2 - k0] || !(level > 0)) continue;
        e.contrast = std::sqrt(diff) / level;
        out.push_back(e);
    }
}

}  // namespace pt
