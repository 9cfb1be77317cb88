"""The command line (``python -m sph2mpi``), the shipped cases run for a few steps, and sph2mpi.io.plot.

* Bad case files: exit code 2 and exactly one ``sph2mpi: error: <key path>: ...`` line, no traceback
  (in-process through ``sph2mpi.__main__.main``; one of them also in a real subprocess).
* Usage errors, ``--print-default-case``, ``--version``.
* PETSc options on the command line reach the PPE's KSP (``-ppe_ksp_type bcgs``), and a misspelled
  option is reported (subprocesses: PETSc reads the command line only when it starts).
* Every ``cases/*.yaml`` runs 5 steps near the hydrostatic state; its output plots to a PNG.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import sph2mpi
from sph2mpi.__main__ import main

ROOT = Path(__file__).resolve().parents[1]
CASES = sorted((ROOT / "cases").glob("*.yaml"))
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _env():
    """The environment of the project's venv for a child python (``./run`` sets the same)."""
    env = dict(os.environ)
    env["VIRTUAL_ENV"] = sys.prefix
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    for key in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
        env.setdefault(key, "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return env


def _sph2mpi(args, cwd, timeout=300):   # a guard against a hang; a cold numba cache takes ~40 s
    return subprocess.run([sys.executable, "-m", "sph2mpi", *map(str, args)], cwd=cwd, env=_env(),
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def cli(capsys):
    """``cli(args) -> (rc, stdout, stderr)`` through ``main`` in this process."""
    from petsc4py import PETSc

    from sph2mpi.parallel.pressure_solver import unused_options

    def run(args):
        # main() reports every option left unused in PETSc's (process-wide) database; drop any an
        # earlier test in this process left behind, so the only line on stderr is this run's.
        for name in unused_options() or []:
            PETSc.Options().delValue(name)
        capsys.readouterr()
        rc = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return rc, out, err
    return run


# --------------------------------------------------------------------------------------------------
# bad case files: (id, YAML text, the start of the message after "sph2mpi: error: ", more words).
# Every valid part stops at t = 0 and writes into {out}, so a check that stops working fails fast.

SAFE = "time: {{end: 0.0}}\noutput: {{directory: '{out}'}}\n"
BAD = [
    ("unknown-top-level-key", "colour: blue\n" + SAFE,
     "colour: unknown key", ["allowed: name, domain, resolution"]),
    ("unknown-nested-key", "resolution: {{dx: 0.01, spacing: 0.02}}\n" + SAFE,
     "resolution.spacing: unknown key", ["allowed: dx, kernel, h_ratio, wall_layers"]),
    ("wrong-type", "resolution: {{dx: fast}}\n" + SAFE,
     "resolution.dx: must be a number", ["got 'fast'"]),
    ("wrong-type-bool", "stabilisation: {{ops: {{enabled: sometimes}}}}\n" + SAFE,
     "stabilisation.ops.enabled: must be true or false", ["got 'sometimes'"]),
    ("wrong-type-int", "resolution: {{wall_layers: 1.5}}\n" + SAFE,
     "resolution.wall_layers: must be an integer or null", ["got 1.5"]),
    ("dx-zero", "resolution: {{dx: 0}}\n" + SAFE,
     "resolution.dx: must be > 0", ["got 0.0"]),
    ("dx-negative", "resolution: {{dx: -0.01}}\n" + SAFE,
     "resolution.dx: must be > 0", ["got -0.01"]),
    ("alpha-zero", "transform: {{kind: ellipsoidal, alpha: 0}}\n" + SAFE,
     "transform.alpha: must be > 0", ["got 0.0"]),
    ("alpha-negative", "transform: {{kind: ellipsoidal, alpha: -2.5}}\n" + SAFE,
     "transform.alpha: must be > 0", ["got -2.5"]),
    ("alpha-missing", "transform: {{kind: ellipsoidal}}\n" + SAFE,
     "transform.alpha: missing required parameter", ["'ellipsoidal'"]),
    ("unknown-transform", "transform: {{kind: spherical}}\n" + SAFE,
     "transform.kind: unknown transform kind", ["got 'spherical'", "ellipsoidal", "sigma"]),
    ("unknown-bottom", "transform: {{kind: bottom_fitted, bottom: {{kind: wavy}}}}\n" + SAFE,
     "transform.bottom.kind: unknown bottom kind", ["got 'wavy'", "cosine", "tabulated"]),
    ("cosine-wavelength-zero",
     "transform: {{kind: bottom_fitted, bottom: {{kind: cosine, R: 0.05, Lx: 0}}}}\n" + SAFE,
     "transform.bottom.Lx: must be > 0", ["got 0.0"]),
    ("theory-on-a-standing-wave",
     "fluid: [{{x: [0.0, 0.5], level: 0.2, wave: {{kind: standing, height: 0.01, wavelength: 1.0, "
     "x0: 0.0, theory: third_order}}}}]\n" + SAFE,
     "fluid[0].wave.theory: only a solitary wave has one", ["got 'third_order'"]),
    ("unknown-solitary-theory",
     "fluid: [{{x: [0.0, 0.5], level: 0.2, wave: {{kind: solitary, height: 0.01, x0: 0.2, "
     "theory: fifth}}}}]\n" + SAFE,
     "fluid[0].wave.theory: unknown solitary wave theory",
     ["got 'fifth'", "allowed: first_order, third_order"]),
    ("unknown-kernel", "resolution: {{kernel: gaussian}}\n" + SAFE,
     "resolution.kernel: unknown kernel", ["got 'gaussian'", "wendland_c2, quintic_spline"]),
    ("unknown-scheme", "scheme: fancy\n" + SAFE,
     "scheme: unknown scheme", ["got 'fancy'", "proposed, conventional"]),
    ("end-negative", "time: {{end: -1}}\noutput: {{directory: '{out}'}}\n",
     "time.end: must be >= 0", ["got -1.0"]),
    ("fluid-outside-domain", "fluid: [{{x: [0.0, 0.7], level: 0.2}}]\n" + SAFE,
     "fluid[0].x: outside the domain", ["got [0.0, 0.7]", "domain.x_max = 0.5"]),
    ("second-fluid-overlaps",
     "fluid: [{{x: [0.0, 0.3], level: 0.2}}, {{x: [0.2, 0.5], level: 0.1}}]\n" + SAFE,
     "fluid[1].x: overlaps fluid[0].x", ["got [0.2, 0.5]"]),
    ("level-below-bottom",
     "transform: {{kind: bottom_fitted, bottom: {{kind: flat, z0: 0.1}}}}\n"
     "fluid: [{{x: [0.0, 0.5], level: 0.05}}]\n" + SAFE,
     "fluid[0].level: below the bottom", ["got 0.05"]),
    ("level-above-walls", "fluid: [{{x: [0.0, 0.5], level: 0.6}}]\n" + SAFE,
     "fluid[0].level: must be below domain.z_top = 0.5", ["got 0.6"]),
    ("gauge-outside-domain",
     "time: {{end: 0.0}}\noutput: {{directory: '{out}', gauges: [{{name: g, x: 0.9}}]}}\n",
     "output.gauges[0].x: gauge outside the domain", ["got 0.9", "0 < x < 0.5"]),
    ("duplicate-gauge",
     "time: {{end: 0.0}}\n"
     "output: {{directory: '{out}', gauges: [{{name: g, x: 0.1}}, {{name: g, x: 0.2}}]}}\n",
     "output.gauges[1].name: duplicate name", ["got 'g'"]),
    ("domain-width-not-multiple-of-dx", "resolution: {{dx: 0.03}}\n" + SAFE,
     "domain/resolution: domain width x_max - x_min = 0.5 must be a multiple of resolution.dx = 0.03",
     []),
    ("solver-option-name", "solver: {{KSP_type: cg}}\n" + SAFE,
     "solver.KSP_type: invalid PETSc option name", ["got 'KSP_type'"]),
    ("yaml-syntax-error", "resolution: {{dx: 0.01\n",
     "{path}:2:1: YAML syntax error", ["expected ',' or '}}'"]),
    ("yaml-duplicate-key", "name: a\nname: b\n",
     "{path}:2:1: YAML error: duplicate key 'name'", []),
    ("top-level-not-a-mapping", "- 1\n- 2\n",
     "{path}: a case file must hold a mapping of keys", ["got 'list'"]),
    ("gauge-named-time",
     "time: {{end: 0.0}}\noutput: {{directory: '{out}', gauges: [{{name: time, x: 0.1}}]}}\n",
     "output.gauges[0].name: 'time' is reserved", ["got 'time'"]),
    ("smooth-bed-without-viscosity",
     "physics: {{nu: 0.0, bed_friction: {{kind: log_law}}}}\n" + SAFE,
     "physics.bed_friction.roughness: 0 (a smooth bed) needs physics.nu > 0", ["got 0"]),
    ("unknown-bed-friction", "physics: {{bed_friction: {{kind: manning}}}}\n" + SAFE,
     "physics.bed_friction.kind: unknown bed friction", ["got 'manning'", "none, log_law"]),
    ("unknown-ds-walls", "stabilisation: {{ds: {{enabled: true, walls: flat}}}}\n" + SAFE,
     "stabilisation.ds.walls: unknown DS walls", ["got 'flat'", "pair, plane"]),
    ("unknown-ksp-type", "solver: {{ksp_type: nonsense}}\n" + SAFE,
     "solver: PETSc refused the options", ["-ppe_ksp_type nonsense is not a PETSc KSP type",
                                            "bcgs", "gmres"]),
    ("unknown-pc-type", "solver: {{pc_type: boomer}}\n" + SAFE,
     "solver: PETSc refused the options", ["-ppe_pc_type boomer is not a PETSc PC type", "hypre"]),
    ("ksp-rtol-not-a-number", "solver: {{ksp_rtol: abc}}\n" + SAFE,
     "solver: PETSc refused the options", ["-ppe_ksp_rtol abc", "PETSc error"]),
    ("pc-rebuild-every-not-an-integer", "solver: {{pc_rebuild_every: often}}\n" + SAFE,
     "solver: -ppe_pc_rebuild_every must be an integer >= 1", ["got 'often'"]),
    ("pc-rebuild-growth-negative", "solver: {{pc_rebuild_growth: -1}}\n" + SAFE,
     "solver: -ppe_pc_rebuild_growth must be a number >= 0", ["got '-1'"]),
    ("unknown-initial-guess", "solver: {{initial_guess: zero}}\n" + SAFE,
     "solver: -ppe_initial_guess must be one of previous, extrapolated", ["got 'zero'"]),
    ("negative-reorder", "parallel: {{reorder_every: -5}}\n" + SAFE,
     "parallel.reorder_every", ["got -5"]),
]


def _check_one_error_line(rc, err, start, words):
    assert rc == 2
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert err.endswith("\n")
    assert lines[0].startswith("sph2mpi: error: " + start), lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])


