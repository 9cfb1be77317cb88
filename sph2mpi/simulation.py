"""A case made ready to run: ``load_case(dict_or_path) -> Simulation``; ``Simulation.run()``.

The time loop, the output cadence (HDF5 frame files, gauges), the progress line and the monitors. A run
that goes unstable or whose pressure solve fails stops with the diagnostic of
:class:`~sph2mpi.isph.step.UnstableRun` / :class:`~sph2mpi.parallel.pressure_solver.PPEError`, after writing the state at
failure as a last frame; every frame written before stays readable.
"""

import math
import os
import re
import sys
import time as _time
from dataclasses import dataclass

import numpy as np

from sph2mpi.io import diagnostics
from sph2mpi.io.fields import RESTART_FIELDS
from sph2mpi.case import Case, CaseError, parse_case
from sph2mpi.io.diagnostics import SHORELINE_COLUMNS
from sph2mpi.isph import refinement
from sph2mpi.isph.step import ISPH, UnstableRun
from sph2mpi.core.kernels import get_kernel
from sph2mpi.parallel.slabs import SlabDecomposition
from sph2mpi.parallel.pressure_solver import PPEError, PressureSolver
from sph2mpi.parallel.profiling import phase
from sph2mpi.core.particles import FLUID, Particles, column_order
from sph2mpi.scene.layout import Region, build_scene, column_weights
from sph2mpi.scene.waves import initial_wave




#: how far (in dx) a particle may stray past its slab before the strays migrate
#: (:class:`~sph2mpi.parallel.slabs.SlabDecomposition`; docs/performance.md)
MIGRATION_MARGIN = 1.0


