"""The reduced model of the coupled fin-water system for the time response (`dynamic.solver: reduced`).

The full model (`dynamic.py`) is

    M_g x'' + C_g x' + K_g x = B c(t),   x = [u; p],
    M_g = [M 0; -C^T Q],   C_g = [Cs 0; 0 Bw],   K_g = [K C; 0 H],   B = [fs_basis; fp_basis]^T,

with c(t) the four load coefficients of the moving frame (`Motion.load_coefficients`),
Cs = alpha M + beta K (Rayleigh) and Bw the absorbing sides. What is kept of a run (thrust,
lift, moment, the tip) are a few rows applied to x, and the excitation (0.225 Hz and its
harmonics) lies far below all but the lowest modes: the response lives in a small space.

- Basis: the moments of the transfer function (s^2 M_g + s C_g + K_g)^-1 B about s = 0,
  r_0 = K_g^-1 B, r_k = -K_g^-1 (C_g r_{k-1} + M_g r_{k-2}), a second-order Krylov space
  (block Arnoldi on its linearisation [r_k; r_{k-1}]). Rayleigh damping adds no direction
  (K^-1 Cs = alpha K^-1 M + beta I), so without absorbing sides the recurrence is the plain
  r_k = K_g^-1 M_g r_{k-1} (load-dependent Ritz vectors). An initial state that is not a load
  response (x0, v0) starts the space beside r_0. K_g is block upper triangular: a solve is
  one back-substitution with the factors of H and one with those of K (`modal.static_response`),
  the factors `fin modal` makes; there is no LU of the coupled matrix.
- Fields kept apart: each Krylov vector is split into its fin and its water part, each part
  orthonormalised in its own energy (K for u, Q for p): V = diag(V_u, V_p). The two fields
  differ by some 13 decades and never meet in one inner product.
- Projection: Galerkin on the split basis. The reduced system keeps the full one's block
  structure, M_r = [Mu 0; -Cc^T Qr], K_r = [Ku Cc; 0 Hr], C_r = [Cu 0; 0 Br] with symmetric
  positive (semi-)definite blocks: it is a fin-water system of its own, whose energy the
  Rayleigh and absorbing terms can only dissipate, so no reduced model is unstable. With its
  own tau_r = [I 0; -Hr^-1 Cc^T, Hr^-1 Qr] (the full model's tau = [I 0; -H^-1 C^T, H^-1 Q]
  in reduced form) it becomes tau_r^T M_r z'' + ... with tau_r^T K_r = diag(Ku, Qr) and
  tau_r^T M_r = [Mu + Cc Hr^-1 Cc^T, -Cc Hr^-1 Qr; -Qr Hr^-1 Cc^T, Qr Hr^-1 Qr] symmetric
  positive definite. (A Petrov-Galerkin test space tau V gives the same symmetric forms but
  projects the absorbing term into a damping matrix with an indefinite symmetric part: a
  pool mode started in the water then grew by 1e12 in 30 ms.)
- Size: blocks are added until the outputs of the k-block and the (k+1)-block models differ
  by less than `dynamic.tolerance` of each series' peak over the run; the k-block model is
  the answer and that difference its error estimate (the (k+1)-block model is closer to the
  full one, so the difference measures the k-block model's own error).

- Time step: the modes of the reduced system that the step resolves (omega dt <= 1) are
  integrated by the case's scheme (`dynamic.StepCoefficients`), as a dense affine recurrence
  y_{n+1} = Phi y_n + Gamma g_{n+1-alpha_f}; the others, which the step can neither resolve
  nor, started out of equilibrium, keep from ringing at its Nyquist frequency, follow the
  load quasi-statically (mode acceleration, `Condensed`). The pool's acoustic modes (181 Hz
  and up) are among them at dt = 0.01 s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la

from .dynamic import AlphaParameters, Motion, StepCoefficients, histories, scheme_parameters
from .modal import SolverError, static_response
from .model import System

MAX_BLOCKS = 40           # Krylov blocks before the basis stops growing
CHECK_STEPS = 20000       # candidate bases are compared over at most this many steps
DEFLATION = 1e-10         # a new direction shorter than this (relative) is dropped
RESOLVED = 1.0            # modes with omega dt above this follow the load quasi-statically


# ----------------------------------------------------------------------------- the full model

class Model:
    """The full model's operators as the reduction needs them, for a System with or without
    water. States and products are lists of per-field arrays (n_f,) or (n_f, k): the fin
    displacement u, then the water pressure p [Pa]."""

    def __init__(self, sys_: System, mass_damping: float = 0.0, stiffness_damping: float = 0.0,
                 loads: list[np.ndarray] | None = None):
        self.sys = sys_
        self.water = sys_.has_water
        if self.water and not any(v == "free" for v in sys_.case.pool.boundaries.values()):
            raise SolverError("the reduced dynamic solver needs a free pool side (H regular); "
                              "set dynamic.solver: full for a closed pool")
        self.alpha, self.beta = mass_damping, stiffness_damping
        self.absorbing = self.water and sys_.B is not None
        if loads is None:
            loads = [sys_.fs_basis.T, sys_.fp_basis.T] if self.water else [sys_.fs_basis.T]
        self.loads = [np.asarray(b, float).reshape(b.shape[0], -1) for b in loads]
        self.energy = [sys_.K, sys_.Q] if self.water else [sys_.K]
        self.sizes = [e.shape[0] for e in self.energy]

    @property
    def rayleigh(self) -> bool:
        return bool(self.alpha or self.beta)

    def solve(self, X: list) -> list:
        """K_g^-1 X (block back-substitution, H then K)."""
        if self.water:
            u, p = static_response(self.sys, X[0], X[1])
            return [u, p]
        return [self.sys.factor("K").solve(X[0])]

    def mul_M(self, X: list) -> list:
        """M_g X = [M u; Q p - C^T u]."""
        s = self.sys
        if self.water:
            return [s.M @ X[0], s.Q @ X[1] - s.C.T @ X[0]]
        return [s.M @ X[0]]

    def mul_C(self, X: list) -> list:
        """C_g X = [(alpha M + beta K) u; Bw p]."""
        s = self.sys
        fin = self.alpha * (s.M @ X[0]) + self.beta * (s.K @ X[0])
        if self.water:
            return [fin, s.B @ X[1] if self.absorbing else np.zeros_like(X[1])]
        return [fin]


# ----------------------------------------------------------------------------- growing arrays

class Columns:
    """A growing (n, m) array of columns (column-major, so that a column block is contiguous)."""

    def __init__(self, n: int):
        self.a = np.empty((n, 16), order="F")
        self.m = 0

    def add(self, X: np.ndarray) -> None:
        k = X.shape[1]
        if self.m + k > self.a.shape[1]:
            a = np.empty((self.a.shape[0], max(2 * self.a.shape[1], self.m + k)), order="F")
            a[:, :self.m] = self.a[:, :self.m]
            self.a = a
        self.a[:, self.m:self.m + k] = X
        self.m += k

    @property
    def v(self) -> np.ndarray:
        return self.a[:, :self.m]


class _Gram:
    """L^T R for column sets L, R that grow: only the new rows and columns are computed."""

    def __init__(self, L: Columns, R: Columns):
        self.L, self.R = L, R
        self.G = np.zeros((0, 0))

    def update(self) -> np.ndarray:
        ol, orr = self.G.shape
        ml, mr = self.L.m, self.R.m
        if (ml, mr) != (ol, orr):
            G = np.empty((ml, mr))
            G[:ol, :orr] = self.G
            if ml > ol:
                G[ol:, :] = self.L.a[:, ol:ml].T @ self.R.v
            if mr > orr:
                G[:ol, orr:] = self.L.a[:, :ol].T @ self.R.a[:, orr:mr]
            self.G = G
        return self.G


def orthonormalise(X: np.ndarray, V: Columns, EV: Columns, E) -> tuple[np.ndarray, np.ndarray]:
    """E-orthonormalise the columns of X against V (E-orthonormal, EV = E V) and each other by
    classical Gram-Schmidt twice; columns that shrink below DEFLATION of their length are
    dropped. Returns the accepted columns and E times them."""
    keep, ekeep = [], []
    for j in range(X.shape[1]):
        x = X[:, j].copy()
        ex = E @ x
        n0 = np.sqrt(max(x @ ex, 0.0))
        if n0 == 0.0:
            continue
        for _ in range(2):
            if V.m:
                x -= V.v @ (EV.v.T @ x)
            for y, ey in zip(keep, ekeep):
                x -= y * (ey @ x)
            ex = E @ x
        n1 = np.sqrt(max(x @ ex, 0.0))
        if n1 <= DEFLATION * n0:
            continue
        keep.append(x / n1)
        ekeep.append(ex / n1)
    if not keep:
        return np.zeros((X.shape[0], 0)), np.zeros((X.shape[0], 0))
    return np.column_stack(keep), np.column_stack(ekeep)


# ----------------------------------------------------------------------------- the basis

class Basis:
    """The split basis diag(V_u, V_p) and the Gram matrices its reduced model is made of, grown
    one Krylov block at a time; `reduced(k)` gives the model of the first k blocks."""

    def __init__(self, model: Model, out_rows: list[np.ndarray], quadratic: dict | None = None):
        """out_rows: per field the rows of the linear outputs; quadratic (3D): outputs
        p^T J^T diag(w) S_k u, {"J": (g, np), "w": (g,), "S": [(g, nu), ...]} (the pressure
        jump and the plate's slopes at its quadrature points)."""
        self.model = model
        self.quadratic = quadratic
        if quadratic is not None:
            g = quadratic["J"].shape[0]
            self.JV = Columns(g)                               # J V_p
            self.SV = [Columns(g) for _ in quadratic["S"]]     # S_k V_u
        s = model.sys
        self.nf = len(model.sizes)
        self.V = [Columns(n) for n in model.sizes]
        self.EV = [Columns(n) for n in model.sizes]           # K V_u, Q V_p
        self.blocks = [(0,) * self.nf]                          # columns per field after each block
        self.MV = Columns(model.sizes[0])                      # M V_u
        self.grams = {"VMV": _Gram(self.V[0], self.MV), "VKV": _Gram(self.V[0], self.EV[0])}
        self.out_rows = out_rows                                # per field (r_f, n_f)
        if model.water:
            npr = model.sizes[1]
            self.CtV = Columns(npr)                            # C^T V_u
            self.HV = Columns(npr)                             # H V_p
            self.BV = Columns(npr)                             # Bw V_p
            self.grams.update({"VCtV": _Gram(self.V[1], self.CtV), "VQV": _Gram(self.V[1], self.EV[1]),
                               "VHV": _Gram(self.V[1], self.HV), "VBV": _Gram(self.V[1], self.BV)})

    @property
    def size(self) -> int:
        return sum(V.m for V in self.V)

    def add(self, X: list) -> None:
        """Add the directions of a block of states X (per field (n_f, b)) and close the block."""
        m, s = self.model, self.model.sys
        for f in range(self.nf):
            Y, EY = orthonormalise(X[f], self.V[f], self.EV[f], m.energy[f])
            if not Y.shape[1]:
                continue
            self.V[f].add(Y)
            self.EV[f].add(EY)
            if f == 0:
                self.MV.add(s.M @ Y)
                if m.water:
                    self.CtV.add(s.C.T @ Y)
                if self.quadratic is not None:
                    for S, SV in zip(self.quadratic["S"], self.SV):
                        SV.add(S @ Y)
            else:
                self.HV.add(s.H @ Y)
                self.BV.add(s.B @ Y if m.absorbing else np.zeros_like(Y))
                if self.quadratic is not None:
                    self.JV.add(self.quadratic["J"] @ Y)
        for g in self.grams.values():
            g.update()
        self.blocks.append(tuple(V.m for V in self.V))

    def reduced(self, k: int | None = None) -> "Reduced":
        """The reduced model of the first k blocks (all of them by default).

        Galerkin on the split basis keeps the full model's block structure,
            M_r = [Mu 0; -Cc^T Qr],  K_r = [Ku Cc; 0 Hr],  C_r = [Cu 0; 0 Br],  F_r = V^T B,
        (Mu = V_u^T M V_u, Cc = V_u^T C V_p, ...): a fin-water system of its own, stable for the
        same reason as the full one (its energy is dissipated by Cu and Br). Its own
        tau_r = [I 0; -Hr^-1 Cc^T, Hr^-1 Qr] turns it into the equivalent symmetric system
        tau_r^T M_r (positive definite), tau_r^T K_r = diag(Ku, Qr) that `Reduced` holds."""
        k = len(self.blocks) - 1 if k is None else k
        cols = list(self.blocks[k])
        mu = cols[0]
        G, m = {n: g.G for n, g in self.grams.items()}, self.model
        Mu, Ku = G["VMV"][:mu, :mu], G["VKV"][:mu, :mu]
        Cu = (m.alpha * Mu + m.beta * Ku) if m.rayleigh else None
        Fu = self.V[0].a[:, :mu].T @ m.loads[0]
        if not m.water:
            M, K, C, F = Mu, Ku, Cu, Fu
        else:
            mp = cols[1]
            Cc = G["VCtV"][:mp, :mu].T
            Qr, Hr = G["VQV"][:mp, :mp], G["VHV"][:mp, :mp]
            Fp = self.V[1].a[:, :mp].T @ m.loads[1]
            hl = la.cho_factor(0.5 * (Hr + Hr.T))
            A = la.cho_solve(hl, Cc.T)                    # Hr^-1 Cc^T
            Bq = la.cho_solve(hl, Qr)                     # Hr^-1 Qr
            # tau_r^T = [I, -A^T; 0, Bq^T] applied to M_r, K_r, C_r, F_r.
            M = np.block([[Mu + A.T @ Cc.T, -A.T @ Qr], [-Bq.T @ Cc.T, Bq.T @ Qr]])
            K = np.block([[Ku, np.zeros((mu, mp))], [np.zeros((mp, mu)), Qr]])
            C = None
            if m.absorbing or m.rayleigh:
                Br = G["VBV"][:mp, :mp]
                Cuu = Cu if Cu is not None else np.zeros((mu, mu))
                C = np.block([[Cuu, -A.T @ Br], [np.zeros((mp, mu)), Bq.T @ Br]])
            F = np.vstack([Fu - A.T @ Fp, Bq.T @ Fp])
        outs = [rows @ V.a[:, :c] for rows, V, c in zip(self.out_rows, self.V, cols)]
        quad = []
        if self.quadratic is not None:          # z_p^T Qk z_u
            w, JV = self.quadratic["w"], self.JV.a[:, :cols[1]]
            quad = [(JV * w[:, None]).T @ SV.a[:, :mu] for SV in self.SV]
        return Reduced(0.5 * (M + M.T), C, 0.5 * (K + K.T), F, la.block_diag(*outs), cols, self, quad)

    def project_state(self, x: list, cols) -> np.ndarray:
        """z of the E-orthogonal projection of a full state x (per field) on the basis: exact
        for x in the span."""
        grams = [self.grams["VKV"].G] + ([self.grams["VQV"].G] if self.model.water else [])
        return np.concatenate([la.solve(g[:c, :c], self.EV[f].a[:, :c].T @ x[f], assume_a="pos")
                               for f, (g, c) in enumerate(zip(grams, cols))])

    def expand(self, Z: np.ndarray, cols) -> list[np.ndarray]:
        """Full fields (n_f, k) from reduced coordinates Z (m, k)."""
        out, i = [], 0
        for V, c in zip(self.V, cols):
            out.append(V.a[:, :c] @ Z[i:i + c])
            i += c
        return out

    def nodal(self, Z: np.ndarray, cols) -> tuple[np.ndarray, np.ndarray]:
        """Snapshot fields on every node from reduced coordinates Z (k, m): u (k, nn, 2) on
        /mesh/fin_nodes and p (k, npn) on /mesh/pressure_nodes, each made by one product with
        the basis written out on all nodes (zero where a dof is fixed)."""
        s = self.model.sys
        mu, mp = cols
        Vp = np.zeros((s.water.n_nodes, mp))
        Vp[s.p_free] = self.V[1].a[:, :mp]
        return s.snapshots_u(Z[:, :mu], self.V[0].a[:, :mu]), Z[:, mu:] @ Vp.T


@dataclass
class Reduced:
    """M_r z'' + C_r z' + K_r z = F_r c(t), outputs y = L z."""

    M: np.ndarray
    C: np.ndarray | None
    K: np.ndarray
    F: np.ndarray
    L: np.ndarray
    cols: list
    basis: Basis
    quad: list = None          # (mp, mu) matrices of the quadratic outputs z_p^T Q z_u

    @property
    def size(self) -> int:
        return self.M.shape[0]

    def static(self, c: np.ndarray) -> np.ndarray:
        """z of K_r z = F_r c: the quasi-static state (exact: the first block holds K_g^-1 B)."""
        return la.solve(self.K, self.F @ c, assume_a="pos")

    def project(self, x: list) -> np.ndarray:
        """z of a full state x (per field): exact when x lies in the basis (`Basis.project_state`)."""
        return self.basis.project_state(x, self.cols)

    def condensed(self, dt: float) -> "Condensed":
        """Split into what the time step resolves and what it does not (`Condensed`)."""
        lam, Phi = la.eigh(self.K, self.M)                      # Phi^T M Phi = I, Phi^T K Phi = lam
        resolved = np.sqrt(np.maximum(lam, 0.0)) * dt <= RESOLVED
        D, S = np.flatnonzero(resolved), np.flatnonzero(~resolved)
        PD, PS = Phi[:, D], Phi[:, S]
        C = self.C if self.C is not None else np.zeros_like(self.M)
        CDD, CDS, CSD = PD.T @ C @ PD, PD.T @ C @ PS, PS.T @ C @ PD
        inv_s = 1.0 / lam[S]
        FD, FS = PD.T @ self.F, PS.T @ self.F
        # eta_S = lam_S^-1 (F_S c - C_SD eta_D'), so the resolved modes see
        # (I - C_DS lam_S^-1 C_SD) eta_D'' + C_DD eta_D' + lam_D eta_D = F_D c - C_DS lam_S^-1 F_S c'.
        MD = np.eye(len(D)) - CDS @ (inv_s[:, None] * CSD)
        # The condensed modes lag the load through their own damping, to first order in
        # omega_load / omega_S: eta_S = lam_S^-1 (F_S c - C_SS lam_S^-1 F_S c' - C_SD eta_D').
        static = inv_s[:, None] * FS
        CSS = PS.T @ C @ PS
        return Condensed(
            M=0.5 * (MD + MD.T), C=CDD if self.C is not None else None, K=np.diag(lam[D]),
            F=np.hstack([FD, -CDS @ static]),
            Z_eta=PD, Z_rate=-PS @ (inv_s[:, None] * CSD),
            Z_c=np.hstack([PS @ static, -PS @ (inv_s[:, None] * (CSS @ static))]),
            L=self.L, eta=PD.T @ self.M, full=self, cutoff=RESOLVED / dt / (2 * np.pi))


@dataclass
class Condensed:
    """A reduced model split at omega dt = RESOLVED: the modes of (K_r, M_r) the step resolves
    are integrated, the others follow the load quasi-statically (mode acceleration), with the
    damping that couples the two kept to first order:

        z = Phi_D eta + Phi_S lam_S^-1 (F_S c - C_SS lam_S^-1 F_S c' - C_SD eta'),
        M_D eta'' + C_D eta' + K_D eta = F_D [c; c'].

    Above the resolved band Newmark's period error exceeds 8 % and a start that is not in
    equilibrium there (absorbing sides, a start from rest) would ring at the step's Nyquist
    frequency, as the full model does (see the README's model notes)."""

    M: np.ndarray
    C: np.ndarray | None
    K: np.ndarray
    F: np.ndarray              # (d, 2 nb): loads on [c; c']
    Z_eta: np.ndarray          # (m, d): z from eta ...
    Z_rate: np.ndarray         # (m, d): ... from eta' ...
    Z_c: np.ndarray            # (m, 2 nb): ... and from [c; c']
    L: np.ndarray
    eta: np.ndarray            # (d, m): eta = Phi_D^T M_r z
    full: Reduced
    cutoff: float              # Hz

    @property
    def size(self) -> int:
        return self.M.shape[0]

    def start(self, z0, zd0, g0) -> np.ndarray:
        """y0 = [eta; eta'; eta''] from the reduced state (z0, zd0) and the load [c; c'](0)."""
        e, ed = self.eta @ z0, self.eta @ zd0
        rhs = self.F @ g0 - self.K @ e
        if self.C is not None:
            rhs -= self.C @ ed
        return np.concatenate([e, ed, la.solve(self.M, rhs)]) if self.size else np.zeros(0)

    def step_map(self, dt: float, par: AlphaParameters) -> tuple[np.ndarray, np.ndarray]:
        """Phi (3d, 3d), Gamma (3d, 2 nb) of one step, y = [eta; eta'; eta''] -> Phi y + Gamma g,
        g = [c; c'] at t_{n+1-alpha_f} (the scheme of `dynamic.StepCoefficients`)."""
        co = StepCoefficients(dt, par)
        I = np.eye(self.size)
        M, K = self.M, self.K
        C = self.C if self.C is not None else np.zeros_like(M)
        c1, c2, c3 = co.c
        mx, mv, ma = co.mass_terms
        cx, cv, ca = co.damping_terms
        lu = la.lu_factor(co.lhs(M, C, K))
        Xx = la.lu_solve(lu, mx * M + cx * C - par.alpha_f * K)
        Xv = la.lu_solve(lu, mv * M + cv * C)
        Xa = la.lu_solve(lu, ma * M + ca * C)
        Xf = la.lu_solve(lu, self.F)
        Ax, Av, Aa, Af = c1 * (Xx - I), c1 * Xv - c2 * I, c1 * Xa - c3 * I, c1 * Xf
        g = par.gamma
        Vx, Vv, Va, Vf = dt * g * Ax, I + dt * g * Av, dt * (1 - g) * I + dt * g * Aa, dt * g * Af
        Phi = np.block([[Xx, Xv, Xa], [Vx, Vv, Va], [Ax, Av, Aa]])
        return Phi, np.vstack([Xf, Vf, Af])

    def simulate(self, g: np.ndarray, y0: np.ndarray, dt: float, par: AlphaParameters,
                 n_steps: int | None = None, progress=None) -> np.ndarray:
        """[eta, eta'] at steps 0..n, (n + 1, 2 d), from y0 and the loads g = [c; c'] of steps
        1..n at t_{n+1-alpha_f}, (2 nb, n)."""
        n = g.shape[1] if n_steps is None else n_steps
        d = self.size
        H = np.empty((n + 1, 2 * d))
        if d == 0:
            return H
        Phi, Gam = self.step_map(dt, par)
        U = (Gam @ g[:, :n]).T                     # (n, 3d): the load's share of each step
        y, tmp = y0.copy(), np.empty_like(y0)
        H[0] = y[:2 * d]
        chunk = 2000
        for i in range(n):
            np.dot(Phi, y, out=tmp)
            tmp += U[i]
            y, tmp = tmp, y
            H[i + 1] = y[:2 * d]
            if progress is not None and ((i + 1) % chunk == 0 or i + 1 == n):
                progress(i + 1, n)
        if not np.all(np.isfinite(H[-1])):
            raise SolverError("the reduced time integration blew up (non-finite state)")
        return H

    def coordinates(self, H: np.ndarray, c: np.ndarray) -> np.ndarray:
        """z (k, m) of the states H (k, 2 d) and the loads [c; c'] (2 nb, k) at the same times."""
        d = self.size
        return H[:, :d] @ self.Z_eta.T + H[:, d:] @ self.Z_rate.T + c.T @ self.Z_c.T

    def outputs(self, H: np.ndarray, c: np.ndarray) -> np.ndarray:
        """The linear outputs L z, then the quadratic ones z_p^T Q z_u, per step."""
        Z = self.coordinates(H, c)
        Y = Z @ self.L.T
        if not self.full.quad:
            return Y
        mu = self.full.cols[0]
        Zu, Zp = Z[:, :mu], Z[:, mu:]
        return np.column_stack([Y] + [np.einsum("ti,ij,tj->t", Zp, Q, Zu) for Q in self.full.quad])


# ----------------------------------------------------------------------------- building and choosing

def _recurrence_weights(X: list) -> list[float]:
    """Weights of each field in the Euclidean inner product of the recurrence: the inverse mean
    square of the field's part of the first block, so that both fields count alike."""
    w = []
    for x in X:
        ms = float(np.mean(np.sum(x * x, axis=0))) if x.size else 0.0
        w.append(1.0 / ms if ms > 0 else 1.0)
    return w


def _orthonormal_block(X: list, Z: list[list[np.ndarray]], w: list[float]) -> list[np.ndarray] | None:
    """Orthonormalise the block X (parts (n_i, b)) against the earlier blocks Z in the weighted
    Euclidean inner product sum_i w_i x_i . y_i (CGS2 with deflation); None when nothing is new."""
    def dot(A, B):
        return sum(wi * (a.T @ b) for wi, a, b in zip(w, A, B))

    X = [x.copy() for x in X]
    n0 = np.sqrt(np.maximum(np.diag(dot(X, X)), 0.0))
    for _ in range(2):
        for Y in Z:
            h = dot(Y, X)
            for i in range(len(X)):
                X[i] -= Y[i] @ h
    keep = []
    for j in range(X[0].shape[1]):
        x = [xi[:, j].copy() for xi in X]
        for _ in range(2):
            for y in keep:
                h = sum(wi * (a @ b) for wi, a, b in zip(w, y, x))
                for i in range(len(x)):
                    x[i] -= h * y[i]
        nrm = np.sqrt(sum(wi * (a @ a) for wi, a in zip(w, x)))
        if n0[j] > 0 and nrm > DEFLATION * n0[j]:
            keep.append([a / nrm for a in x])
    if not keep:
        return None
    return [np.column_stack([k[i] for k in keep]) for i in range(len(X))]


class Krylov:
    """The block recurrence that feeds the basis: r_k = K_g^-1 M_g r_{k-1}, or with absorbing
    sides the linearised second-order one on [r_k; r_{k-1}]."""

    def __init__(self, model: Model, start: list):
        self.model = model
        self.linear = model.absorbing
        self.solves = 0
        first = start if not self.linear else start + [np.zeros_like(x) for x in start]
        self.w = _recurrence_weights(start) * (2 if self.linear else 1)
        self.Z: list[list[np.ndarray]] = []
        self.last = _orthonormal_block(first, self.Z, self.w)
        self.Z.append(self.last)

    def top(self, block: list) -> list:
        return block[:len(self.model.sizes)]

    def advance(self) -> list | None:
        """The next orthonormal block (its top half), or None when the space is exhausted."""
        m, nf = self.model, len(self.model.sizes)
        if self.last is None:
            return None
        if not self.linear:
            R = m.solve(m.mul_M(self.last))
        else:
            a, b = self.last[:nf], self.last[nf:]
            Ca, Mb = m.mul_C(a), m.mul_M(b)
            R = [-r for r in m.solve([ca + mb for ca, mb in zip(Ca, Mb)])] + [ai.copy() for ai in a]
        self.solves += self.last[0].shape[1]
        self.last = _orthonormal_block(R, self.Z, self.w)
        if self.last is not None:
            self.Z.append(self.last)
        return None if self.last is None else self.top(self.last)


def series_error(Y: np.ndarray, Yref: np.ndarray, groups: list[list[int]]) -> np.ndarray:
    """Per output series: max_t |Y - Yref| / max_t |Yref|, the peak floored at SYMMETRY_FLOOR of
    the largest peak of its group (series in the same units). A series that is zero by
    symmetry (a 3D fin's side force, roll and yaw) is computed as the mesh's asymmetry, a few
    1e-6 of the lift, which the basis does not converge: it is measured against its group's
    scale, not against its own noise."""
    peak = np.abs(Yref).max(axis=0)
    floor = np.zeros_like(peak)
    for g in groups:
        floor[g] = SYMMETRY_FLOOR * peak[g].max()
    scale = np.maximum(peak, floor)
    scale[scale == 0] = 1.0
    return np.abs(Y - Yref).max(axis=0) / scale


SYMMETRY_FLOOR = 1e-3


@dataclass
class Problem:
    """What a reduced model is integrated on: the step, the scheme, the load coefficients and
    the start.

    g:     (2 nb, n) [c; c'] of steps 1..n at t_{n+1-alpha_f}
    c:     (2 nb, n + 1) [c; c'] at the output times t_0..t_n
    g0:    (2 nb,) [c; c'] at t = 0
    start: reduced model -> (z0, z0') its initial state
    direct: (n_out, nb) outputs that the load coefficients give directly, Y += c^T direct^T
            (a 3D plate's displaced water), or None
    """

    dt: float
    par: AlphaParameters
    g: np.ndarray
    c: np.ndarray
    g0: np.ndarray
    start: object
    direct: np.ndarray | None = None

    @classmethod
    def of(cls, coef, rate, dt: float, n_steps: int, par: AlphaParameters, start, direct=None) -> "Problem":
        """From the load coefficients c(t) and their rates c'(t), callables of a time array
        returning (nb, len(t))."""
        times = np.arange(n_steps + 1) * dt
        tf = times[1:] - par.alpha_f * dt
        zero = np.zeros(1)
        return cls(dt, par, np.vstack([coef(tf), rate(tf)]), np.vstack([coef(times), rate(times)]),
                   np.concatenate([coef(zero)[:, 0], rate(zero)[:, 0]]), start, direct)

    @property
    def n_steps(self) -> int:
        return self.g.shape[1]

    def solve(self, r: Reduced, steps: int | None = None, progress=None):
        """(condensed model, [eta, eta'] history, outputs) over the first `steps` steps."""
        steps = self.n_steps if steps is None else steps
        cm = r.condensed(self.dt)
        H = cm.simulate(self.g, cm.start(*self.start(r), self.g0), self.dt, self.par, steps, progress)
        Y = cm.outputs(H, self.c[:, :steps + 1])
        if self.direct is not None:
            nb = self.direct.shape[1]
            Y = Y + self.c[:nb, :steps + 1].T @ self.direct.T
        return cm, H, Y


@dataclass
class Choice:
    model: Reduced            # the k-block model
    blocks: int
    estimate: float           # its error estimate: max over the series
    series: np.ndarray        # per output series
    history: list             # (blocks, size, estimate) of every candidate tried


def choose(basis: Basis, krylov: Krylov, problem: Problem, tolerance: float, groups: list[list[int]],
           max_blocks: int = MAX_BLOCKS, status=None) -> Choice:
    """Grow the basis until the k- and (k+1)-block models' outputs agree within `tolerance`
    of each series' peak (candidates compared over the first CHECK_STEPS steps, the choice
    confirmed over the whole run)."""
    n = problem.n_steps
    cache = {}

    def outputs(k, steps):
        if (k, steps) not in cache:
            cache[(k, steps)] = problem.solve(basis.reduced(k), steps)[2]
        return cache[(k, steps)]

    history = []
    k = 1
    while True:
        while len(basis.blocks) - 1 < k + 1 and len(basis.blocks) - 1 < max_blocks:
            X = krylov.advance()
            if X is None:
                break
            basis.add(X)
        top = len(basis.blocks) - 1
        if k + 1 > top:                     # the space is exhausted or the limit is reached
            if krylov.last is None:         # exhausted: the model is exact in its space
                est = np.zeros(len(sum(groups, [])))
            else:
                est = series_error(outputs(top - 1, n), outputs(top, n), groups)
            history.append((top, basis.reduced(top).size, float(est.max())))
            return Choice(basis.reduced(top), top, float(est.max()), est, history)
        steps = min(n, CHECK_STEPS)
        est = series_error(outputs(k, steps), outputs(k + 1, steps), groups)
        if est.max() < tolerance and steps < n:      # confirm over the whole run
            steps = n
            est = series_error(outputs(k, steps), outputs(k + 1, steps), groups)
        history.append((k, basis.reduced(k).size, float(est.max())))
        if status:
            status(f"basis of {k} blocks ({history[-1][1]} vectors): estimate {est.max():.1e}")
        if est.max() < tolerance:
            return Choice(basis.reduced(k), k, float(est.max()), est, history)
        k += 1


def build(model: Model, rows: list, groups: list[list[int]], problem: Problem, tolerance: float,
          extra: list | None = None, status=None, max_blocks: int = MAX_BLOCKS, quadratic: dict | None = None):
    """The reduced model of `model` for `problem`: a basis started on K_g^-1 B (and on the
    states `extra`, per field (n_f, k), such as an initial state that is no load response),
    grown until its outputs `rows` converge to `tolerance`. Returns (basis, krylov, choice)."""
    first = model.solve(model.loads)
    if extra is not None:
        first = [np.hstack([f, np.asarray(e, float).reshape(len(f), -1)]) for f, e in zip(first, extra)]
    basis = Basis(model, rows, quadratic)
    krylov = Krylov(model, first)
    basis.add(krylov.top(krylov.last))
    krylov.solves += model.loads[0].shape[1]
    ch = choose(basis, krylov, problem, tolerance, groups, max_blocks, status)
    return basis, krylov, ch


# ----------------------------------------------------------------------------- the case's run

def output_rows(sys_: System) -> tuple[list[np.ndarray], list[list[int]]]:
    """Per field, the rows of the outputs a run keeps, and their groups (`System.outputs`)."""
    o = sys_.outputs()
    return o.rows, o.groups


def run(sys_: System, duration: float | None = None, time_step: float | None = None,
        progress=None, tolerance: float | None = None, status=None) -> tuple[dict, dict, dict, dict]:
    """Integrate the case's dynamic analysis on the reduced model. Returns (histories, cycle
    summary, timings, info) with info = solver, basis_size, error_estimate, blocks and the
    candidates tried; the histories are those of `dynamic.run`."""
    case = sys_.case
    d = case.dynamic
    duration = d.duration if duration is None else duration
    dt = d.time_step if time_step is None else time_step
    tolerance = d.tolerance if tolerance is None else tolerance
    if not sys_.has_water:
        raise SolverError("the dynamic analysis needs the water")
    motion = Motion.of(d.kinematics)
    par = scheme_parameters(d)
    n_steps = int(round(duration / dt))
    times = np.arange(n_steps + 1) * dt
    tm = {}

    def start(r: Reduced):
        if d.start == "quasi-static":
            return r.static(problem.g0[:4]), r.static(problem.g0[4:])
        return np.zeros(r.size), np.zeros(r.size)

    t1 = time.perf_counter()
    model = Model(sys_, d.damping_mass, d.damping_stiffness)
    outputs = sys_.outputs()
    problem = Problem.of(motion.load_coefficients, motion.load_coefficient_rates, dt, n_steps, par, start,
                         outputs.direct)
    basis, krylov, ch = build(model, outputs.rows, outputs.groups, problem, tolerance, status=status,
                              quadratic=outputs.quadratic)
    tm["basis and choice"] = time.perf_counter() - t1

    t2 = time.perf_counter()
    cm, H, Y = problem.solve(ch.model, progress=progress)
    tm["stepping"] = time.perf_counter() - t2
    tm["per_step"] = tm["stepping"] / max(n_steps, 1)

    t3 = time.perf_counter()
    every = slice(None, None, d.save_every)
    snap_u, snap_p = basis.nodal(cm.coordinates(H[every], problem.c[:, every]), ch.model.cols)
    out, summary = histories(motion, times, Y, outputs, snap_u, snap_p, d.save_every, d.kinematics.frequency)
    tm["outputs"] = time.perf_counter() - t3
    info = {"solver": "reduced", "basis_size": ch.model.size, "error_estimate": ch.estimate,
            "tolerance": tolerance, "blocks": ch.blocks, "resolved_modes": cm.size,
            "resolved_below": cm.cutoff, "solves": krylov.solves,
            "candidates": ch.history}
    return out, summary, tm, info