@pytest.mark.parametrize("text, start, words", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_case_is_one_error_line(tmp_path, cli, text, start, words):
    path = tmp_path / "bad.yaml"
    out = tmp_path / "out"
    path.write_text(text.format(out=out))
    rc, stdout, err = cli([path, "--quiet"])
    _check_one_error_line(rc, err, start.format(path=path), [w.format() for w in words])
    assert stdout == ""
    assert not out.exists()                 # refused before anything was written


def test_output_directory_that_cannot_be_created(tmp_path, cli):
    path = tmp_path / "bad.yaml"
    path.write_text("time: {end: 0.0}\noutput: {directory: /dev/null/run}\n")
    rc, stdout, err = cli([path, "--quiet"])
    _check_one_error_line(rc, err, "output.directory: cannot write the run files into '/dev/null/run'",
                          ["Not a directory"])


def test_missing_case_file(tmp_path, cli):
    path = tmp_path / "nowhere.yaml"
    rc, stdout, err = cli([path, "--quiet"])
    _check_one_error_line(rc, err, f"{path}: case file not found", [])


def test_bad_case_in_a_real_process(tmp_path):
    (tmp_path / "bad.yaml").write_text("resolution: {kernel: gaussian}\ntime: {end: 0.0}\n")
    r = _sph2mpi(["bad.yaml"], cwd=tmp_path)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert r.stderr.splitlines() == [
        "sph2mpi: error: resolution.kernel: unknown kernel "
        "(got 'gaussian'; allowed: wendland_c2, quintic_spline)"]
    assert r.stdout == ""
    assert not (tmp_path / "runs").exists()


# --------------------------------------------------------------------------------------------------
# usage

def test_no_arguments_prints_usage_and_exits_2(cli):
    rc, out, err = cli([])
    assert rc == 2
    assert out.startswith("usage: python -m sph2mpi CASE.yaml")


@pytest.mark.parametrize("args, message", [
    (["--quiet"], "no case file given"),
    (["--quiet", "-ppe_ksp_type", "bcgs"], "no case file given"),
    (["a.yaml", "--colour"], "unknown option --colour (PETSc options take a single dash)"),
    (["a.yaml", "--end", "soon"], "--end: expected a number, got 'soon'"),
    (["a.yaml", "--end", "nan"], "--end: expected a finite number >= 0, got 'nan'"),
    (["a.yaml", "--end", "-1"], "--end: expected a finite number >= 0, got '-1'"),
    (["a.yaml", "--steps"], "--steps needs a value"),
    (["a.yaml", "b.yaml"], "unexpected argument 'b.yaml' (one case file per run)"),
])
def test_usage_errors_exit_2(cli, args, message):
    rc, out, err = cli(args)
    assert rc == 2
    assert out == ""
    first, *rest = err.splitlines()
    assert first == f"sph2mpi: error: {message}"
    assert rest[0].startswith("usage: python -m sph2mpi")
    assert "Traceback" not in err


def test_help_exits_0(cli):
    rc, out, err = cli(["--help"])
    assert rc == 0 and err == ""
    assert "-ppe_ksp_type bcgs" in out and "--steps N" in out


def test_print_default_case_is_yaml_named_case(cli):
    rc, out, err = cli(["--print-default-case"])
    assert rc == 0 and err == ""
    data = yaml.safe_load(out)
    assert data["name"] == "case"
    assert data["resolution"]["dx"] == 0.01
    assert data["solver"]["ksp_type"] == "gmres"
    from sph2mpi.case import parse_case
    assert parse_case(data).name == "case"


def test_version(cli):
    rc, out, err = cli(["--version"])
    assert rc == 0 and err == ""
    assert out == f"sph2mpi {sph2mpi.__version__}\n"
    assert re.fullmatch(r"sph2mpi \d+\.\d+\.\d+\S*\n", out)


# --------------------------------------------------------------------------------------------------
# PETSc options from the command line (a fresh process each: PETSc reads them at initialisation)

@pytest.fixture
def tiny_case(tmp_path):
    """hydrostatic_tank.yaml at dx = 2 cm to t = 2 ms (4 steps), output under tmp_path."""
    data = yaml.safe_load((ROOT / "cases" / "hydrostatic_tank.yaml").read_text())
    data["output"]["directory"] = str(tmp_path / "out")
    data["time"]["end"] = 0.002
    data["resolution"]["dx"] = 0.02
    data["domain"]["x_max"] = 0.5
    from sph2mpi.case import parse_case
    case = parse_case(data)                 # still valid: 25 columns of 12 particles
    assert (case.resolution.dx, case.domain.x_max, case.time.end) == (0.02, 0.5, 0.002)
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _ppe_ksp_types(text):
    """The ``type:`` of every ``KSP Object: (ppe_)`` block of ``-ppe_ksp_view`` output."""
    lines = text.splitlines()
    return [next(ln.split("type:", 1)[1].strip() for ln in lines[i + 1:] if "type:" in ln)
            for i, ln in enumerate(lines) if ln.strip().startswith("KSP Object: (ppe_)")]


def test_command_line_changes_the_ksp_type(tiny_case, tmp_path):
    r = _sph2mpi([tiny_case, "--quiet", "-ppe_ksp_type", "bcgs", "-ppe_ksp_view"], cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    text = r.stdout + r.stderr
    types = _ppe_ksp_types(text)
    assert len(types) == 4                  # one view per solve, 4 steps
    assert set(types) == {"bcgs"}
    assert "type: bcgs" in text
    assert "type: gmres" not in text
    assert "never used" not in r.stderr
    assert (tmp_path / "out" / "frames" / "hydrostatic_tank_000000.h5").is_file()


def test_misspelled_petsc_option_is_reported(tiny_case, tmp_path):
    r = _sph2mpi([tiny_case, "--quiet", "-ppe_ksp_tpye", "bcgs", "-ppe_ksp_view"], cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    warning = [ln for ln in r.stderr.splitlines() if ln.startswith("sph2mpi: warning:")]
    assert len(warning) == 1
    assert "never used" in warning[0]
    assert "-ppe_ksp_tpye" in warning[0].split()
    assert set(_ppe_ksp_types(r.stdout + r.stderr)) == {"gmres"}   # the case's default stands
    assert "Traceback" not in r.stderr


# --------------------------------------------------------------------------------------------------
# the shipped cases, 5 steps each (in process), and their plots

@pytest.fixture(scope="module")
def five_steps(tmp_path_factory):
    """``(output root, {case file name: (simulation, summary)})`` after 5 steps of every case."""
    from sph2mpi.simulation import load_case
    out = tmp_path_factory.mktemp("five_steps")
    runs = {}
    for path in CASES:
        data = yaml.safe_load(path.read_text())
        data.setdefault("output", {})["directory"] = str(out / "{name}")
        sim = load_case(data)
        runs[path.name] = (sim, sim.run(max_steps=5, quiet=True))
    return out, runs


def test_the_cases_are_there():
    assert {p.name for p in CASES} >= {"hydrostatic_tank.yaml", "hydrostatic_ellipsoidal.yaml",
                                       "hydrostatic_cosine_bottom.yaml"}


@pytest.mark.parametrize("name", [p.name for p in CASES])
def test_case_runs_five_steps(five_steps, name):
    from sph2mpi.io.frames import read_frames
    out, runs = five_steps
    sim, summary = runs[name]
    assert summary.steps == 5 and sim.step_no == 5
    xdmf = Path(summary.output)
    assert xdmf == out / sim.case.name / f"{sim.case.name}.xdmf" and xdmf.is_file()
    frames = read_frames(xdmf)
    assert len(frames) >= 2 and summary.frames == len(frames)
    assert frames[0]["step"] == 0 and frames[-1]["step"] == 5
    assert frames[-1]["time"] == pytest.approx(sim.t) and sim.t > 0
    last = frames[-1]
    fluid = last["kind"] == 0
    assert fluid.sum() > 100 and (~fluid).sum() > 100
    p = last["pressure"][fluid]
    assert np.all(np.isfinite(last["pressure"]))
    speed = np.linalg.norm(last["velocity"], axis=1)
    still = name.startswith(("hydrostatic", "still_", "thin_film")) or "at_rest" in name
    # a released column's top corner accelerates at several g at first (0.58 m/s after 5 steps
    # of 2.5 ms in the CADAM reservoir at alpha = 1, measured): bound dam breaks by free fall
    vmax = 0.1 if still else np.sqrt(2 * sim.case.physics.gravity * sim.case.fluid[0].level)
    assert speed.max() < vmax and summary.max_speed < vmax
    # near hydrostatic: the deepest particle carries about rho g (eta0 - z), no big suction
    rho, g = sim.case.physics.rho, sim.case.physics.gravity
    wave = sim.case.fluid[0].wave        # an initial wave: its crest stands above the level
    eta0 = sim.case.fluid[0].level + (wave.height if wave.kind != "none" else 0.0)
    deepest = last["position"][fluid, 1].min()
    # a released dam-break column loses its hydrostatic pressure at once near the front
    # (measured: 8 % below at the deepest particle of the Lobovsky column after 5 steps)
    rel = 0.05 if still else 0.15
    assert p.max() == pytest.approx(rho * g * (eta0 - deepest), rel=rel)
    # known: the thin tip of the sill's downstream pool on the slope (x = 4.85 m) takes -36 Pa
    # (3.5 % of the largest pressure) in the first steps; the hydrostatic cases stay >= -2 %
    assert p.min() > (-0.02 if still else -0.05) * p.max()


def test_plot_pressure_writes_a_png(five_steps, tmp_path):
    from sph2mpi.io.plot import plot_gauges, plot_pressure
    run = Path(five_steps[1]["hydrostatic_tank.yaml"][1].output).parent     # the run directory
    png = tmp_path / "pressure.png"
    assert plot_pressure(run, png) == str(png)
    data = png.read_bytes()
    assert data[:8] == PNG_SIGNATURE and len(data) > 10_000
    first = tmp_path / "first.png"
    plot_pressure(run, first, frame=0, title="t = 0")
    assert first.read_bytes()[:8] == PNG_SIGNATURE
    with pytest.raises(IndexError, match="has 2 frame"):
        plot_pressure(run, tmp_path / "none.png", frame=2)
    gauges = tmp_path / "gauges.png"
    assert plot_gauges(run, gauges) == str(gauges)
    assert gauges.read_bytes()[:8] == PNG_SIGNATURE


def test_plot_cli_and_a_run_without_gauges(tmp_path, capsys):
    from sph2mpi.io.frames import RunWriter
    from sph2mpi.io.plot import main as plot_main
    pos = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1], [-0.05, 0.0]])
    with RunWriter(tmp_path, "nogauge", "name: nogauge\n") as w:
        w.write_frame(0.25, 3, {"position": pos, "pressure": np.array([10.0, 20.0, 0.0, 0.0]),
                                "kind": np.array([0, 0, 0, 1], np.int8)})
    h5 = tmp_path / "frames" / "nogauge_000000.h5"        # one frame file names its run too
    assert plot_main([str(h5)]) == 0
    assert capsys.readouterr().out == f"wrote {tmp_path / 'pressure.png'}\n"
    assert (tmp_path / "pressure.png").read_bytes()[:8] == PNG_SIGNATURE
    assert plot_main([str(h5), "--gauges", "--out", str(tmp_path / "g.png")]) == 0
    out, err = capsys.readouterr()
    assert out == "" and "has no gauges; no gauge plot written" in err
    assert not (tmp_path / "g.png").exists()
    assert plot_main([str(h5), "--frame", "1"]) == 2
    assert "has 1 frame(s); frame 1 does not exist" in capsys.readouterr().err


