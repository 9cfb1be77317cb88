"""The two discretisations of METHOD.md §2.6 (seed Table 1), combined with the transform.

===============  =========================================  ==================  ================
scheme           Laplacian (viscosity and PPE)              pressure gradient   divergence
===============  =========================================  ==================  ================
``proposed``     eq. 10 for d/dz_hat + SPH(2) (11)          first order (10)    first order (10)
``conventional`` eq. 10 for d/dz_hat + Espanol-Revenga (22) sum form (8)        first order (10)
===============  =========================================  ==================  ================

The choice changes only which operators are built. All of them are analysis-space matrices
(:mod:`sph2mpi.core.operators`) turned into real-space ones with the transform (METHOD.md §3):

* Laplacian row weights ``K_ij = t_i . c_ij + c0_i V_j (L grad w_ij)_z`` with
  ``t_i = [1, alpha_i^2 + s_i^2, 2 s_i]`` acting on ``[phi_XX, phi_ZZ, phi_XZ]`` (eqs. 19-21;
  METHOD.md writes the mixed weight ``s`` against ``2 phi_XZ``, the same thing);
* gradient ``(G_X + s G_Z, alpha G_Z)`` (eq. 18); divergence ``u_X + s u_Z + alpha w_Z`` (§3.3).

With real moments (``Stencil.real_moments``, case key ``moments: real``) eq. 10 and SPH(2) take
their Taylor moments from the real displacements mapped by the transform linearised at each row,
``d_ij = (x_ij, s_i x_ij + alpha_i z_ij)``: they are exact for real-space polynomials, and the
chain rule above holds with ``c0 = 0`` (the curvature of the map is already in ``d_ij``). Rows
whose second derivatives fell back to Espanol-Revenga (analysis space) keep ``c0``. For constant
alpha and beta = 0 (ellipsoidal particles) the two choices are the same operator.
"""

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
from numba import njit

from sph2mpi.core import operators as op
from sph2mpi.core.neighbours import build_neighbors
from sph2mpi.core.operator_rows import chain_weights

SCHEMES = ("proposed", "conventional")
#: where the Taylor moments of the corrected operators are taken (analysis or real positions)
MOMENTS = ("analysis", "real")


def analysis_positions(P, transform):
    """Analysis positions ``(x, alpha z + beta)`` of all rows (METHOD.md eq. 16)."""
    x, z = P.x[:, 0], P.x[:, 1]
    return np.column_stack((x, transform.to_analysis(x, z)))


def stencil(P, transform, kernel, h, moments="analysis", search=None):
    """The step's stencil (METHOD.md §4.2): neighbours within the support in analysis space, and,
    with ``moments: real``, the Taylor moments of the corrected operators taken from the real
    positions mapped by the transform at each row (:class:`~sph2mpi.core.operators.Stencil`).
    ``search``: a :class:`~sph2mpi.core.neighbours.VerletSearch` of the support radius that
    keeps its candidates from call to call (the same list, found faster); None: a new search."""
    n = P.n_owned
    pos_hat = analysis_positions(P, transform)
    nl = (build_neighbors(pos_hat, kernel.support_radius(h), n_owned=n) if search is None
          else search.find(pos_hat, P.gid, n))
    if moments != "real":
        return op.Stencil(nl, pos_hat, P.vol, kernel, h)
    xo, zo = P.x[:n, 0], P.x[:n, 1]
    factors = np.column_stack((np.broadcast_to(transform.s(xo, zo), (n,)),
                               np.broadcast_to(transform.alpha(xo), (n,))))
    return op.Stencil(nl, pos_hat, P.vol, kernel, h, moment_pos=P.x, moment_map=factors)


