"""fin static against beam theory, energy and equilibrium."""

import subprocess
import sys

import h5py
import numpy as np
import pytest

from fincli import static
from fincli.config import ConfigError, parse_case
from fincli.geometry import build_mesh
from fincli.materials import plane_matrix
from fincli.strip.system import assemble


def beam(case):
    """Plane-strain composite beam of the stack: EI about the neutral axis (per metre of span)
    and kappa G A with kappa = 5/6, from each ply's E_eff = D11 - D12^2 / D22 and D33."""
    y, plies = 0.0, []
    for p in case.fin.layers:
        D = plane_matrix(case.materials[p.material], p.angle, case.section)
        plies.append((D[0, 0] - D[0, 1] ** 2 / D[1, 1], y, y + p.thickness, D[2, 2]))
        y += p.thickness
    yn = sum(E * (b * b - a * a) / 2 for E, a, b, _ in plies) / sum(E * (b - a) for E, a, b, _ in plies)
    EI = sum(E * ((b - yn) ** 3 - (a - yn) ** 3) / 3 for E, a, b, _ in plies)
    return EI, 5 / 6 * sum(G * (b - a) for _, a, b, G in plies)


# The equilibrium and energy checks hold to round-off, not exactly: with stiffness entries
# ~1e10 and a smooth u, K u and u^T K u are sums that cancel to 1e-7 of their terms (measured
# here: energy identity 1e-7 relative, reactions 0.5-3.5e-6 N/m for loads of 10-80 N/m). The
# bounds below are 1e-6 of the load, above that floor and far below any modelling error.
REL = 1e-6


def solved(layers, fin_size, **loads):
    text = "fin:\n  layers:\n" + "".join(f"    - {{length: 0.8, angle: {a}}}\n" for a in layers)
    case = parse_case(text + f"mesh: {{fin_size: {fin_size}, far_size: 0.3}}\n")
    mesh = build_mesh(case)
    s = assemble(case, mesh, water=False)
    return case, s, static.solve(s, assemble(case, mesh, water=False, clamp=False).K, **loads)


@pytest.mark.parametrize("layers, fin_size", [((0,), 1.45e-3), ((0, 90, 0), 0.965e-3)])
def test_tip_force_against_beam_theory(layers, fin_size):
    """delta = F L^3 / (3 EI) (Euler-Bernoulli) + F L / (kappa G A) (shear): the 2D model lies
    between the two, 7-8e-5 above the first and 5-6e-5 below the second (the clamp over the
    full height holds the root section plane, which Timoshenko's shear term does not); the
    tip section turns by F L^2 / (2 EI)."""
    F, L = -10.0, 0.8
    case, s, r = solved(layers, fin_size, tip_force=(0.0, F))
    EI, kGA = beam(case)
    eb = F * L ** 3 / (3 * EI)
    timo = eb + F * L / kGA
    d = r.tip_displacement[1]
    assert abs(eb) < abs(d) < abs(timo)
    assert d / eb - 1 == pytest.approx(7.5e-5, abs=2e-5)
    assert r.tip_rotation == pytest.approx(F * L ** 2 / (2 * EI), rel=1e-4)
    # Equilibrium: the clamp carries the load and its moment about the root's mid-point.
    np.testing.assert_allclose(r.root_reaction, [0.0, -F, -F * L], atol=REL * abs(F))
    # Energy: the work of the load is twice the strain energy.
    assert r.load_work == pytest.approx(2 * r.strain_energy, rel=REL)


@pytest.mark.parametrize("load", ["gravity", "pressure"])
def test_distributed_loads_against_beam_theory(load):
    """A uniform load q per length: delta = q L^4 / (8 EI); q = rho g h for the weight and p for
    the pressure on the top face (shear adds q L^2 / (2 kappa G A), 1e-4 here)."""
    L, p = 0.8, 100.0
    kw = {"tip_force": (0.0, 0.0), "gravity": True} if load == "gravity" else {"tip_force": (0.0, 0.0), "pressure": p}
    case, s, r = solved((0,), 1.45e-3, **kw)
    EI, kGA = beam(case)
    q = -(case.materials["ply"].density * static.G * case.fin.height if load == "gravity" else p)
    assert r.tip_displacement[1] == pytest.approx(q * L ** 4 / (8 * EI), rel=3e-4)
    np.testing.assert_allclose(r.root_reaction, [0.0, -q * L, -q * L ** 2 / 2], atol=REL * abs(q * L))
    assert r.load_work == pytest.approx(2 * r.strain_energy, rel=REL)


def test_bad_static_section_is_a_config_error():
    for text, key in (("static: {tip_force: 10}\n", "static.tip_force"),
                      ("static: {gravity: yes please}\n", "static.gravity"),
                      ("static: {pressure: abc}\n", "static.pressure"),
                      ("static: {load: 1}\n", "static.load")):
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            parse_case("fin:\n  layers:\n    - {length: 0.8}\n" + text)


def test_fin_static_writes_and_prints_the_tip(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("fin:\n  layers:\n    - {length: 0.8, angle: 0}\nmesh: {fin_size: 2.9e-3, far_size: 0.3}\n")
    out = tmp_path / "c.h5"
    r = subprocess.run([sys.executable, "-m", "fincli", "static", cfg, "-o", out, "--mesh-dir", tmp_path / "m",
                        "--tip-force", "0,-20"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with h5py.File(out) as f:
        g = f["static"]
        assert g["tip_displacement"].attrs["units"] == "m" and g["tip_rotation"].attrs["units"] == "rad"
        assert g["u"].shape == f["mesh/fin_nodes"].shape
        d = g["tip_displacement"][1]
        assert list(g.attrs["tip_force"]) == [0.0, -20.0]
    assert f"tip deflection {d * 1e3:.4f} mm" in r.stdout
    r = subprocess.run([sys.executable, "-m", "fincli", "show", out], capture_output=True, text=True)
    assert "static (tip force [0, -20] N/m" in r.stdout
