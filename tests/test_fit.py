"""fin fit: sensitivities against finite differences, recovery of known constants, what the
data cannot determine, and bad measurement files."""

import functools
import subprocess
import sys

import numpy as np
import pytest
import yaml

from fincli import fit
from fincli.config import load_case
from fincli.geometry import build_mesh
from fincli.strip.system import assemble

TRUTH = {"E1": 24.18e9, "E2": 7.5912e9, "density": 1650.0}
MATERIAL = """materials:
  ply:
    orthotropic: {E1: 24.18e9, E2: 7.5912e9, E3: 7.5912e9, G12: 2.9414e9, G13: 2.9414e9, G23: 3.0316e9,
                  nu12: 0.252, nu13: 0.252, nu23: 0.252, density: 1650}
mesh: {fin_size: 2.9e-3, far_size: 0.4}
modal: {modes: 4, media: [vacuum, water]}
"""
MEASURED = [{"case": "A.yaml", "medium": "vacuum", "mode": 1},
            {"case": "A.yaml", "medium": "vacuum", "mode": 2},
            {"case": "A.yaml", "medium": "vacuum", "mode": 3},
            {"case": "B.yaml", "medium": "vacuum", "mode": 1},
            {"case": "B.yaml", "medium": "vacuum", "mode": 2},
            {"case": "A.yaml", "static": "tip"},
            {"case": "B.yaml", "static": "tip"}]


@functools.lru_cache(maxsize=None)
def _mesh(path):
    return build_mesh(load_case(path))


def prepare(case, water):
    """A fresh system of the case, on a mesh built once per case file."""
    return assemble(case, _mesh(case.source), water=water)


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    """Two fins of one orthotropic ply: A = 0/90, B = 90/0 (0.8 and 0.6 m)."""
    d = tmp_path_factory.mktemp("fit")
    (d / "mat.yaml").write_text(MATERIAL)
    for name, (a, b) in (("A", (0, 90)), ("B", (90, 0))):
        (d / f"{name}.yaml").write_text(f"extends: mat.yaml\nname: {name}\nfin:\n  layers:\n"
                                        f"    - {{length: 0.8, angle: {a}}}\n    - {{length: 0.6, angle: {b}}}\n")
    return d


def fit_file(d, measurements, parameters, name="meas.yaml"):
    """Write and read a measurement file; measurements without a value get 1.0 (and sigma 1)."""
    meas = []
    for m in measurements:
        m = dict(m)
        m.setdefault("sigma", 1.0)
        m.setdefault("deflection" if "static" in m else "frequency", 1.0)
        meas.append(m)
    (d / name).write_text(yaml.safe_dump({"parameters": parameters, "measurements": meas}, sort_keys=False))
    return fit.load_fit(d / "A.yaml", d / name)


def ortho(bounds=(0.3, 3.0), start=None):
    return {f"materials.ply.orthotropic.{k}": dict({"from": v * bounds[0], "to": v * bounds[1]},
                                                   **({"start": float(start[i])} if start is not None else {}))
            for i, (k, v) in enumerate(TRUTH.items())}


def test_sensitivities_against_finite_differences(cases):
    """The Jacobian of every kind of measurement (a vacuum frequency, two water frequencies,
    the static tip deflection) against central differences of the predictions, for a ply
    modulus, the ply density and the water density."""
    meas = [{"case": "A.yaml", "medium": "vacuum", "mode": 2}, {"case": "A.yaml", "medium": "water", "mode": 1},
            {"case": "A.yaml", "medium": "water", "mode": 2}, {"case": "A.yaml", "static": "tip"}]
    pars = {"materials.ply.orthotropic.E1": {"from": 1e10, "to": 5e10},
            "materials.ply.orthotropic.density": {"from": 1000, "to": 3000},
            "water.density": {"from": 500, "to": 2000}}
    ev = fit.Evaluator(fit_file(cases, meas, pars), prepare)
    p0 = ev.start()
    J = ev.jacobian(p0).copy()
    # Four-point differences with h = 1 % (truncation h^4 ~ 1e-8): the eigenvalues and the static
    # solve are accurate to ~1e-8 of themselves, which a step of 1e-4 would turn into 1e-4..1e-2.
    for j in range(len(p0)):
        h = 1e-2 * p0[j]

        def at(k):
            q = p0.copy()
            q[j] += k * h
            return ev.values(q)

        fd = (-at(2) + 8 * at(1) - 8 * at(-1) + at(-2)) / (12 * h)
        np.testing.assert_allclose(J[:, j], fd, rtol=1e-5, atol=1e-9 * np.abs(fd).max())
    assert np.all(J[[0, 3], 2] == 0) and np.all(J[1:3, 2] < 0)   # the water moves only the wet modes, down


