"""The MITC4 plate element: bilinear quadrilaterals, first-order shear deformation, with the
transverse shear strains of Bathe & Dvorkin (1985), vectorised over elements.

Per node (u_x, u_z, w, beta_x, beta_z), element dofs node-major (5 k + c). With
u = u0 + y beta:

    membrane  eps   = (u_x,x,  u_z,z,  u_x,z + u_z,x)
    bending   kappa = (beta_x,x, beta_z,z, beta_x,z + beta_z,x)
    shear     gamma = (w,x + beta_x, w,z + beta_z)
    K_e = int eps^T A eps + eps^T B kappa + kappa^T B eps + kappa^T D kappa + gamma^T A_s gamma dA

Shear locking: interpolated from the bilinear field, gamma cannot vanish in a thin plate's
pure bending, and K grows as (span / h)^2 too stiff. MITC4 instead ties the covariant shear
strains e_xi = w,xi + beta . x,xi and e_eta = w,eta + beta . x,eta at the edge midpoints
A = (0, 1), C = (0, -1) and B = (-1, 0), D = (1, 0):

    e_xi  = (1 + eta) / 2 e_xi(A) + (1 - eta) / 2 e_xi(C)
    e_eta = (1 + xi) / 2 e_eta(D) + (1 - xi) / 2 e_eta(B),     gamma = J^-1 (e_xi, e_eta)

which leaves the Kirchhoff states unstrained (a test shows the thin cantilever's frequencies
independent of h / a from 1e-1 to 1e-4). 2 x 2 Gauss points for the stiffness (full
integration: MITC4 has no spurious zero-energy modes), 3 x 3 for the mass and the loads.

    M_e = int N^T [I0 I, I1 I; I1 I, I2 I] N dA  (u0 with beta),  int I0 w w dA
"""

from __future__ import annotations

import numpy as np

XI = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])   # reference nodes


def gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Tensor Gauss points (n^2, 2) and weights on [-1, 1]^2."""
    x, w = np.polynomial.legendre.leggauss(n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    W = np.outer(w, w)
    return np.stack([X.ravel(), Y.ravel()], 1), W.ravel()


def shape(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear N (q, 4) and dN/dxi (q, 4, 2) at points p (q, 2)."""
    xi, eta = p[:, 0:1], p[:, 1:2]
    N = 0.25 * (1 + xi * XI[:, 0]) * (1 + eta * XI[:, 1])
    dN = np.stack([0.25 * XI[:, 0] * (1 + eta * XI[:, 1]), 0.25 * XI[:, 1] * (1 + xi * XI[:, 0])], axis=2)
    return N, dN


def jacobians(X: np.ndarray, dN: np.ndarray):
    """J (ne, q, 2, 2) with J[r, s] = d x_s / d xi_r, det (ne, q), J^-1 (ne, q, 2, 2); X (ne, 4, 2)."""
    J = np.einsum("qir,eis->eqrs", dN, X)
    det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
    inv = np.empty_like(J)
    inv[..., 0, 0], inv[..., 1, 1] = J[..., 1, 1] / det, J[..., 0, 0] / det
    inv[..., 0, 1], inv[..., 1, 0] = -J[..., 0, 1] / det, -J[..., 1, 0] / det
    return J, det, inv


def plate_points(mesh, n: int = 3):
    """Gauss points of a plate mesh's quadrilaterals: (planform (x, z) (g, 2), weight * det J (g,),
    the quad's nodes (g, 4), the bilinear N (g, 4), dN/dx, dN/dz (g, 4) each)."""
    p, w = gauss(n)
    N, dN = shape(p)
    X = mesh.points[mesh.quads]
    _, det, inv = jacobians(X, dN)
    grad = np.einsum("eqsr,qir->eqis", inv, dN)
    xz = np.einsum("qi,eid->eqd", N, X).reshape(-1, 2)
    nq = len(p)
    nodes = np.repeat(mesh.quads, nq, axis=0)
    return (xz, (w[None] * det).ravel(), nodes, np.tile(N, (len(X), 1)),
            grad[..., 0].reshape(-1, 4), grad[..., 1].reshape(-1, 4))


