"""fin fit: material (and water) constants identified from measured frequencies and deflections.

Measurements d_i with standard deviations sigma_i, the model's m_i(p) for parameters p (case
key paths under `materials.` or `water.`), shared by every fin measured (a family of layups
from one prepreg): weighted least squares

    min_p  sum_i ((m_i(p) - d_i) / sigma_i)^2      within the bounds of each p_j

by scipy's trust-region reflective `least_squares`, with the Jacobian from sensitivities
rather than re-solving per parameter:

- vacuum frequency, mass-normalised phi:   d omega^2 = phi^T (dK - omega^2 dM) phi
- water frequency, right vector x = (u, p), left y = (u, p / omega^2):
      d omega^2 = y^T (dK_g - omega^2 dM_g) x / (y^T M_g x),  dK_g = diag(dK, dH), dM_g = diag(dM, dQ)
- static tip deflection delta = -e_tip^T u, K u = f:   d delta = w^T (dK u - df),  K w = e_tip

K and M are linear in each ply's plane stiffness D and density rho, so dK/dp_j is an assembly
of dD/dp_j (central differences of the 3 x 3 D of the ply's constants, whatever they are given
by: orthotropic, micromechanics), dM/dp_j one of drho/dp_j; H and Q scale as 1 / rho0 and
1 / (rho0 c0^2). Modes are followed by shape (MAC against the first solve's), so that "mode 2"
stays the same mode as the constants move; a water mode's number counts fin modes only.

Standard errors: Cov = (J^T J)^-1 of the sigma-weighted Jacobian at the solution (the sigmas
taken as the measurements' true standard deviations). A parameter the data do not determine
(a singular value of the Jacobian scaled by the parameter values below 1e-6 of the largest,
or a standard error larger than the value) is named in a warning.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg as la
import yaml

from . import modal
from .config import ConfigError, Case, Checker, join_key, read_yaml, get_path, load_case, path_keys, with_values
from .model import G, System

MEASUREMENT_KEYS = ("case", "medium", "mode", "frequency", "sigma", "static", "deflection")
TWO_PI = 2 * np.pi
SINGULAR = 1e-6


# ----------------------------------------------------------------------------- the fit file

@dataclass(frozen=True)
class Parameter:
    path: str
    lo: float
    hi: float
    start: float | None


@dataclass(frozen=True)
class Measurement:
    case: Path                  # the case file
    kind: str                   # vacuum | water | static
    mode: int                   # 1-based (fin modes in water); 0 for static
    value: float                # Hz, or m (the tip's deflection, downwards positive)
    sigma: float
    key: str                    # measurements[i], for messages

    @property
    def label(self) -> str:
        if self.kind == "static":
            return f"{self.case.stem} static tip deflection"
        return f"{self.case.stem} {self.kind} mode {self.mode}"

    @property
    def units(self) -> str:
        return "m" if self.kind == "static" else "Hz"


@dataclass
class FitFile:
    source: str
    parameters: list[Parameter]
    measurements: list[Measurement]
    cases: dict = field(default_factory=dict)      # case path -> Case


def load_fit(case_path: str | Path, path: str | Path, overrides: dict | None = None) -> FitFile:
    """Read and check a measurement file; `case_path` is the case of measurements without
    `case:`, other cases are relative to the measurement file; `overrides` apply to each."""
    path = Path(path)
    source = str(path)
    data = read_yaml(path, source)
    ck = Checker(source)
    ck.keys(data, ["parameters", "measurements"], "")
    for k in ("parameters", "measurements"):
        if k not in data:
            ck.fail(k, "required")
    pars = []
    if not isinstance(data["parameters"], dict) or not data["parameters"]:
        ck.fail("parameters", "expected a mapping of case key paths to {from, to}")
    for p, spec in data["parameters"].items():
        key = f"parameters.{p}"
        try:
            keys = path_keys(p)
        except ValueError as e:
            ck.fail(key, str(e))
        if keys[0] not in ("materials", "water"):
            ck.fail(key, "fin fit identifies material and water constants (materials.*, water.*); "
                         "a key that changes the geometry needs fin sweep or fin optimize")
        ck.keys(spec, ["from", "to", "start"], key)
        lo, hi = ck.bounds(spec, key)
        start = None
        if "start" in spec:
            start = ck.number(spec["start"], join_key(key, "start"), lo=lo, hi=hi)
        pars.append(Parameter(p, lo, hi, start))
    meas = data["measurements"]
    if not isinstance(meas, list) or not meas:
        ck.fail("measurements", "expected a list of measurements")
    cases: dict = {}
    out = []
    for i, m in enumerate(meas):
        key = f"measurements[{i}]"
        ck.keys(m, MEASUREMENT_KEYS, key)
        cpath = Path(case_path) if "case" not in m else (path.parent / str(m["case"]))
        if cpath not in cases:
            if not cpath.exists():
                ck.fail(join_key(key, "case"), f"file not found ({cpath})")
            cases[cpath] = load_case(cpath, overrides)
        case = cases[cpath]
        sigma = ck.number(m.get("sigma"), join_key(key, "sigma"), positive=True) if "sigma" in m else \
            ck.fail(join_key(key, "sigma"), "required: the measurement's standard deviation")
        if "static" in m:
            if m["static"] != "tip":
                ck.fail(join_key(key, "static"), "the static measurement is 'tip' (the tip's deflection)")
            for bad in ("medium", "mode", "frequency"):
                if bad in m:
                    ck.fail(join_key(key, bad), "a static measurement has a deflection, not a frequency")
            if "deflection" not in m:
                ck.fail(join_key(key, "deflection"), "required: the tip's deflection under the case's static loads [m]")
            out.append(Measurement(cpath, "static", 0, ck.number(m["deflection"], join_key(key, "deflection")),
                                   sigma, key))
            continue
        for req in ("medium", "mode", "frequency"):
            if req not in m:
                ck.fail(join_key(key, req), "required")
        medium = ck.choice(m["medium"], join_key(key, "medium"), ("vacuum", "water"))
        mode = ck.integer(m["mode"], join_key(key, "mode"), 1)
        if mode > case.modes:
            ck.fail(join_key(key, "mode"), f"mode {mode} is beyond modal.modes ({case.modes}) of {cpath}")
        out.append(Measurement(cpath, medium, mode, ck.number(m["frequency"], join_key(key, "frequency"), positive=True),
                               sigma, key))
    for prm in pars:
        for cpath, case in cases.items():
            try:
                value = get_path(case.resolved, prm.path)
            except KeyError:
                ck.fail(f"parameters.{prm.path}", f"{cpath} has no such key (its materials: "
                        + ", ".join(f"{n}: {next(iter(v))}" for n, v in case.resolved["materials"].items()) + ")")
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                ck.fail(f"parameters.{prm.path}", f"{cpath} holds {value!r} there, not a number")
    return FitFile(source, pars, out, cases)


# ----------------------------------------------------------------------------- the model

class FinModel:
    """One fin (case) whose constants move: its matrices for a parameter vector, its
    predictions, and their derivatives."""

    def __init__(self, case: Case, system: System, parameters: list[Parameter]):
        self.case, self.sys, self.parameters = case, system, parameters
        self.base_water = system.water
        self.ref_shapes: dict = {}
        self.solves = {"eigen": 0, "linear": 0}
        self._rhs = None

    def case_at(self, p: np.ndarray) -> Case:
        return with_values(self.case, {prm.path: float(v) for prm, v in zip(self.parameters, p)})

    def update(self, p: np.ndarray) -> None:
        """The system's K, M (the model's `set_constants`) and H, Q, B at parameters p."""
        s, c = self.sys, self.case_at(p)
        s.set_constants(c)
        if s.has_water:
            rho0, c0 = self.case.water_density, self.case.sound_speed
            s.water = self.base_water.with_constants(rho0 / c.water_density, rho0 * c0 / (c.water_density * c.sound_speed),
                                                     rho0 * c0 ** 2 / (c.water_density * c.sound_speed ** 2))
        s.drop_factors()

    def derivatives(self, p: np.ndarray):
        """Per parameter: (dK, dM, dH, dQ, d weight load) at p: the model's central differences
        in the constants (`System.constant_derivatives`) and closed forms for the water."""
        s = self.sys
        c = self.case_at(p)
        rho0, c0 = c.water_density, c.sound_speed
        out = []
        for j, prm in enumerate(self.parameters):
            h = 1e-6 * max(abs(p[j]), 1e-30)
            up, dn = p.copy(), p.copy()
            up[j] += h
            dn[j] -= h
            cu, cd = self.case_at(up), self.case_at(dn)
            dK, dM, dW = s.constant_derivatives(cu, cd, h)
            dr0, dc0 = (cu.water_density - cd.water_density) / (2 * h), (cu.sound_speed - cd.sound_speed) / (2 * h)
            dH = dQ = None
            if s.has_water and (dr0 or dc0):
                dH = s.H * (-dr0 / rho0)                               # H ~ 1 / rho0
                dQ = s.Q * (-dr0 / rho0 - 2 * dc0 / c0)                 # Q ~ 1 / (rho0 c0^2)
            out.append((dK, dM, dH, dQ, dW))
        return out

    # -- predictions

    def vacuum(self, k: int):
        self.solves["eigen"] += 1
        return modal.solve_vacuum(self.sys, k)

    def water(self, k: int):
        self.solves["eigen"] += 1
        return modal.solve_water(self.sys, k)

    def static(self):
        """The tip deflection (downwards positive) under the case's static loads, u and the
        adjoint w (K w = e_tip), and the full load vector."""
        s, st = self.sys, self.case.static
        f = s.static_load(st.tip_force, st.pressure, st.gravity, st.tip_moment)
        lu = s.factor("K")
        u = lu.solve(f[s.u_free])
        ix, iy = s.tip_dofs()
        e = np.zeros(s.n_u)
        e[iy] = 1.0
        w = lu.solve(e)
        self.solves["linear"] += 2
        return -u[iy], u, w


def mac(a: np.ndarray, b: np.ndarray, M) -> float:
    """Modal assurance criterion of two shapes in the mass inner product."""
    return float((a @ (M @ b)) ** 2 / ((a @ (M @ a)) * (b @ (M @ b))))


def _match(model: FinModel, medium: str, mode: int, u: np.ndarray, candidates: np.ndarray) -> int:
    """The column of `u` (among `candidates`) that is the measured mode: by MAC against the
    shape this mode had at the first solve (then the mode-number's own column)."""
    key = (medium, mode)
    if key not in model.ref_shapes:
        j = int(candidates[mode - 1])
        model.ref_shapes[key] = u[:, j].copy()
        return j
    ref = model.ref_shapes[key]
    macs = [mac(ref, u[:, j], model.sys.M) for j in candidates]
    return int(candidates[int(np.argmax(macs))])


# ----------------------------------------------------------------------------- the fit

@dataclass
class FitResult:
    parameters: list[Parameter]
    start: np.ndarray
    values: np.ndarray
    std: np.ndarray
    correlation: np.ndarray
    measurements: list[Measurement]
    model_values: np.ndarray
    residuals: np.ndarray              # model - measured, in units
    chi2: float
    singular_values: np.ndarray        # of the Jacobian scaled by the parameter values
    undetermined: list[str]            # warnings
    evaluations: int
    solves: dict
    time: float
    success: bool
    message: str


class Evaluator:
    """The measurements' predictions m(p) and their Jacobian dm/dp (physical units) at any
    parameter vector p; the last solve is kept, so that the Jacobian at the same p reuses it."""

    def __init__(self, fitfile: FitFile, prepare, status=None):
        say = status or (lambda m: None)
        self.fitfile = fitfile
        self.meas = fitfile.measurements
        self.models = {}
        for cpath, case in fitfile.cases.items():
            water = any(m.case == cpath and m.kind == "water" for m in self.meas)
            say(f"meshing and assembling {case.name}")
            self.models[cpath] = FinModel(case, prepare(case, water), fitfile.parameters)
        self.evaluations = 0
        self._state: dict = {}

    @property
    def solves(self) -> dict:
        return {k: sum(m.solves[k] for m in self.models.values()) for k in ("eigen", "linear")}

    def start(self) -> np.ndarray:
        first = next(iter(self.models.values())).case
        return np.array([prm.start if prm.start is not None else float(get_path(first.resolved, prm.path))
                         for prm in self.fitfile.parameters])

    def _solve(self, p: np.ndarray) -> dict:
        key = np.asarray(p, float).tobytes()
        if self._state.get("key") == key:
            return self._state
        meas = self.meas
        self.evaluations += 1
        values, sols = np.empty(len(meas)), {}
        for cpath, fm in self.models.items():
            mine = [i for i, m in enumerate(meas) if m.case == cpath]
            fm.update(p)
            kinds = {meas[i].kind for i in mine}
            if "vacuum" in kinds:
                k = max(meas[i].mode for i in mine if meas[i].kind == "vacuum")
                sols[cpath, "vacuum"] = fm.vacuum(min(k + 2, fm.sys.n_u - 2))
            if "water" in kinds:
                k = max(meas[i].mode for i in mine if meas[i].kind == "water")
                sols[cpath, "water"] = fm.water(min(k + 4, fm.sys.n_u - 2))
            if "static" in kinds:
                sols[cpath, "static"] = fm.static()
            for i in mine:
                m = meas[i]
                if m.kind == "static":
                    values[i] = sols[cpath, "static"][0]
                    continue
                r = sols[cpath, m.kind]
                cand = np.arange(len(r.omega2)) if m.kind == "vacuum" else np.flatnonzero(r.fin_energy_fraction > 0.5)
                if m.mode > len(cand):
                    raise modal.SolverError(f"{m.key}: the model has only {len(cand)} {m.kind} fin modes")
                sols[i] = _match(fm, m.kind, m.mode, r.u, cand)
                values[i] = np.sqrt(r.omega2[sols[i]]) / TWO_PI
        self._state = {"key": key, "p": np.array(p, float), "values": values, "sols": sols, "jac": None}
        return self._state

    def values(self, p: np.ndarray) -> np.ndarray:
        return self._solve(p)["values"]

    def jacobian(self, p: np.ndarray) -> np.ndarray:
        """dm_i / dp_j at p (the sensitivities of the module's header)."""
        st = self._solve(p)
        if st["jac"] is not None:
            return st["jac"]
        sols, meas = st["sols"], self.meas
        jac = np.zeros((len(meas), len(self.fitfile.parameters)))
        for cpath, fm in self.models.items():
            s = fm.sys
            ders = fm.derivatives(st["p"])
            for i in (i for i, m in enumerate(meas) if m.case == cpath):
                m = meas[i]
                if m.kind == "static":
                    _, u, w = sols[cpath, "static"]
                    for j, (dK, dM, dH, dQ, dW) in enumerate(ders):
                        dr = np.zeros(s.n_u)
                        if dK is not None:
                            dr += dK @ u
                        if dW is not None and fm.case.static.gravity:
                            dr -= (-G * dW)[s.u_free]
                        jac[i, j] = w @ dr          # d delta = -e^T du, du = -K^-1 (dK u - df)
                    continue
                r, j0 = sols[cpath, m.kind], sols[i]
                w2, u = r.omega2[j0], r.u[:, j0]
                pv = r.p[:, j0] if r.p is not None else None
                denom = u @ (s.M @ u)                       # y^T M_g x
                if pv is not None:
                    denom += (pv / w2) @ (s.Q @ pv - s.C.T @ u)
                for j, (dK, dM, dH, dQ, dW) in enumerate(ders):
                    num = 0.0                               # y^T (dK_g - w2 dM_g) x
                    if dK is not None:
                        num += u @ (dK @ u)
                    if dM is not None:
                        num -= w2 * (u @ (dM @ u))
                    if pv is not None and dH is not None:
                        num += (pv / w2) @ (dH @ pv) - w2 * ((pv / w2) @ (dQ @ pv))
                    jac[i, j] = (num / denom) / (2 * TWO_PI * np.sqrt(w2))      # f = sqrt(w2) / 2 pi
        st["jac"] = jac
        return jac


def fit(fitfile: FitFile, prepare, status=None) -> FitResult:
    """Least-squares fit of `fitfile`. prepare(case, water) -> System of a case (mesh,
    assembly)."""
    say = status or (lambda m: None)
    t0 = time.perf_counter()
    pars, meas = fitfile.parameters, fitfile.measurements
    ev = Evaluator(fitfile, prepare, status)
    start = ev.start()
    for prm, v in zip(pars, start):
        if not prm.lo <= v <= prm.hi:
            raise ConfigError(fitfile.source, f"parameters.{prm.path}",
                              f"the start value {v:g} (the case's) lies outside [{prm.lo:g}, {prm.hi:g}]; "
                              "give start: or other bounds")
    scale = np.abs(start)
    scale[scale == 0] = 1.0
    sig = np.array([m.sigma for m in meas])
    data = np.array([m.value for m in meas])

    def residual(x):
        return (ev.values(x * scale) - data) / sig

    def jacobian(x):
        return ev.jacobian(x * scale) * scale[None, :] / sig[:, None]

    from scipy.optimize import least_squares

    say(f"fitting {len(pars)} parameters to {len(meas)} measurements")
    # The predictions carry the round-off of the eigen and static solves (~1e-8 of themselves):
    # steps below 1e-7 of a parameter, far below any standard error, only chase that noise.
    sol = least_squares(residual, start / scale, jac=jacobian, bounds=([p.lo for p in pars] / scale,
                                                                        [p.hi for p in pars] / scale),
                        method="trf", x_scale="jac", ftol=1e-8, xtol=1e-7, gtol=1e-8, max_nfev=100)
    x = sol.x
    p = x * scale
    values = ev.values(p)
    J = jacobian(x) / scale[None, :]            # d r / d p, physical units
    Js = J * p[None, :]                         # scaled by the values: relative sensitivities
    sv = la.svd(Js, compute_uv=False)
    _, _, Vt = la.svd(Js)
    undetermined, lost = [], []
    for k, s_k in enumerate(sv):
        if s_k < SINGULAR * sv[0]:
            j = int(np.argmax(np.abs(Vt[k])))
            lost.append(j)
            undetermined.append(f"{pars[j].path} is not determined by the measurements (a singular value of the "
                                f"scaled Jacobian is {s_k / sv[0]:.1e} of the largest)")
    # Cov = (J^T J)^-1, formed from the relative sensitivities (columns of one size; in SI the
    # columns of a modulus and a density differ by 1e7) and scaled back.
    cov = np.linalg.pinv(Js.T @ Js, rcond=SINGULAR ** 2) * np.outer(p, p)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    std[lost] = np.inf                   # the pseudo-inverse would report 0 for them
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    for j, prm in enumerate(pars):
        if std[j] > abs(p[j]) and not any(u.startswith(prm.path + " ") for u in undetermined):
            undetermined.append(f"{prm.path} is weakly determined: its standard error {std[j]:.3g} is larger than "
                                f"its value {p[j]:.3g}")
    return FitResult(pars, start, p, std, corr, meas, values, values - data, float(np.sum(((values - data) / sig) ** 2)),
                     sv / sv[0], undetermined, ev.evaluations, ev.solves, time.perf_counter() - t0, bool(sol.success),
                     sol.message)


# ----------------------------------------------------------------------------- output

def fitted_config(case: Case, result: FitResult) -> dict:
    """The case's resolved config with the fitted values, named <name>-fitted."""
    data = copy.deepcopy(case.resolved)
    from .config import set_path

    for prm, v in zip(result.parameters, result.values):
        set_path(data, prm.path, float(v))
    data["name"] = f"{case.name}-fitted"
    return data


def summary(result: FitResult) -> dict:
    """The fit as plain data (written beside the fitted cases)."""
    return {
        "parameters": {prm.path: {"value": float(v), "std_error": float(s), "start": float(s0)}
                       for prm, v, s, s0 in zip(result.parameters, result.values, result.std, result.start)},
        "correlation": [[float(c) for c in row] for row in result.correlation],
        "measurements": [{"what": m.label, "measured": m.value, "model": float(v), "units": m.units,
                          "residual": float(r), "residual_sigmas": float(r / m.sigma)}
                         for m, v, r in zip(result.measurements, result.model_values, result.residuals)],
        "chi2": result.chi2, "evaluations": result.evaluations, "solves": result.solves,
        "warnings": result.undetermined,
    }


def format_result(result: FitResult) -> str:
    lines = [f"{'parameter':<40} {'start':>12} {'fitted':>12} {'std error':>11} {'rel.':>7}"]
    for prm, s0, v, s in zip(result.parameters, result.start, result.values, result.std):
        lines.append(f"{prm.path:<40} {s0:>12.5g} {v:>12.5g} {s:>11.3g} {s / abs(v) if v else math.inf:>7.1%}")
    if len(result.parameters) > 1:
        lines.append("correlation:")
        for prm, row in zip(result.parameters, result.correlation):
            lines.append(f"  {prm.path:<38} " + " ".join(f"{c:>8.4f}" for c in row))
    lines.append(f"{'measurement':<40} {'measured':>12} {'model':>12} {'residual':>11} {'sigmas':>7}")
    for m, v, r in zip(result.measurements, result.model_values, result.residuals):
        lines.append(f"{m.label:<40} {m.value:>12.6g} {v:>12.6g} {r:>11.3g} {r / m.sigma:>7.2f}  [{m.units}]")
    lines.append(f"chi^2 {result.chi2:.3g} for {len(result.measurements)} measurements and "
                 f"{len(result.parameters)} parameters; {result.evaluations} evaluations, "
                 f"{result.solves['eigen']} eigen-solves, {result.solves['linear']} linear solves, {result.time:.1f} s")
    return "\n".join(lines)


def write_outputs(result: FitResult, fitfile: FitFile, out_dir: str | Path) -> list[Path]:
    """<name>.fitted.yaml for each case, and <measurements>.fit.yaml with the fit itself."""
    from . import files

    out = Path(out_dir)
    files.check_writable(out, directory=True)
    written = []
    for cpath, case in fitfile.cases.items():
        path = out / f"{case.name}.fitted.yaml"
        text = (f"# {case.name} with the constants fitted by fin fit to {fitfile.source}\n"
                + yaml.safe_dump(fitted_config(case, result), sort_keys=False))
        files.write_bytes(path, text.encode())
        written.append(path)
    path = out / f"{Path(fitfile.source).stem}.fit.yaml"
    files.write_bytes(path, yaml.safe_dump(summary(result), sort_keys=False).encode())
    written.append(path)
    return written
