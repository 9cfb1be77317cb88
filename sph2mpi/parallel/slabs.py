"""Slab decomposition along x over MPI ranks (the only module importing mpi4py).

One :class:`SlabDecomposition` owns the communicator and is handed to whoever needs it; nothing
else mentions ``COMM_WORLD``. With one rank every call is trivial, so the serial path is this same
code (:meth:`SlabDecomposition.serial` and :meth:`Halo.serial` need no MPI at all).

* Rank r owns the particles with ``edges[r] <= x < edges[r + 1]`` (``edges[0] = -inf``,
  ``edges[-1] = +inf``, so the dummy columns outside the side walls belong to the end ranks).
* :meth:`migrate` sends particles whose owner changed (after a step, or after the edges moved) with
  one ``Alltoallv`` of packed float64 rows; :meth:`halo` appends, after the owned rows, the
  particles within the ghost width of each edge received from the neighbour ranks (``Sendrecv`` on
  numpy buffers), and returns a :class:`Halo` whose :meth:`Halo.refresh` updates any per-particle
  array on the ghost rows from their owners (pressures after the PPE, velocities, flags).
* PPE rows are numbered contiguously per rank (exclusive scan of the owned counts).
* :meth:`balance` moves the edges so every rank owns about the same number of fluid particles.
* :meth:`gather` collects per-particle fields on rank 0 sorted by global id (output files are
  identical for any rank count).
"""

import numpy as np

from sph2mpi.parallel.profiling import phase

# packed particle row: x, z, u, w, p, vol, kind, gid (gid < 2**53 is exact in float64), p_rate
_NCOL = 9


def _mpi():
    from mpi4py import MPI
    return MPI


def world_rank():
    """This process's rank in the world communicator (for the command line's messages)."""
    return _mpi().COMM_WORLD.Get_rank()


def world_size():
    return _mpi().COMM_WORLD.Get_size()


def abort(code):
    """Stop every rank (an unexpected error on one rank must not leave the others waiting)."""
    _mpi().COMM_WORLD.Abort(code)


