#pragma once
// The synthetic studio: what a camera sees of a mirrored sphere beside an AprilTag on a
// table under a real HDRI, with every quantity known, so each stage can be scored.
//
// Simplifications, stated: the environment is infinitely distant; by default the mirror
// reflects the HDRI only (not the table or the tag), so the truth environment is exact; with
// mirror_reflects_table, reflected rays that meet the table see it as a camera ray would
// (what the reflectance calibration measures), and the truth environment is then the HDRI
// only above the table. The table is Lambertian, sees the upper hemisphere (not the sphere's
// reflection), and the sphere's shadow on it is the cap that the sphere covers, at the cap's
// mean radiance.
#include "camera/camera_model.hpp"
#include "core/envmap.hpp"
#include "core/response.hpp"
#include "core/rig.hpp"
#include "lighting/sh.hpp"

#include <functional>
#include <memory>
#include <string>

namespace pt {

struct StudioOptions {
    std::string hdri_path;
    double env_rotation_deg = 0;
    double env_scale = 1;
    Rig rig;
    Vec3 table_albedo = Vec3(0.45, 0.45, 0.45);
    double table_half_extent_m = 0.6;
    double gain = 1;
    Response response;
    double noise_sigma = 0.002;
    double shot_noise = 0.0005;
    int supersampling = 2;
    int threads = 0;
    // Rays the sphere reflects onto the table (within its extent) see the table, tag and the
    // sphere's shadow, times the reflectance; off: the HDRI, as the truth environment says.
    bool mirror_reflects_table = false;
};

// The tag's printed pattern: cells of the family's image (white border included), row 0 the
// tag's top edge (+y), 1 = white.
struct TagPattern {
    cv::Mat cells;        // CV_8U, 0 or 1
    int black_cells = 0;  // cells across the black square (the marker size)
};
TagPattern make_tag_pattern(const std::string& family, int id);

class Studio {
public:
    Studio(const StudioOptions& options, const CameraModel& camera);

    // Linear radiance (RGB float) reaching each pixel, before exposure and film.
    cv::Mat render_radiance(const Pose& T_cm) const;
    // The filmed frame: 8-bit RGB after exposure, gain, noise, clipping and response.
    cv::Mat render(const Pose& T_cm, double exposure_s, uint64_t seed) const;
    cv::Mat film(const cv::Mat& radiance, double exposure_s, uint64_t seed) const;

    cv::Mat truth_environment(int height) const;  // in M, DESIGN convention
    DominantLight dominant_light() const;
    // An exposure at which a white sheet on the table reads about 0.5 linear.
    double suggested_exposure() const;
    double table_irradiance() const { return table_irradiance_; }

    const StudioOptions& options() const { return options_; }
    const CameraModel& camera() const { return camera_; }

private:
    cv::Vec3f environment(const Vec3& d_m, double footprint_rad) const;
    Vec3 table_albedo(const Vec3& x_m) const;
    cv::Vec3d table_irradiance_at(const Vec3& x_m) const;
    // Where the ray from o along d meets the table (z = 0, within its extent), if it does.
    bool table_hit(const Vec3& o, const Vec3& d, Vec3* x_m) const;
    // The Lambertian table's radiance at x under irradiance e: what any ray meeting it sees.
    Vec3 table_radiance(const Vec3& x_m, const cv::Vec3d& e) const;

    StudioOptions options_;
    CameraModel camera_;
    RayGrid rays_;
    cv::Mat env_m_;  // the HDRI rotated into M, scaled
    std::unique_ptr<EnvPyramid> pyramid_;
    TagPattern tag_;
    double table_irradiance_ = 0;  // luminance, for exposure
    cv::Vec3d table_irradiance_rgb_;
};

struct SequenceOptions {
    int frame_count = 12;
    double fps = 30;
    std::vector<double> exposures_s;  // cycle; empty or <= 0: the studio's suggestion
    double orbit_radius_m = 0.55;
    double orbit_height_m = 0.35;
    double orbit_start_deg = -110, orbit_sweep_deg = 40;
    uint64_t seed = 1;
    int truth_env_height = 256;
};

// Writes frames, frames.json, camera.cameramodel, rig.json and truth/ (docs/formats.md).
// progress(fraction, stage) returns false to cancel.
void write_sequence(const Studio& studio, const SequenceOptions& options, const std::string& out_dir,
                    const std::function<bool(double, const char*)>& progress);

// The camera poses of a sequence: an orbit around the middle of tag and sphere.
std::vector<Pose> orbit_poses(const Rig& rig, const SequenceOptions& options);

}  // namespace pt
