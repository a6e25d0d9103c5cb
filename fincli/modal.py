"""Eigen-solves: the fin in vacuum, in compressible water, and with incompressible added mass.

- vacuum:  K u = omega^2 M u                                   (Arnoldi on K^-1 M)
- water:   [K C; 0 H] X = omega^2 [M 0; -C^T Q] X              (unsymmetric, shift-invert Arnoldi)
- water-incompressible: K u = omega^2 (M + C H^-1 C^T) u      (c0 -> infinity, added mass)
- water with an absorbing pool side: (lambda^2 M_g + lambda C_g + K_g) x = 0  (quadratic,
  companion form, complex modes with damping ratios)

The first three need only the factors of K and H (`System.factor`, made once and shared);
their Krylov spaces are built by `fem.arnoldi`, with ARPACK behind it.
The water blocks differ from the fin's by some 13 decades, so the pressure unknowns and the
water rows are scaled before factorising (p = s q, water rows times r, see `CoupledScaling`);
every eigenpair's normwise backward error is computed, stored and checked.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from .fem import arnoldi
from .fem.ordering import LU
from .model import System

RESIDUAL_LIMIT = 1e-8
TWO_PI = 2 * np.pi


class SolverError(RuntimeError):
    """An eigen-solve or a time integration that did not give a trustworthy answer."""


@dataclass
class ModalResult:
    medium: str
    omega2: np.ndarray               # (k,) rad^2/s^2, ascending
    u: np.ndarray                    # (nu, k) reduced displacement shapes
    p: np.ndarray | None             # (np, k) reduced pressure shapes [Pa], water only
    fin_energy_fraction: np.ndarray  # (k,)
    residual: np.ndarray             # (k,) relative residuals
    timings: dict = field(default_factory=dict)
    damping_ratio: np.ndarray | None = None   # (k,) absorbing pool sides only
    u_imag: np.ndarray | None = None          # imaginary parts of damped mode shapes
    p_imag: np.ndarray | None = None
    applications: int | None = None           # operator applications (back-substitutions)
    mesh_change: np.ndarray | None = None     # (k,) relative change of each frequency on a finer mesh
    mesh_check: dict | None = None            # how: {"refine": factor, "dofs": the finer model's}

    @property
    def frequency(self) -> np.ndarray:
        return np.sqrt(np.maximum(self.omega2, 0.0)) / TWO_PI


def _start_vector(n: int) -> np.ndarray:
    """A fixed start vector, so that two runs give the same digits."""
    return np.random.default_rng(12345).standard_normal(n)


def factorize(A: sp.spmatrix, perm: np.ndarray | None = None) -> LU:
    """Sparse LU of a structurally symmetric A: SuperLU in symmetric mode, in the order
    `perm` (a `System.order`) or, without one, SuperLU's minimum degree on A^T + A."""
    return LU(A, perm)


def _signs(u: np.ndarray) -> np.ndarray:
    """Per column, the sign that makes its largest component positive (a deterministic sign)."""
    sgn = np.sign(u[np.argmax(np.abs(u), axis=0), np.arange(u.shape[1])])
    sgn[sgn == 0] = 1.0
    return sgn


def _fix_sign(u: np.ndarray) -> np.ndarray:
    return u * _signs(u)


def _not_converged(what: str, exc: sla.ArpackNoConvergence, k: int) -> SolverError:
    return SolverError(f"{what} eigen-solve did not converge ({len(exc.eigenvalues)} of {k} eigenvalues); "
                       "hint: ask for fewer modes (modal.modes)")


def _check_modes(sys_: System, k: int) -> None:
    if k > sys_.n_u - 2:
        raise SolverError(f"{k} modes asked for, but the model has only {sys_.n_u} fin dofs")


