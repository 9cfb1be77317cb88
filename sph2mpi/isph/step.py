"""One projection-ISPH time step with the stabilised PPE (METHOD.md §5, seed eqs. 1-4 and 9).

:meth:`ISPH.step` reads as METHOD.md §5, one named phase per module of this package:

=================  ================================================  ===========================
phase              what                                              module
=================  ================================================  ===========================
neighbours         stencil in analysis space (§4.2)                  :mod:`.schemes`
free surface       div r flags: surface, splash (§5 step 2)          :mod:`.free_surface`
operators          the scheme's real-space matrices; dummies (§2.6)  :mod:`.schemes`, :mod:`.boundaries`
predictor          no-slip dummies, viscosity, gravity (steps 3-6)   :mod:`.predictor`, :mod:`.boundaries`
                   and the optional bed friction                     :mod:`.bed_friction`
pressure           PPE rows, global solve (steps 7-8)                :mod:`.pressure`, ``PressureSolver``
correction         v* - dt/rho grad p (steps 9-10)                   :mod:`.correction`
DS, XSPH           velocity stabilisation (steps 11-12)              :mod:`.stabilisation`
advection          move, shift (OPS), reflect, volumes (13-15)       :mod:`.advection`, :mod:`.shifting`
checks             finite, inside, bounded (step 16)                 :mod:`.checks`
=================  ================================================  ===========================

Ghost rows are refreshed here, between phases (``halo.refresh``), never inside the physics: a
phase that makes a per-particle field returns it and the step refreshes it. Every phase is timed
by :func:`sph2mpi.parallel.profiling.phase` (a PETSc log event under ``-log_view``).
"""

from dataclasses import dataclass

import numpy as np

from sph2mpi.core.kernels import get_kernel
from sph2mpi.core.neighbours import VerletSearch
from sph2mpi.core.particles import FLUID, padded
from sph2mpi.isph import (advection, bed_friction, checks, correction, free_surface, predictor,
                          pressure, schemes, stabilisation)
from sph2mpi.isph.boundaries import Dummies
from sph2mpi.isph.checks import UnstableRun
from sph2mpi.isph.shifting import Shifting, taylor_velocity
from sph2mpi.isph.time_step import time_step
from sph2mpi.parallel.profiling import phase
from sph2mpi.parallel.slabs import Halo

__all__ = ["ISPH", "StepInfo", "UnstableRun", "reference_density"]

#: the neighbour candidates' skin in units of dx (:class:`~sph2mpi.core.neighbours.VerletSearch`)
SKIN = 0.5


@dataclass
class StepInfo:
    """What one step did (for progress lines and monitors)."""

    dt: float
    ksp_iterations: int
    n_surface: int
    n_splash: int
    grad_fallback: int
    sph2_fallback: int
    max_speed: float


def reference_density(kernel, dx, h):
    """``n0 = sum_j V W(|r_ij|)`` over a perfect lattice of spacing dx, self included (§4.1)."""
    m = int(np.ceil(kernel.support_radius(h) / dx)) + 1
    g = np.arange(-m, m + 1) * dx
    X, Z = np.meshgrid(g, g)
    return float(np.sum(kernel.w(np.hypot(X, Z), h)) * dx * dx)


