"""Vectorised assembly of the fin and water matrices (no Python loop over elements).

Each function states the bilinear form it assembles. Displacement dofs are interleaved,
dof 2 k + c for component c of node k.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .elements import affine_jacobians, gauss_line, p2_edge_shape, p2_shape, triangle_rule


def _scatter(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, shape) -> sp.csr_matrix:
    return sp.coo_matrix((vals.ravel(), (rows.ravel(), cols.ravel())), shape=shape).tocsr()


def _element_pairs(dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = dofs.shape[1]
    return np.repeat(dofs, n, axis=1).reshape(-1, n, n), np.tile(dofs, (1, n)).reshape(-1, n, n)


def vector_dofs(tri6: np.ndarray) -> np.ndarray:
    """(ne, 12) dofs [u0x, u0y, u1x, ...] of P2 vector elements."""
    return np.stack([2 * tri6, 2 * tri6 + 1], axis=2).reshape(len(tri6), -1)


def p2_gradients(nodes, tri6, degree):
    """Physical gradients (ne, q, 6, 2), weights w |det J| (ne, q) and shape values (q, 6)."""
    xi, w = triangle_rule(degree)
    N, dN = p2_shape(xi)
    J, det = affine_jacobians(nodes, tri6[:, :3])
    Jinv = np.linalg.inv(J)                       # (ne, 2, 2): dxi_i/dx_j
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


def elasticity_stiffness(nodes, tri6, D) -> sp.csr_matrix:
    """K = int eps(v)^T D eps(u) dx, P2 vector; D (ne, 3, 3) per element. Exact (degree 2)."""
    G, wdet, _ = p2_gradients(nodes, tri6, 2)
    B = strain_matrices(G)
    Ke = np.einsum("eq,eqai,eab,eqbj->eij", wdet, B, D, B, optimize=True)
    dofs = vector_dofs(tri6)
    r, c = _element_pairs(dofs)
    n = 2 * len(nodes)
    return _scatter(r, c, Ke, (n, n))


def p2_scalar_mass(nodes, tri6, rho) -> sp.csr_matrix:
    """int rho phi psi dx over P2 scalar functions, rho (ne,) per element. Exact (degree 4)."""
    xi, w = triangle_rule(4)
    N, _ = p2_shape(xi)
    _, det = affine_jacobians(nodes, tri6[:, :3])
    Me0 = np.einsum("q,qi,qj->ij", w, N, N)
    Me = (rho * np.abs(det))[:, None, None] * Me0[None]
    r, c = _element_pairs(tri6)
    return _scatter(r, c, Me, (len(nodes), len(nodes)))


def vector_mass(nodes, tri6, rho) -> sp.csr_matrix:
    """M = int rho v . u dx, P2 vector (the scalar mass on each component)."""
    Ms = p2_scalar_mass(nodes, tri6, rho).tocoo()
    n = len(nodes)
    rows = np.concatenate([2 * Ms.row, 2 * Ms.row + 1])
    cols = np.concatenate([2 * Ms.col, 2 * Ms.col + 1])
    return sp.coo_matrix((np.concatenate([Ms.data, Ms.data]), (rows, cols)), shape=(2 * n, 2 * n)).tocsr()


def p1_gradients(points, tri):
    """Constant P1 gradients (ne, 3, 2) and element areas (ne,)."""
    J, det = affine_jacobians(points, tri)
    Jinv = np.linalg.inv(J)
    dref = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    return np.einsum("kr,erj->ekj", dref, Jinv), 0.5 * np.abs(det)


def p1_laplace(points, tri, coef) -> sp.csr_matrix:
    """int coef grad phi . grad psi dx, P1, coef scalar."""
    g, area = p1_gradients(points, tri)
    Ke = coef * area[:, None, None] * np.einsum("eid,ejd->eij", g, g)
    r, c = _element_pairs(tri)
    return _scatter(r, c, Ke, (len(points), len(points)))


def p1_mass(points, tri, coef) -> sp.csr_matrix:
    """int coef phi psi dx, P1: area/12 (1 + delta_ij)."""
    _, area = p1_gradients(points, tri)
    Me0 = (np.ones((3, 3)) + np.eye(3)) / 12.0
    Me = coef * area[:, None, None] * Me0[None]
    r, c = _element_pairs(tri)
    return _scatter(r, c, Me, (len(points), len(points)))


def p1_edge_mass(points, segs, coef) -> sp.csr_matrix:
    """int_edges coef phi psi ds, P1 trace on segments (k, 2): length/6 (1 + delta_ij)."""
    n = len(points)
    if len(segs) == 0:
        return sp.csr_matrix((n, n))
    length = np.linalg.norm(points[segs[:, 1]] - points[segs[:, 0]], axis=1)
    Me = coef * length[:, None, None] * ((np.ones((2, 2)) + np.eye(2)) / 6.0)[None]
    r, c = _element_pairs(segs)
    return _scatter(r, c, Me, (n, n))


def p1_grad_dot_field(points, tri, fields) -> np.ndarray:
    """int F . grad psi dx for linear fields F; `fields` maps centroids (ne, 2) -> F (ne, 2).

    Exact: grad psi is constant and a linear F integrates to area * F(centroid).
    """
    g, area = p1_gradients(points, tri)
    cen = points[tri].mean(axis=1)
    F = fields(cen)
    vals = area[:, None] * np.einsum("ekd,ed->ek", g, F)
    return np.bincount(tri.ravel(), vals.ravel(), minlength=len(points))


def interface_coupling(u_nodes, p_points, edges_u, edges_p, normals) -> sp.csr_matrix:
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
    rows = (2 * edges_u[:, :, None, None] + np.arange(2)[None, None, :, None])
    rows = np.broadcast_to(rows, vals.shape)
    cols = np.broadcast_to(edges_p[:, None, None, :], vals.shape)
    return _scatter(rows, cols, vals, (2 * len(u_nodes), len(p_points)))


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
