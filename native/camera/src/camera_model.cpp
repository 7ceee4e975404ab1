#include "camera/camera_model.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/number.hpp"

extern "C" {
#include <mrcal.h>
}

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>

namespace pt {
namespace {

const mrcal_lensmodel_t& as_model(const std::shared_ptr<const void>& p) {
    return *static_cast<const mrcal_lensmodel_t*>(p.get());
}

// mrcal 2.2's parser (Debian 12) reads past the end of its text when a quoted string or a
// '#' comment is still open there: its string class [^"']* and comment class [^\n]* do not
// stop at the NUL that ends the buffer (upstream's now exclude it), so it runs on through
// memory until some quote or newline, and a memcpy of that length crashed (fuzz_cameramodel).
// This refuses exactly those two constructs, tokenised as mrcal does (a string runs from a
// quote to the next ' or ", a comment from '#' to the newline); everything else is mrcal's.
void refuse_what_mrcal_reads_past_the_end(const std::string& text, const std::string& path) {
    int line = 1;
    std::string last_string;  // the key before a ':', for the message
    for (size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (c == '\n') {
            ++line;
        } else if (c == '#') {
            const size_t end = text.find('\n', i);
            if (end == std::string::npos)
                fail(Status::Format, path + ": line " + std::to_string(line) +
                                         ": the last comment has no newline after it (mrcal 2.2's parser would read past the end of the file)");
            i = end - 1;  // the newline is counted by the next pass
        } else if (c == '\'' || c == '"') {
            const size_t end = text.find_first_of("'\"", i + 1);
            const size_t before = text.find_last_not_of(" \t\r\n", i == 0 ? 0 : i - 1);
            const bool value = i > 0 && before != std::string::npos && text[before] == ':';
            if (end == std::string::npos)
                fail(Status::Format, path + ": line " + std::to_string(line) + ": " +
                                         (value ? "the value after '" + last_string + "'" : std::string("a key")) +
                                         ": the string opened with " + c + " is not closed (mrcal 2.2's parser would read past the end of the file)");
            last_string = text.substr(i + 1, end - i - 1);
            line += static_cast<int>(std::count(text.begin() + static_cast<std::ptrdiff_t>(i), text.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
            i = end;
        }
    }
}

}  // namespace

CameraModel::CameraModel(const std::string& lensmodel, std::vector<double> intrinsics, int width, int height)
    : lensmodel_name_(lensmodel), intrinsics_(std::move(intrinsics)), width_(width), height_(height) {
    auto model = std::make_shared<mrcal_lensmodel_t>();
    const ClassicNumbersInThisThread classic;  // a name may hold a number (LENSMODEL_CAHVORE_linearity=0.34)
    if (!mrcal_lensmodel_from_name(model.get(), lensmodel.c_str()))
        fail(Status::InvalidArgument, "lensmodel: '" + lensmodel + "' is not an mrcal lens model name (e.g. LENSMODEL_OPENCV8)");
    const int n = mrcal_lensmodel_num_params(model.get());
    if (static_cast<int>(intrinsics_.size()) != n)
        fail(Status::InvalidArgument, "intrinsics: " + lensmodel + " takes " + std::to_string(n) + " values, got " +
                                          std::to_string(intrinsics_.size()));
    if (width <= 0 || height <= 0) fail(Status::InvalidArgument, "imagersize: width and height must be positive");
    for (double v : intrinsics_)
        if (!std::isfinite(v)) fail(Status::InvalidArgument, "intrinsics: a value is not finite");
    if (mrcal_lensmodel_metadata(model.get()).has_core && (intrinsics_[0] <= 0 || intrinsics_[1] <= 0))
        fail(Status::InvalidArgument, "intrinsics: fx and fy must be positive");
    lensmodel_ = model;
}

CameraModel CameraModel::pinhole_from_fov(int width, int height, double horizontal_fov_deg) {
    require(horizontal_fov_deg > 1 && horizontal_fov_deg < 179, "fov: horizontal field of view must be in (1, 179) degrees");
    const double f = 0.5 * width / std::tan(0.5 * deg2rad(horizontal_fov_deg));
    return CameraModel("LENSMODEL_PINHOLE", {f, f, (width - 1) * 0.5, (height - 1) * 0.5}, width, height);
}

CameraModel CameraModel::load(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in.good()) fail(Status::IO, path + ": cannot open camera model");
    // mrcal's mrcal_read_cameramodel_string takes an int length; models with optimization
    // inputs are megabytes, never this.
    constexpr std::streamoff max_bytes = 256 << 20;
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0 || size > max_bytes) fail(Status::Format, path + ": " + std::to_string(size) + " bytes, more than a .cameramodel's " + std::to_string(max_bytes >> 20) + " MiB");
    in.seekg(0);
    std::string text(static_cast<size_t>(size), '\0');
    if (!in.read(text.data(), size)) fail(Status::IO, path + ": cannot read camera model");
    refuse_what_mrcal_reads_past_the_end(text, path);
    // The text read once and parsed from memory: the file checked is the file parsed.
    const ClassicNumbersInThisThread classic;  // mrcal reads numbers with strtod
    mrcal_cameramodel_t* m = mrcal_read_cameramodel_string(text.c_str(), static_cast<int>(text.size()));
    if (!m) fail(Status::Format, path + ": not a valid mrcal .cameramodel (mrcal's parser refused it; see its message on stderr)");
    char name[256];
    if (!mrcal_lensmodel_name(name, sizeof name, &m->lensmodel)) {
        mrcal_free_cameramodel(&m);
        fail(Status::Format, path + ": lensmodel has no name mrcal knows");
    }
    const int n = mrcal_lensmodel_num_params(&m->lensmodel);
    std::vector<double> intrinsics(m->intrinsics, m->intrinsics + n);
    const int w = static_cast<int>(m->imagersize[0]), h = static_cast<int>(m->imagersize[1]);
    mrcal_free_cameramodel(&m);
    try {
        return CameraModel(name, intrinsics, w, h);
    } catch (const Error& e) {
        fail(Status::Format, path + ": " + e.what());
    }
}

void CameraModel::save(const std::string& path) const {
    // mrcal 2.2's writer prints 6 decimals, which loses small distortion terms; this writes
    // the same format (mrcal's parser reads it back, tested) with round-trip precision.
    write_atomically(path, [&](const std::string& file) {
        std::FILE* f = std::fopen(file.c_str(), "w");
        if (!f) fail(Status::IO, path + ": cannot write camera model");
        std::fprintf(f, "# written by ProbeTool %s\n{\n    'lensmodel':  '%s',\n", "0.1", lensmodel_name_.c_str());
        std::fprintf(f, "    # intrinsics are fx,fy,cx,cy,distortion0,distortion1,....\n    'intrinsics': [");
        for (size_t i = 0; i < intrinsics_.size(); ++i) std::fprintf(f, "%s%s", i ? ", " : " ", format_number(intrinsics_[i]).c_str());
        std::fprintf(f, " ],\n    'imagersize': [ %d, %d ],\n    'extrinsics': [ 0, 0, 0, 0, 0, 0 ],\n}\n", width_, height_);
        const bool ok = std::ferror(f) == 0;
        if (std::fclose(f) != 0 || !ok) fail(Status::IO, path + ": write failed");
    });
}

void CameraModel::project(const Vec3* points, size_t n, cv::Point2d* pixels) const {
    static_assert(sizeof(Vec3) == sizeof(mrcal_point3_t) && sizeof(cv::Point2d) == sizeof(mrcal_point2_t), "layouts");
    if (n == 0) return;
    if (!mrcal_project(reinterpret_cast<mrcal_point2_t*>(pixels), nullptr, nullptr,
                       reinterpret_cast<const mrcal_point3_t*>(points), static_cast<int>(n), &as_model(lensmodel_),
                       intrinsics_.data()))
        fail(Status::Internal, "mrcal_project failed for " + lensmodel_name_);
}

cv::Point2d CameraModel::project(const Vec3& p) const {
    cv::Point2d q;
    project(&p, 1, &q);
    return q;
}

void CameraModel::unproject(const cv::Point2d* pixels, size_t n, Vec3* rays) const {
    if (n == 0) return;
    if (!mrcal_unproject(reinterpret_cast<mrcal_point3_t*>(rays), reinterpret_cast<const mrcal_point2_t*>(pixels),
                         static_cast<int>(n), &as_model(lensmodel_), intrinsics_.data()))
        fail(Status::Internal, "mrcal_unproject failed for " + lensmodel_name_);
    for (size_t i = 0; i < n; ++i) rays[i] = normalized(rays[i]);
}

Vec3 CameraModel::unproject(const cv::Point2d& q) const {
    Vec3 v;
    unproject(&q, 1, &v);
    return v;
}

RayGrid::RayGrid(const CameraModel& camera, int step_px) : step_(step_px), origin_(-2.0 * step_px) {
    require(step_px >= 1, "RayGrid: step must be >= 1");
    cols_ = static_cast<int>(std::ceil((camera.width() - origin_ * 2) / step_)) + 2;
    rows_ = static_cast<int>(std::ceil((camera.height() - origin_ * 2) / step_)) + 2;
    std::vector<cv::Point2d> q(static_cast<size_t>(cols_) * rows_);
    for (int r = 0; r < rows_; ++r)
        for (int c = 0; c < cols_; ++c) q[r * cols_ + c] = {origin_ + c * step_, origin_ + r * step_};
    std::vector<Vec3> v(q.size());
    camera.unproject(q.data(), q.size(), v.data());
    rays_.assign(v.begin(), v.end());
}

Vec3 RayGrid::ray(double x, double y) const {
    const double gx = std::clamp((x - origin_) / step_, 0.0, cols_ - 1.001);
    const double gy = std::clamp((y - origin_) / step_, 0.0, rows_ - 1.001);
    const int c = static_cast<int>(gx), r = static_cast<int>(gy);
    const float fx = static_cast<float>(gx - c), fy = static_cast<float>(gy - r);
    const cv::Vec3f* a = &rays_[r * cols_ + c];
    const cv::Vec3f* b = a + cols_;
    const cv::Vec3f v = (a[0] * (1 - fx) + a[1] * fx) * (1 - fy) + (b[0] * (1 - fx) + b[1] * fx) * fy;
    return normalized(Vec3(v[0], v[1], v[2]));
}

}  // namespace pt
