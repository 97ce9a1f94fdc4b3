"""instamap: instance-aware semantic 3D maps from RGB-D video, on the CPU.

    import instamap
    seq = instamap.Sequence("path/to/tum_sequence")
    mapper = instamap.Mapper(seq.camera, *seq.size)
    for frame in seq:
        result = mapper.process(frame.rgb, frame.depth, detections=my_detector(frame.rgb),
                                timestamp=frame.stamp_text, stem=frame.stem)
    print(instamap.eval.ate(seq.ground_truth, mapper.trajectory())["rmse_m"])
    mapper.save("run")   # the same files as `instamap run --out run`

Images are numpy arrays: rgb uint8 HxWx3 in RGB order, depth uint16 HxW in
the camera's depth units. Detections are a list of (mask, class_probs,
score), mask float32 HxW in [0, 1] (or uint8 round(255 p)), class_probs over
the classes with background first, or a dict in the predictions format
({"classes": [...], "instances": [{"mask", "class_probs", "score"}], "weight"}).
Errors: instamap.InputError (a ValueError) with the CLI's one-line message;
TypeError / ValueError naming the argument for wrong dtypes, shapes or layouts.
"""
import json as _json
import os as _os

from . import _instamap
from ._instamap import Camera, Frame, FrameResult, InputError, get_num_threads, read_trajectory, set_num_threads
from . import eval  # noqa: F401  (instamap.eval.ate, rpe, iou, recon)

__all__ = ["Camera", "Frame", "FrameResult", "InputError", "Mapper", "Sequence", "default_config",
           "describe_config", "get_num_threads", "read_trajectory", "set_num_threads", "eval"]


def default_config():
    """Every parameter with its default, as a nested dict ({"section": {"field": value}})."""
    return _json.loads(_instamap.default_config_json())


def describe_config():
    """A table of every parameter: name, default, valid range, meaning."""
    return _instamap.describe_config()


def _config_args(config):
    if config is None:
        return "", ""
    if isinstance(config, (str, _os.PathLike)):
        return "", _os.fspath(config)
    if isinstance(config, dict):
        try:
            return _json.dumps(config), ""
        except (TypeError, ValueError) as e:
            raise TypeError(f"config: not representable as JSON: {e}") from None
    raise TypeError(f"config: expected a dict or a JSON file's path, got {type(config).__name__}")


class Sequence:
    """A TUM-layout RGB-D sequence folder (rgb.txt/depth.txt or associations.txt).

    len(seq), seq[i] and iteration give Frame objects (rgb, depth, timestamp,
    stamp_text, stem); iteration and seq.stream() decode ahead in a reader
    thread; seq.camera the intrinsics (camera.txt, TUM defaults);
    seq.ground_truth the (N, 8) groundtruth.txt or None.
    """

    def __init__(self, path, intrinsics=None, depth_scale=None):
        self._seq = _instamap._Sequence(_os.fspath(path), intrinsics, depth_scale)
        self._size = None

    def __len__(self):
        return len(self._seq)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self._seq[k] for k in range(*i.indices(len(self)))]
        return self._seq[i]

    def __iter__(self):
        return self.stream()

    def stream(self, first=0, count=None, read_ahead=4):
        """Frames first .. first+count-1 in order, decoded ahead by a reader thread
        (up to read_ahead frames), as `instamap run` reads them: decoding overlaps
        mapping. A broken file raises InputError when its frame is reached."""
        return self._seq.stream(first, count, read_ahead)

    @property
    def size(self):
        """(width, height) of the frames (read from the first frame)."""
        if self._size is None:
            f = self._seq[0]
            self._size = (f.depth.shape[1], f.depth.shape[0])
        return self._size

    path = property(lambda self: self._seq.path)
    camera = property(lambda self: self._seq.camera)
    timestamps = property(lambda self: self._seq.timestamps)
    stems = property(lambda self: self._seq.stems)
    ground_truth = property(lambda self: self._seq.ground_truth)

    def __repr__(self):
        return f"<instamap.Sequence {self.path!r}, {len(self)} frames>"


