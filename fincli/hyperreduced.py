"""The fin's nonlinear reduced model (`fin swim` with `fin.deflection: large`): a basis that can
bend far, and its internal force evaluated on a few elements.

Basis. The linear swim's Krylov basis V_1 (`swim.krylov_basis`) cannot follow a large bend: a
fin whose tip turns by half a radian shortens along its length by a quadratic function of its
bending, which no combination of bending shapes gives, so the stiff plies' stretch locks the
reduced fin (a static check on a 0.8 m strip under its weight: V_1 gives 9 % of the tip
deflection the full model gives at 10 % of the length). The static modal derivatives of the
leading Ritz vectors phi_i of V_1 (Idelsohn & Cardona 1985),

    K theta_ij = -f_2(phi_i, phi_j),      f_int(u) = K u + f_2(u, u) + (higher terms),

are those shortenings; with them, V = [V_1, theta] K-orthonormal, the same check is within 1e-7 of
the full model from 10 to 36 % of the length. A plate's director turns with the cubes of its
slopes too (tan beta = -w'): for it the third-order static responses of the Ritz vectors
(`cubic_derivatives`) and the rotation fields of its first linear shapes on their own join the
basis (without them the reduced plate locked in shear: 13 % off the full plate at a tenth of
its length; with them 0.6 % there, and 7 % at a quarter, where the full model's own static path
snapshots, too dear to compute in each run, would be needed to go further). f_2 is the internal force's symmetric quadratic
part, f_2(a, b) = [f(a + b) + f(-a - b) - f(a - b) - f(b - a)] / 8 (exact for the total
Lagrangian plies, whose force is a cubic polynomial in u).

Reduced force. On u = V q, Galerkin's f_r(q) = V^T f_int(V q) needs every element at every
iteration; instead it is summed over a few elements with weights (energy-conserving sampling
and weighting, Farhat, Avery, Chapman & Cortial 2014):

    f_r(q) = sum_{e in E} w_e V_e^T f_e(V_e q),   w_e >= 0,

the weights the non-negative least squares fit, greedy, of the sum over all elements on training
states: the quadratic manifold u = sum eta_i phi_i + sum eta_i eta_j theta_ij of the leading Ritz
vectors at tip deflections up to half the fin's length, and the Ritz vectors at a small one (the
linear limit). With w >= 0 the sampled force is that of a strain energy, a sum of the elements'
own: a stable fin stays stable. (Fitting only the nonlinear part f_e - K_e u_e, with the linear
part exact, the first version, lost that: its tangent went indefinite at a tenth of the length
and Newton's steps failed.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

RITZ = 4                   # leading Ritz vectors whose modal derivatives join the basis
ROTATIONS = 8              # a plate's: the rotation fields of its first linear vectors join it on their own
CHECK_ITERATIONS = 30      # the check's iterations on the full model's tangent at the reduced state
FIT_TOLERANCE = 1e-5       # the weights' fit: |G w - b| <= FIT_TOLERANCE |b| on the training states
BATCH = 64                 # elements the greedy adds at a time (at least; half the sample once that is more)
AMPLITUDES = (0.25, 0.5)  # training tip deflections of each Ritz vector, in fin lengths ...
MIXTURES = 3               # ... and random mixtures of them
HOLD = 1e-2                # a Newton iteration of a step that moved the state by less than this ...
CONTRACTION = 0.25         # ... and by less than this times the one before keeps the fin's tangent
ERROR_WARNING = 0.01       # a check (`check`) above this: the reduced fin is outside its range (fin swim warns, the report marks it)


@dataclass
class ReducedNonlinear:
    """The reduced internal force of a large-deflection model on the K-orthonormal basis V (n, m).

    elements (k,) and weights (k,): the sample; dofs (k, nd): their dofs in V's numbering (-1 for a
    supported one); kernel(elements) -> on(ue (k, nd), tangent) -> (f_e, K_e or None): the model's
    element force and tangent on the sample.

    The sums over the sample are taken on the dofs it touches: the elements' weighted shares
    scattered there (S, sparse, a weight a column), then V's rows there, V_u^T (S f_e) and
    V_u^T (S K_e V_e). Neighbouring elements share their nodes, so that is about a third of the
    products of summing V_e^T K_e V_e element by element."""

    V: np.ndarray
    elements: np.ndarray
    weights: np.ndarray
    dofs: np.ndarray
    kernel: object
    linear: int                    # the first `linear` columns of V are the linear basis

    @property
    def size(self) -> int:
        return self.V.shape[1]

    def __post_init__(self):
        self.Ve = _element_rows(self.V, self.dofs)          # (k, nd, m)
        k, nd = self.dofs.shape
        flat = self.dofs.ravel()
        used = np.unique(flat[flat >= 0])
        at = flat >= 0
        self._S = sp.csr_matrix((np.repeat(self.weights, nd)[at], (np.searchsorted(used, flat[at]), np.flatnonzero(at))),
                                shape=(len(used), k * nd))
        self._Vu = np.ascontiguousarray(self.V[used])
        self._local = np.where(self.dofs >= 0, np.searchsorted(used, self.dofs), len(used))   # -1 -> a zero row
        self._on = self.kernel(self.elements)               # the model's kernel on the sample

    def _at(self, q: np.ndarray) -> np.ndarray:
        """The sample's element displacements (k, nd) at q."""
        return np.append(self._Vu @ q, 0.0)[self._local]

    def _summed(self, a: np.ndarray) -> np.ndarray:
        """V_u^T (S a): the sample's weighted element rows a (k nd, ...) summed onto the basis."""
        return self._Vu.T @ (self._S @ a)

    def force(self, q: np.ndarray) -> np.ndarray:
        """f_r(q) (m,)."""
        fe, _ = self._on(self._at(q), False)
        return self._summed(fe.ravel())

    def relax(self, q: np.ndarray, iterations: int = 3, tangent: np.ndarray | None = None) -> np.ndarray:
        """q with its modal-derivative coordinates (the fin's shortening, quadratic in its bending)
        solved for the internal force alone at q's linear ones: `iterations` chord iterations on
        that block, its tangent at q, or the `tangent` (m, m) given, one taken nearby, for as long
        as the iterations contract with it. A time step's predictor, extrapolated, carries the
        membrane forces of a stretch the fin does not make; relaxed, Newton's iterations of the
        step start on the inextensible manifold."""
        k = self.linear
        if self.size == k:
            return q
        q = q.copy()
        Kt = (self.tangent(q)[1] if tangent is None else tangent)[k:, k:]
        last = np.inf
        for _ in range(iterations):
            f = self.force(q)[k:]
            dq = np.linalg.solve(Kt, -f)
            size = np.linalg.norm(dq)
            if tangent is not None and size > 0.5 * last:           # not contracting: the tangent here
                tangent, Kt = None, self.tangent(q)[1][k:, k:]
                dq = np.linalg.solve(Kt, -f)
                size = np.linalg.norm(dq)
            q[k:] += dq
            last = size
            if size <= 1e-3 * (np.linalg.norm(q[k:]) + 1e-300):
                break
        return q

    def tangent(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(f_r(q), df_r/dq (m, m))."""
        fe, Kt = self._on(self._at(q), True)
        k, nd, m = self.Ve.shape
        return self._summed(fe.ravel()), self._summed(np.matmul(Kt, self.Ve).reshape(k * nd, m))


def holds(change: float, last: float) -> bool:
    """Does a step's Newton iteration keep the reduced tangent for the next one? Once the
    iterations contract fast (the last relative change under HOLD and under CONTRACTION times the
    one before), the tangent at the next state differs from this one's by about the change: the
    iterations stay fast, at a force evaluation where the tangent costs several. (Held from the
    first iteration instead, a plate's swim diverged: its stiff stretch makes the tangent turn
    fast until the state is near.)"""
    return change <= HOLD and change <= CONTRACTION * last


def quadratic_force(force, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """f_2(a, b), the symmetric quadratic part of force(u) (free dofs): exact for a cubic force."""
    return (force(a + b) + force(-a - b) - force(a - b) - force(b - a)) / 8.0


def modal_derivatives(force, solve, Phi: np.ndarray, scale: float) -> np.ndarray:
    """theta_ij = -K^-1 f_2(phi_i, phi_j), i <= j, for the columns of Phi each scaled to 1 in its
    largest entry (f_2 taken at `scale` times that, where the force's round-off is small against
    its quadratic part, and scaled back)."""
    P = Phi / np.abs(Phi).max(axis=0) * scale
    out = []
    for i in range(P.shape[1]):
        for j in range(i, P.shape[1]):
            out.append(-solve(quadratic_force(force, P[:, i], P[:, j])) / scale ** 2)
    return np.column_stack(out) if out else np.zeros((Phi.shape[0], 0))


def cubic_derivatives(force, K, solve, Phi: np.ndarray, Theta: np.ndarray, scale: float) -> np.ndarray:
    """The third-order static response of each column phi of Phi (scaled to 1 in its largest
    entry, as `modal_derivatives` took them; Theta's diagonal pairs theta_ii its second order):
    K u_3 = -(2 f_2(phi, theta_ii) + f_3(phi, phi, phi)), f_3(a, a, a) = (f(a) - f(-a)) / 2 - K a (the
    odd part of the force past the linear one, taken at `scale`). A plate's director turns with
    the third power of its slope where its bending is large (tan beta = -w'), which no linear
    shape or modal derivative gives: without these the reduced plate locks in shear (at a tenth of
    the length its tip was 13 % off the full plate's, though the basis held that tip to 4e-4)."""
    P = Phi / np.abs(Phi).max(axis=0)
    r = P.shape[1]
    diag = [i * r - i * (i - 1) // 2 for i in range(r)]            # theta_ii's column among the pairs i <= j
    out = []
    for i in range(r):
        a = P[:, i] * scale
        f3 = 0.5 * (force(a) - force(-a)) - K @ a
        t = Theta[:, diag[i]] * scale ** 2
        out.append(-solve(2 * quadratic_force(force, a, t) + f3) / scale ** 3)
    return np.column_stack(out) if out else np.zeros((Phi.shape[0], 0))


def training_states(Phi: np.ndarray, Theta: np.ndarray, tip_rows: np.ndarray, length: float,
                    mixtures: int = 10, seed: int = 0) -> np.ndarray:
    """States (n, s) on the quadratic manifold, the second-order static response
    u = sum_i eta_i phi_i + sum_i eta_i^2 theta_ii + 2 sum_{i<j} eta_i eta_j theta_ij (the phi
    and the theta of `modal_derivatives`, phi scaled to 1 in its largest entry): each phi alone
    at +-AMPLITUDES fin lengths of tip deflection, and `mixtures` random mixtures."""
    Phi = Phi / np.abs(Phi).max(axis=0)
    tips = np.maximum(np.abs(tip_rows @ Phi).max(axis=0), 1e-300)
    r = Phi.shape[1]
    pairs = [(i, j) for i in range(r) for j in range(i, r)]
    etas = [sign * a * length / tips[i] * np.eye(r)[i] for i in range(r) for a in AMPLITUDES for sign in (1, -1)]
    rng = np.random.default_rng(seed)
    for _ in range(mixtures):
        e = rng.standard_normal(r) / tips
        etas.append(e / np.abs(tip_rows @ (Phi @ e)).max() * rng.uniform(0.1, max(AMPLITUDES)) * length)
    out = []
    for eta in etas:
        u = Phi @ eta
        if Theta.shape[1]:
            u = u + Theta @ np.array([eta[i] * eta[j] * (1 if i == j else 2) for i, j in pairs])
        out.append(u)
    return np.column_stack(out)


def fit_weights(G: np.ndarray, tol: float = FIT_TOLERANCE, batch: int = BATCH):
    """Sparse non-negative w with |G w - b| <= tol |b|, b = G 1 (every element once): the greedy
    non-negative least squares of ECSW (Chapman, Avery, Collins & Farhat 2017), the elements
    whose columns best meet the residual added `batch` at a time and the weights of the sample
    refitted by NNLS (Lawson & Hanson), the elements it gives no weight dropped. Returns
    (elements, weights, the relative residual).

    With more rows than elements, G is first replaced by R of G = Q R: the residual's norm, the
    columns' norms and their scores against it are the same with R (b = G 1 lies in G's range),
    and each NNLS works on fewer rows (a plate: 1426 -> 1200, its fit 3.0 -> 2.3 s)."""
    from scipy.optimize import nnls          # here: scipy.optimize takes 0.15 s to import, and every fin swim imports this module

    if G.shape[0] > G.shape[1]:
        G = np.linalg.qr(G.astype(np.float64), mode="r").astype(G.dtype)
    b = G.sum(axis=1, dtype=np.float64)
    nb = float(np.linalg.norm(b))
    if nb == 0.0:
        return np.zeros(0, int), np.zeros(0), 0.0
    norms = np.linalg.norm(G, axis=0).astype(np.float64)
    norms[norms == 0] = np.inf
    active, w, r = np.zeros(0, int), np.zeros(0), b.copy()
    while np.linalg.norm(r) > tol * nb and len(active) < G.shape[0]:
        score = (G.T @ r.astype(G.dtype)).astype(np.float64) / norms
        score[active] = -np.inf
        new = np.argsort(score)[::-1][:max(batch, len(active) // 2)]     # the batch grows with the sample
        new = new[score[new] > 0]
        if not len(new):
            break
        active = np.concatenate([active, new])
        Ga = G[:, active].astype(np.float64)
        w, _ = nnls(Ga, b, maxiter=50 * len(active))
        keep = w > 0
        active, w = active[keep], w[keep]
        r = b - Ga[:, keep] @ w
    return active, w, float(np.linalg.norm(r) / nb)


def element_projections(large, V: np.ndarray, states: np.ndarray) -> np.ndarray:
    """G (s m, ne): for each state and element, V_e^T f_e(u_e), the element's share of the reduced
    internal force, each state's rows scaled by the largest of its sum."""
    dofs = large.element_dofs
    Ve = _element_rows(V, dofs)
    on = large.kernel(np.arange(len(dofs)))
    blocks = []
    for u in states.T:
        fe = on(_element_values(u, dofs), False)[0]
        g = np.einsum("kdm,kd->mk", Ve, fe)
        blocks.append((g / max(np.abs(g.sum(axis=1)).max(), 1e-300)).astype(np.float32))
    return np.vstack(blocks)


def _element_rows(V: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    """V's rows at each element's dofs (ne, nd, m), zero where a dof is supported (-1)."""
    out = V[np.maximum(dofs, 0)]
    out[dofs < 0] = 0.0
    return out


def _element_values(u: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    out = u[np.maximum(dofs, 0)]
    out[dofs < 0] = 0.0
    return out


def build(large, V1: np.ndarray, K, M, solve, tip_rows: np.ndarray, length: float, ritz: int = RITZ,
          tol: float = FIT_TOLERANCE, status=None) -> tuple[ReducedNonlinear, dict]:
    """The nonlinear reduced model on the linear basis V1 (n, m1), K-orthonormal. large: the
    model's large-deflection object (`force_free(x)`, `tangent_free(x)` on the free dofs, `element_dofs` (ne, nd) in the
    free numbering, `kernel(elements)` -> on(ue, tangent)); K, M the linear stiffness and mass; solve:
    K^-1; tip_rows (2, n) the tip's displacement rows. Returns (the model, what it took)."""
    from . import reduced

    say = status or (lambda m: None)
    n, m1 = V1.shape
    Mr = V1.T @ (M @ V1)
    w2, Y = np.linalg.eigh(0.5 * (Mr + Mr.T))                   # K_r = I: the Ritz vectors of the largest M
    Phi = V1 @ Y[:, np.argsort(w2)[::-1][:min(ritz, m1)]]
    Theta = modal_derivatives(large.force_free, solve, Phi, 1e-2 * length)
    Third = cubic_derivatives(large.force_free, K, solve, Phi, Theta, 1e-2 * length)
    cols, kcols = reduced.Columns(n), reduced.Columns(n)
    cols.add(V1)
    kcols.add(K @ V1)
    extra = [Theta, Third]
    rot = large.rotation_dofs
    if rot.any():                          # the rotations of the leading linear shapes, on their own
        B = V1[:, :ROTATIONS].copy()
        B[~rot] = 0.0
        extra.append(B)
    T, _ = reduced.orthonormalise(np.hstack(extra), cols, kcols, K)
    V = np.hstack([V1, T])
    states = training_states(Phi, Theta, tip_rows, length, MIXTURES)
    G = element_projections(large, V, np.hstack([states, Phi / np.abs(Phi).max(axis=0) * 1e-3 * length]))
    elements, weights, err = fit_weights(G, tol)
    say(f"large deflection: {V.shape[1]} vectors ({m1} linear, {T.shape[1]} modal derivatives), the internal "
        f"force on {len(elements)} of {len(large.element_dofs)} elements (fit {err:.1e})")
    rom = ReducedNonlinear(V, elements, weights, large.element_dofs[elements], large.kernel, m1)
    return rom, {"linear": m1, "derivatives": T.shape[1], "sample": len(elements), "fit": err,
                 "elements": len(large.element_dofs)}


def check(sys_, rom: ReducedNonlinear, q: np.ndarray, tip: tuple, status=None) -> dict:
    """The reduced model's error against the full model's large deflection at the reduced state q
    (the last cycle's largest bend of a swim): the full model under the smooth load g = K V f_r(q),
    the one of the reduced basis's load space whose reduced equilibrium is q (V^T g = f_r(q), as
    V^T K V = I), solved from V q with the tangent there held (one factorisation; Newton and
    load steps should that not converge); its tip against the reduced one, relative to the
    reduced tip's size. (The swim's own loads cannot be used as they
    stand: the lattice's are point forces at its corners, and the water's stiffness, which keeps
    the fin where it is, is not in them: held fixed, their in-plane parts buckle the plate.)"""
    from . import nonlinear as nl
    from .fem import ordering

    large, V = sys_.large(), rom.V
    g = sys_.K @ (V @ rom.force(q))
    x0 = V @ q
    ix, iy = tip
    lu = ordering.LU(large.tangent_free(x0), sys_.order("u"), scaled=True)
    x, first = x0.copy(), None
    for _ in range(CHECK_ITERATIONS):                 # the tangent at V q, held (the solve starts close)
        dx = lu.solve(g - large.force_free(x))
        x += dx
        step = float(np.hypot(dx[ix], dx[iy]))
        first = step if first is None else first
        if step <= 1e-4 * max(np.hypot(x[ix] - x0[ix], x[iy] - x0[iy]), 1e-9 * np.hypot(x0[ix], x0[iy])):
            break
    else:                                              # not converging so: Newton, then load steps
        prob = nl.Problem(lambda x_, lam: large.force_free(x_) - lam * g,
                          lambda x_, lam: ordering.LU(large.tangent_free(x_), sys_.order("u"), scaled=True),
                          lambda lam: lam * float(np.linalg.norm(g)))
        x, _, ok = nl.newton(prob, x0, 1.0)
        if not ok:
            x = nl.load_steps(prob, np.zeros_like(x0), 4, status=status, lu=sys_.factor("K")).final
    err = float(np.hypot(x[ix] - x0[ix], x[iy] - x0[iy]) / max(np.hypot(x0[ix], x0[iy]), 1e-300))
    return {"structure_error_estimate": err, "structure_check_tip": float(np.hypot(x0[ix], x0[iy]))}
