"""Run output (sph2mpi.io.frames): frames round-trip, XDMF for ParaView, gauges, safety against SIGKILL.

The kill tests run a real writer in a subprocess and SIGKILL it mid-run; the commit-order test
replays every intermediate state of each write session's in-place commit (what a kill between
two of its writes would leave) and checks that each one opens and holds every earlier frame.
The restart tests (RunWriter.resume) continue runs after a close, an abandoned writer, a failed
frame write and repeated SIGKILLs, and replay the resumed writer's sessions the same way.
"""

import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from datetime import datetime

import h5py
import numpy as np
import pytest

import sph2mpi
from sph2mpi.io import frames as output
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
    """Frame i of the kill test (also imported by the child process)."""
    rng = np.random.default_rng(i)
    return {"position": rng.random((n, 2)), "velocity": rng.random((n, 2)),
            "pressure": rng.random(n), "kind": np.full(n, i % 3, np.int8),
            "id": np.arange(n, dtype=np.int64) + i, "free_surface": rng.random(n) < 0.5}


def resume_gauges(i):
    """The gauge rows (time, G1, G2) written just before frame i (time i) of the resume tests:
    times i - 2/3, i - 1/3, i, so every frame's rows lie after the previous frame's time."""
    return [(i + (j - 2) / 3, float(3 * i + j), float("nan") if j == 1 else -float(i))
            for j in range(3)]


def expected_gauges(n_frames):
    """The gauge series of frames 0 .. n_frames-1 as written by the resume tests, (rows, 3)."""
    return np.array([row for i in range(n_frames) for row in resume_gauges(i)]).reshape(-1, 3)


def assert_gauges(path, rows):
    """read_gauges(path) holds exactly ``rows`` (time, G1, G2), nan where nan."""
    got = read_gauges(path)
    assert list(got) == ["time", "G1", "G2"]
    for j, key in enumerate(got):
        np.testing.assert_array_equal(got[key], rows[:, j], err_msg=f"{path} {key}")


def write_three(directory, **kw):
    sizes, times, steps = [40, 73, 58], [0.0, 0.1 * 3, 1.25], [0, 17, 250]
    frames = [particle_fields(n, seed) for seed, n in enumerate(sizes)]
    with RunWriter(directory, "run", CASE, **kw) as w:
        for t, s, f in zip(times, steps, frames):
            w.write_frame(t, s, f)
    return sizes, times, steps, frames


def test_frames_round_trip_and_root_attrs(tmp_path):
    attrs = {"dx": 0.01, "scheme": "sph2", "n_ranks": 3, "periodic": True,
             "domain": np.array([0.0, 4.0, 0.0, 1.0])}
    sizes, times, steps, frames = write_three(tmp_path, attrs=attrs)
    got = read_frames(tmp_path / "run.h5")
    assert len(got) == 3
    for g, f, t, s, n in zip(got, frames, times, steps, sizes):
        assert g["time"] == t and g["step"] == s and g["attrs"] == {}
        assert set(g) == set(f) | {"time", "step", "attrs"}
        for name, arr in f.items():
            assert g[name].dtype == arr.dtype, name          # bool comes back as bool
            assert g[name].shape == arr.shape == (n,) + arr.shape[1:], name
            np.testing.assert_array_equal(g[name], arr)
    assert got[1]["time"] == 0.30000000000000004             # exact, not rounded
    with h5py.File(tmp_path / "run.h5", "r") as h:
        assert h.attrs["case"] == CASE                         # byte-exact round trip
        assert h.attrs["sph2mpi_version"] == sph2mpi.__version__
        assert datetime.fromisoformat(h.attrs["created"]).tzinfo is not None
        assert h.attrs["dx"] == 0.01 and h.attrs["scheme"] == "sph2"
        assert h.attrs["n_ranks"] == 3 and bool(h.attrs["periodic"]) is True
        np.testing.assert_array_equal(h.attrs["domain"], [0.0, 4.0, 0.0, 1.0])
        fs = h["frames/000002/free_surface"]
        assert fs.dtype == np.int8 and fs.attrs["bool"] == 1
        assert [int(h[f"frames/{i:06d}"].attrs["complete"]) for i in range(3)] == [1, 1, 1]

    # a new run of the same name replaces all three files
    with RunWriter(tmp_path, "run", "second: run\n", gauges=[("G1", 0.5)]) as w:
        w.write_frame(9.0, 900, particle_fields(11, 7))
    got = read_frames(tmp_path / "run.h5")
    assert [(g["time"], g["step"], len(g["pressure"])) for g in got] == [(9.0, 900, 11)]
    with h5py.File(tmp_path / "run.h5", "r") as h:
        assert h.attrs["case"] == "second: run\n" and "dx" not in h.attrs
    assert len(ET.parse(tmp_path / "run.xdmf").getroot().findall("./Domain/Grid/Grid")) == 1
    assert (tmp_path / "run_gauges.csv").read_text() == "time,G1\n"


