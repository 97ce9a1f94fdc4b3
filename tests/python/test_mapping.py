"""Mapping through Python gives what `instamap run` gives on the same frames."""
import filecmp
import json
import os

import numpy as np
import pytest
from PIL import Image

import instamap
from conftest import run

COMPARED = ["trajectory.txt", "map.ply", "instances.json", "map_instances.ply"]


def cli_run(cli, seq_dir, out, *extra):
    run([cli, "run", str(seq_dir), "--out", str(out), "--threads", "2", "--quiet", *extra])


def same_files(a, b, names):
    for n in names:
        assert filecmp.cmp(a / n, b / n, shallow=False), f"{n} differs between {a} and {b}"


def read_predictions(seq_dir, stem, as_float):
    """The frame's predictions folder entry as the Python detections dict."""
    f = seq_dir / "predictions" / f"{stem}.json"
    if not f.exists():
        return None
    doc = json.loads(f.read_text())
    insts = []
    for e in doc["instances"]:
        m = np.array(Image.open(seq_dir / "predictions" / e["mask"]))
        assert m.dtype == np.uint8
        insts.append({"mask": (m.astype(np.float32) / 255.0) if as_float else m,
                      "class_probs": e["class_probs"], "score": e["score"]})
    return {"classes": doc["classes"], "instances": insts}


def test_geometry_only_trajectory_is_byte_identical(cli, seq_dir, seq, tmp_path):
    cli_run(cli, seq_dir, tmp_path / "cli", "--detections", "none")
    m = instamap.Mapper(seq.camera, *seq.size, semantic=False)
    for i, f in enumerate(seq):
        r = m.process_frame(f)
        assert not r.lost
        assert r.pose.shape == (4, 4) and r.pose.dtype == np.float64
        # The colour check tests every 10th frame and changes nothing before its third test.
        if i % 10 != 0:
            assert r.colour_registration == -1.0
        if i < 20:
            assert r.w_rgb == r.w_rgb_nominal
    m.save(tmp_path / "py")
    same_files(tmp_path / "cli", tmp_path / "py", ["trajectory.txt", "map.ply"])
    assert m.frames == len(seq)
    assert json.loads((tmp_path / "py" / "report.json").read_text())["frames_processed"] == len(seq)


@pytest.mark.parametrize("as_float", [False, True], ids=["uint8-masks", "float32-masks"])
def test_detections_in_memory_match_the_predictions_files(cli, seq_dir, seq, tmp_path, as_float):
    cli_run(cli, seq_dir, tmp_path / "cli")  # reads SEQUENCE/predictions
    m = instamap.Mapper(seq.camera, *seq.size, semantic=True)
    for f in seq:
        m.process_frame(f, detections=read_predictions(seq_dir, f.stem, as_float))
    m.save(tmp_path / "py")
    same_files(tmp_path / "cli", tmp_path / "py", COMPARED)
    masks = sorted(os.listdir(tmp_path / "cli" / "masks"))
    assert masks == sorted(os.listdir(tmp_path / "py" / "masks")) and len(masks) == len(seq)
    same_files(tmp_path / "cli" / "masks", tmp_path / "py" / "masks", masks)
    insts = m.instances()
    assert insts and all(i["surfels"] > 0 and i["class"] != "background" for i in insts)
    ids = {i["id"] for i in insts}
    s = m.surfels()
    assert set(np.unique(s["instance"])) - {0} <= ids | set(np.unique(s["label"]))
    # the evaluation of both runs agrees, and Python's eval gives the CLI's figures
    a = instamap.eval.iou(seq_dir, tmp_path / "py")
    run([cli, "eval", "iou", str(seq_dir), str(tmp_path / "cli"), "--json", str(tmp_path / "iou.json")])
    assert a == json.loads((tmp_path / "iou.json").read_text())


def test_list_detections_with_class_names(seq_dir, seq):
    doc = json.loads(next((seq_dir / "predictions").glob("*.json")).read_text())
    m = instamap.Mapper(seq.camera, *seq.size, classes=doc["classes"])
    assert not m.semantic
    for f in seq[:6]:
        d = read_predictions(seq_dir, f.stem, True)
        dets = [(e["mask"], e["class_probs"], e["score"]) for e in d["instances"]] if d else []
        r = m.process_frame(f, detections=dets)
        assert r.semantics["detections"] == len(dets)
    assert m.semantic and m.classes == doc["classes"]
    assert m.report()["semantics"]["detections"] > 0


def test_eval_matches_cli(cli, seq_dir, seq, tmp_path):
    m = instamap.Mapper(seq.camera, *seq.size)
    for f in seq:
        m.process_frame(f)
    m.save(tmp_path / "run")
    gt, est = seq_dir / "groundtruth.txt", tmp_path / "run" / "trajectory.txt"
    run([cli, "eval", "ate", str(gt), str(est), "--json", str(tmp_path / "ate.json")])
    assert instamap.eval.ate(gt, est) == json.loads((tmp_path / "ate.json").read_text())
    run([cli, "eval", "rpe", str(gt), str(est), "--delta", "2", "--delta-unit", "frames",
         "--json", str(tmp_path / "rpe.json")])
    assert instamap.eval.rpe(gt, est, delta=2, delta_unit="frames") == json.loads((tmp_path / "rpe.json").read_text())
    # arrays in memory give the files' numbers (the file rounds to 1e-6 m / 1e-7)
    a = instamap.eval.ate(seq.ground_truth, m.trajectory())
    assert a["pairs"] == len(seq)
    assert a["rmse_m"] == pytest.approx(instamap.eval.ate(gt, est)["rmse_m"], abs=2e-6)
    assert np.allclose(instamap.read_trajectory(est), m.trajectory(), atol=1e-6)
    # no loop on this short arc: the final trajectory is the online one, and the file says so
    assert m.report()["loop_closure"]["accepted"] == 0
    assert np.array_equal(m.final_trajectory(), m.trajectory())
    assert np.allclose(instamap.read_trajectory(tmp_path / "run" / "trajectory_final.txt"), m.final_trajectory(), atol=1e-6)


def test_save_refuses_to_mix_up_outputs(seq, tmp_path):
    m = instamap.Mapper(seq.camera, *seq.size)
    with pytest.raises(ValueError, match="no frame has been processed"):
        m.save(tmp_path / "run")
    m.process_frame(seq[0])
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me")
    with pytest.raises(instamap.InputError, match="mine"):
        m.save(tmp_path / "mine")
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep me"
    m.save(tmp_path / "run")
    with pytest.raises(instamap.InputError, match="overwrite"):
        m.save(tmp_path / "run")
    m.process_frame(seq[1])
    m.save(tmp_path / "run", overwrite=True)
    assert len((tmp_path / "run" / "trajectory.txt").read_text().strip().splitlines()) == 1 + 2  # header + 2 poses


def test_a_gap_in_the_timestamps_is_reported_and_relocalised(seq):
    m = instamap.Mapper(seq.camera, *seq.size, semantic=False)
    frames = list(seq)
    for f in frames[:12]:
        m.process(f.rgb, f.depth, timestamp=f.timestamp)
    # Frame 12 arrives 5 s after frame 11 (as if 150 frames had been lost).
    late = frames[11].timestamp + 5.0
    r = m.process(frames[12].rgb, frames[12].depth, timestamp=late)
    assert not r.lost
    gaps = m.report()["time_gaps"]
    assert len(gaps) == 1 and gaps[0]["frame"] == 12
    assert gaps[0]["seconds"] == pytest.approx(5.0, abs=1e-6)
