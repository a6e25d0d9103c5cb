"""The 3D fin (a laminated MITC4 plate) against exact and accurate values (issue: 3D plate)."""

from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.sparse.linalg as sla

from fincli import modal
from fincli.config import parse_case
from fincli.geometry import build_mesh
from fincli.plate import element as el
from fincli.plate import mesh as pm
from fincli.plate.laminate import isotropic, laminate
from fincli.plate.system import BX, BZ, UX, UZ, W, assemble, load_vector, solve_static

from conftest import fin

ROOT = Path(__file__).resolve().parents[1]


def plate_case(outline, layers, material, h=5.8e-3, extra=""):
    """A 3D case: a planform, plies (length, angle), one orthotropic material, thickness h."""
    lay = "".join(f"    - {{length: {length}, angle: {a}}}\n" for length, a in layers)
    m = ", ".join(f"{k}: {v!r}" for k, v in material.items())
    return parse_case(f"model: 3d\nfin:\n  thickness: {h}\n  planform: {{outline: {outline}}}\n  layers:\n{lay}"
                      f"materials:\n  ply:\n    orthotropic: {{{m}}}\n" + extra)


def iso(E=200e9, nu=0.3, rho=7800.0):
    G = E / (2 * (1 + nu))
    return {"E1": E, "E2": E, "E3": E, "G12": G, "G13": G, "G23": G, "nu12": nu, "nu13": nu, "nu23": nu,
            "density": rho}


SQUARE = [[0, -0.5], [0, 0.5], [1.0, 0.5], [1.0, -0.5]]


def test_patch_tests_on_a_distorted_mesh():
    """Constant curvature, constant twist and a linear membrane field, imposed on the boundary of
    a distorted 6 x 6 mesh, are reproduced at the interior nodes to round-off (MITC4 passes the
    bending and membrane patch tests)."""
    case = plate_case(SQUARE, [(1.0, 0)], iso())
    mesh = pm.rectangle(case, 6, 6)
    rng = np.random.default_rng(0)
    p = mesh.points
    inner = (p[:, 0] > 1e-9) & (p[:, 0] < 1 - 1e-9) & (np.abs(p[:, 1]) < 0.5 - 1e-9)
    p[inner] += 0.05 * rng.uniform(-1, 1, (inner.sum(), 2))
    s = assemble(case, mesh, fixed=np.repeat(~inner[:, None], 5, axis=1))
    K = s.K_full.tocsr()
    x, z = p[:, 0], p[:, 1]
    zero = 0 * x
    for field in (np.stack([zero, zero, x ** 2 / 2, -x, zero], 1),         # w'' = 1, beta = -grad w
                  np.stack([zero, zero, x * z, -z, -x], 1),                 # twist
                  np.stack([x + 2 * z, 3 * x - z, zero, zero, zero], 1)):   # membrane
        U = field.ravel()
        f, b = s.u_free, np.flatnonzero(s.fixed.ravel())
        u = sla.spsolve(K[f][:, f].tocsc(), -K[f][:, b] @ U[b])
        assert np.abs(u - U[f]).max() < 1e-9 * np.abs(U).max()


# Accurate Ritz values of the thin isotropic square cantilever (nu = 0.3), lambda = w a^2 sqrt(rho h / D).
RITZ = np.array([3.471, 8.506, 21.28, 27.20, 30.96])


def cantilever(n, h):
    case = plate_case(SQUARE, [(1.0, 0)], iso(), h=h, extra="modal: {modes: 5}\n")
    s = assemble(case, pm.rectangle(case, n, n))
    E, nu, rho = 200e9, 0.3, 7800.0
    D = E * h ** 3 / (12 * (1 - nu ** 2))
    return modal.solve_vacuum(s, 5).omega2 ** 0.5 * np.sqrt(rho * h / D)


def test_isotropic_square_cantilever_and_its_convergence():
    lam = {n: cantilever(n, 0.01) for n in (8, 16, 32)}
    np.testing.assert_allclose(lam[32], RITZ, rtol=5e-3)
    # Errors against the Ritz values fall as h^2 (bilinear elements): the third mode, whose
    # error is well above the Ritz values' own 4 digits.
    err = np.array([abs(lam[n][2] / RITZ[2] - 1) for n in (8, 16, 32)])
    rate = np.polyfit(np.log([1 / 8, 1 / 16, 1 / 32]), np.log(err), 1)[0]
    assert rate > 1.8, (err, rate)


