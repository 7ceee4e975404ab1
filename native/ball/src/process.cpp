// The `probetool ball` job: photos -> fitted balls -> per-exposure unwrap in W -> merge in
// direction space -> optional second side -> outputs (ball.hpp).
#include "ball/ball.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/number.hpp"
#include "core/rig.hpp"
#include "hdr/hdr.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"
#include "lighting/lighting_json.hpp"
#include "lighting/lights.hpp"
#include "lighting/sh.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

namespace pt {
namespace {

namespace fs = std::filesystem;

// The far camera: a virtual pinhole that sees the ball at this angular radius (~10^4 radii
// away). The mapping's difference from the orthographic limit is of the order of this angle
// (0.006 deg), far below a texel.
constexpr double kFarAngularRadius = 1e-4;
// The virtual rig's sphere: any radius gives the same map (only the angular radius counts).
constexpr double kVirtualRadius = 0.05;
// What the alignment of two sets masks in each (occluder_mask), in ball radii on the image:
// the photographer and camera mirrored around the centre, a stand or hand below it.
// Two groups of one --images are two views when their maps are turned by more than this.
constexpr double kMinViewTurnDeg = 15;
constexpr double kPhotographerRadii = 0.3, kStandTopRadii = 0.6, kStandHalfWidthRadii = 0.3;
// The alignment uses only directions above this height (W's z): the sky and the far world.
constexpr double kHorizonZ = 0.05;

std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

struct Image {
    BallPhoto photo;
    int set = 0;
    std::optional<CameraModel> camera;  // real or virtual (far camera), once the ball is found
    bool real_camera = false;
    Pose pose;           // virtual rig in W
    BallImageReport report;
};

CameraModel far_camera(const BallFit& fit, int width, int height) {
    const double f = fit.radius_px / std::tan(kFarAngularRadius);
    return CameraModel("LENSMODEL_PINHOLE", {f, f, fit.centre_px.x, fit.centre_px.y}, width, height);
}

// The camera that took `p`, if anything says: --camera, --fov-deg, or EXIF's focal length.
std::optional<CameraModel> camera_for(const BallPhoto& p, const BallOptions& o, const std::optional<CameraModel>& model,
                                      std::string& source) {
    const int W = p.rgb8.cols, H = p.rgb8.rows;
    if (model) {
        if (model->width() != W || model->height() != H)
            fail(Status::InvalidArgument, p.file + ": " + std::to_string(W) + "x" + std::to_string(H) + " but --camera " +
                                              o.camera_path + " is " + std::to_string(model->width()) + "x" +
                                              std::to_string(model->height()) + " (a crop needs --fov-deg or no camera)");
        source = "camera model";
        return model;
    }
    if (o.fov_deg > 0) {
        source = "fov " + std::to_string(o.fov_deg).substr(0, 5) + " deg";
        return CameraModel::pinhole_from_fov(W, H, o.fov_deg);
    }
    if (p.focal_mm > 0 && p.sensor_width_mm > 0) {
        const double f = p.focal_mm * W / p.sensor_width_mm;
        source = "exif focal length and sensor size";
        return CameraModel("LENSMODEL_PINHOLE", {f, f, 0.5 * (W - 1), 0.5 * (H - 1)}, W, H);
    }
    if (p.focal_35mm > 0) {
        // The 35 mm equivalent matches the full frame's diagonal (43.27 mm).
        const double f = std::hypot(W, H) * p.focal_35mm / 43.2666;
        source = "exif 35mm focal";
        return CameraModel("LENSMODEL_PINHOLE", {f, f, 0.5 * (W - 1), 0.5 * (H - 1)}, W, H);
    }
    source = "far camera";
    return std::nullopt;
}

// Exposure normalisation across a bracket: t seconds, gain ISO/ISO0 x (N0/N)^2 from EXIF
// relative to the first image that carries ISO and f-number.
void set_exposures(std::vector<Image>& images, const BallOptions& o) {
    if (!o.exposures_s.empty())
        require(o.exposures_s.size() == images.size(),
                "--exposure-s: " + std::to_string(o.exposures_s.size()) + " values for " + std::to_string(images.size()) + " images");
    double iso0 = 0, n0 = 0;
    for (const Image& im : images)
        if (im.photo.iso > 0 && im.photo.f_number > 0) {
            iso0 = im.photo.iso;
            n0 = im.photo.f_number;
            break;
        }
    for (size_t i = 0; i < images.size(); ++i) {
        BallImageReport& r = images[i].report;
        const BallPhoto& p = images[i].photo;
        if (!o.exposures_s.empty()) {
            require(o.exposures_s[i] > 0 && std::isfinite(o.exposures_s[i]), "--exposure-s: value " + std::to_string(i + 1) + " must be > 0");
            r.exposure_s = o.exposures_s[i];
            r.exposure_source = "--exposure-s";
        } else if (p.exposure_s > 0) {
            r.exposure_s = p.exposure_s;
            r.exposure_source = "exif";
            if (iso0 > 0 && p.iso > 0 && p.f_number > 0) r.gain = (p.iso / iso0) * (n0 / p.f_number) * (n0 / p.f_number);
        } else if (images.size() == 1) {
            r.exposure_s = 1;
            r.exposure_source = "assumed 1 s";
        } else {
            fail(Status::InvalidArgument, p.file + ": carries no exposure time (EXIF ExposureTime); give --exposure-s T1,T2,...");
        }
    }
}

// The ball's pixels of each exposure resampled onto one disc (nearest codes, no
// interpolation before linearising), outside the ball code 0 (weight 0 in the recovery).
Response recover_response(const std::vector<Image>& images, const std::vector<size_t>& used) {
    const int N = 256;
    std::vector<Exposure> discs;
    for (size_t k : used) {
        const Image& im = images[k];
        cv::Mat mx(N, N, CV_32F), my(N, N, CV_32F);
        for (int y = 0; y < N; ++y)
            for (int x = 0; x < N; ++x) {
                const double u = (x + 0.5) / N * 2 - 1, v = (y + 0.5) / N * 2 - 1;
                const bool in = u * u + v * v < 0.9 * 0.9;
                mx.at<float>(y, x) = in ? static_cast<float>(im.report.fit.centre_px.x + u * im.report.fit.radius_px) : -10.f;
                my.at<float>(y, x) = in ? static_cast<float>(im.report.fit.centre_px.y + v * im.report.fit.radius_px) : -10.f;
            }
        Exposure e;
        cv::remap(im.photo.rgb8, e.frame, mx, my, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar::all(0));
        e.exposure_s = im.report.exposure_s;
        e.gain = im.report.gain;
        discs.push_back(e);
    }
    return calibrate_response(discs);
}

Response parse_response(const std::string& s, bool& recover) {
    recover = false;
    Response r;
    const std::string l = lower(s);
    if (l == "srgb") r.kind = Response::Kind::Srgb;
    else if (l == "linear") r.kind = Response::Kind::Linear;
    else if (l.rfind("gamma:", 0) == 0) {
        r.kind = Response::Kind::Gamma;
        const auto gamma = parse_number(l.substr(6));
        if (!gamma) fail(Status::InvalidArgument, "--response: " + s + " is not gamma:G with a number G");
        r.gamma = *gamma;
        require(r.gamma > 0.1 && r.gamma < 10, "--response: gamma must be in (0.1, 10)");
    } else if (l == "recover") recover = true;
    else r = load_response(s);
    return r;
}

struct SetMap {
    DirectionMergeResult merged;
    std::vector<Exposure> bracket;
};

SetMap merge_set(std::vector<Image>& images, int set, const Response& response, const BallOptions& o) {
    Rig rig;
    rig.sphere_center_m = Vec3(0, 0, 0);
    rig.sphere_radius_m = kVirtualRadius;
    rig.sphere_reflectance = Vec3(o.reflectance, o.reflectance, o.reflectance);
    rig.sphere_fresnel = 0;
    SetMap m;
    std::vector<Pose> poses;
    std::vector<CameraModel> cameras;
    for (Image& im : images) {
        if (im.set != set || !im.report.used) continue;
        m.bracket.push_back({im.photo.rgb8, im.report.exposure_s, im.report.gain, im.photo.linear16});
        poses.push_back(im.pose);
        cameras.push_back(*im.camera);
    }
    DirectionMergeOptions d;
    d.env_height = o.env_height;
    d.min_cos_incidence = o.min_cos_incidence;
    d.merge.threads = o.threads;
    m.merged = merge_directions(m.bracket, poses, cameras, rig, response, d);
    return m;
}

float luminance(const cv::Vec3f& c) { return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]; }

Mat3 rotation_xyz(double ax, double ay, double az) {
    cv::Matx33d R;
    const auto rot = [](const Vec3& v) {
        cv::Matx33d M;
        cv::Rodrigues(cv::Matx31d(v[0], v[1], v[2]), M);
        return M;
    };
    R = rot(Vec3(0, 0, az)) * rot(Vec3(0, ay, 0)) * rot(Vec3(ax, 0, 0));
    return R;
}

// Where a set's map must not be matched on the other's: the photographer (mirrored around the
// ball's centre) and the stand (below it). A direction d of W (before the user's turn Q) is
// seen on the ball where its normal is n ∝ d - y (the view along +y), at (n.x, n.z) ball radii
// right of and above the centre of the image. 1: usable, 0: masked.
// With `ground`, also the directions below the horizon (W's +z, the image's up or --up): the
// ground or table is near the ball, so each view sees it displaced by parallax.
cv::Mat occluder_mask(int h, const Mat3& Q, bool ground) {
    cv::Mat m(h, 2 * h, CV_32FC3, cv::Scalar::all(1));
    for (int v = 0; v < h; ++v)
        for (int u = 0; u < 2 * h; ++u) {
            const Vec3 d = envmap_direction(u, v, 2 * h, h);  // W as turned: +z up
            const Vec3 n = normalized(Q.t() * d - Vec3(0, 1, 0));
            const bool photographer = std::hypot(n[0], n[2]) < kPhotographerRadii;
            const bool stand = n[2] < -kStandTopRadii && std::fabs(n[0]) < kStandHalfWidthRadii;
            if (photographer || stand || (ground && d[2] < kHorizonZ)) m.at<cv::Vec3f>(v, u) = cv::Vec3f(0, 0, 0);
        }
    return m;
}

// Rotation Q (x_a = Q x_b) that best aligns the second set's map b with a on their overlap:
// log-luminance differences (less their mean: the sets' exposures may differ) under a robust
// (Geman-McClure) loss, weighted by both confidences, the blind spots (confidence < 0.5), the
// photographer and the stand masked in both (occluder_mask). On 64x32 maps a search over the
// azimuth and the tilt about +x every 10 deg, then coordinate descent on three angles on
// 128-row maps, then on the maps themselves.
Mat3 align_maps(const DirectionMergeResult& a, const DirectionMergeResult& b, const Mat3& user_Q, double& residual, double& overlap_sr) {
    int h = 32, w = 64;
    cv::Mat la, lb, ca, cb;
    auto level = [&](int rows) {
        h = std::min(rows, a.env.rows);
        w = 2 * h;
        const cv::Mat mask = occluder_mask(h, user_Q, true);
        auto confidence = [&](const cv::Mat& c) {
            cv::Mat c3;
            cv::merge(std::vector<cv::Mat>(3, c), c3);
            return cv::Mat(envmap_resample(c3, h).mul(mask));
        };
        auto log_luminance = [&](const cv::Mat& env) {
            const cv::Mat e = envmap_resample(env, h);
            cv::Mat l(h, w, CV_32FC3);
            for (int v = 0; v < h; ++v)
                for (int u = 0; u < w; ++u) l.at<cv::Vec3f>(v, u) = cv::Vec3f::all(std::log(1e-4f + luminance(e.at<cv::Vec3f>(v, u))));
            return l;
        };
        la = log_luminance(a.env), lb = log_luminance(b.env);
        ca = confidence(a.confidence), cb = confidence(b.confidence);
    };
    const double sigma = 0.25;  // log-luminance: differences well beyond it count as outliers
    auto cost = [&](const Mat3& Q, double* sr) {
        std::vector<cv::Vec3d> pairs;  // difference, weight, solid angle
        for (int v = 0; v < h; ++v) {
            const double omega = envmap_texel_solid_angle(v, w, h);
            for (int u = 0; u < w; ++u) {
                const float wa = ca.at<cv::Vec3f>(v, u)[0];
                if (wa < 0.5f) continue;
                const Vec3 db = Q.t() * envmap_direction(u, v, w, h);
                const float wb = envmap_bilinear(cb, db)[0];
                if (wb < 0.5f) continue;
                pairs.push_back({la.at<cv::Vec3f>(v, u)[0] - envmap_bilinear(lb, db)[0], wa * wb * omega, omega});
            }
        }
        double ws = 0, mean = 0, area = 0;
        for (const cv::Vec3d& p : pairs) ws += p[1], mean += p[1] * p[0], area += p[2];
        if (sr) *sr = area;
        if (ws < 0.05) return 1e9;  // too little overlap: no alignment
        mean /= ws;
        // The offset again without the outliers' pull (weights of the robust loss).
        double m2 = 0, w2 = 0;
        for (const cv::Vec3d& p : pairs) {
            const double e = p[0] - mean, k = p[1] / ((1 + e * e / (sigma * sigma)) * (1 + e * e / (sigma * sigma)));
            m2 += k * p[0], w2 += k;
        }
        if (w2 > 0) mean = m2 / w2;
        double s = 0;
        for (const cv::Vec3d& p : pairs) {
            const double e2 = (p[0] - mean) * (p[0] - mean);
            s += p[1] * e2 / (e2 + sigma * sigma);
        }
        return s / ws;
    };
    level(32);
    double best = 1e18, bx = 0, by = 0, bz = 0;
    for (int k = 0; k < 36; ++k)
        for (int t = -3; t <= 3; ++t) {
            const double az = deg2rad(10.0 * k), tilt = deg2rad(10.0 * t);
            const double c = cost(rotation_xyz(tilt, 0, az), nullptr);
            if (c < best) best = c, bx = tilt, bz = az;
        }
    auto descend = [&](double from_deg, double to_deg) {
        best = cost(rotation_xyz(bx, by, bz), nullptr);
        for (double step = deg2rad(from_deg); step > deg2rad(to_deg); step *= 0.5) {
            bool moved = true;
            while (moved) {
                moved = false;
                for (int axis = 0; axis < 3; ++axis)
                    for (int sgn = -1; sgn <= 1; sgn += 2) {
                        double x = bx, y = by, z = bz;
                        (axis == 0 ? x : axis == 1 ? y : z) += sgn * step;
                        const double c = cost(rotation_xyz(x, y, z), nullptr);
                        if (c < best - 1e-12) best = c, bx = x, by = y, bz = z, moved = true;
                    }
            }
        }
    };
    level(64);
    descend(8, 0.5);
    level(a.env.rows);  // the maps' own texels for the last degrees
    descend(1, 0.02);
    const Mat3 Q = rotation_xyz(bx, by, bz);
    residual = std::sqrt(cost(Q, &overlap_sr));
    return Q;
}

// Debevec's angular map: the centre is the view direction (+y of W), the circle's edge the
// direction back toward the camera; up +z, right +x; angle from +y proportional to the radius.
cv::Mat angular_map(const cv::Mat& env, int size) {
    cv::Mat out(size, size, CV_32FC3, cv::Scalar::all(0));
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const double u = (x + 0.5) / size * 2 - 1, v = 1 - (y + 0.5) / size * 2;
            const double rr = std::hypot(u, v);
            if (rr > 1) continue;
            const double theta = kPi * rr;
            const double s = rr > 0 ? std::sin(theta) / rr : 0;
            out.at<cv::Vec3f>(y, x) = envmap_bilinear(env, Vec3(u * s, std::cos(theta), v * s));
        }
    return out;
}

