"""The mesh a result was computed on, checked: the 3D pool graded from the plate (far_size
decides the cost far away, not the answer near the plate) and `--mesh-check`, which solves
again on a mesh refined by a stated factor and stores the changes beside the results."""

from pathlib import Path

import h5py
import numpy as np
import pytest

from fincli import modal
from fincli.plate.reference import submerged_plate_case
from fincli.runs import prepare

from conftest import fin

ROOT = Path(__file__).resolve().parents[1]


def _wet_fin_modes(case, mesh_dir, k=2):
    s = prepare(case, mesh_dir).system
    w = modal.solve(s, "water", k + 2)
    return w.frequency[w.fin_energy_fraction > 0.5][:k], s.n_p


def test_far_size_does_not_reach_the_submerged_plate(tmp_path):
    """A square steel cantilever plate (a = 0.5 m, h / a = 0.024) in a cube ten plates wide: a
    far_size as large as the plate moves its wet f1 and f2 by less than 1 % from those at the
    default far size (measured: 0.004 % and 0.008 %; graded over a fixed 0.5 m instead, as the
    pool was before, the same far_size moved f1 by 6 %), and costs fewer dofs."""
    default, n_default = _wet_fin_modes(submerged_plate_case(), tmp_path)
    coarse, n_coarse = _wet_fin_modes(submerged_plate_case(mesh={"far_size": 0.5}), tmp_path)
    assert np.all(np.abs(coarse / default - 1) < 0.01), (default, coarse)
    assert n_coarse <= n_default


def _checked(args, out):
    r = fin("modal", *args, "--mesh-check", "-o", out)
    assert r.returncode == 0, r.stderr
    assert "mesh chg" in r.stdout and "mesh check: every element size / 1.5" in r.stdout
    # at refine 1.5 the change is 1 - 1.5^-p of the error: 5/9 of it at second order, 1/3 at first
    assert "this mesh's own error is larger than the change: 1.8 times it at second order, 3 at first" in r.stdout
    with h5py.File(out) as f:
        g = f["modal/water"]
        assert g["mesh_change"].attrs["units"] == "1" and g.attrs["mesh_check_refine"] == 1.5
        share = g["fin_energy_fraction"][()]
        fin_change = np.abs(g["mesh_change"][()][share > 0.5][:2])
        assert f["modal/vacuum"].attrs["mesh_check_dofs"] > 0
    return fin_change


@pytest.mark.parametrize("config, coarse, fine", [
    ("A-2L.yaml", ["--fin-size", 1.45e-3, "--far-size", 0.4], ["--fin-size", 0.725e-3, "--far-size", 0.2]),
    ("3d/A-2L.yaml", ["--fin-size", 0.08], ["--fin-size", 0.06]),
], ids=["2d", "3d"])
def test_mesh_check_changes_shrink_as_the_mesh_is_refined(tmp_path, config, coarse, fine):
    """`fin modal --mesh-check` on a shipped config at a coarse mesh and at a finer one (2D twice
    as fine; 3D 0.08 and 0.06 m, where the first two wet fin modes change by 2.2 and 2.9 %, then
    1.6 and 2.3 %; at 0.04 m, which takes twice as long, 1.4 and 1.8 %): the change of the first
    two wet fin modes under the check's refinement is smaller on the finer base mesh (the check
    measures a discretisation error that converges)."""
    md = ["--mesh-dir", tmp_path / "meshes"]
    a = _checked([ROOT / "configs" / config, *coarse, *md], tmp_path / "coarse.h5")
    b = _checked([ROOT / "configs" / config, *fine, *md], tmp_path / "fine.h5")
    assert np.all(b < a), (a, b)
    r = fin("show", tmp_path / "fine.h5")
    assert "mesh change (every element size / 1.5)" in r.stdout
    r = fin("report", tmp_path / "fine.h5", "-o", tmp_path / "report")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "report" / "README.md").read_text()
    assert "## Mesh check" in text
    assert "the error is 1.8 (second order) to 3 (first order) times the change at r = 1.5" in text


def test_dynamic_mesh_check_stores_the_change_of_the_peaks(tmp_path):
    out = tmp_path / "r.h5"
    r = fin("dynamic", ROOT / "configs" / "A-2L.yaml", "-o", out, "--duration", 0.5, "--mesh-check",
            "--mesh-check-refine", 1.25, "--fin-size", 1.45e-3, "--far-size", 0.4, "--mesh-dir", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "mesh check: every element size / 1.25; largest change of a per-cycle peak" in r.stdout
    assert "this mesh's own error is larger than the change: 2.8 times it at second order, 5 at first" in r.stdout
    with h5py.File(out) as f:
        a = f["dynamic"].attrs
        assert a["mesh_check_refine"] == 1.25
        for q in ("thrust", "lift", "moment", "tip"):
            assert np.all(np.isfinite(a[f"mesh_change_{q}_peak"]))
        assert 0 < abs(a["mesh_change_lift_peak"][0]) < 0.05
