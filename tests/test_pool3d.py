"""The 3D pool against independent values: the empty pool's modes, a disk's added mass, the
2D limit, coupled against incompressible water; and the shipped 3D configs through the CLI."""

from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.sparse.linalg as sla

from fincli import modal
from fincli.config import ConfigError, parse_case, with_values
from fincli.plate import reference as ref
from fincli.runs import prepare

from conftest import fin, modal_then_dynamic

ROOT = Path(__file__).resolve().parents[1]
CONFIGS_3D = sorted((ROOT / "configs" / "3d").glob("[AB]-*L.yaml"))


def test_empty_pool_modes_match_the_formula(tmp_path):
    """A box 1.2 x 0.7 x 1.0 m, free top, rigid elsewhere, its H and Q assembled on the mesh
    without the crack (the fin removed): the six lowest frequencies within 0.5 % of
    (c0 / 2) sqrt((i / Lx)^2 + (j / Lz)^2 + ((2k + 1) / (2 H))^2)."""
    from fincli.geometry import get_mesh
    from fincli.plate.pool import Water, water_matrices

    case = with_values(ref.disk_case(fin_size=0.035, edge_refine=1, edge_slope=1.0, far_size=0.035),
                       {"pool.length": 1.2, "pool.depth": 0.7, "pool.width": 1.0})
    pm, _ = get_mesh(case, tmp_path, part="pool")
    whole = Water(pm.points, pm.tets, pm.faces, pm.plate, pm.plate, np.zeros(0, np.int64), 0.0)
    H, Q = water_matrices(case, whole)[:2]
    lam = np.sort(sla.eigsh(H.tocsc(), k=6, M=Q.tocsc(), sigma=0, return_eigenvectors=False))
    f = np.sqrt(lam) / (2 * np.pi)
    exact = ref.pool_frequencies(1.2, 1.0, 0.7, case.sound_speed, 6)
    assert np.abs(f / exact - 1).max() < 5e-3, (f, exact)
    assert np.all(f >= exact * (1 - 1e-9))       # P1 in the Rayleigh quotient: never below


@pytest.mark.xdist_group("disk")     # one worker solves the fine disk for both
def test_disk_added_mass_within_two_percent(disk_added_mass):
    """A rigid disk, a = 0.1 m, broadside in a 1 m cube: within 2 % of 8 rho a^3 / 3, and closer
    than on the coarser outline of the next test (h_edge a / 64, graded twice as steeply: -4.3 %).
    The P1 jump falls to zero over the last element at the outline, so the discrete disk is a
    strip ~ h_edge / 2 smaller: the error is negative and linear in h_edge (bench/pool3d.py: -2.7,
    -1.6, -1.1 % at h_edge = a / 64, a / 128, a / 256 with this grading, Richardson limit -0.5 %,
    of which the 64-gon's area is -0.24 %)."""
    exact = ref.disk_added_mass(0.1)
    coarse = disk_added_mass(box=1.0, fin_size=0.025, edge_refine=16, edge_slope=0.2) / exact - 1
    fine = disk_added_mass(fin_size=0.025, edge_refine=32, edge_slope=0.1) / exact - 1
    assert -0.02 < fine < 0, fine
    assert coarse < fine, (coarse, fine)


@pytest.mark.xdist_group("disk")     # its 1 m cube is the test above's coarse disk
def test_disk_added_mass_converges_as_the_pool_grows(disk_added_mass):
    """The same disk (a coarser mesh) in cubes of 0.6, 1, 2 m: the walls' effect, which falls
    off as (a / distance)^3, shrinks: each change is less than a quarter of the one before."""
    e = [disk_added_mass(box=b, fin_size=0.025, edge_refine=16, edge_slope=0.2) for b in (0.6, 1.0, 2.0)]
    d1, d2 = e[0] - e[1], e[1] - e[2]
    assert d1 > 0 and d2 > 0, e                 # closer walls (a rigid floor) add mass
    assert d2 < 0.25 * d1, e