// A tone-mapped look: the seen texels' median luminance to 0.18, Reinhard, sRGB; unseen grey.
cv::Mat preview(const cv::Mat& env, const cv::Mat& confidence) {
    std::vector<float> l;
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u)
            if (confidence.at<float>(v, u) > 0) l.push_back(luminance(env.at<cv::Vec3f>(v, u)));
    float median = 1;
    if (!l.empty()) {
        std::nth_element(l.begin(), l.begin() + l.size() / 2, l.end());
        median = std::max(1e-6f, l[l.size() / 2]);
    }
    Response srgb;
    cv::Mat out(env.size(), CV_8UC3);
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) {
            cv::Vec3b& o = out.at<cv::Vec3b>(v, u);
            if (confidence.at<float>(v, u) <= 0) {
                o = cv::Vec3b(48, 48, 48);
                continue;
            }
            for (int c = 0; c < 3; ++c) {
                const double x = env.at<cv::Vec3f>(v, u)[c] * 0.18 / median;
                o[c] = cv::saturate_cast<uint8_t>(255 * srgb.to_code(x / (1 + x)));
            }
        }
    return out;
}

void write_overlay(const Image& im, const std::string& path, int max_px) {
    const cv::Mat& src = im.photo.rgb8;
    const double s = std::min(1.0, static_cast<double>(max_px) / std::max(src.cols, src.rows));
    cv::Mat img;
    if (s < 1) cv::resize(src, img, cv::Size(), s, s, cv::INTER_AREA);
    else img = src.clone();
    const BallFit& f = im.report.fit;
    auto at = [&](const cv::Point2d& p) { return cv::Point2d((p.x + 0.5) * s - 0.5, (p.y + 0.5) * s - 0.5); };
    const int shift = 4;  // sub-pixel drawing
    auto fixed = [&](const cv::Point2d& p) { const cv::Point2d q = at(p); return cv::Point(cvRound(q.x * 16), cvRound(q.y * 16)); };
    for (size_t i = 0; i < f.edges_px.size(); ++i) {
        const bool in = i < f.edge_inlier.size() && f.edge_inlier[i];
        cv::circle(img, fixed(f.edges_px[i]), 2 << shift, in ? cv::Scalar(0, 255, 0) : cv::Scalar(255, 0, 0), 1, cv::LINE_AA, shift);
    }
    if (f.found || !f.outline_px.empty()) {
        std::vector<cv::Point> poly;
        for (const cv::Point2d& p : f.outline_px) poly.push_back(fixed(p));
        cv::polylines(img, poly, true, f.found ? cv::Scalar(255, 255, 0) : cv::Scalar(255, 0, 0), 1, cv::LINE_AA, shift);
        cv::drawMarker(img, at(f.centre_px), cv::Scalar(255, 255, 0), cv::MARKER_CROSS, 12, 1);
    }
    save_image(img, path);
}