class SlabDecomposition:
    """Slabs along x for ``comm`` (default: MPI's world communicator).

    Parameters
    ----------
    comm : mpi4py communicator or None.
    x_min, x_max : the side walls (slab edges stay inside).
    ghost_width : the widest stencil (analysis-space support radius); slabs narrower than twice
        this plus ``margin`` are refused.
    margin : how far an owned particle may stray past its slab before :meth:`migrate` moves the
        strays (the ghost layer widens by as much): ownership then changes every few steps, not
        every step, and the PPE keeps its preconditioner in between.
    """

    def __init__(self, comm=None, x_min=0.0, x_max=1.0, ghost_width=0.0, margin=0.0):
        self.comm = _mpi().COMM_WORLD if comm is None else comm
        self.rank = self.comm.Get_rank()
        self.size = self.comm.Get_size()
        self.x_min, self.x_max = float(x_min), float(x_max)
        self.margin = float(margin)
        self.ghost_width = float(ghost_width) + self.margin
        self.min_width = 2.0 * self.ghost_width
        if self.size > 1 and (self.x_max - self.x_min) / self.size < self.min_width:
            most = max(int((self.x_max - self.x_min) // self.min_width), 1)
            raise ValueError(
                f"{self.size} ranks give slabs {(self.x_max - self.x_min) / self.size:.4g} m wide, "
                f"narrower than two ghost widths ({self.min_width:.4g} m); this case supports at "
                f"most mpirun -n {most}")
        inner = np.linspace(self.x_min, self.x_max, self.size + 1)[1:-1]
        self.edges = np.concatenate(([-np.inf], inner, [np.inf]))

    @classmethod
    def serial(cls, x_min=0.0, x_max=1.0, ghost_width=0.0, margin=0.0):
        """One rank without MPI: the same code path, every exchange trivial (mpi4py not needed)."""
        return cls(_OneProcess(), x_min, x_max, ghost_width, margin)

    # ------------------------------------------------------------------------------------------
    @property
    def is_root(self):
        return self.rank == 0

    @property
    def left(self):
        return self.rank - 1 if self.rank > 0 else _mpi().PROC_NULL

    @property
    def right(self):
        return self.rank + 1 if self.rank < self.size - 1 else _mpi().PROC_NULL

    def owner(self, x):
        """Rank owning each x (collective-free)."""
        return np.searchsorted(self.edges[1:-1], x, side="right")

    def mine(self, x):
        """Bool mask of the x this rank owns."""
        return (x >= self.edges[self.rank]) & (x < self.edges[self.rank + 1])

    # reductions (collective) --------------------------------------------------------------------
    def min(self, v):
        return self.comm.allreduce(v, op=_mpi().MIN) if self.size > 1 else v

    def max(self, v):
        return self.comm.allreduce(v, op=_mpi().MAX) if self.size > 1 else v

    def sum(self, v):
        return self.comm.allreduce(v, op=_mpi().SUM) if self.size > 1 else v

    def exscan(self, n):
        """Sum of ``n`` over the lower ranks (0 on rank 0)."""
        if self.size == 1:
            return 0
        out = self.comm.exscan(int(n))
        return 0 if out is None else int(out)

    def all_sorted(self, values):
        """Collective: the int64 ``values`` of every rank, concatenated and sorted (a few per
        rank: the parents of a refinement pass's splits)."""
        values = np.asarray(values, dtype=np.int64)
        if self.size > 1:
            values = np.concatenate(self.comm.allgather(values))
        return np.sort(values, kind="stable")

    def first_error(self, message):
        """Collective: the message of the lowest rank that has one (``None`` if none has)."""
        if self.size == 1:
            return message
        msgs = self.comm.allgather(message)
        for r, m in enumerate(msgs):
            if m is not None:
                return m if r == self.rank else f"[rank {r}] {m}"
        return None

    # edges -----------------------------------------------------------------------------------
    def set_edges_by_weight(self, x, weight):
        """Put the inner edges at the weighted quantiles of ``x`` (identical on every rank; ``x``
        sorted, ``weight`` per entry), snapped to the given x values, keeping every slab at least
        two ghost widths wide. Returns the new edges."""
        if self.size == 1:
            return self.edges
        cum = np.cumsum(weight, dtype=float)
        total = cum[-1]
        inner = []
        lo = self.x_min
        for r in range(1, self.size):
            k = int(np.searchsorted(cum, total * r / self.size))
            e = float(x[min(k, len(x) - 1)])
            hi_limit = self.x_max - (self.size - r) * self.min_width
            e = min(max(e, lo + self.min_width), hi_limit)
            inner.append(e)
            lo = e
        self.edges = np.concatenate(([-np.inf], inner, [np.inf]))
        return self.edges

    def balance(self, P, fluid_kind=0, bin_width=None):
        """Move the edges so every rank owns about the same number of fluid particles, then
        migrate (collective). Returns the migrated particles."""
        if self.size == 1:
            return P
        bw = bin_width or self.ghost_width / 3.0
        nb = max(int(np.ceil((self.x_max - self.x_min) / bw)), 1)
        f = P.kind[:P.n_owned] == fluid_kind
        xs = np.clip(P.x[:P.n_owned][f, 0], self.x_min, self.x_max)
        hist = np.bincount(np.minimum(((xs - self.x_min) / bw).astype(np.int64), nb - 1),
                           minlength=nb).astype(np.float64)
        self.comm.Allreduce(_mpi().IN_PLACE, hist, op=_mpi().SUM)
        centres = self.x_min + (np.arange(nb) + 1.0) * bw        # right edge of each bin
        self.set_edges_by_weight(centres, hist)
        return self.migrate(P, everyone=True)

    def imbalance(self, n_fluid):
        """``max / mean - 1`` of the owned fluid counts (collective)."""
        if self.size == 1:
            return 0.0
        counts = self.comm.allgather(int(n_fluid))
        mean = sum(counts) / len(counts)
        return max(counts) / mean - 1.0 if mean > 0 else 0.0

    # particles -------------------------------------------------------------------------------
    def migrate(self, P, everyone=False):
        """Send the owned particles outside this rank's slab to the ranks owning their x
        (collective ``Alltoallv``), once one of them, on any rank, is more than ``margin`` past
        its slab, or at once with ``everyone`` (after the edges moved). Returns the owned
        particles: ``P`` itself (without ghost rows) when nothing moved; otherwise those that
        stayed, in their order, then those that arrived, by global id (deterministic)."""
        P = P.subset(np.arange(P.n_owned)) if P.n_owned < P.n else P
        if self.size == 1:
            return P
        with phase("exchange"):
            return self._migrate(P, everyone)

    def _migrate(self, P, everyone):
        MPI = _mpi()
        x = P.x[:, 0]
        if not everyone:
            lo, hi = self.edges[self.rank], self.edges[self.rank + 1]
            far = bool(np.any((x < lo - self.margin) | (x >= hi + self.margin)))
            if not self.comm.allreduce(far, op=MPI.LOR):
                return P
        from sph2mpi.core.particles import Particles
        dest = self.owner(x)
        leave = np.flatnonzero(dest != self.rank)      # only these travel (a few per step)
        leave = leave[np.argsort(dest[leave], kind="stable")]
        send = _pack(P, leave)
        scount = np.bincount(dest[leave], minlength=self.size).astype(np.int64)
        rcount = np.empty(self.size, dtype=np.int64)
        self.comm.Alltoall(scount, rcount)
        recv = np.empty((int(rcount.sum()), _NCOL))
        sc, rc = scount * _NCOL, rcount * _NCOL
        self.comm.Alltoallv([send, (sc, _displ(sc)), MPI.DOUBLE],
                            [recv, (rc, _displ(rc)), MPI.DOUBLE])
        came = _unpack(recv)
        stay = P.subset(np.flatnonzero(dest == self.rank))
        if not len(came.gid):
            return stay
        return Particles.concatenate([stay, came.subset(np.argsort(came.gid, kind="stable"))])

    def halo(self, P):
        """Owned particles + ghosts within the ghost width of each edge (collective).

        Returns ``(particles_with_ghosts, Halo)``."""
        n = P.n_owned
        if self.size == 1:
            return P, Halo(self, n, n, [], [], 0, n)
        with phase("exchange"):
            return self._halo(P)

    def _halo(self, P):
        from sph2mpi.core.particles import Particles
        n = P.n_owned
        x = P.x[:n, 0]
        lo, hi = self.edges[self.rank], self.edges[self.rank + 1]
        to_left = np.flatnonzero(x < lo + self.ghost_width) if self.rank > 0 else np.zeros(0, int)
        to_right = np.flatnonzero(x >= hi - self.ghost_width) if self.rank < self.size - 1 \
            else np.zeros(0, int)
        parts, recv_counts = [], []
        for idx, nb_send, nb_recv in ((to_left, self.left, self.right),
                                      (to_right, self.right, self.left)):
            cnt = np.array([len(idx)], dtype=np.int64)
            rcnt = np.zeros(1, dtype=np.int64)
            self.comm.Sendrecv(cnt, dest=nb_send, recvbuf=rcnt, source=nb_recv)
            buf = np.empty((int(rcnt[0]), _NCOL))
            self.comm.Sendrecv(_pack(P, idx), dest=nb_send, recvbuf=buf, source=nb_recv)
            parts.append(buf)
            recv_counts.append(int(rcnt[0]))
        # received order: first from the right neighbour (its to_left), then from the left
        owned = P if P.n == n else P.subset(np.arange(n))
        G = owned if not sum(recv_counts) else Particles.concatenate(
            [owned, _unpack(np.vstack(parts))])
        if G is P:
            G = P.subset(np.arange(n))              # (the caller's P is not the ghosted set)
        G.n_owned = n
        offset = self.exscan(n)
        n_global = self.sum(n)
        return G, Halo(self, n, G.n, [to_left, to_right], recv_counts, offset, n_global)

    def gather(self, fields, gid):
        """Per-particle arrays of the owned rows gathered on rank 0, sorted by global id
        (``None`` on the other ranks)."""
        if self.size == 1:
            order = np.argsort(gid, kind="stable")
            return {k: np.asarray(v)[order] for k, v in fields.items()}
        parts = self.comm.gather((gid, fields), root=0)
        if not self.is_root:
            return None
        g = np.concatenate([p[0] for p in parts])
        order = np.argsort(g, kind="stable")
        return {k: np.concatenate([p[1][k] for p in parts])[order] for k in fields}


class Halo:
    """The ghost layer of one step: which owned rows went to which neighbour, how many ghost rows
    came from each, and the global PPE row of every local particle."""

    @classmethod
    def serial(cls, n):
        """The halo of ``n`` particles on one rank without ghosts (no MPI)."""
        return cls(SlabDecomposition.serial(), n, n, [], [], 0, n)

    def __init__(self, dec, n_owned, n_total, send, recv_counts, offset=0, n_global=None):
        self.dec = dec
        self.n_owned = n_owned
        self.n_total = n_total
        self.send = send                       # [to_left, to_right] owned indices
        self.recv = recv_counts                # [from right, from left] counts (ghost order)
        self.offset = offset
        self.n_global = n_owned if n_global is None else n_global
        rows = np.empty(n_total, dtype=np.int64)
        rows[:n_owned] = offset + np.arange(n_owned)
        self.ppe_rows = self.refresh(rows)

    def min(self, v):
        return self.dec.min(v)

    def max(self, v):
        return self.dec.max(v)

    def sum(self, v):
        return self.dec.sum(v)

    def first_error(self, message):
        return self.dec.first_error(message)

    def refresh(self, arr):
        """Overwrite the ghost rows of ``arr`` (first axis = local particles) with their owners'
        values; returns ``arr`` (collective)."""
        if self.dec.size == 1 or not self.send:
            return arr
        with phase("exchange"):
            return self._refresh(arr)

    def _refresh(self, arr):
        dec = self.dec
        a = np.asarray(arr)
        start = self.n_owned
        # first block of ghosts came from the right neighbour (its to_left), then from the left
        for idx, cnt, dest, src in ((self.send[0], self.recv[0], dec.left, dec.right),
                                    (self.send[1], self.recv[1], dec.right, dec.left)):
            sendbuf = np.ascontiguousarray(a[:self.n_owned][idx])
            recvbuf = np.empty((cnt,) + a.shape[1:], dtype=a.dtype)
            dec.comm.Sendrecv(sendbuf, dest=dest, recvbuf=recvbuf, source=src)
            a[start:start + cnt] = recvbuf
            start += cnt
        return a


class _OneProcess:
    """The communicator of a run without MPI: rank 0 of 1."""

    def Get_rank(self):
        return 0

    def Get_size(self):
        return 1


def _displ(counts):
    return np.concatenate(([0], np.cumsum(counts)[:-1])).astype(np.int64)


def _pack(P, rows):
    """The given rows of ``P`` as one ``(len(rows), _NCOL)`` array of doubles, for a message."""
    out = np.empty((len(rows), _NCOL))
    out[:, 0:2] = P.x[rows]
    out[:, 2:4] = P.v[rows]
    out[:, 4] = P.p[rows]
    out[:, 5] = P.vol[rows]
    out[:, 6] = P.kind[rows]
    out[:, 7] = P.gid[rows]
    out[:, 8] = P.p_rate[rows]
    return out


def _unpack(a):
    from sph2mpi.core.particles import Particles
    return Particles(a[:, 0:2].copy(), a[:, 2:4].copy(), a[:, 4].copy(),
                     a[:, 6].astype(np.int8), a[:, 7].astype(np.int64), a[:, 5].copy(),
                     p_rate=a[:, 8].copy())