def test_two_d_limit_of_the_wet_fin(tmp_path):
    """A-2L as a 0.1 m wide strip in cylindrical bending between rigid front and back walls
    that touch its sides, against the 2D model's A-2L (default mesh, converged to 0.03 %): wet f1
    converges from above as the outline's layer is refined, to within 1 % at edge_refine 32.
    The 3D plate is a surface of no thickness in the water; the 2D fin is a body 5.8 mm thick,
    whose added mass is ~1 % larger (rectangular sections against the flat plate) and its wet f1
    ~0.5 % lower: the 3D value's limit lies that much above the 2D one (in vacuum the two agree
    to 1.4e-4)."""
    from fincli.config import load_case

    sys2 = prepare(load_case(ROOT / "configs" / "A-2L.yaml"), tmp_path / "2d").system
    f2 = modal.solve(sys2, "water", 1).frequency[0]
    err = []
    for r, slope in ((8, 0.3), (16, 0.15), (32, 0.1)):
        sys3 = prepare(ref.strip_case([(0.8, 0), (0.6, 90)], 0.1, 0.025, r, slope), tmp_path / "3d").system
        err.append(modal.solve(sys3, "water", 1).frequency[0] / f2 - 1)
    assert err[0] > err[1] > err[2] > 0, err
    assert err[2] < 0.01, err


def test_two_d_limit_of_the_dynamics(tmp_path):
    """The strip's 10 s heave + pitch run against the 2D model's A-2L (per metre of span): the
    lift, moment and tip peaks approach the 2D ones as the edges refine, within 8 % at
    edge_refine 16 (-10.0, -6.8, -5.3 % at 8, 16, 32: bench/pool3d.py). The peaks are set by the
    centrifugal load at twice the kick frequency, 0.45 Hz against wet f1 0.58 Hz, where the
    response magnifies f1's edge error threefold."""
    from fincli import reduced
    from fincli.config import load_case

    def peaks(s, span):
        out = reduced.run(s)[0]
        return np.array([np.abs(out["lift"]).max() / span, np.abs(out["moment"]).max() / span,
                         np.abs(out["tip_displacement"][:, 1]).max()])

    two = peaks(prepare(load_case(ROOT / "configs" / "A-2L.yaml"), tmp_path / "2d").system, 1.0)
    err = [peaks(prepare(ref.strip_case([(0.8, 0), (0.6, 90)], 0.1, 0.025, r, sl), tmp_path / "3d").system, 0.1)
           / two - 1 for r, sl in ((8, 0.3), (16, 0.15))]
    assert np.all(err[0] < err[1]) and np.all(err[1] < 0), err
    assert np.abs(err[1]).max() < 0.08, err


STIFF = {"materials.ply.micromechanics.fiber.E": 38e12, "materials.ply.micromechanics.matrix.E": 3.45e12}


def test_rigid_plate_in_heave_has_the_lift_of_its_displaced_water(tmp_path):
    """A 3D fin 1000 times stiffer than the ply, heave only: the pool is carried rigidly with the
    ankle, so the pressure jumps nowhere and the lift is that of the water the plate's volume
    displaces, rho0 V h''(t) (the 2D model's test, in N). A surface without the displaced-water
    term would have no lift at all."""
    from fincli import reduced

    case = with_values(ref.strip_case([(0.8, 0), (0.6, 90)], 0.1, 0.05, 8, 0.3),
                       {**STIFF, "dynamic.kinematics.pitch_amplitude": 0.0})
    s = prepare(case, tmp_path).system
    out = reduced.run(s, duration=1 / 0.225, time_step=1 / 0.225 / 200)[0]
    volume = 0.1 * (0.6 * 5.8e-3 + 0.2 * 2.9e-3)                      # 0.1 m wide, two plies
    h2 = reduced.Motion.of(case.dynamic.kinematics).heave(out["time"], 2)
    want = 1000.0 * volume * h2
    rms = np.sqrt(np.mean((out["lift"] - want) ** 2)) / np.sqrt(np.mean(want ** 2))
    assert rms < 1e-6, rms
    assert np.abs(out["side_force"]).max() < 1e-3 * np.abs(want).max()


