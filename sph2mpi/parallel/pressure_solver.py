"""The pressure Poisson equation on PETSc (METHOD.md §5 step 8, §5.2).

With ``parallel.py``, the only module that talks to PETSc. PETSc is imported lazily, so the
command line can initialise it first with its own options (``petsc4py.init(argv)`` in
``__main__``); nothing here runs at import.

* The global matrix is a PETSc AIJ made in one call from the local CSR rows
  (``Mat.createAIJWithArrays``, which wraps the arrays: on several ranks the blocks of the owned
  and of the ghost columns, :func:`split_rows`); the right-hand side and solution are PETSc Vecs.
* BoomerAMG's hierarchy is kept for ``-ppe_pc_rebuild_every`` solves (this module's own option,
  10 by default from the case), rebuilt sooner when a solve takes ``-ppe_pc_rebuild_growth`` times
  the iterations of the one that built it, when the caller says the rows are other particles
  (:meth:`PressureSolver.invalidate`), and, after a failed solve with a kept one, at once for a
  second solve.
* One KSP for the whole run, options prefix ``ppe_``: defaults come from the case's ``solver:``
  block and are written into the options database only where the command line did not set the
  same option, then ``setFromOptions`` runs once, so ``-ppe_ksp_type bcgs`` or
  ``-ppe_pc_hypre_boomeramg_strong_threshold 0.5`` on the command line win.
* The initial guess is the caller's (the previous pressure, or extrapolated from it:
  ``-ppe_initial_guess``, this module's option); after each solve the converged reason is checked
  and a diverged or stalled solve raises :class:`PPEError` with step, time, reason and residual.
* The assembly, KSP setup and KSP solve are phases of :mod:`sph2mpi.parallel.profiling` (PETSc
  log events in ``-log_view``).
"""

import numpy as np
from numba import njit

from sph2mpi.parallel.profiling import phase

PREFIX = "ppe_"

#: ``-ppe_initial_guess`` (sph2mpi's option): the PPE's starting pressure
#: (:func:`sph2mpi.isph.pressure.initial_guess`)
GUESSES = ("previous", "extrapolated")


def petsc():
    """The ``petsc4py.PETSc`` module (initialised on first use)."""
    from petsc4py import PETSc
    return PETSc


class PPEError(RuntimeError):
    """The pressure solve did not converge (message: step, time, reason, residual)."""


class SolverOptionsError(ValueError):
    """PETSc refused a solver option (an unknown KSP/PC type, a value that is not a number)."""


_SET_BY_DEFAULTS = set()      # option names this module wrote (the command line's stay untouched)




def set_default_options(defaults, prefix=PREFIX):
    """Put ``defaults`` (flat ``{name: value}``) into the PETSc options database under ``prefix``
    unless the command line set the same option (the command line wins). Defaults written by an
    earlier solver in the same process are replaced, so one run's case does not leak into the
    next. Returns the names set."""
    opts = petsc().Options()
    for name in [n for n in _SET_BY_DEFAULTS if n.startswith(prefix)]:
        opts.delValue(name)
        _SET_BY_DEFAULTS.discard(name)
    done = []
    for key, value in defaults.items():
        name = prefix + key
        if not opts.hasName(name):
            opts.setValue(name, "" if value is None else str(value))
            _SET_BY_DEFAULTS.add(name)
            done.append(name)
    return done


def sort_rows(indptr, cols, data):
    """CSR rows with their (global) column ids sorted within each row, ``data`` permuted alike
    (PETSc's CSR preallocation wants sorted rows). Returns new ``(indptr, cols, data)``."""
    c = np.ascontiguousarray(cols, dtype=np.int64).copy()
    d = np.ascontiguousarray(data, dtype=np.float64).copy()
    _sort_rows(np.asarray(indptr, dtype=np.int64), c, d)
    return indptr, c, d


@njit(cache=True)
def _sort_rows(indptr, cols, data):
    for i in range(indptr.shape[0] - 1):
        for p in range(indptr[i] + 1, indptr[i + 1]):
            _insert_sorted(cols, data, indptr[i], p, cols[p], data[p])


