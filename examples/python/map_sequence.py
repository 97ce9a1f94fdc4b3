#!/usr/bin/env python3
"""Maps a TUM-layout RGB-D sequence with instamap and prints the ATE.

    python3 examples/python/map_sequence.py SEQUENCE [--out RUN] [--frames N]

With SEQUENCE/predictions (e.g. from `instamap synth`), each frame's
detections are read and passed in memory, as a live detector would pass
them; the instances found are listed at the end.
"""
import argparse
import json
import os

import numpy as np

import instamap


def detections_of(seq_dir, stem):
    """The predictions-format file of a frame as the dict Mapper.process takes, or None."""
    f = os.path.join(seq_dir, "predictions", stem + ".json")
    if not os.path.exists(f):
        return None
    from PIL import Image  # python3-pil (a dependency of python3-torchvision)
    with open(f) as fh:
        doc = json.load(fh)
    for inst in doc["instances"]:
        inst["mask"] = np.array(Image.open(os.path.join(seq_dir, "predictions", inst["mask"])))
    return doc


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sequence")
    ap.add_argument("--out", help="write the run folder here (as `instamap run --out`)")
    ap.add_argument("--frames", type=int, default=0, help="first N frames only (0 = all)")
    a = ap.parse_args()

    seq = instamap.Sequence(a.sequence)
    mapper = instamap.Mapper(seq.camera, *seq.size)
    n = min(a.frames, len(seq)) if a.frames > 0 else len(seq)
    for frame in seq.stream(0, n):  # decoded ahead by a reader thread
        r = mapper.process_frame(frame, detections=detections_of(a.sequence, frame.stem))
        if r.lost:
            print(f"frame {frame.index}: lost ({r.lost_reason})")
    print(f"{n} frames, {mapper.surfel_count} surfels, median {mapper.report()['time_per_frame_ms']['total']['median']:.1f} ms per frame")
    if seq.ground_truth is not None:
        ate = instamap.eval.ate(seq.ground_truth, mapper.trajectory())
        print(f"ATE RMSE {ate['rmse_m']:.4f} m ({ate['pairs']} pairs)")
    for inst in mapper.instances():
        print(f"  instance {inst['id']}: {inst['class']}, {inst['surfels']} surfels, {inst['observations']} detections")
    if a.out:
        mapper.save(a.out)
        print(f"run folder: {a.out}")


if __name__ == "__main__":
    main()
