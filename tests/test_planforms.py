"""Planform families (`fin.planform: {family: ...}`) and plies on part of the span
(`fin.layers[].span`, `rails`): each outline against its closed-form area and symmetry, the
errors of each key out of range, the shape replaced whole through `extends`, the elliptic
family's span efficiency on the steady lattice, a family swum end to end; the elements under
rails and a spine against the test's own side edges, the limits of a ply across the whole span
and of a band given as an outline, and the ply map of `fin validate`."""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from fincli import planforms
from fincli.config import ConfigError, load_case, with_values
from fincli.flow import stream3d as s3
from fincli.flow.lattice import Lattice

from conftest import fin

ROOT = Path(__file__).resolve().parents[1]
A4 = ROOT / "configs" / "3d" / "A-4L.yaml"
B, C = 0.7, 0.6                      # span and chord [m]


def _area(P: np.ndarray) -> float:
    return 0.5 * abs(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]))


def _lunate_area(chord, sweep, root, span):
    """Twice the half's: under the trailing edge x = C + T (z/s)^2 from 0 to s, less the part ahead
    of the outer edge x = (C + T) ((z - r) / (s - r))^2 from r to s."""
    s, r = span / 2, root / 2
    return 2 * (chord * s + sweep * s / 3 - (chord + sweep) * (s - r) / 3)


FAMILIES = {
    "trapezoid": ({"span": B, "chord": C, "tip_chord": 0.3}, (C + 0.3) / 2 * B, C),
    "trapezoid-sweep": ({"span": B, "chord": C, "sweep": 20.0},
                        (C + C - B / 2 * math.tan(math.radians(20))) / 2 * B, C),
    "trapezoid-taper": ({"span": B, "area": 0.315, "taper": 0.5}, 0.315, 0.315 / (0.75 * B)),
    "ellipse": ({"span": B, "chord": C}, math.pi / 4 * B * C, C),
    "delta": ({"span": B, "chord": C}, B * C / 2, C),
    "lunate": ({"span": B, "chord": C, "tip_sweep": 0.25, "root": 0.2}, _lunate_area(C, 0.25, 0.2, B), C + 0.25),
    # a straight trailing edge through three points: PCHIP reproduces it, the trapezoid's area
    "spline": ({"span": B, "trailing_edge": [[0, C], [0.15, C - 0.15 * 0.3 / 0.35], [0.35, 0.3]]},
               (C + 0.3) / 2 * B, C),
}


@pytest.mark.parametrize("name", FAMILIES)
def test_each_family_is_a_symmetric_outline_rooted_on_x_0_with_its_area(name):
    """The outline: the root edge on x = 0 (two points at least, none ahead of it), the -z half the
    exact mirror of the +z half, the span and the length as given, and the polygon's area against
    the family's closed form (to the curved edges' polyline error: 32 pieces a half give 2e-3 on
    the ellipse; the straight ones exactly)."""
    values, area, length = FAMILIES[name]
    P = np.array(planforms.outline(name.split("-")[0], values))
    assert P[:, 0].min() == 0.0 and np.sum(P[:, 0] == 0.0) >= 2
    assert {(x, -z) for x, z in map(tuple, P)} == set(map(tuple, P))
    assert np.ptp(P[:, 1]) == pytest.approx(B, rel=1e-12) and P[:, 0].max() == pytest.approx(length, rel=1e-12)
    curved = name in ("ellipse", "lunate")
    assert _area(P) == pytest.approx(area, rel=3e-3 if curved else 1e-12)


def _case(tmp_path, planform: dict, name="f"):
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"extends": str(A4), "name": name, "fin": {"planform": planform,
                                    "layers": [{"length": 0.6, "angle": 0}, {"length": 0.4, "angle": 90}]}}))
    return path


