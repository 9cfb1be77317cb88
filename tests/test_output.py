"""Run output (sph2mpi.io.frames): one HDF5 file per frame, round trip, the XDMF for ParaView,
the gauge CSV, the paths read_frames accepts, bad input. Kills and restarts:
tests/test_output_restart.py."""

import os
import xml.etree.ElementTree as ET
from datetime import datetime

import h5py
import numpy as np
import pytest

import sph2mpi
from sph2mpi.io.frames import RunWriter, frame_files, read_frames, read_gauges

from output_helpers import CASE, NUMBER, check_xdmf, kill_fields, particle_fields


def write_three(directory, **kw):
    sizes, times, steps = [40, 73, 58], [0.0, 0.1 * 3, 1.25], [0, 17, 250]
    frames = [particle_fields(n, seed) for seed, n in enumerate(sizes)]
    with RunWriter(directory, "run", CASE, **kw) as w:
        for t, s, f in zip(times, steps, frames):
            w.write_frame(t, s, f)
    return sizes, times, steps, frames


def test_frames_round_trip_and_each_file_stands_alone(tmp_path):
    attrs = {"dx": 0.01, "scheme": "sph2", "n_ranks": 3, "periodic": True,
             "domain": np.array([0.0, 4.0, 0.0, 1.0]), "tags": np.array(["a", "bc"])}
    sizes, times, steps, frames = write_three(tmp_path, attrs=attrs, gauges=[("G1", 0.5)])
    assert sorted(os.listdir(tmp_path)) == ["frames", "run.xdmf", "run_gauges.csv"]
    assert sorted(os.listdir(tmp_path / "frames")) == [f"run_{i:06d}.h5" for i in range(3)]
    got = read_frames(tmp_path)
    assert len(got) == 3
    for g, f, t, s, n in zip(got, frames, times, steps, sizes):
        assert g["time"] == t and g["step"] == s and g["attrs"] == {}
        assert set(g) == set(f) | {"time", "step", "attrs"}
        for name, arr in f.items():
            assert g[name].dtype == arr.dtype, name          # bool comes back as bool
            assert g[name].shape == arr.shape == (n,) + arr.shape[1:], name
            np.testing.assert_array_equal(g[name], arr)
    assert got[1]["time"] == 0.30000000000000004             # exact, not rounded
    for i, n in enumerate(sizes):
        with h5py.File(tmp_path / "frames" / f"run_{i:06d}.h5", "r") as h:
            assert h.attrs["case"] == CASE                     # byte-exact round trip
            assert h.attrs["sph2mpi_version"] == sph2mpi.__version__
            assert datetime.fromisoformat(h.attrs["created"]).tzinfo is not None
            assert (h.attrs["time"], h.attrs["step"], h.attrs["n"]) == (times[i], steps[i], n)
            assert h.attrs["dx"] == 0.01 and h.attrs["scheme"] == "sph2"
            assert h.attrs["n_ranks"] == 3 and bool(h.attrs["periodic"]) is True
            np.testing.assert_array_equal(h.attrs["domain"], [0.0, 4.0, 0.0, 1.0])
            assert list(h.attrs["tags"]) == ["a", "bc"]
            assert list(h.attrs["gauge_names"]) == ["G1"] and list(h.attrs["gauge_x"]) == [0.5]
            fs = h["free_surface"]
            assert fs.dtype == np.int8 and fs.attrs["bool"] == 1
            np.testing.assert_array_equal(h["polyvertex"][()], np.arange(n))
            assert "complete" not in h.attrs

    # a new run of the same name replaces the frame files, the XDMF and the CSV
    with RunWriter(tmp_path, "run", "second: run\n", gauges=[("G1", 0.5)]) as w:
        w.write_frame(9.0, 900, particle_fields(11, 7))
    got = read_frames(tmp_path)
    assert [(g["time"], g["step"], len(g["pressure"])) for g in got] == [(9.0, 900, 11)]
    assert os.listdir(tmp_path / "frames") == ["run_000000.h5"]
    with h5py.File(tmp_path / "frames" / "run_000000.h5", "r") as h:
        assert h.attrs["case"] == "second: run\n" and "dx" not in h.attrs
    assert len(ET.parse(tmp_path / "run.xdmf").getroot().findall("./Domain/Grid/Grid")) == 1
    assert (tmp_path / "run_gauges.csv").read_text() == "time,G1\n"


