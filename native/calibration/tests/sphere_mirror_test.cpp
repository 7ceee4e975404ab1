// The sphere calibration on frames of a ball that mirrors the table, as a real chrome ball
// does: its lower half shows the table, so its rim against the table is faint, and the
// strongest circular edge is inside the ball (where the mirrored room meets the mirrored
// table). From a rig guess 2 cm off, 8 views, against the studio's truth.
#include "calibration/sphere_frames.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "fixtures.hpp"
#include "imageio/imageio.hpp"
#include "imageio/photo.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>

using namespace pt;

namespace {

const CameraModel kCamera("LENSMODEL_OPENCV4", {600, 600, 319.5, 239.5, -0.1, 0.02, 0, 0}, 640, 480);

struct MirrorCase {
    StudioOptions studio;
    std::vector<Pose> poses;
    Rig nominal;  // the user's guess of the rig: the centre 2 cm off, the radius 2 mm off
};

// PROBETOOL_SPHERE_FRESNEL=<w>: the ball's Fresnel weight (Rig::sphere_fresnel; 1: a real
// metal, whose reflectance rises to 1 at grazing incidence), filmed by the studio and given
// in the guess; PROBETOOL_SPHERE_FRESNEL_MODEL=0 gives the guess 0 instead (the calibration
// without the Fresnel rim model: the figures' "before"). Unset: the rig's default, 1 (real
// chrome, the studio's default ball); 0 films the constant mirror of before.
double fresnel_from_env() {
    const char* w = std::getenv("PROBETOOL_SPHERE_FRESNEL");
    return w ? std::clamp(std::atof(w), 0.0, 1.0) : Rig().sphere_fresnel;
}
bool fresnel_model_from_env() {
    const char* m = std::getenv("PROBETOOL_SPHERE_FRESNEL_MODEL");
    return !(m && std::string(m) == "0");
}

// Seed s: an HDRI, 8 views around the ball at varied heights and distances, and a guess 2 cm
// off in a random direction with the radius 2 mm too large or too small. The studio's
// default world (the mirror shows the table, the camera and person are mirrored, the lens
// vignettes), the ball held by `support`, or resting on the table (`on_table`: no support,
// the centre one radius above the table).
MirrorCase mirror_case(uint64_t seed, Support support, bool on_table = false, int views = 8) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    MirrorCase c;
    c.studio.hdri_path = fixtures::hdri(fixtures::kHdris[seed % 8]);
    c.studio.env_rotation_deg = 360 * u(rng);
    c.studio.mirror_reflects_table = true;
    c.studio.support = support;
    c.studio.supersampling = 2;
    if (on_table) c.studio.support = Support::None, c.studio.rig.sphere_center_m[2] = c.studio.rig.sphere_radius_m;
    c.studio.rig.sphere_fresnel = fresnel_from_env();
    const Rig& rig = c.studio.rig;
    const Vec3 target = 0.5 * Vec3(rig.sphere_center_m[0], rig.sphere_center_m[1], 0);
    const double start = -170 + 40 * u(rng);
    for (int i = 0; i < views; ++i) {
        const double az = deg2rad(start + 100.0 * i / (views - 1) + 6 * (u(rng) - 0.5));
        const double el = deg2rad(30 + 25 * u(rng)), d = 0.38 + 0.1 * u(rng);
        c.poses.push_back(look_at(target + d * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)),
                                  target, Vec3(0, 0, 1)));
    }
    c.nominal = rig;
    const double a = 2 * kPi * u(rng), z = 2 * u(rng) - 1;
    const Vec3 dir(std::sqrt(1 - z * z) * std::cos(a), std::sqrt(1 - z * z) * std::sin(a), z);
    c.nominal.sphere_center_m += 0.020 * dir;
    c.nominal.sphere_radius_m += u(rng) < 0.5 ? -0.002 : 0.002;
    if (!fresnel_model_from_env()) c.nominal.sphere_fresnel = 0;
    return c;
}

// How the views are written, from the environment (unset: lossless, still PNG):
// PROBETOOL_SPHERE_JPEG=<quality 1..100> writes JPEG with EXIF (exposure, ISO), as a phone
// does; PROBETOOL_SPHERE_BLUR_DEG=<deg> blurs each view, the camera turning this much about
// the vertical through the point it looks at during the exposure (the ABI test's orbit: 5 deg).
struct ViewEncoding {
    int jpeg_quality = 0;
    double blur_deg = 0;
};

ViewEncoding view_encoding() {
    ViewEncoding e;
    if (const char* q = std::getenv("PROBETOOL_SPHERE_JPEG")) e.jpeg_quality = std::clamp(std::atoi(q), 0, 100);
    if (const char* b = std::getenv("PROBETOOL_SPHERE_BLUR_DEG")) e.blur_deg = std::max(0.0, std::atof(b));
    return e;
}

// PROBETOOL_SPHERE_OUTSIDE_PX=<px>: the rim search's contradictions; PROBETOOL_SPHERE_BEYOND_SPREAD=<k>:
// their window starts at max(2, k x the view's edge spread) (RimOptions::outside_beyond_spread).
void contradictions_from_env(SphereFramesOptions& options) {
    if (const char* o = std::getenv("PROBETOOL_SPHERE_OUTSIDE_PX")) options.rim_outside_px = std::atof(o);
    if (const char* k = std::getenv("PROBETOOL_SPHERE_BEYOND_SPREAD")) options.rim_outside_beyond_spread = std::atof(k);
}

