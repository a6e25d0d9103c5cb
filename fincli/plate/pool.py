"""The 3D pool: a box of water around the plate, P1 pressure on tetrahedra, the pressure doubled
across the plate, and the plate's coupling to it (paper eqs. 1-9 in 3D).

    Q p'' + H p - C^T u'' = f_p,   H = int grad psi . grad psi / rho0,  Q = int psi psi / (rho0 c0^2)
    M u'' + K u + C p = f_s,       C = int_plate N_w (psi+ - psi-) dA   (the jump p+ - p- on w)

Geometry: the box [0, L] x [0, H] x [0, W] (x along the fin, y up, z across), the plate in the
plane y = y_p of its root stack's mid-plane, its root edge at x = x_r, centred in z; faces top
(y = H), bottom, left (x = 0), right, front (z = 0), back (z = W), each free, rigid or absorbing.
gmsh (OCC) fragments the box with the planform so that the plate is a surface inside the water,
and meshes tetrahedra of the plate's element size near it, growing to far_size over grading.

The crack: the plate is wetted on both faces, so the pressure jumps across it. Every pressure
node on the plate's interior is doubled, the copy taken by the tetrahedra below the plate (their
centres lie below y_p). The plate's outline is not doubled: the jump vanishes at its free edges,
as thin-plate potential flow wants, and the root edge is treated like them (water flows round
the root as round the 2D fin's root face; the foot pocket is not modelled). An outline node that
lies on a pool wall (a fin spanning the pool, the 2D limit) is doubled too: there the wall, not
the flow round the edge, closes the plate.

The coupling is integrated on the water's triangles on the plate (6 points each), each point
located in the plate's quadrilaterals, whose bilinear functions are evaluated there: the two
meshes of the planform need not match, and the water's graded triangles at the outline, where
the jump falls to zero, are integrated as finely as they resolve it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ..config import Case
from ..fem import assembly as asm
from . import element as el

FACES = ("top", "bottom", "left", "right", "front", "back")
MESH_FORMAT = 2


def _perimeter(case: Case) -> float:
    pts = np.asarray(case.fin.planform.outline, float)
    return float(np.linalg.norm(pts - np.roll(pts, -1, axis=0), axis=1).sum())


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


def key_data(case: Case) -> dict:
    p = case.pool
    ms = case.mesh
    return {"format": MESH_FORMAT, "edge": [ms.edge_refine, ms.edge_slope], "pool": [p.length, p.depth, p.width],
            "placement": list(placement(case)),
            "planform": [list(pt) for pt in case.fin.planform.outline],
            "sizes": [case.mesh.fin_size, case.mesh.far_size, case.mesh.grading]}


def build_model(gmsh, case: Case, path: Path) -> None:
    from ..geometry import sizes_from_fields_only, write_msh

    gmsh.model.add(f"{case.name}-pool")
    occ = gmsh.model.occ
    L, H, W = case.pool.length, case.pool.depth, case.pool.width
    xr, yp, zc = placement(case)
    box = occ.addBox(0, 0, 0, L, H, W)
    pts = [occ.addPoint(xr + x, yp, zc + z) for x, z in case.fin.planform.outline]
    lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    plate = occ.addPlaneSurface([occ.addCurveLoop(lines)])
    _, out = occ.fragment([(3, box)], [(2, plate)])
    occ.synchronize()
    vols = [t for d, t in gmsh.model.getEntities(3)]
    plates = [t for d, t in out[1] if d == 2]
    gmsh.model.addPhysicalGroup(3, vols, name="water")
    gmsh.model.addPhysicalGroup(2, plates, name="plate")
    outline = {abs(t) for _, t in gmsh.model.getBoundary([(2, t) for t in plates], combined=True, oriented=False)}
    gmsh.model.addPhysicalGroup(1, sorted(outline), name="outline")
    tol = 1e-6 * max(L, H, W)
    faces = {s: [] for s in FACES}
    for _, t in gmsh.model.getEntities(2):
        if t in plates:
            continue
        x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(2, t)
        for side, ok in (("bottom", y1 < tol), ("top", y0 > H - tol), ("left", x1 < tol), ("right", x0 > L - tol),
                         ("front", z1 < tol), ("back", z0 > W - tol)):
            if ok:
                faces[side].append(t)
    for s in FACES:
        gmsh.model.addPhysicalGroup(2, faces[s], name=s)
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

    dist = fld.add("Distance")
    fld.setNumbers(dist, "SurfacesList", plates)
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
    fld.setNumbers(mn, "FieldsList", [graded(dist, ms.fin_size, ms.grading),
                                      graded(edge, ms.fin_size / r, ms.fin_size * (1 - 1 / r) / slope, ms.fin_size)])
    fld.setAsBackgroundMesh(mn)
    sizes_from_fields_only(gmsh)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.option.setNumber("Mesh.Algorithm3D", 10)          # HXT: 5x Delaunay at these sizes (one thread: reproducible)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    gmsh.model.mesh.generate(3)
    write_msh(gmsh, path)


def read_model(gmsh, path) -> PoolMesh:
    from ..geometry import compact, group_cells, physical_groups, sorted_nodes

    gmsh.open(str(path))
    tags, points = sorted_nodes(gmsh, dim=3)
    groups = physical_groups(gmsh)

    def cells(name, etype):
        return group_cells(gmsh, groups, name, etype, tags, path)

    tets = cells("water", 4)
    faces = {s: cells(s, 2) for s in FACES}
    plate = cells("plate", 2)
    outline = cells("outline", 1)
    points, tets, rest = compact(points, tets, {**faces, "plate": plate, "outline": outline})
    plate, outline = rest.pop("plate"), rest.pop("outline")
    p = points[tets]
    vol6 = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])
    flip = vol6 < 0
    tets[flip] = tets[flip][:, [0, 2, 1, 3]]
    return PoolMesh(points, tets, rest, plate, outline)


# ----------------------------------------------------------------------------- the crack

@dataclass
class Water:
    """The cracked pool: pressure nodes (the mesh's and the copies), tetrahedra and faces in
    them, the plate's triangles from above (plus) and from below (minus)."""

    points: np.ndarray          # (npn, 3), copies at their originals' places
    tets: np.ndarray
    faces: dict
    plus: np.ndarray            # (k, 3) the plate's triangles, upper face
    minus: np.ndarray           # (k, 3) the same, lower face (copies where doubled)
    doubled: np.ndarray         # original node of each copy
    y_p: float


def crack(pm: PoolMesh, case: Case) -> Water:
    """Double the pressure nodes of the plate's interior (and of its outline where it meets a
    wall); tetrahedra and faces below the plate take the copies."""
    _, y_p, _ = placement(case)
    L, H, W = case.pool.length, case.pool.depth, case.pool.width
    n = len(pm.points)
    on_plate = np.unique(pm.plate)
    edge = np.unique(pm.outline)
    q = pm.points[edge]
    tol = 1e-6 * max(L, H, W)
    at_wall = (q[:, 0] < tol) | (q[:, 0] > L - tol) | (q[:, 2] < tol) | (q[:, 2] > W - tol)
    free_edge = edge[~at_wall]
    double = np.setdiff1d(on_plate, free_edge)
    copy = -np.ones(n, np.int64)
    copy[double] = n + np.arange(len(double))

    def below(cells):
        c = pm.points[cells].mean(axis=1)
        return c[:, 1] < y_p

    def renumber(cells):
        out = cells.copy()
        sel = below(cells)[:, None] & (copy[cells] >= 0)
        out[sel] = copy[cells][sel]
        return out

    points = np.concatenate([pm.points, pm.points[double]])
    minus = np.where(copy[pm.plate] >= 0, copy[pm.plate], pm.plate)
    return Water(points, renumber(pm.tets), {s: renumber(f) for s, f in pm.faces.items()}, pm.plate, minus,
                 double, y_p)


# ----------------------------------------------------------------------------- water matrices

def tet_gradients(points, tets):
    """P1 gradients (ne, 4, 3) and volumes (ne,)."""
    p = points[tets]
    J = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]], axis=1)   # rows: edges
    inv = np.linalg.inv(J)                                   # grad lambda_k = inv[:, :, k-1]
    g = np.empty((len(tets), 4, 3))
    g[:, 1:] = np.transpose(inv, (0, 2, 1))
    g[:, 0] = -g[:, 1:].sum(axis=1)
    return g, np.abs(np.linalg.det(J)) / 6.0


