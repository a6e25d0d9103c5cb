"""The plate under large displacements and rotations, small strains (`fin.deflection: large`):
the MITC4 element of `element` made geometrically exact, a Reissner-Mindlin shell whose
director turns by any angle (Simo & Fox 1989; Dvorkin & Bathe 1984 for the tied shear).

Kinematics. A point of the undeformed mid-plane X = (x, 0, z) moves to x = X + u; the director,
e_y in the undeformed plate, is turned by the rotation vector psi = (beta_z, 0, -beta_x) that lies
in the plate's plane:

    d(beta) = (beta_x s, cos r, beta_z s),   r = |beta|,  s = sin r / r,

so that at small beta d = e_y + (beta_x, 0, beta_z): the linear element's u = u0 + y beta. The
unknowns per node are the linear model's (u_x, u_z, w, beta_x, beta_z): two rotations and no
drilling one, which a director does not have (a rotation about the normal turns nothing the
energy sees). The parametrisation holds while |beta| < pi at every node (a fin folded beyond a
half turn is outside it).

Strains, invariant under a rigid motion (x and d turned together leave them unchanged):

    membrane  eps   = (|x,x|^2 - 1, |x,z|^2 - 1) / 2, x,x . x,z
    bending   kappa = x,x . d,x,  x,z . d,z,  x,x . d,z + x,z . d,x
    shear     gamma = J^-1 (e_xi, e_eta),  e_r = x,r . d  at the MITC4 tying points

with d interpolated bilinearly from the nodes. The laminate's law is the linear model's, [N; M]
= [A B; B D] [eps; kappa], Q = A_s gamma, and the energy int (eps N + kappa M + gamma Q) / 2 dA.
At u = 0, beta = 0 every strain is the linear one: the tangent is the linear K, to round-off.
f_int = int B^T sigma and K_t = int B^T C B + sum_k sigma_k H_k (B, H the strains' first and second
derivatives), in one numba loop over the elements, the 2 x 2 Gauss points of the linear element.

Loads (`fin static`): the tip force and the weight dead; the tip moment on beta_x as in the
linear model, which is the couple about the span axis that turns with the tip while the bending
stays in the x-y plane (a planar rotation about a fixed axis: the moment's work is M times the
turn); the pressure on the top face along its deformed normal, f_i = p int N_i (x,xi x x,eta)
dxi deta, with its (unsymmetric) stiffness.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp

from ..fem import assembly as asm
from . import element as el

DOF = 5
_GP, _GW = el.gauss(2)
_TYING = np.array([[0.0, 1.0], [0.0, -1.0], [-1.0, 0.0], [1.0, 0.0]])     # A, C (e_xi); B, D (e_eta)


@dataclass
class LargePlate:
    """The plate's internal force and tangent at a displacement of every dof (nn * 5,).

    X (ne, 4, 2): the elements' nodes (x, z); C (ne, 8, 8): the laminate's [A B 0; B D 0; 0 0 A_s]
    of each; pattern: `asm.Pattern` of the quads on every node; free: the free dofs."""

    quads: np.ndarray
    X: np.ndarray
    C: np.ndarray
    n_nodes: int
    pattern: asm.Pattern
    free: np.ndarray

    @classmethod
    def of(cls, mesh, laminates: dict, pattern: asm.Pattern, free: np.ndarray) -> "LargePlate":
        A, B, D, As = (laminates[k] for k in ("A", "B", "D", "As"))
        ne = len(mesh.quads)
        C = np.zeros((ne, 8, 8))
        C[:, :3, :3], C[:, :3, 3:6], C[:, 3:6, :3], C[:, 3:6, 3:6] = A, B, B, D
        C[:, 6:, 6:] = As
        return cls(mesh.quads, np.ascontiguousarray(mesh.points[mesh.quads]), C, len(mesh.points), pattern, free)

    def _elements(self, u: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(u.reshape(-1, DOF)[self.quads].reshape(len(self.quads), 4 * DOF))

    def energy(self, u: np.ndarray) -> float:
        return float(_kernel(self._elements(u), self.X, self.C, 0)[2].sum())

    def force(self, u: np.ndarray) -> np.ndarray:
        """f_int on every dof (nn * 5,)."""
        fe = _kernel(self._elements(u), self.X, self.C, 1)[0]
        dofs = (DOF * self.quads[:, :, None] + np.arange(DOF)).ravel()
        return np.bincount(dofs, fe.ravel(), minlength=DOF * self.n_nodes)

    def tangent(self, u: np.ndarray) -> tuple[np.ndarray, sp.csr_matrix]:
        """(f_int on every dof, K_t on every dof)."""
        fe, Ke, _ = _kernel(self._elements(u), self.X, self.C, 2)
        dofs = (DOF * self.quads[:, :, None] + np.arange(DOF)).ravel()
        f = np.bincount(dofs, fe.ravel(), minlength=DOF * self.n_nodes)
        return f, self.pattern.vector(lambda c, d: Ke[:, c::DOF, d::DOF], DOF)

    # -- on the free dofs, element by element (the reduced model's, `hyperreduced`)

    @property
    def rotation_dofs(self) -> np.ndarray:
        """The free dofs that are the director's rotations beta_x, beta_z."""
        return np.isin(self.free % DOF, (3, 4))

    @property
    def element_dofs(self) -> np.ndarray:
        m = asm.reduced_numbering(DOF * self.n_nodes, self.free)
        return m[(DOF * self.quads[:, :, None] + np.arange(DOF)).reshape(len(self.quads), 4 * DOF)]

    def kernel(self, elements: np.ndarray):
        X, C = np.ascontiguousarray(self.X[elements]), np.ascontiguousarray(self.C[elements])

        def on(ue: np.ndarray, tangent: bool):
            fe, Ke, _ = _kernel(np.ascontiguousarray(ue), X, C, 2 if tangent else 1)
            return fe, (Ke if tangent else None)

        return on

    def force_free(self, x: np.ndarray) -> np.ndarray:
        u = np.zeros(DOF * self.n_nodes)
        u[self.free] = x
        return self.force(u)[self.free]

    def tangent_free(self, x: np.ndarray) -> sp.csr_matrix:
        u = np.zeros(DOF * self.n_nodes)
        u[self.free] = x
        return self.tangent(u)[1][self.free][:, self.free].tocsr()


