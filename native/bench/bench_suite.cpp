// pt_bench_suite: the one bench (`probetool bench` runs it). For every stage, each method's
// speed (median wall and thread-CPU time of repeated runs, with the quartiles) against its
// error from the studio's truth, with the baselines in the same run; the stability map
// (failure causes swept over their range through the live probe: error, reported state and
// confidence, breaking points, silent failures); and what the model-choosing code picks per
// HDRI against one step more and one less. Writes one JSON file (docs/formats.md#benchjson).
//   pt_bench_suite --out FILE [--quick] [--commit SHA]
// Single-threaded throughout (libapriltag, OpenCV, unwrap): timings compare methods, and
// the CPU time stays honest on a shared machine. The studio is the realistic default.
#include "ball/ball.hpp"
#include "calibration/intrinsics.hpp"
#include "core/envmap.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "fixtures.hpp"
#include "hdr/hdr.hpp"
#include "imageio/imageio.hpp"
#include "lighting/lights.hpp"
#include "lighting/prefilter.hpp"
#include "marker/marker.hpp"
#include "marker/tag_family.hpp"
#include "probe/probe.hpp"
#include "sphere/sphere.hpp"
#include "studio/board.hpp"
#include "studio/studio.hpp"
#include "unwrap/unwrap.hpp"

extern "C" {
#include <apriltag/apriltag_pose.h>
#include <apriltag/common/zarray.h>
}
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <thread>

using namespace pt;
using nlohmann::json;

