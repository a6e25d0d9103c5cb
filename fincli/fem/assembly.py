"""Vectorised assembly of the fin and water matrices (no Python loop over elements).

Each function states the bilinear form it assembles. Displacement dofs are interleaved,
dof 2 k + c for component c of node k.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .elements import affine_jacobians, gauss_line, inverse_2x2, p2_edge_shape, p2_shape, triangle_rule


def reduced_numbering(n: int, free: np.ndarray | None) -> np.ndarray | None:
    """Map full dof -> reduced dof (-1 for a constrained dof), or None for 'all free'."""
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


def _scatter(vals, rdofs, cdofs, shape, rmap=None, cmap=None) -> sp.csr_matrix:
    """Sum element matrices vals (ne, a, b) with row dofs rdofs (ne, a), column dofs
    cdofs (ne, b) into CSR. With rmap/cmap (`reduced_numbering`) the dofs are renumbered per
    element and the constrained ones collected in a dummy last row/column that a slice drops,
    which is far cheaper than slicing rows and columns out of the assembled matrix."""
    r, nr = _mapped(rdofs, rmap, shape[0])
    c, nc = _mapped(cdofs, cmap, shape[1])
    idx = np.int32 if max(nr, nc) < 2 ** 31 - 1 else np.int64
    rows = np.broadcast_to(r.astype(idx)[:, :, None], vals.shape).ravel()
    cols = np.broadcast_to(c.astype(idx)[:, None, :], vals.shape).ravel()
    A = sp.coo_matrix((vals.ravel(), (rows, cols)), shape=(nr + (rmap is not None), nc + (cmap is not None))).tocsr()
    return A[:nr, :nc] if (rmap is not None or cmap is not None) else A


def vector_dofs(tri6: np.ndarray) -> np.ndarray:
    """(ne, 12) dofs [u0x, u0y, u1x, ...] of P2 vector elements."""
    return np.stack([2 * tri6, 2 * tri6 + 1], axis=2).reshape(len(tri6), -1)


def p2_gradients(nodes, tri6, degree):
    """Physical gradients (ne, q, 6, 2), weights w |det J| (ne, q) and shape values (q, 6)."""
    xi, w = triangle_rule(degree)
    N, dN = p2_shape(xi)
    J, det = affine_jacobians(nodes, tri6[:, :3])
    Jinv = inverse_2x2(J, det)                    # (ne, 2, 2): dxi_i/dx_j
    G = np.einsum("qkr,erj->eqkj", dN, Jinv)     # dN_k/dx_j
    return G, w[None, :] * np.abs(det)[:, None], N


def strain_matrices(G: np.ndarray) -> np.ndarray:
    """B (ne, q, 3, 12) with eps = (eps_xx, eps_yy, gamma_xy) = B u_e."""
    ne, nq, nk, _ = G.shape
    B = np.zeros((ne, nq, 3, 2 * nk))
    B[:, :, 0, 0::2] = G[..., 0]
    B[:, :, 1, 1::2] = G[..., 1]
    B[:, :, 2, 0::2] = G[..., 1]
    B[:, :, 2, 1::2] = G[..., 0]
    return B


def elasticity_stiffness(nodes, tri6, D, dof_map=None) -> sp.csr_matrix:
    """K = int eps(v)^T D eps(u) dx, P2 vector; D (ne, 3, 3) per element. Exact (degree 2).

    dof_map: optional full -> reduced dof numbering (`reduced_numbering`)."""
    G, wdet, _ = p2_gradients(nodes, tri6, 2)
    B = strain_matrices(G)                                    # (ne, q, 3, 12)
    DB = np.matmul(D[:, None], B)                             # (ne, q, 3, 12)
    Ke = np.matmul((wdet[:, :, None, None] * B).transpose(0, 1, 3, 2), DB).sum(axis=1)
    dofs = vector_dofs(tri6)
    n = 2 * len(nodes)
    return _scatter(Ke, dofs, dofs, (n, n), dof_map, dof_map)


def _p2_mass_elements(nodes, tri6, rho) -> np.ndarray:
    """(ne, 6, 6) element matrices of int rho phi psi dx, P2 scalar. Exact (degree 4)."""
    xi, w = triangle_rule(4)
    N, _ = p2_shape(xi)
    _, det = affine_jacobians(nodes, tri6[:, :3])
    Me0 = np.einsum("q,qi,qj->ij", w, N, N)
    return (rho * np.abs(det))[:, None, None] * Me0[None]


def vector_mass(nodes, tri6, rho, dof_map=None) -> sp.csr_matrix:
    """M = int rho v . u dx, P2 vector: the scalar mass on each component (dof 2 k + c)."""
    Me = _p2_mass_elements(nodes, tri6, rho)
    dofs = np.concatenate([2 * tri6, 2 * tri6 + 1])          # x components, then y components
    n = 2 * len(nodes)
    return _scatter(np.concatenate([Me, Me]), dofs, dofs, (n, n), dof_map, dof_map)


def p1_gradients(points, tri):
    """Constant P1 gradients (ne, 3, 2) and element areas (ne,)."""
    J, det = affine_jacobians(points, tri)
    Jinv = inverse_2x2(J, det)
    dref = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    return np.einsum("kr,erj->ekj", dref, Jinv), 0.5 * np.abs(det)


def p1_laplace(points, tri, coef, dof_map=None, geo=None) -> sp.csr_matrix:
    """int coef grad phi . grad psi dx, P1, coef scalar; geo = p1_gradients(points, tri)."""
    g, area = geo or p1_gradients(points, tri)
    Ke = coef * area[:, None, None] * np.einsum("eid,ejd->eij", g, g)
    return _scatter(Ke, tri, tri, (len(points), len(points)), dof_map, dof_map)


def p1_mass(points, tri, coef, dof_map=None, geo=None) -> sp.csr_matrix:
    """int coef phi psi dx, P1: area/12 (1 + delta_ij)."""
    _, area = geo or p1_gradients(points, tri)
    Me0 = (np.ones((3, 3)) + np.eye(3)) / 12.0
    Me = coef * area[:, None, None] * Me0[None]
    return _scatter(Me, tri, tri, (len(points), len(points)), dof_map, dof_map)


def p1_edge_mass(points, segs, coef, dof_map=None) -> sp.csr_matrix:
    """int_edges coef phi psi ds, P1 trace on segments (k, 2): length/6 (1 + delta_ij)."""
    length = np.linalg.norm(points[segs[:, 1]] - points[segs[:, 0]], axis=1)
    Me = coef * length[:, None, None] * ((np.ones((2, 2)) + np.eye(2)) / 6.0)[None]
    return _scatter(Me, segs, segs, (len(points), len(points)), dof_map, dof_map)


def p1_grad_dot_field(points, tri, F_centroid, geo=None) -> np.ndarray:
    """int F . grad psi dx for linear fields F, given F at the element centroids:
    F_centroid (..., ne, 2) -> (..., n).

    Exact: grad psi is constant and a linear F integrates to area * F(centroid).
    """
    g, area = geo or p1_gradients(points, tri)
    vals = area[:, None] * np.einsum("ekd,...ed->...ek", g, F_centroid)
    vals = vals.reshape(-1, vals.shape[-2] * 3)
    out = np.stack([np.bincount(tri.ravel(), v, minlength=len(points)) for v in vals])
    return out.reshape(F_centroid.shape[:-2] + (len(points),))


def p2_mass_times_field(nodes, tri6, rho, F_nodal) -> np.ndarray:
    """int rho F . v dx for a P2 vector field given at the nodes: F_nodal (..., nn, 2) ->
    (..., 2 nn) interleaved. Exact for any F in the P2 space (a linear F included)."""
    Me = _p2_mass_elements(nodes, tri6, rho)                 # (ne, 6, 6)
    Fe = F_nodal[..., tri6, :]                               # (..., ne, 6, 2)
    fe = np.einsum("eij,...ejc->...eic", Me, Fe)             # (..., ne, 6, 2)
    dofs = vector_dofs(tri6).ravel()
    flat = fe.reshape(-1, fe.shape[-3] * 12)
    out = np.stack([np.bincount(dofs, v, minlength=2 * len(nodes)) for v in flat])
    return out.reshape(F_nodal.shape[:-2] + (2 * len(nodes),))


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
    return _scatter(vals.reshape(-1, 6, 2), rdofs, edges_p, (2 * len(u_nodes), len(p_points)), u_map, p_map)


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
