"""A 3D fin's plate matrices, supports and loads: the `System` of a `model: 3d` case.

K and M are assembled from MITC4 elements (`element`) with the laminate of each region (the
plies present there, stacked from the bottom like the 2D fin's, about the root stack's
mid-plane: where plies drop the stack is offset from that plane and B != 0). Supports: the
root edge (x = 0) clamped in all five unknowns; with `planform.sides: cylindrical` the other
edges held in u_z and beta_z (no spanwise displacement or rotation: a wide fin in cylindrical
bending, the 2D model's plane strain). In its pool (`pool.add_water`) the system holds its water
(`pool.PlateWater`) as a declared part. The solvers see it through the interface of `model`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .. import model
from ..config import Case
from ..fem import assembly as asm
from ..fem import ordering
from ..meshing import box
from ..meshing.planform import PlateMesh
from ..model import G, Outputs, StaticResult
from . import element as el
from .laminate import Laminate, laminate

DOF = 5                 # u_x, u_z, w, beta_x, beta_z
UX, UZ, W, BX, BZ = range(5)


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
class PlateSystem(model.System):
    """The 3D plate model (`model: 3d`): the MITC4 plate of the planform, and in water its pool."""

    case: Case
    mesh: PlateMesh
    laminates: list
    fixed: np.ndarray          # (nn, 5) bool: the supported unknowns
    K: sp.csr_matrix           # on the free dofs
    M: sp.csr_matrix
    K_full: sp.csr_matrix = field(repr=False)
    M_full: sp.csr_matrix = field(repr=False)
    tip: int = 0               # node at the middle of the tip edge
    frame: np.ndarray | None = field(default=None, repr=False)      # (4, nn * 5) the frame's loads, every dof
    fs_basis: np.ndarray | None = None    # (4, nu) the frame's loads (and the displaced water's) on the free dofs
    water: object = field(default=None, repr=False)   # pool.PlateWater in the pool, else None
    patterns: dict = field(default_factory=dict, repr=False)
    _orders: dict = field(default_factory=dict, repr=False)
    _factors: dict = field(default_factory=dict, repr=False)

    @property
    def u_free(self) -> np.ndarray:
        return np.flatnonzero(~self.fixed.ravel())

    @property
    def n_u(self) -> int:
        return int(np.count_nonzero(~self.fixed))

    @property
    def p_vertices(self) -> np.ndarray:
        return np.arange(self.water.n_nodes)

    # The plate's own parts of its water (`pool.PlateWater`).
    displaced = property(lambda self: self._water("displaced"))
    C_full = property(lambda self: self._water("C_full"))

    def tip_dofs(self) -> tuple[int, int]:
        """Reduced indices of the tip's (u_x, w)."""
        pos = np.searchsorted(self.u_free, [DOF * self.tip + UX, DOF * self.tip + W])
        return int(pos[0]), int(pos[1])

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

    def snapshots_u(self, Z: np.ndarray, V: np.ndarray) -> np.ndarray:
        return self.expand_u((Z @ V.T).T)

    def chord(self) -> tuple[float, float, float]:
        """The root edge's x and the plate's plane y in the fin frame, and the planform's length."""
        f = self.case.fin
        return f.root[0], f.root[1] + f.height / 2, f.planform.length

    def normal_rows(self, xz: np.ndarray) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """w, dw/dx and dw/dz at planform points xz (n, 2): the quads' bilinear functions there."""
        quad, N, grad = el.shape_at(self.mesh, np.asarray(xz, float))
        nodes = self.mesh.quads[quad]
        rows = np.repeat(np.arange(len(xz)), 4)
        u_map = asm.reduced_numbering(DOF * len(self.mesh.points), self.u_free)
        cols = u_map[DOF * nodes.ravel() + W]
        keep = cols >= 0
        shape = (len(xz), self.n_u)
        make = lambda v: sp.csr_matrix((v.ravel()[keep], (rows[keep], cols[keep])), shape=shape)  # noqa: E731
        return make(N), make(grad[..., 0]), make(grad[..., 1])

    def surface_rows(self, xz: np.ndarray) -> tuple:
        """Rows (n, n_u) of the mid-plane's u_x, u_y = w and u_z at planform points xz (n, 2): the
        quads' bilinear functions there (the deformed plate of a large deflection)."""
        quad, N, _ = el.shape_at(self.mesh, np.asarray(xz, float))
        nodes = self.mesh.quads[quad]
        rows = np.repeat(np.arange(len(xz)), 4)
        u_map = asm.reduced_numbering(DOF * len(self.mesh.points), self.u_free)
        out = []
        for comp in (UX, W, UZ):
            cols = u_map[DOF * nodes.ravel() + comp]
            keep = cols >= 0
            out.append(sp.csr_matrix((N.ravel()[keep], (rows[keep], cols[keep])), shape=(len(xz), self.n_u)))
        return tuple(out)

    def frame_masses(self) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """(M_xy, M_J) on the free dofs: the mass of the particles' motion in the x-y plane (where
        the frame turns), u_p = (u_x + y beta_x, w), and its quarter turn, v . J u_p with J (a, b) =
        (b, -a): the frame's fields at the deformed particles (`flow.curved3d`)."""
        X = self.mesh.points[self.mesh.quads]
        Me = el.mass(X, _laminate_fields(self.laminates, self.mesh)["inertia"])
        pat = self.patterns["fin"]
        inplane = (UX, W, BX)

        def Mxy(c, d):
            return Me[:, c::DOF, d::DOF] if (c in inplane and d in inplane) else np.zeros_like(Me[:, 0::DOF, 0::DOF])

        def MJ(c, d):
            z = np.zeros_like(Me[:, 0::DOF, 0::DOF])
            if d == W and c in (UX, BX):          # v_x u_y: I0 (u_x row), I1 (beta_x row)
                return Me[:, c::DOF, UX::DOF]
            if c == W and d in (UX, BX):          # -v_y u_x
                return -Me[:, UX::DOF, d::DOF]
            return z

        free = self.u_free
        return (pat.vector(Mxy, DOF)[free][:, free].tocsr(), pat.vector(MJ, DOF)[free][:, free].tocsr())

    def mode_fields(self, u: np.ndarray) -> dict:
        return {"rotation": (self.expand_rotation(u), "rad", "plate rotations (about x, about z) of the mode shapes")}

    def node_graph(self) -> sp.csr_matrix:
        return self.patterns["fin"].graph()

    def cached_order(self) -> np.ndarray:
        """The ordering `runs.prepare` stores beside the mesh: the plate's (the water's is made
        each run, the coupled one is left to SuperLU)."""
        return self.order("u")

    def set_order(self, perm: np.ndarray) -> None:
        """A stored ordering of the plate's free dofs (`runs.prepare` keeps it with the mesh)."""
        self._orders["u"] = perm

    def order(self, which: str) -> np.ndarray | None:
        """Nested-dissection orderings: of the plate's free dofs ("u", also "coupled" without
        water) and of the water's ("p"); with water "coupled" is None (SuperLU's own)."""
        if "u" not in self._orders:
            node_of_dof = np.repeat(np.arange(len(self.mesh.points)), DOF)[self.u_free]
            self._orders["u"] = ordering.nested_dissection(self.node_graph(), node_of_dof)
        if which == "p" and "p" not in self._orders:
            self._orders["p"] = ordering.nested_dissection(self.patterns["water"].graph(), np.arange(self.n_p))
        if which == "coupled":
            return None if self.has_water else self._orders["u"]
        return self._orders[which]

    def factor(self, name: str) -> ordering.LU:
        if name not in self._factors:
            if name in ("K", "M"):
                self._factors[name] = ordering.LU(getattr(self, name), self.order("u"), scaled=True)
            else:
                method = self.case.water_solver if name == "H" else "lu"
                self._factors[name] = ordering.factor(getattr(self, name),
                                                      None if method == "amg" else self.order("p"), method)
        return self._factors[name]

    def mesh_arrays(self) -> dict:
        """What /mesh holds for a plate: name -> (array, units, description)."""
        m = self.mesh
        out = {
            "fin_nodes": (self.u_nodes, "m", "plate nodes in the mid-plane y = 0 (x along the fin, z across)"),
            "fin_elements": (m.quads, "1", "MITC4 quadrilaterals"),
            "fin_element_region": (m.region, "1", "laminate region of each element (attribute regions)"),
        }
        if self.has_water:
            w = self.water.pool
            out.update({
                "water_points": (w.points, "m", "pressure nodes in the pool (x, y, z), the plate's doubled"),
                "water_tets": (w.tets, "1", "P1 tetrahedra on /mesh/water_points"),
                "plate_plus": (w.plus, "1", "the water's triangles on the plate's upper face"),
                "plate_minus": (w.minus, "1", "the same triangles on its lower face"),
            })
        return out

    def mesh_attrs(self) -> dict:
        out = {"model": "3d", "tip_node": self.tip,
               "regions": [",".join(str(k + 1) for k in r) for r in self.mesh.regions]}
        if self.has_water:
            out["placement"] = np.asarray(box.placement(self.case))
            out["pivot"] = np.asarray(self.case.fin.pivot)
        return out

    def result_sizes(self) -> tuple[int, int]:
        return sum(np.asarray(a).nbytes for a, _, _ in self.mesh_arrays().values()), 8 * 5 * len(self.mesh.points)

    def outputs(self) -> Outputs:
        """The tip (u_x, w); the linear R_y, M_z, M_x (lift, pitch and roll moments about the
        ankle, `add_water`); the second-order R_x = int [p] w,x dA, R_z = int [p] w,z dA and
        M_y = int [p] (Z w,x - X w,z) dA (the pressure jump on the deflected plate's slope: a
        plate of no thickness has no edge faces, and these are its thrust, side force and yaw);
        and the displaced water's share of R_y, M_z, M_x, R_x from c(t). Forces in N, moments
        in N m; the forces share a group, as do the moments."""
        ix, iy = self.tip_dofs()
        tip = np.zeros((2, self.n_u))
        tip[0, ix] = tip[1, iy] = 1.0
        units = {"thrust": "N", "lift": "N", "moment": "N m", "force_x_pool": "N", "force_y_pool": "N",
                 "side_force": "N", "roll_moment": "N m", "yaw_moment": "N m"}
        if not self.has_water:
            return Outputs(("tip_x", "tip_y"), [tip], [[0, 1]], units)
        sl = self.water.slope

        def slope_matrix(dN, nodes, weight=None):
            g = np.repeat(np.arange(len(dN)), dN.shape[1])
            vals = (dN if weight is None else dN * weight[:, None]).ravel()
            S = sp.csr_matrix((vals, (g, DOF * nodes.ravel() + W)), shape=(len(dN), DOF * len(self.mesh.points)))
            return S[:, self.u_free].tocsr()

        (dNx, nodes), (dNz, _) = sl["dwdx"], sl["dwdz"]
        Sx, Sz = slope_matrix(dNx, nodes), slope_matrix(dNz, nodes)
        Sy = (slope_matrix(dNx, nodes, sl["Z"]) - slope_matrix(dNz, nodes, sl["X"])).tocsr()
        names = ("tip_x", "tip_y", "R_y", "M_z", "M_x", "R_x", "R_z", "M_y")
        direct = np.zeros((len(names), 4))
        direct[2:6] = self.displaced        # the rows R_y, M_z, M_x (linear) and R_x (first quadratic)
        return Outputs(names, [tip, self.force_rows], [[0, 1], [2, 5, 6], [3, 4, 7]], units,
                       {"J": sl["jump"], "w": sl["weights"], "S": [Sx, Sz, Sy]}, direct)

    # -- the bench

    def static_load(self, tip_force=(0.0, 0.0), pressure: float = 0.0, gravity: bool = False,
                    tip_moment: float = 0.0) -> np.ndarray:
        return load_vector(self, tip_force, pressure, gravity, tip_moment)

    def static_solve(self, f: np.ndarray, K_full=None) -> tuple[np.ndarray, np.ndarray]:
        return static_solve(self, f)

    def static_result(self, u: np.ndarray, r: np.ndarray, f: np.ndarray, loads: dict) -> StaticResult:
        return static_result(self, u, r, f, loads)

    # -- large deflection (`fin.deflection: large`)

    def large(self):
        """The geometrically exact plate (`plate.nonlinear`), made once."""
        if "large" not in self._factors:
            from .nonlinear import LargePlate

            self._factors["large"] = LargePlate.of(self.mesh, _laminate_fields(self.laminates, self.mesh),
                                                   self.patterns["fin"], self.u_free)
        return self._factors["large"]

    def static_large(self, tip_force=(0.0, 0.0), pressure: float = 0.0, gravity: bool = False,
                     tip_moment: float = 0.0, loads: dict | None = None, status=None) -> StaticResult:
        """The tip force and the weight dead, the tip moment on beta_x (the couple about the span
        axis that turns with the tip in a planar bend), the pressure along the deformed top face's
        normal, in load steps with Newton (`nonlinear`)."""
        from .. import nonlinear as nl
        from .nonlinear import director, pressure_load

        lp = self.large()
        free = self.u_free
        f_dead = load_vector(self, tip_force, 0.0, gravity, tip_moment)
        K = self.K_full

        def full(x):
            u = np.zeros(K.shape[0])
            u[free] = x
            return u

        def f_ext(u, lam):
            return lam * (f_dead + (pressure_load(self.mesh, u, pressure)[0] if pressure else 0.0))

        def residual(x, lam):
            u = full(x)
            return lp.force(u)[free] - f_ext(u, lam)[free]

        def factor(x, lam):
            u = full(x)
            Kt = lp.tangent(u)[1]
            if pressure and lam:
                Kt = Kt - lam * pressure_load(self.mesh, u, pressure, stiffness=True)[1]
            return ordering.LU(Kt[free][:, free].tocsr(), self.order("u"), scaled=True)

        f_ref = f_ext(np.zeros(K.shape[0]), 1.0)
        lu = self.factor("K")
        lin = full(lu.solve(f_ref[free])).reshape(-1, DOF)
        L = self.case.fin.planform.length
        steps = int(max(1, np.ceil(np.abs(lin[self.tip, W]) / (0.1 * L)), np.ceil(np.abs(lin[self.tip, BX]) / 0.3)))
        path = nl.load_steps(nl.Problem(residual, factor, lambda lam: lam * float(np.linalg.norm(f_ref[free]))),
                             np.zeros(len(free)), steps, status=status, lu=lu)
        u = full(path.final)
        r = lp.force(u) - f_ext(u, 1.0)
        r[free] = 0.0
        work = 0.0
        for a, b, xa, xb in zip(path.lam[:-1], path.lam[1:], path.x[:-1], path.x[1:]):
            ua, ub = full(xa), full(xb)
            work += 0.5 * float((f_ext(ua, a) + f_ext(ub, b)) @ (ub - ua))
        tips = np.array([director(full(x).reshape(-1, DOF)[self.tip, [BX, BZ]]) for x in path.x])
        turns = (np.unwrap(np.arctan2(tips[:, 2], tips[:, 1])), np.unwrap(np.arctan2(-tips[:, 0], tips[:, 1])))
        info = {"steps": len(path.lam) - 1, "iterations": int(sum(path.iterations)), "cuts": path.cuts,
                "energy": lp.energy(u), "work": work, "rotation": np.array([turns[0][-1], turns[1][-1]])}
        return static_result(self, u, r, None, loads or {}, info)

    def set_constants(self, case: Case) -> None:
        """K, M (on the free dofs and on every dof) and the laminates of `case`'s constants."""
        new = assemble(case, self.mesh, self.fixed)
        self.laminates, self.K, self.M, self.K_full, self.M_full = new.laminates, new.K, new.M, new.K_full, new.M_full
        self.drop_factors()

    def constant_derivatives(self, case_up: Case, case_down: Case, step: float):
        """dK, dM, d weight as assemblies of the laminates' dA, dB, dD, dA_s, d inertia (central
        differences of each region's laminate; K and M are linear in them). Differences of the
        assembled K would lose the bending entries, some 1e7 times smaller than the membrane
        ones, to round-off."""
        up, dn = (_laminate_fields(region_laminates(c, self.mesh), self.mesh) for c in (case_up, case_down))
        d = {f: (up[f] - dn[f]) / (2 * step) for f in LAMINATE_FIELDS}
        free = self.u_free
        dK_full, dM_full = _plate_matrices(self.mesh, self.patterns["fin"], d)
        stiff = any(np.any(d[f]) for f in ("A", "B", "D", "As"))
        dW = np.zeros((len(self.mesh.points), DOF))           # the weight's rate: int dI0 N_w dA
        np.add.at(dW[:, W], self.mesh.quads, el.area_loads(self.mesh.points[self.mesh.quads], d["inertia"][:, 0]))
        heavy = np.any(d["inertia"])
        return (dK_full[free][:, free].tocsr() if stiff else None, dM_full[free][:, free].tocsr() if heavy else None,
                dW.ravel() if heavy else None)