@njit(cache=True, inline="always")
def _insert_sorted(cols, data, lo, hi, c, v):
    """Put ``(c, v)`` at its place in ``cols[lo:hi + 1]`` (``cols[lo:hi]`` sorted), ``data``
    moved alike: one step of an insertion sort."""
    q = hi - 1
    while q >= lo and cols[q] > c:
        cols[q + 1] = cols[q]
        data[q + 1] = data[q]
        q -= 1
    cols[q + 1] = c
    data[q + 1] = v


def _int():
    return petsc().IntType


def split_rows(indptr, indices, data, n_owned, global_rows):
    """Local CSR rows (local columns sorted, owned particles ``< n_owned`` first) split for
    ``MatCreateMPIAIJWithSplitArrays``: ``((i, j, a), (oi, oj, oa))``, the block of the owned
    columns with local column ids (the owned rows are numbered contiguously, so a local id is
    the global one less the rank's offset) and the block of the ghost columns with their global
    ids ``global_rows[j]``, sorted within each row."""
    it = _int()
    n_loc = np.count_nonzero(np.asarray(indices) < n_owned)
    di, oi = np.empty(n_owned + 1, dtype=it), np.empty(n_owned + 1, dtype=it)
    dj, da = np.empty(n_loc, dtype=it), np.empty(n_loc)
    oj, oa = np.empty(len(indices) - n_loc, dtype=it), np.empty(len(indices) - n_loc)
    _split_rows(np.asarray(indptr), np.asarray(indices), np.asarray(data, dtype=np.float64),
                n_owned, np.asarray(global_rows, dtype=np.int64), di, dj, da, oi, oj, oa)
    return (di, dj, da), (oi, oj, oa)


@njit(cache=True)
def _split_rows(indptr, indices, data, n_owned, global_rows, di, dj, da, oi, oj, oa):
    p = q = 0
    di[0] = oi[0] = 0
    for i in range(indptr.shape[0] - 1):
        q0 = q
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            if j < n_owned:
                dj[p] = j
                da[p] = data[k]
                p += 1
            else:                              # by global id (a few ghost columns a row)
                _insert_sorted(oj, oa, q0, q, global_rows[j], data[k])
                q += 1
        di[i + 1] = p
        oi[i + 1] = q


def unused_options():
    """Names of options in PETSc's database that nothing has read (PETSc ``PetscOptionsLeftGet``),
    e.g. a misspelled ``-ppe_ksp_tpye``; ``None`` if the PETSc library cannot be queried."""
    import ctypes
    petsc()
    try:
        with open("/proc/self/maps") as f:
            paths = sorted({line.split()[-1] for line in f if "libpetsc" in line and ".so" in line})
        lib = ctypes.CDLL(paths[0])
        get, restore = lib.PetscOptionsLeftGet, lib.PetscOptionsLeftRestore
    except (OSError, IndexError, AttributeError):
        return None
    n = ctypes.c_int()
    names = ctypes.POINTER(ctypes.c_char_p)()
    values = ctypes.POINTER(ctypes.c_char_p)()
    if get(None, ctypes.byref(n), ctypes.byref(names), ctypes.byref(values)) != 0:
        return None
    out = [names[i].decode() for i in range(n.value)]
    restore(None, ctypes.byref(n), ctypes.byref(names), ctypes.byref(values))
    return out


