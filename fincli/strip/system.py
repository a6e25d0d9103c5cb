"""One case's coupled matrices, dof maps and boundary conditions (docs/reference.md).

    M u'' + K u + C p = f_s(t)
    Q p'' + H p - C^T u'' = f_p(t)

K = sum_i int_{ply i} eps(v)^T D_i eps(u), M = sum_i int rho_i v.u (P2 vector, plies);
H = int grad psi . grad psi / rho0, Q = int psi psi / (rho0 c0^2) (P1, water);
C = int_Gamma (N . n) psi over the wetted outline, n the fin's outward normal.
Boundary conditions: u = 0 on the clamp; p = 0 on `free` pool sides; `absorbing` sides add
the damping B = int psi psi / (rho0 c0) on the water. All matrices are returned reduced to
the free dofs. The strip's outputs (the water's R_x, R_y, M_z on the wetted outline, the tip)
and its bench loads (`fin static`: a tip force and moment on the free end of ply 1, a pressure
on the top face, the weight) are the model's too: the solvers take them from here through the
interface of `model`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .. import model
from ..config import Case
from ..fem import assembly as asm
from ..fem import ordering
from ..fem.elements import affine_jacobians, gauss_line, inverse_2x2, p2_edge_shape, p2_nodes, p2_shape, unique_inverse
from ..frame import field_loads, field_values
from ..materials import plane_matrix
from ..meshing.strip import Mesh
from ..model import G, Outputs, PoolWater, StaticResult


@dataclass
class StripSystem(model.System):
    """The 2D strip model (`model: 2d`): the P2 fin of the ply stack, and in water the pool."""

    case: Case
    mesh: Mesh
    u_nodes: np.ndarray        # (nn, 2) fin P2 nodes
    tri6: np.ndarray           # (ne, 6) fin elements
    ply_of: np.ndarray         # (ne,) ply index (1-based)
    u_free: np.ndarray         # free dofs in the full interleaved numbering
    K: sp.csr_matrix
    M: sp.csr_matrix
    fs_basis: np.ndarray       # (4, nu) fin loads of the fields ex, ey, rot, rad
    tip: int                   # fin node index of the tip (ply 1, mid-thickness, free end)
    outline: tuple = field(default=None, repr=False)   # `fin_outline`: edges (k, 3), normals, vertices
    weight_load: np.ndarray = field(default=None, repr=False)  # int rho N_i e_y on every dof (2 nn,)
    p_vertices: np.ndarray = field(default=None)   # mesh vertex index of each pressure node
    water: PoolWater | None = field(default=None, repr=False)   # force_rows: R_x, R_y, M_z
    patterns: dict = field(default_factory=dict, repr=False)  # asm.Pattern of "fin", "water"; "link"
    _orders: dict = field(default_factory=dict, repr=False)
    _finder: object = field(default=None, repr=False)
    _factors: dict = field(default_factory=dict, repr=False)
    _K_full: sp.csr_matrix | None = field(default=None, repr=False)

    def expand_u(self, u: np.ndarray) -> np.ndarray:
        """Reduced displacement(s) (nu,) or (nu, k) -> nodal (nn, 2) or (k, nn, 2)."""
        u = np.asarray(u)
        if u.ndim == 1:
            full = np.zeros(2 * len(self.u_nodes), dtype=u.dtype)
            full[self.u_free] = u
            return full.reshape(-1, 2)
        full = np.zeros((u.shape[1], 2 * len(self.u_nodes)), dtype=u.dtype)
        full[:, self.u_free] = u.T
        return full.reshape(u.shape[1], -1, 2)

    def set_order(self, perm: np.ndarray) -> None:
        """Use a stored coupled ordering (see `order`)."""
        nu = self.n_u
        self._orders = {"coupled": perm, "u": ordering.restrict(perm, 0, nu),
                        "p": ordering.restrict(perm, nu, nu + self.n_p)}

    def node_graph(self) -> sp.csr_matrix:
        """The node adjacency of the coupled matrix: the fin's nodes (reduced numbering), then
        the pressure nodes; the interface links the two."""
        fin = self.patterns["fin"].graph()
        if not self.has_water:
            return fin
        link = self.patterns["link"]
        return sp.bmat([[fin, link], [link.T, self.patterns["water"].graph()]], format="csr")

    def cached_order(self) -> np.ndarray:
        """The ordering `runs.prepare` stores beside the mesh (the others are restricted from it)."""
        return self.order("coupled")

    def order(self, which: str) -> np.ndarray:
        """Fill-reducing dof permutation for "coupled" ([u; p] dofs), "u" or "p" matrices:
        one nested dissection of the node graph, restricted to each block (cached)."""
        if not self._orders:
            node_of_dof = np.concatenate([np.arange(self.n_u) // 2, self.n_u // 2 + np.arange(self.n_p)])
            self.set_order(ordering.nested_dissection(self.node_graph(), node_of_dof))
        return self._orders[which]

    def factor(self, name: str) -> ordering.LU:
        """The sparse LU of K, M (fin) or H, Q (water), in the nested-dissection order, made
        once and shared: the vacuum, water and added-mass eigen-solves and the quasi-static
        start all factorise K."""
        if name not in self._factors:
            if name == "H" and self.case.water_solver == "amg":
                self._factors[name] = ordering.factor(self.H, None, "amg")
            else:
                self._factors[name] = ordering.LU(getattr(self, name), self.order("u" if name in ("K", "M") else "p"))
        return self._factors[name]

    def tip_dofs(self) -> tuple[int, int]:
        """Reduced indices of the tip's (x, y) displacement."""
        pos = np.searchsorted(self.u_free, [2 * self.tip, 2 * self.tip + 1])
        return int(pos[0]), int(pos[1])

    def snapshots_u(self, Z: np.ndarray, V: np.ndarray) -> np.ndarray:
        """(k, nn, 2): one product with the basis written out on every dof (zero where fixed)."""
        Vu = np.zeros((2 * len(self.u_nodes), V.shape[1]))
        Vu[self.u_free] = V
        return (Z @ Vu.T).reshape(len(Z), -1, 2)

    # -- the mid-surface (fin swim)

    def chord(self) -> tuple[float, float, float]:
        """The root's mid-height (the default pivot) and ply 1's length."""
        f = self.case.fin
        return f.root[0], f.root[1] + f.height / 2, f.length

    def normal_rows(self, s: np.ndarray) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """u_y and du_y/dx of the P2 fin at x = x_root + s, half way up the stack that lies there
        (the stack thins at each ply drop; bending moves every point of a section alike)."""
        _, uy, _, uy_x = self.midline_rows(s, components=(1,))
        return uy, uy_x

    def midline_rows(self, s: np.ndarray, components=(0, 1)) -> tuple:
        """Rows (len(s), n_u) of u_x, u_y, du_x/dx, du_y/dx at the mid-line points of `normal_rows`
        (None for a component not asked for): the deformed mid-line of a large deflection."""
        f = self.case.fin
        x = f.root[0] + np.clip(np.asarray(s, float), 0.0, f.length * (1 - 1e-9))
        height = sum(p.thickness * (x < f.root[0] + p.length * (1 - 1e-12)) for p in f.layers)
        y = f.root[1] + 0.5 * np.maximum(height, f.layers[0].thickness)
        corners = self.tri6[:, :3]
        if self._finder is None:                          # the fin's triangle finder, made once
            from matplotlib.tri import Triangulation

            self._finder = Triangulation(self.u_nodes[:, 0], self.u_nodes[:, 1], corners).get_trifinder()
        t = self._finder(x, y)
        if np.any(t < 0):
            raise ValueError("a point of the fin's mid-line lies outside its elements")
        J, det = affine_jacobians(self.u_nodes, corners[t])
        inv = inverse_2x2(J, det)
        p0 = self.u_nodes[corners[t, 0]]
        xi = np.einsum("nij,nj->ni", inv, np.stack([x, y], 1) - p0)
        N, dN = p2_shape(xi)                                   # at each point's own xi
        dNdx = np.einsum("nkj,nj->nk", dN, inv[:, :, 0])       # d/dx = dN/dxi . dxi/dx
        rows = np.repeat(np.arange(len(x)), 6)
        u_map = asm.reduced_numbering(2 * len(self.u_nodes), self.u_free)
        shape = (len(x), self.n_u)
        out = [None] * 4
        for c in components:
            cols = (2 * self.tri6[t] + c).ravel()
            keep = u_map[cols] >= 0
            out[c] = sp.csr_matrix((N.ravel()[keep], (rows[keep], u_map[cols][keep])), shape=shape)
            out[2 + c] = sp.csr_matrix((dNdx.ravel()[keep], (rows[keep], u_map[cols][keep])), shape=shape)
        return tuple(out)

    # -- what a run keeps and writes

    def outputs(self) -> Outputs:
        """The tip (x, y) on u and, in water, R_x, R_y, M_z on p (`edge_pressure_loads`), per
        metre of span."""
        ix, iy = self.tip_dofs()
        tip = np.zeros((2, self.n_u))
        tip[0, ix] = tip[1, iy] = 1.0
        units = {"thrust": "N/m", "lift": "N/m", "moment": "N m/m", "force_x_pool": "N/m", "force_y_pool": "N/m"}
        if not self.has_water:
            return Outputs(("tip_x", "tip_y"), [tip], [[0, 1]], units)
        return Outputs(("tip_x", "tip_y", "R_x", "R_y", "M_z"), [tip, self.force_rows], [[0, 1], [2, 3], [4]], units)

    def mesh_arrays(self) -> dict:
        m = self.mesh
        out = {"points": (m.points, "m", None), "triangles": (m.triangles, "1", None),
               "region": (m.region, "1", "0 water, i ply i"), "fin_nodes": (self.u_nodes, "m", None),
               "fin_elements": (self.tri6, "1", None), "fin_element_ply": (self.ply_of, "1", None)}
        if self.has_water:
            out["pressure_nodes"] = (self.p_vertices, "1", None)
        return out

    def mesh_attrs(self) -> dict:
        return {"model": "2d", "pivot": np.asarray(self.case.fin.pivot), "tip_node": self.tip}

    def result_sizes(self) -> tuple[int, int]:
        m, nn = self.mesh, len(self.u_nodes)
        npn = self.water.n_nodes if self.has_water else 0
        return 16 * (len(m.points) + nn) + 8 * (3 * len(m.triangles) + 7 * len(self.tri6)) // 3, 8 * (2 * nn + npn)

    # -- the bench

    @property
    def K_full(self) -> sp.csr_matrix:
        """The stiffness on every dof, the clamped ones included (for the root's reactions)."""
        if self._K_full is None:
            self._K_full = assemble(self.case, self.mesh, water=False, clamp=False).K
        return self._K_full

    def static_load(self, tip_force=(0.0, 0.0), pressure: float = 0.0, gravity: bool = False,
                    tip_moment: float = 0.0) -> np.ndarray:
        return load_vector(self, tip_force, pressure, gravity, tip_moment)

    def static_solve(self, f: np.ndarray, K_full=None) -> tuple[np.ndarray, np.ndarray]:
        free = self.u_free
        u = np.zeros_like(f)
        u[free] = ordering.LU(self.K).solve(f[free])
        r = ((self.K_full if K_full is None else K_full) @ u - f)
        r[free] = 0.0
        return u, r

    def static_result(self, u: np.ndarray, r: np.ndarray, f: np.ndarray, loads: dict) -> StaticResult:
        return static_result(self, u, r, f, loads)

    # -- large deflection (`fin.deflection: large`)

    def large(self):
        """The plies' total Lagrangian internal force and tangent (`strip.nonlinear`), made once."""
        if "large" not in self._factors:
            from .nonlinear import TotalLagrangian

            D, _ = ply_matrices(self.case)
            self._factors["large"] = TotalLagrangian.of(self.u_nodes, self.tri6, D[self.ply_of - 1], self.patterns["fin"],
                                                        self.u_free)
        return self._factors["large"]

    def static_large(self, tip_force=(0.0, 0.0), pressure: float = 0.0, gravity: bool = False,
                     tip_moment: float = 0.0, loads: dict | None = None, status=None) -> StaticResult:
        """The dead tip force and weight, the top-face pressure following the face, the tip moment a
        couple turning with the tip section (`strip.nonlinear`)."""
        from .nonlinear import SectionCouple, follower_matrix, static_large

        edges, normals, _ = self.outline
        nodes = self.u_nodes
        n = 2 * len(nodes)
        tip = tip_edges(self)
        f_dead = load_vector(self, tip_force, 0.0, gravity)
        L = sp.csr_matrix((n, n))
        if pressure:
            top = np.flatnonzero(normals[:, 1] > 0.5)
            L = follower_matrix(nodes, edges[top], normals[top], pressure)
        tn = np.unique(edges[tip])
        couple = None
        if tip_moment:
            fm = moment_loads(self, tip, tip_moment).reshape(-1, 2)
            couple = SectionCouple(tn, nodes[tn] - nodes[tn].mean(axis=0), fm[tn])
        u, r, info = static_large(self, f_dead, L, couple, tn, status)
        return static_result(self, u, r, None, loads or {}, info)

    def set_constants(self, case: Case) -> None:
        D, rho = ply_matrices(case)
        pat = self.patterns["fin"]
        self.K = asm.elasticity_stiffness(self.u_nodes, self.tri6, D[self.ply_of - 1], pattern=pat)
        self.M = asm.vector_mass(self.u_nodes, self.tri6, rho[self.ply_of - 1], pattern=pat)
        self.weight_load = field_loads(asm.p2_moments(self.u_nodes, self.tri6, rho[self.ply_of - 1]),
                                       self.case.fin.pivot)[1]
        self._K_full = None
        self.drop_factors()

    def constant_derivatives(self, case_up: Case, case_down: Case, step: float):
        """dK, dM, d weight as assemblies of the plies' dD, drho (central differences of the
        constants; K and M are linear in D and rho)."""
        (Du, ru), (Dd, rd) = ply_matrices(case_up), ply_matrices(case_down)
        dD, drho = (Du - Dd) / (2 * step), (ru - rd) / (2 * step)
        pat, e = self.patterns["fin"], self.ply_of - 1
        dK = asm.elasticity_stiffness(self.u_nodes, self.tri6, dD[e], pattern=pat) if np.any(dD) else None
        dM = asm.vector_mass(self.u_nodes, self.tri6, drho[e], pattern=pat) if np.any(drho) else None
        dW = (field_loads(asm.p2_moments(self.u_nodes, self.tri6, drho[e]), self.case.fin.pivot)[1]
              if np.any(drho) else None)
        return dK, dM, dW



