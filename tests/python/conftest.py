"""Fixtures of the Python API tests: the instamap CLI (INSTAMAP_CLI) and small
synthetic sequences it renders, shared by the whole session."""
import os
import subprocess

import pytest

import instamap


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("INSTAMAP_CLI")
    if not path or not os.path.exists(path):
        pytest.fail("INSTAMAP_CLI must name the instamap executable (set by ctest)")
    return path


def run(cmd, **kw):
    """Runs a command; fails the test with its output when it exits non-zero."""
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if p.returncode != 0:
        pytest.fail(f"{' '.join(map(str, cmd))} exited {p.returncode}:\n{p.stdout}\n{p.stderr}")
    return p


@pytest.fixture(scope="session")
def seq_dir(cli, tmp_path_factory):
    """24 frames, 160x120, of the built-in scene with simulated predictions."""
    d = tmp_path_factory.mktemp("data") / "seq"
    run([cli, "synth", str(d), "--frames", "24", "--width", "160", "--height", "120"])
    return d


@pytest.fixture(scope="session")
def seq(seq_dir):
    return instamap.Sequence(seq_dir)


@pytest.fixture(autouse=True)
def two_threads():
    # The CLI runs with --threads 2 in the comparisons: same reductions, same bytes.
    instamap.set_num_threads(2)