class PressureSolver:
    """KSP for the PPE, created once and reused every step (METHOD.md §5.2).

    Parameters
    ----------
    defaults : flat PETSc options without prefix (the case's ``solver:`` block).
    comm : an mpi4py communicator or None (PETSc's COMM_WORLD).
    prefix : options prefix (``ppe_``; tests use their own to stay independent).
    """

    def __init__(self, defaults, comm=None, prefix=PREFIX):
        PETSc = petsc()
        set_default_options(defaults, prefix)
        self.comm = PETSc.COMM_WORLD if comm is None else comm
        self.ksp = PETSc.KSP().create(comm=self.comm)
        self.ksp.setOptionsPrefix(prefix)
        try:
            self._set_from_options()
        except PETSc.Error as exc:
            raise SolverOptionsError(
                f"solver: PETSc refused the options {_options_text(prefix)}: "
                f"{_petsc_message(exc, prefix)}") from None
        self._reasons = {getattr(PETSc.KSP.ConvergedReason, k): k
                         for k in dir(PETSc.KSP.ConvergedReason) if k.isupper()}
        self.iterations = 0
        self.residual = 0.0
        self.total_iterations = 0
        self.solves = 0
        self.rebuilds = 0              # solves that built the preconditioner
        self.retries = 0               # failed solves with a kept one, solved again with a new one
        self._since_rebuild = None     # solves since then (None: the next one builds it)
        self._built_iterations = 0

    def _set_from_options(self):
        """Options database -> KSP; the previous pressure is the initial guess, except for
        ``-ppe_ksp_type preonly`` (a direct solve, e.g. with ``-ppe_pc_type lu``), which PETSc
        refuses to start from a non-zero guess. Reads this module's own options (``REBUILD``)."""
        self.ksp.setInitialGuessNonzero(True)
        self.ksp.setFromOptions()
        if self.ksp.getType() == "preonly":
            self.ksp.setInitialGuessNonzero(False)
        self.rebuild_every = _own_option(self.ksp.getOptionsPrefix(), "pc_rebuild_every", int, 1)
        self.rebuild_growth = _own_option(self.ksp.getOptionsPrefix(), "pc_rebuild_growth",
                                          float, 0.0)
        self.initial_guess = _own_option(self.ksp.getOptionsPrefix(), "initial_guess", GUESSES,
                                         GUESSES[0])
        if self.ksp.getType() == "preonly":
            self.rebuild_every = 1       # no iterations to correct a kept factorization with

    def invalidate(self):
        """Make the next solve rebuild the preconditioner: its rows are other particles now
        (migration, a reorder), or a frame was written (a restart from it starts with a new
        one, and so does this run). The caller says so; a change of the local size is seen
        here."""
        self._since_rebuild = None

    def _reuse(self):
        """Keep the preconditioner of an earlier step for this solve (``-ppe_pc_rebuild_every``
        k > 1): not when k steps have passed since it was built, when the last solve took more
        than ``-ppe_pc_rebuild_growth`` times the iterations of the solve that built it, after
        :meth:`invalidate`, or on the first solve. A decision of the step count and iteration
        counts only, which are the same on every rank."""
        since = self._since_rebuild
        if since is None or since >= self.rebuild_every:
            return False
        grown = self.rebuild_growth > 0 and self.iterations > self.rebuild_growth * max(
            self._built_iterations, 1)
        return not grown

    @property
    def rtol(self):
        """The solve's relative tolerance (``-ppe_ksp_rtol``)."""
        return self.ksp.getTolerances()[0]

    @property
    def ksp_type(self):
        return self.ksp.getType()

    @property
    def pc_type(self):
        return self.ksp.getPC().getType()

    def solve_local(self, system, guess, halo, step=-1, time=float("nan")):
        """Solve one step's PPE given as local CSR rows (:class:`~sph2mpi.isph.pressure.PPESystem`,
        local column indices, sorted within each row: owned particles first, then ghosts). On
        one rank these are the matrix's own arrays; on several they are split into the block of
        the owned columns and the block of the ghost columns, numbered by the halo's global PPE
        rows (:func:`split_rows`), which PETSc takes without copying."""
        n = len(system.rhs)
        if halo.n_global == n:
            csr = tuple(np.ascontiguousarray(a, dtype=t) for a, t in (
                (system.indptr, _int()), (system.indices, _int()), (system.data, np.float64)))
        else:
            csr = split_rows(system.indptr, system.indices, system.data, n, halo.ppe_rows)
        return self._solve(csr, system.rhs, guess, halo.n_global, step, time)

    def solve(self, indptr, columns, data, rhs, guess, n_global=None, step=-1, time=float("nan")):
        """Solve ``A p = rhs`` for this rank's rows.

        Parameters
        ----------
        indptr, columns, data : local CSR rows of A (``columns`` are global row ids).
        rhs, guess : local right-hand side and initial guess (previous pressure).
        n_global : global number of rows (default: the local count, i.e. one rank).
        step, time : for the error message.

        Returns the local solution as a numpy array.
        """
        indptr, cols, data = sort_rows(indptr, columns, data)
        csr = (np.asarray(indptr, dtype=_int()), cols.astype(_int()), data)
        return self._solve(csr, rhs, guess, len(rhs) if n_global is None else n_global, step, time)

    def _solve(self, csr, rhs, guess, n_global, step, time):
        """:meth:`solve` for ``csr`` in the form ``createAIJWithArrays`` takes: ``(indptr,
        columns, data)`` with global columns, or the split blocks of :func:`split_rows`."""
        PETSc = petsc()
        n = len(rhs)
        N = int(n_global)
        with phase("assembly"):
            # MatCreateSeqAIJWithArrays / MatCreateMPIAIJWithSplitArrays wrap the arrays (no
            # copy: they are kept while the KSP holds the matrix, :meth:`_release`); ten times
            # faster than createAIJ(csr=...), which inserts row by row
            self._csr = csr
            A = PETSc.Mat().createAIJWithArrays(size=((n, N), (n, N)), csr=csr, comm=self.comm)
            A.assemble()
            b = A.createVecLeft()
            x = A.createVecRight()
            b.setArray(np.asarray(rhs, dtype=PETSc.ScalarType))
            x.setArray(np.asarray(guess, dtype=PETSc.ScalarType))
        try:
            # after a migration the local size changes, which PETSc accepts only after KSPReset;
            # the reset is collective, so the decision is global; setFromOptions restores what
            # the reset drops (viewers such as -ppe_ksp_view)
            if self._sizes_changed(n):
                self.ksp.reset()
                self._set_from_options()
                self.invalidate()
            self.ksp.setOperators(A)
            reuse = self._reuse()
            reason = self._solve_with(reuse, b, x, guess)
            if reason < 0 and reuse:
                # a kept preconditioner failed (the flow changed within its steps, as at an
                # impact): the same solve again with a new one before giving up
                self.retries += 1
                self.ksp.reset()
                self._set_from_options()
                self.ksp.setOperators(A)
                reason = self._solve_with(False, b, x, guess)
            self.residual = self.ksp.getResidualNorm()
            self.total_iterations += self.iterations
            self.solves += 1
            if reason < 0:
                raise PPEError(
                    f"pressure solve failed at step {step}, t = {time:.6g} s: KSP "
                    f"{self.ksp_type}/{self.pc_type} reason {self._reasons.get(reason, reason)} after "
                    f"{self.iterations} iterations, residual norm {self.residual:.3e} "
                    f"(|rhs| = {b.norm():.3e}); try -ppe_ksp_max_it, -ppe_ksp_type bcgs or a "
                    f"smaller time step")
            return x.getArray().copy()
        finally:
            self._release(n, N)
            A.destroy()
            b.destroy()
            x.destroy()

    def _release(self, n, N):
        """Give the KSP an empty matrix of the same sizes in place of the solved one, so that
        the arrays the solved one wrapped (the step's PPE rows, in the Laplacian's array) go with
        the step instead of living through the next step's build: the numpy arrays' peak in a
        step fell from 1.51 to 1.28 kB per particle at 122,418 particles (docs/performance.md,
        "A million particles"). A kept preconditioner holds
        its own copy of the matrix it was built from (hypre's), and the next solve sets its own
        matrix before anything reads one."""
        PETSc = petsc()
        it = _int()
        empty = (np.zeros(n + 1, dtype=it), np.zeros(0, dtype=it), np.zeros(0))
        self._csr = empty if n == N else (empty, tuple(a.copy() for a in empty))
        E = PETSc.Mat().createAIJWithArrays(size=((n, N), (n, N)), csr=self._csr, comm=self.comm)
        E.assemble()
        self.ksp.setOperators(E)
        E.destroy()

    def _solve_with(self, reuse, b, x, guess):
        """One KSP solve from ``guess``, keeping the preconditioner (``reuse``) or building a new
        one; returns the converged reason."""
        PETSc = petsc()
        x.setArray(np.asarray(guess, dtype=PETSc.ScalarType))
        self.ksp.getPC().setReusePreconditioner(reuse)
        with phase("KSP setup"):
            self.ksp.setUp()
        with phase("KSP solve"):
            self.ksp.solve(b, x)
        self.iterations = self.ksp.getIterationNumber()
        self.rebuilds += not reuse
        self._since_rebuild = self._since_rebuild + 1 if reuse else 1
        if not reuse:
            self._built_iterations = self.iterations
        return self.ksp.getConvergedReason()

    def _sizes_changed(self, n):
        changed = getattr(self, "_n_local", n) != n
        self._n_local = n
        comm = self.ksp.getComm().tompi4py()
        if comm.Get_size() > 1:
            from mpi4py import MPI
            changed = comm.allreduce(changed, op=MPI.LOR)
        return changed

    def destroy(self):
        self.ksp.destroy()


