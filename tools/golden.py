#!/usr/bin/env python3
"""Golden outputs of peer libraries for caudal's image and signal processing, computed once.

    pip install numpy scipy scikit-image opencv-python-headless
    python3 tools/golden.py ../shared/data/open-frames/run-01/frames > tests/golden/peers.json

- scikit-image `threshold_otsu` on three example frames and on a synthetic bimodal image;
- SciPy `savgol_filter` (mode="interp") for smoothing and first and second derivatives, and
  `CubicSpline` with natural and clamped ends;
- OpenCV `undistortPoints` with the thesis camera (appendix A) on a grid of pixels.
"""
import json
import sys

import cv2
import numpy as np
import scipy
import skimage
from scipy.interpolate import CubicSpline
from scipy.signal import savgol_filter
from skimage.filters import threshold_otsu
from skimage.io import imread

frames_dir = sys.argv[1]
out = {"versions": {"numpy": np.__version__, "scipy": scipy.__version__,
                    "scikit-image": skimage.__version__, "opencv": cv2.__version__}}

otsu = {}
for name in ["000000.png", "000061.png", "000150.png"]:
    img = imread(f"{frames_dir}/{name}")
    otsu[name] = int(threshold_otsu(img))
rng = np.random.default_rng(7)
synth = np.concatenate([rng.normal(40, 8, 3000), rng.normal(170, 20, 1000)]).clip(0, 255).astype(np.uint8)
out["otsu"] = {"frames": otsu, "synthetic": {"pixels": synth.tolist(), "threshold": int(threshold_otsu(synth))}}

t = np.arange(60) * 0.05
y = np.sin(2.0 * t) + 0.3 * np.cos(7.0 * t) + 0.05 * rng.normal(size=t.size)
out["savgol"] = {"y": y.tolist(), "delta": 0.05, "cases": []}
for window, order in [(7, 3), (11, 2), (9, 4)]:
    for deriv in [0, 1, 2]:
        if deriv > order:
            continue
        z = savgol_filter(y, window, order, deriv=deriv, delta=0.05, mode="interp")
        out["savgol"]["cases"].append({"window": window, "order": order, "deriv": deriv, "out": z.tolist()})

kx = np.array([0.0, -0.03, -0.06, -0.09, -0.125])[::-1]
ky = np.array([0.0, 0.002, 0.008, 0.015, 0.024])[::-1]
xs = np.linspace(kx[0], kx[-1], 25)
nat = CubicSpline(kx, ky, bc_type="natural")
cl = CubicSpline(kx, ky, bc_type=((1, -0.4), (1, 0.0)))
out["spline"] = {"x": kx.tolist(), "y": ky.tolist(), "at": xs.tolist(),
                 "natural": nat(xs).tolist(), "natural_slope": nat(xs, 1).tolist(),
                 "clamped_first_slope": -0.4, "clamped_last_slope": 0.0,
                 "clamped": cl(xs).tolist(), "clamped_slope": cl(xs, 1).tolist()}

K = np.array([[865.005, 0.0, 403.856], [0.0, 857.146, 198.571], [0.0, 0.0, 1.0]])
# OpenCV order: k1, k2, p1, p2, k3 = kc1, kc2, kc3, kc4, kc5
dist = np.array([-0.4651, 0.5075, 0.004789, -0.009708, 0.0])
pix = np.array([[px, py] for px in range(0, 641, 80) for py in range(0, 481, 80)], dtype=np.float64)
und = cv2.undistortPoints(pix.reshape(-1, 1, 2), K, dist,
                          criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-12))
out["undistort"] = {"pixels": pix.tolist(), "normalised": und.reshape(-1, 2).tolist()}

json.dump(out, sys.stdout, indent=0)
