"""The seed's two hydrostatic studies (ch. 5(1)-(2), METHOD.md §9.1-9.2), both schemes.

    ./run bench paper_hydrostatics                     # the paper's ranges, t = 10 s (hours)
    ./run bench paper_hydrostatics --extended          # plus alpha 0.25, 3, 3.5, 4 and R 6-8 cm
    ./run bench paper_hydrostatics --end 0.5 --alphas 1 2.5 --radii 0.01 0.05   # a quick look

Ellipsoidal particles in the hydrostatic tank (alpha 0.5 ... 2.5 in steps of 0.25) and
bottom-fitted particles over h = R cos(2 pi x / 0.5 m) (R = 1 ... 5 cm); each point is the
shipped case (``cases/hydrostatic_ellipsoidal.yaml``, ``cases/hydrostatic_cosine_bottom.yaml``)
with its transform changed, run to ``--end`` by ``bench/hydrostatic.py`` in its own process, two at
a time (both cores). Writes ``bench/results/paper_hydrostatics.csv`` and ``.png`` (e_L2 of seed
eq. 27 both ways against alpha and R, log scale; a run that went unstable is marked with the time
it stopped).
"""

import argparse
import csv
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import hydrostatic  # noqa: E402

PAPER_ALPHAS = [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5]
PAPER_RADII = [0.01, 0.02, 0.03, 0.04, 0.05]
EXTRA_ALPHAS = [0.25, 3.0, 3.5, 4.0]
EXTRA_RADII = [0.06, 0.07, 0.08]


#: the seed's method as METHOD.md specifies it, and this project's defaults (README "Choosing settings")
VARIANTS = {
    "seed": {"moments": "analysis", "free_surface": {"scan": False}},
    "improved": {},
}


#: alphas at which the improved variant is run too, to show it equals the seed's there
ALPHA_CHECKS = (0.25, 2.5, 4.0)


def jobs(alphas, radii, schemes, variants):
    """Largest runs first (cost ~ particle count ~ alpha), so that two workers finish together.
    The cosine-bed points come first: the variants differ there (for constant alpha they build
    the same operators and flag the same surface in still water)."""
    out = []
    for v in variants:
        for R in radii:
            for s in schemes:
                out.append(("hydrostatic_cosine_bottom", s,
                            {"transform": {"kind": "bottom_fitted",
                                           "bottom": {"kind": "cosine", "R": R, "Lx": 0.5}},
                             **VARIANTS[v]}, f"_R{100 * R:g}cm_{v}"))
    for v in variants:
        for a in sorted(alphas, reverse=True):
            if v != "seed" and a not in ALPHA_CHECKS:
                continue
            for s in schemes:
                out.append(("hydrostatic_ellipsoidal", s,
                            {"transform": {"kind": "ellipsoidal", "alpha": a}, **VARIANTS[v]},
                            f"_alpha{a:g}_{v}"))
    return out


def variant(r):
    return r["tag"].rsplit("_", 1)[-1]


def parameter(r):
    tr = r.get("overrides", {}).get("transform") or r.get("transform") or {}
    return ("alpha", tr["alpha"]) if tr.get("kind") == "ellipsoidal" else ("R", tr["bottom"]["R"])


def plot(results, path, end):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, name, unit in ((axes[0], "alpha", ""), (axes[1], "R", " [cm]")):
        for scheme, colour in (("proposed", "C0"), ("conventional", "C1")):
            rows = sorted((r for r in results if r["scheme"] == scheme and parameter(r)[0] == name),
                          key=lambda r: parameter(r)[1])
            xs = [parameter(r)[1] * (100 if name == "R" else 1) for r in rows]
            for key, style, label in (("e_L2", "o-", "e_L2"), ("e_L2_offset_free", "s--", "offset-free")):
                ok = [(x, r[key]) for x, r in zip(xs, rows) if not r.get("failure") and key in r]
                if ok:
                    ax.semilogy(*zip(*ok), style, color=colour, label=f"{scheme}, {label}", ms=4)
            for x, r in zip(xs, rows):
                if r.get("failure"):
                    ax.axvline(x, color=colour, alpha=0.3, lw=4)
                    ax.annotate(f"unstable\nt={r['t']:.2g}s", (x, 0.5), xycoords=("data", "axes fraction"),
                                fontsize=7, color=colour, ha="center")
        ax.set_xlabel(name + unit)
        ax.set_ylabel("relative L2 pressure error (seed eq. 27)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    axes[0].set_title(f"ellipsoidal particles, hydrostatic tank, t = {end:g} s", fontsize=9)
    axes[1].set_title(f"bottom-fitted, cosine bed Lx = 50 cm, t = {end:g} s", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--end", type=float, default=10.0)
    ap.add_argument("--alphas", type=float, nargs="*", default=PAPER_ALPHAS)
    ap.add_argument("--radii", type=float, nargs="*", default=PAPER_RADII)
    ap.add_argument("--extended", action="store_true", help="add the points beyond the paper")
    ap.add_argument("--schemes", nargs="+", default=["proposed", "conventional"])
    ap.add_argument("--variants", nargs="+", default=["improved", "seed"], choices=list(VARIANTS))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--fresh", action="store_true",
                    help="run every point again instead of reusing runs/.../results.jsonl")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "paper_hydrostatics.csv"))
    args = ap.parse_args(argv)
    alphas = sorted(set(args.alphas + (EXTRA_ALPHAS if args.extended else [])))
    radii = sorted(set(args.radii + (EXTRA_RADII if args.extended else [])))
    runs_dir = os.path.join(hydrostatic.ROOT, "runs", "bench_paper_hydrostatics")
    results = hydrostatic.run_jobs(jobs(alphas, radii, args.schemes, args.variants), args.end, runs_dir, args.jobs,
                                   fresh=args.fresh)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    keys = ["study", "value", "scheme", "t", "steps", "particles", "e_L2", "e_L2_offset_free",
            "max_speed", "wall_s", "failure"]
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in results:
            study, value = parameter(r)
            w.writerow({**r, "study": study, "value": value})
    plot(results, os.path.splitext(args.out)[0] + ".png", args.end)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
