"""Command line: ``python -m sph2mpi case.yaml [options] [PETSc options]`` (``--help`` lists the options).

Everything after the case file that starts with a single ``-`` goes to PETSc's options database
(with its value, if the next word is not an option), so ``-ppe_ksp_type bcgs``, ``-ppe_ksp_monitor``
and ``-log_view`` work as PETSc users expect. The case's ``solver:`` block sets defaults under the
prefix ``ppe_``; the command line wins. Options a user gave that nothing has used (a misspelled
``-ppe_ksp_tpye``) are reported as a warning when the run ends, with where each came from.

``--restart RUN`` continues a run of the same case (killed, failed or finished; any rank count).
RUN is the run directory ``runs/NAME`` (its last frame) or one frame file
``runs/NAME/frames/NAME_000012.h5`` (that frame). If it is this case's own run, the run goes on in
its files: frame files after that frame are removed (a note says how many), the gauge CSV is cut
back to its time; to keep them, give the case another name (``--set name=...``), which writes
new files starting at the restart time, as a run of another case does.

Exit codes: 0 done; 2 bad input (one line naming the key, the value and what is allowed);
3 the run went unstable or the pressure solve failed (the message says where and when; every frame
written before stays readable).
"""

import math
import sys

from sph2mpi import __version__

USAGE = """usage: python -m sph2mpi CASE.yaml [--quiet] [--end T] [--steps N] [--restart RUN]
                          [--quick] [--set KEY=VALUE ...] [PETSc options]
       python -m sph2mpi --print-default-case | --version | --help

Runs the ISPH case CASE.yaml. PETSc options (single dash) configure the pressure solve, e.g.
  -ppe_ksp_type bcgs -ppe_pc_hypre_boomeramg_strong_threshold 0.5 -ppe_ksp_monitor -log_view
  --quiet        no progress line
  --end T        stop at simulated time T instead of the case's time.end
  --steps N      stop after N steps
  --quick        run the case's coarse, short 'quick:' variant
  --set KEY=VALUE   change one case key (dotted path, YAML value), e.g. --set resolution.dx=0.02
                 --set time.end=5 --set name=coarse --set fluid[0].level=0.3 (a list item by
                 its index); repeatable, applied after --quick
  --restart RUN  continue a run of this case: RUN is its directory runs/NAME (from its last
                 frame) or a frame file runs/NAME/frames/NAME_000012.h5 (from that frame; the
                 run's later frames are removed, --set name=OTHER keeps them)
"""


class UsageError(Exception):
    pass


def split_argv(argv):
    """``(case_path, our_options, petsc_argv)`` from the words after the program name."""
    case = None
    ours = {"quiet": False, "end": None, "steps": None, "restart": None, "quick": False, "set": []}
    petsc = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("--quiet", "-q"):
            ours["quiet"] = True
        elif a == "--quick":
            ours["quick"] = True
        elif a == "--set":
            if i + 1 >= len(argv):
                raise UsageError("--set needs KEY=VALUE, e.g. --set resolution.dx=0.02")
            ours["set"].append(argv[i + 1])
            i += 1
        elif a == "--restart":
            if i + 1 >= len(argv):
                raise UsageError("--restart needs a run directory (runs/NAME) or a frame file "
                                 "(runs/NAME/frames/NAME_000012.h5)")
            ours["restart"] = argv[i + 1]
            i += 1
        elif a in ("--end", "--steps"):
            if i + 1 >= len(argv):
                raise UsageError(f"{a} needs a value")
            key = a[2:]
            try:
                ours[key] = float(argv[i + 1]) if key == "end" else int(argv[i + 1])
            except ValueError:
                raise UsageError(f"{a}: expected a number, got {argv[i + 1]!r}") from None
            if not (math.isfinite(ours[key]) and ours[key] >= 0):
                raise UsageError(f"{a}: expected a finite number >= 0, got {argv[i + 1]!r}")
            i += 1
        elif a.startswith("--"):
            raise UsageError(f"unknown option {a} (PETSc options take a single dash)")
        elif a.startswith("-") and not _is_number(a):
            petsc.append(a)
            if i + 1 < len(argv) and (not argv[i + 1].startswith("-") or _is_number(argv[i + 1])):
                petsc.append(argv[i + 1])
                i += 1
        elif case is None:
            case = a
        else:
            raise UsageError(f"unexpected argument {a!r} (one case file per run)")
        i += 1
    return case, ours, petsc


def _is_number(s):
    try:
        float(s)
        return True
    except ValueError:
        return False


