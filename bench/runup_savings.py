"""Where sigma should save (issue 19): the non-breaking Synolakis run-up on uniform, constant-alpha
and sigma particles, error against particle count and wall time.

    ./run bench runup_savings              # the runs not yet made (one core each, hours), then the report
    ./run bench runup_savings --report     # CSV, Markdown table and Pareto plots from the runs made
    ./run bench runup_savings --only nb_uniform_dx4_dsplane_smooth   # one run, then the report

The case is cases/runup_synolakis_nonbreaking.yaml (H/d = 0.0185 on d = 0.3 m, a wave about 50
depths long, depth from d to zero over the 1:19.85 beach) with the shipped settings (DS against
the bed line, the smooth-bed log law: ``runup.NEW``); the runs are ``bench/runup.py``'s variants
``SAVINGS`` (``runup.py run VARIANT --ranks 1``, into runs/bench_runup/), made one after another on
one core each:

* uniform particles (the bottom-fitted map, alpha = 1) at dx = 4, 2, 1 cm;
* constant flat particles (bottom-fitted ellipsoidal): alpha = 2 and 4 at dx = 4 cm, and alpha =
  6, 8, 12, 16 at dx = 6, 9, 13.5, 18 cm (real vertical spacing 1-1.1 cm);
* sigma with N rows in every column deeper than 1.5 D_min (alpha <= 4): N = 6 at dx = 6, 4, 2 cm
  and N = 12 at 2 cm (the case); and with D_min = 3 cm (alpha <= 8) N = 6 at 4 cm and N = 12 at
  2 cm.

Errors (``bench/runup.py``'s report): ``profile`` the RMSE of eta/d against the analytic solution
(NTHMP BP1, ../shared/data/synolakis1987_bp1_analytic) at its wet points, averaged over
t/T = 35 ... 70; ``lab`` the RMSE against Synolakis' measured profiles averaged over t/T = 30 ... 70;
``runup`` |R/d / 0.076 - 1| (the lab's maximum run-up at H/d = 0.0185). For each run that is not
uniform the particles and wall time uniform runs need for the same error (log-log interpolation
between the uniform runs, ``sigma_savings.same_error``; nan outside their range), divided by the
run's: the saving. Particles: fluid and wall dummies, as the run carries them; wall time: the
time loop as the run reports it. Written: bench/results/runup_savings.csv, runup_savings.md and
runup_savings.png; the .md also says how the runs with flat particles ended with either scheme
(``STABILITY``: alpha 6-16, proposed and ``scheme: conventional``).
"""

import argparse
import csv
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import plotting  # noqa: E402
import runup  # noqa: E402
import sigma_savings  # noqa: E402

#: variant -> (family, label); the families are compared at equal error
SAVINGS = {
    "nb_uniform_dx4_dsplane_smooth": ("uniform", "dx 4 cm"),
    "nb_uniform_dx2_dsplane_smooth": ("uniform", "dx 2 cm"),
    "nb_uniform_dx1_dsplane_smooth": ("uniform", "dx 1 cm"),
    "nb_ellipsoidal2_dx4_dsplane_smooth": ("constant alpha", "alpha 2, dx 4 cm"),
    "nb_ellipsoidal4_dx4_dsplane_smooth": ("constant alpha", "alpha 4, dx 4 cm"),
    "nb_ellipsoidal6_dx6_dsplane_smooth": ("constant alpha", "alpha 6, dx 6 cm"),
    "nb_ellipsoidal8_dx9_dsplane_smooth": ("constant alpha", "alpha 8, dx 9 cm"),
    "nb_ellipsoidal12_dx13.5_dsplane_smooth": ("constant alpha", "alpha 12, dx 13.5 cm"),
    "nb_ellipsoidal16_dx18_dsplane_smooth": ("constant alpha", "alpha 16, dx 18 cm"),
    "nb_sigma6_dx6_dsplane_smooth": ("sigma", "N 6, dx 6 cm"),
    "nb_sigma6_dx4_dsplane_smooth": ("sigma", "N 6, dx 4 cm"),
    "nb_sigma6_dx2_dsplane_smooth": ("sigma", "N 6, dx 2 cm"),
    "nb_sigma12_dx2_dsplane_smooth": ("sigma", "N 12, dx 2 cm"),
    "nb_sigma6_dx4_amax8_dsplane_smooth": ("sigma", "N 6, dx 4 cm, alpha <= 8"),
    "nb_sigma12_dx2_amax8_dsplane_smooth": ("sigma", "N 12, dx 2 cm, alpha <= 8"),
}
ERRORS = {"profile": "profile RMSE / d vs analytic (t/T 35-70)",
          "lab": "profile RMSE / d vs lab (t/T 30-70)",
          "runup": "|R / R_lab - 1|"}
