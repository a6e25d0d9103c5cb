"""Time integration and the moving-frame loads against closed forms (docs/reference.md, 8)."""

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
    # One period at 0.225 Hz in steps of 0.01 s ends at 4.44 s, 4 ms short: still one cycle.
    t = np.arange(445) * 0.01
    assert dyn.cycle_summary(t, {"y": np.sin(2 * np.pi * 0.225 * t)}, 0.225)["cycles"] == 1
    assert dyn.cycle_summary(t[:440], {"y": t[:440]}, 0.225)["cycles"] == 0
    # A sample on a cycle boundary opens the next cycle only: a spike there is one cycle's peak.
    t = np.linspace(0, 2, 201)
    y = np.where(np.isclose(t, 1.0), 5.0, 0.0)
    s = dyn.cycle_summary(t, {"y": y}, 1.0)
    assert list(s["y_peak"]) == [0.0, 5.0]
    s = dyn.cycle_summary(t, {"y": 1.0 + np.sin(2 * np.pi * t)}, 1.0)
    np.testing.assert_allclose(s["y_mean"], 1.0, atol=1e-12)          # a whole number of samples a cycle


def test_rayleigh_damping_decays_a_mode_at_the_rayleigh_ratio(beam):
    """C = alpha M + beta K: mode j decays as exp(-zeta w t), zeta = alpha/(2w) + beta w/2."""
    s, w2, phi = beam
    w = np.sqrt(w2[0])
    alpha, beta = 2.0, 1e-5
    zeta = alpha / (2 * w) + beta * w / 2
    dt = 2 * np.pi / w / 200
    C = (alpha * s.M + beta * s.K).tocsc()
    integ = dyn.Integrator(s.M.tocsc(), C, s.K.tocsc(), dt, dyn.AlphaParameters.newmark())
    x, v = phi[:, 0].copy(), np.zeros(s.n_u)
    a = -sla.solve(s.M.toarray(), s.K @ x + C @ v)
    zero = np.zeros_like(x)
    n = 2000
    for _ in range(n):
        x, v, a = integ.step(x, v, a, zero)
    e = energy(s, x, v) / (0.5 * w2[0])
    assert e == pytest.approx(np.exp(-2 * zeta * w * n * dt), rel=2e-2)


def test_absorbing_walls_damp_a_pool_mode():
    """Start the water in the 181 Hz pool mode (no load): with rigid sides it keeps its
    amplitude (Newmark has no numerical damping), with absorbing sides (plane-wave impedance
    dp/dn = -p'/c0) it dies out within a few transits of the pool depth."""
    _, s_rigid = built(((0.8, 0), (0.6, 90)), COARSE)
    r = modal.solve_water(s_rigid, 9)
    j = int(np.flatnonzero(r.fin_energy_fraction < 0.5)[0])          # the first pool mode
    assert r.frequency[j] == pytest.approx(181.25, rel=5e-3)
    amp = {}
    for sides in ("rigid", "absorbing"):
        extra = COARSE + (f"pool: {{boundaries: {{left: {sides}, right: {sides}, bottom: {sides}}}}}\n"
                          if sides == "absorbing" else "")
        _, s = built(((0.8, 0), (0.6, 90)), extra)
        ops = dyn.coupled_operators(s)
        x = np.concatenate([r.u[:, j], r.p[:, j] / ops.scaling.s])
        v = np.zeros_like(x)
        zero = np.zeros_like(x)
        a = dyn.initial_acceleration(s, ops, x, v, zero)
        integ = dyn.Integrator(ops.M, ops.C, ops.K, 1e-4, dyn.AlphaParameters.newmark())
        peaks = []
        for _ in range(300):                                             # 30 ms, ~5 periods
            x, v, a = integ.step(x, v, a, zero)
            peaks.append(np.abs(x[s.n_u:]).max())
        amp[sides] = max(peaks[-55:]) / max(peaks[:55])
    assert amp["rigid"] > 0.9
    assert amp["absorbing"] < 0.1


def test_absorbing_matrix_integrates_the_side_lengths():
    # No free side, so no pressure node is removed: 1^T B 1 = (2 + 2 m) / (rho0 c0).
    case, s = built(((0.8, 0),), COARSE + "pool: {boundaries: {top: rigid, left: absorbing, right: absorbing}}\n")
    assert np.ones(s.n_p) @ (s.B @ np.ones(s.n_p)) == pytest.approx(4.0 / (1000.0 * 1450.0), rel=1e-9)


def test_generalized_alpha_gives_the_rigid_fin_lift_too():
    case, s = built(((0.8, 0), (0.6, 90)), COARSE + "dynamic: {scheme: generalized-alpha, rho_inf: 0.8, "
                    "kinematics: {pitch_amplitude: 0}}\n", stiffness_factor=1000.0)
    period = 1 / 0.225
    out, _, _ = dyn.run(s, duration=period / 2, time_step=period / 200)
    area = sum(p.length * p.thickness for p in case.fin.layers)
    ref = 1000.0 * area * dyn.Motion.of(case.dynamic.kinematics).heave(out["time"], 2)
    assert np.sqrt(np.mean((out["lift"] - ref) ** 2)) < 5e-3 * np.sqrt(np.mean(ref ** 2))


def test_dynamic_run_is_deterministic():
    _, s = built(((0.8, 0), (0.6, 90)), COARSE)
    a, _, _ = dyn.run(s, duration=0.1)
    b, _, _ = dyn.run(s, duration=0.1)
    for k in ("thrust", "lift", "moment", "tip_displacement", "snap_p"):
        np.testing.assert_array_equal(a[k], b[k])


def test_wet_mode_swings_at_its_wet_frequency():
    """Start the coupled system in its first wet mode, no load: x(t) = x0 cos(w t). After half
    a wet period it is -x0, after a whole one x0 again (Newmark's period error (w dt)^2 / 12
    is 1e-4 at 200 steps a period). A check of the time-stepping operators in water against
    the eigen-solver."""
    _, s = built(((0.8, 0), (0.6, 90)), COARSE)
    r = modal.solve_water(s, 1)
    ops = dyn.coupled_operators(s)
    x0 = np.concatenate([r.u[:, 0], r.p[:, 0] / ops.scaling.s])
    period = 1.0 / r.frequency[0]
    n = 200
    integ = dyn.Integrator(ops.M, ops.C, ops.K, period / n, dyn.AlphaParameters.newmark())
    x, v = x0.copy(), np.zeros_like(x0)
    a = dyn.initial_acceleration(s, ops, x, v, np.zeros_like(x0))
    zero = np.zeros_like(x0)
    ix, iy = s.tip_dofs()
    tip = [x[iy]]
    for _ in range(n):
        x, v, a = integ.step(x, v, a, zero)
        tip.append(x[iy])
    tip = np.array(tip) / tip[0]
    # Phase error after one period: 2 pi (w dt)^2 / 12 = 5.2e-4 rad; bounds at twice that.
    assert tip[n // 2] == pytest.approx(-1.0, abs=1e-3)
    assert tip[n] == pytest.approx(1.0, abs=1e-3)
    np.testing.assert_allclose(tip, np.cos(2 * np.pi * np.arange(n + 1) / n), atol=1e-3)
