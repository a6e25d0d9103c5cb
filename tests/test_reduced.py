"""The reduced model of the coupled system against the full one and against closed forms."""

import numpy as np
import pytest
import scipy.linalg as sla

from fincli import dynamic as dyn
from fincli import modal, reduced

from conftest import built

COARSE = "mesh: {fin_size: 2.9e-3, far_size: 0.15}\n"
TWO_PLY = ((0.8, 0), (0.6, 90))
PERIOD = 1 / 0.225


def rand(n, seed):
    return np.random.default_rng(seed).standard_normal(n)


def test_tau_symmetrises_the_coupled_pencil():
    """tau = [I 0; -H^-1 C^T, H^-1 Q]: tau^T K_g = diag(K, Q), tau^T M_g symmetric positive
    definite, and tau maps the right eigenvector (u, p) of a water mode to its left one
    (u, p / omega^2). Checked through products with random vectors."""
    _, s = built(TWO_PLY, COARSE)
    H = s.factor("H")
    nu, npr = s.n_u, s.n_p

    def KG(x):
        return np.concatenate([s.K @ x[:nu] + s.C @ x[nu:], s.H @ x[nu:]])

    def MG(x):
        return np.concatenate([s.M @ x[:nu], s.Q @ x[nu:] - s.C.T @ x[:nu]])

    def tauT(y):                         # tau^T y = [y_u - C H^-1 y_p; Q H^-1 y_p]
        h = H.solve(y[nu:])
        return np.concatenate([y[:nu] - s.C @ h, s.Q @ h])

    x, y = rand(nu + npr, 1), rand(nu + npr, 2)
    lhs = tauT(KG(x))
    rhs = np.concatenate([s.K @ x[:nu], s.Q @ x[nu:]])
    assert np.linalg.norm(lhs - rhs) < 1e-10 * np.linalg.norm(rhs)
    a, b = y @ tauT(MG(x)), x @ tauT(MG(y))
    assert a == pytest.approx(b, rel=1e-9)
    for seed in range(3, 8):
        z = rand(nu + npr, seed) * np.concatenate([np.ones(nu), 1e6 * np.ones(npr)])
        assert z @ tauT(MG(z)) > 0
    r = modal.solve_water(s, 2)
    w2 = r.omega2[0]
    right = np.concatenate([r.u[:, 0], r.p[:, 0]])
    left = np.concatenate([r.u[:, 0], r.p[:, 0] / w2])
    # It is a left eigenvector of the pencil: normwise backward error of y^T A = w2 y^T B for
    # the scaled blocks A, B (p = s q, water rows times r), where it reads y = [u; p / (w2 r)].
    sc = modal.CoupledScaling.of(s)
    A, B = modal.coupled_blocks(s, sc)
    y = np.concatenate([left[:nu], left[nu:] / sc.r])[:, None]
    assert modal.backward_error(A.T.tocsr(), B.T.tocsr(), y, np.array([w2]))[0] < 1e-8
    # and tau applied to the right vector is the left one: tau x = [u; H^-1 (Q p - C^T u)].
    tau_p = H.solve(s.Q @ right[nu:] - s.C.T @ right[:nu])
    assert np.linalg.norm(tau_p - left[nu:]) < 1e-6 * np.linalg.norm(left[nu:])


def reduced_case(extra="", duration=PERIOD, tolerance=1e-5, stiffness_factor=1.0):
    case, s = built(TWO_PLY, COARSE + extra, stiffness_factor=stiffness_factor)
    return case, s, reduced.run(s, duration=duration, tolerance=tolerance)


def test_reduced_matrices_are_symmetric_positive_definite():
    _, s = built(TWO_PLY, COARSE)
    model = reduced.Model(s)
    rows, groups = reduced.output_rows(s)
    basis = reduced.Basis(model, rows)
    kr = reduced.Krylov(model, model.solve(model.loads))
    basis.add(kr.top(kr.last))
    for _ in range(3):
        basis.add(kr.advance())
    r = basis.reduced()
    for A in (r.M, r.K):
        assert np.allclose(A, A.T, rtol=0, atol=1e-12 * np.abs(A).max())
        assert sla.eigvalsh(A).min() > 0
    # The fin and water parts are orthonormal in their energies, K_r = I, to the round-off of
    # K-inner products (K's condition number is ~1e12; the reduced matrices are formed, not assumed).
    assert np.abs(r.K - np.eye(r.size)).max() < 1e-6