def test_compression_option_round_trips(tmp_path):
    _, _, _, frames = write_three(tmp_path, compression="gzip", compression_opts=4)
    for g, f in zip(read_frames(tmp_path), frames):
        for name, arr in f.items():
            np.testing.assert_array_equal(g[name], arr)
    with h5py.File(tmp_path / "frames" / "run_000001.h5", "r") as h:
        assert h["pressure"].compression == "gzip" and h["pressure"].compression_opts == 4


def test_xdmf_temporal_polyvertex(tmp_path):
    sizes, times, _, frames = write_three(tmp_path)
    root = ET.parse(tmp_path / "run.xdmf").getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    (collection,) = root.findall("./Domain/Grid")
    assert collection.get("GridType") == "Collection"
    assert collection.get("CollectionType") == "Temporal"
    grids = check_xdmf(tmp_path, times, fields=frames[0])       # every reference resolves
    n_items = 0
    for i, (grid, n, f) in enumerate(zip(grids, sizes, frames)):
        assert grid.get("GridType") == "Uniform" and grid.get("Name") == f"frame_{i:06d}"
        topo = grid.find("Topology")
        assert topo.get("TopologyType") == "Polyvertex"
        assert int(topo.get("NumberOfElements")) == n and topo.get("NodesPerElement") == "1"
        assert topo.find("DataItem").text == f"frames/run_{i:06d}.h5:/polyvertex"
        geom = grid.find("Geometry")
        assert geom.get("GeometryType") == "XY"
        assert geom.find("DataItem").text == f"frames/run_{i:06d}.h5:/position"
        for a in grid.findall("Attribute"):
            name = a.get("Name")
            assert a.get("Center") == "Node"
            assert a.get("AttributeType") == ("Vector" if f[name].ndim == 2 else "Scalar")
            assert a.find("DataItem").get("Dimensions") == " ".join(map(str, f[name].shape))
            assert NUMBER[a.find("DataItem").get("NumberType"),
                          a.find("DataItem").get("Precision")] == (
                np.int8 if f[name].dtype == bool else f[name].dtype)
        n_items += len(list(grid.iter("DataItem")))
    assert n_items == 3 * (1 + 1 + 7)                            # topology, geometry, 7 attributes


def test_gauges_csv_round_trip(tmp_path):
    gauges = [("G1", 1.5), ("G2", 3.0), ("x4.5", 4.5)]
    samples = [(0.01 * k, [np.sin(k), np.nan if k % 4 == 1 else -k, 1e-300 * k]) for k in range(12)]
    with RunWriter(tmp_path, "run", CASE, gauges=gauges) as w:
        assert w.gauge_names == ["G1", "G2", "x4.5"] and w.gauge_x == [1.5, 3.0, 4.5]
        for t, v in samples[:7]:
            w.write_gauges(t, v)
        assert len(read_gauges(tmp_path / "run_gauges.csv")["time"]) == 7   # flushed at once
        w.write_frame(0.06, 6, particle_fields(5, 0))
        for t, v in samples[7:]:
            w.write_gauges(t, v)
        with pytest.raises(ValueError, match="expected 3 values"):
            w.write_gauges(1.0, [1.0, 2.0])
    expect = np.array([[t] + v for t, v in samples])
    for path in (tmp_path / "run_gauges.csv", tmp_path, tmp_path / "run.xdmf",
                 tmp_path / "frames" / "run_000000.h5"):             # any path naming the run
        got = read_gauges(path)
        assert list(got) == ["time", "G1", "G2", "x4.5"]
        for j, key in enumerate(got):
            np.testing.assert_array_equal(got[key], expect[:, j])    # exact, nan where nan
    lines = (tmp_path / "run_gauges.csv").read_text().splitlines()
    assert lines[0] == "time,G1,G2,x4.5" and len(lines) == 13
    assert lines[2].split(",")[2] == "nan"
    with h5py.File(tmp_path / "frames" / "run_000000.h5", "r") as h:
        assert "gauges" not in h                                 # the CSV is the one record
    with open(tmp_path / "run_gauges.csv", "a") as fh:
        fh.write("0.5,1.0,2")                                    # a killed run's torn last line
    assert len(read_gauges(tmp_path)["time"]) == 12


