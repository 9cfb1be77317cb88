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

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

__all__ = [
    "Bottom",
    "Flat",
    "Cosine",
    "Gaussian",
    "PiecewiseLinear",
    "Tabulated",
    "BOTTOMS",
    "make_bottom",
]


from sph2mpi.core.bed_base import Bottom, _as_float_array, _check_params, _lookup, _real  # noqa: F401
from sph2mpi.core.piecewise_bed import PiecewiseLinear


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
