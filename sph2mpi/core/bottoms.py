"""Bottom profiles ``h(x)``: the real bed elevation in metres, with its first and second derivatives.

The vertical coordinate transforms (:mod:`sph2mpi.core.transforms`) use the bed through ``beta = -alpha h``
(METHOD.md §3.5) or ``D = eta0 - h`` (METHOD.md §8). ``h'`` enters ``s = alpha' z + beta'`` (eq. 17) and
``h''`` enters the first entry ``c0 = alpha'' z + beta''`` of ``c_trans`` (eq. 20). All of ``h, h', h''``
must therefore be finite everywhere the fluid lives. That is why the piecewise-linear sill of METHOD.md §9.3
is smoothed, and why tabulated beds use a C2 cubic spline.

Every profile is a small frozen dataclass with vectorised methods ``h(x)``, ``dh(x)`` and ``d2h(x)``. They
take any array-like ``x``, return float arrays of the same shape, and work elementwise.
"""

from __future__ import annotations

import inspect
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from numba import njit
from scipy.interpolate import CubicSpline

__all__ = [
    "Bottom",
    "Flat",
    "Cosine",
    "PiecewiseLinear",
    "Tabulated",
    "BOTTOMS",
    "make_bottom",
]


# --------------------------------------------------------------------------------------------------
# small validation helpers (also used by sph2mpi.core.transforms)

def _real(name: str, value: Any, *, positive: bool = False) -> float:
    """Return ``float(value)`` or raise ``ValueError`` naming the parameter ``name``."""
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v!r}")
    if positive and not v > 0.0:
        raise ValueError(f"{name} must be > 0, got {v!r}")
    return v


def _lookup(registry: Mapping[str, type], kind: Any, what: str) -> type:
    """Return ``registry[kind]`` or raise ``ValueError`` listing the known names."""
    known = ", ".join(repr(k) for k in registry)
    if not isinstance(kind, str) or kind not in registry:
        raise ValueError(f"unknown {what} kind {kind!r}; known kinds: {known}")
    return registry[kind]


def _check_params(cls: type, params: Mapping[str, Any], what: str) -> None:
    """Raise ``ValueError`` naming any unknown or missing constructor parameter of ``cls``."""
    sig = inspect.signature(cls)
    names = [p.name for p in sig.parameters.values()
             if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    unknown = [k for k in params if k not in names]
    if unknown:
        raise ValueError(f"unknown parameter(s) {', '.join(map(repr, unknown))} for {what}; "
                         f"accepted: {', '.join(map(repr, names)) or 'none'}")
    missing = [p.name for p in sig.parameters.values()
               if p.name in names and p.default is p.empty and p.name not in params]
    if missing:
        raise ValueError(f"missing required parameter(s) {', '.join(map(repr, missing))} for {what}")


def _as_float_array(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=float)


# --------------------------------------------------------------------------------------------------

class Bottom(ABC):
    """Base class of bed profiles ``h(x)`` (real bed elevation above the reference line, metres).

    Subclasses implement the vectorised methods :meth:`h`, :meth:`dh` and :meth:`d2h`. They supply
    ``h, h', h''`` to the transforms of METHOD.md §3.5 (``beta = -alpha h``, ``s = -alpha h'``,
    ``c0 = -alpha h''``) and §8 (``D = eta0 - h``).
    """

    # each returns a float array with the shape of x (horizontal positions [m])
    @abstractmethod
    def h(self, x):
        """Bed elevation ``h(x)`` [m] (METHOD.md §3.5)."""

    @abstractmethod
    def dh(self, x):
        """Bed slope ``h'(x)`` [-], which enters ``s`` (METHOD.md eq. 17, §3.5)."""

    @abstractmethod
    def d2h(self, x):
        """Bed curvature ``h''(x)`` [1/m], which enters ``c0`` (METHOD.md eq. 20, §3.5)."""


@dataclass(frozen=True)
class Flat(Bottom):
    """Flat bed ``h(x) = z0`` (METHOD.md §3.5 with ``h' = h'' = 0``; the beds of §9.1).

    Parameters
    ----------
    z0 : float, default 0.0
        Bed elevation [m].
    """

    z0: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "z0", _real("z0", self.z0))

    def h(self, x):
        """``h = z0`` (METHOD.md §3.5)."""
        return np.full(np.shape(x), self.z0, dtype=float)

    def dh(self, x):
        """``h' = 0`` (METHOD.md §3.5)."""
        return np.zeros(np.shape(x), dtype=float)

    def d2h(self, x):
        """``h'' = 0`` (METHOD.md §3.5)."""
        return np.zeros(np.shape(x), dtype=float)


