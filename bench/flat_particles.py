"""Why flat particles stop being stable (issue 19): the first step's pressure equation of the still
ellipsoidal tank at alpha = 1 ... 16, both schemes.

    ./run bench flat_particles                       # alpha 1 2 2.5 3.5 4 6 8 12 16 (minutes)
    ./run bench flat_particles --alphas 4 16

For each alpha and scheme, cases/hydrostatic_ellipsoidal.yaml with ``transform.alpha`` set (the
still tank, 25 cm deep, dx = 1 cm: the analysis lattice is the same at every alpha, the real
vertical spacing dx / alpha) runs one step; the PPE matrix it assembles (``isph.pressure.assemble``)
is read back and measured:

* ``rows``: the Laplacian rows (negative diagonal; the free-surface and wall rows are not counted);
* ``wrong_sign``: the share of their off-diagonal weight (sum of |a_ij|, j != i) whose sign is the
  diagonal's. A Laplacian whose off-diagonals all oppose the diagonal (an M-matrix) has 0; the
  conventional scheme's Espanol-Revenga weights ``F_ij [4 e_x^2 - 1 + alpha^2 (4 e_z^2 - 1)]``
  (METHOD.md eq. 22 with the transform's ``t_i = [1, alpha^2, 0]``) have the diagonal's sign for pairs
  within ``atan(sqrt((alpha^2 - 3) / (3 alpha^2 - 1)))`` of the horizontal once alpha > sqrt(3);
* ``kick``: the largest fluid speed after that step over ``g dt``: what the step's pressure
  gradient leaves of gravity's pull (0 for a pressure that holds the still water exactly);
* ``ksp_iterations``: BoomerAMG-preconditioned GMRES iterations of that solve to rtol 1e-6 (the
  case's solver), and its converged reason.

With ``--dt`` (``./run bench flat_particles --dt``) the conventional scheme's failures are timed at
four fixed time steps instead (alpha = 3.5 and 6, dt = 2e-3 ... 3.125e-5 s, to 0.3 s): the step
count at failure against dt tells a time-step bound (failure at a fixed time) from an operator
that amplifies an error each step (failure after a fixed number of steps). Writes
bench/results/flat_particles_ppe.csv, or flat_particles_dt.csv. The runs over time (stable or not, to t = 1 s and to
10 s) are ``bench/paper_hydrostatics.py --alphas ... --radii --variants seed``, written to
bench/results/flat_particles.csv.
"""

import argparse
import csv
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(HERE, "results", "flat_particles_ppe.csv")


def tank_case(alpha, scheme, name, outdir):
    """cases/hydrostatic_ellipsoidal.yaml as a dict, at ``alpha`` with ``scheme``."""
    import yaml
    with open(os.path.join(ROOT, "cases", "hydrostatic_ellipsoidal.yaml")) as f:
        case = yaml.safe_load(f)
    case.update(scheme=scheme, name=name)
    case["transform"]["alpha"] = alpha
    case["output"]["directory"] = outdir
    return case


def first_step(alpha, scheme, outdir):
    """(rows, wrong_sign, kick, ksp iterations, message) of the first step."""
    from sph2mpi.io import diagnostics
    from sph2mpi.isph import pressure
    from sph2mpi.parallel.pressure_solver import PPEError
    from sph2mpi.simulation import load_case
    case = tank_case(alpha, scheme, f"flat_alpha{alpha:g}_{scheme}", outdir)
    seen = []
    assemble = pressure.assemble

    def keep(*a, **k):
        seen.append(assemble(*a, **k))
        return seen[-1]

    pressure.assemble = keep
    sim = load_case(case)
    message, its, kick = "converged", float("nan"), float("nan")
    try:
        its = sim.run(max_steps=1, write=False, quiet=True).ksp_iterations_mean
        kick = diagnostics.max_speed(sim.particles) / (sim.case.physics.gravity * sim.t)
    except PPEError as exc:
        message = str(exc).split(":", 1)[-1].strip()[:120]
    finally:
        pressure.assemble = assemble
    s = seen[0]
    n = len(s.indptr) - 1
    rows = np.repeat(np.arange(n), np.diff(s.indptr))
    diag = np.zeros(n)
    on = s.indices == rows
    np.add.at(diag, rows[on], s.data[on])
    off = ~on
    lap = diag < 0                           # the Laplacian rows (Dirichlet and wall rows: > 0)
    off = off & lap[rows]
    same = off & (s.data < 0)
    wrong = float(np.abs(s.data[same]).sum() / max(np.abs(s.data[off]).sum(), 1e-300))
    return int(lap.sum()), wrong, kick, its, message


def failure_step(alpha, scheme, dt, end, outdir):
    """(steps, t, message) where the still tank at ``alpha`` fails with a fixed ``dt``, or the
    steps to ``end`` and ""."""
    from sph2mpi.isph.step import UnstableRun
    from sph2mpi.parallel.pressure_solver import PPEError
    from sph2mpi.simulation import load_case
    case = tank_case(alpha, scheme, f"flat_alpha{alpha:g}_{scheme}_dt{dt:g}", outdir)
    case["time"].update(end=end, dt_max=dt, fixed_dt=True)
    case["output"]["interval"] = end
    sim = load_case(case)
    try:
        sim.run(quiet=True)
        return sim.step_no, sim.t, ""
    except (UnstableRun, PPEError) as exc:
        return sim.step_no, sim.t, str(exc).split(";")[0][:100]


def dt_study(out):
    rows = []
    outdir = os.path.join(ROOT, "runs", "flat_particles_dt")
    for alpha in (3.5, 6.0):
        for dt in (2e-3, 5e-4, 1.25e-4, 3.125e-5):
            steps, t, msg = failure_step(alpha, "conventional", dt, 0.3, outdir)
            rows.append({"alpha": alpha, "scheme": "conventional", "dt": dt, "steps": steps,
                         "t": t, "failure": msg})
            print(f"alpha {alpha:g} conventional dt {dt:.3g}: {steps} steps, t = {t:.4g} s  {msg}",
                  flush=True)
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {out}")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--alphas", type=float, nargs="+", default=[1, 2, 2.5, 3.5, 4, 6, 8, 12, 16])
    ap.add_argument("--dt", action="store_true", help="time the conventional failures over dt")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    import petsc4py
    petsc4py.init([sys.argv[0]])
    if args.dt:
        return dt_study(args.out or OUT.replace("_ppe", "_dt"))
    args.out = args.out or OUT
    outdir = os.path.join(ROOT, "runs", "flat_particles")
    rows = []
    for a in args.alphas:
        for scheme in ("proposed", "conventional"):
            n, wrong, kick, its, msg = first_step(a, scheme, outdir)
            rows.append({"alpha": a, "scheme": scheme, "rows": n, "wrong_sign": wrong,
                         "kick": kick, "ksp_iterations": its, "solve": msg})
            print(f"alpha {a:5g} {scheme:12s} rows {n:6d} wrong-sign weight {wrong:.3f} "
                  f"kick {kick:.2e} KSP {its:5.1f} {msg}", flush=True)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
