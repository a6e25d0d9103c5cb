"""Ply constants: micromechanics, 3D transversely isotropic stiffness, rotation, plane reduction.

Material axes: 1 along the fibre, 2 and 3 across it. Model axes: x along the fin, y through
its thickness, z spanwise (out of the model plane). The fibre lies in the fin's mean plane
(x-z) at angle theta from x, so the material frame is the model frame turned by theta about
the thickness axis y. Voigt order throughout: (xx, yy, zz, yz, xz, xy), engineering shears.
"""

from __future__ import annotations

from dataclasses import dataclass, asdict

import numpy as np


@dataclass(frozen=True)
class Orthotropic:
    """Engineering constants of an orthotropic ply in its material axes (SI units)."""

    E1: float
    E2: float
    E3: float
    G12: float
    G13: float
    G23: float
    nu12: float
    nu13: float
    nu23: float
    density: float

    def as_dict(self) -> dict:
        return asdict(self)


def rule_of_mixtures(Vf, Ef, nuf, rhof, Em, num, rhom) -> Orthotropic:
    """Voigt/Reuss bounds for a unidirectional ply (docs/reference.md).

    E1 = Vf Ef + Vm Em, E2 = E3 = 1 / (Vf/Ef + Vm/Em), nu12 = nu13 = Vf nuf + Vm num,
    G12 = G13 = 1 / (Vf/Gf + Vm/Gm), nu23 = nu12, G23 = E2 / (2 (1 + nu23)).
    """
    Vm = 1.0 - Vf
    Gf, Gm = Ef / (2 * (1 + nuf)), Em / (2 * (1 + num))
    E1 = Vf * Ef + Vm * Em
    E2 = 1.0 / (Vf / Ef + Vm / Em)
    nu12 = Vf * nuf + Vm * num
    G12 = 1.0 / (Vf / Gf + Vm / Gm)
    nu23 = nu12
    G23 = E2 / (2 * (1 + nu23))
    return Orthotropic(E1, E2, E2, G12, G12, G23, nu12, nu12, nu23, Vf * rhof + Vm * rhom)


def halpin_tsai(Vf, Ef, nuf, rhof, Em, num, rhom, xi_E=2.0, xi_G=1.0) -> Orthotropic:
    """Halpin–Tsai estimates: M/Mm = (1 + xi eta Vf) / (1 - eta Vf), eta = (Mf/Mm - 1)/(Mf/Mm + xi).

    xi = 2 for E2 and xi = 1 for G12 (circular fibres, square array); E1 and nu12 by the rule of
    mixtures; nu23 = nu12 and G23 = E2 / (2 (1 + nu23)) as for the rule of mixtures.
    """
    Vm = 1.0 - Vf
    Gf, Gm = Ef / (2 * (1 + nuf)), Em / (2 * (1 + num))

    def ht(Mf, Mm, xi):
        eta = (Mf / Mm - 1.0) / (Mf / Mm + xi)
        return Mm * (1 + xi * eta * Vf) / (1 - eta * Vf)

    E1 = Vf * Ef + Vm * Em
    E2 = ht(Ef, Em, xi_E)
    nu12 = Vf * nuf + Vm * num
    G12 = ht(Gf, Gm, xi_G)
    nu23 = nu12
    G23 = E2 / (2 * (1 + nu23))
    return Orthotropic(E1, E2, E2, G12, G12, G23, nu12, nu12, nu23, Vf * rhof + Vm * rhom)


RULES = {"mixtures": rule_of_mixtures, "halpin-tsai": halpin_tsai}


def compliance_3d(m: Orthotropic) -> np.ndarray:
    """6x6 compliance S in material axes, Voigt order (11, 22, 33, 23, 13, 12)."""
    S = np.zeros((6, 6))
    S[0, 0], S[1, 1], S[2, 2] = 1 / m.E1, 1 / m.E2, 1 / m.E3
    S[0, 1] = S[1, 0] = -m.nu12 / m.E1
    S[0, 2] = S[2, 0] = -m.nu13 / m.E1
    S[1, 2] = S[2, 1] = -m.nu23 / m.E2
    S[3, 3], S[4, 4], S[5, 5] = 1 / m.G23, 1 / m.G13, 1 / m.G12
    return S


def stiffness_3d(m: Orthotropic) -> np.ndarray:
    """6x6 stiffness C = S^-1 in material axes."""
    return np.linalg.inv(compliance_3d(m))


def is_positive_definite(m: Orthotropic) -> bool:
    """True when the ply's strain energy is positive for every strain (a physical material)."""
    S = compliance_3d(m)
    if not np.all(np.isfinite(S)):
        return False
    return bool(np.all(np.linalg.eigvalsh(S) > 0))


def _voigt_rotation(R: np.ndarray) -> np.ndarray:
    """Bond matrix T with sigma' = T sigma for a rotation R of the axes (x' = R x)."""
    idx = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
    T = np.zeros((6, 6))
    for a, (i, j) in enumerate(idx):
        for b, (k, l) in enumerate(idx):
            if k == l:
                T[a, b] = R[i, k] * R[j, l]
            else:
                T[a, b] = R[i, k] * R[j, l] + R[i, l] * R[j, k]
    return T


def model_stiffness_3d(m: Orthotropic, angle_deg: float) -> np.ndarray:
    """Stiffness in model axes (x along fin, y thickness, z span) for a fibre at angle_deg from x.

    Material axis 1 is the fibre (in the x-z plane), axis 2 the in-plane transverse direction
    (the span for theta = 0), axis 3 the thickness y. The map from model to material axes is
    a rotation by theta about y, applied to a 3D stiffness written in (1, 3, 2) order.
    """
    C = stiffness_3d(m)
    t = np.radians(angle_deg)
    c, s = np.cos(t), np.sin(t)
    # Rows: material axes (1, 2, 3) expressed in model axes (x, y, z).
    Q = np.array([[c, 0.0, s],      # fibre: in the x-z plane
                  [-s, 0.0, c],     # in-plane transverse
                  [0.0, 1.0, 0.0]])  # thickness
    # Stress transforms as sigma_mat = T sigma_model with T built from Q (x_mat = Q x_model);
    # strains (engineering) as eps_mat = T^-T eps_model. Hence C_model = T^-1 C T^-T.
    T = _voigt_rotation(Q)
    Tinv = np.linalg.inv(T)
    return Tinv @ C @ Tinv.T


_PLANE = [0, 1, 5]  # (xx, yy, xy) in Voigt order


def plane_matrix(m: Orthotropic, angle_deg: float, section: str) -> np.ndarray:
    """3x3 D for (eps_xx, eps_yy, gamma_xy) in the model plane.

    plane-strain: the (xx, yy, xy) block of the rotated stiffness (eps_zz = gamma_xz = gamma_yz = 0).
    plane-stress: the inverse of the (xx, yy, xy) block of the rotated compliance
    (sigma_zz = tau_xz = tau_yz = 0).
    """
    C = model_stiffness_3d(m, angle_deg)
    if section == "plane-strain":
        D = C[np.ix_(_PLANE, _PLANE)]
    elif section == "plane-stress":
        D = np.linalg.inv(np.linalg.inv(C)[np.ix_(_PLANE, _PLANE)])
    else:
        raise ValueError(f"section must be 'plane-strain' or 'plane-stress', not {section!r}")
    return 0.5 * (D + D.T)
