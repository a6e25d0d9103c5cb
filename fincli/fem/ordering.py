"""Fill-reducing orderings and the sparse LU that uses them.

The matrices fincli factorises (K, H, the shifted fin-water pencil, the time-step matrix)
have symmetric patterns on one mesh. One nested-dissection ordering of the mesh's node graph
(METIS, through pymetis) serves them all: a matrix on a subset of the dofs uses the same
ordering restricted to its dofs. SuperLU then factorises the permuted matrix in its natural
order, in symmetric mode (diagonal pivots preferred, threshold 0.01).

The node graph comes from the assembly patterns (`System.node_graph`). On the default 5-ply
case METIS takes 0.34 s and the coupled LU falls from 0.73 s (SuperLU's own minimum degree
on A^T + A) to 0.37 s; on a mesh 4x finer 1.6 s and 5.6 s -> 2.2 s (bench/RESULTS.md).
Without an ordering `factorize` falls back to that minimum degree.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

PIVOT_THRESHOLD = 0.01
INTERRUPTIBLE_FROM = 200_000    # nonzeros from which a factorisation runs where Ctrl-C can stop it
_running = set()                # the worker threads of `interruptible` still factorising


def nested_dissection(graph: sp.spmatrix, node_of_dof: np.ndarray) -> np.ndarray:
    """A dof permutation from the nested dissection (METIS) of the node graph.

    graph: node adjacency (its diagonal and values are ignored, `System.graph` is the mesh's);
    node_of_dof: the node of each dof (dofs of one node stay together, in their
    order).
    """
    import pymetis

    G = sp.csr_matrix(graph, copy=True)
    G.setdiag(0)
    G.eliminate_zeros()
    n_nodes = G.shape[0]
    adjacency = pymetis.CSRAdjacency(G.indptr.astype(np.int64), G.indices.astype(np.int64))
    node_perm, _ = pymetis.nested_dissection(adjacency=adjacency, options=pymetis.Options(seed=1))
    rank = np.empty(n_nodes, np.int64)
    rank[np.asarray(node_perm)] = np.arange(n_nodes)
    return np.argsort(rank[node_of_dof], kind="stable")


def restrict(perm: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """The part of a permutation of [0, n) on the dofs [lo, hi), renumbered from 0."""
    sel = perm[(perm >= lo) & (perm < hi)]
    return sel - lo


def symmetric_permute(A: sp.spmatrix, perm: np.ndarray) -> sp.csc_matrix:
    """P A P^T as CSC, by a row gather and a column renumbering (no fancy column slicing)."""
    iperm = np.empty_like(perm)
    iperm[perm] = np.arange(len(perm))
    B = A.tocsr()[perm]
    B = sp.csr_matrix((B.data, iperm[B.indices], B.indptr), shape=B.shape)
    return B.tocsc()


def interruptible(fn):
    """fn() in a worker thread, the main thread waiting in steps of 50 ms: SuperLU lets go of the
    interpreter while it factorises, so Ctrl-C (KeyboardInterrupt, in the main thread) stops the
    command within those steps rather than when a factorisation of a fine 3D pool returns (the
    worker, a daemon, ends with the process). fn's own exception is raised here."""
    import signal
    import threading

    box = {}

    def work():
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})   # the main thread's
        try:
            box["out"] = fn()
        except BaseException as e:        # handed to the caller
            box["error"] = e
        finally:
            _running.discard(t)

    t = threading.Thread(target=work, name="factorise", daemon=True)
    _running.add(t)
    t.start()
    while t.is_alive():
        t.join(0.05)
    if "error" in box:
        raise box["error"]
    return box["out"]


def factorising() -> bool:
    """A factorisation of `interruptible` still running (its thread's is_alive cannot tell: a join
    that Ctrl-C interrupts leaves it False)."""
    return bool(_running)


class LU:
    """SuperLU factors of A, with the ordering applied on the way in and out of `solve`.

    scaled: factorise S A S, S = diag(|A_ii|)^-1/2, instead of A. Where the unknowns differ in
    kind (a plate's in-plane displacements and its rotations: diagonal entries 1e7 apart), the
    threshold pivoting of SuperLU otherwise leaves the diagonal and undoes the ordering (the 3D
    A-5L plate at 10 mm: fill 19 M and 1.7 s unscaled, 5.5 M and 0.32 s scaled)."""

    def __init__(self, A: sp.spmatrix, perm: np.ndarray | None = None, scaled: bool = False):
        self.perm = perm
        self.scale = None
        if scaled:
            self.scale = 1.0 / np.sqrt(np.abs(A.diagonal()))
            S = sp.diags(self.scale)
            A = (S @ A @ S).tocsr()
        opts = {"SymmetricMode": True}
        if perm is None:
            B, spec = A.tocsc(), "MMD_AT_PLUS_A"
        else:
            B, spec = symmetric_permute(A, perm), "NATURAL"
        factor = lambda: sla.splu(B, permc_spec=spec, diag_pivot_thresh=PIVOT_THRESHOLD, options=opts)  # noqa: E731
        self.lu = interruptible(factor) if B.nnz >= INTERRUPTIBLE_FROM else factor()
        self.shape = A.shape

    @property
    def fill(self) -> int:
        return int(self.lu.L.nnz + self.lu.U.nnz)

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self.scale is not None:
            sc = self.scale if b.ndim == 1 else self.scale[:, None]
            return sc * self._solve(sc * b)
        return self._solve(b)

    def _solve(self, b: np.ndarray) -> np.ndarray:
        if self.perm is None:
            return self.lu.solve(b)
        y = self.lu.solve(b[self.perm])
        x = np.empty_like(y)
        x[self.perm] = y
        return x


class AMG:
    """Conjugate gradients preconditioned by smoothed-aggregation algebraic multigrid (pyamg), for
    a symmetric positive definite A (the water's H with a free side): the same `solve` as LU,
    to a relative residual of `tol`. Its memory is a few times A's, where the LU of a 3D
    Laplacian fills in as n^(4/3); its cost is a V-cycle per iteration and right-hand side."""

    def __init__(self, A: sp.spmatrix, tol: float = 1e-11):
        import pyamg

        self.A = A.tocsr()
        self.tol = tol
        self.ml = pyamg.smoothed_aggregation_solver(self.A, B=np.ones((A.shape[0], 1)), symmetry="symmetric")
        self.shape = A.shape
        self.iterations = 0

    @property
    def fill(self) -> int:
        return int(sum(lv.A.nnz for lv in self.ml.levels))

    def solve(self, b: np.ndarray) -> np.ndarray:
        if b.ndim == 2:
            return np.column_stack([self.solve(b[:, j]) for j in range(b.shape[1])])
        if not np.any(b):
            return np.zeros_like(b)
        res = []
        x = self.ml.solve(b, tol=self.tol, accel="cg", maxiter=500, residuals=res)
        self.iterations += len(res)
        if res[-1] > 10 * self.tol * res[0]:
            raise RuntimeError(f"AMG-CG did not converge: residual {res[-1] / res[0]:.1e} after {len(res)} iterations")
        return x


def factor(A: sp.spmatrix, perm: np.ndarray | None, method: str = "lu", scaled: bool = False):
    """The solver of A: "lu" (sparse LU in the given ordering) or "amg" (AMG-CG, for H)."""
    return AMG(A) if method == "amg" else LU(A, perm, scaled=scaled)