def face_mass(points, tris, coef, dof_map):
    """int coef phi psi dA over triangles: area / 12 (1 + delta)."""
    p = points[tris]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    Me = coef * area[:, None, None] * ((np.ones((3, 3)) + np.eye(3)) / 12.0)[None]
    return asm._scatter(Me, tris, tris, (len(points), len(points)), dof_map, dof_map)


def water_matrices(case: Case, w: Water):
    """H, Q, the absorbing faces' B (or None), the free pressure dofs and the frame loads
    f_p = int F . grad psi of the four fields (`system.field_values`)."""
    from ..system import field_values

    rho0, c0 = case.water_density, case.sound_speed
    npn = len(w.points)
    dirichlet = np.zeros(npn, bool)
    absorbing = []
    for side, kind in case.pool.boundaries.items():
        if kind == "free":
            dirichlet[w.faces[side].ravel()] = True
        elif kind == "absorbing":
            absorbing.append(w.faces[side])
    free = np.flatnonzero(~dirichlet)
    pmap = asm.reduced_numbering(npn, free)
    g, vol = tet_gradients(w.points, w.tets)
    pattern = asm.Pattern(w.tets, npn, pmap)
    H = pattern.scalar(np.einsum("eid,ejd->eij", g, g) * (vol / rho0)[:, None, None])
    Q = pattern.scalar(vol[:, None, None] * ((np.ones((4, 4)) + np.eye(4)) / 20.0)[None] / (rho0 * c0 ** 2))
    B = face_mass(w.points, np.concatenate(absorbing), 1.0 / (rho0 * c0), pmap) if absorbing else None
    centre = w.points[w.tets].mean(axis=1)
    F = field_values(centre[:, :2], case.fin.pivot)             # (4, ne, 2): the fields lie in x-y
    vals = np.einsum("fed,eid->fei", F, g[:, :, :2]) * vol[None, :, None]
    fp = np.stack([np.bincount(w.tets.ravel(), v.ravel(), minlength=npn) for v in vals])
    return H, Q, B, free, fp[:, free], pattern


