"""Run output: one HDF5 file of particle frames, an XDMF index for ParaView, and a gauges CSV.

A run writes three files side by side in one directory::

    <name>.h5          every frame and the gauge time series (h5py)
    <name>.xdmf        XDMF 3 temporal collection over the frames, for ParaView / VisIt
    <name>_gauges.csv  "time,<gauge1>,<gauge2>,..." one line per gauge sample

HDF5 layout::

    /                    attrs: case (YAML text), sph2mpi_version, created (ISO 8601), user attrs
    /frames/000000       attrs: time, step, n (particles), complete (1 once fully written),
                         and the frame attrs given to write_frame (e.g. a restart's schedule)
        position (N, 2)  real x, z           -- any other field with first axis N beside it:
        velocity (N, 2), pressure (N,), kind (N,) int8, id (N,) int64, volume (N,),
        free_surface (N,) stored as int8 with attr bool=1 (read back as bool), analysis_position (N, 2)
    /polyvertex/<N>      int32 0..N-1, the XDMF Polyvertex connectivity, one per distinct N
    /gauges/time         (n_samples,) resizable; attrs names (gauge order)
    /gauges/<name>       (n_samples,) resizable; attrs x (gauge position)

Safety against a killed run (SIGKILL at any moment)
---------------------------------------------------
HDF5 1.10 is not crash-consistent by itself: closing a file writes the changed metadata blocks
(group B-tree, symbol-table node, local heap, dataset headers, superblock) in place and in no
particular order, and reuses freed blocks. Measured with the plain "open, write, close" pattern:
2 of 300 random SIGKILLs during back-to-back frame writes left ``/frames`` unreadable ("bad heap
free list", "addr overflow"). Hence:

* The file is closed between writes, and each write is one session through
  :class:`_CommittingFile`: new bytes (the new frame) go past the old end of file at once;
  writes into the old part are held back and applied after HDF5 has closed, in an order in which
  every intermediate state is a valid file showing the old or the new frame list (see that class).
  The file is created with ``fs_strategy="none"`` so that HDF5 never reuses freed space inside the
  file (no write lands on a block the old state still references; the cost is a few leaked heap
  blocks). Space freed at the end of the file is the exception, see "Restart".
* A frame group gets ``complete=0`` first, its datasets, a flush, then ``complete=1`` in place;
  :func:`read_frames` skips groups without ``complete == 1``.
* Default (earliest) file format on purpose: with ``libver="latest"`` (superblock v3) a killed
  writer leaves the "file open for write" flag set and h5py refuses to open the file until
  ``h5clear -s``. The root group is never modified after creation.
* The XDMF is regenerated after each frame's session, written to ``<name>.xdmf.tmp`` and moved
  over ``<name>.xdmf`` with ``os.replace``: always valid XML, referencing only complete frames.
* Gauge samples go to the CSV at once (one line, flushed); the HDF5 copy is buffered in memory and
  written with the next frame and at :meth:`RunWriter.close`. After a kill the CSV is the complete
  record (all lines but possibly a torn last one); the HDF5 copy stops at the last frame.

Restart
-------
:meth:`RunWriter.resume` continues a run's three files after its last complete frame, the state a
restart starts from (after a SIGKILL, a failure or a clean end). Only the frame being written when
the run stopped can be incomplete, so the complete frames must be ``0 .. k-1``; the next frame
written is ``k``. Gauge samples later than frame ``k-1`` are dropped, because the restarted run
recomputes them: without that they would be there twice. The CSV is rewritten with its header and
the complete lines up to that time, through ``<name>_gauges.csv.tmp`` and ``os.replace``, so it is
never torn. Any CSV lines up to that time that the HDF5 copy lacks go to HDF5 with the next
session. The XDMF is rebuilt from the complete frames' dataset shapes and dtypes (attributes in
name order, as a fresh run writes them) and replaced at once. The root group is not modified.

Deleting the groups from ``k`` on (incomplete ones) and cutting the HDF5 gauge datasets happen at
once, in one *removal session*. No removal shares a session with additions (a failed
:meth:`RunWriter.write_frame` likewise has its group removed in a session of its own before the
next try). There are two reasons. First, ``fs_strategy="none"`` keeps freed space inside the file
from reuse, but space freed at its end is handed back: the end-of-allocation shrinks and the next
new object would overwrite what the old state still links. Second, a deleted link needs the
reverse commit order: the symbol-table node must drop it before the heap frees its name, or every
lookup in ``/frames`` fails. :class:`_CommittingFile` therefore commits a removal session in
reverse order, writes a shrinking superblock last, and truncates the file only after the commit.
Every intermediate state reads as frames ``0 .. k-1``, with the old or the cut gauges, except the
relocated-heap pair described below (measured, see tests/test_output.py). Resuming is idempotent:
a resume killed at any point can simply be run again.

Residual risk (measured, see tests/test_output.py): when a link is added to (or removed from) a
group whose local heap has been relocated, the heap's data block and its prefix must both change
and no order of the two writes is valid; they are written back to back (one gap of about a
microsecond per frame). A
kill inside one multi-page write can also tear it. No fsync: a killed process loses nothing the
kernel holds; power loss is not covered.

XDMF choices
------------
XDMF 3 syntax restricted to what both ParaView readers (legacy "XDMF Reader" = Xdmf2 and the
"Xdmf3 Reader") accept: ``Grid CollectionType="Temporal"`` of ``Uniform`` grids, each with
``<Time Value>``, ``Polyvertex`` topology with an explicit connectivity DataItem (the Xdmf3 reader
builds no default connectivity, so without it there would be points but no cells to render),
``GeometryType="XY"`` from ``position`` (both readers pad z = 0), and one node-centred Attribute
per other field: (N,) Scalar, (N, 2) and (N, 3) Vector, (N, 9) Tensor, other (N, k) Matrix; fields
of higher rank stay in HDF5 only. Vectors keep their 2 components in HDF5 (no 3-component copy):
the Xdmf2 reader turns a 2-component Vector into a 3-vector with z = 0; the Xdmf3 reader loads it
as a 2-component array (colouring by magnitude/X/Y works; for glyph orientation build a 3-vector
with the Calculator). Heavy data is referenced relative to the XDMF (``<name>.h5:/frames/...``).
"""

