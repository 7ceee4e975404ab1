#include "calibration/sphere_frames.hpp"
#include "core/error.hpp"
#include "core/rgb8.hpp"
#include "imageio/imageio.hpp"
#include "marker/marker.hpp"
#include "sphere/sphere.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace pt {

bool detect_tag_corners(const cv::Mat& image, const Rig& rig, std::vector<cv::Point2d>* corners) {
    require(image.depth() == CV_8U, "detect_tag_corners: 8-bit image required");
    cv::Mat grey;
    if (image.channels() == 1)
        grey = image;
    else
        cv::cvtColor(to_rgb8(image, "detect_tag_corners"), grey, cv::COLOR_RGB2GRAY);
    // The marker stage's detector at full resolution (sub-pixel corners, mrcal's pixel
    // centres); detection alone does not use the camera model, any model of the size will do.
    MarkerOptions o;
    o.decimation = 1.0f;
    MarkerTracker tracker(CameraModel::pinhole_from_fov(grey.cols, grey.rows, 60), rig, o);
    Corners found;
    if (!tracker.detect(grey, cv::Rect(), found)) return false;
    corners->assign(found.begin(), found.end());
    return true;
}

bool edge_refined_tag_corners(const cv::Mat& frame, const CameraModel& camera, const Rig& rig, std::vector<cv::Point2d>& corners) {
    MarkerTracker tracker(camera, rig);  // one per frame: no smoothing or tracking crop across frames
    const MarkerObservation o = tracker.track(frame);
    if (!o.found || o.edge_points == 0) return false;
    corners.clear();
    for (const Vec3& c : tag_corners_m(rig.marker_size_m)) corners.push_back(camera.project(o.pose_raw.to_camera(c)));
    return true;
}

namespace {

// The rim's inlier points into the view; false (and why) when the rim cannot be measured.
bool measure_view_rim(const cv::Mat& image, const CameraModel& camera, const Pose& T, const Vec3& center_m, double radius_m,
                      const RimOptions& rim, SphereView& view, std::string& why) {
    const RimMeasurement m = measure_sphere_rim(image, camera, T, center_m, radius_m, rim);
    view.edge_pixels.clear();
    view.rejected_edge_pixels.clear();
    for (size_t k = 0; k < m.edges.size(); ++k)
        (k < m.inlier.size() && m.inlier[k] ? view.edge_pixels : view.rejected_edge_pixels).push_back(m.edges[k].point);
    view.rim_arcs_inside = m.arcs_dropped;
    view.rim_rival_score = m.rival_score, view.rim_rival_mean_px = m.rival_mean_px, view.rim_rival_max_px = m.rival_max_px;
    why = m.why;
    return m.ok;
}

// The prior's uncertainty in pixels at the sphere's distance: centre and radius.
void rim_bands(const CameraModel& camera, const Pose& T, const Vec3& center_m, double radius_m, double centre_tol_m,
               double radius_tol_m, RimOptions& rim) {
    const double d = cv::norm(T.to_camera(center_m)), px = camera.focal_length_px() / d;
    rim.band_px = std::clamp(px * centre_tol_m + 3, 3.0, 400.0);
    rim.radius_band_px = px * (radius_tol_m + radius_m * centre_tol_m / d) + 2;
}

}  // namespace

