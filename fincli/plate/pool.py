"""The 3D pool: a box of water around the plate, P1 pressure on tetrahedra, the pressure doubled
across the plate, and the plate's coupling to it (paper eqs. 1-9 in 3D).

    Q p'' + H p - C^T u'' = f_p,   H = int grad psi . grad psi / rho0,  Q = int psi psi / (rho0 c0^2)
    M u'' + K u + C p = f_s,       C = int_plate N_w (psi+ - psi-) dA   (the jump p+ - p- on w)

The box and its mesh are `meshing.box`'s (`PoolMesh`, `placement`): the plate in the plane y =
y_p of its root stack's mid-plane inside the box [0, L] x [0, H] x [0, W], faces top, bottom,
left, right, front, back, each free, rigid or absorbing.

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

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from ..config import Case
from ..fem import assembly as asm
from ..frame import field_values
from ..meshing.box import PoolMesh, placement
from ..model import PoolWater
from . import element as el
from .system import DOF, W, PlateSystem, displaced_water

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
    return asm.scatter(Me, tris, tris, (len(points), len(points)), dof_map, dof_map)


def water_matrices(case: Case, w: Water):
    """H, Q, the absorbing faces' B (or None), the free pressure dofs and the frame loads
    f_p = int F . grad psi of the four fields (`frame.field_values`)."""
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

# Dunavant's 6-point rule, exact to degree 4 on a triangle: barycentric points and weights.
_A, _B = 0.445948490915965, 0.091576213509771
TRI6 = np.array([[_A, _A, 1 - 2 * _A], [_A, 1 - 2 * _A, _A], [1 - 2 * _A, _A, _A],
                 [_B, _B, 1 - 2 * _B], [_B, 1 - 2 * _B, _B], [1 - 2 * _B, _B, _B]])
TRI6_W = np.array([0.223381589678011] * 3 + [0.109951743655322] * 3)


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
    quad, N, grad = el.shape_at(sys_.mesh, xz)
    nq = len(TRI6)
    rows = np.repeat(np.arange(len(xz)), 6)
    cols = np.concatenate([np.repeat(w.plus, nq, axis=0), np.repeat(w.minus, nq, axis=0)], axis=1).ravel()
    lam = np.tile(TRI6, (len(P), 1))
    J = sp.csr_matrix((np.concatenate([lam, -lam], axis=1).ravel(), (rows, cols)), shape=(len(xz), len(w.points)))
    J.sum_duplicates()          # on the outline plus and minus are one node: the jump is 0 there
    J.eliminate_zeros()
    return xz, wd, sys_.mesh.quads[quad], N, grad[..., 0], grad[..., 1], J


# ----------------------------------------------------------------------------- the plate in its pool

@dataclass(frozen=True)
class PlateWater(PoolWater):
    """The pool's water around a plate: the blocks every model's water has (`model.PoolWater`,
    force_rows R_y, M_z, M_x) and the plate's own parts: the cracked pool they live on, the
    coupling on every plate dof (the supported ones too), the load and the resultants of the
    water the plate displaces (`system.displaced_water`: fs_water (4, nn * 5), displaced (4
    outputs R_y, M_z, M_x, R_x x 4 fields)), what the second-order forces are made of (the jump
    and the slopes at the coupling's points), and the water's assembly pattern."""

    pool: Water
    C_full: sp.csr_matrix
    fs_water: np.ndarray
    displaced: np.ndarray
    slope: dict
    pattern: object

    # the cracked pool's nodes and faces, as the 2D pool's are the mesh's
    points = property(lambda self: self.pool.points)
    faces = property(lambda self: self.pool.faces)


def plate_water(sys_: PlateSystem, pool_mesh: PoolMesh) -> PlateWater:
    """The cracked water of the plate's pool, H, Q, B, the coupling C = int N_w (psi+ - psi-)
    dA, the frame loads on the water, the water the plate displaces, and the force rows (lift,
    pitch and roll moments about the ankle, linear in the pressure jump)."""
    case = sys_.case
    w = crack(pool_mesh, case)
    H, Q, B, p_free, fp, pattern = water_matrices(case, w)
    xz, wd, nodes, N, dNx, dNz, J = coupling_points(sys_, w)
    J = J[:, p_free].tocsr()                                         # (g, np)
    nn = len(sys_.mesh.points)
    rows = np.repeat(np.arange(len(xz)), 4)
    Sw = sp.csr_matrix((N.ravel(), (rows, nodes.ravel())), shape=(len(xz), nn))   # w at the points
    Cw = (Sw.T @ sp.diags(wd) @ J).tocsr()                           # (nn, np) on the w dofs
    C_full = sp.kron(Cw, sp.csr_matrix(([1.0], ([W], [0])), shape=(DOF, 1)), format="csr")   # row 5 i + w
    xr, yp, zc = placement(case)
    xo, yo = case.fin.pivot
    root = np.unique(sys_.mesh.edges["root"])
    zo = zc + sys_.mesh.points[root, 1].mean()
    X = xr + xz[:, 0] - xo
    Z = zc + xz[:, 1] - zo
    jw = J.T @ wd                                                    # int [p] dA as a row
    force_rows = np.stack([-jw, -(J.T @ (wd * X)), J.T @ (wd * Z)])   # R_y, M_z, M_x
    fs_water, displaced = displaced_water(sys_, yo, zo)
    slope = {"jump": J, "weights": wd, "dwdx": (dNx, nodes), "dwdz": (dNz, nodes), "X": X, "Z": Z}
    return PlateWater(H, Q, B, C_full[sys_.u_free].tocsr(), fp, force_rows, p_free, len(w.points),
                      w, C_full, fs_water, displaced, slope, pattern)


def add_water(sys_: PlateSystem, pool_mesh: PoolMesh) -> PlateSystem:
    """The plate in its pool: the same plate with its water (`plate_water`), and its frame loads
    with the displaced water's added."""
    w = plate_water(sys_, pool_mesh)
    return replace(sys_, water=w, fs_basis=(sys_.frame + w.fs_water)[:, sys_.u_free],
                   patterns={**sys_.patterns, "water": w.pattern}, _orders=dict(sys_._orders),
                   _factors=dict(sys_._factors))