from __future__ import annotations

import csv
import os
import re
import warnings
from datetime import datetime, timezone
from xml.sax.saxutils import escape, quoteattr

import h5py
import numpy as np

import sph2mpi

__all__ = ["RunWriter", "read_frames", "read_gauges"]

_FIELD_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_GAUGE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+\-]*$")
_RESERVED_FIELDS = {"time", "step", "attrs"}
_RESERVED_ATTRS = {"case", "sph2mpi_version", "created"}
_FRAME_ATTRS = {"complete", "time", "step", "n"}   # written by write_frame itself
_ATTR_BYTES_MAX = 64000                 # an HDF5 attribute message is at most 64 KiB
_GAUGE_CHUNK = 4096
_GAUGE_BUFFER_MAX = 100_000          # rows kept in memory before an extra HDF5 session

# numpy dtype -> (XDMF NumberType, Precision), understood by Xdmf2 and Xdmf3
_XDMF_NUMBER = {
    "int8": ("Char", 1), "uint8": ("UChar", 1),
    "int16": ("Int", 2), "int32": ("Int", 4), "int64": ("Int", 8),
    "uint16": ("UInt", 2), "uint32": ("UInt", 4), "uint64": ("UInt", 8),
    "float32": ("Float", 4), "float64": ("Float", 8),
}


