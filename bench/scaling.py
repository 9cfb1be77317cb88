"""Strong scaling 1 -> 2 ranks on this 2-core machine (issue 4).

    ./run bench scaling                  # writes bench/results/scaling.csv and .png
    ./run bench scaling --dx 0.001       # a smaller problem

The dam break of ``bench/step.py`` (proposed scheme, OPS + DS + XSPH, BoomerAMG to rtol 1e-6) at
~1.2e5 particles (dx = 0.5 mm), run under ``mpirun -n 1`` and ``mpirun -n 2``; after 3 warm-up
steps ``--steps`` steps are timed. Phases (rank 0, per step): neighbours, operators, PPE assembly,
KSP setup, KSP solve, exchange (migration, ghost halo and ghost refreshes), the rest of the step.
Parallel efficiency = T(1) / (2 T(2)).
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)


def worker(dx, H, steps):
    import petsc4py
    petsc4py.init([sys.argv[0]])
    from mpi4py import MPI
    from step import dam_break
    from sph2mpi.parallel import profiling
    from sph2mpi.runtime import tune_malloc
    from sph2mpi.simulation import load_case
    tune_malloc()
    comm = MPI.COMM_WORLD
    tmp = comm.bcast(tempfile.mkdtemp() if comm.rank == 0 else None)
    sim = load_case(dam_break(dx, H, tmp), comm=comm)
    for _ in range(3):
        sim.step()
    profiling.reset()
    comm.Barrier()
    t0 = time.perf_counter()
    its = [sim.step().ksp_iterations for _ in range(steps)]
    comm.Barrier()
    wall = (time.perf_counter() - t0) / steps
    ph = {k: v / steps for k, v in profiling.seconds().items()}   # own time of each phase
    ph["step (rest)"] = wall - sum(ph.values())
    ph = comm.gather(ph)
    if comm.rank == 0:
        worst = {k: max(p[k] for p in ph) for k in ph[0]}
        print(json.dumps({"ranks": comm.size, "particles": sim.n_particles, "seconds_per_step": wall,
                          "phases_rank_max": worst, "ksp_iterations": sum(its) / len(its),
                          "imbalance": sim.imbalance}))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, default=0.0005)
    ap.add_argument("--H", type=float, default=0.12)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--out", default=os.path.join(HERE, "results", "scaling.csv"))
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        worker(args.dx, args.H, args.steps)
        return 0
    rows = []
    for n in args.ranks:
        cmd = ["mpirun", "-n", str(n), sys.executable, __file__, "--worker", "--dx", str(args.dx),
               "--H", str(args.H), "--steps", str(args.steps)]
        out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
        rows.append(json.loads([l for l in out.splitlines() if l.startswith("{")][-1]))
        r = rows[-1]
        print(f"-n {n}: {r['particles']} particles, {r['seconds_per_step']:.3f} s/step, "
              f"KSP {r['ksp_iterations']:.1f}, imbalance {100 * r['imbalance']:.1f}%", flush=True)
    t1 = rows[0]["seconds_per_step"]
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["ranks", "particles", "phase", "seconds_per_step", "efficiency"])
        for r in rows:
            eff = t1 / (r["ranks"] * r["seconds_per_step"])
            for k, v in r["phases_rank_max"].items():
                w.writerow([r["ranks"], r["particles"], k, f"{v:.5f}", ""])
            w.writerow([r["ranks"], r["particles"], "total", f"{r['seconds_per_step']:.5f}", f"{eff:.3f}"])
    for r in rows:
        print(f"ranks {r['ranks']}: efficiency {t1 / (r['ranks'] * r['seconds_per_step']):.2f}  " +
              "  ".join(f"{k} {v:.3f}" for k, v in r["phases_rank_max"].items()))
    plot(rows, os.path.splitext(args.out)[0] + ".png")
    print(f"wrote {args.out}")
    return 0


def plot(rows, path):
    from plotting import stacked_phases
    t1 = rows[0]["seconds_per_step"]
    stacked_phases([f"{r['ranks']} rank{'s' if r['ranks'] > 1 else ''}" for r in rows],
                   [r["phases_rank_max"] for r in rows],
                   "seconds per step (slowest rank per phase)",
                   f"Strong scaling, dam break, {rows[0]['particles']:,} particles", path,
                   notes=[f"{r['seconds_per_step']:.3f} s, eff "
                          f"{t1 / (r['ranks'] * r['seconds_per_step']):.0%}" for r in rows])


if __name__ == "__main__":
    sys.exit(main())