@dataclass(frozen=True)
class Cosine(Bottom):
    """Cosine bed ``h(x) = R cos(2 pi x / Lx)`` (METHOD.md eq. 28, §9.2).

    ``h' = -R k sin(k x)`` and ``h'' = -R k^2 cos(k x)`` with ``k = 2 pi / Lx``.

    Parameters
    ----------
    R : float
        Amplitude [m] (the seed's ``R_cos``; §9.2 uses 0.01 ... 0.05 m).
    Lx : float
        Wavelength [m], > 0 (0.5 m in §9.2).
    """

    R: float
    Lx: float

    def __post_init__(self):
        object.__setattr__(self, "R", _real("R", self.R))
        object.__setattr__(self, "Lx", _real("Lx", self.Lx, positive=True))

    @property
    def _k(self) -> float:
        return 2.0 * math.pi / self.Lx

    def h(self, x):
        """``h = R cos(k x)`` (METHOD.md eq. 28)."""
        return self.R * np.cos(self._k * _as_float_array(x))

    def dh(self, x):
        """``h' = -R k sin(k x)`` (METHOD.md §9.2)."""
        k = self._k
        return -self.R * k * np.sin(k * _as_float_array(x))

    def d2h(self, x):
        """``h'' = -R k^2 cos(k x)`` (METHOD.md §9.2)."""
        k = self._k
        return -self.R * k * k * np.cos(k * _as_float_array(x))


@dataclass(frozen=True)
class Gaussian(Bottom):
    """Gaussian bump ``h(x) = z0 + A exp(-q^2)``, ``q = (x - x0) / w`` (an island or a shoal).

    ``h' = -2 q A exp(-q^2) / w`` and ``h'' = (4 q^2 - 2) A exp(-q^2) / w^2``; the largest slope is
    ``sqrt(2/e) A / w`` at ``q = +-1/sqrt(2)``.

    Parameters
    ----------
    A : float
        Height of the bump above ``z0`` [m] (negative: a pit).
    x0 : float
        Centre [m].
    w : float
        Width [m], > 0 (``h - z0`` falls to A/e at ``x0 +- w``).
    z0 : float, default 0.0
        Bed elevation far from the bump [m].
    """

    A: float
    x0: float
    w: float
    z0: float = 0.0

    def __post_init__(self):
        for name in ("A", "x0", "z0"):
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        object.__setattr__(self, "w", _real("w", self.w, positive=True))

    def _q(self, x):
        q = (_as_float_array(x) - self.x0) / self.w
        return q, self.A * np.exp(-q * q)

    def h(self, x):
        """``h = z0 + A exp(-q^2)``."""
        return self.z0 + self._q(x)[1]

    def dh(self, x):
        """``h' = -2 q A exp(-q^2) / w``."""
        q, g = self._q(x)
        return -2.0 * q * g / self.w

    def d2h(self, x):
        """``h'' = (4 q^2 - 2) A exp(-q^2) / w^2``."""
        q, g = self._q(x)
        return (4.0 * q * q - 2.0) * g / (self.w * self.w)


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