class RunWriter:
    """One HDF5 file per run (h5py) + an XDMF file beside it + a gauges CSV.

    Parameters
    ----------
    directory : str or os.PathLike
        Output directory, created if needed.
    name : str
        Run name; files are ``<name>.h5``, ``<name>.xdmf`` and ``<name>_gauges.csv``. Existing
        files of that name are replaced (a new run starts fresh).
    case_text : str
        The case file (YAML) text, stored verbatim as root attribute ``case``.
    attrs : dict, optional
        Extra root attributes: str, int, float, bool or numeric/str numpy arrays.
    gauges : sequence of (str, float) pairs, optional
        Gauge names and positions x. Names match ``[A-Za-z0-9_][A-Za-z0-9_.+-]*``, are unique
        and not ``time``.
    compression : {None, "gzip", "lzf"}, optional
        Compression of frame datasets (default None: fastest). "gzip" uses ``compression_opts``
        as level (default 1); either way the byte-shuffle filter is added.
    compression_opts : int, optional
        gzip level.

    Attributes
    ----------
    n_frames : int
        Complete frames in the file; the next frame's index.
    time_of_last_frame : float or None
        Time of the last complete frame (None before the first).
    gauge_names : list of str
        Gauge names, in column order.

    Notes
    -----
    Use as a context manager or call :meth:`close`. Not thread-safe; one writer per file.
    :meth:`resume` opens an existing run's files instead of replacing them.
    """

    def __init__(self, directory, name, case_text, attrs=None, gauges=(),
                 compression=None, compression_opts=None):
        if not isinstance(case_text, str):
            raise ValueError(f"case_text must be str, got {type(case_text).__name__}")
        self._setup(directory, name, compression, compression_opts)
        self.gauge_names, self.gauge_x = _check_gauges(gauges)
        root_attrs = _check_attrs(attrs)

        os.makedirs(self.directory, exist_ok=True)
        # Empty the XDMF first: at no moment may it reference frames the new HDF5 lacks.
        self._write_xdmf()
        tmp = self.h5_path + ".tmp"
        with h5py.File(tmp, "w", fs_strategy="none") as f:
            f.attrs["case"] = case_text
            f.attrs["sph2mpi_version"] = sph2mpi.__version__
            f.attrs["created"] = datetime.now(timezone.utc).astimezone().isoformat(timespec="seconds")
            for key, value in root_attrs.items():
                f.attrs[key] = value
            f.create_group("frames")
            f.create_group("polyvertex")
            g = f.create_group("gauges")
            g.attrs["names"] = np.array(self.gauge_names, dtype=h5py.string_dtype())
            for gname, x in zip(["time"] + self.gauge_names, [None] + self.gauge_x):
                d = g.create_dataset(gname, shape=(0,), maxshape=(None,), dtype="f8",
                                     chunks=(_GAUGE_CHUNK,))
                if x is not None:
                    d.attrs["x"] = x
            self._object_headers = _gauge_headers(g)
        os.replace(tmp, self.h5_path)
        self._csv = open(self.csv_path, "w", newline="", encoding="utf-8")
        self._csv.write(",".join(["time"] + self.gauge_names) + "\n")
        self._csv.flush()

    @classmethod
    def resume(cls, directory, name):
        """Continue an existing run's files after its last complete frame (a restart).

        Parameters
        ----------
        directory : str or os.PathLike
            The directory holding ``<name>.h5``, ``<name>.xdmf`` and ``<name>_gauges.csv``.
        name : str
            The run name.

        Returns
        -------
        RunWriter
            Open for writing after the last complete frame: :attr:`n_frames` is the number of
            complete frames (the next frame gets that index), :attr:`time_of_last_frame` the last
            one's time. Gauge names and positions come from the file; frame datasets are
            compressed as the last complete frame's are.

        Raises
        ------
        ValueError
            The HDF5 file is missing, is not a run file, holds no complete frame, or its complete
            frames are not ``000000`` .. ``k-1``; the message names the path and the problem.

        Notes
        -----
        Gauge samples later than the last complete frame are dropped, from the CSV (rewritten
        through a temporary file) and from the HDF5 copy; CSV lines up to it that HDF5 lacks are
        added with the next session. Frame groups from index :attr:`n_frames` on (incomplete)
        are deleted. The HDF5 changes are made at once, in one removal session; the XDMF is
        rewritten at once; the root group is not modified. A CSV that is missing or does not
        match the HDF5 rows is rebuilt from them, with a warning. See "Restart" in the module
        docstring.
        """
        self = cls.__new__(cls)
        self._setup(directory, name, None, None)
        path = self.h5_path
        if not os.path.isfile(path):
            raise ValueError(f"{path}: no such run file")
        try:
            f = h5py.File(path, "r")
        except OSError as exc:
            raise ValueError(f"{path}: not an HDF5 file ({exc})") from None
        with f:
            for gname in ("frames", "polyvertex", "gauges"):
                if not isinstance(f.get(gname), h5py.Group):
                    raise ValueError(f"{path}: not a sph2mpi run file (no /{gname} group)")
            g = f["gauges"]
            if "names" not in g.attrs:
                raise ValueError(f"{path}: not a sph2mpi run file (no /gauges attribute names)")
            self.gauge_names = [_text(v) for v in g.attrs["names"]]
            columns = ["time"] + self.gauge_names
            for gname in columns:
                if not isinstance(g.get(gname), h5py.Dataset):
                    raise ValueError(f"{path}: not a sph2mpi run file (no /gauges/{gname})")
            self.gauge_x = [np.asarray(g[k].attrs.get("x", np.nan), dtype=np.float64)
                            for k in self.gauge_names]
            self._object_headers = _gauge_headers(g)

            frames = f["frames"]
            names = sorted({k for k in frames.keys() if k.isdigit()}, key=int)
            complete = [int(k) for k in names if _is_complete(frames, k)]
            k = len(complete)
            if k == 0:
                raise ValueError(f"{path}: no complete frame to restart from")
            if complete != list(range(k)):
                gaps = sorted(set(range(complete[-1] + 1)) - set(complete))
                raise ValueError(f"{path}: the complete frames are not 000000..{k - 1:06d} "
                                 f"(frame {gaps[0]:06d} is missing or incomplete)")
            self.n_frames = k
            stale = [n for n in names if int(n) >= k]
            for i in range(k):
                fr = frames[f"{i:06d}"]
                # h5py datasets carry shape, dtype and ndim: all the XDMF text needs
                sets = {fname: (d, False) for fname, d in fr.items() if isinstance(d, h5py.Dataset)}
                self._grids.append(self._grid_xml(i, float(fr.attrs["time"]), int(fr.attrs["n"]), sets))
            last = frames[f"{k - 1:06d}"]
            self.time_of_last_frame = float(last.attrs["time"])
            for d in last.values():
                if isinstance(d, h5py.Dataset) and d.compression is not None:
                    self._dset_kw = _dataset_options(d.compression, d.compression_opts)
                    break

            # the HDF5 rows up to the last frame: a kill inside a session can leave one batch more
            # (in some datasets), a clean close the rows after the last frame
            m = min(g[c].shape[0] for c in columns)
            keep = _rows_upto(g["time"][:m], self.time_of_last_frame)
            h5_rows = np.column_stack([g[c][:keep] for c in columns]).reshape(keep, len(columns))
            self._gauge_rows = keep
            cut = any(g[c].shape[0] != keep for c in columns)
        if stale or cut:
            self._remove(stale)

        header = ",".join(columns)
        lines, rows = _csv_rows_upto(self.csv_path, header, self.time_of_last_frame)
        if rows is None or len(rows) < keep or not np.array_equal(rows[:keep], h5_rows,
                                                                    equal_nan=True):
            warnings.warn(f"{self.csv_path}: missing or not matching {path}; rewritten from the "
                          f"HDF5 gauge rows")
            lines = [",".join(repr(float(v)) for v in row) for row in h5_rows]
        else:
            # CSV lines written before the kill that the HDF5 copy lacks: into HDF5 next session
            self._gauge_buffer = [tuple(float(v) for v in row) for row in rows[keep:]]
        tmp = self.csv_path + ".tmp"
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            fh.write("".join(ln + "\n" for ln in [header] + lines))
        os.replace(tmp, self.csv_path)
        self._csv = open(self.csv_path, "a", newline="", encoding="utf-8")
        self._write_xdmf()
        return self

    def _setup(self, directory, name, compression, compression_opts):
        """Paths and empty state, shared by :meth:`__init__` and :meth:`resume`."""
        name = str(name)
        if not name or os.sep in name or (os.altsep and os.altsep in name) or name in (".", ".."):
            raise ValueError(f"run name must be a plain file name, got {name!r}")
        self.directory = os.fspath(directory)
        self.name = name
        self.h5_path = os.path.join(self.directory, name + ".h5")
        self.xdmf_path = os.path.join(self.directory, name + ".xdmf")
        self.csv_path = os.path.join(self.directory, name + "_gauges.csv")
        self._h5_ref = name + ".h5"        # relative to the XDMF
        self._dset_kw = _dataset_options(compression, compression_opts)

        self.n_frames = 0
        self.time_of_last_frame = None     # float once a frame is written or resumed
        self._grids = []                   # XDMF <Grid> text of each complete frame
        self._stale_frames = []            # a group a failed write_frame may have left
        self._gauge_buffer = []            # rows (time, v1, v2, ...) not yet in HDF5
        self._gauge_rows = 0               # rows already in HDF5
        self._closed = False
        self._csv = None

    # ------------------------------------------------------------------ public API

    def write_frame(self, time, step, fields, attrs=None):
        """Write one frame of particle fields and update the XDMF.

        Parameters
        ----------
        time : float
            Simulation time of the frame.
        step : int
            Time-step number.
        fields : dict of str -> numpy.ndarray
            Arrays with first axis N (the same for all), real numbers, integers or bools.
            Must contain ``position`` of shape (N, 2) (real x, z). Bool arrays are stored as int8.
            Not named ``time``, ``step`` or ``attrs``.
        attrs : dict, optional
            Extra attributes of the frame group (read back as the frame's ``"attrs"``): str, int,
            float, bool or numeric numpy arrays (at most 64000 bytes each). Not ``complete``,
            ``time``, ``step`` or ``n``. Written before the frame is marked complete.

        Returns
        -------
        int
            The frame index (0, 1, ...); the group is ``/frames/<index:06d>``.

        Raises
        ------
        ValueError
            Missing or malformed ``position``, a field with a different N, a bad name or dtype;
            a bad, reserved or too large frame attribute (the message names it).
        """
        self._check_open()
        arrays, n = _check_fields(fields)
        extra = _check_attrs(attrs, _FRAME_ATTRS, "frame attribute", text_arrays=False)
        index = self.n_frames
        gname = f"{index:06d}"
        if self._stale_frames:             # never delete in an adding session (see _remove)
            self._remove(self._stale_frames)
            self._stale_frames = []
        try:
            with self._session() as f:
                g = f["frames"].create_group(gname)
                g.attrs["complete"] = np.int8(0)
                g.attrs["time"] = float(time)
                g.attrs["step"] = np.int64(step)
                g.attrs["n"] = np.int64(n)
                for key, value in extra.items():
                    g.attrs[key] = value
                for fname, (arr, was_bool) in arrays.items():
                    kw = self._dset_kw if arr.size else {}
                    d = g.create_dataset(fname, data=arr, **kw)
                    if was_bool:
                        d.attrs["bool"] = np.int8(1)
                vname = str(n)
                if vname not in f["polyvertex"]:
                    f["polyvertex"].create_dataset(vname, data=np.arange(n, dtype=np.int32))
                self._flush_gauges_into(f)
                f.flush()                  # the frame is complete but for its flag
                g.attrs.modify("complete", np.int8(1))
        except BaseException:
            self._stale_frames = [gname]   # the session commits what it got: an incomplete group
            raise
        self._gauges_flushed()
        self.n_frames += 1
        self.time_of_last_frame = float(time)
        self._grids.append(self._grid_xml(index, float(time), n, arrays))
        self._write_xdmf()
        return index

    def write_gauges(self, time, values):
        """Record one gauge sample.

        Parameters
        ----------
        time : float
            Simulation time.
        values : sequence of float
            One value per gauge, in the order given at construction; nan is allowed.

        Notes
        -----
        The CSV line is written and flushed immediately; the HDF5 row is buffered and written with
        the next frame (or at :meth:`close`).
        """
        self._check_open()
        vals = [float(v) for v in values]
        if len(vals) != len(self.gauge_names):
            raise ValueError(f"write_gauges: expected {len(self.gauge_names)} values "
                             f"({', '.join(self.gauge_names)}), got {len(vals)}")
        row = (float(time), *vals)
        self._csv.write(",".join(repr(v) for v in row) + "\n")
        self._csv.flush()
        self._gauge_buffer.append(row)
        if len(self._gauge_buffer) >= _GAUGE_BUFFER_MAX:
            self._flush_gauges()

    def close(self):
        """Write buffered gauge rows to HDF5 and close the CSV. Idempotent."""
        if self._closed:
            return
        try:
            if self._gauge_buffer:
                self._flush_gauges()
        finally:
            self._closed = True
            if self._csv is not None:
                self._csv.close()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()
        return False

    # ------------------------------------------------------------------ internals

    def _session(self, removal=False):
        """Open the HDF5 file for one crash-consistent write session (see _CommittingFile)."""
        return _Session(self.h5_path, self._object_headers, removal)

    def _remove(self, names):
        """Delete frame groups ``names`` and cut the gauge datasets to ``_gauge_rows``, in one
        removal session (commit order reversed, see :class:`_CommittingFile`).

        Never mixed with additions: a deleted object at the end of the file gives its space back
        (``fs_strategy="none"`` keeps only space inside the file from reuse), so new objects would
        overwrite what the old state still links, and the heap freeing a link name must be
        written after the symbol-table node that drops it, the reverse of an addition.
        """
        with self._session(removal=True) as f:
            frames = f["frames"]
            for name in names:
                if name in frames:
                    del frames[name]
            g = f["gauges"]
            for gname in ["time"] + self.gauge_names:
                if g[gname].shape[0] > self._gauge_rows:
                    g[gname].resize((self._gauge_rows,))

    def _check_open(self):
        if self._closed:
            raise ValueError(f"RunWriter {self.name!r} is closed")

    def _flush_gauges(self):
        with self._session() as f:
            self._flush_gauges_into(f)
        self._gauges_flushed()

    def _flush_gauges_into(self, f):
        if not self._gauge_buffer:
            return
        rows = np.asarray(self._gauge_buffer, dtype=np.float64).reshape(len(self._gauge_buffer),
                                                                         1 + len(self.gauge_names))
        start, stop = self._gauge_rows, self._gauge_rows + rows.shape[0]
        g = f["gauges"]
        for j, gname in enumerate(["time"] + self.gauge_names):
            d = g[gname]
            d.resize((stop,))              # absolute size: a retried flush does not duplicate
            d[start:stop] = rows[:, j]

    def _gauges_flushed(self):
        self._gauge_rows += len(self._gauge_buffer)
        self._gauge_buffer = []

    def _data_item(self, shape, dtype, path):
        ntype, prec = _XDMF_NUMBER[np.dtype(dtype).name]
        dims = " ".join(str(s) for s in shape)
        return (f'<DataItem Dimensions="{dims}" NumberType="{ntype}" Precision="{prec}" '
                f'Format="HDF">{escape(self._h5_ref)}:{path}</DataItem>')

    def _grid_xml(self, index, time, n, arrays):
        fr = f"/frames/{index:06d}"
        lines = [
            f'    <Grid Name="frame_{index:06d}" GridType="Uniform">',
            f'      <Time Value="{time!r}"/>',
            f'      <Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1">',
            f'        {self._data_item((n,), np.int32, f"/polyvertex/{n}")}',
            '      </Topology>',
            '      <Geometry GeometryType="XY">',
            f'        {self._data_item(arrays["position"][0].shape, arrays["position"][0].dtype, fr + "/position")}',
            '      </Geometry>',
        ]
        for fname in sorted(arrays):       # name order, as a resume reads them back
            arr = arrays[fname][0]
            if fname == "position" or arr.ndim > 2:
                continue
            kind = _attribute_type(arr)
            lines += [
                f'      <Attribute Name={quoteattr(fname)} AttributeType="{kind}" Center="Node">',
                f'        {self._data_item(arr.shape, arr.dtype, f"{fr}/{fname}")}',
                '      </Attribute>',
            ]
        lines.append('    </Grid>')
        return "\n".join(lines) + "\n"

    def _write_xdmf(self):
        text = ('<?xml version="1.0" encoding="utf-8"?>\n'
                '<Xdmf Version="3.0">\n'
                '  <Domain>\n'
                f'   <Grid Name={quoteattr(self.name)} GridType="Collection" CollectionType="Temporal">\n'
                + "".join(self._grids)
                + '   </Grid>\n'
                '  </Domain>\n'
                '</Xdmf>\n')
        tmp = self.xdmf_path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, self.xdmf_path)


