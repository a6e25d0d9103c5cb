"""YAML case -> validated, typed case (docs/reference.md).

`load_case(path)` reads a file (following `extends:`), `parse_case(text, source)` a string.
Every key has a default except `fin.layers`; unknown keys, wrong types and non-physical
values raise `ConfigError`, whose message names the file and the key path.
"""

from __future__ import annotations

import copy
import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from . import planforms
from .materials import RULES, Orthotropic, is_positive_definite


class ConfigError(ValueError):
    """A config that cannot be run: `file: key.path: what is wrong`."""

    def __init__(self, source: str, key: str, message: str):
        self.source, self.key, self.message = str(source), key, message
        super().__init__(f"{source}: {key}: {message}" if key else f"{source}: {message}")


DEFAULTS: dict[str, Any] = {
    "name": None,
    "extends": None,
    "model": "2d",
    "fin": {
        "thickness": 5.8e-3,
        "material": "ply",
        "root": "center",
        "pivot": "root-mid",
        "planform": None,
        "deflection": "small",
        "layers": None,
    },
    "materials": {
        "ply": {
            "micromechanics": {
                "rule": "mixtures",
                "fiber_fraction": 0.6,
                "fiber": {"E": 38.0e9, "nu": 0.22, "density": 1950.0},
                "matrix": {"E": 3.45e9, "nu": 0.30, "density": 1200.0},
            }
        }
    },
    "section": "plane-strain",
    "water": {"density": 1000.0, "sound_speed": 1450.0, "solver": "lu", "viscosity": 1.0e-6},
    "pool": {
        "length": 5.0,
        "depth": 2.0,
        "width": 3.0,
        "boundaries": {"top": "free", "bottom": "rigid", "left": "rigid", "right": "rigid",
                       "front": "rigid", "back": "rigid"},
    },
    "mesh": {"fin_size": "auto", "far_size": 0.1, "grading": 0.5, "far_slope": 0.15, "edge_refine": 12.0,
             "edge_slope": 0.3},
    "mesh_check": {"enabled": False, "refine": 1.5},
    "modal": {"modes": 8, "media": ["vacuum", "water"]},
    "dynamic": {
        "kinematics": {"pitch_amplitude": 40.0, "heave_amplitude": 0.7, "phase": 90.0,
                       "frequency": 0.225},
        "duration": 10.0,
        "time_step": 0.01,
        "scheme": "newmark",
        "rho_inf": 0.9,
        "start": "quasi-static",
        "damping": {"mass": 0.0, "stiffness": 0.0},
        "save_every": 10,
        "solver": "reduced",
        "tolerance": 1.0e-5,
    },
    "static": {"tip_force": [0.0, -10.0], "tip_moment": 0.0, "pressure": 0.0, "gravity": False},
    "swim": {"speed": 2.0, "cycles": "auto", "steps_per_cycle": "auto", "wake": "prescribed",
             "leading_edge_suction": True, "friction": "ittc-1957", "panels": "auto", "basis": 2, "structure": "auto",
             "wake_length": 40.0,
             # null: as dynamic.kinematics (the kick the pool's dynamics use)
             "kinematics": {"pitch_amplitude": None, "heave_amplitude": None, "phase": None, "frequency": None},
             "power": None},
    # the swimmer behind the fin (fin swim with speed: self-propelled; configs/swimmer.yaml)
    "swimmer": {"drag": None, "mass": None, "fin_width": None},
    "output": "results/{name}.h5",
}

LAYER_KEYS = ("length", "angle", "thickness", "material", "outline", "span", "rails", "present")
PLANFORM_KEYS = ("outline", "family", "sides")
ORTHO_KEYS = ("E1", "E2", "E3", "G12", "G13", "G23", "nu12", "nu13", "nu23", "density")
MICRO_KEYS = ("rule", "fiber_fraction", "fiber", "matrix")
PHASE_KEYS = ("E", "nu", "density")
MEDIA = ("vacuum", "water", "water-incompressible")
BOUNDARY_KINDS = ("free", "rigid", "absorbing")
WATER_SOLVERS = ("lu", "amg")      # the water's H: sparse LU, or conjugate gradients with algebraic multigrid
SIDES = ("top", "bottom", "left", "right")
SIDES_3D = SIDES + ("front", "back")       # z = 0 and z = width


# ----------------------------------------------------------------------------- typed case

@dataclass(frozen=True)
class Ply:
    length: float      # m
    angle: float       # deg, from the fin axis in the mean plane
    thickness: float   # m
    material: str
    outline: tuple | None = None   # 3D: the ply's own shape, a polygon of (x, z) [m]
    pieces: tuple | None = None    # 3D: the polygons it covers within its length (span, rails; `planforms`)


@dataclass(frozen=True)
class Planform:
    """The 3D fin's outline in the x-z plane, root edge on x = 0 (clamped there)."""

    outline: tuple                 # ((x, z), ...) [m], a polygon
    sides: str = "free"            # free | cylindrical (side edges held as in cylindrical bending)
    family: str | None = None      # the family that generated the outline (`planforms`), if one did
    parameters: tuple = ()         # and its values, ((key, value), ...)

    @property
    def length(self) -> float:
        return max(x for x, _ in self.outline)

    @property
    def area(self) -> float:
        """The outline's area [m^2] (the shoelace formula)."""
        P = self.outline
        return 0.5 * abs(sum(x0 * z1 - x1 * z0 for (x0, z0), (x1, z1) in zip(P, P[1:] + P[:1])))


DEFLECTIONS = ("small", "large")


@dataclass(frozen=True)
class Fin:
    layers: tuple[Ply, ...]
    root: tuple[float, float]    # bottom-left corner of ply 1 [m]
    pivot: tuple[float, float]   # ankle O [m]
    planform: Planform | None = None   # 3D
    deflection: str = "small"    # small: the linear structure; large: large displacements and rotations

    @property
    def height(self) -> float:
        return sum(p.thickness for p in self.layers)

    @property
    def length(self) -> float:
        return self.layers[0].length


@dataclass(frozen=True)
class Pool:
    length: float
    depth: float
    boundaries: dict[str, str]
    width: float | None = None     # 3D: the pool's extent in z [m]


@dataclass(frozen=True)
class MeshSizes:
    fin_size: float
    far_size: float
    grading: float
    edge_refine: float = 12.0  # 3D pool: elements fin_size / edge_refine at the plate's outline ...
    edge_slope: float = 0.3    # ... growing by edge_slope per unit distance from it
    far_slope: float = 0.15    # 3D pool: elements at most fin_size + far_slope * (distance from the plate)


@dataclass(frozen=True)
class MeshCheck:
    """`fin modal` and `fin dynamic` solve again with every element size divided by `refine`
    and store the relative change of what they give (`mesh_change`)."""

    enabled: bool = False
    refine: float = 1.5


