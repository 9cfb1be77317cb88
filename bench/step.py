"""Time per ISPH step split by phase, on one core.

    ./run bench step                 # ~2e4 and ~1e5 particles; writes bench/results/step.csv/.png

Scene: a dam break (water column H x 2H in a tank 5H wide, released at rest), proposed scheme,
OPS + DS + XSPH on, gamma = 0.01, PPE solved by GMRES + BoomerAMG to rtol 1e-6 (the issue's
reference setting). After 3 warm-up steps (numba is cached, PETSc/hypre set up once),
``--steps`` steps are timed; phases are those of ``ISPH.step`` (sph2mpi.parallel.profiling, each
phase's own time): neighbours, free surface, operators (eq. 10, SPH(2), Shepard), predictor,
pressure (the PPE rows), PPE assembly (PETSc AIJ from CSR), KSP setup (BoomerAMG hierarchy), KSP
solve, correction, DS, XSPH, advection (with OPS and its own neighbour search), checks, and the
rest (migration, halo, time step: outside the step's phases).
"""

import argparse
import csv
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)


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


def run(dx, H, steps):
    from sph2mpi.parallel import profiling
    from sph2mpi.simulation import load_case
    with tempfile.TemporaryDirectory() as tmp:
        sim = load_case(dam_break(dx, H, tmp))
        for _ in range(3):
            sim.step()
        profiling.reset()
        its = []
        t0 = time.perf_counter()
        for _ in range(steps):
            its.append(sim.step().ksp_iterations)
        wall = time.perf_counter() - t0
        out = {k: v / steps for k, v in profiling.seconds().items()}
        out["rest"] = wall / steps - sum(out.values())
        return sim.particles.n, wall / steps, out, np.mean(its)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, nargs="+", default=[0.0012, 0.0005])
    ap.add_argument("--H", type=float, default=0.12, help="water column width (height is 2H)")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--out", default=os.path.join(HERE, "results", "step.csv"))
    args = ap.parse_args(argv)
    import petsc4py
    petsc4py.init([sys.argv[0]])
    from sph2mpi.runtime import tune_malloc
    tune_malloc()
    rows = [run(dx, args.H, args.steps) for dx in args.dx]
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["particles", "phase", "seconds_per_step", "us_per_particle", "ksp_iterations",
                    "particle_steps_per_second"])
        for n, per_step, phases, its in rows:
            for k, v in phases.items():
                w.writerow([n, k, f"{v:.5f}", f"{1e6 * v / n:.3f}", f"{its:.1f}", f"{n / per_step:.4g}"])
            w.writerow([n, "total", f"{per_step:.5f}", f"{1e6 * per_step / n:.3f}", f"{its:.1f}",
                        f"{n / per_step:.4g}"])
    print(f"{'phase (us/particle/step)':28s}" + "".join(f"{'N=' + str(r[0]):>14s}" for r in rows))
    for k in rows[0][2]:
        print(f"{k:28s}" + "".join(f"{1e6 * r[2][k] / r[0]:14.3f}" for r in rows))
    print(f"{'total':28s}" + "".join(f"{1e6 * r[1] / r[0]:14.3f}" for r in rows))
    print(f"{'KSP iterations':28s}" + "".join(f"{r[3]:14.1f}" for r in rows))
    print(f"{'particle-steps/s':28s}" + "".join(f"{r[0] / r[1]:14.4g}" for r in rows))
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