# ----------------------------------------------------------------------------- the coupling

def plate_points(sys_, n: int = 3):
    """Gauss points of the plate's quadrilaterals: (planform (x, z) (g, 2), weight * det J (g,),
    the quad's nodes (g, 4), the bilinear N (g, 4), dN/dx, dN/dz (g, 4) each)."""
    mesh = sys_.mesh
    p, w = el.gauss(n)
    N, dN = el.shape(p)
    X = mesh.points[mesh.quads]
    _, det, inv = el.jacobians(X, dN)
    grad = np.einsum("eqsr,qir->eqis", inv, dN)
    xz = np.einsum("qi,eid->eqd", N, X).reshape(-1, 2)
    nq = len(p)
    nodes = np.repeat(mesh.quads, nq, axis=0)
    return (xz, (w[None] * det).ravel(), nodes, np.tile(N, (len(X), 1)),
            grad[..., 0].reshape(-1, 4), grad[..., 1].reshape(-1, 4))


# Dunavant's 6-point rule, exact to degree 4 on a triangle: barycentric points and weights.
_A, _B = 0.445948490915965, 0.091576213509771
TRI6 = np.array([[_A, _A, 1 - 2 * _A], [_A, 1 - 2 * _A, _A], [1 - 2 * _A, _A, _A],
                 [_B, _B, 1 - 2 * _B], [_B, 1 - 2 * _B, _B], [1 - 2 * _B, _B, _B]])
