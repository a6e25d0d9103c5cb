"""Heave and pitch in the ankle's moving frame (paper section 4, docs/reference.md).

The frame turns by theta(t) = theta0 sin(2 pi f t) and heaves by h(t) = h0 sin(2 pi f t - psi).
In it every particle feels (x, y from the pivot O, paper eq. 5)

    F = -[h'' sin(theta) - y theta'' - x theta'^2,  h'' cos(theta) + x theta'' - y theta'^2]
      = a ex + b ey + theta'' rot + theta'^2 rad,   a = -h'' sin(theta), b = -h'' cos(theta),

so each step's load is four axpy's of precomputed vectors (`System.fs_basis`, `fp_basis`).
The coupled system M_g X'' + C_g X' + K_g X = F(t), with

    M_g = [M 0; -C^T Q],  C_g = [alpha M + beta K, 0; 0, B],  K_g = [K C; 0 H],

is integrated by generalized-alpha (Chung & Hulbert 1993); Newmark's average acceleration
(beta = 1/4, gamma = 1/2) is its case alpha_m = alpha_f = 0. Constant step, one LU for the run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from .config import Kinematics
from .modal import CoupledScaling, SolverError, coupled_blocks, coupled_damping, factorize, static_response
from .model import Outputs, System


# ----------------------------------------------------------------------------- kinematics

@dataclass(frozen=True)
class Motion:
    """theta(t) [rad] and h(t) [m] with their exact derivatives up to the third."""

    theta0: float
    h0: float
    psi: float
    omega: float

    @classmethod
    def of(cls, k: Kinematics) -> "Motion":
        return cls(np.radians(k.pitch_amplitude), k.heave_amplitude, np.radians(k.phase),
                   2 * np.pi * k.frequency)

    def theta(self, t, d=0):
        """d-th time derivative of theta0 sin(omega t)."""
        return self.theta0 * self.omega ** d * np.sin(self.omega * t + d * np.pi / 2)

    def heave(self, t, d=0):
        """d-th time derivative of h0 sin(omega t - psi)."""
        return self.h0 * self.omega ** d * np.sin(self.omega * t - self.psi + d * np.pi / 2)

    def load_coefficients(self, t) -> np.ndarray:
        """(a, b, theta'', theta'^2) of F at time t."""
        th, th1, th2 = self.theta(t), self.theta(t, 1), self.theta(t, 2)
        h2 = self.heave(t, 2)
        return np.array([-h2 * np.sin(th), -h2 * np.cos(th), th2, th1 ** 2])

    def load_coefficient_rates(self, t) -> np.ndarray:
        """Time derivatives of `load_coefficients`."""
        th, th1, th2, th3 = (self.theta(t, d) for d in range(4))
        h2, h3 = self.heave(t, 2), self.heave(t, 3)
        return np.array([-h3 * np.sin(th) - h2 * np.cos(th) * th1,
                         -h3 * np.cos(th) + h2 * np.sin(th) * th1,
                         th3, 2 * th1 * th2])


# ----------------------------------------------------------------------------- integrator

@dataclass(frozen=True)
class AlphaParameters:
    alpha_m: float
    alpha_f: float
    beta: float
    gamma: float

    @classmethod
    def newmark(cls) -> "AlphaParameters":
        return cls(0.0, 0.0, 0.25, 0.5)

    @classmethod
    def generalized_alpha(cls, rho_inf: float) -> "AlphaParameters":
        """Chung–Hulbert: second order, spectral radius rho_inf at infinite frequency."""
        am = (2 * rho_inf - 1) / (rho_inf + 1)
        af = rho_inf / (rho_inf + 1)
        return cls(am, af, 0.25 * (1 - am + af) ** 2, 0.5 - am + af)


@dataclass(frozen=True)
class StepCoefficients:
    """The scalars of one generalized-alpha step, shared by the sparse and the dense integrators.

    With a_{n+1} = c1 (x_{n+1} - x_n) - c2 v_n - c3 a_n and v_{n+1} = v_n + dt ((1 - g) a_n + g a_{n+1}),
    the balance at n+1-alpha is S x_{n+1} = f + M (mx x + mv v + ma a) + C (cx x + cv v + ca a)
    - alpha_f K x, with S = (1 - alpha_m) c1 M + (1 - alpha_f) g c1 dt C + (1 - alpha_f) K.
    """

    dt: float
    par: AlphaParameters

    @property
    def c(self):
        b, dt = self.par.beta, self.dt
        return 1 / (b * dt * dt), 1 / (b * dt), 1 / (2 * b) - 1

    def lhs(self, M, C, K):
        p, (c1, _, _) = self.par, self.c
        S = (1 - p.alpha_m) * c1 * M + (1 - p.alpha_f) * K
        if C is not None:
            S = S + (1 - p.alpha_f) * p.gamma * c1 * self.dt * C
        return S

    @property
    def mass_terms(self):
        """(mx, mv, ma): the mass matrix's share of the right-hand side."""
        p, (c1, c2, c3) = self.par, self.c
        return (1 - p.alpha_m) * c1, (1 - p.alpha_m) * c2, (1 - p.alpha_m) * c3 - p.alpha_m

    @property
    def damping_terms(self):
        """(cx, cv, ca): the damping matrix's share of the right-hand side."""
        p, dt, (c1, c2, c3) = self.par, self.dt, self.c
        g = p.gamma
        return ((1 - p.alpha_f) * g * c1 * dt, (1 - p.alpha_f) * (g * c2 * dt - 1) - p.alpha_f,
                -(1 - p.alpha_f) * dt * (1 - g - g * c3))


class Integrator:
    """Constant-step generalized-alpha for M a + C v + K x = f, one LU of the step matrix.

    Unknown x_{n+1}; a_{n+1} = c1 (x_{n+1} - x_n) - c2 v_n - c3 a_n, v_{n+1} from Newmark;
    balance at n+1-alpha: M a_{n+1-am} + C v_{n+1-af} + K x_{n+1-af} = f(t_{n+1-af}).
    """

    def __init__(self, M, C, K, dt: float, par: AlphaParameters, perm=None):
        # The products of every step want CSR (what coupled_operators gives; tocsr is then free).
        self.M, self.K = M.tocsr(), K.tocsr()
        self.C = C.tocsr() if C is not None else None
        self.dt, self.par = dt, par
        self.co = StepCoefficients(dt, par)
        self.c1, self.c2, self.c3 = self.co.c
        t0 = time.perf_counter()
        self.lu = factorize(self.co.lhs(M, C, K), perm)
        self.factor_time = time.perf_counter() - t0

    def step(self, x, v, a, f):
        """Advance one step with f = f(t_{n+1-alpha_f}); returns (x, v, a) at n+1."""
        p, dt, c1, c2, c3 = self.par, self.dt, self.c1, self.c2, self.c3
        g = p.gamma
        mx, mv, ma = self.co.mass_terms
        rhs = f + self.M @ (mx * x + mv * v + ma * a)
        if self.C is not None:
            cx, cv, ca = self.co.damping_terms
            rhs += self.C @ (cx * x + cv * v + ca * a)
        if p.alpha_f:
            rhs -= p.alpha_f * (self.K @ x)
        x1 = self.lu.solve(rhs)
        a1 = c1 * (x1 - x) - c2 * v - c3 * a
        v1 = v + dt * ((1 - g) * a + g * a1)
        return x1, v1, a1


def scheme_parameters(d) -> AlphaParameters:
    """The case's time-stepping scheme (`dynamic.scheme`, `dynamic.rho_inf`)."""
    return AlphaParameters.newmark() if d.scheme == "newmark" else AlphaParameters.generalized_alpha(d.rho_inf)


# ----------------------------------------------------------------------------- the coupled run

@dataclass
class CoupledOperators:
    """Scaled M_g, C_g, K_g of the fin-water system (p = s q, water rows times r)."""

    M: sp.csr_matrix
    C: sp.csr_matrix | None
    K: sp.csr_matrix
    scaling: CoupledScaling
    n_u: int

    def load(self, sys_: System, coef: np.ndarray) -> np.ndarray:
        fs = coef @ sys_.fs_basis
        fp = coef @ sys_.fp_basis
        return np.concatenate([fs, self.scaling.r * fp])


def coupled_operators(sys_: System, mass_damping=0.0, stiffness_damping=0.0) -> CoupledOperators:
    sc = CoupledScaling.of(sys_)
    K, M = coupled_blocks(sys_, sc)
    C = coupled_damping(sys_, sc, mass_damping, stiffness_damping)
    return CoupledOperators(M, C, K, sc, sys_.n_u)


def quasi_static_state(sys_: System, ops: CoupledOperators, motion: Motion, t0: float = 0.0):
    """x0, v0 from the static coupled problem K_g x = F(t0), K_g v = dF/dt(t0).

    K_g is block upper triangular (`modal.static_response`).
    """
    def static(coef):
        u, p = static_response(sys_, coef @ sys_.fs_basis, coef @ sys_.fp_basis)
        return np.concatenate([u, p / ops.scaling.s])

    return static(motion.load_coefficients(t0)), static(motion.load_coefficient_rates(t0))


def initial_acceleration(sys_: System, ops: CoupledOperators, x, v, f):
    """a0 from M_g a0 = f - K_g x0 - C_g v0.

    M_g = [M 0; -r C^T, r s Q] is block lower triangular: M a_u = rhs_u, then
    r s Q a_q = rhs_q + r C^T a_u, two mass-matrix solves (`mass_solve`).
    """
    rhs = f - ops.K @ x
    if ops.C is not None:
        rhs -= ops.C @ v
    nu, sc = ops.n_u, ops.scaling
    a_u = mass_solve(sys_, "M", rhs[:nu])
    a_q = mass_solve(sys_, "Q", (rhs[nu:] + sc.r * (sys_.C.T @ a_u)) / (sc.r * sc.s))
    return np.concatenate([a_u, a_q])


def mass_solve(sys_: System, name: str, b: np.ndarray) -> np.ndarray:
    """M x = b or Q x = b by conjugate gradients with the diagonal as preconditioner.

    Scaled by their diagonals, consistent mass matrices have condition numbers of order 10
    whatever the element sizes, so CG reaches round-off in a few dozen products (A-5L: 35
    for M, 32 for Q, to 8e-15; 0.03 s against 0.1-0.15 s to factorise each); a
    factorisation is the fallback."""
    A = getattr(sys_, name)
    inv_diag = 1.0 / A.diagonal()
    pre = sla.LinearOperator(A.shape, matvec=lambda r: inv_diag * r, dtype=float)
    x, info = sla.cg(A, b, rtol=1e-14, atol=0.0, M=pre, maxiter=500)
    if info != 0 or not np.linalg.norm(A @ x - b) <= 1e-12 * np.linalg.norm(b):
        x = sys_.factor(name).solve(b)
    return x


def cycle_window(time_: np.ndarray, c: int, period: float) -> np.ndarray:
    """The samples of cycle c (from 0): t in [c T, (c + 1) T), each sample in one cycle only (the
    sample on a boundary opens the next one; closed at both ends, it once counted in both, and two
    cycles printed the same peak)."""
    eps = 1e-9 * period
    return (time_ >= c * period - eps) & (time_ < (c + 1) * period - eps)


def cycle_summary(time_: np.ndarray, series: dict, frequency: float) -> dict:
    """Per complete cycle of the motion: mean, peak (largest magnitude) and RMS of each series."""
    out = {}
    if frequency <= 0:
        return out
    period = 1.0 / frequency
    # A cycle counts when the run ends within half a step of its end (a duration of one period
    # rounds to a whole number of steps).
    half_step = 0.5 * (time_[1] - time_[0]) if len(time_) > 1 else 0.0
    n_cycles = int(np.floor((time_[-1] + half_step) / period + 1e-9))
    out["cycles"] = n_cycles
    for name, y in series.items():
        mean, peak, rms = [], [], []
        for c in range(n_cycles):
            sel = cycle_window(time_, c, period)
            yy = y[sel]
            mean.append(yy.mean())
            peak.append(yy[np.argmax(np.abs(yy))])
            rms.append(np.sqrt(np.mean(yy ** 2)))
        out[f"{name}_mean"] = np.array(mean)
        out[f"{name}_peak"] = np.array(peak)
        out[f"{name}_rms"] = np.array(rms)
    return out


LARGE_DEFLECTION = 0.2  # tip deflection / fin length beyond which the linear model is doubtful
SMALL_DEFLECTION = 0.1  # fin static and fin swim with deflection: small warn beyond this, and name large


def large_deflection_warning(tip: np.ndarray, fin_length: float, limit: float = LARGE_DEFLECTION,
                             remedy: bool = False) -> str | None:
    """A sentence when the tip (nt, 2) moves more than `limit` of the fin length; remedy: name
    `--deflection large` (fin static and fin swim, which have it)."""
    peak = float(np.abs(np.atleast_2d(tip)[:, 1]).max())
    if peak <= limit * fin_length:
        return None
    if remedy:
        return (f"the tip deflects by {peak:.3g} m, {100 * peak / fin_length:.0f} % of the fin length: beyond the "
                "small-displacement range of the linear structure (fin.deflection: small); run with "
                "--deflection large")
    return (f"the tip deflects by {peak:.3g} m, {100 * peak / fin_length:.0f} % of the fin length: "
            "beyond the small-displacement range of this linear model (a resonance? compare the wet "
            "frequencies with the kinematic frequency and its double)")


def run(sys_: System, duration: float | None = None, time_step: float | None = None,
        progress=None) -> tuple[dict, dict, dict]:
    """Integrate the case's dynamic analysis on every dof (`dynamic.solver: full`, the reference).
    Returns (histories, cycle summary, timings); see `histories`.
    """
    case = sys_.case
    d = case.dynamic
    duration = d.duration if duration is None else duration
    dt = d.time_step if time_step is None else time_step
    if not sys_.has_water:
        raise SolverError("the dynamic analysis needs the water")
    motion = Motion.of(d.kinematics)
    n_steps = int(round(duration / dt))
    tm = {}
    t0 = time.perf_counter()
    ops = coupled_operators(sys_, d.damping_mass, d.damping_stiffness)
    par = scheme_parameters(d)
    integ = Integrator(ops.M, ops.C, ops.K, dt, par, sys_.order("coupled"))
    tm["factorize"] = integ.factor_time
    if d.start == "quasi-static":
        x, v = quasi_static_state(sys_, ops, motion)
    else:
        n = ops.K.shape[0]
        x, v = np.zeros(n), np.zeros(n)
    a = initial_acceleration(sys_, ops, x, v, ops.load(sys_, motion.load_coefficients(0.0)))
    sys_.drop_factors()   # the start's factors are not needed while stepping
    tm["setup"] = time.perf_counter() - t0

    nu, s = sys_.n_u, ops.scaling.s
    outputs = sys_.outputs()
    record_outputs = OutputRecorder(outputs, s, motion)
    times = np.arange(n_steps + 1) * dt
    Y = np.empty((n_steps + 1, len(outputs.names)))
    snaps_u, snaps_p = [], []

    def record(i, x):
        Y[i] = record_outputs(x[:nu], x[nu:], times[i])
        if i % d.save_every == 0:
            snaps_u.append(sys_.expand_u(x[:nu]))
            snaps_p.append(sys_.expand_p(s * x[nu:]))

    record(0, x)
    t1 = time.perf_counter()
    for i in range(1, n_steps + 1):
        tf = times[i] - par.alpha_f * dt
        x, v, a = integ.step(x, v, a, ops.load(sys_, motion.load_coefficients(tf)))
        record(i, x)
        if not np.all(np.isfinite(Y[i])):
            raise SolverError(f"the time integration blew up at t = {times[i]:.4g} s "
                              "(non-finite forces); try a smaller dynamic.time_step")
        if progress is not None:
            progress(i, n_steps)
    tm["stepping"] = time.perf_counter() - t1
    tm["per_step"] = tm["stepping"] / max(n_steps, 1)
    out, summary = histories(motion, times, Y, outputs, np.array(snaps_u), np.array(snaps_p),
                             d.save_every, d.kinematics.frequency)
    return out, summary, tm


class OutputRecorder:
    """The model's output series (`Outputs`) of one full state, with the pressure unknowns
    scaled (p = s q): y = [L_u u, (s L_p) q, quadratic terms, direct terms of c(t)]."""

    def __init__(self, outputs: Outputs, s: float, motion: Motion):
        self.Lu = outputs.rows[0]
        self.Lp = outputs.rows[1] * s if len(outputs.rows) > 1 else None     # act on q directly
        self.quad, self.direct, self.s, self.motion = outputs.quadratic, outputs.direct, s, motion

    def __call__(self, u: np.ndarray, q: np.ndarray, t: float) -> np.ndarray:
        y = [self.Lu @ u] + ([self.Lp @ q] if self.Lp is not None else [])
        if self.quad is not None:
            jw = (self.quad["J"] @ (self.s * q)) * self.quad["w"]
            y.append(np.array([jw @ (S @ u) for S in self.quad["S"]]))
        y = np.concatenate(y)
        if self.direct is not None:
            y = y + self.direct @ self.motion.load_coefficients(t)
        return y


# The fin-frame series a history names, from the model's output series (`Outputs.names`).
EXTRA_SERIES = {"side_force": "R_z", "roll_moment": "M_x", "yaw_moment": "M_y"}


def histories(motion: Motion, times: np.ndarray, Y: np.ndarray, outputs: Outputs,
              snap_u: np.ndarray, snap_p: np.ndarray, save_every: int, frequency: float) -> tuple[dict, dict]:
    """The histories of a run from its output series Y (nt, len(outputs.names)) and the field
    snapshots of every `save_every`-th step; and their cycle summary.

    histories: time, pitch, heave, thrust = -R_x, lift = R_y, moment = M_z (fin frame),
    force_x_pool, force_y_pool (turned by theta), tip_displacement (nt, 2) (tip_x, tip_y), the
    side force R_z and the roll and yaw moments M_x, M_y where the model has them, snap_time,
    snap_u, snap_p, and the units the model gives them.
    """
    y = {name: Y[:, i] for i, name in enumerate(outputs.names)}
    theta = motion.theta(times)
    Rx, Ry = y["R_x"], y["R_y"]
    out = {
        "time": times, "pitch": theta, "heave": motion.heave(times),
        "thrust": -Rx, "lift": Ry, "moment": y["M_z"],
        "force_x_pool": np.cos(theta) * Rx - np.sin(theta) * Ry,
        "force_y_pool": np.sin(theta) * Rx + np.cos(theta) * Ry,
        **{name: y[series] for name, series in EXTRA_SERIES.items() if series in y},
        "tip_displacement": np.column_stack([y["tip_x"], y["tip_y"]]),
        "snap_time": times[::save_every], "snap_u": snap_u, "snap_p": snap_p,
        "units": dict(outputs.units),
    }
    summary = cycle_summary(times, {"thrust": out["thrust"], "lift": out["lift"],
                                    "moment": out["moment"]}, frequency)
    return out, summary