@pytest.mark.parametrize("planform, key", [
    ({"family": "oval", "span": B, "chord": C}, "fin.planform.family"),
    ({"family": "ellipse", "chord": C}, "fin.planform.span"),
    ({"family": "ellipse", "span": 0.0, "chord": C}, "fin.planform.span"),
    ({"family": "ellipse", "span": B, "chord": "wide"}, "fin.planform.chord"),
    ({"family": "ellipse", "span": B, "chord": C, "tip_chord": 0.2}, "fin.planform.tip_chord"),
    ({"family": "trapezoid", "span": B, "chord": C}, "fin.planform.tip_chord"),
    ({"family": "trapezoid", "span": B, "chord": C, "tip_chord": -0.1}, "fin.planform.tip_chord"),
    ({"family": "trapezoid", "span": B, "chord": C, "tip_chord": 0.3, "sweep": 5.0}, "fin.planform.sweep"),
    ({"family": "trapezoid", "span": B, "chord": C, "sweep": 60.0}, "fin.planform.sweep"),
    ({"family": "trapezoid", "span": B, "sweep": 10.0, "taper": 1.0}, "fin.planform.taper"),
    ({"family": "trapezoid", "span": B, "area": -0.3, "taper": 0.5}, "fin.planform.area"),
    ({"family": "lunate", "span": B, "chord": C, "tip_sweep": -0.1}, "fin.planform.tip_sweep"),
    ({"family": "lunate", "span": B, "chord": C, "tip_sweep": 0.1, "root": 0.7}, "fin.planform.root"),
    ({"family": "spline", "span": B, "trailing_edge": [[0.1, C], [0.35, 0.3]]}, "fin.planform.trailing_edge"),
    ({"family": "spline", "span": B, "trailing_edge": [[0, C], [0.3, 0.3]]}, "fin.planform.trailing_edge"),
    ({"family": "spline", "span": B, "trailing_edge": [[0, C], [0.2, 0.0], [0.35, 0.3]]}, "fin.planform.trailing_edge"),
    ({"family": "spline", "span": B, "trailing_edge": "curved"}, "fin.planform.trailing_edge"),
    ({"chord": C, "span": B}, "fin.planform.chord"),
])
def test_a_planform_out_of_range_is_one_line_naming_the_key(tmp_path, planform, key):
    with pytest.raises(ConfigError) as e:
        load_case(_case(tmp_path, planform))
    assert e.value.key == key, str(e.value)


def test_outline_and_family_together_are_refused_and_extends_replaces_the_shape(tmp_path):
    """The shipped case's outline is replaced whole by a family given in a file that extends it
    (not merged with it); an outline and a family in one mapping are refused, naming the outline;
    and `fin validate` prints the family's outline in one line, without a traceback."""
    case = load_case(_case(tmp_path, {"family": "delta", "span": B, "chord": C}))
    assert case.fin.planform.family == "delta" and len(case.fin.planform.outline) == 3
    assert case.fin.planform.area == pytest.approx(B * C / 2)
    bad = tmp_path / "both.yaml"
    bad.write_text(yaml.safe_dump({"extends": str(_case(tmp_path, {"family": "delta", "span": B, "chord": C})),
                                   "name": "both", "fin": {"planform": {"family": "delta", "span": B, "chord": C,
                                                                        "outline": [[0, 0], [1, 0], [1, 1]]}}}))
    with pytest.raises(ConfigError) as e:
        load_case(bad)
    assert e.value.key == "fin.planform.outline"
    r = fin("validate", _case(tmp_path, {"family": "lunate", "span": B, "chord": 0.4, "tip_sweep": 0.2}, "moon"))
    assert r.returncode == 0, r.stderr
    assert "# planform: lunate, 0.6 m long, 0.7 m across" in r.stderr and "Traceback" not in r.stderr


