"""The piecewise-linear bed with analytically smoothed kinks (METHOD.md §9.3); one of the profiles
of :mod:`sph2mpi.core.bottoms`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from sph2mpi.core.bed_base import Bottom, _as_float_array, _real


# --- piecewise linear with analytically smoothed kinks ---------------------------------------------

def _smoothstep(t):
    """C2 quintic smoothstep ``S(t) = 6t^5 - 15t^4 + 10t^3`` on [0, 1], 0 below and 1 above."""
    t = np.clip(t, 0.0, 1.0)
    return t * t * t * (t * (6.0 * t - 15.0) + 10.0)


def _smoothstep_d(t):
    """``S'(t) = 30 t^2 (1 - t)^2`` on [0, 1], 0 outside."""
    t = np.clip(t, 0.0, 1.0)
    u = t * (1.0 - t)
    return 30.0 * u * u


def _smoothstep_int(t):
    """``P(t) = int_0^t S``: 0 for t <= 0, ``t^6 - 3t^5 + 2.5t^4`` on (0, 1), ``t - 1/2`` for t >= 1."""
    t = np.asarray(t, dtype=float)
    tc = np.clip(t, 0.0, 1.0)
    inner = tc ** 4 * (tc * (tc - 3.0) + 2.5)
    return np.where(t >= 1.0, t - 0.5, inner)


@njit(cache=True)
def _piecewise_rows(x, xk, ds, l, h0, order, out):
    """``h`` (order 0), ``h'`` (1) or ``h''`` (2) of :class:`PiecewiseLinear` at every ``x``: the
    sums over the kinks of ``_smoothstep_int``, ``_smoothstep`` and ``_smoothstep_d`` (their numpy
    forms above are the reference, tests/test_bottoms.py)."""
    for i in range(x.shape[0]):
        acc = 0.0
        for k in range(xk.shape[0]):
            t = (x[i] - xk[k] + l) / (2.0 * l)
            if order == 0:
                if t >= 1.0:
                    v = t - 0.5
                elif t <= 0.0:
                    v = 0.0
                else:
                    v = t ** 4 * (t * (t - 3.0) + 2.5)
            elif t <= 0.0 or t >= 1.0:
                v = 1.0 if (order == 1 and t >= 1.0) else 0.0
            elif order == 1:
                v = t * t * t * (t * (6.0 * t - 15.0) + 10.0)
            else:
                u = t * (1.0 - t)
                v = 30.0 * u * u
            acc += ds[k] * v
        if order == 0:
            out[i] = h0 + 2.0 * l * acc
        elif order == 1:
            out[i] = acc
        else:
            out[i] = acc / (2.0 * l)


