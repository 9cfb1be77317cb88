"""The pressure Poisson equation of one step as local CSR rows (METHOD.md §5 step 8, seed eqs. 3, 9).

Row kinds (owned rows; columns are owned + ghost particles, local numbering):

* interior fluid: ``lap p_i = rho/dt div v*_i + gamma rho (1 - n_i/n0) / dt^2`` (eq. 9; gamma = 0
  next to the surface, where the number density is deficient by construction). In a step
  shortened to land on a time (``dt < dt_n``, the step the flow sets, METHOD.md §5.1) the errors
  left by the previous steps are corrected over ``dt_n``, so that the pressure is a property of
  the flow and not of the step length:
  ``lap p_i = rho div a_i + rho/dt_n div v^N_i + gamma rho (1 - n_i/n0) / dt_n^2`` with
  ``v* = v^N + dt a`` (``div`` holds that sum, :func:`shortened_divergence`); for ``dt = dt_n``
  both forms are the same, bit for bit;
* with an artificial sound speed ``c`` (``stabilisation.sound_speed`` > 0), interior fluid rows
  with no surface particle in their stencil (where gamma acts) get the compressible term of a
  backward-Euler step of ``dp/dt = -rho c^2 div v`` (Tanaka & Masunaga 2010, Kondo & Koshizuka
  2011; issue 20): ``lap p_i - p_i / (c dt_n)^2 = (the source above) - p^n_i / (c dt_n)^2``,
  ``p^n`` the particle's pressure of the previous step. The hydrostatic state still solves it
  (``lap p^n = 0``, no source); an impact's pressure rises over the time sound takes to cross the
  stencil instead of within one step. ``dt_n``, not a shortened ``dt``, so that the pressure does
  not depend on the shortening; left out next to the surface, where a particle kept its pressure
  against its Dirichlet neighbours and threw the front (our choices; the second measured,
  docs/wall_loads.md). The first step of a run is solved incompressible (the layout's pressure
  is 0, :meth:`~sph2mpi.isph.step.ISPH.step`). Experimental: the Lobovsky dam break grows
  unstable with it ("The compressible term" there);
* free surface: Dirichlet ``p_i = p_s`` (``p_s`` from :func:`~sph2mpi.isph.free_surface.surface_pressure`,
  0 for splash particles and for ``pressure: zero``);
* wall dummies with fluid in reach: ``p_w - sum_f w_wf p_f = rho g (sum_f w_wf z_f - z_w)``
  (Neumann with the hydrostatic correction, §6.1); other dummies: ``p_w = 0``.

The free-surface rows (Dirichlet rows of fluid particles) are multiplied, with their right-hand
sides, by ``-(1 + alpha_i^2) / dx^2`` (:func:`dirichlet_scale`), about the size of an interior
row's diagonal (``-1.14 (1 + alpha^2) / dx^2`` measured; the Laplacian's
``d2/dx2 + alpha^2 d2/dz_hat2`` on the lattice): the solution is the same, and a particle that
leaves or joins the surface between two steps keeps the size of its row. With surface rows of
size 1 beside interior rows of size 1e6, a preconditioner kept from an earlier step
(``solver.pc_rebuild_every``) was a million times wrong on such a row; ``||B b||``, the
reference of the relative tolerance, grew a thousand times, and the solves stopped with pressure
errors of 4-10 Pa, ``||p - p*|| / ||p*||`` = 4-7e-4 for the 1e-6 asked (the dam break after its
impact, docs/performance.md, "The pressure solve after the impact"). The dummies' rows keep their
size 1 (a dummy changes between its two kinds only, both of size 1): scaled as well, they moved
the still tanks' residual speeds (tests/test_isph.py) from 3.5e-10 to 1.8e-9 m/s (our choice).

The global numbering of rows and columns belongs to the solver
(:meth:`sph2mpi.parallel.pressure_solver.PressureSolver.solve_local`).
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

from sph2mpi.isph.free_surface import surface_pressure


@dataclass(frozen=True)
class PPESystem:
    """Local CSR rows ``(indptr, indices, data)`` with local column indices, and ``rhs``."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    rhs: np.ndarray


def shortened_divergence(div_star, div_n, dt, dt_nominal):
    """``div v* + (dt/dt_n - 1) div v^N = div v^N dt/dt_n + dt div a``: the PPE source's divergence
    when the step is shortened from ``dt_n`` to ``dt`` (module docstring; the step calls it only
    then, ``div_star`` being the source itself otherwise)."""
    return div_star + (dt / dt_nominal - 1.0) * div_n


