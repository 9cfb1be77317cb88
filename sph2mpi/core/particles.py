"""One rank's particles as a struct of arrays (ARCHITECTURE.md "Data").

The first ``n_owned`` rows are owned, the rest ghosts. Positions and velocities are real-space;
analysis positions are derived from them by the transform when needed (never stored twice).
"""

from dataclasses import dataclass, field

import numpy as np

FLUID = 0
WALL = 1          # wall/dummy particles (fixed, METHOD.md §6.1)
KIND_NAMES = {FLUID: "fluid", WALL: "wall"}


@dataclass(eq=False)
class Particles:
    """Struct of arrays: real position ``x (N, 2)``, velocity ``v (N, 2)``, pressure ``p``, ``kind``,
    global id ``gid``, analysis-space volume ``vol`` (``V_hat``), the owned-row count, and
    ``p_rate``, the pressure's rate of change over the last step (Pa/s; zeros unless given): the
    PPE's extrapolated initial guess (:func:`sph2mpi.isph.pressure.initial_guess`). It is not
    written to frames: a frame zeroes it, so a restart from the frame steps as the run did."""

    x: np.ndarray
    v: np.ndarray
    p: np.ndarray
    kind: np.ndarray
    gid: np.ndarray
    vol: np.ndarray
    n_owned: int = field(default=-1)
    p_rate: np.ndarray = None

    def __post_init__(self):
        n = len(self.x)
        if self.n_owned < 0:
            self.n_owned = n
        if self.p_rate is None:
            self.p_rate = np.zeros(n)
        for name in ("v", "p", "kind", "gid", "vol", "p_rate"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"Particles.{name} has {len(getattr(self, name))} rows, x has {n}")

    @property
    def n(self):
        return len(self.x)

    @property
    def fluid(self):
        """Boolean mask of fluid particles (all rows)."""
        return self.kind == FLUID

    def subset(self, rows):
        """A copy with only the given rows (all of them owned)."""
        return Particles(self.x[rows].copy(), self.v[rows].copy(), self.p[rows].copy(),
                         self.kind[rows].copy(), self.gid[rows].copy(), self.vol[rows].copy(),
                         p_rate=self.p_rate[rows].copy())

    @staticmethod
    def concatenate(parts):
        """Stack particle sets (all rows owned)."""
        return Particles(*(np.concatenate([getattr(q, k) for q in parts])
                           for k in ("x", "v", "p", "kind", "gid", "vol")),
                         p_rate=np.concatenate([q.p_rate for q in parts]))


def padded(a, n_total):
    """``a`` (the owned rows) followed by zero ghost rows up to ``n_total`` rows, ready for a halo
    refresh."""
    out = np.zeros((n_total,) + a.shape[1:], dtype=a.dtype)
    out[:len(a)] = a
    return out



def column_order(x, gid, width):
    """The permutation that puts particles in memory locality order: by columns of ``width``
    (real x), bottom to top within a column (real z), by global id where both tie; the scene
    layout's own order. Neighbours then sit close in memory, which the operators' gathers and the
    PPE's AMG solve need: a random order nearly doubles the step's time (9.92 against 5.29 µs
    per particle-step on the step bench); this order takes 10 % less than a Morton order of cells
    (5.63 against 6.28), as the AMG smoother likes it best (docs/performance.md). It depends only on the positions and ids, so a restart that reorders
    the same state gets the same order."""
    if len(x) == 0:
        return np.zeros(0, dtype=np.int64)
    column = np.floor((x[:, 0] - x[:, 0].min()) / width).astype(np.int64)
    return np.lexsort((gid, x[:, 1], column))
