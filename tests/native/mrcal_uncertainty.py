#!/usr/bin/python3
"""Debian's mrcal on a calibration problem written by the native tests (uncertainty_test.cpp).

Reads a JSON problem (lens model, image size, board geometry, observations, the solved state
as a seed, the problem selections, pixels and a distance), re-solves it with mrcal.optimize
(outlier rejection off) and prints, as JSON, mrcal.projection_uncertainty's worst-direction
1-sigma at each pixel, with mrcal's solved intrinsics and the pixel noise it inferred.

usage: mrcal_uncertainty.py problem.json
"""
import json
import sys

import numpy as np
import mrcal


def main(path):
    with open(path) as f:
        p = json.load(f)
    rows, cols = p["rows"], p["cols"]
    observations = np.array(p["observations"], dtype=float).reshape(-1, rows, cols, 3)
    nviews = observations.shape[0]
    indices = np.zeros((nviews, 3), dtype=np.int32)
    indices[:, 0] = np.arange(nviews)  # frame i seen by camera 0, which sits at the reference
    indices[:, 2] = -1
    inputs = dict(
        intrinsics=np.array([p["intrinsics"]], dtype=float),
        extrinsics_rt_fromref=np.zeros((0, 6)),
        frames_rt_toref=np.array(p["frames_rt_toref"], dtype=float),
        points=None,
        observations_board=observations,
        indices_frame_camintrinsics_camextrinsics=indices,
        observations_point=None,
        indices_point_camintrinsics_camextrinsics=None,
        lensmodel=p["lensmodel"],
        imagersizes=np.array([p["imagersize"]], dtype=np.int32),
        calobject_warp=None,
        do_optimize_intrinsics_core=p["do_optimize_intrinsics_core"],
        do_optimize_intrinsics_distortions=True,
        # projection_uncertainty() insists on it; one camera at the reference has no extrinsics
        do_optimize_extrinsics=True,
        do_optimize_frames=True,
        do_optimize_calobject_warp=False,
        calibration_object_spacing=p["spacing"],
        do_apply_outlier_rejection=False,
        do_apply_regularization=p["do_apply_regularization"],
    )
    stats = mrcal.optimize(**inputs)
    model = mrcal.cameramodel(optimization_inputs=inputs, icam_intrinsics=0)
    lensmodel, intrinsics = model.intrinsics()
    q = np.array(p["pixels"], dtype=float)
    v = mrcal.unproject(q, lensmodel, intrinsics, normalize=True)
    distance = p["distance_m"]
    atinfinity = not distance > 0
    pcam = v if atinfinity else v * distance
    sigma = mrcal.projection_uncertainty(pcam, model, atinfinity=atinfinity, what="worstdirection-stdev")
    x = mrcal.optimizer_callback(**inputs, no_jacobian=True, no_factorization=True)[1]
    noise = np.std(mrcal.residuals_chessboard(inputs, residuals=x).ravel())
    json.dump({"sigma_px": np.atleast_1d(sigma).tolist(), "intrinsics": intrinsics.tolist(),
               "rms_px": stats["rms_reproj_error__pixels"], "observed_pixel_uncertainty": float(noise)}, sys.stdout)
    print()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
