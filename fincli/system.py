"""One case's coupled matrices, dof maps and boundary conditions (SPEC.md section 4).

    M u'' + K u + C p = f_s(t)
    Q p'' + H p - C^T u'' = f_p(t)

K = sum_i int_{ply i} eps(v)^T D_i eps(u), M = sum_i int rho_i v.u (P2 vector, plies);
H = int grad psi . grad psi / rho0, Q = int psi psi / (rho0 c0^2) (P1, water);
C = int_Gamma (N . n) psi over the wetted outline, n the fin's outward normal.
Boundary conditions: u = 0 on the clamp; p = 0 on `free` pool sides; `absorbing` sides add
the damping B = int psi psi / (rho0 c0) on the water. All matrices are returned reduced to
the free dofs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .config import Case
from .fem import assembly as asm
from .fem import ordering
from .fem.elements import p2_nodes, unique_inverse
from .geometry import Mesh
from .materials import plane_matrix


@dataclass
class System:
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
    p_free: np.ndarray = field(default=None)
    H: sp.csr_matrix = field(default=None)
    Q: sp.csr_matrix = field(default=None)
    B: sp.csr_matrix = field(default=None)          # absorbing sides' damping (or None)
    C: sp.csr_matrix = field(default=None)
    fp_basis: np.ndarray = field(default=None)      # (4, np) water loads of the same fields
    force_rows: np.ndarray = field(default=None)    # (3, np): thrust-frame R_x, R_y, M_z rows
    patterns: dict = field(default_factory=dict, repr=False)  # asm.Pattern of "fin", "water"; "link"
    _orders: dict = field(default_factory=dict, repr=False)
    _factors: dict = field(default_factory=dict, repr=False)

    @property
    def n_u(self) -> int:
        return len(self.u_free)

    @property
    def n_p(self) -> int:
        return 0 if self.p_free is None else len(self.p_free)

    @property
    def has_water(self) -> bool:
        return self.H is not None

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

    def expand_p(self, p: np.ndarray) -> np.ndarray:
        """Reduced pressure(s) (np,) or (np, k) -> per pressure node (npn,) or (k, npn)."""
        p = np.asarray(p)
        if p.ndim == 1:
            full = np.zeros(len(self.p_vertices), dtype=p.dtype)
            full[self.p_free] = p
            return full
        full = np.zeros((p.shape[1], len(self.p_vertices)), dtype=p.dtype)
        full[:, self.p_free] = p.T
        return full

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

    def drop_factors(self) -> None:
        """Free the shared factorisations (the next `factor` makes them again)."""
        self._factors.clear()

    def tip_dofs(self) -> tuple[int, int]:
        """Reduced indices of the tip's (x, y) displacement."""
        pos = np.searchsorted(self.u_free, [2 * self.tip, 2 * self.tip + 1])
        return int(pos[0]), int(pos[1])


def field_values(xy: np.ndarray, pivot) -> np.ndarray:
    """The four linear fields of the frame load at points xy (n, 2): (4, n, 2).

    F = a ex + b ey + theta'' rot + theta'^2 rad, with X = x - xO, Y = y - yO:
    ex = (1, 0), ey = (0, 1), rot = (Y, -X), rad = (X, Y)   (paper eq. 5).
    """
    X = xy[:, 0] - pivot[0]
    Y = xy[:, 1] - pivot[1]
    one, zero = np.ones_like(X), np.zeros_like(X)
    return np.stack([np.stack([one, zero], 1), np.stack([zero, one], 1),
                     np.stack([Y, -X], 1), np.stack([X, Y], 1)])


def field_loads(moments: np.ndarray, pivot) -> np.ndarray:
    """f_s = int rho F . v of the four fields of `field_values`, (4, 2 nn) interleaved, from the
    nodal moments (m0, mx, my) of `assembly.p2_moments` (exact: the fields are linear)."""
    m0, mx, my = moments
    X, Y = mx - pivot[0] * m0, my - pivot[1] * m0            # int rho N_i (x - xO), (y - yO)
    zero = np.zeros_like(m0)
    return np.stack([np.stack([m0, zero], 1), np.stack([zero, m0], 1),
                     np.stack([Y, -X], 1), np.stack([X, Y], 1)]).reshape(4, -1)


def ply_matrices(case: Case) -> tuple[np.ndarray, np.ndarray]:
    """D (N, 3, 3) and density (N,) of each ply."""
    Ds, rhos = [], []
    for p in case.fin.layers:
        m = case.materials[p.material]
        Ds.append(plane_matrix(m, p.angle, case.section))
        rhos.append(m.density)
    return np.array(Ds), np.array(rhos)


def assemble(case: Case, mesh: Mesh, water: bool = True, stiffness_factor: float = 1.0,
             clamp: bool = True) -> System:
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

    sys_ = System(case, mesh, u_nodes, tri6, ply_of, u_free, K, M, fs_basis, tip,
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


def _assemble_water(s: System) -> None:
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
    s.p_vertices, s.p_free = p_vertices, p_free
    s.H, s.Q, s.B, s.C = H, Q, B, C
    s.fp_basis = fp_basis[:, p_free]
    s.force_rows = asm.edge_pressure_loads(p_points, edges_p, nrm, case.fin.pivot)[:, p_free]