std::string stem_of(const std::string& path) { return fs::path(path).stem().string(); }

}  // namespace

Mat3 ball_frame(const Vec3& axis_c) {
    const Vec3 ey = normalized(axis_c);
    const Vec3 up_c(0, -1, 0);  // the image's up in the camera frame
    Vec3 ez = up_c - ey * up_c.dot(ey);
    require(cv::norm(ez) > 1e-6, "ball: the ball is straight above or below the camera: the image's up is undefined");
    ez = normalized(ez);
    const Vec3 ex = ey.cross(ez);
    return Mat3(ex[0], ey[0], ez[0], ex[1], ey[1], ez[1], ex[2], ey[2], ez[2]);
}

Mat3 user_turn(const Vec3& up, double rotate_deg) {
    require(cv::norm(up) > 1e-9 && std::isfinite(up[0] + up[1] + up[2]), "--up: must be a non-zero direction X,Y,Z");
    const Vec3 u = normalized(up), z(0, 0, 1);
    Mat3 U = Mat3::eye();
    const Vec3 axis = u.cross(z);
    const double angle = angle_between(u, z);
    if (cv::norm(axis) > 1e-12) {
        const Vec3 k = normalized(axis) * angle;
        cv::Rodrigues(cv::Matx31d(k[0], k[1], k[2]), U);
    } else if (u.dot(z) < 0) {
        U = Mat3(1, 0, 0, 0, -1, 0, 0, 0, -1);  // upside down: half a turn about +x
    }
    Mat3 A;
    cv::Rodrigues(cv::Matx31d(0, 0, deg2rad(rotate_deg)), A);
    return A * U;
}

