"""Quick-look pictures of a run: ``python -m sph2mpi.io.plot RUN [--out PNG] [--frame K] [--gauges]``.

RUN is the run directory ``runs/NAME``, its ``NAME.xdmf`` or one frame file.

Matplotlib draws through its Agg canvas, chosen inside each function (never at import), so no
display is needed and the caller's pyplot backend is left alone.
"""

import os
import sys

import numpy as np

from sph2mpi.io.diagnostics import SHORELINE_COLUMNS
from sph2mpi.io.frames import frame_files, locate, read_frames, read_gauges

__all__ = ["plot_pressure", "plot_gauges", "main"]

USAGE = "usage: python -m sph2mpi.io.plot RUN [--out PNG] [--frame K] [--gauges]"


def _case_name(run):
    """The run's name (the case's ``name``)."""
    return locate(run)[1]


def _figure(size):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=size, dpi=120)
    FigureCanvasAgg(fig)
    return fig


def plot_pressure(run, png_path, frame=-1, title=None):
    """Scatter plot of one frame's particles, fluid coloured by pressure, walls light grey.

    Parameters
    ----------
    run : str or os.PathLike
        The run directory, its XDMF or one frame file.
    png_path : str or os.PathLike
        The PNG to write (its directory must exist).
    frame : int, optional
        Frame index, negative counts from the end (default -1: the last frame).
    title : str, optional
        Figure title; default ``"<case name>, t = <time> s"``.

    Returns
    -------
    str
        ``png_path``.

    Raises
    ------
    IndexError
        If the run has no frame ``frame``.
    """
    files = frame_files(run)
    if not -len(files) <= frame < len(files):
        raise IndexError(f"{os.fspath(run)} has {len(files)} frame(s); frame {frame} does not exist")
    fr = read_frames(files[frame])[0]
    pos = fr["position"]
    kind = fr.get("kind", np.zeros(len(pos), np.int8))
    p = fr.get("pressure", np.zeros(len(pos)))
    fluid, wall = kind != 1, kind == 1
    kpa = fluid.any() and np.nanmax(np.abs(p[fluid])) >= 1000.0
    # a long channel (fluid 4x wider than tall or more) is drawn with a vertical exaggeration
    span = np.ptp(pos[fluid], axis=0) if fluid.any() else np.ptp(pos, axis=0)
    stretch = span[0] > 4.0 * span[1] > 0
    fig = _figure((12.0, 3.6) if stretch else (8.0, 5.0))
    ax = fig.add_subplot()
    ax.scatter(pos[wall, 0], pos[wall, 1], s=1 if stretch else 2, c="0.8", linewidths=0,
               label="wall / dummy")
    sc = ax.scatter(pos[fluid, 0], pos[fluid, 1], s=4 if stretch else 6,
                    c=p[fluid] / (1000.0 if kpa else 1.0), cmap="viridis", linewidths=0)
    fig.colorbar(sc, ax=ax, label="pressure [kPa]" if kpa else "pressure [Pa]")
    if stretch:
        zf = pos[fluid, 1] if fluid.any() else pos[:, 1]
        pad = 0.15 * np.ptp(zf)
        ax.set_ylim(min(zf.min(), pos[wall, 1].max(initial=zf.min())) - pad, zf.max() + pad)
        ax.set_ylabel("z [m] (vertically exaggerated)")
    else:
        ax.set_aspect("equal")
        ax.set_ylabel("z [m]")
    ax.set_xlabel("x [m]")
    ax.set_title(title if title is not None else f"{_case_name(run)}, t = {fr['time']:.4g} s")
    fig.savefig(png_path, bbox_inches="tight")
    return os.fspath(png_path)


def plot_gauges(run, png_path):
    """Water level against time at every gauge of a run (with the shoreline gauge's height), and
    the shoreline's x in a second panel when the run has the shoreline gauge.

    Parameters
    ----------
    run : str or os.PathLike
        The run directory, its XDMF or its ``<name>_gauges.csv``.
    png_path : str or os.PathLike
        The PNG to write.

    Returns
    -------
    str or None
        ``png_path``, or None (and a message on stderr, nothing written) when the run has no
        gauges or no gauge samples.
    """
    g = read_gauges(run)
    t = g.pop("time")
    if not g or t.size == 0:
        why = "no gauges" if not g else "no gauge samples"
        print(f"sph2mpi.io.plot: {os.fspath(run)} has {why}; no gauge plot written", file=sys.stderr)
        return None
    shore_x = g.pop(SHORELINE_COLUMNS[0], None)
    fig = _figure((8.0, 4.0 if shore_x is None else 6.0))
    ax = fig.add_subplot(1 if shore_x is None else 2, 1, 1)
    if shore_x is not None:
        bx = fig.add_subplot(2, 1, 2, sharex=ax)
        bx.plot(t, shore_x, color="k")
        bx.set_xlabel("t [s]")
        bx.set_ylabel("shoreline x [m]")
        bx.grid(alpha=0.3)
    for name, level in g.items():
        ax.plot(t, level, label=name)
    seen = [v[np.isfinite(v)] for v in g.values() if np.isfinite(v).any()]   # a dry gauge is NaN
    lo = min((v.min() for v in seen), default=np.nan)
    hi = max((v.max() for v in seen), default=np.nan)
    if np.isfinite(lo) and hi - lo < 1e-3:        # still water: show a 1 mm band, not 1e-13 noise
        ax.set_ylim((lo + hi) / 2 - 5e-4, (lo + hi) / 2 + 5e-4)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("water level z [m]")
    ax.set_title(f"{_case_name(run)}: gauges")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.savefig(png_path, bbox_inches="tight")
    return os.fspath(png_path)


def main(argv=None):
    """Command line entry; returns the exit code (0 done, 2 bad arguments or unreadable run)."""
    import argparse
    ap = argparse.ArgumentParser(prog="python -m sph2mpi.io.plot", usage=USAGE[7:],
                                 description="Plot the pressure of one frame, or the gauges, of a run.")
    ap.add_argument("run", help="the run directory runs/NAME, its NAME.xdmf or a frame file")
    ap.add_argument("--out", help="PNG to write (default: pressure.png / gauges.png in the run "
                                  "directory)")
    ap.add_argument("--frame", type=int, default=-1, help="frame index (default -1: the last)")
    ap.add_argument("--gauges", action="store_true", help="plot the gauge time series instead")
    args = ap.parse_args(argv)
    try:
        out = args.out or os.path.join(locate(args.run)[0],
                                       "gauges.png" if args.gauges else "pressure.png")
        done = plot_gauges(args.run, out) if args.gauges else plot_pressure(args.run, out, args.frame)
    except (OSError, KeyError, IndexError, ValueError) as exc:
        print(f"sph2mpi.io.plot: error: {exc}", file=sys.stderr)
        return 2
    if done:
        print(f"wrote {done}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
