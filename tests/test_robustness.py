"""Bad input never crashes; interruptions never corrupt an earlier result."""

import copy
import hashlib
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fincli.config import ConfigError, build_case
from fincli.results import ResultError, ResultWriter, open_result

from conftest import interruptible_child

ROOT = Path(__file__).resolve().parents[1]

VALID = yaml.safe_load("""
name: prop
fin:
  thickness: 5.8e-3
  layers:
    - {length: 0.8, angle: 0}
    - {length: 0.6, angle: 90}
pool: {length: 5.0, depth: 2.0, boundaries: {top: free, bottom: rigid, left: rigid, right: rigid}}
mesh: {fin_size: auto, far_size: 0.1, grading: 0.5}
modal: {modes: 8, media: [vacuum, water]}
dynamic: {duration: 10.0, time_step: 0.01, kinematics: {frequency: 0.225}}
materials:
  ply:
    micromechanics: {fiber_fraction: 0.6, fiber: {E: 38.0e9, nu: 0.22, density: 1950}}
""")


def paths(node, prefix=()):
    """Every (path) to a value in a nested dict/list."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append(prefix + (k,))
            out += paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append(prefix + (i,))
            out += paths(v, prefix + (i,))
    return out


ALL_PATHS = paths(VALID)
REPLACEMENTS = st.one_of(st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True),
                         st.text(max_size=5), st.lists(st.integers(), max_size=2), st.just({}))


@st.composite
def mutated(draw):
    cfg = copy.deepcopy(VALID)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(ALL_PATHS))
        parent = cfg
        try:
            for k in path[:-1]:
                parent = parent[k]
            key = path[-1]
            parent[key]  # still there after earlier mutations?
        except (KeyError, IndexError, TypeError):
            continue
        if not isinstance(parent, (dict, list)):
            continue
        op = draw(st.sampled_from(["delete", "retype", "negate", "rename"]))
        if op == "delete":
            del parent[key]
        elif op == "retype":
            parent[key] = draw(REPLACEMENTS)
        elif op == "negate" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            parent[key] = -parent[key]
        elif op == "rename" and isinstance(parent, dict):
            parent[str(key) + draw(st.sampled_from(["_", "s", "x"]))] = parent.pop(key)
    return cfg


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_configs_are_accepted_only_when_valid(cfg):
    try:
        case = build_case(cfg, "prop.yaml")
    except ConfigError as e:
        assert str(e).startswith("prop.yaml: ")
        return
    # Accepted: then every value must be physical.
    assert case.fin.layers and all(p.length > 0 and p.thickness > 0 for p in case.fin.layers)
    assert all(b.length <= a.length for a, b in zip(case.fin.layers, case.fin.layers[1:]))
    assert 0 < case.mesh.fin_size <= min(p.thickness for p in case.fin.layers)
    assert case.mesh.fin_size <= case.mesh.far_size and case.mesh.grading > 0
    assert case.water_density > 0 and case.sound_speed > 0 and math.isfinite(case.sound_speed)
    assert 0 < case.dynamic.time_step < case.dynamic.duration
    assert case.modes >= 1
    x0, y0 = case.fin.root
    assert 0 < x0 and x0 + case.fin.length < case.pool.length and 0 < y0 and y0 + case.fin.height < case.pool.depth
    for m in case.materials.values():
        assert m.density > 0 and m.E1 > 0 and m.E2 > 0


def test_failed_writer_leaves_the_earlier_result(tmp_path):
    from conftest import make_case

    case = make_case([(0.8, 0)])
    path = tmp_path / "r.h5"
    with ResultWriter(path, case):
        pass
    before = path.read_bytes()
    with pytest.raises(RuntimeError):
        with ResultWriter(path, case) as w:
            w.f.create_dataset("junk", data=[1, 2, 3])
            raise RuntimeError("boom")
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.h5"]


def test_incomplete_file_is_refused(tmp_path):
    p = tmp_path / "half.h5"
    with h5py.File(p, "w") as f:
        f.attrs["software"] = "fincli"
        f.attrs["complete"] = False
    with pytest.raises(ResultError, match="incomplete"):
        open_result(p)
    r = subprocess.run([sys.executable, "-m", "fincli", "show", p], capture_output=True, text=True)
    assert r.returncode == 2 and "incomplete" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "fincli", "report", p, "-o", tmp_path / "rep"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "incomplete" in r.stderr and not (tmp_path / "rep").exists()


SLOW_CASE = """fin:
  layers:
    - {length: 0.8, angle: 0}
    - {length: 0.6, angle: 90}
