"""The plate in a stream under large deflection (3D, `fin.deflection: large`): the vortex lattice
on the deformed plate, the rings shed from its deformed trailing edge, and the plate's
nonlinear reduced structure, solved together by Newton's method in each step (as `curved` for
the strip; the wake's bookkeeping is `stream3d.Stream3D`'s).

Geometry. A planform point (x, z) lies at P = (x_r + x, y_p, z) + u(x, z) in the fin frame, u the
mid-plane's displacement (all three components, `PlateSystem.surface_rows`), at X = O + R (P -
xi_O) in the stream. The rings' corners, no-flux points, centroids and the bound segments' force
points are such points; each ring's normal is that of its deformed diagonals, n = (c11 - c00) x
(c10 - c01) / |...|. Nothing is linearised: the linear model's lattice lies on the undeformed
plane with the deflection in its boundary condition (`stream3d`).

The step. Unknowns q (the reduced plate) and the rings' circulations G at t_{n+1}:

- no flux at each no-flux point: (A G + the newest wake stretch) . n = -(U ex + u_wake - V) . n, V
  the plate's velocity there (the frame's and R u'); A, the newest stretch's pull, the wake's
  velocity taken at the step's predicted geometry (held over the iterations, as in 2D);
- the plate: M q'' + C q' + f_r(q) = F c + theta'' M_J q + theta'^2 M_xy q + 2 theta' M_J q' + W^T f,
  the frame's fields at the deformed particles (M_xy, M_J: `PlateSystem.frame_masses`) and f the
  water's forces: rho g_s (Q_s x l_s) on every bound segment (Q_s the stream at its point without
  the bound rings' own velocity, linear in G as in `stream3d`; the full vector, on all three
  components of the deformed plate) and rho A dG/dt along each ring's deformed normal.

Newton's iterations on (q, G): the plate's tangent exact; in the water, the flux's and the
loads' dependence on G, on the plate's velocity and on the turning of the normals; the kernels
and the segments' directions held (a quasi-Newton; the residual itself exact at the held kernels).
Reported loads as `stream3d`: Kutta-Joukowski's on the segments with the bound rings' own
velocity, the unsteady part along the deformed normals, the suction the leading row's in-plane
force.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from . import lattice as lat
from ..hyperreduced import HOLD, holds
from .curved import extrapolate
from .stream2d import bdf
from .stream3d import Stream3D

TOLERANCE = 1e-6
MAX_ITERATIONS = 30
BACKTRACKS = 12           # a far Newton step that raises the residual is halved at most this many times


def dynamic_matrix(ctx: dict, M, C, MJ, Mxy, Kt):
    """The plate's own block of a step's Jacobian: d/dq of M q'' + C q' + f(q) - the frame's
    fields, q' and q'' by the step's BDF (ctx), Kt the internal force's tangent."""
    bq, bv, c, thd = ctx["bq"][0], ctx["bv"][0], ctx["c"], ctx["thd"]
    return M * (bv * bq) + (C * bq if C is not None else 0.0) + Kt - c[2] * MJ - c[3] * Mxy - 2 * thd * bq * MJ