def test_compression_option_round_trips(tmp_path):
    _, _, _, frames = write_three(tmp_path, compression="gzip", compression_opts=4)
    got = read_frames(tmp_path / "run.h5")
    for g, f in zip(got, frames):
        for name, arr in f.items():
            np.testing.assert_array_equal(g[name], arr)
    with h5py.File(tmp_path / "run.h5", "r") as h:
        assert h["frames/000001/pressure"].compression == "gzip"
        assert h["frames/000001/pressure"].compression_opts == 4


def test_xdmf_temporal_polyvertex(tmp_path):
    sizes, times, _, frames = write_three(tmp_path)
    root = ET.parse(tmp_path / "run.xdmf").getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    (collection,) = root.findall("./Domain/Grid")
    assert collection.get("GridType") == "Collection"
    assert collection.get("CollectionType") == "Temporal"
    grids = collection.findall("./Grid")
    assert [float(g.find("Time").get("Value")) for g in grids] == times
    n_items = 0
    with h5py.File(tmp_path / "run.h5", "r") as h:
        for i, (grid, n, f) in enumerate(zip(grids, sizes, frames)):
            assert grid.get("GridType") == "Uniform"
            topo = grid.find("Topology")
            assert topo.get("TopologyType") == "Polyvertex"
            assert int(topo.get("NumberOfElements")) == n and topo.get("NodesPerElement") == "1"
            geom = grid.find("Geometry")
            assert geom.get("GeometryType") == "XY"
            assert geom.find("DataItem").text.endswith(f"/frames/{i:06d}/position")
            attrs = {a.get("Name"): a for a in grid.findall("Attribute")}
            assert set(attrs) == set(f) - {"position"}
            for name, a in attrs.items():
                assert a.get("Center") == "Node"
                assert a.get("AttributeType") == ("Vector" if f[name].ndim == 2 else "Scalar")
            for item in grid.iter("DataItem"):
                n_items += 1
                fname, path = item.text.split(":")
                assert fname == "run.h5" and (tmp_path / fname).exists()
                assert path in h, path                           # every reference resolves
                dims = tuple(int(d) for d in item.get("Dimensions").split())
                assert h[path].shape == dims and dims[0] == n
                assert h[path].dtype == NUMBER[item.get("NumberType"), item.get("Precision")]
                assert item.get("Format") == "HDF"
            conn = topo.find("DataItem").text.split(":")[1]
            np.testing.assert_array_equal(h[conn][()], np.arange(n))
    assert n_items == 3 * (1 + 1 + 7)                            # topology, geometry, 7 attributes


def test_gauges_csv_and_hdf5_agree(tmp_path):
    gauges = [("G1", 1.5), ("G2", 3.0), ("x4.5", 4.5)]
    samples = [(0.01 * k, [np.sin(k), np.nan if k % 4 == 1 else -k, 1e-300 * k]) for k in range(12)]
    with RunWriter(tmp_path, "run", CASE, gauges=gauges) as w:
        for t, v in samples[:7]:
            w.write_gauges(t, v)
        w.write_frame(0.06, 6, particle_fields(5, 0))            # flushes the 7 buffered rows
        assert len(read_gauges(tmp_path / "run.h5")["time"]) == 7
        for t, v in samples[7:]:
            w.write_gauges(t, v)
        with pytest.raises(ValueError, match="expected 3 values"):
            w.write_gauges(1.0, [1.0, 2.0])
    # close() flushed the rest
    expect = np.array([[t] + v for t, v in samples])
    h5 = read_gauges(tmp_path / "run.h5")
    csv_ = read_gauges(tmp_path / "run_gauges.csv")
    assert list(h5) == list(csv_) == ["time", "G1", "G2", "x4.5"]
    for j, key in enumerate(h5):
        np.testing.assert_array_equal(h5[key], expect[:, j])     # exact, nan where nan
        np.testing.assert_array_equal(csv_[key], expect[:, j])
    assert np.isnan(h5["G2"][[1, 5, 9]]).all() and np.isfinite(h5["G2"][[0, 2, 3]]).all()
    lines = (tmp_path / "run_gauges.csv").read_text().splitlines()
    assert lines[0] == "time,G1,G2,x4.5" and len(lines) == 13
    assert lines[2].split(",")[2] == "nan"
    with h5py.File(tmp_path / "run.h5", "r") as h:
        assert [h[f"gauges/{name}"].attrs["x"] for name, _ in gauges] == [1.5, 3.0, 4.5]
        assert h["gauges/G1"].maxshape == (None,)


