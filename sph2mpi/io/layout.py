"""Where the files of a run are, and which run a path names.

One directory per run (``output.directory``, default ``runs/<name>/``)::

    <name>.xdmf                 XDMF 3 index over the frame files (ParaView / VisIt)
    <name>_gauges.csv           the gauge series, one line a sample
    frames/<name>_000123.h5     frame 123, one HDF5 file (written as frames/.<name>_000123.h5.tmp)

A path naming a run (:func:`locate`) is the directory, the XDMF, the gauge CSV or one frame file.
"""

import os
import re

FRAMES = "frames"
_FRAME = re.compile(r"(.+)_(\d{6,})\.h5")


def xdmf_path(directory, name):
    return os.path.join(directory, name + ".xdmf")


def csv_path(directory, name):
    return os.path.join(directory, name + "_gauges.csv")


def frame_path(directory, name, index):
    return os.path.join(directory, FRAMES, f"{name}_{index:06d}.h5")


def tmp_path(path):
    """The temporary name a file is written under before ``os.replace`` puts it in place."""
    head, tail = os.path.split(path)
    return os.path.join(head, "." + tail + ".tmp") if tail.endswith(".h5") else path + ".tmp"


def frame_files(directory, name):
    """``[(index, path), ...]`` of the run's frame files, in index order."""
    try:
        entries = os.listdir(os.path.join(directory, FRAMES))
    except FileNotFoundError:
        return []
    found = []
    for fn in entries:
        m = _FRAME.fullmatch(fn)
        if m and m.group(1) == name:
            found.append((int(m.group(2)), os.path.join(directory, FRAMES, fn)))
    return sorted(found)


def leftovers(directory, name):
    """Temporary files a killed writer of run ``name`` may have left."""
    frames = os.path.join(directory, FRAMES)
    names = os.listdir(frames) if os.path.isdir(frames) else []
    ours = [m for m in (_FRAME.fullmatch(fn[1:-4]) for fn in names
                        if fn.startswith(".") and fn.endswith(".h5.tmp")) if m and m[1] == name]
    out = [os.path.join(frames, "." + m[0] + ".tmp") for m in ours]
    return out + [p + ".tmp" for p in (xdmf_path(directory, name), csv_path(directory, name))
                  if os.path.exists(p + ".tmp")]


def locate(path):
    """``(directory, name, index)`` of the run ``path`` names; ``index`` is None unless ``path``
    is one frame file.

    A directory names the run whose name is the directory's own, else its only run; several
    runs (or none) there is a ValueError (FileNotFoundError) naming the path.
    """
    p = os.fspath(path)
    if os.path.isdir(p):
        names = {fn[:-5] for fn in os.listdir(p) if fn.endswith(".xdmf")}
        if os.path.isdir(os.path.join(p, FRAMES)):
            names |= {m.group(1) for m in map(_FRAME.fullmatch, os.listdir(os.path.join(p, FRAMES)))
                      if m}
        base = os.path.basename(os.path.abspath(p))
        if base in names or len(names) == 1:
            return p, base if base in names else names.pop(), None
        if not names:
            raise FileNotFoundError(f"{p}: no run here (no <name>.xdmf, no {FRAMES}/<name>_NNNNNN.h5)")
        raise ValueError(f"{p} holds several runs ({', '.join(sorted(names))}): give "
                         f"{os.path.join(p, sorted(names)[0] + '.xdmf')} or a frame file")
    if not os.path.exists(p):
        raise FileNotFoundError(f"{p}: no such file or directory")
    head, tail = os.path.split(p)
    m = _FRAME.fullmatch(tail)
    if m:
        run_dir = (os.path.dirname(head) or ".") if head else os.path.dirname(os.getcwd())
        return run_dir, m[1], int(m[2])
    for suffix in (".xdmf", "_gauges.csv"):
        if tail.endswith(suffix) and len(tail) > len(suffix):
            return head or ".", tail[:-len(suffix)], None
    raise ValueError(f"{p}: not a run directory, <name>.xdmf, <name>_gauges.csv or frame file "
                     f"{FRAMES}/<name>_NNNNNN.h5")