SphereFramesResult calibrate_sphere_frames(const std::vector<std::string>& paths, const CameraModel& camera,
                                           const Rig& nominal_rig, const SphereFramesOptions& options,
                                           const std::function<bool(double, const char*)>& progress) {
    nominal_rig.validate("rig");
    require(options.guess_tolerance_m > 0 && options.radius_tolerance_m >= 0, "sphere: guess_tolerance_m must be > 0, radius_tolerance_m >= 0");
    // A ball resting on the tag's plane is one radius above it: the guess's height is known.
    Rig nominal = nominal_rig;
    if (options.solve.rests_on_tag_plane) nominal.sphere_center_m[2] = nominal.sphere_radius_m;
    SphereFramesResult out;
    std::vector<cv::Mat> images;
    auto step = [&](double f, const char* stage) {
        if (progress && !progress(f, stage)) fail(Status::Cancelled, "sphere calibration cancelled");
    };
    RimOptions rim;
    rim.samples = options.edge_points;
    rim.arc_consensus = options.arc_consensus;
    rim.outside_px = options.rim_outside_px;
    rim.outside_beyond_spread = options.rim_outside_beyond_spread;
    set_rim_model(rim, nominal, options.outer_edge_model);  // the Fresnel rim; the outer edge only (measure_rim)
    // The first search, in the wide band of a rough guess, only seeds the first guess: a blurred
    // view scatters more there than around the guess (measured: 1.16 px, then 0.27 px), so it
    // is held to first_pass_max_rms_px; the search around the first guess and the views'
    // agreement below refuse views.
    rim.max_rms_px = options.first_pass_max_rms_px;
    for (size_t i = 0; i < paths.size(); ++i) {
        step(0.6 * i / paths.size(), "detecting tag and silhouette");
        const cv::Mat as_read = load_image(paths[i]);
        if (as_read.depth() != CV_8U) {
            out.rejected.push_back(paths[i] + ": not an 8-bit image");
            continue;
        }
        const cv::Mat img = to_rgb8(as_read, paths[i]);  // grey and RGBA views as RGB
        if (img.cols != camera.width() || img.rows != camera.height()) {
            out.rejected.push_back(paths[i] + ": " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                                   ", the camera model is " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
            continue;
        }
        std::vector<cv::Point2d> corners;
        if (!detect_tag_corners(img, nominal, &corners)) {
            out.rejected.push_back(paths[i] + ": tag " + nominal.marker_family + " #" + std::to_string(nominal.marker_id) + " not found");
            continue;
        }
        // The tag's edges in linear light, not libapriltag's corners (issue 11: on Blender frames
        // their inward bias put the ball's centre 0.45 mm off along the views' mean direction).
        // Where the edges do not refine, libapriltag's corners stay.
        edge_refined_tag_corners(img, camera, nominal, corners);
        SphereView v;
        v.name = std::filesystem::path(paths[i]).filename().string();
        v.tag_points_m = tag_corners_m(nominal.marker_size_m);
        v.tag_pixels = corners;
        const Pose T = pose_from_points(camera, v.tag_points_m, v.tag_pixels, paths[i]);
        rim_bands(camera, T, nominal.sphere_center_m, nominal.sphere_radius_m, options.guess_tolerance_m, options.radius_tolerance_m, rim);
        std::string why;
        if (!measure_view_rim(img, camera, T, nominal.sphere_center_m, nominal.sphere_radius_m, rim, v, why)) {
            out.rejected.push_back(paths[i] + ": the sphere's rim was not measured near the rig's nominal sphere: " + why);
            continue;
        }
        out.views.push_back(v);
        out.files.push_back(paths[i]);
        images.push_back(img);
    }
    if (out.views.empty()) {
        // Each file's reason, so the refusal says what to change.
        std::string why = "sphere: no image shows both the tag and the sphere's rim";
        for (const std::string& r : out.rejected) why += "; " + r;
        fail(Status::InvalidArgument, why);
    }
    // Search again, close to the outline of the first guess (the views' cones intersected).
    step(0.7, "first guess");
    const double r0 = options.solve.radius_m > 0 ? options.solve.radius_m : options.solve.radius_guess_m;
    const SphereFirstGuess g = guess_sphere(camera, out.views, out.views.size() >= 2 ? r0 : nominal.sphere_radius_m);
    rim.band_px = options.search_px;
    rim.radius_band_px = 2;
    rim.max_rms_px = RimOptions().max_rms_px;
    auto keep = [&](const std::vector<uint8_t>& keep_view) {
        SphereFramesResult k;
        std::vector<cv::Mat> kept_images;
        for (size_t i = 0; i < out.views.size(); ++i)
            if (keep_view[i]) k.views.push_back(out.views[i]), k.files.push_back(out.files[i]), kept_images.push_back(images[i]);
        out.views.swap(k.views);
        out.files.swap(k.files);
        images.swap(kept_images);
    };
    std::vector<uint8_t> ok(out.views.size(), 1);
    for (size_t i = 0; i < out.views.size(); ++i) {
        std::string why;
        if (!measure_view_rim(images[i], camera, g.poses[i], g.center_m, g.radius_m, rim, out.views[i], why)) {
            out.rejected.push_back(out.files[i] + ": the sphere's rim was not measured around the first guess: " + why);
            ok[i] = 0;
        }
    }
    keep(ok);
    step(0.8, "solving");
    // Views that contradict the sphere the others agree on are refused, and the rest solved again.
    SphereCalibrationOptions solve = options.solve;
    for (;;) {
        out.sphere = calibrate_sphere(camera, out.views, solve);
        std::vector<double> rms;
        for (size_t i = 0; i < out.views.size(); ++i)
            if (!out.sphere.view_heldout[i]) rms.push_back(out.sphere.view_edge_rms_px[i]);
        std::nth_element(rms.begin(), rms.begin() + rms.size() / 2, rms.end());
        const double limit = std::max(options.max_view_rms_px, 4 * rms[rms.size() / 2]);
        size_t worst = 0;
        for (size_t i = 0; i < out.views.size(); ++i)
            if (!out.sphere.view_heldout[i] && (out.sphere.view_heldout[worst] || out.sphere.view_edge_rms_px[i] > out.sphere.view_edge_rms_px[worst]))
                worst = i;
        if (out.sphere.view_edge_rms_px[worst] <= limit || static_cast<int>(out.views.size()) <= solve.min_views) break;
        char m[200];
        std::snprintf(m, sizeof m, ": the rim contradicts the sphere the other views agree on (%.2f px RMS, allowed %.2f)",
                      out.sphere.view_edge_rms_px[worst], limit);
        out.rejected.push_back(out.files[worst] + m);
        ok.assign(out.views.size(), 1);
        ok[worst] = 0;
        keep(ok);
        std::vector<int> held;  // the held-out views keep their files
        for (int h : solve.holdout)
            if (h != static_cast<int>(worst)) held.push_back(h > static_cast<int>(worst) ? h - 1 : h);
        solve.holdout = held;
    }
    step(1.0, "done");
    return out;
}

namespace {

// The outline (red), the rim points used (green) and rejected (orange) drawn over `img`, whose
// pixel (0, 0) shows the frame's `origin`, `zoom` pixels of it per frame pixel.
void draw_rim(cv::Mat& img, const SphereOutline& o, const SphereView& v, const std::vector<cv::Point2d>& dropped,
              const cv::Point2d& origin, double zoom) {
    auto at = [&](const cv::Point2d& q) { return (q - origin) * zoom + cv::Point2d(0.5, 0.5) * (zoom - 1); };
    std::vector<cv::Point> poly;
    for (const auto& q : o.outline_px) {
        const cv::Point2d p = at(q);
        poly.emplace_back(cvRound(p.x * 16), cvRound(p.y * 16));
    }
    cv::polylines(img, poly, true, cv::Scalar(255, 40, 40), 1, cv::LINE_AA, 4);
    const int dot = zoom > 1 ? 2 : 1;
    for (const auto& q : v.edge_pixels) cv::circle(img, at(q), dot, cv::Scalar(40, 220, 40), cv::FILLED, cv::LINE_AA);
    for (const auto& q : v.rejected_edge_pixels) cv::circle(img, at(q), dot, cv::Scalar(255, 150, 0), cv::FILLED, cv::LINE_AA);
    for (const auto& q : dropped) cv::circle(img, at(q), dot, cv::Scalar(255, 150, 0), cv::FILLED, cv::LINE_AA);
}

}  // namespace

std::vector<std::string> write_sphere_plots(const SphereFramesResult& r, const CameraModel& camera, const std::string& dir) {
    std::vector<std::string> files;
    for (size_t i = 0; i < r.views.size() && i < r.files.size(); ++i) {
        cv::Mat img = to_rgb8(load_image(r.files[i]), r.files[i]).clone();
        const cv::Mat frame = img.clone();
        const SphereOutline o = sphere_outline(camera, r.sphere.poses[i].to_camera(r.sphere.center_m), r.sphere.radius_m, 180);
        static const std::vector<cv::Point2d> none;
        const std::vector<cv::Point2d>& dropped = i < r.sphere.view_dropped_edge_px.size() ? r.sphere.view_dropped_edge_px[i] : none;
        draw_rim(img, o, r.views[i], dropped, cv::Point2d(0, 0), 1);
        for (const auto& q : r.views[i].tag_pixels) cv::drawMarker(img, q, cv::Scalar(40, 80, 255), cv::MARKER_CROSS, 9, 1, cv::LINE_AA);
        // The ball enlarged in the top-left corner (nearest pixels): a faint rim is judged there.
        if (o.valid) {
            const double side = 1.4 * std::max(o.bounds_px.width, o.bounds_px.height);
            const cv::Rect crop = cv::Rect(cvRound(o.outline_center_px.x - side / 2), cvRound(o.outline_center_px.y - side / 2),
                                           cvRound(side), cvRound(side)) & cv::Rect(0, 0, img.cols, img.rows);
            const double fit = std::min(img.rows, img.cols) / std::max(1.0, side);
            const double zoom = fit >= 2.2 ? std::max(2.0, std::floor(0.55 * fit)) : 1;
            if (zoom >= 2 && crop.area() > 0) {
                cv::Mat inset;
                cv::resize(frame(crop), inset, cv::Size(), zoom, zoom, cv::INTER_NEAREST);
                draw_rim(inset, o, r.views[i], dropped, cv::Point2d(crop.x, crop.y), zoom);
                cv::rectangle(inset, cv::Rect(0, 0, inset.cols, inset.rows), cv::Scalar(255, 255, 255), 1);
                inset.copyTo(img(cv::Rect(0, 0, inset.cols, inset.rows)));
            }
        }
        char caption[200];
        std::snprintf(caption, sizeof caption, "%s: silhouette rms %.3f px, %zu rim points, %zu rejected", r.views[i].name.c_str(),
                      i < r.sphere.view_edge_rms_px.size() ? r.sphere.view_edge_rms_px[i] : -1.0,
                      r.views[i].edge_pixels.size() - dropped.size(), r.views[i].rejected_edge_pixels.size() + dropped.size());
        cv::putText(img, caption, cv::Point(8, img.rows - 10), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
        files.push_back(dir + "/outline_" + std::filesystem::path(r.files[i]).stem().string() + ".png");
        save_image(img, files.back());
    }
    return files;
}

SphereFramesResult calibrate_sphere_frames_holding_out(const std::vector<std::string>& paths, const CameraModel& camera,
                                                       const Rig& nominal, SphereFramesOptions options, int holdout_every,
                                                       const std::function<bool(double, const char*)>& progress) {
    require(holdout_every >= 0, "holdout_every: must be >= 0");
    if (holdout_every == 0) return calibrate_sphere_frames(paths, camera, nominal, options, progress);
    const auto half = [&](double offset) {
        return [&progress, offset](double f, const char* stage) { return !progress || progress(offset + 0.5 * f, stage); };
    };
    SphereFramesResult detected = calibrate_sphere_frames(paths, camera, nominal, options, half(0));
    for (int i = holdout_every - 1; i < static_cast<int>(detected.views.size()); i += holdout_every) options.solve.holdout.push_back(i);
    SphereFramesResult r = calibrate_sphere_frames(detected.files, camera, nominal, options, half(0.5));
    r.rejected = detected.rejected;  // the second pass sees only the usable files
    return r;
}

TwoSphereFramesResult calibrate_two_spheres_frames(const std::vector<std::string>& paths, const CameraModel& camera,
                                                   const Rig& nominal, const SphereFramesOptions& options,
                                                   double second_radius_m, int holdout_every,
                                                   const std::function<bool(double, const char*)>& progress) {
    require(nominal.second_sphere.has_value(), "rig: two spheres need a second_sphere");
    require(second_radius_m >= 0 && std::isfinite(second_radius_m), "second_radius_m: must be >= 0 (0: solved)");
    require(holdout_every >= 0, "holdout_every: must be >= 0");
    nominal.validate("rig");
    const Rig second_nominal = nominal.second_sphere_rig();
    SphereFramesOptions second_options = options;
    second_options.solve.radius_m = second_radius_m;
    const char* names[2] = {"first sphere", "second sphere"};
    // One ball on `files`, its errors naming the ball; progress over [offset, offset + share).
    auto solve = [&](int ball, const std::vector<std::string>& files, double offset, double share) {
        SphereFramesOptions o = ball == 0 ? options : second_options;
        o.solve.holdout.clear();
        for (int i = holdout_every - 1; holdout_every > 0 && i < static_cast<int>(files.size()); i += holdout_every)
            o.solve.holdout.push_back(i);
        auto part = [&](double f, const char* stage) { return !progress || progress(offset + share * f, stage); };
        try {
            return calibrate_sphere_frames(files, camera, ball == 0 ? nominal : second_nominal, o, part);
        } catch (const Error& e) {
            if (e.status() == Status::Cancelled) throw;
            fail(e.status(), std::string(names[ball]) + ": " + e.what());
        }
    };
    TwoSphereFramesResult out;
    std::vector<std::string> files = paths, rejected[2];
    for (int pass = 0;; ++pass) {
        // Later passes drop views only, so they take the remaining half of the progress, halved again.
        const double offset = pass == 0 ? 0 : 1 - std::pow(0.5, pass), share = std::pow(0.5, pass + 1);
        out.first = solve(0, files, offset, share / 2);
        out.second = solve(1, files, offset + share / 2, share / 2);
        std::vector<std::string> both;
        for (const std::string& f : files) {
            const bool in[2] = {std::count(out.first.files.begin(), out.first.files.end(), f) > 0,
                                std::count(out.second.files.begin(), out.second.files.end(), f) > 0};
            if (in[0] && in[1]) both.push_back(f);
            for (int ball = 0; ball < 2; ++ball)
                if (in[ball] && !in[1 - ball])
                    rejected[ball].push_back(f + ": left out, as the " + names[1 - ball] + " could not use it");
        }
        for (const std::string& why : out.first.rejected) rejected[0].push_back(why);
        for (const std::string& why : out.second.rejected) rejected[1].push_back(why);
        if (both.size() == files.size()) break;
        files.swap(both);
    }
    out.first.rejected = rejected[0];
    out.second.rejected = rejected[1];
    return out;
}

}  // namespace pt
