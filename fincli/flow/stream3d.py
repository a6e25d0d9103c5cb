"""The plate in a stream (3D): an unsteady vortex lattice on its planform, the rings it sheds,
and its reduced structure, solved together in each step (as `stream2d` for the strip).

Frames as in 2D: the stream at U along +x, the ankle O heaving along y and pitching about z,
a point xi of the fin frame at X = O(t) + R_z(theta) (xi - xi_O); the lattice (`lattice`) lies
on the plate's mid-plane y = y_p of the fin frame and follows the ankle's motion exactly; the
plate's elastic deflection w is linear in that frame. Because the lattice is rigid in the fin
frame, the bound rings' mutual influence is one matrix for the run.

At t_{n+1}, unknowns the plate's reduced coordinates q and the ring circulations G:

- no flux at each ring's no-flux point: A G + (the newest wake stretch, whose rings carry the
  trailing-edge rings' circulation: the implicit Kutta condition) = -(U ex - V + u_wake) . n
  + w' + w_x Q_x + w_z Q_z (the elastic terms of the linearised condition, Q the water's
  velocity relative to the plate);
- the plate: M q'' + C q' + K q = F c(t) + W^T f, f the water's normal forces: on every bound
  segment s the normal part of Kutta-Joukowski's rho g_s (Q_s x l_s), g_s the segment's net
  circulation and Q_s the stream along the plate at its force point, and rho A dG_ij/dt over
  each ring; linear in G at the step's known Q (the newest wake stretch's pull in Q with the
  trailing edge's circulation of the step before). On an unswept ring this is unsteady
  Bernoulli's jump (Katz & Plotkin 13.37); where the rings are swept (the planform's widening
  sides) it keeps the stream across a swept spanwise line and the streamwise sides' own
  lengths and points, which Bernoulli's form on the ring misses (5 % of the normal force's peak
  on the shipped planform). All time derivatives by BDF2, the added mass integrated with the
  plate's (see stream2d).

The newest wake stretch (from the trailing edge to the line shed a step ago) is cut into `sub`
rings whose strength runs from the trailing-edge rings' circulation to the last row's, so that
its pull on the no-flux points next to the trailing edge does not depend on the step. Far
downstream, neighbouring rows merge (`merge_after`) and rows older than `max_age` are dropped.

The loads reported are Kutta-Joukowski's on every bound segment, rho G_s (V_s x l_s), V_s the
water's velocity relative to the segment (the stream, the frame's motion and the plate's own
w', the wake and the other rings), plus the unsteady rho dG/dt A of each ring along its
deflected normal: this gives the in-plane forces that a normal pressure on the flat lattice
cannot (the leading-edge suction, the induced drag, the pressure on the deflected plate's
slope). Their normal part and the plate's loads differ only by the bound rings' own in-plane
velocity, which the linear loads leave out: 3.5e-6 on rectangles, 6e-4 of the peak on the
shipped planform. The leading-edge suction is the
in-plane force on every row's spanwise segments, in the plane of each deflected ring
(`suction`: its thrust share; the edge's
singularity that a continuous sheet puts at its leading edge is spread over the rows of a
lattice, which the first row alone held to 84 %: a flat plate in pure heave kept 16 % of its
thrust without suction, where Garrick gives it none); without
`leading_edge_suction` it is left out. The power is the rate of work of these forces on the
plate's motion (the frame's and, through the loads the plate feels, its own).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp
from scipy.sparse.linalg import LinearOperator, gmres

from . import lattice as lat
from .lattice import Lattice
from .stream2d import bdf


SUB_MAX = 16          # the newest wake stretch's sub-lines, at most
MERGE_AFTER = 16      # the runs' wake merging (`Stream3D.merge_after`; 0: never)


@dataclass
class Structure3D:
    """The plate's reduced model: M, C, K (m, m), F (m, 4); rows of w, dw/dx, dw/dz at the rings'
    no-flux points (W_k, Wx_k, Wz_k) and at their centroids (W_c, Wx_c, Wz_c) ((N, m) each, N =
    the lattice's size), of w at the bound segments' force points (W_s, (S, m),
    `Lattice.segment_points`: the first N on the rings' leading lines); tip (2, m): the tip's
    displacement along the fin and across it."""

    M: np.ndarray
    C: np.ndarray | None
    K: np.ndarray
    F: np.ndarray
    W_k: np.ndarray
    Wx_k: np.ndarray
    Wz_k: np.ndarray
    W_c: np.ndarray
    Wx_c: np.ndarray
    Wz_c: np.ndarray
    W_s: np.ndarray
    tip: np.ndarray

    @property
    def size(self) -> int:
        return self.M.shape[0]


def _rot(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class Stream3D:
    structure: Structure3D
    lattice: Lattice
    motion: object                 # dynamic.Motion: theta(t, d), heave(t, d), load_coefficients(t)
    pivot: np.ndarray              # xi_O (x, y, z) in the fin frame [m]
    origin: np.ndarray             # the planform's (0, 0) in the fin frame: (x_r, y_p, 0)
    U: float
    rho: float
    dt: float
    free_wake: bool = False
    suction: bool = True
    max_age: int = 10 ** 9         # steps of wake kept (older rows dropped)
    merge_after: int = 16          # a wake row of d steps merges with the next older of d steps
                                   # once it is merge_after * d steps old (0: never)
    n: int = 0
    solver: "StepSolver" = field(default_factory=lambda: StepSolver())
    q: list = field(default_factory=list)
    qd: list = field(default_factory=list)
    G: list = field(default_factory=list)

    def __post_init__(self):
        L, st = self.lattice, self.structure
        nc, ns = L.shape
        self.nc, self.ns = nc, ns
        self.core = L.core
        self.body = {k: self.fin_points(getattr(L, k)) for k in ("rings", "collocation", "centroid")}
        self.root_le = self.fin_points(L.leading[ns // 2])              # the stream is met here (incidence)
        A, B = lat.ring_segments(self.body["rings"])                 # (nc, ns, 4, 3)
        self.ring_A, self.ring_B = A.reshape(-1, 3), B.reshape(-1, 3)
        P = self.body["collocation"].reshape(-1, 3)
        u = lat.ring_velocity(P, self.body["rings"], self.core).reshape(len(P), nc * ns, 3)
        self.A = u[..., 1]                                            # normal = y in the fin frame
        self.segments = self._bound_segments()
        N = nc * ns
        idx = np.arange(N).reshape(nc, ns)
        self.te = idx[-1]                                             # the trailing-edge rings
        f = L.span_fraction
        te_x = L.rings[-1, :-1, 0] + f * (L.rings[-1, 1:, 0] - L.rings[-1, :-1, 0])
        gap = float(np.min((te_x - L.collocation[-1, :, 0])[L.d_chord[-1] > 1e-3 * L.d_chord.max()]))
        self.sub = int(np.clip(np.ceil(self.U * self.dt / max(gap, 1e-12)), 1, SUB_MAX))
        m = st.size
        self.q, self.qd, self.G = [np.zeros(m)], [np.zeros(m)], [np.zeros(N)]
        te0 = self.world(self.body["rings"][-1], 0.0)
        self.wake_pts = te0[None]                                     # (rows + 1, ns + 1, 3)
        self.wake_G = np.zeros((0, ns))
        self.wake_dur = np.zeros(0, int)                              # steps each row spans
        self._M = None                                                # the step's matrix, kept

    # -- geometry

    def fin_points(self, xz: np.ndarray) -> np.ndarray:
        """Planform points (..., 2) -> fin-frame points (..., 3)."""
        return np.stack([self.origin[0] + xz[..., 0], np.full(xz.shape[:-1], self.origin[1]), xz[..., 1]], axis=-1)

    def frame(self, t: float):
        th = float(self.motion.theta(t))
        O = self.pivot + np.array([0.0, float(self.motion.heave(t)), 0.0])
        return O, _rot(th), np.array([0.0, float(self.motion.heave(t, 1)), 0.0]), float(self.motion.theta(t, 1))

    def world(self, xi: np.ndarray, t: float) -> np.ndarray:
        """Fin-frame points (..., 3) -> their places in the stream at t."""
        O, R, _, _ = self.frame(t)
        return O + (xi - self.pivot) @ R.T

    def _velocity(self, X: np.ndarray, t: float) -> np.ndarray:
        O, _, Od, thd = self.frame(t)
        r = X - O
        return Od + thd * np.stack([-r[..., 1], r[..., 0], np.zeros(r.shape[:-1])], axis=-1)

    def _bound_segments(self):
        """The bound lattice's net segments (A, B, rows (k, N) giving each one's circulation from
        the rings'): the spanwise lines 0..nc-1 (the trailing edge's cancels against the newest
        wake row) and the streamwise columns, in the fin frame. seg_lead: the spanwise ones, whose
        in-plane forces are the leading-edge suction."""
        R = self.body["rings"]
        nc, ns = self.nc, self.ns
        N = nc * ns
        idx = np.arange(N).reshape(nc, ns)
        A, B, rows, lead = [], [], [], []
        for i in range(nc):
            for j in range(ns):
                A.append(R[i, j + 1])
                B.append(R[i, j])
                r = np.zeros(N)
                r[idx[i, j]] = 1.0
                if i:
                    r[idx[i - 1, j]] = -1.0
                rows.append(r)
                lead.append(True)
        for i in range(nc):
            for j in range(ns + 1):
                A.append(R[i, j])
                B.append(R[i + 1, j])
                r = np.zeros(N)
                if j < ns:
                    r[idx[i, j]] = 1.0
                if j > 0:
                    r[idx[i, j - 1]] = -1.0
                rows.append(r)
                lead.append(False)
        self.seg_rows = np.array(rows)
        self.seg_sparse = sp.csr_matrix(self.seg_rows)                # (two entries a row at most)
        self.seg_lead = np.array(lead)
        self.seg_at = self.fin_points(self.lattice.segment_points)          # where each one's force is taken
        self.seg_l = np.array(B) - np.array(A)                        # each one's vector, fin frame
        return np.array(A), np.array(B)

    def _lines(self, te: np.ndarray) -> np.ndarray:
        """The stored wake's ring lines (rows + 1, ns + 1, 3) with the trailing edge at te: a row
        of one step spans from midway between its shed line and the next younger one (te for the
        newest) to midway to the next older one, so that the vorticity shed in a step sits at
        the middle of the stretch it was shed over (a row merged from several keeps its shed
        lines)."""
        S, d = self.wake_pts, self.wake_dur
        R = len(d)
        ok = np.ones(R + 1, bool)
        ok[:R] &= d == 1
        ok[1:] &= d == 1
        prev = np.concatenate([te[None], S[:-1]])
        E = np.where(ok[:, None, None], 0.5 * (prev + S), S)
        E[0] = te + (1 - 0.5 / self.sub) * (S[0] - te)              # after the newest stretch's sub-lines
        return E

    def _newest(self, te: np.ndarray) -> np.ndarray:
        """The lines (sub + 1, ns + 1, 3) of the stretch shed in this step, from the trailing edge
        te to the last shed line: its potential jump runs linearly from the trailing-edge rings'
        circulation to the last row's, as `sub` lines of equal strength at the middles of equal
        parts (so that the wake next to the trailing edge, whose pull on the no-flux points
        nearest it the step's length would otherwise set, is resolved to 1 / sub of it)."""
        S0 = self.wake_pts[0]
        j = np.arange(1, self.sub + 1) - 0.5
        return np.concatenate([te[None], te[None] + (j / self.sub)[:, None, None] * (S0 - te)[None]])

    def wake_grid(self, te: np.ndarray):
        """The stored wake as a grid of lines in the world frame: its corner points P (rows + 1,
        ns + 1, 3) (`_lines`), the circulations of its spanwise segments (rows + 1, ns), line i
        the difference of the rows beside it, and of its streamwise ones (rows, ns + 1), column
        j the difference of the columns beside it; (None, ...) before anything is shed."""
        if len(self.wake_G) == 0:
            return None, np.zeros((0, self.ns)), np.zeros((0, self.ns + 1))
        return (self._lines(te), *_line_circulations(self.wake_G))

    def wake_segments(self, te: np.ndarray):
        """The stored wake's segments (A, B, G) in the world frame: `wake_grid`'s lines."""
        P, span, stream = self.wake_grid(te)
        if P is None:
            return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
        sA, sB = P[:, 1:].reshape(-1, 3), P[:, :-1].reshape(-1, 3)
        tA, tB = P[:-1].reshape(-1, 3), P[1:].reshape(-1, 3)
        return (np.vstack([sA, tA]), np.vstack([sB, tB]), np.concatenate([span.ravel(), stream.ravel()]))

    def newest_velocity(self, X: np.ndarray, te: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The newest stretch's velocity at world points X (p, 3), the trailing edge at te: per
        unit circulation of each trailing-edge ring (p, ns, 3), and the last row's part (p, 3)
        (its rings at (1 - k) G_te + k G_last, k = 0, 1 / sub, ...)."""
        k = np.arange(self.sub) / self.sub
        u_new, u_last = lat.column_velocity(X, self._newest(te), self.core, np.stack([1 - k, k]))
        return u_new, np.einsum("pjk,j->pk", u_last, self._last_row())

    def _last_row(self) -> np.ndarray:
        """The circulation of the wake row shed last (zero before any)."""
        return self.wake_G[0] if len(self.wake_G) else np.zeros(self.ns)

    def trefftz(self) -> tuple[float, float]:
        """The lift and the induced drag [N] of the last step's trailing-edge circulations, in the
        Trefftz plane far behind a steady plate, from their sine series across the span b:
        G(theta) = 2 b U sum_n A_n sin(n theta), z = z_c - (b / 2) cos(theta), fitted by least
        squares to the columns' circulations at their middles with min(15, ns / 2) terms; then
        L = rho U G's integral = (pi / 2) rho U^2 b^2 A_1 and D = (pi / 2) rho U^2 b^2 sum_n n A_n^2
        (Glauert), so that the span efficiency A_1^2 / sum_n n A_n^2 is at most 1, as Munk's
        theorem has it for a flat wake (the lattice's near-field sum of forces, at low aspect
        ratio and a few rings along the chord, gives more: 1.056 for the shipped planform at 8 x 16
        rings, 1.026 at 16 x 32)."""
        z = self.lattice.rings[-1, :, 1]
        b, zc = float(z.max() - z.min()), 0.5 * float(z.max() + z.min())
        G = self.G[-1][self.te]
        theta = np.arccos(np.clip(-2 * (0.5 * (z[1:] + z[:-1]) - zc) / b, -1.0, 1.0))
        n = np.arange(1, min(15, self.ns // 2) + 1)
        A = np.linalg.lstsq(np.sin(np.outer(theta, n)), G / (2 * b * self.U), rcond=None)[0]
        q = 0.5 * np.pi * self.rho * self.U ** 2 * b ** 2
        return float(q * A[0]), float(q * np.sum(n * A ** 2))

    def bound_velocity(self, G: np.ndarray) -> np.ndarray:
        """The bound rings' velocity at the segments' force points, in the fin frame, with the
        rings at G (N,) (each segment's own point gets none of it)."""
        return lat.grid_velocity(self.seg_at, self.body["rings"], *_line_circulations(G.reshape(self.nc, self.ns)),
                                 self.core)

    def newest_at(self, X: np.ndarray, te: np.ndarray, G_te: np.ndarray) -> np.ndarray:
        """The newest stretch's velocity at world points X with the trailing-edge rings at G_te:
        `newest_velocity`'s two parts summed, as one grid's sum."""
        k = (np.arange(self.sub) / self.sub)[:, None]
        rings = (1 - k) * G_te + k * self._last_row()
        return lat.grid_velocity(X, self._newest(te), *_line_circulations(rings), self.core)

    def wake_velocity(self, X: np.ndarray, te: np.ndarray) -> np.ndarray:
        """The stored wake's velocity at world points X, the trailing edge at te (the grid's sum,
        `lattice.grid_velocity`)."""
        P, span, stream = self.wake_grid(te)
        return lat.grid_velocity(X, P, span, stream, self.core) if P is not None else np.zeros_like(X)

    def _bdf(self, hist):
        return bdf(hist, self.dt)

    # -- the step

    def step(self) -> dict:
        st, L, rho, U = self.structure, self.lattice, self.rho, self.U
        t = (self.n + 1) * self.dt
        if self.free_wake and len(self.wake_G):
            self._convect_free()
        else:
            self.wake_pts = self.wake_pts + np.array([U * self.dt, 0.0, 0.0])
        O, R, _, _ = self.frame(t)
        nrm, tx, tz = R[:, 1], R[:, 0], R[:, 2]
        Xk = self.world(self.body["collocation"].reshape(-1, 3), t)
        mids = self.world(self.seg_at, t)
        te_now = self.world(self.body["rings"][-1], t)
        nk = len(Xk)
        vw = self.wake_velocity(np.vstack([Xk, mids]), te_now)
        # the newest stretch: per unit circulation of each trailing-edge ring at the no-flux points
        # (the matrix's columns), summed with the known circulations at the segments' points
        uw, v_last = self.newest_velocity(Xk, te_now)
        G_prev = self.G[-1][self.te]
        Q = np.array([U, 0.0, 0.0]) - self._velocity(Xk, t) + vw[:nk] + v_last
        # the stream along the plate for the plate's loads, linear in G at the step's stream: the
        # newest stretch's pull there taken with the trailing edge's circulation of the step before
        # (left out, it is a piece of the trailing vortices as long as the step, an O(dt) error)
        v_prev = np.einsum("pjk,j->pk", uw, G_prev)
        Qn, Qz = Q @ nrm, (Q + v_prev) @ tz
        N = L.size
        Q_seg = np.array([U, 0.0, 0.0]) - self._velocity(mids, t) + vw[nk:] + self.newest_at(mids, te_now, G_prev)
        Qx = Q_seg[:N] @ tx
        m = st.size
        if self._M is None or self._M.shape[0] != m + N:
            self._M = np.empty((m + N, m + N))
        M = self._M                                                   # (the solver copies what it keeps)
        M[m:, m:] = self.A
        M[m:, m + self.te] += uw @ nrm
        bq, rq = self._bdf(self.q)
        bv, rv = self._bdf(self.qd)
        bg, rg = self._bdf(self.G)
        r = np.zeros(m + N)
        C = st.C
        M[:m, :m] = st.M * (bv * bq) + (C * bq if C is not None else 0.0) + st.K
        area = L.area.ravel()
        # the water's normal forces, linear in G at the step's stream: Kutta-Joukowski's normal
        # part on every bound segment, rho g_s ((Q_s x l_s) . n) with Q_s the stream along the plate
        # at the segment's own point, and rho dG/dt A over each ring
        l = self.seg_l
        ps = rho * ((Q_seg @ tz) * l[:, 0] - (Q_seg @ tx) * l[:, 2])     # Ps = ps seg_rows (S, N)
        loads_G = (self.seg_sparse.T @ (st.W_s * ps[:, None])).T + st.W_c.T * (rho * area * bg)     # (m, N)
        M[:m, m:] = -loads_G
        c = self.motion.load_coefficients(t)
        r[:m] = (st.F @ c - st.M @ (bv * rq + rv) - (C @ rq if C is not None else 0.0)
                 + st.W_c.T @ (rho * area * rg))
        M[m:, :m] = -(st.W_k * bq + Qx[:, None] * st.Wx_k + Qz[:, None] * st.Wz_k)
        r[m:] = -Qn + st.W_k @ rq
        x = self.solver.solve(M, r)
        q, G = x[:m], x[m:]
        qd = bq * q + rq
        dG = bg * G + rg
        fs, fu = ps * (self.seg_sparse @ G), rho * area * dG          # the normal forces [N]
        self.q, self.qd, self.G = (self.q + [q])[-2:], (self.qd + [qd])[-2:], (self.G + [G])[-2:]
        out = self._loads(t, q, qd, G, dG, (fs, fu), O, R, vw[nk:] + self.newest_at(mids, te_now, G[self.te]))
        # shed: the newest row carries the trailing-edge rings' circulation
        self.wake_pts = np.vstack([te_now[None], self.wake_pts])
        self.wake_G = np.vstack([G[self.te][None], self.wake_G])
        self.wake_dur = np.concatenate([[1], self.wake_dur])
        self._merge()
        self.n += 1
        return out

    def _merge(self) -> None:
        """Far downstream, two neighbouring rows of d steps each become one of 2 d steps (its
        circulation their mean: the trailing lines' circulation times length kept) once the
        younger is merge_after * d steps old, so a row's length stays below 1 / merge_after of
        its distance from the trailing edge; rows older than max_age steps are dropped."""
        P, G, d = self.wake_pts, self.wake_G, self.wake_dur
        age = np.concatenate([[0], np.cumsum(d)[:-1]])
        if self.merge_after:
            keep = np.ones(len(d), bool)
            i = 0
            while i < len(d) - 1:
                if d[i] == d[i + 1] and age[i] >= self.merge_after * d[i]:
                    G[i] = 0.5 * (G[i] + G[i + 1])
                    d[i] *= 2
                    keep[i + 1] = False
                    i += 2
                else:
                    i += 1
            if not keep.all():
                P = P[np.append(keep, True)]                         # row i spans points i, i + 1
                G, d = G[keep], d[keep]
                age = np.concatenate([[0], np.cumsum(d)[:-1]])
        old = age >= self.max_age
        if old.any():
            n = int(np.argmax(old))
            P, G, d = P[:n + 1], G[:n], d[:n]
        self.wake_pts, self.wake_G, self.wake_dur = P, G, d

    def _loads(self, t, q, qd, G, dG, normal, O, R, v_wake) -> dict:
        st, L, rho, U = self.structure, self.lattice, self.rho, self.U
        nrm = R[:, 1]
        a, b = self.segments
        A, B = self.world(a, t), self.world(b, t)
        mid = self.world(self.seg_at, t)
        gam = self.seg_sparse @ G
        # the water's velocity relative to each segment: the frame's motion and the plate's own
        V = (np.array([U, 0.0, 0.0]) - self._velocity(mid, t) + v_wake
             + self.bound_velocity(G) @ R.T - np.outer(st.W_s @ qd, nrm))
        Fs = rho * gam[:, None] * np.cross(V, B - A)
        Xc = self.world(self.body["centroid"].reshape(-1, 3), t)
        area = L.area.ravel()
        tilted = nrm[None] - np.outer(st.Wx_c @ q, R[:, 0]) - np.outer(st.Wz_c @ q, R[:, 2])
        Fu = rho * (dG * area)[:, None] * tilted                      # along the deflected normal
        # the suction: each ring's leading segment's force in the plane of the deflected ring (the
        # rings and their leading segments share an order); in the plane of the undeflected plate
        # it took in the pressure's push on the slope as well (on A-4L: 74 % of the thrust for
        # 14 % on the deformed lattice of large deflection)
        lead = Fs[self.seg_lead]
        n_lead = tilted / np.linalg.norm(tilted, axis=1)[:, None]
        lead_inplane = lead - np.einsum("pk,pk->p", lead, n_lead)[:, None] * n_lead
        F = Fs.sum(axis=0) + Fu.sum(axis=0)
        Mo = np.cross(mid - O, Fs).sum(axis=0) + np.cross(Xc - O, Fu).sum(axis=0)
        if not self.suction:
            F = F - lead_inplane.sum(axis=0)
            Mo = Mo - np.cross(mid[self.seg_lead] - O, lead_inplane).sum(axis=0)
        fs, fu = normal
        on_elastic = st.W_s.T @ fs + st.W_c.T @ fu                   # the water's loads on q
        power = -(np.einsum("sk,sk->", Fs, self._velocity(mid, t)) + np.einsum("pk,pk->", Fu, self._velocity(Xc, t))
                  + qd @ on_elastic)
        if not self.suction:
            power += np.einsum("sk,sk->", lead_inplane, self._velocity(mid[self.seg_lead], t))
        frame = st.F @ self.motion.load_coefficients(t)
        rel = np.array([U, 0.0, 0.0]) - self._velocity(self.world(self.root_le, t), t)
        return {"time": t, "incidence": float(np.arctan2(rel @ nrm, rel @ R[:, 0])), "thrust": -F[0], "lift": F[1], "side_force": F[2], "moment": Mo[2], "roll_moment": Mo[0],
                "yaw_moment": Mo[1], "power": power, "suction": -lead_inplane.sum(axis=0)[0],
                "tip": st.tip @ q, "normal_on_plate": float(fs.sum() + fu.sum()),
                "normal_kj": float((Fs.sum(axis=0) + Fu.sum(axis=0)) @ nrm),
                "frame_on_elastic": float(qd @ frame), "water_on_elastic": float(qd @ on_elastic)}

    def _convect_free(self) -> None:
        """Move the wake's points by U dt and the velocity the rings and the wake induce there."""
        t = self.n * self.dt
        P = self.wake_pts.reshape(-1, 3)
        A, B = self.world(self.ring_A, t), self.world(self.ring_B, t)
        te = self.world(self.body["rings"][-1], t)
        v = self.wake_velocity(P, te) + lat.velocity(P, A, B, np.repeat(self.G[-1], 4), self.core)
        self.wake_pts = (P + self.dt * (v + np.array([self.U, 0.0, 0.0]))).reshape(self.wake_pts.shape)


ITERATIVE_FROM = 600    # unknowns from which a step's system is solved by GMRES on a kept LU
GMRES_RTOL = 1e-13      # its residual, relative to the right-hand side's
REFACTOR_AFTER = 12     # GMRES iterations past which the LU is made anew (of the step's matrix)


class StepSolver:
    """A step's dense system M x = r. Small ones by LU each step; from ITERATIVE_FROM unknowns by
    GMRES preconditioned with the LU of an earlier step's matrix, which changes little from step
    to step (only the newest wake stretch's pull on the trailing-edge rings' columns, and the
    plate's rows with the stream along it): a few solves with the kept factors (O(n^2) each)
    in place of a factorisation (O(n^3)); the LU is made anew when GMRES needs more than
    REFACTOR_AFTER iterations or does not converge. `factorisations` and `iterations` count."""

    def __init__(self):
        self.lu = None
        self.factorisations = 0
        self.iterations = 0

    def solve(self, M: np.ndarray, r: np.ndarray) -> np.ndarray:
        if len(r) < ITERATIVE_FROM:
            return np.linalg.solve(M, r)
        if self.lu is not None:
            n = len(r)
            count = [0]

            def pre(v):
                count[0] += 1
                return sl.lu_solve(self.lu, v)

            x, info = gmres(LinearOperator((n, n), matvec=lambda v: M @ v), r, x0=pre(r), rtol=GMRES_RTOL,
                            atol=0.0, restart=2 * REFACTOR_AFTER, maxiter=2,
                            M=LinearOperator((n, n), matvec=pre))
            self.iterations += count[0]
            if info == 0:
                if count[0] > REFACTOR_AFTER:
                    self.lu = None
                return x
        self.lu = sl.lu_factor(M)
        self.factorisations += 1
        return sl.lu_solve(self.lu, r)


def _line_circulations(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rings' circulations (rows, cols) on a corner grid -> its lines': the spanwise (rows + 1,
    cols), line i the difference of the rows beside it, and the streamwise (rows, cols + 1),
    column j the difference of the columns beside it (`lattice.grid_velocity`'s)."""
    rows, cols = G.shape
    Gp = np.vstack([np.zeros((1, cols)), G, np.zeros((1, cols))])
    Gs = np.hstack([np.zeros((rows, 1)), G, np.zeros((rows, 1))])
    return Gp[1:] - Gp[:-1], Gs[:, 1:] - Gs[:, :-1]


def rigid(lattice: Lattice) -> Structure3D:
    """A plate that does not deform (no coordinates): the lattice alone."""
    N = lattice.size
    e = np.zeros((N, 0))
    return Structure3D(np.zeros((0, 0)), None, np.zeros((0, 0)), np.zeros((0, 4)), e, e, e, e, e, e,
                       np.zeros((len(lattice.segment_points), 0)), np.zeros((2, 0)))


class Held:
    """The ankle held at a pitch theta [rad], no heave (a `dynamic.Motion` that does not move)."""

    def __init__(self, theta: float = 0.0):
        self.th = theta

    def theta(self, t, d=0):
        return np.full_like(np.asarray(t, float), self.th if d == 0 else 0.0)

    def heave(self, t, d=0):
        return np.zeros_like(np.asarray(t, float))

    def load_coefficients(self, t):
        return np.zeros(4)


def steady(lattice: Lattice, alpha: float, U: float = 1.0, rho: float = 1.0, wake: float = 1e4) -> dict:
    """The rigid plate pitched nose up by alpha in a steady stream U along +x: the rings'
    circulations with a wake of one ring per trailing-edge strip reaching `wake` chords
    downstream (a horseshoe's legs), and the Kutta-Joukowski forces on the bound segments as the
    stream's steps take them. Returns the circulations, lift (+y) and drag (+x: the induced drag,
    the leading-edge suction in it) [N] and their coefficients on the lattice's area."""
    s = Stream3D(rigid(lattice), lattice, Held(-alpha), np.zeros(3), np.zeros(3), U, rho, 1.0)
    _, R, _, _ = s.frame(0.0)
    te = s.world(s.body["rings"][-1], 0.0)
    c = float(np.max(lattice.rings[-1, :, 0] - lattice.leading[:, 0]))
    horseshoes = np.stack([te, te + np.array([wake * c, 0.0, 0.0])])
    wa, wb = lat.ring_segments(horseshoes)
    wa, wb = wa.reshape(-1, 3), wb.reshape(-1, 3)
    Xk = s.world(s.body["collocation"].reshape(-1, 3), 0.0)
    nrm = R[:, 1]
    Aeff = s.A.copy()
    Aeff[:, s.te] += lat.ring_velocity(Xk, horseshoes, s.core)[:, 0] @ nrm
    G = np.linalg.solve(Aeff, -np.full(len(Xk), U * nrm[0]))
    a, b = s.world(s.segments[0], 0.0), s.world(s.segments[1], 0.0)
    at = s.world(s.seg_at, 0.0)
    V = (np.array([U, 0.0, 0.0]) + s.bound_velocity(G) @ R.T
         + lat.velocity(at, wa, wb, np.repeat(G[s.te], 4), s.core))
    F = (rho * (s.seg_rows @ G)[:, None] * np.cross(V, b - a)).sum(axis=0)
    S = float(lattice.area.sum())
    q = 0.5 * rho * U ** 2 * S
    return {"G": G.reshape(s.nc, s.ns), "lift": F[1], "drag": F[0], "CL": F[1] / q, "CD": F[0] / q, "area": S}