def _largest(apply, n: int, k: int, what: str) -> tuple[np.ndarray, np.ndarray, int]:
    """The k largest-magnitude eigenpairs of a shift-invert operator: real values and real
    vectors (each column rotated so that its largest entry is real), and the number of
    operator applications. Unrestarted Arnoldi (`fem.arnoldi`), ARPACK when that does not
    converge in its basis. A complex value is an error of the model."""
    v0 = _start_vector(n)
    found = arnoldi.largest(apply, v0, k)
    if found is not None and len(found.values) == k:
        nu, X, count = found.values, found.vectors, found.applications
    else:
        calls = [0]

        def counted(x):
            calls[0] += 1
            return apply(x)

        op = sla.LinearOperator((n, n), matvec=counted, dtype=float)
        try:
            nu, X = sla.eigs(op, k=k, which="LM", v0=v0, tol=1e-12, ncv=min(n - 1, max(2 * k + 4, 20)))
        except sla.ArpackNoConvergence as exc:
            raise _not_converged(what, exc, k) from None
        count = calls[0] + (found.applications if found is not None else 0)
    if np.any(np.abs(nu.imag) > 1e-6 * np.abs(nu.real)):
        bad = 1.0 / nu[np.argmax(np.abs(nu.imag) / np.abs(nu))]
        raise SolverError(f"{what} eigen-solve gave a complex eigenvalue omega^2 = {bad:.6g}: "
                          "the coupled model is not right")
    return nu.real, _phase_aligned(X).real, count


def _phase_aligned(X: np.ndarray) -> np.ndarray:
    """Each column turned in the complex plane so that its largest entry is real and positive."""
    idx = np.argmax(np.abs(X), axis=0)
    return X * np.exp(-1j * np.angle(X[idx, np.arange(X.shape[1])]))


def solve_vacuum(sys_: System, k: int) -> ModalResult:
    """Lowest k modes of K u = omega^2 M u, mass-normalised (u^T M u = 1): the largest
    mu = 1 / omega^2 of K^-1 M."""
    _check_modes(sys_, k)
    t0 = time.perf_counter()
    lu = sys_.factor("K")
    t1 = time.perf_counter()
    M = sys_.M
    mu, u, count = _largest(lambda x: lu.solve(M @ x), sys_.n_u, k, "vacuum")
    omega2 = 1.0 / mu
    order = np.argsort(omega2)
    omega2, u = omega2[order], u[:, order]
    u = u / np.sqrt(np.einsum("ik,ik->k", u, sys_.M @ u))
    u = _fix_sign(u)
    res = backward_error(sys_.K, sys_.M, u, omega2)
    t2 = time.perf_counter()
    _check_residuals("vacuum", res)
    return ModalResult("vacuum", omega2, u, None, np.ones(k), res,
                       {"factorize": t1 - t0, "eigensolve": t2 - t1}, applications=count)