// The poses over a view's exposure: the camera turned about the vertical through `target` by
// -span/2 .. +span/2, sampled as any frame's blur is (Studio::exposure_poses).
std::vector<Pose> blurred_poses(const Studio& studio, const Pose& T_cm, const Vec3& target, double span_deg) {
    const Vec3 arm = T_cm.camera_center_m() - target;
    return studio.exposure_poses([&](double s) {
        const double a = deg2rad(span_deg * s);
        const Vec3 turned(std::cos(a) * arm[0] - std::sin(a) * arm[1], std::sin(a) * arm[0] + std::cos(a) * arm[1], arm[2]);
        return look_at(target + turned, target, Vec3(0, 0, 1));
    });
}

std::vector<std::string> render_case(const MirrorCase& c, const std::string& dir, uint64_t seed) {
    const Studio studio(c.studio, kCamera);
    const ViewEncoding enc = view_encoding();
    const Vec3 target = 0.5 * Vec3(c.studio.rig.sphere_center_m[0], c.studio.rig.sphere_center_m[1], 0);  // mirror_case's
    std::vector<std::string> files;
    for (size_t i = 0; i < c.poses.size(); ++i) {
        char name[64];
        std::snprintf(name, sizeof name, enc.jpeg_quality > 0 ? "/view_%02zu.jpg" : "/view_%02zu.png", i);
        files.push_back(dir + name);
        FrameSpec spec;
        spec.exposure_s = studio.suggested_exposure();
        spec.seed = seed * 100 + i;
        spec.poses = enc.blur_deg > 0 ? blurred_poses(studio, c.poses[i], target, enc.blur_deg) : std::vector<Pose>{c.poses[i]};
        const cv::Mat frame = studio.render_frame(spec);
        if (enc.jpeg_quality > 0) {
            PhotoMetadata exif;
            exif.exposure_s = spec.exposure_s;
            exif.iso = 100 * c.studio.gain;
            write_jpeg(files.back(), frame, enc.jpeg_quality, exif);
        } else {
            save_image(frame, files.back());
        }
    }
    return files;
}

}  // namespace

// Calibrates the case from its rendered views; prints and returns the result.
SphereFramesResult calibrate_case(const MirrorCase& c, const std::string& dir, uint64_t seed) {
    const std::vector<std::string> files = render_case(c, dir, seed);
    const SphereFramesResult r = calibrate_sphere_frames(files, kCamera, c.nominal, SphereFramesOptions());
    const Rig& truth = c.studio.rig;
    const double centre_mm = cv::norm(r.sphere.center_m - truth.sphere_center_m) * 1e3;
    const double radius_mm = std::abs(r.sphere.radius_m - truth.sphere_radius_m) * 1e3;
    std::printf("centre error %.3f mm (sigma %.3f %.3f %.3f), radius error %.3f mm (sigma %.3f), %zu views, %zu rejected\n",
                centre_mm, r.sphere.center_sigma_mm[0], r.sphere.center_sigma_mm[1], r.sphere.center_sigma_mm[2], radius_mm,
                r.sphere.radius_sigma_mm, r.views.size(), r.rejected.size());
    for (const std::string& why : r.rejected) std::printf("  rejected %s\n", why.c_str());
    write_sphere_plots(r, kCamera, dir);
    return r;
}

double centre_error_mm(const SphereFramesResult& r, const MirrorCase& c) {
    return cv::norm(r.sphere.center_m - c.studio.rig.sphere_center_m) * 1e3;
}
double radius_error_mm(const SphereFramesResult& r, const MirrorCase& c) {
    return std::abs(r.sphere.radius_m - c.studio.rig.sphere_radius_m) * 1e3;
}

TEST(SphereMirror, EightViewsOfABallThatMirrorsTheTableFromAGuessTwoCentimetresOff) {
    // Nothing holds the ball here: the mirrored table alone (main's code: 13.9 mm, 3.9 mm off).
    const MirrorCase c = mirror_case(1, Support::None);
    const SphereFramesResult r = calibrate_case(c, fixtures::scratch("sphere-mirror-8"), 1);
    // The target: centre within 1 mm, radius within 0.5 mm; every view measured.
    EXPECT_LT(centre_error_mm(r, c), 1.0);
    EXPECT_LT(radius_error_mm(r, c), 0.5);
    EXPECT_EQ(r.views.size(), 8u);
}

TEST(SphereMirror, APostOrARingHidingPartOfTheLowerRim) {
    // Tolerances: post 1.5 mm / 0.5 mm, ring 2 mm / 0.75 mm (the ring hides a third of the rim;
    // measured 0.60 / 0.12 and 1.02 / 0.33 mm on this seed with the consensus over arcs, which
    // drops the ring's contact; before it 1.18 / 0.24 and 1.34 / 0.51 mm); the seeds test holds
    // the 1 mm target's median with the post. Either way the error is inside the reported 3
    // sigma. At least 6 of 8 views: one tag is not found, and a view's rim may be
    // refused, saying why (measured: 7 views with either support).
    for (const Support support : {Support::Post, Support::Ring}) {
        const MirrorCase c = mirror_case(2, support);
        const SphereFramesResult r = calibrate_case(c, fixtures::scratch(std::string("sphere-mirror-") + support_name(support)), 2);
        const bool ring = support == Support::Ring;
        EXPECT_LT(centre_error_mm(r, c), ring ? 2.0 : 1.5) << support_name(support);
        EXPECT_LT(radius_error_mm(r, c), ring ? 0.75 : 0.5) << support_name(support);
        EXPECT_GE(r.views.size(), 6u) << support_name(support);
        for (int k = 0; k < 3; ++k)
            EXPECT_LT(std::abs(r.sphere.center_m[k] - c.studio.rig.sphere_center_m[k]) * 1e3, 3 * r.sphere.center_sigma_mm[k]) << k;
        EXPECT_LT(radius_error_mm(r, c), 3 * r.sphere.radius_sigma_mm);
    }
}