def _own_option(prefix, name, kind, default):
    """An option of this module in the PETSc database (``-ppe_pc_rebuild_every``, ...; read, so
    not reported as unused), as ``kind`` (``int``, ``float`` or a tuple of the allowed words);
    raises :class:`SolverOptionsError` naming it."""
    opts = petsc().Options(prefix)
    if not opts.hasName(name):
        return default
    text = opts.getString(name, "")
    if isinstance(kind, tuple):
        if text not in kind:
            raise SolverOptionsError(f"solver: -{prefix}{name} must be one of "
                                     f"{', '.join(kind)} (got {text!r})")
        return text
    try:
        value = kind(text)
    except ValueError:
        value = None
    if value is None or not value >= (1 if kind is int else 0):
        allowed = "an integer >= 1" if kind is int else "a number >= 0"
        raise SolverOptionsError(f"solver: -{prefix}{name} must be {allowed} (got {text!r})")
    return value


def claim_options(names):
    """Mark the options ``names`` (without dash) as the command line's: an earlier run's defaults
    of the same name no longer own them (:func:`set_default_options` leaves them alone)."""
    _SET_BY_DEFAULTS.difference_update(names)


def set_by_defaults():
    """Names of the options :func:`set_default_options` wrote (from the case), not the command line's."""
    return frozenset(_SET_BY_DEFAULTS)


