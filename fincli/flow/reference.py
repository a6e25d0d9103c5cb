"""Values from linear unsteady thin-airfoil theory that the stream's solvers are checked against.

A flat plate of chord c = 2b in a stream U, heaving h(t) (upward) and pitching alpha(t) (nose up)
about a pivot x_p = a b from mid-chord (a = -1: the leading edge), with small amplitudes and the
wake planar and convected at U. With phasors X(t) = Re(X e^(i omega t)), k = omega b / U and
Theodorsen's C(k) = H1(k) / (H1(k) + i H0(k)) (Hankel functions of the second kind):

    Q = U alpha - h' + b (1/2 - a) alpha'                      (the 3/4-chord downwash)
    L = pi rho b^2 (-h'' + U alpha' - a b alpha'') + 2 pi rho U b C(k) Q              (up)
    M = pi rho b^2 (-a b h'' - U b (1/2 - a) alpha' - b^2 (1/8 + a^2) alpha'')
        + 2 pi rho U b^2 (a + 1/2) C(k) Q                     (nose up, about the pivot)

(Theodorsen 1935; with his h positive downward, h -> -h.) The leading-edge singularity of the
bound vorticity, gamma ~ 2 U A0 sqrt(c / s) at a distance s from the edge, has

    A0 = C(k) Q / U - b alpha' / (2 U)

(the quasi-steady A0 = alpha - h'/U - a b alpha'/U, corrected by the wake's share -(1 - C) Q/U;
derived here from the wake integrals that give C(k)), and draws the suction S = pi rho c U^2 A0^2
forward along the chord. Garrick (1936): thrust T = S - L alpha, and the power the plate gives
the water P = -(L h' + M alpha'); their cycle means follow from mean(X Y) = Re(X Y*) / 2. Pure
heave: mean T = pi rho b omega^2 h0^2 (F^2 + G^2), efficiency (F^2 + G^2) / F.

Wagner's indicial lift (a sudden start to an angle alpha, s = U t / b semichords travelled):
L = 2 pi rho U^2 b alpha phi(s) (plus the start's impulse at s = 0), phi(s) = 1 + (2 / pi)
int_0^inf G(k) / k cos(k s) dk. A plate's added mass in heave: rho pi c^2 / 4 per metre of span.
"""

from __future__ import annotations

import numpy as np
import scipy.special as ss


def theodorsen(k):
    """C(k) = F + i G."""
    k = np.asarray(k, float)
    h1, h0 = ss.hankel2(1, k), ss.hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def harmonic(omega: float, U: float, c: float, rho: float, h: complex = 0.0, alpha: complex = 0.0,
             a: float = 0.0) -> dict:
    """Phasors of lift L, moment M (about the pivot), A0 and their cycle means: thrust, power,
    suction, efficiency, for heave h and pitch alpha phasors (h up, alpha nose up) about the
    pivot a semichords aft of mid-chord."""
    b = 0.5 * c
    k = omega * b / U
    C = complex(theodorsen(k))
    iw = 1j * omega
    hd, hdd, ad, add = iw * h, iw * iw * h, iw * alpha, iw * iw * alpha
    Q = U * alpha - hd + b * (0.5 - a) * ad
    L = np.pi * rho * b ** 2 * (-hdd + U * ad - a * b * add) + 2 * np.pi * rho * U * b * C * Q
    M = (np.pi * rho * b ** 2 * (-a * b * hdd - U * b * (0.5 - a) * ad - b ** 2 * (1 / 8 + a ** 2) * add)
         + 2 * np.pi * rho * U * b ** 2 * (a + 0.5) * C * Q)
    A0 = C * Q / U - b * ad / (2 * U)

    def mean(x, y):
        return 0.5 * (x * np.conj(y)).real

    suction = np.pi * rho * c * U ** 2 * mean(A0, A0)
    thrust = suction - mean(L, alpha)
    power = -(mean(L, hd) + mean(M, ad))
    return {"k": k, "C": C, "lift": L, "moment": M, "A0": A0, "suction": suction, "thrust": thrust,
            "power": power, "efficiency": thrust * U / power}


def wagner(s):
    """Wagner's function phi(s), s = U t / b: the circulatory lift's share of its final value
    after a sudden start, from Theodorsen's F(k): phi(s) = (2 / pi) int_0^inf F(k) / k sin(k s)
    dk = 1 + (2 / pi) int_0^inf (F(k) - 1) / k sin(k s) dk (a Fourier integral, QAWF)."""
    import scipy.integrate as si            # here: 0.17 s to import, and every fin swim imports this module

    def f(k):
        k = max(k, 1e-12)
        return (theodorsen(k).real - 1.0) / k

    out = []
    for sv in np.atleast_1d(np.asarray(s, float)):
        if sv <= 0:
            out.append(0.5)
            continue
        out.append(1.0 + 2.0 / np.pi * si.quad(f, 0.0, np.inf, weight="sin", wvar=sv, limlst=200)[0])
    return np.array(out)


def added_mass_heave(c: float, rho: float) -> float:
    """rho pi c^2 / 4 [kg per metre of span]: a flat plate's added mass in heave."""
    return rho * np.pi * c ** 2 / 4


def ittc_friction(U: float, c: float, nu: float) -> float:
    """C_f = 0.075 / (log10 Re - 2)^2, Re = U c / nu (ITTC 1957)."""
    return 0.075 / (np.log10(U * c / nu) - 2.0) ** 2
