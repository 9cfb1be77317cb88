"""Shared by tests/test_output*.py (and the writer processes they start and kill): frames,
gauge rows and frame attributes that the tests write and then check exactly."""

import os
import signal
import subprocess
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

from sph2mpi.io.frames import RunWriter, read_frames, read_gauges

TESTS = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(TESTS)

# YAML-ish case text with non-ASCII, tabs, trailing blanks, no final newline, > 64 KiB
CASE = ("name: dam_break   # ダム崩壊\nparticles:\n  dx: 0.01\n\tnote: 'tab' \n"
        + "# " + "x" * 70000 + "\nend: true")

NUMBER = {("Float", "8"): np.float64, ("Float", "4"): np.float32, ("Int", "8"): np.int64,
          ("Int", "4"): np.int32, ("Char", "1"): np.int8}


def particle_fields(n, seed):
    """The typical solver fields, random but reproducible."""
    rng = np.random.default_rng(seed)
    return {
        "position": rng.random((n, 2)) * [4.0, 1.0],
        "velocity": rng.normal(size=(n, 2)),
        "pressure": rng.normal(size=n) * 1e3,
        "kind": rng.integers(0, 3, n).astype(np.int8),
        "id": rng.permutation(n).astype(np.int64) + 10 ** 10,
        "volume": rng.random(n) * 1e-4,
        "free_surface": rng.random(n) < 0.3,
        "analysis_position": rng.random((n, 2)),
    }


def kill_fields(i, n):
    """Frame i of the kill and resume tests."""
    rng = np.random.default_rng(i)
    return {"position": rng.random((n, 2)), "velocity": rng.random((n, 2)),
            "pressure": rng.random(n), "kind": np.full(n, i % 3, np.int8),
            "id": np.arange(n, dtype=np.int64) + i, "free_surface": rng.random(n) < 0.5}


def resume_gauges(i):
    """The gauge rows (time, G1, G2) written just before frame i (time i): times i - 2/3,
    i - 1/3, i, so every frame's rows lie after the previous frame's time."""
    return [(i + (j - 2) / 3, float(3 * i + j), float("nan") if j == 1 else -float(i))
            for j in range(3)]


def expected_gauges(n_frames):
    """The gauge series of frames 0 .. n_frames-1 as written by write_resume_run, (rows, 3)."""
    return np.array([row for i in range(n_frames) for row in resume_gauges(i)]).reshape(-1, 3)


def assert_gauges(path, rows):
    """read_gauges(path) holds exactly ``rows`` (time, G1, G2), nan where nan."""
    got = read_gauges(path)
    assert list(got) == ["time", "G1", "G2"]
    for j, key in enumerate(got):
        np.testing.assert_array_equal(got[key], rows[:, j], err_msg=f"{path} {key}")


def frame_attrs(i):
    """The frame attributes of frame i of write_resume_run."""
    return {"i": i, "next_frame": i + 1.0, "done": i == 4, "note": f"frame {i}",
            "edges": np.arange(i + 2) * 0.5}


def write_resume_run(directory, n_frames, n=30, start=0, writer=None, **kw):
    """Frames start .. n_frames-1 (time i, step 7 i, attrs) with resume_gauges(i) before each."""
    w = writer or RunWriter(directory, "run", CASE, gauges=[("G1", 1.0), ("G2", 2.0)], **kw)
    for i in range(start, n_frames):
        for t, *v in resume_gauges(i):
            w.write_gauges(t, v)
        assert w.write_frame(float(i), 7 * i, kill_fields(i, n), attrs=frame_attrs(i)) == i
    return w


def check_frames(directory, n_frames, n=30, attrs=True):
    """The run in ``directory`` is frames 0 .. n_frames-1 of write_resume_run, exactly, one file
    each and nothing else in frames/ (no leftover tmp file)."""
    frames = read_frames(directory)
    assert sorted(os.listdir(os.path.join(directory, "frames"))) == \
        [f"run_{i:06d}.h5" for i in range(n_frames)]
    assert [f["time"] for f in frames] == [float(i) for i in range(n_frames)]
    for i, f in enumerate(frames):
        assert f["step"] == 7 * i
        for name, arr in kill_fields(i, n).items():
            assert f[name].dtype == arr.dtype
            np.testing.assert_array_equal(f[name], arr)
        if attrs:
            a = f["attrs"]
            assert set(a) == {"i", "next_frame", "done", "note", "edges"}
            assert a["i"] == i and type(a["i"]) is int
            assert a["next_frame"] == i + 1.0 and type(a["next_frame"]) is float
            assert a["done"] is (i == 4) and a["note"] == f"frame {i}"
            np.testing.assert_array_equal(a["edges"], np.arange(i + 2) * 0.5)
    return frames


def check_xdmf(directory, times, fields=None):
    """The XDMF parses, lists one grid per time, and every DataItem resolves (relative to the
    XDMF) to an existing frame file's dataset of that shape and dtype; returns the grids."""
    grids = ET.parse(os.path.join(directory, "run.xdmf")).getroot().findall("./Domain/Grid/Grid")
    assert [float(g.find("Time").get("Value")) for g in grids] == list(times)
    for grid in grids:
        index = int(grid.get("Name").split("_")[1])
        if fields is not None:
            assert {a.get("Name") for a in grid.findall("Attribute")} == set(fields) - {"position"}
        for item in grid.iter("DataItem"):
            href, path = item.text.split(":")
            assert href == f"frames/run_{index:06d}.h5"
            with h5py.File(os.path.join(directory, href), "r") as h:
                dims = tuple(int(d) for d in item.get("Dimensions").split())
                assert h[path].shape == dims, path
                assert h[path].dtype == NUMBER[item.get("NumberType"), item.get("Precision")]
    return grids


def start_writer(code, *args):
    """A Python child running ``code`` (argv: args) with the tests' helpers importable."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT, TESTS, os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, "-c", code, *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)


def kill_after(proc, n_lines, delay=0.0):
    """Read ``n_lines`` lines (ints) from the child, sleep ``delay``, SIGKILL it; the ints."""
    import time
    try:
        seen = []
        while len(seen) < n_lines:
            line = proc.stdout.readline()
            assert line, proc.stderr.read()
            seen.append(int(line))
        time.sleep(delay)                                        # land inside the next write
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    return seen