class _Session:
    """``with _Session(path, headers[, removal]) as f:`` an h5py File whose writes commit in a
    safe order (``removal``: a session that only deletes and shrinks, see _CommittingFile)."""

    def __init__(self, path, object_headers, removal=False):
        self._raw = _CommittingFile(path, object_headers, removal)
        try:
            self._file = h5py.File(self._raw, "a")
        except BaseException:
            self._raw.close()
            raise

    def __enter__(self):
        return self._file

    def __exit__(self, exc_type, exc, tb):
        try:
            self._file.close()             # HDF5 flushes everything into the file object
        except BaseException:
            self._raw.close()              # held writes dropped: the old state stays intact
            raise
        self._raw.commit()
        return False


class _CommittingFile:
    """File object for h5py's ``fileobj`` driver that makes one HDF5 session crash-consistent.

    Bytes past the file's size at open (new objects, frame data) are written through at once:
    the old metadata does not reference them. Writes into the old part (superblock, B-tree
    nodes, symbol-table nodes, local heaps, dataset headers being updated in place) are held
    in memory (reads see them) until :meth:`commit`, which applies them in dependency order, so
    that a kill between any two of those writes leaves a file that opens and shows either the
    old or the new frame list:

    0. superblock (new end-of-allocation first, so the new objects are inside the file; last
       when it shrinks the end-of-allocation, see below);
    1. anything unrecognised (raw gauge chunks);
    2. chunk-index B-tree nodes; 3. gauge dataset headers (new extent last);
    4. local heap (the new link name): its data block, then its prefix (one write if contiguous);
    5. group B-tree nodes, parents before children (a split shows an entry twice, never zero);
    6. symbol-table nodes (the new entry).

    Together with ``fs_strategy="none"`` (freed space is never reused, so no write lands on a
    block the old state still uses) every prefix of the commit is a valid file, but one: between
    the writes of a relocated heap's data block and its prefix (back to back, about a microsecond
    per session); a kill inside one multi-page pwrite can also tear it.

    A removal session (``removal=True``: frame groups deleted, gauge datasets shrunk, nothing
    added) commits ranks 6 to 1, the reverse: the symbol-table node drops the link first, while
    the heap still holds its name and the B-tree keys still point at valid names; the heap frees
    the name last (data block before prefix, as the new free-list node is pushed at the head);
    a shrinking gauge header (the shorter extent) comes before its chunk-index and fill writes.
    Space freed at the end of the file is given back even with ``fs_strategy="none"`` (the
    end-of-allocation shrinks): the superblock is written first only when it grows the
    end-of-allocation, else last, and a truncation below the size at open is applied only after
    the commit (the old state still uses those bytes), so that the next session's new objects
    go past the end of file again. Removals must not share a session with additions: the freed
    space at the end would be reused for the new objects while the old state links it.
    """

    def __init__(self, path, object_headers=(), removal=False):
        self._fd = os.open(path, os.O_RDWR)
        self._committed = os.fstat(self._fd).st_size
        self._size = self._committed
        self._pos = 0
        self._held = []                    # disjoint [start, bytearray], sorted by start
        self._oh = set(object_headers)
        self._removal = removal
        self._truncate = None              # a size below _committed, applied after the commit

    def readable(self):
        return True

    def writable(self):
        return True

    def seekable(self):
        return True

    def seek(self, offset, whence=0):
        self._pos = {0: 0, 1: self._pos, 2: self._size}[whence] + offset
        return self._pos

    def tell(self):
        return self._pos

    def read(self, n=-1):
        buf = bytearray(max(self._size - self._pos, 0) if n is None or n < 0 else n)
        return bytes(buf[:self.readinto(buf)])

    def readinto(self, b):
        mv = memoryview(b).cast("B")
        data = os.pread(self._fd, len(mv), self._pos)
        got = len(data)
        mv[:got] = data
        lo, hi = self._pos, self._pos + got
        for start, buf in self._held:
            a, z = max(start, lo), min(start + len(buf), hi)
            if a < z:
                mv[a - lo:z - lo] = buf[a - start:z - start]
        self._pos += got
        return got

    def write(self, b):
        mv = memoryview(b).cast("B")
        n, pos = len(mv), self._pos
        split = min(max(self._committed - pos, 0), n)
        if split:
            self._hold(pos, mv[:split])
        off = split
        while off < n:
            off += os.pwrite(self._fd, mv[off:], pos + off)
        if self._truncate is not None and pos + n > self._truncate:
            self._truncate = None
        self._pos = pos + n
        self._size = max(self._size, self._pos)
        return n

    def truncate(self, size=None):
        size = self._pos if size is None else size
        if size >= self._committed:
            os.ftruncate(self._fd, size)
            self._truncate = None
        else:                              # never cut into the committed part before the commit
            self._truncate = size
        self._size = size
        return size

    def flush(self):
        pass

    def _hold(self, pos, data):
        """Keep ``data`` for offset ``pos``; overlapping held writes merge, the newest bytes win."""
        end = pos + len(data)
        over = [seg for seg in self._held if seg[0] < end and seg[0] + len(seg[1]) > pos]
        lo = min([pos] + [s for s, _ in over])
        hi = max([end] + [s + len(buf) for s, buf in over])
        merged = bytearray(hi - lo)
        for s, buf in over:
            merged[s - lo:s - lo + len(buf)] = buf
        merged[pos - lo:end - lo] = data
        keep = [seg for seg in self._held if all(seg is not o for o in over)]
        self._held = sorted(keep + [[lo, merged]], key=lambda seg: seg[0])

    def _ordered(self):
        held = {start: buf for start, buf in self._held}
        heap_data = set()
        for start in list(held):
            buf = held.get(start)
            if buf is not None and buf[:4] == b"HEAP" and len(buf) == 32:
                data_addr = int.from_bytes(buf[24:32], "little")
                if data_addr == start + 32 and data_addr in held:
                    held[start] = buf + held.pop(data_addr)   # contiguous: one write
                elif data_addr in held:
                    heap_data.add(data_addr)                  # separate: just before its prefix

        def rank(item):
            start, buf = item
            if start == 0:
                new, old = _superblock_eoa(buf), _superblock_eoa(os.pread(self._fd, 48, 0))
                shrinks = new is not None and old is not None and new < old
                return (7, 0) if shrinks else (0, 0)
            r = base_rank(start, buf)
            return (7 - r[0], r[1]) if self._removal else r

        def base_rank(start, buf):
            sig = bytes(buf[:4])
            if sig == b"TREE" and len(buf) > 5:
                return (2, -buf[5]) if buf[4] == 1 else (5, -buf[5])
            if start in self._oh:
                return (3, 0)
            if start in heap_data:
                return (4, -1)
            if sig == b"HEAP":
                return (4, 0)
            if sig == b"SNOD":
                return (6, 0)
            return (1, 0)

        return sorted(held.items(), key=rank)   # stable: write order within a rank

    def commit(self):
        """Apply the held writes in dependency order, then a pending truncation, and close."""
        try:
            for start, buf in self._ordered():
                _pwrite_all(self._fd, buf, start)
            if self._truncate is not None:
                os.ftruncate(self._fd, self._truncate)
        finally:
            self.close()

    def close(self):
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def _superblock_eoa(buf):
    """End-of-file (allocation) address in a superblock with 8-byte addresses, else None.

    Version 0 holds it at bytes 40..48; versions 2 and 3 (``fs_strategy`` needs 2) at 28..36.
    """
    if len(buf) < 48 or bytes(buf[:8]) != b"\x89HDF\r\n\x1a\n":
        return None
    if buf[8] == 0 and buf[13] == 8:
        return int.from_bytes(buf[40:48], "little")
    if buf[8] in (2, 3) and buf[9] == 8:
        return int.from_bytes(buf[28:36], "little")
    return None


