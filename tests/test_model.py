"""The model interface (`fincli.model`): what every model declares, what the solvers may import,
and the commands that now take any model (`fin fit`, `fin mesh --plot`, the full dynamic
solver on a plate)."""

import ast
from pathlib import Path

import numpy as np
import pytest
import yaml

from fincli import fit, models
from fincli.config import load_case
from fincli.runs import prepare

from conftest import fin

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "fincli"
SOLVERS = ("fincli.modal", "fincli.dynamic", "fincli.reduced", "fincli.static", "fincli.fit")
CONCRETE = ("fincli.strip", "fincli.plate", "fincli.models")
# Where a test of the model's kind may stand: the config check, the registry, and the readers
# of result files (a file says its model in /mesh's `model` attribute).
KIND_TESTS_ALLOWED = ("fincli.config", "fincli.models", "fincli.report", "fincli.export", "fincli.results")


def _modules() -> dict:
    out = {}
    for p in PKG.rglob("*.py"):
        parts = p.relative_to(ROOT).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return out


def _imports(mods: dict) -> dict:
    """module -> the fincli modules it imports anywhere (inside functions too)."""
    graph = {}
    for m, p in mods.items():
        package = m if p.name == "__init__.py" else m.rsplit(".", 1)[0]
        found = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[:len(package.split(".")) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                for a in node.names:
                    found.add(f"{target}.{a.name}" if f"{target}.{a.name}" in mods else target)
            elif isinstance(node, ast.Import):
                found |= {a.name for a in node.names}
        graph[m] = {t for t in found if t in mods and t != m}
    return graph


def _reach(graph: dict, start: str) -> set:
    seen, todo = set(), [start]
    while todo:
        for n in graph[todo.pop()]:
            if n not in seen:
                seen.add(n)
                todo.append(n)
    return seen


def test_no_module_imports_one_that_imports_it_back():
    graph = _imports(_modules())
    cycles = [m for m in graph if m in _reach(graph, m)]
    assert not cycles, cycles


def test_every_import_in_the_package_resolves():
    """Every `from X import n` in fincli, inside functions too (which importing the modules does
    not run), names a module that exists and a name it has: the report's split into a package
    left two `from .config` where `..config` was meant, found only when `make study` reached them."""
    import importlib

    mods = _modules()
    bad = []
    for m, p in mods.items():
        package = m if p.name == "__init__.py" else m.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(p.read_text())):
            if not isinstance(node, ast.ImportFrom) or not (node.level or (node.module or "").startswith("fincli")):
                continue
            name = importlib.util.resolve_name("." * node.level + (node.module or ""), package) if node.level \
                else node.module
            try:
                mod = importlib.import_module(name)
            except ImportError as e:
                bad.append(f"{m}: line {node.lineno}: {e}")
                continue
            bad += [f"{m}: line {node.lineno}: {name} has no {a.name}" for a in node.names
                    if not hasattr(mod, a.name) and f"{name}.{a.name}" not in mods]
    assert not bad, bad


def test_no_module_uses_another_modules_private_names():
    """What one module takes from another is public (no leading underscore): imported by name,
    or reached through an imported module."""
    mods = _modules()
    bad = []
    for m, p in mods.items():
        tree = ast.parse(p.read_text())
        modules = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("fincli")):
                for a in node.names:
                    if a.name.startswith("_") and not a.name.startswith("__"):
                        bad.append(f"{m}: line {node.lineno} imports {a.name}")
                    modules.add(a.asname or a.name)
            elif isinstance(node, ast.Import):
                modules |= {(a.asname or a.name).split(".")[0] for a in node.names if a.name.startswith("fincli")}
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in modules
                    and node.attr.startswith("_") and not node.attr.startswith("__")):
                bad.append(f"{m}: line {node.lineno} uses {node.value.id}.{node.attr}")
    assert not bad, bad


def test_the_solvers_import_no_concrete_model():
    graph = _imports(_modules())
    for s in SOLVERS:
        bad = [m for m in _reach(graph, s) if m.startswith(CONCRETE)]
        assert not bad, (s, bad)


def test_no_code_tests_the_model_kind_outside_the_registry_and_the_readers():
    """No comparison with '2d' or '3d' and no hasattr() probing of a system, except in the config
    check, the registry and the result readers."""
    for m, p in _modules().items():
        if m.startswith(KIND_TESTS_ALLOWED):
            continue
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Compare):
                consts = [c.value for c in [node.left, *node.comparators] if isinstance(c, ast.Constant)]
                assert not {"2d", "3d"} & set(consts), f"{m}: line {node.lineno} compares with a model kind"
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "hasattr":
                pytest.fail(f"{m}: line {node.lineno} probes an object with hasattr()")


@pytest.fixture(scope="module")
def systems(tmp_path_factory):
    """A coarse 2D and a coarse 3D case in water."""
    d = tmp_path_factory.mktemp("systems")
    c2 = load_case(ROOT / "configs" / "A-2L.yaml", {"mesh": {"fin_size": 1.45e-3, "far_size": 0.3}})
    c3 = load_case(ROOT / "configs" / "3d" / "A-2L.yaml", {"mesh": {"fin_size": 0.05, "far_size": 0.3}})
    return [prepare(c, d).system for c in (c2, c3)]