class DeformedStream3D(Stream3D):
    """`Stream3D` with the lattice on the deformed plate (`structure`: a `LargeStructure3D`)."""

    def __post_init__(self):
        super().__post_init__()
        L = self.lattice
        st = self.structure
        nc, ns = self.nc, self.ns
        self.base = {"corners": self.fin_points(L.rings).reshape(-1, 3), "colloc": self.body["collocation"].reshape(-1, 3),
                     "centroid": self.body["centroid"].reshape(-1, 3), "seg": self.seg_at}
        # each ring's four corners in the corner grid (for the normals) and its segments' corners
        idx = np.arange((nc + 1) * (ns + 1)).reshape(nc + 1, ns + 1)
        self.c00, self.c01 = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
        self.c10, self.c11 = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
        A, B = [], []
        for i in range(nc):                                   # the order of Stream3D._bound_segments
            for j in range(ns):
                A.append(idx[i, j + 1])
                B.append(idx[i, j])
        for i in range(nc):
            for j in range(ns + 1):
                A.append(idx[i, j])
                B.append(idx[i + 1, j])
        self.seg_a, self.seg_b = np.array(A), np.array(B)
        # the segments' force points on the deformed segments themselves, as `Lattice.segment_points`
        # takes them between the corners (a point of the plate near its own segment but off it would
        # meet the segment's near-singular velocity): the spanwise lines' at their strip's no-flux
        # station, the streamwise sides' at their middles
        f = np.concatenate([np.tile(L.span_fraction, nc), np.full(nc * (ns + 1), 0.5)])
        Wseg = np.zeros((len(A), (nc + 1) * (ns + 1)))
        k = np.arange(len(A))
        first = k < nc * ns                                   # spanwise: B + f (A - B); streamwise: A + f (B - A)
        np.add.at(Wseg, (k, self.seg_b), np.where(first, 1 - f, f))
        np.add.at(Wseg, (k, self.seg_a), np.where(first, f, 1 - f))
        self.Wseg = Wseg
        self.base["seg"] = Wseg @ self.base["corners"]
        st.rows["seg"] = np.einsum("sp,cpm->csm", Wseg, st.rows["corners"])
        st.W_s = st.rows["seg"][1]
        self.q_hist = []
        self.held = None                   # the plate's reduced tangent at the last step's start
        self.iterations = []
        self.G_hist = []
        self.m = st.size

    # -- geometry

    def points(self, q: np.ndarray, where: str) -> np.ndarray:
        """Fin-frame points (k, 3) of the deformed plate: "corners", "colloc", "centroid", "seg"."""
        return self.base[where] + (self.structure.rows[where] @ q).T

    def moved(self, where: str, qd: np.ndarray) -> np.ndarray:
        """The elastic velocity (k, 3), fin frame, of the plate's points `where` at the rate qd."""
        return np.einsum("cpm,m->pc", self.structure.rows[where], qd)

    def onto(self, where: str, F: np.ndarray) -> np.ndarray:
        """The generalised forces of point forces F (k, 3), fin frame, at the plate's points `where`."""
        return np.einsum("cpm,pc->m", self.structure.rows[where], F)

    def internal(self, q: np.ndarray, jacobian: bool, held):
        """The plate's internal force at q and its tangent (the `held` one if given, None if not
        asked for): the reduced model's."""
        rom = self.structure.rom
        return rom.tangent(q) if jacobian and held is None else (rom.force(q), held)

    def normals(self, corners: np.ndarray):
        """Each ring's unit normal (N, 3) and the cross product c and its length (for dn/dq)."""
        d1 = corners[self.c11] - corners[self.c00]
        d2 = corners[self.c10] - corners[self.c01]
        c = np.cross(d1, d2)
        nc = np.linalg.norm(c, axis=1)
        return c / nc[:, None], d1, d2, nc

    def dnormal(self, n, d1, d2, nc):
        """dn/dq (N, 3, m) from the corners' rows."""
        R = self.structure.rows["corners"]                    # (3, Nc, m)
        dd1 = R[:, self.c11] - R[:, self.c00]                 # (3, N, m)
        dd2 = R[:, self.c10] - R[:, self.c01]
        dc = (np.cross(np.moveaxis(dd1, 0, -1), d2[:, None, :]) + np.cross(d1[:, None, :], np.moveaxis(dd2, 0, -1)))
        dc = np.moveaxis(dc, -1, 1)                           # (N, 3, m)
        proj = np.eye(3)[None] - n[:, :, None] * n[:, None, :]
        return np.einsum("kab,kbm->kam", proj, dc) / nc[:, None, None]

    # -- the step

    def predict(self) -> np.ndarray:
        """The step's predictor of the plate: extrapolated, its stretch relaxed (`relax`)."""
        return self.structure.rom.relax(extrapolate(self.q_hist, self.q[-1]), tangent=self.held)

    def _begin(self):
        """What a step holds: the frame, the BDF coefficients, the kernels at the predicted
        geometry (the bound rings on the no-flux points and on the segments' points, the newest
        stretch's pull) and the wake's velocity there; the predictor (and the stretch relaxed)."""
        t = (self.n + 1) * self.dt
        O, R, _, thd = self.frame(t)
        q = self.predict()
        G = extrapolate(self.G_hist, self.G[-1])
        corners = self.points(q, "corners")
        Pk, Ps = self.points(q, "colloc"), self.points(q, "seg")
        n, _, _, _ = self.normals(corners)
        grid = corners.reshape(self.nc + 1, self.ns + 1, 3)
        N = self.nc * self.ns
        uk = lat.ring_velocity(Pk, grid, self.core).reshape(len(Pk), N, 3)       # fin frame
        us = lat.ring_velocity(Ps, grid, self.core).reshape(len(Ps), N, 3)
        Xk, Xs = self.world(Pk, t), self.world(Ps, t)
        te_now = self.world(grid[-1], t)
        u_new, v_last = self.newest_velocity(np.vstack([Xk, Xs]), te_now)      # per unit G_te, world
        vw = self.wake_velocity(np.vstack([Xk, Xs]), te_now) + v_last
        nk = len(Xk)
        ctx = {"t": t, "O": O, "R": R, "thd": thd, "bq": bdf(self.q, self.dt), "bv": bdf(self.qd, self.dt),
               "bg": bdf(self.G, self.dt), "c": self.motion.load_coefficients(t), "uk": uk, "us": us,
               "u_new_k": u_new[:nk], "u_new_s": u_new[nk:], "vw_k": vw[:nk], "vw_s": vw[nk:],
               "v_prev_s": np.einsum("pjk,j->pk", u_new[nk:], self.G[-1][self.te]), "te_now": te_now}
        return ctx, np.concatenate([q, G])

    def _residual(self, x: np.ndarray, ctx: dict, jacobian: bool = True, held: np.ndarray | None = None):
        """(the residual, the Jacobian or None, what the loads need) at x = (q, G)."""
        st = self.structure
        res, out = self._state(x, ctx, jacobian, held)
        if not jacobian:
            return res, None, out
        return res, self._jacobian(ctx, out, dynamic_matrix(ctx, st.M, st.C, st.MJ, st.Mxy, out["Kt"])), out

    def _state(self, x: np.ndarray, ctx: dict, jacobian: bool = False, held: np.ndarray | None = None):
        """The residual at x = (q, G) (the plate's equations, then the no-flux points') and the
        step's quantities at x (the plate's tangent "Kt" when `jacobian`)."""
        st, L, rho = self.structure, self.lattice, self.rho
        m = self.m
        q, G = x[:m], x[m:]
        R, thd, c, t = ctx["R"], ctx["thd"], ctx["c"], ctx["t"]
        (bq, rq), (bv, rv), (bg, rg) = ctx["bq"], ctx["bv"], ctx["bg"]
        qd = bq * q + rq
        qdd = bv * qd + rv
        corners = self.points(q, "corners")
        n, d1, d2, ncr = self.normals(corners)                     # fin frame
        nw = n @ R.T
        Pk, Ps, Pc = self.points(q, "colloc"), self.points(q, "seg"), self.points(q, "centroid")
        Xk, Xs = self.world(Pk, t), self.world(Ps, t)
        Vk = self._velocity(Xk, t) + self.moved("colloc", qd) @ R.T
        Vs = self._velocity(Xs, t) + self.moved("seg", qd) @ R.T
        stream = np.array([self.U, 0.0, 0.0])
        G_te = G[self.te]
        # no flux: the bound rings (fin frame kernels, turned), the newest stretch with G_te, the rest
        Qk = stream + ctx["vw_k"] - Vk + np.einsum("pjk,j->pk", ctx["u_new_k"], G_te)
        vb = np.einsum("pnk,n->pk", ctx["uk"], G) @ R.T
        res_f = np.einsum("pk,pk->p", Qk + vb, nw)
        # the water's forces on the plate: Kutta-Joukowski on the segments (the stream at each
        # without the bound rings' own velocity), the unsteady part along each ring's normal
        l = (corners[self.seg_b] - corners[self.seg_a]) @ R.T       # world
        Qs = stream + ctx["vw_s"] + ctx["v_prev_s"] - Vs
        gs = self.seg_rows @ G
        Fs = rho * gs[:, None] * np.cross(Qs, l)                   # world (S, 3)
        dG = bg * G + rg
        area = L.area.ravel()
        Fu = rho * (dG * area)[:, None] * nw
        Qw = self.onto("seg", Fs @ R) + self.onto("centroid", Fu @ R)     # fin frame
        fr, Kt = self.internal(q, jacobian, held)
        res_s = (st.M @ qdd + (st.C @ qd if st.C is not None else 0.0) + fr - st.F @ c - c[2] * (st.MJ @ q)
                 - c[3] * (st.Mxy @ q) - 2 * thd * (st.MJ @ qd) - Qw)
        out = {"Fs": Fs, "Fu": Fu, "Vs": Vs, "Xs": Xs, "nw": nw, "Pc": Pc, "qd": qd, "dG": dG, "Qw": Qw,
               "corners": corners, "Kt": Kt, "geometry": (n, d1, d2, ncr, Qs, l, gs, Qk + vb)}
        return np.concatenate([res_s, res_f]), out

    def _jacobian(self, ctx: dict, out: dict, Ks: np.ndarray) -> np.ndarray:
        """The step's Jacobian (m + N) at the state of `out` on the rows `structure.rows` (m
        columns), the plate's own block Ks (m, m) given (`dynamic_matrix`)."""
        st, L, rho = self.structure, self.lattice, self.rho
        rows = st.rows
        m, N = Ks.shape[0], self.nc * self.ns
        R, thd = ctx["R"], ctx["thd"]
        bq, bg = ctx["bq"][0], ctx["bg"][0]
        n, d1, d2, ncr, Qs, l, gs, Qkv = out["geometry"]
        nw = out["nw"]
        area = L.area.ravel()
        Jm = np.zeros((m + N, m + N))
        Jm[:m, :m] = Ks
        # the loads in G: d Fs / d G = rho (Qs x l) seg_rows, d Fu / d G = rho bg A n
        kj = rho * np.cross(Qs, l) @ R                              # (S, 3) fin frame, per unit g_s
        dQw_G = (self.seg_sparse.T @ np.einsum("cpm,pc->pm", rows["seg"], kj)).T \
            + np.einsum("cpm,pc->mp", rows["centroid"], rho * bg * area[:, None] * n)
        Jm[:m, m:] = -dQw_G
        # the loads in q: the plate's velocity in Qs (its frame velocity and R u')
        RUs = np.einsum("ab,bpm->apm", R, rows["seg"])             # (3, S, m) world
        turn = np.stack([-RUs[1], RUs[0], np.zeros_like(RUs[2])])
        dQs = -(bq * RUs + thd * turn)                               # (3, S, m)
        dFs = rho * gs[:, None, None] * np.cross(np.moveaxis(dQs, 0, -1), l[:, None, :])   # (S, m, 3) world
        S = len(l)
        Jm[:m, :m] -= rows["seg"].reshape(3 * S, m).T @ np.moveaxis(dFs @ R, 2, 0).reshape(3 * S, m)
        # the flux in q: the plate's velocity and its moved points, and the normals' turn
        RUk = np.einsum("ab,bpm->apm", R, rows["colloc"])
        turnk = np.stack([-RUk[1], RUk[0], np.zeros_like(RUk[2])])
        dQk = -(bq * RUk + thd * turnk)                              # (3, N, m)
        dn = self.dnormal(n, d1, d2, ncr)                            # (N, 3, m) fin frame
        Jm[m:, :m] = np.einsum("cpm,pc->pm", dQk, nw) + np.einsum("pc,pcm->pm", Qkv @ R, dn)
        Jm[m:, m:] = np.einsum("pnk,pk->pn", ctx["uk"], n)
        Jm[m:, m + self.te] += np.einsum("pjk,pk->pj", ctx["u_new_k"], nw)
        return Jm

    def step(self) -> dict:
        self._advance_wake()
        ctx, x = self._begin()
        m = self.m
        res, A, out = self._residual(x, ctx)
        self.held = out["Kt"]
        lu = lu_factor(A)
        last = np.inf
        for it in range(1, MAX_ITERATIONS + 1):
            dx = lu_solve(lu, -res)
            change = self._change(x, dx)
            done = change <= TOLERANCE or it == MAX_ITERATIONS
            keep = holds(change, last)              # contracting fast: the whole Jacobian and its factors kept
            trial = self._residual(x + dx, ctx, jacobian=not (done or keep), held=out["Kt"] if keep else None)
            if change > HOLD and np.linalg.norm(trial[0]) > np.linalg.norm(res):
                dx, trial = self._backtrack(x, dx, res, ctx)
                change, done = self._change(x, dx), it == MAX_ITERATIONS
            x = x + dx
            res, J, out = trial
            if J is not None:
                lu = lu_factor(J)
            last = change
            if done:
                break
        self.iterations.append(it)
        return self._accept(x, ctx, out)

    def _advance_wake(self) -> None:
        """The wake moved over the step: by U dt, or by its own velocity too (a free wake)."""
        if self.free_wake and len(self.wake_G):
            self._convect_free()
        else:
            self.wake_pts = self.wake_pts + np.array([self.U * self.dt, 0.0, 0.0])

    def _accept(self, x: np.ndarray, ctx: dict, out: dict) -> dict:
        """The step's solution x = (q, G) kept, its loads, and the row it sheds into the wake."""
        m = self.m
        q, G = x[:m], x[m:]
        qd = out["qd"]
        self.forces = (out["Fs"] @ ctx["R"], out["Fu"] @ ctx["R"])      # the water's on the plate, fin frame
        self.q, self.qd, self.G = (self.q + [q])[-2:], (self.qd + [qd])[-2:], (self.G + [G])[-2:]
        self.q_hist, self.G_hist = (self.q_hist + [q])[-3:], (self.G_hist + [G])[-3:]
        loads = self._loads3(ctx, q, qd, G, out)
        te_now = self.world(out["corners"].reshape(self.nc + 1, self.ns + 1, 3)[-1], ctx["t"])
        self.wake_pts = np.vstack([te_now[None], self.wake_pts])
        self.wake_G = np.vstack([G[self.te][None], self.wake_G])
        self.wake_dur = np.concatenate([[1], self.wake_dur])
        self._merge()
        self.n += 1
        return loads

    def _change(self, x: np.ndarray, dx: np.ndarray) -> float:
        """A Newton iteration's relative change: of the plate's coordinates and of the circulations."""
        m = self.m
        return max(np.linalg.norm(dx[:m]) / (np.linalg.norm(x[:m] + dx[:m]) + np.linalg.norm(self.q[-1]) + 1e-300),
                   np.linalg.norm(dx[m:]) / (np.linalg.norm(x[m:] + dx[m:]) + 1e-300))

    def _backtrack(self, x: np.ndarray, dx: np.ndarray, res: np.ndarray, ctx: dict):
        """A far Newton step that raised the residual, halved until it lowers it (at most
        BACKTRACKS times): Newton's direction lowers |res| for any weighting of its rows, and a
        step's first iterate far from the state (a fast start-up, the tangent near singular
        there) otherwise leaves for where the fin's tangent is indefinite. Returns the step taken
        and the residual, the Jacobian (fresh) and the outputs there."""
        norm = np.linalg.norm(res)
        for _ in range(BACKTRACKS):
            dx = 0.5 * dx
            trial = self._residual(x + dx, ctx, jacobian=False)
            if np.linalg.norm(trial[0]) < norm:
                break
        return dx, self._residual(x + dx, ctx)

    def _loads3(self, ctx, q, qd, G, out) -> dict:
        st, L, rho = self.structure, self.lattice, self.rho
        t, O, R = ctx["t"], ctx["O"], ctx["R"]
        corners = out["corners"]
        l = (corners[self.seg_b] - corners[self.seg_a]) @ R.T
        Xs, Vs, nw = out["Xs"], out["Vs"], out["nw"]
        gam = self.seg_rows @ G
        stream = np.array([self.U, 0.0, 0.0])
        V = stream + ctx["vw_s"] - Vs + np.einsum("pjk,j->pk", ctx["u_new_s"], G[self.te]) \
            + np.einsum("snk,n->sk", ctx["us"], G) @ R.T
        Fs = rho * gam[:, None] * np.cross(V, l)
        Xc = self.world(out["Pc"], t)
        Fu = out["Fu"]
        Vc = self._velocity(Xc, t) + self.moved("centroid", qd) @ R.T
        lead = self.seg_lead
        n_lead = nw                                                 # each spanwise segment's ring's normal
        Fl = Fs[lead]
        lead_inplane = Fl - np.einsum("pk,pk->p", Fl, n_lead)[:, None] * n_lead
        F = Fs.sum(axis=0) + Fu.sum(axis=0)
        Mo = np.cross(Xs - O, Fs).sum(axis=0) + np.cross(Xc - O, Fu).sum(axis=0)
        if not self.suction:
            F = F - lead_inplane.sum(axis=0)
            Mo = Mo - np.cross(Xs[lead] - O, lead_inplane).sum(axis=0)
        power = -(np.einsum("sk,sk->", Fs, Vs) + np.einsum("pk,pk->", Fu, Vc))
        if not self.suction:
            power += np.einsum("sk,sk->", lead_inplane, Vs[lead])
        c = self.motion.load_coefficients(t)
        frame = st.F @ c + c[2] * (st.MJ @ q) + c[3] * (st.Mxy @ q)
        rel = stream - self._velocity(self.world(self.root_le, t), t)
        return {"time": t, "incidence": float(np.arctan2(rel @ R[:, 1], rel @ R[:, 0])), "thrust": -F[0],
                "lift": F[1], "side_force": F[2], "moment": Mo[2], "roll_moment": Mo[0], "yaw_moment": Mo[1],
                "power": power, "suction": -lead_inplane.sum(axis=0)[0], "tip": st.tip @ q,
                "frame_on_elastic": float(qd @ frame), "water_on_elastic": float(qd @ out["Qw"])}


