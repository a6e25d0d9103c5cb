"""Fin and fin-water eigenvalues against independent values (docs/reference.md)."""

import numpy as np
import pytest

from fincli import modal
from fincli.config import parse_case
from fincli.geometry import build_mesh
from fincli.strip.system import assemble
from fincli.materials import plane_matrix

from conftest import beam_frequencies, built


def e_eff(case, angle, section):
    D = plane_matrix(case.materials["ply"], angle, section)
    return D[0, 0] - D[0, 1] ** 2 / D[1, 1]


@pytest.mark.parametrize("angle, expected", [
    (90, [3.1719, 19.8777, 55.6582, 109.0679]),
    (0, [5.6609, 35.4764, 99.3350, 194.6569]),
])
def test_cantilever_matches_beam_theory(angle, expected):
    case, s = built(((0.8, angle),), water=False)
    # The reference values themselves follow from the formula and the SPEC constants.
    np.testing.assert_allclose(beam_frequencies(e_eff(case, angle, "plane-strain"), 5.8e-3, 0.8, 1650),
                               expected, rtol=2e-5)
    f = modal.solve_vacuum(s, 4).frequency
    err = np.abs(f - expected) / expected
    assert np.all(err[:3] < 3e-3), err
    assert err[3] < 1e-2, err


def test_cantilever_other_length_thickness_angle_plane_stress():
    # A 4 mm ply given by its own thickness (fin.thickness stays the default).
    case = parse_case("fin:\n  layers:\n    - {length: 0.5, angle: 30, thickness: 4.0e-3}\n"
                      "section: plane-stress\nmesh: {fin_size: 1.0e-3}\n")
    s = assemble(case, build_mesh(case), water=False)
    ref = beam_frequencies(e_eff(case, 30, "plane-stress"), 4.0e-3, 0.5, case.materials["ply"].density)
    f = modal.solve_vacuum(s, 4).frequency
    err = np.abs(f - ref) / ref
    assert np.all(err[:3] < 3e-3), (f, ref)
    assert err[3] < 1e-2


def test_cantilever_convergence_rate_is_that_of_the_clamp_corner():
    """Uniform refinement of the clamped strip: the clamp/free-face corner is a stress
    singularity, so f_1 converges at about h^1.5 rather than P2's h^4 (see test_fem for h^4
    on a smooth problem). Reference: a mesh four times finer than the finest fitted one."""
    sizes = [4.0e-3, 2.0e-3, 1.0e-3]
    f = [modal.solve_vacuum(built(((0.2, 0),), f"mesh: {{fin_size: {h}, far_size: 0.3}}\n", water=False)[1], 1)
         .frequency[0] for h in sizes + [2.5e-4]]
    err = np.abs(np.array(f[:-1]) - f[-1]) / f[-1]
    rate = np.polyfit(np.log(sizes), np.log(err), 1)[0]
    assert 1.2 < rate < 2.5, (err, rate)
    assert err[-1] < 1e-4


def pool_formula(L, H, c0, n_modes=8):
    f = sorted(c0 / 2 * np.sqrt((m / L) ** 2 + ((2 * n + 1) / (2 * H)) ** 2) for m in range(6) for n in range(4))
    return np.array(f[:n_modes])


def test_pool_modes_of_the_default_pool():
    _, s = built(((0.8, 0), (0.6, 90)), "mesh: {fin_size: 2.9e-3}\n")
    r = modal.solve_water(s, 16)
    pool = r.frequency[r.fin_energy_fraction < 0.5]
    ref = pool_formula(5.0, 2.0, 1450.0, 3)
    np.testing.assert_allclose(ref, [181.25, 232.11, 341.98], rtol=1e-4)
    assert len(pool) >= 3
    np.testing.assert_allclose(pool[:3], ref, rtol=5e-3)
    # The first eight modes (the default table) separate cleanly; higher up a fin mode near
    # 342 Hz mixes with the pool mode (an avoided crossing) and its share drops to ~0.97.
    share = r.fin_energy_fraction[:8]
    assert np.all((share > 0.99) | (share < 0.01)), share


def test_pool_modes_of_another_pool_and_sound_speed():
    extra = ("pool: {length: 3.0, depth: 1.2}\nwater: {sound_speed: 1000}\n"
             "mesh: {fin_size: 2.9e-3, far_size: 0.08}\n")
    _, s = built(((0.3, 0),), extra)
    r = modal.solve_water(s, 10)
    pool = r.frequency[r.fin_energy_fraction < 0.5]
    ref = pool_formula(3.0, 1.2, 1000.0, 3)
    np.testing.assert_allclose(pool[:3], ref, rtol=5e-3)


