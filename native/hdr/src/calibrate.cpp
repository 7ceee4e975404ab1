// Debevec and Malik (SIGGRAPH 1997): ln f^-1(Z_ij) = ln E_i + ln(t_j g_j), solved for the
// curve g (256 values per channel) and the sample irradiances E_i in the least-squares sense
// with a hat weight and a second-difference smoothness term. The E_i appear in few equations
// each, so they are eliminated (Schur complement) and a 256 x 256 system remains.
#include "hdr/hdr.hpp"
#include "core/error.hpp"

#include <cmath>
#include <random>

namespace pt {
namespace {

void check_bracket(const std::vector<Exposure>& bracket, size_t min_frames) {
    require(bracket.size() >= min_frames, "bracket: needs at least " + std::to_string(min_frames) + " exposures, got " +
                                              std::to_string(bracket.size()));
    for (size_t j = 0; j < bracket.size(); ++j) {
        const Exposure& e = bracket[j];
        const std::string at = "bracket[" + std::to_string(j) + "]";
        require(e.frame.type() == CV_8UC3, at + ".frame: must be 8-bit RGB");
        require(e.frame.size() == bracket[0].frame.size(), at + ".frame: size differs from the first frame's");
        require(e.exposure_s > 0 && std::isfinite(e.exposure_s), at + ".exposure_s: must be > 0");
        require(e.gain > 0 && std::isfinite(e.gain), at + ".gain: must be > 0");
    }
}

// Pixels spread over the code range of every frame: for each frame and each code bin, a few
// random pixels of that bin whose 3x3 neighbourhood is smooth (so noise, not edges, dominates);
// a bin with too few smooth pixels takes its least busy ones, so the whole range is covered.
std::vector<cv::Point> select_samples(const std::vector<Exposure>& bracket, int channel, const CalibrationOptions& o) {
    const cv::Size size = bracket[0].frame.size();
    std::mt19937_64 rng(o.seed * 977 + static_cast<uint64_t>(channel));
    std::vector<cv::Point> picked;
    std::vector<std::vector<std::pair<int, cv::Point>>> bins(o.bins);  // (3x3 range, pixel)
    const int stride = std::max(1, static_cast<int>(std::sqrt(size.area() / 40000.0)));  // ~40k candidates
    for (const Exposure& e : bracket) {
        for (auto& b : bins) b.clear();
        for (int y = 1; y + 1 < size.height; y += stride)
            for (int x = 1; x + 1 < size.width; x += stride) {
                // Judged on the 8 neighbours only: choosing by the pixel's own noisy code
                // would bias the equations that pixel gives.
                int lo = 255, hi = 0, sum = 0;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        if (dx == 0 && dy == 0) continue;
                        const int z = e.frame.at<cv::Vec3b>(y + dy, x + dx)[channel];
                        lo = std::min(lo, z), hi = std::max(hi, z), sum += z;
                    }
                bins[std::min(o.bins - 1, (sum / 8) * o.bins / 256)].push_back({std::max(hi - lo, o.max_local_contrast), {x, y}});
            }
        for (auto& b : bins) {
            std::shuffle(b.begin(), b.end(), rng);
            std::stable_sort(b.begin(), b.end(), [](const auto& p, const auto& q) { return p.first < q.first; });
            for (int k = 0; k < std::min<int>(o.samples_per_bin, static_cast<int>(b.size())); ++k) picked.push_back(b[k].second);
        }
    }
    std::sort(picked.begin(), picked.end(), [](const cv::Point& a, const cv::Point& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
    picked.erase(std::unique(picked.begin(), picked.end()), picked.end());
    return picked;
}

}  // namespace

Response calibrate_response(const std::vector<Exposure>& bracket, const CalibrationOptions& o, CalibrationReport* report) {
    check_bracket(bracket, 2);
    require(o.smoothness > 0, "smoothness: must be > 0");
    require(o.bins >= 4 && o.bins <= 256, "bins: must be 4..256");
    require(o.samples_per_bin >= 1, "samples_per_bin: must be >= 1");
    const int P = static_cast<int>(bracket.size());
    std::vector<double> log_t(P);
    for (int j = 0; j < P; ++j) log_t[j] = std::log(bracket[j].exposure_s * bracket[j].gain);
    auto w = [](int z) { return static_cast<double>(hat_weight(z, 0, 255)); };

    Response out;
    out.kind = Response::Kind::Table;
    for (int c = 0; c < 3; ++c) {
        const std::vector<cv::Point> samples = select_samples(bracket, c, o);
        // Normal equations of the curve after eliminating each sample's ln E_i.
        cv::Mat H(256, 256, CV_64F, cv::Scalar(0)), b(256, 1, CV_64F, cv::Scalar(0));
        double* Hd = H.ptr<double>();
        std::vector<int> z(P);
        std::vector<double> W(P);
        int used = 0;
        for (const cv::Point& p : samples) {
            double s = 0, sl = 0;
            for (int j = 0; j < P; ++j) {
                z[j] = bracket[j].frame.at<cv::Vec3b>(p)[c];
                W[j] = w(z[j]) * w(z[j]);
                s += W[j], sl += W[j] * log_t[j];
            }
            if (s <= 0) continue;  // clipped or black in every frame: says nothing about g
            ++used;
            // sum_j W_j (g(z_j) - e - l_j)^2 with e at its optimum (sum W (g - l)) / s.
            for (int j = 0; j < P; ++j) {
                if (W[j] == 0) continue;
                Hd[z[j] * 256 + z[j]] += W[j];
                b.at<double>(z[j]) += W[j] * (log_t[j] - sl / s);
                for (int k = 0; k < P; ++k) Hd[z[j] * 256 + z[k]] -= W[j] * W[k] / s;
            }
        }
        require(used >= 16, "bracket: too few usable sample pixels in channel " + std::to_string(c) +
                                " (every pixel clipped or black in all frames?)");
        // Smoothness: lambda w(z)^2 (g(z-1) - 2 g(z) + g(z+1))^2, with lambda scaled by the
        // number of equations per code, so `smoothness` weighs it against the data alike for
        // any bracket.
        const double lambda = o.smoothness * used * P / 256.0;
        for (int zz = 1; zz < 255; ++zz) {
            const double k = lambda * std::pow(w(zz) + 1, 2);
            const int idx[3] = {zz - 1, zz, zz + 1};
            const double d[3] = {1, -2, 1};
            for (int a = 0; a < 3; ++a)
                for (int e = 0; e < 3; ++e) Hd[idx[a] * 256 + idx[e]] += k * d[a] * d[e];
        }
        // Gauge: the curve is defined up to a constant; pin g(128) = 0, renormalise below.
        Hd[128 * 256 + 128] += 1.0;
        cv::Mat g;
        if (!cv::solve(H, b, g, cv::DECOMP_CHOLESKY)) cv::solve(H, b, g, cv::DECOMP_SVD);

        // Full scale: code 255 reads 1. The curve must rise with the code.
        const double g255 = g.at<double>(255);
        auto& t = out.table[c];
        for (int zz = 0; zz < 256; ++zz) t[zz] = static_cast<float>(std::exp(g.at<double>(zz) - g255));
        for (int zz = 1; zz < 256; ++zz) t[zz] = std::max(t[zz], std::nextafter(t[zz - 1], 2.0f));
        for (int zz = 0; zz < 256; ++zz)
            if (!std::isfinite(t[zz])) fail(Status::Internal, "calibrate_response: the solve gave a non-finite curve");

        if (report) {
            report->samples[c] = used;
            double sw = 0, se = 0;
            for (const cv::Point& p : samples) {
                double s = 0, sl = 0;
                for (int j = 0; j < P; ++j) {
                    z[j] = bracket[j].frame.at<cv::Vec3b>(p)[c];
                    W[j] = w(z[j]) * w(z[j]);
                    s += W[j], sl += W[j] * (g.at<double>(z[j]) - log_t[j]);
                }
                if (s <= 0) continue;
                for (int j = 0; j < P; ++j) {
                    const double r = g.at<double>(z[j]) - log_t[j] - sl / s;
                    sw += W[j], se += W[j] * r * r;
                }
            }
            report->rms_log_residual[c] = sw > 0 ? std::sqrt(se / sw) : 0;
        }
    }
    return out;
}

}  // namespace pt