def _options_text(prefix):
    """The option under ``prefix`` PETSc refused, and where it came from: the first whose removal lets
    a scratch KSP take the others (each is put back); all of them if there is no single one."""
    PETSc = petsc()
    opts = PETSc.Options()
    given = {k: v for k, v in sorted(opts.getAll().items()) if k.startswith(prefix)}
    for name, value in given.items():
        opts.delValue(name)
        ksp = PETSc.KSP().create(comm=PETSc.COMM_SELF)
        try:
            ksp.setOptionsPrefix(prefix)
            ksp.setFromOptions()
        except PETSc.Error:
            continue
        finally:
            ksp.destroy()
            opts.setValue(name, value)
        where = "the case's solver: block" if name in _SET_BY_DEFAULTS else "the command line"
        return f"-{name} {value}".rstrip() + f" (from {where})"
    return " ".join(f"-{k} {v}".rstrip() for k, v in given.items())


_PETSC_CODES = {55: "out of memory", 56: "no support for this operation", 60: "nonconforming sizes",
                62: "invalid argument (for example a value that is not a number)",
                63: "argument out of range (or a value that is not a number)", 73: "object in wrong state",
                86: "unknown type name"}


def _petsc_message(exc, prefix=PREFIX):
    """Say what PETSc refused: the unknown KSP/PC type if that is it, else the error class."""
    PETSc = petsc()
    opts = PETSc.Options().getAll()
    known = {"ksp_type": PETSc.KSP.Type, "pc_type": PETSc.PC.Type}
    for key, cls in known.items():
        value = opts.get(prefix + key)
        names = {v for k, v in vars(cls).items() if not k.startswith("_") and isinstance(v, str)}
        if value is not None and value not in names:
            return (f"-{prefix}{key} {value} is not a PETSc {key.split('_')[0].upper()} type "
                    f"(known: {', '.join(sorted(names))})")
    code = getattr(exc, "ierr", None)
    return f"PETSc error {code}: {_PETSC_CODES.get(code, 'see the PETSc manual')}"
