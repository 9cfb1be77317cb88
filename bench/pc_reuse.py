"""Reusing the BoomerAMG hierarchy over steps (issue 21): iterations, time and flow against the
per-step rebuild, over a whole dam break (release, impact on the far wall, the run-up and fall).

    ./run bench pc_reuse                    # dx = 3 mm to t = 0.28 s, every variant, one at a time
    ./run bench pc_reuse --only k10_g2 k1   # some variants
    ./run bench pc_reuse --report           # CSV and PNG from the saved rows

Scene: bench/step.py's dam break (column H x 2H, H = 0.12 m, tank 5H; OPS + DS + XSPH; GMRES +
BoomerAMG to rtol 1e-6). A variant ``k{K}_g{G}`` runs with ``-ppe_pc_rebuild_every K
-ppe_pc_rebuild_growth G``: the hierarchy is rebuilt every K steps, and sooner when a solve took
more than G times the iterations of the one that built it (G = 0: never sooner). Each variant runs
in its own process, serially (one core), and reports per-step KSP iterations, the time of the
KSP setup and solve, and the flow's front (largest fluid x) and the mean wall pressure on the far
wall's lowest 0.1 H, sampled every 0.01 s: the flow's numbers must agree with ``k1_g0`` (the
rebuild every step) within what a different solve to the same tolerance gives after an impact.

Writes bench/results/pc_reuse.csv (one row per variant) and pc_reuse.png (iterations and flow
over time).
"""

import json
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

VARIANTS = {"k1_g0": (1, 0.0), "k5_g0": (5, 0.0), "k10_g0": (10, 0.0), "k20_g0": (20, 0.0),
            "k50_g0": (50, 0.0), "k10_g2": (10, 2.0), "k20_g2": (20, 2.0), "k50_g2": (50, 2.0),
            "k100_g1.5": (100, 1.5)}
DX, H, END, SAMPLE = 0.003, 0.12, 0.28, 0.01
RESULTS = os.path.join(HERE, "results")


def one(name, runs_dir):
    every, growth = VARIANTS[name]
    import petsc4py
    petsc4py.init([sys.argv[0], "-ppe_pc_rebuild_every", str(every),
                   "-ppe_pc_rebuild_growth", str(growth)])
    import step as step_bench
    from sph2mpi.core.particles import FLUID
    from sph2mpi.parallel import profiling
    from sph2mpi.simulation import load_case
    sim = load_case(step_bench.dam_break(DX, H, tempfile.mkdtemp()))
    x_wall = 5 * H
    rows, its, next_sample = [], [], 0.0
    profiling.reset()
    t0 = time.perf_counter()
    while sim.t < END - 1e-12:
        info = sim.step(until=END)
        its.append(info.ksp_iterations)
        if sim.t >= next_sample - 1e-12:
            next_sample += SAMPLE
            P = sim.particles
            f = P.kind[:P.n_owned] == FLUID
            x, p = P.x[:P.n_owned][f], P.p[:P.n_owned][f]
            near = (x[:, 0] > x_wall - 2 * DX) & (x[:, 1] < 0.1 * H)
            rows.append([sim.t, float(x[:, 0].max()),
                         float(p[near].mean()) if near.any() else 0.0, float(np.mean(its[-20:]))])
    wall = time.perf_counter() - t0
    sec = profiling.seconds()
    solver = sim._ensure_stepper().solver
    out = {"variant": name, "rebuild_every": every, "rebuild_growth": growth,
           "particles": sim.n_particles, "steps": len(its), "rebuilds": solver.rebuilds,
           "mean_iterations": float(np.mean(its)), "max_iterations": int(np.max(its)),
           "ksp_setup_s": sec.get("KSP setup", 0.0), "ksp_solve_s": sec.get("KSP solve", 0.0),
           "wall_s": wall, "series": rows}
    os.makedirs(runs_dir, exist_ok=True)
    with open(os.path.join(runs_dir, name + ".json"), "w") as f:
        json.dump(out, f)
    print(json.dumps({k: v for k, v in out.items() if k != "series"}))


def report(runs_dir):
    import csv
    rows = {}
    for name in VARIANTS:
        path = os.path.join(runs_dir, name + ".json")
        if os.path.exists(path):
            with open(path) as f:
                rows[name] = json.load(f)
    if not rows:
        print(f"no runs in {runs_dir}")
        return
    ref = rows.get("k1_g0")
    fields = ["variant", "rebuild_every", "rebuild_growth", "particles", "steps", "rebuilds",
              "mean_iterations", "max_iterations", "ksp_setup_us", "ksp_solve_us",
              "ksp_us", "wall_us", "front_rms_diff_over_H", "wall_p_rms_diff_over_rhogH"]
    with open(os.path.join(RESULTS, "pc_reuse.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(fields)
        for name, r in rows.items():
            ps = r["particles"] * r["steps"] / 1e6
            s, sr = np.array(r["series"]), np.array(ref["series"]) if ref else None
            m = min(len(s), len(sr)) if ref else 0
            dfront = np.sqrt(np.mean((s[:m, 1] - sr[:m, 1]) ** 2)) / H if m else np.nan
            dp = np.sqrt(np.mean((s[:m, 2] - sr[:m, 2]) ** 2)) / (1000 * 9.81 * H) if m else np.nan
            w.writerow([name, r["rebuild_every"], r["rebuild_growth"], r["particles"], r["steps"],
                        r["rebuilds"], f"{r['mean_iterations']:.2f}", r["max_iterations"],
                        f"{r['ksp_setup_s'] / ps:.3f}", f"{r['ksp_solve_s'] / ps:.3f}",
                        f"{(r['ksp_setup_s'] + r['ksp_solve_s']) / ps:.3f}",
                        f"{r['wall_s'] / ps:.3f}", f"{dfront:.4f}", f"{dp:.4f}"])
    print(open(os.path.join(RESULTS, "pc_reuse.csv")).read())
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for name, r in rows.items():
        s = np.array(r["series"])
        ax[0].plot(s[:, 0], s[:, 3], label=name, lw=1)
        ax[1].plot(s[:, 0], s[:, 1] / H, lw=1)
        ax[2].plot(s[:, 0], s[:, 2] / (1000 * 9.81 * H), lw=1)
    ax[0].set_ylabel("KSP iterations (mean of 20 steps)")
    ax[1].set_ylabel("front x / H")
    ax[2].set_ylabel("far-wall pressure (lowest 0.1 H) / rho g H")
    ax[2].set_xlabel("t [s]")
    ax[0].legend(fontsize=7, ncol=3)
    ax[0].set_title(f"BoomerAMG reuse, dam break dx = {DX * 1e3:g} mm (bench/pc_reuse.py)")
    fig.tight_layout()
    fig.savefig(os.path.join(RESULTS, "pc_reuse.png"), dpi=110)
    print(f"wrote {os.path.join(RESULTS, 'pc_reuse.csv')} and .png")


def main():
    from variants import arguments, run_each
    sys.argv, report_only = [a for a in sys.argv if a != "--report"], "--report" in sys.argv
    args = arguments(__doc__, VARIANTS, os.path.join(tempfile.gettempdir(), "pc_reuse_runs"))
    if args.one:
        one(*args.one)
        return 0
    if not report_only:
        run_each(os.path.abspath(__file__), args.only or list(VARIANTS), args.runs,
                 lambda r: f"{r['variant']}: {r['mean_iterations']:.2f} its, {r['rebuilds']} "
                           f"rebuilds, {r['wall_s']:.1f} s", jobs=args.jobs)
    report(args.runs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
