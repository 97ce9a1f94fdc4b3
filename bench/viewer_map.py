#!/usr/bin/env python3
"""Writes a run folder with a large synthetic map for the viewer benchmark
(scripts/bench-viewer.sh): N surfels in the layout of instamap's map.ply
(walls and a floor as background, INSTANCES blobs as objects), instances.json,
trajectory.txt and a report.json with the camera. Only numpy is needed.
    viewer_map.py OUT_DIR [N=4000000] [INSTANCES=20]"""
import json
import os
import sys

import numpy as np

out = sys.argv[1]
n = int(sys.argv[2]) if len(sys.argv) > 2 else 4_000_000
k = int(sys.argv[3]) if len(sys.argv) > 3 else 20
rng = np.random.default_rng(1)
os.makedirs(out, exist_ok=False)
dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4"),
                  ("red", "u1"), ("green", "u1"), ("blue", "u1"), ("radius", "<f4"), ("confidence", "<f4"),
                  ("instance", "<i4"), ("p_o", "<f4")])
v = np.zeros(n, dtype)
n_obj = n // 10
# Background: a floor (y = 1) and two walls, 4 m x 4 m.
bg = n - n_obj
side = rng.integers(0, 3, bg)
a, b = rng.uniform(-2, 2, bg), rng.uniform(-2, 2, bg)
v["x"][:bg] = np.where(side == 0, a, np.where(side == 1, -2.0, a))
v["y"][:bg] = np.where(side == 0, 1.0, b - 1.0)
v["z"][:bg] = np.where(side == 0, b + 2.0, np.where(side == 1, a + 2.0, 4.0))
# Objects: blobs on the floor.
centres = np.c_[rng.uniform(-1.5, 1.5, k), np.full(k, 0.85), rng.uniform(0.8, 3.5, k)]
which = rng.integers(0, k, n_obj)
v["x"][bg:], v["y"][bg:], v["z"][bg:] = (centres[which] + rng.normal(0, 0.05, (n_obj, 3))).T
v["instance"][bg:] = which + 1
v["p_o"][bg:] = 0.9
v["red"], v["green"], v["blue"] = rng.integers(60, 200, (3, n), dtype=np.uint8)
v["ny"] = -1.0
v["radius"] = 0.004
v["confidence"] = rng.uniform(0, 30, n)
with open(os.path.join(out, "map.ply"), "wb") as f:
    f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % n).encode())
    for name in dtype.names:
        t = {"<f4": "float", "u1": "uchar", "<i4": "int"}[dtype[name].str.replace("|", "")]
        f.write(("property %s %s\n" % (t, name)).encode())
    f.write(b"end_header\n")
    v.tofile(f)
classes = ["background"] + ["class%d" % i for i in range(1, 9)]
insts = []
for i in range(k):
    probs = np.full(len(classes), 0.02)
    probs[1 + i % 8] = 1.0 - 0.02 * (len(classes) - 1)
    insts.append({"id": i + 1, "class": classes[1 + i % 8], "class_probs": probs.tolist(), "observations": 50,
                  "surfels": int((which == i).sum()), "bbox_min": (centres[i] - 0.15).tolist(),
                  "bbox_max": (centres[i] + 0.15).tolist(), "file": "objects/%d.ply" % (i + 1)})
json.dump({"classes": classes, "instances": insts}, open(os.path.join(out, "instances.json"), "w"))
with open(os.path.join(out, "trajectory.txt"), "w") as f:
    for i in range(1000):
        t = i / 30.0
        f.write("%.6f %.4f 0 %.4f 0 0 0 1\n" % (t, np.sin(t / 5), -0.5 + 0.1 * np.cos(t / 5)))
json.dump({"frames_processed": 1000, "frames_lost": 0, "camera": {"fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5,
           "width": 640, "height": 480}}, open(os.path.join(out, "report.json"), "w"))
