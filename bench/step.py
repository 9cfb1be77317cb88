"""Time per ISPH step split by phase, on one core.

    ./run bench step                 # ~2e4 and ~1e5 particles; writes bench/results/step.csv/.png
    ./run bench step --dx 0.0017142857142857143 0.0005 0.00017647058823529413 \
        --out bench/results/step_sizes.csv          # 1.1e4, 1.2e5 and 9.5e5 particles
    ./run bench step --late 0.5 --out bench/results/step_late.csv   # after the impact

``--late T``: the steps are timed from the state at t = T s (the surge hits the far wall at
about 0.28 s and climbs it) instead of t = 0, with the walls of the shipped dam break
(``domain.wall_source: impermeable``; with ``copy`` this scene stops at the impact, dx = 1.2 mm). That state is a frame in ``--late-dir``
(default runs/step_late), made by running the scene to T the first time (122,418 particles:
about an hour on one core) and restarted from after.

Scene: a dam break (water column H x 2H in a tank 5H wide, released at rest), proposed scheme,
OPS + DS + XSPH on, gamma = 0.01, PPE solved by GMRES + BoomerAMG to rtol 1e-6 (the issue's
reference setting). After 3 warm-up steps (numba is cached, PETSc/hypre set up once),
``--steps`` steps are timed; phases are those of ``ISPH.step`` (sph2mpi.parallel.profiling, each
phase's own time): neighbours, free surface, operators (eq. 10, SPH(2), Shepard), predictor,
pressure (the PPE rows), PPE assembly (PETSc AIJ from CSR), KSP setup (BoomerAMG hierarchy), KSP
solve, correction, DS, XSPH, advection (with OPS and its own neighbour search), checks, and the
rest (migration, halo, time step: outside the step's phases). Each size runs in a process of its
own, which also reports the scene build time, the time to write one frame and its peak resident
memory (``getrusage``: the whole process, Python, numba and PETSc included).
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
#: where the late states are kept (made once, :func:`late_state`)
LATE_DIR = os.path.join(os.path.dirname(HERE), "runs", "step_late")


def dam_break(dx, H, tmp):
    return {
        "name": f"bench_step_{dx:g}",
        "domain": {"x_min": 0.0, "x_max": 5 * H, "z_top": 2.5 * H},
        "resolution": {"dx": dx},
        "fluid": [{"x": [0.0, H], "level": 2 * H}],
        "stabilisation": {"gamma": 0.01, "ops": {"enabled": True}, "ds": {"enabled": True},
                          "xsph": {"enabled": True}},
        "time": {"end": 1.0},
        "output": {"directory": tmp},
        "solver": {"ksp_rtol": 1e-6},
    }


def late_state(dx, H, T, directory):
    """The run directory holding the scene's state at ``T`` (a frame at 0 and at T): made by
    running the scene to T unless ``directory`` already holds it."""
    from sph2mpi.io.frames import frame_files, read_frames
    from sph2mpi.simulation import load_case
    run_dir = os.path.join(directory, f"dx{dx:g}_H{H:g}_t{T:g}")
    files = frame_files(run_dir) if os.path.isdir(run_dir) else []
    if not files or abs(read_frames(files[-1])[0]["time"] - T) > 1e-12:
        case = dam_break(dx, H, run_dir)
        case["output"]["interval"] = T
        case["domain"]["wall_source"] = "impermeable"
        print(f"making the state at t = {T} s in {run_dir}", file=sys.stderr, flush=True)
        load_case(case).run(end=T, stream=sys.stderr)
    return run_dir


def scene(dx, H, tmp, late=None, late_dir=None):
    """The bench's simulation writing into ``tmp``: the scene at t = 0, or with ``late`` restarted
    from its state at that time (:func:`late_state`, with the walls it was made with)."""
    from sph2mpi.simulation import load_case
    state = None if late is None else late_state(dx, H, late, late_dir)
    case = dam_break(dx, H, tmp)
    if late is not None:
        case["domain"]["wall_source"] = "impermeable"
    sim = load_case(case)
    if state is not None:
        sim.restart(state)
    return sim


def run(dx, H, steps, late=None, late_dir=None):
    """One size, in this process: ``(particles, s per step, phases, KSP iterations, extras)``,
    extras the scene build time, one frame's output time and the peak resident memory; from t = 0,
    or with ``late`` from the state at that time (:func:`late_state`)."""
    import resource
    from sph2mpi.parallel import profiling
    if late is not None:
        late_state(dx, H, late, late_dir)          # made once, outside the build's time
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        sim = scene(dx, H, tmp, late, late_dir)
        build = time.perf_counter() - t0          # with a late state: the restart from it
        for _ in range(3):
            sim.step()
        profiling.reset()
        its = []
        t0 = time.perf_counter()
        for _ in range(steps):
            its.append(sim.step().ksp_iterations)
        wall = time.perf_counter() - t0
        out = {k: v / steps for k, v in profiling.seconds().items() if k != "reorder"}
        out["rest"] = wall / steps - sum(out.values())
        t0 = time.perf_counter()
        sim.run(end=sim.t, quiet=True)          # one frame file (and the run's index files)
        frame = time.perf_counter() - t0
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0
        return sim.particles.n, wall / steps, out, float(np.mean(its)), {
            "build_s": build, "frame_s": frame, "peak_rss_bytes": peak}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, nargs="+", default=[0.0012, 0.0005])
    ap.add_argument("--H", type=float, default=0.12, help="water column width (height is 2H)")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--out", default=os.path.join(HERE, "results", "step.csv"))
    ap.add_argument("--late", type=float, help="time the steps from the state at this time [s]")
    ap.add_argument("--late-dir", default=LATE_DIR,
                    help="where the late states are kept (made once)")
    ap.add_argument("--one", type=float, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    import petsc4py
    petsc4py.init([sys.argv[0]])
    from sph2mpi.runtime import tune_malloc
    tune_malloc()
    if args.one:
        print(json.dumps(run(args.one, args.H, args.steps, args.late, args.late_dir)))
        return 0
    rows = []
    for dx in args.dx:                         # each size in a process of its own (its memory)
        out = subprocess.run([sys.executable, os.path.abspath(__file__), "--one", repr(dx),
                              "--H", repr(args.H), "--steps", str(args.steps),
                              "--late-dir", args.late_dir]
                             + ([] if args.late is None else ["--late", repr(args.late)]),
                             stdout=subprocess.PIPE, text=True, check=True).stdout
        rows.append(json.loads(out.splitlines()[-1]))
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["particles", "phase", "seconds_per_step", "us_per_particle", "ksp_iterations",
                    "particle_steps_per_second", "build_s", "frame_s", "peak_rss_MB",
                    "peak_rss_kB_per_particle"])
        for n, per_step, phases, its, ex in rows:
            tail = [f"{ex['build_s']:.2f}", f"{ex['frame_s']:.3f}",
                    f"{ex['peak_rss_bytes'] / 2 ** 20:.0f}", f"{ex['peak_rss_bytes'] / n / 1e3:.2f}"]
            for k, v in phases.items():
                w.writerow([n, k, f"{v:.5f}", f"{1e6 * v / n:.3f}", f"{its:.1f}",
                            f"{n / per_step:.4g}"] + tail)
            w.writerow([n, "total", f"{per_step:.5f}", f"{1e6 * per_step / n:.3f}", f"{its:.1f}",
                        f"{n / per_step:.4g}"] + tail)
    print(f"{'phase (us/particle/step)':28s}" + "".join(f"{'N=' + str(r[0]):>14s}" for r in rows))
    for k in rows[0][2]:
        print(f"{k:28s}" + "".join(f"{1e6 * r[2].get(k, 0.0) / r[0]:14.3f}" for r in rows))
    print(f"{'total':28s}" + "".join(f"{1e6 * r[1] / r[0]:14.3f}" for r in rows))
    print(f"{'KSP iterations':28s}" + "".join(f"{r[3]:14.1f}" for r in rows))
    print(f"{'particle-steps/s':28s}" + "".join(f"{r[0] / r[1]:14.4g}" for r in rows))
    print(f"{'scene build [s]':28s}" + "".join(f"{r[4]['build_s']:14.2f}" for r in rows))
    print(f"{'one frame [s]':28s}" + "".join(f"{r[4]['frame_s']:14.3f}" for r in rows))
    print(f"{'peak memory [kB/particle]':28s}"
          + "".join(f"{r[4]['peak_rss_bytes'] / r[0] / 1e3:14.2f}" for r in rows))
    plot(rows, os.path.splitext(args.out)[0] + ".png")
    print(f"wrote {args.out}")
    return 0


def plot(rows, path):
    from plotting import stacked_phases
    stacked_phases([f"N = {r[0]:,}" for r in rows],
                   [{k: 1e6 * v / r[0] for k, v in r[2].items()} for r in rows],
                   "time per particle per step [us]",
                   "ISPH step cost by phase (dam break, one core)", path)


if __name__ == "__main__":
    sys.exit(main())