@dataclass(frozen=True)
class Kinematics:
    pitch_amplitude: float   # deg
    heave_amplitude: float   # m
    phase: float             # deg
    frequency: float         # Hz


@dataclass(frozen=True)
class Dynamic:
    kinematics: Kinematics
    duration: float
    time_step: float
    scheme: str
    rho_inf: float
    start: str
    damping_mass: float
    damping_stiffness: float
    save_every: int
    solver: str = "reduced"      # reduced | full
    tolerance: float = 1e-5      # reduced: output error against each series' peak

    def rayleigh(self, M, K):
        """The Rayleigh damping damping_mass M + damping_stiffness K of M and K (full or reduced),
        or None where both coefficients are 0."""
        return self.damping_mass * M + self.damping_stiffness * K if (self.damping_mass or self.damping_stiffness) else None


@dataclass(frozen=True)
class StaticLoads:
    tip_force: tuple[float, float]   # (x, y) in the fin frame over the tip edge: N per m of span (2D), N (3D)
    pressure: float                  # Pa on the top face
    gravity: bool                    # the fin's own weight along -y
    tip_moment: float = 0.0          # about the span axis, counter-clockwise: N m per m (2D), N m (3D)


@dataclass(frozen=True)
class Swim:
    """`fin swim`: the fin at speed U in a stream (docs/reference.md). None: auto."""

    speed: float = 2.0                 # m/s
    cycles: int | None = None          # kicks from rest (auto: until the last two agree)
    steps_per_cycle: int | None = None
    wake: str = "prescribed"           # prescribed (convected by U) | free (U + induced)
    leading_edge_suction: bool = True
    friction: str = "ittc-1957"        # ittc-1957 | none
    panels: int | None = None          # 2D: the vortex sheet's Glauert terms (auto: 16); 3D: the
                                       # lattice's rings along the chord (auto: 16, swim.lattice_rings)
    basis: int = 2                     # Krylov blocks of the fin's reduced basis
    kinematics: "Kinematics | None" = None   # the kick in the stream (None: dynamic.kinematics)
    wake_length: float = 40.0          # 3D: the wake kept behind the plate, in chords of travel
    self_propelled: bool = False       # speed: self-propelled: the speed where net thrust = the body's drag
    power: float | None = None         # W: self-propelled at this ankle power (the kick's frequency scaled)
    structure: str = "auto"            # 3D large deflection: reduced | condensed | auto (reduced, condensed
                                       # where the reduced plate's check is above 1 %)


@dataclass(frozen=True)
class Swimmer:
    """The swimmer a fin propels (`fin swim` with speed: self-propelled): the body's passive drag,
    the fin excluded, as D = coefficient U^2 or a measured table, its mass and, for the 2D strip,
    the width that makes its per-metre forces the fin's."""

    drag_coefficient: float | None = None   # N s^2/m^2
    drag_table: tuple | None = None          # ((U [m/s], D [N]), ...), U increasing
    mass: float | None = None                # kg
    fin_width: float | None = None           # m (2D)

    TABLE_REACH = 1.5                        # a table's drag is extrapolated up to this times its top speed

    @property
    def top_speed(self) -> float:
        """The fastest speed the drag is known at [m/s] (inf for a coefficient)."""
        return math.inf if self.drag_table is None else self.TABLE_REACH * self.drag_table[-1][0]

    def drag(self, U: float) -> float:
        """The body's drag [N] at speed U [m/s]: coefficient U^2, or the table interpolated
        monotonically (PCHIP), as D ~ U^2 through its first point below it and through its last up
        to TABLE_REACH times its top speed; ValueError beyond."""
        if self.drag_coefficient is not None:
            return self.drag_coefficient * U * U
        t = np.asarray(self.drag_table, float)
        if U > self.top_speed:
            raise ValueError(f"{U:g} m/s is beyond the drag table's reach ({self.top_speed:g} m/s, "
                             f"{self.TABLE_REACH:g} times its top speed)")
        if U <= t[0, 0]:
            return float(t[0, 1] * (U / t[0, 0]) ** 2)
        if U >= t[-1, 0]:
            return float(t[-1, 1] * (U / t[-1, 0]) ** 2)
        from scipy.interpolate import PchipInterpolator

        return float(PchipInterpolator(t[:, 0], t[:, 1])(U))


WAKES = ("prescribed", "free")
STRUCTURES = ("auto", "reduced", "condensed")
FRICTIONS = ("ittc-1957", "none")


@dataclass(frozen=True)
class Case:
    name: str
    source: str
    fin: Fin
    materials: dict[str, Orthotropic]
    section: str
    water_density: float
    sound_speed: float
    pool: Pool
    mesh: MeshSizes
    modes: int
    media: tuple[str, ...]
    dynamic: Dynamic
    output: str
    resolved: dict = field(repr=False, compare=False)
    static: StaticLoads = StaticLoads((0.0, -10.0), 0.0, False, 0.0)
    model: str = "2d"
    water_solver: str = "lu"
    mesh_check: MeshCheck = MeshCheck()
    swim: Swim = Swim()
    water_viscosity: float = 1.0e-6    # kinematic [m^2/s]
    swimmer: Swimmer = Swimmer()

    @property
    def output_path(self) -> Path:
        return Path(self.output.format(name=self.name))

    def resolved_yaml(self) -> str:
        return yaml.safe_dump(self.resolved, sort_keys=False)


# ----------------------------------------------------------------------------- key paths

_PATH_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_-]*)((?:\[\d+\])*)")


def path_keys(path: str) -> list:
    """'fin.layers[1].length' -> ['fin', 'layers', 1, 'length'] (the paths errors print)."""
    if not isinstance(path, str) or not path:
        raise ValueError("expected a key path such as fin.layers[1].length")
    keys = []
    for part in path.split("."):
        m = _PATH_PART.fullmatch(part)
        if not m:
            raise ValueError(f"'{path}' is not a key path such as fin.layers[1].length")
        keys.append(m.group(1))
        keys += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return keys


def get_path(data, path: str):
    """The value at a key path of a nested config; KeyError naming the path when it is not there."""
    node = data
    for k in path_keys(path):
        try:
            node = node[k]
        except (KeyError, IndexError, TypeError):
            raise KeyError(path) from None
    return node


def set_path(data, path: str, value) -> None:
    """Set the value at a key path of a nested config (every part but the last must exist)."""
    keys = path_keys(path)
    node = data
    for k in keys[:-1]:
        try:
            node = node[k]
        except (KeyError, IndexError, TypeError):
            raise KeyError(path) from None
    if isinstance(node, list) and not (isinstance(keys[-1], int) and keys[-1] < len(node)):
        raise KeyError(path)
    if not isinstance(node, (dict, list)):
        raise KeyError(path)
    node[keys[-1]] = value


