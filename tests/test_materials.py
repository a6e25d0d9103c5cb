import numpy as np
import pytest

from fincli.materials import (Orthotropic, halpin_tsai, is_positive_definite, model_stiffness_3d,
                              plane_matrix, rule_of_mixtures)

SEED = (0.6, 38.0e9, 0.22, 1950.0, 3.45e9, 0.30, 1200.0)


def test_rule_of_mixtures_reproduces_spec_constants():
    m = rule_of_mixtures(*SEED)
    assert m.E1 == pytest.approx(24.180e9, rel=1e-4)
    assert m.E2 == pytest.approx(7.5912e9, rel=1e-4)
    assert m.nu12 == pytest.approx(0.252, rel=1e-6)
    assert m.G12 == pytest.approx(2.9414e9, rel=1e-4)
    assert m.G23 == pytest.approx(3.0316e9, rel=1e-4)
    assert m.density == pytest.approx(1650.0)


@pytest.mark.parametrize("angle, section, expected", [
    (0, "plane-strain", [[25.5415, 2.7015, 0], [2.7015, 8.3917, 0], [0, 0, 2.9414]]),
    (90, "plane-strain", [[8.3917, 2.3284, 0], [2.3284, 8.3917, 0], [0, 0, 3.0316]]),
    (90, "plane-stress", [[8.1060, 2.0427, 0], [2.0427, 8.1060, 0], [0, 0, 3.0316]]),
])
def test_plane_matrices_match_spec(angle, section, expected):
    D = plane_matrix(rule_of_mixtures(*SEED), angle, section) / 1e9
    np.testing.assert_allclose(D, expected, atol=6e-5)


def test_rotation_is_a_similarity_and_periodic():
    m = rule_of_mixtures(*SEED)
    for a in (0, 17, 45, 90, 133):
        C = model_stiffness_3d(m, a)
        # A rotation keeps the stiffness symmetric and its eigenvalues in Mandel form (shear
        # rows and columns times sqrt 2); theta + 180 changes nothing.
        W = np.diag([1, 1, 1, np.sqrt(2), np.sqrt(2), np.sqrt(2)])
        np.testing.assert_allclose(C, C.T, atol=1e-9 * abs(C).max())
        np.testing.assert_allclose(np.linalg.eigvalsh(W @ C @ W),
                                   np.linalg.eigvalsh(W @ model_stiffness_3d(m, 0) @ W), rtol=1e-10)
        np.testing.assert_allclose(C, model_stiffness_3d(m, a + 180), atol=1e-6 * abs(C).max())


def test_off_axis_ply_lies_between_the_principal_ones():
    m = rule_of_mixtures(*SEED)
    d0, d45, d90 = (plane_matrix(m, a, "plane-stress")[0, 0] for a in (0, 45, 90))
    assert d90 < d45 < d0
    # The thickness direction is the rotation axis: D22 does not depend on the angle.
    d22 = [plane_matrix(m, a, "plane-strain")[1, 1] for a in (0, 30, 60, 90)]
    np.testing.assert_allclose(d22, d22[0], rtol=1e-12)


def test_isotropic_limit():
    E, nu = 70e9, 0.3
    G = E / (2 * (1 + nu))
    m = Orthotropic(E, E, E, G, G, G, nu, nu, nu, 2700.0)
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    for a in (0, 37, 90):
        D = plane_matrix(m, a, "plane-strain")
        np.testing.assert_allclose(D, [[lam + 2 * G, lam, 0], [lam, lam + 2 * G, 0], [0, 0, G]], rtol=1e-10, atol=1)
        D = plane_matrix(m, a, "plane-stress")
        f = E / (1 - nu ** 2)
        np.testing.assert_allclose(D, [[f, f * nu, 0], [f * nu, f, 0], [0, 0, G]], rtol=1e-10, atol=1)


def test_halpin_tsai_lies_between_the_bounds():
    rom = rule_of_mixtures(*SEED)
    ht = halpin_tsai(*SEED)
    Ef, Em = SEED[1], SEED[4]
    voigt = 0.6 * Ef + 0.4 * Em
    assert rom.E2 < ht.E2 < voigt
    assert ht.E1 == pytest.approx(rom.E1)


def test_positive_definiteness_check():
    good = rule_of_mixtures(*SEED)
    assert is_positive_definite(good)
    bad = Orthotropic(**{**good.as_dict(), "nu23": 1.2})
    assert not is_positive_definite(bad)