def test_gauges_without_frames_flushed_at_close(tmp_path):
    w = RunWriter(tmp_path, "g", "", gauges=[("A", 0.0)])
    w.write_gauges(0.5, [2.0])
    w.close()
    w.close()                                                    # idempotent
    g = read_gauges(tmp_path / "g.h5")
    assert list(g) == ["time", "A"] and g["time"].tolist() == [0.5] and g["A"].tolist() == [2.0]
    assert read_frames(tmp_path / "g.h5") == []
    with pytest.raises(ValueError, match="closed"):
        w.write_gauges(1.0, [1.0])


def test_bad_input_names_the_field(tmp_path):
    with RunWriter(tmp_path, "bad", CASE) as w:
        f = particle_fields(10, 0)
        with pytest.raises(ValueError, match="'position'"):
            w.write_frame(0.0, 0, {k: v for k, v in f.items() if k != "position"})
        with pytest.raises(ValueError, match="'pressure'.*N = 10"):
            w.write_frame(0.0, 0, dict(f, pressure=np.zeros(9)))
        with pytest.raises(ValueError, match="'velocity'"):
            w.write_frame(0.0, 0, dict(f, velocity=np.float64(1.0)))
        with pytest.raises(ValueError, match="'position'"):
            w.write_frame(0.0, 0, dict(f, position=np.zeros((10, 3))))
        with pytest.raises(ValueError, match="'tag'"):
            w.write_frame(0.0, 0, dict(f, tag=np.array(["a"] * 10)))
        with pytest.raises(ValueError, match="time"):
            w.write_frame(0.0, 0, dict(f, time=np.zeros(10)))
        with pytest.raises(ValueError, match="'attrs'"):
            w.write_frame(0.0, 0, dict(f, attrs=np.zeros(10)))
        for key in ("complete", "time", "step", "n"):
            with pytest.raises(ValueError, match=f"frame attribute '{key}' is reserved"):
                w.write_frame(0.0, 0, f, attrs={key: 1})
        with pytest.raises(ValueError, match="frame attribute 'note'"):
            w.write_frame(0.0, 0, f, attrs={"note": np.array(["a", "b"])})
        with pytest.raises(ValueError, match="frame attribute 'when'"):
            w.write_frame(0.0, 0, f, attrs={"when": datetime.now()})
        with pytest.raises(ValueError, match="frame attribute 'big'.*80000 bytes"):
            w.write_frame(0.0, 0, f, attrs={"big": np.zeros(10000)})
        assert w.n_frames == 0
        assert w.write_frame(0.0, 0, f) == 0                     # the writer is still usable
    assert len(read_frames(tmp_path / "bad.h5")) == 1
    with pytest.raises(ValueError, match="duplicate gauge"):
        RunWriter(tmp_path, "g", "", gauges=[("A", 0.0), ("A", 1.0)])


CHILD = r"""
import sys
sys.path.insert(0, sys.argv[4])
from sph2mpi.io.frames import RunWriter
from test_output import kill_fields
out_dir, n, nframes = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
with RunWriter(out_dir, "run", "case: kill\n", gauges=[("G1", 1.0), ("G2", 2.0)]) as w:
    for i in range(nframes):
        for j in range(3):
            w.write_gauges(i + j / 3, [i + j, float("nan") if j == 1 else -i])
        print(w.write_frame(0.5 * i, 7 * i, kill_fields(i, n)), flush=True)
"""