BallPhoto load_photo(const std::string& path) {
    const Photo raw = read_photo(path);  // names the file on any refusal
    BallPhoto p;
    p.file = path;
    p.linear_source = raw.info.linear;
    const PhotoMetadata& m = raw.info.metadata;
    p.exposure_s = m.exposure_s.value_or(0);
    p.iso = m.iso.value_or(0);
    p.f_number = m.f_number.value_or(0);
    p.focal_mm = m.focal_length_mm.value_or(0);
    p.focal_35mm = m.focal_length_35mm.value_or(0);
    p.sensor_width_mm = m.sensor_width_mm.value_or(0);
    cv::Mat rgb;
    if (raw.image.channels() == 1) cv::cvtColor(raw.image, rgb, cv::COLOR_GRAY2RGB);
    else if (raw.image.channels() == 4) cv::cvtColor(raw.image, rgb, cv::COLOR_RGBA2RGB);
    else rgb = raw.image;
    if (rgb.depth() == CV_8U) {
        p.rgb8 = rgb;
    } else if (!p.linear_source) {
        rgb.convertTo(p.rgb8, CV_8U, 1.0 / 257);  // 16-bit codes of the same curve
    } else {
        // RAW: linear sensor data, kept for the merge's values; its encoding through the sRGB
        // curve for the search and the merge's weights (8-bit sRGB keeps the darks' edges).
        static const std::vector<uint8_t> lut = [] {
            std::vector<uint8_t> t(65536);
            Response srgb;
            for (int v = 0; v < 65536; ++v) t[v] = cv::saturate_cast<uint8_t>(255 * srgb.to_code(v / 65535.0) + 0.5);
            return t;
        }();
        p.linear16 = rgb;
        p.rgb8.create(rgb.size(), CV_8UC3);
        for (int y = 0; y < rgb.rows; ++y) {
            const uint16_t* s = rgb.ptr<uint16_t>(y);
            uint8_t* d = p.rgb8.ptr<uint8_t>(y);
            for (int x = 0; x < 3 * rgb.cols; ++x) d[x] = lut[s[x]];
        }
    }
    return p;
}