def test_two_d_limit_of_the_frame_loads(tmp_path):
    """The strip of the 2D-limit test under each frame field held steady (the quasi-static load
    of `fin dynamic`), lift and pitching moment per metre of span against the 2D model's: the
    heave field (ey) to 1e-3, which only the displaced water carries; the centrifugal field
    (rad), the largest, within 4 % (the edges' convergence, as for wet f1). The pitch
    acceleration field (rot), which is not a gradient, is left out: there the 2D fin's
    thickness also changes the flow round it (lift 1.01 N/m in 2D, 1.47 in 3D)."""
    from fincli.config import load_case

    def per_field(s, rows, span, direct=None):
        out = []
        for f in range(4):
            u, p = modal.static_response(s, s.fs_basis[f], s.fp_basis[f])
            r = np.array([s.force_rows[i] @ p for i in rows])
            if direct is not None:
                r = r + direct[:2, f]
            out.append(r / span)
        return np.array(out)

    s3 = prepare(ref.strip_case([(0.8, 0), (0.6, 90)], 0.1, 0.025, 16, 0.15), tmp_path / "3d").system
    s2 = prepare(load_case(ROOT / "configs" / "A-2L.yaml"), tmp_path / "2d").system
    three = per_field(s3, (0, 1), 0.1, s3.displaced)        # 3D rows: R_y, M_z, M_x
    two = per_field(s2, (1, 2), 1.0)                       # 2D rows: R_x, R_y, M_z
    assert np.abs(three[1] / two[1] - 1).max() < 1e-3, (three[1], two[1])
    assert np.abs(three[3] / two[3] - 1).max() < 0.04, (three[3], two[3])


@pytest.fixture(scope="module")
def coarse_a4(tmp_path_factory):
    from fincli.config import load_case

    case = load_case(ROOT / "configs" / "3d" / "A-4L.yaml", {"mesh": {"fin_size": 0.05, "far_size": 0.3}})
    return prepare(case, tmp_path_factory.mktemp("a4")).system


def test_a_symmetric_pool_is_meshed_as_its_mirror_image(coarse_a4, tmp_path):
    """The shipped A-4L's planform is its own mirror image about the middle of its span, and so
    is its pool (`meshing.box.halved`): the water's mesh is one half and its image about
    z = W / 2, every point's, tetrahedron's and plate triangle's image in it, the front face the
    back's image, every tetrahedron of positive volume; in a 1 s `fin dynamic` in water the side
    force, roll and yaw are round-off (measured 1e-11 of the lift's peak on the shipped mesh;
    the whole box meshed, as before, gave 5e-6); a planform with one corner moved is meshed
    whole."""
    from scipy.spatial import cKDTree

    from fincli import reduced
    from fincli.geometry import get_mesh
    from fincli.meshing.box import halved

    case = coarse_a4.case
    W = case.pool.width
    assert halved(case)
    pm, _ = get_mesh(case, tmp_path, part="pool")
    P = pm.points
    d, image = cKDTree(P).query(P * [1, 1, -1] + [0, 0, W])
    assert d.max() < 1e-12 * W
    assert np.array_equal(np.sort(np.sort(image[pm.tets], axis=1), axis=0), np.sort(np.sort(pm.tets, axis=1), axis=0))
    for a, b in (("plate", "plate"), ("front", "back"), ("top", "top")):
        A = pm.plate if a == "plate" else pm.faces[a]
        B = pm.plate if b == "plate" else pm.faces[b]
        assert {tuple(sorted(t)) for t in image[A]} == {tuple(sorted(t)) for t in B}, a
    p = P[pm.tets]
    assert np.all(np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0]) > 0)
    out = reduced.run(coarse_a4, duration=1.0)[0]
    peak = np.abs(out["lift"]).max()
    for q in ("side_force", "roll_moment", "yaw_moment"):
        assert np.abs(out[q]).max() < 1e-9 * peak, q
    skew = [list(x) for x in case.fin.planform.outline]
    skew[2][1] += 0.02
    assert not halved(with_values(case, {"fin.planform": {"outline": skew}}))


def test_coupled_water_matches_incompressible_added_mass(coarse_a4):
    """The fin's first four wet modes with water of c0 = 1450 m/s and with c0 -> infinity (the
    added mass C H^-1 C^T) within 0.1 %: at 1 Hz the pool is far below its own modes."""
    w = modal.solve(coarse_a4, "water", 6)
    inc = modal.solve(coarse_a4, "water-incompressible", 4)
    fin_modes = w.frequency[w.fin_energy_fraction > 0.5][:4]
    assert len(fin_modes) == 4
    assert np.abs(fin_modes / inc.frequency - 1).max() < 1e-3, (fin_modes, inc.frequency)


