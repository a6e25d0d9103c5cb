"""Designs, their metrics and the constraints on them.

- Designs: every combination of the varied keys' values (grid), or `samples` draws, each key
  uniform over its range or its choices (random), or a scrambled Sobol sequence (sobol,
  scipy.stats.qmc), reproducible from `seed`.
- Metrics, from a design's result file (the same numbers `fin modal` and `fin dynamic` give):
  f1_vacuum, f1_water (the first fin mode, fin energy share above 0.5) [Hz]; thrust_mean,
  lift_rms [N/m], moment_rms [N m/m] over the last complete cycle of the motion (over the whole
  run when no cycle completes: the `window` column says which); tip_peak, the largest tip
  deflection of the run [m]; mass, sum of rho t l over the plies [kg per metre of span].
- Constraints: 'a <= b' or 'a >= b' over the metrics, fin_length [m] and kick_frequency
  [Hz], with + - * / ** and numbers; as optuna wants them, a value that is <= 0 when met
  ('a <= b' gives a - b).
"""

from __future__ import annotations

import ast
import itertools
import math
import operator
from dataclasses import dataclass

import numpy as np

from ..dynamic import cycle_window

# name -> (units, analysis that gives it, description)
METRICS = {
    "f1_vacuum": ("Hz", "modal", "first natural frequency in vacuum"),
    "f1_water": ("Hz", "modal", "first fin mode in water (fin energy share > 0.5)"),
    "f1_water_mesh_change": ("1", "modal", "relative change of f1_water on the mesh check's finer mesh "
                                           "(mesh_check.enabled)"),
    "thrust_mean": ("N/m", "dynamic", "mean thrust over the last complete cycle"),
    "lift_rms": ("N/m", "dynamic", "RMS lift over the last complete cycle"),
    "moment_rms": ("N m/m", "dynamic", "RMS moment about the ankle over the last complete cycle"),
    "tip_peak": ("m", "dynamic", "largest tip deflection of the run"),
    "swim_thrust": ("N/m", "swim", "fin swim: mean thrust over the last cycle (the leading-edge suction included)"),
    "swim_net_thrust": ("N/m", "swim", "fin swim: mean thrust less the skin friction"),
    "swim_power": ("W/m", "swim", "fin swim: mean power the fin gives the water (the ankle's)"),
    "swim_efficiency": ("1", "swim", "fin swim: mean thrust x speed / mean power where both are positive, else NaN (a drag, or power from the water)"),
    "strouhal": ("1", "swim", "fin swim: kick frequency x the tip's peak-to-peak excursion / speed"),
    "swim_tip_peak": ("m", "swim", "fin swim: the tip's largest elastic deflection over the last cycle"),
    "speed": ("m/s", "swim", "fin swim self-propelled: the cruising speed, where the fin's net thrust = the body's drag"),
    "cost_of_transport": ("J/m", "swim", "fin swim self-propelled: the ankle's mean power (the whole fin's) / speed"),
    "distance_per_kick": ("m", "swim", "fin swim self-propelled: speed / kick frequency"),
    "lift_coefficient": ("1", "swim", "fin swim glide (kick frequency 0): C_L"),
    "induced_drag_coefficient": ("1", "swim", "fin swim glide: C_Di in the Trefftz plane"),
    "span_efficiency": ("1", "swim", "fin swim glide: C_L^2 / (pi AR C_Di)"),
    "mass": ("kg/m or kg", None, "fin mass: per metre of span (2D); the plate's, over its meshed ply regions (3D)"),
    "planform_area": ("m^2", None, "3D: the planform's area"),
    "span": ("m", None, "3D: the planform's width across the stream"),
    "aspect_ratio": ("1", None, "3D: span^2 / planform area"),
}
CONSTRAINT_NAMES = {"fin_length": "m", "kick_frequency": "Hz"}


# ----------------------------------------------------------------------------- designs

def sample(vary: dict, sampling: str, samples: int | None, seed: int) -> list[dict]:
    """The designs: a list of {key path: value} (vary: path -> spec.Values)."""
    keys = list(vary)
    if sampling == "grid":
        return [dict(zip(keys, combo)) for combo in itertools.product(*(vary[k].grid() for k in keys))]
    if sampling == "random":
        rng = np.random.default_rng(seed)
        u = rng.random((samples, len(keys)))
    else:
        from scipy.stats import qmc

        eng = qmc.Sobol(d=len(keys), scramble=True, seed=seed)
        m = int(math.ceil(math.log2(max(samples, 1))))
        u = eng.random_base2(m)[:samples]          # a power-of-two prefix keeps the balance
    out = []
    for row in u:
        d = {}
        for k, x in zip(keys, row):
            v = vary[k]
            if v.choices is not None:
                d[k] = v.choices[min(int(x * len(v.choices)), len(v.choices) - 1)]
            else:
                d[k] = float(v.lo + x * (v.hi - v.lo))
        out.append(d)
    return out


