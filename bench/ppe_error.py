"""The true error of the PPE solves late in the step bench's dam break (issue 21): each solve's
pressure against scipy's direct solution of the same system.

    ./run bench ppe_error                          # 23,018 particles from t = 0.5 s, 9 solves
    PETSC_OPTIONS="-ppe_pc_rebuild_every 1" ./run bench ppe_error     # any PETSc option

The scene and its late state are those of ``bench/step.py --dx 0.0012 --late 0.5`` (made there
once, kept in runs/step_late). After the restart, ``--steps`` steps run; each step's PPE rows
are kept as the step hands them to the solver, solved again with ``scipy.sparse.linalg.spsolve``
(``p*``), and printed with the solve's iterations: ``||p - p*|| / ||p*||`` (the solve's rtol is
1e-6) and the largest ``|p - p*|``. One rank only. Writes bench/results/ppe_error.csv.
docs/performance.md, "The pressure solve after the impact".
"""

import argparse
import csv
import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)


class Recording:
    """The step's pressure solver, keeping each system it solves with its answer and iterations."""

    def __init__(self, solver):
        self._solver = solver
        self.solves = []

    def __getattr__(self, name):
        return getattr(self._solver, name)

    def solve_local(self, system, guess, halo, *args):
        p = self._solver.solve_local(system, guess, halo, *args)
        self.solves.append((system, p.copy(), self._solver.iterations))
        return p


def direct_error(system, p):
    """``(||p - p*|| / ||p*||, max |p - p*|, max |p*|)`` with ``p*`` scipy's direct solution."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla
    n = len(system.rhs)
    A = sp.csr_matrix((system.data, system.indices, system.indptr), shape=(n, n))
    exact = sla.spsolve(A.tocsc(), system.rhs)
    e = p - exact
    return np.linalg.norm(e) / np.linalg.norm(exact), np.abs(e).max(), np.abs(exact).max()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=9)
    ap.add_argument("--dx", type=float, default=0.0012)
    ap.add_argument("--late", type=float, default=0.5)
    ap.add_argument("--late-dir", default=None, help="where the late states are kept "
                    "(default: bench/step.py's)")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "ppe_error.csv"))
    args = ap.parse_args(argv)
    import petsc4py
    petsc4py.init([sys.argv[0]])
    import step as bench_step
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        sim = bench_step.scene(args.dx, 0.12, tmp, args.late, args.late_dir or bench_step.LATE_DIR)
        stepper = sim._ensure_stepper()
        stepper.solver = recording = Recording(stepper.solver)
        for _ in range(args.steps):
            sim.step()
        for k, (system, p, its) in enumerate(recording.solves):
            rel, worst, scale = direct_error(system, p)
            rows.append((k + 1, its, rel, worst, scale))
            print(f"solve {k + 1}: {its} iterations, ||p - p*|| / ||p*|| = {rel:.2e}, "
                  f"max |p - p*| = {worst:.3g} Pa (max |p*| = {scale:.4g} Pa)")
    with open(args.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["solve", "iterations", "rel_error", "max_abs_error_Pa", "max_abs_p_Pa"])
        for r in rows:
            w.writerow([r[0], r[1], f"{r[2]:.3e}", f"{r[3]:.3e}", f"{r[4]:.4g}"])
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