def test_each_model_declares_its_outputs(systems):
    """Every series named once; the rows fit the fields; the groups cover each series once;
    quadratic and direct terms sized to the names; the frame's series are there."""
    for s in systems:
        o = s.outputs()
        assert len(set(o.names)) == len(o.names)
        assert {"tip_x", "tip_y", "R_x", "R_y", "M_z"} <= set(o.names)
        assert [r.shape[1] for r in o.rows] == [s.n_u, s.n_p]
        n_quad = len(o.quadratic["S"]) if o.quadratic else 0
        assert sum(len(r) for r in o.rows) + n_quad == len(o.names)
        assert sorted(sum(o.groups, [])) == list(range(len(o.names)))
        if o.direct is not None:
            assert o.direct.shape == (len(o.names), 4)
        assert o.units["thrust"] == models.of(s.case).units["force"]


def test_a_model_in_water_holds_its_water_as_a_part(systems):
    """The solvers' water blocks are the water part's; the frame loads fit both fields."""
    for s in systems:
        w = s.water
        assert s.H is w.H and s.C is w.C and s.fp_basis is w.fp_basis
        assert s.C.shape == (s.n_u, s.n_p) and s.H.shape == (s.n_p, s.n_p)
        assert s.fs_basis.shape == (4, s.n_u) and s.fp_basis.shape == (4, s.n_p)
        assert s.expand_p(np.ones(s.n_p)).shape == (w.n_nodes,)


def test_fit_on_a_3d_case_recovers_its_constants(tmp_path):
    """fin fit of a plate: the fibre fraction and the matrix modulus of the 3D A-2L plate from
    its own first three dry frequencies and its tip deflection at Vf = 0.55, Em = 3.0 GPa,
    started at 0.6 and 3.45 GPa: recovered to 1e-4; the Jacobian (central differences of the
    assembled K and M) against differences of the predictions to 1e-5."""
    (tmp_path / "A.yaml").write_text(f"extends: {ROOT / 'configs' / '3d' / 'A-2L.yaml'}\nname: A\n"
                                     "mesh: {fin_size: 0.05}\n")
    pars = {"materials.ply.micromechanics.fiber_fraction": {"from": 0.4, "to": 0.75},
            "materials.ply.micromechanics.matrix.E": {"from": 1.0e9, "to": 6.0e9}}
    meas = [{"medium": "vacuum", "mode": k, "frequency": 1.0, "sigma": 0.01} for k in (1, 2, 3)]
    meas.append({"static": "tip", "deflection": 1.0, "sigma": 1e-4})

    def write(m):
        (tmp_path / "m.yaml").write_text(yaml.safe_dump({"parameters": pars, "measurements": m}, sort_keys=False))
        return fit.load_fit(tmp_path / "A.yaml", tmp_path / "m.yaml")

    sys_of = lambda case, water: prepare(case, tmp_path / "meshes", water=water).system  # noqa: E731
    truth = np.array([0.55, 3.0e9])
    ev = fit.Evaluator(write(meas), sys_of)
    clean = ev.values(truth)
    J = ev.jacobian(truth).copy()
    for j in range(2):
        h = 1e-2 * truth[j]
        at = lambda k: ev.values(truth + k * h * np.eye(2)[j])  # noqa: E731
        fd = (-at(2) + 8 * at(1) - 8 * at(-1) + at(-2)) / (12 * h)
        np.testing.assert_allclose(J[:, j], fd, rtol=1e-5)
    measured = [dict(m, **{"deflection" if "static" in m else "frequency": float(v)}) for m, v in zip(meas, clean)]
    r = fit.fit(write(measured), sys_of)
    assert r.success
    np.testing.assert_allclose(r.values, truth, rtol=1e-4)


def test_mesh_plot_of_a_3d_case(tmp_path):
    png = tmp_path / "plate.png"
    r = fin("mesh", ROOT / "configs" / "3d" / "A-3L.yaml", "--fin-size", 0.05, "--mesh-dir", tmp_path, "--plot", png)
    assert r.returncode == 0, r.stderr
    assert png.stat().st_size > 10_000 and f"wrote {png}" in r.stdout


def test_full_dynamic_solver_on_a_3d_case_from_the_command_line(tmp_path):
    """`fin dynamic --solver full` takes a plate: the histories it writes are the 3D ones (side
    force, roll and yaw moments, in N and N m)."""
    out = tmp_path / "r.h5"
    r = fin("dynamic", ROOT / "configs" / "3d" / "A-2L.yaml", "-o", out, "--solver", "full", "--duration", 0.05,
            "--fin-size", 0.05, "--far-size", 0.3, "--mesh-dir", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "solver: full" in r.stdout and "side force" in r.stdout
    import h5py

    with h5py.File(out) as f:
        assert f["dynamic"].attrs["solver"] == "full"
        assert f["dynamic/thrust"].attrs["units"] == "N" and f["dynamic/yaw_moment"].attrs["units"] == "N m"
