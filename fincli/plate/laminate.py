"""Laminate stiffness and inertia of a ply stack (first-order shear deformation theory).

Each ply k, between y_k and y_(k+1) (measured from the reference plane), has in the plate's
axes the plane-stress stiffness Q_k (sigma_yy = 0) of (eps_xx, eps_zz, gamma_xz) and the
transverse shear stiffness G_k of (gamma_xy, gamma_zy): the inverses of the corresponding
blocks of its compliance turned by the fibre angle about y (`materials.model_stiffness_3d`).

    A = sum Q_k (y_(k+1) - y_k)          B = sum Q_k (y_(k+1)^2 - y_k^2) / 2
    D = sum Q_k (y_(k+1)^3 - y_k^3) / 3  A_s = kappa sum G_k (y_(k+1) - y_k),  kappa = 5/6
    I0, I1, I2 = sum rho_k (y_(k+1)^n - y_k^n) / n,  n = 1, 2, 3

The stress resultants are [N; M] = [A B; B D] [eps0; kappa] and Q = A_s gamma. An unsymmetric
stack (0/90, or any stack about a reference plane it is not symmetric about) has B != 0: its
membrane and bending states are coupled.

The shear correction 5/6 is the homogeneous plate's; for laminates it is an approximation
(Whitney's ply-by-ply factor differs by a few per cent for cross-plies) and the shipped fins
are thin (span / h > 50), where shear moves the first modes by well under one per cent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..materials import Orthotropic, model_stiffness_3d

KAPPA = 5.0 / 6.0
_INPLANE = [0, 2, 4]   # (xx, zz, xz) in Voigt order (xx, yy, zz, yz, xz, xy)
_SHEAR = [5, 3]        # (xy, zy): gamma_xy, gamma_zy


def ply_stiffness(m: Orthotropic, angle_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """(Q 3 x 3, G 2 x 2) of a ply in the plate's axes."""
    S = np.linalg.inv(model_stiffness_3d(m, angle_deg))
    Q = np.linalg.inv(S[np.ix_(_INPLANE, _INPLANE)])
    G = np.linalg.inv(S[np.ix_(_SHEAR, _SHEAR)])
    return 0.5 * (Q + Q.T), 0.5 * (G + G.T)


@dataclass(frozen=True)
class Laminate:
    A: np.ndarray        # 3 x 3 [N/m]
    B: np.ndarray        # 3 x 3 [N]
    D: np.ndarray        # 3 x 3 [N m]
    As: np.ndarray       # 2 x 2 [N/m]
    inertia: np.ndarray  # (I0, I1, I2) [kg/m^2, kg/m, kg]
    volume: np.ndarray = None   # (V0, V1, V2) = int (1, y, y^2) dy over the stack [m, m^2, m^3]

    @property
    def ABD(self) -> np.ndarray:
        return np.block([[self.A, self.B], [self.B, self.D]])

    @property
    def thickness_mass(self) -> float:
        return float(self.inertia[0])


def laminate(plies: list[tuple[Orthotropic, float, float, float]], kappa: float = KAPPA) -> Laminate:
    """plies: (material, angle [deg], y_bottom, y_top) of each ply present, from the
    reference plane."""
    A, B, D = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3))
    As = np.zeros((2, 2))
    inertia, volume = np.zeros(3), np.zeros(3)
    for m, angle, y0, y1 in plies:
        Q, G = ply_stiffness(m, angle)
        A += Q * (y1 - y0)
        B += Q * (y1 ** 2 - y0 ** 2) / 2
        D += Q * (y1 ** 3 - y0 ** 3) / 3
        As += kappa * G * (y1 - y0)
        moments = np.array([y1 - y0, (y1 ** 2 - y0 ** 2) / 2, (y1 ** 3 - y0 ** 3) / 3])
        inertia += m.density * moments
        volume += moments
    return Laminate(A, B, D, As, inertia, volume)


def isotropic(E: float, nu: float, density: float) -> Orthotropic:
    """An isotropic material as `Orthotropic` constants (verification cases)."""
    G = E / (2 * (1 + nu))
    return Orthotropic(E, E, E, G, G, G, nu, nu, nu, density)