def test_plot_module_does_not_import_matplotlib():
    r = subprocess.run([sys.executable, "-c", "import sys, sph2mpi.io.plot; print('matplotlib' in sys.modules)"],
                       env=_env(), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"


def test_unstable_run_stops_with_diagnostic_and_exit_3(tmp_path, cli):
    """Ellipsoidal particles at alpha = 0.25 with the conventional scheme blow up within ~200 steps
    (measured by bench/paper_hydrostatics.py --extended): the run stops with exit code 3 and one
    line naming the monitor, step, time, particle and position; the frames written so far and the
    state at failure stay readable."""
    from sph2mpi.io.frames import read_frames
    with open(ROOT / "cases" / "hydrostatic_ellipsoidal.yaml") as f:
        case = yaml.safe_load(f)
    case["transform"] = {"kind": "ellipsoidal", "alpha": 0.25}
    case["scheme"] = "conventional"
    case["output"].update(directory=str(tmp_path / "out"), interval=0.02)
    case["time"]["end"] = 1.0
    path = tmp_path / "unstable.yaml"
    path.write_text(yaml.safe_dump(case))
    rc, out, err = cli([path, "--quiet"])
    assert rc == 3
    line, = err.splitlines()
    assert re.match(r"sph2mpi: run stopped: (pressure blow-up|velocity above the bound|non-finite "
                    r"state) at step \d+, t = [0-9.]+ s: .*particle \d+.*x = \(", line), line
    frames = read_frames(tmp_path / "out")
    assert len(frames) >= 3 and frames[0]["time"] == 0.0
    t_fail = float(re.search(r"t = ([0-9.]+) s", line).group(1))
    assert frames[-1]["time"] == pytest.approx(t_fail, abs=1e-9)


@pytest.mark.parametrize("where", ["subprocess", "in-process"])
def test_failed_pressure_solve_names_the_step_and_time_of_the_state_it_stores(tmp_path, cli, where):
    """A pressure solve that cannot converge (one unpreconditioned KSP iteration) stops the run with exit 3
    at the first step; the message and the stored state at failure share one numbering: step 1,
    t = dt (issue 17: it said step 0, t = 0 s while the frame held step 1). In-process, after
    PETSc was initialised by an earlier run, the options still take effect (and are gone after)."""
    from sph2mpi.io.frames import read_frames
    case = tmp_path / "c.yaml"
    case.write_text(f"time: {{end: 1.0, dt_max: 5.0e-4, fixed_dt: true}}\n"
                    f"output: {{directory: '{tmp_path}/out'}}\n")
    args = [str(case), "--quiet", "-ppe_pc_type", "none", "-ppe_ksp_max_it", "1"]
    if where == "subprocess":
        r = subprocess.run([sys.executable, "-m", "sph2mpi", *args], capture_output=True,
                           text=True, cwd=ROOT)
        rc, err = r.returncode, r.stderr
    else:
        rc, out, err = cli(args)
        from petsc4py import PETSc
        assert not PETSc.Options().hasName("ppe_pc_type")     # removed when the run ended
    assert rc == 3, err
    line, = err.splitlines()
    assert "pressure solve failed at step 1, t = 0.0005 s" in line, line
    last = read_frames(tmp_path / "out", last=True)[0]
    assert last["attrs"]["failed"] == 1 and last["step"] == 1
    assert last["time"] == pytest.approx(5.0e-4, abs=1e-15)


def test_set_changes_case_keys_from_the_command_line(cli, tmp_path):
    case = tmp_path / "c.yaml"
    case.write_text(f"time: {{end: 1.0}}\noutput: {{directory: '{tmp_path}/{{name}}'}}\n")
    rc, out, err = cli([case, "--quiet", "--steps", "2", "--set", "resolution.dx=0.025",
                        "--set", "name=coarse", "--set", "transform={kind: ellipsoidal, alpha: 2}"])
    assert rc == 0, err
    import h5py
    with h5py.File(tmp_path / "coarse" / "frames" / "coarse_000001.h5", "r") as f:
        assert f.attrs["dx"] == 0.025 and f.attrs["transform"] == "ellipsoidal"
        case = yaml.safe_load(f.attrs["case"])                   # each frame file stands alone
        assert case["name"] == "coarse" and case["resolution"]["dx"] == 0.025


@pytest.mark.parametrize("pair, start, words", [
    ("resolution.dx", "--set: expects KEY=VALUE", ["got 'resolution.dx'"]),
    ("resolution..dx=1", "--set: expects KEY=VALUE", []),
    ("resolution.spacing=0.02", "resolution.spacing: unknown key", ["allowed: dx"]),
    ("resolution.dx=[0.02", "--set resolution.dx: the value is not valid YAML", []),
    ("resolution.dx=-1", "resolution.dx: must be > 0", ["got -1.0"]),
    ("fluid[1].level=0.3", "fluid[1]: no such item", ["fluid has 1"]),
    ("fluid[x].level=0.3", "--set: expects KEY=VALUE", ["fluid[0].level"]),
    ("resolution[0].dx=1", "resolution[0]: no such item", ["not a list"]),
])
def test_bad_set_is_one_line(cli, tmp_path, pair, start, words):
    case = tmp_path / "c.yaml"
    case.write_text(f"time: {{end: 0.0}}\noutput: {{directory: '{tmp_path}'}}\n")
    rc, out, err = cli([case, "--set", pair])
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"sph2mpi: error: {start}"), err
    for w in words:
        assert w in lines[0]


