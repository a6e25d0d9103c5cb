"""Vectorised assembly of the fin and water matrices (no Python loop over elements).

Each function states the bilinear form it assembles. Displacement dofs are interleaved,
dof 2 k + c for component c of node k.

Assembly is split the way sparse codes split it: the symbolic part (`Pattern`: the node
graph of the mesh in CSR and the slot of every element entry in it) and the numeric part
(element matrices, summed into the slots by one `bincount` per block component). The
element matrices are products with fixed reference tensors (one matrix product for all the
elements), the P2 vector matrices are assembled per node pair in 2 x 2 blocks.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .elements import affine_jacobians, gauss_line, inverse_2x2, p2_edge_shape, p2_shape, triangle_rule, unique_inverse


class Pattern:
    """The CSR structure of a matrix summed from element matrices over node tuples.

    conn (ne, a): element nodes; node_map: full -> reduced node number, -1 for a node whose
    dofs are all constrained (its rows and columns are left out), or None for all nodes.
    `scalar` assembles one dof per node, `vector` two per node (interleaved) from 2 x 2
    blocks, `vector_diagonal` two per node from a scalar form acting on each component.
    """

    def __init__(self, conn: np.ndarray, n_nodes: int, node_map: np.ndarray | None = None):
        c = conn if node_map is None else node_map[conn]
        n = n_nodes if node_map is None else int(node_map.max()) + 1
        a = c.shape[1]
        rows = np.repeat(c, a, axis=1)               # (ne, a * a): entry (i, j) at i * a + j
        cols = np.tile(c, (1, a))
        drop = (rows < 0) | (cols < 0)
        keys = np.where(drop, n * n, rows.astype(np.int64, copy=False) * n + cols)
        uniq, slot = unique_inverse(keys)
        if uniq[-1] == n * n:                        # the dropped entries share the last slot
            uniq = uniq[:-1]
        self.n, self.nnz = n, len(uniq)
        self.slot = slot                             # (ne * a * a,), nnz for a dropped entry
        idx = np.int32 if 2 * n < 2 ** 31 else np.int64
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(uniq // n, minlength=n))]).astype(idx)
        self.indices = (uniq % n).astype(idx)

    def graph(self) -> sp.csr_matrix:
        """The node adjacency (n, n), ones on the pattern."""
        return sp.csr_matrix((np.ones(self.nnz), self.indices, self.indptr), shape=(self.n, self.n))

    def _sum(self, vals: np.ndarray) -> np.ndarray:
        return np.bincount(self.slot, np.ravel(vals), minlength=self.nnz + 1)[: self.nnz]

    def scalar(self, vals: np.ndarray) -> sp.csr_matrix:
        """vals (ne, a, a) -> (n, n)."""
        return sp.csr_matrix((self._sum(vals), self.indices, self.indptr), shape=(self.n, self.n))

    def vector(self, component, b: int = 2) -> sp.csr_matrix:
        """(b n, b n), dof b k + c, from b x b node blocks: component(c, d) gives the element
        values (ne, a, a) coupling component c of node i with component d of node j (made one
        at a time, so that only one component's element values exist at once)."""
        data = np.empty((self.nnz, b, b))
        for c in range(b):
            for d in range(b):
                data[:, c, d] = self._sum(component(c, d))
        return self._from_blocks(data)

    def vector_diagonal(self, vals: np.ndarray) -> sp.csr_matrix:
        """vals (ne, a, a) of a scalar form -> the form on each component, (2n, 2n), without
        entries between the components."""
        data = np.zeros((self.nnz, 2, 2))
        data[:, 0, 0] = data[:, 1, 1] = self._sum(vals)
        A = self._from_blocks(data)
        A.eliminate_zeros()
        return A

    def _from_blocks(self, data: np.ndarray) -> sp.csr_matrix:
        """(nnz, b, b) node blocks on the pattern -> CSR over the interleaved dofs."""
        b = data.shape[1]
        return sp.bsr_matrix((data, self.indices, self.indptr), shape=(b * self.n, b * self.n)).tocsr()


def reduced_numbering(n: int, free: np.ndarray | None) -> np.ndarray | None:
    """Map full index -> reduced index (-1 for a constrained one), or None for 'all free'."""
    if free is None:
        return None
    m = -np.ones(n, np.int64)
    m[free] = np.arange(len(free))
    return m


def _mapped(dofs: np.ndarray, dof_map: np.ndarray | None, n: int) -> tuple[np.ndarray, int]:
    """Element dofs in the reduced numbering, constrained ones sent to one dummy index."""
    if dof_map is None:
        return dofs, n
    nr = int(dof_map.max()) + 1
    m = np.where(dof_map < 0, nr, dof_map)
    return m[dofs], nr


def scatter(vals, rdofs, cdofs, shape, rmap=None, cmap=None) -> sp.csr_matrix:
    """Sum element matrices vals (ne, a, b) with row dofs rdofs (ne, a), column dofs
    cdofs (ne, b) into CSR, by COO (for the small interface and side matrices). With
    rmap/cmap (`reduced_numbering`) the constrained dofs go to a dummy last row/column that a
    slice drops."""
    r, nr = _mapped(rdofs, rmap, shape[0])
    c, nc = _mapped(cdofs, cmap, shape[1])
    idx = np.int32 if max(nr, nc) < 2 ** 31 - 1 else np.int64
    rows = np.broadcast_to(r.astype(idx)[:, :, None], vals.shape).ravel()
    cols = np.broadcast_to(c.astype(idx)[:, None, :], vals.shape).ravel()
    A = sp.coo_matrix((vals.ravel(), (rows, cols)), shape=(nr + (rmap is not None), nc + (cmap is not None))).tocsr()
    return A[:nr, :nc] if (rmap is not None or cmap is not None) else A


# Reference tensors of P2: R[i, j, r, s] = int dN_i/dxi_r dN_j/dxi_s and M0[i, j] = int N_i N_j
# over the reference triangle (degree 2 and 4 rules: exact).
_XI2, _W2 = triangle_rule(2)
_R = np.einsum("q,qir,qjs->ijrs", _W2, p2_shape(_XI2)[1], p2_shape(_XI2)[1]).reshape(36, 4)
_XI4, _W4 = triangle_rule(4)
_M0 = np.einsum("q,qi,qj->ij", _W4, p2_shape(_XI4)[0], p2_shape(_XI4)[0])
_VOIGT = np.array([[0, 2], [2, 1]])     # tensor index pair -> Voigt index (xx, yy, xy)


def elasticity_elements(nodes, tri6, D):
    """Element matrices of K = int eps(v)^T D eps(u) dx, P2 vector, as a function
    component(c, d) -> (ne, 6, 6): [e, i, j] couples component c of node i with component d
    of node j.

    With G = dN Jinv (affine elements) the integrand is dN_i Jinv C Jinv^T dN_j, so
    K_e = |det J| sum_rs R[i, j, r, s] T_e[r, c, s, d], T_e = Jinv C Jinv^T (C the elasticity
    tensor of D): a 4 x 4 tensor per element and one matrix product for all of them.
    """
    J, det = affine_jacobians(nodes, tri6[:, :3])
    Jinv = inverse_2x2(J, det)                              # [e, r, a] = dxi_r/dx_a
    C = D[:, _VOIGT[:, :, None, None], _VOIGT[None, None, :, :]]   # [e, a, c, b, d]
    T = np.einsum("era,eacbd,esb->cdrse", Jinv, C, Jinv, optimize=True) * np.abs(det)
    ne = len(tri6)
    out = np.empty((ne, 36))

    def component(c, d):
        np.matmul(T[c, d].reshape(4, ne).T, _R.T, out=out)  # [e, (i, j)]
        return out

    return component


def elasticity_stiffness(nodes, tri6, D, node_map=None, pattern: Pattern | None = None) -> sp.csr_matrix:
    """K = int eps(v)^T D eps(u) dx, P2 vector; D (ne, 3, 3) per element. Exact (degree 2).

    node_map: optional full -> reduced node numbering (`reduced_numbering`; a constrained node
    has both dofs fixed); pattern: the `Pattern` of tri6 under that map, if already made."""
    pattern = pattern or Pattern(tri6, len(nodes), node_map)
    return pattern.vector(elasticity_elements(nodes, tri6, D))


def p2_mass_elements(nodes, tri6, rho) -> np.ndarray:
    """(ne, 6, 6) element matrices of int rho phi psi dx, P2 scalar. Exact (degree 4)."""
    _, det = affine_jacobians(nodes, tri6[:, :3])
    return (rho * np.abs(det))[:, None, None] * _M0[None]


def vector_mass(nodes, tri6, rho, node_map=None, pattern: Pattern | None = None) -> sp.csr_matrix:
    """M = int rho v . u dx, P2 vector: the scalar mass on each component (dof 2 k + c)."""
    pattern = pattern or Pattern(tri6, len(nodes), node_map)
    return pattern.vector_diagonal(p2_mass_elements(nodes, tri6, rho))


def p1_gradients(points, tri):
    """Constant P1 gradients (ne, 3, 2) and element areas (ne,)."""
    J, det = affine_jacobians(points, tri)
    Jinv = inverse_2x2(J, det)                  # rows: the gradients of the barycentrics 1, 2
    g = np.empty((len(tri), 3, 2))
    g[:, 1:] = Jinv
    g[:, 0] = -Jinv[:, 0] - Jinv[:, 1]
    return g, 0.5 * np.abs(det)


def p1_laplace(points, tri, coef, dof_map=None, geo=None, pattern: Pattern | None = None) -> sp.csr_matrix:
    """int coef grad phi . grad psi dx, P1, coef scalar; geo = p1_gradients(points, tri)."""
    g, area = geo or p1_gradients(points, tri)
    gx, gy = g[:, :, 0], g[:, :, 1]
    Ke = (gx[:, :, None] * gx[:, None, :] + gy[:, :, None] * gy[:, None, :]) * (coef * area)[:, None, None]
    return (pattern or Pattern(tri, len(points), dof_map)).scalar(Ke)


def p1_mass(points, tri, coef, dof_map=None, geo=None, pattern: Pattern | None = None) -> sp.csr_matrix:
    """int coef phi psi dx, P1: area/12 (1 + delta_ij)."""
    _, area = geo or p1_gradients(points, tri)
    Me0 = (np.ones((3, 3)) + np.eye(3)) / 12.0
    Me = coef * area[:, None, None] * Me0[None]
    return (pattern or Pattern(tri, len(points), dof_map)).scalar(Me)


def p1_edge_mass(points, segs, coef, dof_map=None) -> sp.csr_matrix:
    """int_edges coef phi psi ds, P1 trace on segments (k, 2): length/6 (1 + delta_ij)."""
    length = np.linalg.norm(points[segs[:, 1]] - points[segs[:, 0]], axis=1)
    Me = coef * length[:, None, None] * ((np.ones((2, 2)) + np.eye(2)) / 6.0)[None]
    return scatter(Me, segs, segs, (len(points), len(points)), dof_map, dof_map)


def p1_grad_dot_field(points, tri, F_centroid, geo=None) -> np.ndarray:
    """int F . grad psi dx for linear fields F, given F at the element centroids:
    F_centroid (..., ne, 2) -> (..., n).

    Exact: grad psi is constant and a linear F integrates to area * F(centroid).
    """
    g, area = geo or p1_gradients(points, tri)
    F = F_centroid.reshape(-1, len(tri), 2)
    vals = (g[None, :, :, 0] * F[:, :, None, 0] + g[None, :, :, 1] * F[:, :, None, 1]) * area[None, :, None]
    vals = vals.reshape(len(F), -1)
    out = np.stack([np.bincount(tri.ravel(), v, minlength=len(points)) for v in vals])
    return out.reshape(F_centroid.shape[:-2] + (len(points),))


# W0[i, v] = int N_i lambda_v over the reference triangle: P2 shape i against barycentric v.
_W0 = np.einsum("q,qi,qv->iv", _W4, p2_shape(_XI4)[0],
                np.stack([1 - _XI4[:, 0] - _XI4[:, 1], _XI4[:, 0], _XI4[:, 1]], axis=1))


def p2_moments(nodes, tri6, rho) -> np.ndarray:
    """(3, nn): int rho N_i, int rho N_i x, int rho N_i y for every P2 node i. Exact.

    With them the load of any linear field F = a + G x is int rho F N_i = a m0_i + G (mx_i, my_i).
    """
    _, det = affine_jacobians(nodes, tri6[:, :3])
    w = rho * np.abs(det)
    xv = nodes[tri6[:, :3]]                                  # (ne, 3, 2) vertices
    first = np.einsum("iv,evd->dei", _W0, xv) * w[None, :, None]   # (2, ne, 6)
    zeroth = np.outer(w, _W0.sum(axis=1))                    # (ne, 6): int N_i = sum_v W0[i, v]
    idx = tri6.ravel()
    nn = len(nodes)
    return np.stack([np.bincount(idx, v.ravel(), minlength=nn) for v in (zeroth, first[0], first[1])])


def interface_coupling(u_nodes, p_points, edges_u, edges_p, normals, u_map=None, p_map=None) -> sp.csr_matrix:
    """C = int_Gamma (N . n) psi ds: P2 displacement trace against P1 pressure trace.

    edges_u (k, 3): the fin nodes (a, b, midpoint) of each interface edge; edges_p (k, 2):
    the pressure nodes (a, b) of the same edge; normals (k, 2): the fin's outward unit normal.
    The integrand is cubic along the edge; 3-point Gauss is exact.
    """
    s, w = gauss_line(3)
    Nu = p2_edge_shape(s)                     # (q, 3)
    Np = np.stack([1 - s, s], axis=1)         # (q, 2)
    length = np.linalg.norm(u_nodes[edges_u[:, 1]] - u_nodes[edges_u[:, 0]], axis=1)
    I = np.einsum("q,qi,qj->ij", w, Nu, Np)   # (3, 2) per unit length
    vals = length[:, None, None, None] * I[None, :, None, :] * normals[:, None, :, None]  # (k,3,2c,2)
    rdofs = (2 * edges_u[:, :, None] + np.arange(2)[None, None, :]).reshape(-1, 6)
    return scatter(vals.reshape(-1, 6, 2), rdofs, edges_p, (2 * len(u_nodes), len(p_points)), u_map, p_map)


def edge_pressure_loads(p_points, edges_p, normals, pivot) -> np.ndarray:
    """Rows (3, np) mapping nodal pressure to the fluid's load on the fin:

    R_x = -int p n_x, R_y = -int p n_y, M_z = -int p ((x - xO) n_y - (y - yO) n_x), each = row @ p.
    """
    s, w = gauss_line(2)
    a, b = p_points[edges_p[:, 0]], p_points[edges_p[:, 1]]
    length = np.linalg.norm(b - a, axis=1)
    out = np.zeros((3, len(p_points)))
    for sq, wq in zip(s, w):
        x = (1 - sq) * a + sq * b - np.asarray(pivot)
        arm = x[:, 0] * normals[:, 1] - x[:, 1] * normals[:, 0]
        for j, phi in ((0, 1 - sq), (1, sq)):
            f = wq * length * phi
            out[0] -= np.bincount(edges_p[:, j], f * normals[:, 0], minlength=len(p_points))
            out[1] -= np.bincount(edges_p[:, j], f * normals[:, 1], minlength=len(p_points))
            out[2] -= np.bincount(edges_p[:, j], f * arm, minlength=len(p_points))
    return out
