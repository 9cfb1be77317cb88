"""Run output: one HDF5 file per frame, the XDMF index over them and the gauge CSV.

Layout: :mod:`sph2mpi.io.layout`. A frame file stands alone: datasets ``/position`` (N, 2), the
other fields (bools as int8 with attribute ``bool=1``) and ``/polyvertex`` (0..N-1, the XDMF
connectivity); attributes ``time``, ``step``, ``n``, the frame attributes (named in
``frame_attrs``), ``case`` (the case text), ``sph2mpi_version``, ``created``, the run's attributes
and ``gauge_names`` / ``gauge_x``.

Crash safety: a frame file is written as ``frames/.<name>_000123.h5.tmp``, closed, fsynced and
renamed with ``os.replace`` (atomic): under its final name a frame file is complete or absent, at
any kill. The XDMF is rewritten after that rename (:mod:`sph2mpi.io.xdmf`), so it lists existing
frame files only. A restart (:meth:`RunWriter.resume`) removes tmp leftovers, rebuilds the XDMF
from the frame files and cuts the gauge CSV back to the last frame (:mod:`sph2mpi.io.gauges_csv`).
"""

import contextlib
import os
import re
from datetime import datetime, timezone

import h5py
import numpy as np

import sph2mpi
from sph2mpi.io import layout, xdmf
from sph2mpi.io.gauges_csv import GaugeCSV, check_gauges, cut_after, read_gauges

__all__ = ["RunWriter", "read_frames", "frame_files", "read_gauges", "locate"]

locate = layout.locate
_FIELD_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_RESERVED_FIELDS = {"time", "step", "attrs", "polyvertex"}
_PER_FRAME = {"time", "step", "n", "frame_attrs", "created"}       # the rest: the run's
_RESERVED_ATTRS = _PER_FRAME | {"case", "sph2mpi_version", "gauge_names", "gauge_x"}
_ATTR_BYTES_MAX = 64000                 # an HDF5 attribute message is at most 64 KiB