def ply_matrices(case: Case) -> tuple[np.ndarray, np.ndarray]:
    """D (N, 3, 3) and density (N,) of each ply."""
    Ds, rhos = [], []
    for p in case.fin.layers:
        m = case.materials[p.material]
        Ds.append(plane_matrix(m, p.angle, case.section))
        rhos.append(m.density)
    return np.array(Ds), np.array(rhos)


def assemble(case: Case, mesh: Mesh, water: bool = True, stiffness_factor: float = 1.0,
             clamp: bool = True) -> StripSystem:
    """Assemble the fin (and, with `water`, the water and the coupling) of a case."""
    fin_mask = mesh.region > 0
    ftri = mesh.triangles[fin_mask]
    ply_of = mesh.region[fin_mask]
    u_nodes, tri6, verts, vedges = p2_nodes(mesh.points, ftri)

    x_root = case.fin.root[0]
    tol = 1e-6 * case.fin.length
    clamped = (np.abs(u_nodes[:, 0] - x_root) < tol) if clamp else np.zeros(len(u_nodes), bool)
    free_nodes = np.flatnonzero(~clamped)
    u_free = np.stack([2 * free_nodes, 2 * free_nodes + 1], axis=1).ravel()
    node_map = asm.reduced_numbering(len(u_nodes), free_nodes)
    pattern = asm.Pattern(tri6, len(u_nodes), node_map)

    Ds, rhos = ply_matrices(case)
    K = asm.elasticity_stiffness(u_nodes, tri6, stiffness_factor * Ds[ply_of - 1], pattern=pattern)
    fs_full = field_loads(asm.p2_moments(u_nodes, tri6, rhos[ply_of - 1]), case.fin.pivot)
    fs_basis = fs_full[:, u_free]
    M = asm.vector_mass(u_nodes, tri6, rhos[ply_of - 1], pattern=pattern)

    x_tip = case.fin.root[0] + case.fin.length
    y_tip = case.fin.root[1] + case.fin.layers[0].thickness / 2
    tip = int(np.argmin(np.hypot(u_nodes[:, 0] - x_tip, u_nodes[:, 1] - y_tip)))

    sys_ = StripSystem(case, mesh, u_nodes, tri6, ply_of, u_free, K, M, fs_basis, tip,
                  outline=fin_outline(mesh, verts, vedges), weight_load=fs_full[1])
    sys_.patterns["fin"] = pattern
    if water:
        _assemble_water(sys_)
    return sys_


