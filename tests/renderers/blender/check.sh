#!/usr/bin/env bash
# make check-blender: frames of the rig rendered by Blender Cycles (an independent renderer, a
# real chrome ball on a post mirroring the table), then the tracker's tag pose and
# `calibrate sphere` from a rig guess 2 cm and 3 mm off, checked against the Blender scene's
# truth (compare.py). Installs blender when missing. Not part of `make test`.
#   BLENDER_OUT (default build/blender), BLENDER_SAMPLES (24), BLENDER_HDRI (city),
#   BLENDER_REUSE=1 keeps frames already rendered there, BLENDER_FRESNEL the rigs' sphere.fresnel
#   (1, the default: the Principled metallic ball's reflectance rises to 1 at grazing, as real
#   chrome's does; 0 for frames rendered with render_rig.py --mirror glossy).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
here="$root/tests/renderers/blender"
out="${BLENDER_OUT:-$root/build/blender}"
samples="${BLENDER_SAMPLES:-24}"
fresnel="${BLENDER_FRESNEL:-1}"
hdri="/usr/share/blender/datafiles/studiolights/world/${BLENDER_HDRI:-city}.exr"
start=$(date +%s)

if ! command -v blender > /dev/null; then
  echo "check-blender: installing blender (Debian)"
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq blender > /tmp/probetool-blender-apt.log 2>&1 \
    || { tail -20 /tmp/probetool-blender-apt.log >&2; exit 1; }
fi

mkdir -p "$out"
# The true rig: the default tag and a 30 mm chrome ball (reflectance 0.63, fresnel 1) 12 cm beside it.
cat > "$out/rig_true.json" <<EOF
{"marker": {"family": "tag36h11", "id": 0, "size_m": 0.10},
 "sphere": {"center_m": [0.12, 0.0, 0.05], "radius_m": 0.03, "reflectance": [0.63, 0.63, 0.63], "fresnel": $fresnel}}
EOF
# The guess: the centre 20 mm off (12, 16, 0 mm), the radius 3 mm too large.
cat > "$out/rig_guess.json" <<EOF
{"marker": {"family": "tag36h11", "id": 0, "size_m": 0.10},
 "sphere": {"center_m": [0.132, 0.016, 0.05], "radius_m": 0.033, "reflectance": [0.63, 0.63, 0.63], "fresnel": $fresnel}}
EOF

if [ "${BLENDER_REUSE:-0}" != 1 ] || [ ! -f "$out/truth/scene.json" ]; then
  t0=$(date +%s)
  blender -b --factory-startup -P "$here/render_rig.py" -- --rig "$out/rig_true.json" \
    --marker-svg "$root/calibration/targets/marker.svg" \
    --marker-png "$root/calibration/targets/marker_300dpi.png" \
    --hdri "$hdri" --out "$out" --views 8 --samples "$samples" --distance-m 0.4 --exposure -0.5 \
    > "$out/blender.log" 2>&1 || { tail -20 "$out/blender.log" >&2; exit 1; }
  echo "check-blender: rendered 8 views in $(( $(date +%s) - t0 )) s ($(grep -o '"render_s_per_frame": [0-9.]*' "$out/truth/scene.json"))"
fi

# The tracker's pose on each view: the probe on a folder of that frame alone (each view's own
# reading; one folder of all 8 gives the same poses since the tracker searches the full frame
# for a tag its crop cuts, README "The tag on blurred frames").
rm -rf "$out/probe" "$out/report"
for png in "$out"/png/view_*.png; do
  name="$(basename "$png" .png)"
  mkdir -p "$out/probe/$name/frames"
  ln -sf "$png" "$out/probe/$name/frames/$name.png"
  printf '{"frames": [{"file": "%s.png", "exposure_s": 1.0, "gain": 1.0, "timestamp_s": 0.0}], "response": {"kind": "srgb"}}\n' \
    "$name" > "$out/probe/$name/frames/frames.json"
  "$root/probetool" probe --input "$out/probe/$name/frames" --camera "$out/camera.cameramodel" \
    --rig "$out/rig_true.json" --out "$out/probe/$name" > "$out/probe/$name/probe.log" 2>&1 \
    || { cat "$out/probe/$name/probe.log" >&2; exit 1; }
done
"$root/probetool" calibrate sphere --input "$out/png" --camera "$out/camera.cameramodel" \
  --rig "$out/rig_guess.json" --out "$out/rig_calibrated.json" --report "$out/report" \
  > "$out/calibrate.log" 2>&1 || { cat "$out/calibrate.log" >&2; exit 1; }
# The map: view_2 unwrapped at its true pose against the HDRI (film exposure -0.5 stops).
"$root/probetool" unwrap --frame "$out/png/view_2.png" --camera "$out/camera.cameramodel" \
  --rig "$out/rig_true.json" --pose "$out/truth/poses.json" --exposure-s 1 --height 64 \
  --out "$out/unwrap_view_2.exr" --confidence "$out/unwrap_view_2_confidence.exr" > "$out/unwrap.log" 2>&1 \
  || { cat "$out/unwrap.log" >&2; exit 1; }
blender -b --factory-startup -P "$here/map_vs_hdri.py" -- "$out/unwrap_view_2.exr" \
  "$out/unwrap_view_2_confidence.exr" "$hdri" 0.70710678 "$out/map.json" > "$out/map.log" 2>&1 \
  || { tail -20 "$out/map.log" >&2; exit 1; }
status=0
python3 "$here/compare.py" "$out" || status=$?
echo "check-blender: wall time $(( $(date +%s) - start )) s (outlines: $out/report/outline_*.png)"
exit $status
