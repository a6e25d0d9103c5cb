"""The fin in a stream under large deflection (2D, `fin.deflection: large`): the vortex sheet on
the deformed mid-line, the wake shed from the deformed trailing edge, and the fin's nonlinear
reduced structure, solved together by Newton's method in each step.

Geometry. A material point s of the chord (0 at the leading edge, c at the trailing edge) lies
at P(s) = (x_le + s, y_le) + u(s) in the fin frame, u the mid-line's displacement (both
components, `StripSystem.midline_rows`), at X = O + R(theta) (P - xi_O) in the stream; its
tangent t = P' / J, J = |P'|, its normal n = (-t_y, t_x), its velocity V = O' + theta' z x (X - O)
+ R u'. Nothing is linearised: the linear model's sheet lies on the chord line with the
deflection in its boundary condition (`stream2d`); this one lies where the fin is.

Sheet. The bound vorticity per unit length of s is the Glauert series of `sheet.Sheet` in the
material coordinate. Its own velocity at a point of the curved sheet splits into the flat
sheet's principal value, -(a0 - sum a_n cos n theta) / (2 J), and a regular remainder,

    n_m . v(P_m) = -W_flat(a) / J_m + sum_q R_n(m, q) gamma_q ds_q / (2 pi),
    R_n(m, q) = n_m . K(P_m - P_q) + 1 / (J_m (s_m - s_q)),    K(d) = (d_y, -d_x) / |d|^2,

bounded where q meets m (its limit is the stretch's rate, -t . P'' / (2 J^2)), so the load
points' Gauss rule integrates it. No water crosses the sheet: W_flat = J (v_other . n + the
remainder), projected onto the series (a = proj @ W_flat) as in 2D's flat sheet. On a flat sheet
R_n = 0, J = 1, and this is `stream2d`'s condition with the deflection made exact.

Loads. The jump dp = rho (V_t gamma + dGamma(s)/dt) along the deformed normal, V_t the water's
velocity along the sheet relative to it, with the sheet's own tangential velocity on itself (a
regular integral, nil on a flat sheet, taken at the last iterate); the leading-edge suction
S = pi rho c a0^2 / 4 along -t at the leading edge. Power: -int dp (V . n) ds + S t . V_le.

Structure (`hyperreduced.ReducedNonlinear`, q its coordinates): in the ankle's frame

    M q'' + C q' + f_r(q) = F c(t) + theta'' M_J q + theta'^2 M q + 2 theta' M_J q' + W^T (dp ds n),

the frame's four fields (paper eq. 5) at the deformed positions (F c at the undeformed ones, the
field's rotation and stretch of the displacement with M_J = V^T M J V, J the quarter turn
(u_x, u_y) -> (u_y, -u_x)) and Coriolis' 2 theta' M_J q' (it does no work: M_J is
skew).

The step. Unknowns q, a and the shed circulation at t_{n+1}, BDF2 in time as in 2D's linear
step (the added mass, some 80 times the fin's own, integrated with it). Newton's iterations on
the three: the structure's tangent exact; the water's load in a and the condition's dependence
on the fin's velocity and slope exact; the sheet's kernel and the wake's velocity (taken at the
step's predicted geometry) held over the iterations (a quasi-Newton), the residual itself
exact. Converged when the change of q, a and the shed circulation is TOLERANCE of their size.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from ..hyperreduced import holds
from .sheet import Sheet, induced
from .stream2d import Pose, bdf
from .wake import Wake, panel_velocity

TOLERANCE = 1e-6               # Newton's iterations of a step: the change of q, a and Gamma_new
MAX_ITERATIONS = 30
RELAX = 3                      # Newton iterations on the stretch of a step's predictor


def _along(dirs: np.ndarray, rows: np.ndarray, R: np.ndarray, thd: float, bq: float) -> np.ndarray:
    """d(-V . e)/dq (k, m) of the fin's velocity V = O' + theta' z x (X - O) + R u' along the
    directions e (k, 2) (world) at points of rows (4, k, m): u' = bq q + ..., X moved by R u."""
    Ru = np.stack([R[0, 0] * rows[0] + R[0, 1] * rows[1], R[1, 0] * rows[0] + R[1, 1] * rows[1]])   # (2, k, m)
    vel = dirs[:, 0, None] * Ru[0] + dirs[:, 1, None] * Ru[1]
    turn = dirs[:, 0, None] * -Ru[1] + dirs[:, 1, None] * Ru[0]                                      # e . (z x R u)
    return -(bq * vel + thd * turn)