def director(b: np.ndarray) -> np.ndarray:
    """d(beta) (..., 3) of the module docstring, beta (..., 2)."""
    r = np.linalg.norm(b, axis=-1)
    s = np.where(r < 1e-4, 1 - r ** 2 / 6, np.sin(r) / np.where(r < 1e-4, 1.0, r))
    return np.stack([b[..., 0] * s, np.cos(r), b[..., 1] * s], axis=-1)


@numba.njit(cache=True, inline="always")
def _dir(bx, bz, d, dd, d2):
    """The director d (3,), dd = dd/dbeta (3, 2) and d2 = d2d/dbeta^2 (3, 2, 2) at (beta_x, beta_z)."""
    r2 = bx * bx + bz * bz
    r = np.sqrt(r2)
    if r < 1e-2:
        f = 1.0 - r2 / 6.0 + r2 * r2 / 120.0
        h = -1.0 / 3.0 + r2 / 30.0 - r2 * r2 / 840.0
        hh = 1.0 / 15.0 - r2 / 210.0
    else:
        sr, cr = np.sin(r), np.cos(r)
        f = sr / r
        h = (r * cr - sr) / (r2 * r)
        hh = (3.0 * sr - 3.0 * r * cr - r2 * sr) / (r2 * r2 * r)
    b = (bx, bz)
    d[0], d[1], d[2] = bx * f, np.cos(r), bz * f
    for k in range(2):
        dd[0, k] = (f if k == 0 else 0.0) + bx * b[k] * h
        dd[2, k] = (f if k == 1 else 0.0) + bz * b[k] * h
        dd[1, k] = -f * b[k]
    for k in range(2):
        for m in range(2):
            dkm = 1.0 if k == m else 0.0
            # d_x = b_x f: h b_m delta_xk + h (delta_xm b_k + b_x delta_km) + b_x b_k b_m hh
            d2[0, k, m] = h * b[m] * (1.0 if k == 0 else 0.0) + h * ((1.0 if m == 0 else 0.0) * b[k] + bx * dkm) \
                + bx * b[k] * b[m] * hh
            d2[2, k, m] = h * b[m] * (1.0 if k == 1 else 0.0) + h * ((1.0 if m == 1 else 0.0) * b[k] + bz * dkm) \
                + bz * b[k] * b[m] * hh
            d2[1, k, m] = -(h * b[k] * b[m] + f * dkm)


