"""A 3D fin's plate matrices, supports and loads: the `System` of a `model: 3d` case.

K and M are assembled from MITC4 elements (`element`) with the laminate of each region (the
plies present there, stacked from the bottom like the 2D fin's, about the root stack's
mid-plane: where plies drop the stack is offset from that plane and B != 0). Supports: the
root edge (x = 0) clamped in all five unknowns; with `planform.sides: cylindrical` the other
edges held in u_z and beta_z (no spanwise displacement or rotation: a wide fin in cylindrical
bending, the 2D model's plane strain). The solvers see what they see of the 2D `System`: K, M,
n_u, factor, expand_u.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..config import Case
from ..fem import assembly as asm
from ..fem import ordering
from . import element as el
from .laminate import Laminate, laminate
from .mesh import PlateMesh

DOF = 5                 # u_x, u_z, w, beta_x, beta_z
UX, UZ, W, BX, BZ = range(5)
G = 9.81


def region_laminates(case: Case, mesh: PlateMesh) -> list[Laminate]:
    """The laminate of each region: its plies at their heights in the full stack (ply k from
    the bottom, at sum of the thicknesses below), about the root stack's mid-plane."""
    plies = case.fin.layers
    bottoms = np.concatenate([[0.0], np.cumsum([p.thickness for p in plies])]) - case.fin.height / 2
    out = []
    for r in mesh.regions:
        out.append(laminate([(case.materials[plies[k].material], plies[k].angle, bottoms[k], bottoms[k] + plies[k].thickness)
                             for k in r]))
    return out


@dataclass
class PlateSystem:
    case: Case
    mesh: PlateMesh
    laminates: list
    fixed: np.ndarray          # (nn, 5) bool: the supported unknowns
    K: sp.csr_matrix           # on the free dofs
    M: sp.csr_matrix
    K_full: sp.csr_matrix = field(repr=False)
    M_full: sp.csr_matrix = field(repr=False)
    tip: int = 0               # node at the middle of the tip edge
    patterns: dict = field(default_factory=dict, repr=False)
    _orders: dict = field(default_factory=dict, repr=False)
    _factors: dict = field(default_factory=dict, repr=False)
    has_water: bool = False
    B = None                   # no absorbing sides (no water)

    @property
    def u_free(self) -> np.ndarray:
        return np.flatnonzero(~self.fixed.ravel())

    @property
    def n_u(self) -> int:
        return int(np.count_nonzero(~self.fixed))

    @property
    def n_p(self) -> int:
        return 0

    @property
    def u_nodes(self) -> np.ndarray:
        """Node coordinates (nn, 3) in the model's axes (x, y, z), the plate in y = 0."""
        p = self.mesh.points
        return np.stack([p[:, 0], np.zeros(len(p)), p[:, 1]], 1)

    def full(self, u: np.ndarray) -> np.ndarray:
        """Reduced vector(s) (nu,) or (nu, k) -> (nn, 5) or (k, nn, 5) on every node."""
        u = np.asarray(u)
        nn = len(self.mesh.points)
        if u.ndim == 1:
            out = np.zeros(DOF * nn, u.dtype)
            out[self.u_free] = u
            return out.reshape(nn, DOF)
        out = np.zeros((u.shape[1], DOF * nn), u.dtype)
        out[:, self.u_free] = u.T
        return out.reshape(u.shape[1], nn, DOF)

    def expand_u(self, u: np.ndarray) -> np.ndarray:
        """The mid-plane's displacement (u_x, u_y = w, u_z) on every node: (nn, 3) or (k, nn, 3)."""
        return self.full(u)[..., [UX, W, UZ]]

    def expand_rotation(self, u: np.ndarray) -> np.ndarray:
        """The rotations about x and z, (phi_x, phi_z) = (beta_z, -beta_x): (nn, 2) or (k, nn, 2)."""
        f = self.full(u)
        return np.stack([f[..., BZ], -f[..., BX]], axis=-1)

    def node_graph(self) -> sp.csr_matrix:
        return self.patterns["fin"].graph()

    def set_order(self, perm: np.ndarray) -> None:
        self._orders = {"coupled": perm, "u": perm}

    def order(self, which: str) -> np.ndarray:
        """A nested-dissection ordering of the free dofs (from the node graph)."""
        if not self._orders:
            node_of_dof = np.repeat(np.arange(len(self.mesh.points)), DOF)[self.u_free]
            self.set_order(ordering.nested_dissection(self.node_graph(), node_of_dof))
        return self._orders[which]

    def factor(self, name: str) -> ordering.LU:
        if name not in self._factors:
            self._factors[name] = ordering.LU(getattr(self, name), self.order("u"), scaled=True)
        return self._factors[name]

    def drop_factors(self) -> None:
        self._factors.clear()

    def mesh_arrays(self) -> dict:
        """What /mesh holds for a plate: name -> (array, units, description)."""
        m = self.mesh
        return {
            "fin_nodes": (self.u_nodes, "m", "plate nodes in the mid-plane y = 0 (x along the fin, z across)"),
            "fin_elements": (m.quads, "1", "MITC4 quadrilaterals"),
            "fin_element_region": (m.region, "1", "laminate region of each element (attribute regions)"),
        }

    def mesh_attrs(self) -> dict:
        return {"model": "3d", "tip_node": self.tip,
                "regions": [",".join(str(k + 1) for k in r) for r in self.mesh.regions]}


