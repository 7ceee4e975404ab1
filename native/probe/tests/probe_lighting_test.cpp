// The probe's lighting (SH9, lights with stable ids) and its HDR merge of exposure cycles,
// against the studio's truth.
#include "core/envmap.hpp"
#include "env_measures.hpp"
#include "fixtures.hpp"
#include "lighting/lighting_json.hpp"
#include "lighting/sh.hpp"
#include "marker/marker.hpp"
#include "probe/probe.hpp"
#include "studio/studio.hpp"

#include <gtest/gtest.h>
#include <functional>
#include <cstdio>
#include <set>

using namespace pt;

namespace {

using fixtures::sun_energy;

// The tag's truth as the marker stage: exposures too short for the detector still get their
// pose, so the test measures the merge alone (a live bracket tracks on its longer exposures).
MarkerFn truth_marker(const CameraModel& camera, const Rig& rig, const Pose* pose) {
    return [&camera, rig, pose](const cv::Mat&) {
        MarkerReading m;
        m.found = true;
        m.pose = *pose;
        const auto c = marker_corners_m(rig.marker_size_m);
        for (int k = 0; k < 4; ++k) m.corners_px[k] = camera.project(pose->to_camera(c[k]));
        return m;
    };
}

}  // namespace

// Sunset along the default orbit (8 frames), a 128-row map. Returns what the
// dominant light did: id changes once reported, worst angle to the studio's dominant light,
// frames reported, frames where it was flagged clipped.
struct DominantTrack {
    int id = -1, id_changes = 0, reported = 0, clipped = 0;
    double worst_deg = 0, worst_map_deg = 0;
    LightingFrame last;
};
// The studio under the sunset; `world` turns effects off; refine_sphere: the sphere stage's
// edge refinement (false: the sphere where the tag's pose puts it).
DominantTrack orbit_dominant_light(double exposure_scale, bool truth_pose, int width, int height,
                                   const std::function<void(StudioOptions&)>& world, bool refine_sphere = true) {
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    o.supersampling = 1;
    world(o);
    const Studio studio(o, CameraModel::pinhole_from_fov(width, height, 60));
    ProbeOptions po;
    po.env_height = 128;
    po.response = o.response;
    po.threads = 0;
    po.check_exposure = !truth_pose;
    po.refine_sphere = refine_sphere;
    Pose pose;
    Probe probe(studio.camera(), o.rig, po, truth_pose ? truth_marker(studio.camera(), o.rig, &pose) : MarkerFn());
    SequenceOptions s;
    s.frame_count = 8;
    const std::vector<Pose> poses = orbit_poses(o.rig, s);
    const double exposure = studio.suggested_exposure() * exposure_scale;
    const Vec3 sun = studio.dominant_light().direction;
    DominantTrack out;
    for (size_t i = 0; i < poses.size(); ++i) {
        pose = poses[i];
        const ProbeResult r = probe.process(studio.render(poses[i], exposure, 11 + i), i / 30.0, exposure);
        EXPECT_EQ(r.state, ProbeState::Tracking) << "frame " << i << ": " << probe_state_name(r.state);
        if (r.state != ProbeState::Tracking) continue;
        EXPECT_TRUE(probe.has_lighting());
        EXPECT_GT(r.timings.lighting_ms, 0);
        const LightingFrame& l = probe.lighting();
        EXPECT_GT(l.sh9[0][0], 0);
        if (l.lights.empty()) continue;
        const Light& top = l.lights.front();
        ++out.reported;
        if (out.id >= 0 && top.id != out.id) ++out.id_changes;
        out.id = top.id;
        const double err = rad2deg(angle_between(top.direction, sun));
        out.worst_deg = std::max(out.worst_deg, err);
        out.clipped += top.clipped;
        const double map_err = rad2deg(angle_between(find_dominant_light(probe.environment()).direction, sun));
        out.worst_map_deg = std::max(out.worst_map_deg, map_err);
        std::printf("x%g frame %zu: %zu lights, dominant id %d, %.3f deg from the sun (map's brightest spot %.3f), clipped %d, "
                    "radius %.2f deg, lighting %.2f ms\n",
                    exposure_scale, i, l.lights.size(), top.id, err, map_err, top.clipped, top.angular_radius_deg, r.timings.lighting_ms);
    }
    out.last = probe.lighting();
    return out;
}