@numba.njit(cache=True, inline="always")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


# dof index of each 3D component of a node's displacement (x, y, z) = (u_x, w, u_z), and of beta
_UC = (0, 2, 1)
_BC = (3, 4)


CHUNKS = 8                  # the kernel's element chunks, shared out among the threads


@numba.njit(cache=True, parallel=True)
def _kernel(ue, X, C, what):
    """Per element (ue (ne, 20) node-major (u_x, u_z, w, beta_x, beta_z)): f_e (ne, 20), with
    what = 2 the tangent K_e (ne, 20, 20), and the strain energy (ne,); the elements in CHUNKS
    chunks over the threads."""
    ne = ue.shape[0]
    fe = np.zeros((ne, 20))
    Ke = np.zeros((ne if what == 2 else 0, 20, 20))
    en = np.zeros(ne)
    for c in numba.prange(CHUNKS):
        _span(ue, X, C, what, c * ne // CHUNKS, (c + 1) * ne // CHUNKS, fe, Ke, en)
    return fe, Ke, en


@numba.njit(cache=True)
def _span(ue, X, C, what, lo, hi, fe, Ke, en):
    """`_kernel` on the elements lo to hi - 1, into fe, Ke, en; its scratch its own."""
    gp = np.array([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]]) / np.sqrt(3.0)
    xin = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    tying = np.array([[0.0, 1.0], [0.0, -1.0], [-1.0, 0.0], [1.0, 0.0]])
    d = np.zeros((4, 3))
    dmy = np.zeros(4)
    dd = np.zeros((4, 3, 2))
    d2 = np.zeros((4, 3, 2, 2))
    g = np.zeros((8, 20))
    sig = np.zeros(8)
    e = np.zeros(8)
    # the tying points' covariant shears: value, gradient, and the pieces of their Hessian
    et = np.zeros(4)
    gt = np.zeros((4, 20))
    xr_t = np.zeros((4, 3))
    dt_t = np.zeros((4, 3))
    Nt = np.zeros((4, 4))
    dNt = np.zeros((4, 4))      # dN_i / dxi_r at tying point t (r = 0 for A, C; 1 for B, D)
    wt = np.zeros(4)
    dNx, dNz, N, dxi, deta = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4)
    ux, uz, ddx, ddz, xx, xz = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    cs = np.zeros((2, 4))
    for t in range(4):
        for i in range(4):
            Nt[t, i] = 0.25 * (1 + tying[t, 0] * xin[i, 0]) * (1 + tying[t, 1] * xin[i, 1])
            if t < 2:
                dNt[t, i] = 0.25 * xin[i, 0] * (1 + tying[t, 1] * xin[i, 1])
            else:
                dNt[t, i] = 0.25 * xin[i, 1] * (1 + tying[t, 0] * xin[i, 0])
    for el_ in range(lo, hi):
        for t in range(4):
            wt[t] = 0.0
        for i in range(4):
            _dir(ue[el_, 5 * i + 3], ue[el_, 5 * i + 4], d[i], dd[i], d2[i])
            r = np.sqrt(ue[el_, 5 * i + 3] ** 2 + ue[el_, 5 * i + 4] ** 2)
            dmy[i] = -2.0 * np.sin(0.5 * r) ** 2             # d_y - 1, without the cancellation
        # tying points
        for t in range(4):
            r = 0 if t < 2 else 1
            Xr0 = 0.0
            Xr2 = 0.0
            for i in range(4):
                Xr0 += dNt[t, i] * X[el_, i, 0]
                Xr2 += dNt[t, i] * X[el_, i, 1]
            xr = xr_t[t]
            xr[0], xr[1], xr[2] = Xr0, 0.0, Xr2
            dv = dt_t[t]
            dv[0] = dv[1] = dv[2] = 0.0
            dvm = 0.0                            # sum N_t (d_y - 1)
            for i in range(4):
                for c in range(3):
                    xr[c] += dNt[t, i] * ue[el_, 5 * i + _UC[c]]
                    dv[c] += Nt[t, i] * d[i, c]
                dvm += Nt[t, i] * dmy[i]
            et[t] = xr[0] * dv[0] + xr[1] * (1.0 + dvm) + xr[2] * dv[2]    # reference X,r . e_y = 0
            for k in range(20):
                gt[t, k] = 0.0
            for i in range(4):
                for c in range(3):
                    gt[t, 5 * i + _UC[c]] = dNt[t, i] * dv[c]
                for k in range(2):
                    s_ = 0.0
                    for c in range(3):
                        s_ += xr[c] * dd[i, c, k]
                    gt[t, 5 * i + _BC[k]] = Nt[t, i] * s_
        for q in range(4):
            xi, eta = gp[q, 0], gp[q, 1]
            # shape gradients
            for i in range(4):
                N[i] = 0.25 * (1 + xi * xin[i, 0]) * (1 + eta * xin[i, 1])
                dxi[i] = 0.25 * xin[i, 0] * (1 + eta * xin[i, 1])
                deta[i] = 0.25 * xin[i, 1] * (1 + xi * xin[i, 0])
            j00 = j01 = j10 = j11 = 0.0          # J[r, s] = dX_s / dxi_r
            for i in range(4):
                j00 += dxi[i] * X[el_, i, 0]
                j01 += dxi[i] * X[el_, i, 1]
                j10 += deta[i] * X[el_, i, 0]
                j11 += deta[i] * X[el_, i, 1]
            det = j00 * j11 - j01 * j10
            i00, i01, i10, i11 = j11 / det, -j01 / det, -j10 / det, j00 / det      # inv[s, r] = dxi_r / dX_s
            for i in range(4):
                dNx[i] = i00 * dxi[i] + i01 * deta[i]
                dNz[i] = i10 * dxi[i] + i11 * deta[i]
            w = abs(det)                         # the 2 x 2 rule's weights are 1
            for c in range(3):                   # du/dx, du/dz: the strains from them, not from |x,x|^2 - 1,
                ux[c] = uz[c] = ddx[c] = ddz[c] = 0.0   # whose cancellation leaves A times 1e-16 against the bending
            for i in range(4):
                for c in range(3):
                    ux[c] += dNx[i] * ue[el_, 5 * i + _UC[c]]
                    uz[c] += dNz[i] * ue[el_, 5 * i + _UC[c]]
                    dm = dmy[i] if c == 1 else d[i, c]      # d - e_y: the same gradient, no cancellation
                    ddx[c] += dNx[i] * dm
                    ddz[c] += dNz[i] * dm
            xx[0], xx[1], xx[2] = 1.0 + ux[0], ux[1], ux[2]
            xz[0], xz[1], xz[2] = uz[0], uz[1], 1.0 + uz[2]
            e[0] = ux[0] + 0.5 * _dot(ux, ux)
            e[1] = uz[2] + 0.5 * _dot(uz, uz)
            e[2] = ux[2] + uz[0] + _dot(ux, uz)
            e[3] = _dot(xx, ddx)
            e[4] = _dot(xz, ddz)
            e[5] = _dot(xx, ddz) + _dot(xz, ddx)
            # MITC4: e_xi = (1 + eta)/2 e(A) + (1 - eta)/2 e(C), e_eta = (1 - xi)/2 e(B) + (1 + xi)/2 e(D);
            # gamma_s = inv[s, 0] e_xi + inv[s, 1] e_eta
            cA, cC, cB, cD = 0.5 * (1 + eta), 0.5 * (1 - eta), 0.5 * (1 - xi), 0.5 * (1 + xi)
            cs[0, 0], cs[0, 1], cs[0, 2], cs[0, 3] = i00 * cA, i00 * cC, i01 * cB, i01 * cD
            cs[1, 0], cs[1, 1], cs[1, 2], cs[1, 3] = i10 * cA, i10 * cC, i11 * cB, i11 * cD
            e[6] = cs[0, 0] * et[0] + cs[0, 1] * et[1] + cs[0, 2] * et[2] + cs[0, 3] * et[3]
            e[7] = cs[1, 0] * et[0] + cs[1, 1] * et[1] + cs[1, 2] * et[2] + cs[1, 3] * et[3]
            for a in range(8):
                s_ = 0.0
                for b in range(8):
                    s_ += C[el_, a, b] * e[b]
                sig[a] = s_
            en[el_] += 0.5 * w * (e[0] * sig[0] + e[1] * sig[1] + e[2] * sig[2] + e[3] * sig[3] + e[4] * sig[4]
                                  + e[5] * sig[5] + e[6] * sig[6] + e[7] * sig[7])
            if what == 0:
                continue
            # first derivatives g[k, dof]
            for a in range(8):
                for k in range(20):
                    g[a, k] = 0.0
            for i in range(4):
                for c in range(3):
                    k = 5 * i + _UC[c]
                    g[0, k] = dNx[i] * xx[c]
                    g[1, k] = dNz[i] * xz[c]
                    g[2, k] = dNx[i] * xz[c] + dNz[i] * xx[c]
                    g[3, k] = dNx[i] * ddx[c]
                    g[4, k] = dNz[i] * ddz[c]
                    g[5, k] = dNx[i] * ddz[c] + dNz[i] * ddx[c]
                for m in range(2):
                    k = 5 * i + _BC[m]
                    ax = az = 0.0
                    for c in range(3):
                        ax += xx[c] * dd[i, c, m]
                        az += xz[c] * dd[i, c, m]
                    g[3, k] = dNx[i] * ax
                    g[4, k] = dNz[i] * az
                    g[5, k] = dNz[i] * ax + dNx[i] * az
            for s in range(2):
                for k in range(20):
                    g[6 + s, k] = cs[s, 0] * gt[0, k] + cs[s, 1] * gt[1, k] + cs[s, 2] * gt[2, k] + cs[s, 3] * gt[3, k]
            for k in range(20):
                s_ = 0.0
                for a in range(8):
                    s_ += g[a, k] * sig[a]
                fe[el_, k] += w * s_
            if what < 2:
                continue
            # material part: g^T C g
            for k in range(20):
                for a in range(8):
                    Cg = 0.0
                    for b in range(8):
                        Cg += C[el_, a, b] * g[b, k]
                    e[a] = Cg                       # reuse as C g[:, k]
                for l in range(k, 20):
                    s_ = 0.0
                    for a in range(8):
                        s_ += g[a, l] * e[a]
                    Ke[el_, k, l] += w * s_
            # geometric part: sum_k sigma_k H_k
            for i in range(4):
                for j in range(4):
                    # membrane uu: sigma0 dNx_i dNx_j + sigma1 dNz_i dNz_j + sigma2 (dNx_i dNz_j + dNz_i dNx_j)
                    huu = sig[0] * dNx[i] * dNx[j] + sig[1] * dNz[i] * dNz[j] + sig[2] * (dNx[i] * dNz[j] + dNz[i] * dNx[j])
                    for c in range(3):
                        a, b = 5 * i + _UC[c], 5 * j + _UC[c]
                        if b >= a:                      # the upper triangle (its mirror at the end)
                            Ke[el_, a, b] += w * huu
                    # bending u_i b_j: sigma3 dNx_i dNx_j dd_j + sigma4 dNz_i dNz_j dd_j + sigma5 (dNx_i dNz_j + dNz_i dNx_j) dd_j
                    cub = sig[3] * dNx[i] * dNx[j] + sig[4] * dNz[i] * dNz[j] + sig[5] * (dNx[i] * dNz[j] + dNz[i] * dNx[j])
                    for c in range(3):
                        for m in range(2):
                            a, b = 5 * i + _UC[c], 5 * j + _BC[m]
                            v = w * cub * dd[j, c, m]
                            if b >= a:
                                Ke[el_, a, b] += v
                            else:
                                Ke[el_, b, a] += v
            # bending b_j b_j: sum_c (sigma3 dNx_j xx + sigma4 dNz_j xz + sigma5 (dNz_j xx + dNx_j xz))_c d2_j[c]
            for j in range(4):
                for m in range(2):
                    for n in range(m, 2):
                        s_ = 0.0
                        for c in range(3):
                            s_ += (sig[3] * dNx[j] * xx[c] + sig[4] * dNz[j] * xz[c]
                                   + sig[5] * (dNz[j] * xx[c] + dNx[j] * xz[c])) * d2[j, c, m, n]
                        Ke[el_, 5 * j + _BC[m], 5 * j + _BC[n]] += w * s_
            # shear: the tying points' Hessians weighted by the shear resultants
            for t in range(4):
                wt[t] += w * (sig[6] * cs[0, t] + sig[7] * cs[1, t])
        if what == 2:
            for t in range(4):
                for i in range(4):
                    for j in range(4):
                        for c in range(3):
                            for m in range(2):
                                # u_i b_j: dN_i,r(t) N_j(t) dd_j
                                a, b = 5 * i + _UC[c], 5 * j + _BC[m]
                                v = wt[t] * dNt[t, i] * Nt[t, j] * dd[j, c, m]
                                if b >= a:
                                    Ke[el_, a, b] += v
                                else:
                                    Ke[el_, b, a] += v
                    for m in range(2):
                        for n in range(m, 2):
                            s_ = 0.0
                            for c in range(3):
                                s_ += xr_t[t, c] * d2[i, c, m, n]
                            Ke[el_, 5 * i + _BC[m], 5 * i + _BC[n]] += wt[t] * Nt[t, i] * s_
            for a in range(20):
                for b in range(a):
                    Ke[el_, a, b] = Ke[el_, b, a]