def test_fin_validate_prints_the_swims_lattice(tmp_path):
    """`swim.panels: auto` resolved as `fin swim` will: 16 rings along the chord and as many across
    on a span under 4 chords; 10 chords of span get 16 x 10 / 4 = 40 across; a whole number of
    panels is that many along the chord, with at least 16 across."""
    r = fin("validate", _case(tmp_path, {"family": "lunate", "span": B, "chord": 0.4, "tip_sweep": 0.2}, "moon"))
    assert r.returncode == 0, r.stderr
    assert "# fin swim's lattice: 16 x 16 rings (swim.panels auto" in r.stderr
    r = fin("validate", _case(tmp_path, {"family": "trapezoid", "span": 6.0, "chord": 0.6, "tip_chord": 0.6}, "wide"))
    assert r.returncode == 0, r.stderr
    assert "# fin swim's lattice: 16 x 40 rings" in r.stderr
    few = tmp_path / "few.yaml"
    few.write_text(yaml.safe_dump({"extends": str(A4), "name": "few", "swim": {"panels": 6}}))
    r = fin("validate", few)
    assert r.returncode == 0, r.stderr
    assert "# fin swim's lattice: 6 x 16 rings (swim.panels)" in r.stderr


def _span_efficiency(outline, alpha=np.radians(2.0), nc=8, ns=32):
    """C_L^2 / (pi AR C_Di) of the steady lattice, C_Di in the Trefftz plane from the trailing
    edge's circulation by the test's own Glauert series (as test_swim3d's glide)."""
    L = Lattice.of(outline, nc, ns)
    r = s3.steady(L, alpha)
    P = np.asarray(outline)
    b, S = float(np.ptp(P[:, 1])), _area(P)
    z, G = L.rings[-1, :, 1], r["G"][-1]
    theta = np.arccos(np.clip(-2 * 0.5 * (z[1:] + z[:-1]) / b, -1, 1))
    n = np.arange(1, 16, 2)                                   # a symmetric loading: odd terms
    A = np.linalg.lstsq(np.sin(np.outer(theta, n)), G / (2 * b), rcond=None)[0]
    aspect = b ** 2 / S
    cdi = np.pi * aspect * np.sum(n * A ** 2)
    cl = np.pi * aspect * A[0]
    return cl ** 2 / (np.pi * aspect * cdi)


def test_the_elliptic_family_loads_the_span_elliptically():
    """On the steady lattice at 2 deg (aspect ratio 4.7), the elliptic planform's span loading is
    near elliptic: a span efficiency of at least 0.99 and at most 1 (Prandtl's 1 is for an
    elliptic chord on a straight quarter-chord line; this family's straight leading edge sweeps
    that line back at the tips; measured 0.9915, 0.9935 with 64 strips). The delta's chord falls
    linearly to its tips and loads them too little: at least 0.05 lower (measured 0.893)."""
    e = {name: _span_efficiency(planforms.outline(name, v))
         for name, v in (("ellipse", {"span": 2.8, "chord": C}), ("delta", {"span": 2.8, "chord": 2 * C}))}
    assert 0.99 <= e["ellipse"] <= 1.0 + 1e-6
    assert e["delta"] < e["ellipse"] - 0.05


def test_a_family_swims_end_to_end_with_no_side_force(tmp_path):
    """`fin swim` on a trapezoid family (a coarse plate, 4 rings along the chord, a cycle of 48 steps): it
    runs through the command, and the mirrored mesh of the generated outline leaves the side
    force at round-off against the lift (below 1e-8 of its peak)."""
    path = _case(tmp_path, {"family": "trapezoid", "span": 0.72, "chord": C, "tip_chord": 0.4}, "trap")
    text = yaml.safe_load(path.read_text())
    text.update({"mesh": {"fin_size": 0.05}, "swim": {"panels": 4, "cycles": 1, "steps_per_cycle": 48}})
    path.write_text(yaml.safe_dump(text))
    r = fin("swim", path, "-o", tmp_path / "trap.h5", "--mesh-dir", tmp_path / "m")
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "trap.h5") as f:
        lift = np.abs(f["swim/lift"][()]).max()
        assert np.abs(f["swim/side_force"][()]).max() < 1e-8 * lift


# -- plies on part of the span: `fin.layers[].span` and `rails`

RECT = [[0, -0.25], [0, 0.25], [0.8, 0.25], [0.8, -0.25]]