LAMINATE_FIELDS = ("A", "B", "D", "As", "inertia")


def _laminate_fields(lams: list[Laminate], mesh: PlateMesh) -> dict:
    """Each element's A, B, D, A_s and inertia (I0, I1, I2) from its region's laminate."""
    return {f: np.array([getattr(lam, f) for lam in lams])[mesh.region] for f in LAMINATE_FIELDS}


def _plate_matrices(mesh: PlateMesh, pattern: asm.Pattern, lf: dict) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """K and M on every dof, linear in the element's A, B, D, A_s and in its inertia."""
    X = mesh.points[mesh.quads]
    Ke = el.stiffness(X, lf["A"], lf["B"], lf["D"], lf["As"])
    Me = el.mass(X, lf["inertia"])
    return (pattern.vector(lambda c, d: Ke[:, c::DOF, d::DOF], DOF),
            pattern.vector(lambda c, d: Me[:, c::DOF, d::DOF], DOF))


def assemble(case: Case, mesh: PlateMesh, fixed: np.ndarray | None = None) -> PlateSystem:
    """The plate's K and M, its supports (the case's, or `fixed` (nn, 5) bool) and its tip node."""
    pts = mesh.points
    lams = region_laminates(case, mesh)
    pattern = asm.Pattern(mesh.quads, len(pts))
    K_full, M_full = _plate_matrices(mesh, pattern, _laminate_fields(lams, mesh))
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
    if len(tip_nodes) == 0:                  # a pointed tip: the outline's farthest nodes
        tip_nodes = np.flatnonzero(pts[:, 0] > pts[:, 0].max() - 1e-9 * max(1.0, pts[:, 0].max()))
    zc = pts[tip_nodes, 1].mean()
    tip = int(tip_nodes[np.argmin(np.abs(pts[tip_nodes, 1] - zc))])
    s = PlateSystem(case, mesh, lams, fixed, K, M, K_full, M_full, tip)
    s.patterns["fin"] = pattern
    s.frame = frame_loads(s, case.fin.pivot[1])
    s.fs_basis = s.frame[:, free]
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