def test_reduced_reproduces_the_full_run_and_its_estimate():
    """One cycle on a coarse two-ply case: thrust, lift, moment and tip within 1e-4 of each
    series' peak; the stored estimate is the k / k+1 difference of the outputs."""
    case, s, (out, summary, _, info) = reduced_case()
    full, full_summary, _ = dyn.run(s, duration=PERIOD)
    for q in ("thrust", "lift", "moment"):
        err = np.abs(out[q] - full[q]).max() / np.abs(full[q]).max()
        assert err < 1e-4, (q, err)
    tip = np.abs(out["tip_displacement"] - full["tip_displacement"]).max() / np.abs(full["tip_displacement"]).max()
    assert tip < 1e-4
    assert info["error_estimate"] < 1e-5 and info["basis_size"] < 100
    np.testing.assert_allclose(summary["lift_rms"], full_summary["lift_rms"], rtol=1e-4)
    # Snapshots rebuilt from the reduced coordinates: the pressure field of the last one.
    p_full, p_red = full["snap_p"][-1], out["snap_p"][-1]
    assert np.abs(p_red - p_full).max() < 1e-4 * np.abs(p_full).max()
    np.testing.assert_array_equal(out["snap_time"], full["snap_time"])


def test_error_estimate_tracks_the_true_error():
    """Every candidate basis of the adaptive loop: its estimate (the change to the next one)
    against its true error (against the full run), within a factor of 10 wherever the true
    error stands above the full run's own round-off floor (1e-5, see the README)."""
    case, s = built(TWO_PLY, COARSE)
    full, _, _ = dyn.run(s, duration=PERIOD)
    d = case.dynamic
    motion = dyn.Motion.of(d.kinematics)
    par = dyn.scheme_parameters(d)
    n = int(round(PERIOD / d.time_step))

    def start(r):
        return r.static(problem.g0[:4]), r.static(problem.g0[4:])

    problem = reduced.Problem.of(motion.load_coefficients, motion.load_coefficient_rates, d.time_step, n, par, start)
    model = reduced.Model(s)
    rows, groups = reduced.output_rows(s)
    basis, krylov, choice = reduced.build(model, rows, groups, problem, 1e-12, max_blocks=5)
    ref = np.column_stack([full["tip_displacement"], -full["thrust"], full["lift"], full["moment"]])
    compared = 0
    for k in range(1, len(basis.blocks) - 1):
        Yk = problem.solve(basis.reduced(k))[2]
        Yk1 = problem.solve(basis.reduced(k + 1))[2]
        est = reduced.series_error(Yk, Yk1, groups)
        true = reduced.series_error(Yk, ref, groups)
        for e, t in zip(est, true):
            if t > 1e-5:
                compared += 1
                assert 0.1 < e / t < 10, (k, est, true)
    assert compared >= 5


def test_rigid_fin_in_heave_with_the_reduced_solver():
    """theta0 = 0 and a fin 1000 times stiffer: L = rho0 A h'', T = 0 (as test_dynamic's full run)."""
    case, s, (out, _, _, info) = reduced_case("dynamic: {kinematics: {pitch_amplitude: 0}, time_step: 0.0222222}\n",
                                              stiffness_factor=1000.0)
    area = sum(p.length * p.thickness for p in case.fin.layers)
    ref = 1000.0 * area * dyn.Motion.of(case.dynamic.kinematics).heave(out["time"], 2)
    assert np.sqrt(np.mean((out["lift"] - ref) ** 2)) < 5e-3 * np.sqrt(np.mean(ref ** 2))
    assert np.abs(out["thrust"]).max() < 1e-3 * np.abs(ref).max()


def free_response(s, x0, v0, dt, n, damping=(0.0, 0.0), loads=None, coef=None, rate=None, tol=1e-8):
    """The reduced solver from an initial state (x0, v0) (per field), optional loads (per field
    (n_f, 1)) with coefficient c(t), c'(t): the full state at every step, (n + 1, n_dof)."""
    par = dyn.AlphaParameters.newmark()
    nf = 2 if s.has_water else 1
    if loads is None:
        loads = [np.zeros((sz, 1)) for sz in ([s.n_u, s.n_p][:nf])]
        coef = rate = lambda t: np.zeros((1, len(t)))  # noqa: E731
    model = reduced.Model(s, *damping, loads=loads)

    def start(r):
        return r.project(x0), r.project(v0)

    problem = reduced.Problem.of(coef, rate, dt, n, par, start)
    rows, groups = reduced.output_rows(s)
    basis, _, choice = reduced.build(model, rows, groups, problem, tol, extra=[np.column_stack([a, b])
                                                                            for a, b in zip(x0, v0)])
    cm, H, _ = problem.solve(choice.model)
    Z = cm.coordinates(H, problem.c)
    return np.vstack(basis.expand(Z.T, choice.model.cols)).T, choice