def test_absorbing_faces_in_3d(tmp_path):
    """Four absorbing side faces of the 3D pool: their face mass sums to their area (B is it over
    rho0 c0, on the pressure dofs off the free top); the fin's wet
    modes (0.6-8 Hz, wavelengths of 200 m and more in a 5 m pool) barely radiate: frequencies
    of the rigid pool's to 1e-4, damping ratios in [0, 1e-4]."""
    from fincli.config import load_case

    cfg = ROOT / "configs" / "3d" / "A-2L.yaml"
    coarse = {"mesh": {"fin_size": 0.05, "far_size": 0.3}}
    sides = {"left": "absorbing", "right": "absorbing", "front": "absorbing", "back": "absorbing"}
    case = load_case(cfg, {**coarse, "pool": {"boundaries": sides}})
    s = prepare(case, tmp_path).system
    from fincli.fem import assembly as asm
    from fincli.plate.pool import face_mass

    P, w = case.pool, s.water
    area = 2 * P.depth * (P.length + P.width)
    every = asm.reduced_numbering(len(w.points), np.arange(len(w.points)))     # the top's nodes too
    B = face_mass(w.points, np.concatenate([w.faces[k] for k in sides]), 1.0, every)
    assert B.sum() == pytest.approx(area, rel=1e-12)
    assert s.B.shape == (s.n_p, s.n_p) and s.B.sum() < area / (case.water_density * case.sound_speed)
    damped = modal.solve(s, "water", 4)
    rigid = modal.solve(prepare(load_case(cfg, coarse), tmp_path).system, "water", 4)
    assert np.abs(damped.frequency / rigid.frequency - 1).max() < 1e-4
    assert np.all(damped.damping_ratio >= 0) and damped.damping_ratio.max() < 1e-4, damped.damping_ratio


def test_reduced_3d_dynamics_against_every_dof(coarse_a4):
    """The coarse A-4L plate's 0.5 s run on the reduced model against the full coupled system
    stepped on every dof (`dynamic.run`, which takes the plate's outputs from the model as the
    reduced solver does: the linear rows, the second-order thrust, side force and yaw, the
    displaced water's share): every series within 1e-4 of its peak (measured: 1.4e-5 at most;
    the side force, roll and yaw, round-off on the mirrored meshes, against the lift's and the
    moment's peaks)."""
    from fincli import dynamic as dyn
    from fincli import reduced

    red = reduced.run(coarse_a4, duration=0.5)[0]
    full = dyn.run(coarse_a4, duration=0.5)[0]
    scale = {"side_force": "lift", "roll_moment": "moment", "yaw_moment": "moment"}
    for q in ("thrust", "lift", "moment", "side_force", "roll_moment", "yaw_moment", "tip_displacement"):
        assert np.abs(red[q] - full[q]).max() < 1e-4 * np.abs(full[scale.get(q, q)]).max(), q


def test_amg_and_lu_water_solves_agree(disk_added_mass):
    """water.solver: amg (conjugate gradients, smoothed-aggregation multigrid) gives the disk's
    added mass of the LU within 1e-8 of it."""
    lu = disk_added_mass(fin_size=0.05, edge_refine=8, edge_slope=0.3, solver="lu")
    amg = disk_added_mass(fin_size=0.05, edge_refine=8, edge_slope=0.3, solver="amg")
    assert abs(lu - amg) < 1e-8 * lu, (lu, amg)


@pytest.mark.parametrize("config", CONFIGS_3D, ids=[c.stem for c in CONFIGS_3D])
def test_shipped_3d_config_smoke_runs(tmp_path, config):
    """Every shipped 3D config: `fin modal` in vacuum and water, a short `fin dynamic` and a short
    `fin swim` on a coarse mesh, into one file; fin modes lower in water; forces in N, moments in
    N m."""
    coarse = ["--fin-size", 0.05, "--far-size", 0.3, "--mesh-dir", tmp_path / "meshes"]
    out = tmp_path / f"{config.stem}.h5"
    r = modal_then_dynamic(config, out, coarse)
    assert "side force" in r.stdout
    with h5py.File(out) as f:
        assert f.attrs["complete"]
        v, w = f["modal/vacuum/frequency"][()], f["modal/water/frequency"][()]
        fin_w = w[f["modal/water/fin_energy_fraction"][()] > 0.5]
        assert len(fin_w) >= 4 and np.all(fin_w < v[:len(fin_w)])
        d = f["dynamic"]
        assert d.attrs["error_estimate"] < d.attrs["tolerance"]
        assert d["lift"].attrs["units"] == "N" and d["moment"].attrs["units"] == "N m"
        assert len(d["lift"]) == 51 and np.all(np.isfinite(d["lift"][()]))
        # A planform and a stack symmetric about the fin's axis, the plate's and the pool's
        # meshes mirrored: side force and roll are round-off, the solves' (measured on this 50 mm
        # mesh: side force 3e-12 to 5e-10 of the lift, roll 3e-11 to 2.4e-9 of the moment, B-5L
        # the largest; the full solve on every dof gives B-5L's 4e-11 and 4.4e-9). Before the
        # pool was mirrored, the mesh's asymmetry: 1.6e-4 of the lift and 1.1e-3 of the moment.
        assert np.abs(d["side_force"][()]).max() < 1e-9 * np.abs(d["lift"][()]).max()
        assert np.abs(d["roll_moment"][()]).max() < 1e-8 * np.abs(d["moment"][()]).max()
    r = fin("swim", config, "-o", out, "--cycles", 1, "--steps-per-cycle", 16, *coarse)
    assert r.returncode == 0 and "efficiency" in r.stdout and "lattice of" in r.stdout, r.stderr
    with h5py.File(out) as f:
        assert f.attrs["complete"] and "modal" in f and "dynamic" in f
        assert len(f["swim/time"]) == 16 and f["swim/thrust"].attrs["units"] == "N"
        assert np.all(np.isfinite(f["swim/thrust"][()]))