def static_result(sys_: PlateSystem, u: np.ndarray, r: np.ndarray, f: np.ndarray | None, loads: dict,
                  large: dict | None = None) -> StaticResult:
    """The mid-plane's displacement and rotations on every node, the tip's, the root's reaction,
    the load's work against the strain energy. large: a large-deflection solve's info (f is then
    None): the rotations are the director's turns about x and z (atan2(d_z, d_y), atan2(-d_x,
    d_y)), the tip's followed along the load path, the energy the nonlinear plate's, the work
    along the path."""
    free = sys_.u_free
    disp = sys_.expand_u(u[free])
    reaction = root_reaction(sys_, r)
    if large is None:
        rot = sys_.expand_rotation(u[free])
        work = float(f @ u)
        energy = float(0.5 * u[free] @ (sys_.K @ u[free]))
        tip_rot = rot[sys_.tip].copy()
    else:
        from .nonlinear import director

        d = director(u.reshape(-1, DOF)[:, [BX, BZ]])
        rot = np.stack([np.arctan2(d[:, 2], d[:, 1]), np.arctan2(-d[:, 0], d[:, 1])], axis=1)
        work, energy, tip_rot = large["work"], large["energy"], large["rotation"]
    (ux, uy, uz), (tx, tz) = disp[sys_.tip], tip_rot
    summary = [f"{sys_.case.name}: tip deflection {uy * 1e3:.4f} mm (along x {ux * 1e3:.4g} mm, along z "
               f"{uz * 1e3:.4g} mm), tip rotation {tz:.5g} rad (bending), {tx:.4g} rad (twist)",
               "  root reaction: R_x, R_y, R_z " + ", ".join(f"{v:.4g}" for v in reaction[:3])
               + " N; M_x, M_y, M_z " + ", ".join(f"{v:.4g}" for v in reaction[3:]) + " N m (about the root's middle)"]
    if large is None:
        summary.append(f"  work of the load {work:.6g} J, twice the strain energy {2 * energy:.6g} J")
    else:
        summary += [f"  large deflection: {large['steps']} load steps, {large['iterations']} Newton iterations"
                    + (f", {large['cuts']} steps cut" if large["cuts"] else ""),
                    f"  work of the load along its path {work:.6g} J, strain energy {energy:.6g} J"]
    return StaticResult(disp, disp[sys_.tip].copy(), np.asarray(tip_rot, float).copy(), reaction, work, energy, loads,
                        STATIC_UNITS, rot, summary)


