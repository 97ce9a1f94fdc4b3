#!/usr/bin/env python3
"""Peer for the end-to-end benchmark: Open3D's frame-to-frame RGB-D odometry
(hybrid term, default options) on a TUM-layout folder. Writes a TUM
trajectory and prints the median time per frame. Used only by
scripts/bench-end-to-end.sh; needs Debian's python3-open3d."""
import argparse
import statistics
import sys
import time

import numpy as np
import open3d as o3d


def read_associations(folder):
    pairs = []
    with open(f"{folder}/associations.txt") as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            t_rgb, rgb, t_depth, depth = line.split()[:4]
            pairs.append((t_rgb, rgb, depth))
    return pairs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sequence")
    ap.add_argument("--out", required=True)
    ap.add_argument("--frames", type=int, default=0)
    a = ap.parse_args()
    fx, fy, cx, cy, scale = [float(x) for x in open(f"{a.sequence}/camera.txt").read().split()[:5]]
    pairs = read_associations(a.sequence)
    if a.frames:
        pairs = pairs[: a.frames]
    first = o3d.io.read_image(f"{a.sequence}/{pairs[0][1]}")
    h, w = np.asarray(first).shape[:2]
    K = o3d.camera.PinholeCameraIntrinsic(w, h, fx, fy, cx, cy)
    option = o3d.pipelines.odometry.OdometryOption()
    jac = o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm()

    def load(p):
        c = o3d.io.read_image(f"{a.sequence}/{p[1]}")
        d = o3d.io.read_image(f"{a.sequence}/{p[2]}")
        return o3d.geometry.RGBDImage.create_from_color_and_depth(
            c, d, depth_scale=scale, depth_trunc=3.0, convert_rgb_to_intensity=True)

    pose = np.eye(4)
    times = []
    with open(a.out, "w") as out:
        prev = load(pairs[0])
        out.write(f"{pairs[0][0]} 0 0 0 0 0 0 1\n")
        for p in pairs[1:]:
            cur = load(p)
            t0 = time.perf_counter()
            ok, T, _ = o3d.pipelines.odometry.compute_rgbd_odometry(cur, prev, K, np.eye(4), jac, option)
            times.append(1000 * (time.perf_counter() - t0))
            if ok:
                pose = pose @ T  # T maps the current frame into the previous one
            R = pose[:3, :3]
            qw = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
            qx = np.copysign(np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
            qy = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
            qz = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
            t = pose[:3, 3]
            out.write(f"{p[0]} {t[0]:.9f} {t[1]:.9f} {t[2]:.9f} {qx:.9f} {qy:.9f} {qz:.9f} {qw:.9f}\n")
            prev = cur
    print(f"open3d median ms/frame {statistics.median(times):.1f} frames {len(pairs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