@dataclass(frozen=True, init=False, repr=False)
class Tabulated(Bottom):
    """Tabulated bed interpolated by a natural cubic spline (C2, so ``h''`` and ``c0`` of METHOD.md eq. 20
    stay finite; §3.5).

    Inside ``[x[0], x[-1]]``, ``h`` is ``scipy.interpolate.CubicSpline(x, h, bc_type="natural")``, so
    ``h'' = 0`` at both ends. Outside the table the bed is extrapolated as a constant: ``h`` = end value,
    ``h' = h'' = 0``. ``h`` and ``h''`` are continuous at the table ends, but ``h'`` generally jumps there
    from the spline's end slope to 0. This kink is NOT smoothed, so keep the fluid away from the table ends,
    or make the table end with flat (equal) values.

    Parameters
    ----------
    x : sequence of float
        At least 4 strictly increasing, finite positions [m]. Stored as the tuple :attr:`x_table`.
    h : sequence of float
        Bed elevations [m] at ``x`` (same length, finite). Stored as the tuple :attr:`h_table`, because
        ``h`` is the method ``h(x)``.

    Raises
    ------
    ValueError
        For fewer than 4 points, mismatched lengths, non-finite values or non-increasing ``x``.
    """

    x_table: tuple
    h_table: tuple
    _spline: CubicSpline = field(repr=False, compare=False)

    def __init__(self, x, h):
        try:
            xs = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"x must be a 1-D sequence of numbers, got {x!r}") from None
        try:
            hs = np.asarray(h, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"h must be a 1-D sequence of numbers, got {h!r}") from None
        if xs.ndim != 1:
            raise ValueError(f"x must be 1-D, got shape {xs.shape}")
        if hs.shape != xs.shape:
            raise ValueError(f"h must have the same length as x, got {hs.shape} vs {xs.shape}")
        if xs.size < 4:
            raise ValueError(f"x needs at least 4 points for a cubic spline, got {xs.size}")
        if not np.all(np.isfinite(xs)):
            raise ValueError("x must be finite")
        if not np.all(np.isfinite(hs)):
            raise ValueError("h must be finite")
        bad = np.nonzero(np.diff(xs) <= 0.0)[0]
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"x must be strictly increasing, got x[{i + 1}]={xs[i + 1]!r} <= "
                             f"x[{i}]={xs[i]!r}")
        object.__setattr__(self, "x_table", tuple(xs.tolist()))
        object.__setattr__(self, "h_table", tuple(hs.tolist()))
        object.__setattr__(self, "_spline", CubicSpline(xs, hs, bc_type="natural", extrapolate=False))

    def __repr__(self):
        return f"Tabulated(x={list(self.x_table)!r}, h={list(self.h_table)!r})"

    def _eval(self, x, nu):
        x = _as_float_array(x)
        x0, x1 = self.x_table[0], self.x_table[-1]
        xc = np.clip(x, x0, x1)
        val = self._spline(xc, nu)
        if nu == 0:
            return np.asarray(val, dtype=float)
        inside = (x >= x0) & (x <= x1)
        return np.where(inside, val, 0.0)

    def h(self, x):
        """Natural cubic spline, constant outside the table (METHOD.md §3.5)."""
        return self._eval(x, 0)

    def dh(self, x):
        """Spline slope inside the table, 0 outside (kink at the ends; METHOD.md §3.5)."""
        return self._eval(x, 1)

    def d2h(self, x):
        """Spline curvature inside the table (0 at its ends), 0 outside (METHOD.md eq. 20, §3.5)."""
        return self._eval(x, 2)


BOTTOMS = {
    "flat": Flat,
    "cosine": Cosine,
    "gaussian": Gaussian,
    "piecewise_linear": PiecewiseLinear,
    "tabulated": Tabulated,
}


def make_bottom(kind: str, **params) -> Bottom:
    """Build a bed profile by name from :data:`BOTTOMS` (METHOD.md §3.5, eq. 28, §9.3).

    Parameters
    ----------
    kind : str
        One of ``"flat"``, ``"cosine"``, ``"piecewise_linear"``, ``"tabulated"``.
    **params
        Constructor parameters of the chosen class, e.g. ``R`` and ``Lx`` for ``"cosine"``.

    Returns
    -------
    Bottom

    Raises
    ------
    ValueError
        For an unknown ``kind`` (the message lists the known kinds), for unknown or missing parameters
        (the message names them), and for invalid values.

    Examples
    --------
    >>> make_bottom("cosine", R=0.05, Lx=0.5)
    Cosine(R=0.05, Lx=0.5)
    """
    cls = _lookup(BOTTOMS, kind, "bottom")
    _check_params(cls, params, f"bottom {kind!r}")
    return cls(**params)
