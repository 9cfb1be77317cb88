"""Restart (issue 6): ``python -m sph2mpi case.yaml --restart runs/NAME`` continues from the last
frame file (``--restart runs/NAME/frames/NAME_000012.h5``: from that one, the later ones removed).
A run killed with SIGKILL and restarted ends where the uninterrupted run ends (to 1e-10; in fact
bit for bit, also on several ranks: every frame leaves the owned particles in id order and stores
the output schedule, the slab edges and each particle's rank); a restart on another rank count
runs; a file that does not fit the case is refused with one line."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

import h5py

from sph2mpi.case import CaseError
from sph2mpi.io.frames import frame_files, read_frames, read_gauges
from sph2mpi.simulation import load_case

import scenes

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def dam_over_bump(out, end=0.4, name="bump"):
    return scenes.dam_over_bump(out, name=name, time={"end": end},
                                output={"directory": str(out), "interval": 0.02,
                                        "gauges": [{"name": "G1", "x": 0.5}]})


def cli(*args, **kw):
    env = {**os.environ, "PYTHONPATH": ROOT + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.Popen([sys.executable, "-m", "sph2mpi", *map(str, args), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=ROOT, **kw)


def write_case(tmp_path, case, fname):
    path = tmp_path / fname
    path.write_text(yaml.safe_dump(case))
    return path


def last(path):
    return read_frames(path, last=True)[0]


def assert_same(a, b, tol=1e-10):
    for key in ("position", "velocity", "pressure"):
        x, y = a[key][np.argsort(a["id"])], b[key][np.argsort(b["id"])]
        scale = max(np.abs(y).max(), 1e-30)
        assert np.abs(x - y).max() <= tol * scale, (key, np.abs(x - y).max() / scale)


def test_killed_run_restarts_and_ends_where_the_uninterrupted_run_ends(tmp_path):
    ref_case = write_case(tmp_path, dam_over_bump(tmp_path / "ref", name="ref"), "ref.yaml")
    kill_case = write_case(tmp_path, dam_over_bump(tmp_path / "killed", name="killed"), "killed.yaml")
    ref = cli(ref_case)
    victim = cli(kill_case)
    xdmf = tmp_path / "killed" / "killed.xdmf"
    deadline = time.time() + 120
    while time.time() < deadline:          # kill once a few frames are complete, mid-run
        if xdmf.exists() and xdmf.read_text().count('<Grid Name="frame_') >= 4:
            break
        time.sleep(0.05)
    victim.send_signal(signal.SIGKILL)
    victim.wait()
    assert ref.wait(timeout=300) == 0, ref.stderr.read()
    run = tmp_path / "killed"
    before = read_frames(run)
    assert 4 <= len(before) and before[-1]["time"] < 0.4 - 1e-9       # it died mid-run
    again = cli(kill_case, "--restart", run)
    assert again.wait(timeout=300) == 0, again.stderr.read()
    got, want = read_frames(run), read_frames(tmp_path / "ref")
    assert [f["time"] for f in got] == [f["time"] for f in want]
    for a, b in zip(got, want):                  # every frame, bit for bit
        assert_same(a, b, tol=0.0)
    gk = read_gauges(tmp_path / "killed" / "killed_gauges.csv")
    gr = read_gauges(tmp_path / "ref" / "ref_gauges.csv")
    np.testing.assert_array_equal(gk["time"], gr["time"])             # no gap, no duplicate
    np.testing.assert_array_equal(gk["G1"], gr["G1"])


def test_restart_from_another_run_file_and_refusals(tmp_path):
    first = load_case(dam_over_bump(tmp_path / "a", end=0.1, name="a"))
    first.run(quiet=True)
    src = tmp_path / "a"
    # into another case name: new files start at the restart time
    other = load_case(dam_over_bump(tmp_path / "b", end=0.14, name="b")).restart(src)
    assert other.t == pytest.approx(0.1) and other.step_no == first.step_no
    other.run(quiet=True)
    frames = read_frames(tmp_path / "b")
    assert frames[0]["time"] == pytest.approx(0.12) and frames[-1]["time"] == pytest.approx(0.14)
    cont = load_case(dam_over_bump(tmp_path / "c", end=0.14, name="c"))
    cont.run(quiet=True)
    assert_same(frames[-1], last(tmp_path / "c"))
    # a different scene is refused with one line naming the file and the mismatch
    wrong = dam_over_bump(tmp_path / "d", name="d")
    wrong["resolution"]["dx"] = 0.04
    with pytest.raises(CaseError, match=r"--restart: .*a/frames/a_\d{6}\.h5 holds \d+ particles, "
                                        r"this case builds"):
        load_case(wrong).restart(src)
    with pytest.raises(CaseError, match="--restart: cannot read"):
        load_case(dam_over_bump(tmp_path / "e", name="e")).restart(tmp_path / "nothing.h5")


def test_restart_from_an_earlier_frame_file_redoes_the_rest_exactly(tmp_path, capsys):
    """``--restart runs/NAME/frames/NAME_000002.h5`` of the case's own run: frames 3.. and the
    later gauge samples are removed (with a note), and the run rewrites them bit for bit."""
    case = dam_over_bump(tmp_path / "r", end=0.1, name="r")
    load_case(case).run(quiet=True)
    files = frame_files(tmp_path / "r")
    assert len(files) == 6 and files[2].endswith("frames/r_000002.h5")
    first = read_frames(tmp_path / "r")
    g_first = read_gauges(tmp_path / "r")
    capsys.readouterr()
    sim = load_case(case).restart(files[2])
    assert (sim.t, sim.step_no) == (first[2]["time"], first[2]["step"])
    sim.run(quiet=True)
    note = capsys.readouterr().err.strip().splitlines()
    assert note == [f"sph2mpi: note: restarting after frame 2 of {tmp_path / 'r'}: removed its 3 "
                    f"later frame file(s) and the gauge samples after t = {first[2]['time']:g} s"]
    again = read_frames(tmp_path / "r")
    assert frame_files(tmp_path / "r") == files
    assert [f["time"] for f in again] == [f["time"] for f in first]
    for a, b in zip(again, first):
        assert_same(a, b, tol=0.0)
    g = read_gauges(tmp_path / "r")
    assert list(g) == ["time", "G1"]
    for key in g:
        np.testing.assert_array_equal(g[key], g_first[key])      # no gap, no duplicate

    # the last frame the state of a failed step: refused for the own run, naming the frame before
    with h5py.File(files[-1], "a") as f:
        f.attrs["failed"] = 1
        f.attrs["frame_attrs"] = list(f.attrs["frame_attrs"]) + ["failed"]
    with pytest.raises(CaseError, match=r"^--restart: \S+r_000005\.h5 is the state of a failed "
                                        r"step; restart from the frame before it \(--restart "
                                        r"\S+r_000004\.h5; the frames after that are removed\)"):
        load_case(case).restart(tmp_path / "r")
    assert frame_files(tmp_path / "r") == files                  # nothing removed
    other = load_case(dam_over_bump(tmp_path / "o", end=0.1, name="o")).restart(tmp_path / "r")
    assert other.t == first[4]["time"]                           # another case: the frame before


def test_cli_restart_of_a_missing_file_is_a_one_line_error(tmp_path):
    case = write_case(tmp_path, dam_over_bump(tmp_path / "x", name="x"), "x.yaml")
    p = cli(case, "--restart", tmp_path / "missing.h5")
    assert p.wait(timeout=120) == 2
    err = p.stderr.read().strip().splitlines()
    assert len(err) == 1 and "--restart" in err[0] and "missing.h5" in err[0], err


@pytest.mark.mpi(nprocs=(2, 3))
def test_restart_on_the_same_and_on_another_rank_count(comm, tmp_path_factory):
    """Same rank count: stop at t = 0.1 s, restart, go on to 0.2 s; equals the run straight to
    0.2 s bit for bit (slab edges, owners and order restored). A 1-rank file restarted on this
    rank count runs on, conserving the particles."""
    from mpi4py import MPI
    tmp = comm.bcast(str(tmp_path_factory.mktemp("rst")) if comm.rank == 0 else None)
    straight = load_case(dam_over_bump(f"{tmp}/s", end=0.2, name="s"), comm=comm)
    straight.run(quiet=True)
    half = load_case(dam_over_bump(f"{tmp}/h", end=0.1, name="h"), comm=comm)
    half.run(quiet=True)
    rest = load_case(dam_over_bump(f"{tmp}/h", end=0.2, name="h"), comm=comm)
    rest.restart(f"{tmp}/h").run(quiet=True)
    if comm.rank == 0:       # bit for bit (the last steps before t = 0.1 s are those of a run going on)
        assert_same(last(f"{tmp}/h"), last(f"{tmp}/s"), tol=0.0)
        serial = load_case(dam_over_bump(f"{tmp}/one", end=0.1, name="one"), comm=MPI.COMM_SELF)
        serial.run(quiet=True)
    comm.Barrier()
    moved = load_case(dam_over_bump(f"{tmp}/m", end=0.15, name="m"), comm=comm)
    moved.restart(f"{tmp}/one")
    n = moved.n_particles
    moved.run(quiet=True)
    assert comm.allreduce(moved.particles.n_owned) == n
    if comm.rank == 0:
        f = last(f"{tmp}/m")
        assert f["time"] == pytest.approx(0.15) and np.array_equal(np.sort(f["id"]), np.arange(n))
    comm.Barrier()
