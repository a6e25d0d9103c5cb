"""The 2D strip's mesh: the pool rectangle [0, L] x [0, H] fragmented with one rectangle per ply,
one conforming triangle mesh of the water and the plies (docs/reference.md).

Physical groups: `ply1` .. `plyN` and `water` (surfaces); `clamp` (the root edge), `wetted`
(every fin edge touching water, root edge included) and `top`, `bottom`, `left`, `right` (pool
sides). Element size is `fin_size` in the fin and grows linearly to `far_size` over the
distance `grading` from the fin outline. The mesh is linear (3-node triangles); the P2
displacement nodes are added in `fem.elements`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import SIDES, Case
from .cache import Recipe
from .gmshio import compact, group_cells, physical_groups, sizes_from_fields_only, sorted_nodes, write_msh


@dataclass
class Mesh:
    """A conforming linear triangle mesh of the pool and the ply stack.

    points:    (n, 2) coordinates [m]
    triangles: (m, 3) vertex indices, counter-clockwise
    region:    (m,) 0 for water, i for ply i (1-based, bottom ply first)
    edges:     name -> (k, 2) vertex index pairs of the boundary group of that name
    """

    points: np.ndarray
    triangles: np.ndarray
    region: np.ndarray
    edges: dict[str, np.ndarray]

    @property
    def n_plies(self) -> int:
        return int(self.region.max())

    def summary(self) -> dict:
        """Counts per group and the smallest element, for `fin mesh`."""
        p, t = self.points, self.triangles
        e = np.concatenate([np.linalg.norm(p[t[:, i]] - p[t[:, (i + 1) % 3]], axis=1) for i in range(3)])
        groups = {"water": int(np.sum(self.region == 0))}
        for i in range(1, self.n_plies + 1):
            groups[f"ply{i}"] = int(np.sum(self.region == i))
        return {
            "nodes": len(p),
            "triangles": len(t),
            "groups": groups,
            "edges": {k: len(v) for k, v in self.edges.items()},
            "smallest_edge": float(e.min()),
            "largest_edge": float(e.max()),
        }


def key_data(case: Case) -> dict:
    f = case.fin
    return {
        "pool": [case.pool.length, case.pool.depth],
        "root": list(f.root),
        "plies": [[p.length, p.thickness] for p in f.layers],
        "sizes": [case.mesh.fin_size, case.mesh.far_size, case.mesh.grading],
    }


def build(gmsh, case: Case, path: Path) -> None:
    gmsh.model.add(case.name)
    occ = gmsh.model.occ
    L, H = case.pool.length, case.pool.depth
    x0, y0 = case.fin.root
    pool = occ.addRectangle(0, 0, 0, L, H)
    plies, y = [], y0
    for p in case.fin.layers:
        plies.append(occ.addRectangle(x0, y, 0, p.length, p.thickness))
        y += p.thickness
    _, outmap = occ.fragment([(2, pool)], [(2, s) for s in plies])
    occ.synchronize()
    ply_surfs = [[t for d, t in outmap[1 + i] if d == 2] for i in range(len(plies))]
    fin_set = {t for s in ply_surfs for t in s}
    water = [t for d, t in gmsh.model.getEntities(2) if t not in fin_set]

    def boundary(surfs):
        return {abs(t) for d, t in gmsh.model.getBoundary([(2, s) for s in surfs], combined=False,
                                                              oriented=False)}

    fin_curves, water_curves = boundary(fin_set), boundary(water)
    wetted = sorted(fin_curves & water_curves)
    tol = 1e-6 * max(L, H)  # OCC pads bounding boxes by its tolerance
    clamp, sides = [], {s: [] for s in SIDES}
    for c in sorted(fin_curves | water_curves):
        xmin, ymin, _, xmax, ymax, _ = gmsh.model.getBoundingBox(1, c)
        if c in fin_curves and abs(xmin - x0) < tol and abs(xmax - x0) < tol:
            clamp.append(c)
        if abs(ymax) < tol:
            sides["bottom"].append(c)
        elif abs(ymin - H) < tol:
            sides["top"].append(c)
        elif abs(xmax) < tol:
            sides["left"].append(c)
        elif abs(xmin - L) < tol:
            sides["right"].append(c)

    for i, s in enumerate(ply_surfs):
        gmsh.model.addPhysicalGroup(2, s, name=f"ply{i + 1}")
    gmsh.model.addPhysicalGroup(2, water, name="water")
    gmsh.model.addPhysicalGroup(1, clamp, name="clamp")
    gmsh.model.addPhysicalGroup(1, wetted, name="wetted")
    for s in SIDES:
        gmsh.model.addPhysicalGroup(1, sides[s], name=s)

    # Size: fin_size inside the fin, then linear growth to far_size over `grading`.
    ms = case.mesh
    fld = gmsh.model.mesh.field
    dist = fld.add("Distance")
    fld.setNumbers(dist, "CurvesList", wetted)
    fld.setNumber(dist, "Sampling", int(min(20000, max(20, 2 * case.fin.length / ms.fin_size))))
    thr = fld.add("Threshold")
    fld.setNumber(thr, "InField", dist)
    fld.setNumber(thr, "SizeMin", ms.fin_size)
    fld.setNumber(thr, "SizeMax", ms.far_size)
    fld.setNumber(thr, "DistMin", 0.0)
    fld.setNumber(thr, "DistMax", ms.grading)
    const = fld.add("Constant")
    fld.setNumber(const, "VIn", ms.fin_size)
    fld.setNumber(const, "VOut", ms.far_size)
    fld.setNumbers(const, "SurfacesList", sorted(fin_set))
    fld.setNumber(const, "IncludeBoundary", 1)
    mn = fld.add("Min")
    fld.setNumbers(mn, "FieldsList", [thr, const])
    fld.setAsBackgroundMesh(mn)
    sizes_from_fields_only(gmsh)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    gmsh.model.mesh.generate(2)
    write_msh(gmsh, path)


def read(gmsh, path) -> Mesh:
    gmsh.open(str(path))
    tags, points = sorted_nodes(gmsh)
    groups = physical_groups(gmsh)
    n_plies = sum(1 for k in groups if k.startswith("ply"))
    tris = [group_cells(gmsh, groups, name, 2, tags, path)
            for name in ["water"] + [f"ply{i}" for i in range(1, n_plies + 1)]]
    region = np.concatenate([np.full(len(t), r, np.int64) for r, t in enumerate(tris)])
    triangles = np.concatenate(tris)
    edges = {name: group_cells(gmsh, groups, name, 1, tags, path) for name in ["clamp", "wetted", *SIDES]}
    points, triangles, edges = compact(points, triangles, edges)
    # Counter-clockwise orientation.
    p = points[triangles]
    area2 = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
    flip = area2 < 0
    triangles[flip] = triangles[flip][:, [0, 2, 1]]
    return Mesh(points, triangles, region, edges)


RECIPE = Recipe("fin", 1, key_data, build, read)
