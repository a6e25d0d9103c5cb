"""The plate in a stream under large deflection with its in-plane displacements and rotations at
full order (3D, `fin.deflection: large`, `swim.structure: condensed`).

Why. The nonlinear reduced plate (`hyperreduced`) spans its stretch with a few modal derivatives.
A plate's bending into a shape with curvature in two directions stretches it, and the stretch
that keeps such a plate in equilibrium is a field no few vectors hold to the precision its
membrane stiffness asks (a strain error of 1e-6 carries bending-sized forces): on the 3D A-5L
under a uniform load the reduced basis, with every element summed, is 1.3 %, 3.1 % and 22 % too
stiff at tip deflections of 5, 10 and 25 % of the length, though the full solution's deflection
lies in its span to 6e-4. Here the plate keeps all its unknowns but w:

    u = (w on the basis W_w, every other dof),   W_w the reduced basis's w rows, orthonormal,

the w equations projected on W_w (Galerkin), the in-plane and rotation equations solved at every
dof. The water sees the plate through its points as in `curved3d` (the rows of all three
displacement components, sparse), and the lattice is the same.

The step. Unknowns (q_w, u_f, G): q_w the deflection's coordinates, u_f the other dofs, G the
rings' circulations; the equations are `curved3d`'s, with the plate's mass, damping, frame
fields and internal force at full order. Newton's iterations solve them with u_f eliminated:

    A = the plate's dynamic tangent (`curved3d.dynamic_matrix`, full order),
    Y = A_ff^-1 A_fw W_w,   S = W_w^T A_ww W_w - W_w^T A_wf Y,
    [S + the water's q-terms, the water's G-terms; the no-flux rows] [dq; dG] = -[r_w - A_wf z; r_G],
    z = -A_ff^-1 r_f,   du_f = z - Y dq,

the water's terms those of `curved3d._jacobian` on W_w's rows (their dependence on u_f left out:
the in-plane dofs move the lattice's points along the plate). The factors are kept from
iteration to iteration and step to step while the iterations contract (a change under
REFRESH_ABOVE and under CONTRACTION of the last); a change over CAP times the last is cut to it
(a plate near a fold of its tangent otherwise leaves Newton's reach). Converged when the
relative change of (u, G) is under `curved3d.TOLERANCE`.

What it costs: a factorisation of A_ff (the plate's in-plane and rotation dofs) and len(W_w)
back-substitutions per refresh; the shipped 3D A-4L swims in about 5 times the reduced plate's
time. At a tenth of the seed kick it is within 0.13 % of the linear lattice in thrust (A-4L on
the tests' coarse plate).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lu_factor, lu_solve

from ..fem import ordering
from .curved import extrapolate
from .curved3d import MAX_ITERATIONS, TOLERANCE, DeformedStream3D, dynamic_matrix

W = 2                      # a plate node's dofs (u_x, u_z, w, beta_x, beta_z): w's place
SHAPES = 1e-8              # the reduced basis's w rows kept down to this of their largest singular value
REFRESH_ABOVE = 1e-2       # an iteration's relative change above this refreshes the factors ...
CONTRACTION = 0.5          # ... and one above this times the last
CAP = 2.0                  # an iteration's change is held to this times the last
RELAX = 3                  # iterations on the in-plane and rotation dofs alone relax the predictor's stretch


class CondensedStructure3D:
    """The plate at full order but for its deflection, on the basis `V`'s w rows, as the deformed
    lattice sees it: large (the plate's `LargePlate`), M, C, MJ, M_xy (sparse, free dofs), F (n, 4)
    the frame's load fields; srows {"corners", "colloc", "centroid", "seg"}: the points' (u_x, u_y,
    u_z) rows (three sparse (k, n)); rows: the same on W_w, (3, k, m) (the Jacobian's water
    terms); tip (2, n)."""

    def __init__(self, sys_, lattice, V: np.ndarray, case):
        self.large = sys_.large()
        self.n = sys_.n_u
        self.M = sys_.M.tocsr()
        self.C = case.dynamic.rayleigh(self.M, sys_.K.tocsr())
        Mxy, MJ = sys_.frame_masses()
        self.MJ, self.Mxy = (0.5 * (MJ - MJ.T)).tocsr(), (0.5 * (Mxy + Mxy.T)).tocsr()   # as the reduced plate's
        self.F = np.asarray(sys_.fs_basis).T
        kind = self.large.free % 5
        self.fine = np.flatnonzero(kind != W)
        w = np.flatnonzero(kind == W)
        U, s, _ = np.linalg.svd(V[w], full_matrices=False)
        self.Vw = np.zeros((self.n, int((s > SHAPES * s[0]).sum())))
        self.Vw[w] = U[:, s > SHAPES * s[0]]
        where = np.full(self.n, -1)
        where[self.fine] = np.arange(len(self.fine))
        o = where[sys_.order("u")]
        self.order_f = o[o >= 0]                             # the system's ordering on the fine dofs
        pts = {"corners": lattice.rings.reshape(-1, 2), "colloc": lattice.collocation.reshape(-1, 2),
               "centroid": lattice.centroid.reshape(-1, 2)}
        self.srows = {k: [r.tocsr() for r in sys_.surface_rows(p)] for k, p in pts.items()}
        self.rows = {k: np.stack([r @ self.Vw for r in v]) for k, v in self.srows.items()}
        self.W_k, self.W_c = self.rows["colloc"][1], self.rows["centroid"][1]
        ix, iy = sys_.tip_dofs()
        self.tip = sp.csr_matrix((np.ones(2), ([0, 1], [ix, iy])), shape=(2, self.n))
        self.reduced = tuple(self.Vw.T @ (A @ self.Vw) if A is not None else None
                             for A in (self.M, self.C, self.MJ, self.Mxy))

    @property
    def size(self) -> int:
        return self.n

    @property
    def shapes(self) -> int:
        return self.Vw.shape[1]


class CondensedStream3D(DeformedStream3D):
    """`DeformedStream3D` with the plate of a `CondensedStructure3D`."""

    def __post_init__(self):
        super().__post_init__()
        st = self.structure
        Ws = sp.csr_matrix(self.Wseg)
        st.srows["seg"] = [(Ws @ r).tocsr() for r in st.srows["corners"]]
        self.factors = None
        self.refreshes = 0

    def points(self, q, where):
        return self.base[where] + np.column_stack([r @ q for r in self.structure.srows[where]])

    def moved(self, where, qd):
        return np.column_stack([r @ qd for r in self.structure.srows[where]])

    def onto(self, where, F):
        R = self.structure.srows[where]
        return R[0].T @ F[:, 0] + R[1].T @ F[:, 1] + R[2].T @ F[:, 2]

    def internal(self, q, jacobian, held):
        return self.structure.large.force_free(q), None

    def predict(self) -> np.ndarray:
        return extrapolate(self.q_hist, self.q[-1])

    def _factors(self, x: np.ndarray, ctx: dict, out: dict):
        """The iteration's factors at x: A_ff's, Y, W_w^T A_wf and the coarse Jacobian's."""
        st, n = self.structure, self.m
        f, V = st.fine, st.Vw
        Kt = st.large.tangent_free(x[:n])
        A = dynamic_matrix(ctx, st.M, st.C, st.MJ, st.Mxy, Kt).tocsr()
        Af = A[f]
        lu = ordering.LU(Af[:, f], st.order_f, scaled=True)
        Y = lu.solve(np.asarray(Af @ V))
        Awf = np.asarray((A[:, f].T @ V).T)
        Ks = dynamic_matrix(ctx, *st.reduced, V.T @ (Kt @ V)) - Awf @ Y
        self.refreshes += 1
        return lu, Y, Awf, lu_factor(self._jacobian(ctx, out, Ks))

    def step(self) -> dict:
        st = self.structure
        self._advance_wake()
        ctx, x = self._begin()
        n, f, V = self.m, st.fine, st.Vw
        m = V.shape[1]
        res, out = self._state(x, ctx)
        if self.factors is not None:             # the predictor's stretch relaxed on the last factors
            for _ in range(RELAX):
                x[f] -= self.factors[0].solve(res[:n][f])
                res, out = self._state(x, ctx)
        factors = self.factors or self._factors(x, ctx, out)
        last = np.inf
        for it in range(1, MAX_ITERATIONS + 1):
            lu, Y, Awf, coarse = factors
            rs = res[:n]
            z = -lu.solve(rs[f])
            d = lu_solve(coarse, np.concatenate([-(V.T @ rs) - Awf @ z, -res[n:]]))
            du = V @ d[:m]
            du[f] += z - Y @ d[:m]
            dx = np.concatenate([du, d[m:]])
            change = self._change(x, dx)
            if it > 1 and change > CAP * last:
                dx *= CAP * last / change
                change = self._change(x, dx)
            x = x + dx
            res, out = self._state(x, ctx)
            if change <= TOLERANCE or it == MAX_ITERATIONS:
                break
            if change > REFRESH_ABOVE or (it > 1 and change > CONTRACTION * last):
                factors = self._factors(x, ctx, out)
            last = change
        self.factors = factors
        self.iterations.append(it)
        return self._accept(x, ctx, out)