def design_ids(n: int, start: int = 1) -> list[str]:
    width = max(4, len(str(start + n - 1)))
    return [f"d{i:0{width}d}" for i in range(start, start + n)]


# ----------------------------------------------------------------------------- metrics

def mass(case) -> float:
    """sum of rho t l over the plies [kg per metre of span] (2D)."""
    return float(sum(case.materials[p.material].density * p.thickness * p.length for p in case.fin.layers))


def plate_mass(f, case) -> float:
    """A plate's mass [kg] from a result file's /mesh: each quadrilateral's area (x, z) times the
    sum of rho t of the plies of its region."""
    m = f["mesh"]
    nodes = m["fin_nodes"][()]
    xz = nodes[:, [0, 2]] if nodes.shape[1] == 3 else nodes
    P = xz[m["fin_elements"][()]]                                     # (ne, 4, 2)
    area = 0.5 * np.abs(np.sum(P[:, :, 0] * np.roll(P[:, :, 1], -1, axis=1)
                               - np.roll(P[:, :, 0], -1, axis=1) * P[:, :, 1], axis=1))
    plies = case.fin.layers
    rho_t = np.array([sum(case.materials[plies[int(k) - 1].material].density * plies[int(k) - 1].thickness
                          for k in str(r).split(",")) for r in m.attrs["regions"]])
    return float(np.sum(area * rho_t[m["fin_element_region"][()]]))


def planform_metrics(case) -> dict:
    pf = case.fin.planform
    if pf is None:
        return {}
    span = float(np.ptp([z for _, z in pf.outline]))
    return {"planform_area": pf.area, "span": span, "aspect_ratio": span ** 2 / pf.area}


def metrics_of(result_path, case) -> dict:
    """The metrics of a design from its result file (and its case, for the mass)."""
    from ..results import open_result

    out = {"mass": mass(case), **planform_metrics(case)}
    with open_result(result_path) as f:
        if "mesh" in f and "fin_element_region" in f["mesh"]:
            out["mass"] = plate_mass(f, case)
        if "modal" in f:
            m = f["modal"]
            if "vacuum" in m:
                out["f1_vacuum"] = float(m["vacuum/frequency"][0])
            if "water" in m:
                fr, share = m["water/frequency"][()], m["water/fin_energy_fraction"][()]
                fin = fr[share > 0.5]
                out["f1_water"] = float(fin[0]) if len(fin) else math.nan
                if "mesh_change" in m["water"] and len(fin):
                    out["f1_water_mesh_change"] = float(m["water/mesh_change"][()][share > 0.5][0])
        if "dynamic" in f:
            g = f["dynamic"]
            t = g["time"][()]
            freq = case.dynamic.kinematics.frequency
            n = int(g.attrs.get("cycles", 0))
            if n and freq > 0:
                sel = cycle_window(t, n - 1, 1.0 / freq)
                out["window"] = "last cycle"
            else:
                sel = np.ones(len(t), bool)
                out["window"] = "whole run"
            out["thrust_mean"] = float(g["thrust"][()][sel].mean())
            out["lift_rms"] = float(np.sqrt(np.mean(g["lift"][()][sel] ** 2)))
            out["moment_rms"] = float(np.sqrt(np.mean(g["moment"][()][sel] ** 2)))
            out["tip_peak"] = float(np.abs(g["tip_displacement"][()][:, 1]).max())
        if "swim" in f:
            a = f["swim"].attrs
            out.update(swim_thrust=float(a["mean_thrust"]), swim_net_thrust=float(a["net_thrust"]),
                       swim_power=float(a.get("mean_power_per_metre", a["mean_power"])),
                       swim_efficiency=float(a["efficiency"]),
                       strouhal=float(a["strouhal"]), swim_tip_peak=float(a["tip_peak"]))
            if a.get("self_propelled", False):
                out.update(speed=float(a["speed"]), cost_of_transport=float(a["cost_of_transport"]),
                           distance_per_kick=float(a["distance_per_kick"]))
            out["_regime"] = str(a.get("regime", "propulsion"))
            if out["_regime"] == "glide":
                out.update({k: float(a[k]) for k in ("lift_coefficient", "induced_drag_coefficient", "span_efficiency")
                            if k in a})
    out["flags"] = range_flags(out, case)
    out.pop("_regime", None)
    return out