def _pwrite_all(fd, buf, pos):
    mv, off = memoryview(buf), 0
    while off < len(mv):
        off += os.pwrite(fd, mv[off:], pos + off)


def read_frames(path, last=False):
    """Read the complete frames of a run file.

    Parameters
    ----------
    path : str or os.PathLike
        The ``<name>.h5`` file.
    last : bool, optional
        Read only the last complete frame (only its datasets are read).

    Returns
    -------
    list of dict
        In frame order, each ``{"time": float, "step": int, "attrs": dict, <field>: ndarray, ...}``;
        fields stored from bool arrays come back as bool; ``"attrs"`` holds the extra frame
        attributes given to :meth:`RunWriter.write_frame` (numpy scalars as Python scalars).
        Frames without ``complete == 1`` (being written when the run was killed) are skipped.
        With ``last=True`` a list of at most one frame.
    """
    out = []
    with h5py.File(path, "r") as f:
        frames = f["frames"]
        # set(): a kill inside a B-tree split can leave a name listed twice, never missing
        names = sorted({k for k in frames.keys() if k.isdigit()}, key=int)
        for k in reversed(names) if last else names:
            try:
                g = frames[k]
                if int(g.attrs.get("complete", 0)) != 1:
                    continue
                frame = {"time": float(g.attrs["time"]), "step": int(g.attrs["step"]),
                         "attrs": {key: v.item() if isinstance(v, np.generic) else v
                                   for key, v in g.attrs.items() if key not in _FRAME_ATTRS}}
                for fname, d in g.items():
                    arr = d[()]
                    if int(d.attrs.get("bool", 0)) == 1:
                        arr = arr.astype(bool)
                    frame[fname] = arr
            except (KeyError, OSError, RuntimeError, ValueError) as exc:   # pragma: no cover
                warnings.warn(f"{os.fspath(path)}: skipping unreadable frame {k}: {exc}")
                continue
            out.append(frame)
            if last:
                break
    return out


