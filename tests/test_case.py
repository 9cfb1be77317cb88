"""Case files (sph2mpi.case): the default case, the shipped cases, merging, PETSc options and errors."""

import dataclasses
import re
from pathlib import Path

import pytest
import yaml

from sph2mpi.case import (DEFAULT_CASE_TEXT, Case, CaseError, FluidRegion, Gauge, load_yaml,
                          parse_case)
from sph2mpi.core.transforms import BottomFitted, Ellipsoidal, Identity

CASES = sorted((Path(__file__).resolve().parents[1] / "cases").glob("*.yaml"))


def _leaf_paths(d, prefix=""):
    for key, value in d.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict) and value and key != "solver":
            yield from _leaf_paths(value, path)
        else:
            yield path


# --- the default case -----------------------------------------------------------------------------

def test_default_parses_to_the_dataclass_defaults():
    case = parse_case({})
    assert case == Case()
    assert case.transform.build() == Identity()
    assert case.resolution.smoothing_length == pytest.approx(0.015)
    assert case.resolution.n_wall_layers == 3
    assert case.output_dir == Path("runs/case")
    assert dict(case.solver) == {"ksp_type": "gmres", "ksp_rtol": "1e-08", "ksp_max_it": "500",
                                 "pc_type": "hypre", "pc_hypre_type": "boomeramg",
                                 "pc_rebuild_every": "10", "pc_rebuild_growth": "2.0",
                                 "initial_guess": "extrapolated"}


def test_default_text_has_every_key_and_a_comment_for_each():
    assert set(_leaf_paths(yaml.safe_load(DEFAULT_CASE_TEXT))) == set(_leaf_paths(Case().to_dict()))
    lines = DEFAULT_CASE_TEXT.splitlines()
    for i, line in enumerate(lines):
        if re.match(r"\s*(- )?\w+:", line):
            above = next(p for p in reversed(lines[:i]) if p.strip()) if i else ""
            assert "#" in line or above.lstrip().startswith("#"), f"no comment for {line.strip()!r}"


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.name)
def test_round_trip(path):
    case = parse_case(path)
    again = parse_case(case.to_dict())
    assert again == case
    assert again.source == case.source
    assert parse_case(yaml.safe_load(case.source)) == case      # the provenance text is a valid case


def test_default_round_trip():
    case = parse_case({})
    assert parse_case(case.to_dict()) == case
    assert parse_case(yaml.safe_load(case.source)) == case


def test_dataclasses_are_frozen():
    case = parse_case({})
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.resolution.dx = 0.02
    with pytest.raises(TypeError):
        case.solver["ksp_type"] = "cg"
    with pytest.raises(TypeError):
        case.transform.params["alpha"] = 2.0


# --- the shipped cases ----------------------------------------------------------------------------

def test_the_three_hydrostatic_cases_are_shipped():
    assert {p.name for p in CASES} >= {"hydrostatic_tank.yaml", "hydrostatic_ellipsoidal.yaml",
                                       "hydrostatic_cosine_bottom.yaml"}


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.name)
def test_shipped_case_parses(path):
    case = parse_case(path)
    assert case.name == path.stem
    assert path.read_text().startswith("#")          # header comment: what it is, which section
    case.transform.build()


def test_shipped_hydrostatic_parameters():
    root = CASES[0].parent
    tank = parse_case(root / "hydrostatic_tank.yaml")
    assert tank.transform.build() == Identity()
    assert tank.fluid == (FluidRegion(x=(0.0, 0.5), level=0.25),)
    assert (tank.domain.z_top, tank.resolution.dx, tank.scheme) == (0.35, 0.01, "proposed")
    assert tank.stabilisation.gamma == 0.01
    assert (tank.stabilisation.ops.enabled and tank.stabilisation.ds.enabled
            and tank.stabilisation.xsph.enabled)                # as in every case of the seed
    assert tank.stabilisation.xsph.target == "velocity"
    assert (tank.time.end, tank.time.fixed_dt, tank.time.dt_max) == (10.0, True, 5.0e-4)
    assert tank.output.interval == 0.5
    assert tank.output.gauges == (Gauge(name="centre", x=0.25),)

    ell = parse_case(root / "hydrostatic_ellipsoidal.yaml")
    assert ell.transform.build() == Ellipsoidal(alpha=2.5)
    assert ell.domain.z_top == 0.35

    cos = parse_case(root / "hydrostatic_cosine_bottom.yaml")
    t = cos.transform.build()
    assert isinstance(t, BottomFitted) and (t.bottom.R, t.bottom.Lx) == (0.05, 0.5)
    assert cos.fluid[0].level == 0.25 and cos.domain.z_top == 0.40