def _given_but_unused(names, case):
    """The unused PETSc options a user gave, each with where from: the command line, or the case's
    ``solver:`` block; a built-in default the case left as it is (``-ppe_pc_hypre_type`` after
    ``-ppe_pc_type jacobi``) was given by no one."""
    from sph2mpi.case import Case
    from sph2mpi.parallel.pressure_solver import PREFIX, set_by_defaults
    from_case = set_by_defaults()
    untouched = {PREFIX + k for k, v in Case().solver.items() if case.solver.get(k) == v}
    where = {True: "the case's solver: block", False: "the command line"}
    return [f"-{n} (from {where[n in from_case]})" for n in names or []
            if not (n in from_case and n in untouched)]


def _command_line_options(petsc_argv, insert):
    """The names of the command line's PETSc options; with ``insert``, also put them into the
    database (PETSc already initialised: ``main`` called again in the same process, as tests and
    scripts do). :func:`_remove_options` takes them out when the run ends, so that one run's
    options never reach the next."""
    from petsc4py import PETSc
    opts, names, i = PETSc.Options(), [], 0
    while i < len(petsc_argv):
        name = petsc_argv[i].lstrip("-")
        value = None
        if i + 1 < len(petsc_argv) and (not petsc_argv[i + 1].startswith("-")
                                        or _is_number(petsc_argv[i + 1])):
            value, i = petsc_argv[i + 1], i + 1
        if insert:
            opts.setValue(name, value)
        names.append(name)
        i += 1
    if insert:
        from sph2mpi.parallel.pressure_solver import claim_options
        claim_options(names)
    return names


def _remove_options(names):
    if names:
        from petsc4py import PETSc
        for name in names:
            PETSc.Options().delValue(name)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(USAGE, end="")
        return 0 if argv else 2
    if argv[0] == "--version":
        print(f"sph2mpi {__version__}")
        return 0
    if argv[0] == "--print-default-case":
        from sph2mpi.case import DEFAULT_CASE_TEXT
        print(DEFAULT_CASE_TEXT, end="")
        return 0
    try:
        case_path, ours, petsc_argv = split_argv(argv)
        if case_path is None:
            raise UsageError("no case file given")
    except UsageError as exc:
        print(f"sph2mpi: error: {exc}\n{USAGE}", end="", file=sys.stderr)
        return 2
    from .runtime import single_threaded_blas
    single_threaded_blas()                  # before numpy is imported (petsc4py imports it)
    import petsc4py
    fresh = "petsc4py.PETSc" not in sys.modules
    petsc4py.init([sys.argv[0]] + petsc_argv)       # takes the options only on its first call
    given = _command_line_options(petsc_argv, insert=not fresh)

    from sph2mpi.case import CaseError
    from sph2mpi.isph.step import UnstableRun
    from sph2mpi.parallel.pressure_solver import PPEError, SolverOptionsError, unused_options
    from .runtime import tune_malloc
    from .simulation import load_case
    tune_malloc()
    from sph2mpi.parallel.slabs import abort, world_rank, world_size
    root = world_rank() == 0
    started = False
    try:
        from sph2mpi.case import dotted_overrides
        sim = load_case(case_path, quick=ours["quick"], overrides=dotted_overrides(ours["set"]))
        if ours["restart"] is not None:
            sim.restart(ours["restart"])
        started = True
        summary = sim.run(end=ours["end"], max_steps=ours["steps"], quiet=ours["quiet"])
    except (CaseError, SolverOptionsError) as exc:      # raised alike on every rank
        started = False
        if root:
            print(f"sph2mpi: error: {exc}", file=sys.stderr)
        return 2
    except (UnstableRun, PPEError) as exc:              # decided collectively
        if root:
            print(f"sph2mpi: run stopped: {exc}", file=sys.stderr)
        return 3
    except BaseException:
        if world_size() > 1:                            # one rank failed alone: stop them all
            import traceback
            traceback.print_exc()
            sys.stderr.flush()
            abort(1)
        raise
    finally:
        left = _given_but_unused(unused_options(), sim.case) if started and root else None
        if left:
            print("sph2mpi: warning: PETSc option(s) given but never used (misspelled?): "
                  + " ".join(left), file=sys.stderr)
        _remove_options(given)
    if not ours["quiet"] and root:
        print(f"wrote {summary.frames} frames to {summary.output} "
              f"({summary.steps} steps, {summary.wall_seconds:.1f} s wall, "
              f"{summary.particle_steps_per_second:.3g} particle-steps/s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