class RunWriter(contextlib.AbstractContextManager):
    """Writes a run's frame files, XDMF index and gauge CSV (a context manager, or :meth:`close`).

    ``directory`` (created if needed) and ``name``: where; a new writer replaces an existing run
    of that name, :meth:`resume` continues one. ``case_text``: the case YAML, stored verbatim in
    every frame file. ``attrs``: run attributes stored in every frame file (str, int, float, bool,
    numeric or str arrays). ``gauges``: ``(name, x)`` pairs, the CSV columns. ``compression``:
    None (default, fastest), "gzip" (level ``compression_opts``, default 1) or "lzf", with the
    shuffle filter. ``fsync`` (default True): each frame file reaches the disk before it gets its
    final name, so that after a power loss too a frame file there is complete (a kill needs none).

    Attributes: ``n_frames`` (the next frame's index: the last frame's + 1), ``time_of_last_frame``
    (None before the first), ``gauge_names``, ``gauge_x``, ``removed_frames`` (by :meth:`resume`).
    """

    def __init__(self, directory, name, case_text, attrs=None, gauges=(), compression=None,
                 compression_opts=None, fsync=True):
        self._setup(directory, name, fsync)
        self._dset_kw = _dataset_options(compression, compression_opts)
        self.gauge_names, self.gauge_x = check_gauges(gauges)
        self._run_attrs = {"case": case_text, "sph2mpi_version": sph2mpi.__version__,
                           **_check_attrs(attrs, _RESERVED_ATTRS, "attribute")}
        if self.gauge_names:
            self._run_attrs.update(gauge_names=np.array(self.gauge_names, dtype=h5py.string_dtype()),
                                   gauge_x=np.array(self.gauge_x, dtype=np.float64))
        os.makedirs(os.path.join(self.directory, layout.FRAMES), exist_ok=True)
        self._start(layout.frames_of(self.directory, self.name))

    @classmethod
    def resume(cls, directory, name, last=None, fsync=True):
        """Continue run ``name`` in ``directory`` after its frame ``last`` (default: its last one).

        Run attributes, gauges and compression come from that frame file; the later frame files
        go and the gauge CSV is cut back to its time (:meth:`_start`). A resume killed at any
        point can be run again. ValueError naming the path: no frame file (``last``), not a frame
        file, a CSV header other than the gauges'.
        """
        self = cls.__new__(cls)
        self._setup(directory, name, fsync)
        found = layout.frames_of(self.directory, self.name)
        kept = [(i, p) for i, p in found if last is None or i <= last]
        if not kept or (last is not None and kept[-1][0] != last):
            what = "no frame file" if last is None else f"no frame {last}"
            raise ValueError(f"{os.path.join(self.directory, layout.FRAMES)}: {what} of run "
                             f"{self.name!r} to restart from")
        for i, path in kept:
            with _open(path) as f:
                self._grids.append(xdmf.grid(self.name, i, f))
        with _open(path) as f:                                 # the last one kept
            a, d = f.attrs, f["position"]
            skip = _PER_FRAME | set(_names(a))
            self._run_attrs = {k: _text_array(a[k]) for k in a if k not in skip}
            self.gauge_names = _names(a, "gauge_names")
            self.gauge_x = [float(x) for x in a.get("gauge_x", [])]
            self._dset_kw = _dataset_options(d.compression, d.compression_opts)
            self.time_of_last_frame, self.n_frames = float(a["time"]), i + 1
        self.removed_frames = [i for i, _ in found[len(kept):]]
        self._start(found[len(kept):], cut=True)
        return self

    def _setup(self, directory, name, fsync):
        name = str(name)
        if not name or os.sep in name or (os.altsep and os.altsep in name) or name[0] == ".":
            raise ValueError(f"run name must be a plain file name, got {name!r}")
        self.directory, self.name, self._fsync = os.fspath(directory), name, bool(fsync)
        self.xdmf_path = layout.xdmf_path(self.directory, name)
        self.csv_path = layout.csv_path(self.directory, name)
        self.n_frames, self.time_of_last_frame = 0, None
        self.removed_frames, self._grids, self._closed = [], [], False

    def _start(self, drop, cut=False):
        """In this order: write the XDMF of the frames kept, remove the frame files ``drop``
        (the highest first) and tmp leftovers, ``cut`` the CSV after the last frame, open it."""
        xdmf.write(self.xdmf_path, self.name, self._grids)   # it never lists a frame about to go
        gone = drop[::-1] + layout.frames_of(self.directory, self.name, tmp=True)
        for path in [p for _, p in gone] + [self.xdmf_path + ".tmp", self.csv_path + ".tmp"]:
            with contextlib.suppress(FileNotFoundError):
                os.remove(path)
        if cut:
            cut_after(self.csv_path, self.gauge_names, self.time_of_last_frame)
        self._csv = GaugeCSV(self.csv_path, self.gauge_names, append=cut)

    def write_frame(self, time, step, fields, attrs=None):
        """Write one frame file, then the XDMF; returns the frame's index.

        ``fields``: arrays with first axis N (numbers or bools), ``position`` (N, 2) float among
        them, none named ``time``, ``step``, ``attrs`` or ``polyvertex``. ``attrs``: the frame's
        ``"attrs"`` when read back: str, numbers or numeric arrays of at most 64000 bytes, under
        no reserved or run attribute's name. Bad input is a ValueError naming it, before anything
        is written; if writing fails, the tmp file is removed and the writer stays usable.
        """
        self._check_open()
        arrays, n = _check_fields(fields)
        extra = _check_attrs(attrs, _RESERVED_ATTRS | set(self._run_attrs), "frame attribute",
                             text_arrays=False)
        index = self.n_frames
        path, tmp = (layout.frame_path(self.directory, self.name, index, t) for t in (False, True))
        created = datetime.now(timezone.utc).astimezone().isoformat(timespec="seconds")
        try:
            with h5py.File(tmp, "w") as f:
                f.attrs.update({"time": float(time), "step": np.int64(step), "n": np.int64(n),
                                **extra, "frame_attrs": np.array(list(extra), h5py.string_dtype()),
                                **self._run_attrs, "created": created})
                for key, arr in arrays.items():
                    data = arr.astype(np.int8) if arr.dtype == bool else arr
                    d = f.create_dataset(key, data=data, **(self._dset_kw if arr.size else {}))
                    if data is not arr:
                        d.attrs["bool"] = np.int8(1)
                f.create_dataset("polyvertex", data=np.arange(n, dtype=np.int32))
                grid = xdmf.grid(self.name, index, f)
            if self._fsync:
                with open(tmp, "rb") as fh:
                    os.fsync(fh.fileno())
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.remove(tmp)
            raise
        self.n_frames, self.time_of_last_frame = index + 1, float(time)
        self._grids.append(grid)
        xdmf.write(self.xdmf_path, self.name, self._grids)
        return index

    def write_gauges(self, time, values):
        """Record one gauge sample (one value per gauge, nan allowed): one CSV line, flushed."""
        self._check_open()
        self._csv.write(time, values)

    def close(self):
        """Close the gauge CSV. Idempotent."""
        self._csv.close()
        self._closed = True

    def __exit__(self, *exc):
        self.close()

    def _check_open(self):
        if self._closed:
            raise ValueError(f"RunWriter {self.name!r} is closed")


def frame_files(path):
    """The frame files of the run ``path`` names (its directory or XDMF), in index order; a frame
    file names itself alone. FileNotFoundError naming ``path`` if there is none."""
    directory, name, index = layout.locate(path)
    if index is not None:
        return [os.fspath(path)]
    files = [p for _, p in layout.frames_of(directory, name)]
    if not files:
        raise FileNotFoundError(f"{os.fspath(path)}: no frame files of run {name!r} "
                                f"({layout.frame_path(directory, name, 0)}, ...)")
    return files


