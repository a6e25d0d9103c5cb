"""The 3D plate's mesh: the planform and its ply regions, in quadrilaterals (gmsh, OCC kernel).

The planform polygon (x along the fin, z across, in gmsh's x-y plane) is fragmented by the ply
boundaries: a straight line across the blade at x = length for a ply given by its length, the
ply's own polygon for one given by its outline, and the polygons of one on part of the span
(`span`, `rails`: `planforms.band`, `planforms.rails`, each reaching past the blade where its
edge would meet the blade's own). Each resulting surface is a region of one
laminate (the plies that cover its centre), so that elements never straddle a ply drop.
Physical groups: `region<i>` (surfaces), `root` (the edge on x = 0), `tip` (the edges at the
largest x) and `boundary` (the whole outline). Quadrilaterals by Frontal-Delaunay for quads
and Blossom recombination, of size mesh.fin_size; written to `<mesh_dir>/<name>.msh` and reused
while the planform, the plies and the size stay the same (`meshing.cache`).

A planform whose outline and ply outlines are their own mirror images about the middle of its
span (`mirror_line`: every shipped one) is meshed on one half, z above that line, with the
line as the physical group `mirror`, and the mesh read back is that half and its mirror image,
joined on the line: so a symmetric fin is symmetric to round-off, and a symmetric kick gives no
side force, roll or yaw.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import Case
from .cache import Recipe
from .gmshio import compact, group_cells, physical_groups, sizes_from_fields_only, sorted_nodes, with_image, write_msh


@dataclass
class PlateMesh:
    """points (n, 2) in (x, z) [m]; quads (ne, 4) counter-clockwise; region (ne,) index into
    regions, the plies (0-based, bottom first) present in each; edges: root, tip, boundary as
    (k, 2) vertex pairs."""

    points: np.ndarray
    quads: np.ndarray
    region: np.ndarray
    regions: list
    edges: dict

    def summary(self) -> dict:
        p, q = self.points, self.quads
        e = np.concatenate([np.linalg.norm(p[q[:, i]] - p[q[:, (i + 1) % 4]], axis=1) for i in range(4)])
        return {"nodes": len(p), "triangles": 0, "quadrilaterals": len(q),
                "groups": {f"region{i} (plies {', '.join(str(k + 1) for k in r)})": int(np.sum(self.region == i))
                           for i, r in enumerate(self.regions)},
                "edges": {k: len(v) for k, v in self.edges.items()},
                "smallest_edge": float(e.min()), "largest_edge": float(e.max())}


def key_data(case: Case) -> dict:
    f = case.fin
    return {"model": "3d", "planform": [list(pt) for pt in f.planform.outline],
            "plies": [_ply_key(p) for p in f.layers],
            "size": case.mesh.fin_size, "mirrored": mirror_line(case) is not None}


def _ply_key(p) -> list:
    if p.outline is not None:
        return [list(pt) for pt in p.outline]
    if p.pieces is not None:                 # a ply on part of the span (a new key: older meshes keep theirs)
        return [p.length, [[list(pt) for pt in piece] for piece in p.pieces]]
    return [p.length]


def mirror_line(case: Case) -> float | None:
    """z [m] of the line about which the planform and every ply outline are their own mirror
    images (the middle of the planform's span), or None when one is not."""
    outline = np.asarray(case.fin.planform.outline, float)
    zc = 0.5 * (outline[:, 1].min() + outline[:, 1].max())
    tol = 1e-9 * max(1.0, float(np.ptp(outline, axis=0).max()))
    shapes = [[outline]] + [[np.asarray(p.outline, float)] for p in case.fin.layers if p.outline is not None] \
        + [[np.asarray(P, float) for P in p.pieces] for p in case.fin.layers if p.pieces is not None]
    return zc if all(mirrored(S, zc, tol) for S in shapes) else None


def mirrored(polygons: list, zc: float, tol: float) -> bool:
    """The polygons' corners (those where they turn) mirrored about z = zc are their corners (a
    ply's rails: the two edges' pieces, each the other's image)."""
    corners = []
    for P in polygons:
        a, b = np.roll(P, 1, axis=0) - P, np.roll(P, -1, axis=0) - P
        turn = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) > tol * (np.linalg.norm(a, axis=1) + np.linalg.norm(b, axis=1))
        corners.append(P[turn])
    C = np.vstack(corners)
    M = np.column_stack([C[:, 0], 2 * zc - C[:, 1]])
    return len(C) > 0 and all(np.min(np.abs(C - m).max(axis=1)) < tol for m in M)