def backward_error(A, B, X: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Normwise backward error of eigenpairs: ||A x - lam B x|| / ((||A|| + |lam| ||B||) ||x||).

    1-norms of the matrices; A or B may instead be a callable X -> product with a `norm`.
    """
    AX = A(X) if callable(A) else A @ X
    BX = B(X) if callable(B) else B @ X
    return np.linalg.norm(AX - BX * lam, axis=0) / (
        (_norm1(A) + np.abs(lam) * _norm1(B)) * np.linalg.norm(X, axis=0))


def _norm1(A) -> float:
    if callable(A):
        return A.norm
    return float(abs(A).sum(axis=0).max())


def _check_residuals(medium: str, res: np.ndarray) -> None:
    bad = np.flatnonzero(~(res < RESIDUAL_LIMIT))
    if len(bad):
        raise SolverError(f"{medium} eigen-solve: mode {bad[0] + 1} has relative residual "
                          f"{res[bad[0]]:.1e} (limit {RESIDUAL_LIMIT:.0e}); try a finer mesh or fewer modes")


@dataclass
class CoupledScaling:
    """p = s q and the water rows multiplied by r, so that the blocks are of one size.

    s |Q| = |M|: the pressure unknowns weigh like the displacements in the mass pencil, so the
    Arnoldi vectors resolve both; r s |H| = |K|: the water rows of the shifted matrix are as
    large as the fin's. (Scaled as they stand, s = r = 1, or balanced on the stiffness side
    only, the water rows of the eigenvectors carry relative errors of 1e-3 to 1e-1.)
    """

    s: float
    r: float

    @classmethod
    def of(cls, sys_: System) -> "CoupledScaling":
        s = abs(sys_.M).max() / abs(sys_.Q).max()
        r = abs(sys_.K).max() / (s * abs(sys_.H).max())
        return cls(s, r)


def coupled_blocks(sys_: System, sc: CoupledScaling):
    """Scaled A = [K, sC; 0, rsH] and B = [M, 0; -rC^T, rsQ] of the coupled pencil."""
    A = sp.bmat([[sys_.K, sc.s * sys_.C], [None, (sc.r * sc.s) * sys_.H]], format="csr")
    B = sp.bmat([[sys_.M, None], [-sc.r * sys_.C.T, (sc.r * sc.s) * sys_.Q]], format="csr")
    return A, B


def coupled_products(sys_: System, sc: CoupledScaling):
    """The products X -> A X and X -> B X of `coupled_blocks`, block by block, with their
    1-norms (`norm`), for residuals without assembling the coupled matrices."""
    K, M, H, Q, C = sys_.K, sys_.M, sys_.H, sys_.Q, sys_.C.tocsr()
    CT = C.T.tocsr()
    nu, s, rs = sys_.n_u, sc.s, sc.r * sc.s

    def A(X):
        return np.concatenate([K @ X[:nu] + s * (C @ X[nu:]), rs * (H @ X[nu:])])

    def B(X):
        return np.concatenate([M @ X[:nu], rs * (Q @ X[nu:]) - sc.r * (CT @ X[:nu])])

    def colsum(a):
        return np.asarray(abs(a).sum(axis=0)).ravel()

    A.norm = float(max(colsum(K).max(), (s * colsum(C) + rs * colsum(H)).max()))
    B.norm = float(max((colsum(M) + sc.r * colsum(CT)).max(), rs * colsum(Q).max()))
    return A, B


def coupled_damping(sys_: System, sc: CoupledScaling, mass: float = 0.0, stiffness: float = 0.0):
    """Scaled C_g = [mass M + stiffness K, 0; 0, rsB] (Rayleigh on the fin, absorbing sides on
    the water), or None when there is no damping at all."""
    fin = mass * sys_.M + stiffness * sys_.K if (mass or stiffness) else None
    water = (sc.r * sc.s) * sys_.B if sys_.B is not None else None
    if fin is None and water is None:
        return None
    return sp.bmat([[fin if fin is not None else sp.csr_matrix((sys_.n_u, sys_.n_u)), None],
                    [None, water if water is not None else sp.csr_matrix((sys_.n_p, sys_.n_p))]],
                   format="csr")


def solve_water(sys_: System, k: int, shift_hz: float = 0.5) -> ModalResult:
    """Lowest k modes of the coupled fin/water pencil by shift-invert Arnoldi.

    OP = (A - sigma B)^-1 B, nu = 1 / (omega^2 - sigma): the modes nearest sigma are the
    lowest. With a free pool side H is regular and sigma = 0, where A is block triangular;
    with every side rigid H is singular (the pressure level), and sigma = -(2 pi shift_hz)^2,
    below every mode, keeps A - sigma B regular at the price of an LU of the coupled matrix;
    the zero-frequency uniform-pressure state of such a closed pool is not reported.
    """
    if not sys_.has_water:
        raise SolverError("the system was assembled without water")
    if sys_.B is not None:
        return solve_water_damped(sys_, k, shift_hz)
    _check_modes(sys_, k)
    t0 = time.perf_counter()
    sc = CoupledScaling.of(sys_)
    nu_, n = sys_.n_u, sys_.n_u + sys_.n_p
    closed = not pressure_fixed(sys_)
    if not closed:
        # sigma = 0: A = [K sC; 0 rsH] is block upper triangular, so OP = A^-1 B needs only the
        # factors of K and H (shared with the other media), not an LU of the coupled matrix.
        sigma = 0.0
        sys_.factor("K"), sys_.factor("H")       # made here, so that the timings say so
        M, Q, CT, s = sys_.M, sys_.Q, sys_.C.T.tocsr(), sc.s

        def apply(x):      # [u; q] -> A^-1 B [u; q], with p = s q
            xu, xq = x[:nu_], x[nu_:]
            u, p = static_response(sys_, M @ xu, s * (Q @ xq) - CT @ xu)
            return np.concatenate([u, p / s])
        A, B = coupled_products(sys_, sc)
    else:
        A, B = coupled_blocks(sys_, sc)
        sigma = -(TWO_PI * shift_hz) ** 2
        lu = factorize(A - sigma * B, sys_.order("coupled"))

        def apply(x):
            return lu.solve(B @ x)
    t1 = time.perf_counter()
    # A closed pool (every side rigid) has a zero-frequency state, a uniform pressure with
    # nothing moving (H p = 0, C p = 0): it is found first and left out of the k modes.
    nu, X, count = _largest(apply, n, k + closed, "water")
    lam = sigma + 1.0 / nu
    if closed:
        static = np.abs(lam) < 1e-6 * abs(sigma)
        keep = np.argsort(np.where(static, np.inf, lam))[:k]
        lam, X = lam[keep], X[:, keep]
    if np.any(lam <= 0):
        raise SolverError(f"water eigen-solve gave a negative eigenvalue omega^2 = {lam.min():.6g}: "
                          "the coupled model is not right")
    order = np.argsort(lam)
    omega2, X = lam[order], X[:, order]
    res = backward_error(A, B, X, omega2)
    u, p = X[:nu_], sc.s * X[nu_:]
    # Normalise: u^T M u + p^T H p / omega^4 = 1 (mass normalisation when p = 0).
    norm = np.einsum("ik,ik->k", u, sys_.M @ u) + np.einsum("ik,ik->k", p, sys_.H @ p) / omega2 ** 2
    u, p = u / np.sqrt(norm), p / np.sqrt(norm)
    sgn = _signs(u)
    u, p = u * sgn, p * sgn
    t2 = time.perf_counter()
    _check_residuals("water", res)
    return ModalResult("water", omega2, u, p, fin_energy_fraction(sys_, u, p), res,
                       {"factorize": t1 - t0, "eigensolve": t2 - t1}, applications=count)


def static_response(sys_: System, fs: np.ndarray, fp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """u, p of [K C; 0 H] [u; p] = [fs; fp], unscaled: block upper triangular, so H p = fp,
    then K u = fs - C p, with the shared factors of H and K."""
    p = sys_.factor("H").solve(fp)
    return sys_.factor("K").solve(fs - sys_.C @ p), p


def pressure_fixed(sys_: System) -> bool:
    """A free pool side (p = 0) makes H regular."""
    return any(v == "free" for v in sys_.case.pool.boundaries.values())


def solve_water_damped(sys_: System, k: int, shift_hz: float = 0.5) -> ModalResult:
    """Lowest k modes with absorbing pool sides: the quadratic eigenproblem
    (lambda^2 M_g + lambda C_g + K_g) x = 0, C_g = [0 0; 0 B], B = int psi psi / (rho0 c0).

    First companion form in z = (x, lambda x): [0 I; -K_g -C_g] z = lambda [I 0; 0 M_g] z,
    shift-invert at the real sigma = -2 pi shift_hz. Applying (L - sigma N)^-1 N needs one LU of
    K_g + sigma C_g + sigma^2 M_g (the size and pattern of the undamped problem):
    a = Q(sigma)^-1 (-M_g y - (C_g + sigma M_g) x), b = x + sigma a.
    Modes: lambda = -zeta w + i w sqrt(1 - zeta^2); omega2 = |lambda|^2 (so `frequency` is the
    undamped natural frequency |lambda| / 2 pi), damping_ratio = -Re(lambda) / |lambda|.
    """
    _check_modes(sys_, k)
    t0 = time.perf_counter()
    sc = CoupledScaling.of(sys_)
    A, B = coupled_blocks(sys_, sc)
    D = coupled_damping(sys_, sc)
    sigma = -TWO_PI * shift_hz
    lu = factorize(A + sigma * D + sigma ** 2 * B, sys_.order("coupled"))
    t1 = time.perf_counter()
    n = A.shape[0]
    CsB = D + sigma * B

    def apply(zin):
        x, y = zin[:n], zin[n:]
        a = lu.solve(-(B @ y) - CsB @ x)
        return np.concatenate([a, x + sigma * a])

    op = sla.LinearOperator((2 * n, 2 * n), matvec=apply, dtype=float)
    want = 2 * k + 2                      # conjugate pairs
    try:
        nu, Z = sla.eigs(op, k=want, which="LM", v0=_start_vector(2 * n), tol=1e-12,
                         ncv=min(2 * n - 1, max(2 * want + 2, 30)))
    except sla.ArpackNoConvergence as exc:
        raise _not_converged("damped water", exc, want) from None
    lam = sigma + 1.0 / nu
    keep = np.flatnonzero(lam.imag >= -1e-9 * np.abs(lam))       # one of each pair
    keep = keep[np.argsort(np.abs(lam[keep]))][:k]
    if len(keep) < k:
        raise SolverError(f"damped water eigen-solve found {len(keep)} of {k} modes; ask for fewer")
    lam, X = lam[keep], Z[:n, keep]
    if np.any(lam.real > 1e-9 * np.abs(lam)):
        raise SolverError("damped water eigen-solve gave a growing mode: the absorbing sides are not right")
    X = _phase_aligned(X)
    AX, BX, DX = A @ X, B @ X, D @ X
    res = np.linalg.norm(AX + DX * lam + BX * lam ** 2, axis=0) / (
        (_norm1(A) + np.abs(lam) * _norm1(D) + np.abs(lam) ** 2 * _norm1(B)) * np.linalg.norm(X, axis=0))
    u, p = X[:sys_.n_u], sc.s * X[sys_.n_u:]
    w2 = np.abs(lam) ** 2
    norm = (np.einsum("ik,ik->k", u.conj(), sys_.M @ u) + np.einsum("ik,ik->k", p.conj(), sys_.H @ p) / w2 ** 2).real
    u, p = u / np.sqrt(norm), p / np.sqrt(norm)
    uKu = np.einsum("ik,ik->k", u.conj(), sys_.K @ u).real
    pQp = np.einsum("ik,ik->k", p.conj(), sys_.Q @ p).real
    t2 = time.perf_counter()
    _check_residuals("water (absorbing sides)", res)
    return ModalResult("water", w2, u.real, p.real, uKu / (uKu + pQp), res,
                       {"factorize": t1 - t0, "eigensolve": t2 - t1},
                       damping_ratio=-lam.real / np.abs(lam), u_imag=u.imag, p_imag=p.imag)


def energies(sys_: System, u: np.ndarray, p: np.ndarray) -> dict:
    """Per mode: the fin's strain energy u^T K u, the water's compression energy p^T Q p,
    and the kinetic terms u^T M u and p^T H p (all without the factor 1/2)."""
    return {
        "fin_strain": np.einsum("ik,ik->k", u, sys_.K @ u),
        "water_compression": np.einsum("ik,ik->k", p, sys_.Q @ p),
        "fin_kinetic": np.einsum("ik,ik->k", u, sys_.M @ u),
        "water_kinetic": np.einsum("ik,ik->k", p, sys_.H @ p),
    }


def fin_energy_fraction(sys_: System, u: np.ndarray, p: np.ndarray) -> np.ndarray:
    """u^T K u / (u^T K u + p^T Q p): above 0.5 a fin mode, below a pool mode."""
    e = energies(sys_, u, p)
    return e["fin_strain"] / (e["fin_strain"] + e["water_compression"])


def solve_incompressible(sys_: System, k: int) -> ModalResult:
    """Lowest k modes of K u = omega^2 (M + C H^-1 C^T) u (added mass, c0 -> infinity).

    Solved as (M + C H^-1 C^T) u = mu K u for the largest mu = 1/omega^2, with H and K
    factorised once; the added-mass matrix is applied, never formed. The pressure of a mode is
    p = omega^2 H^-1 C^T u.
    """
    if not sys_.has_water:
        raise SolverError("the system was assembled without water")
    if not pressure_fixed(sys_):
        raise SolverError("water-incompressible needs a free pool side (p = 0) to fix the pressure level")
    _check_modes(sys_, k)
    t0 = time.perf_counter()
    luK, luH = sys_.factor("K"), sys_.factor("H")
    t1 = time.perf_counter()
    C, CT, M = sys_.C, sys_.C.T.tocsr(), sys_.M
    n = sys_.n_u
    madd = sla.LinearOperator((n, n), matvec=lambda x: M @ x + C @ luH.solve(CT @ x), dtype=float)
    mu, u, count = _largest(lambda x: luK.solve(madd @ x), n, k, "added-mass")
    omega2 = 1.0 / mu
    order = np.argsort(omega2)
    omega2, u = omega2[order], u[:, order]
    Mu = np.column_stack([madd @ u[:, j] for j in range(k)])
    u = u / np.sqrt(np.einsum("ik,ik->k", u, Mu))
    u = _fix_sign(u)
    p = np.column_stack([omega2[j] * luH.solve(CT @ u[:, j]) for j in range(k)])
    # ||M + C H^-1 C^T||_1 bounded by ||M||_1 + ||C||_1 ||H^-1 C^T||_1 (columns of p / omega^2).
    apply_madd = lambda X: np.column_stack([madd @ X[:, j] for j in range(X.shape[1])])  # noqa: E731
    apply_madd.norm = _norm1(M) + _norm1(C) * float(np.abs(p / omega2).sum(axis=0).max())
    res = backward_error(sys_.K, apply_madd, u, omega2)
    t2 = time.perf_counter()
    _check_residuals("water-incompressible", res)
    return ModalResult("water-incompressible", omega2, u, p, np.ones(k), res,
                       {"factorize": t1 - t0, "eigensolve": t2 - t1}, applications=count)


def mesh_change(base: ModalResult, fine: ModalResult) -> np.ndarray:
    """The relative change f_fine / f_base - 1 of each of base's frequencies, each mode matched
    to fine's mode of the same kind (fin or pool, by the energy share) and rank; NaN where fine
    has no such mode."""
    out = np.full(len(base.omega2), np.nan)
    kb, kf = base.fin_energy_fraction > 0.5, fine.fin_energy_fraction > 0.5
    for kind in (True, False):
        ib, jf = np.flatnonzero(kb == kind), np.flatnonzero(kf == kind)
        n = min(len(ib), len(jf))
        out[ib[:n]] = fine.frequency[jf[:n]] / base.frequency[ib[:n]] - 1.0
    return out


PAIRING_ORDER = ("vacuum", "water-incompressible", "water")
MIN_MAC = 0.5   # two shapes with a smaller modal assurance criterion are not the same mode


def pair_modes(results: dict) -> list:
    """The rows of a table of several media's modes, the same mode on a row: each medium's fin
    modes (fin energy share > 0.5) matched to the first medium's (in PAIRING_ORDER) by their
    displacement shapes (the assignment of largest total MAC, a pair kept when its MAC exceeds
    MIN_MAC), then the fin modes left unmatched, then the pool modes. Each row is (kind, {medium:
    index}), kind "fin" or "pool"."""
    from scipy.optimize import linear_sum_assignment

    media = list(results)
    fin = {m: list(np.flatnonzero(r.fin_energy_fraction > 0.5)) for m, r in results.items()}
    ref = next(m for m in PAIRING_ORDER + tuple(media) if m in results)
    rows = [("fin", {ref: i}) for i in fin[ref]]
    left = []
    for m in media:
        if m == ref:
            continue
        a, b = results[ref].u[:, fin[ref]], results[m].u[:, fin[m]]
        mac = (a.T @ b) ** 2 / np.outer(np.einsum("ij,ij->j", a, a), np.einsum("ij,ij->j", b, b))
        ia, ib = linear_sum_assignment(-mac)
        taken = set()
        for i, j in zip(ia, ib):
            if mac[i, j] > MIN_MAC:
                rows[i][1][m] = fin[m][j]
                taken.add(fin[m][j])
        left += [(results[m].frequency[j], m, j) for j in fin[m] if j not in taken]
    rows += [("fin", {m: j}) for _, m, j in sorted(left)]
    for m, r in results.items():
        rows += [("pool", {m: j}) for j in np.flatnonzero(r.fin_energy_fraction <= 0.5)]
    return rows


SOLVERS = {"vacuum": solve_vacuum, "water": solve_water, "water-incompressible": solve_incompressible}


def solve(sys_: System, medium: str, k: int) -> ModalResult:
    return SOLVERS[medium](sys_, k)
