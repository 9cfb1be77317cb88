"""The dam-break flood over a dry 1:50 slope (cases/flood_dry_slope.yaml) on uniform particles, on
sigma particles, and on sigma particles that split and merge (issue 19: refinement).

    ./run bench flood_refinement --jobs 2                 # every variant (see the table below)
    ./run bench flood_refinement --only sigma_refined_dx5 # one variant
    ./run bench flood_refinement --report                 # CSV and PNG from the saved runs

A variant ``{map}_dx{D}`` runs the case at dx = D cm to t = 12 s with ``python -m sph2mpi`` in a
process of its own (its log in the run directory, the command in the CSV):

* ``uniform``: the case as shipped (bottom-fitted, alpha = 1);
* ``sigma``: the sigma map of the case's comment, ``eta0 = H_hat = 0.6 m, D_min = 0.15 m``
  (alpha 1 in the reservoir to 3 at the top of the slope);
* ``sigma_refinedBB``: the same with ``refinement.enabled``, split above BB / 10 dx^2 (14: the
  default since issue 19's second session; 15: the first default; 13: tried), merge below 0.6.

The report (from the frames every 0.25 s and the gauges every 0.02 s): how far each run got and
how it stopped, its steps, wall time and particle counts, the analysis volumes ``V_hat / dx^2``
(1st and 99th percentile, extremes) and the neighbour count of the fluid particles on the slope
(x > 5 m: fluid and wall particles within the kernel support, in analysis space) over the run, the
front (the shoreline gauge) at 2, 4, ..., 12 s, and the gauges' RMSE against the uniform run at
the same dx. Writes bench/results/flood_refinement.csv, flood_refinement_series.csv and
flood_refinement.png; rows of variants whose runs are not on disk stay as the last report left
them (the PNG draws the runs on disk only).
"""

import csv
import glob
import json
import os
import re
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

CASE = os.path.join(ROOT, "cases", "flood_dry_slope.yaml")
RESULTS = os.path.join(HERE, "results")
SIGMA = ["transform.kind=sigma", "transform.eta0=0.6", "transform.H_hat=0.6",
         "transform.D_min=0.15"]
VARIANTS = ["uniform_dx5", "sigma_dx5", "sigma_refined15_dx5", "sigma_refined14_dx5",
            "sigma_refined13_dx5", "uniform_dx2.5", "sigma_dx2.5", "sigma_refined15_dx2.5",
            "sigma_refined14_dx2.5", "sigma_refined13_dx2.5"]
FRONT_TIMES = (2.0, 4.0, 6.0, 8.0, 10.0, 12.0)
SLOPE_X = 5.0


def settings(name):
    """The ``--set`` items of a variant (module docstring)."""
    m = re.fullmatch(r"(uniform|sigma|sigma_refined)(\d\d)?_dx([\d.]+)", name)
    out = [f"resolution.dx={float(m[3]) / 100:g}", f"name={name}"]
    if m[1] != "uniform":
        out += SIGMA
    if m[1] == "sigma_refined":
        out.append("refinement.enabled=true")
        if m[2]:
            out.append(f"refinement.split_above={int(m[2]) / 10:g}")
    return out


def command(name, runs_dir):
    sets = settings(name) + [f"output.directory={os.path.join(runs_dir, name)}",
                             "output.progress_interval=60"]
    return [sys.executable, "-m", "sph2mpi", CASE] + [a for s in sets for a in ("--set", s)]


def one(name, runs_dir):
    out = os.path.join(runs_dir, name)
    os.makedirs(out, exist_ok=True)
    cmd = command(name, runs_dir)
    with open(os.path.join(out, "log.txt"), "w") as log:
        rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT).returncode
    row = {"variant": name, "exit": rc, "directory": out,
           "command": "python -m sph2mpi cases/flood_dry_slope.yaml "
                      + " ".join(f"--set {s}" for s in settings(name))}
    with open(os.path.join(runs_dir, name + ".json"), "w") as f:
        json.dump(row, f)
    print(json.dumps(row))


def outcome(directory):
    """``(steps, wall seconds, how it ended)`` from the run's log."""
    text = open(os.path.join(directory, "log.txt")).read()
    done = re.search(r"\((\d+) steps, ([\d.]+) s wall", text)
    stop = re.search(r"run stopped: (.*?)(?:; the state at failure|$)", text, re.M)
    if done:
        return int(done[1]), float(done[2]), "t = 12 s"
    return None, None, (stop[1] if stop else "no end line in log.txt")


def frame_stats(directory, dx, transform):
    """Per frame: time, fluid particles, V_hat / dx^2 percentiles 1 / 99 and extremes, and the
    slope's neighbour counts (5th percentile, mean)."""
    from sph2mpi.core.kernels import get_kernel
    from sph2mpi.core.neighbours import build_neighbors
    from sph2mpi.io.frames import read_frames
    rc = get_kernel("wendland_c2").support_radius(1.5 * dx)
    out = []
    for f in read_frames(directory):
        if f["attrs"].get("failed"):
            continue
        k = f["kind"] == 0
        x = f["position"]
        pos = np.column_stack((x[:, 0], transform.to_analysis(x[:, 0], x[:, 1])))
        slope = np.flatnonzero(k & (x[:, 0] > SLOPE_X))
        order = np.concatenate((slope, np.setdiff1d(np.arange(len(x)), slope)))
        counts = build_neighbors(pos[order], rc, n_owned=len(slope)).counts if len(slope) else []
        vh = f["volume"][k] / dx ** 2
        out.append((f["time"], int(k.sum()), *np.percentile(vh, [0, 1, 99, 100]),
                    float(np.percentile(counts, 5)) if len(slope) else np.nan,
                    float(np.mean(counts)) if len(slope) else np.nan))
    return np.array(out)


