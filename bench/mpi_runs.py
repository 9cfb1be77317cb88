"""One case run under mpirun into its own directory, resumable (shared by the validation benches).

``run(name, case, out, ranks)`` writes ``case`` (a case mapping) to ``out/<name>.yaml`` and runs
``mpirun -n ranks python -m sph2mpi`` on it, unless ``out/summary.json`` says it finished. A run
that was interrupted (frames on disk, no summary) continues with ``--restart`` (the summary's wall
time is then that of the last segment only, marked ``restarted``). A run directory made with a
different case (compared after filling in the defaults, ``output.directory`` aside) is refused
with the first differing key: rerun with ``--fresh`` or give another runs directory.
"""

import json
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def _normalised(case):
    from sph2mpi.case import parse_case
    d = parse_case(case).to_dict()
    d["output"].pop("directory", None)
    return d


def _first_difference(a, b, path=""):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(dict.fromkeys(list(a) + list(b))):
            d = _first_difference(a.get(k), b.get(k), f"{path}.{k}" if path else k)
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            d = _first_difference(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    return None if a == b else f"{path}: {a!r} there, {b!r} now"


def _same_case(stored_path, case):
    """Refuse to reuse or continue a run directory whose stored case is not ``case``."""
    if not os.path.exists(stored_path):
        return
    import yaml
    with open(stored_path) as f:
        stored = yaml.safe_load(f)
    diff = _first_difference(_normalised(stored), _normalised(case))
    if diff:
        sys.exit(f"{os.path.dirname(stored_path)} holds a run of a different case ({diff}); "
                 f"rerun it with --fresh or give another runs directory (--runs)")


def run(name, case, out, ranks, fresh=False, label="run"):
    """Run the case mapping ``case`` (its ``name`` must be ``name``) on ``ranks`` ranks into
    ``out``; returns the summary dict (exit code, wall time, steps, particles, t_end, dx)."""
    summary_path = os.path.join(out, "summary.json")
    if not fresh:
        _same_case(os.path.join(out, name + ".yaml"), case)
    if os.path.exists(summary_path) and not fresh:
        with open(summary_path) as f:
            return json.load(f)
    os.makedirs(out, exist_ok=True)
    import yaml
    from sph2mpi.io import layout
    from sph2mpi.io.frames import read_frames
    if fresh:
        stale = [name + ".h5", name + ".xdmf", name + "_gauges.csv"]   # .h5: before issue 17
        for path in [os.path.join(out, fn) for fn in stale] + [p for _, p in
                                                             layout.frames_of(out, name)]:
            if os.path.exists(path):
                os.remove(path)
    case = dict(case, output=dict(case.get("output", {}), directory=out))
    case_path = os.path.join(out, name + ".yaml")
    with open(case_path, "w") as f:
        yaml.safe_dump(case, f, sort_keys=False)
    resume = []
    if not fresh and layout.frames_of(out, name):
        resume = ["--restart", out]               # an interrupted run: continue it
    cmd = ["mpirun", "-n", str(ranks)] + (["--oversubscribe"] if ranks > 2 else []) + \
        [sys.executable, "-m", "sph2mpi", case_path] + resume
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMP_NUM_THREADS": "1"}
    print(f"[{label}] {' '.join(cmd)}", flush=True)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    tail = (p.stdout.strip().splitlines() or [""])[-1]
    summary = {"case": name, "ranks": ranks, "wall_s": wall, "exit": p.returncode,
               "restarted": bool(resume), "dx": case["resolution"]["dx"], "message": tail,
               "stderr": p.stderr.strip()[-2000:]}
    m = re.search(r"\((\d+) steps, ([0-9.]+) s wall", tail)
    summary["steps"] = int(m.group(1)) if m else None
    summary["run_wall_s"] = float(m.group(2)) if m else None   # the time loop, without start-up
    if layout.frames_of(out, name):
        last = read_frames(layout.frames_of(out, name)[-1][1])[0]
        summary["t_end"] = last["time"]
        summary["particles"] = int(len(last["id"]))
    with open(summary_path, "w") as f:
        json.dump(summary, f, indent=1)
    print(f"[{label}] {name}: exit {p.returncode}, {wall:.0f} s, {tail}", flush=True)
    if p.returncode:
        print(p.stderr[-2000:], file=sys.stderr)
    return summary