def test_noisy_synthetic_recovery_and_the_standard_errors(cases):
    """Frequencies and tip deflections of two fins (0/90 and 90/0) computed from known E1, E2
    and density, 0.5 % noise with a fixed seed, fitted from a start 30 % off: every constant
    within 2 standard errors; over 20 further noisy sets the spread of the fitted values
    matches the reported standard errors within a factor of 2."""
    truth = np.array(list(TRUTH.values()))
    clean = fit.Evaluator(fit_file(cases, MEASURED, ortho(start=truth)), prepare).values(truth)
    rng = np.random.default_rng(2026)
    fitted, stds = [], []
    for rep in range(21):
        noisy = clean * (1 + 0.005 * rng.standard_normal(len(clean)))
        meas = [dict(m, **{"deflection" if "static" in m else "frequency": float(v)}, sigma=float(0.005 * c))
                for m, v, c in zip(MEASURED, noisy, clean)]
        start = truth * np.array([1.3, 0.7, 1.3]) if rep == 0 else truth
        r = fit.fit(fit_file(cases, meas, ortho(start=start)), prepare)
        assert r.success and not r.undetermined
        if rep == 0:
            assert np.all(np.abs(r.values - truth) < 2 * r.std), (r.values, truth, r.std)
        else:
            fitted.append(r.values)
            stds.append(r.std)
    ratio = np.std(fitted, axis=0, ddof=1) / np.mean(stds, axis=0)
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio


def test_water_density_is_undetermined_by_dry_frequencies(cases):
    meas = [{"case": "A.yaml", "medium": "vacuum", "mode": k, "frequency": f, "sigma": 0.01 * f}
            for k, f in ((1, 5.0), (2, 27.0))]
    pars = {"materials.ply.orthotropic.E1": {"from": 1e10, "to": 5e10}, "water.density": {"from": 500, "to": 2000}}
    r = fit.fit(fit_file(cases, meas, pars), prepare)
    assert len(r.undetermined) == 1 and r.undetermined[0].startswith("water.density is not determined")


def test_shear_modulus_from_bending_modes_is_weakly_determined(tmp_path):
    """A slender single 0-degree ply (L/h = 138): its first bending modes hardly feel the
    shear modulus of the fin's x-y plane, which for a 0-degree ply is G13 (material axis 1
    along the fin, 3 through the thickness; G12 is the spanwise shear, which the 2D model does
    not see at all), so G13 comes back with a standard error as large as itself, while E1 is
    sharp."""
    (tmp_path / "mat.yaml").write_text(MATERIAL)
    (tmp_path / "A.yaml").write_text("extends: mat.yaml\nname: S\nfin:\n  layers:\n    - {length: 0.8, angle: 0}\n")
    pars = {"materials.ply.orthotropic.E1": {"from": 1e10, "to": 5e10},
            "materials.ply.orthotropic.G13": {"from": 0.5e9, "to": 10e9}}
    ev = fit.Evaluator(fit_file(tmp_path, [{"medium": "vacuum", "mode": k} for k in (1, 2)], pars), prepare)
    f = ev.values(ev.start())
    meas = [{"medium": "vacuum", "mode": k, "frequency": float(v), "sigma": float(0.005 * v)} for k, v in zip((1, 2), f)]
    r = fit.fit(fit_file(tmp_path, meas, pars), prepare)
    rel = r.std / r.values
    assert rel[0] < 0.03 and rel[1] > 0.3, rel      # f ~ sqrt(E1): 0.5 % noise is 1 % on E1 per mode
    assert any(w.startswith("materials.ply.orthotropic.G13") for w in r.undetermined)


def test_wet_frequencies_identify_the_water_density(cases):
    truth = np.array([24.18e9, 1000.0])
    pars = {"materials.ply.orthotropic.E1": {"from": 1e10, "to": 5e10, "start": 2.0e10},
            "water.density": {"from": 500, "to": 2000, "start": 1300.0}}
    shape = [{"case": "A.yaml", "medium": "vacuum", "mode": 1}, {"case": "A.yaml", "medium": "water", "mode": 1},
             {"case": "A.yaml", "medium": "water", "mode": 2}]
    ev = fit.Evaluator(fit_file(cases, shape, pars), prepare)
    f = ev.values(truth)
    meas = [dict(m, frequency=float(v), sigma=float(1e-3 * v)) for m, v in zip(shape, f)]
    r = fit.fit(fit_file(cases, meas, pars), prepare)
    np.testing.assert_allclose(r.values, truth, rtol=1e-6)


