"""Time integration and the moving-frame loads against closed forms (SPEC.md sections 5, 8)."""

import numpy as np
import pytest
import scipy.linalg as sla

from fincli import dynamic as dyn
from fincli import modal
from fincli.config import Kinematics

from conftest import built

COARSE = "mesh: {fin_size: 2.9e-3, far_size: 0.15}\n"


def test_kinematics_derivatives_are_exact():
    m = dyn.Motion.of(Kinematics(40.0, 0.7, 90.0, 0.225))
    t = np.linspace(0, 5, 11)
    eps = 1e-5
    for f in (m.theta, m.heave):
        for d in range(3):
            fd = (f(t + eps, d) - f(t - eps, d)) / (2 * eps)
            np.testing.assert_allclose(fd, f(t, d + 1), rtol=1e-6, atol=1e-8)
    fd = (m.load_coefficients(t + eps) - m.load_coefficients(t - eps)) / (2 * eps)
    np.testing.assert_allclose(fd, m.load_coefficient_rates(t), rtol=1e-6, atol=1e-7)
    assert m.heave(0.0) == pytest.approx(-0.7)  # h0 sin(-90 deg)
    assert m.theta(1 / 0.9) == pytest.approx(np.radians(40.0))  # quarter period


def test_rigid_fin_in_heave_has_the_hydrostatic_lift():
    """theta0 = 0 and a fin 1000 times stiffer than the ply: L(t) = rho0 A h''(t), T = 0."""
    case, s = built(((0.8, 0), (0.6, 90)), COARSE + "dynamic: {kinematics: {pitch_amplitude: 0}}\n",
                    stiffness_factor=1000.0)
    period = 1 / 0.225
    out, _, _ = dyn.run(s, duration=period, time_step=period / 200)
    area = sum(p.length * p.thickness for p in case.fin.layers)
    ref = 1000.0 * area * dyn.Motion.of(case.dynamic.kinematics).heave(out["time"], 2)
    rms_err = np.sqrt(np.mean((out["lift"] - ref) ** 2)) / np.sqrt(np.mean(ref ** 2))
    assert rms_err < 5e-3
    assert np.abs(out["thrust"]).max() < 1e-3 * np.abs(ref).max()


@pytest.fixture(scope="module")
def beam():
    """A coarse clamped ply in vacuum with all its modes (dense, small)."""
    _, s = built(((0.4, 0),), "mesh: {fin_size: 5.8e-3, far_size: 0.3}\n", water=False)
    w2, phi = sla.eigh(s.K.toarray(), s.M.toarray())
    return s, w2, phi


def energy(s, x, v):
    return 0.5 * v @ (s.M @ v) + 0.5 * x @ (s.K @ x)


def test_newmark_conserves_energy_in_free_vibration(beam):
    s, w2, phi = beam
    rng = np.random.default_rng(3)
    x = phi[:, :6] @ rng.standard_normal(6) * 1e-3
    v = phi[:, :6] @ rng.standard_normal(6) * 1e-2
    dt = 2e-3
    integ = dyn.Integrator(s.M.tocsc(), None, s.K.tocsc(), dt, dyn.AlphaParameters.newmark())
    a = -sla.solve(s.M.toarray(), s.K @ x)
    e0 = energy(s, x, v)
    zero = np.zeros_like(x)
    drift = 0.0
    for _ in range(1000):
        x, v, a = integ.step(x, v, a, zero)
        drift = max(drift, abs(energy(s, x, v) - e0) / e0)
    assert drift < 1e-8