def test_no_shear_locking_as_the_plate_gets_thin():
    """One 16 x 16 mesh, h / a = 1e-3, 1e-4, 1e-5: the frequencies (scaled by the bending
    stiffness) agree within 1e-4, where a locking element would stiffen as (a / h)^2. At h / a =
    1e-2 the plate's own shear deformation lowers them, by less than 0.2 %."""
    lam = np.array([cantilever(16, h) for h in (1e-2, 1e-3, 1e-4, 1e-5)])
    assert np.abs(lam[2:] / lam[1] - 1).max() < 1e-4, lam
    assert np.all(lam[0] <= lam[1]) and np.all(lam[0] > (1 - 2e-3) * lam[1])


@pytest.mark.parametrize("a_h, ref", [(5, 10.854), (10, 15.143), (25, 18.071)])
def test_simply_supported_cross_ply_against_exact_fsdt(a_h, ref):
    """[0/90/90/0], E1/E2 = 40, G12 = G13 = 0.6 E2, G23 = 0.5 E2, nu12 = 0.25: the exact FSDT
    omega_bar = omega a^2 / h sqrt(rho / E2) (Boscolo & Banerjee 2012, kappa = 5/6), within 0.5 %.
    Simply supported: w, the tangential displacement and the tangential rotation held."""
    E2, a = 1e9, 1.0
    mat = {"E1": 40 * E2, "E2": E2, "E3": E2, "G12": 0.6 * E2, "G13": 0.6 * E2, "G23": 0.5 * E2,
           "nu12": 0.25, "nu13": 0.25, "nu23": 0.25, "density": 1000.0}
    h = a / a_h
    case = plate_case([[0, 0], [0, a], [a, a], [a, 0]], [(a, 0), (a, 90), (a, 90), (a, 0)], mat, h=h)
    mesh = pm.rectangle(case, 24, 24)
    x, z = mesh.points[:, 0], mesh.points[:, 1]
    fixed = np.zeros((len(x), 5), bool)
    xe, ze = (np.abs(x) < 1e-12) | (np.abs(x - a) < 1e-12), (np.abs(z) < 1e-12) | (np.abs(z - a) < 1e-12)
    fixed[xe, UZ] = fixed[xe, W] = fixed[xe, BZ] = True
    fixed[ze, UX] = fixed[ze, W] = fixed[ze, BX] = True
    s = assemble(case, mesh, fixed=fixed)
    w1 = np.sqrt(modal.solve_vacuum(s, 1).omega2[0])
    assert w1 * a ** 2 / h * np.sqrt(1000.0 / E2) == pytest.approx(ref, rel=5e-3)


def test_the_2d_limit_reproduces_the_2d_model():
    """A wide rectangular 3D fin whose side edges are held as in cylindrical bending (u_z =
    beta_z = 0) against the 2D plane-strain model of the same stacks: f1 within 0.5 %, f2..f4
    within 1 %. Plate theory differs from 2D elasticity at the ply drops (the 2D stack has real
    steps, the plate a jump of A, B, D), by the shear correction and at the clamp: f1 agrees
    to 2e-5 for the 2-ply stack (one drop) and 3e-3 for the 5-ply (four drops)."""
    from conftest import built, seed_layers

    for n in (2, 5):
        _, s2 = built(seed_layers(n, 0), water=False)
        f2 = modal.solve_vacuum(s2, 4).frequency
        layers = "".join(f"    - {{length: {length}, angle: {a}}}\n" for length, a in seed_layers(n, 0))
        case = parse_case("model: 3d\nfin:\n  planform: {outline: [[0, -0.05], [0, 0.05], [0.8, 0.05], [0.8, -0.05]], "
                          f"sides: cylindrical}}\n  layers:\n{layers}mesh: {{fin_size: 0.005}}\n")
        f3 = modal.solve_vacuum(assemble(case, build_mesh(case)), 4).frequency
        rel = np.abs(f3 / f2 - 1)
        assert rel[0] < 5e-3 and np.all(rel[1:] < 1e-2), (n, rel)


