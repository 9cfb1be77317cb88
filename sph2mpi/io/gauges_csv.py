"""The gauge series of a run, ``<name>_gauges.csv``: header ``time,<gauge1>,...``, one line a sample.

Each sample is one line, written and flushed at once: a killed run leaves every sample but
perhaps a torn last line, which :func:`read_gauges` skips. A restart cuts the file back to its
restart time with :func:`cut_after` (replaced whole, never torn): the restarted run recomputes the
later samples.
"""

import os
import re
import warnings

import numpy as np

from sph2mpi.io import layout

_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+\-]*$")


def check_gauges(gauges):
    """``(names, xs)`` of ``(name, x)`` pairs; names unique, not ``time``, ``[A-Za-z0-9_.+-]``."""
    names = [str(name) for name, _ in gauges]
    for k, name in enumerate(names):
        if not _NAME.match(name) or name == "time":
            raise ValueError(f"bad gauge name {name!r}: use [A-Za-z0-9_][A-Za-z0-9_.+-]*, not 'time'")
        if name in names[:k]:
            raise ValueError(f"duplicate gauge name {name!r}")
    return names, [float(x) for _, x in gauges]


class GaugeCSV:
    """Appends samples to ``path``; a new file (``append=False``) gets the header first."""

    def __init__(self, path, names, append=False):
        self.names = list(names)
        self._fh = open(path, "a" if append else "w", newline="", encoding="utf-8")
        if not append:
            self._fh.write(",".join(["time"] + self.names) + "\n")
            self._fh.flush()

    def write(self, time, values):
        vals = [float(v) for v in values]
        if len(vals) != len(self.names):
            raise ValueError(f"write_gauges: expected {len(self.names)} values "
                             f"({', '.join(self.names)}), got {len(vals)}")
        self._fh.write(",".join(repr(v) for v in [float(time)] + vals) + "\n")
        self._fh.flush()

    def close(self):
        self._fh.close()


def _lines(path):
    """Header, body lines and their values, up to a torn or bad line (a killed run's last)."""
    with open(path, newline="", encoding="utf-8") as fh:
        lines = fh.read().split("\n")[:-1]    # the piece after the last newline: "" or torn
    header, body, rows = (lines or [None])[0], [], []
    width = header.count(",") + 1 if header else 0
    for ln in lines[1:]:
        try:
            row = [float(v) for v in ln.split(",")]
        except ValueError:
            break
        if len(row) != width:
            break
        body.append(ln)
        rows.append(row)
    return header, body, np.array(rows, dtype=np.float64).reshape(len(rows), width)


def read_gauges(path):
    """The gauge series of a run: ``{"time": t, <gauge>: values, ...}`` in column order, float64.

    ``path``: the ``<name>_gauges.csv`` file, or anything naming the run (its directory, XDMF or
    a frame file). A torn last line (a killed run) is skipped.
    """
    p = os.fspath(path)
    if not p.endswith(".csv"):
        p = layout.csv_path(*layout.locate(p)[:2])
    header, _, rows = _lines(p)
    if header is None:
        raise ValueError(f"{p}: empty, not a gauge CSV")
    return {h: rows[:, j].copy() for j, h in enumerate(header.split(","))}


def cut_after(path, names, t_last):
    """Keep the header and the samples up to ``t_last`` (gauge times increase), at once.

    A missing file starts afresh, warned; a header not ``time,<names>`` is a ValueError.
    """
    want = ",".join(["time"] + list(names))
    try:
        header, body, rows = _lines(path)
    except FileNotFoundError:
        warnings.warn(f"{path}: missing; the gauge series starts again at t = {t_last:g} s")
        header, body, rows = want, [], np.zeros((0, 1))
    if header != want:
        raise ValueError(f"{path}: header {header!r} is not that of the run's gauges {want!r}")
    keep = next((k for k, t in enumerate(rows[:, 0]) if not t <= t_last), len(body))
    layout.replace_text(path, "".join(ln + "\n" for ln in [header] + body[:keep]))