TEST(SphereMirror, ABallRestingOnTheTable) {
    // No support, the ball on the table: the table is behind the whole outline and the ball
    // mirrors it down to its rim, so the top's first edge is the mirrored horizon ~2 px inside,
    // the bottom's the ball's shadow (SphereMirror.TheKeptRimAgainstTheTruthOutlineByOctant;
    // README). The solved centre rests on the tag's plane, so every view's rim is taken for a
    // stand-in (SphereCalibrationOptions::resting_gap_m): the sigma counts half of the stand-in
    // term and the solution moves out by the other half. Measured on this seed: centre 0.80 mm,
    // radius 0.35 mm off (short) against 3 sigma of 1.43 mm, 7 views, one refused saying why (too
    // few rim points left); without the resting term (resting_gap_m = 0) 0.54 / 0.71 mm, the
    // radius outside its 3 sigma of 0.54 mm (the fault this fixed); with the contradictions off
    // 0.90 / 1.00 mm, 6 views; main before both: 1.21 / 1.54 mm. Tolerances: 1.0 mm / 1.0 mm
    // (the target is 1 mm / 0.5 mm, met at the median over seeds, README's table), at
    // least 6 views, the centre (per axis) and the radius inside their reported 3 sigma, every
    // refusal naming the rim.
    const MirrorCase c = mirror_case(2, Support::None, true);
    const SphereFramesResult r = calibrate_case(c, fixtures::scratch("sphere-mirror-table"), 2);
    EXPECT_LT(centre_error_mm(r, c), 1.0);
    EXPECT_LT(radius_error_mm(r, c), 1.0);
    EXPECT_GE(r.views.size(), 6u);
    EXPECT_TRUE(r.sphere.resting);
    for (const std::string& why : r.rejected) EXPECT_NE(why.find("rim"), std::string::npos) << why;
    for (int k = 0; k < 3; ++k)
        EXPECT_LT(std::abs(r.sphere.center_m[k] - c.studio.rig.sphere_center_m[k]) * 1e3, 3 * r.sphere.center_sigma_mm[k]) << k;
    EXPECT_LT(radius_error_mm(r, c), 3 * r.sphere.radius_sigma_mm);
}

TEST(SphereMirror, AViewWhoseRimIsHiddenIsRefusedSayingWhy) {
    const MirrorCase c = mirror_case(3, Support::Post);
    const std::string dir = fixtures::scratch("sphere-mirror-hidden");
    std::vector<std::string> files = render_case(c, dir, 3);
    // View 2: something of the table's colour in front of the ball, hiding it and its rim.
    cv::Mat img = load_image(files[2]);
    const SphereOutline o = sphere_outline(kCamera, c.poses[2].to_camera(c.studio.rig.sphere_center_m), c.studio.rig.sphere_radius_m);
    const cv::Point centre(cvRound(o.outline_center_px.x), cvRound(o.outline_center_px.y));
    const cv::Vec3b table = img.at<cv::Vec3b>(centre + cv::Point(0, cvRound(2.2 * o.radius_px)));
    cv::circle(img, centre, cvRound(1.6 * o.radius_px), cv::Scalar(table[0], table[1], table[2]), cv::FILLED);
    save_image(img, files[2]);
    const SphereFramesResult r = calibrate_sphere_frames(files, kCamera, c.nominal, SphereFramesOptions());
    ASSERT_EQ(r.rejected.size(), 1u);
    std::printf("%s\n", r.rejected[0].c_str());
    EXPECT_NE(r.rejected[0].find("view_02.png"), std::string::npos);
    EXPECT_NE(r.rejected[0].find("rim"), std::string::npos);
    EXPECT_EQ(r.views.size(), 7u);
    // The others still give the sphere (1 mm, 0.5 mm), and the report lists the refusal.
    EXPECT_LT(centre_error_mm(r, c), 1.0);
    EXPECT_LT(radius_error_mm(r, c), 0.5);
    write_sphere_report(r.sphere, r.views, dir + "/report.json", r.rejected);
    EXPECT_NE(read_json_file(dir + "/report.json")["rejected"][0].get<std::string>().find("rim"), std::string::npos);
    // The live probe's refinement refuses it the same way, and says why.
    const SphereResult live = locate_sphere(kCamera, c.poses[2], c.studio.rig, img);
    EXPECT_FALSE(live.refined);
    EXPECT_FALSE(live.why.empty());
}

namespace {

double quantile(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    const double x = q * (v.size() - 1);
    const size_t i = static_cast<size_t>(x);
    return i + 1 < v.size() ? v[i] + (x - i) * (v[i + 1] - v[i]) : v.back();
}

}  // namespace