@pytest.mark.parametrize("interval, steps_printed", [(0.0, [1, 2, 3]), (1e9, [1, 3])])
def test_progress_lines_each_step_once(tmp_path, interval, steps_printed):
    import io
    import re

    from sph2mpi.simulation import load_case
    sim = load_case({"output": {"directory": str(tmp_path), "progress_interval": interval}})
    buf = io.StringIO()
    sim.run(max_steps=3, write=False, stream=buf)
    steps = [int(m.group(1)) for m in re.finditer(r"step (\d+)", buf.getvalue())]
    assert steps == steps_printed


def test_progress_eta_counts_the_simulated_time_since_the_restart(tmp_path):
    """After ``--restart`` at t = 1.95 s of 2 s, 10 s of wall time for 0.01 s simulated leave
    0.04 s, 40 s (the ETA divided by the absolute time showed 0:00:00, issue 22)."""
    from sph2mpi.simulation import load_case
    sim = load_case({"output": {"directory": str(tmp_path)}})
    sim.run(max_steps=1, write=False, quiet=True)
    sim.t = 1.96
    assert "ETA 0:00:40" in sim._progress(2.0, 10.0, 5, t0=1.95)
    assert "ETA --:--:--" in sim._progress(2.0, 10.0, 0, t0=1.96)


