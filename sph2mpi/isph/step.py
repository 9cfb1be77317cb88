"""One projection-ISPH time step with the stabilised PPE (METHOD.md §5, seed eqs. 1-4 and 9).

neighbours -> free-surface indicators -> operators (scheme) -> dummy velocities -> viscosity ->
predictor -> divergence -> PPE (Dirichlet p = 0 on the free surface, Neumann/hydrostatic wall rows)
-> pressure gradient and correction -> DS -> XSPH advection velocity -> position update (real
space) -> OPS shifting -> wall reflection safety net -> stability checks.

Every per-particle operation is a numpy array expression, a sparse mat-vec or a numba kernel.
"""

from dataclasses import dataclass
from time import perf_counter

import numpy as np
import scipy.sparse as sp

from sph2mpi.isph import schemes
from sph2mpi.parallel import pressure_solver as ppe
from sph2mpi.isph.stabilisation import ds_velocity
from sph2mpi.core.kernels import Kernel
from sph2mpi.core.neighbours import build_neighbors
from sph2mpi.core.operators import Stencil, indicators, interpolation, surface_scan
from sph2mpi.isph.shifting import ops_shift, surface_normals, taylor_velocity
from sph2mpi.core.particles import FLUID
from sph2mpi.isph.boundaries import shepard as _shepard, wall_normal_mirror
from sph2mpi.isph.free_surface import surface_pressure
from sph2mpi.parallel.pressure_solver import sort_rows


class UnstableRun(RuntimeError):
    """The run went unstable; the message says where (particle, position) and when (step, time)."""