def with_values(case: "Case", values: dict) -> "Case":
    """The case with the values at some key paths set (a key that only has its default, such
    as a ply's thickness, may be set too), validated anew: a ConfigError names a value or a
    key that is not right, a KeyError a path whose parents the case does not have."""
    data = copy.deepcopy(case.resolved)
    for path, v in values.items():
        set_path(data, path, v)
    return build_case(data, case.source, default_name=case.name)


# ----------------------------------------------------------------------------- loading

class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads 38e9 and 38.0e9 as numbers (YAML 1.1 wants 38.0e+9)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*\.[0-9_]*|\.[0-9_]+|[0-9][0-9_]*)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def read_yaml(path: Path, source: str) -> dict:
    """The mapping at the top of a YAML file; a missing file or bad YAML is a `ConfigError` of `source`."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(source, "", "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(source, "", f"cannot read the file ({exc.__class__.__name__})") from None
    return _parse_yaml(text, source)


def _parse_yaml(text: str, source: str) -> dict:
    try:
        data = yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "invalid syntax"
        raise ConfigError(source, "", f"not valid YAML{where}: {problem}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(source, "", f"expected a mapping of keys at the top, got {type(data).__name__}")
    return data


def deep_merge(base: dict, over: dict) -> dict:
    """Merge `over` into a copy of `base`; mappings merge key by key, anything else replaces."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _include_swimmer(data: dict, path: Path | None, source: str) -> dict:
    """`swimmer: FILE` (relative to this file): the `swimmer` mapping of that file
    (configs/swimmer.yaml)."""
    name = data.get("swimmer")
    if not isinstance(name, str):
        return data
    if not name:
        raise ConfigError(source, "swimmer", "expected a mapping or a file name relative to this file")
    spath = ((path.parent if path is not None else Path.cwd()) / name).resolve()
    if not spath.exists():
        raise ConfigError(source, "swimmer", f"file '{name}' not found (looked for {spath})")
    sdata = read_yaml(spath, str(spath))
    if not isinstance(sdata.get("swimmer"), dict):
        raise ConfigError(str(spath), "swimmer", "expected a mapping swimmer: {drag: ..., mass: ...} in this file")
    return {**data, "swimmer": sdata["swimmer"]}


def _resolve_extends(data: dict, path: Path | None, source: str, chain: tuple = ()) -> dict:
    data = _include_swimmer(data, path, source)
    parent = data.get("extends")
    if parent is None:
        return data
    if not isinstance(parent, str) or not parent:
        raise ConfigError(source, "extends", "expected a file name relative to this file")
    base_dir = path.parent if path is not None else Path.cwd()
    ppath = (base_dir / parent).resolve()
    if ppath in chain:
        raise ConfigError(source, "extends", f"'{parent}' extends itself through a loop")
    if not ppath.exists():
        raise ConfigError(source, "extends", f"file '{parent}' not found (looked for {ppath})")
    pdata = read_yaml(ppath, str(ppath))
    pdata = _resolve_extends(pdata, ppath, str(ppath), chain + (ppath,))
    merged = deep_merge(_shape_replaced({k: v for k, v in pdata.items() if k not in ("extends", "name")}, data),
                        {k: v for k, v in data.items() if k != "extends"})
    return merged


def _shape_replaced(base: dict, over: dict) -> dict:
    """base without its planform's shape (an outline, or a family and its parameters) where `over`
    gives one: a planform is one shape, replaced whole, not merged key by key (its `sides` kept)."""
    pf_over = (over.get("fin") or {}).get("planform") if isinstance(over.get("fin"), dict) else None
    pf = (base.get("fin") or {}).get("planform") if isinstance(base.get("fin"), dict) else None
    if not (isinstance(pf_over, dict) and isinstance(pf, dict) and ("outline" in pf_over or "family" in pf_over)):
        return base
    out = copy.deepcopy(base)
    out["fin"]["planform"] = {k: v for k, v in pf.items() if k == "sides"}
    return out


def load_case(path: str | Path, overrides: dict | None = None) -> Case:
    """Read a YAML case file, follow `extends:`, apply `overrides` (a nested dict), validate."""
    path = Path(path)
    source = str(path)
    data = read_yaml(path, source)
    data = _resolve_extends(data, path, source, (path.resolve(),))
    if overrides:
        data = deep_merge(data, overrides)
    return build_case(data, source, default_name=path.stem)


def parse_case(text: str, source: str = "<string>", overrides: dict | None = None) -> Case:
    """Validate a YAML string (extends resolved relative to the working directory)."""
    data = _parse_yaml(text, source)
    data = _resolve_extends(data, None, source)
    if overrides:
        data = deep_merge(data, overrides)
    return build_case(data, source, default_name="case")


# ----------------------------------------------------------------------------- validation