def report(runs_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from sph2mpi.case import parse_case
    from sph2mpi.io.gauges_csv import read_gauges
    from variants import saved_rows
    rows = saved_rows(runs_dir, VARIANTS)
    if not rows:
        return
    stats, gauges, table = {}, {}, []
    for name, r in rows.items():
        case = parse_case(CASE, overrides=_overrides(name))
        dx = case.resolution.dx
        stats[name] = frame_stats(r["directory"], dx, case.transform.build())
        gauges[name] = read_gauges(glob.glob(os.path.join(r["directory"], "*_gauges.csv"))[0])
        steps, wall, end = outcome(r["directory"])
        s, g = stats[name], gauges[name]
        front = [float(np.interp(t, g["time"], g["shoreline_x"])) if t <= g["time"][-1] else np.nan
                 for t in FRONT_TIMES]
        ref = gauges.get(re.sub(r"^sigma(_refined\d*)?", "uniform", name))
        errs = {}
        for gname in ("G1", "G2", "G3", "G4", "G5"):
            if ref is not None and ref is not g:
                t = g["time"][g["time"] <= ref["time"][-1]]
                a = np.nan_to_num(np.interp(t, g["time"], g[gname]), nan=0.0)
                b = np.nan_to_num(np.interp(t, ref["time"], ref[gname]), nan=0.0)
                errs[gname] = float(np.sqrt(np.mean((a - b) ** 2)))
        table.append({"variant": name, "dx_m": dx, "end": end, "t_reached_s": g["time"][-1],
                      "steps": steps, "wall_s": wall, "fluid_start": int(s[0, 1]),
                      "fluid_end": int(s[-1, 1]),
                      "vhat_min": s[:, 2].min(), "vhat_p1_min": s[:, 3].min(),
                      "vhat_p99_max": s[:, 4].max(), "vhat_max": s[:, 5].max(),
                      "slope_neighbours_p5_min": np.nanmin(s[:, 6]) if len(s) > 1 else np.nan,
                      "slope_neighbours_mean": np.nanmean(s[:, 7]) if len(s) > 1 else np.nan,
                      **{f"front_{t:g}s_m": v for t, v in zip(FRONT_TIMES, front)},
                      **{f"{k}_rmse_vs_uniform_m": v for k, v in errs.items()},
                      "command": r["command"]})
    os.makedirs(RESULTS, exist_ok=True)
    series = [{"variant": n, "t_s": f"{row[0]:.3f}", "fluid": int(row[1]),
               "vhat_min": f"{row[2]:.3f}", "vhat_p1": f"{row[3]:.3f}", "vhat_p99": f"{row[4]:.3f}",
               "vhat_max": f"{row[5]:.3f}", "slope_neighbours_p5": f"{row[6]:.1f}",
               "slope_neighbours_mean": f"{row[7]:.2f}"} for n, s in stats.items() for row in s]
    for name, rows_of in (("flood_refinement.csv", table), ("flood_refinement_series.csv", series)):
        _write(os.path.join(RESULTS, name), kept_rows(os.path.join(RESULTS, name), rows_of))
    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    for name, s in stats.items():
        g = gauges[name]
        ax[0, 0].plot(g["time"], g["shoreline_x"], lw=1, label=name)
        ax[0, 1].plot(s[:, 0], s[:, 5], lw=1, label=f"{name}: max")
        ax[0, 1].plot(s[:, 0], s[:, 2], lw=1, ls=":", color=ax[0, 1].lines[-1].get_color())
        ax[1, 0].plot(s[:, 0], s[:, 7], lw=1, label=f"{name}: mean")
        ax[1, 0].plot(s[:, 0], s[:, 6], lw=1, ls=":", color=ax[1, 0].lines[-1].get_color())
        ax[1, 1].plot(g["time"], g["G4"], lw=1, label=name)
    for a, yl in zip(ax.ravel(), ("front (shoreline gauge) x [m]",
                                  "V_hat / dx^2: max (line), min (dotted)",
                                  "neighbours on the slope: mean (line), 5th pct (dotted)",
                                  "G4 (x = 15 m) level [m]")):
        a.set_xlabel("t [s]")
        a.set_ylabel(yl)
        a.legend(fontsize=7)
    fig.suptitle("Dam-break flood over a dry 1:50 slope: uniform, sigma, sigma with splitting")
    fig.tight_layout()
    fig.savefig(os.path.join(RESULTS, "flood_refinement.png"), dpi=110)
    plt.close(fig)
    print(open(os.path.join(RESULTS, "flood_refinement.csv")).read())


def kept_rows(path, rows):
    """``rows`` after the rows of ``path`` (a previous report) whose variant has no run now: a
    report from a partial re-run keeps the other variants' results (the PNG shows only the runs
    on disk)."""
    if not os.path.exists(path):
        return rows
    fresh = {r["variant"] for r in rows}
    with open(path, newline="") as f:
        old = [r for r in csv.DictReader(f) if r["variant"] not in fresh]
    return old + rows


def _overrides(name):
    from sph2mpi.case.loading import dotted_overrides
    return dotted_overrides(settings(name))


def _write(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(dict.fromkeys(k for r in rows for k in r)),
                           restval="")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()})


def summary(row):
    return f"{row['variant']}: exit {row['exit']}"


if __name__ == "__main__":
    from variants import drive
    sys.exit(drive(__file__, __doc__, VARIANTS, os.path.join(ROOT, "runs", "flood_refinement"),
                   one, report, summary))