// Over seeds (HDRI, views, guess, noise): the errors against the truth and whether the
// reported 1-sigma is honest, i.e. each seed's error is inside 3 sigma (every centre axis,
// and the radius). The studio's default world, the ball on a post. PROBETOOL_SPHERE_SEEDS sets
// the count (ctest: 8; the README's figures: 25), PROBETOOL_SPHERE_SUPPORT the support (post,
// ring, none, or table: resting on it; the figures for each), PROBETOOL_SPHERE_JPEG and
// PROBETOOL_SPHERE_BLUR_DEG how the views are written (view_encoding: JPEG, motion blur).
TEST(SphereMirror, ErrorsOverSeedsStayWithinThreeSigma) {
    const char* env = std::getenv("PROBETOOL_SPHERE_SEEDS");
    const int seeds = env ? std::max(1, std::atoi(env)) : 8;
    const char* support_env = std::getenv("PROBETOOL_SPHERE_SUPPORT");
    Support support = Support::Post;
    for (const Support s : {Support::None, Support::Post, Support::Ring})
        if (support_env && std::string(support_env) == support_name(s)) support = s;
    const bool on_table = support_env && std::string(support_env) == "table";
    const std::string holder = on_table ? "table" : support_name(support);
    std::printf("support: %s\n", holder.c_str());
    std::vector<double> centre, radius;
    int centre_inside = 0, radius_inside = 0;
    // PROBETOOL_SPHERE_CONTACT=1: the calibration is told the ball rests on the tag's plane.
    SphereFramesOptions options;
    options.solve.rests_on_tag_plane = std::getenv("PROBETOOL_SPHERE_CONTACT") && std::string(std::getenv("PROBETOOL_SPHERE_CONTACT")) == "1";
    std::printf("rests on the tag's plane (told): %d\n", options.solve.rests_on_tag_plane);
    // PROBETOOL_SPHERE_CONSENSUS=0: each view's rim without the consensus over arcs (the figures' "before").
    options.arc_consensus = !(std::getenv("PROBETOOL_SPHERE_CONSENSUS") && std::string(std::getenv("PROBETOOL_SPHERE_CONSENSUS")) == "0");
    std::printf("consensus over arcs: %d\n", options.arc_consensus);
    // PROBETOOL_SPHERE_RESTING_GAP=<m>: SphereCalibrationOptions::resting_gap_m (0: off, the figures' "before").
    if (const char* g = std::getenv("PROBETOOL_SPHERE_RESTING_GAP")) options.solve.resting_gap_m = std::atof(g);
    std::printf("resting within %.4f m of the tag's plane\n", options.solve.resting_gap_m);
    contradictions_from_env(options);
    std::printf("contradictions within %.1f px, beyond %.1f x the edge spread\n", options.rim_outside_px,
                options.rim_outside_beyond_spread);
    const ViewEncoding enc = view_encoding();
    std::printf("fresnel %.2f (the guess: %s)\n", fresnel_from_env(), fresnel_model_from_env() ? "the same" : "0");
    std::printf("views: %s, blurred over %.1f deg\n", enc.jpeg_quality > 0 ? ("JPEG q" + std::to_string(enc.jpeg_quality)).c_str() : "PNG",
                enc.blur_deg);
    int refused = 0;
    // The same views solved without the coverage term (SphereCalibrationOptions::coverage_bias):
    // the sigma before it, and whether the error was inside that.
    std::vector<double> sigma_centre, sigma_radius, sigma_centre_common, sigma_radius_common;
    int centre_inside_common = 0, radius_inside_common = 0;
    for (int s = 0; s < seeds; ++s) {
        const uint64_t seed = 100 + s;
        const MirrorCase c = mirror_case(seed, on_table ? Support::None : support, on_table);
        const std::string dir = fixtures::scratch("sphere-mirror-seed-" + holder + (options.solve.rests_on_tag_plane ? "-contact" : "") +
                                                  (enc.jpeg_quality > 0 ? "-jpeg" + std::to_string(enc.jpeg_quality) : "") +
                                                  (enc.blur_deg > 0 ? "-blur" : "") + (options.arc_consensus ? "" : "-noconsensus") +
                                                  (options.rim_outside_px > 0 ? "-outside" : "") +
                                                  (options.rim_outside_beyond_spread > 0 ? "-spread" : "") +
                                                  (c.studio.rig.sphere_fresnel > 0 ? "-fresnel" : ""));
        SphereFramesResult r;
        try {
            r = calibrate_sphere_frames(render_case(c, dir, seed), kCamera, c.nominal, options);
        } catch (const Error& e) {
            // A refusal is not a wrong answer, but the seed gave none: counted outside 3 sigma.
            std::printf("seed %3d %-9s refused: %s\n", static_cast<int>(seed), fixtures::kHdris[seed % 8], e.what());
            ++refused;
            centre.push_back(1e9), radius.push_back(1e9);
            continue;
        }
        const Vec3 e = (r.sphere.center_m - c.studio.rig.sphere_center_m) * 1e3;
        const double er = (r.sphere.radius_m - c.studio.rig.sphere_radius_m) * 1e3;
        bool in = true;
        for (int k = 0; k < 3; ++k) in = in && std::abs(e[k]) <= 3 * r.sphere.center_sigma_mm[k];
        centre_inside += in;
        radius_inside += std::abs(er) <= 3 * r.sphere.radius_sigma_mm;
        SphereCalibrationOptions common = options.solve;
        common.coverage_bias = false;
        const SphereCalibrationResult rc = calibrate_sphere(kCamera, r.views, common);
        bool in_common = true;
        for (int k = 0; k < 3; ++k) in_common = in_common && std::abs(e[k]) <= 3 * rc.center_sigma_mm[k];
        centre_inside_common += in_common;
        radius_inside_common += std::abs(er) <= 3 * rc.radius_sigma_mm;
        auto mean_axis = [](const Vec3& v) { return (v[0] + v[1] + v[2]) / 3; };
        sigma_centre.push_back(mean_axis(r.sphere.center_sigma_mm)), sigma_radius.push_back(r.sphere.radius_sigma_mm);
        sigma_centre_common.push_back(mean_axis(rc.center_sigma_mm)), sigma_radius_common.push_back(rc.radius_sigma_mm);
        double least = 1;
        for (double c : r.sphere.view_rim_coverage) least = std::min(least, c);
        std::printf("seed %3d without the coverage term: sigma %.2f %.2f %.2f, radius %.3f; least rim coverage %.2f\n",
                    static_cast<int>(seed), rc.center_sigma_mm[0], rc.center_sigma_mm[1], rc.center_sigma_mm[2], rc.radius_sigma_mm, least);
        centre.push_back(cv::norm(e));
        radius.push_back(std::abs(er));
        std::printf("seed %3d %-9s centre %.3f mm (%+.2f %+.2f %+.2f; sigma %.2f %.2f %.2f) radius %+.3f mm (sigma %.3f) views %zu "
                    "rejected %zu rim rms %.2f px, %d points dropped\n",
                    static_cast<int>(seed), fixtures::kHdris[seed % 8], cv::norm(e), e[0], e[1], e[2], r.sphere.center_sigma_mm[0],
                    r.sphere.center_sigma_mm[1], r.sphere.center_sigma_mm[2], er, r.sphere.radius_sigma_mm, r.views.size(),
                    r.rejected.size(), r.sphere.edge_rms_px, r.sphere.edge_outliers);
        for (const std::string& why : r.rejected) std::printf("    rejected %s\n", why.c_str());
        std::printf("    resting %d, views:", r.sphere.resting);
        for (size_t v = 0; v < r.views.size(); ++v)
            std::printf(" [%+.2f rms %.2f cov %.2f arcs %d rival %.2f %+.2f]", r.sphere.view_edge_mean_px[v],
                        r.sphere.view_edge_rms_px[v], r.sphere.view_rim_coverage[v], r.views[v].rim_arcs_inside, r.views[v].rim_rival_score,
                        r.views[v].rim_rival_mean_px);
        std::printf("\n");
    }
    std::printf("%d seeds refused\n", refused);
    std::printf("%d seeds: centre error median %.3f mm, p95 %.3f mm; radius error median %.3f mm, p95 %.3f mm; inside 3 sigma: "
                "centre %.2f, radius %.2f\n",
                seeds, quantile(centre, 0.5), quantile(centre, 0.95), quantile(radius, 0.5), quantile(radius, 0.95),
                static_cast<double>(centre_inside) / seeds, static_cast<double>(radius_inside) / seeds);
    if (!sigma_centre.empty())
        std::printf("median sigma (mean of the centre's axes / radius): %.3f / %.3f mm; without the coverage term %.3f / %.3f mm, "
                    "inside its 3 sigma: centre %d, radius %d of %d\n",
                    quantile(sigma_centre, 0.5), quantile(sigma_radius, 0.5), quantile(sigma_centre_common, 0.5),
                    quantile(sigma_radius_common, 0.5), centre_inside_common, radius_inside_common, seeds);
    // The coverage term leaves the sigma meaningful: its median within 2x the one without it
    // (measured with the contradictions on, ctest's 8 post seeds: 1.38x centre, 1.63x radius;
    // with them off over 25 seeds: 1.00-1.44x on none, post, ring). Resting on the table every
    // view gets the term (resting_gap_m), so the radius sigma is bounded by the issue's
    // target instead: its median under 0.5 mm (measured over 25 seeds: 0.36 mm; 2.7x without).
    EXPECT_LT(quantile(sigma_centre, 0.5), 2.0 * quantile(sigma_centre_common, 0.5));
    if (on_table && options.solve.resting_gap_m > 0)
        EXPECT_LT(quantile(sigma_radius, 0.5), 0.5);
    else
        EXPECT_LT(quantile(sigma_radius, 0.5), 2.0 * quantile(sigma_radius_common, 0.5));
    // The target holds typically (median centre within 1 mm, radius within 0.5 mm), and the
    // sigma is honest: at least 7 seeds in 8 inside 3 sigma (a Gaussian error would leave
    // 0.3% outside; the rendering's systematic rim bias is what is left).
    EXPECT_LT(quantile(centre, 0.5), 1.0);
    EXPECT_LT(quantile(radius, 0.5), 0.5);
    EXPECT_GE(centre_inside, (7 * seeds + 7) / 8);
    EXPECT_GE(radius_inside, (7 * seeds + 7) / 8);
}