def test_gauges_without_frames(tmp_path):
    w = RunWriter(tmp_path, "g", "", gauges=[("A", 0.0)])
    w.write_gauges(0.5, [2.0])
    w.close()
    w.close()                                                    # idempotent
    g = read_gauges(tmp_path)
    assert list(g) == ["time", "A"] and g["time"].tolist() == [0.5] and g["A"].tolist() == [2.0]
    with pytest.raises(FileNotFoundError, match=f"{tmp_path}: no frame files of run 'g'"):
        read_frames(tmp_path)
    with pytest.raises(ValueError, match="closed"):
        w.write_gauges(1.0, [1.0])


def test_read_frames_paths(tmp_path, monkeypatch):
    """A run directory, its XDMF or one frame file (that frame alone); last=True reads only the
    last frame file; one clear error for paths that name no run."""
    with RunWriter(tmp_path / "runs" / "r", "r", CASE) as w:
        for i in range(4):
            w.write_frame(float(i), i, kill_fields(i, 20), attrs={"i": i})
    run = tmp_path / "runs" / "r"
    everything = read_frames(run)
    assert [f["attrs"]["i"] for f in everything] == [0, 1, 2, 3]
    assert [f["time"] for f in read_frames(run / "r.xdmf")] == [0.0, 1.0, 2.0, 3.0]
    (one,) = read_frames(run / "frames" / "r_000002.h5")
    assert one["time"] == 2.0 and set(one) == set(everything[2])
    for key, value in everything[2].items():
        np.testing.assert_equal(one[key], value)
    opened = []
    real = h5py.File

    def counting(path, *a, **kw):
        opened.append(os.path.basename(path))
        return real(path, *a, **kw)

    monkeypatch.setattr(h5py, "File", counting)
    (last,) = read_frames(run, last=True)
    monkeypatch.undo()
    assert opened == ["r_000003.h5"] and last["attrs"] == {"i": 3}
    assert frame_files(run) == [str(run / "frames" / f"r_{i:06d}.h5") for i in range(4)]

    os.remove(run / "frames" / "r_000001.h5")                    # a gap: the rest still reads
    assert [f["time"] for f in read_frames(run)] == [0.0, 2.0, 3.0]
    with pytest.raises(FileNotFoundError, match=f"{tmp_path / 'nowhere'}: no such file"):
        read_frames(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match=f"{tmp_path / 'empty'}: no run here"):
        read_frames(tmp_path / "empty")
    with RunWriter(tmp_path / "runs", "a", CASE) as w:            # two runs in one directory
        w.write_frame(0.0, 0, kill_fields(0, 5))
    with RunWriter(tmp_path / "runs", "b", CASE) as w:
        w.write_frame(0.0, 0, kill_fields(1, 5))
    with pytest.raises(ValueError, match=r"runs holds several runs \(a, b\): give .*a\.xdmf"):
        read_frames(tmp_path / "runs")
    assert len(read_frames(tmp_path / "runs" / "b.xdmf")[0]["id"]) == 5
    (tmp_path / "frames").mkdir()
    (tmp_path / "frames" / "x_000000.h5").write_text("not HDF5")
    with pytest.raises(ValueError, match=r"x_000000\.h5: not an HDF5 file"):
        read_frames(tmp_path / "frames" / "x_000000.h5")
    (tmp_path / "old.h5").write_bytes(b"")
    with pytest.raises(ValueError, match=r"old\.h5: not a run directory, .* one <name>\.h5 is the "
                                         r"earlier layout"):
        read_frames(tmp_path / "old.h5")