@dataclass(frozen=True, eq=False)
class StepOperators:
    """Real-space operators of one step (rows = owned particles, columns = owned + ghosts).

    ``lap``: Laplacian matrix K (:meth:`~sph2mpi.isph.step.ISPH.step` writes the PPE rows into
    it once the predictor has used it); ``gx, gz``: pressure-gradient matrices (scheme-dependent);
    ``dx, dz``: first-order real derivative matrices used for the divergence; ``interp``: the
    0th-order interpolation ``V_j w_ij`` (Shepard weights, XSPH); ``grad1``/``hessian``: which
    rows of the analysis operators fell back (their weights are dropped once the real-space
    ones are made: 1 kB per particle); ``s``, ``alpha``: per-row transform factors.
    """

    lap: sp.csr_matrix          # None after the pressure phase (:meth:`without_laplacian`)
    gx: sp.csr_matrix
    gz: sp.csr_matrix
    dx: sp.csr_matrix
    dz: sp.csr_matrix
    interp: sp.csr_matrix
    grad1: op.FallbackReport
    hessian: op.FallbackReport
    s: np.ndarray
    alpha: np.ndarray

    def without_laplacian(self):
        """These operators less ``lap``, for the phases after the pressure solve: its array holds
        the PPE's rows by then, and dropping it takes one array of the pattern's size off the
        later phases (the step's numpy peak at 945,218 particles: 1.48 -> 1.39 kB per particle,
        docs/performance.md, "A million particles")."""
        return replace(self, lap=None)

    def divergence(self, v):
        """Real velocity divergence ``du/dx + dw/dz`` (first order, METHOD.md §5 step 7)."""
        return self.dx @ v[:, 0] + self.dz @ v[:, 1]

    def real_gradient(self, f):
        """``(n_owned, 2)`` first-order real gradient ``(df/dx, df/dz)`` of a field (eq. 10, 18)."""
        return np.column_stack((self.dx @ f, self.dz @ f))

    def pressure_gradient(self, p):
        """``(n_owned, 2)`` real pressure gradient with the scheme's operator (§5 step 9)."""
        return np.column_stack((self.gx @ p, self.gz @ p))


def build(scheme, st, transform, x, z, splash=None):
    """Build the step's operators for ``scheme`` (METHOD.md §2.6, §3.2-3.3).

    Parameters
    ----------
    scheme : ``"proposed"`` or ``"conventional"``.
    st : analysis-space :class:`~sph2mpi.core.operators.Stencil`.
    transform : the vertical transform.
    x, z : real coordinates of the owned rows (for ``s``, ``c0``, ``alpha``).
    splash : optional bool mask of owned rows that must not use corrected operators
        (``L = I``, no SPH(2); METHOD.md §6.2).
    """
    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme!r}; known schemes: {', '.join(SCHEMES)}")
    alpha = transform.alpha(x)
    s = np.broadcast_to(transform.s(x, z), alpha.shape)
    c0 = np.broadcast_to(transform.c0(x, z), alpha.shape)
    if scheme == "proposed":              # the chain rule inside the row builder
        r = op.proposed_real(st, alpha, s, c0, force_fallback=splash)
        return StepOperators(r.lap, r.dx, r.dz, r.dx, r.dz, r.interp, r.grad1, r.hessian, s,
                             alpha)
    g1 = op.gradient1(st, force_fallback=splash)
    hess = op.espanol_revenga(st)
    press = op.sum_gradient(st)
    interp = op.interpolation(st, include_self=False)
    # in place: the analysis weights are not needed after this (the peak memory of the build)
    lap, dx, dz = hess.xx.data, g1.x.data, g1.z.data
    chain_rule(st.nl.indptr, hess.xx.data, hess.zz.data, hess.xz.data, g1.x.data, g1.z.data,
               _row_values(alpha), _row_values(s), _row_values(c0), lap, dx, dz)
    lap, dx, dz = st.csr(lap), st.csr(dx), st.csr(dz)
    g1, hess = op.FallbackReport(g1.fallback), op.FallbackReport(hess.fallback)
    row = st.nl.rows
    gx = st.csr(press.x.data + s[row] * press.z.data)
    gz = st.csr(alpha[row] * press.z.data)
    return StepOperators(lap, gx, gz, dx, dz, interp, g1, hess, s, alpha)


def _row_values(a):
    return np.ascontiguousarray(a, dtype=float)


@njit(cache=True)
def chain_rule(indptr, hxx, hzz, hxz, g1x, g1z, alpha, s, c0, lap, dx, dz):
    """Real-space weights from the analysis ones, row by row (eqs. 18-21, module docstring):
    ``lap = xx + (alpha^2 + s^2) zz + 2 s xz + c0 g1z``, ``dx = g1x + s g1z``, ``dz = alpha g1z``
    (one pass, no temporaries; tests/test_transformed_operators.py checks it against the numpy
    expressions). The outputs may be the arrays of ``hxx``, ``g1x``, ``g1z``: every entry is read
    before it is written."""
    for i in range(indptr.shape[0] - 1):
        a, si, ci = alpha[i], s[i], c0[i]
        t = a * a + si * si
        for p in range(indptr[i], indptr[i + 1]):
            lap[p], dx[p], dz[p] = chain_weights(hxx[p], hzz[p], hxz[p], g1x[p], g1z[p], a, t,
                                                 si, ci)