namespace {

// The ABI test's studio and orbit (AbiCalibration.SphereFromStudioFramesUpdatesTheRig): the
// realistic default under the courtyard, 6 frames over 100 deg at 30 fps, each blurred over 5
// deg of it.
StudioOptions abi_orbit_studio() {
    StudioOptions so;
    so.hdri_path = fixtures::hdri("courtyard");
    so.supersampling = 2;
    return so;
}

SequenceOptions abi_blurred_orbit() {
    SequenceOptions seq;
    seq.frame_count = 6;
    seq.orbit_radius_m = 0.4;
    seq.orbit_height_m = 0.3;
    seq.orbit_start_deg = -140;
    seq.orbit_sweep_deg = 100;
    seq.truth_env_height = 16;
    return seq;
}

// Writes the ABI test's orbit to `dir`; its frames.
std::vector<std::string> write_abi_orbit(const StudioOptions& so, const std::string& dir) {
    const SequenceOptions seq = abi_blurred_orbit();
    write_sequence(Studio(so, kCamera), seq, dir, {});
    std::vector<std::string> files;
    for (int i = 0; i < seq.frame_count; ++i) files.push_back(dir + "/frame_0000" + std::to_string(i) + ".jpg");
    return files;
}

// The ABI test's hand guess of the rig: the centre 5 mm and 3 mm off.
Rig abi_hand_guess(const Rig& truth) {
    Rig nominal = truth;
    nominal.sphere_center_m[0] += 0.005;
    nominal.sphere_center_m[2] -= 0.003;
    return nominal;
}

}  // namespace

