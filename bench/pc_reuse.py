"""Reusing the BoomerAMG hierarchy over steps (issue 21): iterations, time and the flow against
the per-step rebuild, over the Lobovsky dam break through its impact on the far wall.

    ./run bench pc_reuse --jobs 2           # every variant, cases/dambreak_lobovsky.yaml to 1 s
    ./run bench pc_reuse --only k10_g2      # some variants
    ./run bench pc_reuse --report           # CSV and PNG from the saved runs

A variant ``k{K}_g{G}`` runs the case (dx = 5 mm, 8904 particles, one process; with the ``copy``
walls it had when this was measured, before issue 20) with
``-ppe_pc_rebuild_every K -ppe_pc_rebuild_growth G``: the hierarchy is rebuilt every K steps,
and sooner when a solve took more than G times the iterations of the one that built it (and
after every frame and particle reorder), each solve starting from the previous step's pressure
(``-ppe_initial_guess previous``, as measured before the extrapolated guess); ``k10_g2_x`` is the
shipped setting, ``k10_g2`` with the extrapolated guess. ``k1_rtol1e-9`` rebuilds every step and solves ten times
tighter than the case's 1e-8: how far another solve to tolerance moves this flow is the scale
against which the reuse's differences are read (after the impact round-off grows to O(1),
docs/performance.md). Reported per variant: steps, rebuilds, mean and largest KSP iterations,
KSP setup and solve time per particle-step, wall time, and the RMS difference from ``k1_g0`` of
the levels H1-H4 (over H = 0.3 m) and of the wall pressure P1 (over rho g H), sampled every 5 ms.

Writes bench/results/pc_reuse.csv (one row per variant) and pc_reuse.png (H2 and P1 over time).
"""

import json
import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

#: name: (rebuild every, growth, rtol (None: the case's), initial guess)
VARIANTS = {"k1_g0": (1, 0.0, None, "previous"), "k1_rtol1e-9": (1, 0.0, 1e-9, "previous"),
            "k10_g2": (10, 2.0, None, "previous"), "k10_g2_x": (10, 2.0, None, "extrapolated"),
            "k20_g2": (20, 2.0, None, "previous"), "k50_g2": (50, 2.0, None, "previous")}
CASE = os.path.join(ROOT, "cases", "dambreak_lobovsky.yaml")
END, H, RHO_G_H = 1.0, 0.3, 1000.0 * 9.81 * 0.3
RESULTS = os.path.join(HERE, "results")


def one(name, runs_dir):
    every, growth, rtol, guess = VARIANTS[name]
    import petsc4py
    petsc4py.init([sys.argv[0], "-ppe_pc_rebuild_every", str(every),
                   "-ppe_pc_rebuild_growth", str(growth), "-ppe_initial_guess", guess]
                  + ([] if rtol is None else ["-ppe_ksp_rtol", str(rtol)]))
    from sph2mpi.parallel import profiling
    from sph2mpi.simulation import load_case
    out_dir = os.path.join(runs_dir, name)
    sim = load_case(CASE, overrides={"time": {"end": END}, "output": {"directory": out_dir},
                                     "domain": {"wall_source": "copy"}})   # as measured (issue 21)
    profiling.reset()
    summary = sim.run(quiet=True)
    sec = profiling.seconds()
    solver = sim._ensure_stepper().solver
    ps = sim.n_particles * summary.steps
    out = {"variant": name, "rebuild_every": every, "rebuild_growth": growth,
           "rtol": rtol, "initial_guess": guess, "particles": sim.n_particles, "steps": summary.steps,
           "rebuilds": solver.rebuilds, "mean_iterations": solver.total_iterations / solver.solves,
           "ksp_setup_us": 1e6 * sec.get("KSP setup", 0.0) / ps,
           "ksp_solve_us": 1e6 * sec.get("KSP solve", 0.0) / ps,
           "wall_s": summary.wall_seconds, "gauges": out_dir}
    with open(os.path.join(runs_dir, name + ".json"), "w") as f:
        json.dump(out, f)
    print(json.dumps(out))


def _gauges(run_dir):
    from sph2mpi.io.gauges_csv import read_gauges
    return read_gauges(run_dir)


def report(runs_dir):
    import csv
    from variants import saved_rows
    rows = saved_rows(runs_dir, VARIANTS)
    if not rows:
        return
    series = {k: _gauges(r["gauges"]) for k, r in rows.items()}
    ref = series.get("k1_g0")
    fields = ["variant", "rebuild_every", "rebuild_growth", "ksp_rtol", "initial_guess",
              "particles", "steps",
              "rebuilds", "mean_iterations", "ksp_setup_us", "ksp_solve_us", "ksp_us", "wall_s",
              "levels_rms_diff_over_H", "P1_rms_diff_over_rhogH"]
    with open(os.path.join(RESULTS, "pc_reuse.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(fields)
        for name, r in rows.items():
            g = series[name]
            dl = dp = float("nan")
            if ref is not None:
                m = min(len(g["time"]), len(ref["time"]))
                dl = np.sqrt(np.nanmean([(g[k][:m] - ref[k][:m]) ** 2
                                         for k in ("H1", "H2", "H3", "H4")])) / H
                dp = np.sqrt(np.nanmean((g["P1"][:m] - ref["P1"][:m]) ** 2)) / RHO_G_H
            w.writerow([name, r["rebuild_every"], r["rebuild_growth"], r["rtol"] or 1e-8,
                        r.get("initial_guess", "previous"), r["particles"], r["steps"], r["rebuilds"], f"{r['mean_iterations']:.2f}",
                        f"{r['ksp_setup_us']:.3f}", f"{r['ksp_solve_us']:.3f}",
                        f"{r['ksp_setup_us'] + r['ksp_solve_us']:.3f}", f"{r['wall_s']:.1f}",
                        f"{dl:.4f}", f"{dp:.4f}"])
    print(open(os.path.join(RESULTS, "pc_reuse.csv")).read())
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for name, g in series.items():
        ax[0].plot(g["time"], g["H2"] / H, label=name, lw=1)
        ax[1].plot(g["time"], g["P1"] / RHO_G_H, lw=0.8)
    ax[0].set_ylabel("H2 / H")
    ax[1].set_ylabel("P1 / rho g H")
    ax[1].set_xlabel("t [s]")
    ax[0].legend(fontsize=8, ncol=3)
    ax[0].set_title("BoomerAMG reuse, Lobovsky dam break dx = 5 mm (bench/pc_reuse.py)")
    fig.tight_layout()
    fig.savefig(os.path.join(RESULTS, "pc_reuse.png"), dpi=110)
    print(f"wrote {os.path.join(RESULTS, 'pc_reuse.csv')} and .png")


def main():
    from variants import drive
    return drive(os.path.abspath(__file__), __doc__, VARIANTS,
                 os.path.join(tempfile.gettempdir(), "pc_reuse_runs"), one, report,
                 lambda r: f"{r['variant']}: {r['mean_iterations']:.2f} its, {r['rebuilds']} "
                           f"rebuilds, {r['wall_s']:.1f} s")


if __name__ == "__main__":
    sys.exit(main())
