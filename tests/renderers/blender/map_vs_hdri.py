# The probe's unwrapped map (marker frame M, docs/conventions.md) against the HDRI as Blender's
# Cycles looks it up, over the sky the view covers (elevation > 8.6 deg: above the table).
#   blender -b --factory-startup -P map_vs_hdri.py -- MAP.exr CONF.exr HDRI.exr SCALE OUT.json
# SCALE: what the HDRI's radiance reads in the map's unit (2^film exposure, for exposure 1 s).
# Writes the median ratio map / truth and the median relative error over those texels, and the
# same for the best of the HDRI turned about +z in 5 deg steps or mirrored (a convention error
# would put the best elsewhere than 0 deg, unmirrored).
import json
import math
import sys

import bpy
import numpy as np

map_path, conf_path, hdri_path, scale, out_path = sys.argv[sys.argv.index("--") + 1:]
scale = float(scale)


def load(path):
    im = bpy.data.images.load(path)
    w, h = im.size
    return np.array(im.pixels[:]).reshape(h, w, 4)[::-1, :, :3]  # row 0 the top


ours, conf, hdri = load(map_path), load(conf_path)[..., 0], load(hdri_path)
H, W = ours.shape[:2]
Hh, Wh = hdri.shape[:2]
v, u = np.mgrid[0:H, 0:W]
theta, phi = math.pi * (v + 0.5) / H, 2 * math.pi * (u + 0.5) / W
d = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], -1)


def hdri_at(turn_deg, sign):
    """Cycles' equirectangular lookup: u = (atan2(y, x) - pi) / (-2 pi), the image's top +z."""
    ub = (sign * (np.arctan2(d[..., 1], d[..., 0]) + math.radians(turn_deg)) - math.pi) / (-2 * math.pi) % 1.0
    vb = np.arccos(np.clip(d[..., 2], -1, 1)) / math.pi
    return scale * hdri[np.clip((vb * Hh).astype(int), 0, Hh - 1), np.clip((ub * Wh).astype(int), 0, Wh - 1)].mean(-1)


sky = (conf > 0.2) & (d[..., 2] > 0.15)
lum = ours.mean(-1)[sky]


def figures(turn_deg, sign):
    ref = hdri_at(turn_deg, sign)[sky]
    ratio = lum / np.maximum(ref, 1e-6)
    log_err = np.log(np.maximum(ratio, 1e-6))
    return {"turn_deg": turn_deg, "mirrored": sign < 0, "median_ratio": float(np.median(ratio)),
            "median_rel_err": float(np.median(np.abs(ratio - 1))),
            "log_mad": float(np.median(np.abs(log_err - np.median(log_err))))}


best = min((figures(t, s) for s in (1, -1) for t in range(0, 360, 5)), key=lambda f: f["log_mad"])
result = {"texels": int(sky.sum()), "as_mapped": figures(0, 1), "best": best}
json.dump(result, open(out_path, "w"), indent=1)
print("map_vs_hdri:", json.dumps(result))