@pytest.mark.parametrize("n_seen, delay", [(5, 0.0), (17, 0.002)])
def test_sigkill_leaves_readable_files(tmp_path, n_seen, delay):
    n = 5000
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(tmp_path), str(n), "200", TESTS],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        seen = []
        while len(seen) < n_seen:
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
    assert seen == list(range(n_seen)) and proc.returncode == -signal.SIGKILL

    # (a) h5py opens the file; every frame completed before the kill is there, exactly
    with h5py.File(tmp_path / "run.h5", "r") as h:
        assert h.attrs["case"] == "case: kill\n"
    frames = read_frames(tmp_path / "run.h5")
    assert n_seen <= len(frames) <= n_seen + 1
    for i, f in enumerate(frames):
        assert (f["time"], f["step"]) == (0.5 * i, 7 * i)
        for name, arr in kill_fields(i, n).items():
            np.testing.assert_array_equal(f[name], arr)
    # (b) the XDMF is valid XML and references only frames read_frames returns
    grids = ET.parse(tmp_path / "run.xdmf").getroot().findall("./Domain/Grid/Grid")
    assert n_seen <= len(grids) <= len(frames)
    with h5py.File(tmp_path / "run.h5", "r") as h:
        for i, grid in enumerate(grids):
            assert float(grid.find("Time").get("Value")) == frames[i]["time"]
            for item in grid.iter("DataItem"):
                path = item.text.split(":")[1]
                assert path in h
                if path.startswith("/frames/"):
                    assert int(path.split("/")[2]) < len(frames)
    # (c) the complete CSV lines parse and hold every sample written before the kill
    text = (tmp_path / "run_gauges.csv").read_text()
    lines = text.split("\n")[1:-1]      # drop the header and the last piece ("" or a torn line)
    assert text.startswith("time,G1,G2\n") and len(lines) >= 3 * n_seen
    for r, line in enumerate(lines):
        i, j = divmod(r, 3)
        t, g1, g2 = (float(v) for v in line.split(","))
        assert (t, g1) == (i + j / 3, i + j)
        assert np.isnan(g2) if j == 1 else g2 == -i
    csv_ = read_gauges(tmp_path / "run_gauges.csv")
    h5 = read_gauges(tmp_path / "run.h5")                        # rows up to the last frame
    m = len(h5["time"])
    assert 3 * n_seen <= m <= len(csv_["time"]) == len(lines)
    for key in csv_:
        np.testing.assert_array_equal(h5[key], csv_[key][:m])


def test_every_intermediate_commit_state_is_readable(tmp_path, monkeypatch):
    """Replay each write session's in-place commit cut after every write (= a kill there).

    Covers heap relocation, symbol-table node splits (16 frames) and the gauge header and chunk
    rewrites. The one known unsafe
    state, a relocated heap's data block written and its prefix not yet, is counted separately:
    it sits between two back-to-back writes.
    """
    n, state = 64, {"frames": 0, "checks": 0, "heap_pair": 0, "bad": [], "dups": 0}
    live, copy = tmp_path / "run.h5", tmp_path / "copy.h5"
    commit = output._CommittingFile.commit

    def check_prefixes(self):
        items = self._ordered()
        for j in range(len(items) + 1):
            shutil.copyfile(live, copy)
            fd = os.open(copy, os.O_RDWR)
            for start, buf in items[:j]:
                os.pwrite(fd, bytes(buf), start)
            os.close(fd)
            nxt = items[j][1] if j < len(items) else b""
            heap_pair = (j > 0 and bytes(nxt[:4]) == b"HEAP" and len(nxt) == 32
                         and int.from_bytes(nxt[24:32], "little") == items[j - 1][0])
            try:
                with h5py.File(copy, "r") as h:
                    names = list(h["frames"])
                    state["dups"] += len(names) != len(set(names))
                got = read_frames(copy)
                assert len(got) in (state["frames"], state["frames"] + 1)
                for i, f in enumerate(got):
                    np.testing.assert_array_equal(f["position"], kill_fields(i, n)["position"])
                g = read_gauges(copy)
                assert len(g["time"]) >= 2 * state["frames"]
                state["checks"] += 1
            except Exception as exc:                             # noqa: BLE001
                if heap_pair:
                    state["heap_pair"] += 1
                else:
                    state["bad"].append((state["frames"], j, repr(exc)))
        commit(self)

    monkeypatch.setattr(output._CommittingFile, "commit", check_prefixes)
    with RunWriter(tmp_path, "run", "case", gauges=[("G1", 1.0)]) as w:
        for i in range(16):
            w.write_gauges(i, [i])
            w.write_gauges(i + 0.5, [np.nan])
            w.write_frame(float(i), i, kill_fields(i, n))
            state["frames"] += 1
    assert state["bad"] == []
    assert state["checks"] > 120                                 # ~10 in-place writes a session
    assert state["dups"] > 0                                     # a B-tree split state was replayed
    assert 0 < state["heap_pair"] <= 16                          # at most one such state a session
    assert len(read_frames(live)) == 16


def frame_attrs(i):
    """The extra frame attributes of frame i of the resume tests."""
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


def check_frames(path, n_frames, n=30, attrs=True):
    """read_frames(path) is frames 0 .. n_frames-1 of write_resume_run / the kill child, exactly."""
    frames = read_frames(path)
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