def _bending_membrane(X):
    """B_m, B_b (ne, q, 3, 20) at the 2 x 2 points, and the weights w det J (ne, q)."""
    p, w = gauss(2)
    _, dN = shape(p)
    J, det, inv = jacobians(X, dN)
    G = np.einsum("eqsr,qir->eqis", inv, dN)            # dN_i/dx_s = sum_r Jinv[s, r] dN_i/dxi_r
    ne, q = det.shape
    Bm = np.zeros((ne, q, 3, 4, 5))
    Bb = np.zeros((ne, q, 3, 4, 5))
    for B, a, b in ((Bm, 0, 1), (Bb, 3, 4)):              # (u_x, u_z) or (beta_x, beta_z)
        B[:, :, 0, :, a] = G[..., 0]
        B[:, :, 1, :, b] = G[..., 1]
        B[:, :, 2, :, a] = G[..., 1]
        B[:, :, 2, :, b] = G[..., 0]
    return Bm.reshape(ne, q, 3, 20), Bb.reshape(ne, q, 3, 20), w * det, (p, inv)


def _shear(X, p, inv):
    """The MITC4 shear strain operator B_s (ne, q, 2, 20) at the points p."""
    ne = len(X)
    tying = np.array([[0.0, 1.0], [0.0, -1.0], [-1.0, 0.0], [1.0, 0.0]])     # A, C, B, D
    Nt, dNt = shape(tying)
    xt = np.einsum("tir,eis->etrs", dNt, X)              # tangents x,xi (r = 0), x,eta (r = 1)
    # Covariant strain rows at the tying points: e_xi at A, C (r = 0); e_eta at B, D (r = 1).
    E = np.zeros((ne, 4, 4, 5))
    for t, r in ((0, 0), (1, 0), (2, 1), (3, 1)):
        E[:, t, :, 2] = dNt[t, :, r]
        E[:, t, :, 3] = Nt[t] * xt[:, t, r, 0][:, None]
        E[:, t, :, 4] = Nt[t] * xt[:, t, r, 1][:, None]
    E = E.reshape(ne, 4, 20)
    xi, eta = p[:, 0], p[:, 1]
    e_xi = 0.5 * (1 + eta)[None, :, None] * E[:, None, 0] + 0.5 * (1 - eta)[None, :, None] * E[:, None, 1]
    e_eta = 0.5 * (1 - xi)[None, :, None] * E[:, None, 2] + 0.5 * (1 + xi)[None, :, None] * E[:, None, 3]
    cov = np.stack([e_xi, e_eta], axis=2)                # (ne, q, 2, 20)
    return np.einsum("eqsr,eqrk->eqsk", inv, cov)        # gamma = J^-1 e


def stiffness(X: np.ndarray, A, B, D, As) -> np.ndarray:
    """Element stiffness (ne, 20, 20); X (ne, 4, 2) node coordinates (x, z), counter-clockwise;
    A, B, D (ne, 3, 3), As (ne, 2, 2) the laminate of each element."""
    Bm, Bb, wdet, (p, inv) = _bending_membrane(X)
    Bs = _shear(X, p, inv)
    K = np.einsum("eq,eqik,eij,eqjl->ekl", wdet, Bm, A, Bm, optimize=True)
    C = np.einsum("eq,eqik,eij,eqjl->ekl", wdet, Bm, B, Bb, optimize=True)
    K += C + np.transpose(C, (0, 2, 1))
    K += np.einsum("eq,eqik,eij,eqjl->ekl", wdet, Bb, D, Bb, optimize=True)
    K += np.einsum("eq,eqik,eij,eqjl->ekl", wdet, Bs, As, Bs, optimize=True)
    return K


