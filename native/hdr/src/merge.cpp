// Merging a bracket into linear radiance: in image space (static camera) and in the world
// map's direction space (each frame unwrapped at its own pose, so motion does not ghost).
#include "hdr/hdr.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "unwrap/unwrap.hpp"

#include <algorithm>
#include <cmath>

namespace pt {
namespace {

void check(const std::vector<Exposure>& bracket, const MergeOptions& o, bool same_size = true) {
    require(!bracket.empty(), "bracket: empty");
    require(o.low_code >= 0 && o.high_code <= 255 && o.low_code + 2 < o.high_code, "merge: need 0 <= low_code < high_code - 2 <= 253");
    for (size_t j = 0; j < bracket.size(); ++j) {
        const std::string at = "bracket[" + std::to_string(j) + "]";
        require(bracket[j].frame.type() == CV_8UC3, at + ".frame: must be 8-bit RGB");
        require(!same_size || bracket[j].frame.size() == bracket[0].frame.size(), at + ".frame: size differs from the first frame's");
        require(bracket[j].exposure_s > 0 && std::isfinite(bracket[j].exposure_s), at + ".exposure_s: must be > 0");
        require(bracket[j].gain > 0 && std::isfinite(bracket[j].gain), at + ".gain: must be > 0");
        require(bracket[j].linear16.empty() || (bracket[j].linear16.type() == CV_16UC3 && bracket[j].linear16.size() == bracket[j].frame.size()),
                at + ".linear16: must be 16-bit RGB of the frame's size");
    }
}

}  // namespace

MergeResult merge_image(const std::vector<Exposure>& bracket, const Response& response, const MergeOptions& o) {
    check(bracket, o);
    const int P = static_cast<int>(bracket.size());
    // Per frame and channel: radiance of each code; one weight table for all.
    std::vector<std::array<std::array<float, 256>, 3>> value(P);
    for (int j = 0; j < P; ++j)
        for (int c = 0; c < 3; ++c) {
            value[j][c] = response.inverse_lut(c);
            const float k = static_cast<float>(1.0 / (bracket[j].exposure_s * bracket[j].gain));
            for (float& v : value[j][c]) v *= k;
        }
    // Per frame: the hat, times the exposure when asked (a longer exposure collects more light,
    // so its radiance estimate is less noisy: weight ~ t g is the shot-noise optimum).
    std::vector<std::array<float, 256>> weight(P);
    for (int j = 0; j < P; ++j)
        for (int z = 0; z < 256; ++z)
            weight[j][z] = hat_weight(z, o.low_code, o.high_code) *
                           static_cast<float>(o.exposure_weighting ? bracket[j].exposure_s * bracket[j].gain : 1.0);
    // Which frame is the shortest (the clipped bound) and the longest (the near-black value).
    int shortest = 0, longest = 0;
    for (int j = 1; j < P; ++j) {
        const double k = bracket[j].exposure_s * bracket[j].gain;
        if (k < bracket[shortest].exposure_s * bracket[shortest].gain) shortest = j;
        if (k > bracket[longest].exposure_s * bracket[longest].gain) longest = j;
    }
    const cv::Size size = bracket[0].frame.size();
    MergeResult r{cv::Mat(size, CV_32FC3), cv::Mat(size, CV_8UC1), cv::Mat(size, CV_32FC3)};
    parallel_for(size.height, o.threads, [&](int y0, int y1) {
        std::vector<const cv::Vec3b*> rows(P);
        for (int y = y0; y < y1; ++y) {
            for (int j = 0; j < P; ++j) rows[j] = bracket[j].frame.ptr<cv::Vec3b>(y);
            cv::Vec3f* out = r.radiance.ptr<cv::Vec3f>(y);
            cv::Vec3f* wout = r.weight.ptr<cv::Vec3f>(y);
            uint8_t* clip = r.clipped.ptr<uint8_t>(y);
            for (int x = 0; x < size.width; ++x) {
                uint8_t bits = 0;
                for (int c = 0; c < 3; ++c) {
                    float sw = 0, sv = 0;
                    for (int j = 0; j < P; ++j) {
                        const uint8_t z = rows[j][x][c];
                        sw += weight[j][z];
                        sv += weight[j][z] * value[j][c][z];
                    }
                    if (sw > 0) {
                        out[x][c] = sv / sw;
                    } else {
                        const uint8_t zs = rows[shortest][x][c];
                        if (zs >= o.high_code) {
                            bits |= static_cast<uint8_t>(1u << c);
                            out[x][c] = value[shortest][c][zs];  // at least this bright
                        } else {
                            out[x][c] = value[longest][c][rows[longest][x][c]];  // black: the best guess
                        }
                    }
                    wout[x][c] = sw;
                }
                clip[x] = bits;
            }
        }
    });
    return r;
}

DirectionMergeResult merge_directions(const std::vector<Exposure>& bracket, const std::vector<Pose>& poses,
                                      const CameraModel& camera, const Rig& rig, const Response& response,
                                      const DirectionMergeOptions& o) {
    check(bracket, o.merge);
    return merge_directions(bracket, poses, std::vector<CameraModel>(bracket.size(), camera), rig, response, o);
}

DirectionMergeResult merge_directions(const std::vector<Exposure>& bracket, const std::vector<Pose>& poses,
                                      const std::vector<CameraModel>& cameras, const Rig& rig, const Response& response,
                                      const DirectionMergeOptions& o) {
    check(bracket, o.merge, false);
    require(poses.size() == bracket.size(), "poses: " + std::to_string(poses.size()) + " poses for " +
                                                std::to_string(bracket.size()) + " frames");
    require(cameras.size() == bracket.size(), "cameras: " + std::to_string(cameras.size()) + " cameras for " +
                                                  std::to_string(bracket.size()) + " frames");
    const int H = o.env_height, W = 2 * H;
    cv::Mat sum(H, W, CV_32FC3, cv::Scalar::all(0)), wsum(H, W, CV_32FC3, cv::Scalar::all(0));
    cv::Mat bound(H, W, CV_32FC3, cv::Scalar::all(0)), clipped_seen(H, W, CV_8UC1, cv::Scalar(0));
    // The same merge channel by channel (a channel is excluded only where it clipped itself): the
    // fallback for a texel no frame measured unclipped in all channels (a sun clipped in red in
    // even the shortest frame keeps its green and blue rather than becoming a bound).
    cv::Mat sum_ch(H, W, CV_32FC3, cv::Scalar::all(0)), wsum_ch(H, W, CV_32FC3, cv::Scalar::all(0));
    DirectionMergeResult r{cv::Mat(H, W, CV_32FC3, cv::Scalar::all(0)), cv::Mat(H, W, CV_32F, cv::Scalar(0)),
                           cv::Mat(H, W, CV_8UC1, cv::Scalar(0))};
    const MergeOptions& m = o.merge;
    // Every frame first: a texel's brightest tap in any frame tells the longer ones where they
    // clipped (clipped_sample).
    std::vector<UnwrapResult> unwrapped;
    cv::Mat brightest(H, W, CV_32F, cv::Scalar(0));
    for (size_t j = 0; j < bracket.size(); ++j) {
        UnwrapOptions u;
        u.env_height = H;
        u.response = response;
        u.exposure_s = bracket[j].exposure_s;
        u.gain = bracket[j].gain;
        u.min_cos_incidence = o.min_cos_incidence;
        u.threads = m.threads;
        u.want_codes = true;
        unwrapped.push_back(bracket[j].linear16.empty() ? unwrap(bracket[j].frame, cameras[j], rig, poses[j], u)
                                                        : unwrap_linear16(bracket[j].linear16, bracket[j].frame, cameras[j], rig, poses[j], u));
        const UnwrapResult& f = unwrapped.back();
        for (int v = 0; v < H; ++v)
            for (int x = 0; x < W; ++x) {
                float& b = brightest.at<float>(v, x);
                b = std::max(b, clip_evidence(f.code_max.at<cv::Vec3b>(v, x), f.tap_max.at<float>(v, x)));
            }
    }
    for (size_t j = 0; j < bracket.size(); ++j) {
        const UnwrapResult& f = unwrapped[j];
        const float tw = static_cast<float>(m.exposure_weighting ? bracket[j].exposure_s * bracket[j].gain : 1.0);
        for (int v = 0; v < H; ++v) {
            const float* conf = f.confidence.ptr<float>(v);
            const cv::Vec3f* env = f.env.ptr<cv::Vec3f>(v);
            const cv::Vec3b* lo = f.code_min.ptr<cv::Vec3b>(v);
            const cv::Vec3b* hi = f.code_max.ptr<cv::Vec3b>(v);
            const float* top = brightest.ptr<float>(v);
            cv::Vec3f* s = sum.ptr<cv::Vec3f>(v);
            cv::Vec3f* ws = wsum.ptr<cv::Vec3f>(v);
            cv::Vec3f* s_ch = sum_ch.ptr<cv::Vec3f>(v);
            cv::Vec3f* ws_ch = wsum_ch.ptr<cv::Vec3f>(v);
            cv::Vec3f* b = bound.ptr<cv::Vec3f>(v);
            uint8_t* seen = clipped_seen.ptr<uint8_t>(v);
            float* best = r.confidence.ptr<float>(v);
            for (int x = 0; x < W; ++x) {
                if (conf[x] <= 0) continue;
                best[x] = std::max(best[x], conf[x]);
                const bool clipped = clipped_sample(hi[x], m.high_code, top[x], f.full_scale_radiance);
                for (int c = 0; c < 3; ++c) {
                    // The channel's own weight (0 where it clipped itself; a black tap excludes it too, unless beside
                    // a bright tap: sample_weight); a clipped sample leaves a bound in every channel.
                    const float w_ch = sample_weight(lo[x][c], hi[x][c], m.low_code, m.high_code, kDimCode) * tw;
                    const float w = clipped ? 0.0f : w_ch;
                    if (w > 0) {
                        s[x][c] += conf[x] * w * env[x][c];
                        ws[x][c] += conf[x] * w;
                    } else if (clipped) {
                        seen[x] |= static_cast<uint8_t>(1u << c);
                        b[x][c] = std::max(b[x][c], env[x][c]);  // clipped taps read low: a bound
                    }
                    if (w_ch > 0) {
                        s_ch[x][c] += conf[x] * w_ch * env[x][c];
                        ws_ch[x][c] += conf[x] * w_ch;
                    }
                }
            }
        }
    }
    for (int v = 0; v < H; ++v)
        for (int x = 0; x < W; ++x) {
            const cv::Vec3f& s = sum.at<cv::Vec3f>(v, x);
            const cv::Vec3f& ws = wsum.at<cv::Vec3f>(v, x);
            cv::Vec3f& e = r.env.at<cv::Vec3f>(v, x);
            uint8_t bits = 0;
            const cv::Vec3f& s_ch = sum_ch.at<cv::Vec3f>(v, x);
            const cv::Vec3f& ws_ch = wsum_ch.at<cv::Vec3f>(v, x);
            for (int c = 0; c < 3; ++c) {
                if (ws[c] > 0) e[c] = s[c] / ws[c];
                else if (ws_ch[c] > 0)  // measured only where another channel clipped: never below the bound
                    e[c] = std::max(s_ch[c] / ws_ch[c], bound.at<cv::Vec3f>(v, x)[c]);
                else if (clipped_seen.at<uint8_t>(v, x) & (1u << c)) {
                    e[c] = bound.at<cv::Vec3f>(v, x)[c];
                    bits |= static_cast<uint8_t>(1u << c);
                }
            }
            r.clipped.at<uint8_t>(v, x) = bits;
        }
    return r;
}

MergeStatistics merge_statistics(const std::vector<Exposure>& bracket, const MergeResult& merged) {
    require(!bracket.empty(), "merge_statistics: empty bracket");
    MergeStatistics out;
    out.frame_count = static_cast<int>(bracket.size());
    out.min_exposure_s = out.max_exposure_s = bracket[0].exposure_s;
    for (const Exposure& e : bracket) {
        out.min_exposure_s = std::min(out.min_exposure_s, e.exposure_s);
        out.max_exposure_s = std::max(out.max_exposure_s, e.exposure_s);
    }
    out.clipped_pixels = cv::countNonZero(merged.clipped);
    cv::Mat channel;
    cv::extractChannel(merged.weight, channel, 0);
    cv::Mat none = (channel <= 0);
    for (int c = 1; c < 3; ++c) {
        cv::extractChannel(merged.weight, channel, c);
        none |= (channel <= 0);
    }
    none &= (merged.clipped == 0);
    out.unmeasured_pixels = cv::countNonZero(none);
    cv::minMaxLoc(merged.radiance.reshape(1), nullptr, &out.max_radiance);
    return out;
}

}  // namespace pt