def _plies_case(tmp_path, layers, outline=RECT, name="p", **extra):
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"extends": str(A4), "name": name,
                                    "fin": {"planform": {"outline": outline}, "layers": layers},
                                    "mesh": {"fin_size": 0.025}, **extra}))
    return load_case(path)


def _tip(case):
    from fincli import static
    from fincli.runs import prepare

    sys_ = prepare(case, Path(case.source).parent / "m", water=False).system
    return np.asarray(static.solve(sys_).tip_displacement, float)


def _regions(case):
    """Each element's centroid (ne, 2) and the plies covering it, from the plate's mesh."""
    from fincli.geometry import build_mesh

    m = build_mesh(case)
    return m.points[m.quads].mean(axis=1), [m.regions[r] for r in m.region]


@pytest.mark.parametrize("outline", [RECT, [[0, -0.12], [0, 0.12], [0.8, 0.36], [0.8, -0.36]]])
def test_rails_and_a_spine_cover_what_they_say(tmp_path, outline):
    """On a rectangle and on a planform widening from 0.24 to 0.72 m (straight side edges, half
    width h(x) = 0.12 + 0.3 x), the elements under a `rails: 0.05` ply are those within 0.05 m of
    the side edge across the span (|z| > h(x) - 0.05) and short of its length, and those under a
    `span: [-0.06, 0.06]` ply those within it: element by element, by the centroids, against the
    test's own h(x); and the mesh of the symmetric plies is mirrored (no side of the centre
    line differs: the same counts)."""
    layers = [{"length": 0.8, "angle": 0}, {"length": 0.6, "angle": 0, "rails": 0.05},
              {"length": 0.5, "angle": 90, "span": [-0.06, 0.06]}]
    c, plies = _regions(_plies_case(tmp_path, layers, outline))
    P = np.asarray(outline, float)
    h = np.interp(c[:, 0], [0, 0.8], [P[1, 1], P[2, 1]])
    rail = np.array([1 in p for p in plies])
    spine = np.array([2 in p for p in plies])
    assert np.array_equal(rail, (np.abs(c[:, 1]) > h - 0.05) & (c[:, 0] < 0.6))
    assert np.array_equal(spine, (np.abs(c[:, 1]) < 0.06) & (c[:, 0] < 0.5))
    assert rail.any() and spine.any()
    assert np.sum(rail & (c[:, 1] > 0)) == np.sum(rail & (c[:, 1] < 0))


def test_a_ply_across_the_whole_span_is_the_ply_by_its_length(tmp_path):
    """Limits: a `span` reaching past both side edges is the plain ply of that length (the static
    tip deflection to 1e-5: the band's polygon cuts the blade where the plain ply's line does, but
    gmsh places the nodes a little differently; measured 6.6e-7, against 3 for the ply missing);
    a band ply equals the same band given as the ply's own outline (the path that existed
    before; to 1e-9, measured 5e-11); and a spine stiffens the fin (its tip deflects less; the plies 1.5 mm each)."""
    base = [{"length": 0.8, "angle": 0, "thickness": 1.5e-3}, {"length": 0.6, "angle": 90, "thickness": 1.5e-3}]
    plain = _tip(_plies_case(tmp_path, base + [{"length": 0.5, "angle": 0, "thickness": 1.5e-3}], name="plain"))
    wide = _tip(_plies_case(tmp_path, base + [{"length": 0.5, "angle": 0, "thickness": 1.5e-3, "span": [-0.4, 0.4]}], name="wide"))
    assert wide == pytest.approx(plain, rel=1e-5, abs=1e-12)
    band = _tip(_plies_case(tmp_path, base + [{"length": 0.5, "angle": 0, "thickness": 1.5e-3, "span": [-0.1, 0.1]}], name="band"))
    own = _tip(_plies_case(tmp_path, base + [{"outline": [[0, -0.1], [0.5, -0.1], [0.5, 0.1], [0, 0.1]],
                                              "angle": 0, "thickness": 1.5e-3}], name="own"))
    assert band == pytest.approx(own, rel=1e-9, abs=1e-12)
    bare = _tip(_plies_case(tmp_path, base, name="bare"))
    assert abs(plain[1]) < abs(band[1]) < abs(bare[1])


