"""cProfile of whole ISPH steps, by function (issue 21: what the phase timers do not name).

    ./run bench profile_step                  # the step bench's dam break, dx = 0.5 mm, 20 steps
    ./run bench profile_step --dx 0.0012 --steps 40 --top 30

The scene is bench/step.py's (column H x 2H, proposed scheme, OPS + DS + XSPH, BoomerAMG to
rtol 1e-6, one core); after 3 warm-up steps ``--steps`` steps run under cProfile. Prints the
functions by their own time in µs per particle-step, and writes them to --out (CSV).
"""

import argparse
import cProfile
import csv
import os
import pstats
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, default=0.0005)
    ap.add_argument("--H", type=float, default=0.12)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--top", type=int, default=20)
    ap.add_argument("--out", default=os.path.join(HERE, "results", "profile_step.csv"))
    args = ap.parse_args(argv)
    import petsc4py
    petsc4py.init([sys.argv[0]])
    import step as step_bench
    from sph2mpi.simulation import load_case
    sim = load_case(step_bench.dam_break(args.dx, args.H, tempfile.mkdtemp()))
    for _ in range(3):
        sim.step()
    n = sim.n_particles
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    for _ in range(args.steps):
        sim.step()
    prof.disable()
    wall = time.perf_counter() - t0
    scale = 1e6 / (args.steps * n)
    stats = pstats.Stats(prof).stats
    rows = sorted(((tt, ct, nc, f"{os.path.relpath(f, os.path.dirname(HERE)) if f.startswith('/') else f}"
                    f":{line}({name})") for (f, line, name), (cc, nc, tt, ct, _) in stats.items()),
                  reverse=True)
    print(f"{n} particles, {args.steps} steps in {wall:.2f} s: {wall * scale:.2f} µs per "
          f"particle-step ({1e6 / (wall * scale):.3g} particle-steps/s)")
    print(f"{'own µs':>8} {'with callees':>12} {'calls':>6}  function")
    for tt, ct, nc, name in rows[:args.top]:
        print(f"{tt * scale:8.3f} {ct * scale:12.3f} {nc:6d}  {name}")
    with open(args.out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["function", "calls", "own_us_per_particle_step",
                    "with_callees_us_per_particle_step", "particles", "steps", "wall_s"])
        for tt, ct, nc, name in rows:
            w.writerow([name, nc, f"{tt * scale:.4f}", f"{ct * scale:.4f}", n, args.steps,
                        f"{wall:.3f}"])
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