def read_frames(path, last=False):
    """The frames of the run ``path`` names (:func:`frame_files`), or (``last``) its last one:
    ``[{"time", "step", "attrs", <field>: ndarray}, ...]``, bools as bool, ``"attrs"`` the frame
    attributes (numpy scalars as Python scalars). FileNotFoundError naming the path when there is
    no such path or no frame file; ValueError for a path that names no run or a file that is not
    a sph2mpi frame file."""
    files = frame_files(path)
    return [_read_frame(p) for p in (files[-1:] if last else files)]


def _read_frame(path):
    with _open(path) as f:
        a = f.attrs
        frame = {"time": float(a["time"]), "step": int(a["step"]),
                 "attrs": {k: a[k].item() if isinstance(a[k], np.generic) else a[k]
                           for k in _names(a)}}
        for fname, d in f.items():
            if fname != "polyvertex" and isinstance(d, h5py.Dataset):
                arr = d[()]
                frame[fname] = arr.astype(bool) if int(d.attrs.get("bool", 0)) == 1 else arr
    return frame


@contextlib.contextmanager
def _open(path):
    """A frame file open for reading; ValueError naming it if it is not one."""
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"{path}: not an HDF5 file ({exc})") from None
    with f:
        missing = [k for k in ("time", "step", "n", "frame_attrs") if k not in f.attrs]
        if missing or not isinstance(f.get("position"), h5py.Dataset):
            raise ValueError(f"{path}: not a sph2mpi frame file (no {(missing or ['/position'])[0]})")
        yield f


def _text_array(value):
    """An attribute as read (str arrays come back as object arrays), ready to be written again."""
    text = isinstance(value, np.ndarray) and value.dtype == object
    return value.astype(h5py.string_dtype()) if text else value


def _names(attrs, key="frame_attrs"):
    return [v.decode() if isinstance(v, bytes) else str(v) for v in attrs.get(key, [])]


def _check_attrs(attrs, reserved, what, text_arrays=True):
    out = {}
    for key, value in (attrs or {}).items():
        if key in reserved:
            raise ValueError(f"{what} {key!r} is reserved (written by RunWriter)")
        if isinstance(value, (str, bool, int, float)) or (isinstance(value, np.generic)
                                                          and value.dtype.kind in "biufSU"):
            out[key] = value
            continue
        arr = np.asarray(value) if isinstance(value, (list, tuple, np.ndarray)) else None
        if arr is None or arr.dtype.kind not in "biuf" + ("U" if text_arrays else ""):
            raise ValueError(f"{what} {key!r}: unsupported value of type {type(value).__name__}")
        if arr.dtype.kind != "U" and arr.nbytes > _ATTR_BYTES_MAX:
            raise ValueError(f"{what} {key!r}: {arr.nbytes} bytes, more than an HDF5 attribute "
                             f"holds ({_ATTR_BYTES_MAX})")
        out[key] = arr.astype(h5py.string_dtype()) if arr.dtype.kind == "U" else arr
    return out


def _dataset_options(compression, level):
    if compression not in (None, "gzip", "lzf"):
        raise ValueError(f"compression must be None, 'gzip' or 'lzf', got {compression!r}")
    gzip = {"compression_opts": 1 if level is None else int(level)} if compression == "gzip" else {}
    return {"compression": compression, "shuffle": True, **gzip} if compression else {}


def _check_fields(fields):
    """``({name: array}, N)`` of ``fields`` (``position`` first); ValueError naming a bad one."""
    if "position" not in fields:
        raise ValueError(f"fields must contain 'position' (N, 2); got {sorted(fields)}")
    arrays = {k: np.asarray(fields[k]) for k in ["position", *fields]}
    pos = arrays["position"]
    if pos.ndim != 2 or pos.shape[1] != 2 or pos.dtype.name not in ("float32", "float64"):
        raise ValueError(f"field 'position' must be a float32/float64 (N, 2) array, got shape "
                         f"{pos.shape} dtype {pos.dtype}")
    for key, arr in arrays.items():
        if not isinstance(key, str) or not _FIELD_NAME.match(key) or key in _RESERVED_FIELDS:
            raise ValueError(f"bad field name {key!r}: use [A-Za-z_][A-Za-z0-9_]*, not "
                             f"time/step/attrs/polyvertex")
        if arr.ndim < 1 or arr.shape[0] != len(pos):
            raise ValueError(f"field {key!r} has first axis {arr.shape[:1] or '()'} but "
                             f"'position' has N = {len(pos)}")
        if arr.dtype.kind != "b" and arr.dtype.name not in xdmf.NUMBER:
            raise ValueError(f"field {key!r} has unsupported dtype {arr.dtype} "
                             f"(use bool, integers, float32 or float64)")
    return arrays, len(pos)
