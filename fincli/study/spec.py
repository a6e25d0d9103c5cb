"""The study file (docs/reference.md): a base case, the case keys to vary, how to sample them,
what each design runs, and for `fin optimize` the variables, objectives and constraints.

    base: ../configs/A-3L.yaml               # relative to the study file
    vary:                                    # fin sweep: lists, or {from, to, num}
      fin.layers[1].length: [0.4, 0.5, 0.6]
      dynamic.kinematics.frequency: {from: 0.2, to: 0.8, num: 4}
    sampling: grid                           # grid | random | sobol (samples: N, seed: S)
    analyses: [modal, dynamic]
    optimize:                                # fin optimize
      variables:
        fin.layers[1].length: {from: 0.3, to: 0.75}
        fin.layers[1].angle: {choices: [0, 45, 90]}
      objectives: {thrust_mean: max, lift_rms: min}
      constraints: ["tip_peak <= 0.2 * fin_length"]
      trials: 200

Unknown keys and key paths the case does not have are one-line errors naming the key; a
design whose values the case check refuses (a ply longer than the one below) is no error of
the file: it is a failed design, with its message.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..config import Case, ConfigError, Checker, join_key, read_yaml, load_case, path_keys, with_values
from .designs import METRICS, Constraint

SAMPLINGS = ("grid", "random", "sobol")
ANALYSES = ("modal", "dynamic", "swim")


@dataclass(frozen=True)
class Values:
    """What one varied key takes: a list of values (choices), or a range from .. to (num points
    on a grid; any value for random and sobol sampling, and for optimize)."""

    choices: tuple | None = None
    lo: float | None = None
    hi: float | None = None
    num: int | None = None

    @property
    def is_range(self) -> bool:
        return self.choices is None

    def grid(self) -> list:
        if self.choices is not None:
            return list(self.choices)
        if self.num == 1:
            return [self.lo]
        return [self.lo + (self.hi - self.lo) * i / (self.num - 1) for i in range(self.num)]


@dataclass(frozen=True)
class Optimize:
    variables: dict                   # path -> Values
    objectives: dict                  # metric -> "max" | "min"
    constraints: tuple                # Constraint
    trials: int
    sampler: str                      # nsga2 | tpe
    seed: int


@dataclass
class Study:
    source: str
    base: Case
    base_path: Path
    vary: dict                        # path -> Values
    sampling: str
    samples: int | None
    seed: int
    analyses: tuple
    optimize: Optimize | None = None
    keys: list = field(default_factory=list)   # the varied keys, in the file's order

    @property
    def self_propelled(self) -> bool:
        """Every design's swim self-propelled: the base's `swim.speed`, or the study's `vary`
        setting it to self-propelled alone (`swim.speed: [self-propelled]`)."""
        v = self.vary.get("swim.speed")
        if v is not None:
            return v.choices is not None and all(c == "self-propelled" for c in v.choices)
        return self.base.swim.self_propelled

    @property
    def metrics(self) -> tuple:
        """The metrics the analyses give (mass always; a plate's planform area, span and aspect ratio)."""
        out = ["mass"] + (["planform_area", "span", "aspect_ratio"] if self.base.fin.planform is not None else [])
        if "modal" in self.analyses:
            out += ["f1_vacuum", "f1_water"] + (["f1_water_mesh_change"] if self.base.mesh_check.enabled else [])
        if "dynamic" in self.analyses:
            out += ["thrust_mean", "lift_rms", "moment_rms", "tip_peak"]
        if "swim" in self.analyses:
            out += ["swim_thrust", "swim_net_thrust", "swim_power", "swim_efficiency", "strouhal", "swim_tip_peak"]
            if self.self_propelled:
                out += ["speed", "cost_of_transport", "distance_per_kick"]
            if (self.base.swim.kinematics or self.base.dynamic.kinematics).frequency == 0:
                out += ["lift_coefficient", "induced_drag_coefficient", "span_efficiency"]
        return tuple(out)


def _values(ck: Checker, spec, key: str, need_num: bool) -> Values:
    if isinstance(spec, list):
        if not spec:
            ck.fail(key, "expected at least one value")
        return Values(choices=tuple(spec))
    if isinstance(spec, dict) and "choices" in spec:
        ck.keys(spec, ["choices"], key)
        if not isinstance(spec["choices"], list) or not spec["choices"]:
            ck.fail(join_key(key, "choices"), "expected a list of values")
        return Values(choices=tuple(spec["choices"]))
    ck.keys(spec, ["from", "to", "num"], key)
    lo, hi = ck.bounds(spec, key, " (or give a list of values)")
    num = None
    if "num" in spec:
        num = ck.integer(spec["num"], join_key(key, "num"), 1)
    elif need_num:
        ck.fail(join_key(key, "num"), "required for grid sampling: how many values from .. to")
    return Values(lo=lo, hi=hi, num=num)


def check_path(ck: Checker, case: Case, path: str, key: str, example) -> None:
    """A key path the case has (or may have: a key with a default, such as a ply's
    thickness); the value itself is checked per design."""
    try:
        path_keys(path)
    except ValueError as e:
        ck.fail(key, str(e))
    try:
        with_values(case, {path: example})
    except KeyError:
        ck.fail(key, f"{case.source} has no such key")
    except ConfigError as e:
        if e.key == path and e.message.startswith("unknown key"):
            ck.fail(key, f"{case.source} has no such key ({e.message})")


def load_study(path: str | Path) -> Study:
    path = Path(path)
    source = str(path)
    data = read_yaml(path, source)
    ck = Checker(source)
    ck.keys(data, ["base", "vary", "sampling", "samples", "seed", "analyses", "optimize"], "")
    if "base" not in data:
        ck.fail("base", "required: the case every design starts from")
    if not isinstance(data["base"], str) or not data["base"]:
        ck.fail("base", "expected a case file name, relative to this file")
    base_path = (path.parent / data["base"])
    if not base_path.exists():
        ck.fail("base", f"file '{data['base']}' not found (looked for {base_path.resolve()})")
    base = load_case(base_path)
    sampling = ck.choice(data.get("sampling", "grid"), "sampling", SAMPLINGS)
    samples = None
    if sampling != "grid":
        if "samples" not in data:
            ck.fail("samples", f"required for {sampling} sampling: how many designs")
        samples = ck.integer(data["samples"], "samples", 1)
    elif "samples" in data:
        ck.fail("samples", "only for random or sobol sampling (a grid has one design per combination)")
    seed = ck.integer(data.get("seed", 0), "seed", 0)
    analyses = data.get("analyses", ["modal", "dynamic"])
    if isinstance(analyses, str):
        analyses = [analyses]
    if not isinstance(analyses, list) or not analyses:
        ck.fail("analyses", f"expected a list of {', '.join(ANALYSES)}")
    analyses = tuple(dict.fromkeys(ck.choice(a, f"analyses[{i}]", ANALYSES) for i, a in enumerate(analyses)))

    vary = {}
    if "vary" in data:
        if not isinstance(data["vary"], dict) or not data["vary"]:
            ck.fail("vary", "expected a mapping of case key paths to values")
        for p, spec in data["vary"].items():
            key = f"vary.{p}"
            v = _values(ck, spec, key, need_num=sampling == "grid")
            check_path(ck, base, str(p), key, v.choices[0] if v.choices else v.lo)
            vary[str(p)] = v
    study = Study(source, base, base_path, vary, sampling, samples, seed, analyses, keys=list(vary))
    if "optimize" in data:
        study.optimize = _optimize(ck, data["optimize"], base, study)
        study.keys = list(study.optimize.variables)
    elif not vary:
        ck.fail("vary", "required: the case keys to vary (or an optimize: section)")
    return study


def _optimize(ck: Checker, spec, base: Case, study: Study) -> Optimize:
    ck.keys(spec, ["variables", "objectives", "constraints", "trials", "sampler", "seed"], "optimize")
    for k in ("variables", "objectives"):
        if k not in spec:
            ck.fail(f"optimize.{k}", "required")
    if not isinstance(spec["variables"], dict) or not spec["variables"]:
        ck.fail("optimize.variables", "expected a mapping of case key paths to {from, to} or {choices: [...]}")
    variables = {}
    for p, v in spec["variables"].items():
        key = f"optimize.variables.{p}"
        val = _values(ck, v, key, need_num=False)
        if val.num is not None:
            ck.fail(join_key(key, "num"), "an optimisation variable is a range or choices, not a grid")
        check_path(ck, base, str(p), key, val.choices[0] if val.choices else val.lo)
        variables[str(p)] = val
    obj = spec["objectives"]
    if not isinstance(obj, dict) or not obj:
        ck.fail("optimize.objectives", "expected a mapping of metrics to max or min")
    objectives = {}
    for m, d in obj.items():
        key = f"optimize.objectives.{m}"
        if m not in study.metrics:
            known = [x for x in METRICS if x in study.metrics]
            hint = "" if m not in METRICS else f" (it needs the {METRICS[m][1]} analysis)"
            ck.fail(key, f"not a metric of these analyses{hint}; known: {', '.join(known)}")
        objectives[str(m)] = ck.choice(d, key, ("max", "min"))
    cons = spec.get("constraints", [])
    if not isinstance(cons, list):
        ck.fail("optimize.constraints", "expected a list of expressions such as 'tip_peak <= 0.2 * fin_length'")
    constraints = []
    for i, c in enumerate(cons):
        try:
            constraints.append(Constraint.parse(c, study.metrics))
        except ValueError as e:
            ck.fail(f"optimize.constraints[{i}]", str(e))
    trials = ck.integer(spec.get("trials", 50), "optimize.trials", 1)
    sampler = ck.choice(spec.get("sampler", "nsga2" if len(objectives) > 1 else "tpe"), "optimize.sampler",
                        ("nsga2", "tpe"))
    seed = ck.integer(spec.get("seed", study.seed), "optimize.seed", 0)
    return Optimize(variables, objectives, tuple(constraints), trials, sampler, seed)