def read_gauges(path):
    """Read the gauge time series of a run.

    Parameters
    ----------
    path : str or os.PathLike
        The ``<name>.h5`` file (samples up to the last frame or close), or the
        ``<name>_gauges.csv`` file (every sample; a torn last line is ignored).

    Returns
    -------
    dict of str -> numpy.ndarray
        ``{"time": t, <gauge>: values, ...}`` in gauge order, float64.
    """
    p = os.fspath(path)
    if p.endswith(".csv"):
        return _read_gauges_csv(p)
    with h5py.File(p, "r") as f:
        g = f["gauges"]
        names = [_text(n) for n in g.attrs["names"]]
        # a kill between the gauge datasets' header updates leaves some one batch longer
        m = min(g[k].shape[0] for k in ["time"] + names)
        return {k: np.asarray(g[k][:m], dtype=np.float64) for k in ["time"] + names}


# ---------------------------------------------------------------------- validation helpers

def _read_gauges_csv(path):
    with open(path, newline="", encoding="utf-8") as fh:
        text = fh.read()
    lines = text.split("\n")
    if not text.endswith("\n"):
        lines = lines[:-1]                 # torn last line of a killed run
    rows = list(csv.reader(ln for ln in lines if ln))
    header, body = rows[0], rows[1:]
    data = np.array([[float(v) for v in r] for r in body if len(r) == len(header)],
                    dtype=np.float64).reshape(-1, len(header))
    return {h: data[:, j].copy() for j, h in enumerate(header)}


