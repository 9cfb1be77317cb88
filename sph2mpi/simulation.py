"""A case made ready to run: ``load_case(dict_or_path) -> Simulation``; ``Simulation.run()``.

The time loop, the output cadence (HDF5 frames, gauges), the progress line and the monitors. A run
that goes unstable or whose pressure solve fails stops with the diagnostic of
:class:`~sph2mpi.isph.UnstableRun` / :class:`~sph2mpi.ppe.PPEError`, after writing the state at
failure as a last frame; every frame written before stays readable.
"""

import math
import sys
import time as _time
from dataclasses import dataclass

import numpy as np

from . import diagnostics, ppe
from .case import Case, CaseError, parse_case
from .isph import ISPH, StepConfig, UnstableRun
from .kernels import get_kernel
from .parallel import SlabDecomposition
from .ppe import PPEError, PressureSolver
from .particles import FLUID
from .scene import Region, build_scene, column_weights


def load_case(source, comm=None):
    """Parse and validate a case (path, mapping or :class:`~sph2mpi.case.Case`) and build its
    scene; nothing runs yet. Raises :class:`~sph2mpi.case.CaseError` for bad input."""
    case = source if isinstance(source, Case) else parse_case(source)
    return Simulation(case, comm)


@dataclass
class RunSummary:
    """What a run did."""

    time: float
    steps: int
    frames: int
    wall_seconds: float
    particle_steps_per_second: float
    ksp_iterations_mean: float
    max_speed: float
    output: str