def solve_static(sys_: PlateSystem, tip_force=(0.0, -10.0), pressure: float = 0.0, gravity: bool = False,
                 tip_moment: float = 0.0) -> StaticResult:
    """`fin static` on a plate (`static.solve` does the same through the interface)."""
    f = load_vector(sys_, tip_force, pressure, gravity, tip_moment)
    u, r = static_solve(sys_, f)
    return static_result(sys_, u, r, f, {"tip_force": list(map(float, tip_force)), "tip_moment": float(tip_moment),
                                         "pressure": float(pressure), "gravity": bool(gravity)})


# ----------------------------------------------------------------------------- in the pool

def _stack_moments(sys_: PlateSystem, moments: str, n_points: int) -> np.ndarray:
    """The stack's `inertia` (I0, I1, I2) or `volume` (V0, V1, V2) moments at the plate's
    quadrature points (`element.plate_points`, the same number per quad): (3, n_points)."""
    per_quad = n_points // len(sys_.mesh.quads)
    return np.array([getattr(lam, moments) for lam in sys_.laminates])[np.repeat(sys_.mesh.region, per_quad)].T


def frame_loads(sys_: PlateSystem, y_o: float, moments: str = "inertia") -> np.ndarray:
    """f_s = int rho F . u of the four frame fields on every plate dof, (4, nn * 5). Through the
    thickness (y = y_p + zeta, Y = y - y_O = Yp + zeta) with the stack's I0, I1, I2:
        u_x: I0 F_x(0) + I1 dF_x/dY,   beta_x: I1 F_x(0) + I2 dF_x/dY,   w: I0 F_y(0) + I1 dF_y/dY
    for ex = (1, 0), ey = (0, 1), rot = (Y, -X), rad = (X, Y). moments = "volume": the same with
    the stack's volume moments V0, V1, V2 in place of I0, I1, I2 (rho = 1)."""
    xr, yp, _ = box.placement(sys_.case)
    xz, wd, nodes, N, _, _ = el.plate_points(sys_.mesh)
    I0, I1, I2 = _stack_moments(sys_, moments, len(wd))
    X = xr + xz[:, 0] - sys_.case.fin.pivot[0]
    Yp = yp - y_o
    one, zero = np.ones_like(X), np.zeros_like(X)
    coef = {  # field: (u_x, beta_x, w) per unit area
        0: (I0 * one, I1 * one, zero),
        1: (zero, zero, I0 * one),
        2: (I0 * Yp + I1, I1 * Yp + I2, -I0 * X),
        3: (I0 * X, I1 * X, I0 * Yp + I1),
    }
    nn = len(sys_.mesh.points)
    out = np.zeros((4, nn, DOF))
    for f, (cu, cb, cw) in coef.items():
        for comp, c in ((UX, cu), (BX, cb), (W, cw)):
            np.add.at(out[f, :, comp], nodes, (wd * c)[:, None] * N)
    return out.reshape(4, -1)


