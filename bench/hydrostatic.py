"""Hydrostatic tanks to t = 10 s (seed ch. 5(1)-(2), METHOD.md §9.1-9.2), both schemes.

    ./run bench hydrostatic                      # writes bench/results/hydrostatic.csv and .png
    ./run bench hydrostatic --end 1 --cases hydrostatic_tank

For each shipped hydrostatic case and each scheme (proposed / conventional, seed Table 1) the case
runs to ``--end`` exactly as shipped (only the scheme changes). Reported: the relative L2 pressure
error of seed eq. 27 against ``rho g (eta0 - z)`` and offset-free against
``rho g (eta0 - dx/(2 alpha) - z)`` (METHOD.md §6.2), the largest fluid speed, steps, wall time.
A run that goes unstable is reported with the time and message of its failure. Cases are run in
separate processes, two at a time (``--jobs``).
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CASES = ["hydrostatic_tank", "hydrostatic_ellipsoidal", "hydrostatic_cosine_bottom"]


def one(case_name, scheme, end, outdir, overrides=None, tag=""):
    """Run one case in this process, with top-level case blocks replaced by ``overrides`` (e.g.
    ``{"transform": {"kind": "ellipsoidal", "alpha": 1.5}}``); print a JSON line with the results."""
    import petsc4py
    petsc4py.init([sys.argv[0]])
    import yaml
    from sph2mpi.io import diagnostics
    from sph2mpi.isph.step import UnstableRun
    from sph2mpi.parallel.pressure_solver import PPEError
    from sph2mpi.runtime import tune_malloc
    from sph2mpi.simulation import load_case
    tune_malloc()
    with open(os.path.join(ROOT, "cases", case_name + ".yaml")) as f:
        case = yaml.safe_load(f)
    case["scheme"] = scheme
    case["name"] = f"{case_name}{tag}_{scheme}"
    case.update(overrides or {})
    case["output"]["directory"] = outdir
    case["output"]["interval"] = max(end / 20, 1e-3)
    sim = load_case(case)
    t0, c0 = time.perf_counter(), time.process_time()
    failure, ksp = "", float("nan")
    try:
        ksp = sim.run(end=end, quiet=True).ksp_iterations_mean
    except (UnstableRun, PPEError) as exc:
        failure = str(exc)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    c = sim.case
    e, e_off = diagnostics.hydrostatic_error(sim.particles, sim.transform, c.physics.rho,
                                             c.physics.gravity, c.fluid[0].level, sim.dx)
    print(json.dumps({"case": case_name, "tag": tag, "transform": case.get("transform"),
                      "overrides": overrides or {},
                      "scheme": scheme, "t": sim.t, "steps": sim.step_no,
                      "particles": sim.particles.n, "e_L2": e, "e_L2_offset_free": e_off,
                      "max_speed": diagnostics.max_speed(sim.particles), "wall_s": wall,
                      "ksp_iterations_mean": ksp, "cpu_s": cpu,
                      "failure": failure, "run": str(c.output_dir / (c.name + ".xdmf"))}))


def run_jobs(jobs, end, runs_dir, n_jobs, fresh=False, cached_only=False):
    """Run ``(case, scheme, overrides or None, tag)`` jobs, ``n_jobs`` processes at a time; a
    run that dies is reported with its exit code and stderr tail and kept as a failed row.

    Every finished run is appended at once to ``runs_dir/results.jsonl``; a later call with the
    same job and ``end`` takes it from there instead of running it again (unless ``fresh``), so
    a sweep of hours that was interrupted continues where it stopped. ``cached_only`` runs
    nothing and returns what the cache holds (a report on a sweep still running)."""
    os.makedirs(runs_dir, exist_ok=True)
    cache_path = os.path.join(runs_dir, "results.jsonl")
    cache = {}
    if not fresh and os.path.exists(cache_path):
        with open(cache_path) as f:
            for line in f:
                if line.strip():
                    r = json.loads(line)
                    cache[r["key"]] = r

    def key(c, s, ov, tag):
        return json.dumps([c, s, ov or {}, tag, end], sort_keys=True)

    todo, results, running = [], {}, []
    for n, job in enumerate(jobs):
        k = key(*job)
        if k in cache:
            results[n] = cache[k]
            print(f"cached: {job[0]}{job[3]} {job[1]}", flush=True)
        elif not cached_only:
            todo.append((n, job))
    while todo or running:
        while todo and len(running) < n_jobs:
            n, (c, s, ov, tag) = todo.pop(0)
            cmd = [sys.executable, __file__, "--end", str(end), "--one", c, s, runs_dir,
                   "--tag", tag] + (["--overrides", json.dumps(ov)] if ov else [])
            running.append((subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                             text=True), n, (c, s, ov, tag)))
        # wait for whichever run finishes first
        while True:
            done = [item for item in running if item[0].poll() is not None]
            if done:
                break
            time.sleep(0.5)
        item = done[0]
        running.remove(item)
        p, n, (c, s, ov, tag) = item
        out, err = p.communicate()
        lines = [l for l in out.splitlines() if l.startswith("{")]
        if p.returncode or not lines:
            msg = f"process exit {p.returncode}: {err.strip().splitlines()[-1] if err.strip() else ''}"
            print(f"run failed: {c} {s} {tag}: {msg}", file=sys.stderr, flush=True)
            results[n] = {"case": c, "tag": tag, "overrides": ov or {}, "scheme": s,
                          "t": float("nan"), "failure": msg}
            continue
        r = results[n] = {**json.loads(lines[-1]), "key": key(c, s, ov, tag)}
        with open(cache_path, "a") as f:
            f.write(json.dumps(r) + "\n")
        print(f"{r['case'] + r['tag']:34s} {r['scheme']:12s} t={r['t']:.3f} e_L2={r['e_L2']:.3e} "
              f"offset-free={r['e_L2_offset_free']:.3e} max|v|={r['max_speed']:.2e} "
              f"wall={r['wall_s']:.0f}s {r['failure'][:120]}", flush=True)
    return [results[n] for n in sorted(results)]


def plot(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from sph2mpi.io.frames import read_frames
    fig, axes = plt.subplots(1, len(CASES), figsize=(12, 4), sharey=True)
    for ax, name in zip(axes, CASES):
        for r in results:
            if r["case"] != name or not os.path.exists(r.get("run", "")):
                continue                      # (results cached before issue 17 name an .h5)
            fr = read_frames(r["run"], last=True)[0]
            f = fr["kind"] == 0
            z, p = fr["position"][f, 1], fr["pressure"][f]
            ax.plot(p / 1e3, z, ".", ms=2, label=f"{r['scheme']} (e_L2 off-free {r['e_L2_offset_free']:.1e})")
        zz = np.linspace(0, 0.25, 2)
        ax.plot(1000 * 9.81 * (0.25 - zz) / 1e3, zz, "k-", lw=1, label="rho g (eta0 - z)")
        ax.set_title(f"{name}, t = {results[0]['t']:.3g} s", fontsize=9)
        ax.set_xlabel("p [kPa]")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("z [m]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--end", type=float, default=10.0)
    ap.add_argument("--cases", nargs="+", default=CASES)
    ap.add_argument("--schemes", nargs="+", default=["proposed", "conventional"])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(HERE, "results", "hydrostatic.csv"))
    ap.add_argument("--one", nargs=3, metavar=("CASE", "SCHEME", "OUTDIR"), help=argparse.SUPPRESS)
    ap.add_argument("--overrides", default=None, help=argparse.SUPPRESS)   # JSON, with --one
    ap.add_argument("--tag", default="", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        one(args.one[0], args.one[1], args.end, args.one[2],
            json.loads(args.overrides) if args.overrides else None, args.tag)
        return 0
    runs_dir = os.path.join(ROOT, "runs", "bench_hydrostatic")
    results = run_jobs([(c, s, None, "") for c in args.cases for s in args.schemes], args.end,
                       runs_dir, args.jobs)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    keys = ["case", "scheme", "t", "steps", "particles", "e_L2", "e_L2_offset_free", "max_speed",
            "wall_s", "failure"]
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(results)
    if {r["case"] for r in results} >= set(CASES):
        plot(results, os.path.splitext(args.out)[0] + ".png")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