def _slope(Qf, J: np.ndarray, rows: np.ndarray, q: np.ndarray, which: str):
    """How the tangent t = (a, b) / L or the normal n = (-b, a) / L (a = 1 + du_x/ds, b = du_y/ds)
    turn with q: Qf . dt/dq or Qf . dn/dq (k, m) for Qf (k, 2) in the fin frame, or (with Qf None)
    dn/dq itself, (2, k, m)."""
    a, b = 1.0 + rows[2] @ q, rows[3] @ q
    L3 = J ** 3
    if which == "n":
        da = np.column_stack([a * b, b * b]) / L3[:, None]
        db = np.column_stack([-a * a, -a * b]) / L3[:, None]
    else:
        da = np.column_stack([b * b, -a * b]) / L3[:, None]
        db = np.column_stack([-a * b, a * a]) / L3[:, None]
    if Qf is None:
        return np.stack([da[:, c, None] * rows[2] + db[:, c, None] * rows[3] for c in range(2)])
    return np.einsum("kc,kc->k", Qf, da)[:, None] * rows[2] + np.einsum("kc,kc->k", Qf, db)[:, None] * rows[3]


def extrapolate(hist: list, last: np.ndarray) -> np.ndarray:
    """The predictor: the quadratic through the last three values (3 x_n - 3 x_n-1 + x_n-2), the
    line through two, the last value."""
    if len(hist) >= 3:
        return 3 * hist[-1] - 3 * hist[-2] + hist[-3]
    if len(hist) == 2:
        return 2 * hist[-1] - hist[-2]
    return last.copy()


def _quarter(rows: np.ndarray) -> np.ndarray:
    """The quarter turn J (u_x, u_y) -> (u_y, -u_x) of interleaved dof vectors (n, k)."""
    out = np.empty_like(rows)
    out[0::2], out[1::2] = rows[1::2], -rows[0::2]
    return out


@dataclass
class LargeStructure:
    """The fin's nonlinear reduced model as the curved sheet sees it. rom: f_r and its tangent;
    M, C (None), F (m, 4), M_J (m, m); rows (4, n, m) of u_x, u_y, du_x/ds, du_y/ds at the
    projection points (`m`), the load points (`q`), the trailing edge (`te`); tip (2, m)."""

    rom: object
    M: np.ndarray
    C: np.ndarray | None
    F: np.ndarray
    MJ: np.ndarray
    rows_m: np.ndarray
    rows_q: np.ndarray
    rows_te: np.ndarray
    tip: np.ndarray

    @property
    def size(self) -> int:
        return self.M.shape[0]


def large_structure(sys_, sheet: Sheet, rom, case) -> LargeStructure:
    """The model's rows and matrices on the nonlinear basis rom.V (a strip system)."""
    V = rom.V
    d = case.dynamic
    Mr = V.T @ (sys_.M @ V)
    Kr = np.eye(V.shape[1])
    Cr = d.rayleigh(Mr, Kr)
    MJ = V.T @ (sys_.M @ _quarter(V))
    ix, iy = sys_.tip_dofs()

    def rows(s):
        return np.stack([r @ V for r in sys_.midline_rows(s)])

    return LargeStructure(rom, 0.5 * (Mr + Mr.T), Cr, V.T @ sys_.fs_basis.T, 0.5 * (MJ - MJ.T), rows(sheet.s_m),
                          rows(sheet.s_q), rows(np.array([sheet.c])), V[[ix, iy]])


