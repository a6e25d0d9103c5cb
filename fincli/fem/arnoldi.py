"""The largest-magnitude eigenvalues of an operator by unrestarted Arnoldi.

fincli's operators are shift-inverts, (A - sigma B)^-1 B: the wanted eigenvalues are the
largest and well separated, the rest cluster at zero, so a Krylov space of little more than
twice the number of wanted modes holds them to round-off. ARPACK's implicitly restarted
Arnoldi fills a basis of `ncv` vectors and restarts once before it looks (21 applications
for 8 modes); this one tests convergence after every step from the Arnoldi relation and
stops as soon as every wanted Ritz pair is converged (19 for the same modes at tol 1e-10).

An application is a back-substitution with sparse factors. A block of b vectors costs less
than b single ones (SuperLU: four vectors in 1.9 times the time of one), but a block Krylov
space needs more vectors for the same accuracy, and on fincli's problems the two cancel
(8 wet modes: 19 single applications or 10 blocks of 4, in the same time), so the space is
built one vector at a time.

A basis that grows to `max_dim` without convergence returns None: the caller falls back to
ARPACK, which restarts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la


@dataclass
class ArnoldiResult:
    values: np.ndarray      # (k,) Ritz values, largest magnitude first
    vectors: np.ndarray     # (n, k) Ritz vectors (unit 2-norm)
    applications: int       # operator applications
    residual: np.ndarray    # (k,) ||op x - theta x|| / |theta| from the Arnoldi relation


def largest(apply, v0: np.ndarray, k: int, tol: float = 1e-10, max_dim: int | None = None) -> ArnoldiResult | None:
    """The k eigenvalues of largest magnitude of the linear map `apply`, (n,) -> (n,).

    tol bounds each Ritz pair's relative residual ||op x - theta x|| / |theta|, read off the
    Arnoldi relation op V_m = V_m H_m + beta v_m+1 e_m^T as beta |e_m^T y| / |theta|.
    Classical Gram-Schmidt with one full reorthogonalisation (CGS2) keeps the basis
    orthonormal to round-off, so that relation holds to round-off too; the callers check each
    eigenpair's backward error on the original problem.
    """
    n = len(v0)
    m_max = min(n - 1, max_dim or max(3 * k + 10, 40))
    V = np.empty((m_max + 1, n))             # basis vectors as rows
    Hm = np.zeros((m_max + 1, m_max))
    V[0] = v0 / np.linalg.norm(v0)
    for j in range(m_max):
        w = apply(V[j])
        h = V[: j + 1] @ w
        w = w - h @ V[: j + 1]
        h2 = V[: j + 1] @ w
        w -= h2 @ V[: j + 1]
        Hm[: j + 1, j] = h + h2
        beta = float(np.linalg.norm(w))
        Hm[j + 1, j] = beta
        m = j + 1
        if m > k or beta == 0.0:
            theta, Y = la.eig(Hm[:m, :m])
            order = np.argsort(-np.abs(theta))[:k]
            theta, Y = theta[order], Y[:, order]
            Y = Y / np.linalg.norm(Y, axis=0)
            res = beta * np.abs(Y[-1]) / np.abs(theta)
            if beta == 0.0 or np.all(res < tol):
                return ArnoldiResult(theta, _combine(Y, V[:m]).T, m, res)
        if beta == 0.0:
            return None
        V[m] = w / beta
    return None


def _combine(Y: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Y^T V for complex Y and real V, as two real products (no complex copy of V)."""
    if not np.any(Y.imag):
        return Y.real.T @ V
    return (Y.real.T @ V) + 1j * (Y.imag.T @ V)
