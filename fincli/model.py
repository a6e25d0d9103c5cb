"""The interface between a case's model and the code that solves and writes it.

A model is a structure (the fin: the 2D strip of `system`, the 3D plate of `plate.system`) and,
in water, the pool's water coupled to it. The solvers (`modal`, `dynamic`, `reduced`,
`static`, `fit`) see the coupled system

    M u'' + K u + C p = fs(t),     Q p'' + H p - C^T u'' = fp(t),
    fs = sum_k c_k(t) fs_basis[k],  fp = sum_k c_k(t) fp_basis[k]

(c the moving frame's four load coefficients, `frame`) through a `System`, keep the series its
`Outputs` name, and write what it says a result holds; the writers and the command line ask
its `Kind` (the registry's entry, `models`) for its meshes and units. Nothing here imports a
concrete model, and no solver asks which model it serves.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np
import scipy.sparse as sp

G = 9.81                  # m/s^2, for a fin's own weight (`fin static`)


@dataclass(frozen=True)
class PoolWater:
    """The water of a pool on its pressure nodes and its coupling to the fin (docs/reference.md):
    H = int grad psi . grad psi / rho0, Q = int psi psi / (rho0 c0^2), B the absorbing sides'
    int psi psi / (rho0 c0) (None without), C (n_u, n_p) the coupling, fp_basis (4, n_p) the
    frame's loads on the water, force_rows (r, n_p) the rows of the water's load on the fin that
    are linear in p (the model's `Outputs` say which), all on the free pressure dofs p_free of
    the n_nodes pressure nodes."""

    H: sp.csr_matrix
    Q: sp.csr_matrix
    B: sp.csr_matrix | None
    C: sp.csr_matrix
    fp_basis: np.ndarray
    force_rows: np.ndarray
    p_free: np.ndarray
    n_nodes: int

    def expand(self, p: np.ndarray) -> np.ndarray:
        """Reduced pressure(s) (np,) or (np, k) -> on every pressure node (npn,) or (k, npn)."""
        p = np.asarray(p)
        if p.ndim == 1:
            full = np.zeros(self.n_nodes, dtype=p.dtype)
            full[self.p_free] = p
            return full
        full = np.zeros((p.shape[1], self.n_nodes), dtype=p.dtype)
        full[:, self.p_free] = p.T
        return full

    def with_constants(self, rho0_ratio: float, impedance_ratio: float, bulk_ratio: float) -> "PoolWater":
        """The same water with H, Q, B scaled (a fit's water density and sound speed):
        H by rho0 / rho0', Q by rho0 c0^2 / (rho0' c0'^2), B by rho0 c0 / (rho0' c0')."""
        return replace(self, H=self.H * rho0_ratio, Q=self.Q * bulk_ratio,
                       B=None if self.B is None else self.B * impedance_ratio)


@dataclass(frozen=True)
class Outputs:
    """The series a time response keeps, as the model defines them.

    names: each series, in the order of the output vector y: the rows on u, the rows on p, then
        the quadratic terms. Names the solvers know: tip_x, tip_y (the tip's displacement in the
        fin frame, along the fin and across it), R_x, R_y, R_z (the water's force on the fin),
        M_z (its moment about the ankle's axis), M_x, M_y (roll and yaw).
    rows: per field (u, then p), the rows (r_f, n_f) of the series linear in that field.
    groups: series measured against each other (same units) in the reduced model's error.
    quadratic: series p^T J^T diag(w) S_k u, {"J": (g, np), "w": (g,), "S": [(g, nu), ...]}
        (a plate's pressure jump on its deflected slope), or None.
    direct: (len(names), 4): y += direct @ c(t), what the load coefficients give without the
        state (a plate's displaced water), or None.
    units: of the histories made from these series (thrust, lift, moment, ...).
    """

    names: tuple
    rows: list
    groups: list
    units: dict
    quadratic: dict | None = None
    direct: np.ndarray | None = None

    def index(self, name: str) -> int:
        return self.names.index(name)


@dataclass
class StaticResult:
    """A clamped fin's static response (`fin static`), as its model reads it.

    u: the displacement on /mesh/fin_nodes; tip_displacement, tip_rotation, root_reaction: the
    headline numbers, in the model's axes and units; units: name -> (units, description) of
    each dataset /static holds (attributes of this result of those names); summary: what
    `fin static` prints."""

    u: np.ndarray
    tip_displacement: np.ndarray
    tip_rotation: np.ndarray | float
    root_reaction: np.ndarray
    load_work: float
    strain_energy: float
    loads: dict
    units: dict
    rotation: np.ndarray | None = None
    summary: list = field(default_factory=list)


class System:
    """What the solvers ask of a model. A concrete model (a dataclass) holds

        case           the validated case
        K, M           csr (n_u, n_u): stiffness and mass on the free displacement dofs
        fs_basis       (4, n_u): the frame's four fields as loads on the fin (and, for a plate, the
                       water its volume displaces)
        u_free         (n_u,): the free dofs in the model's numbering of every dof
        water          a PoolWater, or None in air

    and implements the methods below that raise NotImplementedError here."""

    water: PoolWater | None = None

    # -- the water, when there is one

    @property
    def has_water(self) -> bool:
        return self.water is not None

    @property
    def n_u(self) -> int:
        return len(self.u_free)

    @property
    def n_p(self) -> int:
        return 0 if self.water is None else len(self.water.p_free)

    H = property(lambda self: self._water("H"))
    Q = property(lambda self: self._water("Q"))
    B = property(lambda self: self._water("B"))
    C = property(lambda self: self._water("C"))
    fp_basis = property(lambda self: self._water("fp_basis"))
    force_rows = property(lambda self: self._water("force_rows"))
    p_free = property(lambda self: self._water("p_free"))

    def _water(self, name):
        return None if self.water is None else getattr(self.water, name)

    def expand_p(self, p: np.ndarray) -> np.ndarray:
        """Reduced pressure(s) (np,) or (np, k) -> on every pressure node (npn,) or (k, npn)."""
        return self.water.expand(p)

    # -- linear algebra

    def factor(self, name: str):
        """The factorisation of K, M, H or Q (made once and shared): an object with `solve`."""
        raise NotImplementedError

    def drop_factors(self) -> None:
        """Free the shared factorisations (the next `factor` makes them again)."""
        self._factors.clear()

    def order(self, which: str) -> np.ndarray | None:
        """A fill-reducing permutation of the "coupled" ([u; p]), "u" or "p" dofs (None: the
        factorisation's own)."""
        raise NotImplementedError

    def cached_order(self) -> np.ndarray:
        """The ordering stored beside the mesh (`runs.prepare`)."""
        raise NotImplementedError

    def set_order(self, perm: np.ndarray) -> None:
        """Use a stored ordering (`cached_order`)."""
        raise NotImplementedError

    # -- fields on the nodes

    def expand_u(self, u: np.ndarray) -> np.ndarray:
        """Reduced displacement(s) (nu,) or (nu, k) -> on /mesh/fin_nodes, (nn, d) or (k, nn, d)."""
        raise NotImplementedError

    def snapshots_u(self, Z: np.ndarray, V: np.ndarray) -> np.ndarray:
        """The displacements (k, nn, d) on every node of the states Z V^T, Z (k, m) reduced
        coordinates of the basis V (n_u, m)."""
        raise NotImplementedError

    def mode_fields(self, u: np.ndarray) -> dict:
        """Datasets a mode shape carries beside u: name -> (array, units, description)."""
        return {}

    def tip_dofs(self) -> tuple[int, int]:
        """Reduced indices of the tip's displacement along the fin and across it."""
        raise NotImplementedError

    # -- the mid-surface, where a vortex sheet lies (`fin swim`)

    def chord(self) -> tuple[float, float, float]:
        """The fin's chord line in the fin frame: (x, y) of its leading edge (the root) [m] and
        its length c [m]; the mid-surface runs from there along +x."""
        raise NotImplementedError

    def normal_rows(self, s: np.ndarray) -> tuple:
        """Rows (len(s), n_u) that give the mid-surface's normal displacement w (the fin frame's
        y) at the chord positions s [m from the leading edge], and its slope dw/dx there; a plate
        takes planform points (n, 2) (x from the root, z across) and gives dw/dz too."""
        raise NotImplementedError

    # -- what a run keeps and writes

    def outputs(self) -> Outputs:
        """The series of a time response (`Outputs`)."""
        raise NotImplementedError

    def mesh_arrays(self) -> dict:
        """What /mesh holds: name -> (array, units, description or None)."""
        raise NotImplementedError

    def mesh_attrs(self) -> dict:
        """/mesh's attributes (`model` among them, which the result readers go by)."""
        raise NotImplementedError

    def result_sizes(self) -> tuple[int, int]:
        """Roughly the bytes of /mesh and of one field on every node (a mode, a snapshot)."""
        raise NotImplementedError

    # -- the bench: `fin static`, `fin fit`

    def static_load(self, tip_force, pressure: float, gravity: bool, tip_moment: float) -> np.ndarray:
        """The static load on every dof, the supported ones included."""
        raise NotImplementedError

    def static_solve(self, f: np.ndarray, K_full=None) -> tuple[np.ndarray, np.ndarray]:
        """u on every dof of K u = f (zero on the supports) and the reactions K u - f there
        (zero elsewhere); K_full: the stiffness on every dof, when the caller has it."""
        raise NotImplementedError

    def static_result(self, u: np.ndarray, r: np.ndarray, f: np.ndarray, loads: dict) -> StaticResult:
        """The result of `static_solve`, read in the model's terms."""
        raise NotImplementedError

    def static_large(self, tip_force, pressure: float, gravity: bool, tip_moment: float, loads: dict,
                     status=None) -> StaticResult:
        """`fin static` under large displacements and rotations (`fin.deflection: large`): the
        dead tip force and weight, the pressure and tip moment following the fin."""
        raise NotImplementedError

    def set_constants(self, case) -> None:
        """K, M and the weight load again for the ply constants of `case` (same mesh and
        supports); the shared factors are dropped."""
        raise NotImplementedError

    def constant_derivatives(self, case_up, case_down, step: float):
        """(dK, dM, d weight) with respect to a constant, from the cases a step above and below
        it: central differences; None for a matrix that does not change."""
        raise NotImplementedError


@dataclass(frozen=True)
class Kind:
    """One model in the registry (`models`), by the name a case gives it (`model:`).

    recipes: part -> `meshing.Recipe` ("fin"; "pool" when the water has a mesh of its own);
    assemble(case, meshes, water): the System from the meshes of `parts(water)`;
    units: "force", "moment", "energy", "power" as its results give them (per metre of span in 2D);
    figure_mesh(mesh, path, title): draw a fin mesh (`fin mesh --plot`);
    size_keys: the `mesh.` keys that scale every element size (lengths and growth rates), which
    the mesh check divides by its factor;
    flow: the stream `fin swim` puts it in (`swim.FLOWS`: "sheet" on a chord, "lattice" on a
    planform)."""

    name: str
    recipes: dict
    assemble: Callable
    units: dict
    figure_mesh: Callable
    size_keys: tuple
    flow: str

    def parts(self, water: bool) -> tuple:
        return tuple(p for p in self.recipes if water or p == "fin")

    @property
    def per_span(self) -> bool:
        """Are its forces per metre of span (a strip), not the whole fin's?"""
        return self.units["force"].endswith("/m")