# --- merging --------------------------------------------------------------------------------------

def test_user_overrides_one_nested_key_others_keep_defaults():
    case = parse_case({"stabilisation": {"ops": {"enabled": True}}, "time": {"end": 3}})
    default = Case()
    assert case.stabilisation.ops.enabled is True
    assert case.stabilisation.ops.A == default.stabilisation.ops.A == 2.0
    assert case.stabilisation.ds == default.stabilisation.ds
    assert case.stabilisation.gamma == 0.0
    assert case.time.end == 3.0 and isinstance(case.time.end, float)     # integers accepted as floats
    assert dataclasses.replace(case.time, end=1.0) == default.time


def test_lists_replace_and_a_changed_kind_replaces_its_parameters():
    case = parse_case({"output": {"fields": ["pressure"]},
                       "fluid": [{"x": [0.0, 0.2], "level": 0.1}, {"x": [0.3, 0.5], "level": 0.2}],
                       "transform": {"kind": "bottom_fitted",
                                     "bottom": {"kind": "cosine", "R": 0.02, "Lx": 0.5}}})
    assert case.output.fields == ("pressure",)
    assert [r.level for r in case.fluid] == [0.1, 0.2]
    assert dict(case.transform.bottom.params) == {"R": 0.02, "Lx": 0.5}      # no z0 from the flat default


def test_a_changed_transform_kind_keeps_the_scene_bed(tmp_path):
    """``--set transform.kind=...`` drops the old kind's parameters but not the bed (it dropped it
    silently: a sloping beach became a flat basin)."""
    path = tmp_path / "beach.yaml"
    path.write_text("transform:\n  kind: bottom_fitted\n  bottom: {kind: cosine, R: 0.02, Lx: 0.5}\n")
    case = parse_case(path, overrides={"transform": {"kind": "bottom_fitted_ellipsoidal", "alpha": 2}})
    assert case.transform.kind == "bottom_fitted_ellipsoidal" and case.transform.params["alpha"] == 2
    assert case.transform.bottom.kind == "cosine" and case.transform.bottom.params["R"] == 0.02
    with pytest.raises(CaseError, match="flat bed"):      # a kind without a bed refuses it, loudly
        parse_case(path, overrides={"transform": {"kind": "ellipsoidal", "alpha": 2}})


def test_every_transform_kind_parses_and_round_trips():
    sill = {"kind": "piecewise_linear", "points": [[0.1, 0.0], [0.25, 0.05], [0.4, 0.0]],
            "smooth_width": 0.03}
    cases = [{"kind": "bottom_fitted_ellipsoidal", "alpha": 2, "bottom": sill},
             {"kind": "sigma", "eta0": 0.25, "H_hat": 0.25, "D_min": 0.02, "bottom": sill},
             {"kind": "ellipsoidal", "H_hat": 0.5, "H": 0.25}]
    for transform in cases:
        case = parse_case({"transform": transform})
        assert parse_case(case.to_dict()) == case
        case.transform.build()
    assert case.transform.build() == Ellipsoidal(alpha=2.0)
    sigma = parse_case({"transform": cases[1]}).transform
    assert sigma.bottom.params["points"] == ((0.1, 0.0), (0.25, 0.05), (0.4, 0.0))   # read-only tuples
    assert sigma.build().alpha(0.0) == pytest.approx(1.0)


def test_output_dir_substitutes_the_name():
    case = parse_case({"name": "tank_a2", "output": {"directory": "out/{name}/frames"}})
    assert case.output_dir == Path("out/tank_a2/frames")


