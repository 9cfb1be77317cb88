"""Where the time goes: one mechanism for every phase of a run.

``with phase("pressure"): ...`` times the block and, when PETSc is loaded, opens the PETSc log
event ``sph2mpi pressure`` around it (so ``-log_view`` lists the phases beside PETSc's own
events). Phases nest; :func:`seconds` reports each phase's own (exclusive) wall time, so the
values add up to the time spent inside phases. PETSc is never imported here: the event is
created only if ``petsc4py.PETSc`` is already in ``sys.modules`` (the command line initialises
it), which keeps the physics importable without petsc4py.
"""

import sys
from contextlib import contextmanager
from time import perf_counter

_SECONDS = {}          # phase -> own wall seconds since the last reset()
_STACK = []            # [started, seconds spent in nested phases] of the open phases
_EVENTS = {}


def _event(name):
    PETSc = sys.modules.get("petsc4py.PETSc")
    if PETSc is None:
        return None
    ev = _EVENTS.get(name)
    if ev is None:
        ev = _EVENTS[name] = PETSc.Log.Event(f"sph2mpi {name}")
    return ev


@contextmanager
def phase(name):
    """Time the block as phase ``name`` (exclusive of nested phases); a PETSc log event too."""
    ev = _event(name)
    if ev is not None:
        ev.begin()
    frame = [perf_counter(), 0.0]
    _STACK.append(frame)
    try:
        yield
    finally:
        _STACK.pop()
        elapsed = perf_counter() - frame[0]
        _SECONDS[name] = _SECONDS.get(name, 0.0) + elapsed - frame[1]
        if _STACK:
            _STACK[-1][1] += elapsed
        if ev is not None:
            ev.end()


def seconds():
    """``{phase: own wall seconds}`` accumulated since the last :func:`reset` (a copy)."""
    return dict(_SECONDS)


def reset():
    """Start the accounts afresh (e.g. after warm-up steps in a benchmark)."""
    _SECONDS.clear()
