"""Solitary-wave run-up on the 1:19.85 beach against Synolakis (1987) (NTHMP BP1 and BP4).

    ./run bench runup run VARIANT [--ranks 2]   # one run, mpirun -n 2, into runs/bench_runup/
    ./run bench runup report [VARIANT ...]      # bench/results/runup.csv, .md and runup_*.png

Variants (``VARIANTS``): the shipped cases cases/runup_synolakis_nonbreaking.yaml and
_breaking.yaml with ``--set`` overrides (map, resolution). ``report`` reads each finished run's
frames and gauge CSV:

* run-up R/d: the largest ``shoreline_z - d`` of the shoreline gauge (output.shoreline), against
  the lab's 0.074-0.078 (H/d 0.018-0.019; goal within 10 % of 0.076) and 0.51-0.55 (H/d
  0.27-0.32, breaking; goal within 10 % of 0.53), from ../shared/data/synolakis1987_runup_1in19.85;
* free-surface profiles at the lab's and the analytic solution's times (t/T = 30 ... 70, T =
  sqrt(d/g)): eta(x) from the frame nearest each time (the top of the highest fluid particle's
  cell within dx of the point, among those with two fluid neighbours; on a dry point the bed),
  RMSE of
  eta/d over the lab points and over the analytic points wet in the solution
  (../shared/data/synolakis1987_bp1_analytic; H/d = 0.019 there, 0.0185 in the lab and here);
* plots: profiles over the lab points, the shoreline x(t), the particles at the largest run-up.
"""

import argparse
import csv
import math
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(HERE, "results")
DATA = os.path.join(ROOT, "..", "shared", "data")
LAB = os.path.join(DATA, "synolakis1987_runup_1in19.85")
ANALYTIC = os.path.join(DATA, "synolakis1987_bp1_analytic")
RUNS = os.path.join(ROOT, "runs", "bench_runup")
NB, BR = "runup_synolakis_nonbreaking", "runup_synolakis_breaking"

#: the settings before issue 18's bed-friction work: DS against the dummies' pair direction (a
#: numerical bed friction), no wall shear model
OLD = ["stabilisation.ds.walls=pair", "physics.bed_friction.kind=none"]
#: the shipped cases' settings since: DS against the bed line, the smooth-bed log law
NEW = ["stabilisation.ds.walls=plane", "physics.bed_friction.kind=log_law"]
UNIFORM = ["transform.kind=bottom_fitted"]
#: the non-breaking case's sigma map before issue 19 raised the alpha bound (D_min 6 cm: alpha <= 4)
AMAX4 = ["transform.D_min=0.06"]
#: constant flat particles following the bed (add transform.alpha)
ELLIPSOIDAL = ["transform.kind=bottom_fitted_ellipsoidal"]
TO_50T = ["time.end=6.306"]                     # breaking: to t/T = 50, past the largest run-up