class Mapper:
    """The mapping pipeline (tracking, fusion, instances), one frame at a time.

    Mapper(camera, width, height, config=None, rgb_weight=None, classes=None, semantic=None)
      config: dict of parameters (the keys of `instamap run --print-config`;
              partial dicts override the defaults) or a JSON file's path.
      rgb_weight: "const:W", "predictions" (the detections' "weight" times
              pipeline.rgb_weight), "learned" or "learned:FILE"; None means
              the config's pipeline.rgb_weight, i.e. "const:0.01" by default.
      classes: class names, background first, for detections given as lists.
      semantic: True fuses instances from the first frame (frames without
              detections count as "nothing detected"), False never; None
              (default) switches them on with the first detections passed.
    process() releases the GIL, so a detector can run in another thread.
    """

    def __init__(self, camera, width, height, config=None, rgb_weight=None, classes=None, semantic=None):
        if not isinstance(camera, Camera):
            raise TypeError(f"camera: expected instamap.Camera, got {type(camera).__name__}")
        cj, cf = _config_args(config)
        self._m = _instamap._Mapper(camera, int(width), int(height), cj, cf, rgb_weight or "",
                                    None if classes is None else list(classes), semantic)

    def process(self, rgb, depth, detections=None, timestamp=None, stem=None, weight=None):
        """Tracks and fuses one frame; returns a FrameResult (pose, lost, times, ...).

        timestamp: number or its text (written verbatim to trajectory.txt),
        default the frame index; stem: the name of masks/<stem>.png in save();
        weight: this frame's predicted photometric weight (rgb_weight="predictions").
        """
        return self._m.process(rgb, depth, detections, timestamp, stem, weight)

    def process_frame(self, frame, detections=None, weight=None):
        """process() with a Sequence Frame's images, timestamp text and stem."""
        return self._m.process(frame.rgb, frame.depth, detections, frame.stamp_text or frame.timestamp, frame.stem,
                               weight)

    def surfels(self):
        """The live surfels as a dict of new arrays: positions, normals, colours (N, 3) float32;
        confidence, radius, p_o float32; instance (the output's instance id, 0 = background),
        label (the raw instance label), init_time, last_update int32; index (slot)."""
        return self._m.surfels()

    def surfel_view(self):
        """Zero-copy read-only views of every surfel slot (dead slots have alive == 0):
        positions, normals, colours, confidence, radius, label, p_o, init_time, last_update, alive.
        The views keep the map's memory alive even after the Mapper is gone; while any
        exists, process() raises BufferError instead of changing the map under them."""
        return self._m.surfel_view()

    def instances(self, min_observations=None):
        """The instance table as output: a dict per instance (id, class, class_index,
        class_probs, observations, surfels, first_frame, last_frame, bbox_min, bbox_max),
        those owning surfels and detected in at least min_observations frames
        (default semantics.min_observations)."""
        return self._m.instances(min_observations)

    def trajectory(self):
        """Processed frames' poses as an (N, 8) array t tx ty tz qx qy qz qw (TUM):
        the online estimate, as trajectory.txt."""
        return self._m.trajectory()

    def final_trajectory(self):
        """The same frames' poses after every loop-closure deformation so far, as
        trajectory_final.txt: the one to evaluate. Equal to trajectory() while no
        loop has been closed."""
        return self._m.final_trajectory()

    def report(self):
        """What report.json holds (stage times, surfels, semantics, config) as a dict."""
        return _json.loads(self._m.report())

    def save(self, dir, overwrite=False, masks=True):
        """Writes the run folder exactly as `instamap run --out DIR` does (trajectory.txt,
        map.ply, report.json, frame_times.csv; with semantics instances.json, objects/,
        map_instances.ply, masks/). The folder must be new or empty, or an earlier
        instamap run with overwrite=True (only its own files are replaced)."""
        self._m.save(_os.fspath(dir), overwrite, masks)

    @property
    def config(self):
        """Every parameter in use, as a nested dict."""
        return _json.loads(self._m.config_json())

    frames = property(lambda self: self._m.frames, doc="frames processed")
    pose = property(lambda self: self._m.pose, doc="current camera-to-world pose (4x4)")
    camera = property(lambda self: self._m.camera)
    width = property(lambda self: self._m.width)
    height = property(lambda self: self._m.height)
    semantic = property(lambda self: self._m.semantic, doc="instances are being fused")
    classes = property(lambda self: self._m.classes)
    surfel_count = property(lambda self: self._m.surfel_count, doc="live surfels")
    views = property(lambda self: self._m.views, doc="surfel_view() arrays still alive")

    def __repr__(self):
        return f"<instamap.Mapper {self.width}x{self.height}, {self.frames} frames, {self.surfel_count} surfels>"