def mass(X: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """Element mass (ne, 20, 20); inertia (ne, 3) = (I0, I1, I2) of each element's stack."""
    p, w = gauss(3)
    N, dN = shape(p)
    _, det, _ = jacobians(X, dN)
    NN = np.einsum("q,eq,qi,qj->eij", w, det, N, N)        # int N_i N_j dA
    I0, I1, I2 = inertia[:, 0], inertia[:, 1], inertia[:, 2]
    Me = np.zeros((len(X), 4, 5, 4, 5))
    for a, b, c in ((0, 0, I0), (1, 1, I0), (2, 2, I0), (3, 3, I2), (4, 4, I2), (0, 3, I1), (3, 0, I1),
                    (1, 4, I1), (4, 1, I1)):
        Me[:, :, a, :, b] = c[:, None, None] * NN
    return Me.reshape(len(X), 20, 20)


def area_loads(X: np.ndarray, q: np.ndarray) -> np.ndarray:
    """int N_i q dA for a per-element constant q (ne,): (ne, 4)."""
    p, w = gauss(3)
    N, dN = shape(p)
    _, det, _ = jacobians(X, dN)
    return np.einsum("q,eq,qi->ei", w, det, N) * q[:, None]


def locate_in_quads(mesh, xz: np.ndarray):
    """The plate quadrilateral holding each point xz (g, 2) and the point's reference coordinates
    there: (quad (g,), xi (g, 2)). Found by the quads' diagonal halves, then Newton on the
    bilinear map (exact for parallelograms after one step)."""
    from matplotlib.tri import Triangulation

    q = mesh.quads
    halves = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    try:
        tri = Triangulation(mesh.points[:, 0], mesh.points[:, 1], halves)
        t = tri.get_trifinder()(xz[:, 0], xz[:, 1])
    except RuntimeError:                        # matplotlib's finder refuses the mesh (two nodes at one point)
        return _locate_near(mesh, xz)
    miss = t < 0
    if np.any(miss):                            # on the outline, outside by round-off
        c = mesh.points[halves].mean(axis=1)
        t[miss] = np.argmin(np.linalg.norm(c[None] - xz[miss][:, None], axis=2), axis=1)
    quad = t % len(q)
    return quad, _reference(mesh.points[q[quad]], xz)


def _locate_near(mesh, xz: np.ndarray, near: int = 32):
    """`locate_in_quads` without a triangle finder: of the `near` quads whose centres are nearest
    each point, the one whose reference coordinates of it lie inside (or, on the outline, least
    outside)."""
    from scipy.spatial import cKDTree

    q = mesh.quads
    _, cand = cKDTree(mesh.points[q].mean(axis=1)).query(xz, k=min(near, len(q)))
    cand = cand.reshape(len(xz), -1)
    outside = np.empty(cand.shape)
    xis = np.empty(cand.shape + (2,))
    for j in range(cand.shape[1]):
        X = mesh.points[q[cand[:, j]]]
        xis[:, j] = _reference(X, xz, clip=False)
        N, _ = shape(xis[:, j])
        miss = np.linalg.norm(np.einsum("gi,gid->gd", N, X) - xz, axis=1)       # Newton's own check
        size = np.linalg.norm(X[:, 2] - X[:, 0], axis=1)
        outside[:, j] = np.where(miss <= 1e-9 * size, np.abs(xis[:, j]).max(axis=1), np.inf)
    best = np.argmin(outside, axis=1)
    g = np.arange(len(xz))
    return cand[g, best], np.clip(xis[g, best], -1.0, 1.0)


def _reference(X: np.ndarray, xz: np.ndarray, clip: bool = True) -> np.ndarray:
    """The reference coordinates xi (g, 2) of the points xz (g, 2) in the quads X (g, 4, 2), by
    Newton on the bilinear map (clipped to the quad, unless not `clip`)."""
    xi = np.zeros((len(xz), 2))
    for _ in range(20):
        N, dN = shape(xi)                       # per point: N (g, 4), dN (g, 4, 2) at its own xi
        r = xz - np.einsum("gi,gid->gd", N, X)
        Jm = np.einsum("gir,gis->grs", dN, X)   # d x_s / d xi_r
        step = np.linalg.solve(np.swapaxes(Jm, 1, 2), r[..., None])[..., 0]
        xi = np.clip(xi + step, -1.0, 1.0) if clip else np.clip(xi + step, -4.0, 4.0)
        if np.abs(step).max() < 1e-12:
            break
    return xi


def shape_at(mesh, xz: np.ndarray):
    """The bilinear functions at planform points xz (g, 2): the quad holding each, N (g, 4) and
    their gradients dN/dx (g, 4, 2) there."""
    quad, xi = locate_in_quads(mesh, xz)
    N, dN = shape(xi)
    X = mesh.points[mesh.quads[quad]]
    Jm = np.einsum("gir,gis->grs", dN, X)
    return quad, N, np.einsum("gsr,gir->gis", np.linalg.inv(Jm), dN)
