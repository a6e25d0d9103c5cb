"""The `fin` command as a user runs it: exit codes, messages, files."""

from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import fin, modal_then_dynamic

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "configs").glob("[AB]-*L.yaml"))

ONE_PLY = "fin:\n  layers:\n    - {length: 0.8, angle: 90}\nmodal: {modes: 4, media: [vacuum]}\n"


def test_version_and_help():
    r = fin("--version")
    assert r.returncode == 0 and r.stdout.startswith("fincli ")
    r = fin("--help")
    assert r.returncode == 0 and "modal" in r.stdout and "dynamic" in r.stdout
    # Units survive the help's markup (rich reads "[s]" as a style tag and drops it).
    r = fin("dynamic", "--help")
    assert "in s." in r.stdout and "in m." in r.stdout, r.stdout


def test_modal_prints_the_table_the_file_holds(tmp_path):
    cfg = tmp_path / "one.yaml"
    cfg.write_text(ONE_PLY)
    r = fin("modal", cfg, "-o", tmp_path / "one.h5", "--mesh-dir", tmp_path / "meshes", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    printed = [float(line.split()[1]) for line in r.stdout.splitlines() if line.strip()[:1].isdigit()]
    with h5py.File(tmp_path / "one.h5") as f:
        assert f.attrs["complete"] and f.attrs["software"] == "fincli"
        freq = f["modal/vacuum/frequency"][()]
        assert f["modal/vacuum/frequency"].attrs["units"] == "Hz"
        assert f["modal/vacuum/u"].shape == (4, len(f["mesh/fin_nodes"]), 2)
        assert "layers" in f["config"][()].decode()
    np.testing.assert_allclose(printed, freq, rtol=1e-4)
    np.testing.assert_allclose(freq[0], 3.1719, rtol=3e-3)
    # A second run reuses the stored mesh and dof ordering and gives the same digits.
    assert (tmp_path / "meshes" / "one.order.npz").exists()
    r2 = fin("mesh", cfg, "--mesh-dir", tmp_path / "meshes", "--plot", tmp_path / "mesh.png")
    assert "reused" in r2.stdout and (tmp_path / "mesh.png").stat().st_size > 10_000
    r3 = fin("modal", cfg, "-o", tmp_path / "two.h5", "--mesh-dir", tmp_path / "meshes")
    with h5py.File(tmp_path / "one.h5") as a, h5py.File(tmp_path / "two.h5") as b:
        np.testing.assert_array_equal(a["modal/vacuum/frequency"][()], b["modal/vacuum/frequency"][()])
    assert r3.returncode == 0


BAD = [
    ("fin:\n  layers:\n    - {length: -0.8}\n", "fin.layers[0].length", "> 0"),
    ("fin:\n  layers:\n    - {length: 0.8}\n    - {length: 0.9}\n", "fin.layers[1].length", "longer"),
    ("fin:\n  layers: []\n", "fin.layers", "at least one"),
    ("fin: {}\n", "fin.layers", "required"),
    ("fin:\n  layrs: []\n", "fin.layrs", "did you mean 'layers'"),
    ("fin:\n  layers:\n    - {length: abc}\n", "fin.layers[0].length", "expected a number"),
    ("fin:\n  layers:\n    - {length: 0.8, material: steel}\n", "fin.layers[0].material", "unknown material"),
    ("fin:\n  layers:\n    - {length: 6.0}\n", "fin.root", "inside the pool"),
    ("fin:\n  layers:\n    - {length: 0.8}\nmesh: {fin_size: 0.01}\n", "mesh.fin_size", "thinnest"),
    ("fin:\n  layers:\n    - {length: 0.8}\nmesh: {far_size: 0.001}\n", "mesh.far_size", "fin_size"),
    ("fin:\n  layers:\n    - {length: 0.8}\npool: {boundaries: {top: open}}\n", "pool.boundaries.top", "free"),
    ("fin:\n  layers:\n    - {length: 0.8}\nmodal: {modes: 0}\n", "modal.modes", ">= 1"),
    ("fin:\n  layers:\n    - {length: 0.8}\nmodal: {media: [air]}\n", "modal.media[0]", "vacuum"),
    ("fin:\n  layers:\n    - {length: 0.8}\ndynamic: {time_step: 20}\n", "dynamic.time_step", "below"),
    ("fin:\n  layers:\n    - {length: 0.8}\ndynamic: {scheme: euler}\n", "dynamic.scheme", "newmark"),
    ("fin:\n  layers:\n    - {length: 0.8}\nwater: {density: .nan}\n", "water.density", "finite"),
    ("fin:\n  layers:\n    - {length: 0.8}\nmaterials: {ply: {micromechanics: {fiber_fraction: 1.5}}}\n",
     "materials.ply.micromechanics.fiber_fraction", "< 1"),
    ("fin:\n  layers:\n    - {length: 0.8}\nmaterials:\n  ply:\n    orthotropic: {E1: 1.0e10, E2: 1.0e9, E3: 1.0e9, "
     "G12: 1.0e9, G13: 1.0e9, G23: 1.0e9, nu12: 0.3, nu13: 0.3, nu23: 1.5, density: 1500}\n",
     "materials.ply.orthotropic", "not positive definite"),
    ("fin:\n  layers:\n    - {length: 0.8}\nmesh_check: {refine: 1.0}\n", "mesh_check.refine", "> 1"),
    ("fin:\n  layers:\n    - {length: 0.8}\nmesh_check: {enabled: maybe}\n", "mesh_check.enabled", "true or false"),
    ("fin:\n  layers:\n    - {length: 0.8}\nmesh: {far_slope: 0.3}\n", "mesh.far_slope", "only for model: 3d"),
    ("model: 3d\nfin:\n  planform: {outline: [[0, -0.1], [0, 0.1], [0.5, 0.1], [0.5, -0.1]]}\n  layers:\n"
     "    - {length: 0.5}\nmesh: {grading: 1.0}\n", "mesh.grading", "far_slope"),
    ("[1, 2]\n", "", "mapping"),
    ("fin: [\n", "", "not valid YAML"),
    ("extends: nowhere.yaml\nfin:\n  layers:\n    - {length: 0.8}\n", "extends", "not found"),
]


@pytest.mark.parametrize("text, key, words", BAD)
def test_bad_config_is_one_line_exit_2_and_writes_nothing(tmp_path, text, key, words):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(text)
    r = fin("modal", cfg, "-o", tmp_path / "out.h5", "--mesh-dir", tmp_path / "meshes", cwd=tmp_path)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = [line for line in r.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1, r.stderr
    assert f"{cfg}: {key}" in lines[0] and words in lines[0], lines[0]
    assert not (tmp_path / "out.h5").exists()
    assert not (tmp_path / "meshes").exists()


def test_missing_file_and_extends_loop(tmp_path):
    r = fin("validate", tmp_path / "nope.yaml")
    assert r.returncode == 2 and "file not found" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "a.yaml").write_text("extends: b.yaml\n")
    (tmp_path / "b.yaml").write_text("extends: a.yaml\n")
    r = fin("validate", tmp_path / "a.yaml")
    assert r.returncode == 2 and "extends" in r.stderr and "loop" in r.stderr


def test_validate_prints_the_resolved_case():
    r = fin("validate", ROOT / "configs" / "A-3L.yaml")
    assert r.returncode == 0, r.stderr
    assert "name: A-3L" in r.stdout and "sound_speed: 1450" in r.stdout
    assert "extends" not in r.stdout


@pytest.mark.parametrize("config", CONFIGS, ids=[c.stem for c in CONFIGS])
def test_shipped_config_smoke_runs(tmp_path, config):
    """Every shipped config runs `fin modal`, a short `fin dynamic` and a short `fin swim` on a
    coarse mesh, into one file; every fin mode is lower in water than in vacuum; the reduced and
    the full dynamic solvers agree within 1e-4 of each series' peak."""
    import yaml

    n = len(yaml.safe_load(config.read_text())["fin"]["layers"])
    coarse = ["--fin-size", 5.8e-3 / n, "--far-size", 0.3, "--mesh-dir", tmp_path / "meshes"]
    out = tmp_path / f"{config.stem}.h5"
    modal_then_dynamic(config, out, coarse)
    full = tmp_path / f"{config.stem}.full.h5"
    r = fin("dynamic", config, "-o", full, "--duration", 0.5, "--solver", "full", *coarse)
    assert r.returncode == 0, r.stderr
    with h5py.File(out) as f, h5py.File(full) as g:
        assert f["dynamic"].attrs["solver"] == "reduced" and g["dynamic"].attrs["solver"] == "full"
        assert f["dynamic"].attrs["error_estimate"] < 1e-5
        for q in ("thrust", "lift", "moment"):
            a, b = f["dynamic"][q][()], g["dynamic"][q][()]
            assert np.abs(a - b).max() < 1e-4 * np.abs(b).max(), q
    r = fin("swim", config, "-o", out, "--cycles", 1, "--steps-per-cycle", 32, *coarse)
    assert r.returncode == 0 and "efficiency" in r.stdout, r.stderr
    with h5py.File(out) as f:
        assert f.attrs["complete"] and "swim" in f and "dynamic" in f and "p" in f["modal/water"]
        assert len(f["swim/time"]) == 32 and "pressure_nodes" in f["mesh"]
        v = f["modal/vacuum/frequency"][()]
        w = f["modal/water/frequency"][()]
        share = f["modal/water/fin_energy_fraction"][()]
        fin_w = w[share > 0.5]
        assert len(fin_w) >= 4
        assert np.all(fin_w < v[:len(fin_w)])
        lift = f["dynamic/lift"][()]
        assert len(lift) == 51 and np.all(np.isfinite(lift))
        assert f["dynamic/lift"].attrs["units"] == "N/m"


def test_too_many_modes_is_a_config_error(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text("fin:\n  layers:\n    - {length: 0.05, angle: 0}\nmesh: {fin_size: 5.8e-3, far_size: 0.5}\n"
                   "modal: {modes: 5000, media: [vacuum]}\n")
    r = fin("modal", cfg, "-o", tmp_path / "t.h5", "--mesh-dir", tmp_path / "m")
    assert r.returncode == 2 and f"{cfg}: modal.modes" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "t.h5").exists()


def test_report_show_export_from_results(tmp_path):
    """Two coarse cases through modal and a short dynamic, then the three read-back commands."""
    import meshio

    outs = []
    for name in ("A-2L", "B-2L"):
        out = tmp_path / f"{name}.h5"
        coarse = ["--fin-size", 2.9e-3, "--far-size", 0.3, "--mesh-dir", tmp_path / "m", "-o", out]
        assert fin("modal", ROOT / "configs" / f"{name}.yaml", *coarse).returncode == 0
        r = fin("dynamic", ROOT / "configs" / f"{name}.yaml", "--duration", 0.3, *coarse)
        assert r.returncode == 0, r.stderr
        outs.append(out)
    r = fin("show", outs[0])
    assert r.returncode == 0 and "modal/water [Hz]" in r.stdout and "(pool)" not in r.stdout.split("\n")[2]
    assert "lift" in r.stdout
    r = fin("report", *outs, "-o", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "rep" / "README.md").read_text()
    assert "Family A, vacuum (paper Table 1)" in text and "Family B, water (paper Table 4)" in text
    assert "| A-2L | paper | 12.62 |" in text
    assert "Order by f1 (highest first): fincli" in text
    assert (tmp_path / "rep" / "forces_A.png").stat().st_size > 10_000
    r = fin("export", outs[0], "-o", tmp_path / "vtk")
    assert r.returncode == 0, r.stderr
    fin_vtu = meshio.read(tmp_path / "vtk" / "A-2L_water_mode_00001_fin.vtu")
    water_vtu = meshio.read(tmp_path / "vtk" / "A-2L_water_mode_00001_water.vtu")
    assert fin_vtu.cells[0].type == "triangle6"
    assert fin_vtu.point_data["displacement [m]"].shape == (len(fin_vtu.points), 3)
    with h5py.File(outs[0]) as f:
        np.testing.assert_allclose(water_vtu.point_data["pressure [Pa]"], f["modal/water/p"][0])
    assert (tmp_path / "vtk" / "A-2L_dynamic_fin.pvd").exists()


def test_large_deflection_warning():
    from fincli.dynamic import large_deflection_warning

    tip = np.array([[0.0, 0.01], [0.0, -0.15]])
    assert large_deflection_warning(tip, 0.8) is None
    tip[1, 1] = -0.6
    msg = large_deflection_warning(tip, 0.8)
    assert "0.6 m" in msg and "75 %" in msg


def test_modal_runs_of_different_media_share_one_file(tmp_path):
    cfg = tmp_path / "one.yaml"
    cfg.write_text("fin:\n  layers:\n    - {length: 0.3, angle: 0}\nmesh: {far_size: 0.4}\nmodal: {modes: 3}\n")
    out = tmp_path / "one.h5"
    common = ["-o", out, "--mesh-dir", tmp_path / "m"]
    assert fin("modal", cfg, "--medium", "vacuum", *common).returncode == 0
    assert fin("modal", cfg, "--medium", "water", *common).returncode == 0
    with h5py.File(out) as f:
        assert set(f["modal"]) == {"vacuum", "water"}
    # Another model (a different ply) does not inherit the earlier results.
    cfg.write_text("fin:\n  layers:\n    - {length: 0.3, angle: 90}\nmesh: {far_size: 0.4}\nmodal: {modes: 3}\n")
    assert fin("modal", cfg, "--medium", "water", *common).returncode == 0
    with h5py.File(out) as f:
        assert set(f["modal"]) == {"water"}


SPEC_EXAMPLE = """name: A-3L
fin:
  thickness: 5.8e-3
  layers:
    - {length: 0.8, angle: 0}
    - {length: 0.6, angle: 90}
    - {length: 0.5, angle: 0}
mesh: {fin_size: 1.9e-3, far_size: 0.2}
"""


def test_spec_example_table_matches_the_file(tmp_path):
    """SPEC section 6's 3-ply example: the printed vacuum and water columns are the file's."""
    cfg = tmp_path / "A-3L.yaml"
    cfg.write_text(SPEC_EXAMPLE)
    out = tmp_path / "A-3L.h5"
    r = fin("modal", cfg, "-o", out, "--mesh-dir", tmp_path / "m")
    assert r.returncode == 0, r.stderr
    rows = [line.split() for line in r.stdout.splitlines() if line.strip()[:1].isdigit()]
    assert len(rows) == 8
    vac, wat = np.array([float(x[1]) for x in rows]), np.array([float(x[2]) for x in rows])
    with h5py.File(out) as f:
        np.testing.assert_allclose(vac, f["modal/vacuum/frequency"][()], rtol=1e-4)
        np.testing.assert_allclose(wat, f["modal/water/frequency"][()], rtol=1e-4)
        kinds = [x[4] for x in rows]
        share = f["modal/water/fin_energy_fraction"][()]
        assert kinds == ["fin" if s > 0.5 else "pool" for s in share]


def _documented_keys() -> set:
    """Every key path the reference names in its tables (a cell's `.x` after `a.b.c` is `a.b.x`)."""
    import re

    keys = set()
    for line in (ROOT / "docs" / "reference.md").read_text().splitlines():
        if not line.startswith("| `"):
            continue
        cell = line.split("|")[1]
        last = None
        for tok in re.findall(r"`([^`]+)`", cell):
            if tok.startswith(".") and last:
                tok = last.rsplit(".", 1)[0] + tok
            keys.add(tok)
            last = tok
    return keys


def _printed_keys(data, prefix="") -> set:
    """The key paths of the values of a resolved case as `fin validate` prints it (list items as
    [], material names as NAME; the sections that hold them are not values)."""
    out = set()
    if isinstance(data, dict):
        for k, v in data.items():
            path = f"{prefix}.{k}" if prefix else str(k)
            if prefix == "materials":
                path = "materials.NAME"
            if not isinstance(v, dict) and not (isinstance(v, list) and v and isinstance(v[0], dict)):
                out.add(path)
            out |= _printed_keys(v, path)
    elif isinstance(data, list) and data and isinstance(data[0], dict):
        for v in data:
            out |= _printed_keys(v, prefix + "[]")
    return out


@pytest.mark.parametrize("config", ["A-3L.yaml", "3d/A-4L.yaml"])
def test_every_key_fin_validate_prints_is_documented(config):
    """docs/reference.md, the project's own reference, names every key of a resolved case (2D and
    3D), with micromechanics' and orthotropic constants both (an orthotropic ply is validated too)."""
    import yaml

    r = fin("validate", ROOT / "configs" / config)
    assert r.returncode == 0, r.stderr
    printed = _printed_keys(yaml.safe_load(r.stdout))
    ortho = {f"materials.NAME.orthotropic.{k}" for k in ("E1", "E2", "E3", "G12", "G13", "G23", "nu12", "nu13",
                                                         "nu23", "density")}
    missing = sorted((printed | ortho | {"extends", "fin.layers[].thickness", "fin.layers[].material"})
                     - _documented_keys())
    assert not missing, missing


def test_a_bad_option_is_named_and_a_thickness_in_mm_is_the_thickness(tmp_path):
    """`--speed 0` is the option's fault, not the file's: the line names --speed; a value that is
    no number (`--speed 1m/s`), an unknown option or a missing config is one line naming the
    command, not click's framed box; plies 5.8 m
    thick (mm for m) that do not fit the pool are named by their thickness, not by fin.root,
    even in `fin static`; one line, exit 2, no file."""
    r = fin("swim", ROOT / "configs" / "A-5L.yaml", "--speed", 0, "-o", tmp_path / "s.h5")
    assert r.returncode == 2 and "the command line: --speed (swim.speed): must be > 0" in r.stderr, r.stderr
    assert str(ROOT / "configs" / "A-5L.yaml") not in r.stderr and not (tmp_path / "s.h5").exists()
    for args, words in ((("--speed", "1m/s"), "Invalid value for '--speed'"), (("--bogus",), "No such option: --bogus"),
                        ((), None)):
        r = fin("swim", *((ROOT / "configs" / "A-5L.yaml",) if args else ()), *args, "-o", tmp_path / "s.h5")
        assert r.returncode == 2 and r.stderr.startswith("error: fin swim: ") and r.stderr.count("\n") == 1, r.stderr
        assert (words or "Missing argument 'config'") in r.stderr and "fin swim --help" in r.stderr
        assert not (tmp_path / "s.h5").exists()
    cfg = tmp_path / "thick.yaml"
    cfg.write_text(f"extends: {ROOT / 'configs' / 'A-3L.yaml'}\nfin: {{thickness: 5.8}}\n")
    r = fin("static", cfg, "-o", tmp_path / "t.h5")
    assert r.returncode == 2 and "fin.thickness: the plies are 5.8 m thick" in r.stderr, r.stderr
    assert "fin.root" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "t.h5").exists()