namespace {

// ---------------------------------------------------------------- run settings

struct Settings {
    bool quick = false;
    int width = 1280, height = 720;
    int reps = 9;                      // timed runs per method (median and quartiles)
    int frames = 5;                    // studio frames an accuracy figure is the median over
    std::vector<std::string> hdris;    // the diffuse / lights / model-choice stages run over these
    int sweep_points = 6;              // values per failure cause
    std::string cause;                 // non-empty: only the stability causes whose name contains it
};
Settings g;

double now_ms() {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double thread_cpu_ms() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
double quantile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const double x = q * (v.size() - 1);
    const size_t i = static_cast<size_t>(x);
    return i + 1 < v.size() ? v[i] + (x - i) * (v[i + 1] - v[i]) : v[i];
}
double median(const std::vector<double>& v) { return quantile(v, 0.5); }

// One warm-up run, then `reps` timed runs: wall and CPU of this thread, ms.
json time_it(const std::function<void()>& fn, int reps = 0) {
    if (reps <= 0) reps = g.reps;
    fn();
    std::vector<double> wall, cpu;
    for (int i = 0; i < reps; ++i) {
        const double w0 = now_ms(), c0 = thread_cpu_ms();
        fn();
        cpu.push_back(thread_cpu_ms() - c0);
        wall.push_back(now_ms() - w0);
    }
    return {{"unit", "ms"}, {"runs", reps},
            {"wall_median", median(wall)}, {"wall_p25", quantile(wall, 0.25)}, {"wall_p75", quantile(wall, 0.75)},
            {"cpu_median", median(cpu)}, {"cpu_p25", quantile(cpu, 0.25)}, {"cpu_p75", quantile(cpu, 0.75)}};
}

json g_records = json::array();

// One method (a point; points of the same method and stage make a curve, in order).
void record(const std::string& stage, const std::string& method, const std::string& config, const json& time,
            const std::string& error_name, const std::string& error_unit, double error, bool baseline, bool chosen,
            const json& extra = json::object()) {
    json r = {{"stage", stage}, {"method", method}, {"config", config}, {"baseline", baseline}, {"default", chosen},
              {"time", time}, {"error", {{"name", error_name}, {"unit", error_unit}, {"value", error}}}};
    if (!extra.empty()) r["metrics"] = extra;
    const bool wall = time.value("clock", "") == "wall";
    std::fprintf(stderr, "  %-12s %-34s %-18s %s %9.3f ms  %s %.4g %s\n", stage.c_str(), method.c_str(), config.c_str(), wall ? "wall" : "cpu ",
                 time.value(wall ? "wall_median" : "cpu_median", 0.0), error_name.c_str(), error, error_unit.c_str());
    g_records.push_back(r);
}

// ---------------------------------------------------------------- the studio

struct Scene {
    std::unique_ptr<Studio> studio;
    std::vector<Pose> poses;
    std::vector<cv::Mat> radiance, frames, greys;
    double exposure = 0;
};

StudioOptions realistic(const std::string& hdri) {
    StudioOptions o;  // the realistic default world
    o.hdri_path = fixtures::hdri(hdri);
    o.threads = 0;    // rendering the truth is not what is timed
    return o;
}

// Frames along a slow orbit (1 degree a frame) under the realistic studio, still frames.
std::unique_ptr<Scene> make_scene(const StudioOptions& o, int width, int height, int frames,
                                  const std::function<void(SequenceOptions&)>& orbit = {}) {
    auto s = std::make_unique<Scene>();
    s->studio = std::make_unique<Studio>(o, CameraModel::pinhole_from_fov(width, height, 60));
    SequenceOptions seq;
    if (orbit) orbit(seq);
    seq.frame_count = frames;
    seq.orbit_sweep_deg = frames - 1;
    s->poses = orbit_poses(o.rig, seq);
    s->exposure = s->studio->suggested_exposure();
    for (int i = 0; i < frames; ++i) {
        s->radiance.push_back(s->studio->render_radiance(s->poses[i]));
        s->frames.push_back(s->studio->film(s->radiance.back(), s->exposure, 100 + i));
        cv::Mat grey;
        cv::cvtColor(s->frames.back(), grey, cv::COLOR_RGB2GRAY);
        s->greys.push_back(grey);
    }
    return s;
}

const Scene& main_scene() {
    static std::unique_ptr<Scene> s = make_scene(realistic("sunset"), g.width, g.height, g.frames);
    return *s;
}

const cv::Mat& hdri_map(const std::string& name, int height) {
    static std::map<std::pair<std::string, int>, cv::Mat> cache;
    cv::Mat& m = cache[{name, height}];
    if (m.empty()) m = envmap_resample(load_image(fixtures::hdri(name)), height);
    return m;
}

// Median relative luminance error of a world map against the truth over well-seen texels
// (confidence >= half the map's best) whose truth the frame did not clip (`exposure`: the
// frame's, code 255 reached at 0.9 through the ball's 0.8 reflectance; 0: no clipping).
// 1 (all wrong) when no texel qualifies.
double env_error(const cv::Mat& env, const cv::Mat& conf, const cv::Mat& truth, double exposure) {
    double best = 0;
    cv::minMaxLoc(conf, nullptr, &best);
    if (best <= 0) return 1.0;
    std::vector<double> rel;
    for (int v = 0; v < truth.rows; ++v)
        for (int u = 0; u < truth.cols; ++u) {
            const double t = luminance(cv::Vec3d(truth.at<cv::Vec3f>(v, u)));
            if (conf.at<float>(v, u) < 0.5 * best || t <= 0 || (exposure > 0 && t * exposure * 0.8 > 0.9)) continue;
            rel.push_back(std::abs(luminance(cv::Vec3d(env.at<cv::Vec3f>(v, u))) - t) / t);
        }
    return rel.empty() ? 1.0 : median(rel);
}

// ---------------------------------------------------------------- tracking and pose

void bench_tracking() {
    const Scene& s = main_scene();
    const CameraModel& cam = s.studio->camera();
    const Rig& rig = s.studio->options().rig;
    const auto& k = cam.intrinsics();
    // Baseline: libapriltag's detector and its own pose (estimate_tag_pose, pinhole: the
    // studio's camera is one). Its tag frame differs from M, so the figure is the tag
    // centre's position error, frame-free.
    auto family = make_tag_family("tag36h11");
    for (int dec : {1, 2, 4}) {
        apriltag_detector_t* td = apriltag_detector_create();
        apriltag_detector_add_family_bits(td, family.get(), 1);
        td->quad_decimate = static_cast<float>(dec);
        td->nthreads = 1;
        auto detect = [&](const cv::Mat& grey) {
            image_u8_t img{grey.cols, grey.rows, static_cast<int32_t>(grey.step), grey.data};
            return apriltag_detector_detect(td, &img);
        };
        const json t = time_it([&] { apriltag_detections_destroy(detect(s.greys[0])); });
        std::vector<double> err;
        int found = 0;
        for (size_t i = 0; i < s.greys.size(); ++i) {
            zarray_t* dets = detect(s.greys[i]);
            if (zarray_size(dets) > 0) {
                apriltag_detection_t* det;
                zarray_get(dets, 0, &det);
                apriltag_detection_info_t info{det, rig.marker_size_m, k[0], k[1], k[2], k[3]};
                apriltag_pose_t pose;
                estimate_tag_pose(&info, &pose);
                const Vec3 tt(pose.t->data[0], pose.t->data[1], pose.t->data[2]);
                err.push_back(1000 * cv::norm(tt - s.poses[i].t));
                // One calloc block each (flexible array): what matd_destroy does, which the
                // Debian library does not export.
                std::free(pose.R);
                std::free(pose.t);
                ++found;
            }
            apriltag_detections_destroy(dets);
        }
        apriltag_detector_destroy(td);
        record("tracking", "libapriltag detect + estimate_tag_pose", "dec " + std::to_string(dec), t, "position", "mm",
               err.empty() ? 1e3 : median(err), true, false, {{"found", double(found) / s.greys.size()}});
    }
    struct Variant {
        std::string method;
        int dec;
        bool edges, tracking, chosen;
    };
    const std::vector<Variant> variants = {
        {"ours, full frame, edges refined", 1, true, false, false}, {"ours, full frame, edges refined", 2, true, false, false},
        {"ours, full frame, edges refined", 4, true, false, false}, {"ours, full frame, corners only", 2, false, false, false},
        {"ours, tracking crop, edges refined", 1, true, true, false}, {"ours, tracking crop, edges refined", 2, true, true, true},
        {"ours, tracking crop, edges refined", 4, true, true, false}};
    for (const Variant& v : variants) {
        MarkerOptions mo;
        mo.decimation = static_cast<float>(v.dec);
        mo.edge_refine = v.edges;
        mo.tracking = v.tracking;
        mo.threads = 1;
        MarkerTracker tracker(cam, rig, mo);
        tracker.track(s.frames[0]);
        size_t i = 1;
        // Alternating between two poses 1 degree apart: the crop has to follow.
        const json t = time_it([&] { tracker.track(s.frames[i]); i ^= 1; });
        MarkerTracker fresh(cam, rig, mo);
        std::vector<double> pos, rot;
        for (size_t f = 0; f < s.frames.size(); ++f) {
            const MarkerObservation o = fresh.track(s.frames[f]);
            if (!o.found) continue;
            pos.push_back(1000 * cv::norm(o.pose_raw.t - s.poses[f].t));
            rot.push_back(rotation_error_deg(o.pose_raw.R, s.poses[f].R));
        }
        record("tracking", v.method, "dec " + std::to_string(v.dec), t, "position", "mm", pos.empty() ? 1e3 : median(pos), false,
               v.chosen, {{"rotation_deg", pos.empty() ? 180.0 : median(rot)}, {"found", double(pos.size()) / s.frames.size()}});
    }
}

// ---------------------------------------------------------------- sphere

void bench_sphere() {
    const Scene& s = main_scene();
    const CameraModel& cam = s.studio->camera();
    const Rig& rig = s.studio->options().rig;
    MarkerOptions mo;
    mo.threads = 1;
    MarkerTracker tracker(cam, rig, mo);
    std::vector<Pose> measured;  // the tracker's poses: what the sphere stage gets live
    for (const cv::Mat& f : s.frames) measured.push_back(tracker.track(f).pose_raw);
    auto truth_px = [&](size_t i) {
        return sphere_outline(cam, s.poses[i].to_camera(rig.sphere_center_m), rig.sphere_radius_m).outline_center_px;
    };
    struct Variant {
        std::string method;
        bool refine, depth, chosen;
    };
    for (const Variant& v : {Variant{"predicted silhouette (no refinement)", false, false, false},
                             Variant{"refined across the line of sight", true, false, true},
                             Variant{"refined in 3D (fit_depth)", true, true, false}}) {
        SphereOptions so;
        so.refine = v.refine;
        so.fit_depth = v.depth;
        const json t = time_it([&] { locate_sphere(cam, measured[0], rig, s.frames[0], so); });
        std::vector<double> px, mm;
        for (size_t i = 0; i < s.frames.size(); ++i) {
            const SphereResult r = locate_sphere(cam, measured[i], rig, s.frames[i], so);
            px.push_back(cv::norm(r.outline.outline_center_px - truth_px(i)));
            mm.push_back(1000 * cv::norm(r.center_c - s.poses[i].to_camera(rig.sphere_center_m)));
        }
        record("sphere", v.method, "tracked pose", t, "centre", "px", median(px), false, v.chosen, {{"centre_mm", median(mm)}});
    }
    // Baseline: OpenCV's HoughCircles on the whole frame, no tag needed (the ball stage's).
    const json t = time_it([&] { hough_circle(s.frames[0]); }, std::max(3, g.reps / 3));
    std::vector<double> px;
    for (size_t i = 0; i < s.frames.size(); ++i) {
        const BallCircle c = hough_circle(s.frames[i]);
        px.push_back(c.r > 0 ? cv::norm(cv::Point2d(c.cx, c.cy) - truth_px(i)) : 1e3);
    }
    record("sphere", "OpenCV HoughCircles", "full frame", t, "centre", "px", median(px), true, false);
}

// ---------------------------------------------------------------- unwrap

// The paper's unwrap: the sphere's bounding square in the image read as an orthographic view
// along the line of sight (the crop's centre and radius from the true outline, so only the
// mapping is judged): texel direction d -> normal n = normalize(w + d), w toward the camera.
void orthographic_crop_unwrap(const cv::Mat& linear, const CameraModel& cam, const Pose& T, const Rig& rig, int height,
                              cv::Mat& env, cv::Mat& conf) {
    const Vec3 S = T.to_camera(rig.sphere_center_m);
    const SphereOutline o = sphere_outline(cam, S, rig.sphere_radius_m);
    const Vec3 w_c = -normalized(S);  // toward the camera, camera frame
    // Image axes made orthogonal to w (x right, y down in the image).
    Vec3 ex = Vec3(1, 0, 0) - w_c * w_c[0];
    ex = normalized(ex);
    const Vec3 ey = normalized(w_c.cross(ex)) * -1.0;
    env = cv::Mat(height, 2 * height, CV_32FC3, cv::Scalar::all(0));
    conf = cv::Mat(height, 2 * height, CV_32F, cv::Scalar(0));
    for (int v = 0; v < height; ++v)
        for (int u = 0; u < 2 * height; ++u) {
            const Vec3 d_c = T.R * envmap_direction(u, v, 2 * height, height);
            const Vec3 h = w_c + d_c;
            if (cv::norm(h) < 1e-6) continue;
            const Vec3 n = normalized(h);
            if (n.dot(w_c) < 0.1) continue;  // the grazing rim, as min_cos_incidence
            const double x = o.outline_center_px.x + o.radius_px * n.dot(ex), y = o.outline_center_px.y + o.radius_px * n.dot(ey);
            if (x < 0 || y < 0 || x >= linear.cols - 1 || y >= linear.rows - 1) continue;
            const int x0 = int(x), y0 = int(y);
            const float fx = float(x - x0), fy = float(y - y0);
            const cv::Vec3f* r0 = linear.ptr<cv::Vec3f>(y0) + x0;
            const cv::Vec3f* r1 = linear.ptr<cv::Vec3f>(y0 + 1) + x0;
            env.at<cv::Vec3f>(v, u) = (r0[0] * (1 - fx) + r0[1] * fx) * (1 - fy) + (r1[0] * (1 - fx) + r1[1] * fx) * fy;
            conf.at<float>(v, u) = 1;
        }
}

void bench_unwrap() {
    const Scene& s = main_scene();
    const CameraModel& cam = s.studio->camera();
    const Rig& rig = s.studio->options().rig;
    const Response resp = s.studio->options().response;
    for (int h : {64, 128, 256}) {
        UnwrapOptions u;
        u.env_height = h;
        u.exposure_s = s.exposure;
        u.threads = 1;
        u.response = resp;
        const json t = time_it([&] { unwrap(s.frames[0], cam, rig, s.poses[0], u); });
        const cv::Mat truth = s.studio->truth_environment(h);
        std::vector<double> err;
        for (size_t i = 0; i < s.frames.size(); ++i) {
            const UnwrapResult r = unwrap(s.frames[i], cam, rig, s.poses[i], u);
            err.push_back(env_error(r.env, r.confidence, truth, s.exposure));
        }
        record("unwrap", "exact (mirror solve through the lens)", std::to_string(2 * h) + "x" + std::to_string(h), t,
               "luminance", "relative", median(err), false, h == 128);
    }
    // The baseline on the same linearised frame (the same LUT and exposure as the unwrap).
    const auto lut = resp.inverse_lut();
    auto linearise = [&](const cv::Mat& f) {
        cv::Mat lin(f.size(), CV_32FC3);
        for (int y = 0; y < f.rows; ++y)
            for (int x = 0; x < f.cols; ++x)
                for (int c = 0; c < 3; ++c)
                    lin.at<cv::Vec3f>(y, x)[c] = float(lut[f.at<cv::Vec3b>(y, x)[c]] / s.exposure / rig.sphere_reflectance[c]);
        return lin;
    };
    const cv::Mat truth = s.studio->truth_environment(128);
    cv::Mat env, conf;
    const cv::Mat lin0 = linearise(s.frames[0]);
    const json t = time_it([&] { orthographic_crop_unwrap(lin0, cam, s.poses[0], rig, 128, env, conf); });
    std::vector<double> err;
    for (size_t i = 0; i < s.frames.size(); ++i) {
        orthographic_crop_unwrap(linearise(s.frames[i]), cam, s.poses[i], rig, 128, env, conf);
        err.push_back(env_error(env, conf, truth, s.exposure));
    }
    record("unwrap", "paper: orthographic crop", "256x128", t, "luminance", "relative", median(err), true, false);
}

// ---------------------------------------------------------------- HDR

void bench_hdr() {
    const Scene& s = main_scene();
    const CameraModel& cam = s.studio->camera();
    const Rig& rig = s.studio->options().rig;
    const Response resp = s.studio->options().response;
    const std::vector<double> stops = {1.0 / 256, 1.0 / 32, 1.0 / 4, 1.0, 4.0};
    std::vector<Exposure> bracket;
    std::vector<cv::Mat> images;
    std::vector<float> times;
    for (size_t i = 0; i < stops.size(); ++i) {
        const double t = s.exposure * stops[i];
        bracket.push_back({s.studio->film(s.radiance[0], t, 301 + i), t, 1.0});
        images.push_back(bracket.back().frame);
        times.push_back(static_cast<float>(t));
    }
    const auto lut = resp.inverse_lut();
    cv::Mat curve(256, 1, CV_32FC3);
    for (int z = 0; z < 256; ++z) curve.at<cv::Vec3f>(z) = cv::Vec3f(lut[z], lut[z], lut[z]);
    const cv::Mat truth = s.studio->truth_environment(128);
    UnwrapOptions u;
    u.env_height = 128;
    u.threads = 1;
    // Each merge's radiance image unwrapped exactly: the error is the merge's.
    auto score = [&](const cv::Mat& radiance) {
        const UnwrapResult r = unwrap_radiance(radiance, cam, rig, s.poses[0], u);
        return env_error(r.env, r.confidence, truth, 0);
    };
    MergeOptions one;
    one.threads = 1;
    const int reps = std::max(3, g.reps / 2);
    {
        const json t = time_it([&] { merge_image(bracket, resp, one); }, reps);
        record("hdr", "ours, image space", "5 exposures", t, "luminance", "relative", score(merge_image(bracket, resp, one).radiance),
               false, false);
    }
    {
        DirectionMergeOptions d;
        d.env_height = 128;
        d.merge = one;
        const std::vector<Pose> poses(bracket.size(), s.poses[0]);
        const json t = time_it([&] { merge_directions(bracket, poses, cam, rig, resp, d); }, reps);
        const DirectionMergeResult m = merge_directions(bracket, poses, cam, rig, resp, d);
        record("hdr", "ours, direction space", "5 exposures", t, "luminance", "relative", env_error(m.env, m.confidence, truth, 0),
               false, true, {{"note", "includes the 5 unwraps"}});
    }
    cv::Mat out;
    auto deb = cv::createMergeDebevec();
    const json td = time_it([&] { deb->process(images, out, times, curve); }, reps);
    deb->process(images, out, times, curve);
    record("hdr", "OpenCV MergeDebevec", "5 exposures", td, "luminance", "relative", score(out), true, false);
    auto rob = cv::createMergeRobertson();
    const json tr = time_it([&] { rob->process(images, out, times, curve); }, reps);
    rob->process(images, out, times, curve);
    record("hdr", "OpenCV MergeRobertson", "5 exposures", tr, "luminance", "relative", score(out), true, false);
    // Response calibration: ours against OpenCV's CalibrateDebevec; error = max over codes
    // 32..250 of the relative error of the inverse response (normalised at code 128).
    auto curve_error = [&](const std::function<double(int)>& f) {
        double worst = 0;
        for (int z = 32; z <= 250; ++z) worst = std::max(worst, std::abs(f(z) / f(128) - lut[z] / lut[128]) / (lut[z] / lut[128]));
        return worst;
    };
    {
        const json t = time_it([&] { calibrate_response(bracket); }, 3);
        const Response r = calibrate_response(bracket);
        const auto l = r.inverse_lut();
        record("response", "ours, response calibration", "5 exposures", t, "inverse response", "relative (max)",
               curve_error([&](int z) { return double(l[z]); }), false, true);
    }
    {
        auto cal = cv::createCalibrateDebevec();
        cv::Mat c;
        const json t = time_it([&] { cal->process(images, c, times); }, 3);
        cal->process(images, c, times);
        record("response", "OpenCV CalibrateDebevec", "5 exposures", t, "inverse response", "relative (max)",
               curve_error([&](int z) { return double(c.at<cv::Vec3f>(z)[1]); }), true, false);
    }
}

// ---------------------------------------------------------------- diffuse, glossy, lights

cv::Mat irradiance_reference(const std::string& hdri) {
    static std::map<std::string, cv::Mat> cache;
    cv::Mat& r = cache[hdri];
    if (r.empty()) r = irradiance_brute_force(hdri_map(hdri, 64), 16, 0);
    return r;
}

void bench_diffuse() {
    const int h = 128;
    auto mean_error = [&](const std::function<cv::Mat(const cv::Mat&)>& method) {
        std::vector<double> e;
        for (const std::string& name : g.hdris) e.push_back(map_error(method(hdri_map(name, h)), irradiance_reference(name)).mean);
        return median(e);
    };
    const cv::Mat& env = hdri_map("sunset", h);
    for (int order : {1, 2, 4, 6, 8}) {
        const json t = time_it([&] { irradiance_sh(env, order, 32); });
        record("diffuse", "spherical harmonics", "order " + std::to_string(order), t, "irradiance", "relative (mean)",
               mean_error([&](const cv::Mat& m) { return irradiance_sh(m, order, 16); }), false, order == 2);
    }
    const json t = time_it([&] { irradiance_downscale_blur(env, 32); });
    record("diffuse", "paper: downscale and radial blur", "16 rows", t, "irradiance", "relative (mean)",
           mean_error([](const cv::Mat& m) { return irradiance_downscale_blur(m, 16); }), true, false);
    const json tb = time_it([&] { irradiance_brute_force(hdri_map("sunset", 32), 16, 1); }, 3);
    record("diffuse", "brute force (the reference)", "map 64x32", tb, "irradiance", "relative (mean)",
           mean_error([](const cv::Mat& m) { return irradiance_brute_force(envmap_resample(m, 32), 16, 0); }), true, false,
           {{"note", "the reference is brute force over the map at 128x64; this row sums the 64x32 map"}});
}

void bench_glossy() {
    const int h = g.quick ? 64 : 128;
    const cv::Mat& env = hdri_map("sunset", h);
    const cv::Mat& ref_env = hdri_map("sunset", 64);
    const PrefilterChain phong(h, default_phong_lobes());
    // Mean lobe error over the chain's levels of <= 32 rows, against brute force.
    auto chain_error = [&](const PrefilterChain& chain, const std::vector<cv::Mat>& levels) {
        double worst = 0;
        for (size_t i = 0; i < levels.size(); ++i) {
            if (levels[i].rows > 32) continue;
            worst = std::max(worst, map_error(levels[i], prefilter_brute_force(ref_env, chain.lobes()[i], levels[i].rows, 0)).mean);
        }
        return worst;
    };
    const std::string size = std::to_string(2 * h) + "x" + std::to_string(h);
    {
        const json t = time_it([&] { phong.apply(env); });
        record("glossy", "ours: Phong chain (pyramid)", size, t, "lobe", "relative (mean, worst level)", chain_error(phong, phong.apply(env)),
               false, true, {{"taps_M", phong.taps() / 1e6}});
    }
    {
        const PrefilterChain ggx(h, default_ggx_lobes());
        const json t = time_it([&] { ggx.apply(env); });
        record("glossy", "ours: GGX chain (pyramid)", size, t, "lobe", "relative (mean, worst level)", chain_error(ggx, ggx.apply(env)),
               false, false, {{"taps_M", ggx.taps() / 1e6}});
    }
    auto paper = [&] {
        std::vector<cv::Mat> out;
        for (size_t i = 0; i < phong.lobes().size(); ++i)
            out.push_back(radial_blur_3axis(envmap_resample(env, phong.level_height(int(i))), phong.lobes()[i]));
        return out;
    };
    const json t = time_it([&] { paper(); }, std::max(3, g.reps / 3));
    record("glossy", "paper: radial blur chain", size, t, "lobe", "relative (mean, worst level)", chain_error(phong, paper()), true, false);
}

void bench_lights() {
    struct Variant {
        std::string method;
        LightMethod m;
        bool baseline, chosen;
    };
    for (const Variant& v : {Variant{"paper: threshold and cluster", LightMethod::Paper, true, false},
                             Variant{"median cut", LightMethod::MedianCut, false, false},
                             Variant{"adaptive", LightMethod::Adaptive, false, true}}) {
        LightOptions o;
        o.method = v.m;
        const json t = time_it([&] { extract_lights(hdri_map("sunset", 128), o); });
        std::vector<double> dir, split;
        for (const std::string& name : g.hdris) {
            const cv::Mat& env = hdri_map(name, 128);
            const LightExtraction x = extract_lights(env, o);
            const DominantLight truth = find_dominant_light(hdri_map(name, 512));
            dir.push_back(x.lights.empty() ? 180.0 : rad2deg(angle_between(x.lights[0].direction, truth.direction)));
            // Energy split: lights + ambient against the whole map's irradiance.
            cv::Mat sum = irradiance_brute_force(envmap_resample(x.ambient, 64), 16, 0);
            for (int r = 0; r < sum.rows; ++r)
                for (int c = 0; c < sum.cols; ++c) {
                    const cv::Vec3d e = lights_irradiance(x.lights, envmap_direction(c, r, sum.cols, sum.rows));
                    sum.at<cv::Vec3f>(r, c) += cv::Vec3f(float(e[0]), float(e[1]), float(e[2]));
                }
            split.push_back(map_error(sum, irradiance_reference(name)).mean);
        }
        record("lights", v.method, "map 256x128", t, "brightest light direction", "deg", median(dir), v.baseline, v.chosen,
               {{"split_error", median(split)}});
    }
}

// ---------------------------------------------------------------- calibration

const Chessboard kBoard{10, 7, 0.03};
const CameraModel kCalTruth("LENSMODEL_OPENCV5", {620, 615, 322, 236, -0.28, 0.12, 0.0008, -0.0005, -0.06}, 640, 480);

std::vector<BoardView> board_views(const CameraModel& truth, int views, double noise, uint64_t seed) {
    const std::vector<Pose> poses = board_poses(truth, kBoard, views, seed);
    std::vector<BoardView> obs;
    for (int i = 0; i < views; ++i) obs.push_back({"view" + std::to_string(i), project_board(truth, kBoard, poses[i], noise, seed * 31 + i)});
    return obs;
}

void bench_calibration() {
    for (int views : {5, 12}) {
        const std::vector<BoardView> obs = board_views(kCalTruth, views, 0.3, 7 + views);
        IntrinsicsOptions o;
        o.reject_outliers = false;  // OpenCV has none: the same problem on both sides
        std::vector<double> ours_ms, cv_ms, ours_f, cv_f;
        const int reps = g.quick ? 2 : 4;
        IntrinsicsResult r;
        for (int i = 0; i < reps; ++i) {
            r = calibrate_intrinsics(obs, kBoard, 640, 480, o);
            ours_ms.push_back(1e3 * r.time_s);
            cv_ms.push_back(1e3 * r.opencv.time_s);
        }
        const auto& k = r.camera.intrinsics();
        const auto& t = kCalTruth.intrinsics();
        auto timing = [&](const std::vector<double>& ms) {
            return json{{"unit", "ms"}, {"runs", reps}, {"clock", "wall"}, {"wall_median", median(ms)}, {"wall_p25", quantile(ms, 0.25)},
                        {"wall_p75", quantile(ms, 0.75)}, {"note", "wall time of the solve as the stage measures it"}};
        };
        const std::string cfg = std::to_string(views) + " views, 0.3 px";
        record("calibration", "mrcal LENSMODEL_OPENCV5", cfg, timing(ours_ms), "focal length", "px", std::hypot(k[0] - t[0], k[1] - t[1]),
               false, views == 12, {{"rms_px", r.rms_all_px}});
        const auto& c = r.opencv.intrinsics;
        record("calibration", "OpenCV calibrateCamera", cfg, timing(cv_ms), "focal length", "px",
               c.size() >= 2 ? std::hypot(c[0] - t[0], c[1] - t[1]) : 1e3, true, false, {{"rms_px", r.opencv.rms_px}});
    }
}

// ---------------------------------------------------------------- whole frame

void bench_frame() {
    const Scene& s = main_scene();
    const CameraModel& cam = s.studio->camera();
    const Rig& rig = s.studio->options().rig;
    for (auto [env_h, tracking] : std::vector<std::pair<int, bool>>{{64, true}, {128, true}, {256, true}, {128, false}}) {
        ProbeOptions po;
        po.env_height = env_h;
        po.threads = 1;
        MarkerOptions mo;
        mo.response = po.response;
        mo.tracking = tracking;
        mo.threads = 1;
        Probe probe(cam, rig, po, marker_stage(cam, rig, mo));
        size_t k = 0;
        const size_t period = 2 * s.frames.size() - 2;
        const json t = time_it([&] {
            size_t i = k++ % period;
            if (i >= s.frames.size()) i = period - i;
            probe.process(s.frames[i], k / 30.0, s.exposure);
        }, std::max(g.reps, 12));
        const double err = env_error(probe.environment(), probe.confidence(), s.studio->truth_environment(env_h), s.exposure);
        const std::string cfg = "env " + std::to_string(2 * env_h) + "x" + std::to_string(env_h);
        record("frame", tracking ? "live probe, tracking crop" : "live probe, full-frame search", cfg, t, "map luminance",
               "relative", err, !tracking, tracking && env_h == 128);
    }
}

// ---------------------------------------------------------------- the stability map

// A failure cause: its values (the first the clean condition), and how a frame is made at a value.
struct Cause {
    std::string name, unit;
    std::vector<double> values;
    // The frame of orbit pose i at value x (8-bit RGB), through `scene` (which may be rebuilt).
    std::function<cv::Mat(const Scene& scene, size_t i, double x)> frame;
    // A scene of its own per value (rig or studio changes), or null: the main scene.
    std::function<std::unique_ptr<Scene>(double x)> scene;
    // The exposure the frame was filmed at, which the probe is told (a camera reports it),
    // or null: the scene's.
    std::function<double(const Scene& scene, double x)> exposure;
};

constexpr double kPoseBudgetMm = 10;    // the tag's position error that spoils the map
constexpr double kMapBudget = 0.25;     // median relative luminance error of the map
constexpr double kLightBudget = 0.25;   // the map over a lamp's disc, relative (see the light causes)
// The probe's confidence is the map's coverage (x its age's decay): a single view covers ~0.2
// of the sphere. So a drop, not a level, is what says something: below this fraction of the
// cause's clean value (its first) the probe has reported a problem.
constexpr double kConfidenceDrop = 0.5;
// A calibration whose projection uncertainty (1 sigma, worst of the centre and the corners)
// is above this has said its camera is not to be trusted (the pose and the unwrap then err).
constexpr double kCalibrationUncertaintyPx = 1.0;

json g_stability = json::array(), g_breaks = json::array();

// What the probe did with one value's frames, and how its map compares with the truth.
struct Outcome {
    double map_err = 1;
    double bound_share = 0;         // of the well-seen texels, held only as bounds (not scored)
    // The causes that change a light: the map over the lamp's disc against what it should
    // show there (relative; see each cause), which a lamp of a few degrees moves while the
    // median over the texels does not. NaN: not scored.
    double light_err = NAN;
    std::vector<double> pos, conf;  // pose error (mm) of the frames with a pose; confidence per frame
    std::map<std::string, int> states;
    int updated = 0;
    int lights_moving = 0;          // frames whose lighting flagged a light moving (ProbeResult::lights_moving)
    int map_changing = 0;           // frames whose unwrap changed a part of the map (ProbeResult::map_changing)
    double map_change = 0;          // the largest changed fraction of those frames (MapChange::changed_fraction)
    size_t frames = 0;
    std::string note;               // what else said so (a stage outside the probe), or empty
    // Other methods measured at the same value (the bracket's merges): their map error.
    std::map<std::string, double> methods;
};

void note_frame(Outcome& o, const ProbeResult& r, const Pose* truth) {
    ++o.states[probe_state_name(r.state)];
    o.updated += r.updated;
    o.lights_moving += r.lights_moving > 0;
    o.map_changing += r.map_changing;
    o.map_change = std::max(o.map_change, r.change.changed_fraction);
    o.conf.push_back(r.confidence);
    if (truth && r.pose_valid) o.pos.push_back(1000 * cv::norm(r.pose.t - truth->t));
    ++o.frames;
}

// The map's error against `truth` over the texels it measured: a texel whose samples were all
// clipped holds a lower bound, marked so in the map (clipped(): what the lighting treats as a
// clipped light), so it is not an error of the value; its share of the well-seen texels is
// reported beside (bound_share). Dim texels (dim()) are measured values, coarse ones: scored.
void score_map(Outcome& o, const Probe& probe, const cv::Mat& truth) {
    const WorldAccumulator& a = probe.accumulator();
    cv::Mat conf = a.confidence().clone();
    const cv::Mat clipped = a.clipped();
    double best = 0;
    cv::minMaxLoc(conf, nullptr, &best);
    int seen = 0, bounds = 0;
    for (int v = 0; v < conf.rows; ++v)
        for (int u = 0; u < conf.cols; ++u) {
            float& c = conf.at<float>(v, u);
            if (best <= 0 || c < 0.5 * best) continue;
            ++seen;
            if (clipped.at<uint8_t>(v, u)) c = 0, ++bounds;
        }
    o.bound_share = seen ? double(bounds) / seen : 0;
    o.map_err = bounds == seen ? 1.0 : env_error(a.environment(), conf, truth, 0);
}

constexpr double kLampRadiusM = 0.03;  // the light causes' lamp, 0.35 m from the ball: ~5 deg

// A map's mean luminance over the inner half of a lamp's disc (as seen from the ball's centre),
// over the texels seen well (`conf` >= half its best; empty: every texel); NaN when none is.
double lamp_luminance(const cv::Mat& env, const cv::Mat& conf, const Vec3& lamp_m, const Vec3& centre_m) {
    const Vec3 d = normalized(lamp_m - centre_m);
    const double half_angle = 0.5 * std::asin(kLampRadiusM / cv::norm(lamp_m - centre_m));
    double best = 0, sum = 0;
    int n = 0;
    if (!conf.empty()) cv::minMaxLoc(conf, nullptr, &best);
    for (int v = 0; v < env.rows; ++v)
        for (int u = 0; u < env.cols; ++u) {
            if (!conf.empty() && (best <= 0 || conf.at<float>(v, u) < 0.5 * best)) continue;
            if (angle_between(envmap_direction(u, v, env.cols, env.rows), d) > half_angle) continue;
            sum += luminance(cv::Vec3d(env.at<cv::Vec3f>(v, u)));
            ++n;
        }
    return n ? sum / n : NAN;
}

// The probe's run at one value: two clean frames build the map, then the frames under the
// cause: a probe that refuses them keeps a good map (and says so); one that takes them spoils it.
Outcome default_run(const Cause& cause, double x) {
    std::unique_ptr<Scene> own = cause.scene ? cause.scene(x) : nullptr;
    const Scene& s = own ? *own : main_scene();
    ProbeOptions po;
    po.threads = 1;
    Probe probe(s.studio->camera(), s.studio->options().rig, po);
    for (size_t i = 0; i < 2; ++i) probe.process(s.frames[i], i / 30.0, s.exposure);
    Outcome o;
    const double exposure = cause.exposure ? cause.exposure(s, x) : s.exposure;
    for (size_t i = 2; i < s.frames.size(); ++i) note_frame(o, probe.process(cause.frame(s, i, x), i / 30.0, exposure), &s.poses[i]);
    score_map(o, probe, s.studio->truth_environment(128));
    return o;
}

// Sweeps one cause (its own run, or the default one) and records every point and its breaking point.
void sweep(const Cause& cause, const std::function<Outcome(double)>& run = {}) {
    std::fprintf(stderr, "  stability: %s\n", cause.name.c_str());
    double breaking = NAN, clean_confidence = -1;
    std::string breaking_state;
    std::map<std::string, double> method_breaking;  // the other methods' first value over the map budget
    for (double x : cause.values) {
        const Outcome o = run ? run(x) : default_run(cause, x);
        for (const auto& [name, err] : o.methods)
            if (!method_breaking.count(name) || (std::isnan(method_breaking[name]) && err > kMapBudget))
                method_breaking[name] = err > kMapBudget ? x : NAN;
        std::string state;
        int most = -1;
        for (const auto& [name, count] : o.states)
            if (count > most) most = count, state = name;
        const double pose_err = o.pos.empty() ? NAN : median(o.pos);
        const double confidence = o.conf.empty() ? 0 : median(o.conf);
        if (clean_confidence < 0) clean_confidence = confidence;
        const bool over = o.map_err > kMapBudget || (!o.pos.empty() && pose_err > kPoseBudgetMm && o.updated > 0) ||
                          (!std::isnan(o.light_err) && o.light_err > kLightBudget);
        const bool said = state != "tracking" || confidence < kConfidenceDrop * clean_confidence || !o.note.empty() ||
                          o.lights_moving > 0 || o.map_changing > 0;
        const bool silent = over && !said;
        std::string there = o.note.empty() ? state : state + "; " + o.note;
        if (o.lights_moving > 0)
            there += "; light moving (" + std::to_string(o.lights_moving) + " of " + std::to_string(o.frames) + " frames)";
        if (o.map_changing > 0)
            there += "; map changing (" + std::to_string(o.map_changing) + " of " + std::to_string(o.frames) + " frames)";
        if (std::isnan(breaking) && over) breaking = x, breaking_state = there;
        json p = {{"cause", cause.name}, {"unit", cause.unit}, {"value", x}, {"method", "live probe (defaults)"},
                  {"map_error", o.map_err}, {"map_budget", kMapBudget}, {"bound_share", o.bound_share},
                  {"light_error", std::isnan(o.light_err) ? json(nullptr) : json(o.light_err)},
                  {"light_budget", kLightBudget},
                  {"pose_error_mm", o.pos.empty() ? json(nullptr) : json(pose_err)}, {"pose_budget_mm", kPoseBudgetMm},
                  {"state", state}, {"states", o.states}, {"confidence", confidence}, {"frames_taken", o.updated},
                  {"frames", o.frames}, {"lights_moving_frames", o.lights_moving},
                  {"map_changing_frames", o.map_changing}, {"map_change", o.map_change}, {"over_budget", over}, {"reported", said},
                  {"silent_failure", silent}};
        if (there != state) p["note"] = there.substr(state.size() + 2);
        if (!o.methods.empty()) p["methods"] = o.methods;
        std::fprintf(stderr, "    %-10g map %.3f (bounds %.2f) light %.2f pose %6.2f mm  %-22s conf %.2f taken %d/%zu%s%s%s\n", x,
                     o.map_err, o.bound_share, o.light_err, pose_err, state.c_str(), confidence, o.updated, o.frames, there == state ? "" : "  ",
                     there == state ? "" : there.c_str() + state.size() + 2, silent ? "  SILENT" : "");
        g_stability.push_back(p);
    }
    g_breaks.push_back({{"cause", cause.name}, {"unit", cause.unit}, {"method", "live probe (defaults)"},
                        {"breaking_value", std::isnan(breaking) ? json(nullptr) : json(breaking)},
                        {"state_there", std::isnan(breaking) ? json(nullptr) : json(breaking_state)},
                        {"swept", {cause.values.front(), cause.values.back()}}});
    for (const auto& [name, at] : method_breaking)
        g_breaks.push_back({{"cause", cause.name}, {"unit", cause.unit}, {"method", name},
                            {"breaking_value", std::isnan(at) ? json(nullptr) : json(at)}, {"state_there", nullptr},
                            {"swept", {cause.values.front(), cause.values.back()}}});
}

cv::Mat jpeg_roundtrip(const cv::Mat& rgb, int quality) {
    cv::Mat bgr, out;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    std::vector<uchar> buf;
    cv::imencode(".jpg", bgr, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
    cv::cvtColor(cv::imdecode(buf, cv::IMREAD_COLOR), out, cv::COLOR_BGR2RGB);
    return out;
}

// The values of a cause: `full` in a full run, every other one (first and last kept) when quick.
std::vector<double> values(std::vector<double> full) {
    if (!g.quick || full.size() <= 3) return full;
    std::vector<double> v;
    for (size_t i = 0; i < full.size(); i += 2) v.push_back(full[i]);
    if (v.back() != full.back()) v.push_back(full.back());
    return v;
}

void stability_map() {
    const int frames = g.quick ? 4 : 6;
    auto scene_with = [frames](const std::function<void(StudioOptions&)>& change) {
        StudioOptions o = realistic("sunset");
        change(o);
        return make_scene(o, g.width, g.height, frames);
    };
    std::vector<Cause> causes;
    causes.push_back({"sensor noise", "sigma (linear, of full scale)", values({0.002, 0.01, 0.02, 0.05, 0.1, 0.2}),
                      [](const Scene& s, size_t i, double) { return s.frames[i]; },
                      [&](double x) { return scene_with([x](StudioOptions& o) { o.noise_sigma = x; }); }});
    causes.push_back({"motion blur", "px (horizontal, linear light)", values({0, 2, 4, 8, 16, 32}),
                      [](const Scene& s, size_t i, double x) {
                          if (x < 1) return s.frames[i];
                          const int len = int(x);
                          cv::Mat kernel(1, len, CV_32F, cv::Scalar(1.0 / len)), blurred;
                          cv::filter2D(s.radiance[i], blurred, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
                          return s.studio->film(blurred, s.exposure, 500 + i);
                      }, nullptr});
    causes.push_back({"exposure", "stops from the suggested", values({-8, -6, -4, -2, 0, 2, 4, 6}),
                      [](const Scene& s, size_t i, double x) { return s.studio->film(s.radiance[i], s.exposure * std::pow(2.0, x), 600 + i); },
                      nullptr});
    causes.push_back({"JPEG quality", "quality", values({100, 75, 50, 25, 10, 5, 2}),
                      [](const Scene& s, size_t i, double x) { return jpeg_roundtrip(s.frames[i], int(x)); }, nullptr});
    causes.push_back({"marker occlusion", "fraction of the tag's width hidden", values({0, 0.1, 0.2, 0.3, 0.5, 0.7}),
                      [](const Scene& s, size_t i, double x) {
                          cv::Mat f = s.frames[i].clone();
                          if (x <= 0) return f;
                          // A grey card over the tag from its left edge (in M), x of its width.
                          const double h = s.studio->options().rig.marker_size_m / 2 * 1.3;
                          const double right = -h + x * 2 * h;
                          std::vector<cv::Point> poly;
                          for (const Vec3& p : {Vec3(-h, -h, 0.001), Vec3(right, -h, 0.001), Vec3(right, h, 0.001), Vec3(-h, h, 0.001)}) {
                              const cv::Point2d q = s.studio->camera().project(s.poses[i].to_camera(p));
                              poly.emplace_back(int(std::lround(q.x)), int(std::lround(q.y)));
                          }
                          cv::fillConvexPoly(f, poly, cv::Scalar(128, 120, 110));
                          return f;
                      }, nullptr});
    causes.push_back({"sphere size", "sphere radius, mm (its image ~ 2.1 px per mm)", values({30, 20, 12, 8, 5, 3}),
                      [](const Scene& s, size_t i, double) { return s.frames[i]; },
                      [&](double x) {
                          return scene_with([x](StudioOptions& o) {
                              o.rig.sphere_radius_m = x / 1000;
                              o.rig.sphere_center_m[2] = std::max(o.rig.sphere_center_m[2], x / 1000 + 0.005);
                          });
                      }});
    causes.push_back({"marker size", "tag edge, mm", values({100, 70, 50, 35, 25, 15}),
                      [](const Scene& s, size_t i, double) { return s.frames[i]; },
                      [&](double x) { return scene_with([x](StudioOptions& o) { o.rig.marker_size_m = x / 1000; }); }});
    causes.push_back({"sphere offset error in the rig", "mm (the rig the probe is given, across)", values({0, 1, 2, 4, 8, 16}),
                      [](const Scene& s, size_t i, double) { return s.frames[i]; }, nullptr});
    causes.push_back({"grazing view of the marker", "camera elevation over the table, deg", values({32, 25, 20, 16, 12, 8}),
                      [](const Scene& s, size_t i, double) { return s.frames[i]; },
                      [frames](double x) {
                          return make_scene(realistic("sunset"), g.width, g.height, frames,
                                            [x](SequenceOptions& q) { q.orbit_height_m = q.orbit_radius_m * std::tan(deg2rad(x)); });
                      }});
    causes.push_back({"too few calibration views", "board views (OPENCV5, 0.3 px corner noise)", values({12, 8, 6, 5, 4, 3}),
                      [](const Scene& s, size_t i, double) { return s.frames[i]; }, nullptr});
    causes.push_back({"a light moving fast", "deg per frame (a lamp circling the ball)", values({0, 1, 2, 5, 10, 20}),
                      [](const Scene& s, size_t i, double) { return s.frames[i]; }, nullptr});
    causes.push_back({"a light switched off", "frames since a lamp near the ball went off", values({1, 2, 3, 4, 6, 8}),
                      [](const Scene& s, size_t i, double) { return s.frames[i]; }, nullptr});
    causes.push_back({"bracket misalignment", "deg (camera rotation between a hand-held bracket's members)",
                      values({0, 0.25, 0.5, 1, 2, 4}), [](const Scene& s, size_t i, double) { return s.frames[i]; }, nullptr});
    causes[2].exposure = [](const Scene& s, double x) { return s.exposure * std::pow(2.0, x); };

    for (const Cause& c : causes) {
        if (!g.cause.empty() && c.name.find(g.cause) == std::string::npos) continue;
        if (c.name == "sphere offset error in the rig") {
            // The probe is given a rig whose sphere sits x mm off (along +y of M).
            sweep(c, [](double x) {
                const Scene& s = main_scene();
                Rig wrong = s.studio->options().rig;
                wrong.sphere_center_m[1] += x / 1000;
                ProbeOptions po;
                po.threads = 1;
                Probe probe(s.studio->camera(), wrong, po);
                Outcome o;
                for (size_t i = 0; i < s.frames.size(); ++i) note_frame(o, probe.process(s.frames[i], i / 30.0, s.exposure), nullptr);
                score_map(o, probe, s.studio->truth_environment(128));
                return o;
            });
        } else if (c.name == "too few calibration views") {
            // The probe runs with the camera calibrated from x views of a board (the studio's
            // pinhole camera filmed the frames; the calibration fits OPENCV5, as `calibrate
            // camera` does by default). The calibration says so by its projection uncertainty.
            sweep(c, [](double x) {
                const Scene& s = main_scene();
                const CameraModel& truth = s.studio->camera();
                Outcome o;
                IntrinsicsOptions io;
                io.opencv_baseline = false;
                std::vector<BoardView> views;
                const std::vector<Pose> poses = board_poses(truth, kBoard, int(x), 41);
                for (int k = 0; k < int(x); ++k)
                    views.push_back({"view" + std::to_string(k), project_board(truth, kBoard, poses[k], 0.3, 4100 + k)});
                IntrinsicsResult cal;
                try {
                    cal = calibrate_intrinsics(views, kBoard, truth.width(), truth.height(), io);
                } catch (const Error& e) {
                    o.note = std::string("calibration refused: ") + e.what();
                    return o;
                }
                double worst = 0;
                for (const ProjectionUncertainty& u : cal.uncertainty) worst = std::max(worst, u.sigma_px);
                if (worst > kCalibrationUncertaintyPx)
                    o.note = "calibration: projection uncertainty " + std::to_string(worst).substr(0, 4) + " px";
                ProbeOptions po;
                po.threads = 1;
                Probe probe(cal.camera, s.studio->options().rig, po);
                for (size_t i = 0; i < s.frames.size(); ++i) note_frame(o, probe.process(s.frames[i], i / 30.0, s.exposure), &s.poses[i]);
                score_map(o, probe, s.studio->truth_environment(128));
                return o;
            });
        } else if (c.name == "bracket misalignment") {
            // A hand-held bracket of the HDR stage's five exposures (1/256 .. 4 x the suggested):
            // each member filmed with the camera turned x degrees about its centre from the one
            // before, in a fixed zigzag of axes (the tag and the ball move x * ~f px in the image).
            // Three merges of the same stack against the truth (the map budget): ours in direction
            // space with each member's tag pose (a member whose tag does not read takes its
            // neighbour's, bracket_poses_from_tag), ours assuming a still camera (every member at
            // the middle member's pose), OpenCV MergeDebevec on the image stack (unwrapped at that
            // pose); and the live probe fed two clean frames, then the bracket twice (it
            // recognises the bracket; its short members' tags do not read, so it carries poses).
            sweep(c, [](double x) {
                const Scene& s = main_scene();
                const CameraModel& cam = s.studio->camera();
                const Rig& rig = s.studio->options().rig;
                const Response resp = s.studio->options().response;
                const std::vector<double> stops = {1.0 / 256, 1.0 / 32, 1.0 / 4, 1.0, 4.0};
                const std::vector<Vec3> axes = {Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(-1, 0, 0.3), Vec3(0.7, 0.7, 0)};
                std::vector<Exposure> bracket;
                std::vector<cv::Mat> images;
                std::vector<float> times;
                std::vector<Pose> truth_poses;
                Pose pose = s.poses[0];
                for (size_t k = 0; k < stops.size(); ++k) {
                    if (k > 0 && x > 0) {
                        cv::Matx33d turn;
                        cv::Rodrigues(cv::Vec3d(normalized(axes[k]) * deg2rad(x)), turn);
                        pose.R = turn * pose.R;  // about the camera's centre: x_c' = turn (R x + t)
                        pose.t = turn * pose.t;
                    }
                    truth_poses.push_back(pose);
                    const double t = s.exposure * stops[k];
                    bracket.push_back({s.studio->film(s.studio->render_radiance(pose), t, 901 + k), t, 1.0});
                    images.push_back(bracket.back().frame);
                    times.push_back(static_cast<float>(t));
                }
                const cv::Mat truth = s.studio->truth_environment(128);
                Outcome o;
                DirectionMergeOptions d;
                d.env_height = 128;
                d.merge.threads = 1;
                try {
                    const std::vector<Pose> tag = bracket_poses_from_tag(images, cam, rig, resp, "bracket");
                    const DirectionMergeResult m = merge_directions(bracket, tag, cam, rig, resp, d);
                    o.methods["ours, direction space (tag poses)"] = env_error(m.env, m.confidence, truth, 0);
                    const Pose middle = tag[3];
                    const DirectionMergeResult still = merge_directions(bracket, std::vector<Pose>(bracket.size(), middle), cam, rig, resp, d);
                    o.methods["ours, direction space (assumes a still camera)"] = env_error(still.env, still.confidence, truth, 0);
                    const auto lut = resp.inverse_lut();
                    cv::Mat curve(256, 1, CV_32FC3), radiance;
                    for (int z = 0; z < 256; ++z) curve.at<cv::Vec3f>(z) = cv::Vec3f(lut[z], lut[z], lut[z]);
                    cv::createMergeDebevec()->process(images, radiance, times, curve);
                    UnwrapOptions u;
                    u.env_height = 128;
                    u.threads = 1;
                    const UnwrapResult r = unwrap_radiance(radiance, cam, rig, middle, u);
                    o.methods["OpenCV MergeDebevec (image stack)"] = env_error(r.env, r.confidence, truth, 0);
                } catch (const Error& e) {
                    o.note = std::string("merges refused: ") + e.what();
                }
                ProbeOptions po;
                po.threads = 1;
                Probe probe(cam, rig, po);
                for (size_t i = 0; i < 2; ++i) probe.process(s.frames[i], i / 30.0, s.exposure);
                for (int pass = 0; pass < 2; ++pass)
                    for (size_t k = 0; k < bracket.size(); ++k)
                        note_frame(o, probe.process(bracket[k].frame, (2 + pass * bracket.size() + k) / 30.0, bracket[k].exposure_s),
                                   &truth_poses[k]);
                probe.flush();
                score_map(o, probe, truth);
                return o;
            });
        } else if (c.name == "a light moving fast") {
            // A lamp beside the ball, in range (the map measures it), two still frames, then it
            // circles the ball x degrees a frame; the light error is the map's luminance over the
            // lamp's disc where it now is against the truth's there, relative (a map that lags smears it).
            sweep(c, [frames](double x) {
                const Scene& s = main_scene();
                ProbeOptions po;
                po.threads = 1;
                Probe probe(s.studio->camera(), s.studio->options().rig, po);
                Outcome o;
                const Vec3 centre = s.studio->options().rig.sphere_center_m;
                const double lamp = 0.6 / (s.exposure * 0.8);  // reads 0.6 of full scale off the ball
                Vec3 where;
                std::unique_ptr<Studio> world;
                for (int i = 0; i < frames; ++i) {
                    StudioOptions so = realistic("sunset");
                    const double az = deg2rad(std::max(0, i - 1) * x);
                    where = centre + Vec3(0.25 * std::cos(az), 0.25 * std::sin(az), 0.25);
                    so.point_lights.push_back({where, kLampRadiusM, Vec3(lamp, lamp, lamp)});
                    world = std::make_unique<Studio>(so, s.studio->camera());
                    const cv::Mat f = world->film(world->render_radiance(s.poses[i]), s.exposure, 700 + i);
                    const ProbeResult r = probe.process(f, i / 30.0, s.exposure);
                    if (i >= 2) note_frame(o, r, &s.poses[i]);
                }
                const cv::Mat truth = world->truth_environment(128);
                score_map(o, probe, truth);
                const double seen = lamp_luminance(probe.environment(), probe.confidence(), where, centre);
                const double should = lamp_luminance(truth, cv::Mat(), where, centre);
                o.light_err = std::isnan(seen) ? 1.0 : std::abs(seen - should) / should;
                return o;
            });
        } else if (c.name == "a light switched off") {
            // A lamp beside the ball, 8x brighter than the frame holds (a main light: clipped),
            // lights the first two frames, then is off: the value is how many frames ago. One run,
            // scored after each off frame: the light error is what the map still shows over the
            // lamp's disc above the sky behind it, relative to what it showed while the lamp was on.
            auto outcomes = std::make_shared<std::map<double, Outcome>>();
            sweep(c, [outcomes, &c](double x) {
                if (outcomes->empty()) {
                    const int n = int(c.values.back());
                    const Scene& off = main_scene();
                    const Vec3 centre = off.studio->options().rig.sphere_center_m, where = centre + Vec3(0, 0.25, 0.25);
                    const double lamp = 8 * 1.125 / off.exposure;
                    StudioOptions lit = realistic("sunset");
                    lit.point_lights.push_back({where, kLampRadiusM, Vec3(lamp, lamp, lamp)});
                    const std::unique_ptr<Scene> on = make_scene(lit, g.width, g.height, 2);
                    ProbeOptions po;
                    po.threads = 1;
                    Probe probe(off.studio->camera(), off.studio->options().rig, po);
                    for (size_t i = 0; i < 2; ++i) probe.process(on->frames[i], i / 30.0, on->exposure);
                    const double shown = lamp_luminance(probe.environment(), probe.confidence(), where, centre);
                    const cv::Mat truth = off.studio->truth_environment(128);
                    const double sky = lamp_luminance(truth, cv::Mat(), where, centre);  // what is there without the lamp
                    for (int k = 1; k <= n; ++k) {
                        // Off frames along the same slow orbit, back and forth over the main scene's poses.
                        const size_t period = 2 * off.frames.size() - 2;
                        size_t i = (k + 1) % period;
                        if (i >= off.frames.size()) i = period - i;
                        Outcome o;
                        note_frame(o, probe.process(off.frames[i], (k + 1) / 30.0, on->exposure), &off.poses[i]);
                        score_map(o, probe, truth);
                        const double still = lamp_luminance(probe.environment(), probe.confidence(), where, centre);
                        o.light_err = std::isnan(still) || std::isnan(shown) || shown <= sky ? 1.0 : std::abs(still - sky) / (shown - sky);
                        (*outcomes)[k] = o;
                    }
                }
                return outcomes->at(x);
            });
        } else {
            sweep(c);
        }
    }
}

// ---------------------------------------------------------------- model no more than the scene needs

json model_choice() {
    json out = json::array();
    const std::vector<int> orders = {1, 2, 4, 6, 8};  // sh_order_for_budget's ladder
    for (const std::string& name : g.hdris) {
        const cv::Mat& env = hdri_map(name, 128);
        const ShOrderChoice pick = sh_order_for_budget(env, irradiance_reference(name));
        const auto it = std::find(orders.begin(), orders.end(), pick.order);
        auto err_at = [&](int k) { return map_error(irradiance_sh(env, k, 16), irradiance_reference(name)).mean; };
        json row = {{"hdri", name}, {"quantity", "SH order (irradiance within 1% mean)"}, {"picked", pick.order},
                    {"error_picked", pick.error.mean}, {"met", pick.met}, {"error_unit", "relative (mean)"}};
        if (it != orders.begin()) row["less"] = {{"value", *(it - 1)}, {"error", err_at(*(it - 1))}};
        if (it + 1 != orders.end()) row["more"] = {{"value", *(it + 1)}, {"error", err_at(*(it + 1))}};
        out.push_back(row);

        // Lights: how many the adaptive method keeps, against one fewer and one more allowed.
        auto split = [&](int max_lights, int* kept) {
            LightOptions o;
            o.max_lights = max_lights;
            const LightExtraction x = extract_lights(env, o);
            if (kept) *kept = int(x.lights.size());
            cv::Mat sum = irradiance_brute_force(envmap_resample(x.ambient, 64), 16, 0);
            for (int r = 0; r < sum.rows; ++r)
                for (int c = 0; c < sum.cols; ++c) {
                    const cv::Vec3d e = lights_irradiance(x.lights, envmap_direction(c, r, sum.cols, sum.rows));
                    sum.at<cv::Vec3f>(r, c) += cv::Vec3f(float(e[0]), float(e[1]), float(e[2]));
                }
            return std::pair<double, double>(map_error(sum, irradiance_reference(name)).mean, x.explained_share);
        };
        int kept = 0;
        const auto [e, share] = split(LightOptions().max_lights, &kept);
        json lrow = {{"hdri", name}, {"quantity", "lights (adaptive)"}, {"picked", kept}, {"error_picked", e},
                     {"explained_share_picked", share}, {"error_unit", "irradiance split, relative (mean)"}};
        if (kept > 1) {
            const auto [el, sl] = split(kept - 1, nullptr);
            lrow["less"] = {{"value", kept - 1}, {"error", el}, {"explained_share", sl}};
        }
        {
            // One more: the adaptive method stops by itself; the median cut at kept + 1 lights
            // is the nearest "one more" (its own split error).
            LightOptions o;
            o.method = LightMethod::MedianCut;
            o.max_lights = kept + 1;
            const LightExtraction x = extract_lights(env, o);
            lrow["more"] = {{"value", int(x.lights.size())}, {"explained_share", x.explained_share}, {"method", "median cut"}};
        }
        out.push_back(lrow);
    }
    // The map size env_height_for_sphere picks for the ball's image (the unwrap's rule), against
    // one step smaller and larger: one frame of the studio per HDRI, unwrapped at each height,
    // upsampled to the largest and compared there with the truth (relative L1 of the luminance
    // over the well-seen texels: what the smaller maps blur away). The mean, not the median:
    // a coarse map errs at the edges of lights and shapes, which are few texels.
    for (const std::string& name : g.hdris)
      for (const bool ideal : {false, true}) {
        // The ideal studio too: the realistic world's own errors (lens blur, noise) may hide what the map size loses.
        StudioOptions so = realistic(name);
        if (ideal) so.ideal();
        const std::unique_ptr<Scene> scene = make_scene(so, g.width, g.height, 1);
        const Scene& s = *scene;
        const Rig& rig = s.studio->options().rig;
        const double radius_px =
            sphere_outline(s.studio->camera(), s.poses[0].to_camera(rig.sphere_center_m), rig.sphere_radius_m).radius_px;
        const int picked = env_height_for_sphere(radius_px);
        const int fine = 2 * picked;
        const cv::Mat truth = s.studio->truth_environment(fine);
        auto err_at = [&](int h) {
            UnwrapOptions u;
            u.env_height = h;
            u.exposure_s = s.exposure;
            u.response = s.studio->options().response;
            u.threads = 1;
            const UnwrapResult r = unwrap(s.frames[0], s.studio->camera(), rig, s.poses[0], u);
            const cv::Mat env = envmap_resample(r.env, fine);
            cv::Mat conf;
            cv::resize(r.confidence, conf, env.size(), 0, 0, cv::INTER_NEAREST);
            double best = 0, diff = 0, sum = 0;
            cv::minMaxLoc(conf, nullptr, &best);
            for (int v = 0; v < fine; ++v)
                for (int c = 0; c < 2 * fine; ++c) {
                    const double t = luminance(cv::Vec3d(truth.at<cv::Vec3f>(v, c)));
                    // Texels the frame clipped are bounds, not values (as env_error).
                    if (conf.at<float>(v, c) < 0.5 * best || t * s.exposure * 0.8 > 0.9) continue;
                    const double w = envmap_texel_solid_angle(v, 2 * fine, fine);
                    diff += w * std::abs(luminance(cv::Vec3d(env.at<cv::Vec3f>(v, c))) - t);
                    sum += w * t;
                }
            return sum > 0 ? diff / sum : 1.0;
        };
        json mrow = {{"hdri", name}, {"world", ideal ? "ideal" : "realistic"}, {"quantity", "map size (env_height_for_sphere)"},
                     {"picked", picked}, {"error_picked", err_at(picked)},
                     {"sphere_radius_px", radius_px}, {"error_unit", "luminance, relative L1 at " + std::to_string(fine) + " rows"}};
        if (picked > 16) mrow["less"] = {{"value", picked / 2}, {"error", err_at(picked / 2)}};
        mrow["more"] = {{"value", fine}, {"error", err_at(fine)}};
        out.push_back(mrow);
    }
    // The lens model `calibrate camera --lensmodel auto` picks, with every candidate's held-out RMS.
    struct Set {
        std::string name;
        CameraModel truth;
    };
    for (const Set& set : {Set{"synthetic OPENCV5 (strong distortion), 12 views", kCalTruth},
                           Set{"synthetic pinhole, 12 views", CameraModel("LENSMODEL_PINHOLE", {620, 615, 322, 236}, 640, 480)}}) {
        IntrinsicsOptions o;
        o.lensmodel = "auto";
        const IntrinsicsResult r = calibrate_intrinsics(board_views(set.truth, 12, 0.3, 99), kBoard, 640, 480, o);
        json cands = json::array();
        for (const ModelCandidate& c : r.candidates)
            cands.push_back({{"lensmodel", c.lensmodel}, {"fit_rms_px", c.fit_rms_px}, {"heldout_rms_px", c.heldout_rms_px}});
        out.push_back({{"set", set.name}, {"quantity", "lens model (--lensmodel auto)"}, {"picked", r.camera.lensmodel()},
                       {"selection", r.selection}, {"candidates", cands}});
    }
    return out;
}

// ---------------------------------------------------------------- machine

std::string cpu_model() {
    std::ifstream f("/proc/cpuinfo");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("model name", 0) == 0) {
            const size_t c = line.find(':');
            return c == std::string::npos ? line : line.substr(c + 2);
        }
    return "unknown";
}

int usage(const char* why) {
    std::fprintf(stderr, "pt_bench_suite: %s\nusage: pt_bench_suite --out FILE.json [--quick] [--commit SHA] [--only STAGE,...] [--cause TEXT]\n"
                 "  --cause TEXT: only the stability causes whose name contains TEXT\n", why);
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    std::string out, commit = "unknown", only;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--quick") g.quick = true;
        else if (a == "--out" && i + 1 < argc) out = argv[++i];
        else if (a == "--commit" && i + 1 < argc) commit = argv[++i];
        else if (a == "--only" && i + 1 < argc) only = argv[++i];
        else if (a == "--cause" && i + 1 < argc) g.cause = argv[++i];
        else return usage(("unknown argument " + a).c_str());
    }
    if (out.empty()) return usage("--out FILE is required");
    if (g.quick) {
        g.width = 640, g.height = 360, g.reps = 5, g.frames = 4;
        g.hdris = {"sunset", "interior"};
    } else {
        g.hdris.assign(std::begin(fixtures::kHdris), std::end(fixtures::kHdris));
    }
    cv::setNumThreads(1);  // one core: OpenCV's own threads off too
    auto wanted = [&](const char* stage) { return only.empty() || ("," + only + ",").find(std::string(",") + stage + ",") != std::string::npos; };
    const double t0 = now_ms();
    json model;
    try {
        std::fprintf(stderr, "pt_bench_suite: %s run, frames %dx%d, %d timed runs per method\n", g.quick ? "quick" : "full", g.width,
                     g.height, g.reps);
        const std::vector<std::pair<const char*, void (*)()>> stages = {
            {"tracking", bench_tracking}, {"sphere", bench_sphere},   {"unwrap", bench_unwrap},
            {"hdr", bench_hdr}, {"diffuse", bench_diffuse}, {"glossy", bench_glossy},
            {"lights", bench_lights},     {"calibration", bench_calibration}, {"frame", bench_frame}};
        for (const auto& [name, fn] : stages)
            if (wanted(name)) fn();
        if (wanted("stability")) stability_map();
        if (wanted("model")) model = model_choice();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "pt_bench_suite: %s\n", e.what());
        return 1;
    }
    json doc = {{"format", "probetool-bench"}, {"version", 1}, {"quick", g.quick}, {"commit", commit},
                {"machine", {{"cores", std::thread::hardware_concurrency()}, {"cpu_model", cpu_model()}}},
                {"studio", {{"world", "realistic (StudioOptions defaults)"}, {"frame", std::to_string(g.width) + "x" + std::to_string(g.height)},
                            {"camera", "pinhole, 60 deg horizontal"}, {"frames", g.frames}, {"hdri", "sunset"}}},
                {"hdris", g.hdris}, {"threads", 1}, {"records", g_records},
                {"stability", {{"budgets", {{"map_error", kMapBudget}, {"pose_error_mm", kPoseBudgetMm}, {"light_error", kLightBudget},
                                           {"confidence_drop", kConfidenceDrop}}},
                               {"points", g_stability}, {"breaking_points", g_breaks}}},
                {"model_choice", model.is_null() ? json::array() : model}, {"run_s", (now_ms() - t0) / 1000}};
    try {
        write_json_file(doc, out);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "pt_bench_suite: %s\n", e.what());
        return 1;
    }
    std::fprintf(stderr, "pt_bench_suite: wrote %s (%.0f s)\n", out.c_str(), (now_ms() - t0) / 1000);
    return 0;
}