def test_exponent_floats_without_a_dot_are_numbers(tmp_path):
    # PyYAML (YAML 1.1) reads 1e-6 as a string; the case loader reads it as a number, like YAML 1.2
    path = tmp_path / "c.yaml"
    path.write_text("physics: {nu: 1e-6}\ntime: {dt_max: 2E-4}\n")
    case = parse_case(path)
    assert (case.physics.nu, case.time.dt_max) == (1e-6, 2e-4)


# --- PETSc options --------------------------------------------------------------------------------

def test_solver_flattening_example():
    case = parse_case({"solver": {"ksp_type": "gmres", "ksp_rtol": 1.0e-8, "pc_type": "hypre",
                                  "pc_hypre_type": "boomeramg",
                                  "pc": {"hypre": {"boomeramg": {"strong_threshold": 0.5}}}}})
    assert dict(case.solver) == {"ksp_type": "gmres", "ksp_rtol": "1e-08", "ksp_max_it": "500",
                                 "pc_type": "hypre", "pc_hypre_type": "boomeramg",
                                 "pc_rebuild_every": "10", "pc_rebuild_growth": "2.0",
                                 "initial_guess": "extrapolated",
                                 "pc_hypre_boomeramg_strong_threshold": "0.5"}


def test_solver_merges_over_the_default_and_converts_values():
    case = parse_case({"solver": {"ksp": {"type": "bcgs", "monitor": None}, "pc_hypre_boomeramg_agg_nl": 1,
                                  "ksp_initial_guess_nonzero": True}})
    assert dict(case.solver) == {"ksp_type": "bcgs", "ksp_rtol": "1e-08", "ksp_max_it": "500",
                                 "pc_type": "hypre", "pc_hypre_type": "boomeramg", "ksp_monitor": "",
                                 "pc_hypre_boomeramg_agg_nl": "1", "ksp_initial_guess_nonzero": "true",
                                 "pc_rebuild_every": "10", "pc_rebuild_growth": "2.0",
                                 "initial_guess": "extrapolated"}


# --- errors: every bad case names its key path in a one-line message ------------------------------

