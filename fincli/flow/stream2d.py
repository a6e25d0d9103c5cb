"""A fin swimming in a stream (2D): its reduced structure, the vortex sheet on its chord and the
wake it sheds, solved together in each step.

Frames. The water comes at U along +x (from the fin's root, its leading edge, to its tip). The
ankle O heaves by h(t) along y and turns the fin by theta(t) (counter-clockwise), as in `fin
dynamic`: a point xi of the fin frame is at X = O(t) + R(theta) (xi - xi_O) and moves with the
rigid velocity V = (0, h') + theta' z x (X - O); the fin's elastic deflection u is linear in
that frame (`model.System`), w its mid-line's normal displacement and w' = dw/dx
(`System.normal_rows`). The sheet lies on the chord line in the fin frame (tangent tau =
R e_x, normal n = R e_y), which follows the ankle's large heave and pitch exactly.

The three parts, at t_{n+1}:

- structure (reduced, q: M_r q'' + C_r q' + K_r q = F_r c(t) + W_q^T diag(ds) dp): the frame
  loads of `fin dynamic` and the pressure jump dp on the mid-line;
- sheet (`sheet.Sheet`): a = P [V_n - W q' - V_t W' q + g Gamma_new], the water's relative
  normal velocity V_n = (U ex + u_wake - V) . n with the elastic terms of the linearised
  condition on the deflected line, g the newest wake element's normal velocity per unit
  circulation;
- Kelvin: Gamma_b(a) + Gamma_new = -(the wake's circulation).

The pressure dp = rho (V_t gamma(a) + dGamma(s)/dt) depends on the rate of a, and through it on
the fin's acceleration: the water's added mass, some 80 times the fin's own (mass ratio
rho_s h / (rho c) ~ 0.012). Lagged by a step it would make an explicit scheme unstable, so the
three are one linear system in (q, a, Gamma_new) per step, with every time derivative (q', q''
and dGamma/dt) by the same second-order backward difference (BDF2; backward Euler for the first
step), so that the added mass and the fin's mass are integrated alike. V_t multiplies the
unknowns: it is taken with the old wake's velocities at the step's geometry and the new
element's strength extrapolated from the last two steps; the new element's normal velocity is
implicit, and the body's motion is exact.

Forces on the fin: dp (n - w' tau) over the mid-line and the leading-edge suction S = pi rho c
a0^2 / 4 along -tau; thrust T = -F_x, lift L = F_y (the swimming direction and across it), the
moment about the ankle, and the power the fin gives the water P = -int dp (V . n + w' - w' V .
tau) ds + S tau . V_LE, whose cycle mean is the ankle's mean power.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .sheet import Sheet, induced
from .wake import Wake, panel_velocity


def bdf(hist: list, dt: float):
    """(beta, rest) with x' = beta x_{n+1} + rest from the last two values of hist: BDF2, or
    backward Euler at the first step."""
    if len(hist) < 2:
        return 1.0 / dt, -hist[-1] / dt
    return 1.5 / dt, (-4.0 * hist[-1] + hist[-2]) / (2 * dt)


@dataclass
class Structure:
    """The fin's reduced model as the stream sees it: M, C, K (m, m); F (m, 4) the frame's four
    load fields; the normal displacement and slope rows at the sheet's projection points
    (W_m, Wx_m: (M, m)) and load points (W_q, Wx_q: (nq, m)); tip (2, m): the tip's (x, y)."""

    M: np.ndarray
    C: np.ndarray | None
    K: np.ndarray
    F: np.ndarray
    W_m: np.ndarray
    Wx_m: np.ndarray
    W_q: np.ndarray
    Wx_q: np.ndarray
    tip: np.ndarray

    @property
    def size(self) -> int:
        return self.M.shape[0]