def _convect_free(self) -> None:
    """The free wake moved by U dt and the velocity the deformed rings and the wake induce."""
    t = self.n * self.dt
    P = self.wake_pts.reshape(-1, 3)
    grid = self.world(self.points(self.q[-1], "corners"), t).reshape(self.nc + 1, self.ns + 1, 3)
    A, B = lat.ring_segments(grid)
    v = self.wake_velocity(P, grid[-1]) + lat.velocity(P, A.reshape(-1, 3), B.reshape(-1, 3),
                                                      np.repeat(self.G[-1], 4), self.core)
    self.wake_pts = (P + self.dt * (v + np.array([self.U, 0.0, 0.0]))).reshape(self.wake_pts.shape)


DeformedStream3D._convect_free = _convect_free


class LargeStructure3D:
    """The plate's nonlinear reduced model as the deformed lattice sees it: rom (f_r, tangent), M,
    C (or None), F (m, 4), M_J, M_xy (m, m), rows {"corners", "colloc", "centroid", "seg"} (3, k, m)
    of the plate's (u_x, u_y, u_z) in the fin frame, tip (2, m). Rows of W at the lattice's points
    (W_k, W_c, W_s) for what the linear structure's users read."""

    def __init__(self, rom, M, C, F, MJ, Mxy, rows, tip):
        self.rom, self.M, self.C, self.F, self.MJ, self.Mxy, self.rows, self.tip = rom, M, C, F, MJ, Mxy, rows, tip
        self.W_k, self.W_c, self.W_s = rows["colloc"][1], rows["centroid"][1], rows["seg"][1]

    @property
    def size(self) -> int:
        return self.M.shape[0]


def large_structure3d(sys_, lattice, rom, case) -> LargeStructure3D:
    """The plate system's rows and matrices on the nonlinear basis rom.V."""
    V = rom.V
    d = case.dynamic
    Mr = V.T @ (sys_.M @ V)
    Cr = d.rayleigh(Mr, np.eye(V.shape[1]))
    Mxy, MJ = sys_.frame_masses()
    MJr = V.T @ (MJ @ V)

    def rows(xz):
        return np.stack([r @ V for r in sys_.surface_rows(xz)])

    R = {"corners": rows(lattice.rings.reshape(-1, 2)), "colloc": rows(lattice.collocation.reshape(-1, 2)),
         "centroid": rows(lattice.centroid.reshape(-1, 2)), "seg": rows(lattice.segment_points)}
    ix, iy = sys_.tip_dofs()
    Mxyr = V.T @ (Mxy @ V)
    return LargeStructure3D(rom, 0.5 * (Mr + Mr.T), Cr, V.T @ sys_.fs_basis.T, 0.5 * (MJr - MJr.T),
                            0.5 * (Mxyr + Mxyr.T), R, V[[ix, iy]])