BAD = [
    # (case file text, key path the message must start with, words the message must contain)
    ("foo: 1\n", "foo", ["unknown key", "allowed:", "resolution", "stabilisation"]),
    ("time:\n  ending: 2.0\n", "time.ending", ["unknown key", "end", "fixed_dt"]),
    ("resolution:\n  dx: fine\n", "resolution.dx", ["must be a number", "'fine'"]),
    ("resolution:\n  dx: 0\n", "resolution.dx", ["> 0"]),
    ("resolution:\n  dx: -0.01\n", "resolution.dx", ["> 0"]),
    ("transform:\n  kind: ellipsoidal\n  alpha: 0.0\n", "transform.alpha", ["> 0"]),
    ("transform:\n  kind: ellipsoidal\n  alpha: -2.5\n", "transform.alpha", ["> 0"]),
    ("transform:\n  kind: warp\n", "transform.kind", ["warp", "identity", "ellipsoidal", "sigma"]),
    ("transform:\n  kind: bottom_fitted\n  bottom: {kind: wavy}\n", "transform.bottom.kind",
     ["wavy", "flat", "cosine", "tabulated"]),
    ("transform:\n  kind: bottom_fitted\n  bottom: {kind: cosine, R: 0.05, Lx: 0}\n", "transform.bottom.Lx",
     ["> 0"]),
    ("transform:\n  kind: bottom_fitted\n  bottom: {kind: cosine, R: 0.05}\n", "transform.bottom.Lx",
     ["missing"]),
    ("resolution:\n  kernel: gaussian\n", "resolution.kernel", ["gaussian", "wendland_c2", "quintic_spline"]),
    ("scheme: best\n", "scheme", ["best", "proposed", "conventional"]),
    ("time:\n  end: -1.0\n", "time.end", [">= 0"]),
    ("fluid:\n  - {x: [0.0, 0.6], level: 0.25}\n", "fluid[0].x", ["outside the domain"]),
    ("fluid:\n  - {x: [0.3, 0.2], level: 0.25}\n", "fluid[0].x", ["x0 < x1"]),
    ("transform:\n  kind: bottom_fitted\n  bottom: {kind: cosine, R: 0.05, Lx: 0.5}\n"
     "fluid:\n  - {x: [0.0, 0.5], level: -0.2}\n", "fluid[0].level", ["below the bottom"]),
    ("fluid:\n  - {x: [0.0, 0.5], level: 0.6}\n", "fluid[0].level", ["z_top"]),
    ("fluid:\n  - {x: [0.0, 0.3], level: 0.2}\n  - {x: [0.2, 0.5], level: 0.2}\n", "fluid[1].x",
     ["overlaps fluid[0]"]),
    ("output:\n  gauges:\n    - {name: g1, x: 0.7}\n", "output.gauges[0].x", ["gauge outside the domain"]),
    ("output:\n  gauges:\n    - {name: g1, x: 0.1}\n    - {name: g1, x: 0.2}\n", "output.gauges[1].name",
     ["duplicate name", "'g1'"]),
    ("output:\n  gauges:\n    - {name: g1, x: 0.1}\n  probes:\n    - {name: g1, x: 0.2, z: 0.1}\n",
     "output.probes[0].name", ["duplicate name", "share the gauge CSV"]),
    ("output:\n  probes:\n    - {name: p1, x: 0.2, z: -0.1}\n", "output.probes[0].z",
     ["below the bed"]),
    ("output:\n  probes:\n    - {name: p1, x: 0.7, z: 0.1}\n", "output.probes[0].x",
     ["probe outside the domain"]),
    ("output:\n  probes:\n    - {name: p1, x: 0.5, z: 0.003, diameter: 0.008}\n",
     "output.probes[0].diameter", ["face reaches below the bed", "<= 0.006 m at z = 0.003"]),
    ("output:\n  probes:\n    - {name: p1, x: 0.5, z: 0.1, diameter: -0.001}\n",
     "output.probes[0].diameter", ["must be >= 0"]),
    ("transform:\n  kind: identity\n  bottom: {kind: cosine, R: 0.05, Lx: 0.5}\n", "transform.bottom",
     ["transform 'identity' has a flat bed at z = 0",
      "use bottom_fitted, bottom_fitted_ellipsoidal or sigma for a shaped bottom"]),
    ("solver:\n  ksp type: cg\n", "solver.ksp type", ["PETSc option name"]),
    ("solver:\n  pc_type: ilu\n  pc: {type: jacobi}\n", "solver.pc", ["pc_type", "twice"]),
    ("physics:\n  rho: true\n", "physics.rho", ["must be a number"]),
    ("physics: [1000.0]\n", "physics", ["must be a mapping"]),
    ("output:\n  fields: [position, vorticity]\n", "output.fields[1]", ["vorticity", "free_surface"]),
    ("free_surface:\n  splash: 1.8\n", "free_surface.splash", ["threshold"]),
    ("stabilisation:\n  ops: {enabled: 1}\n", "stabilisation.ops.enabled", ["true or false"]),
    ("resolution:\n  wall_layers: 2.5\n", "resolution.wall_layers", ["integer"]),
    ("transform:\n  kind: ellipsoidal\n  alpha: 2.5\n  alfa: 2.5\n", "transform.alfa", ["unknown parameter"]),
    ("domain:\n  x_min: 0.5\n  x_max: 0.0\n", "domain.x_max", ["domain.x_min"]),
]