// The ABI's motion-blurred JPEG orbit (AbiCalibration.SphereFromStudioFramesUpdatesTheRig: 6
// frames over 100 deg at 30 fps, so each frame is blurred over 5 deg of the orbit, the ball's
// image over 3-4 px) with the outer-edge model on. Its first view used to be refused in the
// first search (1.16 px RMS in the wide band of the guess, against 1 px allowed) although
// around the first guess it fits at 0.27 px: the first search now only seeds the guess
// (SphereFramesOptions::first_pass_max_rms_px). Every view whose tag is found is kept (5; the
// last one's tag is hidden by the ball), and the error is inside the reported 3 sigma (on
// these 5 blurred views the sigma itself is 1.1-1.4 mm per axis: this orbit does not
// determine the centre to 1 mm, whichever rim model; measured on the continuous blur 1.72 mm
// with the model, 1.97 mm without, contradictions off; 2.7 and 0.8 mm on the 4 copies of before).
// On the constant mirror (fresnel 0): on the rig's default real chrome (Fresnel 1, since d2a34bd)
// the outer-edge model keeps 2 views of the 5 and the calibration refuses ("2 views to fit"): open.
TEST(SphereMirror, AMotionBlurredOrbitKeepsItsViewsWithTheOuterEdgeModel) {
    StudioOptions so = abi_orbit_studio();
    so.rig.sphere_fresnel = 0;
    const std::vector<std::string> files = write_abi_orbit(so, fixtures::scratch("sphere-mirror-blurred-orbit"));
    SphereFramesOptions o;
    o.outer_edge_model = true;
    const SphereFramesResult r = calibrate_sphere_frames(files, kCamera, abi_hand_guess(so.rig), o);
    const Vec3 e = (r.sphere.center_m - so.rig.sphere_center_m) * 1e3;
    std::printf("centre %.3f mm (%+.2f %+.2f %+.2f; sigma %.2f %.2f %.2f) radius %+.3f mm (sigma %.3f), %zu views\n", cv::norm(e), e[0],
                e[1], e[2], r.sphere.center_sigma_mm[0], r.sphere.center_sigma_mm[1], r.sphere.center_sigma_mm[2],
                (r.sphere.radius_m - so.rig.sphere_radius_m) * 1e3, r.sphere.radius_sigma_mm, r.views.size());
    for (const std::string& why : r.rejected) std::printf("  rejected %s\n", why.c_str());
    EXPECT_EQ(r.views.size(), 5u);
    ASSERT_EQ(r.rejected.size(), 1u);
    EXPECT_NE(r.rejected[0].find("frame_00005.jpg: tag"), std::string::npos) << r.rejected[0];
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(e[k]), 3 * r.sphere.center_sigma_mm[k]) << k;
    EXPECT_LT(std::abs(r.sphere.radius_m - so.rig.sphere_radius_m) * 1e3, 3 * r.sphere.radius_sigma_mm);
}
// The ABI's blurred JPEG orbit and hand guess (AbiCalibration.SphereFromStudioFramesUpdatesTheRig)
// with the calibration's default options, or with the rim search's contradictions
// (PROBETOOL_SPHERE_OUTSIDE_PX=<px>, PROBETOOL_SPHERE_BEYOND_SPREAD=<k>, as the seeds test): the
// error inside the reported 3 sigma per axis, at least 5 views. Measured on the continuous
// blur: 1.98 mm (the default, beyond 1.5 x the edge spread), 1.97 mm (contradictions off:
// PROBETOOL_SPHERE_OUTSIDE_PX=0), 2.22 mm (within 6 px); 5 views each. On the 4 sharp copies of
// before: 0.87 mm off, 1.31 mm beyond 1.5 x the spread.
TEST(SphereMirror, TheAbisBlurredOrbitWithTheRimSearchsOptions) {
    const StudioOptions so = abi_orbit_studio();
    const std::vector<std::string> files = write_abi_orbit(so, fixtures::scratch("sphere-mirror-abi-orbit"));
    SphereFramesOptions o;
    contradictions_from_env(o);
    const SphereFramesResult r = calibrate_sphere_frames(files, kCamera, abi_hand_guess(so.rig), o);
    const Vec3 e = (r.sphere.center_m - so.rig.sphere_center_m) * 1e3;
    std::printf("contradictions within %.1f px (beyond %.1f x the edge spread): centre %.3f mm (%+.2f %+.2f %+.2f; sigma %.2f %.2f %.2f) "
                "radius %+.3f mm (sigma %.3f), %zu views\n",
                o.rim_outside_px, o.rim_outside_beyond_spread, cv::norm(e), e[0], e[1], e[2], r.sphere.center_sigma_mm[0],
                r.sphere.center_sigma_mm[1], r.sphere.center_sigma_mm[2], (r.sphere.radius_m - so.rig.sphere_radius_m) * 1e3,
                r.sphere.radius_sigma_mm, r.views.size());
    EXPECT_GE(r.views.size(), 5u);
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(e[k]), 3 * r.sphere.center_sigma_mm[k]) << k;
}
// Why the outer-edge model is off in the calibration: the rim points of each frame of the ABI's
// blurred JPEG orbit against the truth outline (the truth pose, the middle of the blur), by
// octant of the ball (image x right, y down; 0: from -x, turning toward -y). Without the model
// the rim is inside the outline all round (a radius bias); with it the top half lies outside
// and the lower half (the table mirrored over the table, the post) inside, so the outline rises.
// On the constant mirror (fresnel 0) this was measured on: on the default real chrome (Fresnel 1,
// since d2a34bd) a frame's model keeps no rim point in the top half (open, as above).
TEST(SphereMirror, TheRimAgainstTheTruthOutlineOnABlurredOrbit) {
    StudioOptions so = abi_orbit_studio();
    so.rig.sphere_fresnel = 0;
    const Studio studio(so, kCamera);
    const SequenceOptions seq = abi_blurred_orbit();
    const std::string dir = fixtures::scratch("sphere-mirror-rim-truth");
    const Rig& rig = so.rig;
    for (int f = 0; f < 6; ++f) {
        cv::Mat img;
        FrameSpec fs = sequence_frame(studio, seq, f, f, 1, studio.suggested_exposure());
        const Pose T = orbit_pose(rig, seq, f);
        img = studio.render_frame(fs);
        const std::string jpg = dir + "/rim_frame.jpg";
        save_image(img, jpg);
        img = load_image(jpg);
        const Vec3 Sc = T.to_camera(rig.sphere_center_m);
        const SphereOutline truth = sphere_outline(kCamera, Sc, rig.sphere_radius_m, 720);
        const SphereOutline first = sphere_outline(kCamera, fs.poses.front().to_camera(rig.sphere_center_m), rig.sphere_radius_m, 8);
        const SphereOutline last = sphere_outline(kCamera, fs.poses.back().to_camera(rig.sphere_center_m), rig.sphere_radius_m, 8);
        std::printf("frame %d radius %.1f px, blur %.2f px (%+.2f %+.2f)\n", f, truth.radius_px,
                    cv::norm(last.center_px - first.center_px), (last.center_px - first.center_px).x, (last.center_px - first.center_px).y);
        for (int model = 0; model < 2; ++model) {
            RimOptions ro;
            ro.samples = 90;
            ro.band_px = 4;
            ro.radius_band_px = 2;
            if (model) set_rim_model(ro, rig, true);
            const RimMeasurement m = measure_sphere_rim(img, kCamera, T, rig.sphere_center_m, rig.sphere_radius_m, ro);
            double sum[8] = {0}, cnt[8] = {0};
            for (size_t k = 0; k < m.edges.size(); ++k) {
                const cv::Point2d p = m.edges[k].point;
                double best = 1e9;
                size_t bi = 0;
                for (size_t j = 0; j < truth.outline_px.size(); ++j) {
                    const double d = cv::norm(truth.outline_px[j] - p);
                    if (d < best) best = d, bi = j;
                }
                const double sgn = cv::norm(p - truth.outline_center_px) > cv::norm(truth.outline_px[bi] - truth.outline_center_px) ? 1 : -1;
                const cv::Point2d d = p - truth.outline_center_px;
                int oct = static_cast<int>(std::floor((std::atan2(d.y, d.x) + kPi) / (2 * kPi) * 8)) % 8;
                if (k < m.inlier.size() && m.inlier[k]) sum[oct] += sgn * best, cnt[oct] += 1;
            }
            std::printf("  model %d ok %d rms %.2f inliers %d shift %.2f | mean residual px (count) by octant:", model, m.ok,
                        m.rms_px, m.inliers, m.edge_model_shift_px);
            for (int o = 0; o < 8; ++o) std::printf(" %+.2f(%d)", cnt[o] ? sum[o] / cnt[o] : 0.0, static_cast<int>(cnt[o]));
            std::printf("\n");
            double top = 0, n_top = 0, bottom = 0, n_bottom = 0;
            for (int o = 0; o < 8; ++o) (o < 4 ? top : bottom) += sum[o], (o < 4 ? n_top : n_bottom) += cnt[o];
            ASSERT_GT(n_top, 0);
            ASSERT_GT(n_bottom, 0);
            // Tolerances: the measured means, 0.2-0.9 px (no model) and 0.6-1.4 px (model, the
            // first three frames, the most blurred against the table), with room.
            if (model == 0) EXPECT_LT((top + bottom) / (n_top + n_bottom), -0.1) << "frame " << f;
            if (model == 1 && f < 3) EXPECT_GT(top / n_top - bottom / n_bottom, 0.4) << "frame " << f;
        }
    }
}