TEST(ProbeLighting, DominantLightKeepsItsIdAndSitsOnTheSun) {
    // 1280x720. At the studio's suggestion / 1000 the sun does not clip (its brightest
    // 128-row texel reads ~0.5 of full scale), but the tag is too dark to detect (it reads
    // down to suggestion / 20): the tag's truth stands in for the marker stage. Tolerances:
    // one id over the orbit once reported (appear_frames = 3: from the 3rd frame), not
    // clipped; the map's brightest compact spot (find_dominant_light) within 1 deg of the
    // studio's sun (measured 0.67..0.72 on the realistic default world: 1.4 deg texels, the
    // ball's footprint blurs the sun to ~5 deg); the adaptive light within 1 deg (measured
    // 0.34..0.55: its direction is its region's core, the texels above half its peak; the
    // region, 6 deg in radius, also takes in the sunset's glow above the sun and the mirrored
    // table's bright edge beside it, which put the region's energy centroid 1.8..2.3 deg off);
    // lighting.json reads back what was written.
    const DominantTrack t = orbit_dominant_light(1.0 / 1000, true, 1280, 720, [](StudioOptions&) {});
    EXPECT_GE(t.reported, 6);
    EXPECT_EQ(t.id_changes, 0);
    EXPECT_LT(t.worst_map_deg, 1.0);
    EXPECT_LT(t.worst_deg, 1.0);
    EXPECT_EQ(t.clipped, 0);
    const std::string path = fixtures::scratch("probe-lighting") + "/lighting.json";
    write_lighting_json(t.last, path);
    const LightingFrame back = read_lighting_json(path);
    ASSERT_EQ(back.lights.size(), t.last.lights.size());
    ASSERT_FALSE(back.lights.empty());
    EXPECT_EQ(back.lights.front().id, t.id);
    EXPECT_NEAR(back.sh9[0][1], t.last.sh9[0][1], 1e-6 * std::fabs(t.last.sh9[0][1]) + 1e-12);
}

TEST(ProbeLighting, TrackedTagWithAClippedSun) {
    // 640x480, the real tracker at suggestion / 20, the realistic default world: the sun clips
    // (~25x full scale). One id over the orbit; the light, a clipped blob, within 2 deg
    // (measured 1.04..1.25; the map's brightest texel 1.8..2.7); flagged clipped at least once
    // (measured 1 of 6: the map's texels there also get unclipped samples from the blob's
    // edge taps as the reflection moves over the ball, and the accumulator flags a texel only
    // while its clipped samples outweigh its valid ones).
    // The sphere where the tag's pose puts it (0.4 px from the truth here): on this world the
    // sphere stage's edge refinement moves the 26 px ball's centre 1.5-2.4 px off (down and
    // right, toward the post and the mirrored table), which turns the sun's reflection near
    // the ball's centre 9-11 deg away; that refinement is the sphere stage's to fix.
    const DominantTrack t = orbit_dominant_light(1.0 / 20, false, 640, 480, [](StudioOptions&) {}, false);
    EXPECT_GE(t.reported, 5);
    EXPECT_EQ(t.id_changes, 0);
    EXPECT_LT(t.worst_deg, 2.0);
    EXPECT_GE(t.clipped, 1);
}

