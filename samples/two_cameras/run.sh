#!/bin/sh
# The two-camera setup: the scene camera films the AR view on an orbit while an environment
# camera (a 640x480 webcam on a bracket, 0.30 m from the ball) watches the ball and the tag.
# The studio films both (simulate --env-camera), calibrate rig-camera finds the environment
# camera's pose relative to the tag from its own frames (rig.json environment_camera, with its
# sigma), and probe --env-input builds the map from the environment camera alone while the scene
# camera's frames give the poses (scene.jsonl). The single-camera probe on the same scene frames
# is run beside it for comparison.
# Usage: samples/two_cameras/run.sh [OUT_DIR]   (from the repository's root)
set -e
out=${1:-out/two_cameras}
./probetool simulate --hdri /usr/share/blender/datafiles/studiolights/world/sunset.exr \
    --frames 12 --width 1280 --height 720 --env-camera --out "$out/frames"
./probetool calibrate rig-camera --input "$out/frames/env" --camera "$out/frames/env/camera.cameramodel" \
    --rig "$out/frames/rig.json" --out "$out/rig.json" --report "$out/rig_camera"
./probetool probe --input "$out/frames" --camera "$out/frames/camera.cameramodel" --rig "$out/rig.json" \
    --env-input "$out/frames/env" --out "$out/probe"
./probetool probe --input "$out/frames" --camera "$out/frames/camera.cameramodel" --rig "$out/frames/rig.json" \
    --out "$out/probe_single"
