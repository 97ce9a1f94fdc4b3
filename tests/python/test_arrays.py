"""numpy in and out: zero-copy where claimed, lifetimes, argument checks."""
import gc
import os

import numpy as np
import pytest

import instamap


def small_mapper(seq, frames=3):
    m = instamap.Mapper(seq.camera, *seq.size)
    for f in seq[:frames]:
        m.process_frame(f)
    return m


def test_surfel_view_shares_the_maps_memory(seq):
    m = small_mapper(seq)
    v1, v2 = m.surfel_view(), m.surfel_view()
    for k in v1:
        assert np.shares_memory(v1[k], v2[k]), k  # both views are the map's own arrays
        assert not v1[k].flags.owndata and not v1[k].flags.writeable
    c = m.surfels()  # copies of the live surfels
    alive = v1["alive"].astype(bool)
    assert alive.sum() == m.surfel_count == len(c["positions"])
    assert np.array_equal(v1["positions"][alive], c["positions"])
    assert np.array_equal(v1["p_o"][alive], c["p_o"])
    assert not np.shares_memory(c["positions"], v1["positions"])
    assert v1["positions"].shape[1] == 3 and v1["positions"].dtype == np.float32
    with pytest.raises(ValueError):
        v1["positions"][0, 0] = 1.0  # read-only: writing would bypass the spatial index


def test_views_block_changes_and_outlive_the_mapper(seq):
    m = small_mapper(seq)
    v = m.surfel_view()
    before = np.array(v["positions"])
    assert m.views == len(v)
    with pytest.raises(BufferError, match="surfel_view"):
        m.process_frame(seq[3])
    del m
    gc.collect()
    assert np.array_equal(v["positions"], before)  # still the map's memory, kept alive by the view


def test_process_works_again_once_views_are_gone(seq):
    m = small_mapper(seq)
    v = m.surfel_view()
    del v
    gc.collect()
    assert m.views == 0
    assert not m.process_frame(seq[3]).lost


def test_frames_are_numpy_views_of_the_decoded_images(seq):
    f = seq[0]
    assert f.rgb.shape == (120, 160, 3) and f.rgb.dtype == np.uint8
    assert f.depth.shape == (120, 160) and f.depth.dtype == np.uint16
    assert not f.depth.flags.owndata and f.depth.flags.c_contiguous
    assert f.depth.max() > 0
    with pytest.raises(IndexError):
        seq[len(seq)]
    assert seq[-1].index == len(seq) - 1


@pytest.fixture
def frame(seq):
    return seq[0]


@pytest.fixture
def mapper(seq):
    return instamap.Mapper(seq.camera, *seq.size)


def test_wrong_dtype_raises_type_error_naming_the_argument(mapper, frame):
    with pytest.raises(TypeError, match="rgb: expected dtype uint8, got float32"):
        mapper.process(frame.rgb.astype(np.float32), frame.depth)
    with pytest.raises(TypeError, match="depth: expected dtype uint16, got float64"):
        mapper.process(frame.rgb, frame.depth.astype(np.float64))
    with pytest.raises(TypeError, match="depth: expected a numpy array, got list"):
        mapper.process(frame.rgb, [[0]])


def test_wrong_shape_or_layout_raises_value_error_naming_the_argument(mapper, frame):
    with pytest.raises(ValueError, match="depth: shape \\(120, 159\\) does not match"):
        mapper.process(frame.rgb, np.ascontiguousarray(frame.depth[:, 1:]))
    with pytest.raises(ValueError, match="rgb: expected 3 dimensions"):
        mapper.process(frame.rgb[:, :, 0].copy(), frame.depth)
    with pytest.raises(ValueError, match="rgb: array is not C-contiguous"):
        mapper.process(frame.rgb[:, ::-1], frame.depth)
    with pytest.raises(ValueError, match="depth: array is not C-contiguous"):
        mapper.process(frame.rgb, np.asfortranarray(frame.depth))
    assert mapper.frames == 0  # nothing was processed


def test_bad_detections_raise_naming_the_detection(mapper, frame):
    good = np.zeros((120, 160), np.float32)
    probs = [0.5, 0.5]
    with pytest.raises(ValueError, match=r"detections\[0\].mask: shape \(10, 10\)"):
        mapper.process(frame.rgb, frame.depth, [(np.zeros((10, 10), np.float32), probs, 1.0)])
    with pytest.raises(TypeError, match=r"detections\[0\].mask: expected dtype float32"):
        mapper.process(frame.rgb, frame.depth, [(good.astype(np.int32), probs, 1.0)])
    with pytest.raises(ValueError, match=r"detections\[0\].mask: values must be finite and in \[0, 1\]"):
        mapper.process(frame.rgb, frame.depth, [(good + 2, probs, 1.0)])
    nan = good.copy()
    nan[60, 80] = np.nan
    with pytest.raises(ValueError, match=r"detections\[1\].mask: values must be finite and in \[0, 1\]"):
        mapper.process(frame.rgb, frame.depth, [(good, probs, 1.0), (nan, probs, 1.0)])
    with pytest.raises(ValueError, match=r"detections\[1\].class_probs: class_probs sum to 0.900000, not 1"):
        mapper.process(frame.rgb, frame.depth, [(good, probs, 1.0), (good, [0.5, 0.4], 1.0)])
    with pytest.raises(ValueError, match=r"detections\[0\].class_probs: has 4 entries but there are 2 classes"):
        mapper.process(frame.rgb, frame.depth, {"classes": ["background", "cup"], "instances": [(good, [0.2] * 3 + [0.4], 1)]})
    with pytest.raises(ValueError, match="detections: unknown field 'mask'"):
        mapper.process(frame.rgb, frame.depth, {"mask": good})
    with pytest.raises(TypeError, match="detections: expected a list"):
        mapper.process(frame.rgb, frame.depth, 42)
    assert mapper.frames == 0
    mapper.process(frame.rgb, frame.depth, [(good, probs, 1.0)])  # fixes the classes ...
    with pytest.raises(ValueError, match="'classes' differs from the first detections' classes"):
        mapper.process(frame.rgb, frame.depth, {"classes": ["background", "mug"], "instances": []})