@pytest.mark.parametrize("layer, key", [
    ({"length": 0.6, "span": [0.1, -0.1]}, "fin.layers[1].span"),
    ({"length": 0.6, "span": [0.3, 0.4]}, "fin.layers[1].span"),
    ({"length": 0.6, "span": "centre"}, "fin.layers[1].span"),
    ({"length": 0.6, "span": [0, "a"]}, "fin.layers[1].span[1]"),
    ({"length": 0.6, "rails": 0.0}, "fin.layers[1].rails"),
    ({"length": 0.6, "rails": 0.3}, "fin.layers[1].rails"),
    ({"length": 0.6, "rails": 0.05, "span": [-0.1, 0.1]}, "fin.layers[1].span"),
    ({"outline": [[0, -0.1], [0.5, -0.1], [0.5, 0.1]], "rails": 0.05}, "fin.layers[1].rails"),
])
def test_a_ply_region_out_of_range_is_one_line_naming_the_key(tmp_path, layer, key):
    with pytest.raises(ConfigError) as e:
        _plies_case(tmp_path, [{"length": 0.8}, layer])
    assert e.value.key == key, str(e.value)


def test_the_first_ply_and_a_2d_ply_cover_the_whole_width(tmp_path):
    with pytest.raises(ConfigError) as e:
        _plies_case(tmp_path, [{"length": 0.8, "rails": 0.05}])
    assert e.value.key == "fin.layers[0].rails"
    path = tmp_path / "strip.yaml"
    path.write_text(yaml.safe_dump({"extends": str(ROOT / "configs" / "A-3L.yaml"), "name": "strip",
                                    "fin": {"layers": [{"length": 0.8}, {"length": 0.6, "span": [-0.1, 0.1]}]}}))
    with pytest.raises(ConfigError) as e:
        load_case(path)
    assert e.value.key == "fin.layers[1].span"