def load_case(source, comm=None, quick=False, overrides=None):
    """Parse and validate a case (path, mapping or :class:`~sph2mpi.case.Case`) and build its
    scene; nothing runs yet. ``quick``: its coarse, short ``quick:`` variant; ``overrides``: case
    keys merged over it (``--set``). Raises :class:`~sph2mpi.case.CaseError` for bad input."""
    case = source if isinstance(source, Case) else parse_case(source, quick=quick,
                                                              overrides=overrides)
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
            # after the particles moved (< 0.2 dx per step: CFL 0.1 plus the 0.1 dx limiter),
            # plus the margin particles may stray past their slab (migration every few steps)
            self.dec = SlabDecomposition(comm, d.x_min, d.x_max,
                                         self.kernel.support_radius(self.h) + self.dx,
                                         margin=MIGRATION_MARGIN * self.dx)
        except ValueError as exc:
            raise CaseError(f"domain/resolution: {exc}") from None
        regions = [Region(r.x[0], r.x[1], r.level, tuple(r.velocity),
                          initial_wave(r, case.transform.build_bottom(), case.physics.gravity),
                          rows=r.wave.rows)
                   for r in case.fluid]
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
        self.next_id = self.n_global            # the id of the next particle a split makes
        self.splits = self.merges = 0           # refinement: this run's splits and merges
        self.t = 0.0
        self.step_no = 0
        self._schedule = None                   # (next frame, next gauge) times after a restart
        self._resume = None                     # the frame index a restart continues after, if own
        self.stepper = None
        self.last_info = None
        self._reorder_due = True                # column order from the first step
        self.imbalance = self.dec.imbalance(int(np.count_nonzero(self.particles.fluid)))

    # ------------------------------------------------------------------------------------------
    @property
    def n_particles(self):
        """Global number of particles (constant unless ``refinement.enabled``)."""
        return self.n_global

    def _ensure_stepper(self):
        if self.stepper is None:
            self.stepper = ISPH(self.case, PressureSolver(dict(self.case.solver), self.dec.comm),
                                self.transform)
        return self.stepper

    def step(self, until=None):
        """One time step (collective): migrate, split and merge (``refinement.enabled``),
        rebalance every ``parallel.rebalance_every`` steps when needed, build the ghost layer,
        advance; returns the :class:`~sph2mpi.isph.step.StepInfo`.
        ``until``: a time not to step past: the step ends on it when it is at most one step away
        and takes half the remaining time when it is less than two steps away (so the last step
        is never a sliver); both within 1e-9 dt, so that rounding in the accumulated time does not
        change the steps: a run that ends at t1 steps as one going on past t1 does, bit for bit."""
        s = self._ensure_stepper()
        dec = self.dec
        P = dec.migrate(self.particles)
        moved = P is not self.particles        # particles changed rank (migrate's contract)
        if self.case.refinement.enabled:
            Q = self._refine(P)
            moved, P = moved or Q is not P, Q
        par = self.case.parallel
        if dec.size > 1 and self.step_no % par.rebalance_every == 0:
            self.imbalance = dec.imbalance(int(np.count_nonzero(P.kind == FLUID)))
            if self.imbalance > par.max_imbalance:
                P, moved = dec.balance(P), True
                self.imbalance = dec.imbalance(int(np.count_nonzero(P.kind == FLUID)))
        every = par.reorder_every
        reorder = every > 0 and (moved or self._reorder_due or self.step_no % every == 0)
        if reorder:
            with phase("reorder"):
                P = P.subset(column_order(P.x, P.gid, s.dx))
        if moved or reorder:
            s.solver.invalidate()               # the PPE's rows are other particles now
        self._reorder_due = False
        dt = dt_nominal = s.time_step(P, reduce_min=dec.min)
        lands = False
        if until is not None:
            rest = until - self.t
            if rest <= dt * (1.0 + 1e-9):
                lands = True                    # a step within rounding of the rest keeps its dt
                if rest < dt * (1.0 - 1e-9):    # (so the state equals that of a run going on)
                    dt = rest
            elif rest < 2.0 * dt * (1.0 - 1e-9):
                dt = 0.5 * rest
        G, halo = dec.halo(P)
        self.particles = G                      # if the step fails, its state is written as is
        self._failing = (self.t + dt, self.step_no + 1)
        info = s.step(G, dt, self.t, self.step_no, halo, dt_nominal=dt_nominal)
        self.particles = G.subset(np.arange(G.n_owned)) if G.n_owned < G.n else G
        self.t = until if lands else self.t + dt
        self.step_no += 1
        self.last_info = info
        return info

    def _refine(self, P):
        """Split and merge (:func:`sph2mpi.isph.refinement.refine`; collective): the owned
        particles after the pass, ``P`` itself when nothing changed on any rank."""
        r, dec, dx = self.case.refinement, self.dec, self.dx
        with phase("refinement"):
            todo = dec.sum(np.array([refinement.split_rows(P.vol, P.kind, dx, r.split_above).size,
                                     refinement.merge_candidates(P.vol, P.kind, dx,
                                                                 r.merge_below).size]))
            if not todo.any():
                return P
            splits = []

            def new_ids(parents):               # deterministic: by parent id over every rank
                every = dec.all_sorted(parents)
                splits.append(len(every))
                return self.next_id + np.searchsorted(every, parents)

            Q = refinement.refine(dec.halo(P)[0], self.transform, dx, r.split_above,
                                  r.merge_below, self.case.stabilisation.ds.d_ds * dx, new_ids)
            n_before, self.n_global = self.n_global, dec.sum(P.n if Q is None else Q.n)
            self.next_id += splits[0]
            self.splits += splits[0]
            self.merges += splits[0] - (self.n_global - n_before)
            if dec.sum(int(Q is not None)) == 0:
                return P
            return P.subset(np.arange(P.n)) if Q is None else Q   # new on every rank: moved

    def restart(self, path):
        """Continue from a frame of a run (collective): :func:`sph2mpi.io.restart.restart`."""
        from sph2mpi.io.restart import restart
        return restart(self, path)

    def _sort_owned(self):
        """Order the owned particles by global id (at every frame): a restart from that frame
        deals them out in this order, so the two runs sum in the same order from there on; and
        both build a new PPE preconditioner at their next step (a restart starts with one), and
        both start the next solve from the frame's pressure (a frame does not hold the pressure's
        rate, ``Particles.p_rate``)."""
        if self.stepper is not None:
            self.stepper.solver.invalidate()
        self._reorder_due = True                # column order at the next step, as after a restart
        P = self.particles
        P.p_rate[:] = 0.0
        order = np.argsort(P.gid[:P.n_owned], kind="stable")
        if np.all(order[1:] > order[:-1]):
            return
        self.particles = P.subset(order)
        st = self.stepper
        if st is not None and st.last_surface is not None and len(st.last_surface) == len(order):
            st.last_surface = st.last_surface[order]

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
        names = set(self.case.output.fields) | set(RESTART_FIELDS)
        local = {k: np.array(everything[k]()) for k in everything if k in names}
        if self.dec.size > 1:
            local["rank"] = np.full(n, self.dec.rank, dtype=np.int32)
        return self.dec.gather(local, P.gid[:n])          # rank 0: sorted by global id

    def _frame_attrs(self, next_frame, next_gauge, fields):
        """What a restart needs besides the fields (the schedule and the slabs), and the real
        fluid volume ``sum V_hat / alpha(x)`` (METHOD.md §3.4; it drifts when alpha varies along
        x, §8 item 2) from the gathered ``fields``."""
        f = fields["kind"] == FLUID
        attrs = {"n_ranks": self.dec.size, "next_frame": float(next_frame), "next_id": self.next_id,
                 "fluid_volume": diagnostics.fluid_volume_of(fields["position"][f, 0],
                                                            fields["volume"][f], self.transform)}
        if next_gauge is not None:
            attrs["next_gauge"] = float(next_gauge)
        if self.dec.size > 1:
            attrs["slab_edges"] = np.asarray(self.dec.edges, dtype=float)
        return attrs

    def gauge_columns(self):
        """``(name, x)`` of the gauge CSV's columns: gauges, probes, then the shoreline gauge's
        ``shoreline_x``, ``shoreline_z`` (x nan) when ``output.shoreline.landward`` is set."""
        out = self.case.output
        return ([(g.name, g.x) for g in out.gauges] + [(p.name, p.x) for p in out.probes]
                + [(name, float("nan")) for name in SHORELINE_COLUMNS
                   if out.shoreline.landward != "none"])

    def gauge_values(self):
        """Water levels at the gauges, the probe pressures, then the shoreline (collective; the
        values on rank 0, None elsewhere)."""
        out = self.case.output
        P = self.particles
        rc = self.kernel.support_radius(self.h)
        shore = self._shoreline(rc) if out.shoreline.landward != "none" else np.zeros(0)
        if not out.gauges and not out.probes:
            return shore
        xs = np.array([g.x for g in out.gauges] + [p.x for p in out.probes])
        near = (P.kind == FLUID) & (np.min(np.abs(P.x[:, 0][:, None] - xs[None, :]), axis=1)
                                    <= self.dx + rc)
        got = self.dec.gather({"x": P.x[near], "v": P.v[near], "p": P.p[near],
                               "kind": P.kind[near], "vol": P.vol[near]}, P.gid[near])
        if got is None:
            return None
        Q = Particles(got["x"], got["v"], got["p"], got["kind"], np.arange(len(got["x"])),
                      got["vol"])
        levels = diagnostics.water_levels(Q, self.transform, xs[:len(out.gauges)], self.dx, rc,
                                          estimator=out.gauge_estimator, kernel=self.kernel,
                                          h=self.h)
        faces = [(p.x, p.z, p.diameter) for p in out.probes]
        probes = diagnostics.pressure_probes(Q, self.transform, faces, self.kernel, self.h)
        return np.concatenate((levels, probes, shore))

    def _shoreline(self, rc):
        """``[x_s, z_s]`` of :func:`~sph2mpi.io.diagnostics.shoreline` from the fluid particles
        near the bed, gathered on rank 0 (collective; None elsewhere)."""
        P, sl = self.particles, self.case.output.shoreline
        near = (P.kind == FLUID) & (self.transform.to_analysis(P.x[:, 0], P.x[:, 1])
                                    < 1.5 * self.dx + rc)
        got = self.dec.gather({"x": P.x[near], "kind": P.kind[near], "vol": P.vol[near]},
                              P.gid[near])
        if got is None:
            return None
        Q = Particles(got["x"], np.zeros_like(got["x"]), np.zeros(len(got["x"])), got["kind"],
                      np.arange(len(got["x"])), got["vol"])
        return np.array(diagnostics.shoreline(Q, self.transform, self.dx, rc,
                                              1 if sl.landward == "+x" else -1, sl.min_neighbors))

    # ------------------------------------------------------------------------------------------
    def run(self, end=None, max_steps=None, write=True, quiet=False, stream=None):
        """Advance to ``end`` (default: the case's ``time.end``) or ``max_steps`` steps.

        Writes frames every ``output.interval`` (and at t = 0 and at the end), gauges every
        ``output.gauge_interval`` (default every step), a progress line at most every
        ``output.progress_interval`` wall seconds on rank 0 unless ``quiet``.
        """
        from sph2mpi.io.frames import RunWriter
        case = self.case
        end = case.time.end if end is None else float(end)
        stream = sys.stdout if stream is None else stream
        self._ensure_stepper()
        writer = None
        root = self.dec.is_root
        problem = None
        if write and root:
            try:
                if self._resume is not None:
                    writer = RunWriter.resume(str(case.output_dir), case.name, last=self._resume)
                    if abs(writer.time_of_last_frame - self.t) > 1e-12:
                        problem = (f"--restart: frame {self._resume} of {case.output_dir} is at "
                                   f"t = {writer.time_of_last_frame:g} s, the restart state at "
                                   f"t = {self.t:g} s")
                    elif writer.removed_frames:    # never silently: a careful user wants to know
                        print(f"sph2mpi: note: restarting after frame {self._resume} of "
                              f"{case.output_dir}: removed its {len(writer.removed_frames)} later "
                              f"frame file(s) and the gauge samples after t = {self.t:g} s",
                              file=sys.stderr, flush=True)
                else:
                    writer = RunWriter(str(case.output_dir), case.name, case.source,
                                       attrs={"n_particles": self.n_global, "dx": self.dx,
                                              "scheme": case.scheme,
                                              "transform": case.transform.kind},
                                       gauges=self.gauge_columns())
            except OSError as exc:
                problem = (f"output.directory: cannot write the run files into "
                           f"{str(case.output_dir)!r}: {exc.strerror or exc}")
            except ValueError as exc:
                problem = f"--restart: {exc}"
        problem = self.dec.first_error(problem)              # every rank stops, not only rank 0
        if problem is not None:
            raise CaseError(re.sub(r"^\[rank \d+\] ", "", problem))
        out_dt = case.output.interval
        g_dt = case.output.gauge_interval
        next_frame = next_gauge = self.t
        # after a restart the state at self.t is already written: continue its schedule
        resumed = self._schedule is not None
        if resumed:
            nf, ng = self._schedule
            next_frame = self.t + out_dt if nf is None else nf
            next_gauge = self.t if ng is None else ng
            self._schedule, self._resume = None, None
        frames = 0
        its = []
        t_wall = _time.perf_counter()
        last_print, printed_step = -math.inf, None
        steps0, t0 = self.step_no, self.t
        try:
            while True:
                fresh = not resumed
                resumed = False
                if fresh and write and self.t >= next_gauge - 1e-12 and self.gauge_columns():
                    with phase("output"):
                        values = self.gauge_values()
                        if writer is not None:
                            writer.write_gauges(self.t, values)
                    next_gauge = self.t if g_dt is None else next_gauge + g_dt
                if fresh and write and self.t >= next_frame - 1e-12:
                    next_frame += out_dt
                    with phase("output"):
                        self._sort_owned()
                        fields = self.fields()
                        if writer is not None:
                            writer.write_frame(self.t, self.step_no, fields,
                                               attrs=self._frame_attrs(next_frame, next_gauge,
                                                                       fields))
                    frames += 1
                done = self.t >= end - 1e-12 or (max_steps is not None and
                                                 self.step_no - steps0 >= max_steps)
                if done:
                    break
                info = self.step(until=end)
                its.append(info.ksp_iterations)
                now = _time.perf_counter()
                if not quiet and root and now - last_print >= case.output.progress_interval:
                    last_print, printed_step = now, self.step_no
                    print(self._progress(end, now - t_wall, self.step_no - steps0, t0), file=stream,
                          flush=True)
            if write and self.step_no > steps0 and self.t > next_frame - out_dt + 1e-12:
                self._sort_owned()
                fields = self.fields()
                if writer is not None:
                    writer.write_frame(self.t, self.step_no, fields,
                                       attrs=self._frame_attrs(next_frame, next_gauge, fields))
                frames += 1
        except (UnstableRun, PPEError) as exc:
            if write:                           # the state the failing step left, at its time
                fields = self.fields()
                t_fail, step_fail = getattr(self, "_failing", (self.t, self.step_no))
                if writer is not None:
                    writer.write_frame(t_fail, step_fail, fields, attrs={"failed": 1})
                    writer.close()
                exc.args = (f"{exc.args[0]}; the state at failure is the last frame of "
                            f"{case.output_dir / (case.name + '.xdmf')}",)
            raise
        finally:
            if writer is not None:
                writer.close()
        wall = _time.perf_counter() - t_wall
        nsteps = self.step_no - steps0
        if not quiet and root and printed_step != self.step_no:   # the final state, once
            print(self._progress(end, wall, nsteps, t0), file=stream, flush=True)
        return RunSummary(self.t, nsteps, frames, wall,
                          self.n_global * nsteps / wall if wall > 0 else 0.0,
                          float(np.mean(its)) if its else 0.0,
                          self.dec.max(diagnostics.max_speed(self.particles)),
                          str(case.output_dir / (case.name + ".xdmf")) if write else "")

    def _progress(self, end, wall, nsteps, t0=0.0):
        """The progress line after ``nsteps`` steps and ``wall`` seconds of this run from
        ``t0`` (the restart time after ``--restart``): the ETA is the wall time per simulated
        second since ``t0`` times the simulated time left."""
        info = self.last_info
        rate = self.n_global * nsteps / wall if wall > 0 else 0.0
        done = self.t - t0
        remaining = (end - self.t) / done * wall if done > 0 else float("nan")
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