def assemble(st, lap, dummies, surface, surface_all, div, n0, P, transform, physics, fs_pressure,
             gamma, dx, dt, dt_nominal=None, dynamic=None, sound_speed=0.0, p_prev=None,
             overwrite_lap=False):
    """The PPE rows of the owned particles (``surface``: :class:`~sph2mpi.isph.free_surface.Surface`
    of the owned rows; ``surface_all``: its surface flags refreshed on the ghosts; ``div``: the
    source divergence, :func:`shortened_divergence` when ``dt`` is shorter than the step the flow
    sets, ``dt_nominal``, None: ``dt``; ``dynamic``: ``(|grad p|, s)`` of the owned rows for
    ``fs_pressure = "dynamic"``, :func:`~sph2mpi.isph.free_surface.surface_pressure`);
    ``sound_speed`` > 0: the compressible term with ``p_prev``, the owned rows' pressure of the
    previous step (module docstring). ``overwrite_lap``: the rows are written into ``lap``'s own
    array, which the caller no longer needs (one array of the pattern's size fewer while the PPE
    is solved: the step's peak memory)."""
    dt_n = dt if dt_nominal is None else dt_nominal
    nl = st.nl
    n = nl.n_owned
    fo = dummies.fluid[:n]
    rho, g = physics.rho, physics.gravity
    interior = fo & ~surface.surface
    wall_rows = dummies.fluid_rows()
    data = lap.data if overwrite_lap else np.empty(nl.nnz)     # (each entry read, then written)
    near_surface = np.empty(n, dtype=np.bool_)
    row_scale = np.where(fo, dirichlet_scale(transform.alpha(P.x[:n, 0]), dx, n), 1.0)  # fluid
    ppe_rows(nl.indptr, nl.indices, nl.diag, lap.data, dummies.interp.data, dummies.fluid,
             dummies.scale, interior, wall_rows, np.ascontiguousarray(surface_all, dtype=np.bool_),
             row_scale, data, near_surface)
    rhs = np.zeros(n)
    gam = np.where(near_surface, 0.0, gamma)
    rhs[interior] = (rho / dt * div + gam * rho * (1.0 - surface.number_density / n0)
                     / dt_n ** 2)[interior]
    if sound_speed > 0:                 # away from the surface, as the density term
        k = 1.0 / (sound_speed * dt_n) ** 2
        rows = interior & ~near_surface
        data[nl.diag[:n][rows]] -= k
        rhs[rows] -= k * p_prev[:n][rows]
    z = P.x[:, 1]
    rhs[wall_rows] = (rho * g * (dummies.apply(z) - z[:n]))[wall_rows]
    if fs_pressure != "zero":
        top = surface.surface & ~surface.splash
        rhs[top] = surface_pressure(transform, rho, g, dx, P.x[:n, 0], P.vol[:n], fs_pressure,
                                    dynamic)[top]
    rhs[~interior] *= row_scale[~interior]
    return PPESystem(nl.indptr, nl.indices, data, rhs)


def dirichlet_scale(alpha, dx, n):
    """``-(1 + alpha^2) / dx^2`` per owned row: the factor of the free-surface rows (module
    docstring)."""
    a = np.asarray(alpha, dtype=float)
    return np.ascontiguousarray(np.broadcast_to(-(1.0 + a * a) / dx ** 2, (n,)))


def initial_guess(p, rate, dt, kind):
    """The PPE solve's starting pressure for the owned rows (``solver.initial_guess``):
    ``previous``, the last step's ``p^n``; ``extrapolated``, ``p^n + dt (dp/dt)^n`` with the rate
    each particle carries from its last step (:attr:`~sph2mpi.core.particles.Particles.p_rate`;
    zero after a frame and on a restart, and where :func:`pressure_rate` measured none, where the
    guess is ``p^n``). Both converge to the same tolerance; the extrapolated guess starts nearer
    the answer, so the solve takes fewer iterations (docs/performance.md). ``previous`` returns
    ``p`` itself (the solver copies the guess into its own vector)."""
    if kind == "previous":
        return p
    return p + dt * rate


def pressure_rate(p_new, p_old, dt, measured, resolved=0.0):
    """``(p^{n+1} - p^n) / dt`` of the owned rows, the rate :func:`initial_guess` extrapolates
    with, where the step ``measured`` one and the change exceeds what the solve ``resolved``
    (its relative tolerance times the largest pressure); zero otherwise. Not measured: a run's
    first step, whose ``p^n`` is the layout's 0, not a pressure, and a solve that took no
    iteration (its guess was within the tolerance already, so ``p^{n+1}`` is the extrapolation
    itself). A change within the tolerance is the solve's noise: extrapolated, it drifts the
    pressure of a still tank in one direction (with the compressible term, max |v| after 0.25 s:
    2.3e-9 m/s with a rate from every step, 5.9e-9 from every solve that iterated, 5.6e-10 from
    ``p^n`` and 1.0e-10 with this rule; tests/test_compressible.py)."""
    if not measured:
        return np.zeros_like(p_new)
    change = p_new - p_old
    return np.where(np.abs(change) > resolved, change / dt, 0.0)


@njit(cache=True)
def ppe_rows(indptr, indices, diag, lap, interp, fluid_cols, scale, interior, wall_rows,
             surface_all, row_scale, data, near):
    """The matrix rows of :func:`assemble` in one pass: ``lap`` on interior fluid rows, ``-w_wf``
    (the Shepard weights ``scale_w interp_wf`` of the fluid columns,
    :func:`~sph2mpi.isph.boundaries.shepard_scale`) on wall rows, 1 on the diagonal of every
    non-interior row (Dirichlet, and the wall rows' own ``p_w``), the non-interior rows times
    ``row_scale`` (the surface's, :func:`dirichlet_scale`; 1 for dummies); ``near[i]``: a
    surface particle in row i's stencil (self included). tests/test_isph.py checks it against
    the numpy expressions."""
    for i in range(indptr.shape[0] - 1):
        inner, wall = interior[i], wall_rows[i]
        s = scale[i] * row_scale[i]
        close = False
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            w = (interp[p] if fluid_cols[j] else 0.0) * s
            data[p] = (lap[p] if inner else 0.0) - (w if wall else 0.0)
            close = close or surface_all[j]
        if not inner:
            data[diag[i]] = row_scale[i]
        near[i] = close