def test_fin_validate_prints_the_ply_map(tmp_path):
    """The map's cells count the plies: 3 on the spine near the root, 2 on the side edges under
    the rails beyond the second ply's end, '.' off a tapered blade's corners."""
    outline = [[0, -0.12], [0, 0.12], [0.8, 0.36], [0.8, -0.36]]
    layers = [{"length": 0.8}, {"length": 0.6}, {"length": 0.8, "rails": 0.04}, {"length": 0.3, "span": [-0.05, 0.05]}]
    case = _plies_case(tmp_path, layers, outline, name="map")
    r = fin("validate", case.source)
    assert r.returncode == 0, r.stderr
    rows = [line[4:].strip() for line in r.stderr.splitlines() if line.startswith("#   ")]
    mid = rows[len(rows) // 2]
    assert mid[0] == "3" and mid[-1] == "1"
    assert rows[0][-1] == "2" and rows[0][0] == "."


def test_a_ply_left_out_is_not_there_and_the_others_keep_their_thickness(tmp_path):
    """`present: false` drops the ply: the case has one ply fewer, the others keep e / N of the N
    listed; every ply left out is an error naming fin.layers; a non-boolean names the key."""
    layers = [{"length": 0.8}, {"length": 0.6, "present": False}, {"length": 0.5, "span": [-0.1, 0.1]}]
    case = _plies_case(tmp_path, layers)
    assert len(case.fin.layers) == 2 and case.fin.layers[1].pieces is not None
    assert all(p.thickness == pytest.approx(case.fin.height * 3 / 2 / 3) for p in case.fin.layers)
    with pytest.raises(ConfigError) as e:
        _plies_case(tmp_path, [{"length": 0.8, "present": False}])
    assert e.value.key == "fin.layers"
    with pytest.raises(ConfigError) as e:
        _plies_case(tmp_path, [{"length": 0.8}, {"length": 0.6, "present": "no"}])
    assert e.value.key == "fin.layers[1].present"


def test_a_plates_mass_is_its_plies_areas_times_rho_t(tmp_path):
    """The study metric `mass` of a 3D design, from its result file's mesh: on the rectangle
    (0.8 x 0.5 m) with plies 0.8 and 0.4 long and a spine [-0.1, 0.1] 0.6 long, rho t times
    0.4 + 0.2 + 0.12 m^2, to round-off; and the planform metrics."""
    from fincli import results
    from fincli.runs import prepare
    from fincli.study.designs import metrics_of

    th = 1e-3
    layers = [{"length": 0.8, "thickness": th}, {"length": 0.4, "thickness": th},
              {"length": 0.6, "thickness": th, "span": [-0.1, 0.1]}]
    case = _plies_case(tmp_path, layers)
    sys_ = prepare(case, tmp_path / "m", water=False).system
    path = tmp_path / "r.h5"
    with results.ResultWriter(path, case) as w:
        w.mesh(sys_)
    m = metrics_of(path, case)
    rho = case.materials[case.fin.layers[0].material].density
    assert m["mass"] == pytest.approx(rho * th * (0.4 + 0.2 + 0.12), rel=1e-12)
    assert m["planform_area"] == pytest.approx(0.4) and m["span"] == pytest.approx(0.5)
    assert m["aspect_ratio"] == pytest.approx(0.625)


def test_the_point_finder_without_triangles_agrees_with_the_triangle_finder():
    """`element._locate_near` (taken where matplotlib's triangle finder refuses a mesh, as it did
    a design's with two nodes at one point) finds the same quadrilateral and reference point for
    points inside the shipped plate, and the bilinear map takes them back to the points."""
    from fincli.geometry import build_mesh
    from fincli.plate import element as el

    m = build_mesh(load_case(A4))
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(0.01, 0.79, 500), rng.uniform(-0.11, 0.11, 500)])
    (q0, xi0), (q1, xi1) = el.locate_in_quads(m, pts), el._locate_near(m, pts)
    N, _ = el.shape(xi1)
    assert np.abs(np.einsum("gi,gid->gd", N, m.points[m.quads[q1]]) - pts).max() < 1e-12
    same = q0 == q1                       # a point on an edge shared by two may go either way
    assert same.mean() > 0.99 and np.abs(xi0[same] - xi1[same]).max() < 1e-9


# -- the design loop against a known optimum: the best untwisted trapezoid

def _lifting_line_e(chord_of, b: float, terms: int = 40) -> float:
    """Prandtl's lifting line by Glauert's series (odd terms, collocated over the half span):
    sum A_n sin(n th) (n mu + sin th) = mu alpha sin th, mu = 2 pi c / (4 b); e = 1 / (1 + delta),
    delta = sum_{n>1} n (A_n / A_1)^2 (independent of alpha for an untwisted wing)."""
    th = np.linspace(0.0, np.pi / 2, terms + 1)[1:]
    n = np.arange(1, 2 * terms, 2)
    mu = chord_of(0.5 * b * np.cos(th)) * 2 * np.pi / (4 * b)
    A = np.linalg.solve(np.sin(np.outer(th, n)) * (mu[:, None] * n[None] + np.sin(th)[:, None]), mu * np.sin(th))
    return 1.0 / (1.0 + np.sum(n[1:] * (A[1:] / A[0]) ** 2))


def _golden(f, lo: float, hi: float, tol: float = 0.01) -> float:
    """The maximiser of a unimodal f on [lo, hi] by golden sections."""
    g = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


