"""The evaluations of `instamap eval`, returning what its --json option writes.

Trajectories are TUM files' paths or (N, 8) float64 arrays (t tx ty tz qx qy qz qw),
for example Sequence.ground_truth and Mapper.trajectory().
"""
import json as _json
import os as _os

from . import _instamap

_e = _instamap._eval


def _traj(t):
    return _os.fspath(t) if isinstance(t, (str, _os.PathLike)) else t


def ate(gt, est, max_dt=0.02, offset=0.0, scale=1.0):
    """Absolute trajectory error as TUM's evaluate_ate.py: dict with rmse_m, mean_m, median_m,
    max_m, min_m, pairs and alignment_row_major."""
    return _json.loads(_e.ate(_traj(gt), _traj(est), max_dt, offset, scale))


def rpe(gt, est, delta=1.0, delta_unit="s", offset=0.0, scale=1.0):
    """Relative pose error as TUM's evaluate_rpe.py --fixed_delta (all pairs)."""
    return _json.loads(_e.rpe(_traj(gt), _traj(est), delta, delta_unit, offset, scale))


def iou(sequence, run_dir, predictions=None, min_pixels=1):
    """2D instance IoU of a run's reprojected masks and the single-frame predictions."""
    return _json.loads(_e.iou(_os.fspath(sequence), _os.fspath(run_dir),
                              "" if predictions is None else _os.fspath(predictions), min_pixels))


def recon(run_dir, models, gt_trajectory, icp=True, icp_max_distance=0.02):
    """Object reconstruction error against ground-truth models (mean_mm, objects, unmatched)."""
    return _json.loads(_e.recon(_os.fspath(run_dir), _os.fspath(models), _os.fspath(gt_trajectory), icp,
                                icp_max_distance))