def check_xdmf(directory, n_frames):
    """The XDMF parses, lists frames 0 .. n_frames-1 and every DataItem resolves, shape and dtype."""
    grids = ET.parse(directory / "run.xdmf").getroot().findall("./Domain/Grid/Grid")
    assert [float(g.find("Time").get("Value")) for g in grids] == [float(i) for i in range(n_frames)]
    with h5py.File(directory / "run.h5", "r") as h:
        for i, grid in enumerate(grids):
            assert grid.get("Name") == f"frame_{i:06d}"
            names = {a.get("Name") for a in grid.findall("Attribute")}
            assert names == set(kill_fields(i, 1)) - {"position"}
            for item in grid.iter("DataItem"):
                path = item.text.split(":")[1]
                dims = tuple(int(d) for d in item.get("Dimensions").split())
                assert h[path].shape == dims, path
                assert h[path].dtype == NUMBER[item.get("NumberType"), item.get("Precision")]


def test_resume_after_close_continues_all_three_files(tmp_path):
    w = write_resume_run(tmp_path, 3, compression="gzip", compression_opts=3)
    w.write_gauges(2.25, [1.0, 2.0])                  # after the last frame: a restart redoes it
    w.close()
    with h5py.File(tmp_path / "run.h5", "r") as h:
        root = dict(h.attrs)
    xdmf_before = (tmp_path / "run.xdmf").read_text()

    w = RunWriter.resume(tmp_path, "run")
    assert (w.n_frames, w.time_of_last_frame) == (3, 2.0)
    assert w.gauge_names == ["G1", "G2"] and [float(x) for x in w.gauge_x] == [1.0, 2.0]
    assert (tmp_path / "run.xdmf").read_text() == xdmf_before   # rebuilt from the datasets alone
    assert_gauges(tmp_path / "run_gauges.csv", expected_gauges(3))  # rewritten at once
    assert not (tmp_path / "run_gauges.csv.tmp").exists()
    write_resume_run(tmp_path, 5, start=3, writer=w)
    w.close()

    check_frames(tmp_path / "run.h5", 5)
    check_xdmf(tmp_path, 5)
    rows = expected_gauges(5)                         # 15 rows: no 2.25, no time twice
    assert len(rows) == 15 and np.all(np.diff(rows[:, 0]) > 0)
    assert_gauges(tmp_path / "run.h5", rows)
    assert_gauges(tmp_path / "run_gauges.csv", rows)
    lines = (tmp_path / "run_gauges.csv").read_text().splitlines()
    assert lines[0] == "time,G1,G2" and len(lines) == 16
    with h5py.File(tmp_path / "run.h5", "r") as h:
        assert dict(h.attrs) == root                  # case text, created, ... untouched
        assert h["frames/000004/position"].compression == "gzip"   # as the resumed run wrote
        assert h["frames/000004/position"].compression_opts == 3
        assert [int(h[f"frames/{i:06d}"].attrs["complete"]) for i in range(5)] == [1] * 5
        assert sorted(h["frames"]) == [f"{i:06d}" for i in range(5)]

    # resuming and closing without writing cuts the HDF5 gauges to the last frame
    w = RunWriter.resume(tmp_path, "run")
    w.write_gauges(4.5, [0.0, 0.0])
    w.close()
    assert_gauges(tmp_path / "run.h5", np.vstack([rows, [[4.5, 0.0, 0.0]]]))
    RunWriter.resume(tmp_path, "run").close()
    assert_gauges(tmp_path / "run.h5", rows)
    assert_gauges(tmp_path / "run_gauges.csv", rows)
    check_frames(tmp_path / "run.h5", 5)


def test_resume_after_abandoned_writer_and_leftover_groups(tmp_path):
    """A writer dropped without close (what a kill leaves, but for the HDF5 side of a session):
    CSV lines up to the last frame that HDF5 lacks go into HDF5, a torn CSV line and samples
    after the last frame are dropped, incomplete groups from n_frames on are deleted."""
    w = write_resume_run(tmp_path, 3)
    w.write_gauges(2.0 + 1e-9, [5.0, 6.0])            # not in HDF5 yet; later than frame 2
    w._csv.close()                                    # the process dies: no close()
    with open(tmp_path / "run_gauges.csv", "a") as fh:
        fh.write("2.5,1.0")                           # torn last line
    with h5py.File(tmp_path / "run.h5", "a") as h:    # a frame 2 written again, its gauge rows
        for name in ("000003", "000007"):             # in CSV only, and leftover groups
            g = h["frames"].create_group(name)
            g.attrs["complete"] = np.int8(0)
            g["position"] = np.zeros((4, 2))
        g = h["gauges"]
        for k in g:                                   # drop frame 2's rows from HDF5
            g[k].resize((6,))
    with open(tmp_path / "run_gauges.csv") as fh:
        assert len(fh.read().split("\n")) == 1 + 10 + 1
    w = RunWriter.resume(tmp_path, "run")
    assert (w.n_frames, w._gauge_rows, len(w._gauge_buffer)) == (3, 6, 3)
    assert_gauges(tmp_path / "run_gauges.csv", expected_gauges(3))
    assert len(read_frames(tmp_path / "run.h5")) == 3
    write_resume_run(tmp_path, 4, start=3, writer=w)
    w.close()
    with h5py.File(tmp_path / "run.h5", "r") as h:
        assert sorted(h["frames"]) == [f"{i:06d}" for i in range(4)]
    check_frames(tmp_path / "run.h5", 4)
    check_xdmf(tmp_path, 4)
    assert_gauges(tmp_path / "run.h5", expected_gauges(4))
    assert_gauges(tmp_path / "run_gauges.csv", expected_gauges(4))

    # a CSV that is missing is rebuilt from the HDF5 rows, with a warning
    os.remove(tmp_path / "run_gauges.csv")
    with pytest.warns(UserWarning, match="run_gauges.csv: missing or not matching"):
        RunWriter.resume(tmp_path, "run").close()
    assert_gauges(tmp_path / "run_gauges.csv", expected_gauges(4))


