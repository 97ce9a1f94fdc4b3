"""process() releases the GIL: a detector thread runs while a frame is mapped."""
import bisect
import sys
import threading
import time

import numpy as np

import instamap


def upsampled(frame, k):
    """The frame at k times the size (pixel replication): a long process() call."""
    def up(a):
        return np.ascontiguousarray(np.repeat(np.repeat(a, k, axis=0), k, axis=1))
    return up(frame.rgb), up(frame.depth)


def test_another_thread_runs_during_process(seq):
    k = 4  # 640x480: each call maps for tens of ms, far longer than any Python around it
    c = seq.camera
    cam = instamap.Camera(c.fx * k, c.fy * k, c.cx * k + (k - 1) / 2, c.cy * k + (k - 1) / 2, c.depth_scale)
    w, h = seq.size
    m = instamap.Mapper(cam, w * k, h * k)
    frames = [upsampled(f, k) for f in seq[:4]]
    m.process(*frames[0])
    ticks, stop = [], threading.Event()

    def detector():  # pure Python: it can only run while nobody holds the GIL
        while not stop.is_set():
            ticks.append(time.perf_counter())

    old = sys.getswitchinterval()
    sys.setswitchinterval(0.0005)
    t = threading.Thread(target=detector)
    t.start()
    try:
        inside = []
        for rgb, depth in frames[1:]:
            t0 = time.perf_counter()
            r = m.process(rgb, depth)
            t1 = time.perf_counter()
            # Ticks in the middle half of the call: with the GIL held there
            # are none (Python runs only in the call's first and last moments).
            lo, hi = t0 + 0.25 * (t1 - t0), t1 - 0.25 * (t1 - t0)
            assert hi - lo > 0.005 and r.times["total"] > 0
            inside.append(bisect.bisect_left(ticks, hi) - bisect.bisect_right(ticks, lo))  # ticks are sorted
    finally:
        stop.set()
        t.join()
        sys.setswitchinterval(old)
    assert min(inside) > 0, inside