def test_closed_pool_leaves_out_its_uniform_pressure_state():
    """Every side rigid: H is singular (a uniform pressure, nothing moving, is a zero-frequency
    state), the solve shifts below zero and leaves that state out. The first pool mode is then
    the rigid-box mode f_10 = c0 / (2 L) = 145 Hz; the rigid lid only adds to the fin's
    added mass, so its modes come out slightly lower than under a free surface."""
    closed = "pool: {boundaries: {top: rigid, bottom: rigid, left: rigid, right: rigid}}\n"
    coarse = "mesh: {fin_size: 2.9e-3}\n"
    _, s = built(((0.8, 0), (0.6, 90)), coarse + closed)
    _, s_free = built(((0.8, 0), (0.6, 90)), coarse)
    r, free = modal.solve_water(s, 8), modal.solve_water(s_free, 8)
    assert np.all(r.frequency > 0.1) and np.all(r.residual < 1e-10)
    pool = r.frequency[r.fin_energy_fraction < 0.5]
    assert pool[0] == pytest.approx(1450.0 / (2 * 5.0), rel=5e-3)
    fin, fin_free = r.frequency[r.fin_energy_fraction > 0.5][:4], free.frequency[free.fin_energy_fraction > 0.5][:4]
    assert np.all(fin < fin_free) and np.all(fin > 0.98 * fin_free)


@pytest.fixture(scope="module")
def wet_2ply():
    _, s = built(((0.8, 0), (0.6, 90)), "mesh: {fin_size: 2.9e-3}\n")
    return s, modal.solve_water(s, 8), modal.solve_incompressible(s, 8), modal.solve_vacuum(s, 8)


def test_incompressible_added_mass_agrees_with_coupled_water(wet_2ply):
    _, w, inc, _ = wet_2ply
    fin = w.frequency[w.fin_energy_fraction > 0.5][:4]
    np.testing.assert_allclose(fin, inc.frequency[:4], rtol=1e-3)
    # Compressibility can only add to the added mass: water lies at or below the limit, up to
    # the precision of the lowest mode (its f moves by 5e-7 with the shift of the solver).
    assert np.all(fin <= inc.frequency[:4] * (1 + 1e-6))


def test_energy_shares_add_up_to_the_kinetic_energy(wet_2ply):
    s, w, _, _ = wet_2ply
    e = modal.energies(s, w.u, w.p)
    potential = e["fin_strain"] + e["water_compression"]
    kinetic = w.omega2 * e["fin_kinetic"] + e["water_kinetic"] / w.omega2
    # In double precision a mode's K-weighted terms are good to about eps * omega_max^2 /
    # omega^2 at best: measured 1-2e-6 for the 0.58 Hz mode whatever the shift or ordering,
    # falling as 1/f^2 for the next ones down to ~1e-10. The bound follows that law, with a
    # floor of 1e-9 for the round-off of the sums themselves.
    tol = np.maximum(5e-6 * (w.frequency[0] / w.frequency) ** 2, 1e-9)
    assert np.all(np.abs(potential / kinetic - 1) < tol), potential / kinetic - 1


def test_water_lowers_every_fin_mode(wet_2ply):
    _, w, _, v = wet_2ply
    fin = w.frequency[w.fin_energy_fraction > 0.5]
    assert np.all(fin < v.frequency[:len(fin)])
    assert 0.05 < fin[0] / v.frequency[0] < 0.3


def test_eigenpairs_have_small_backward_error_and_are_reproducible(wet_2ply):
    s, w, inc, v = wet_2ply
    for r in (w, inc, v):
        assert np.all(r.residual < 1e-10)
    again = modal.solve_water(s, 8)
    np.testing.assert_array_equal(again.frequency, w.frequency)
    np.testing.assert_array_equal(again.u, w.u)


def test_water_modes_do_not_depend_on_the_operator(wet_2ply, monkeypatch):
    """With a free pool side the water solve uses sigma = 0, where the coupled matrix is block
    triangular (factors of K and H only); with every side rigid it needs sigma < 0 and an LU
    of the coupled matrix. Forced onto the second path, the same pool gives the same modes,
    within the precision of the lowest ones (see the energy test above); and ARPACK in place
    of the unrestarted Arnoldi gives them too."""
    s, w, _, _ = wet_2ply
    monkeypatch.setattr(modal, "pressure_fixed", lambda sys_: False)
    shifted = modal.solve_water(s, 8)
    monkeypatch.undo()
    np.testing.assert_allclose(shifted.frequency, w.frequency, rtol=1e-6)
    np.testing.assert_allclose(shifted.fin_energy_fraction, w.fin_energy_fraction, atol=1e-6)
    monkeypatch.setattr(modal.arnoldi, "largest", lambda *a, **k: None)
    arpack = modal.solve_water(s, 8)
    np.testing.assert_allclose(arpack.frequency, w.frequency, rtol=1e-6)
    assert arpack.applications > w.applications