def test_failed_frame_write_is_removed_before_the_next(tmp_path, monkeypatch):
    """An exception inside a frame's session commits an incomplete group; the next write_frame
    deletes it in a removal session of its own and writes the frame again, gauges included."""
    w = write_resume_run(tmp_path, 2)
    for t, *v in resume_gauges(2):
        w.write_gauges(t, v)
    flush = RunWriter._flush_gauges_into

    def failing(self, f):
        flush(self, f)                                # the gauge rows are in, the frame not yet
        raise OSError("disk full")

    monkeypatch.setattr(RunWriter, "_flush_gauges_into", failing)
    with pytest.raises(OSError, match="disk full"):
        w.write_frame(2.0, 14, kill_fields(2, 30), attrs=frame_attrs(2))
    monkeypatch.undo()
    assert w.n_frames == 2 and w._stale_frames == ["000002"]
    with h5py.File(tmp_path / "run.h5", "r") as h:
        assert int(h["frames/000002"].attrs["complete"]) == 0
        assert h["gauges/time"].shape == (9,)
    assert len(read_frames(tmp_path / "run.h5")) == 2
    sessions = []
    init = output._CommittingFile.__init__

    def logging_init(self, path, object_headers=(), removal=False):
        sessions.append(removal)
        init(self, path, object_headers, removal)

    monkeypatch.setattr(output._CommittingFile, "__init__", logging_init)
    assert w.write_frame(2.0, 14, kill_fields(2, 30), attrs=frame_attrs(2)) == 2   # again
    monkeypatch.undo()
    assert sessions == [True, False] and w._stale_frames == []
    write_resume_run(tmp_path, 4, start=3, writer=w)
    w.close()
    check_frames(tmp_path / "run.h5", 4)
    check_xdmf(tmp_path, 4)
    assert_gauges(tmp_path / "run.h5", expected_gauges(4))
    assert_gauges(tmp_path / "run_gauges.csv", expected_gauges(4))


def test_resume_refuses_what_it_cannot_continue(tmp_path):
    missing = tmp_path / "nowhere"
    with pytest.raises(ValueError, match=f"{missing / 'run.h5'}: no such run file"):
        RunWriter.resume(missing, "run")
    with RunWriter(tmp_path, "empty", CASE, gauges=[("G1", 1.0)]) as w:
        w.write_gauges(0.0, [1.0])
    with pytest.raises(ValueError, match=f"{tmp_path / 'empty.h5'}: no complete frame to restart from"):
        RunWriter.resume(tmp_path, "empty")
    with h5py.File(tmp_path / "other.h5", "w") as h:
        h["frames"] = np.zeros(3)
    with pytest.raises(ValueError, match=f"{tmp_path / 'other.h5'}: not a sph2mpi run file "
                                         r"\(no /frames group\)"):
        RunWriter.resume(tmp_path, "other")
    (tmp_path / "text.h5").write_text("time,G1\n")
    with pytest.raises(ValueError, match=f"{tmp_path / 'text.h5'}: not an HDF5 file"):
        RunWriter.resume(tmp_path, "text")
    write_resume_run(tmp_path, 3).close()
    with h5py.File(tmp_path / "run.h5", "a") as h:    # frame 1 incomplete, frame 2 complete
        h["frames/000001"].attrs["complete"] = np.int8(0)
    with pytest.raises(ValueError, match=f"{tmp_path / 'run.h5'}: the complete frames are not "
                                         r"000000\.\.000001 \(frame 000001 is missing"):
        RunWriter.resume(tmp_path, "run")
    with h5py.File(tmp_path / "run.h5", "a") as h:
        for i in range(3):
            h[f"frames/{i:06d}"].attrs["complete"] = np.int8(0)
    with pytest.raises(ValueError, match="no complete frame"):
        RunWriter.resume(tmp_path, "run")
    # none of these touched the files
    assert len((tmp_path / "run_gauges.csv").read_text().splitlines()) == 1 + 9