#: name -> (case, --set pairs)
VARIANTS = {
    "nb_sigma6_dx4": (NB, ["resolution.dx=0.04"] + AMAX4 + OLD),
    "nb_sigma6_dx4_xsph0.03": (NB, ["resolution.dx=0.04", "stabilisation.xsph.epsilon=0.03"] + AMAX4
                               + OLD),
    "nb_sigma6_dx4_xsph0.01": (NB, ["resolution.dx=0.04", "stabilisation.xsph.epsilon=0.01"] + AMAX4
                               + OLD),
    "nb_sigma12_dx2": (NB, AMAX4 + OLD),
    "nb_sigma24_dx1": (NB, ["resolution.dx=0.01"] + AMAX4 + OLD),
    "nb_uniform_dx1": (NB, UNIFORM + ["resolution.dx=0.01"] + OLD),
    "nb_uniform_dx2": (NB, UNIFORM + ["resolution.dx=0.02"] + OLD),
    "nb_ellipsoidal4_dx2": (NB, ["transform.kind=bottom_fitted_ellipsoidal", "transform.alpha=4"]
                            + OLD),
    "br_uniform_dx1": (BR, UNIFORM + TO_50T + OLD),
    "br_uniform_dx2": (BR, UNIFORM + ["resolution.dx=0.02"] + OLD),
    "br_sigma8_dx2": (BR, ["resolution.dx=0.02"] + OLD),
    "br_uniform_dx1_dsplane": (BR, UNIFORM + TO_50T + ["stabilisation.ds.walls=plane",
                                                       "physics.bed_friction.kind=none"]),
    "nb_sigma6_dx4_dsplane_smooth": (NB, ["resolution.dx=0.04"] + AMAX4 + NEW),
    "nb_sigma12_dx2_dsplane_smooth": (NB, AMAX4 + NEW),
    "br_uniform_dx2_dsplane_smooth": (BR, UNIFORM + ["resolution.dx=0.02"] + NEW),
    "br_uniform_dx1_dsplane_smooth": (BR, UNIFORM + TO_50T + NEW),
    "br_sigma8_dx2_dsplane_smooth": (BR, ["resolution.dx=0.02"] + TO_50T + NEW),
    "br_sigma16_dx1_dsplane_smooth": (BR, TO_50T + NEW),
    # issue 19's savings (bench/runup_savings.py): uniform, constant-alpha and sigma particles with
    # the shipped settings
    "nb_uniform_dx4_dsplane_smooth": (NB, UNIFORM + ["resolution.dx=0.04"] + NEW),
    "nb_uniform_dx2_dsplane_smooth": (NB, UNIFORM + ["resolution.dx=0.02"] + NEW),
    "nb_uniform_dx1_dsplane_smooth": (NB, UNIFORM + ["resolution.dx=0.01"] + NEW),
    "nb_ellipsoidal2_dx4_dsplane_smooth": (NB, ELLIPSOIDAL + ["transform.alpha=2",
                                                             "resolution.dx=0.04"] + NEW),
    "nb_ellipsoidal4_dx4_dsplane_smooth": (NB, ELLIPSOIDAL + ["transform.alpha=4",
                                                             "resolution.dx=0.04"] + NEW),
    "nb_sigma6_dx6_dsplane_smooth": (NB, ["resolution.dx=0.06", "transform.H_hat=0.36",
                                          "transform.D_min=0.09"] + NEW),
    "nb_sigma6_dx2_dsplane_smooth": (NB, ["transform.H_hat=0.12", "transform.D_min=0.03"] + NEW),
    # sigma to alpha = 8 over the shallow beach (D_min 3 cm; 1.5 cm, alpha 16, is refused since:
    # docs/validation.md#flat-particles-beyond-alpha--4)
    "nb_sigma6_dx4_amax8_dsplane_smooth": (NB, ["resolution.dx=0.04", "transform.D_min=0.03"] + NEW),
    "nb_sigma12_dx2_amax8_dsplane_smooth": (NB, ["transform.D_min=0.03"] + NEW),   # the case
    # DS in the column stretch's metric (issue 19, sigma's crest) on the run-up
    "nb_sigma6_dx4_amax8_dsplane_smooth_stretch": (NB, ["resolution.dx=0.04", "transform.D_min=0.03"]
                                                   + NEW + ["stabilisation.ds.stretch=column"]),
    # flat particles beyond alpha = 4: real vertical spacing 1-1.1 cm at every alpha
    **{f"nb_ellipsoidal{a}_dx{d:g}_dsplane_smooth{sfx}":
       (NB, ELLIPSOIDAL + [f"transform.alpha={a}", f"resolution.dx={d / 100:g}"] + NEW + scheme)
       for a, d in ((6, 6), (8, 9), (12, 13.5), (16, 18))
       for sfx, scheme in (("", []), ("_conventional", ["scheme=conventional"]))},
}
#: the lab's maximum run-up R/d for each case's H/d band, and the goals' centre
LAB_BANDS = {NB: (0.018, 0.019, 0.076), BR: (0.27, 0.32, 0.53)}


def run(name, ranks):
    case, pairs = VARIANTS[name]
    cmd = (["mpirun", "-n", str(ranks)] if ranks > 1 else []) + [
        sys.executable, "-m", "sph2mpi", os.path.join(ROOT, "cases", case + ".yaml"),
        "--set", f"name={name}", "--set", f"output.directory={RUNS}/{name}"]
    for p in pairs:
        cmd += ["--set", p]
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
    print(" ".join(cmd), flush=True)
    os.makedirs(RUNS, exist_ok=True)
    with open(os.path.join(RUNS, name + ".log"), "w") as log:     # the console, for the wall time
        log.write(" ".join(cmd) + "\n")
        p = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True)
        for line in p.stdout:
            sys.stdout.write(line)
            log.write(line)
        return p.wait()


