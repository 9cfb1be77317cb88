"""The layout keeps its promises (issue 17): the physics imports and steps without mpi4py and
petsc4py; only the parallel layer touches them; the global PPE numbering belongs to the solver."""

import json
import os
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "sph2mpi"

# a few steps of a dam break over a bump (OPS, DS, XSPH on), serial, with a scipy direct solve
STEPS = """
import json, sys
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
sys.path.insert(0, {tests!r})
import scenes
from sph2mpi.case import parse_case
from sph2mpi.isph.step import ISPH
from sph2mpi.scene.layout import Region, build_scene

class DirectSolver:
    iterations = 0
    initial_guess = "previous"
    rtol = 0.0
    def solve_local(self, system, guess, halo, step=-1, time=0.0):
        n = len(system.rhs)
        A = sp.csr_matrix((system.data, halo.ppe_rows[system.indices], system.indptr), shape=(n, n))
        return spla.spsolve(A.tocsc(), system.rhs)

case = parse_case(scenes.dam_over_bump({out!r}))
T = case.transform.build()
d = case.domain
P = build_scene(T, d.x_min, d.x_max, d.z_top, case.resolution.dx, case.resolution.n_wall_layers,
                [Region(r.x[0], r.x[1], r.level, tuple(r.velocity)) for r in case.fluid])
stepper = ISPH(case, DirectSolver(), T)
for k in range({steps}):
    stepper.step(P, stepper.time_step(P), 0.0, k)
print(json.dumps({{"x": P.x.tolist(), "p": P.p.tolist(), "id": P.gid.tolist(),
                  "mpi": sys.modules.get("mpi4py") is not None,
                  "petsc": sys.modules.get("petsc4py") is not None}}))
"""


def _physics_modules():
    for sub in ("core", "isph", "scene", "io", "case"):
        for f in sorted((PACKAGE / sub).glob("*.py")):
            yield f"sph2mpi.{sub}" if f.stem == "__init__" else f"sph2mpi.{sub}.{f.stem}"


def _blocked(code):
    """Run ``code`` with mpi4py and petsc4py unimportable (a None entry in sys.modules)."""
    prelude = "import sys\nsys.modules['mpi4py'] = None\nsys.modules['petsc4py'] = None\n"
    return subprocess.run([sys.executable, "-c", prelude + code], capture_output=True, text=True,
                          cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})


def test_physics_imports_without_mpi4py_and_petsc4py():
    modules = list(_physics_modules())
    assert len(modules) > 20 and "sph2mpi.isph.step" in modules
    got = _blocked("import importlib\n" + "".join(f"importlib.import_module({m!r})\n"
                                                  for m in modules))
    assert got.returncode == 0, got.stderr[-2000:]


def test_mpi_and_petsc_imports_live_in_the_parallel_layer_only():
    offenders = []
    for f in PACKAGE.rglob("*.py"):
        if f.parent.name == "parallel" or f.name == "__main__.py":
            continue
        text = f.read_text()
        if "import mpi4py" in text or "from mpi4py" in text or "petsc4py" in text:
            offenders.append(str(f.relative_to(ROOT)))
    assert offenders == []


def test_a_serial_step_runs_without_mpi_and_petsc_and_matches_the_petsc_solve(tmp_path):
    """Three steps with a scipy direct PPE solve (mpi4py and petsc4py blocked) equal three steps
    with PETSc (rtol 1e-12, the case's default) to 1e-8 of the largest pressure."""
    code = STEPS.format(tests=str(ROOT / "tests"), out=str(tmp_path), steps=3)
    got = _blocked(code)
    assert got.returncode == 0, got.stderr[-2000:]
    blocked = json.loads(got.stdout.splitlines()[-1])
    assert not blocked["mpi"] and not blocked["petsc"]

    import scenes
    from sph2mpi.simulation import load_case
    sim = load_case(scenes.dam_over_bump(tmp_path))
    for _ in range(3):
        sim.step()
    P = sim.particles
    order = np.argsort(P.gid)
    mine = np.argsort(blocked["id"])
    x, p = np.array(blocked["x"])[mine], np.array(blocked["p"])[mine]
    assert np.abs(x - P.x[order]).max() < 1e-10
    assert np.abs(p - P.p[order]).max() < 1e-8 * np.abs(p).max()
    assert np.abs(p).max() > 100.0                  # a real hydrostatic pressure field


def test_profiling_phases_are_exclusive_and_add_up():
    """profiling.phase accounts each phase's own time: a nested phase's seconds are not counted
    again in its parent, so the phases add up to the time spent inside them."""
    import time
    from sph2mpi.parallel import profiling
    profiling.reset()
    t0 = time.perf_counter()
    with profiling.phase("outer"):
        time.sleep(0.02)
        with profiling.phase("inner"):
            time.sleep(0.05)
        with profiling.phase("inner"):
            time.sleep(0.01)
    total = time.perf_counter() - t0
    s = profiling.seconds()
    assert set(s) == {"outer", "inner"}
    assert 0.06 <= s["inner"] < 0.1 and 0.02 <= s["outer"] < 0.06      # not 0.08: exclusive
    assert abs(s["outer"] + s["inner"] - total) < 1e-3
    profiling.reset()
    assert profiling.seconds() == {}


def test_a_step_is_timed_phase_by_phase(tmp_path):
    """Every named phase of ISPH.step shows up in the profile of one step."""
    import scenes
    from sph2mpi.parallel import profiling
    from sph2mpi.simulation import load_case
    sim = load_case(scenes.dam_over_bump(tmp_path))
    profiling.reset()
    sim.step()
    got = profiling.seconds()
    for name in ("neighbours", "free surface", "operators", "predictor", "pressure", "assembly",
                 "KSP setup", "KSP solve", "correction", "DS", "XSPH", "advection", "checks"):
        assert got.get(name, 0.0) > 0.0, name