class Simulation:
    """A scene, its ISPH stepper and its output (ARCHITECTURE.md ``simulation.py``)."""

    def __init__(self, case, comm=None):
        self.case = case
        self.transform = case.transform.build()
        res = case.resolution
        self.kernel = get_kernel(res.kernel)
        self.dx = res.dx
        self.h = res.smoothing_length
        d = case.domain
        try:
            # ghost width: the support plus one spacing, because OPS searches neighbours again
            # after the particles moved (< 0.2 dx per step: CFL 0.1 plus the 0.1 dx limiter)
            self.dec = SlabDecomposition(comm, d.x_min, d.x_max,
                                         self.kernel.support_radius(self.h) + self.dx)
        except ValueError as exc:
            raise CaseError(f"domain/resolution: {exc}") from None
        regions = [Region(r.x[0], r.x[1], r.level, tuple(r.velocity)) for r in case.fluid]
        try:
            xc, weight = column_weights(self.transform, d.x_min, d.x_max, self.dx, regions)
            self.dec.set_edges_by_weight(xc + 0.5 * self.dx, weight)
            e = self.dec.edges
            self.particles = build_scene(self.transform, d.x_min, d.x_max, d.z_top, self.dx,
                                         res.n_wall_layers, regions,
                                         x_range=(e[self.dec.rank], e[self.dec.rank + 1]))
        except ValueError as exc:
            raise CaseError(f"domain/resolution: {exc}") from None
        self.n_global = self.dec.sum(self.particles.n)
        st = case.stabilisation
        fs = case.free_surface
        tm = case.time
        self.config = StepConfig(
            transform=self.transform, kernel=self.kernel, dx=self.dx, h=self.h,
            x_min=d.x_min, x_max=d.x_max, z_top=d.z_top, wall_layers=res.n_wall_layers,
            rho=case.physics.rho, nu=case.physics.nu, gravity=case.physics.gravity,
            scheme=case.scheme, moments=case.moments, fs_threshold=fs.threshold, fs_splash=fs.splash,
            fs_min_neighbors=fs.min_neighbors, fs_scan=fs.scan, gamma=st.gamma,
            ops=st.ops.enabled, ops_A=st.ops.A, ops_R=st.ops.R, ops_n=st.ops.n,
            ops_max_shift=st.ops.max_shift, ds=st.ds.enabled, ds_d=st.ds.d_ds,
            xsph=st.xsph.enabled, xsph_eps=st.xsph.epsilon,
            xsph_target=st.xsph.target, cfl=tm.cfl, viscous=tm.viscous,
            gravity_wave=tm.gravity_wave, dt_max=tm.dt_max, fixed_dt=tm.fixed_dt)
        self.t = 0.0
        self.step_no = 0
        self.stepper = None
        self.last_info = None
        self.imbalance = self.dec.imbalance(int(np.count_nonzero(self.particles.fluid)))

    # ------------------------------------------------------------------------------------------
    @property
    def n_particles(self):
        """Global number of particles (constant)."""
        return self.n_global

    def _ensure_stepper(self):
        if self.stepper is None:
            self.stepper = ISPH(self.config, PressureSolver(dict(self.case.solver), self.dec.comm))
        return self.stepper

    def step(self):
        """One time step (collective): migrate, rebalance every ``parallel.rebalance_every`` steps
        when needed, build the ghost layer, advance; returns the :class:`~sph2mpi.isph.StepInfo`."""
        s = self._ensure_stepper()
        dec = self.dec
        P = dec.migrate(self.particles)
        par = self.case.parallel
        if dec.size > 1 and self.step_no % par.rebalance_every == 0:
            self.imbalance = dec.imbalance(int(np.count_nonzero(P.kind == FLUID)))
            if self.imbalance > par.max_imbalance:
                P = dec.balance(P)
                self.imbalance = dec.imbalance(int(np.count_nonzero(P.kind == FLUID)))
        dt = s.time_step(P, reduce_min=dec.min)
        G, halo = dec.halo(P)
        self.particles = G                      # if the step fails, its state is written as is
        self._failing = (self.t + dt, self.step_no + 1)
        info = s.step(G, dt, self.t, self.step_no, halo)
        self.particles = G.subset(np.arange(G.n_owned)) if G.n_owned < G.n else G
        self.t += dt
        self.step_no += 1
        self.last_info = info
        return info

    def fields(self):
        """The output fields the case asks for (METHOD.md §6.4: real positions and velocities)."""
        P = self.particles
        n = P.n_owned
        everything = {
            "position": lambda: P.x[:n],
            "velocity": lambda: P.v[:n],
            "pressure": lambda: P.p[:n],
            "kind": lambda: P.kind[:n],
            "id": lambda: P.gid[:n],
            "volume": lambda: P.vol[:n],
            "analysis_position": lambda: np.column_stack(
                (P.x[:n, 0], self.transform.to_analysis(P.x[:n, 0], P.x[:n, 1]))),
            "free_surface": lambda: (self.stepper.last_surface if self.stepper is not None and
                                     self.stepper.last_surface is not None
                                     else np.zeros(n, dtype=bool)),
        }
        names = set(self.case.output.fields) | {"position"}
        local = {k: np.array(everything[k]()) for k in everything if k in names}
        return self.dec.gather(local, P.gid[:n])          # rank 0: sorted by global id

    def gauge_values(self):
        """Water levels at the gauges (collective; the value on rank 0)."""
        g = self.case.output.gauges
        if not g:
            return np.zeros(0)
        P = self.particles
        rc = self.kernel.support_radius(self.h)
        xs = np.array([x.x for x in g])
        near = (P.kind == FLUID) & (np.min(np.abs(P.x[:, 0][:, None] - xs[None, :]), axis=1)
                                    <= self.dx + rc)
        got = self.dec.gather({"x": P.x[near], "v": P.v[near], "p": P.p[near],
                               "kind": P.kind[near], "vol": P.vol[near]}, P.gid[near])
        if got is None:
            return None
        from .particles import Particles
        Q = Particles(got["x"], got["v"], got["p"], got["kind"], np.arange(len(got["x"])),
                      got["vol"])
        return diagnostics.water_levels(Q, self.transform, xs, self.dx, rc)

    # ------------------------------------------------------------------------------------------
    def run(self, end=None, max_steps=None, write=True, quiet=False, stream=None):
        """Advance to ``end`` (default: the case's ``time.end``) or ``max_steps`` steps.

        Writes frames every ``output.interval`` (and at t = 0 and at the end), gauges every
        ``output.gauge_interval`` (default every step), a progress line at most every
        ``output.progress_interval`` wall seconds on rank 0 unless ``quiet``.
        """
        from .output import RunWriter
        case = self.case
        end = case.time.end if end is None else float(end)
        stream = sys.stdout if stream is None else stream
        self._ensure_stepper()
        writer = None
        root = self.dec.is_root
        problem = None
        if write and root:
            try:
                writer = RunWriter(str(case.output_dir), case.name, case.source,
                                   attrs={"n_particles": self.n_global, "dx": self.dx,
                                          "scheme": case.scheme, "transform": case.transform.kind},
                                   gauges=[(g.name, g.x) for g in case.output.gauges])
            except OSError as exc:
                problem = (f"output.directory: cannot write the run files into "
                           f"{str(case.output_dir)!r}: {exc.strerror or exc}")
        problem = self.dec.first_error(problem)              # every rank stops, not only rank 0
        if problem is not None:
            raise CaseError(problem.split("] ", 1)[-1])
        out_dt = case.output.interval
        g_dt = case.output.gauge_interval
        next_frame = self.t
        next_gauge = self.t
        frames = 0
        its = []
        t_wall = _time.perf_counter()
        last_print = -math.inf
        steps0 = self.step_no
        try:
            while True:
                if write and self.t >= next_gauge - 1e-12 and case.output.gauges:
                    with ppe.event("output"):
                        values = self.gauge_values()
                        if writer is not None:
                            writer.write_gauges(self.t, values)
                    next_gauge = self.t if g_dt is None else next_gauge + g_dt
                if write and self.t >= next_frame - 1e-12:
                    with ppe.event("output"):
                        fields = self.fields()
                        if writer is not None:
                            writer.write_frame(self.t, self.step_no, fields)
                    frames += 1
                    next_frame += out_dt
                done = self.t >= end - 1e-12 or (max_steps is not None and
                                                 self.step_no - steps0 >= max_steps)
                if done:
                    break
                info = self.step()
                its.append(info.ksp_iterations)
                now = _time.perf_counter()
                if not quiet and root and now - last_print >= case.output.progress_interval:
                    last_print = now
                    print(self._progress(end, now - t_wall, self.step_no - steps0), file=stream,
                          flush=True)
            if write and frames and self.t > next_frame - out_dt + 1e-12:
                fields = self.fields()
                if writer is not None:
                    writer.write_frame(self.t, self.step_no, fields)
                frames += 1
        except (UnstableRun, PPEError) as exc:
            if write:                           # the state the failing step left, at its time
                fields = self.fields()
                t_fail, step_fail = getattr(self, "_failing", (self.t, self.step_no))
                if writer is not None:
                    writer.write_frame(t_fail, step_fail, fields)
                    writer.close()
                exc.args = (f"{exc.args[0]}; the state at failure is the last frame of "
                            f"{case.output_dir / (case.name + '.h5')}",)
            raise
        finally:
            if writer is not None:
                writer.close()
        wall = _time.perf_counter() - t_wall
        nsteps = self.step_no - steps0
        if not quiet and root:
            print(self._progress(end, wall, nsteps), file=stream, flush=True)
        return RunSummary(self.t, nsteps, frames, wall,
                          self.n_global * nsteps / wall if wall > 0 else 0.0,
                          float(np.mean(its)) if its else 0.0,
                          self.dec.max(diagnostics.max_speed(self.particles)),
                          str(case.output_dir / (case.name + ".h5")) if write else "")

    def _progress(self, end, wall, nsteps):
        info = self.last_info
        rate = self.n_global * nsteps / wall if wall > 0 else 0.0
        remaining = (end - self.t) / max(self.t, 1e-300) * wall if self.t > 0 else float("nan")
        eta = "--:--:--" if not math.isfinite(remaining) else _hms(max(remaining, 0.0))
        if info is None:
            return f"t = {self.t:.4f}/{end:g} s  step {self.step_no}"
        return (f"t = {self.t:.4f}/{end:g} s  step {self.step_no}  dt {info.dt:.2e}  "
                f"KSP {info.ksp_iterations}  |v|max {info.max_speed:.2e} m/s  "
                f"{rate:.3g} particle-steps/s  ETA {eta}"
                + (f"  imbalance {100 * self.imbalance:.0f}%" if self.dec.size > 1 else ""))


def _hms(seconds):
    s = int(round(seconds))
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"