def test_unrestarted_arnoldi_finds_the_largest_eigenvalues():
    """A non-normal matrix S diag(lam) S^-1 with lam = 1/k^2 (a shift-invert spectrum)."""
    from fincli.fem import arnoldi

    rng = np.random.default_rng(4)
    n = 300
    lam = 1.0 / np.arange(1, n + 1) ** 2
    S = np.eye(n) + 0.3 * rng.standard_normal((n, n)) / np.sqrt(n)
    A = S @ np.diag(lam) @ np.linalg.inv(S)
    r = arnoldi.largest(lambda x: A @ x, rng.standard_normal(n), 6)
    np.testing.assert_allclose(np.sort(r.values.real)[::-1], lam[:6], rtol=1e-9)
    assert np.all(r.residual < 1e-9)
    for j in range(6):     # each vector is an eigenvector: A x = theta x
        x = r.vectors[:, j]
        assert np.linalg.norm(A @ x - r.values[j] * x) < 1e-9 * abs(r.values[j])
    assert arnoldi.largest(lambda x: A @ x, rng.standard_normal(n), 6, max_dim=8) is None


def test_too_many_modes_is_an_error():
    _, s = built(((0.8, 90),), water=False)
    with pytest.raises(modal.SolverError, match="modes"):
        modal.solve_vacuum(s, s.n_u)


ABSORB = "pool: {boundaries: {left: absorbing, right: absorbing, bottom: absorbing}}\n"


def test_absorbing_sides_keep_the_fin_modes_and_absorb_the_pool_modes():
    """Impedance-matched sides: at fin frequencies they act almost as rigid walls (the fin
    modes move < 0.1 % and radiate a little, zeta < 1e-3); the standing pool modes are gone."""
    coarse = "mesh: {fin_size: 2.9e-3, far_size: 0.15}\n"
    _, rigid = built(((0.8, 0), (0.6, 90)), coarse)
    _, absorb = built(((0.8, 0), (0.6, 90)), coarse + ABSORB)
    r, a = modal.solve_water(rigid, 10), modal.solve_water(absorb, 10)
    fin_r = r.frequency[r.fin_energy_fraction > 0.5][:6]
    fin_a = a.frequency[(a.fin_energy_fraction > 0.5)][:6]
    np.testing.assert_allclose(fin_a, fin_r, rtol=1e-3)
    assert np.all(a.damping_ratio[a.fin_energy_fraction > 0.5][:6] < 1e-3)
    assert np.all(a.damping_ratio[a.fin_energy_fraction > 0.5][:6] > 0)
    lightly = a.frequency[(a.fin_energy_fraction < 0.5) & (a.damping_ratio < 0.5)]
    assert not np.any(np.abs(lightly - 181.25) < 5.0), lightly


def test_damped_modes_match_a_dense_solve_of_the_quadratic_problem():
    """A tiny case solved both ways: shift-invert Arnoldi on the companion form against
    scipy.linalg.eig (QZ) of the whole companion pencil. QZ on a pencil whose entries span
    13 decades has backward errors up to 1e-7 here, so each of its eigenvalues gets one Newton
    step on the quadratic problem, lambda -= y^H Q(lambda) x / y^H Q'(lambda) x, with its own
    right vector x and left vector y (the second block of the companion's left vector)."""
    import scipy.linalg as sla
    from fincli.modal import CoupledScaling, coupled_blocks
    import scipy.sparse as sp

    extra = ("pool: {length: 0.3, depth: 0.1, boundaries: {right: absorbing, bottom: absorbing}}\n"
             "mesh: {fin_size: 5.8e-3, far_size: 0.04, grading: 0.05}\n")
    _, s = built(((0.1, 0),), extra)
    a = modal.solve_water(s, 4)
    sc = CoupledScaling.of(s)
    A, B = coupled_blocks(s, sc)
    D = sp.bmat([[sp.csr_matrix((s.n_u, s.n_u)), None], [None, sc.r * sc.s * s.B]])
    n = A.shape[0]
    assert n < 600
    Z, I = np.zeros((n, n)), np.eye(n)
    L = np.block([[Z, I], [-A.toarray(), -D.toarray()]])
    N = np.block([[I, Z], [Z, B.toarray()]])
    lam, W, V = sla.eig(L, N, left=True, right=True)
    ok = np.flatnonzero(np.isfinite(lam) & (lam.imag >= -1e-9 * np.abs(lam)))
    idx = ok[np.argsort(np.abs(lam[ok]))][:4]
    Ad, Bd, Dd = A.toarray(), B.toarray(), D.toarray()
    refined = []
    for j in idx:
        l, x, y = lam[j], V[:n, j], W[n:, j]
        q = y.conj() @ ((Ad + l * Dd + l * l * Bd) @ x)
        dq = y.conj() @ ((Dd + 2 * l * Bd) @ x)
        refined.append(l - q / dq)
    refined = np.array(refined)
    np.testing.assert_allclose(np.abs(refined), np.sqrt(a.omega2), rtol=1e-9)
    np.testing.assert_allclose(-refined.real / np.abs(refined), a.damping_ratio, rtol=1e-6, atol=1e-12)