STYLE = {"uniform": ("C0", "s-"), "constant alpha": ("C2", "^"), "sigma": ("C3", "o-")}
OUT = runup.OUT


def errors(run):
    """{profile, lab, runup} errors of a finished run (module docstring)."""
    ana, lab = runup.analytic_profiles(), runup.lab_profiles()

    def mean_rmse(profiles, wet_only):
        out = []
        for t, (xl, eta) in profiles.items():
            fr = run.frame_at(t)
            if fr is None:
                return float("nan")
            keep = (np.isfinite(eta) & (xl <= run.x_lab(0.0))) if wet_only else np.isfinite(eta)
            out.append(np.sqrt(np.mean((run.surface(fr, xl[keep]) - eta[keep]) ** 2)))
        return float(np.mean(out))

    R, _ = run.runup()
    return {"profile": mean_rmse(ana, True), "lab": mean_rmse(lab, False),
            "runup": abs(R / runup.LAB_BANDS[runup.NB][2] - 1.0), "R_over_d": R}


def finished(name):
    """The run ``name`` if it has reached t/T = 70 (the last compared time), else None (said)."""
    try:
        r = runup.Run(name)
    except (FileNotFoundError, ValueError, IndexError) as exc:
        print(f"{name}: no run ({exc})")
        return None
    if r.frames[-1]["time"] < 70.0 * r.T:
        print(f"{name}: not finished (t/T = {r.frames[-1]['time'] / r.T:.1f})")
        return None
    return r


def rows_of_runs(names):
    rows = []
    for name in names:
        r = finished(name)
        if r is None:
            continue
        family, label = SAVINGS[name]
        fr = r.frames[0]
        rows.append({"variant": name, "family": family, "label": label,
                     "dx": r.case.resolution.dx, "particles": r.n_particles,
                     "fluid_particles": int(np.sum(fr["kind"] == 0)),
                     "steps": r.frames[-1]["step"], "wall_s": r.wall_s, "ranks": r.ranks,
                     **errors(r)})
    return rows