def test_bad_input_names_the_field(tmp_path):
    with RunWriter(tmp_path, "bad", CASE, attrs={"dx": 0.1}) as w:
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
        for name in ("time", "attrs", "polyvertex"):
            with pytest.raises(ValueError, match=f"bad field name '{name}'"):
                w.write_frame(0.0, 0, dict(f, **{name: np.zeros(10)}))
        for key in ("time", "step", "n", "case", "frame_attrs", "dx"):   # dx: a run attribute
            with pytest.raises(ValueError, match=f"frame attribute '{key}' is reserved"):
                w.write_frame(0.0, 0, f, attrs={key: 1})
        with pytest.raises(ValueError, match="frame attribute 'note'"):
            w.write_frame(0.0, 0, f, attrs={"note": np.array(["a", "b"])})
        with pytest.raises(ValueError, match="frame attribute 'when'"):
            w.write_frame(0.0, 0, f, attrs={"when": datetime.now()})
        with pytest.raises(ValueError, match="frame attribute 'big'.*80000 bytes"):
            w.write_frame(0.0, 0, f, attrs={"big": np.zeros(10000)})
        assert w.n_frames == 0 and os.listdir(tmp_path / "frames") == []
        assert w.write_frame(0.0, 0, f) == 0                     # the writer is still usable
    assert len(read_frames(tmp_path)) == 1
    with pytest.raises(ValueError, match="duplicate gauge"):
        RunWriter(tmp_path, "g", "", gauges=[("A", 0.0), ("A", 1.0)])
    with pytest.raises(ValueError, match="bad gauge name 'time'"):
        RunWriter(tmp_path, "g", "", gauges=[("time", 0.0)])
    with pytest.raises(ValueError, match="attribute 'case' is reserved"):
        RunWriter(tmp_path, "g", "", attrs={"case": "x"})
    for bad in ("a/b", ".hidden", ""):
        with pytest.raises(ValueError, match="run name must be a plain file name"):
            RunWriter(tmp_path, bad, "")
    with pytest.raises(ValueError, match="compression must be"):
        RunWriter(tmp_path, "g", "", compression="zstd")


def test_failed_frame_write_leaves_nothing(tmp_path, monkeypatch):
    """An exception while a frame file is written (disk full) removes its tmp file, leaves the
    frames, the XDMF and the CSV as they were; the writer writes the frame again."""
    w = RunWriter(tmp_path, "run", CASE, gauges=[("G1", 1.0)])
    w.write_frame(0.0, 0, kill_fields(0, 30))
    w.write_gauges(0.5, [1.0])
    xdmf_before = (tmp_path / "run.xdmf").read_text()
    real = h5py.Group.create_dataset

    def full(self, name, *a, **kw):
        if name == "pressure":
            raise OSError(28, "No space left on device")
        return real(self, name, *a, **kw)

    monkeypatch.setattr(h5py.Group, "create_dataset", full)
    with pytest.raises(OSError, match="No space left"):
        w.write_frame(1.0, 1, kill_fields(1, 30))
    monkeypatch.undo()
    assert w.n_frames == 1 and w.time_of_last_frame == 0.0
    assert os.listdir(tmp_path / "frames") == ["run_000000.h5"]     # no tmp file left
    assert (tmp_path / "run.xdmf").read_text() == xdmf_before
    assert w.write_frame(1.0, 1, kill_fields(1, 30)) == 1
    w.close()
    check_xdmf(tmp_path, [0.0, 1.0], fields=kill_fields(0, 1))
    for i, f in enumerate(read_frames(tmp_path)):
        np.testing.assert_array_equal(f["pressure"], kill_fields(i, 30)["pressure"])
    assert read_gauges(tmp_path)["G1"].tolist() == [1.0]