def assemble(case: Case, mesh: PlateMesh, fixed: np.ndarray | None = None) -> PlateSystem:
    """The plate's K and M, its supports (the case's, or `fixed` (nn, 5) bool) and its tip node."""
    pts, quads = mesh.points, mesh.quads
    lams = region_laminates(case, mesh)
    stack = lambda f: np.array([f(lam) for lam in lams])[mesh.region]  # noqa: E731
    X = pts[quads]
    Ke = el.stiffness(X, stack(lambda L: L.A), stack(lambda L: L.B), stack(lambda L: L.D), stack(lambda L: L.As))
    Me = el.mass(X, stack(lambda L: L.inertia))
    pattern = asm.Pattern(quads, len(pts))
    K_full = pattern.vector(lambda c, d: Ke[:, c::DOF, d::DOF], DOF)
    M_full = pattern.vector(lambda c, d: Me[:, c::DOF, d::DOF], DOF)
    if fixed is not None:
        fixed = np.asarray(fixed, bool)
    else:
        fixed = np.zeros((len(pts), DOF), bool)
        fixed[np.unique(mesh.edges["root"])] = True
    if case.fin.planform.sides == "cylindrical":
        # The side edges (the outline's edges that are neither root nor tip), to their ends.
        key = lambda e: set(map(tuple, np.sort(e, axis=1)))  # noqa: E731
        sides = key(mesh.edges["boundary"]) - key(mesh.edges["root"]) - key(mesh.edges["tip"])
        nodes = np.unique(np.array(sorted(sides)).ravel()) if sides else np.zeros(0, int)
        fixed[nodes, UZ] = fixed[nodes, BZ] = True
    free = np.flatnonzero(~fixed.ravel())
    K = K_full[free][:, free].tocsr()
    M = M_full[free][:, free].tocsr()
    tip_nodes = np.unique(mesh.edges["tip"])
    zc = pts[tip_nodes, 1].mean()
    tip = int(tip_nodes[np.argmin(np.abs(pts[tip_nodes, 1] - zc))])
    s = PlateSystem(case, mesh, lams, fixed, K, M, K_full, M_full, tip)
    s.patterns["fin"] = pattern
    return s


# ----------------------------------------------------------------------------- static loads

def _edge_lengths(sys_: PlateSystem, edges: np.ndarray) -> np.ndarray:
    p = sys_.mesh.points
    return np.linalg.norm(p[edges[:, 1]] - p[edges[:, 0]], axis=1)