def _check_gauges(gauges):
    names, xs = [], []
    for item in gauges:
        try:
            gname, x = item
        except (TypeError, ValueError):
            raise ValueError(f"gauges must be (name, x) pairs, got {item!r}") from None
        gname = str(gname)
        if not _GAUGE_NAME.match(gname) or gname == "time":
            raise ValueError(f"bad gauge name {gname!r}: use [A-Za-z0-9_][A-Za-z0-9_.+-]*, not 'time'")
        if gname in names:
            raise ValueError(f"duplicate gauge name {gname!r}")
        names.append(gname)
        xs.append(np.asarray(x, dtype=np.float64))
    return names, xs


def _check_attrs(attrs, reserved=_RESERVED_ATTRS, what="attribute", text_arrays=True):
    out = {}
    for key, value in (attrs or {}).items():
        if not isinstance(key, str) or not key or "/" in key:
            raise ValueError(f"{what} names must be non-empty str without '/', got {key!r}")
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


def _dataset_options(compression, compression_opts):
    """h5py create_dataset keywords of a frame dataset."""
    if compression not in (None, "gzip", "lzf"):
        raise ValueError(f"compression must be None, 'gzip' or 'lzf', got {compression!r}")
    if compression is None:
        return {}
    kw = {"compression": compression, "shuffle": True}
    if compression == "gzip":
        kw["compression_opts"] = 1 if compression_opts is None else int(compression_opts)
    return kw