def test_construction_errors(seq, seq_dir, tmp_path, cli):
    cam = seq.camera
    with pytest.raises(ValueError, match="width, height"):
        instamap.Mapper(cam, 8, 120)
    with pytest.raises(TypeError, match="camera: expected instamap.Camera"):
        instamap.Mapper((1, 2, 3, 4), 160, 120)
    with pytest.raises(ValueError, match="rgb_weight: expected const:VALUE, predictions, learned or learned:FILE"):
        instamap.Mapper(cam, 160, 120, rgb_weight="guessed")
    with pytest.raises(ValueError, match="camera: "):
        instamap.Mapper(instamap.Camera(525, 525, 1000, 239.5), 160, 120)
    with pytest.raises(ValueError, match="Camera: fx and fy must be positive"):
        instamap.Camera(0, 525, 80, 60)


def test_config_dict_is_checked_like_a_config_file(seq, tmp_path, cli, seq_dir):
    import json
    import subprocess
    cfg = instamap.default_config()
    assert cfg["tracker"] and cfg["semantics"]
    m = instamap.Mapper(seq.camera, *seq.size, config={"pipeline": {"rgb_weight": 0.02}})
    assert m.config["pipeline"]["rgb_weight"] == 0.02
    assert m.config["tracker"] == cfg["tracker"]
    # the same bad parameter: the same message from Python as from `instamap run --config`
    bad = {"tracker": {"icp_max_distance": -1}}
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(bad))
    p = subprocess.run([cli, "run", str(seq_dir), "--out", str(tmp_path / "x"), "--config", str(f)],
                       capture_output=True, text=True)
    assert p.returncode == 1
    cli_message = p.stderr.strip().split("error: ", 1)[1]
    with pytest.raises(instamap.InputError) as e:
        instamap.Mapper(seq.camera, *seq.size, config=f)
    assert str(e.value) == cli_message
    with pytest.raises(instamap.InputError, match=r"config: .*icp_max_distance"):
        instamap.Mapper(seq.camera, *seq.size, config=bad)
    with pytest.raises(instamap.InputError, match="bogus"):
        instamap.Mapper(seq.camera, *seq.size, config={"bogus": {}})
    with pytest.raises(TypeError, match="config: expected a dict"):
        instamap.Mapper(seq.camera, *seq.size, config=3)


def test_input_errors_carry_the_cli_message(tmp_path, cli):
    import subprocess
    p = subprocess.run([cli, "run", str(tmp_path / "nowhere"), "--out", str(tmp_path / "x")],
                       capture_output=True, text=True)
    with pytest.raises(instamap.InputError) as e:
        instamap.Sequence(tmp_path / "nowhere")
    assert p.stderr.strip() == f"instamap run: error: {e.value}"
    assert isinstance(e.value, ValueError)
    with pytest.raises(instamap.InputError, match="nothere.txt: file not found"):
        instamap.eval.ate(tmp_path / "nothere.txt", tmp_path / "nothere.txt")
    with pytest.raises(ValueError, match="est: expected 2 dimensions"):
        instamap.eval.ate(np.tile([0, 0, 0, 0, 0, 0, 0, 1.0], (3, 1)), np.zeros(8))
    with pytest.raises(ValueError, match="gt: row 0 has a zero quaternion"):
        instamap.eval.ate(np.zeros((3, 8)), np.zeros((3, 8)))


def test_streamed_frames_equal_indexed_frames_and_errors_arrive_with_their_frame(seq_dir, tmp_path):
    import shutil
    s = instamap.Sequence(seq_dir)
    streamed = list(s.stream(2, 5, read_ahead=2))
    assert [f.index for f in streamed] == [2, 3, 4, 5, 6]
    for f in streamed:
        g = s[f.index]
        assert f.stem == g.stem and f.stamp_text == g.stamp_text
        assert np.array_equal(f.rgb, g.rgb) and np.array_equal(f.depth, g.depth)
    assert len(list(s)) == len(s)
    assert list(s.stream(len(s))) == []
    with pytest.raises(ValueError, match="read_ahead"):
        s.stream(read_ahead=0)
    # a broken depth image: the frames before it arrive, then the error names the file
    broken = tmp_path / "seq"
    shutil.copytree(seq_dir, broken)
    bad = instamap.Sequence(broken)[3].depth_path
    with open(bad, "wb") as fh:
        fh.write(b"not a png")
    it = instamap.Sequence(broken).stream()
    assert [next(it).index for _ in range(3)] == [0, 1, 2]
    with pytest.raises(instamap.InputError, match=os.path.basename(bad)):
        next(it)