def test_generalized_alpha_damps_only_the_high_modes(beam):
    s, w2, phi = beam
    dt = 2e-4
    hi = len(w2) - 1                      # omega dt ~ 1e2: numerically damped
    lo = 0                                # omega dt ~ 0.03: kept
    x = phi[:, lo] + phi[:, hi] * np.sqrt(w2[lo] / w2[hi])   # equal energies
    v = np.zeros_like(x)
    integ = dyn.Integrator(s.M.tocsc(), None, s.K.tocsc(), dt, dyn.AlphaParameters.generalized_alpha(0.5))
    a = -sla.solve(s.M.toarray(), s.K @ x)
    zero = np.zeros_like(x)
    for _ in range(200):
        x, v, a = integ.step(x, v, a, zero)

    def modal_energy(j):
        q, qd = phi[:, j] @ (s.M @ x), phi[:, j] @ (s.M @ v)
        return 0.5 * (qd ** 2 + w2[j] * q ** 2)

    e_lo0 = 0.5 * w2[lo]
    assert modal_energy(hi) < 1e-6 * e_lo0
    assert modal_energy(lo) == pytest.approx(e_lo0, rel=1e-3)


def test_resonant_forcing_grows_linearly_at_the_expected_rate(beam):
    """f = M phi_1 sin(w t): q'' + w^2 q = sin(w t), q = (sin wt - wt cos wt) / (2 w^2);
    the envelope grows as t / (2 w)."""
    s, w2, phi = beam
    w = np.sqrt(w2[0])
    period = 2 * np.pi / w
    dt = period / 400
    integ = dyn.Integrator(s.M.tocsc(), None, s.K.tocsc(), dt, dyn.AlphaParameters.newmark())
    f1 = s.M @ phi[:, 0]
    x = v = a = np.zeros(s.n_u)
    t, qs = [], []
    for i in range(1, 8 * 400 + 1):
        x, v, a = integ.step(x, v, a, f1 * np.sin(w * i * dt))
        t.append(i * dt)
        qs.append(phi[:, 0] @ (s.M @ x))
    t, qs = np.array(t), np.array(qs)
    # Peaks of |q| per half period against the envelope t / (2 w^2) * w = t / (2 w).
    peaks_t, peaks = [], []
    for c in range(2, 16):
        sel = (t >= c * period / 2) & (t < (c + 1) * period / 2)
        k = np.argmax(np.abs(qs[sel]))
        peaks_t.append(t[sel][k]); peaks.append(np.abs(qs[sel][k]))
    slope = np.polyfit(peaks_t, peaks, 1)[0]
    assert slope == pytest.approx(1 / (2 * w2[0]) * w, rel=2e-2)
    exact = (np.sin(w * t) - w * t * np.cos(w * t)) / (2 * w2[0])
    assert np.abs(qs - exact).max() < 2e-2 * np.abs(exact).max()


def test_quasi_static_start_is_in_equilibrium_and_rest_is_not():
    case, s = built(((0.8, 0), (0.6, 90)), COARSE)
    motion = dyn.Motion.of(case.dynamic.kinematics)
    ops = dyn.coupled_operators(s)
    x0, v0 = dyn.quasi_static_state(s, ops, motion)
    f0 = ops.load(s, motion.load_coefficients(0.0))
    res = ops.K @ x0 - f0
    assert np.linalg.norm(res) < 1e-9 * np.linalg.norm(f0)
    a0 = dyn.initial_acceleration(s, ops, x0, v0, f0)
    assert np.linalg.norm(ops.M @ a0) < 1e-9 * np.linalg.norm(f0)
    # From rest the same load gives a large initial acceleration of the water.
    a_rest = dyn.initial_acceleration(s, ops, 0 * x0, 0 * v0, f0)
    np.testing.assert_allclose(ops.M @ a_rest, f0, atol=1e-9 * np.linalg.norm(f0))
    assert np.linalg.norm(ops.M @ a_rest) > 1e-2 * np.linalg.norm(f0)


def test_cycle_summary():
    t = np.linspace(0, 2, 201)
    y = 1.0 + np.sin(2 * np.pi * t)
    s = dyn.cycle_summary(t, {"y": y}, 1.0)
    assert s["cycles"] == 2
    np.testing.assert_allclose(s["y_mean"], 1.0, rtol=1e-2)
    np.testing.assert_allclose(s["y_peak"], 2.0, rtol=1e-3)
    np.testing.assert_allclose(s["y_rms"], np.sqrt(1.5), rtol=1e-2)
