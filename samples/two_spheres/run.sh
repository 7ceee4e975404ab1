#!/bin/sh
# The two-sphere setup: two chrome balls 24 cm apart with the tag between them, the sunset HDRI
# and a desk lamp 40 cm away (a 2.5 cm bulb); the studio films it, the probe triangulates the
# lamp and keeps the sun directional (lighting.json: model, parallax_deg, position_m).
# Usage: samples/two_spheres/run.sh [OUT_DIR]   (from the repository's root)
set -e
out=${1:-out/two_spheres}
here=$(dirname "$0")
./probetool simulate --hdri /usr/share/blender/datafiles/studiolights/world/sunset.exr \
    --rig "$here/rig.json" --point-light 0.24,-0.18,0.31,0.025,23 \
    --frames 6 --width 1280 --height 720 --orbit-radius-m 0.6 --orbit-height-m 0.35 \
    --orbit-start-deg -100 --orbit-sweep-deg 10 --exposure-s 0.01,0.04 --out "$out/frames"
./probetool probe --input "$out/frames" --camera "$out/frames/camera.cameramodel" --rig "$out/frames/rig.json" --out "$out/probe"
