"""Large deflection (`fin.deflection: large`) against independent values: the elastica of a
slender cantilever under a dead tip force, a tip moment that rolls it into a half and a full
circle, a uniform pressure that follows the deformed face (each solved by the test's own
boundary-value ODE, scipy's solve_bvp); the linear limit; a rigid rotation that stores no strain;
the Newton driver's step cutting and the command line."""

from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy.integrate import solve_bvp

from fincli import static
from fincli.config import parse_case, with_values
from fincli.geometry import build_mesh
from fincli.strip.system import assemble

from conftest import fin

ROOT = Path(__file__).resolve().parents[1]
E, H, L = 70e9, 5.8e-3, 0.8
EI = E * H ** 3 / 12                 # per metre of span; plane strain with nu = 0 is plane stress

STRIP = f"""
name: strip
fin:
  thickness: {H}
  layers:
    - {{length: {L}, angle: 0}}
  deflection: large
materials:
  ply:
    orthotropic: {{E1: {E}, E2: {E}, E3: {E}, G12: {E / 2}, G13: {E / 2}, G23: {E / 2}, nu12: 0, nu13: 0, nu23: 0,
                  density: 2700}}
mesh: {{fin_size: {H}, far_size: 0.4}}
"""


@pytest.fixture(scope="module")
def strip():
    """An isotropic strip 0.8 m long, 5.8 mm thick (slenderness 138), one P2 element through its
    thickness (one or two give the same tips to 1e-5)."""
    case = parse_case(STRIP, "<strip>")
    return assemble(case, build_mesh(case), water=False)


def elastica(P: float = 0.0, M: float = 0.0, q: float = 0.0) -> np.ndarray:
    """The inextensible elastica's tip displacement (u_x, u_y) [m] of the cantilever of length L
    and stiffness EI clamped at s = 0: a dead tip force P along y, a tip moment M (turning with the
    tip), a pressure q per unit length pushing on the upper face along its deformed normal, the
    load -q (-sin th, cos th). In lengths of L, forces of EI / L^2 and moments of EI / L, the
    unknowns x, y, th, n_x, n_y, m along s in [0, 1]: x' = cos th, y' = sin th, th' = m,
    n' = -p, m' = -(x' n_y - y' n_x); solved by continuation in the load."""
    Pn, Mn, qn = P * L ** 2 / EI, M * L / EI, q * L ** 3 / EI
    s = np.linspace(0, 1, 101)
    Y = np.zeros((6, s.size))
    Y[0] = s
    for lam in np.linspace(0.1, 1.0, 10):          # each load from the solution of the last
        def f(s_, Y_, lam=lam):
            x, y, th, nx, ny, m = Y_
            px, py = lam * qn * np.sin(th), -lam * qn * np.cos(th)
            return np.vstack([np.cos(th), np.sin(th), m, -px, -py, -(np.cos(th) * ny - np.sin(th) * nx)])

        def bc(a, b, lam=lam):
            return np.array([a[0], a[1], a[2], b[3], b[4] - lam * Pn, b[5] - lam * Mn])

        r = solve_bvp(f, bc, s, Y, tol=1e-8, max_nodes=100000)
        assert r.success, r.message
        s, Y = r.x, r.y
    x, y = r.sol(1.0)[:2]
    return L * np.array([x - 1, y])


@pytest.mark.parametrize("k", [1.0, 3.0, 10.0])
def test_dead_tip_force_against_the_elastica(strip, k):
    """P L^2 / EI = 1, 3, 10 (Mattiasson's table: tip at (-0.0564, -0.3017) L ... (-0.5550,
    -0.8106) L): both tip displacements within 1 % of the elastica (measured: 1e-4), and the
    load's work along the path within 1 % of the strain energy."""
    P = -k * EI / L ** 2
    res = static.solve(strip, None, (0.0, P))
    want = elastica(P=P)
    assert res.tip_displacement == pytest.approx(want, rel=0.01)
    assert res.load_work == pytest.approx(res.strain_energy, rel=0.01)