@pytest.mark.parametrize("angles", [(0, 90), (0, 90, 0)])
def test_unsymmetric_stack_under_a_tip_moment(angles):
    """A cantilever in cylindrical bending under a tip moment M: with N_x = 0 and M_x = -M / b,
    the laminate gives kappa = A11 M_x / (A11 D11 - B11^2), eps0 = -B11 M_x / (A11 D11 - B11^2),
    so w(L) = -kappa L^2 / 2 and u_x(L) = eps0 L (a uniform state: the nodes hold it exactly).
    The 0/90 stack stretches its mid-plane (B11 != 0), the 0/90/0 one does not."""
    outline = [[0, -0.05], [0, 0.05], [0.8, 0.05], [0.8, -0.05]]
    layers = "".join(f"    - {{length: 0.8, angle: {a}}}\n" for a in angles)
    case = parse_case(f"model: 3d\nfin:\n  planform: {{outline: {outline}, sides: cylindrical}}\n  layers:\n{layers}"
                      "mesh: {fin_size: 0.01}\nstatic: {tip_force: [0, 0], tip_moment: 2.0}\n")
    s = assemble(case, build_mesh(case))
    r = solve_static(s, (0.0, 0.0), tip_moment=2.0)
    lam = s.laminates[0]
    A11, B11, D11 = lam.A[0, 0], lam.B[0, 0], lam.D[0, 0]
    Mx = -2.0 / 0.1
    det = A11 * D11 - B11 ** 2
    kappa, eps0 = A11 * Mx / det, -B11 * Mx / det
    L = 0.8
    assert r.tip_displacement[1] == pytest.approx(-kappa * L ** 2 / 2, rel=1e-6)
    if len(angles) == 2:
        assert abs(B11) > 1e-3 * np.sqrt(A11 * D11)
        assert r.tip_displacement[0] == pytest.approx(eps0 * L, rel=1e-6)
        assert abs(r.tip_displacement[0]) > 1e-3 * abs(r.tip_displacement[1])
    else:
        assert abs(r.tip_displacement[0]) < 1e-9 * abs(r.tip_displacement[1])
    # The root carries the moment, and the load's work is twice the strain energy.
    assert r.root_reaction[5] == pytest.approx(-2.0, rel=1e-6)
    assert r.load_work == pytest.approx(2 * r.strain_energy, rel=1e-6)


def test_shipped_3d_config_runs_modal_static_export_and_report(tmp_path):
    """configs/3d/A-3L.yaml on a coarser mesh: fin modal, fin static, fin show, fin export,
    fin report; the deflection pictures tell bending from torsion."""
    import meshio

    cfg = ROOT / "configs" / "3d" / "A-3L.yaml"
    out = tmp_path / "r.h5"
    common = ["-o", out, "--mesh-dir", tmp_path / "m", "--fin-size", 0.04]
    r = fin("modal", cfg, *common)
    assert r.returncode == 0, r.stderr
    r = fin("static", cfg, *common)
    assert r.returncode == 0 and "tip deflection" in r.stdout, r.stderr
    with h5py.File(out) as f:
        assert f["mesh"].attrs["model"] == "3d"
        u = f["modal/vacuum/u"]
        assert u.shape == (8, len(f["mesh/fin_nodes"]), 3) and u.attrs["units"] == "m"
        assert f["static/root_reaction"].shape == (6,)
        assert f["static/root_reaction"][1] == pytest.approx(10.0, rel=1e-6)
    r = fin("show", out)
    assert r.returncode == 0 and "3D plate" in r.stdout
    r = fin("export", out, "-o", tmp_path / "vtk")
    assert r.returncode == 0, r.stderr
    v = meshio.read(tmp_path / "vtk" / "A-3L-3d_vacuum_mode_00001_fin.vtu")
    assert v.cells[0].type == "quad" and v.point_data["displacement [m]"].shape[1] == 3
    r = fin("report", out, "-o", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "rep" / "README.md").read_text()
    labels = next(line for line in text.splitlines() if line.startswith("A-3L-3d: mode 1"))
    assert labels.startswith("A-3L-3d: mode 1 bending") and "torsion (" in labels, labels
    assert (tmp_path / "rep" / "plate_modes_A-3L-3d.png").stat().st_size > 10_000