@dataclass(frozen=True)
class PiecewiseLinear(Bottom):
    """Piecewise-linear bed with every slope jump smoothed by a C2 quintic smoothstep (METHOD.md §9.3).

    The unsmoothed bed interpolates ``points`` linearly and is constant (slope 0) left of the first and
    right of the last point. It has kinks at each point ``x_k`` where the slope jumps by ``ds_k``. This
    includes the end points, where the slope changes from or to 0. The kinks would make ``h''`` (and hence
    ``c0 = -alpha h''`` of METHOD.md eq. 20 / §3.5) a sum of Dirac deltas. Following §9.3, each jump in
    ``h'`` is instead spread over ``[x_k - l, x_k + l]`` (``l = smooth_width``) with the C2 smoothstep
    ``S(t) = 6t^5 - 15t^4 + 10t^3``. The result is analytic:

    ``h(x)   = h_0 + sum_k ds_k 2l P(t_k)``,  ``t_k = (x - x_k + l) / (2l)``,  ``P(t) = int_0^t S``
    ``h'(x)  = sum_k ds_k S(t_k)``
    ``h''(x) = sum_k ds_k S'(t_k) / (2l)``

    Here ``h_0`` is the first point's elevation. Outside the smoothing intervals the profile is the
    linear one exactly (up to rounding). Inside them ``h''`` is bounded by
    ``max |h''| = 1.875 |ds_k| / (2l)``. ``h'`` is C2 and ``h`` is C3. The smoothing shifts ``h`` near a
    kink by at most ``|ds_k| 2l P(1/2) = 0.078125 |ds_k| 2l``, at ``x_k`` itself (it lowers a crest and
    fills a trough; 1.35 mm at the crest of the §9.3 sill with ``l = 3 cm``). This
    replaces §9.3's tabulate-and-interpolate-linearly recipe with the exact expressions.

    Parameters
    ----------
    points : sequence of (float, float)
        Vertices ``(x_k, h_k)`` [m], at least two, with strictly increasing ``x_k``.
    smooth_width : float
        Half-width ``l`` [m] > 0 of each smoothing interval (§9.3: ``l = 3 dx_hat``, the kernel support).
        Neighbouring kinks must be at least ``2 l`` apart. Points where the slope does not change are not
        kinks.

    Raises
    ------
    ValueError
        For fewer than two points, non-increasing ``x``, non-finite values, ``smooth_width <= 0``, or two
        neighbouring kinks closer than ``2 smooth_width``. The message names the two ``x`` values.

    Examples
    --------
    The Soares-Frazao sill of METHOD.md §9.3 (metres) at ``dx_hat = 1 cm``:

    >>> sill = PiecewiseLinear([(4.0, 0.0), (4.45, 0.065), (4.9, 0.0)], smooth_width=0.03)
    """

    points: tuple
    smooth_width: float
    _h0: float = field(init=False, repr=False, compare=False)
    _xk: np.ndarray = field(init=False, repr=False, compare=False)
    _ds: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        try:
            pts = tuple((float(p[0]), float(p[1])) for p in self.points)
            bad_len = any(len(p) != 2 for p in self.points)
        except (TypeError, ValueError, IndexError):
            raise ValueError(f"points must be a sequence of (x, h) pairs of numbers, "
                             f"got {self.points!r}") from None
        if bad_len:
            raise ValueError(f"points must be a sequence of (x, h) pairs, got {self.points!r}")
        if len(pts) < 2:
            raise ValueError(f"points needs at least 2 (x, h) pairs, got {len(pts)}")
        xs = np.array([p[0] for p in pts])
        hs = np.array([p[1] for p in pts])
        if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(hs))):
            raise ValueError(f"points must be finite, got {pts!r}")
        for i in range(len(xs) - 1):
            if not xs[i + 1] > xs[i]:
                raise ValueError(f"points must have strictly increasing x, got x={xs[i + 1]!r} after "
                                 f"x={xs[i]!r}")
        l = _real("smooth_width", self.smooth_width, positive=True)

        slopes = np.concatenate(([0.0], np.diff(hs) / np.diff(xs), [0.0]))
        ds = np.diff(slopes)                                    # slope jump at every point
        tol = 1e-12 * max(float(np.max(np.abs(slopes))), 1e-300)
        keep = np.abs(ds) > tol                                 # collinear points are not kinks
        xk, ds = xs[keep], ds[keep]
        for a, b in zip(xk[:-1], xk[1:]):
            if b - a < 2.0 * l * (1.0 - 1e-12):
                raise ValueError(
                    f"kinks at x={a!r} and x={b!r} are {b - a:.6g} apart, closer than "
                    f"2*smooth_width = {2.0 * l:.6g}; reduce smooth_width or move the points")
        xk.setflags(write=False)
        ds.setflags(write=False)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "smooth_width", l)
        object.__setattr__(self, "_h0", float(hs[0]))
        object.__setattr__(self, "_xk", xk)
        object.__setattr__(self, "_ds", ds)

    def _eval(self, x, order):
        x = _as_float_array(x)
        flat = np.ascontiguousarray(x.reshape(-1))
        out = np.empty_like(flat)
        _piecewise_rows(flat, self._xk, self._ds, self.smooth_width, self._h0, order, out)
        return out.reshape(x.shape) if x.ndim else float(out[0])

    def h(self, x):
        """``h = h_0 + sum_k ds_k 2l P(t_k)``, ``t_k = (x - x_k + l) / (2l)`` (METHOD.md §9.3,
        analytic smoothing)."""
        return self._eval(x, 0)

    def dh(self, x):
        """``h' = sum_k ds_k S(t_k)`` (METHOD.md §9.3)."""
        return self._eval(x, 1)

    def d2h(self, x):
        """``h'' = sum_k ds_k S'(t_k) / (2l)``, bounded by 1.875 |ds_k|/(2l) (METHOD.md §9.3)."""
        return self._eval(x, 2)

    @property
    def kinks(self):
        """``(x_k, ds_k)``: kink positions [m] and slope jumps [-] that are smoothed (METHOD.md §9.3)."""
        return self._xk.copy(), self._ds.copy()