def wall_time(name):
    """The run's wall time [s] and rank count from its console log (nan, 0 when not there)."""
    import re
    try:
        text = open(os.path.join(RUNS, name + ".log")).read()
    except OSError:
        return float("nan"), 0
    m = re.findall(r"\((\d+) steps, ([0-9.]+) s wall", text)
    ranks = re.findall(r"mpirun -n (\d+)", text)
    return (float(m[-1][1]) if m else float("nan")), (int(ranks[0]) if ranks else 1)


def lab_runup(case):
    """(H/d, R/d) of the experiments in the case's H/d band."""
    rows = np.loadtxt(os.path.join(LAB, "Lab_runup.txt"), comments="#")
    lo, hi, _ = LAB_BANDS[case]
    keep = (rows[:, 0] >= lo - 1e-9) & (rows[:, 0] <= hi + 1e-9)
    return rows[keep, 0], rows[keep, 1]


def lab_profiles():
    """{t/T: (x_lab/d, eta/d)} of the non-breaking lab case."""
    out = {}
    for t in (30, 40, 50, 60, 70):
        a = np.loadtxt(os.path.join(LAB, f"profile_H0.0185_t{t}.txt"))
        out[t] = (a[:, 0], a[:, 1])
    return out


def analytic_profiles():
    """{t/T: (x_lab/d, eta/d)} of the analytic solution (NaN: dry)."""
    with open(os.path.join(ANALYTIC, "canonical_profiles.txt")) as fh:
        lines = [l.split() for l in fh.read().splitlines()[5:] if l.strip()]
    a = np.array([[float(v) for v in l] for l in lines])
    return {t: (a[:, 0], a[:, 1 + k]) for k, t in enumerate(range(35, 75, 5))}


class Run:
    """A finished run: its case, transform, frames and gauges."""

    def __init__(self, name):
        import h5py
        import yaml
        from sph2mpi.case import parse_case
        from sph2mpi.io.frames import frame_files, read_frames, read_gauges
        self.name = name
        self.dir = os.path.join(RUNS, name)
        files = frame_files(self.dir)
        with h5py.File(files[0], "r") as f:
            text = f.attrs["case"]
            self.n_particles = int(f.attrs["n_particles"])
        self.case = parse_case(yaml.safe_load(text))
        self.transform = self.case.transform.build()
        self.frames = read_frames(self.dir)
        self.gauges = read_gauges(self.dir)
        self.d = self.case.fluid[0].level
        self.T = math.sqrt(self.d / self.case.physics.gravity)
        xs = np.linspace(self.case.domain.x_min, self.case.domain.x_max, 200001)
        self.x_shore = float(xs[np.argmax(self.transform.bottom.h(xs) >= self.d)])   # x_lab = 0
        self.wall_s, self.ranks = wall_time(name)

    def x_lab(self, x):
        return (self.x_shore - np.asarray(x)) / self.d

    def x_real(self, x_lab_over_d):
        return self.x_shore - np.asarray(x_lab_over_d) * self.d

    def frame_at(self, t_over_T):
        times = np.array([f["time"] for f in self.frames])
        k = int(np.argmin(np.abs(times - t_over_T * self.T)))
        return self.frames[k] if abs(times[k] / self.T - t_over_T) < 0.5 else None

    def surface(self, frame, x_lab_over_d):
        """eta/d at the points: the top of the highest fluid particle's cell (its real position
        plus half its real height V / dx) among the particles within dx of the point that have
        two fluid neighbours within the kernel support (analysis space); the bed where none."""
        from scipy.spatial import cKDTree
        dx = self.case.resolution.dx
        f = frame["kind"] == 0
        x, z = frame["position"][f, 0], frame["position"][f, 1]
        top = z + self.transform.volume_real(x, frame["volume"][f]) / (2.0 * dx)
        ph = np.column_stack((x, self.transform.to_analysis(x, z)))
        rc = 2.0 * self.case.resolution.smoothing_length
        counts = cKDTree(ph).query_ball_point(ph, rc, return_length=True) - 1
        keep = counts >= 2
        x, top = x[keep], top[keep]
        order = np.argsort(x)
        x, top = x[order], top[order]
        xs = np.atleast_1d(self.x_real(x_lab_over_d))
        lo = np.searchsorted(x, xs - dx)
        hi = np.searchsorted(x, xs + dx)
        level = np.array([top[a:b].max() if b > a else np.nan for a, b in zip(lo, hi)])
        bed = self.transform.bottom.h(xs)
        return (np.where(np.isnan(level), bed, level) - self.d) / self.d

    def runup(self):
        z = self.gauges["shoreline_z"]
        k = int(np.nanargmax(z))
        return (float(z[k]) - self.d) / self.d, float(self.gauges["time"][k])