def _gauge_headers(gauges):
    """Object header addresses of the gauge datasets: rewritten in place when they grow or are
    cut (commit order, rank 3)."""
    return [h5py.h5o.get_info(gauges[k].id).addr for k in gauges]


def _is_complete(frames, name):
    try:
        return int(frames[name].attrs.get("complete", 0)) == 1
    except (KeyError, OSError, RuntimeError, ValueError):
        return False                       # unreadable counts as incomplete


def _rows_upto(times, t_last):
    """Number of leading gauge rows whose time is <= ``t_last`` (gauge times increase)."""
    later = np.flatnonzero(~(np.asarray(times, dtype=np.float64) <= t_last))
    return int(later[0]) if later.size else len(times)


def _csv_rows_upto(path, header, t_last):
    """The gauge CSV's body lines up to ``t_last`` and their values, or ``(None, None)``.

    A torn last line is dropped; so is everything from the first line that does not parse.
    ``(None, None)`` if the file is missing or its header is not ``header``.
    """
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError):
        return None, None
    lines = text.split("\n")
    if not text.endswith("\n"):
        lines = lines[:-1]                 # torn last line of a killed run
    if not lines or lines[0] != header:
        return None, None
    width = header.count(",") + 1
    body, rows = [], []
    for ln in lines[1:]:
        vals = ln.split(",")
        try:
            row = [float(v) for v in vals] if len(vals) == width else None
        except ValueError:
            row = None
        if row is None:
            break
        body.append(ln)
        rows.append(row)
    rows = np.array(rows, dtype=np.float64).reshape(len(rows), width)
    keep = _rows_upto(rows[:, 0], t_last)
    return body[:keep], rows[:keep]


def _text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def _check_fields(fields):
    if not isinstance(fields, dict):
        raise ValueError(f"fields must be a dict of name -> array, got {type(fields).__name__}")
    if "position" not in fields:
        raise ValueError(f"fields must contain 'position' (N, 2); got {sorted(fields)}")
    pos = np.asarray(fields["position"])
    if pos.ndim != 2 or pos.shape[1] != 2 or pos.dtype.name not in ("float32", "float64"):
        raise ValueError(f"field 'position' must be a float32/float64 (N, 2) array, got shape {pos.shape} "
                         f"dtype {pos.dtype}")
    n = pos.shape[0]
    arrays = {"position": (pos, False)}
    for fname, value in fields.items():
        if fname == "position":
            continue
        if not isinstance(fname, str) or not _FIELD_NAME.match(fname) or fname in _RESERVED_FIELDS:
            raise ValueError(f"bad field name {fname!r}: use [A-Za-z_][A-Za-z0-9_]*, not time/step/attrs")
        arr = np.asarray(value)
        if arr.ndim < 1 or arr.shape[0] != n:
            raise ValueError(f"field {fname!r} has first axis {arr.shape[:1] or '()'} but "
                             f"'position' has N = {n}")
        if arr.dtype.kind == "b":
            arrays[fname] = (arr.astype(np.int8), True)
        elif arr.dtype.name in _XDMF_NUMBER:
            arrays[fname] = (arr, False)
        else:
            raise ValueError(f"field {fname!r} has unsupported dtype {arr.dtype} "
                             f"(use bool, integers, float32 or float64)")
    return arrays, n


def _attribute_type(arr):
    if arr.ndim == 1:
        return "Scalar"
    k = arr.shape[1]
    return {2: "Vector", 3: "Vector", 9: "Tensor"}.get(k, "Matrix")