def test_read_frames_last_reads_only_the_last_complete_frame(tmp_path, monkeypatch):
    write_resume_run(tmp_path, 4).close()
    with h5py.File(tmp_path / "run.h5", "a") as h:    # incomplete frame 4 after the last
        g = h["frames"].create_group("000004")
        g.attrs["complete"] = np.int8(0)
        g.attrs["time"] = 4.0
        g["position"] = np.zeros((30, 2))
    everything = read_frames(tmp_path / "run.h5")
    reads = []
    getitem = h5py.Dataset.__getitem__

    def counting(self, key):
        reads.append(self.name)
        return getitem(self, key)

    monkeypatch.setattr(h5py.Dataset, "__getitem__", counting)
    (last,) = read_frames(tmp_path / "run.h5", last=True)
    assert sorted(reads) == sorted(f"/frames/000003/{k}" for k in kill_fields(3, 1))
    assert last["time"] == 3.0 and last["attrs"]["i"] == 3
    assert set(last) == set(everything[3])
    for key, value in everything[3].items():
        np.testing.assert_equal(last[key], value)
    monkeypatch.undo()
    RunWriter(tmp_path, "none", CASE).close()
    assert read_frames(tmp_path / "none.h5", last=True) == []


CHILD_RESUME = r"""
import sys
sys.path.insert(0, sys.argv[4])
from sph2mpi.io.frames import RunWriter
from test_output import kill_fields, write_resume_run
out_dir, n, nframes, mode = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[5]
if mode == "new":
    w = RunWriter(out_dir, "run", "case: resume\n", gauges=[("G1", 1.0), ("G2", 2.0)])
else:
    w = RunWriter.resume(out_dir, "run")
print(w.n_frames, flush=True)
with w:
    for i in range(w.n_frames, nframes):
        write_resume_run(out_dir, i + 1, n=n, start=i, writer=w)
        print(i, flush=True)
"""


def test_resume_after_sigkill_continues_exactly(tmp_path):
    """A writer SIGKILLed at random moments, resumed each time (by the next child), then resumed
    in-process: frames 0 .. k-1 complete and contiguous, the gauge series exactly that of an
    unbroken run (no time twice, none missing), CSV and HDF5 equal."""
    n, rng = 3000, np.random.default_rng(7)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")]))
    # (new frames seen before the kill, delay): 0 lands in the first session after the resume
    plan = [(3, rng.uniform(0, 0.003)), (0, 0.0), (2, rng.uniform(0, 0.003)), (0, 0.001),
            (1, rng.uniform(0, 0.003))]
    k_before = 0
    for r, (n_seen, delay) in enumerate(plan):
        mode = "new" if r == 0 else "resume"
        proc = subprocess.Popen([sys.executable, "-c", CHILD_RESUME, str(tmp_path), str(n), "500",
                                 TESTS, mode], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env=env)
        try:
            line = proc.stdout.readline()
            assert line, proc.stderr.read()
            start = int(line)
            seen = []
            while len(seen) < n_seen:
                line = proc.stdout.readline()
                assert line, proc.stderr.read()
                seen.append(int(line))
            time.sleep(delay)
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=10)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            proc.stdout.close()
            proc.stderr.close()
        assert proc.returncode == -signal.SIGKILL
        assert start == k_before and seen == list(range(start, start + n_seen))
        k = len(check_frames(tmp_path / "run.h5", len(read_frames(tmp_path / "run.h5")), n=n))
        assert start + n_seen <= k <= start + n_seen + 1
        grids = ET.parse(tmp_path / "run.xdmf").getroot().findall("./Domain/Grid/Grid")
        assert start + n_seen <= len(grids) <= k
        k_before = k

    w = RunWriter.resume(tmp_path, "run")
    k = w.n_frames
    assert k == k_before and w.time_of_last_frame == k - 1.0
    csv_ = read_gauges(tmp_path / "run_gauges.csv")
    assert np.all(np.diff(csv_["time"]) > 0) and csv_["time"][-1] <= k - 1.0
    assert_gauges(tmp_path / "run_gauges.csv", expected_gauges(k))
    assert_gauges(tmp_path / "run.h5", expected_gauges(k))   # cut at once, as the CSV
    write_resume_run(tmp_path, k + 2, n=n, start=k, writer=w)
    w.close()
    check_frames(tmp_path / "run.h5", k + 2, n=n)
    check_xdmf(tmp_path, k + 2)
    assert_gauges(tmp_path / "run.h5", expected_gauges(k + 2))
    assert_gauges(tmp_path / "run_gauges.csv", expected_gauges(k + 2))
    with h5py.File(tmp_path / "run.h5", "r") as h:
        assert h.attrs["case"] == "case: resume\n"
        assert sorted(h["frames"]) == [f"{i:06d}" for i in range(k + 2)]