@dataclass(frozen=True)
class StepConfig:
    """Everything a step needs (built from the case by :mod:`sph2mpi.simulation`)."""

    transform: object
    kernel: Kernel
    dx: float                    # analysis spacing
    h: float                     # smoothing length
    x_min: float
    x_max: float
    z_top: float
    wall_layers: int
    rho: float
    nu: float
    gravity: float
    scheme: str = "proposed"
    moments: str = "real"
    particle_mass: str = "constant"
    fs_threshold: float = 1.7
    fs_splash: float = 0.4
    fs_min_neighbors: int = 8
    fs_scan: bool = False
    fs_pressure: str = "zero"
    gamma: float = 0.0
    ops: bool = False
    ops_A: float = 2.0
    ops_R: float = 0.2
    ops_n: int = 4
    ops_max_shift: float = 0.1
    ops_velocity: bool = False
    ds: bool = False
    ds_d: float = 0.8
    xsph: bool = False
    xsph_eps: float = 0.05
    xsph_target: str = "velocity"
    xsph_walls: str = "none"
    cfl: float = 0.1
    viscous: float = 0.125
    gravity_wave: float = 0.25
    dt_max: float = 5e-4
    fixed_dt: bool = False
    wall_source: str = "copy"

    @property
    def support(self):
        return self.kernel.support_radius(self.h)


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
    """The stabilised projection ISPH step of METHOD.md §5 for one rank's particles."""

    def __init__(self, cfg, solver):
        self.cfg = cfg
        self.solver = solver
        self.n0 = reference_density(cfg.kernel, cfg.dx, cfg.h)
        self.g_vec = np.array([0.0, -cfg.gravity])
        # beyond this a fluid particle has left the scene (outside the dummy layers)
        self._escape = cfg.wall_layers * cfg.dx
        self.last_surface = None
        self.timings = {"neighbours": 0.0, "operators": 0.0, "step (rest)": 0.0}

    # ------------------------------------------------------------------------------------------
    def analysis(self, P):
        """Analysis positions ``(x, alpha z + beta)`` of all rows (METHOD.md eq. 16)."""
        x, z = P.x[:, 0], P.x[:, 1]
        return np.column_stack((x, self.cfg.transform.to_analysis(x, z)))

    def time_step(self, P, reduce_min=None):
        """``dt = min(C dx/max|v_hat|, c_nu dx^2/(nu max(alpha^2+s^2)), c_g sqrt(h/(alpha_max g)),
        dt_max)`` over fluid particles (METHOD.md §5.1); ``dt_max`` when ``fixed_dt``.
        ``reduce_min`` makes the value global (the minimum over ranks)."""
        c = self.cfg
        if c.fixed_dt:
            return c.dt_max
        if reduce_min is not None:
            return reduce_min(self.time_step(P))
        f = P.kind[:P.n_owned] == FLUID
        x, z = P.x[:P.n_owned][f, 0], P.x[:P.n_owned][f, 1]
        T = c.transform
        u, w = P.v[:P.n_owned][f, 0], P.v[:P.n_owned][f, 1]
        uh, wh = T.velocity_to_analysis(x, z, u, w)
        vmax = float(np.sqrt(np.max(uh * uh + wh * wh, initial=0.0)))
        alpha = T.alpha(x)
        s = T.s(x, z)
        dt = c.dt_max
        if vmax > 0:
            dt = min(dt, c.cfl * c.dx / vmax)
        stretch = float(np.max(alpha * alpha + s * s, initial=1.0))
        if c.nu > 0:
            dt = min(dt, c.viscous * c.dx * c.dx / (c.nu * stretch))
        if c.gravity > 0:
            dt = min(dt, c.gravity_wave * np.sqrt(c.h / (float(np.max(alpha, initial=1.0)) * c.gravity)))
        return dt

    # ------------------------------------------------------------------------------------------
    def step(self, P, dt, t=0.0, step_no=0, halo=None):
        """Advance the owned rows of ``P`` by ``dt`` in place; returns a :class:`StepInfo`.

        ``P`` holds the owned particles followed by ghosts; ``halo`` (a
        :class:`~sph2mpi.parallel.slabs.Halo`) refreshes ghost values from their owners and gives the
        global PPE row of every particle. Without it the step is serial (no ghosts).
        """
        c = self.cfg
        T = c.transform
        n = P.n_owned
        halo = _SerialHalo(n) if halo is None else halo
        fluid = P.kind == FLUID
        wall = ~fluid
        fo, wo = fluid[:n], wall[:n]
        x, z = P.x[:, 0], P.x[:, 1]
        t_start = perf_counter()
        solver_before = sum(self.solver.timings.values())
        pos_hat = self.analysis(P)
        with ppe.event("neighbours"):
            nl = build_neighbors(pos_hat, c.support, n_owned=n)
        if c.moments == "real":
            xo, zo = x[:n], z[:n]
            st = Stencil(nl, pos_hat, P.vol, c.kernel, c.h, moment_pos=P.x, moment_map=np.column_stack(
                (np.broadcast_to(T.s(xo, zo), (n,)), np.broadcast_to(T.alpha(xo), (n,)))))
        else:
            st = Stencil(nl, pos_hat, P.vol, c.kernel, c.h)
        t_nl = perf_counter()
        with ppe.event("operators"):
            div_r, number_density = indicators(st)
            splash = fo & ((div_r < c.fs_splash) | (nl.counts < c.fs_min_neighbors))
            surface = fo & (div_r < c.fs_threshold)
            if c.fs_scan:
                xo, zo = x[:n], z[:n]
                surface = splash | surface_scan(st, surface, fluid, P.x, T.s(xo, zo), T.alpha(xo))
            self.last_surface = surface
            ops = schemes.build(c.scheme, st, T, x[:n], z[:n], splash)
            shepard = _shepard(ops.interp, fluid, wo)
        t_ops = perf_counter()
        row = np.repeat(np.arange(n), np.diff(nl.indptr))
        flags = halo.refresh(_extend(np.column_stack((surface, splash)).astype(np.int8), P.n))
        surface_all, splash_all = flags[:, 0].astype(bool), flags[:, 1].astype(bool)

        # viscous term with no-slip dummy velocities v_w = 2 v_wall - sum_f w_wf v_f (steps 3-4)
        v = P.v
        v_copy = shepard @ np.where(fluid[:, None], v, 0.0)     # Shepard copy of v^N at the dummies
        v_visc = v.copy()
        v_visc[:n][wo] = -v_copy[wo]
        halo.refresh(v_visc)
        visc = c.nu * np.column_stack((ops.lap @ v_visc[:, 0], ops.lap @ v_visc[:, 1]))
        # predictor (step 5); dummies copy it, zero gradient (step 6, note A)
        vstar = v.copy()
        vstar[:n][fo] = v[:n][fo] + dt * (visc[fo] + self.g_vec)
        halo.refresh(vstar)
        vstar[:n][wo] = (shepard @ np.where(fluid[:, None], vstar, 0.0))[wo]
        if c.wall_source == "impermeable":
            vstar[:n] += wall_normal_mirror(T, x[:n], z[:n], pos_hat[:n], v_copy, wo,
                                            c.x_min, c.x_max)
        halo.refresh(vstar)
        div = ops.divergence(vstar)

        # PPE rows (step 8)
        interior = fo & ~surface
        has_fluid = np.asarray(shepard.sum(axis=1)).ravel() > 0.5
        wall_rows = wo & has_fluid
        data = np.where(interior[row], ops.lap.data, 0.0)
        data -= np.where(wall_rows[row], shepard.data, 0.0)
        data[nl.diag[~interior]] = 1.0
        rhs = np.zeros(n)
        near_surface = (st.csr(np.ones(nl.nnz)) @ surface_all.astype(float)) > 0
        gamma = np.where(near_surface, 0.0, c.gamma)
        rhs[interior] = (c.rho / dt * div + gamma * c.rho * (1.0 - number_density / self.n0)
                         / dt ** 2)[interior]
        rhs[wall_rows] = (c.rho * c.gravity * (shepard @ z - z[:n]))[wall_rows]
        if c.fs_pressure in ("half_cell", "half_particle"):
            rhs[surface & ~splash] = surface_pressure(c, x[:n], P.vol[:n],
                                                      c.fs_pressure)[surface & ~splash]
        indptr, cols, data = sort_rows(nl.indptr, halo.ppe_rows[nl.indices], data)
        P.p[:n] = self.solver.solve(indptr, cols, data, rhs, P.p[:n], n_global=halo.n_global,
                                    step=step_no, time=t)
        halo.refresh(P.p)

        # correction with the scheme's pressure gradient (steps 9-10)
        grad_p = ops.pressure_gradient(P.p)
        vnew = np.zeros_like(vstar)
        vnew[:n][fo] = vstar[:n][fo] - dt / c.rho * grad_p[fo]
        if c.ds:                                              # step 11
            mass = c.rho * P.vol / T.alpha(x)
            dvh = ds_velocity(st, mass, fluid, c.ds_d * c.dx, dt)
            vnew[:n, 0] += dvh[:, 0]
            vnew[:n, 1] += (dvh[:, 1] - ops.s * dvh[:, 0]) / ops.alpha
        v_adv = vnew[:n]
        if c.xsph:                                            # step 12 (XSPH)
            halo.refresh(vnew)
            W = ops.interp
            if c.xsph_walls == "mirror":   # dummies carry the mirrored (no-slip) velocity
                others = vnew.copy()
                others[:n][wo] = -(shepard @ np.where(fluid[:, None], vnew, 0.0))[wo]
                halo.refresh(others)
                wsum = np.asarray(W.sum(axis=1)).ravel()
            else:                          # fluid neighbours only
                others = np.where(fluid[:, None], vnew, 0.0)
                wsum = W @ fluid.astype(float)
            smooth = np.column_stack((W @ others[:, 0] - wsum * vnew[:n, 0],
                                      W @ others[:, 1] - wsum * vnew[:n, 1]))
            v_adv = vnew[:n].copy()
            v_adv[fo] += c.xsph_eps * smooth[fo]
        P.v[:n] = v_adv if c.xsph and c.xsph_target == "velocity" else vnew[:n]
        # position update in real space (step 13)
        alpha_before = T.alpha(x[:n].copy())
        P.x[:n][fo] += dt * v_adv[fo]
        if c.ops:                                             # step 14
            self._shift(P, fluid, dt, surface_all, splash_all, halo)
        self._reflect(P, fluid[:n])
        if c.particle_mass == "constant":   # V_hat = alpha(x) m / rho0 (METHOD.md §8 item 2 (b))
            P.vol[:n][fo] *= (T.alpha(x[:n]) / alpha_before)[fo]
        self._check(P, fo, t + dt, step_no, halo)
        speed = halo.max(float(np.sqrt(np.max(np.sum(P.v[:n][fo] ** 2, axis=1), initial=0.0))))
        t_end = perf_counter()
        self.timings["neighbours"] += t_nl - t_start
        self.timings["operators"] += t_ops - t_nl
        self.timings["step (rest)"] += (t_end - t_ops) - (sum(self.solver.timings.values())
                                                          - solver_before)
        return StepInfo(dt, self.solver.iterations, int(halo.sum(int(surface.sum()))),
                        int(halo.sum(int(splash.sum()))), int(halo.sum(ops.grad1.n_fallback)),
                        int(halo.sum(ops.hessian.n_fallback)), speed)

    # ------------------------------------------------------------------------------------------
    def _shift(self, P, fluid, dt, surface, splash, halo):
        """OPS at the new positions (new neighbour search), analysis space (METHOD.md §7.1)."""
        from sph2mpi.core.operators import gradient1
        c = self.cfg
        T = c.transform
        n = P.n_owned
        halo.refresh(P.x)                      # the owners moved the ghosts too
        pos_hat = self.analysis(P)
        nl = build_neighbors(pos_hat, c.support, n_owned=n)
        st = Stencil(nl, pos_hat, P.vol, c.kernel, c.h)
        g1 = gradient1(st)
        W = interpolation(st, include_self=False)
        conc = halo.refresh(_extend(W @ np.ones(P.n), P.n))
        normal = halo.refresh(_extend(surface_normals(g1, conc), P.n))
        x, z = P.x[:n, 0], P.x[:n, 1]
        uh, wh = T.velocity_to_analysis(x, z, P.v[:n, 0], P.v[:n, 1])
        shift = ops_shift(st, normal, surface, splash, fluid, np.hypot(uh, wh), dt, c.dx,
                          c.ops_A, c.ops_R, c.ops_n, c.ops_max_shift)
        f = fluid[:n]
        if c.ops_velocity:          # v += (dr_hat . grad_hat) v; dummies: Shepard-extended fluid v
            v_ext = halo.refresh(P.v.copy())
            wo = ~f
            v_ext[:n][wo] = (_shepard(W, fluid, wo) @ np.where(fluid[:, None], v_ext, 0.0))[wo]
            halo.refresh(v_ext)
            P.v[:n] = np.where(f[:, None], taylor_velocity(g1, v_ext, shift), P.v[:n])
        xh = pos_hat[:n, 0] + shift[:, 0]
        zh = pos_hat[:n, 1] + shift[:, 1]
        P.x[:n, 0] = np.where(f, xh, P.x[:n, 0])
        P.x[:n, 1] = np.where(f, T.to_real(xh, zh), P.x[:n, 1])

    def _reflect(self, P, fluid):
        """Safety net (METHOD.md §5 step 15): mirror owned fluid particles (mask ``fluid``) that
        crossed the analysis bed or a side wall back inside and reverse their normal velocity."""
        c = self.cfg
        T = c.transform
        idx = np.flatnonzero(fluid)
        x, z = P.x[idx, 0], P.x[idx, 1]
        u, w = P.v[idx, 0], P.v[idx, 1]
        lo, hi = x < c.x_min, x > c.x_max
        x = np.where(lo, 2 * c.x_min - x, np.where(hi, 2 * c.x_max - x, x))
        u = np.where(lo | hi, -u, u)
        zh = T.to_analysis(x, z)
        uh, wh = T.velocity_to_analysis(x, z, u, w)
        below = zh < 0
        zh = np.where(below, -zh, zh)
        wh = np.where(below, -wh, wh)
        z = T.to_real(x, zh)
        P.x[idx, 0], P.x[idx, 1] = x, z
        P.v[idx, 0], P.v[idx, 1] = T.velocity_to_real(x, z, uh, wh)

    def _check(self, P, fluid, t, step_no, halo):
        """Stop (on every rank) with a diagnostic when the state is not finite, a particle escaped
        the scene, a fluid speed exceeds 20 sqrt(g H) (H = wall top - lowest particle), or the
        pressure blew up (|p| > 100 rho g H)."""
        message = self._problem(P, fluid, t, step_no, halo.min(float(P.x[:P.n_owned, 1].min())))
        message = halo.first_error(message)
        if message is not None:
            raise UnstableRun(message)

    def _problem(self, P, fluid, t, step_no, z_low):
        c = self.cfg
        n = P.n_owned
        X, V, Pp = P.x[:n], P.v[:n], P.p[:n]
        bad = ~np.all(np.isfinite(X), axis=1) | ~np.all(np.isfinite(V), axis=1) | ~np.isfinite(Pp)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            return (f"non-finite state at step {step_no}, t = {t:.6g} s: particle "
                    f"{P.gid[i]}, x = {_fmt(X[i])}, v = {_fmt(V[i])}, p = {Pp[i]:.4g} "
                    f"({int(bad.sum())} particles affected)")
        out = fluid & ((X[:, 0] < c.x_min - self._escape) | (X[:, 0] > c.x_max + self._escape))
        if out.any():
            i = int(np.flatnonzero(out)[0])
            return (f"particle {P.gid[i]} escaped through a side wall at step {step_no}, "
                    f"t = {t:.6g} s: x = {_fmt(X[i])}, v = {_fmt(V[i])}")
        depth = max(c.z_top - z_low, c.dx)
        v_limit = 20.0 * np.sqrt(max(c.gravity, 1.0) * depth)     # 20x the fastest gravity wave
        speed = np.sqrt(np.sum(V * V, axis=1))
        fast = fluid & (speed > v_limit)
        if fast.any():
            i = int(np.flatnonzero(fast)[np.argmax(speed[fast])])
            return (f"velocity above the bound at step {step_no}, t = {t:.6g} s: |v| = "
                    f"{speed[i]:.4g} m/s > {v_limit:.3g} m/s (20 sqrt(g H)) at particle {P.gid[i]}, "
                    f"x = {_fmt(X[i])}")
        p_scale = c.rho * max(c.gravity, 1.0) * depth
        big = np.abs(Pp) > 100.0 * p_scale
        if big.any():
            i = int(np.argmax(np.abs(Pp)))
            return (f"pressure blow-up at step {step_no}, t = {t:.6g} s: p = {Pp[i]:.4g} Pa "
                    f"at particle {P.gid[i]}, x = {_fmt(X[i])} (limit {100 * p_scale:.3g} Pa)")
        return None


class _SerialHalo:
    """The halo of a run without ghosts: nothing to refresh, local rows are global rows."""

    def __init__(self, n):
        self.n_global = n
        self.ppe_rows = np.arange(n)

    def refresh(self, arr):
        return arr

    def max(self, v):
        return v

    def min(self, v):
        return v

    def sum(self, v):
        return v

    def first_error(self, message):
        return message




def _extend(a, n):
    """``a`` (owned rows) padded with zero ghost rows to ``n`` rows."""
    out = np.zeros((n,) + a.shape[1:], dtype=a.dtype)
    out[:len(a)] = a
    return out




def _fmt(a):
    return "(" + ", ".join(f"{float(x):.4g}" for x in a) + ")"
