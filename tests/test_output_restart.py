"""Run output after a kill, and RunWriter.resume (a restart).

Writers run in child processes and are SIGKILLed at random moments and, deterministically, just
before and just after each ``os.replace`` (the steps of the crash-safety argument in
sph2mpi/io/frames.py): every frame file under its final name reads exactly, the XDMF is valid and
lists only existing frame files, the CSV holds every sample; a resume (also one killed itself)
continues into exactly the series an unbroken run writes.
"""

import os
import warnings
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from sph2mpi.io.frames import RunWriter, read_frames, read_gauges

from output_helpers import (CASE, assert_gauges, check_frames, check_xdmf, expected_gauges,
                            kill_after, kill_fields, resume_gauges, start_writer,
                            write_resume_run)

CHILD = r"""
import sys
from sph2mpi.io.frames import RunWriter
from output_helpers import write_resume_run
out_dir, n, nframes, mode = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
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

# killed just before (or after) its k-th os.replace; argv: dir, k, when, mode
CHILD_AT_REPLACE = r"""
import os, signal, sys
from sph2mpi.io.frames import RunWriter
from output_helpers import CASE, write_resume_run
out_dir, k, when, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
real, calls = os.replace, [0]
def replace(src, dst):
    calls[0] += 1
    if calls[0] == k and when == "before":
        os.kill(os.getpid(), signal.SIGKILL)
    real(src, dst)
    if calls[0] == k and when == "after":
        os.kill(os.getpid(), signal.SIGKILL)
os.replace = replace
if mode == "new":
    write_resume_run(out_dir, 3).close()
else:
    w = RunWriter.resume(out_dir, "run", last=1)
    write_resume_run(out_dir, 3, start=2, writer=w).close()
