#include "calibration/sphere_frames.hpp"
#include "core/error.hpp"
#include "imageio/imageio.hpp"
#include "marker/marker.hpp"
#include "sphere/sphere.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <filesystem>

namespace pt {

bool detect_tag_corners(const cv::Mat& image, const Rig& rig, std::vector<cv::Point2d>* corners) {
    require(image.depth() == CV_8U, "detect_tag_corners: 8-bit image required");
    cv::Mat grey;
    if (image.channels() == 3)
        cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
    else
        grey = image;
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

SphereFramesResult calibrate_sphere_frames(const std::vector<std::string>& paths, const CameraModel& camera,
                                           const Rig& nominal, const SphereFramesOptions& options,
                                           const std::function<bool(double, const char*)>& progress) {
    nominal.validate("rig");
    SphereFramesResult out;
    std::vector<cv::Mat> images;
    std::vector<Pose> poses;
    auto step = [&](double f, const char* stage) {
        if (progress && !progress(f, stage)) fail(Status::Cancelled, "sphere calibration cancelled");
    };
    for (size_t i = 0; i < paths.size(); ++i) {
        step(0.6 * i / paths.size(), "detecting tag and silhouette");
        const cv::Mat img = load_image(paths[i]);
        if (img.depth() != CV_8U) {
            out.rejected.push_back(paths[i] + ": not an 8-bit image");
            continue;
        }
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
        SphereView v;
        v.name = std::filesystem::path(paths[i]).filename().string();
        v.tag_points_m = tag_corners_m(nominal.marker_size_m);
        v.tag_pixels = corners;
        const Pose T = pose_from_points(camera, v.tag_points_m, v.tag_pixels, paths[i]);
        v.edge_pixels = find_sphere_edges(img, camera, T, nominal.sphere_center_m, nominal.sphere_radius_m, options.edge_points,
                                          options.first_search_px);
        if (static_cast<int>(v.edge_pixels.size()) < options.edge_points / 3) {
            out.rejected.push_back(paths[i] + ": the sphere's outline was not found near the rig's nominal sphere");
            continue;
        }
        out.views.push_back(v);
        out.files.push_back(paths[i]);
        images.push_back(img);
        poses.push_back(T);
    }
    require(!out.views.empty(), "sphere: no image shows both the tag and the sphere's outline");
    // Search again, close to the outline of the first guess, then solve.
    step(0.7, "first guess");
    const double r0 = options.solve.radius_m > 0 ? options.solve.radius_m : options.solve.radius_guess_m;
    const SphereFirstGuess g = guess_sphere(camera, out.views, out.views.size() >= 2 ? r0 : nominal.sphere_radius_m);
    for (size_t i = 0; i < out.views.size(); ++i)
        out.views[i].edge_pixels =
            find_sphere_edges(images[i], camera, g.poses[i], g.center_m, g.radius_m, options.edge_points, options.search_px);
    step(0.8, "solving");
    out.sphere = calibrate_sphere(camera, out.views, options.solve);
    step(1.0, "done");
    return out;
}

std::vector<std::string> write_sphere_plots(const SphereFramesResult& r, const CameraModel& camera, const std::string& dir) {
    std::vector<std::string> files;
    for (size_t i = 0; i < r.views.size() && i < r.files.size(); ++i) {
        cv::Mat img = load_image(r.files[i]);
        if (img.channels() == 1) cv::cvtColor(img, img, cv::COLOR_GRAY2RGB);
        const SphereOutline o = sphere_outline(camera, r.sphere.poses[i].to_camera(r.sphere.center_m), r.sphere.radius_m, 180);
        std::vector<cv::Point> poly;
        for (const auto& q : o.outline_px) poly.emplace_back(cvRound(q.x * 16), cvRound(q.y * 16));
        cv::polylines(img, poly, true, cv::Scalar(255, 40, 40), 1, cv::LINE_AA, 4);
        for (const auto& q : r.views[i].edge_pixels) cv::circle(img, q, 1, cv::Scalar(40, 220, 40), cv::FILLED, cv::LINE_AA);
        for (const auto& q : r.views[i].tag_pixels) cv::drawMarker(img, q, cv::Scalar(40, 80, 255), cv::MARKER_CROSS, 9, 1, cv::LINE_AA);
        char caption[200];
        std::snprintf(caption, sizeof caption, "%s: silhouette rms %.3f px", r.views[i].name.c_str(),
                      i < r.sphere.view_edge_rms_px.size() ? r.sphere.view_edge_rms_px[i] : -1.0);
        cv::putText(img, caption, cv::Point(8, img.rows - 10), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
        files.push_back(dir + "/outline_" + std::filesystem::path(r.files[i]).stem().string() + ".png");
        save_image(img, files.back());
    }
    return files;
}

}  // namespace pt