def inside(points: np.ndarray, polygon) -> np.ndarray:
    """Points (n, 2) strictly inside a polygon ((x, z), ...), by ray casting."""
    poly = np.asarray(polygon, float)
    x, z = points[:, 0][:, None], points[:, 1][:, None]
    x0, z0 = poly[:, 0][None], poly[:, 1][None]
    x1, z1 = np.roll(poly[:, 0], -1)[None], np.roll(poly[:, 1], -1)[None]
    crosses = ((z0 > z) != (z1 > z)) & (x < x0 + (z - z0) * (x1 - x0) / np.where(z1 != z0, z1 - z0, 1.0))
    return np.count_nonzero(crosses, axis=1) % 2 == 1


def covering(case: Case, pts: np.ndarray) -> list[tuple]:
    """For each point (x, z), the plies that cover it."""
    cover = []
    for p in case.fin.layers:
        if p.outline is not None:
            cover.append(inside(pts, p.outline))
        elif p.pieces is not None:
            cover.append(np.any([inside(pts, P) for P in p.pieces], axis=0) & (pts[:, 0] < p.length))
        else:
            cover.append(pts[:, 0] < p.length)
    cover = np.array(cover)
    return [tuple(int(k) for k in np.flatnonzero(cover[:, i])) for i in range(len(pts))]


def ply_counts(case: Case, columns: int = 48, aspect: float = 2.0):
    """A grid over the planform: (x (columns,), z (rows,), counts (rows, columns)), each cell the
    number of plies covering its centre (`covering`), -1 off the blade; z from the top down,
    rows `aspect` times fewer per metre than columns."""
    P = np.asarray(case.fin.planform.outline, float)
    (x0, z0), (x1, z1) = P.min(axis=0), P.max(axis=0)
    rows = max(3, int(round(columns * (z1 - z0) / (x1 - x0) / aspect)))
    xs = x0 + (np.arange(columns) + 0.5) * (x1 - x0) / columns
    zs = z1 - (np.arange(rows) + 0.5) * (z1 - z0) / rows
    X, Z = np.meshgrid(xs, zs)
    pts = np.column_stack([X.ravel(), Z.ravel()])
    counts = np.array([len(c) for c in covering(case, pts)])
    counts[~inside(pts, P)] = -1
    return xs, zs, counts.reshape(rows, columns)


def ply_map(case: Case, columns: int = 48) -> list[str]:
    """The plate's plies as text (`ply_counts`): x (root to tip) across the page and z down it,
    each cell the number of plies (10 and more as letters), `.` off the blade. Rows are half as
    many per metre as columns (a character is about twice as tall as it is wide)."""
    digits = "0123456789abcdefghijklmnopqrstuvwxyz"
    _, _, counts = ply_counts(case, columns)
    return ["".join("." if n < 0 else digits[min(n, len(digits) - 1)] for n in row) for row in counts]


