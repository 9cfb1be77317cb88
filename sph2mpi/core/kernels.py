"""Smoothing kernels in analysis space (METHOD.md §4.1), normalised in 2D.

Each kernel is a :class:`Kernel` with its default smoothing-length ratio ``h_ratio = h / dx`` and
its support radius ``support * h``. Values and radial derivatives are available twice: vectorised
numpy (:meth:`Kernel.w`, :meth:`Kernel.dwdr`) for set-up code and tests, and as the numba-compiled
scalars :func:`w_dwdr` and :func:`w_f` that the row builders call inside their loops (dispatch by
``Kernel.kid``). They evaluate the same formulas; the tests check they agree.

Sign convention (METHOD.md §0): the kernel gradient with respect to the position of particle i is
``grad w_ij = -W'(r) r_ij / r`` with ``r_ij = r_j - r_i``, so ``r_ij . grad w_ij = -r W'(r) >= 0``.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

WENDLAND_C2 = 0
QUINTIC_SPLINE = 1

_SIGMA_WENDLAND = 7.0 / (4.0 * np.pi)
_SIGMA_QUINTIC = 7.0 / (478.0 * np.pi)


@njit(cache=True, inline="always")
def w_dwdr(kid, r, h):
    """Kernel value ``W(r, h)`` and radial derivative ``dW/dr`` for kernel id ``kid`` (numba scalar).

    Wendland C2 (METHOD.md §4.1): ``W = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1)``, ``q = r/h <= 2``,
    ``dW/dr = 7/(4 pi h^2) (-5 q)(1 - q/2)^3 / h``.
    Quintic spline (Morris 1997): ``W = 7/(478 pi h^2) [(3-q)^5 - 6(2-q)^5 + 15(1-q)^5]`` with each
    bracket taken only where positive, ``q <= 3``.
    """
    q = r / h
    if kid == WENDLAND_C2:
        if q >= 2.0:
            return 0.0, 0.0
        s = _SIGMA_WENDLAND / (h * h)
        a = 1.0 - 0.5 * q
        a3 = a * a * a
        return s * a3 * a * (2.0 * q + 1.0), -s * 5.0 * q * a3 / h
    # quintic spline
    if q >= 3.0:
        return 0.0, 0.0
    s = _SIGMA_QUINTIC / (h * h)
    t3 = 3.0 - q
    w = t3 ** 5
    dw = -5.0 * t3 ** 4
    if q < 2.0:
        t2 = 2.0 - q
        w -= 6.0 * t2 ** 5
        dw += 30.0 * t2 ** 4
        if q < 1.0:
            t1 = 1.0 - q
            w += 15.0 * t1 ** 5
            dw -= 75.0 * t1 ** 4
    return s * w, s * dw / h


@njit(cache=True)
def w_f(kid, r, h):
    """Kernel value ``W(r, h)`` and ``F = -W'(r) / r`` (so ``grad w_ij = F r_ij``) for kernel id
    ``kid`` (numba scalar), without dividing by ``r`` or ``h`` in the pair loop.

    Wendland C2: ``F = 5 sigma / h^4 (1 - q/2)^3`` (:func:`w_dwdr`'s ``dW/dr`` is
    ``-5 sigma q (1 - q/2)^3 / h^3``, and ``q = r / h``): a third fewer operations per pair in
    the first pass of the operators than ``-dW/dr / r`` (docs/performance.md), equal to it to
    round-off, and finite at ``r = 0``. Quintic spline: ``-dW/dr / r`` (0 at ``r = 0``, where
    it is 0/0: the callers skip coincident particles)."""
    ih = 1.0 / h
    q = r * ih
    if kid == WENDLAND_C2:
        if q >= 2.0:
            return 0.0, 0.0
        s = _SIGMA_WENDLAND * ih * ih
        a = 1.0 - 0.5 * q
        a3 = a * a * a
        return s * a3 * a * (2.0 * q + 1.0), 5.0 * s * ih * ih * a3
    w, dw = w_dwdr(kid, r, h)
    return w, (-dw / r if r > 0.0 else 0.0)


@dataclass(frozen=True)
class Kernel:
    """A 2D smoothing kernel.

    Attributes
    ----------
    name : registry name.
    kid : integer id understood by :func:`w_dwdr`.
    support : support radius in units of h (``r_c = support * h``).
    h_ratio : default smoothing length in units of the particle spacing (``h = h_ratio * dx``).
    """

    name: str
    kid: int
    support: float
    h_ratio: float

    def smoothing_length(self, dx, h_ratio=None):
        """``h = h_ratio * dx`` (METHOD.md §4.1: Wendland h = 1.5 dx, quintic h = dx)."""
        return (self.h_ratio if h_ratio is None else h_ratio) * dx

    def support_radius(self, h):
        """Support radius ``r_c = support * h`` (Wendland 2h, quintic 3h)."""
        return self.support * h

    def w(self, r, h):
        """Kernel value ``W(r, h)`` (vectorised numpy; METHOD.md §4.1)."""
        return self._eval(r, h)[0]

    def dwdr(self, r, h):
        """Radial derivative ``dW/dr`` (vectorised numpy; METHOD.md §4.1)."""
        return self._eval(r, h)[1]

    def grad(self, rij, h):
        """Kernel gradient w.r.t. particle i, ``grad w_ij = -W'(r) r_ij / r`` (METHOD.md §0).

        ``rij`` is ``(..., 2)`` with ``r_ij = r_j - r_i``; zero where ``r = 0``.
        """
        rij = np.asarray(rij, dtype=float)
        r = np.sqrt(np.sum(rij * rij, axis=-1))
        dw = self.dwdr(r, h)
        with np.errstate(invalid="ignore", divide="ignore"):
            f = np.where(r > 0.0, -dw / r, 0.0)
        return f[..., None] * rij

    def _eval(self, r, h):
        q = np.asarray(r, dtype=float) / h
        if self.kid == WENDLAND_C2:
            s = _SIGMA_WENDLAND / (h * h)
            a = np.clip(1.0 - 0.5 * q, 0.0, None)
            return s * a ** 4 * (2.0 * q + 1.0), -s * 5.0 * q * a ** 3 / h
        s = _SIGMA_QUINTIC / (h * h)
        t3, t2, t1 = (np.clip(c - q, 0.0, None) for c in (3.0, 2.0, 1.0))
        w = t3 ** 5 - 6.0 * t2 ** 5 + 15.0 * t1 ** 5
        dw = -5.0 * t3 ** 4 + 30.0 * t2 ** 4 - 75.0 * t1 ** 4
        return s * w, s * dw / h


KERNELS = {
    "wendland_c2": Kernel("wendland_c2", WENDLAND_C2, support=2.0, h_ratio=1.5),
    "quintic_spline": Kernel("quintic_spline", QUINTIC_SPLINE, support=3.0, h_ratio=1.0),
}


def get_kernel(name):
    """Look a kernel up by name; an unknown name raises ``ValueError`` listing the known ones."""
    try:
        return KERNELS[name]
    except KeyError:
        raise ValueError(f"unknown kernel {name!r}; known kernels: {', '.join(sorted(KERNELS))}") from None