def range_flags(metrics: dict, case) -> str:
    """What puts a design beyond the model's range ("" when nothing does): the pool's tip beyond
    LARGE_DEFLECTION of the length (the linear pool model), the swim's beyond SMALL_DEFLECTION with
    the linear structure, a swim that makes drag or takes power from the water."""
    from ..dynamic import LARGE_DEFLECTION, SMALL_DEFLECTION

    L = case.fin.length
    flags = []
    if metrics.get("tip_peak", 0.0) > LARGE_DEFLECTION * L:
        flags.append(f"tip {metrics['tip_peak']:.3g} m beyond {LARGE_DEFLECTION:.0%} of the length (linear pool model)")
    if case.fin.deflection == "small" and metrics.get("swim_tip_peak", 0.0) > SMALL_DEFLECTION * L:
        flags.append(f"swim tip {metrics['swim_tip_peak']:.3g} m beyond {SMALL_DEFLECTION:.0%} of the length "
                     "(fin.deflection: large)")
    if metrics.get("_regime", "propulsion") != "propulsion":
        flags.append(f"swim regime {metrics['_regime']} (no efficiency)")
    return "; ".join(flags)


# ----------------------------------------------------------------------------- constraints

_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
        ast.Pow: operator.pow}


@dataclass(frozen=True)
class Constraint:
    text: str
    tree: ast.AST
    sense: str           # "<=" or ">="

    @classmethod
    def parse(cls, text, metrics) -> "Constraint":
        """'tip_peak <= 0.2 * fin_length': one comparison (<=, <, >=, >) of arithmetic over the
        metrics of the analyses, fin_length and kick_frequency."""
        if not isinstance(text, str):
            raise ValueError("expected an expression such as 'tip_peak <= 0.2 * fin_length'")
        try:
            tree = ast.parse(text, mode="eval").body
        except SyntaxError:
            raise ValueError(f"'{text}' is not an expression") from None
        if not (isinstance(tree, ast.Compare) and len(tree.ops) == 1
                and isinstance(tree.ops[0], (ast.LtE, ast.Lt, ast.GtE, ast.Gt))):
            raise ValueError(f"'{text}': expected one comparison, a <= b or a >= b")
        names = set(metrics) | set(CONSTRAINT_NAMES)
        for node in ast.walk(tree):
            if isinstance(node, ast.Name) and node.id not in names:
                raise ValueError(f"'{text}': unknown name '{node.id}' (known: {', '.join(sorted(names))})")
            if not isinstance(node, (ast.Compare, ast.BinOp, ast.UnaryOp, ast.Name, ast.Constant, ast.Load,
                                     ast.LtE, ast.Lt, ast.GtE, ast.Gt, ast.USub, ast.UAdd, *_OPS)):
                raise ValueError(f"'{text}': only numbers, names and + - * / ** are allowed")
            if isinstance(node, ast.Constant) and not isinstance(node.value, (int, float)):
                raise ValueError(f"'{text}': only numbers, names and + - * / ** are allowed")
        sense = "<=" if isinstance(tree.ops[0], (ast.LtE, ast.Lt)) else ">="
        return cls(text, tree, sense)

    def value(self, env: dict) -> float:
        """<= 0 when the constraint holds (optuna's convention)."""
        a, b = _eval(self.tree.left, env), _eval(self.tree.comparators[0], env)
        return a - b if self.sense == "<=" else b - a

    def names(self) -> set:
        return {n.id for n in ast.walk(self.tree) if isinstance(n, ast.Name)}


def _eval(node, env):
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.Name):
        return float(env[node.id])
    if isinstance(node, ast.UnaryOp):
        v = _eval(node.operand, env)
        return -v if isinstance(node.op, ast.USub) else v
    return _OPS[type(node.op)](_eval(node.left, env), _eval(node.right, env))


def constraint_env(metrics: dict, case) -> dict:
    return {**metrics, "fin_length": case.fin.length, "kick_frequency": case.dynamic.kinematics.frequency}
