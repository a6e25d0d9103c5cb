"""The strip's plies under large displacements and rotations, small strains (`fin.deflection:
large`): a total Lagrangian formulation of the P2 triangles.

Each material point X of the undeformed fin moves to x = X + u(X). With the deformation gradient
F = I + H, H = du/dX, the Green-Lagrange strain and the ply's linear law on the second
Piola-Kirchhoff stress (Saint Venant-Kirchhoff: the ply's D of `materials.plane_matrix`, which
small strains leave as it is) are

    E = (F^T F - I) / 2 = (H + H^T + H^T H) / 2,     S = D E   (Voigt: E_xx, E_yy, 2 E_xy),

and the internal force and the tangent, per unit span, integrate over the undeformed plies:

    f_int(u) . v = int S : dE(v) dX,            dE(v) = sym(F^T dv/dX),
    K_t(u)      = int B^T D B dX + int G_i . S G_j I dX,   B = dE / du (material and geometric parts).

E is invariant under a rigid rotation (F = R: F^T F = I), so a fin turned by any angle stores no
strain energy, which the linear strain (H + H^T) / 2 does not give: it stretches a fin that only
turns, in proportion to the square of the rotation. At u = 0 the tangent is the linear K.

On a straight P2 triangle dN/dX is linear, so F is linear, E and S quadratic and every integrand
of degree four: the six-point rule of degree four integrates f_int and K_t exactly.

Loads that follow the fin (`follower`): a pressure p on a face of the deformed fin pushes along
its current normal, f_k = -int p N_k n ds. On a P2 edge x(eta) = sum N_l(eta) x_l, n ds = s R x'
deta (R the quarter turn, s the side of the undeformed outward normal), so

    f_k = -s sum_l (int p N_k N_l' deta) R x_l = L x,    x = X + u,

linear in the positions: the load's stiffness -df/du = -L is constant (not symmetric). The tip
moment is a couple on the deformed tip section (`SectionCouple`): the linear model's traction
turned by the section's rotation, so that a moment of 2 pi EI / L rolls the strip into a circle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp

from ..fem import assembly as asm
from ..fem.elements import affine_jacobians, gauss_line, inverse_2x2, p2_edge_shape, p2_shape, triangle_rule

_XI, _W = triangle_rule(4)
_N, _DN = p2_shape(_XI)          # (q, 6), (q, 6, 2)


@dataclass
class TotalLagrangian:
    """The P2 plies' internal force and tangent at a displacement (every fin node, (nn, 2)).

    D (ne, 3, 3) per element; the gradients G (ne, q, 6, 2) = dN_i/dX_a at the q points and the
    weights w |det J| (ne, q) are fixed; `pattern` assembles on the free nodes (`asm.Pattern`)."""

    tri6: np.ndarray
    D: np.ndarray
    G: np.ndarray
    wdet: np.ndarray
    n_nodes: int
    pattern: asm.Pattern
    free: np.ndarray               # the free dofs (interleaved numbering of every dof)

    @classmethod
    def of(cls, nodes: np.ndarray, tri6: np.ndarray, D: np.ndarray, pattern: asm.Pattern,
           free: np.ndarray) -> "TotalLagrangian":
        J, det = affine_jacobians(nodes, tri6[:, :3])
        inv = inverse_2x2(J, det)                                   # [e, r, a] = dxi_r / dX_a
        G = np.einsum("qir,era->eqia", _DN, inv)
        return cls(tri6, np.ascontiguousarray(D), G, np.abs(det)[:, None] * _W[None], len(nodes), pattern, free)

    # -- on the free dofs, element by element (the reduced model's, `hyperreduced`)

    @property
    def rotation_dofs(self) -> np.ndarray:
        """The free dofs that are rotations: none (the plies' nodes move, they do not turn)."""
        return np.zeros(len(self.free), bool)

    @property
    def element_dofs(self) -> np.ndarray:
        """(ne, 12): each element's dofs (node-major, 2 i + c) in the free numbering, -1 if supported."""
        m = asm.reduced_numbering(2 * self.n_nodes, self.free)
        return m[(2 * self.tri6[:, :, None] + np.arange(2)).reshape(len(self.tri6), 12)]

    def kernel(self, elements: np.ndarray):
        """on(ue (k, 12), tangent) -> the internal forces (k, 12) of `elements` at their
        displacements ue and, with `tangent`, their tangents (k, 12, 12)."""
        G, w, D = (np.ascontiguousarray(a[elements]) for a in (self.G, self.wdet, self.D))

        def on(ue: np.ndarray, tangent: bool):
            fe, Ke, _ = _kernel(np.ascontiguousarray(ue.reshape(-1, 6, 2)), G, w, D, 2 if tangent else 1)
            return fe.reshape(len(ue), 12), (Ke if tangent else None)

        return on

    def force_free(self, x: np.ndarray) -> np.ndarray:
        """f_int on the free dofs at the free displacement x."""
        u = np.zeros(2 * self.n_nodes)
        u[self.free] = x
        return self.force(u.reshape(-1, 2))[self.free]

    def tangent_free(self, x: np.ndarray) -> sp.csr_matrix:
        """K_t on the free dofs at the free displacement x."""
        u = np.zeros(2 * self.n_nodes)
        u[self.free] = x
        return self.tangent(u.reshape(-1, 2))[1]

    def energy(self, u: np.ndarray) -> float:
        """The strain energy int S : E / 2 [J per metre of span]."""
        return float(_kernel(u[self.tri6], self.G, self.wdet, self.D, 0)[2].sum())

    def force(self, u: np.ndarray) -> np.ndarray:
        """f_int on every dof (2 nn,), interleaved."""
        return self._assemble_force(_kernel(u[self.tri6], self.G, self.wdet, self.D, 1)[0])

    def _assemble_force(self, fe: np.ndarray) -> np.ndarray:
        dofs = (2 * self.tri6[:, :, None] + np.arange(2)).ravel()
        return np.bincount(dofs, fe.ravel(), minlength=2 * self.n_nodes)

    def tangent(self, u: np.ndarray) -> tuple[np.ndarray, sp.csr_matrix]:
        """(f_int on every dof, K_t on the free dofs of `pattern`)."""
        fe, Ke, _ = _kernel(u[self.tri6], self.G, self.wdet, self.D, 2)
        ne = len(Ke)
        return self._assemble_force(fe), self.pattern.vector(lambda c, d: Ke[:, c::2, d::2].reshape(ne, 36))


@numba.njit(cache=True)
def _kernel(ue, G, wdet, D, what):
    """Per element: f_e (ne, 6, 2) = int P : dN (P = F S the first Piola-Kirchhoff stress), with
    what = 2 the tangent K_e (ne, 12, 12), node-major (dof 2 i + c), B^T D B + dN_i . S dN_j I,
    and the strain energy int S : E / 2 (ne,). what = 0: the energy only."""
    ne, nq = wdet.shape
    fe = np.zeros((ne, 6, 2))
    Ke = np.zeros((ne if what == 2 else 0, 12, 12))
    en = np.zeros(ne)
    B = np.zeros((3, 12))
    DB = np.zeros((3, 12))
    for e in range(ne):
        for q in range(nq):
            w = wdet[e, q]
            h00 = h01 = h10 = h11 = 0.0
            for i in range(6):
                gx, gy = G[e, q, i, 0], G[e, q, i, 1]
                h00 += ue[e, i, 0] * gx
                h01 += ue[e, i, 0] * gy
                h10 += ue[e, i, 1] * gx
                h11 += ue[e, i, 1] * gy
            f00, f01, f10, f11 = 1.0 + h00, h01, h10, 1.0 + h11
            e0 = h00 + 0.5 * (h00 * h00 + h10 * h10)
            e1 = h11 + 0.5 * (h01 * h01 + h11 * h11)
            e2 = h01 + h10 + h00 * h01 + h10 * h11                  # 2 E_xy
            s0 = D[e, 0, 0] * e0 + D[e, 0, 1] * e1 + D[e, 0, 2] * e2
            s1 = D[e, 1, 0] * e0 + D[e, 1, 1] * e1 + D[e, 1, 2] * e2
            s2 = D[e, 2, 0] * e0 + D[e, 2, 1] * e1 + D[e, 2, 2] * e2
            en[e] += 0.5 * w * (s0 * e0 + s1 * e1 + s2 * e2)
            if what == 0:
                continue
            # P = F S
            p00, p01 = f00 * s0 + f01 * s2, f00 * s2 + f01 * s1
            p10, p11 = f10 * s0 + f11 * s2, f10 * s2 + f11 * s1
            for i in range(6):
                gx, gy = G[e, q, i, 0], G[e, q, i, 1]
                fe[e, i, 0] += w * (p00 * gx + p01 * gy)
                fe[e, i, 1] += w * (p10 * gx + p11 * gy)
            if what < 2:
                continue
            for i in range(6):
                gx, gy = G[e, q, i, 0], G[e, q, i, 1]
                B[0, 2 * i], B[0, 2 * i + 1] = f00 * gx, f10 * gx
                B[1, 2 * i], B[1, 2 * i + 1] = f01 * gy, f11 * gy
                B[2, 2 * i], B[2, 2 * i + 1] = f00 * gy + f01 * gx, f10 * gy + f11 * gx
            for v in range(3):
                for k in range(12):
                    DB[v, k] = w * (D[e, v, 0] * B[0, k] + D[e, v, 1] * B[1, k] + D[e, v, 2] * B[2, k])
            for a in range(12):
                for b in range(a, 12):
                    k = B[0, a] * DB[0, b] + B[1, a] * DB[1, b] + B[2, a] * DB[2, b]
                    Ke[e, a, b] += k
            for i in range(6):
                gix, giy = G[e, q, i, 0], G[e, q, i, 1]
                sx, sy = s0 * gix + s2 * giy, s2 * gix + s1 * giy
                for j in range(i, 6):
                    g = w * (sx * G[e, q, j, 0] + sy * G[e, q, j, 1])
                    Ke[e, 2 * i, 2 * j] += g
                    Ke[e, 2 * i + 1, 2 * j + 1] += g
        if what == 2:
            for a in range(12):                    # the upper triangle was summed: mirror it
                for b in range(a):
                    Ke[e, a, b] = Ke[e, b, a]
    return fe, Ke, en


def _tensor(S: np.ndarray) -> np.ndarray:
    """Voigt (..., 3) -> symmetric (..., 2, 2)."""
    return np.stack([np.stack([S[..., 0], S[..., 2]], -1), np.stack([S[..., 2], S[..., 1]], -1)], -2)


# ----------------------------------------------------------------------------- loads that follow the fin

_QUARTER = np.array([[0.0, 1.0], [-1.0, 0.0]])      # R: (t_x, t_y) -> (t_y, -t_x)


def follower_matrix(nodes: np.ndarray, edges: np.ndarray, normals: np.ndarray, pressure) -> sp.csr_matrix:
    """L (2 nn, 2 nn) with f = L x the load of a pressure that stays normal to the deformed
    edges (k, 3) (nodes a, b, midpoint), `normals` (k, 2) the undeformed outward unit normals,
    `pressure` a callable p(eta (q,), k) -> (k, q) over each edge from a (eta = 0) to b (or a
    number). Exact for a pressure linear along each edge (3-point Gauss)."""
    eta, w = gauss_line(3)
    N = p2_edge_shape(eta)                                             # (q, 3): a, b, m
    dN = np.stack([4 * eta - 3, 4 * eta - 1, 4 - 8 * eta], axis=1)     # d/deta
    k = len(edges)
    p = (np.full((k, len(eta)), float(pressure)) if np.isscalar(pressure) else np.asarray(pressure(eta, k)))
    t0 = nodes[edges[:, 1]] - nodes[edges[:, 0]]
    side = np.sign(np.einsum("kd,kd->k", normals, t0 @ _QUARTER.T))    # n0 = side R t0 / |t0|
    Q = -np.einsum("k,kq,q,qa,qb->kab", side, p, w, N, dN)             # (k, 3, 3): f_a = sum_b Q_ab R x_b
    vals = Q[:, :, None, :, None] * _QUARTER[None, None, :, None, :]   # (k, 3, 2, 3, 2)
    rows = (2 * edges[:, :, None] + np.arange(2)[None, None]).reshape(k, 6)
    return asm.scatter(vals.reshape(k, 6, 6), rows, rows, (2 * len(nodes), 2 * len(nodes)))


# ----------------------------------------------------------------------------- fin static, large

@dataclass
class SectionCouple:
    """A couple on the tip section that turns with it: the linear model's traction f_ref (a couple
    M, `system.moment_loads`) turned by the section's rotation phi(x), f = R(phi) f_ref on each
    node. phi is the rotation that best maps the section's undeformed nodes (about their centre)
    onto its deformed ones: phi = atan2(sum X x x, sum X . x). The couple has no resultant in any
    position, and its moment is M while the section keeps its shape. (A pressure linear across
    the tip face along its own normal, the first version, left a net force where the loaded face
    warped: at a half circle 372 N/m, and the curvature 1.4 % short.)"""

    nodes: np.ndarray          # the section's nodes
    X: np.ndarray              # their undeformed positions about their centre (k, 2)
    f: np.ndarray              # f_ref on them (k, 2)

    def _phi(self, x: np.ndarray):
        return section_rotation(self.X, x[self.nodes])

    def load(self, x: np.ndarray, n: int) -> np.ndarray:
        """f (2 n,) at the positions x (nn, 2)."""
        phi = self._phi(x)[0]
        out = np.zeros((n // 2, 2))
        out[self.nodes] = self.f @ _rotation(phi).T
        return out.ravel()

    def stiffness(self, x: np.ndarray, n: int) -> sp.csr_matrix:
        """df/dx (n, n): R'(phi) f_ref (x) dphi/dx, over the section's nodes."""
        phi, c, s = self._phi(x)
        J = np.stack([-self.X[:, 1], self.X[:, 0]], axis=1)
        dphi = (c * J - s * self.X) / (c * c + s * s)                  # (k, 2)
        df = self.f @ _rotation(phi + 0.5 * np.pi).T                     # R'(phi) f_ref
        dofs = (2 * self.nodes[:, None] + np.arange(2)).ravel()
        vals = np.einsum("ka,lb->kalb", df, dphi).reshape(len(dofs), len(dofs))
        rows, cols = np.repeat(dofs, len(dofs)), np.tile(dofs, len(dofs))
        return sp.csr_matrix((vals.ravel(), (rows, cols)), shape=(n, n))


def section_rotation(X: np.ndarray, x: np.ndarray) -> tuple[float, float, float]:
    """(phi, c, s): the rotation phi in (-pi, pi] that best maps a section's undeformed nodes X
    (k, 2), taken about their centre, onto their deformed positions x (k, 2) (least squares:
    phi = atan2(s, c), c = sum X . x, s = sum X x x)."""
    xs = x - x.mean(axis=0)
    c = float(np.sum(X * xs))
    s = float(np.sum(X[:, 0] * xs[:, 1] - X[:, 1] * xs[:, 0]))
    return float(np.arctan2(s, c)), c, s


def _rotation(phi: float) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def static_large(sys_, f_dead: np.ndarray, L: sp.csr_matrix, couple: "SectionCouple | None", tip_nodes: np.ndarray,
                 status=None):
    """`fin static` with `deflection: large` on the strip (`StripSystem.static_large` makes the
    loads): the dead loads f_dead (every dof), the pressure's follower matrix L (f = L x), the tip
    couple turning with the tip section, in load steps with Newton (`nonlinear`). Returns (u on
    every dof, the supports' reactions f_int - f_ext there, info): info holds the load path's
    steps and iterations, the strain energy, the load's work along the path (trapezoids over the
    steps) and the tip section's turn (`section_rotation` of tip_nodes, followed along the path)."""
    from .. import nonlinear as nl
    from ..fem import ordering

    nodes = sys_.u_nodes
    nn = len(nodes)
    free = sys_.u_free
    X = nodes.ravel()
    Lff = L[free][:, free].tocsr()
    tl = sys_.large()
    order = sys_.order("u")

    def full(x):
        u = np.zeros(2 * nn)
        u[free] = x
        return u

    def f_ext(u, lam):
        f = f_dead + L @ (X + u)
        if couple is not None:
            f = f + couple.load((X + u).reshape(-1, 2), 2 * nn)
        return lam * f

    def residual(x, lam):
        u = full(x)
        return tl.force(u.reshape(-1, 2))[free] - f_ext(u, lam)[free]

    def factor(x, lam):
        u = full(x)
        K = tl.tangent(u.reshape(-1, 2))[1]
        if lam and Lff.nnz:
            K = K - lam * Lff
        if lam and couple is not None:
            K = K - lam * couple.stiffness((X + u).reshape(-1, 2), 2 * nn)[free][:, free]
        return ordering.LU(K.tocsr(), order)

    f_ref = f_ext(np.zeros(2 * nn), 1.0)                     # the load on the undeformed fin
    prob = nl.Problem(residual, factor, lambda lam: lam * float(np.linalg.norm(f_ref[free])))
    lu = sys_.factor("K")
    steps = _load_steps(sys_, full(lu.solve(f_ref[free])), tip_nodes)
    path = nl.load_steps(prob, np.zeros(len(free)), steps, status=status, lu=lu)
    u = full(path.final)
    r = tl.force(u.reshape(-1, 2)) - f_ext(u, 1.0)
    r[free] = 0.0
    work = 0.0
    for a, b, xa, xb in zip(path.lam[:-1], path.lam[1:], path.x[:-1], path.x[1:]):   # trapezoids along the path
        ua, ub = full(xa), full(xb)
        work += 0.5 * float((f_ext(ua, a) + f_ext(ub, b)) @ (ub - ua))
    X0 = nodes[tip_nodes] - nodes[tip_nodes].mean(axis=0)
    turns = np.unwrap([section_rotation(X0, nodes[tip_nodes] + full(x).reshape(-1, 2)[tip_nodes])[0] for x in path.x])
    info = {"steps": len(path.lam) - 1, "iterations": int(sum(path.iterations)), "cuts": path.cuts,
            "energy": tl.energy(u.reshape(-1, 2)), "work": work, "rotation": float(turns[-1])}
    return u, r, info


def _load_steps(sys_, u_lin: np.ndarray, tip_nodes: np.ndarray) -> int:
    """Load steps to begin with, from the linear solution: one per tenth of the fin's length of
    tip deflection and one per 0.3 rad of tip rotation (Newton's steps then cut or grow)."""
    U = u_lin.reshape(-1, 2)
    y = sys_.u_nodes[tip_nodes, 1] - sys_.u_nodes[tip_nodes, 1].mean()
    phi = abs(float(np.polyfit(y, U[tip_nodes, 0], 1)[0]))
    L = sys_.case.fin.length
    return int(max(1, np.ceil(np.abs(U[sys_.tip]).max() / (0.1 * L)), np.ceil(phi / 0.3)))
