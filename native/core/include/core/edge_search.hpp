#pragma once
// Sub-pixel edges along a line, in linear values: the response is inverted per 8-bit code
// before interpolating (docs/conventions.md: an antialiased edge filmed through a gamma curve has its
// 50% code away from the geometric edge - toward the dark side by ~0.2 px for sRGB - while
// the gradient maximum of the linear values is on it).
#include "core/response.hpp"

#include <opencv2/core.hpp>
#include <array>
#include <vector>

namespace pt {

// Bilinear samples of an 8-bit frame (1, 3 or 4 channels; alpha ignored) in linear values.
class LinearImage {
public:
    LinearImage(const cv::Mat& frame_u8, const Response& response);
    int channels() const { return channels_; }
    bool inside(double x, double y) const { return x >= 0 && y >= 0 && x <= max_x_ && y <= max_y_; }
    // channels() values at (x, y), which must be inside().
    void sample(double x, double y, double* out) const;

private:
    cv::Mat frame_;
    int channels_;
    double max_x_, max_y_;
    std::array<float, 256> lut_;
};

// The colour at p + n s (3 values, the unused ones 0), summed over three parallel lines
// (tangential offsets -1, 0, +1 px) against noise: the profiles the edge searches below read.
// False when a sample leaves the image.
bool profile_sample(const LinearImage& image, const cv::Point2d& p, const cv::Point2d& n, double s, double* v);

// Sub-pixel offset (within +-0.5) of a sampled maximum b from the parabola through it and its
// neighbours a, c; 0 when they do not bracket a maximum.
double parabola_offset(double a, double b, double c);

enum class EdgePick {
    Strongest,  // the largest gradient in the window
    Outermost,  // the farthest along +normal of the local maxima reaching 1/3 of the largest
};

struct EdgeHit {
    double offset = 0;    // along the normal from the start point, pixels
    double strength = 0;  // norm of the colour gradient there (linear units per 2 px, x3 lines)
};

// The edge crossed by p + s n, |s| <= range (n unit): maximum of the colour gradient's norm
// on three parallel profiles (tangential offsets -1, 0, +1 px) averaged against noise,
// refined by a parabola. False if the window leaves the image or holds no interior maximum.
bool find_edge(const LinearImage& image, const cv::Point2d& p, const cv::Point2d& n, double range, EdgePick pick,
               EdgeHit& hit);

struct EdgeCandidate {
    double offset = 0;    // along the normal from the start point, pixels (sub-pixel)
    double strength = 0;  // norm of the colour gradient there, as EdgeHit::strength
    // Polarity-free relative step: |L(+2 px) - L(-2 px)| / (|L(+2 px)| + |L(-2 px)|) over the
    // colour vectors, 0..1; the same for a faint step on a bright or on a dark background.
    double contrast = 0;
};

// Every edge crossed by p + s n, from <= s <= to (n unit): the local maxima of the colour
// gradient's norm on the same three averaged profiles as find_edge, each refined by a
// parabola, in increasing s. The part of the line outside the image is skipped. With
// `gradients`, the gradient norms along the line are appended (a noise level for the caller).
void find_edge_candidates(const LinearImage& image, const cv::Point2d& p, const cv::Point2d& n, double from, double to,
                          std::vector<EdgeCandidate>& out, std::vector<double>* gradients = nullptr);

}  // namespace pt