def test_3d_config_errors():
    bad = [("model: 3d\nfin:\n  layers:\n    - {length: 0.8}\n", "fin.planform", "required"),
           ("fin:\n  planform: {outline: [[0, 0], [0, 1], [1, 1]]}\n  layers:\n    - {length: 0.8}\n",
            "fin.planform", "model: 3d"),
           ("model: 3d\nfin:\n  planform: {outline: [[0.1, 0], [0, 1], [1, 1]]}\n  layers:\n    - {length: 1}\n",
            "fin.planform.outline", "x = 0"),
           ("model: 3d\nfin:\n  planform: {outline: [[0, -1], [0, 1], [1, 1], [1, -1]]}\n  layers:\n    - {length: 1.2}\n",
            "fin.layers[0].length", "beyond the planform"),
           ("model: 3d\nfin:\n  planform: {outline: [[0, -1], [0, 1], [1, 1], [1, -1]]}\n  layers:\n    - {length: 0.5}\n",
            "fin.layers[0].length", "whole planform"),
           ("fin:\n  layers:\n    - {length: 0.8}\npool: {width: 2.0}\n", "pool.width", "model: 3d")]
    from fincli.config import ConfigError, check_pool

    for text, key, words in bad:
        with pytest.raises(ConfigError) as e:
            parse_case(text)
        assert e.value.key == key and words in e.value.message, (key, str(e.value))
    # A pool narrower than the planform is an error where the pool is used (fin modal, fin dynamic
    # in water), not in fin swim or fin static, which have none.
    wide = parse_case("model: 3d\nfin:\n  planform: {outline: [[0, -1], [0, 1], [1, 1], [1, -1]]}\n  layers:\n"
                      "    - {length: 1}\npool: {width: 1.5}\n")
    with pytest.raises(ConfigError) as e:
        check_pool(wide)
    assert e.value.key == "pool.width" and "narrower than the planform" in e.value.message


def test_a_symmetric_planform_is_meshed_as_its_mirror_image():
    """The shipped planform and plies are their own mirror images about z = 0: the mesh is one
    half and its image, every point's and element's image in it, joined on the centre line,
    every element counter-clockwise; a planform with one corner moved is meshed whole; and in
    a swim of the shipped A-4L in its seed kick the side force, roll and yaw of the symmetric
    fin fall from 2e-4 of the lift's peak (the whole planform meshed, as before) to round-off
    (measured: 1e-9, 3e-10, 7e-10; a rigid lattice alone sums to 2e-10)."""
    from scipy.spatial import cKDTree

    from fincli import swim
    from fincli.config import load_case, with_values
    from fincli.meshing.planform import mirror_line
    from fincli.runs import get_mesh, prepare

    root = Path(__file__).resolve().parents[1]
    case = load_case(root / "configs" / "3d" / "A-4L.yaml", {"mesh": {"fin_size": 0.04}})
    assert mirror_line(case) == 0.0
    mesh, _ = get_mesh(case, root / "meshes", part="fin")
    P, Q = mesh.points, mesh.quads
    d, image = cKDTree(P).query(np.column_stack([P[:, 0], -P[:, 1]]))
    assert d.max() == 0.0
    assert {tuple(sorted(q)) for q in Q} == {tuple(sorted(image[q])) for q in Q}
    p = P[Q]
    assert np.all((p[:, 2, 0] - p[:, 0, 0]) * (p[:, 3, 1] - p[:, 1, 1]) > (p[:, 3, 0] - p[:, 1, 0]) * (p[:, 2, 1] - p[:, 0, 1]))
    assert len(np.unique(mesh.edges["boundary"])) == len(mesh.edges["boundary"])        # one closed outline
    skew = [list(x) for x in case.fin.planform.outline]
    skew[2][1] += 0.02
    assert mirror_line(with_values(case, {"fin.planform": {"outline": skew}})) is None

    s = prepare(with_values(case, {"swim.cycles": 1, "swim.steps_per_cycle": 64}), root / "meshes", water=False).system
    h = swim.run(s)[0]["histories"]
    peak = np.abs(h["lift"]).max()
    for k in ("side_force", "roll_moment", "yaw_moment"):
        assert np.abs(h[k]).max() < 1e-8 * peak, k