@dataclass
class Pose:
    """The ankle's rigid motion: O(t), theta(t) and their rates, from a `dynamic.Motion`."""

    motion: object
    pivot: np.ndarray             # xi_O, the pivot in the fin frame [m]

    def at(self, t: float):
        m = self.motion
        th, thd = float(m.theta(t)), float(m.theta(t, 1))
        h, hd = float(m.heave(t)), float(m.heave(t, 1))
        return np.array([self.pivot[0], self.pivot[1] + h]), th, np.array([0.0, hd]), thd


@dataclass
class Stream:
    """The coupled step. `run` steps it; the state is the fin's (q, q' at the last two steps),
    the sheet's Gamma(s) at the load points (last two steps) and the wake."""

    structure: Structure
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
    wake: Wake | None = None

    def __post_init__(self):
        m = self.structure.size
        self.q, self.qd = [np.zeros(m)], [np.zeros(m)]
        self.circ = [np.zeros(len(self.sheet.theta_q))]
        te0 = self.points(np.array([self.sheet.c]), 0.0)[0]
        self.wake = Wake.behind(te0, self.sheet.c, self.U, self.dt)

    # -- geometry

    def frame(self, t: float):
        O, th, Od, thd = self.pose.at(t)
        tau, nrm = np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])
        return O, tau, nrm, Od, thd

    def points(self, s: np.ndarray, t: float) -> np.ndarray:
        """Positions (len(s), 2) of the chord points s [m from the leading edge] at t."""
        O, tau, nrm, _, _ = self.frame(t)
        xi = self.leading_edge - self.pose.pivot
        return O[None] + (xi[0] + s)[:, None] * tau[None] + xi[1] * nrm[None]

    def velocities(self, X: np.ndarray, t: float) -> np.ndarray:
        O, _, _, Od, thd = self.frame(t)
        r = X - O[None]
        return Od[None] + thd * np.stack([-r[:, 1], r[:, 0]], axis=1)

    # -- the step

    def _bdf(self, hist: list):
        return bdf(hist, self.dt)

    def step(self) -> dict:
        st, sh, rho, U = self.structure, self.sheet, self.rho, self.U
        t = (self.n + 1) * self.dt
        self.wake.move(self._free_velocity if self.free_wake else None, U, self.dt)
        O, tau, nrm, _, _ = self.frame(t)
        Xm, Xq = self.points(sh.s_m, t), self.points(sh.s_q, t)
        stream = np.array([U, 0.0])
        rel_m = stream[None] + self.wake.velocity(Xm) - self.velocities(Xm, t)
        rel_q = stream[None] + self.wake.velocity(Xq) - self.velocities(Xq, t)
        te = self.points(np.array([sh.c]), t)[0]
        edge, trail = np.array([complex(te[0], te[1])]), np.array([self.wake.trail])
        Vn_m = rel_m @ nrm
        g_m = panel_velocity(Xm, edge, trail, np.ones(1)) @ nrm
        # V_t multiplies the unknowns: the element to be shed enters it with its strength
        # extrapolated from the last two (left out, its lag of a step near the edge made the
        # step error of order 0.2 on a flexible fin); its normal velocity is implicit (g_m)
        if len(self.wake):
            last = self.wake.strength[-2:]
            g_pred = np.array([2 * last[-1] - last[0] if len(last) == 2 else last[-1]])
            rel_m = rel_m + panel_velocity(Xm, edge, trail, g_pred)
            rel_q = rel_q + panel_velocity(Xq, edge, trail, g_pred)
        Vt_m, Vt_q = rel_m @ tau, rel_q @ tau

        m, K = st.size, sh.n_terms
        bq, rq = self._bdf(self.q)
        bv, rv = self._bdf(self.qd)
        bg, rg = self._bdf(self.circ)
        # q' = bq q + rq,  q'' = bv q' + rv = bv bq q + bv rq + rv
        A = np.zeros((m + K + 1, m + K + 1))
        r = np.zeros(m + K + 1)
        C = st.C if st.C is not None else 0.0
        A[:m, :m] = st.M * (bv * bq) + (C * bq if st.C is not None else 0.0) + st.K
        loads = st.W_q.T * (rho * sh.ds_q)[None]                       # (m, nq)
        A[:m, m:m + K] = -loads @ (Vt_q[:, None] * sh.gamma_q + bg * sh.circ_q)
        c = self.pose.motion.load_coefficients(t)
        r[:m] = st.F @ c - st.M @ (bv * rq + rv) - (C @ rq if st.C is not None else 0.0) + loads @ rg
        P = sh.proj
        A[m:m + K, :m] = P @ (st.W_m * bq + Vt_m[:, None] * st.Wx_m)
        A[m:m + K, m:m + K] = np.eye(K)
        A[m:m + K, -1] = -(P @ g_m)
        r[m:m + K] = P @ (Vn_m - st.W_m @ rq)
        A[-1, m:m + K] = sh.circulation_row
        A[-1, -1] = 1.0
        r[-1] = -self.wake.total
        x = np.linalg.solve(A, r)
        q, a, g_new = x[:m], x[m:m + K], float(x[-1])
        qd = bq * q + rq
        circ = sh.circ_q @ a
        dp = rho * (Vt_q * (sh.gamma_q @ a) + bg * circ + rg)
        self.q, self.qd, self.circ = (self.q + [q])[-2:], (self.qd + [qd])[-2:], (self.circ + [circ])[-2:]
        self.a = a
        self.wake.shed(complex(edge[0]), g_new)
        self.n += 1
        return self._loads(t, q, qd, a, dp, Xq, O, tau, nrm)

    def _loads(self, t, q, qd, a, dp, Xq, O, tau, nrm) -> dict:
        st, sh = self.structure, self.sheet
        w, wx, wd = st.W_q @ q, st.Wx_q @ q, st.W_q @ qd
        f = dp * sh.ds_q                                               # the jump's force per point
        S = sh.suction(a[0], self.rho)
        F = (f.sum() * nrm - (f @ wx) * tau) - (S * tau if self.suction else 0.0)
        arm = Xq - O[None]
        cross = arm[:, 0] * nrm[1] - arm[:, 1] * nrm[0]               # (X - O) x n
        le = self.points(np.array([0.0]), t)
        le_arm = le[0] - O
        M = f @ cross + (-S * (le_arm[0] * tau[1] - le_arm[1] * tau[0]) if self.suction else 0.0)
        V = self.velocities(Xq, t)
        v_le = self.velocities(le, t)[0]
        power = -(f @ (V @ nrm + wd - wx * (V @ tau)))
        if self.suction:
            power += S * (tau @ v_le)
        rel = np.array([self.U, 0.0]) - v_le                          # the stream met at the leading edge
        frame = st.F @ self.pose.motion.load_coefficients(t)
        return {"time": t, "thrust": -F[0], "lift": F[1], "moment": M, "power": power,
                "suction": S * tau[0], "tip": st.tip @ q, "circulation": float(sh.circulation_row @ a),
                "a0": float(a[0]), "incidence": float(np.arctan2(rel @ nrm, rel @ tau)),
                # the rates of work on the fin's elastic motion: of the frame's loads and of the water's
                "frame_on_elastic": float(qd @ frame), "water_on_elastic": float(qd @ (st.W_q.T @ f))}

    def _free_velocity(self, points: np.ndarray) -> np.ndarray:
        """The sheet's and the wake's velocity at wake points (the sheet as smoothed point vortices
        of its load points' gamma ds, at the geometry of the step before)."""
        t = self.n * self.dt
        v = induced(points, self.wake.centres, self.wake.strength, self.wake.delta)
        if self.a is not None:
            Xq = self.points(self.sheet.s_q, t)
            v = v + induced(points, Xq, (self.sheet.gamma_q @ self.a) * self.sheet.ds_q, self.wake.delta)
        return v
