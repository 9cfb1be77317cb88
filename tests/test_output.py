"""Run output (sph2mpi.output): frames round-trip, XDMF for ParaView, gauges, safety against SIGKILL.

The kill tests run a real writer in a subprocess and SIGKILL it mid-run; the commit-order test
replays every intermediate state of each write session's in-place commit (what a kill between
two of its writes would leave) and checks that each one opens and holds every earlier frame.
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
from sph2mpi import output
from sph2mpi.output import RunWriter, read_frames, read_gauges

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
        assert g["time"] == t and g["step"] == s
        assert set(g) == set(f) | {"time", "step"}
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
        assert w.n_frames == 0
        assert w.write_frame(0.0, 0, f) == 0                     # the writer is still usable
    assert len(read_frames(tmp_path / "bad.h5")) == 1
    with pytest.raises(ValueError, match="duplicate gauge"):
        RunWriter(tmp_path, "g", "", gauges=[("A", 0.0), ("A", 1.0)])


CHILD = r"""
import sys
sys.path.insert(0, sys.argv[4])
from sph2mpi.output import RunWriter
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