print("not killed", calls[0], flush=True)
"""


def assert_consistent(directory, n=30):
    """What a kill may leave: frames 0 .. k-1 under their final names, each exact, at most one
    tmp file (frame k's), an XDMF listing a prefix of them; returns k."""
    names = sorted(os.listdir(directory / "frames"))
    done = [fn for fn in names if not fn.startswith(".")]
    k = len(done)
    assert done == [f"run_{i:06d}.h5" for i in range(k)]
    assert names[:len(names) - k] in ([], [f".run_{k:06d}.h5.tmp"])
    if k:
        for i, f in enumerate(read_frames(directory)):
            assert (f["time"], f["step"]) == (float(i), 7 * i)
            for name, arr in kill_fields(i, n).items():
                np.testing.assert_array_equal(f[name], arr)
    if (directory / "run.xdmf").exists():
        grids = ET.parse(directory / "run.xdmf").getroot().findall("./Domain/Grid/Grid")
        assert len(grids) <= k
        check_xdmf(directory, [float(i) for i in range(len(grids))], fields=kill_fields(0, 1))
    return k


def assert_csv_holds(directory, n_rows):
    """The complete CSV lines parse and are the first rows of expected_gauges, at least n_rows."""
    text = (directory / "run_gauges.csv").read_text()
    lines = text.split("\n")[1:-1]       # drop the header and the last piece ("" or a torn line)
    assert text.startswith("time,G1,G2\n") and len(lines) >= n_rows
    rows = np.array([[float(v) for v in ln.split(",")] for ln in lines]).reshape(-1, 3)
    np.testing.assert_array_equal(rows, expected_gauges(len(rows) // 3 + 1)[:len(rows)])
    assert_gauges(directory, rows)


@pytest.mark.parametrize("n_seen, delay", [(5, 0.0), (17, 0.002)])
def test_sigkill_leaves_readable_files_and_resume_continues(tmp_path, n_seen, delay):
    n = 5000
    proc = start_writer(CHILD, tmp_path, n, 200, "new")
    assert kill_after(proc, 1 + n_seen, delay) == [0] + list(range(n_seen))
    k = assert_consistent(tmp_path, n=n)
    assert n_seen <= k <= n_seen + 1
    assert len(ET.parse(tmp_path / "run.xdmf").getroot().findall("./Domain/Grid/Grid")) >= n_seen
    assert_csv_holds(tmp_path, 3 * n_seen)
    with h5py.File(tmp_path / "frames" / "run_000000.h5", "r") as h:
        assert h.attrs["case"] == "case: resume\n"

    w = RunWriter.resume(tmp_path, "run")
    assert (w.n_frames, w.time_of_last_frame, w.removed_frames) == (k, k - 1.0, [])
    assert_gauges(tmp_path, expected_gauges(k))                 # cut back to the last frame
    write_resume_run(tmp_path, k + 2, n=n, start=k, writer=w).close()
    check_frames(tmp_path, k + 2, n=n)                           # the tmp file is gone
    check_xdmf(tmp_path, [float(i) for i in range(k + 2)], fields=kill_fields(0, 1))
    assert_gauges(tmp_path, expected_gauges(k + 2))


@pytest.mark.parametrize("mode", ["new", "resume"])
def test_kill_just_before_and_after_every_rename(tmp_path, mode):
    """New writer: its renames are the empty XDMF, then per frame the frame file and the XDMF.
    Resume from frame 1 of 3: the XDMF, (frame 2 removed), the CSV cut, frame 2, the XDMF.
    Whatever the kill point, the files are consistent and a plain resume (what --restart
    runs/NAME does) or, with no frame yet, a new run continues into the exact series."""
    cases = [(k, when) for k in range(1, 8 if mode == "new" else 5) for when in ("before", "after")]
    for k, when in cases:
        d = tmp_path / f"{k}{when}"
        if mode == "resume":
            w = write_resume_run(d, 3)
            w.write_gauges(2.5, [0.0, 0.0])
            w.close()
        proc = start_writer(CHILD_AT_REPLACE, d, k, when, mode)
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == -9, (k, when, out, err)
        got = assert_consistent(d)
        if mode == "new":              # renames done: k - 1 or k; frame i is rename 2 i + 2
            done = k - (when == "before")
            assert got == done // 2
            assert (d / "run.xdmf").exists() == (done >= 1)
        else:                          # frame 2 goes after rename 1, comes back with rename 3
            assert got == (2 if (k, when) in ((2, "before"), (2, "after"), (3, "before")) else 3)
        if got == 0:
            with pytest.raises(ValueError, match="no frame file of run 'run' to restart from"):
                RunWriter.resume(d, "run")
            w = write_resume_run(d, 5)
        else:
            w = RunWriter.resume(d, "run")
            assert w.n_frames == got
            write_resume_run(d, 5, start=got, writer=w)
        w.close()
        check_frames(d, 5)
        check_xdmf(d, [float(i) for i in range(5)], fields=kill_fields(0, 1))
        assert_gauges(d, expected_gauges(5))


def test_resume_after_repeated_sigkills_continues_exactly(tmp_path):
    """Killed at random moments, resumed each time by the next child: frames contiguous, the
    gauge series exactly that of an unbroken run (no time twice, none missing)."""
    n, rng = 3000, np.random.default_rng(7)
    # (new frames seen before the kill, delay): 0 lands in the first write after the resume
    plan = [(3, rng.uniform(0, 0.003)), (0, 0.0), (2, rng.uniform(0, 0.003)), (0, 0.001),
            (1, rng.uniform(0, 0.003))]
    k_before = 0
    for r, (n_seen, delay) in enumerate(plan):
        proc = start_writer(CHILD, tmp_path, n, 500, "new" if r == 0 else "resume")
        seen = kill_after(proc, 1 + n_seen, delay)
        assert seen == [k_before] + list(range(k_before, k_before + n_seen))
        k = assert_consistent(tmp_path, n=n)
        assert k_before + n_seen <= k <= k_before + n_seen + 1
        k_before = k

    w = RunWriter.resume(tmp_path, "run")
    k = w.n_frames
    assert k == k_before and w.time_of_last_frame == k - 1.0
    assert_gauges(tmp_path, expected_gauges(k))
    write_resume_run(tmp_path, k + 2, n=n, start=k, writer=w).close()
    check_frames(tmp_path, k + 2, n=n)
    check_xdmf(tmp_path, [float(i) for i in range(k + 2)], fields=kill_fields(0, 1))
    assert_gauges(tmp_path, expected_gauges(k + 2))


def test_resume_after_close_continues_all_three_files(tmp_path):
    w = write_resume_run(tmp_path, 3, compression="gzip", compression_opts=3)
    w.write_gauges(2.25, [1.0, 2.0])                  # after the last frame: a restart redoes it
    w.close()
    with h5py.File(tmp_path / "frames" / "run_000002.h5", "r") as h:
        run_attrs = {k: v for k, v in h.attrs.items() if k not in ("time", "step", "created")
                     and k not in h.attrs["frame_attrs"] and k != "frame_attrs"}
    xdmf_before = (tmp_path / "run.xdmf").read_text()

    w = RunWriter.resume(tmp_path, "run")
    assert (w.n_frames, w.time_of_last_frame, w.removed_frames) == (3, 2.0, [])
    assert w.gauge_names == ["G1", "G2"] and w.gauge_x == [1.0, 2.0]
    assert (tmp_path / "run.xdmf").read_text() == xdmf_before   # rebuilt from the files alone
    assert_gauges(tmp_path, expected_gauges(3))                 # 2.25 cut off at once
    assert not (tmp_path / "run_gauges.csv.tmp").exists()
    write_resume_run(tmp_path, 5, start=3, writer=w).close()

    check_frames(tmp_path, 5)
    check_xdmf(tmp_path, [float(i) for i in range(5)], fields=kill_fields(0, 1))
    rows = expected_gauges(5)                         # 15 rows: no 2.25, no time twice
    assert len(rows) == 15 and np.all(np.diff(rows[:, 0]) > 0)
    assert_gauges(tmp_path, rows)
    with h5py.File(tmp_path / "frames" / "run_000004.h5", "r") as h:
        assert h.attrs["case"] == CASE and h.attrs["n"] == 30
        for key, value in run_attrs.items():          # the resumed frames stand alone as well
            np.testing.assert_array_equal(h.attrs[key], value, err_msg=key)
        assert h["position"].compression == "gzip" and h["position"].compression_opts == 3


def test_resume_from_an_earlier_frame_removes_the_later_ones(tmp_path):
    write_resume_run(tmp_path, 5).close()
    w = RunWriter.resume(tmp_path, "run", last=1)
    assert (w.n_frames, w.time_of_last_frame, w.removed_frames) == (2, 1.0, [2, 3, 4])
    assert sorted(os.listdir(tmp_path / "frames")) == ["run_000000.h5", "run_000001.h5"]
    check_xdmf(tmp_path, [0.0, 1.0])
    assert_gauges(tmp_path, expected_gauges(2))
    write_resume_run(tmp_path, 4, start=2, writer=w).close()
    check_frames(tmp_path, 4)
    assert_gauges(tmp_path, expected_gauges(4))


def test_resume_after_abandoned_writer_and_leftovers(tmp_path):
    """A writer dropped without close: a torn CSV line and samples after the last frame are
    dropped, the tmp files of a killed writer removed; a missing CSV starts again, warned."""
    w = write_resume_run(tmp_path, 3)
    w.write_gauges(2.0 + 1e-9, [5.0, 6.0])            # later than frame 2
    w._csv._fh.close()                                # the process dies: no close()
    with open(tmp_path / "run_gauges.csv", "a") as fh:
        fh.write("2.5,1.0")                           # torn last line
    leftovers = [tmp_path / "frames" / ".run_000003.h5.tmp", tmp_path / "run.xdmf.tmp",
                 tmp_path / "run_gauges.csv.tmp"]
    for path in leftovers:
        path.write_bytes(b"\x89HDF half written")
    (tmp_path / "frames" / ".other_000003.h5.tmp").write_text("another run's")
    w = RunWriter.resume(tmp_path, "run")
    assert w.n_frames == 3 and not any(p.exists() for p in leftovers)
    assert (tmp_path / "frames" / ".other_000003.h5.tmp").exists()
    os.remove(tmp_path / "frames" / ".other_000003.h5.tmp")
    assert_gauges(tmp_path, expected_gauges(3))
    write_resume_run(tmp_path, 4, start=3, writer=w).close()
    check_frames(tmp_path, 4)
    assert_gauges(tmp_path, expected_gauges(4))

    os.remove(tmp_path / "run_gauges.csv")
    with pytest.warns(UserWarning, match="run_gauges.csv: missing; the gauge series starts again"):
        RunWriter.resume(tmp_path, "run").close()
    assert (tmp_path / "run_gauges.csv").read_text() == "time,G1,G2\n"


def test_resume_refuses_what_it_cannot_continue(tmp_path):
    missing = tmp_path / "nowhere"
    with pytest.raises(ValueError, match=f"{missing / 'frames'}: no frame file of run 'run'"):
        RunWriter.resume(missing, "run")
    with RunWriter(tmp_path / "e", "empty", CASE, gauges=[("G1", 1.0)]) as w:
        w.write_gauges(0.0, [1.0])
    with pytest.raises(ValueError, match="no frame file of run 'empty' to restart from"):
        RunWriter.resume(tmp_path / "e", "empty")
    write_resume_run(tmp_path, 3).close()
    with pytest.raises(ValueError, match="no frame 7 of run 'run' to restart from"):
        RunWriter.resume(tmp_path, "run", last=7)
    (tmp_path / "o" / "frames").mkdir(parents=True)
    with h5py.File(tmp_path / "o" / "frames" / "other_000000.h5", "w") as h:
        h["position"] = np.zeros((3, 2))
    with pytest.raises(ValueError, match=r"other_000000\.h5: not a sph2mpi frame file \(no time\)"):
        RunWriter.resume(tmp_path / "o", "other")
    text = (tmp_path / "run_gauges.csv").read_text()
    (tmp_path / "run_gauges.csv").write_text(text.replace("time,G1,G2", "time,G1,G3"))
    with pytest.raises(ValueError, match=r"run_gauges\.csv: header 'time,G1,G3' is not that of "
                                         r"the run's gauges 'time,G1,G2'"):
        RunWriter.resume(tmp_path, "run")
    # none of these touched the frames or the gauge samples
    check_frames(tmp_path, 3)
    assert len((tmp_path / "run_gauges.csv").read_text().splitlines()) == 1 + 9
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert read_gauges(tmp_path / "e" / "empty_gauges.csv")["G1"].tolist() == [1.0]