// The rim points each view kept, against the truth outline (the true pose and sphere), by
// octant of the ball (image x right, y down; 0: from -x, turning toward -y; 4-7 the lower
// half): where a ball resting on the table loses its rim. PROBETOOL_SPHERE_SEEDS seeds from
// 100 (default 1), PROBETOOL_SPHERE_SUPPORT as above (default: table). Diagnostic: prints,
// asserts that every view kept rim points to compare.
TEST(SphereMirror, TheKeptRimAgainstTheTruthOutlineByOctant) {
    const char* env = std::getenv("PROBETOOL_SPHERE_SEEDS");
    const int seeds = env ? std::max(1, std::atoi(env)) : 1;
    const char* support_env = std::getenv("PROBETOOL_SPHERE_SUPPORT");
    const std::string holder = support_env ? support_env : "table";
    Support support = Support::None;
    for (const Support s : {Support::None, Support::Post, Support::Ring})
        if (holder == support_name(s)) support = s;
    const char* first_env = std::getenv("PROBETOOL_SPHERE_FIRST_SEED");
    const int first = first_env ? std::atoi(first_env) : 100;
    for (int s = 0; s < seeds; ++s) {
        const uint64_t seed = first + s;
        const MirrorCase c = mirror_case(seed, support, holder == "table");
        const std::string dir = fixtures::scratch("sphere-mirror-octants-" + holder + "-" + std::to_string(seed));
        const SphereFramesResult r = calibrate_sphere_frames(render_case(c, dir, seed), kCamera, c.nominal, SphereFramesOptions());
        write_sphere_plots(r, kCamera, dir);
        const Rig& rig = c.studio.rig;
        std::printf("seed %d: centre %+.2f %+.2f %+.2f mm, radius %+.3f mm\n", static_cast<int>(seed),
                    (r.sphere.center_m[0] - rig.sphere_center_m[0]) * 1e3, (r.sphere.center_m[1] - rig.sphere_center_m[1]) * 1e3,
                    (r.sphere.center_m[2] - rig.sphere_center_m[2]) * 1e3, (r.sphere.radius_m - rig.sphere_radius_m) * 1e3);
        for (size_t v = 0; v < r.views.size(); ++v) {
            const int i = std::atoi(r.views[v].name.substr(5, 2).c_str());
            const Vec3 S = c.poses[i].to_camera(rig.sphere_center_m);
            const double alpha = std::asin(rig.sphere_radius_m / cv::norm(S));
            const cv::Point2d mid = kCamera.project(S);
            double sum[8] = {0}, cnt[8] = {0}, rsum[8] = {0}, rcnt[8] = {0};
            for (int kept = 0; kept < 2; ++kept)
                for (const cv::Point2d& q : kept ? r.views[v].edge_pixels : r.views[v].rejected_edge_pixels) {
                    const double res = kCamera.focal_length_px() * (angle_between(normalized(kCamera.unproject(q)), normalized(S)) - alpha);
                    const cv::Point2d d = q - mid;
                    const int oct = static_cast<int>(std::floor((std::atan2(d.y, d.x) + kPi) / (2 * kPi) * 8)) % 8;
                    (kept ? sum : rsum)[oct] += res, (kept ? cnt : rcnt)[oct] += 1;
                }
            std::printf("  %s kept:", r.views[v].name.c_str());
            for (int o = 0; o < 8; ++o) std::printf(" %+.2f(%d)", cnt[o] ? sum[o] / cnt[o] : 0.0, static_cast<int>(cnt[o]));
            std::printf(" | rival %.2f %+.2f %+.2f px", r.views[v].rim_rival_score, r.views[v].rim_rival_mean_px, r.views[v].rim_rival_max_px);
            std::printf(" | rejected:");
            for (int o = 0; o < 8; ++o) std::printf(" %+.2f(%d)", rcnt[o] ? rsum[o] / rcnt[o] : 0.0, static_cast<int>(rcnt[o]));
            std::printf("\n");
            EXPECT_FALSE(r.views[v].edge_pixels.empty());
        }
        for (const std::string& why : r.rejected) std::printf("  rejected %s\n", why.c_str());
        // The same points over the truth outline, and one view's profile across the truth rim.
        SphereFramesResult truth = r;
        truth.sphere.center_m = rig.sphere_center_m;
        truth.sphere.radius_m = rig.sphere_radius_m;
        for (size_t v = 0; v < r.views.size(); ++v) truth.sphere.poses[v] = c.poses[std::atoi(r.views[v].name.substr(5, 2).c_str())];
        std::filesystem::create_directories(dir + "/truth");
        write_sphere_plots(truth, kCamera, dir + "/truth");
        if (r.views.empty()) continue;
        const cv::Mat img = load_image(r.files[0]);
        const Pose& T = truth.sphere.poses[0];
        const SphereOutline o = sphere_outline(kCamera, T.to_camera(rig.sphere_center_m), rig.sphere_radius_m, 16);
        std::printf("  %s radius %.1f px; grey along the outward normal at -8..+4 px of the truth rim:\n", r.views[0].name.c_str(), o.radius_px);
        for (size_t k = 0; k < o.outline_px.size(); ++k) {
            const cv::Point2d n = (o.outline_px[k] - o.outline_center_px) * (1.0 / cv::norm(o.outline_px[k] - o.outline_center_px));
            std::printf("   dir %+5.0f deg:", rad2deg(std::atan2(n.y, n.x)));
            for (double s = -8; s <= 4; s += 1) {
                const cv::Point2d q = o.outline_px[k] + n * s;
                const cv::Vec3b px = img.at<cv::Vec3b>(cvRound(q.y), cvRound(q.x));
                std::printf(" %3d", (px[0] + px[1] + px[2]) / 3);
            }
            std::printf("\n");
        }
    }
}