def build(gmsh, case: Case, path: Path) -> None:
    """Build the planform model, mesh it and write it to `path`."""
    gmsh.model.add(case.name)
    occ = gmsh.model.occ
    outline = case.fin.planform.outline

    def polygon(pts):
        tags = [occ.addPoint(x, z, 0) for x, z in pts]
        lines = [occ.addLine(tags[i], tags[(i + 1) % len(tags)]) for i in range(len(tags))]
        return occ.addPlaneSurface([occ.addCurveLoop(lines)])

    blade = polygon(outline)
    zs = [z for _, z in outline]
    zlo, zhi = min(zs) - 1.0, max(zs) + 1.0
    tools = []
    length = case.fin.planform.length
    zc = mirror_line(case)
    if zc is not None:                      # the half above the mirror line
        half = occ.addRectangle(-1.0, zc, 0.0, length + 2.0, zhi - zc)
        (_, blade), = occ.intersect([(2, blade)], [(2, half)])[0]
    for p in case.fin.layers:
        if p.outline is not None:
            tools.append((2, polygon(p.outline)))
        elif p.pieces is not None:
            tools += [(2, polygon(P)) for P in p.pieces]
        elif p.length < length * (1 - 1e-12):
            tools.append((1, occ.addLine(occ.addPoint(p.length, zlo, 0), occ.addPoint(p.length, zhi, 0))))
    if tools:
        occ.fragment([(2, blade)], tools)
    occ.synchronize()
    # Keep what lies inside the planform: the fragments of the blade.
    surfs, centres = [], []
    for _, t in gmsh.model.getEntities(2):
        c = occ.getCenterOfMass(2, t)
        surfs.append(t)
        centres.append((c[0], c[1]))
    centres = np.array(centres)
    keep = inside(centres, outline)
    if zc is not None:
        keep &= centres[:, 1] > zc
    drop = [(2, t) for t, k in zip(surfs, keep) if not k]
    if drop:
        occ.remove(drop, recursive=True)
    occ.synchronize()
    kept = [(2, t) for t, k in zip(surfs, keep) if k]
    bound = {abs(t) for _, t in gmsh.model.getBoundary(kept, combined=False, oriented=False)}
    free = [(1, t) for _, t in gmsh.model.getEntities(1) if t not in bound]
    if free:
        occ.remove(free, recursive=True)
        occ.synchronize()
    covers = covering(case, centres[keep])
    regions = sorted(set(covers))
    if () in regions:
        raise ValueError("a part of the planform has no ply: the first ply must cover the blade")
    for i, r in enumerate(regions):
        gmsh.model.addPhysicalGroup(2, [t for (_, t), c in zip(kept, covers) if c == r], name=f"region{i}:"
                                    + "-".join(str(k) for k in r))
    outer = {abs(t) for _, t in gmsh.model.getBoundary(kept, combined=True, oriented=False)}
    tol = 1e-6 * max(1.0, length)         # OCC pads bounding boxes by ~1e-7 m
    root, tip, mirror = [], [], []
    for c in sorted(outer):
        xmin, ymin, _, xmax, ymax, _ = gmsh.model.getBoundingBox(1, c)
        if abs(xmin) < tol and abs(xmax) < tol:
            root.append(c)
        if abs(xmin - length) < tol and abs(xmax - length) < tol:
            tip.append(c)
        if zc is not None and abs(ymin - zc) < tol and abs(ymax - zc) < tol:
            mirror.append(c)
    if not root:
        raise ValueError("the planform has no root edge on x = 0")
    gmsh.model.addPhysicalGroup(1, root, name="root")
    if tip:
        gmsh.model.addPhysicalGroup(1, tip, name="tip")
    gmsh.model.addPhysicalGroup(1, sorted(outer - set(mirror)), name="boundary")
    if mirror:
        gmsh.model.addPhysicalGroup(1, mirror, name="mirror")
    h = case.mesh.fin_size
    gmsh.option.setNumber("Mesh.MeshSizeMin", h)
    gmsh.option.setNumber("Mesh.MeshSizeMax", h)
    sizes_from_fields_only(gmsh)
    gmsh.option.setNumber("Mesh.Algorithm", 8)               # Frontal-Delaunay for quads
    gmsh.option.setNumber("Mesh.RecombineAll", 1)
    gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 3)  # Blossom, full quad
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    try:
        gmsh.model.mesh.generate(2)
    except Exception:  # noqa: BLE001 -- full-quad Blossom wants an even count of boundary edges
        # Quad-dominant at twice the size, then every element split into quadrilaterals.
        gmsh.model.mesh.clear()
        gmsh.option.setNumber("Mesh.MeshSizeMin", 2 * h)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 2 * h)
        gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)
        gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", 1)
        gmsh.model.mesh.generate(2)
    write_msh(gmsh, path)


def read(gmsh, path) -> PlateMesh:
    gmsh.open(str(path))
    tags, points = sorted_nodes(gmsh)
    groups = physical_groups(gmsh)
    names = sorted((n for n in groups if n.startswith("region")), key=lambda n: int(n[6:n.index(":")]))
    regions = [tuple(int(k) for k in name.split(":", 1)[1].split("-")) for name in names]
    per_region = [group_cells(gmsh, groups, name, 3, tags, path) for name in names]
    region = np.concatenate([np.full(len(q), i, np.int64) for i, q in enumerate(per_region)])
    quads = np.concatenate(per_region)
    # a planform with a pointed tip has no tip edge
    edges = {name: group_cells(gmsh, groups, name, 1, tags, path) if name in groups else np.zeros((0, 2), np.int64)
             for name in ("root", "tip", "boundary")}
    if "mirror" in groups:
        points, quads, region, edges = _with_mirror_image(points, quads, region, edges,
                                                          group_cells(gmsh, groups, "mirror", 1, tags, path))
    points, quads, edges = compact(points, quads, edges)
    p = points[quads]
    area2 = ((p[:, 2, 0] - p[:, 0, 0]) * (p[:, 3, 1] - p[:, 1, 1]) - (p[:, 3, 0] - p[:, 1, 0]) * (p[:, 2, 1] - p[:, 0, 1]))
    flip = area2 < 0
    quads[flip] = quads[flip][:, ::-1]
    return PlateMesh(points, quads, region, regions, edges)


def _with_mirror_image(points, quads, region, edges, line):
    """A half mesh and its mirror image about its `line` edges (on z = const), joined there:
    the image's points after the half's, those on the line shared."""
    points, image = with_image(points, line, 1)
    quads = np.vstack([quads, image[quads][:, ::-1]])           # reversed: counter-clockwise again
    region = np.concatenate([region, region])
    edges = {k: np.vstack([v, image[v][:, ::-1]]) for k, v in edges.items()}
    return points, quads, region, edges


RECIPE = Recipe("fin", 1, key_data, build, read)