def test_a_follower_pressure_against_the_elastica(strip):
    """A uniform pressure on the top face that stays normal to it, q L^3 / EI = 4 (the tip 47 % of
    the length down): within 1 % of the elastica under a normal load (measured: 0.17 %, the top
    face's stretch); a dead load of the same size bends it less far along x."""
    q = 4.0 * EI / L ** 3
    res = static.solve(strip, None, (0.0, 0.0), pressure=q)
    want = elastica(q=q)
    assert want[1] < -0.4 * L
    assert res.tip_displacement == pytest.approx(want, rel=0.01)


@pytest.mark.parametrize("turns", [0.5, 1.0])
def test_a_tip_moment_rolls_the_strip_into_a_circle(strip, turns):
    """M = pi EI / L makes a half circle (tip at (-L, 2 L / pi), turned by pi), 2 pi EI / L a full
    one (the tip back at the root, turned by 2 pi): the tip within 1e-3 L of it, its turn within
    2e-3 of it (measured: 2.3e-4 L and 7e-5 of pi; 9e-4 L and 9e-4 of 2 pi: the faces strain by
    2.3 % in a full circle, where Saint Venant-Kirchhoff's stress is no longer linear in the
    stretch, a change of order (kappa h)^2); the root holds the couple, -M, and no force, to the
    solve's tolerance (1e-5 of M; measured 1.2e-6)."""
    M = 2 * np.pi * turns * EI / L
    res = static.solve(strip, None, (0.0, 0.0), tip_moment=M)
    want = np.array([-L, 2 * L / np.pi if turns == 0.5 else 0.0])
    assert np.abs(res.tip_displacement - want).max() < 1e-3 * L
    assert res.tip_rotation == pytest.approx(2 * np.pi * turns, rel=2e-3)
    assert abs(res.root_reaction[2] + M) < 1e-5 * M and np.abs(res.root_reaction[:2]).max() < 1e-5 * M / L


def test_large_equals_small_at_small_loads(strip):
    """At a tip force of 1e-6 of the elastica's first table entry, the tip of `large` is `small`'s
    within 1e-6 (the difference is of the order of the deflection over the length)."""
    small = assemble(with_values(strip.case, {"fin.deflection": "small"}), strip.mesh, water=False)
    for load in ((0.0, -1e-6 * EI / L ** 2), (1e-3, 0.0)):
        a = static.solve(strip, None, load, tip_moment=1e-6 * EI / L, pressure=1e-6 * EI / L ** 3)
        b = static.solve(small, None, load, tip_moment=1e-6 * EI / L, pressure=1e-6 * EI / L ** 3)
        assert np.abs(a.tip_displacement - b.tip_displacement).max() <= 1e-6 * np.abs(b.tip_displacement).max()
        assert a.tip_rotation == pytest.approx(b.tip_rotation, rel=1e-6)


def test_a_rigid_rotation_stores_no_strain(strip):
    """The fin turned by 90 degrees about its root as a rigid body: no strain energy and no
    internal force (round-off: 1e-12 of the linear model's, which stretches it; measured 2e-13),
    and at no
    displacement the tangent is the linear K."""
    tl = strip.large()
    X = strip.u_nodes - np.asarray(strip.case.fin.root)
    R = np.array([[0.0, -1.0], [1.0, 0.0]])
    u = X @ R.T - X
    u_free = u.ravel()[strip.u_free]
    linear = 0.5 * u_free @ (strip.K @ u_free)
    assert tl.energy(u) < 1e-14 * linear
    assert np.abs(tl.force(u)).max() < 1e-12 * np.abs(strip.K @ u_free).max()
    K0 = tl.tangent(np.zeros_like(u))[1]
    assert abs(K0 - strip.K).max() < 1e-12 * abs(strip.K).max()


