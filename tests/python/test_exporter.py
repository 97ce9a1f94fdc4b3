"""scripts/export_maskrcnn.py --map: detector and mapper in one process give
what the files mode followed by `instamap run --strict` gives."""
import filecmp
import os
import sys

from conftest import run

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "scripts", "export_maskrcnn.py")
NET = ["--random-weights", "--score-threshold", "0", "--max-detections", "4", "--min-size", "240", "--threads", "2",
       "--frames", "3"]


def test_live_mode_equals_files_then_run(cli, seq_dir, tmp_path):
    p = run([sys.executable, SCRIPT, str(seq_dir), "--out", str(tmp_path / "pred"), *NET])
    assert "3 frames" in p.stdout
    run([cli, "run", str(seq_dir), "--out", str(tmp_path / "files"), "--predictions", str(tmp_path / "pred"),
         "--strict", "--quiet", "--frames", "3", "--threads", "2"])
    p = run([sys.executable, SCRIPT, str(seq_dir), "--out", str(tmp_path / "live"), *NET, "--map", "--map-threads", "2"],
            env={**os.environ})
    assert "mapped 3 frames (0 lost)" in p.stdout, p.stdout
    for name in ["trajectory.txt", "map.ply", "instances.json"]:
        assert filecmp.cmp(tmp_path / "files" / name, tmp_path / "live" / name, shallow=False), name
    masks = sorted(os.listdir(tmp_path / "files" / "masks"))
    assert masks == sorted(os.listdir(tmp_path / "live" / "masks")) and len(masks) == 3
    for m in masks:
        assert filecmp.cmp(tmp_path / "files" / "masks" / m, tmp_path / "live" / "masks" / m, shallow=False), m
    # no predictions folder was written in live mode
    assert not any(f.endswith(".json") and f not in ("report.json", "instances.json", ".instamap.json")
                   for f in os.listdir(tmp_path / "live"))
