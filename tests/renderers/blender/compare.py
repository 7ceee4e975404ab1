#!/usr/bin/env python3
"""Compares ProbeTool's answers on the Blender frames with the Blender scene's truth.

    compare.py DIR [--centre-mm 1.0] [--radius-mm 0.5] [--pose-mm 1.0] [--pose-deg 0.2]

DIR holds render_rig.py's truth/, map_vs_hdri.py's map.json, (poses.json, scene.json), the probe's probe/<view>/frames.jsonl (the
pose from our tracker on that frame alone, the true rig) and the calibration's report/report.json. Prints
each figure; exits 1 when one is outside its tolerance (the calibration's error must also lie
within 3 reported sigma on each axis), 2 when an input is missing.
"""
import argparse
import json
import math
import os
import sys


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        print(f"compare.py: {path}: {e}", file=sys.stderr)
        sys.exit(2)


def rot_angle_deg(a, b):
    """Angle of the rotation between two row-major 3x3 rotations."""
    tr = sum(a[3 * i + k] * b[3 * i + k] for i in range(3) for k in range(3))  # trace(A^T B)
    return math.degrees(math.acos(max(-1.0, min(1.0, 0.5 * (tr - 1.0)))))


def tag_centre_cam(pose):
    return pose["t_cm_m"]  # the tag's centre (M's origin) in the camera frame


def main():
    p = argparse.ArgumentParser()
    p.add_argument("dir")
    p.add_argument("--centre-mm", type=float, default=1.0)
    p.add_argument("--radius-mm", type=float, default=0.5)
    p.add_argument("--pose-mm", type=float, default=1.0)
    p.add_argument("--pose-deg", type=float, default=0.2)
    a = p.parse_args()

    truth = {e["file"]: e for e in load(os.path.join(a.dir, "truth", "poses.json"))["poses"]}
    scene = load(os.path.join(a.dir, "truth", "scene.json"))
    failures = []

    # 1. Conventions: the tracker's tag pose on each frame against Blender's camera.
    lines = []
    worst_mm, worst_deg = 0.0, 0.0
    for name in sorted(truth):
        jsonl = os.path.join(a.dir, "probe", os.path.splitext(name)[0], "frames.jsonl")
        try:
            line = json.loads(open(jsonl).readline())
        except (OSError, ValueError) as e:
            print(f"compare.py: {jsonl}: {e}", file=sys.stderr)
            sys.exit(2)
        lines.append(line)
        if "pose" not in line:
            failures.append(f"{name}: no tag pose ({line['state']})")
            continue
        t = truth[name]
        dmm = 1000.0 * math.dist(tag_centre_cam(line["pose"]), tag_centre_cam(t))
        ddeg = rot_angle_deg(line["pose"]["R_cm"], t["R_cm"])
        worst_mm, worst_deg = max(worst_mm, dmm), max(worst_deg, ddeg)
        print(f"  tag pose {name}: {dmm:.2f} mm, {ddeg:.3f} deg ({line['state']})")
    print(f"tag pose vs truth, worst of {len(lines)}: {worst_mm:.2f} mm, {worst_deg:.3f} deg "
          f"(tolerance {a.pose_mm} mm, {a.pose_deg} deg)")
    if worst_mm > a.pose_mm or worst_deg > a.pose_deg:
        failures.append(f"tag pose {worst_mm:.2f} mm / {worst_deg:.3f} deg off")

    # 2. The sphere calibration against the ball's centre and radius in the Blender scene.
    rep = load(os.path.join(a.dir, "report", "report.json"))
    sph = rep["sphere"]
    err = [1000.0 * (c - t) for c, t in zip(sph["center_m"], scene["sphere"]["center_m"])]
    err_mm = math.sqrt(sum(e * e for e in err))
    rerr = 1000.0 * (sph["radius_m"] - scene["sphere"]["radius_m"])
    sig = sph["center_sigma_mm"]
    rsig = sph["radius_sigma_mm"]
    print(f"sphere centre error {err_mm:.2f} mm (x y z {err[0]:+.2f} {err[1]:+.2f} {err[2]:+.2f}), "
          f"1-sigma {sig[0]:.2f} {sig[1]:.2f} {sig[2]:.2f} mm; radius error {rerr:+.2f} mm, "
          f"1-sigma {rsig:.2f} mm; views used {len(rep.get('views', []))}, refused {len(rep.get('rejected', []))}")
    for r in rep.get("rejected", []):
        print(f"  refused: {r}")
    print(f"  edge_rms_px {rep.get('edge_rms_px')}, tag_rms_px {rep.get('tag_rms_px')}, "
          f"edge_outliers {rep.get('edge_outliers')}, ceres: {rep.get('ceres')}")
    if err_mm > a.centre_mm:
        failures.append(f"sphere centre {err_mm:.2f} mm off (tolerance {a.centre_mm} mm)")
    if abs(rerr) > a.radius_mm:
        failures.append(f"sphere radius {rerr:+.2f} mm off (tolerance {a.radius_mm} mm)")
    for axis, e, s in zip("xyz", err, sig):
        if abs(e) > 3.0 * s:
            failures.append(f"centre {axis} error {e:+.2f} mm outside 3 sigma ({3 * s:.2f} mm)")
    if rsig > 0 and abs(rerr) > 3.0 * rsig:
        failures.append(f"radius error {rerr:+.2f} mm outside 3 sigma ({3 * rsig:.2f} mm)")

    # 3. The unwrapped map against the HDRI (map_vs_hdri.py): scale and orientation.
    m = load(os.path.join(a.dir, "map.json"))
    mapped, best = m["as_mapped"], m["best"]
    print(f"map vs HDRI over {m['texels']} sky texels: median ratio {mapped['median_ratio']:.3f}, "
          f"median relative error {mapped['median_rel_err']:.3f}; best turn {best['turn_deg']} deg"
          f"{' mirrored' if best['mirrored'] else ''}")
    # Tolerance: the radiance scale within 5 %, texels within 15 % at the median (the sky's
    # texture against a 64-row map), and no other turn or mirror fitting better.
    if abs(mapped["median_ratio"] - 1) > 0.05 or mapped["median_rel_err"] > 0.15:
        failures.append(f"map vs HDRI: ratio {mapped['median_ratio']:.3f}, error {mapped['median_rel_err']:.3f}")
    if best["turn_deg"] != 0 or best["mirrored"]:
        failures.append(f"map vs HDRI: fits best turned {best['turn_deg']} deg (mirrored {best['mirrored']})")

    for f in failures:
        print("FAIL: " + f)
    print("check-blender: " + ("FAILED" if failures else "passed"))
    sys.exit(1 if failures else 0)


main()
