"""The 3D pool's mesh: a box of water around the plate, in tetrahedra (gmsh, OCC kernel).

Geometry: the box [0, L] x [0, H] x [0, W] (x along the fin, y up, z across), the plate in the
plane y = y_p of its root stack's mid-plane, its root edge at x = x_r, centred in z; faces top
(y = H), bottom, left (x = 0), right, front (z = 0), back (z = W). gmsh fragments the box with
the planform so that the plate is a surface inside the water, and meshes tetrahedra of the
plate's element size at it, growing with the distance d from the plate as fin_size +
far_slope d up to far_size, and finer at the plate's free edges (mesh.edge_refine,
edge_slope). Physical groups: `water` (volume), `plate`, `outline`,
and the six faces.

A planform that is its own mirror image about the middle of its span (`halved`: every shipped
one) lies in a pool that is too (the plate is centred in z): the half z >= W/2 is meshed, with
its face on that plane as the group `mirror`, and the mesh read back is that half and its
image, joined on the plane, as the plate's own mesh is (`meshing.planform`). A symmetric fin
in a symmetric kick then has no side force, roll or yaw but round-off (a tetrahedral mesh of
the whole box, not mirrored, gave 5e-6 of the lift).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import SIDES_3D as FACES
from ..config import Case
from .cache import Recipe
from .gmshio import compact, group_cells, physical_groups, sizes_from_fields_only, sorted_nodes, with_image, write_msh
from .planform import mirrored


def _perimeter(case: Case) -> float:
    pts = np.asarray(case.fin.planform.outline, float)
    return float(np.linalg.norm(pts - np.roll(pts, -1, axis=0), axis=1).sum())


def _extent(case: Case) -> float:
    """The planform's larger side [m]."""
    pts = np.asarray(case.fin.planform.outline, float)
    return float(np.ptp(pts, axis=0).max())


@dataclass
class PoolMesh:
    """points (n, 3) [m]; tets (ne, 4); faces: side -> (k, 3) triangles of the box; plate (k, 3)
    the water's triangles on the plate; outline (k, 2) the plate's edges (before the crack)."""

    points: np.ndarray
    tets: np.ndarray
    faces: dict
    plate: np.ndarray
    outline: np.ndarray

    def summary(self) -> dict:
        return {"nodes": len(self.points), "tetrahedra": len(self.tets), "plate triangles": len(self.plate)}


def placement(case: Case) -> tuple[float, float, float]:
    """(x_r, y_p, z_c): the plate's root edge, its plane and the centre of its span."""
    zs = [z for _, z in case.fin.planform.outline]
    z_c = case.pool.width / 2 - (max(zs) + min(zs)) / 2
    return case.fin.root[0], case.fin.root[1] + case.fin.height / 2, z_c


def halved(case: Case) -> bool:
    """Is the planform's outline its own mirror image about the middle of its span (so that the
    pool, the plate centred across it, is one too)?"""
    outline = np.asarray(case.fin.planform.outline, float)
    zc = 0.5 * (outline[:, 1].min() + outline[:, 1].max())
    return mirrored([outline], zc, 1e-9 * max(1.0, float(np.ptp(outline, axis=0).max())))


def key_data(case: Case) -> dict:
    p = case.pool
    ms = case.mesh
    key = {"edge": [ms.edge_refine, ms.edge_slope], "pool": [p.length, p.depth, p.width],
           "placement": list(placement(case)),
           "planform": [list(pt) for pt in case.fin.planform.outline],
           "sizes": [case.mesh.fin_size, case.mesh.far_size, case.mesh.far_slope]}
    if halved(case):
        key["mirrored"] = True
    return key