def test_the_tangent_is_the_internal_forces_derivative(strip):
    """K_t du against f_int(u + du) - f_int(u) at a deflected state: within 1e-4 (the step's own
    second-order term)."""
    tl = strip.large()
    rng = np.random.default_rng(1)
    nn = len(strip.u_nodes)
    u = np.zeros(2 * nn)
    u[strip.u_free] = 1e-2 * rng.standard_normal(strip.n_u) * (strip.u_nodes[strip.u_free // 2, 0] - 0.0) ** 2
    du = np.zeros(2 * nn)
    du[strip.u_free] = 1e-8 * rng.standard_normal(strip.n_u)
    f0, K = tl.tangent(u.reshape(-1, 2))
    df = (tl.force((u + du).reshape(-1, 2)) - f0)[strip.u_free]
    assert np.linalg.norm(df - K @ du[strip.u_free]) < 1e-4 * np.linalg.norm(df)


def test_a_load_beyond_reach_says_so_in_one_line(tmp_path):
    """A solve that cannot converge (a follower pressure far past the strip's buckling of its
    stiffness: the fin folds on itself) stops with one line, exit 1 and no result file."""
    cfg = tmp_path / "strip.yaml"
    cfg.write_text(STRIP)
    out = tmp_path / "r.h5"
    r = fin("static", cfg, "-o", out, "--tip-force", "0,0", "--pressure", 1e12, "--mesh-dir", tmp_path)
    assert r.returncode == 1, r.stdout + r.stderr
    errors = [line for line in r.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "did not converge" in errors[0] and r.stderr.splitlines()[-1] == errors[0]
    assert not out.exists()


def test_static_command_with_large_deflection(tmp_path):
    """`fin static --deflection large` prints its load steps and Newton iterations and writes the
    deformed state; with small deflection a tip beyond 10 % of the length warns and names
    --deflection large."""
    cfg = ROOT / "configs" / "A-3L.yaml"
    opts = ["--fin-size", 1.45e-3, "--far-size", 0.4, "--mesh-dir", tmp_path]
    r = fin("static", cfg, "-o", tmp_path / "s.h5", "--tip-force", "0,-200", *opts)
    assert r.returncode == 0, r.stderr
    assert "run with --deflection large" in r.stderr
    r = fin("static", cfg, "-o", tmp_path / "l.h5", "--tip-force", "0,-200", "--deflection", "large", *opts)
    assert r.returncode == 0, r.stderr
    assert "Newton iterations" in r.stdout and "--deflection large" not in r.stderr
    with h5py.File(tmp_path / "s.h5") as s, h5py.File(tmp_path / "l.h5") as lg:
        ys, yl = s["static/tip_displacement"][()][1], lg["static/tip_displacement"][()][1]
        assert -0.2 < ys / 0.8 < -0.15 and abs(yl) < abs(ys)           # the bent fin carries the load stiffer
        assert "deflection: large" in lg["config"][()].decode()


# ----------------------------------------------------------------------------- fin swim, large

@pytest.fixture(scope="module")
def seed_a3_large():
    """The seed A-3L on a coarse mesh (two elements through each ply, 0.4 m far away), large."""
    from fincli.config import load_case

    case = load_case(ROOT / "configs" / "A-3L.yaml", {"mesh": {"fin_size": 1.45e-3, "far_size": 0.4},
                                                      "fin": {"deflection": "large"}})
    return case, assemble(case, build_mesh(case), water=False)


_SWIMS = {}


def swim_of(system, deflection: str, scale: float = 1.0, **swim_keys):
    """(out, attrs) of the fin's swim at `scale` times its kick's amplitudes, each run once a session."""
    from fincli import swim

    key = (id(system), deflection, scale, tuple(sorted(swim_keys.items())))
    if key not in _SWIMS:
        k = swim.kick(system.case)
        case = with_values(system.case, {"fin.deflection": deflection,
                                         "swim.kinematics.heave_amplitude": scale * k.heave_amplitude,
                                         "swim.kinematics.pitch_amplitude": scale * k.pitch_amplitude,
                                         **{f"swim.{k_}": v for k_, v in swim_keys.items()}})
        _SWIMS[key] = swim.run(system, case=case)[:2]
    return _SWIMS[key]


def test_large_swims_as_small_at_a_tenth_of_the_kick(seed_a3_large):
    """At a tenth of the seed kick's heave and pitch the fin bends by 1.4 % of its length: the
    large-deflection swim (the sheet on the deformed fin, the nonlinear reduced plies, Newton in
    each step) within 0.5 % of the linear one in thrust, power and efficiency (measured on A-5L:
    8e-5, 3e-5, 5e-5), and the wake, the cycles and the steps the same."""
    _, sys_ = seed_a3_large
    small, large = (swim_of(sys_, d, 0.1)[1] for d in ("small", "large"))
    assert large["tip_peak"] < 0.02 * 0.8
    for k in ("mean_thrust", "mean_power", "efficiency"):
        assert large[k] == pytest.approx(small[k], rel=5e-3), k
    assert large["cycles"] == small["cycles"] and large["steps_per_cycle"] == small["steps_per_cycle"]


def test_large_swim_at_the_seed_kick_closes_its_energy_and_checks_its_reduced_fin(seed_a3_large):
    """At the seed kick (the tip some 15 % of the length): the fin's elastic energy balances over
    the last cycle (the frame's and the water's work on its elastic motion cancel to 1e-3 of the
    power), the reduced fin's tip within 1 % of the full plies' (one Newton step of the full model
    from four states of the last cycle: its own estimate), Newton within 10 iterations a step;
    the shortening of the fin, which the linear model cannot give, is there, and the bend is less
    than the linear model's."""
    _, sys_ = seed_a3_large
    out, a = swim_of(sys_, "large", 1.0, cycles=4)
    _, s = swim_of(sys_, "small", 1.0, cycles=4)
    assert a["energy_residual"] < 1e-3
    assert a["structure_error_estimate"] < 0.01
    assert a["newton_iterations_max"] <= 10
    tip = out["histories"]["tip_displacement"][out["last_cycle"]]
    assert tip[:, 0].min() < -0.05 * np.abs(tip[:, 1]).max()                 # the tip draws back as it bends
    assert a["tip_peak"] < s["tip_peak"]


def test_the_reduced_plies_follow_the_full_ones_in_a_large_static_bend(seed_a3_large):
    """The swim's nonlinear reduced fin (its Krylov basis, the modal derivatives of four Ritz
    vectors, the force on a sample of elements) under the fin's weight made to bend the tip by
    25 % of the length: its tip within 0.5 % of the full plies' (measured on A-5L: 0.01 %, 0.04 %
    along the fin; the linear basis alone gives 9 % of the deflection)."""
    from fincli import hyperreduced, nonlinear as nl
    from fincli.fem import ordering
    from fincli.flow.sheet import Sheet
    from fincli.swim import LOAD_SHAPES, krylov_basis

    case, s = seed_a3_large
    sheet = Sheet.of(case.fin.length, 16)
    Wq = s.normal_rows(sheet.s_q)[0]
    shapes = np.polynomial.legendre.legvander(2 * sheet.s_q / sheet.c - 1, LOAD_SHAPES - 1) * sheet.ds_q[:, None]
    V1 = krylov_basis(s, np.hstack([s.fs_basis.T, Wq.T @ shapes]), 2)
    ix, iy = s.tip_dofs()
    tip = np.zeros((2, s.n_u))
    tip[0, ix] = tip[1, iy] = 1.0
    tl, lu = s.large(), s.factor("K")
    rom, _ = hyperreduced.build(tl, V1, s.K, s.M, lu.solve, tip, case.fin.length)
    w = s.weight_load[s.u_free]
    f = -w * 0.25 * case.fin.length / abs(lu.solve(w)[iy])
    nn = len(s.u_nodes)

    def full(x):
        u = np.zeros(2 * nn)
        u[s.u_free] = x
        return u.reshape(-1, 2)

    prob = nl.Problem(lambda x, lam: tl.force_free(x) - lam * f,
                      lambda x, lam: ordering.LU(tl.tangent(full(x))[1], s.order("u")),
                      lambda lam: lam * np.linalg.norm(f))
    xf = nl.load_steps(prob, np.zeros(s.n_u), 4, lu=lu).final

    class Dense:
        def __init__(self, K):
            self.K = K

        def solve(self, b):
            return np.linalg.solve(self.K, b)

    fr = rom.V.T @ f
    probr = nl.Problem(lambda q, lam: rom.force(q) - lam * fr, lambda q, lam: Dense(rom.tangent(q)[1]),
                       lambda lam: lam * np.linalg.norm(fr))
    xr = rom.V @ nl.load_steps(probr, np.zeros(rom.size), 4).final
    assert xr[iy] == pytest.approx(xf[iy], rel=5e-3)
    assert xr[ix] == pytest.approx(xf[ix], rel=2e-2)


def test_swim_command_with_large_deflection(tmp_path):
    """`fin swim --deflection large` says so, prints its Newton iterations and its reduced fin's
    check, and keeps them in /swim; with small, a tip beyond 10 % of the length names
    --deflection large; fin report sets the two side by side with the check (the report's
    large-deflection part had no test, and failed on an import); fin dynamic refuses large in
    one line."""
    cfg = ROOT / "configs" / "A-2L.yaml"
    opts = ["--fin-size", 1.45e-3, "--far-size", 0.4, "--mesh-dir", tmp_path, "--cycles", 2, "--steps-per-cycle", 64]
    r = fin("swim", cfg, "-o", tmp_path / "s.h5", *opts)
    assert r.returncode == 0, r.stderr
    assert "run with --deflection large" in r.stderr
    r = fin("swim", cfg, "-o", tmp_path / "l.h5", "--deflection", "large", *opts)
    assert r.returncode == 0, r.stderr
    assert "large deflection" in r.stdout and "Newton iterations a step" in r.stdout
    assert "--deflection large" not in r.stderr
    with h5py.File(tmp_path / "l.h5") as f:
        a = f["swim"].attrs
        assert a["deflection"] == "large" and 0 < a["structure_error_estimate"] < 0.05
        assert a["newton_iterations"] >= 1
        err = float(a["structure_error_estimate"])
    # the report sets the two side by side, the check marked and named when above its range
    r = fin("report", tmp_path / "s.h5", tmp_path / "l.h5", "-o", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "rep" / "README.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| A-2L |") and "%" in line and line.count("|") == 16)
    assert row.rstrip(" |").endswith(f"{100 * err:.2g} %" + (" !" if err > 0.01 else ""))
    assert ("Outside the reduced fin's range" in text) == (err > 0.01)
    r = fin("dynamic", cfg, "-o", tmp_path / "d.h5", "--deflection", "large", "--mesh-dir", tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "fin swim" in r.stderr


# ----------------------------------------------------------------------------- the 3D plate

B3 = 0.05                                # the 3D strip's width [m]


@pytest.fixture(scope="module")
def plate_strip():
    """The same strip as a plate 0.8 x 0.05 m (40 x 2 MITC4), nu = 0 (no anticlastic bending: the
    plate is the beam, EI = E h^3 b / 12)."""
    from fincli.plate import mesh as pm
    from fincli.plate.system import assemble as plate_assemble

    text = (f"model: 3d\nname: plate\nfin:\n  thickness: {H}\n  deflection: large\n"
            f"  planform: {{outline: [[0, {-B3 / 2}], [0, {B3 / 2}], [{L}, {B3 / 2}], [{L}, {-B3 / 2}]]}}\n"
            f"  layers:\n    - {{length: {L}, angle: 0}}\n"
            f"materials:\n  ply:\n    orthotropic: {{E1: {E}, E2: {E}, E3: {E}, G12: {E / 2}, G13: {E / 2}, "
            f"G23: {E / 2}, nu12: 0, nu13: 0, nu23: 0, density: 2700}}\n")
    case = parse_case(text, "<plate>")
    return plate_assemble(case, pm.rectangle(case, 40, 2))


@pytest.mark.parametrize("k", [1.0, 10.0])
def test_plate_under_a_dead_tip_force_against_the_elastica(plate_strip, k):
    """P L^2 / EI = 1 and 10 on the plate (its director turned by the exact rotation): both tip
    displacements within 1 % of the elastica (measured: 0.02 % and 0.03 %)."""
    P = -k * EI * B3 / L ** 2
    res = static.solve(plate_strip, None, (0.0, P))
    want = elastica(P=P / B3)
    assert res.tip_displacement[[0, 1]] == pytest.approx(want, rel=0.01)
    assert abs(res.tip_displacement[2]) < 1e-9 * L


def test_plate_tip_moment_bends_a_quarter_circle(plate_strip):
    """M = (pi / 2) EI / L (a couple about the span that turns with the tip in this planar bend):
    a quarter circle, the tip at (2 / pi - 1, 2 / pi) L and turned by pi / 2, within 1e-3 L and
    1e-3 rad (measured: 1.4e-4 L, 4.4e-4 rad). (The director's rotation vector, |beta| < pi,
    leaves the half and the full circle to the 2D strip.)"""
    M = 0.5 * np.pi * EI * B3 / L
    res = static.solve(plate_strip, None, (0.0, 0.0), tip_moment=M)
    want = np.array([(2 / np.pi - 1) * L, 2 * L / np.pi])
    assert np.abs(res.tip_displacement[[0, 1]] - want).max() < 1e-3 * L
    assert res.tip_rotation[1] == pytest.approx(0.5 * np.pi, abs=1e-3)


def test_plate_follower_pressure_against_the_elastica(plate_strip):
    """A uniform pressure on the top face along its deformed normal, q L^3 / EI = 4: within 1 % of
    the elastica under a normal load (measured: 0.04 %)."""
    q = 4.0 * EI / L ** 3                  # the pressure [Pa]: per metre of width, the strip's EI's load
    res = static.solve(plate_strip, None, (0.0, 0.0), pressure=q)
    assert res.tip_displacement[[0, 1]] == pytest.approx(elastica(q=q), rel=0.01)


def test_plate_linear_limit_and_rigid_turns(plate_strip):
    """At 1e-6 of the first elastica load the plate's large deflection is its linear one within
    1e-6; turned as a rigid body by 90 degrees about the span or about the fin's axis it stores no
    strain and feels no force (1e-12 of the linear model's), and at no displacement its tangent is
    the linear K."""
    s = plate_strip
    small = assemble_plate_small(s)
    P = -1e-6 * EI * B3 / L ** 2
    a, b = static.solve(s, None, (0.0, P)), static.solve(small, None, (0.0, P))
    assert np.abs(a.tip_displacement - b.tip_displacement).max() <= 1e-6 * np.abs(b.tip_displacement).max()
    lp = s.large()
    P3 = s.mesh.points
    X = np.stack([P3[:, 0], np.zeros(len(P3)), P3[:, 1]], 1)
    phi = np.radians(90)
    c, sn = np.cos(phi), np.sin(phi)
    for R, beta in ((np.array([[c, -sn, 0], [sn, c, 0], [0, 0, 1]]), (-phi, 0.0)),
                    (np.array([[1, 0, 0], [0, c, -sn], [0, sn, c]]), (0.0, phi))):
        Ur = X @ R.T - X
        u = np.zeros((len(P3), 5))
        u[:, 0], u[:, 2], u[:, 1], u[:, 3], u[:, 4] = Ur[:, 0], Ur[:, 1], Ur[:, 2], beta[0], beta[1]
        lin = s.K_full @ u.ravel()
        assert lp.energy(u.ravel()) < 1e-12 * 0.5 * u.ravel() @ lin
        assert np.abs(lp.force(u.ravel())).max() < 1e-12 * np.abs(lin).max()
    K0 = lp.tangent(np.zeros(s.K_full.shape[0]))[1]
    assert abs(K0 - s.K_full).max() < 1e-12 * abs(s.K_full).max()


def assemble_plate_small(s):
    from fincli.plate.system import assemble as plate_assemble

    return plate_assemble(with_values(s.case, {"fin.deflection": "small"}), s.mesh)


@pytest.fixture(scope="module")
def plate_a4_large(tmp_path_factory):
    """The shipped 3D A-4L on a coarse plate (0.05 m elements) and lattice (4 rings along the chord),
    64 steps a cycle, three cycles; the reduced plate (`swim.structure: reduced`: on this coarse
    plate its check, 1.9 %, would send `auto` to the condensed one)."""
    from fincli.config import load_case
    from fincli.runs import prepare

    case = load_case(ROOT / "configs" / "3d" / "A-4L.yaml",
                     {"mesh": {"fin_size": 0.05}, "fin": {"deflection": "large"},
                      "swim": {"panels": 4, "steps_per_cycle": 64, "cycles": 3, "structure": "reduced"}})
    return prepare(case, tmp_path_factory.mktemp("meshes"), water=False).system


def test_plate_swims_as_small_at_a_tenth_of_the_kick_and_balances_at_the_seed_kick(plate_a4_large):
    """The lattice on the deformed plate: at a tenth of the seed kick within 0.5 % of the linear
    lattice in thrust, power and efficiency (measured at 4 x 16 rings: 0.15 %, 0.09 %, 0.06 %;
    at 4 x 8: 0.19 %, 0.27 %, 0.08 %); at the seed kick the plate's elastic energy balances over
    the cycle (1e-3 of the power; measured 4.6e-5) and the reduced plate's own check is within
    5 % (measured: 1.9 % on this coarse plate, 3 % at 4 x 8 rings; 0.51 % at the shipped mesh and
    lattice)."""
    small, large = (swim_of(plate_a4_large, d, 0.1)[1] for d in ("small", "large"))
    for k in ("mean_thrust", "mean_power", "efficiency"):
        assert large[k] == pytest.approx(small[k], rel=5e-3), k
    _, a = swim_of(plate_a4_large, "large", 1.0)
    assert a["energy_residual"] < 1e-3
    assert a["structure_error_estimate"] < 0.05


def test_condensed_plate_swims_as_small_at_a_tenth_of_the_kick_and_balances_at_the_seed_kick(plate_a4_large):
    """The plate's in-plane displacements and rotations at full order, its deflection on the
    reduced basis's w rows (`flow.condensed3d`): at a tenth of the seed kick within 0.5 % of the
    linear lattice in thrust, power and efficiency (measured 0.13 %, 0.08 %, 0.05 %, closer than
    the reduced plate's 0.15 %, 0.09 %, 0.06 %), every step converged, and the swim says which
    structure it used; at the seed kick every step converges and the elastic energy balances
    over the cycle (1e-3 of the power; measured 5.8e-5 on this coarse plate, 9.6e-7 on the
    shipped A-5L)."""
    from fincli.flow.curved3d import MAX_ITERATIONS

    small = swim_of(plate_a4_large, "small", 0.1)[1]
    a = swim_of(plate_a4_large, "large", 0.1, structure="condensed")[1]
    for k in ("mean_thrust", "mean_power", "efficiency"):
        assert a[k] == pytest.approx(small[k], rel=5e-3), k
    assert a["structure"] == "condensed" and "structure_error_estimate" not in a
    assert a["newton_iterations_max"] < MAX_ITERATIONS
    assert 0 < a["basis_size"] <= 62                    # the deflection's shapes: the reduced basis's w rows
    seed = swim_of(plate_a4_large, "large", 1.0, structure="condensed")[1]
    assert seed["newton_iterations_max"] < MAX_ITERATIONS
    assert seed["energy_residual"] < 1e-3


def test_auto_structure_swims_again_condensed_where_the_reduced_check_fails(plate_a4_large, monkeypatch):
    """`swim.structure: auto`: the reduced plate first; where its check is above
    hyperreduced.ERROR_WARNING the swim is run again condensed, and keeps the reduced check that
    sent it there (the threshold lowered to 0 here, so that a tenth of the kick, where the check
    passes, takes that path; at 1, the reduced swim stands)."""
    from fincli import hyperreduced, swim

    k = swim.kick(plate_a4_large.case)
    case = with_values(plate_a4_large.case, {"swim.structure": "auto",
                                             "swim.kinematics.heave_amplitude": 0.1 * k.heave_amplitude,
                                             "swim.kinematics.pitch_amplitude": 0.1 * k.pitch_amplitude})
    reduced = swim.run(plate_a4_large, case=case)[1]
    assert reduced["structure"] == "reduced" and reduced["structure_error_estimate"] < hyperreduced.ERROR_WARNING
    monkeypatch.setattr(hyperreduced, "ERROR_WARNING", 0.0)
    a = swim.run(plate_a4_large, case=case)[1]
    assert a["structure"] == "condensed"
    assert a["reduced_structure_error_estimate"] == pytest.approx(reduced["structure_error_estimate"], rel=1e-12)
    condensed = swim_of(plate_a4_large, "large", 0.1, structure="condensed")[1]
    assert a["mean_thrust"] == condensed["mean_thrust"]


def test_report_names_the_structure_of_a_large_swim():
    """The report's large table: a reduced swim's check in per cent, marked ! above the reduced
    fin's range; a condensed swim says so, with the reduced check that sent it there if any."""
    from fincli.report.large import _checked

    assert _checked({"structure": "reduced", "structure_error_estimate": 0.0052}) == "0.52 %"
    assert _checked({"structure": "reduced", "structure_error_estimate": 0.49}) == "49 % !"
    assert _checked({"structure": "condensed", "reduced_structure_error_estimate": 0.49}) == "condensed (reduced 49 %)"
    assert _checked({"structure": "condensed"}) == "condensed"


def test_plate_start_up_that_left_newtons_reach_is_backtracked(tmp_path):
    """The shipped 3D B-2L (the softest layup's tip, 90 deg plies only) with large deflection at
    its 128 steps a cycle: the seventh step's first Newton iterate, from a fast start-up and a
    near-singular Jacobian, raised the residual 260 times and the swim diverged there (the tip at
    1.9e5 m in the step after); each far step that raises the residual is now halved
    (`curved3d.DeformedStream3D._backtrack`). Every step converges, and the tip after 8 steps
    is within 1 % of the swim at 256 steps a cycle at the same time (measured: 0.1 %; at 16
    steps, 0.25 % from 256 and 0.08 % from 512)."""
    from fincli import swim
    from fincli.config import load_case
    from fincli.dynamic import Motion
    from fincli.flow import curved3d
    from fincli.runs import prepare

    case = load_case(ROOT / "configs" / "3d" / "B-2L.yaml", {"fin": {"deflection": "large"}})
    s = prepare(case, tmp_path, water=False).system
    kin = swim.kick(case)
    tips = []
    for spc, n in ((128, 8), (256, 16)):
        fl = swim.flow_of(case)(s, case, case.swim.speed, 1.0 / (kin.frequency * spc), Motion.of(kin), case.swim.basis)
        for _ in range(n):
            fl.stream.step()
        assert max(fl.stream.iterations) < curved3d.MAX_ITERATIONS
        tips.append(fl.structure.tip @ fl.stream.q[-1])
    assert np.abs(tips[0] - tips[1]).max() < 1e-2 * np.abs(tips[1]).max(), tips