def displaced_water(sys_: PlateSystem, y_o: float, z_o: float) -> tuple[np.ndarray, np.ndarray]:
    """The water the plate's volume displaces, which a surface in the water does not: in the
    frame's field F the water around the fin is pushed by the pressure gradient rho0 F, and a
    body of volume V feels -rho0 int_V F dV (Archimedes in the moving frame; the 2D model, whose
    fin has its volume, gets it from the pressure on its faces: its rigid fin in heave has lift
    rho0 A h''). Returns the load on the plate dofs (4, nn * 5), -rho0 `frame_loads` with the
    stack's volume moments, and its resultants per field (4 outputs R_y, M_z, M_x, R_x; 4
    fields): R = int f dV, M_z = int (X f_y - Y f_x) dV, M_x = -int Z f_y dV about the ankle."""
    rho0 = sys_.case.water_density
    xr, yp, zc = box.placement(sys_.case)
    xz, wd, _, _, _, _ = el.plate_points(sys_.mesh)
    V0, V1, V2 = _stack_moments(sys_, "volume", len(wd))
    X, Z, Yp = xr + xz[:, 0] - sys_.case.fin.pivot[0], zc + xz[:, 1] - z_o, yp - y_o
    iY, iYY = Yp * V0 + V1, Yp ** 2 * V0 + 2 * Yp * V1 + V2      # int Y, int Y^2 through the stack
    zero = np.zeros_like(X)
    # per field: (int F_x, int F_y, int Y F_x) through the stack, F = ex, ey, rot (Y, -X), rad (X, Y)
    fields = [(V0, zero, iY), (zero, V0, zero), (iY, -X * V0, iYY), (X * V0, iY, X * iY)]
    D = np.zeros((4, 4))
    for f, (fx, fy, yfx) in enumerate(fields):
        D[:, f] = -rho0 * np.array([wd @ fy, wd @ (X * fy - yfx), -(wd @ (Z * fy)), wd @ fx])
    return -rho0 * frame_loads(sys_, y_o, "volume"), D