def test_direct_constants_and_halpin_tsai_run_end_to_end():
    """The same constants given as `orthotropic:` reproduce the micromechanics case exactly;
    Halpin-Tsai's stiffer transverse modulus raises f1 of a 90 deg ply, as E2 does."""
    from fincli.materials import halpin_tsai, rule_of_mixtures

    seed = (0.6, 38.0e9, 0.22, 1950.0, 3.45e9, 0.30, 1200.0)
    rom = rule_of_mixtures(*seed)
    ortho = "materials:\n  ply:\n    orthotropic: {" + ", ".join(f"{k}: {v!r}" for k, v in rom.as_dict().items()) + "}\n"
    base = "mesh: {fin_size: 2.9e-3, far_size: 0.3}\n"
    _, s_mm = built(((0.5, 90),), base, water=False)
    _, s_or = built(((0.5, 90),), base + ortho, water=False)
    f_mm = modal.solve_vacuum(s_mm, 3).frequency
    np.testing.assert_allclose(modal.solve_vacuum(s_or, 3).frequency, f_mm, rtol=1e-12)
    _, s_ht = built(((0.5, 90),), base + "materials: {ply: {micromechanics: {rule: halpin-tsai}}}\n", water=False)
    f_ht = modal.solve_vacuum(s_ht, 3).frequency
    ht = halpin_tsai(*seed)
    # For a 90 deg ply in plane strain the bending stiffness is governed by E2 (and nu23).
    D_rom, D_ht = plane_matrix(rom, 90, "plane-strain"), plane_matrix(ht, 90, "plane-strain")
    ratio = np.sqrt((D_ht[0, 0] - D_ht[0, 1] ** 2 / D_ht[1, 1]) / (D_rom[0, 0] - D_rom[0, 1] ** 2 / D_rom[1, 1]))
    assert ht.E2 > rom.E2
    np.testing.assert_allclose(f_ht[0] / f_mm[0], ratio, rtol=2e-3)


def test_the_media_table_pairs_modes_by_shape():
    """fin modal --medium all puts the same mode on a row: the water's pool mode (a small fin share)
    gets a row of its own instead of shifting the fin modes beside the vacuum's, and two modes that
    swap places in water (a torsion below a bending, as added mass can make them) are paired by
    shape, not by rank."""
    from fincli.cli import format_modal_table

    rng = np.random.default_rng(1)
    shapes = np.linalg.qr(rng.standard_normal((40, 4)))[0]

    def result(medium, cols, f, share):
        u = shapes[:, cols] + 1e-3 * rng.standard_normal((40, len(cols)))
        w2 = (2 * np.pi * np.asarray(f, float)) ** 2
        return modal.ModalResult(medium, w2, u, None, np.asarray(share, float), np.zeros(len(cols)))

    vac = result("vacuum", [0, 1, 2], [10.0, 20.0, 30.0], [1, 1, 1])
    # in water: mode 3's shape below mode 2's, and a pool mode (shape 3, share 0.01) between them
    wat = result("water", [0, 2, 3, 1], [3.0, 6.0, 7.0, 8.0], [1, 1, 0.01, 1])
    rows = modal.pair_modes({"vacuum": vac, "water": wat})
    assert rows == [("fin", {"vacuum": 0, "water": 0}), ("fin", {"vacuum": 1, "water": 3}),
                    ("fin", {"vacuum": 2, "water": 1}), ("pool", {"water": 2})]
    table = format_modal_table({"vacuum": vac, "water": wat}).splitlines()
    assert table[2].split()[:3] == ["2", "20.0000", "8.0000"], table
    assert table[4].split()[:3] == ["p1", "-", "7.0000"], table