class Checker:
    """Checks one file's values; every failure is a `ConfigError` naming the file and the key."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, message: str):
        raise ConfigError(self.source, key, message)

    def keys(self, value, allowed, key: str) -> dict:
        if not isinstance(value, dict):
            self.fail(key, f"expected a mapping, got {_typename(value)}")
        for k in value:
            if k not in allowed:
                close = difflib.get_close_matches(str(k), [str(a) for a in allowed], n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else f" (known: {', '.join(map(str, allowed))})"
                self.fail(join_key(key, k), f"unknown key{hint}")
        return value

    def number(self, value, key: str, *, positive=False, nonneg=False, lo=None, hi=None,
               lo_open=False, hi_open=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"expected a number, got {_typename(value)}"
                           + (f" {value!r}" if isinstance(value, str) else ""))
        v = float(value)
        if not math.isfinite(v):
            self.fail(key, "must be a finite number")
        if positive and v <= 0:
            self.fail(key, "must be > 0")
        if nonneg and v < 0:
            self.fail(key, "must be >= 0")
        if lo is not None and (v <= lo if lo_open else v < lo):
            self.fail(key, f"must be {'>' if lo_open else '>='} {lo}")
        if hi is not None and (v >= hi if hi_open else v > hi):
            self.fail(key, f"must be {'<' if hi_open else '<='} {hi}")
        return v

    def integer(self, value, key: str, lo: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected a whole number, got {_typename(value)}")
        if value < lo:
            self.fail(key, f"must be >= {lo}")
        return int(value)

    def bounds(self, spec: dict, key: str, hint: str = "") -> tuple[float, float]:
        """The numbers `from` < `to` of a range {from, to, ...} at key."""
        for b in ("from", "to"):
            if b not in spec:
                self.fail(join_key(key, b), "required" + hint)
        lo, hi = self.number(spec["from"], join_key(key, "from")), self.number(spec["to"], join_key(key, "to"))
        if not lo < hi:
            self.fail(key, f"the range is the wrong way round (from {lo:g} is not below to {hi:g})")
        return lo, hi

    def choice(self, value, key: str, choices) -> str:
        if not isinstance(value, str) or value not in choices:
            self.fail(key, f"expected one of {', '.join(choices)}, got {value!r}")
        return value

    def point(self, value, key: str, keyword: str) -> tuple[float, float] | None:
        if value == keyword:
            return None
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            self.fail(key, f"expected '{keyword}' or a point [x, y] in metres")
        return (self.number(value[0], f"{key}[0]"), self.number(value[1], f"{key}[1]"))


def _typename(v) -> str:
    if v is None:
        return "nothing"
    return {bool: "true/false", str: "text", list: "a list", dict: "a mapping",
            int: "a number", float: "a number"}.get(type(v), type(v).__name__)


def join_key(key: str, sub) -> str:
    """The dotted key of `sub` under `key` ('fin' and 'layers' give 'fin.layers')."""
    return f"{key}.{sub}" if key else str(sub)


def _check_tree(ck: Checker, data: dict, defaults: dict, key: str):
    """Unknown keys anywhere in the fixed part of the tree (not materials, layers)."""
    ck.keys(data, list(defaults), key)
    for k, v in data.items():
        d = defaults[k]
        if isinstance(d, dict) and k not in ("materials",) and not (key == "" and k in ("name",)):
            _check_tree(ck, v, d, join_key(key, k))


def _material(ck: Checker, value, key: str) -> Orthotropic:
    ck.keys(value, ["micromechanics", "orthotropic"], key)
    if len(value) != 1:
        ck.fail(key, "give exactly one of 'micromechanics' or 'orthotropic'")
    if "orthotropic" in value:
        k = join_key(key, "orthotropic")
        o = ck.keys(value["orthotropic"], ORTHO_KEYS, k)
        for name in ORTHO_KEYS:
            if name not in o:
                ck.fail(join_key(k, name), "required")
        vals = {n: ck.number(o[n], join_key(k, n), positive=not n.startswith("nu")) for n in ORTHO_KEYS}
        m = Orthotropic(**vals)
        where = k
    else:
        k = join_key(key, "micromechanics")
        mm = ck.keys(value["micromechanics"], MICRO_KEYS, k)
        mm = deep_merge(DEFAULTS["materials"]["ply"]["micromechanics"], mm)
        rule = ck.choice(mm["rule"], join_key(k, "rule"), tuple(RULES))
        Vf = ck.number(mm["fiber_fraction"], join_key(k, "fiber_fraction"), lo=0, hi=1,
                       lo_open=True, hi_open=True)
        ph = {}
        for phase in ("fiber", "matrix"):
            pk = join_key(k, phase)
            p = ck.keys(mm[phase], PHASE_KEYS, pk)
            ph[phase] = (ck.number(p["E"], join_key(pk, "E"), positive=True),
                         ck.number(p["nu"], join_key(pk, "nu"), lo=-1, hi=0.5, lo_open=True, hi_open=True),
                         ck.number(p["density"], join_key(pk, "density"), positive=True))
        m = RULES[rule](Vf, *ph["fiber"], *ph["matrix"])
        where = k
    if not is_positive_definite(m):
        ck.fail(where, "these constants give a ply stiffness that is not positive definite "
                       "(check the Poisson ratios against the moduli)")
    return m


def _polygon(ck: Checker, value, key: str) -> tuple:
    """A polygon of at least three (x, z) points [m], without repeated points."""
    if not isinstance(value, list) or len(value) < 3:
        ck.fail(key, "expected a polygon: a list of at least three points [x, z] in metres")
    pts = []
    for i, pt in enumerate(value):
        if not isinstance(pt, (list, tuple)) or len(pt) != 2:
            ck.fail(f"{key}[{i}]", "expected a point [x, z] in metres")
        pts.append((ck.number(pt[0], f"{key}[{i}][0]"), ck.number(pt[1], f"{key}[{i}][1]")))
    if len(set(pts)) != len(pts):
        ck.fail(key, "a point is repeated (the polygon closes itself: do not repeat the first point)")
    area = 0.5 * sum(x0 * z1 - x1 * z0 for (x0, z0), (x1, z1) in zip(pts, pts[1:] + pts[:1]))
    if abs(area) < 1e-12:
        ck.fail(key, "the polygon has no area")
    return tuple(pts)


def _planform(ck: Checker, value, key: str = "fin.planform") -> Planform:
    ck.keys(value, PLANFORM_KEYS + tuple(k for req, opt in planforms.FAMILIES.values() for k in req + opt), key)
    sides = ck.choice(value.get("sides", "free"), join_key(key, "sides"), ("free", "cylindrical"))
    if "family" in value:
        return _planform_family(ck, value, key, sides)
    for k in value:
        if k not in PLANFORM_KEYS:
            ck.fail(join_key(key, k), "a family's parameter: give fin.planform.family (one of "
                                      f"{', '.join(planforms.FAMILIES)}), or an outline alone")
    if "outline" not in value:
        ck.fail(join_key(key, "outline"), "required: the blade's outline, a polygon [[x, z], ...] in metres, "
                                          f"or a family ({', '.join(planforms.FAMILIES)}) with its parameters")
    pts = _polygon(ck, value["outline"], join_key(key, "outline"))
    xs = [x for x, _ in pts]
    if min(xs) != 0.0 or sum(1 for x in xs if x == 0.0) < 2:
        ck.fail(join_key(key, "outline"), "the root edge lies on x = 0: at least two points with x = 0 and none below")
    return Planform(pts, sides)


def _planform_family(ck: Checker, value: dict, key: str, sides: str) -> Planform:
    """`fin.planform: {family: ..., <its parameters>}`: the outline it generates (`planforms`)."""
    fam = ck.choice(value["family"], join_key(key, "family"), tuple(planforms.FAMILIES))
    req, opt = planforms.FAMILIES[fam]
    for k in value:
        if k not in ("family", "sides") + req + opt:
            why = "an outline or a family, not both" if k == "outline" else \
                f"not a {fam}'s parameter (its keys: {', '.join(req + opt)})"
            ck.fail(join_key(key, k), why)
    vals = {}
    for k in req + opt:
        if k not in value:
            if k in req:
                ck.fail(join_key(key, k), f"required for a {fam} planform")
            continue
        vals[k] = value[k] if k == "trailing_edge" else ck.number(value[k], join_key(key, k))
    try:
        pts = planforms.outline(fam, vals, key)
    except planforms.PlanformError as e:
        ck.fail(e.key, e.reason)
    if "trailing_edge" in vals:
        vals["trailing_edge"] = tuple(tuple(float(c) for c in p) for p in vals["trailing_edge"])
    return Planform(pts, sides, fam, tuple((k, vals[k]) for k in req + opt if k in vals))


def check_pool(case: "Case") -> None:
    """A plate in its pool (3D, only when the pool is meshed: fin swim has none): the plate (its
    root stack's mid-plane at root y + height / 2, centred across the pool) inside the pool and the
    pool at least as wide as the planform; ConfigError naming the key otherwise."""
    pf = case.fin.planform
    if pf is None:
        return
    ck = Checker(case.source)
    x0, y0 = case.fin.root
    L, H, W = case.pool.length, case.pool.depth, case.pool.width
    y = y0 + case.fin.height / 2
    zs = [z for _, z in pf.outline]
    if not (0 < x0 and x0 + pf.length < L and 0 < y < H):
        ck.fail("fin.root", f"the plate [{x0:g}, {x0 + pf.length:g}] m long at depth {y:g} m must lie inside the "
                            f"pool [0, {L:g}] x [0, {H:g}] m")
    if max(zs) - min(zs) > W * (1 + 1e-9):
        ck.fail("pool.width", f"{W:g} m is narrower than the planform ({max(zs) - min(zs):g} m across)")


def _pivot(ck: Checker, value, root_mid: tuple, length: float) -> tuple:
    """The ankle in the fin frame: `root-mid` (the middle of the root edge), [x, y] in the pool's
    coordinates, {along: f} (a fraction f of the root-to-tip length on the mid-line, behind the
    root) or {from_root: [dx, dy]} (metres from the root's middle)."""
    key = "fin.pivot"
    if isinstance(value, dict):
        ck.keys(value, ["along", "from_root"], key)
        if len(value) != 1:
            ck.fail(key, "give one of along: (a fraction of the length) or from_root: [dx, dy]")
        if "along" in value:
            a = ck.number(value["along"], f"{key}.along", lo=-1, hi=2)
            return (root_mid[0] + a * length, root_mid[1])
        d = value["from_root"]
        if not isinstance(d, (list, tuple)) or len(d) != 2:
            ck.fail(f"{key}.from_root", "expected [dx, dy] in metres from the root's middle")
        dx, dy = ck.number(d[0], f"{key}.from_root[0]"), ck.number(d[1], f"{key}.from_root[1]")
        return (root_mid[0] + dx, root_mid[1] + dy)
    p = ck.point(value, key, "root-mid")
    return root_mid if p is None else p


THICK = 0.05                   # a fin that does not fit its pool and is this thick for its length: the thickness is named
SELF_PROPELLED_START = 1.0     # m/s: where the search for a self-propelled speed starts


def _swimmer(ck: Checker, value: dict, model: str, self_propelled: bool) -> Swimmer:
    """swimmer: {drag: {coefficient: K} | {table: [[U, D], ...]}, mass, fin_width}."""
    drag = value["drag"]
    coefficient = table = None
    if drag is not None:
        ck.keys(drag, ["coefficient", "table"], "swimmer.drag")
        if len(drag) != 1:
            ck.fail("swimmer.drag", "give one of coefficient: K (D = K U^2, N s^2/m^2) or table: [[U, D], ...]")
        if "coefficient" in drag:
            coefficient = ck.number(drag["coefficient"], "swimmer.drag.coefficient", positive=True)
        else:
            t = drag["table"]
            key = "swimmer.drag.table"
            if not isinstance(t, (list, tuple)) or len(t) < 2:
                ck.fail(key, "expected two or more rows [U, D] (m/s, N)")
            rows = []
            for i, row in enumerate(t):
                if not isinstance(row, (list, tuple)) or len(row) != 2:
                    ck.fail(f"{key}[{i}]", "expected a row [U, D] (m/s, N)")
                rows.append((ck.number(row[0], f"{key}[{i}][0]", positive=True),
                             ck.number(row[1], f"{key}[{i}][1]", positive=True)))
            for i in range(1, len(rows)):
                if not rows[i][0] > rows[i - 1][0]:
                    ck.fail(f"{key}[{i}][0]", f"the speeds must increase ({rows[i][0]:g} after {rows[i - 1][0]:g} m/s)")
                if not rows[i][1] >= rows[i - 1][1]:
                    ck.fail(f"{key}[{i}][1]", f"the drag must not fall as the speed rises ({rows[i][1]:g} N after "
                                              f"{rows[i - 1][1]:g} N)")
            table = tuple(rows)
    mass = None if value["mass"] is None else ck.number(value["mass"], "swimmer.mass", positive=True)
    width = None if value["fin_width"] is None else ck.number(value["fin_width"], "swimmer.fin_width", positive=True)
    if self_propelled:
        if drag is None:
            ck.fail("swimmer.drag", "required with swim.speed: self-propelled: the body's drag, {coefficient: K} "
                                    "(D = K U^2) or {table: [[U, D], ...]} (configs/swimmer.yaml)")
        if model == "2d" and width is None:
            ck.fail("swimmer.fin_width", "required in 2D with swim.speed: self-propelled: the width [m] that makes "
                                         "the strip's per-metre forces the fin's")
    return Swimmer(coefficient, table, mass, width)


def pivot_warning(case: "Case") -> str | None:
    """A line when the ankle lies farther from the fin (its mid-line, root to tip) than the fin's
    length: most often a point meant relative to the fin but read in the pool's coordinates."""
    x0, y0 = case.fin.root
    rx, ry = x0, y0 + case.fin.height / 2
    L = case.fin.length if case.fin.planform is None else case.fin.planform.length
    px, py = case.fin.pivot
    d = np.hypot(px - min(max(px, rx), rx + L), py - ry)
    if d <= L:
        return None
    return (f"fin.pivot [{px:g}, {py:g}] m lies {d:g} m from the fin, more than its length {L:g} m (a point is in "
            f"the pool's coordinates, the root's middle at [{rx:g}, {ry:g}]); to give the ankle relative to the "
            "fin, write pivot: {along: fraction} or pivot: {from_root: [dx, dy]}")


def _kinematics(ck: Checker, kin: dict, key: str) -> Kinematics:
    """The ankle's kick at `key`: pitch amplitude [deg], heave amplitude [m], phase [deg], frequency [Hz]."""
    return Kinematics(
        ck.number(kin["pitch_amplitude"], f"{key}.pitch_amplitude", lo=-180, hi=180),
        ck.number(kin["heave_amplitude"], f"{key}.heave_amplitude"),
        ck.number(kin["phase"], f"{key}.phase", lo=-360, hi=360),
        ck.number(kin["frequency"], f"{key}.frequency", nonneg=True),
    )


def build_case(data: dict, source: str, default_name: str = "case") -> Case:
    """Fill defaults, check every key and value, return a typed `Case`.

    One function per section of the config, called in the order the sections are checked, so
    that the first wrong key of a file is the one reported."""
    ck = Checker(source)
    cfg, name = _resolved(ck, data, default_name)
    materials = {str(mname): _material(ck, mval, join_key("materials", mname))
                 for mname, mval in cfg["materials"].items()}
    model = ck.choice(cfg["model"], "model", ("2d", "3d"))
    planform, plies = _fin_plies(ck, cfg["fin"], model, materials)
    section = ck.choice(cfg["section"], "section", ("plane-strain", "plane-stress"))
    w = cfg["water"]
    rho0 = ck.number(w["density"], "water.density", positive=True)
    c0 = ck.number(w["sound_speed"], "water.sound_speed", positive=True)
    water_solver = ck.choice(w["solver"], "water.solver", WATER_SOLVERS)
    nu = ck.number(w["viscosity"], "water.viscosity", positive=True)
    pool = _pool(ck, cfg["pool"], data.get("pool") or {}, model)
    root, pivot = _placement(ck, cfg["fin"], pool, plies, planform, model)
    mesh = _mesh_sizes(ck, cfg["mesh"], data.get("mesh") or {}, model, plies, planform)
    mc = cfg["mesh_check"]
    if not isinstance(mc["enabled"], bool):
        ck.fail("mesh_check.enabled", f"expected true or false, got {_typename(mc['enabled'])}")
    mesh_check = MeshCheck(mc["enabled"], ck.number(mc["refine"], "mesh_check.refine", lo=1, hi=4, lo_open=True))
    modes, media = _modal(ck, cfg["modal"])
    dyn = _dynamic(ck, cfg["dynamic"])
    static = _static(ck, cfg["static"])
    swim, swimmer = _swim(ck, cfg, model)
    output = cfg["output"]
    if not isinstance(output, str) or not output:
        ck.fail("output", "expected a file path such as results/{name}.h5")
    try:
        output.format(name=name)
    except (KeyError, IndexError, ValueError):
        ck.fail("output", "only the placeholder {name} is known")

    return Case(
        name=name, source=source, model=model,
        fin=Fin(tuple(plies), root, pivot, planform, ck.choice(cfg["fin"]["deflection"], "fin.deflection", DEFLECTIONS)),
        materials=materials, section=section, water_density=rho0, sound_speed=c0, water_solver=water_solver,
        pool=pool, mesh=mesh, mesh_check=mesh_check, swim=swim, water_viscosity=nu, swimmer=swimmer,
        modes=modes, media=media, dynamic=dyn, output=output, resolved=cfg, static=static,
    )


def _resolved(ck: Checker, data: dict, default_name: str) -> tuple[dict, str]:
    """The file's tree over the defaults, and the case's name."""
    _check_tree(ck, data, DEFAULTS, "")
    # Materials replace the default set only by name: a file that defines 'carbon' keeps 'ply'.
    user_materials = data.get("materials", {})
    if not isinstance(user_materials, dict):
        ck.fail("materials", f"expected a mapping of material names, got {_typename(user_materials)}")
    cfg = deep_merge({k: v for k, v in DEFAULTS.items() if k != "materials"},
                     {k: v for k, v in data.items() if k != "materials"})
    cfg["materials"] = deep_merge(DEFAULTS["materials"], {})
    for mname, mval in user_materials.items():
        cfg["materials"][mname] = copy.deepcopy(mval)

    name = cfg["name"] if cfg["name"] is not None else default_name
    if not isinstance(name, str) or not name or any(c in name for c in "/\\"):
        ck.fail("name", "expected a plain name (no slashes)")
    cfg["name"] = name
    cfg.pop("extends", None)
    return cfg, name


def _fin_plies(ck: Checker, f: dict, model: str, materials: dict) -> tuple[Planform | None, list[Ply]]:
    """`fin.planform` (3D) and `fin.layers`, bottom ply first."""
    e = ck.number(f["thickness"], "fin.thickness", positive=True)
    planform = None
    if f["planform"] is not None:
        if model != "3d":
            ck.fail("fin.planform", "only for model: 3d (the 2D fin is a strip of infinite span)")
        planform = _planform(ck, f["planform"])
    elif model == "3d":
        ck.fail("fin.planform", "required for model: 3d: the blade's outline, {outline: [[x, z], ...]}")
    fin_mat = f["material"]
    if not isinstance(fin_mat, str) or fin_mat not in materials:
        ck.fail("fin.material", f"unknown material {fin_mat!r} (defined: {', '.join(materials)})")
    layers = f["layers"]
    if layers is None:
        ck.fail("fin.layers", "required: the plies from bottom (ply 1) to top")
    if not isinstance(layers, list):
        ck.fail("fin.layers", f"expected a list of plies, got {_typename(layers)}")
    if not layers:
        ck.fail("fin.layers", "must hold at least one ply")
    n = len(layers)
    plies = []
    for i, lay in enumerate(layers):
        k = f"fin.layers[{i}]"
        ck.keys(lay, LAYER_KEYS, k)
        present = lay.get("present", True)
        if not isinstance(present, bool):
            ck.fail(join_key(k, "present"), f"expected true or false, got {_typename(present)}")
        if not present:                   # left out (a design's choice); the others keep their e / n
            continue
        outline = None
        if "outline" in lay:
            if model != "3d":
                ck.fail(join_key(k, "outline"), "only for model: 3d (a 2D ply is given by its length)")
            if "length" in lay:
                ck.fail(join_key(k, "outline"), "give either length (a straight ply drop) or outline, not both")
            outline = _polygon(ck, lay["outline"], join_key(k, "outline"))
            length = max(x for x, _ in outline)
        elif "length" not in lay:
            ck.fail(join_key(k, "length"), "required" + (" (or outline)" if model == "3d" else ""))
        elif lay["length"] == "full" and planform is not None:
            length = planform.length              # 3D: to the tip, however long the planform (a design's)
        else:
            length = ck.number(lay["length"], join_key(k, "length"), positive=True)
        if planform is not None and length > planform.length * (1 + 1e-9):
            ck.fail(join_key(k, "length" if outline is None else "outline"),
                    f"{length} m reaches beyond the planform ({planform.length} m long)")
        pieces = _ply_pieces(ck, lay, k, model, planform, length, len(plies))
        angle = ck.number(lay.get("angle", 0.0), join_key(k, "angle"), lo=-360, hi=360)
        t = ck.number(lay.get("thickness", e / n), join_key(k, "thickness"), positive=True)
        mat = lay.get("material", fin_mat)
        if not isinstance(mat, str) or mat not in materials:
            ck.fail(join_key(k, "material"), f"unknown material {mat!r} (defined: {', '.join(materials)})")
        if plies and outline is None and pieces is None and plies[-1].outline is None and plies[-1].pieces is None \
                and length > plies[-1].length:
            ck.fail(join_key(k, "length"), f"{length} m is longer than the ply below it "
                                        f"({plies[-1].length} m): each ply must lie on the one below")
        plies.append(Ply(length, angle, t, mat, outline, pieces))
    if not plies:
        ck.fail("fin.layers", "every ply is left out (present: false): at least one must be there")
    if planform is not None and plies[0].outline is None and plies[0].length < planform.length * (1 - 1e-9):
        ck.fail("fin.layers[0].length", f"{plies[0].length} m: the first ply covers the whole planform "
                                        f"({planform.length} m long)")
    return planform, plies


def _ply_pieces(ck: Checker, lay: dict, k: str, model: str, planform: Planform | None, length: float,
                below: int) -> tuple | None:
    """A layer's `span: [z0, z1]` or `rails: width` (3D): the polygons it covers within its length."""
    given = [w for w in ("span", "rails") if w in lay]
    if not given:
        return None
    what = given[0]
    key = join_key(k, what)
    if model != "3d":
        ck.fail(key, "only for model: 3d (a 2D ply covers the strip's width)")
    if len(given) == 2 or "outline" in lay:
        ck.fail(key, "give one of span, rails and outline")
    if below == 0:
        ck.fail(key, "the first ply covers the whole blade: a ply on part of the span lies on it")
    zs = [z for _, z in planform.outline]
    full = length >= planform.length * (1 - 1e-9)
    if what == "span":
        v = lay["span"]
        if not isinstance(v, (list, tuple)) or len(v) != 2:
            ck.fail(key, "expected [z0, z1]: the ply's edges across the span [m], z0 < z1")
        z0, z1 = (ck.number(x, f"{key}[{j}]") for j, x in enumerate(v))
        if not z0 < z1:
            ck.fail(key, f"[{z0:g}, {z1:g}]: z0 must be below z1")
        if z1 <= min(zs) or z0 >= max(zs):
            ck.fail(key, f"[{z0:g}, {z1:g}] m lies off the planform (z from {min(zs):g} to {max(zs):g} m)")
        return planforms.band(length, z0, z1, full)
    w = ck.number(lay["rails"], key, positive=True)
    if w >= 0.5 * (max(zs) - min(zs)):
        ck.fail(key, f"{w:g} m: a rail is narrower than half the span ({0.5 * (max(zs) - min(zs)):g} m); "
                     "a ply across the whole span needs no rails")
    return planforms.rails(planform.outline, length, w, full)


def _pool(ck: Checker, p: dict, user_pool: dict, model: str) -> Pool:
    """`pool`: its size and its sides."""
    L = ck.number(p["length"], "pool.length", positive=True)
    H = ck.number(p["depth"], "pool.depth", positive=True)
    b = p["boundaries"]
    if model == "2d":      # (a resolved 2D config carries their defaults: only other values are refused)
        if user_pool.get("width", DEFAULTS["pool"]["width"]) != DEFAULTS["pool"]["width"]:
            ck.fail("pool.width", "only for model: 3d (the 2D pool has no width)")
        for k in ("front", "back"):
            if (user_pool.get("boundaries") or {}).get(k, "rigid") != "rigid":
                ck.fail(f"pool.boundaries.{k}", "only for model: 3d (the 2D pool has no front or back)")
    W = ck.number(p["width"], "pool.width", positive=True) if model == "3d" else None
    bounds = {s: ck.choice(b[s], f"pool.boundaries.{s}", BOUNDARY_KINDS) for s in (SIDES if model == "2d" else SIDES_3D)}
    return Pool(L, H, bounds, W)


def _placement(ck: Checker, f: dict, pool: Pool, plies: list[Ply], planform: Planform | None,
               model: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """`fin.root` (the bottom-left corner of ply 1 in the pool) and `fin.pivot` (the ankle)."""
    L, H = pool.length, pool.depth
    height = sum(p.thickness for p in plies)
    root = ck.point(f["root"], "fin.root", "center")
    if root is None:
        root = ((L - plies[0].length) / 2, H / 2 - height / 2)
    x0, y0 = root
    if model == "2d" and not (0 < x0 and x0 + plies[0].length < L and 0 < y0 and y0 + height < H):
        if height > THICK * plies[0].length:
            # a thickness in mm for m (the seed's 5.8 mm is 0.7 % of its 0.8 m)
            given = [i for i, lay in enumerate(f["layers"]) if "thickness" in lay]
            ck.fail(f"fin.layers[{given[0]}].thickness" if given else "fin.thickness",
                    f"the plies are {height:g} m thick, over {THICK:.0%} of the fin's length {plies[0].length:g} m, "
                    "and do not fit the pool: thicknesses are in metres (5.8e-3 for 5.8 mm)")
        ck.fail("fin.root", f"the fin [{x0:g}, {x0 + plies[0].length:g}] x [{y0:g}, {y0 + height:g}] m "
                            f"must lie inside the pool [0, {L:g}] x [0, {H:g}] m without touching a side")
    pivot = _pivot(ck, f["pivot"], (x0, y0 + height / 2), plies[0].length if planform is None else planform.length)
    return (x0, y0), pivot


def _mesh_sizes(ck: Checker, m: dict, user_mesh: dict, model: str, plies: list[Ply],
                planform: Planform | None) -> MeshSizes:
    """`mesh`: the element sizes on the fin and in the pool."""
    thinnest = min(p.thickness for p in plies)
    if m["fin_size"] == "auto":
        # 2D: two elements through the thinnest ply; 3D: the plate's element size in its plane.
        fin_size = thinnest / 2 if model == "2d" else planform.length / 32
    else:
        fin_size = ck.number(m["fin_size"], "mesh.fin_size", positive=True)
        if model == "2d" and fin_size > thinnest:
            ck.fail("mesh.fin_size", f"{fin_size:g} m is larger than the thinnest ply "
                                     f"({thinnest:g} m): at least one element through every ply")
    if model == "3d" and "far_size" not in user_mesh:
        m["far_size"] = "auto"
    if m["far_size"] == "auto":
        # 2D: 0.1 m. 3D: half the planform's larger side; the pool's elements grow from the plate
        # by far_slope whatever far_size is, which decides only the cost far away.
        far = 0.1 if model == "2d" else max(fin_size, 0.5 * max(max(c) - min(c) for c in zip(*planform.outline)))
    else:
        far = ck.number(m["far_size"], "mesh.far_size", positive=True)
    if far < fin_size:
        ck.fail("mesh.far_size", f"must not be smaller than fin_size ({fin_size:g} m)")
    grading = ck.number(m["grading"], "mesh.grading", positive=True)
    for k in ("edge_refine", "edge_slope", "far_slope"):
        if model == "2d" and user_mesh.get(k, DEFAULTS["mesh"][k]) != DEFAULTS["mesh"][k]:
            ck.fail(f"mesh.{k}", "only for model: 3d (the 3D pool's grading from the plate and at its outline)")
    if model == "3d" and user_mesh.get("grading", DEFAULTS["mesh"]["grading"]) != DEFAULTS["mesh"]["grading"]:
        ck.fail("mesh.grading", "the 2D strip's; the 3D pool's elements grow from the plate by mesh.far_slope "
                                "(m per m of distance) up to mesh.far_size")
    far_slope = ck.number(m["far_slope"], "mesh.far_slope", positive=True)
    edge_refine = ck.number(m["edge_refine"], "mesh.edge_refine", positive=True)
    if edge_refine < 1:
        ck.fail("mesh.edge_refine", f"{edge_refine:g}: at least 1 (the outline's elements are fin_size / edge_refine)")
    edge_slope = ck.number(m["edge_slope"], "mesh.edge_slope", positive=True)
    return MeshSizes(fin_size, far, grading, edge_refine, edge_slope, far_slope)


def _modal(ck: Checker, md: dict) -> tuple[int, tuple[str, ...]]:
    """`modal`: how many modes, in which media."""
    modes = ck.integer(md["modes"], "modal.modes", 1)
    media = md["media"]
    if isinstance(media, str):
        media = [media]
    if not isinstance(media, list) or not media:
        ck.fail("modal.media", f"expected a list of {', '.join(MEDIA)}")
    return modes, tuple(ck.choice(x, f"modal.media[{i}]", MEDIA) for i, x in enumerate(media))


def _dynamic(ck: Checker, d: dict) -> Dynamic:
    """`dynamic`: the kick, the time stepping and the damping of `fin dynamic`."""
    kinematics = _kinematics(ck, d["kinematics"], "dynamic.kinematics")
    duration = ck.number(d["duration"], "dynamic.duration", positive=True)
    dt = ck.number(d["time_step"], "dynamic.time_step", positive=True)
    if dt >= duration:
        ck.fail("dynamic.time_step", f"must be below dynamic.duration ({duration:g} s)")
    return Dynamic(
        kinematics, duration, dt,
        ck.choice(d["scheme"], "dynamic.scheme", ("newmark", "generalized-alpha")),
        ck.number(d["rho_inf"], "dynamic.rho_inf", lo=0, hi=1),
        ck.choice(d["start"], "dynamic.start", ("quasi-static", "rest")),
        ck.number(d["damping"]["mass"], "dynamic.damping.mass", nonneg=True),
        ck.number(d["damping"]["stiffness"], "dynamic.damping.stiffness", nonneg=True),
        ck.integer(d["save_every"], "dynamic.save_every", 1),
        ck.choice(d["solver"], "dynamic.solver", ("reduced", "full")),
        ck.number(d["tolerance"], "dynamic.tolerance", lo=0, hi=1, lo_open=True, hi_open=True),
    )


def _static(ck: Checker, st: dict) -> StaticLoads:
    """`static`: the loads of `fin static`."""
    tf = st["tip_force"]
    if not isinstance(tf, (list, tuple)) or len(tf) != 2:
        ck.fail("static.tip_force", "expected a force [F_x, F_y] in N per metre of span")
    if not isinstance(st["gravity"], bool):
        ck.fail("static.gravity", f"expected true or false, got {_typename(st['gravity'])}")
    return StaticLoads((ck.number(tf[0], "static.tip_force[0]"), ck.number(tf[1], "static.tip_force[1]")),
                       ck.number(st["pressure"], "static.pressure"), st["gravity"],
                       ck.number(st["tip_moment"], "static.tip_moment"))


def _swim(ck: Checker, cfg: dict, model: str) -> tuple[Swim, Swimmer]:
    """`swim` (the stream, the wake, the kick of `fin swim`) and `swimmer`."""
    sw = cfg["swim"]

    def auto_int(key, lo, hi):
        v = sw[key]
        if v == "auto":
            return None
        if isinstance(v, bool) or not isinstance(v, int):
            ck.fail(f"swim.{key}", f"expected auto or a whole number, got {_typename(v)}"
                                   + (f" {v!r}" if isinstance(v, str) else ""))
        if not lo <= v <= hi:
            ck.fail(f"swim.{key}", f"{v}: must be from {lo} to {hi}")
        return int(v)

    if sw["speed"] is None:
        ck.fail("swim.speed", "required: the swimming speed U [m/s], above 0, or self-propelled")
    self_propelled = sw["speed"] == "self-propelled"
    if isinstance(sw["speed"], str) and not self_propelled:
        ck.fail("swim.speed", f"expected a speed [m/s] or self-propelled, got {sw['speed']!r}")
    swimmer = _swimmer(ck, cfg["swimmer"], model, self_propelled)
    power = None
    if sw["power"] is not None:
        power = ck.number(sw["power"], "swim.power", positive=True)
        if not self_propelled:
            ck.fail("swim.power", "needs swim.speed: self-propelled (the speed an ankle power gives)")
    if not isinstance(sw["leading_edge_suction"], bool):
        ck.fail("swim.leading_edge_suction", f"expected true or false, got {_typename(sw['leading_edge_suction'])}")
    given = {k: v for k, v in sw["kinematics"].items() if v is not None}
    swim_kin = _kinematics(ck, {**cfg["dynamic"]["kinematics"], **given}, "swim.kinematics") if given else None
    speed = SELF_PROPELLED_START if self_propelled else ck.number(sw["speed"], "swim.speed", positive=True)
    swim = Swim(speed, auto_int("cycles", 1, 1000),
                auto_int("steps_per_cycle", 8, 100000), ck.choice(sw["wake"], "swim.wake", WAKES),
                sw["leading_edge_suction"], ck.choice(sw["friction"], "swim.friction", FRICTIONS),
                auto_int("panels", 2, 200), ck.integer(sw["basis"], "swim.basis", 1), swim_kin,
                ck.number(sw["wake_length"], "swim.wake_length", positive=True), self_propelled, power,
                ck.choice(sw["structure"], "swim.structure", STRUCTURES))
    if swim.structure == "condensed" and model != "3d":
        ck.fail("swim.structure", "condensed is the 3D plate's (the strip's reduced fin checks within 0.07 % of its "
                                  "full plies): auto or reduced")
    return swim, swimmer