BallReport process_ball(const BallOptions& o, const std::string& out_dir) {
    require(!o.images.empty(), "--images: no image given");
    require(o.env_height >= 8 && o.env_height <= 4096, "--env-height: must be 8..4096");
    require(o.reflectance > 0 && o.reflectance <= 1, "--reflectance: must be in (0, 1]");
    require(std::isfinite(o.rotate_deg), "--rotate-deg: must be finite");
    const size_t total = o.images.size() + o.back_images.size();
    require(o.circles.size() <= 1 || o.circles.size() == total,
            "--ball: " + std::to_string(o.circles.size()) + " circles for " + std::to_string(total) + " images (give one for all or one per image)");
    for (const BallCircle& c : o.circles)
        require(c.r > 0 && std::isfinite(c.cx + c.cy + c.r), "--ball: CX,CY,R needs a radius > 0");
    const Mat3 Q = user_turn(o.up, o.rotate_deg);
    auto progress = [&](double f, const char* stage) {
        if (o.progress && !o.progress(f, stage)) fail(Status::Cancelled, "cancelled");
    };
    std::optional<CameraModel> model;
    if (!o.camera_path.empty()) model = CameraModel::load(o.camera_path);
    require(o.fov_deg == 0 || (o.fov_deg > 1 && o.fov_deg < 179), "--fov-deg: must be in (1, 179)");

    // Decode and find, image by image.
    std::vector<Image> images;
    for (size_t i = 0; i < total; ++i) {
        const std::string& file = i < o.images.size() ? o.images[i] : o.back_images[i - o.images.size()];
        progress(0.6 * i / total, "decode and find the ball");
        Image im;
        im.photo = load_photo(file);
        im.set = i < o.images.size() ? 0 : 1;
        im.report.file = file;
        im.report.set = im.set;
        im.report.width = im.photo.rgb8.cols;
        im.report.height = im.photo.rgb8.rows;
        images.push_back(std::move(im));
    }
    set_exposures(images, o);
    // Two views in one --images: a bracket's exposures do not repeat, so where they start
    // again a second view may begin; the alignment decides (the rotation between the groups'
    // maps: a second view is turned by more than kMinViewTurnDeg, one view's shake by less).
    size_t split_at = 0;
    if (o.back_images.empty() && images.size() >= 2) {
        for (size_t i = 1; i < images.size() && !split_at; ++i)
            for (size_t j = 0; j < i; ++j) {
                const double a = images[i].report.exposure_s * images[i].report.gain, b = images[j].report.exposure_s * images[j].report.gain;
                if (std::fabs(a - b) <= 1e-3 * std::max(a, b)) {
                    split_at = i;
                    break;
                }
            }
        for (size_t i = split_at; split_at && i < images.size(); ++i) images[i].set = images[i].report.set = 1;
    }
    const bool second_view = !o.back_images.empty() || split_at > 0;

    bool any_linear = false, all_linear = true;
    for (const Image& im : images) {
        any_linear = any_linear || im.photo.linear_source;
        all_linear = all_linear && im.photo.linear_source;
    }
    require(!any_linear || all_linear, "--images: RAW and developed (JPEG/PNG/TIFF) photos in one set: their codes are not on one curve");
    bool recover = false;
    Response response;  // sRGB
    BallReport rep;
    if (!o.response.empty()) {
        response = parse_response(o.response, recover);
        rep.response_source = recover ? "recovered from the bracket (Debevec-Malik, the ball's pixels)" : "--response " + o.response;
    } else if (all_linear) {
        rep.response_source = "RAW: linear sensor data, merged at 16 bits";
    } else {
        // Cameras and phones write sRGB; recovering the curve from a few hundred ball pixels is
        // asked for (--response recover), not assumed.
        rep.response_source = "sRGB assumed";
    }
    require(!(all_linear && !o.response.empty()), "--response " + o.response + ": RAW data is decoded linear, no response curve applies");

    int perspective = 0;
    auto fit_image = [&](size_t i, const std::optional<BallCircle>& hint) {
        Image& im = images[i];
        std::string source;
        const std::optional<CameraModel> cam = camera_for(im.photo, o, model, source);
        im.report.camera = source;
        BallFindOptions fo;
        fo.response = recover ? Response() : response;
        if (!o.circles.empty()) fo.given = o.circles.size() == 1 ? o.circles[0] : o.circles[i];
        else if (hint) fo.given = hint;
        im.report.fit = find_ball(im.photo.rgb8, cam ? &*cam : nullptr, fo);
        const BallFit& f = im.report.fit;
        if (!f.found) {
            im.report.why = f.why;
            return;
        }
        // A ball cut by the frame's edge would be unwrapped from a partial outline.
        if (f.centre_px.x - f.radius_px < -1 || f.centre_px.y - f.radius_px < -1 ||
            f.centre_px.x + f.radius_px > im.photo.rgb8.cols || f.centre_px.y + f.radius_px > im.photo.rgb8.rows) {
            im.report.why = "the ball is cut by the image's edge";
            return;
        }
        im.report.used = true;
        im.report.why.clear();
        im.real_camera = cam.has_value();
        im.camera = cam ? *cam : far_camera(f, im.photo.rgb8.cols, im.photo.rgb8.rows);
        const Vec3 axis = cam ? f.axis_c : Vec3(0, 0, 1);
        const double alpha = cam ? f.angular_radius_rad : kFarAngularRadius;
        const double D = kVirtualRadius / std::sin(alpha);
        im.pose.R = ball_frame(axis) * Q.t();
        im.pose.t = axis * D;
        perspective += cam ? 1 : 0;
    };
    for (size_t i = 0; i < images.size(); ++i) {
        progress(0.6 * (i + 0.5) / total, "decode and find the ball");
        fit_image(i, std::nullopt);
    }
    // Frame i takes frame j's ball (same set): through the same camera its cone, else its circle
    // shifted by half the size difference (a crop's). What a frame too dark to show its rim, or
    // one fitted on another circle, is left with; its shake costs ~ shake / radius rad.
    auto take_neighbours_ball = [&](size_t i, size_t j, const std::string& why) {
        const BallFit& g = images[j].report.fit;
        const double dx = 0.5 * (images[i].photo.rgb8.cols - images[j].photo.rgb8.cols);
        const double dy = 0.5 * (images[i].photo.rgb8.rows - images[j].photo.rgb8.rows);
        const std::string neighbour = fs::path(images[j].report.file).filename().string();
        Image& im = images[i];
        if (images[j].real_camera && im.photo.rgb8.size() == images[j].photo.rgb8.size()) {
            im.report.fit = g;
            im.report.fit.edges_px.clear();
            im.report.fit.edge_inlier.clear();
            im.report.fit.rim_rms_px = 0;
            im.report.fit.edges = im.report.fit.inliers = 0;
            im.report.used = true;
            im.real_camera = true;
            im.camera = images[j].camera;
            im.pose = images[j].pose;
            im.report.why = why + "; the ball's cone taken from " + neighbour;
            ++perspective;
            return true;
        }
        if (images[j].real_camera) return false;
        BallFit& f = im.report.fit;
        f = g;
        f.centre_px = cv::Point2d(g.centre_px.x + dx, g.centre_px.y + dy);
        f.edges_px.clear();
        f.edge_inlier.clear();
        for (cv::Point2d& q : f.outline_px) q += cv::Point2d(dx, dy);
        f.rim_rms_px = 0;
        f.edges = f.inliers = 0;
        im.report.used = true;
        im.real_camera = false;
        im.camera = far_camera(f, im.photo.rgb8.cols, im.photo.rgb8.rows);
        im.pose.R = ball_frame(Vec3(0, 0, 1)) * Q.t();
        im.pose.t = Vec3(0, 0, kVirtualRadius / std::sin(kFarAngularRadius));
        im.report.why = why + "; circle taken from " + neighbour + " (shifted by half the size difference)";
        return true;
    };
    // A bracket's darkest frame may show little but the sun: searched again around the ball of
    // the nearest exposure of its set that found it (a crop's size difference split evenly).
    for (size_t i = 0; i < images.size(); ++i) {
        if (images[i].report.used || !o.circles.empty()) continue;
        for (size_t d = 1; d < images.size(); ++d) {
            const size_t cand[2] = {i + d, i - d};
            bool done = false;
            for (size_t j : cand) {
                if (j >= images.size() || images[j].set != images[i].set || !images[j].report.used) continue;
                const BallFit& g = images[j].report.fit;
                const double dx = 0.5 * (images[i].photo.rgb8.cols - images[j].photo.rgb8.cols);
                const double dy = 0.5 * (images[i].photo.rgb8.rows - images[j].photo.rgb8.rows);
                const std::string why = images[i].report.why;
                const BallCircle hint{g.centre_px.x + dx, g.centre_px.y + dy, g.radius_px};
                const std::string neighbour = fs::path(images[j].report.file).filename().string();
                fit_image(i, hint);
                if (!images[i].report.used && !take_neighbours_ball(i, j, why))
                    images[i].report.why = why + "; also around " + neighbour + "'s ball: " + images[i].report.why;
                done = true;
                break;
            }
            if (done) break;
        }
    }
    // One ball at one distance: within a set its imaged radius changes only with the shake's
    // depth (a few per mille), so a frame whose radius strays from the set's best-fitted frame
    // (lowest rim RMS) by more than 2 px and 3 % was fitted on another circle (a dark frame's
    // faint rim, a bright one's glare): searched again around the best frame's ball, the new fit
    // kept if it is closer to that radius and fits its own rim better, else that ball taken.
    for (int set = 0; set < 2 && o.circles.empty(); ++set) {
        int best = -1;
        for (size_t i = 0; i < images.size(); ++i) {
            const Image& im = images[i];
            if (im.set != set || !im.report.used || im.report.fit.inliers == 0) continue;
            if (best < 0 || im.report.fit.rim_rms_px < images[best].report.fit.rim_rms_px) best = static_cast<int>(i);
        }
        if (best < 0) continue;
        const BallFit g = images[best].report.fit;
        const std::string neighbour = fs::path(images[best].report.file).filename().string();
        for (size_t i = 0; i < images.size(); ++i) {
            Image& im = images[i];
            if (static_cast<int>(i) == best || im.set != set || !im.report.used || im.report.fit.inliers == 0) continue;
            const double dr = std::fabs(im.report.fit.radius_px - g.radius_px);
            if (dr <= std::max(2.0, 0.03 * g.radius_px) || im.report.fit.rim_rms_px <= g.rim_rms_px) continue;
            const BallImageReport first = im.report;
            const std::optional<CameraModel> camera = im.camera;
            const Pose pose = im.pose;
            const bool real = im.real_camera;
            const int perspective_before = perspective;
            perspective -= real ? 1 : 0;
            const double dx = 0.5 * (im.photo.rgb8.cols - images[best].photo.rgb8.cols);
            const double dy = 0.5 * (im.photo.rgb8.rows - images[best].photo.rgb8.rows);
            fit_image(i, BallCircle{g.centre_px.x + dx, g.centre_px.y + dy, g.radius_px});
            const bool better = im.report.used && std::fabs(im.report.fit.radius_px - g.radius_px) < dr &&
                                im.report.fit.rim_rms_px < first.fit.rim_rms_px;
            char why[200];
            std::snprintf(why, sizeof why, "its first fit's radius was %.1f px off %s's", dr, neighbour.c_str());
            if (better) {
                im.report.why = std::string(why) + "; refitted around that ball";
                continue;
            }
            im.report = first;
            im.camera = camera;
            im.pose = pose;
            im.real_camera = real;
            perspective = perspective_before;
            if (take_neighbours_ball(i, static_cast<size_t>(best), why)) perspective -= real ? 1 : 0;
        }
    }
    for (int set = 0; set < 2; ++set) {
        int used = 0, in_set = 0;
        for (const Image& im : images)
            if (im.set == set) ++in_set, used += im.report.used;
        if (in_set > 0 && used == 0) {
            std::string why;
            for (const Image& im : images)
                if (im.set == set) why += "\n  " + im.report.file + ": " + im.report.why;
            fail(Status::NotFound, std::string("ball: not found in any image of the ") + (set ? "second" : "first") + " set:" + why);
        }
    }
    int used_count = 0;
    for (const Image& im : images) used_count += im.report.used;
    rep.mapping = perspective == used_count ? "perspective" : perspective == 0 ? "far-camera (orthographic)" : "mixed: perspective where a camera is known, far-camera elsewhere";

    std::vector<size_t> used_front;
    for (size_t i = 0; i < images.size(); ++i)
        if (images[i].report.used && images[i].set == 0) used_front.push_back(i);
    if (recover) {
        progress(0.62, "recover the response");
        std::set<double> distinct;
        for (size_t k : used_front) distinct.insert(images[k].report.exposure_s * images[k].report.gain);
        require(distinct.size() >= 2, "--response recover: needs at least 2 different exposures in the first set");
        response = recover_response(images, used_front);
    }

    progress(0.65, "unwrap and merge");
    SetMap front = merge_set(images, 0, response, o);
    DirectionMergeResult result = front.merged;
    rep.blind_spot = "empty (zero confidence)";
    if (second_view) {
        progress(0.8, "align the second set");
        SetMap back = merge_set(images, 1, response, o);
        double residual = 0, overlap = 0;
        const Mat3 Qab = align_maps(front.merged, back.merged, Q, residual, overlap);
        cv::Matx31d turn;
        cv::Rodrigues(Qab, turn);
        const double turn_deg = rad2deg(cv::norm(turn));
        if (split_at > 0 && (overlap < 0.3 || turn_deg < kMinViewTurnDeg)) {
            // The repeated exposures were one view after all: one set.
            for (Image& im : images) im.set = im.report.set = 0;
            front = merge_set(images, 0, response, o);
            result = front.merged;
            rep.views = "one view (the exposures repeat from " + fs::path(images[split_at].report.file).filename().string() +
                        ", but that group's map is turned only " + std::to_string(turn_deg).substr(0, 4) + " deg from the first's)";
        } else if (overlap < 0.3) {
            rep.blind_spot = "empty (zero confidence): the second set's map overlaps the first on only " + std::to_string(overlap) + " sr";
        } else {
            if (split_at > 0)
                rep.views = "two views detected in --images: the exposures repeat from " +
                            fs::path(images[split_at].report.file).filename().string() + " on, and that group's map is turned " +
                            std::to_string(turn_deg).substr(0, 5) + " deg from the first's";
            rep.back_rotation = Qab;
            rep.back_alignment_residual = residual;
            // The second set rotated into W, merged by confidence; where one set shows its
            // photographer or stand (occluder_mask) the other's view is taken.
            const int H = result.env.rows, W = result.env.cols;
            const cv::Mat mask = occluder_mask(H, Q, false);
            cv::Mat c3b;
            cv::merge(std::vector<cv::Mat>(3, back.merged.confidence), c3b);
            for (int v = 0; v < H; ++v)
                for (int u = 0; u < W; ++u) {
                    const Vec3 db = Qab.t() * envmap_direction(u, v, W, H);
                    const float cb = envmap_bilinear(c3b, db)[0];
                    if (cb <= 0) continue;
                    const cv::Vec3f eb = envmap_bilinear(back.merged.env, db);
                    float& ca = result.confidence.at<float>(v, u);
                    cv::Vec3f& ea = result.env.at<cv::Vec3f>(v, u);
                    const cv::Point2d t = envmap_texel(db, W, H);
                    const uint8_t kb = back.merged.clipped.at<uint8_t>(std::clamp(static_cast<int>(t.y), 0, H - 1),
                                                                      (static_cast<int>(t.x) % W + W) % W);
                    const float wa = ca * (mask.at<cv::Vec3f>(v, u)[0] > 0.5f ? 1.f : 1e-3f);
                    const float wb = cb * (envmap_bilinear(mask, db)[0] > 0.5f ? 1.f : 1e-3f);
                    ea = (wa * ea + wb * eb) / (wa + wb);
                    if (ca <= 0) result.clipped.at<uint8_t>(v, u) = kb;
                    ca = std::max(ca, cb);
                }
            rep.blind_spot = "filled from the second set (aligned by rotation on " + std::to_string(overlap).substr(0, 4) +
                             " sr of overlap, the photographer and the stand masked in both; robust log-luminance residual " +
                             std::to_string(residual).substr(0, 5) + ")";
        }
    }

    // The summary line says how the sets were formed (the ABI and the CLI print blind_spot).
    if (!rep.views.empty()) rep.blind_spot += "; " + rep.views;

    const int H = result.env.rows, W = result.env.cols;
    double seen = 0;
    for (int v = 0; v < H; ++v) {
        const double omega = envmap_texel_solid_angle(v, W, H);
        seen += cv::countNonZero(result.confidence.row(v) > 0) * omega;
        rep.clipped_solid_angle_sr += cv::countNonZero(result.clipped.row(v)) * omega;
    }
    rep.coverage = seen / (4 * kPi);
    rep.clipped_texels = cv::countNonZero(result.clipped);

    progress(0.9, "write the outputs");
    fs::create_directories(out_dir);
    const std::string dir = fs::path(out_dir).string() + "/";
    std::vector<Exposure> all = front.bracket;
    auto attributes = hdr_attributes(all, response);
    attributes["probetool.frame"] = "W";
    attributes["probetool.mapping"] = rep.mapping;
    save_image(result.env, dir + "env.exr", true, attributes);
    save_image(result.confidence, dir + "confidence.exr", false, {{"probetool.frame", "W"}});
    save_image(angular_map(result.env, 2 * H), dir + "angular.exr", true, attributes);
    save_image(result.env, dir + "env.hdr");
    save_image(preview(result.env, result.confidence), dir + "preview.png");

    LightOptions lo;
    lo.weights = result.confidence;
    lo.clip_mask = result.clipped;
    const LightExtraction x = extract_lights(result.env, lo);
    LightingFrame lf;
    lf.sh9 = sh9_project(result.env, result.confidence);
    lf.ambient_sh9 = sh9_project(x.ambient, result.confidence);
    lf.lights = x.lights;
    write_lighting_json(lf, dir + "lighting.json");
    rep.light_count = static_cast<int>(x.lights.size());
    if (!x.lights.empty()) rep.dominant_direction = x.lights[0].direction;

    nlohmann::json j;
    j["frame"] = "W";
    j["mapping"] = rep.mapping;
    j["response"] = rep.response_source;
    j["blind_spot"] = rep.blind_spot;
    j["views"] = rep.views.empty() ? "as given" : rep.views;
    j["coverage"] = rep.coverage;
    j["clipped_texels"] = rep.clipped_texels;
    j["clipped_solid_angle_sr"] = rep.clipped_solid_angle_sr;
    j["images"] = nlohmann::json::array();
    std::set<std::string> stems;
    for (size_t i = 0; i < images.size(); ++i) {
        Image& im = images[i];
        const BallImageReport& r = im.report;
        std::string stem = "overlay_" + stem_of(r.file);
        if (!stems.insert(stem).second) stem += "_" + std::to_string(i);
        write_overlay(im, dir + stem + ".png", o.overlay_max_px);
        nlohmann::json e;
        e["file"] = r.file;
        e["set"] = r.set == 0 ? "front" : "back";
        e["centre_px"] = {r.fit.centre_px.x, r.fit.centre_px.y};
        e["radius_px"] = r.fit.radius_px;
        e["rim_rms_px"] = r.fit.rim_rms_px;
        e["rim_edges"] = r.fit.edges;
        e["rim_inliers"] = r.fit.inliers;
        e["exposure_s"] = r.exposure_s;
        e["gain"] = r.gain;
        e["exposure_source"] = r.exposure_source;
        e["camera"] = r.camera;
        if (im.real_camera) e["angular_radius_deg"] = rad2deg(r.fit.angular_radius_rad);
        e["overlay"] = stem + ".png";
        e["used"] = r.used;
        e["why"] = r.used ? "" : r.why;
        j["images"].push_back(e);
    }
    write_json_file(j, dir + "ball.json");
    for (const Image& im : images) rep.images.push_back(im.report);
    progress(1.0, "done");
    return rep;
}

}  // namespace pt
