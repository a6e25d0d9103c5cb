"""P1 and P2 Lagrange triangles, quadrature rules, and the P2 node layout.

Reference triangle (0,0), (1,0), (0,1). P2 local nodes: vertices 0, 1, 2, then the edge
midpoints 3 = (0,1), 4 = (1,2), 5 = (2,0).
"""

from __future__ import annotations

import numpy as np

# Dunavant rules on the reference triangle (weights sum to 1/2).
_TRI_RULES = {
    2: (np.array([[1 / 6, 1 / 6], [2 / 3, 1 / 6], [1 / 6, 2 / 3]]), np.full(3, 1 / 6)),
    4: (
        np.array([
            [0.445948490915965, 0.445948490915965], [0.108103018168070, 0.445948490915965],
            [0.445948490915965, 0.108103018168070], [0.091576213509771, 0.091576213509771],
            [0.816847572980459, 0.091576213509771], [0.091576213509771, 0.816847572980459],
        ]),
        0.5 * np.array([0.223381589678011] * 3 + [0.109951743655322] * 3),
    ),
}


def triangle_rule(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (q, 2) and weights (q,) exact for polynomials of `degree` on the reference triangle."""
    for d in sorted(_TRI_RULES):
        if d >= degree:
            return _TRI_RULES[d]
    raise ValueError(f"no triangle rule of degree {degree}")


def gauss_line(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre points in [0, 1] and weights summing to 1."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1), 0.5 * w


def p2_shape(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """P2 shape functions (q, 6) and their reference gradients (q, 6, 2) at points xi (q, 2)."""
    r, s = xi[:, 0], xi[:, 1]
    l0, l1, l2 = 1 - r - s, r, s
    N = np.stack([l0 * (2 * l0 - 1), l1 * (2 * l1 - 1), l2 * (2 * l2 - 1),
                  4 * l0 * l1, 4 * l1 * l2, 4 * l2 * l0], axis=1)
    # d(l0, l1, l2)/d(r, s) = (-1,-1), (1,0), (0,1)
    dl = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    L = np.stack([l0, l1, l2], axis=1)
    dN = np.empty((len(xi), 6, 2))
    for k in range(3):
        dN[:, k, :] = (4 * L[:, k] - 1)[:, None] * dl[k]
    for k, (a, b) in enumerate([(0, 1), (1, 2), (2, 0)]):
        dN[:, 3 + k, :] = 4 * (L[:, a, None] * dl[b] + L[:, b, None] * dl[a])
    return N, dN


def p2_edge_shape(s: np.ndarray) -> np.ndarray:
    """P2 trace on an edge a -> b with midpoint m, at s in [0, 1]: columns (a, b, m)."""
    return np.stack([(1 - s) * (1 - 2 * s), s * (2 * s - 1), 4 * s * (1 - s)], axis=1)


def affine_jacobians(points: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians J (ne, 2, 2) with J[:, i, j] = dx_i/dxi_j, and det J (ne,), from the vertices."""
    p0, p1, p2 = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    J = np.stack([p1 - p0, p2 - p0], axis=2)
    det = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
    return J, det


def inverse_2x2(J: np.ndarray, det: np.ndarray) -> np.ndarray:
    """Inverses of a stack of 2x2 matrices (closed form, much faster than a batched inv)."""
    inv = np.empty_like(J)
    inv[:, 0, 0], inv[:, 1, 1] = J[:, 1, 1] / det, J[:, 0, 0] / det
    inv[:, 0, 1], inv[:, 1, 0] = -J[:, 0, 1] / det, -J[:, 1, 0] / det
    return inv


def unique_inverse(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """np.unique(keys, return_inverse=True) for non-negative int64 keys.

    Key and position are packed into one int64 and sorted by value: numpy's vectorised sort
    is several times faster than the argsort that np.unique uses.
    """
    keys = np.asarray(keys, np.int64).ravel()
    n = len(keys)
    if n == 0:
        return keys, np.zeros(0, np.intp)
    bits = max(1, int(n - 1).bit_length())
    if int(keys.max()) >= 1 << (62 - bits):
        u, inv = np.unique(keys, return_inverse=True)
        return u, inv.ravel()
    packed = np.sort((keys << bits) | np.arange(n, dtype=np.int64))
    sk = packed >> bits
    new = np.empty(n, bool)
    new[0] = True
    np.not_equal(sk[1:], sk[:-1], out=new[1:])
    inv = np.empty(n, np.intp)
    inv[packed & ((1 << bits) - 1)] = np.cumsum(new) - 1
    return sk[new], inv


def p2_nodes(points: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Add edge-midpoint nodes to straight-sided triangles.

    Returns (nodes, tri6, verts, edges): nodes (n_vertices + n_edges, 2), the used vertices in
    ascending order of their index in `points`, then the midpoints; tri6 (ne, 6) in the local
    order of this module; verts, the `points` index of each vertex node; edges (n_edges, 2),
    the vertex nodes of each midpoint node n_vertices + k.
    """
    verts, inv = unique_inverse(tri.ravel())
    t = inv.reshape(tri.shape)
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    e.sort(axis=1)
    nv = len(verts)
    keys, einv = unique_inverse(e[:, 0].astype(np.int64) * nv + e[:, 1])
    edges = np.stack([keys // nv, keys % nv], axis=1)
    einv = einv.ravel().reshape(3, -1).T
    nodes = np.concatenate([points[verts], 0.5 * (points[verts][edges[:, 0]] + points[verts][edges[:, 1]])])
    tri6 = np.concatenate([t, nv + einv], axis=1)
    return nodes, tri6, verts, edges