def test_blas_threads_set_only_before_numpy():
    """``python -m sph2mpi`` asks for one BLAS thread per process (sph2mpi.runtime), unless the
    user set the variable; it can only do so before numpy is imported."""
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                                           "MKL_NUM_THREADS")}
    code = ("import os, sys; from sph2mpi.runtime import single_threaded_blas as f; "
            "import sph2mpi.__main__ as m; m.split_argv(['c.yaml', '--steps', '1']); "
            "assert 'numpy' not in sys.modules; assert f(); "
            "print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["1", "1"]
    r = subprocess.run([sys.executable, "-c", code], env={**env, "OPENBLAS_NUM_THREADS": "4"},
                       capture_output=True, text=True)
    assert r.stdout.split() == ["4", "1"]
    late = ("import numpy, os; from sph2mpi.runtime import single_threaded_blas as f; "
            "print(f(), os.environ.get('OPENBLAS_NUM_THREADS'))")
    r = subprocess.run([sys.executable, "-c", late], env=env, capture_output=True, text=True)
    assert r.stdout.split() == ["False", "None"]


# --------------------------------------------------------------------------------------------------
# bad input found by a user (issue 17)

def test_an_impossible_resolution_is_one_error_line(tmp_path, cli):
    path = tmp_path / "fine.yaml"
    path.write_text(f"domain: {{x_max: 1.0, z_top: 1.0}}\nresolution: {{dx: 1.0e-6}}\n"
                    f"fluid: [{{x: [0.0, 1.0], level: 0.5}}]\noutput: {{directory: '{tmp_path}/out'}}\n")
    rc, out, err = cli([path, "--quiet"])
    _check_one_error_line(rc, err, "resolution.dx: about ", ["particles", "kB per particle", "MemAvailable",
                                                           "(got 1e-06)"])
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text, start", [
    ("", "{path}: the case file holds no keys"),
    ("# nothing here\n", "{path}: the case file holds no keys"),
    ("name: a\nsolver: {{ksp_type: &t gmres, pc_type: *t}}\n", "{path}:2:20: YAML error: anchors and aliases"),
], ids=["empty", "comments", "alias"])
def test_empty_and_aliased_case_files_are_one_error_line(tmp_path, cli, monkeypatch, text, start):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "c.yaml"
    path.write_text(text.format())
    rc, out, err = cli([path, "--quiet", "--steps", "1"])
    _check_one_error_line(rc, err, start.format(path=path), [])
    assert not (tmp_path / "runs").exists()              # the default case did not run