BAD = [
    ("parameters: {materials.ply.orthotropic.E1: {from: 1.0e10, to: 5.0e10}}\nmeasurements:\n"
     "  - {medium: vacuum, mode: 1, frequency: 5.0, sigma: 0.1, colour: red}\n", "measurements[0].colour", "unknown key"),
    ("parameters: {materials.ply.orthotropic.E1: {from: 1.0e10, to: 5.0e10}}\nmeasurements:\n"
     "  - {medium: vacuum, mode: 9, frequency: 5.0, sigma: 0.1}\n", "measurements[0].mode", "modal.modes"),
    ("parameters: {materials.ply.orthotropic.E1: {from: 1.0e10, to: 5.0e10}}\nmeasurements:\n"
     "  - {medium: vacuum, mode: 1, frequency: 5.0, sigma: -0.1}\n", "measurements[0].sigma", "> 0"),
    ("parameters: {materials.ply.orthotropic.E1: {from: 5.0e10, to: 1.0e10}}\nmeasurements:\n"
     "  - {medium: vacuum, mode: 1, frequency: 5.0, sigma: 0.1}\n", "parameters.materials.ply.orthotropic.E1", "wrong way"),
    ("parameters:\n  fin.layers[0].length: {from: 0.5, to: 1.0}\nmeasurements:\n"
     "  - {medium: vacuum, mode: 1, frequency: 5.0, sigma: 0.1}\n", "parameters.fin.layers[0].length", "geometry"),
    ("parameters: {materials.ply.micromechanics.fiber_fraction: {from: 0.4, to: 0.7}}\nmeasurements:\n"
     "  - {medium: vacuum, mode: 1, frequency: 5.0, sigma: 0.1}\n", "parameters.materials.ply.micromechanics", "no such key"),
    ("parameters: {materials.ply.orthotropic.E1: {from: 1.0e10, to: 5.0e10}}\nmeasurements:\n"
     "  - {static: tip, sigma: 0.001}\n", "measurements[0].deflection", "required"),
]


@pytest.mark.parametrize("text, key, words", BAD)
def test_bad_measurement_file_is_one_line_exit_2(cases, tmp_path, text, key, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    r = subprocess.run([sys.executable, "-m", "fincli", "fit", cases / "A.yaml", path, "--mesh-dir", tmp_path / "m"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = [line for line in r.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and f"{path}: {key}" in lines[0] and words in lines[0], r.stderr
    assert not (tmp_path / "m").exists()


def test_fin_fit_writes_cases_that_fin_takes(cases, tmp_path):
    truth = np.array(list(TRUTH.values()))
    ev = fit.Evaluator(fit_file(cases, MEASURED[:2] + MEASURED[5:6], ortho(start=truth)), prepare)
    f = ev.values(truth)
    meas = [dict(m, **{"deflection" if "static" in m else "frequency": float(v)}, sigma=float(0.005 * v))
            for m, v in zip(MEASURED[:2] + MEASURED[5:6], f)]
    pars = {"materials.ply.orthotropic.E1": {"from": 1e10, "to": 5e10, "start": 3.0e10}}
    fit_file(cases, meas, pars, name="bench.yaml")
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "fincli", "fit", cases / "A.yaml", cases / "bench.yaml", "-o", out,
                        "--mesh-dir", tmp_path / "m"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "materials.ply.orthotropic.E1" in r.stdout and "chi^2" in r.stdout
    summary = yaml.safe_load((out / "bench.fit.yaml").read_text())
    e1 = summary["parameters"]["materials.ply.orthotropic.E1"]["value"]
    assert e1 == pytest.approx(24.18e9, rel=1e-6)
    r = subprocess.run([sys.executable, "-m", "fincli", "modal", out / "A.fitted.yaml", "--medium", "vacuum",
                        "-o", tmp_path / "f.h5", "--mesh-dir", tmp_path / "m"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "A-fitted" in r.stdout


def test_the_shipped_tap_test_example(tmp_path):
    """configs/fit/tap-test.yaml (the README's worked example), on a coarse mesh: the fit
    converges, names no undetermined constant, and the fitted cases run; without -o they are
    written to results/fit/ under the working folder, not beside the measurement file."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    coarse = ["--fin-size", "1.9e-3", "--far-size", "0.3", "--mesh-dir", tmp_path / "m"]
    before = sorted((root / "configs" / "fit").iterdir())
    r = subprocess.run([sys.executable, "-m", "fincli", "fit", root / "configs" / "A-3L.yaml",
                        root / "configs" / "fit" / "tap-test.yaml", *coarse],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0 and "warning" not in r.stderr, r.stderr
    assert sorted((root / "configs" / "fit").iterdir()) == before
    tmp_path = tmp_path / "results" / "fit"
    summary = yaml.safe_load((tmp_path / "tap-test.fit.yaml").read_text())
    vf = summary["parameters"]["materials.ply.micromechanics.fiber_fraction"]
    assert 0.45 < vf["value"] < 0.65 and vf["std_error"] < 0.02
    assert all(abs(m["residual_sigmas"]) < 3 for m in summary["measurements"])
    for name in ("A-3L", "B-3L"):
        r = subprocess.run([sys.executable, "-m", "fincli", "modal", tmp_path / f"{name}.fitted.yaml",
                            "-o", tmp_path / f"{name}.h5", *coarse], capture_output=True, text=True)
        assert r.returncode == 0 and "wet/dry ratio" in r.stdout, r.stderr