def pressure_load(mesh, u: np.ndarray, p: float, stiffness: bool = False):
    """The pressure p [Pa] on the top face along its deformed normal: f_i = p int N_i (x,xi x x,eta)
    dxi deta on the w, u_x, u_z dofs (every dof, nn * 5), and with `stiffness` df/du (sparse)."""
    pts, w = el.gauss(3)
    N, dN = el.shape(pts)
    X = mesh.points[mesh.quads]                                        # (ne, 4, 2)
    U = u.reshape(-1, DOF)[mesh.quads]                                 # (ne, 4, 5)
    x = np.stack([X[..., 0] + U[..., 0], U[..., 2], X[..., 1] + U[..., 1]], axis=-1)   # (ne, 4, 3)
    xr = np.einsum("qir,eic->eqrc", dN, x)                              # (ne, q, 2, 3): x,xi and x,eta
    n = np.cross(xr[:, :, 0], xr[:, :, 1])                              # (ne, q, 3)
    fe = p * np.einsum("q,qi,eqc->eic", w, N, n)                        # (ne, 4, 3)
    comp = np.array([0, 2, 1])                                          # x, y, z -> dof u_x, w, u_z
    f = np.zeros((len(mesh.points), DOF))
    for c in range(3):
        np.add.at(f[:, comp[c]], mesh.quads, fe[..., c])
    if not stiffness:
        return f.ravel(), None
    # d n / d x_j = dN_j,xi [e] x x,eta - ... : n = x,xi x x,eta, dn = dx,xi x x,eta + x,xi x dx,eta
    def skew(v):
        z = np.zeros(v.shape[:-1])
        return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1), np.stack([v[..., 2], z, -v[..., 0]], -1),
                         np.stack([-v[..., 1], v[..., 0], z], -1)], -2)
    Sa, Sb = skew(xr[:, :, 0]), skew(xr[:, :, 1])                       # a x v = S(a) v
    # dn/dx_j = dN_j,xi (-S(x,eta)) + dN_j,eta S(x,xi)
    dn = -np.einsum("qj,eqab->eqjab", dN[:, :, 0], Sb) + np.einsum("qj,eqab->eqjab", dN[:, :, 1], Sa)
    Ke = p * np.einsum("q,qi,eqjab->eiajb", w, N, dn)                   # (ne, 4, 3, 4, 3)
    rows = DOF * mesh.quads[:, :, None] + comp[None, None, :]           # (ne, 4, 3)
    R = np.broadcast_to(rows[:, :, :, None, None], Ke.shape).ravel()
    Cc = np.broadcast_to(rows[:, None, None, :, :], Ke.shape).ravel()
    n_dof = DOF * len(mesh.points)
    return f.ravel(), sp.csr_matrix((Ke.ravel(), (R, Cc)), shape=(n_dof, n_dof))
