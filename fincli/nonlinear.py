"""What the large-deflection models share: load stepping with Newton's method and step cutting.

A model under `fin.deflection: large` gives its residual r(x, lam) = f_int(x) - f_ext(x, lam) on its
free unknowns and the tangent dr/dx (the internal force's, less the stiffness of loads that
follow the fin). `load_steps` takes the load factor lam from 0 to 1:

    predictor   x_{n+1} = x_n + (x_n - x_{n-1}) dlam_{n+1} / dlam_n   (the last increment, scaled;
                the first step's first iteration is the linear solution, on the factors of K)
    corrector   K_t(x) dx = -r(x, lam_{n+1}),  x += dx,  until |r| <= tol |f_ext(lam_{n+1})| (or the
                correction's energy is ENERGY_TOLERANCE of the first's: `newton`)

A step whose iterations do not converge (within `max_iterations`, or stalling) is cut in half (at most `max_cuts` times in a row, and not below MIN_STEP of the load); a step that converged
in a few iterations lets the next grow by half. If the load cannot be reached, `NewtonError` says
where it stopped, and nothing is written. No model lives here: the drivers see only the residual,
the tangent and a linear solver (the strip's and the plate's `nonlinear` modules give them).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .modal import SolverError

TOLERANCE = 1e-8           # |r| <= TOLERANCE |f_ext| ...
ENERGY_TOLERANCE = 1e-12   # ... or |dx . r| <= ENERGY_TOLERANCE of the first correction's
MAX_ITERATIONS = 25
MAX_CUTS = 12              # cuts in a row of one step
MIN_STEP = 1e-6            # a load step below this fraction of the load is a failure
MAX_STEPS = 50             # load steps to begin with, at most (they grow as they converge)
STALL = 10                 # iterations without a tenth off the best residual: the step is cut


class NewtonError(SolverError):
    """A large-deflection solve that did not converge (one line, exit 1)."""


@dataclass
class Problem:
    """residual(x, lam) -> r; factor(x, lam) -> the tangent dr/dx at x factorised, an object with
    solve(b); scale(lam): the size of the load at lam (|f_ext|, the residual's yardstick)."""

    residual: Callable
    factor: Callable
    scale: Callable


@dataclass
class Path:
    """The solution at each accepted load factor, and the iterations each took."""

    lam: list = field(default_factory=list)
    x: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    cuts: int = 0

    @property
    def final(self) -> np.ndarray:
        return self.x[-1]


def newton(problem: Problem, x: np.ndarray, lam: float, tol: float = TOLERANCE,
           max_iterations: int = MAX_ITERATIONS, lu=None) -> tuple[np.ndarray, int, bool]:
    """Newton's iterations at a fixed load factor from x: (x, iterations, converged); lu: the
    tangent at x already factorised (the first iteration's).

    Converged: the residual |r| <= tol |f_ext(lam)|, or the energy of a correction |dx . r| <=
    ENERGY_TOLERANCE of the first one's (Bathe's energy criterion: a correction some 1e-6 of the
    displacement, after which Newton's next is some 1e-12; the residual has a floor of its own,
    some 1e-7 of the load: the plies' nodal forces, thousands of times the load in a thin fin's
    bending, cancel to round-off only).
    Given up: a residual or a correction not finite, STALL iterations without a tenth off the
    best residual so far, or `max_iterations`. (The first residual
    after a predictor may be a million times the load: the membrane forces of a stretch that the
    next iteration takes back.)"""
    scale = max(problem.scale(lam), 1e-300)
    r = problem.residual(x, lam)
    first = None
    best, since = np.inf, 0
    for it in range(max_iterations + 1):
        nr = float(np.linalg.norm(r))
        if not np.isfinite(nr):
            return x, it, False
        best, since = (nr, 0) if nr < 0.9 * best else (best, since + 1)
        if since >= STALL and it > STALL:
            return x, it, False
        if nr <= tol * scale:
            return x, it, True
        if it == max_iterations:
            break
        dx = (lu if it == 0 and lu is not None else problem.factor(x, lam)).solve(-r)
        if not np.all(np.isfinite(dx)):
            return x, it, False
        energy = abs(float(dx @ r))
        first = energy if first is None else first
        x = x + dx
        r = problem.residual(x, lam)
        if it > 0 and energy <= ENERGY_TOLERANCE * first:
            return x, it + 1, True
    return x, max_iterations, False


def load_steps(problem: Problem, x0: np.ndarray, steps: int = 1, tol: float = TOLERANCE,
               max_iterations: int = MAX_ITERATIONS, max_cuts: int = MAX_CUTS, status=None,
               lu=None) -> Path:
    """The load factor from 0 to 1 in `steps` equal steps to begin with (cut and grown as they
    converge); status(message) hears of every accepted step. lu: the tangent at x0 factorised
    (the linear K at no displacement), the first step's first iteration."""
    say = status or (lambda m: None)
    path = Path([0.0], [x0.copy()], [0])
    dlam = 1.0 / min(max(1, steps), MAX_STEPS)
    cuts = 0
    while path.lam[-1] < 1.0 - 1e-12:
        lam = min(1.0, path.lam[-1] + dlam)
        x = path.x[-1]
        if len(path.x) > 1:
            prev = path.lam[-1] - path.lam[-2]
            x = x + (path.x[-1] - path.x[-2]) * ((lam - path.lam[-1]) / prev)
        x, its, ok = newton(problem, x, lam, tol, max_iterations, lu if len(path.x) == 1 else None)
        if not ok:
            cuts += 1
            path.cuts += 1
            if cuts > max_cuts or 0.5 * dlam < MIN_STEP:
                raise NewtonError(f"the large-deflection solve did not converge: Newton's iterations failed at a load "
                                  f"factor of {lam:.4g} after {cuts} step cuts (from {path.lam[-1]:.4g}); the "
                                  "load is beyond what the fin can carry, or try more load steps")
            dlam *= 0.5
            say(f"load {lam:.4g}: no convergence in {its} iterations, the step cut to {dlam:.3g}")
            continue
        cuts = 0
        path.lam.append(lam)
        path.x.append(x)
        path.iterations.append(its)
        say(f"load {lam:.4g}: converged in {its} Newton iterations")
        if its <= 4:
            dlam = min(1.5 * dlam, 1.0)
    return path