mesh: {fin_size: 2.9e-3, far_size: 0.2}
modal: {modes: 4, media: [vacuum]}
dynamic: {duration: 500.0, time_step: 0.01, solver: full}
"""


def digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGKILL, -9)])
def test_interrupted_dynamic_keeps_the_earlier_result(tmp_path, sig, code):
    cfg = tmp_path / "slow.yaml"
    cfg.write_text(SLOW_CASE)
    out = tmp_path / "slow.h5"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    args = [sys.executable, "-m", "fincli"]
    r = subprocess.run(args + ["modal", cfg, "-o", out, "--mesh-dir", tmp_path / "m"],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    before = digest(out)
    proc = subprocess.Popen(args + ["dynamic", str(cfg), "-o", str(out), "--mesh-dir", str(tmp_path / "m")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, preexec_fn=interruptible_child)
    # Wait until it is stepping, then signal it.
    t0 = time.time()
    line = ""
    while "time stepping" not in line and time.time() - t0 < 120:
        line = proc.stderr.readline()
    time.sleep(1.0)
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("did not exit promptly")
    assert proc.returncode == code
    if sig != signal.SIGKILL:
        assert "Traceback" not in err
    assert digest(out) == before
    with h5py.File(out) as f:
        assert f.attrs["complete"] and "modal/vacuum/frequency" in f and "dynamic" not in f
    leftovers = [p.name for p in tmp_path.rglob("*") if ".tmp" in p.name]
    assert leftovers == []


@pytest.mark.parametrize("where, exc, code", [
    ("fincli.runs.get_mesh", "mesh", 1),
    ("fincli.modal.solve_vacuum", "solver", 1),
    ("fincli.modal.solve_vacuum", "interrupt", 130),
    ("fincli.runs.get_mesh", "oserror", 1),
])
def test_runtime_failures_are_one_line_and_write_nothing(tmp_path, monkeypatch, where, exc, code):
    from typer.testing import CliRunner

    from fincli import modal
    from fincli.cli import app
    from fincli.geometry import MeshError

    def fail(*a, **k):
        if exc == "mesh":
            raise MeshError("gmsh could not mesh the case: Invalid boundary mesh")
        if exc == "oserror":
            raise PermissionError(13, "Permission denied", "/readonly/meshes")
        if exc == "solver":
            raise modal.SolverError("vacuum eigen-solve did not converge (3 of 8 modes)")
        raise KeyboardInterrupt

    module, name = where.rsplit(".", 1)
    monkeypatch.setattr(module + "." + name, fail)
    if name == "solve_vacuum":
        monkeypatch.setitem(modal.SOLVERS, "vacuum", fail)
    cfg = tmp_path / "c.yaml"
    cfg.write_text("fin:\n  layers:\n    - {length: 0.3, angle: 0}\nmesh: {far_size: 0.4}\n"
                   "modal: {modes: 2, media: [vacuum]}\n")
    out = tmp_path / "c.h5"
    r = CliRunner().invoke(app, ["modal", str(cfg), "-o", str(out), "--mesh-dir", str(tmp_path / "m")])
    assert r.exit_code == code
    lines = [l for l in r.output.splitlines() if l.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in r.output
    assert not out.exists() and not list(tmp_path.glob("*.tmp*"))


FACTORISE = """
import sys, time
import scipy.sparse as sp
from fincli.cli import finish
from fincli.fem import ordering
n = 34                                   # a 3D Laplacian of 39 304 unknowns: SuperLU fills it for ~10 s
T = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n))
A = sp.kronsum(sp.kronsum(T, T), T).tocsr()
print("factorising", flush=True)
t = time.perf_counter()
try:
    ordering.LU(A)
except KeyboardInterrupt:
    print(f"interrupted {time.perf_counter() - t:.2f}", flush=True)
    finish(130)
print(f"done {time.perf_counter() - t:.2f}", flush=True)
"""


def test_ctrl_c_stops_a_long_factorisation():
    """SIGINT during a sparse LU that takes seconds (a fine 3D pool's) is a KeyboardInterrupt
    within a fraction of a second (`ordering.interruptible`: SuperLU factorises in a worker
    thread), not when the factorisation returns, and the command's exit (`cli.finish`) is the
    code it was given, the factorisation still running in its thread."""
    proc = subprocess.Popen([sys.executable, "-c", FACTORISE], stdout=subprocess.PIPE, text=True,
                            preexec_fn=interruptible_child)
    assert proc.stdout.readline().strip() == "factorising"
    time.sleep(1.0)
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("did not exit")
    waited = time.perf_counter() - sent
    assert proc.returncode == 130 and out.startswith("interrupted"), out
    assert waited < 1.0, waited
