"""Where the files of a run are, and which run a path names.

One directory per run (``output.directory``, default ``runs/<name>/``)::

    <name>.xdmf                 XDMF 3 index over the frame files (ParaView / VisIt)
    <name>_gauges.csv           the gauge series, one line a sample
    frames/<name>_000123.h5     frame 123, one HDF5 file (written as frames/.<name>_000123.h5.tmp)

The XDMF and the CSV are replaced whole through ``<file>.tmp`` (:func:`replace_text`). A path
naming a run (:func:`locate`) is the directory, the XDMF, the gauge CSV or one frame file.
"""

import os
import re

FRAMES = "frames"
_FRAME = re.compile(r"(\.?)(.+)_(\d{6,})\.h5(\.tmp)?")


def xdmf_path(directory, name):
    return os.path.join(directory, name + ".xdmf")


def csv_path(directory, name):
    return os.path.join(directory, name + "_gauges.csv")


def frame_path(directory, name, index, tmp=False):
    """Frame ``index``'s file (directory ``""``: as the XDMF references it), or (``tmp``) the
    name it is written under before ``os.replace``."""
    fn = f"{name}_{index:06d}.h5"
    return os.path.join(directory, FRAMES, "." + fn + ".tmp" if tmp else fn)


def replace_text(path, text):
    """Write ``path`` at once: through ``path.tmp`` and ``os.replace``, never torn."""
    with open(path + ".tmp", "w", newline="", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(path + ".tmp", path)


def _matches(directory):
    """``(name, index, is_tmp, path)`` of the frame files (and their tmp files) in frames/."""
    frames = os.path.join(directory, FRAMES)
    found = [(_FRAME.fullmatch(fn), fn) for fn in (os.listdir(frames) if os.path.isdir(frames) else [])]
    return [(m[2], int(m[3]), bool(m[1]), os.path.join(frames, fn)) for m, fn in found
            if m and bool(m[1]) == bool(m[4])]


def frames_of(directory, name, tmp=False):
    """``[(index, path), ...]`` of run ``name``'s frame files (or ``tmp`` files), in order."""
    return sorted((i, p) for n, i, t, p in _matches(directory) if n == name and t == tmp)


def locate(path):
    """``(directory, name, index)`` of the run ``path`` names; ``index`` only for a frame file.

    A directory names the run of its own name, else its only run; none there is a
    FileNotFoundError, several a ValueError, naming the path.
    """
    p = os.fspath(path)
    if os.path.isdir(p):
        names = {fn[:-5] for fn in os.listdir(p) if fn.endswith(".xdmf")}
        names |= {n for n, _, tmp, _ in _matches(p) if not tmp}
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
    if m and not m[1] and not m[4]:
        return (os.path.dirname(head) or ".") if head else os.path.dirname(os.getcwd()), m[2], int(m[3])
    for suffix in (".xdmf", "_gauges.csv"):
        if tail.endswith(suffix) and len(tail) > len(suffix):
            return head or ".", tail[:-len(suffix)], None
    old = " (a whole run in one <name>.h5 is the earlier layout, not read here)" if tail.endswith(
        ".h5") else ""
    raise ValueError(f"{p}: not a run directory, <name>.xdmf, <name>_gauges.csv or frame file "
                     f"{FRAMES}/<name>_NNNNNN.h5{old}")