@dataclass
class CurvedStream:
    """The coupled step of the deformed fin, its curved sheet and the wake (`step`)."""

    structure: LargeStructure
    sheet: Sheet
    pose: Pose
    leading_edge: np.ndarray      # (x, y) in the fin frame
    U: float
    rho: float
    dt: float
    free_wake: bool = False
    suction: bool = True
    n: int = 0
    q: list = field(default_factory=list)
    qd: list = field(default_factory=list)
    circ: list = field(default_factory=list)
    a: np.ndarray | None = None
    dp: np.ndarray | None = None               # the last step's pressure jump at the load points [Pa]
    wake: Wake | None = None
    iterations: list = field(default_factory=list)
    a_hist: list = field(default_factory=list)    # the last three steps' a and q, for the predictor
    q_hist: list = field(default_factory=list)

    def __post_init__(self):
        m = self.structure.size
        self.q, self.qd = [np.zeros(m)], [np.zeros(m)]
        self.circ = [np.zeros(len(self.sheet.theta_q))]
        self.a = np.zeros(self.sheet.n_terms)
        te0 = self.world(self.geometry(self.q[-1], "te")[0], 0.0)[0]
        self.wake = Wake.behind(te0, self.sheet.c, self.U, self.dt)

    # -- geometry

    def frame(self, t: float):
        O, th, Od, thd = self.pose.at(t)
        return O, np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]), Od, thd

    def geometry(self, q: np.ndarray, where: str):
        """(P (k, 2) in the fin frame, t, n (k, 2), J (k,), the rows (4, k, m)) at the sheet's
        projection points (`m`), load points (`q`) or trailing edge (`te`)."""
        st, sh = self.structure, self.sheet
        rows = {"m": st.rows_m, "q": st.rows_q, "te": st.rows_te}[where]
        s = {"m": sh.s_m, "q": sh.s_q, "te": np.array([sh.c])}[where]
        ux, uy, dx, dy = rows @ q
        P = np.column_stack([self.leading_edge[0] + s + ux, self.leading_edge[1] + uy])
        a, b = 1.0 + dx, dy
        J = np.hypot(a, b)
        t = np.column_stack([a, b]) / J[:, None]
        return P, t, np.column_stack([-t[:, 1], t[:, 0]]), J, rows

    def world(self, P: np.ndarray, t: float) -> np.ndarray:
        O, R, _, _ = self.frame(t)
        return O[None] + (P - self.pose.pivot[None]) @ R.T

    def rigid_velocity(self, X: np.ndarray, t: float) -> np.ndarray:
        O, _, Od, thd = self.frame(t)
        r = X - O[None]
        return Od[None] + thd * np.stack([-r[:, 1], r[:, 0]], axis=1)

    def midline(self, q: np.ndarray, t: float) -> np.ndarray:
        """The deformed mid-line in the stream, from the leading edge through the load points to
        the trailing edge (for pictures)."""
        P = np.vstack([self.leading_edge[None], self.geometry(q, "q")[0], self.geometry(q, "te")[0]])
        return self.world(P, t)

    # -- the sheet's regular remainders

    def _kernels(self, Pm, nm, Jm, Pq, tq):
        """Cn (M, nq): R_n(m, q) ds_q / (2 pi); Ct (nq, nq): t_q1 . K(P_q1 - P_q2) ds_q2 / (2 pi) (nil
        on the diagonal, a bounded point)."""
        sh = self.sheet
        d = Pm[:, None, :] - Pq[None, :, :]
        r2 = np.einsum("mqk,mqk->mq", d, d)
        kn = (nm[:, None, 0] * d[..., 1] - nm[:, None, 1] * d[..., 0]) / r2                   # n . K(d)
        flat = 1.0 / (Jm[:, None] * (sh.s_m[:, None] - sh.s_q[None, :]))
        Cn = (kn + flat) * (sh.ds_q / (2 * np.pi))[None]
        d = Pq[:, None, :] - Pq[None, :, :]
        r2 = np.einsum("mqk,mqk->mq", d, d)
        np.fill_diagonal(r2, np.inf)
        kt = (tq[:, None, 0] * d[..., 1] - tq[:, None, 1] * d[..., 0]) / r2                   # t . K(d)
        return Cn, kt * (sh.ds_q / (2 * np.pi))[None]

    # -- the step

    def _begin(self) -> dict:
        """What a step holds fixed over its iterations: the time and the frame, the BDF
        coefficients, the load coefficients, the wake's velocity at the predicted geometry, the
        sheet's kernels and the newest panel's unit velocities there; and the predictor."""
        sh = self.sheet
        t = (self.n + 1) * self.dt
        O, R, _, thd = self.frame(t)
        q, a = extrapolate(self.q_hist, self.q[-1]), extrapolate(self.a_hist, self.a)
        g_new = -(sh.circulation_row @ a) - self.wake.total
        Pm, _, nm, Jm, _ = self.geometry(q, "m")
        Pq, tq, _, _, _ = self.geometry(q, "q")
        Xm, Xq = self.world(Pm, t), self.world(Pq, t)
        Xte = self.world(self.geometry(q, "te")[0], t)[0]
        edge, trail = np.array([complex(Xte[0], Xte[1])]), np.array([self.wake.trail])
        Cn, Ct = self._kernels(Pm, nm, Jm, Pq, tq)
        ctx = {"t": t, "O": O, "R": R, "thd": thd, "bq": bdf(self.q, self.dt), "bv": bdf(self.qd, self.dt),
               "bg": bdf(self.circ, self.dt), "c": self.pose.motion.load_coefficients(t),
               "vw_m": self.wake.velocity(Xm), "vw_q": self.wake.velocity(Xq), "Cn": Cn, "Ct": Ct,
               "g_m": panel_velocity(Xm, edge, trail, np.ones(1)), "g_q": panel_velocity(Xq, edge, trail, np.ones(1))}
        return ctx, np.concatenate([q, a, [g_new]])

    def _residual(self, x: np.ndarray, ctx: dict, jacobian: bool = True):
        """The step's residual (structure, sheet, Kelvin) at x = (q, a, Gamma_new), its Jacobian
        (None without `jacobian`) and the pressure jump dp at the load points."""
        st, sh, rho = self.structure, self.sheet, self.rho
        m, K = st.size, sh.n_terms
        q, a, g_new = x[:m], x[m:m + K], float(x[-1])
        R, thd, c, t = ctx["R"], ctx["thd"], ctx["c"], ctx["t"]
        (bq, rq), (bv, rv), (bg, rg) = ctx["bq"], ctx["bv"], ctx["bg"]
        Cn, Ct, g_m, g_q = ctx["Cn"], ctx["Ct"], ctx["g_m"], ctx["g_q"]
        gq, cq = sh.gamma_q, sh.circ_q
        stream = np.array([self.U, 0.0])
        qd = bq * q + rq
        qdd = bv * qd + rv
        Pm, tm, nm, Jm, Rm = self.geometry(q, "m")
        Pq, tq, nq, Jq, Rq = self.geometry(q, "q")
        Xm, Xq = self.world(Pm, t), self.world(Pq, t)
        nmw, tqw = nm @ R.T, tq @ R.T
        # the water's velocity relative to the fin, the sheet's own left out
        Qm = stream + ctx["vw_m"] - self.rigid_velocity(Xm, t) - (Rm[:2] @ qd).T @ R.T + g_new * g_m
        Qq = stream + ctx["vw_q"] - self.rigid_velocity(Xq, t) - (Rq[:2] @ qd).T @ R.T + g_new * g_q
        gam = gq @ a
        Vt = np.einsum("qk,qk->q", Qq, tqw) + Ct @ gam                       # along the sheet, its own in
        dp = rho * (Vt * gam + bg * (cq @ a) + rg)
        f = dp * sh.ds_q                                                     # per load point
        Qw = Rq[0].T @ (f * nq[:, 0]) + Rq[1].T @ (f * nq[:, 1])            # on the fin's coordinates
        fr, Kt = st.rom.tangent(q) if jacobian else (st.rom.force(q), None)
        res_s = (st.M @ qdd + (st.C @ qd if st.C is not None else 0.0) + fr - st.F @ c - c[2] * (st.MJ @ q)
                 - c[3] * (st.M @ q) - 2 * thd * (st.MJ @ qd) - Qw)
        Wn = np.einsum("mk,mk->m", Qm, nmw) + Cn @ gam
        res = np.concatenate([res_s, a - sh.proj @ (Jm * Wn), [sh.circulation_row @ a + g_new + self.wake.total]])
        if not jacobian:
            return res, None, dp
        A = np.zeros((m + K + 1, m + K + 1))
        A[:m, :m] = (st.M * (bv * bq) + (st.C * bq if st.C is not None else 0.0) + Kt - c[2] * st.MJ - c[3] * st.M
                     - 2 * thd * bq * st.MJ)
        load = Rq[0].T * (rho * sh.ds_q * nq[:, 0])[None] + Rq[1].T * (rho * sh.ds_q * nq[:, 1])[None]   # (m, nq)
        A[:m, m:m + K] = -load @ (Vt[:, None] * gq + gam[:, None] * (Ct @ gq) + bg * cq)
        A[:m, -1] = -load @ (np.einsum("qk,qk->q", g_q, tqw) * gam)
        # the water's load on the fin's motion: the jump's V_t (the fin's velocity along the sheet,
        # the sheet's turn) and the jump's own turn with the slope
        dVt = _along(tqw, Rq, R, thd, bq) + _slope(Qq @ R, Jq, Rq, q, "t")
        dnq = _slope(None, Jq, Rq, q, "n")
        A[:m, :m] -= load @ (gam[:, None] * dVt) + (Rq[0].T * f[None]) @ dnq[0] + (Rq[1].T * f[None]) @ dnq[1]
        # the condition's dependence on the fin: its velocity, its turned points, its slope, its stretch
        dW = _along(nmw, Rm, R, thd, bq) + _slope(Qm @ R, Jm, Rm, q, "n")
        dJ = ((1.0 + Rm[2] @ q)[:, None] * Rm[2] + (Rm[3] @ q)[:, None] * Rm[3]) / Jm[:, None]
        A[m:m + K, :m] = -sh.proj @ (Jm[:, None] * dW + Wn[:, None] * dJ)
        A[m:m + K, m:m + K] = np.eye(K) - sh.proj @ (Jm[:, None] * (Cn @ gq))
        A[m:m + K, -1] = -sh.proj @ (Jm * np.einsum("mk,mk->m", g_m, nmw))
        A[-1, m:m + K] = sh.circulation_row
        A[-1, -1] = 1.0
        return res, A, dp

    def step(self) -> dict:
        st, sh = self.structure, self.sheet
        self.wake.move(self._free_velocity if self.free_wake else None, self.U, self.dt)
        ctx, x = self._begin()
        m, K = st.size, sh.n_terms
        x[:m] = st.rom.relax(x[:m], RELAX)
        res, A, dp = self._residual(x, ctx)
        lu = lu_factor(A)
        last = np.inf
        for it in range(1, MAX_ITERATIONS + 1):
            dx = lu_solve(lu, -res)
            x = x + dx
            q, a = x[:m], x[m:m + K]
            change = max(np.linalg.norm(dx[:m]) / (np.linalg.norm(q) + np.linalg.norm(self.q[-1]) + 1e-300),
                         np.linalg.norm(dx[m:m + K]) / (np.linalg.norm(a) + 1e-300),
                         abs(dx[-1]) / (abs(x[-1]) + np.abs(self.wake.strength).max(initial=0.0) + 1e-300))
            done = change <= TOLERANCE or it == MAX_ITERATIONS
            keep = holds(change, last)              # contracting fast: the Jacobian and its factors kept
            res, A, dp = self._residual(x, ctx, jacobian=not (done or keep))   # the last one's loads only
            if A is not None:
                lu = lu_factor(A)
            last = change
            if done:
                break
        self.iterations.append(it)
        q, a, g_new = x[:m], x[m:m + K], float(x[-1])
        (bq, rq), (bg, rg) = ctx["bq"], ctx["bg"]
        t, O, R = ctx["t"], ctx["O"], ctx["R"]
        qd = bq * q + rq
        self.q, self.qd = (self.q + [q])[-2:], (self.qd + [qd])[-2:]
        self.circ = (self.circ + [sh.circ_q @ a])[-2:]
        self.a, self.dp = a, dp
        self.a_hist, self.q_hist = (self.a_hist + [a])[-3:], (self.q_hist + [q])[-3:]
        Pq, _, nq, _, Rq = self.geometry(q, "q")
        Xq = self.world(Pq, t)
        Vq = self.rigid_velocity(Xq, t) + (Rq[:2] @ qd).T @ R.T
        Xte = self.world(self.geometry(q, "te")[0], t)[0]
        self.wake.shed(complex(Xte[0], Xte[1]), g_new)
        self.n += 1
        return self._loads(t, q, qd, a, dp, Xq, nq @ R.T, Vq, Rq, O, R)

    def _loads(self, t, q, qd, a, dp, Xq, nqw, Vq, Rq, O, R) -> dict:
        st, sh = self.structure, self.sheet
        f = dp * sh.ds_q
        S = sh.suction(a[0], self.rho)
        le = self.world(self.leading_edge[None], t)
        t_le = R[:, 0]                              # the root is clamped: the leading edge keeps the chord's tangent
        F = (f[:, None] * nqw).sum(axis=0) - (S * t_le if self.suction else 0.0)
        arm = Xq - O[None]
        M = float(np.sum(f * (arm[:, 0] * nqw[:, 1] - arm[:, 1] * nqw[:, 0])))
        if self.suction:
            le_arm = le[0] - O
            M += -S * (le_arm[0] * t_le[1] - le_arm[1] * t_le[0])
        v_le = self.rigid_velocity(le, t)[0]
        power = -float(np.sum(f * np.einsum("qk,qk->q", Vq, nqw)))
        if self.suction:
            power += S * (t_le @ v_le)
        rel = np.array([self.U, 0.0]) - v_le
        nrm = R[:, 1]
        c = self.pose.motion.load_coefficients(t)
        frame = st.F @ c + c[2] * (st.MJ @ q) + c[3] * (st.M @ q)
        Qw = Rq[0].T @ (f * (nqw @ R)[:, 0]) + Rq[1].T @ (f * (nqw @ R)[:, 1])
        return {"time": t, "thrust": -F[0], "lift": F[1], "moment": M, "power": power,
                "suction": S * t_le[0], "tip": st.tip @ q, "circulation": float(sh.circulation_row @ a),
                "a0": float(a[0]), "incidence": float(np.arctan2(rel @ nrm, rel @ R[:, 0])),
                "frame_on_elastic": float(qd @ frame), "water_on_elastic": float(qd @ Qw)}

    def _free_velocity(self, points: np.ndarray) -> np.ndarray:
        """The sheet's and the wake's velocity at wake points (the sheet as smoothed point vortices
        of its load points' gamma ds, where it was at the step before)."""
        t = self.n * self.dt
        v = induced(points, self.wake.centres, self.wake.strength, self.wake.delta)
        Xq = self.world(self.geometry(self.q[-1], "q")[0], t)
        return v + induced(points, Xq, (self.sheet.gamma_q @ self.a) * self.sheet.ds_q, self.wake.delta)
