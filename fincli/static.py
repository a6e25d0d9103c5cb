"""fin static: the fin clamped at its root, in air, under the loads of a bench test.

    K u = f,    f = f_tip + f_moment + f_pressure + f_gravity     (u = 0 on the supports)
    r = K_full u - f                                               (the supports' reactions)

With `fin.deflection: large` the model solves its large-deflection equations instead (the
strip's total Lagrangian plies, the plate's co-rotational elements), in load steps with
Newton's method (`nonlinear`); the dead loads keep their direction, the pressure and the tip
moment follow the fin.

The model builds f from the case's `static:` loads (`System.static_load`: a tip force and a
tip moment spread over the tip edge, a pressure on the top face, the fin's own weight), solves
(`static_solve`) and reads the result in its own terms (`static_result`: the tip's
displacement and rotation, the root's reaction, the load's work f . u against the strain
energy u^T K u / 2, what `fin static` prints). The 2D strip's loads are per metre of span
(`system`), the plate's in N and N m (`plate.system`).
"""

from __future__ import annotations

from .model import G, StaticResult, System

__all__ = ["G", "StaticResult", "solve"]


def solve(sys_: System, full_K=None, tip_force=(0.0, -10.0), pressure: float = 0.0, gravity: bool = False,
          tip_moment: float = 0.0, status=None) -> StaticResult:
    """The static response of the supported fin `sys_` (assembled without water). full_K: the
    stiffness on every dof, the supported ones included, when the caller has it (the model
    makes it otherwise), for the reactions. With the case's `fin.deflection: large` the model's
    large-deflection solve (load steps and Newton; status(message) hears of each step)."""
    loads = {"tip_force": list(map(float, tip_force)), "tip_moment": float(tip_moment),
             "pressure": float(pressure), "gravity": bool(gravity)}
    if sys_.case.fin.deflection == "large":
        return sys_.static_large(tip_force, pressure, gravity, tip_moment, loads, status)
    f = sys_.static_load(tip_force, pressure, gravity, tip_moment)
    u, r = sys_.static_solve(f, full_K)
    return sys_.static_result(u, r, f, loads)