@pytest.mark.parametrize("text, key, words", BAD, ids=[b[1] + ":" + b[0][:20] for b in BAD])
def test_bad_case(tmp_path, text, key, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(CaseError) as info:
        parse_case(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(key + ": "), msg
    assert info.value.path == key
    for word in words:
        assert word in msg, msg


def test_yaml_syntax_error_names_file_and_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: broken\ntime:\n  end: 1.0\n   cfl: 0.1\n")
    with pytest.raises(CaseError) as info:
        parse_case(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}:4:") and "YAML syntax error" in msg, msg


def test_duplicate_yaml_key_is_refused(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("time:\n  end: 1.0\n  end: 2.0\n")
    with pytest.raises(CaseError, match=r"dup\.yaml:3:.*duplicate key 'end'"):
        load_yaml(path)


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.yaml"
    with pytest.raises(CaseError) as info:
        parse_case(path)
    assert str(info.value) == f"{path}: case file not found"


def test_top_level_must_be_a_mapping(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(CaseError, match="must hold a mapping"):
        parse_case(path)


def test_yaml_text_is_not_a_path():
    with pytest.raises(CaseError, match="not YAML text"):
        parse_case("name: x\ntime: {end: 1}\n")


def test_set_addresses_list_items_by_index():
    """--set fluid[1].wave.rows=still changes that key of that region only; the other keys of the
    item and the other items stay."""
    from sph2mpi.case import dotted_overrides
    data = {"domain": {"x_max": 2.0},
            "fluid": [{"x": [0.0, 1.0], "level": 0.2},
                      {"x": [1.0, 2.0], "level": 0.1,
                       "wave": {"kind": "solitary", "height": 0.02, "x0": 1.5}}]}
    case = parse_case(data, overrides=dotted_overrides(["fluid[1].wave.rows=still",
                                                        "fluid[0].level=0.25"]))
    assert case.fluid[1].wave.rows == "still" and case.fluid[1].wave.height == 0.02
    assert case.fluid[1].level == 0.1 and case.fluid[0].level == 0.25
    assert case.fluid[0].x == (0.0, 1.0)
    assert parse_case(data).fluid[1].wave.rows == "displaced"


# --- bad input found by a user (issue 17) ---------------------------------------------------------

def _tank(dx, width=1.0):
    return {"domain": {"x_max": width, "z_top": 1.0}, "resolution": {"dx": dx},
            "fluid": [{"x": [0.0, width], "level": 0.5}]}


def test_an_impossible_particle_count_is_refused_before_anything_is_allocated():
    """dx = 1e-6 m in a 1 m tank is ~5e11 particles: refused naming resolution.dx, the count, the
    memory it needs and the memory this machine has (it used to end in numpy's MemoryError)."""
    with pytest.raises(CaseError) as info:
        parse_case(_tank(1.0e-6))
    msg = str(info.value)
    assert info.value.path == "resolution.dx" and "\n" not in msg
    assert re.search(r"about [0-9.]+e\+11 particles .* need about [0-9.e+]+ GB at 5.6 kB per particle", msg), msg
    assert "available (MemAvailable)" in msg and msg.endswith("(got 1e-06)")


def test_a_particle_count_beyond_the_available_memory_is_refused(monkeypatch):
    """dx = 2^-14 m: ~1.3e8 particles, ~750 GB at 5.6 kB each: refused on a machine with 24 GB,
    accepted on one with 1 PB."""
    import sph2mpi.case.checks as checks
    monkeypatch.setattr(checks, "available_memory", lambda: 24e9)
    with pytest.raises(CaseError, match=r"^resolution\.dx: about 1\.34e\+08 particles .* 24 GB"):
        parse_case(_tank(2.0 ** -14))
    parse_case(_tank(2.0 ** -7))                                       # 2e4 particles fit
    monkeypatch.setattr(checks, "available_memory", lambda: 1e15)
    assert parse_case(_tank(2.0 ** -14)).resolution.dx == 2.0 ** -14


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.name)
def test_the_particle_estimate_matches_the_scene(path):
    """The estimate the memory check uses (columns x rows, no particle laid) is within 3 % of the
    particles the scene builder lays (an initial wave adds ~2 %), for every shipped case's quick variant."""
    from sph2mpi.scene.layout import estimate_particles
    from sph2mpi.simulation import load_case
    sim = load_case(path, quick="quick" in yaml.safe_load(path.read_text()))
    c = sim.case
    n = estimate_particles(c.transform.build(), c.domain.x_min, c.domain.x_max, c.domain.z_top,
                           c.resolution.dx, c.resolution.n_wall_layers, [(r.x[0], r.x[1], r.level) for r in c.fluid])
    assert n == pytest.approx(sim.n_global, rel=0.03)


def test_yaml_anchors_and_aliases_are_refused(tmp_path):
    path = tmp_path / "alias.yaml"
    path.write_text("name: alias\nsolver:\n  ksp_type: &k gmres\n  pc_type: *k\n")
    with pytest.raises(CaseError) as info:
        parse_case(path)
    assert str(info.value) == (f"{path}:3:13: YAML error: anchors and aliases (&name, *name) are not "
                               f"allowed in a case file")


def test_a_billion_laughs_is_refused_at_once(tmp_path):
    """~450 bytes of nested aliases under solver: (10^9 strings once expanded) used to hang and grow
    past 2.8 GB; refused while reading, naming the file and line of the first anchor."""
    import signal
    import time
    lines = ["name: laughs", "solver:", "  a: &a [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"  {b}: &{b} [{', '.join([f'*{a}'] * 10)}]" for a, b in zip("abcdefgh", "bcdefghi")]
    path = tmp_path / "laughs.yaml"
    path.write_text("\n".join(lines) + "\n")

    def hang(*_):
        raise TimeoutError("a billion laughs still expanding after 10 s")
    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(10)
    try:
        t0 = time.perf_counter()
        with pytest.raises(CaseError, match=rf"^{re.escape(str(path))}:3:6: YAML error: anchors and aliases"):
            parse_case(path)
        assert time.perf_counter() - t0 < 1.0
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize("text", ["", "# only a comment\n\n", "{}\n"], ids=["empty", "comments", "braces"])
def test_a_case_file_without_keys_is_refused(tmp_path, text):
    """An empty case file used to run the whole default case into runs/case/."""
    path = tmp_path / "empty.yaml"
    path.write_text(text)
    with pytest.raises(CaseError) as info:
        parse_case(path)
    assert str(info.value).startswith(f"{path}: the case file holds no keys (it would run the whole "
                                      f"default case into runs/case/)")
    assert parse_case({}) == Case()                      # a mapping without keys is the default case


def test_a_mapping_key_that_is_a_list_is_one_line(tmp_path):
    """``? [1] : 2`` is valid YAML with a list as key; it was a TypeError traceback."""
    path = tmp_path / "key.yaml"
    path.write_text("? [1]\n: 2\n")
    with pytest.raises(CaseError) as info:
        parse_case(path)
    assert str(info.value) == f"{path}:1:3: YAML error: a key must be a name or number, not list"


def test_a_huge_smoothing_length_is_refused_without_allocating():
    """h_ratio 1e9 (2e9 dummy layers) tried to allocate 15 GB inside the memory estimate."""
    with pytest.raises(CaseError, match=r"^resolution\.h_ratio: must be in \(0, 4\] \(got 1000000000\.0\)$"):
        parse_case({"resolution": {"h_ratio": 1.0e9}})


def test_the_particle_estimate_samples_many_wall_layers():
    """Beyond ``samples`` wall layers the estimate samples them (O(samples) memory) and stays
    within 1e-3 of the layer-by-layer count."""
    from sph2mpi.core.transforms import make_transform
    from sph2mpi.scene.layout import estimate_particles
    T = make_transform("bottom_fitted", bottom={"kind": "cosine", "R": 0.05, "Lx": 0.5})
    args = (T, 0.0, 0.5, 0.5, 0.01, 3000, [(0.0, 0.5, 0.25)])
    exact = estimate_particles(*args, samples=4096)
    sampled = estimate_particles(*args, samples=100)
    assert exact > 1e7 and abs(sampled - exact) < 1e-3 * exact


def test_overlapping_regions_name_each_span_right():
    with pytest.raises(CaseError) as info:
        parse_case({"fluid": [{"x": [0.2, 0.5], "level": 0.2}, {"x": [0.0, 0.3], "level": 0.2}]})
    assert str(info.value) == "fluid[1].x: overlaps fluid[0].x = [0.2, 0.5] (got [0.0, 0.3])"


def test_an_item_of_an_empty_list_says_the_list_is_empty():
    from sph2mpi.case import dotted_overrides
    with pytest.raises(CaseError) as info:
        parse_case({}, overrides=dotted_overrides(["output.gauges[0].x=1"]))
    assert str(info.value).startswith("output.gauges[0]: no such item: output.gauges is empty")