class ISPH:
    """The stabilised projection ISPH step of METHOD.md §5 for one rank's particles.

    ``case`` is a :class:`~sph2mpi.case.Case`: the step reads its sections (``physics``,
    ``free_surface``, ``stabilisation``, ``time``, ``domain``, ``resolution``, ``scheme``, ...)
    directly; ``solver`` a :class:`~sph2mpi.parallel.pressure_solver.PressureSolver`.
    """

    def __init__(self, case, solver, transform=None):
        self.case = case
        self.solver = solver
        self.transform = case.transform.build() if transform is None else transform
        res = case.resolution
        self.kernel = get_kernel(res.kernel)
        self.dx, self.h = res.dx, res.smoothing_length
        self.n0 = reference_density(self.kernel, self.dx, self.h)
        self.escape = res.n_wall_layers * self.dx    # beyond it a fluid particle left the scene
        # neighbours: one candidate list serves the step, OPS and often the next step
        self.search = VerletSearch(self.kernel.support_radius(self.h), SKIN * self.dx)
        self.last_surface = None

    def time_step(self, P, reduce_min=None):
        """METHOD.md §5.1 (:func:`~sph2mpi.isph.time_step.time_step`); ``reduce_min`` makes it
        global (the minimum over ranks)."""
        dt = time_step(P, self.transform, self.dx, self.h, self.case.physics, self.case.time)
        return dt if reduce_min is None or self.case.time.fixed_dt else reduce_min(dt)

    def step(self, P, dt, t=0.0, step_no=0, halo=None, dt_nominal=None):
        """Advance the owned rows of ``P`` (owned, then ghost rows) from ``t`` by ``dt`` in place;
        ``halo`` refreshes ghost rows from their owners (None: one rank, no ghosts). The step is
        numbered by the state it makes (``step_no + 1`` at ``t + dt``) in every message.
        ``dt_nominal``: the step the flow sets (:meth:`time_step`) when ``dt`` was shortened to land
        on a time; the PPE then corrects the earlier steps' errors over it
        (:mod:`sph2mpi.isph.pressure`), so the pressure does not depend on the shortening."""
        c, T, n = self.case, self.transform, P.n_owned
        halo = Halo.serial(n) if halo is None else halo
        fluid = P.kind == FLUID
        fo = fluid[:n]
        made = (step_no + 1, t + dt)
        with phase("neighbours"):
            st = schemes.stencil(P, T, self.kernel, self.h, c.moments, self.search)
        with phase("free surface"):
            fs = free_surface.detect(st, fluid, c.free_surface, P.x, T)
            flags = halo.refresh(fs.flags(P.n)).astype(bool)      # [surface, splash] on ghosts
            self.last_surface = fs.surface
        with phase("operators"):
            ops = schemes.build(c.scheme, st, T, P.x[:n, 0], P.x[:n, 1], fs.splash)
            walls = Dummies(ops.interp, fluid)
        with phase("predictor"):
            v_copy = walls.copy(P.v)
            friction = c.physics.bed_friction.kind != "none"
            # with a wall shear model the viscous term sees slip walls (the model is the shear)
            v_wall = halo.refresh(walls.extended(P.v) if friction else walls.no_slip(P.v, v_copy))
            vstar = predictor.predict(P.v, ops.lap, v_wall, fluid, c.physics.nu,
                                      c.physics.gravity, dt)
            if friction:
                vstar[:n] = bed_friction.apply(vstar[:n], P.x[:n], P.vol[:n], T, fo, c.physics.nu,
                                               c.physics.bed_friction.roughness, self.dx, dt)
            vstar = halo.refresh(vstar)
            vstar = halo.refresh(walls.source(vstar, v_copy, c.domain.wall_source, T, P.x, st.pos,
                                              c.domain.x_min, c.domain.x_max))
        with phase("pressure"):
            dt_n = dt if dt_nominal is None else dt_nominal
            div = ops.divergence(vstar)
            if dt != dt_n:                      # the divergence v^N left, corrected over dt_n
                v_n = halo.refresh(walls.source(P.v, v_copy, c.domain.wall_source, T, P.x,
                                                st.pos, c.domain.x_min, c.domain.x_max))
                div = pressure.shortened_divergence(div, ops.divergence(v_n), dt, dt_n)
            fs_p = c.free_surface.pressure
            dynamic = (self._dynamic_surface(P, st, ops, fs, flags, halo, step_no == 0)
                       if fs_p == "dynamic" else None)
            system = pressure.assemble(st, ops.lap, walls, fs, flags[:, 0], div, self.n0, P, T,
                                       c.physics, fs_p, c.stabilisation.gamma, self.dx, dt, dt_n,
                                       dynamic,  # the first step: incompressible (p^0 = 0)
                                       0.0 if step_no == 0 else c.stabilisation.sound_speed, P.p,
                                       overwrite_lap=True)     # ops.lap is the PPE's from here
            p_old = P.p[:n].copy()
            guess = pressure.initial_guess(p_old, P.p_rate[:n], dt, self.solver.initial_guess)
            P.p[:n] = self.solver.solve_local(system, guess, halo, *made)
            if self.solver.initial_guess == "extrapolated":     # (``previous`` keeps rate 0)
                resolved = self.solver.rtol * halo.max(float(np.max(np.abs(P.p[:n]), initial=0.0)))
                P.p_rate[:n] = pressure.pressure_rate(P.p[:n], p_old, dt,
                                                      step_no > 0 and self.solver.iterations > 0,
                                                      resolved)
            halo.refresh(P.p)
            ops = ops.without_laplacian()       # (it holds the PPE, solved: memory)
            del system
        with phase("correction"):
            vnew = correction.correct(vstar, ops.pressure_gradient(P.p), fluid, c.physics.rho, dt)
        v_adv = self._stabilise(P, fluid, st, ops, walls, vnew, dt, halo)
        counts = [int(k) for k in halo.sum(np.array([fs.surface.sum(), fs.splash.sum(),
                                                     ops.grad1.n_fallback, ops.hessian.n_fallback],
                                                    dtype=np.int64))]
        # the step's stencil and operators go before OPS builds its own: the step's peak memory
        # (2.07 -> 1.89 kB per particle of numpy arrays on the step bench, docs/performance.md)
        del st, ops, walls, vstar, vnew, div
        with phase("advection"):
            alpha_before = T.alpha(P.x[:n, 0].copy())
            advection.move(P, v_adv, fo, dt)
            if c.stabilisation.ops.enabled:
                self._shift(P, fluid, dt, flags[:, 0], flags[:, 1], halo)
            advection.reflect(P, fo, T, c.domain.x_min, c.domain.x_max)
            if c.particle_mass == "constant":
                advection.follow_alpha(P, alpha_before, fo, T)
        with phase("checks"):
            self._check(P, fo, made[1], made[0], halo)
            speed = halo.max(float(np.sqrt(np.max(np.sum(P.v[:n][fo] ** 2, axis=1), initial=0.0))))
        return StepInfo(dt, self.solver.iterations, *counts, speed)

    # ------------------------------------------------------------------------------------------
    def _stabilise(self, P, fluid, st, ops, walls, vnew, dt, halo):
        """DS and XSPH (METHOD.md §5 steps 11-12): stores the new velocity in ``P.v`` and returns
        the advection velocity of the owned rows."""
        s, n = self.case.stabilisation, P.n_owned
        with phase("DS"):
            if s.ds.enabled:
                d = self.case.domain
                planes = (d.x_min, d.x_max) if s.ds.walls == "plane" else None
                lam = None
                if s.ds.stretch == "column":
                    lam = halo.refresh(stabilisation.column_stretch(st.pos, P.vol, fluid, n,
                                                                    self.transform, d.x_min,
                                                                    self.dx, d.x_max))
                vnew[:n] += stabilisation.ds_real_velocity(st, ops, P, fluid, self.transform,
                                                           self.case.physics.rho,
                                                           s.ds.d_ds * self.dx, self.dx, dt, planes,
                                                           lam)
        v_adv = vnew[:n]
        if s.xsph.enabled:
            with phase("XSPH"):
                vnew = halo.refresh(vnew)
                mirrored = (halo.refresh(walls.no_slip(vnew)) if s.xsph.walls == "mirror"
                            else None)
                linear = None
                if s.xsph.correction == "linear":
                    v_ext = halo.refresh(walls.extended(vnew))
                    linear = (P.x, ops.real_gradient(v_ext[:, 0]), ops.real_gradient(v_ext[:, 1]))
                v_adv = stabilisation.xsph(ops.interp, vnew, fluid, s.xsph.epsilon, mirrored,
                                           linear)
        P.v[:n] = v_adv if s.xsph.enabled and s.xsph.target == "velocity" else vnew[:n]
        return v_adv

    def _dynamic_surface(self, P, st, ops, fs, flags, halo, first):
        """``(|grad p|, s)`` of the ``dynamic`` surface pressure
        (:func:`~sph2mpi.isph.free_surface.surface_pressure`): the previous step's pressure
        gradient (first-order real gradient, exact for a linear field under either scheme) and
        the spacing along the surface, averaged along the surface (the gradient's components,
        so that noise cancels and does not add). The first step of a run (``first``: the state
        at step 0, whose pressure the layout leaves at 0; a restart has its frame's) takes the
        hydrostatic ``rho g``, vertical."""
        n = P.n_owned
        top = flags[:, 0] & ~flags[:, 1]
        if first:
            rho_g = self.case.physics.rho * self.case.physics.gravity
            grad = np.column_stack((np.zeros(n), np.full(n, -rho_g)))
        else:
            grad = ops.real_gradient(P.p)
        spacing = free_surface.spacing_along(st, fs, top, P.x, grad, self.dx)
        both = halo.refresh(padded(np.column_stack((grad, spacing)), P.n))
        mean = free_surface.surface_average(st, ops.interp, both, top)
        return np.hypot(mean[:, 0], mean[:, 1]), mean[:, 2]

    def _shift(self, P, fluid, dt, surface, splash, halo):
        """OPS at the advected positions (METHOD.md §7.1): a new neighbour search, concentration
        and normals refreshed on the ghosts, the shift, optionally the velocity carried along."""
        c, T, n = self.case, self.transform, P.n_owned
        halo.refresh(P.x)                      # the owners moved the ghosts too
        ops = Shifting(schemes.stencil(P, T, self.kernel, self.h, search=self.search), surface,
                       self.dx, c.stabilisation.ops)
        conc = halo.refresh(ops.concentration())
        normal = halo.refresh(ops.normals(conc))
        uh, wh = T.velocity_to_analysis(P.x[:n, 0], P.x[:n, 1], P.v[:n, 0], P.v[:n, 1])
        shift = ops.shift(normal, splash, fluid, np.hypot(uh, wh), dt)
        f = fluid[:n]
        if c.stabilisation.ops.velocity_correction:   # v += (dr_hat . grad_hat) v
            v_ext = halo.refresh(Dummies(ops.interp, fluid).extended(halo.refresh(P.v.copy())))
            P.v[:n] = np.where(f[:, None], taylor_velocity(ops.grad1, v_ext, shift), P.v[:n])
        ops.apply(P, shift, f, T)

    def _check(self, P, fluid, t, step_no, halo):
        """Stop on every rank with the first rank's diagnostic (:func:`~sph2mpi.isph.checks.problem`)."""
        z_low = halo.min(float(P.x[:P.n_owned, 1].min()))
        message = checks.problem(P, fluid, t, step_no, z_low, self.case.domain, self.dx,
                                 self.escape, self.case.physics)
        message = halo.first_error(message)
        if message is not None:
            raise UnstableRun(message)