def test_a_bad_petsc_option_value_on_the_command_line_is_named(tiny_case, tmp_path):
    r = _sph2mpi([tiny_case, "--quiet", "-ppe_ksp_rtol", "abc"], cwd=tmp_path)
    _check_one_error_line(r.returncode, r.stderr, "solver: PETSc refused the options -ppe_ksp_rtol abc "
                          "(from the command line): PETSc error", [])
    assert "-ppe_ksp_max_it" not in r.stderr             # not the whole option list


def test_a_case_default_left_unused_is_not_reported(tiny_case, tmp_path):
    """-ppe_pc_type jacobi leaves the case's default -ppe_pc_hypre_type unused: no one gave it, so no
    warning; an option the user did give and nothing used is still reported, with where it came from."""
    r = _sph2mpi([tiny_case, "--quiet", "-ppe_pc_type", "jacobi"], cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "never used" not in r.stderr and "pc_hypre_type" not in r.stderr
    r = _sph2mpi([tiny_case, "--quiet", "-ppe_pc_type", "jacobi", "-ppe_ksp_tpye", "bcgs"], cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    warning, = [ln for ln in r.stderr.splitlines() if ln.startswith("sph2mpi: warning:")]
    assert warning.endswith("never used (misspelled?): -ppe_ksp_tpye (from the command line)"), warning
