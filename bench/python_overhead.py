#!/usr/bin/env python3
"""What the Python path adds per frame over the C++ pipeline (issue 13).

For each frame, the wall time of Mapper.process() seen from Python minus the
pipeline's own time for that frame (FrameResult.times["total"], the same
Mapper::process the CLI calls). The difference is the binding: argument
checks, the RGB -> BGR copy, detections conversion, the result object.
Frames are loaded before the timed call (the CLI's reader thread does the
same off the critical path). Prints medians and p95 in ms as JSON.

    bench/python_overhead.py SEQUENCE [--frames N] [--detections [--masks float32|uint8]]
"""
import argparse
import json
import os
import time

import numpy as np

import instamap


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sequence")
    ap.add_argument("--frames", type=int, default=0)
    ap.add_argument("--detections", action="store_true", help="pass SEQUENCE/predictions in memory")
    ap.add_argument("--masks", choices=["float32", "uint8"], default="float32",
                    help="mask dtype given: float32 p (converted to round(255 p) by the module) or uint8 (used in place)")
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    instamap.set_num_threads(a.threads)
    seq = instamap.Sequence(a.sequence)
    n = min(a.frames, len(seq)) if a.frames > 0 else len(seq)
    m = instamap.Mapper(seq.camera, *seq.size, semantic=a.detections or None)
    if a.detections:
        from PIL import Image
    wall, inner = [], []
    masks = 0
    for i in range(n):
        f = seq[i]
        det = None
        if a.detections:
            p = os.path.join(a.sequence, "predictions", f.stem + ".json")
            if os.path.exists(p):
                det = json.load(open(p))
                for inst in det["instances"]:
                    mk = np.array(Image.open(os.path.join(a.sequence, "predictions", inst["mask"])))
                    inst["mask"] = mk.astype(np.float32) / 255.0 if a.masks == "float32" else mk
        masks += len(det["instances"]) if det else 0
        t0 = time.perf_counter()
        r = m.process_frame(f, detections=det)
        t1 = time.perf_counter()
        wall.append((t1 - t0) * 1e3)
        inner.append(r.times["total"])
    over = np.array(wall) - np.array(inner)
    print(json.dumps({
        "frames": n, "size": list(seq.size), "threads": a.threads, "detections": a.detections, "masks": a.masks if a.detections else None,
        "masks_per_frame": masks / n,
        "python_call_ms": {"median": float(np.median(wall)), "p95": float(np.percentile(wall, 95))},
        "pipeline_ms": {"median": float(np.median(inner)), "p95": float(np.percentile(inner, 95))},
        "overhead_ms": {"median": float(np.median(over)), "p95": float(np.percentile(over, 95)),
                        "max": float(over.max())},
    }, indent=2))


if __name__ == "__main__":
    main()
