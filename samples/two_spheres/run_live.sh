#!/bin/sh
# The two-sphere setup live: no folder, the studio: source films rig.json's two balls and the desk
# lamp (the URI's point-light) frame by frame as the probe reads them, the way a camera:N runs.
# The probe triangulates the lamp and keeps the sun directional (lighting.json: model,
# parallax_deg, position_m), as run.sh does on a recording.
# Usage: samples/two_spheres/run_live.sh [OUT_DIR]   (from the repository's root)
set -e
out=${1:-out/two_spheres_live}
here=$(dirname "$0")
./probetool probe --input 'studio:sunset?point-light=0.24,-0.18,0.31,0.025,23' \
    --camera "$here/camera_1280x720.cameramodel" --rig "$here/rig.json" \
    --exposure-cycle 0.01,0.04 --max-frames 12 --out "$out"