def test_every_intermediate_commit_state_of_a_resume_is_readable(tmp_path, monkeypatch):
    """Replay the resumed writer's sessions cut after every in-place write, as above: the first
    frame's session (deleting leftover groups 000003 and 000005, cutting the gauges), the next
    one, and a session that only cuts the gauges (resume + close). Each state must read as
    frames 0 .. k-1 (or one more), and resuming it must give exactly the gauge series up to its
    last frame, in HDF5 and CSV."""
    n, state = 30, {"frames": 3, "checks": 0, "heap_pair": 0, "bad": [], "inside": False,
                    "sessions": []}
    live, replay = tmp_path / "run.h5", tmp_path / "replay"
    replay.mkdir()
    commit = output._CommittingFile.commit

    def check_prefixes(self):
        if state["inside"]:                           # the replayed resume's own close()
            return commit(self)
        items = self._ordered()
        state["inside"] = True
        state["sessions"].append((self._removal, len(items), bytes(items[0][1][:4]), items[-1][0]))
        for j in range(len(items) + 1):
            shutil.copyfile(live, replay / "run.h5")
            shutil.copyfile(tmp_path / "run_gauges.csv", replay / "run_gauges.csv")
            fd = os.open(replay / "run.h5", os.O_RDWR)
            for start, buf in items[:j]:
                os.pwrite(fd, bytes(buf), start)
            os.close(fd)
            nxt = items[j][1] if j < len(items) else b""
            heap_pair = (j > 0 and bytes(nxt[:4]) == b"HEAP" and len(nxt) == 32
                         and int.from_bytes(nxt[24:32], "little") == items[j - 1][0])
            try:
                k = len(read_frames(replay / "run.h5"))
                assert k in (state["frames"], state["frames"] + 1)
                check_frames(replay / "run.h5", k, n=n)
                r = RunWriter.resume(replay, "run")
                assert r.n_frames == k
                r.close()
                check_frames(replay / "run.h5", k, n=n)
                assert_gauges(replay / "run.h5", expected_gauges(k))
                assert_gauges(replay / "run_gauges.csv", expected_gauges(k))
                state["checks"] += 1
            except Exception as exc:                  # noqa: BLE001
                if heap_pair:
                    state["heap_pair"] += 1
                else:
                    state["bad"].append((state["frames"], j, repr(exc)))
        state["inside"] = False
        commit(self)

    w = write_resume_run(tmp_path, 3, n=n)
    w.write_gauges(2.5, [0.0, 0.0])
    w.close()
    with h5py.File(live, "a") as h:                   # leftovers of failed or killed attempts
        for name in ("000003", "000005"):
            g = h["frames"].create_group(name)
            g.attrs["complete"] = np.int8(0)
            g["position"] = np.zeros((n, 2))
        for k in h["gauges"]:                         # and later rows: 10 -> 14
            d = h["gauges"][k]
            d.resize((14,))
            d[10:] = [2.6, 2.7, 2.8, 2.9]
    monkeypatch.setattr(output._CommittingFile, "commit", check_prefixes)
    w = RunWriter.resume(tmp_path, "run")
    for i in (3, 4):
        write_resume_run(tmp_path, i + 1, n=n, start=i, writer=w)
        state["frames"] += 1
    w.write_gauges(4.5, [0.0, 0.0])
    w.close()                                         # a gauge session: 4.5 in HDF5
    RunWriter.resume(tmp_path, "run").close()         # a session that only cuts 4.5 off
    monkeypatch.undo()
    assert state["bad"] == []
    # removal (2 groups, 14 -> 9 rows), frames 3 and 4, gauge flush, removal (cut 4.5 off)
    assert [r for r, *_ in state["sessions"]] == [True, False, False, False, True]
    assert all(m >= 5 for _, m, *_ in state["sessions"])
    assert state["checks"] == sum(m + 1 for _, m, *_ in state["sessions"])
    # the first removal drops the links first and gives the freed end of file back last
    assert state["sessions"][0][2:] == (b"SNOD", 0)
    assert state["heap_pair"] == 0                    # the frames' heap is never relocated here
    check_frames(live, 5, n=n)
    assert_gauges(live, expected_gauges(5))
    with h5py.File(live, "r") as h:
        assert sorted(h["frames"]) == [f"{i:06d}" for i in range(5)]
