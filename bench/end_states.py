"""End states of six short runs, saved or compared: the before/after check of a refactoring.

    ./run bench end_states save DIR       run them and write DIR/<run>.npz
    ./run bench end_states compare DIR    run them again and print the largest relative difference
                                          of position, velocity and pressure against DIR

The runs (each through the command line, as a user runs it):

* ``tank``     cases/hydrostatic_tank.yaml, 200 steps, 1 rank
* ``dambreak`` cases/dambreak_lobovsky.yaml --quick, 2 ranks
* ``lake``     cases/sigma_lake_at_rest.yaml --quick, 1 rank
* ``solitary`` cases/sigma_solitary_wave.yaml --quick, 2 ranks
* ``switches`` cases/hydrostatic_cosine_bottom.yaml, 60 steps, with the switches the others leave off
* ``restart``  the dambreak run to t = 0.01 s, then ``--restart`` from its last frame to its end

``compare`` exits 1 when any difference exceeds ``--tol`` (default 0: bit for bit). Each line
gives the difference relative to the saved field's largest value, and that value beside the
new one (in still water the velocities are round-off: their scale says more than the ratio).
"""

import argparse
import glob
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PY = sys.executable
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}

RUNS = {
    "tank": (1, ["cases/hydrostatic_tank.yaml", "--steps", "200"]),
    "dambreak": (2, ["cases/dambreak_lobovsky.yaml", "--quick"]),
    "lake": (1, ["cases/sigma_lake_at_rest.yaml", "--quick"]),
    # impermeable walls, half-cell surface pressure, XSPH on the advection velocity, 2 ranks
    "solitary": (2, ["cases/sigma_solitary_wave.yaml", "--quick"]),
    # the remaining switches: cone scan, real moments off, OPS velocity correction, half-particle
    # surface pressure, analysis-volume mass, conventional scheme, adaptive time step
    "switches": (1, ["cases/hydrostatic_cosine_bottom.yaml", "--steps", "60",
                     "--set", "free_surface.pressure=half_particle", "--set", "moments=analysis",
                     "--set", "stabilisation.ops.velocity_correction=true",
                     "--set", "particle_mass=analysis_volume", "--set", "scheme=conventional",
                     "--set", "time.fixed_dt=false"]),
}


def _last_frame(run_dir, name):
    """The last complete frame of a run: one run file (before issue 17) or the run directory."""
    from sph2mpi.io.frames import read_frames
    h5 = os.path.join(run_dir, name + ".h5")
    return read_frames(h5 if os.path.exists(h5) else run_dir, last=True)[0]


def _run(ranks, args, out, name, restart=None):
    cmd = [PY, "-m", "sph2mpi", *args, "--quiet", "--set", f"name={name}",
           "--set", f"output.directory={out}"]
    if restart:
        cmd += ["--restart", restart]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    subprocess.run(cmd, cwd=ROOT, env=ENV, check=True)
    f = _last_frame(out, name)
    order = np.argsort(f["id"])
    return {k: np.asarray(f[k])[order] for k in ("position", "velocity", "pressure")} | {
        "time": np.array(f["time"])}


def _restart_source(out):
    """What ``--restart`` takes in this version: the run directory, else the run file."""
    h5 = os.path.join(out, "restart.h5")
    return h5 if os.path.exists(h5) else out


def end_states(work):
    states = {}
    for name, (ranks, args) in RUNS.items():
        states[name] = _run(ranks, args, os.path.join(work, name), name)
    out = os.path.join(work, "restart")
    ranks, args = RUNS["dambreak"]
    _run(ranks, args + ["--end", "0.01"], out, "restart")
    states["restart"] = _run(ranks, args, out, "restart", restart=_restart_source(out))
    return states


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("save", "compare"))
    ap.add_argument("directory")
    ap.add_argument("--tol", type=float, default=0.0, help="largest relative difference allowed")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as work:
        states = end_states(work)
    if a.mode == "save":
        os.makedirs(a.directory, exist_ok=True)
        for name, s in states.items():
            np.savez(os.path.join(a.directory, name + ".npz"), **s)
        print(f"saved {', '.join(states)} to {a.directory}")
        return 0
    worst, compared = 0.0, set()
    for path in sorted(glob.glob(os.path.join(a.directory, "*.npz"))):
        name = os.path.basename(path)[:-4]
        if name not in states:               # saved by a version with more runs
            print(f"{name:9s} not a run of this version: not compared")
            continue
        compared.add(name)
        ref = np.load(path)
        for key in ("position", "velocity", "pressure"):
            scale = max(float(np.abs(ref[key]).max()), 1e-300)
            d = float(np.abs(states[name][key] - ref[key]).max()) / scale
            worst = max(worst, d)
            print(f"{name:9s} {key:9s} t = {float(ref['time']):.6g} s  max rel. difference {d:.3e}"
                  f"  (largest |value| {scale:.3e} saved, "
                  f"{float(np.abs(states[name][key]).max()):.3e} now)")
    print(f"largest relative difference {worst:.3e} (tolerance {a.tol:g})")
    missing = sorted(set(states) - compared)
    if missing:
        print(f"no saved state for {', '.join(missing)}: not compared")
    return 0 if worst <= a.tol and not missing else 1


if __name__ == "__main__":
    sys.exit(main())