def _edge_lookup(tri: np.ndarray, n: int):
    """Sorted edge keys of triangles (3 ne,) and, for each, the opposite vertex."""
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    opp = np.concatenate([tri[:, 2], tri[:, 0], tri[:, 1]])
    keys = np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])
    order = np.argsort(keys)
    return keys[order], opp[order]


def fin_outline(mesh: Mesh, verts: np.ndarray, vedges: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fin's outline (the `wetted` edges, root edge included): per edge its fin nodes
    (a, b, midpoint) (k, 3), its outward unit normal (k, 2) and its mesh vertices (k, 2).

    verts, vedges: the vertex nodes and the midpoint edges of `fem.elements.p2_nodes`."""
    n = len(mesh.points)
    wet = mesh.edges["wetted"]
    keys = np.minimum(wet[:, 0], wet[:, 1]) * n + np.maximum(wet[:, 0], wet[:, 1])
    fkeys, fopp = _edge_lookup(mesh.triangles[mesh.region > 0], n)
    pos = np.searchsorted(fkeys, keys)
    if np.any(pos >= len(fkeys)) or np.any(fkeys[np.minimum(pos, len(fkeys) - 1)] != keys):
        raise RuntimeError("a wetted edge is not an edge of a fin element")
    opp = fopp[pos]
    a, b = mesh.points[wet[:, 0]], mesh.points[wet[:, 1]]
    t = b - a
    nrm = np.stack([t[:, 1], -t[:, 0]], 1) / np.linalg.norm(t, axis=1)[:, None]
    inward = np.einsum("kd,kd->k", nrm, mesh.points[opp] - a) > 0
    nrm[inward] *= -1.0
    # Fin-local node ids of the vertices and of the edge midpoints.
    to_u = -np.ones(n, np.int64)
    to_u[verts] = np.arange(len(verts))
    ua, ub = to_u[wet[:, 0]], to_u[wet[:, 1]]
    lo, hi = np.minimum(ua, ub), np.maximum(ua, ub)
    ekeys = vedges[:, 0] * len(verts) + vedges[:, 1]
    mid = len(verts) + np.searchsorted(ekeys, lo * len(verts) + hi)
    return np.stack([ua, ub, mid], 1), nrm, wet


def _assemble_water(s: StripSystem) -> None:
    case, mesh = s.case, s.mesh
    rho0, c0 = case.water_density, case.sound_speed
    wtri_g = mesh.triangles[mesh.region == 0]
    p_vertices, wtri = unique_inverse(wtri_g.ravel())
    wtri = wtri.reshape(-1, 3)
    p_points = mesh.points[p_vertices]
    npn = len(p_vertices)
    to_p = -np.ones(len(mesh.points), np.int64)
    to_p[p_vertices] = np.arange(npn)

    # Dirichlet (free sides) and absorbing sides.
    sides = case.pool.boundaries
    dirichlet = np.zeros(npn, bool)
    absorbing = []
    for side, kind in sides.items():
        segs = to_p[mesh.edges[side]]
        if kind == "free":
            dirichlet[segs.ravel()] = True
        elif kind == "absorbing":
            absorbing.append(segs)
    p_free = np.flatnonzero(~dirichlet)
    p_map = asm.reduced_numbering(npn, p_free)
    geo = asm.p1_gradients(p_points, wtri)
    pattern = asm.Pattern(wtri, npn, p_map)
    H = asm.p1_laplace(p_points, wtri, 1.0 / rho0, geo=geo, pattern=pattern)
    Q = asm.p1_mass(p_points, wtri, 1.0 / (rho0 * c0 ** 2), geo=geo, pattern=pattern)
    B = None
    if absorbing:
        B = asm.p1_edge_mass(p_points, np.concatenate(absorbing), 1.0 / (rho0 * c0), p_map)

    # Interface: the wetted outline's edges as fin nodes (a, b, mid) and pressure nodes (a, b).
    edges_u, nrm, wet = s.outline
    edges_p = to_p[wet]
    u_map = asm.reduced_numbering(2 * len(s.u_nodes), s.u_free)
    C = asm.interface_coupling(s.u_nodes, p_points, edges_u, edges_p, nrm, u_map, p_map)

    centroids = (p_points[wtri[:, 0]] + p_points[wtri[:, 1]] + p_points[wtri[:, 2]]) / 3.0
    fp_basis = asm.p1_grad_dot_field(p_points, wtri, field_values(centroids, case.fin.pivot), geo)

    Cn = C.tocoo()
    s.patterns["water"] = pattern
    s.patterns["link"] = sp.csr_matrix((np.ones(Cn.nnz), (Cn.row // 2, Cn.col)), shape=(s.n_u // 2, len(p_free)))
    s.p_vertices = p_vertices
    s.water = PoolWater(H, Q, B, C, fp_basis[:, p_free],
                        asm.edge_pressure_loads(p_points, edges_p, nrm, case.fin.pivot)[:, p_free], p_free, npn)


# ----------------------------------------------------------------------------- the bench loads (fin static)
#
# - f_tip: the tip force (F_x, F_y) [N per metre of span] spread evenly over the tip edge (the
#   free end faces at the tip: ply 1's, and those of the plies that run as long): the traction
#   F / h_tip on it, f_i = int_tip N_i F / h_tip ds.
# - f_moment: a tip moment M [N m per metre of span] about the span axis (counter-clockwise) as
#   the linear traction t_x = -M (y - y_c) / I over the tip edge, I = int (y - y_c)^2 ds (exact
#   by 2-point Gauss: N_i t is cubic along a P2 edge).
# - f_pressure: p [Pa] on the top face, every outline edge whose outward normal points up:
#   f_i = -int p n N_i ds (a positive p pushes the top face down).
# - f_gravity: the fin's own weight, -g int rho N_i e_y, g = 9.81 m/s^2.

def tip_edges(sys_: StripSystem) -> np.ndarray:
    """The outline edges (rows of `StripSystem.outline`) on the free end of ply 1."""
    edges, _, _ = sys_.outline
    x_tip = sys_.case.fin.root[0] + sys_.case.fin.length
    tol = 1e-6 * sys_.case.fin.length
    x = sys_.u_nodes[edges[:, :2], 0]
    return np.flatnonzero(np.all(np.abs(x - x_tip) < tol, axis=1))


def edge_loads(sys_: StripSystem, rows: np.ndarray, traction: np.ndarray) -> np.ndarray:
    """f_i = int N_i t ds over the outline edges `rows`, t (k, 2) constant on each edge:
    P2 edge weights 1/6, 1/6, 2/3 of the length on (a, b, midpoint). Interleaved (2 nn,)."""
    edges, _, _ = sys_.outline
    e = edges[rows]
    length = np.linalg.norm(sys_.u_nodes[e[:, 1]] - sys_.u_nodes[e[:, 0]], axis=1)
    f = np.zeros((len(sys_.u_nodes), 2))
    for j, w in enumerate((1 / 6, 1 / 6, 2 / 3)):
        np.add.at(f, e[:, j], (w * length)[:, None] * traction)
    return f.ravel()


def moment_loads(sys_: StripSystem, rows: np.ndarray, moment: float) -> np.ndarray:
    """t_x = -M (y - y_c) / I over the (vertical) edges `rows`, y_c their centroid: a couple M."""
    edges, _, _ = sys_.outline
    e = edges[rows]
    a, b = sys_.u_nodes[e[:, 0]], sys_.u_nodes[e[:, 1]]
    length = np.linalg.norm(b - a, axis=1)
    s, w = gauss_line(2)
    y = a[:, 1, None] + s[None] * (b - a)[:, 1, None]                  # (k, q)
    yc = np.sum(w * y * length[:, None]) / length.sum()
    inertia = np.sum(w * (y - yc) ** 2 * length[:, None])
    t = -moment * (y - yc) / inertia
    N = p2_edge_shape(s)                                               # (q, 3)
    f = np.zeros((len(sys_.u_nodes), 2))
    np.add.at(f[:, 0], e, np.einsum("q,kq,qi,k->ki", w, t, N, length))
    return f.ravel()


def load_vector(sys_: StripSystem, tip_force, pressure: float, gravity: bool, tip_moment: float = 0.0) -> np.ndarray:
    """The static load on every fin dof (interleaved, the clamped ones included)."""
    edges, normals, _ = sys_.outline
    f = np.zeros(2 * len(sys_.u_nodes))
    tip = tip_edges(sys_)
    if tip_moment:
        f += moment_loads(sys_, tip, tip_moment)
    if np.any(tip_force):
        e = edges[tip]
        height = np.linalg.norm(sys_.u_nodes[e[:, 1]] - sys_.u_nodes[e[:, 0]], axis=1).sum()
        f += edge_loads(sys_, tip, np.broadcast_to(np.asarray(tip_force, float) / height, (len(tip), 2)))
    if pressure:
        top = np.flatnonzero(normals[:, 1] > 0.5)
        f += edge_loads(sys_, top, -pressure * normals[top])
    if gravity:
        f += -G * sys_.weight_load
    return f


STATIC_UNITS = {
    "u": ("m", "on /mesh/fin_nodes, clamped root, in air"),
    "tip_displacement": ("m", "(x, y) of the tip's mid-thickness point (/mesh attrs tip_node)"),
    "tip_rotation": ("rad", "rotation of the tip section, counter-clockwise positive"),
    "root_reaction": ("N/m, N/m, N m/m", "R_x, R_y and the moment about the root's mid-point, per metre of span"),
}


def static_result(sys_: StripSystem, u: np.ndarray, r: np.ndarray, f: np.ndarray | None, loads: dict,
                  large: dict | None = None) -> StaticResult:
    """The tip's displacement, the tip section's rotation phi (fitted to its nodes as u_x = u_x0 -
    phi (y - y_c), counter-clockwise positive, the beam's slope), the root reaction (R_x, R_y
    and the moment about the root's mid-point: the clamped rows of K u - f), the load's work
    f . u and the strain energy u^T K u / 2, equal for a linear solve.

    large: the `strip.nonlinear.static_large` info of a large-deflection solve (f is then None):
    the tip section's rotation is the turn that best maps its nodes (`nonlinear.section_rotation`,
    followed along the load path: any angle, 2 pi for a full circle), the energy the total
    Lagrangian one, the work the load's along the load path (trapezoids over the load steps;
    equal to the energy for conservative loads as the steps shrink)."""
    free = sys_.u_free
    u_free = u[free]
    nodes = sys_.u_nodes
    # Root reaction: what the clamp adds to balance the element forces at its nodes.
    clamped = np.setdiff1d(np.arange(len(r)), free)
    r = r[clamped]
    cn = clamped // 2
    x0 = sys_.case.fin.root[0]
    yc = sys_.case.fin.root[1] + sys_.case.fin.height / 2
    Rx, Ry = r[clamped % 2 == 0].sum(), r[clamped % 2 == 1].sum()
    arm_x, arm_y = nodes[cn, 0] - x0, nodes[cn, 1] - yc
    Mz = float(np.sum(np.where(clamped % 2 == 1, arm_x * r, -arm_y * r)))
    # Tip section rotation: least squares of u_x = a - phi (y - y_c) over the tip edge nodes.
    edges, _, _ = sys_.outline
    tn = np.unique(edges[tip_edges(sys_)])
    U = u.reshape(-1, 2)
    y = nodes[tn, 1] - nodes[tn, 1].mean()
    if large is None:
        phi = -float(np.polyfit(y, U[tn, 0], 1)[0])
        work, energy = float(f @ u), float(0.5 * u_free @ (sys_.K @ u_free))
    else:                                                # the tip section's turn, followed along the path
        phi, work, energy = large["rotation"], large["work"], large["energy"]
    ux, uy = U[sys_.tip]
    summary = [f"{sys_.case.name}: tip deflection {uy * 1e3:.4f} mm (along x {ux * 1e3:.4g} mm), tip rotation {phi:.5g} rad",
               f"  root reaction: R_x {Rx:.4g} N/m, R_y {Ry:.4g} N/m, moment {Mz:.4g} N m/m (about the root's mid-point)"]
    if large is None:
        summary.append(f"  work of the load {work:.6g} J/m, twice the strain energy {2 * energy:.6g} J/m")
    else:
        summary += [f"  large deflection: {large['steps']} load steps, {large['iterations']} Newton iterations"
                    + (f", {large['cuts']} steps cut" if large["cuts"] else ""),
                    f"  work of the load along its path {work:.6g} J/m, strain energy {energy:.6g} J/m"]
    return StaticResult(U, U[sys_.tip].copy(), phi, np.array([Rx, Ry, Mz]), work, energy, loads, STATIC_UNITS,
                        summary=summary)