def load_vector(sys_: PlateSystem, tip_force=(0.0, 0.0), pressure: float = 0.0, gravity: bool = False,
                tip_moment: float = 0.0) -> np.ndarray:
    """The static load on every dof (nn * 5,): a tip force (F_x, F_y) [N] and a tip moment
    [N m] about the span axis (counter-clockwise, the bending one), each spread evenly over
    the tip edge; a pressure [Pa] on the top face (pushing it down); the weight."""
    mesh = sys_.mesh
    f = np.zeros((len(mesh.points), DOF))
    tip = mesh.edges["tip"]
    length = _edge_lengths(sys_, tip)
    per = length.sum()
    for comp, total in ((UX, tip_force[0]), (W, tip_force[1]), (BX, -tip_moment)):   # phi_z = -beta_x
        if total:
            for j in range(2):
                np.add.at(f[:, comp], tip[:, j], 0.5 * length * total / per)
    if pressure or gravity:
        X = mesh.points[mesh.quads]
        q = np.full(len(mesh.quads), -float(pressure))
        if gravity:
            q -= G * np.array([lam.inertia[0] for lam in sys_.laminates])[mesh.region]
        np.add.at(f[:, W], mesh.quads, el.area_loads(X, q))
    return f.ravel()


def static_solve(sys_: PlateSystem, f: np.ndarray):
    """u on every dof and the reactions (K u - f) of the supported ones."""
    free = sys_.u_free
    u = np.zeros_like(f)
    u[free] = sys_.factor("K").solve(f[free])
    r = sys_.K_full @ u - f
    r[free] = 0.0
    return u, r


def root_reaction(sys_: PlateSystem, r: np.ndarray) -> np.ndarray:
    """(R_x, R_y, R_z [N], M_x, M_y, M_z [N m]) of the root's reactions, the moments about the
    middle of the root edge (0, 0, z_c)."""
    R = r.reshape(-1, DOF)
    root = np.unique(sys_.mesh.edges["root"])
    p = sys_.mesh.points[root]
    zc = p[:, 1].mean()
    Fx, Fy, Fz = R[root, UX], R[root, W], R[root, UZ]
    dx, dz = p[:, 0], p[:, 1] - zc
    Mx = np.sum(-dz * Fy) + np.sum(R[root, BZ])
    My = np.sum(dz * Fx - dx * Fz)
    Mz = np.sum(dx * Fy) - np.sum(R[root, BX])
    return np.array([Fx.sum(), Fy.sum(), Fz.sum(), Mx, My, Mz])


STATIC_UNITS = {
    "u": ("m", "mid-plane displacement (u_x, u_y, u_z) on /mesh/fin_nodes, clamped root, in air"),
    "rotation": ("rad", "rotations (about x, about z) on /mesh/fin_nodes"),
    "tip_displacement": ("m", "(u_x, u_y, u_z) of the middle of the tip edge (/mesh attrs tip_node)"),
    "tip_rotation": ("rad", "rotations of the tip about x (twist) and about z (bending, counter-clockwise)"),
    "root_reaction": ("N, N, N, N m, N m, N m",
                      "R_x, R_y, R_z and the moments about x, y, z of the root's reactions, about the root's middle"),
}


def solve_static(sys_: PlateSystem, tip_force=(0.0, -10.0), pressure: float = 0.0, gravity: bool = False,
                 tip_moment: float = 0.0):
    """`fin static` on a plate: a `static.StaticResult` with 3D fields."""
    from ..static import StaticResult

    f = load_vector(sys_, tip_force, pressure, gravity, tip_moment)
    u, r = static_solve(sys_, f)
    free = sys_.u_free
    rot = sys_.expand_rotation(u[free])
    disp = sys_.expand_u(u[free])
    work = float(f @ u)
    energy = float(0.5 * u[free] @ (sys_.K @ u[free]))
    return StaticResult(disp, disp[sys_.tip].copy(), rot[sys_.tip].copy(), root_reaction(sys_, r), work, energy,
                        {"tip_force": list(map(float, tip_force)), "tip_moment": float(tip_moment),
                         "pressure": float(pressure), "gravity": bool(gravity)}, STATIC_UNITS, rot)