TEST(ProbeHdr, ExposureCycleRecoversTheClippedSun) {
    // 1280x720, a 128-row map. A static camera opposite the sun (its reflection well inside the ball) cycling three
    // exposures, x1, x1/16, x1/256 of one that clips the sun: the short one keeps the sun
    // below code 250. The merged map's sun energy must be within 15 % of the HDRI's (the
    // unwrap test gets 10 % from one ideal exposure; measured 1.11: one noise-free frame of the
    // short exposure at this pose measures 1.085 itself, RecordedBracket in bracket_test.cpp),
    // while the long exposure alone is far off (under half;
    // measured 0.30). Latency: the full bracket is in the map from the 3rd frame on.
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    o.supersampling = 1;
    // The camera stands on the sun's side of the ball: its body would hide the sun's
    // reflection, the very thing this test merges.
    o.camera_body = false;
    const Studio studio(o, CameraModel::pinhole_from_fov(1280, 720, 60));
    const DominantLight truth = studio.dominant_light();
    const Vec3 S = o.rig.sphere_center_m;
    const Vec3 toward = normalized(Vec3(truth.direction[0], truth.direction[1], 0));
    // Aimed between the tag (at the origin) and the ball so that both are in the frame.
    const Pose pose = look_at(S + normalized(toward + Vec3(0, 0, 0.6)) * 0.5, 0.5 * S, Vec3(0, 0, 1));
    double peak = 0;
    cv::minMaxLoc(studio.truth_environment(512).reshape(1), nullptr, &peak);
    const double shortest = 0.8 / (peak * 0.8);  // the unwrap test's unclipped exposure
    const std::vector<double> cycle = {256 * shortest, 16 * shortest, shortest};
    const double truth_energy = sun_energy(studio.truth_environment(128), truth.direction);

    auto run = [&](const std::vector<double>& exposures, int frames, bool truth_pose) {
        ProbeOptions po;
        po.env_height = 128;
        po.response = o.response;
        po.threads = 0;
        po.check_exposure = false;
        po.lighting = false;
        po.bracket_hold_frames = static_cast<int>(exposures.size()) - 1;
        // With the tracked tag, the sphere from the pose alone: the edge refinement moved the
        // centre by 0.3 px between the two cycles' long frames (0.38, 0.70 px from the truth),
        // which put the two short frames' suns ~0.6 deg apart (energy ratio 0.76 with it).
        po.refine_sphere = truth_pose;
        Probe probe(studio.camera(), o.rig, po, truth_pose ? truth_marker(studio.camera(), o.rig, &pose) : MarkerFn());
        for (int i = 0; i < frames; ++i) {
            const double t = exposures[i % exposures.size()];
            const ProbeResult r = probe.process(studio.render(pose, t, 21 + i), i / 30.0, t);
            // The real tracker: the first bracket's short exposures have no velocity yet.
            const bool lost = !truth_pose && exposures.size() > 1 && (i == 1 || i == 2);
            if (!truth_pose) EXPECT_EQ(r.pose_held, i % 3 != 0 && !lost) << "frame " << i;
            EXPECT_EQ(r.state, lost ? ProbeState::MarkerLost : ProbeState::Tracking) << "frame " << i << ": " << probe_state_name(r.state) << " median "
                                                     << r.change.median_change << " energy " << r.change.energy_change;
        }
        return probe.environment();
    };
    const double merged = sun_energy(run(cycle, 6, true), truth.direction) / truth_energy;
    const double long_only = sun_energy(run({cycle[0]}, 3, true), truth.direction) / truth_energy;
    // The real tracker: the tag reads only in the long exposure; the two shorter ones take
    // its pose carried on at the camera's velocity (bracket_hold_frames = 2), exact for this
    // static camera up to the tracker's noise (pose 0.09 deg, 0.07 mm from the truth), from
    // the second bracket on. Tolerance 25 %: measured 1.02, the sun 1.0 deg off (0.81 before the
    // sun's edge texels counted by their bright tap, hdr's sample_weight; the first bracket's
    // short exposures are kept and merged when the next long one tracks).
    // The tracked pose is off by up to ~1 deg, which moves the map's sun: its energy is
    // measured about where the map puts it.
    const cv::Mat tracked_env = run(cycle, 9, false);  // two brackets after the first
    const Vec3 tracked_sun = find_dominant_light(tracked_env).direction;
    const double tracked = sun_energy(tracked_env, tracked_sun) / truth_energy;
    std::printf("sun energy / truth: bracket %.3f (tracked tag, held poses: %.3f, sun %.2f deg off), long exposure alone %.3f\n",
                merged, tracked, rad2deg(angle_between(tracked_sun, truth.direction)), long_only);
    EXPECT_NEAR(merged, 1.0, 0.15);
    EXPECT_NEAR(tracked, 1.0, 0.25);
    EXPECT_LT(long_only, 0.5);
}
TEST(ProbeHdr, MovingCameraBracketKeepsTheSun) {
    // The default orbit (40 deg in 12 frames at 30 fps: 100 deg/s, a fast pan) cycling
    // 0.042, 0.0026, 0.00016 s (x1/20, /320, /5000 of the studio's suggestion: the tag reads
    // only in the first, the sun clips in the first two). The short frames take the pose
    // carried on at the camera's velocity (bracket_hold_frames = 2). From the second bracket
    // on the map's sun stays within 2.5 deg of the HDRI's (measured 0.75..1.41, 1.32 at the last
    // frame, with the velocity path pivoting about the ball; 0.46..2.41, growing frame by frame,
    // when it pivoted about the tag's origin; holding the last pose without the velocity put the
    // sun 100+ deg off: the ball had moved ~100 px), and the tracker reports it as one light with
    // one id.
    StudioOptions o;
    o.hdri_path = fixtures::hdri("sunset");
    o.supersampling = 1;
    const Studio studio(o, CameraModel::pinhole_from_fov(1280, 720, 60));
    ProbeOptions po;
    po.env_height = 128;
    po.response = o.response;
    po.threads = 0;
    po.check_exposure = false;
    po.bracket_hold_frames = 2;
    Probe probe(studio.camera(), o.rig, po);
    SequenceOptions s;
    s.frame_count = 12;
    const std::vector<Pose> poses = orbit_poses(o.rig, s);
    const double cycle[3] = {0.042, 0.0026, 0.00016};
    const Vec3 sun = studio.dominant_light().direction;
    std::set<int> ids;
    for (size_t i = 0; i < poses.size(); ++i) {
        const double e = cycle[i % 3];
        const ProbeResult r = probe.process(studio.render(poses[i], e, 11 + i), i / 30.0, e);
        if (i < 3) continue;
        EXPECT_EQ(r.state, ProbeState::Tracking) << "frame " << i;
        EXPECT_EQ(r.pose_held, i % 3 != 0) << "frame " << i;
        const double err = rad2deg(angle_between(find_dominant_light(probe.environment()).direction, sun));
        std::printf("frame %zu (%.5f s): sun %.2f deg off\n", i, e, err);
        EXPECT_LT(err, 2.5) << "frame " << i;
        if (i >= 6) {
            ASSERT_FALSE(probe.lighting().lights.empty()) << "frame " << i;
            ids.insert(probe.lighting().lights.front().id);
        }
    }
    EXPECT_EQ(ids.size(), 1u);
}
