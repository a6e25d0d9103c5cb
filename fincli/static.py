"""fin static: the fin clamped at its root, in air, under the loads of a bench test.

    K u = f,    f = f_tip + f_pressure + f_gravity      (u = 0 on the clamped root edge)

- f_tip: the tip force (F_x, F_y) [N per metre of span] spread evenly over the tip edge (the
  free end faces at the tip: ply 1's, and those of the plies that run as long): the traction
  F / h_tip on it, f_i = int_tip N_i F / h_tip ds.
- f_pressure: p [Pa] on the top face, every outline edge whose outward normal points up:
  f_i = -int p n N_i ds (a positive p pushes the top face down).
- f_gravity: the fin's own weight, -g int rho N_i e_y, g = 9.81 m/s^2.
- f_moment: a tip moment M [N m per metre of span] about the span axis (counter-clockwise) as
  the linear traction t_x = -M (y - y_c) / I over the tip edge, I = int (y - y_c)^2 ds (exact
  by 2-point Gauss: N_i t is cubic along a P2 edge).

Kept: u on every fin node; the tip's displacement (the mid-thickness point of the tip edge,
`System.tip`); the tip rotation phi, the rotation of the tip section fitted to its nodes as
u_x = u_x0 - phi (y - y_c) (counter-clockwise positive, the beam's slope); the root reaction
(R_x, R_y and the moment about the root's mid-point), the clamped rows of K u - f; the work
of the load f . u and the strain energy u^T K u / 2, equal for a linear solve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fem.ordering import LU
from .system import System

G = 9.81                          # m/s^2


@dataclass
class StaticResult:
    u: np.ndarray                 # (nn, 2) on the fin nodes [m]
    tip_displacement: np.ndarray  # (2,) [m]
    tip_rotation: float           # [rad], counter-clockwise
    root_reaction: np.ndarray     # (3,): R_x, R_y [N/m], moment about the root's mid-point [N m/m]
    load_work: float              # f . u [J/m]
    strain_energy: float          # u^T K u / 2 [J/m]
    loads: dict                   # the case's static section
    units: dict | None = None     # units and descriptions of the 3D model's datasets (None: 2D)
    rotation: np.ndarray | None = None   # 3D: (nn, 2) rotations about x and z [rad]


def tip_edges(sys_: System) -> np.ndarray:
    """The outline edges (rows of `System.outline`) on the free end of ply 1."""
    edges, _, _ = sys_.outline
    x_tip = sys_.case.fin.root[0] + sys_.case.fin.length
    tol = 1e-6 * sys_.case.fin.length
    x = sys_.u_nodes[edges[:, :2], 0]
    return np.flatnonzero(np.all(np.abs(x - x_tip) < tol, axis=1))


def edge_loads(sys_: System, rows: np.ndarray, traction: np.ndarray) -> np.ndarray:
    """f_i = int N_i t ds over the outline edges `rows`, t (k, 2) constant on each edge:
    P2 edge weights 1/6, 1/6, 2/3 of the length on (a, b, midpoint). Interleaved (2 nn,)."""
    edges, _, _ = sys_.outline
    e = edges[rows]
    length = np.linalg.norm(sys_.u_nodes[e[:, 1]] - sys_.u_nodes[e[:, 0]], axis=1)
    f = np.zeros((len(sys_.u_nodes), 2))
    for j, w in enumerate((1 / 6, 1 / 6, 2 / 3)):
        np.add.at(f, e[:, j], (w * length)[:, None] * traction)
    return f.ravel()


def moment_loads(sys_: System, rows: np.ndarray, moment: float) -> np.ndarray:
    """t_x = -M (y - y_c) / I over the (vertical) edges `rows`, y_c their centroid: a couple M."""
    from .fem.elements import gauss_line, p2_edge_shape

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


def load_vector(sys_: System, tip_force, pressure: float, gravity: bool, tip_moment: float = 0.0) -> np.ndarray:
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


def solve(sys_: System, full_K, tip_force=(0.0, -10.0), pressure: float = 0.0, gravity: bool = False,
          tip_moment: float = 0.0) -> StaticResult:
    """The static response. sys_: the clamped fin (`assemble(..., water=False)`); full_K: the
    stiffness on every dof, clamped ones included (`assemble(..., clamp=False).K`), for the
    root reaction."""
    f = load_vector(sys_, tip_force, pressure, gravity, tip_moment)
    free = sys_.u_free
    u_free = LU(sys_.K).solve(f[free])
    u = np.zeros_like(f)
    u[free] = u_free
    nodes = sys_.u_nodes
    # Root reaction: what the clamp adds to balance the element forces at its nodes.
    clamped = np.setdiff1d(np.arange(len(f)), free)
    r = (full_K @ u - f)[clamped]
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
    phi = -float(np.polyfit(y, U[tn, 0], 1)[0])
    return StaticResult(U, U[sys_.tip].copy(), phi, np.array([Rx, Ry, Mz]), float(f @ u),
                        float(0.5 * u_free @ (sys_.K @ u_free)),
                        {"tip_force": list(map(float, tip_force)), "tip_moment": float(tip_moment),
                         "pressure": float(pressure), "gravity": bool(gravity)})