def test_released_wet_mode_swings_at_its_wet_frequency_reduced():
    _, s = built(TWO_PLY, COARSE)
    r = modal.solve_water(s, 1)
    period = 1.0 / r.frequency[0]
    n = 200
    X, choice = free_response(s, [r.u[:, 0], r.p[:, 0]], [0 * r.u[:, 0], 0 * r.p[:, 0]], period / n, n)
    ix, iy = s.tip_dofs()
    tip = X[:, iy] / X[0, iy]
    assert tip[n // 2] == pytest.approx(-1.0, abs=1e-3)
    assert tip[n] == pytest.approx(1.0, abs=1e-3)
    np.testing.assert_allclose(tip, np.cos(2 * np.pi * np.arange(n + 1) / n), atol=1e-3)


@pytest.fixture(scope="module")
def beam():
    _, s = built(((0.4, 0),), "mesh: {fin_size: 5.8e-3, far_size: 0.3}\n", water=False)
    w2, phi = sla.eigh(s.K.toarray(), s.M.toarray())
    return s, w2, phi


def test_resonant_forcing_grows_at_the_expected_rate_reduced(beam):
    s, w2, phi = beam
    w = np.sqrt(w2[0])
    period = 2 * np.pi / w
    dt, n = period / 400, 8 * 400
    f1 = (s.M @ phi[:, 0])[:, None]
    zero = np.zeros(s.n_u)
    X, _ = free_response(s, [zero], [zero], dt, n, loads=[f1],
                         coef=lambda t: np.sin(w * t)[None], rate=lambda t: (w * np.cos(w * t))[None])
    t = np.arange(n + 1) * dt
    q = X @ (s.M @ phi[:, 0])
    exact = (np.sin(w * t) - w * t * np.cos(w * t)) / (2 * w2[0])
    assert np.abs(q - exact).max() < 2e-2 * np.abs(exact).max()
    peaks_t, peaks = [], []
    for c in range(2, 16):
        sel = (t >= c * period / 2) & (t < (c + 1) * period / 2)
        k = np.argmax(np.abs(q[sel]))
        peaks_t.append(t[sel][k])
        peaks.append(np.abs(q[sel][k]))
    assert np.polyfit(peaks_t, peaks, 1)[0] == pytest.approx(1 / (2 * w), rel=2e-2)


def test_rayleigh_damping_decays_a_mode_reduced(beam):
    """C = alpha M + beta K: released in mode 1, q(t) = exp(-zeta w t) cos(w_d t); after ten
    periods the cosine is 1 within Newmark's phase error (5e-3 rad) and zeta^2 terms."""
    s, w2, phi = beam
    w = np.sqrt(w2[0])
    alpha, beta = 2.0, 1e-5
    zeta = alpha / (2 * w) + beta * w / 2
    dt, n = 2 * np.pi / w / 200, 2000
    X, _ = free_response(s, [phi[:, 0]], [0 * phi[:, 0]], dt, n, damping=(alpha, beta))
    q = X @ (s.M @ phi[:, 0])
    assert q[-1] / q[0] == pytest.approx(np.exp(-zeta * w * n * dt), rel=1e-2)


def test_absorbing_walls_damp_a_pool_mode_reduced():
    """The 181 Hz pool mode started in the water with absorbing sides dies out (< 0.1 of its
    amplitude after 30 ms), with rigid sides it keeps its amplitude: the reduced solver with
    the mode in its basis (test_dynamic does the same with the full one)."""
    _, s_rigid = built(TWO_PLY, COARSE)
    r = modal.solve_water(s_rigid, 9)
    j = int(np.flatnonzero(r.fin_energy_fraction < 0.5)[0])
    amp = {}
    for sides in ("rigid", "absorbing"):
        extra = COARSE + (f"pool: {{boundaries: {{left: {sides}, right: {sides}, bottom: {sides}}}}}\n"
                          if sides == "absorbing" else "")
        _, s = built(TWO_PLY, extra)
        x0 = [r.u[:, j], r.p[:, j]]
        X, _ = free_response(s, x0, [0 * x0[0], 0 * x0[1]], 1e-4, 300, tol=1e-4)
        p = np.abs(X[:, s.n_u:]).max(axis=1)
        amp[sides] = p[-55:].max() / p[:55].max()
    assert amp["rigid"] > 0.9
    assert amp["absorbing"] < 0.1


def test_closed_pool_has_no_reduced_model():
    _, s = built(TWO_PLY, COARSE + "pool: {boundaries: {top: rigid}}\n")
    with pytest.raises(modal.SolverError, match="free pool side"):
        reduced.Model(s)