TRI6_W = np.array([0.223381589678011] * 3 + [0.109951743655322] * 3)


def locate_in_quads(mesh, xz: np.ndarray):
    """The plate quadrilateral holding each point xz (g, 2) and the point's reference coordinates
    there: (quad (g,), xi (g, 2)). Found by the quads' diagonal halves, then Newton on the
    bilinear map (exact for parallelograms after one step)."""
    from matplotlib.tri import Triangulation

    q = mesh.quads
    halves = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    tri = Triangulation(mesh.points[:, 0], mesh.points[:, 1], halves)
    t = tri.get_trifinder()(xz[:, 0], xz[:, 1])
    miss = t < 0
    if np.any(miss):                            # on the outline, outside by round-off
        c = mesh.points[halves].mean(axis=1)
        t[miss] = np.argmin(np.linalg.norm(c[None] - xz[miss][:, None], axis=2), axis=1)
    quad = t % len(q)
    X = mesh.points[q[quad]]                    # (g, 4, 2)
    xi = np.zeros((len(xz), 2))
    for _ in range(20):
        N, dN = el.shape(xi)                    # per point: N (g, 4), dN (g, 4, 2) at its own xi
        r = xz - np.einsum("gi,gid->gd", N, X)
        Jm = np.einsum("gir,gis->grs", dN, X)   # d x_s / d xi_r
        step = np.linalg.solve(np.swapaxes(Jm, 1, 2), r[..., None])[..., 0]
        xi = np.clip(xi + step, -1.0, 1.0)
        if np.abs(step).max() < 1e-12:
            break
    return quad, xi


def coupling_points(sys_, w: Water):
    """Quadrature of the coupling int [p] N_w dA on the water's triangles of the plate (6 points
    each, so that the jump, linear there, and the graded triangles at the outline are integrated
    as finely as the water resolves them; integrating on the plate's quads instead sampled the
    outline's small triangles too coarsely, which lumps the load and raises the added mass).

    Returns the points' planform (x, z) (g, 2), weights (g,), plate nodes (g, 4), bilinear N,
    dN/dx, dN/dz (g, 4) each, and the jump operator (g, npn): p+ - p- at each point."""
    xr, _, zc = placement(sys_.case)
    P = w.points[w.plus][:, :, [0, 2]] - [xr, zc]                   # (k, 3, 2)
    e1, e2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    xz = np.einsum("qa,kad->kqd", TRI6, P).reshape(-1, 2)
    wd = (area[:, None] * TRI6_W[None]).ravel()
    quad, xi = locate_in_quads(sys_.mesh, xz)
    N, dN = el.shape(xi)
    X = sys_.mesh.points[sys_.mesh.quads[quad]]
    Jm = np.einsum("gir,gis->grs", dN, X)
    grad = np.einsum("gsr,gir->gis", np.linalg.inv(Jm), dN)          # dN/dx_s
    nq = len(TRI6)
    rows = np.repeat(np.arange(len(xz)), 6)
    cols = np.concatenate([np.repeat(w.plus, nq, axis=0), np.repeat(w.minus, nq, axis=0)], axis=1).ravel()
    lam = np.tile(TRI6, (len(P), 1))
    J = sp.csr_matrix((np.concatenate([lam, -lam], axis=1).ravel(), (rows, cols)), shape=(len(xz), len(w.points)))
    J.sum_duplicates()          # on the outline plus and minus are one node: the jump is 0 there
    J.eliminate_zeros()
    return xz, wd, sys_.mesh.quads[quad], N, grad[..., 0], grad[..., 1], J
