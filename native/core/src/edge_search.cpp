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

bool find_edge(const LinearImage& img, const cv::Point2d& p, const cv::Point2d& n, double range, EdgePick pick, EdgeHit& hit) {
    const int half = static_cast<int>(std::ceil(range)) + 1, len = 2 * half + 1, nc = img.channels();
    const cv::Point2d t(-n.y, n.x);
    double prof[64 * 3];
    if (len > 64) fail(Status::InvalidArgument, "find_edge: range must be < 30 px");
    for (int k = 0; k < len; ++k) {
        double* v = &prof[k * 3];
        v[0] = v[1] = v[2] = 0;
        for (int o = -1; o <= 1; ++o) {
            const cv::Point2d q = p + n * (k - half) + t * o;
            if (!img.inside(q.x, q.y)) return false;
            double s[3];
            img.sample(q.x, q.y, s);
            for (int c = 0; c < nc; ++c) v[c] += s[c];
        }
    }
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
    const double a = grad[best - 1], b = grad[best], c = grad[best + 1];
    const double den = a - 2 * b + c;
    hit.offset = best - half + (den < 0 ? std::clamp(0.5 * (a - c) / den, -0.5, 0.5) : 0.0);
    hit.strength = b;
    return true;
}

}  // namespace pt