def report(names):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(OUT, exist_ok=True)
    lab, ana = lab_profiles(), analytic_profiles()
    rows, runs = [], []
    for name in names:
        try:
            r = Run(name)
        except (FileNotFoundError, ValueError) as exc:
            print(f"{name}: no run ({exc})")
            continue
        runs.append(r)
        case = VARIANTS[name][0]
        R, t_R = r.runup()
        row = {"variant": name, "case": case, "transform": r.case.transform.kind,
               "dx": r.case.resolution.dx, "particles": r.n_particles,
               "steps": r.frames[-1]["step"], "t_end_over_T": r.frames[-1]["time"] / r.T,
               "wall_s": r.wall_s, "ranks": r.ranks,
               "R_over_d": R, "t_R_over_T": t_R / r.T,
               "R_goal": LAB_BANDS[case][2], "R_error": R / LAB_BANDS[case][2] - 1.0}
        if case == NB:
            for t, (xl, eta) in lab.items():
                fr = r.frame_at(t)
                row[f"rmse_lab_t{t}"] = (float(np.sqrt(np.mean((r.surface(fr, xl) - eta) ** 2)))
                                         if fr is not None else float("nan"))
            for t, (xl, eta) in ana.items():
                fr = r.frame_at(t)
                wet = np.isfinite(eta) & (xl <= r.x_lab(0.0))
                row[f"rmse_analytic_t{t}"] = (
                    float(np.sqrt(np.mean((r.surface(fr, xl[wet]) - eta[wet]) ** 2)))
                    if fr is not None else float("nan"))
        rows.append(row)
        print(", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                        for k, v in row.items()), flush=True)
    if not rows:
        return 1
    keys = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    with open(os.path.join(OUT, "runup.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        w.writerows(rows)
    with open(os.path.join(OUT, "runup.md"), "w") as fh:         # the table docs/validation.md shows
        fh.write("| variant | particles | ranks | wall [s] | R/d (lab) | R error | profile RMSE / d at "
                 "t/T = 30, 40, 50, 60, 70 (lab) | RMSE / d vs analytic, t/T = 35-70 |\n"
                 "|---|---|---|---|---|---|---|---|\n")
        for row in rows:
            lo, hi, _ = LAB_BANDS[row["case"]]
            lab_R = lab_runup(row["case"])[1]
            prof = (", ".join(f"{row[f'rmse_lab_t{t}']:.4f}" for t in (30, 40, 50, 60, 70))
                    if "rmse_lab_t30" in row else "- (no lab profiles)")
            ana = [row[f"rmse_analytic_t{t}"] for t in range(35, 75, 5) if f"rmse_analytic_t{t}" in row]
            fh.write(f"| {row['variant']} | {row['particles']} | {row['ranks']} | {row['wall_s']:.0f} | "
                     f"{row['R_over_d']:.3f} ({lab_R.min():.3f}-{lab_R.max():.3f}) | "
                     f"{100 * row['R_error']:+.0f} % | {prof} | "
                     + (f"{min(ana):.4f}-{max(ana):.4f}" if ana else "-") + " |\n")
    nb = [r for r in runs if VARIANTS[r.name][0] == NB]
    if nb:
        def lab_and_analytic(ax, t):
            ax.plot(*lab[t], "k.", ms=4, label="lab (Synolakis 1987)")
            if t in ana:
                ax.plot(*ana[t], "k--", lw=1, label="analytic (H/d = 0.019)")
        profile_panels(plt, nb, (30, 40, 50, 60, 70), np.linspace(-3.0, 25.0, 561), (-0.02, 0.08),
                       "runup_profiles_nonbreaking.png", lab_and_analytic)
    br = [r for r in runs if VARIANTS[r.name][0] == BR]
    if br:                             # no lab profiles for this case in the data: the runs only
        profile_panels(plt, br, (15, 20, 25, 30), np.linspace(-12.0, 20.0, 641), (-0.1, 0.7),
                       "runup_profiles_breaking.png")
    fig, ax = plt.subplots(figsize=(8, 4))
    for k, r in enumerate(runs):            # tab10 colours, a new line style every 10 runs
        g = r.gauges
        ax.plot(g["time"] / r.T, (g["shoreline_z"] - r.d) / r.d, lw=1, label=r.name,
                ls=("-", "--", ":")[k // 10 % 3])
    for case, (lo, hi, goal) in LAB_BANDS.items():
        if any(VARIANTS[r.name][0] == case for r in runs):
            ax.axhspan(goal * 0.9, goal * 1.1, color="0.85", zorder=0)
            ax.axhline(goal, color="k", ls=":", lw=1)
    ax.set_xlabel("t / T")
    ax.set_ylabel("shoreline height / d")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "runup_shoreline.png"), dpi=110)
    fig, ax = plt.subplots(figsize=(8, 4))             # the shoreline x(t), lab coordinates
    for k, r in enumerate(runs):
        ax.plot(r.gauges["time"] / r.T, r.x_lab(r.gauges["shoreline_x"]), lw=1, label=r.name,
                ls=("-", "--", ":")[k // 10 % 3])
    ax.set_xlabel("t / T")
    ax.set_ylabel("shoreline x / d (offshore positive)")
    ax.invert_yaxis()
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "runup_shoreline_x.png"), dpi=110)
    for r in runs:                     # the tongue at the largest run-up
        R, t_R = r.runup()
        fr = min(r.frames, key=lambda f: abs(f["time"] - t_R))
        x, z = fr["position"][:, 0], fr["position"][:, 1]
        f = fr["kind"] == 0
        near = np.abs(x - r.x_real(0.0)) < 25 * r.d * abs(R) + 0.5
        fig, ax = plt.subplots(figsize=(9, 3))
        ax.scatter(x[near & f], z[near & f], s=3, c=np.hypot(*fr["velocity"][near & f].T),
                   cmap="viridis")
        ax.scatter(x[near & ~f], z[near & ~f], s=2, c="0.6")
        ax.axhline(r.d, color="k", lw=0.5)
        ax.set_title(f"{r.name}: t/T = {fr['time'] / r.T:.1f} (largest run-up at {t_R / r.T:.1f})")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
        fig.tight_layout()
        fig.savefig(os.path.join(OUT, f"runup_tongue_{r.name}.png"), dpi=110)
    print(f"wrote {OUT}/runup.csv, runup.md and the plots")
    return 0


def profile_panels(plt, runs, times, xs, ylim, name, data=None):
    """One panel of eta/d against x_lab/d per time: each run's surface, the bed, ``data(ax, t)``."""
    fig, axes = plt.subplots(len(times), 1, figsize=(9, 2.4 * len(times)), sharex=True)
    for ax, t in zip(axes, times):
        if data is not None:
            data(ax, t)
        for r in runs:
            fr = r.frame_at(t)
            if fr is not None:
                ax.plot(xs, r.surface(fr, xs), lw=1, label=r.name)
        ax.plot(xs, np.maximum(-xs / 19.85, -1.0), color="0.6", lw=0.8)
        ax.set_ylim(*ylim)
        ax.set_ylabel(f"eta/d, t/T = {t}")
    axes[0].legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("x/d (from the initial shoreline, offshore positive)")
    axes[-1].invert_xaxis()
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, name), dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("run")
    a.add_argument("variant", choices=list(VARIANTS))
    a.add_argument("--ranks", type=int, default=2)
    b = sub.add_parser("report")
    b.add_argument("variants", nargs="*", choices=list(VARIANTS) + [[]])
    args = ap.parse_args()
    if args.cmd == "run":
        return run(args.variant, args.ranks)
    return report(args.variants or list(VARIANTS))


if __name__ == "__main__":
    sys.exit(main())