def savings(rows):
    """Each non-uniform row gets ``uniform_<key>_<error>`` and ``saving_<key>_<error>``."""
    uni = [r for r in rows if r["family"] == "uniform"]
    for r in rows:
        if r["family"] == "uniform":
            continue
        for err in ERRORS:
            for key in ("particles", "wall_s"):
                need = sigma_savings.same_error(uni, err, key, r[err])
                r[f"uniform_{key}_{err}"] = need
                r[f"saving_{key}_{err}"] = need / r[key] if np.isfinite(need) else float("nan")


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(ERRORS), 2, figsize=(11, 3.4 * len(ERRORS)))
    for i, (err, elabel) in enumerate(ERRORS.items()):
        for j, (key, xlabel) in enumerate((("particles", "particles (fluid + walls)"),
                                           ("wall_s", "wall time [s], one core (the other one busy)"))):
            ax = axes[i, j]
            for fam, (colour, style) in STYLE.items():
                rr = sorted((r for r in rows if r["family"] == fam), key=lambda r: r[key])
                if fam == "sigma":              # a line per N, points along dx
                    for n in sorted({r["label"].split(",")[0] for r in rr}):
                        sel = [r for r in rr if r["label"].startswith(n + ",")]
                        ax.loglog([r[key] for r in sel], [r[err] for r in sel], style,
                                  color=colour, alpha=1.0 if n == "N 6" else 0.6,
                                  label=f"sigma, {n} rows")
                elif rr:
                    ax.loglog([r[key] for r in rr], [r[err] for r in rr], style, color=colour,
                              label=fam)
            plotting.pareto_axes(ax, rows, key, err, xlabel, elabel, i == 0 and j == 0)
    fig.suptitle("Synolakis non-breaking run-up (H/d = 0.0185, 1:19.85 beach): error against cost",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(rows, path):
    with open(path, "w") as fh:
        fh.write("| run | particles | wall [s] | profile RMSE/d (analytic) | lab RMSE/d | R/d (lab 0.076) "
                 "| uniform particles / wall time for the same profile error |\n"
                 "|---|---|---|---|---|---|---|\n")
        for r in rows:
            same = "-"
            if r["family"] != "uniform":
                sp, sw = r["saving_particles_profile"], r["saving_wall_s_profile"]
                same = (f"{sp:.2f}x / {sw:.2f}x" if np.isfinite(sp) else
                        "outside the uniform runs' range")
            fh.write(f"| {r['family']}, {r['label']} | {r['particles']} | {r['wall_s']:.0f} | "
                     f"{r['profile']:.4f} | {r['lab']:.4f} | {r['R_over_d']:.3f} | {same} |\n")


#: flat particles on the wave, both schemes: how each run ended
STABILITY = [f"nb_ellipsoidal{a}_dsplane_smooth{sfx}" for a in ("6_dx6", "8_dx9", "12_dx13.5", "16_dx18")
             for sfx in ("", "_conventional")]


def outcome(name):
    """How the run ended, from its console log: "t/T = 75 (steps, wall)", the stop message, or
    "not run"."""
    import re
    try:
        text = open(os.path.join(runup.RUNS, name + ".log")).read()
    except OSError:
        return "not run"
    stop = re.search(r"run stopped: (.*?)(?:; the state at failure|$)", text, re.M)
    if stop:
        return "stopped: " + stop[1]
    done = re.search(r"\((\d+) steps, ([0-9.]+) s wall", text)
    return f"t/T = 75 ({done[1]} steps, {float(done[2]):.0f} s)" if done else "running"


def report():
    rows = rows_of_runs(list(SAVINGS))
    if not rows:
        return 1
    savings(rows)
    os.makedirs(OUT, exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(os.path.join(OUT, "runup_savings.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        w.writerows(rows)
    table(rows, os.path.join(OUT, "runup_savings.md"))
    with open(os.path.join(OUT, "runup_savings.md"), "a") as fh:
        fh.write("\n| flat particles on the wave | how the run ended |\n|---|---|\n")
        for name in STABILITY:
            fh.write(f"| {name} | {outcome(name)} |\n")
    plot(rows, os.path.join(OUT, "runup_savings.png"))
    for r in rows:
        print(f"{r['variant']:38s} {r['particles']:6d} {r['wall_s']:7.0f} s  profile {r['profile']:.4f}"
              f"  lab {r['lab']:.4f}  R/d {r['R_over_d']:.3f}")
    print(f"wrote {OUT}/runup_savings.csv, .md and .png")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="*", choices=list(SAVINGS), help="run only these")
    ap.add_argument("--report", action="store_true", help="run nothing: the report from the runs made")
    args = ap.parse_args(argv)
    if not args.report:
        for name in args.only or list(SAVINGS):
            if finished(name) is not None:
                print(f"{name}: made already (runs/bench_runup/{name}); delete it to run again")
                continue
            if runup.run(name, 1):
                print(f"{name}: the run failed (runs/bench_runup/{name}.log)")
    return report()


if __name__ == "__main__":
    sys.exit(main())