def test_the_design_loop_finds_the_best_untwisted_trapezoid():
    """At a fixed span (2 m) and area (0.5 m^2, aspect ratio 8) the induced drag at a fixed lift
    coefficient is least where the span efficiency is largest: the loop (golden sections over the
    trapezoid family's taper, each design the steady lattice's Trefftz-plane efficiency) against
    the test's own lifting line (Glauert's series, the classic answer: a taper of 0.36, e 0.988).
    The lattice's optimum lies at a taper of 0.48 with e 0.996, within 0.15 of the lifting line's,
    both at least 0.98; the gap is the theories' (the lifting line has no chordwise extent: on a
    rectangle of this aspect ratio it gives 0.937 against the lattice's 0.972), and the lattice's
    curve is flat there, 0.27 % lower at the lifting line's taper (the test: 0.5 %). The spline family, its three
    half-span chords free at the same area, reaches at least the trapezoid's best."""
    b, S = 2.0, 0.5

    def trapezoid(lam):
        return planforms.outline("trapezoid", {"span": b, "area": S, "taper": lam})

    def ll(lam):
        c0 = 2 * S / (b * (1 + lam))
        return _lifting_line_e(lambda z: c0 * (1 + (lam - 1) * np.abs(z) / (b / 2)), b)

    lam_ll = _golden(ll, 0.1, 1.0, 1e-3)
    assert lam_ll == pytest.approx(0.36, abs=0.02) and ll(lam_ll) >= 0.98
    e_of = {}

    def lattice(lam):
        e_of[lam] = _span_efficiency(trapezoid(lam), nc=4, ns=32)
        return e_of[lam]

    lam = _golden(lattice, 0.1, 1.0, 0.02)
    best = max(e_of.values())
    assert abs(lam - lam_ll) < 0.15 and best >= 0.98
    assert _span_efficiency(trapezoid(lam_ll), nc=4, ns=32) > (1 - 5e-3) * best

    def spline(x):
        mid, tip = np.clip(x, 0.05, 2.0)
        pts = [[0.0, 1.0], [0.5, mid], [1.0, tip]]
        P = np.array(planforms.outline("spline", {"span": b, "trailing_edge": pts}))
        scale = S / _area(P)                                       # the same area: every chord scaled
        return planforms.outline("spline", {"span": b, "trailing_edge": [[z, x * scale] for z, x in pts]})

    from scipy.optimize import minimize

    lam_c = 2 * S / (b * (1 + lam))
    start = np.array([1 + (lam - 1) * 0.5, lam])                # the best trapezoid's chords, relative
    r = minimize(lambda x: -_span_efficiency(spline(x), nc=4, ns=32), start, method="Nelder-Mead",
                 options={"xatol": 1e-3, "fatol": 1e-5, "maxfev": 40})
    assert lam_c > 0 and -r.fun >= best - 1e-4


def test_a_3d_study_has_the_planform_columns_and_draws_its_pareto_fins(tmp_path):
    """A study on a 3D base (configs/3d/design.yaml) has the planform's area, span and aspect
    ratio among its metrics (columns and constraints), and `pareto_fins` draws each Pareto
    design from its case (the run itself: bench/design.py and `make design`, on Dask)."""
    from fincli.study.run import pareto_fins
    from fincli.study.spec import load_study

    study = tmp_path / "study.yaml"
    study.write_text(yaml.safe_dump({"base": str(ROOT / "configs" / "3d" / "design.yaml"), "analyses": ["swim"],
                                     "optimize": {"variables": {"fin.planform.taper": {"from": 0.4, "to": 1.0}},
                                                  "objectives": {"swim_efficiency": "max"},
                                                  "constraints": ["planform_area <= 0.41", "aspect_ratio >= 1"],
                                                  "trials": 2}}))
    st = load_study(study)
    assert {"planform_area", "span", "aspect_ratio", "mass"} <= set(st.metrics)
    (tmp_path / "out" / "cases").mkdir(parents=True)
    front = []
    for i, taper in enumerate((0.4, 0.9)):
        case = with_values(st.base, {"fin.planform.taper": taper, "name": f"t{i}"})
        (tmp_path / "out" / "cases" / f"t{i}.yaml").write_text(case.resolved_yaml())
        front.append({"id": f"t{i}", "swim_efficiency": 0.7 - 0.01 * i, "swim_tip_peak": 0.1})
    path = pareto_fins(tmp_path / "out", front, {"swim_efficiency": "max"})
    assert path.exists() and path.stat().st_size > 10_000