def test_3d_report_sets_2d_and_3d_side_by_side(tmp_path):
    """fin report of a 2D and a 3D A-4L result: the table of wet f1 in 2D and 3D with the
    paper's 3D figure, the 3D wet mode pictures, the forces figure of the 3D run; fin export
    of the 3D result with the pool's pressure on its tetrahedra."""
    coarse3 = ["--fin-size", 0.05, "--far-size", 0.3, "--mesh-dir", tmp_path / "m"]
    a3, a2 = tmp_path / "A-4L-3d.h5", tmp_path / "A-4L.h5"
    for args in (("modal", ROOT / "configs" / "3d" / "A-4L.yaml", "-o", a3, *coarse3),
                 ("dynamic", ROOT / "configs" / "3d" / "A-4L.yaml", "-o", a3, "--duration", 0.5, *coarse3),
                 ("modal", ROOT / "configs" / "A-4L.yaml", "-o", a2, "--fin-size", 5.8e-3 / 4, "--far-size", 0.3,
                  "--mesh-dir", tmp_path / "m")):
        r = fin(*args)
        assert r.returncode == 0, r.stderr
    r = fin("export", a3, "-o", tmp_path / "vtk")
    assert r.returncode == 0, r.stderr
    import meshio

    with h5py.File(a3) as f:
        p1 = f["modal/water/p"][0]
    v = meshio.read(tmp_path / "vtk" / "A-4L-3d_water_mode_00001_water.vtu")
    assert v.cells[0].type == "tetra" and np.array_equal(v.point_data["pressure [Pa]"], p1)
    assert (tmp_path / "vtk" / "A-4L-3d_dynamic_water.pvd").exists()
    r = fin("report", a2, a3, "-o", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "rep" / "README.md").read_text()
    row = next(line for line in text.splitlines() if "7.74 / 1.13" in line)
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[0] == "A-4L" and len(cells) == 9, row
    f2, f3 = float(cells[2]), float(cells[5])           # wet f1 in 2D and 3D [Hz], both near 0.6
    assert 0.3 < f2 < 1.2 and 0.3 < f3 < 1.2, row
    for png in ("plate_modes_A-4L-3d.png", "plate_modes_A-4L-3d_water.png", "forces_A-3d.png"):
        assert (tmp_path / "rep" / png).stat().st_size > 10_000, png


@pytest.mark.parametrize("text,key,words", [
    ("fin:\n  layers:\n    - {length: 0.8}\nmesh: {edge_refine: 16}\n", "mesh.edge_refine", "model: 3d"),
    ("fin:\n  layers:\n    - {length: 0.8}\nmesh: {edge_slope: 0.1}\n", "mesh.edge_slope", "model: 3d"),
    ("model: 3d\nfin:\n  planform: {outline: [[0, -0.1], [0, 0.1], [0.8, 0.1], [0.8, -0.1]]}\n"
     "  layers:\n    - {length: 0.8}\nmesh: {edge_refine: 0.5}\n", "mesh.edge_refine", "at least 1"),
    ("fin:\n  layers:\n    - {length: 0.8}\nwater: {solver: cholesky}\n", "water.solver", "lu"),
])
def test_pool_config_errors(text, key, words):
    with pytest.raises(ConfigError) as e:
        parse_case(text)
    assert e.value.key == key and words in e.value.message, str(e.value)