def build(gmsh, case: Case, path: Path) -> None:
    gmsh.model.add(f"{case.name}-pool")
    occ = gmsh.model.occ
    L, H, W = case.pool.length, case.pool.depth, case.pool.width
    xr, yp, zc = placement(case)
    half = halved(case)
    zm = W / 2 if half else 0.0
    box = occ.addBox(0, 0, zm, L, H, W - zm)
    pts = [occ.addPoint(xr + x, yp, zc + z) for x, z in case.fin.planform.outline]
    lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    plate = occ.addPlaneSurface([occ.addCurveLoop(lines)])
    if half:                                      # the plate's half in the box's
        cut = occ.addBox(-1.0, -1.0, zm, L + 2.0, H + 2.0, W)
        (_, plate), = occ.intersect([(2, plate)], [(3, cut)])[0]
    _, out = occ.fragment([(3, box)], [(2, plate)])
    occ.synchronize()
    vols = [t for d, t in gmsh.model.getEntities(3)]
    plates = [t for d, t in out[1] if d == 2]
    gmsh.model.addPhysicalGroup(3, vols, name="water")
    gmsh.model.addPhysicalGroup(2, plates, name="plate")
    tol = 1e-6 * max(L, H, W)

    def on_mirror(dim, t):
        _, _, za, _, _, zb = gmsh.model.getBoundingBox(dim, t)
        return half and za > zm - tol and zb < zm + tol

    outline = {abs(t) for _, t in gmsh.model.getBoundary([(2, t) for t in plates], combined=True, oriented=False)}
    outline = {t for t in outline if not on_mirror(1, t)}      # the half plate's cut is inside the whole
    gmsh.model.addPhysicalGroup(1, sorted(outline), name="outline")
    faces = {s: [] for s in FACES}
    mirror = []
    for _, t in gmsh.model.getEntities(2):
        if t in plates:
            continue
        if on_mirror(2, t):
            mirror.append(t)
            continue
        x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(2, t)
        for side, ok in (("bottom", y1 < tol), ("top", y0 > H - tol), ("left", x1 < tol), ("right", x0 > L - tol),
                         ("front", z1 < tol), ("back", z0 > W - tol)):
            if ok:
                faces[side].append(t)
    for s in FACES:
        if faces[s] or not half:
            gmsh.model.addPhysicalGroup(2, faces[s], name=s)
    if mirror:
        gmsh.model.addPhysicalGroup(2, mirror, name="mirror")
    ms = case.mesh
    fld = gmsh.model.mesh.field

    def graded(dist_field, size, grow_over, to=None):
        """size at the field's zero, growing linearly to `to` (far_size) at `grow_over`; a field
        with a `to` of its own acts only within `grow_over` (StopAtDistMax)."""
        thr = fld.add("Threshold")
        fld.setNumber(thr, "InField", dist_field)
        fld.setNumber(thr, "SizeMin", size)
        fld.setNumber(thr, "SizeMax", ms.far_size if to is None else to)
        fld.setNumber(thr, "DistMin", 0.0)
        fld.setNumber(thr, "DistMax", grow_over)
        if to is not None:
            fld.setNumber(thr, "StopAtDistMax", 1)
        return thr

    # Graded by the distance from the plate, not over a fixed distance: the pressure varies over
    # the plate's own length, so the element size a distance d away is held to fin_size +
    # far_slope d whatever far_size is, and far_size decides only the cost far away. Graded
    # over a fixed distance instead (the first version: far_size reached at `grading` = 0.5 m),
    # a far_size as large as a 0.5 m plate made elements of 0.25 m a quarter metre from it and
    # raised its wet f1 by 6 % (bench/pool3d.py's submerged plate; at far_slope 0.15 the same
    # far_size moves it by 0.03 %).
    dist = fld.add("Distance")
    fld.setNumbers(dist, "SurfacesList", plates)
    extent = max(_extent(case), ms.fin_size)
    fld.setNumber(dist, "Sampling", int(min(400, max(20, 2 * extent / ms.fin_size))))
    # At the plate's free edges the jump falls to zero as sqrt(distance), where P1 falls
    # linearly over the last element: an element of size h there loses the plate a strip of
    # ~h/2 (a disk's added mass 13 % low at h = a/16). Elements edge_refine times smaller
    # there, growing by edge_slope per unit distance back to fin_size; the added mass then
    # converges from below, linearly in the edge element (bench/pool3d.py: a disk's -2.7,
    # -1.6, -1.1 % at h = a/64, a/128, a/256, slope 0.1).
    # Only the free edges: along a pool wall the plate is closed by the wall (no jump to zero).
    free_edges = []
    for t in sorted(outline):
        x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(1, t)
        if not ((z1 < tol) or (z0 > W - tol) or (x1 < tol) or (x0 > L - tol)):
            free_edges.append(t)
    edge = fld.add("Distance")
    fld.setNumbers(edge, "CurvesList", free_edges or sorted(outline))
    r, slope = ms.edge_refine, ms.edge_slope
    fld.setNumber(edge, "Sampling", int(min(20000, max(50, 4 * r * _perimeter(case) / ms.fin_size))))
    mn = fld.add("Min")
    fld.setNumbers(mn, "FieldsList", [graded(dist, ms.fin_size, max(ms.far_size - ms.fin_size, 0.0) / ms.far_slope),
                                      graded(edge, ms.fin_size / r, ms.fin_size * (1 - 1 / r) / slope, ms.fin_size)])
    fld.setAsBackgroundMesh(mn)
    sizes_from_fields_only(gmsh)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.option.setNumber("Mesh.Algorithm3D", 10)          # HXT: 5x Delaunay at these sizes (one thread: reproducible)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    gmsh.model.mesh.generate(3)
    write_msh(gmsh, path)


def read(gmsh, path) -> PoolMesh:
    gmsh.open(str(path))
    tags, points = sorted_nodes(gmsh, dim=3)
    groups = physical_groups(gmsh)

    def cells(name, etype):
        return group_cells(gmsh, groups, name, etype, tags, path)

    tets = cells("water", 4)
    faces = {s: cells(s, 2) if s in groups else np.zeros((0, 3), np.int64) for s in FACES}   # a half: no front
    plate = cells("plate", 2)
    outline = cells("outline", 1)
    if "mirror" in groups:
        points, tets, faces, plate, outline = _with_mirror_image(points, tets, faces, plate, outline,
                                                                 cells("mirror", 2))
    points, tets, rest = compact(points, tets, {**faces, "plate": plate, "outline": outline})
    plate, outline = rest.pop("plate"), rest.pop("outline")
    p = points[tets]
    vol6 = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])
    flip = vol6 < 0
    tets[flip] = tets[flip][:, [0, 2, 1, 3]]
    return PoolMesh(points, tets, rest, plate, outline)


def _with_mirror_image(points, tets, faces, plate, outline, mirror):
    """The half box's mesh and its image about the plane of its `mirror` triangles (z = const),
    joined there: the image's points after the half's, those on the plane shared; the image of
    the back face (z = W) is the front face (z = 0)."""
    points, image = with_image(points, mirror, 2)
    other = {"front": "back", "back": "front"}
    faces = {s: np.vstack([f, image[faces[other.get(s, s)]][:, ::-1]]) for s, f in faces.items()}
    return (points, np.vstack([tets, image[tets]]), faces, np.vstack([plate, image[plate][:, ::-1]]),
            np.vstack([outline, image[outline][:, ::-1]]))


RECIPE = Recipe("pool", 3, key_data, build, read)
