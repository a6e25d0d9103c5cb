"""`fin swim`: the fin swimming at a speed U, kicked by the ankle (`dynamic.kinematics`), in
unbounded water with the wake it sheds (`flow.stream2d`): its periodic thrust, lift, moment and
power, and the efficiency a swimmer gets for them.

- The fin: the case's model in air (`model.System`, the frame's loads of `fin dynamic`) on a
  reduced basis: blocks of the Krylov space of K^-1 M started on K^-1 of the frame's four
  loads and of the water's loads along the chord (the pressure jump's shapes, Legendre
  polynomials in s), each vector K-orthonormal (`reduced`'s Gram-Schmidt); `swim.basis`
  blocks (default 2: one block and the one it makes already give the thrust to 1e-6).
- The water: the vortex sheet on the fin's chord, `swim.panels` Glauert terms, and the wake,
  one element shed a step (`flow.sheet`, `flow.wake`), solved with the fin in one linear
  system a step (`flow.stream2d`).
- The periodic state: from the fin and the water at rest, `swim.cycles` kicks (`auto`: until the
  means of thrust and power over the last two cycles agree within CYCLE_TOLERANCE: the
  `cycle_change`; `error_estimate` fits the start-up's decay, `cycle_error`), of
  `swim.steps_per_cycle` steps (`auto`: at least 128, and at least 16 per chord the stream
  travels); the last cycle is reported.
- Friction: the ITTC-1957 line on both faces, D = C_f rho U^2 c, C_f = 0.075 / (log10 Re - 2)^2
  with Re = U c / nu; net thrust = thrust - D.
- Efficiency eta = mean(T) U / mean(P) (Froude's, with the inviscid thrust), defined where the
  mean thrust and the mean power are both positive (NaN otherwise: `regime` says drag or
  harvesting); Strouhal St =
  f A / U, A the tip's peak-to-peak excursion across the stream over the last cycle; reduced
  frequency k = pi f c / U; C_T = mean(T) / (rho U^2 c / 2), C_P = mean(P) / (rho U^3 c / 2).
"""

from __future__ import annotations

import math
import time

import numpy as np

from threadpoolctl import threadpool_limits

from . import reduced
from .dynamic import Motion
from .flow import reference as ref
from .flow.sheet import Sheet
from .flow.stream2d import Pose, Stream, Structure
from .modal import SolverError
from .model import System

CYCLE_TOLERANCE = 1e-3     # the last two cycles' mean thrust and power agree within this
MAX_CYCLES = 40
MIN_STEPS = 128            # steps per cycle at the least ...
STEPS_PER_CHORD = 16       # ... and per chord length the stream travels
FRAMES = 24                # wake snapshots over the last cycle
GLIDE_CHORDS = 10          # a glide (kick frequency 0) runs in spells of this many chords of travel ...
GLIDE_STEPS = 160          # ... of this many steps each (STEPS_PER_CHORD), until two agree
LOAD_SHAPES = 8            # Legendre polynomials of the chord's pressure in the first block


class SwimError(SolverError):
    """A swim that cannot be computed as asked (one line, exit 1, as a solver's failure)."""


def kick(case):
    """The ankle's kick in the stream: swim.kinematics where given, else dynamic.kinematics."""
    return case.swim.kinematics or case.dynamic.kinematics


def steps_per_cycle(case, speed: float) -> int:
    """`auto`: MIN_STEPS a cycle, and STEPS_PER_CHORD for each chord the stream travels in one (a
    glide's spell of GLIDE_CHORDS chords: GLIDE_STEPS)."""
    sw = case.swim
    if sw.steps_per_cycle is not None:
        return sw.steps_per_cycle
    f = kick(case).frequency
    if f == 0:
        return GLIDE_STEPS
    c = case.fin.length
    return max(MIN_STEPS, int(math.ceil(STEPS_PER_CHORD * speed / (f * c))))


def krylov_basis(sys_: System, loads: np.ndarray, blocks: int) -> np.ndarray:
    """(n_u, m): `blocks` blocks of span{K^-1 F, (K^-1 M) K^-1 F, ...}, K-orthonormal (vectors
    that add less than reduced.DEFLATION of their length are dropped)."""
    K, M = sys_.K, sys_.M
    lu = sys_.factor("K")
    V, KV = reduced.Columns(sys_.n_u), reduced.Columns(sys_.n_u)
    X = lu.solve(loads)
    for _ in range(blocks):
        Y, KY = reduced.orthonormalise(X, V, KV, K)
        if not Y.shape[1]:
            break
        V.add(Y)
        KV.add(KY)
        X = lu.solve(M @ Y)
    return V.v.copy()


def memo(sys_: System, key: tuple, build):
    """build() once per model and key: the fin's reduced bases, which depend on the fin, the
    panels and the blocks but not on the speed or the kick, serve every swim of a model (a
    self-propelled swim's trials, a study's kicks)."""
    cache = sys_.__dict__.setdefault("_swim_memo", {})
    if key not in cache:
        cache[key] = build()
    return cache[key]


def _damping(case) -> tuple:
    d = case.dynamic
    return d.damping_mass, d.damping_stiffness


def reduced_structure(sys_: System, sheet: Sheet, blocks: int, case=None) -> tuple[Structure, np.ndarray]:
    """The fin's reduced model for the stream (Rayleigh damping of `case`'s dynamic section), and
    its basis V."""
    Wm, Wxm = sys_.normal_rows(sheet.s_m)
    Wq, Wxq = sys_.normal_rows(sheet.s_q)
    x = 2 * sheet.s_q / sheet.c - 1
    shapes = np.polynomial.legendre.legvander(x, LOAD_SHAPES - 1) * sheet.ds_q[:, None]
    V, (M, C, K, F, tip) = _reduced(sys_, np.hstack([sys_.fs_basis.T, Wq.T @ shapes]), blocks, case)
    return Structure(M, C, K, F, Wm @ V, Wxm @ V, Wq @ V, Wxq @ V, tip), V


def _reduced(sys_: System, loads: np.ndarray, blocks: int, case=None):
    """The Krylov basis V started on `loads`, and the fin's M, C (Rayleigh damping of `case`'s
    dynamic section, or None), K, frame loads F and tip rows on it."""
    V = krylov_basis(sys_, loads, blocks)
    d = (case or sys_.case).dynamic
    Mr, Kr = V.T @ (sys_.M @ V), V.T @ (sys_.K @ V)
    Cr = d.rayleigh(Mr, Kr)
    ix, iy = sys_.tip_dofs()
    return V, (0.5 * (Mr + Mr.T), Cr, 0.5 * (Kr + Kr.T), V.T @ sys_.fs_basis.T, V[[ix, iy]])


def panels(case) -> int:
    return case.swim.panels or 16


class SheetFlow:
    """The 2D strip's stream: the vortex sheet on its chord (`flow.stream2d`)."""

    series = ("thrust", "lift", "moment", "power", "suction", "incidence")

    def __init__(self, sys_: System, case, U: float, dt: float, motion: Motion, blocks: int, status=None):
        sw = case.swim
        self.c = case.fin.length
        self.area = self.c                                   # per metre of span
        self.sheet = Sheet.of(self.c, panels(case))
        self.structure, self.V = memo(sys_, ("sheet", self.sheet.n_terms, blocks, _damping(case)),
                                      lambda: reduced_structure(sys_, self.sheet, blocks, case))
        x_le, y_le, _ = sys_.chord()
        self.stream = Stream(self.structure, self.sheet, Pose(motion, np.asarray(case.fin.pivot, float)),
                             np.array([x_le, y_le]), U, case.water_density, dt, sw.wake == "free",
                             sw.leading_edge_suction)
        self.tip_xi = np.array([x_le + self.c, y_le])
        self.describe = f"sheet of {self.sheet.n_terms} terms"
        self.panels = self.sheet.n_terms
        self.resolution = {"panels": self.panels}
        self.aspect_ratio = math.inf                                   # a strip of infinite span

    def frame(self) -> dict:
        return _frame(self.stream, self.sheet, self.structure)

    @staticmethod
    def trefftz(o: dict) -> tuple[float, float]:
        """A strip's far field after the step `o`: its lift, and no induced drag but the sheet's
        near-field round-off."""
        return float(o["lift"]), -float(o["thrust"])

    def through(self) -> bool:
        return _through(self.stream, self.sheet)

    def check(self, last: int) -> dict:
        """The linear reduced fin checks nothing more here (its basis converges: `swim.basis`)."""
        return {}


class LatticeFlow:
    """The plate's stream: a vortex lattice on its planform (`flow.stream3d`)."""

    series = ("thrust", "lift", "moment", "power", "suction", "incidence", "side_force", "roll_moment", "yaw_moment")

    def __init__(self, sys_: System, case, U: float, dt: float, motion: Motion, blocks: int, status=None):
        from .flow import stream3d
        from .flow.lattice import Lattice
        from .flow.stream3d import Stream3D

        sw = case.swim
        outline = np.asarray(case.fin.planform.outline, float)
        self.c = case.fin.planform.length
        span = float(np.ptp(outline[:, 1]))
        nc, ns = lattice_rings(case)
        self.lattice = Lattice.of(outline, nc, ns)
        self.area = case.fin.planform.area                  # the friction's and coefficients' area
        self.structure, self.V = memo(sys_, ("lattice", nc, ns, blocks, _damping(case)),
                                      lambda: lattice_structure(sys_, self.lattice, blocks, case))
        x_r, y_p, _ = sys_.chord()
        root = outline[np.abs(outline[:, 0]) < 1e-12, 1]
        pivot = np.array([case.fin.pivot[0], case.fin.pivot[1], 0.5 * (root.min() + root.max())])
        rows = int(math.ceil(sw.wake_length * self.c / (U * dt)))
        self.stream = Stream3D(self.structure, self.lattice, motion, pivot, np.array([x_r, y_p, 0.0]),
                               U, case.water_density, dt, sw.wake == "free", sw.leading_edge_suction, rows,
                               stream3d.MERGE_AFTER)
        self.tip_xi = np.array([x_r + self.c, y_p])
        self.describe = f"lattice of {nc} x {ns} rings, the wake kept for {sw.wake_length:g} chords"
        self.panels = nc                   # swim.panels' meaning: the rings along the chord
        self.resolution = {"panels": nc, "spanwise_rings": ns, "rings": nc * ns}
        self.aspect_ratio = span ** 2 / case.fin.planform.area
        mid = 0.5 * (root.min() + root.max())
        self.line = np.column_stack([np.linspace(0.0, self.c, 33), np.full(33, mid)])
        self.outline = np.vstack([outline, outline[:1]])
        self.W_line = sys_.normal_rows(self.line)[0] @ self.V

    def trefftz(self, o: dict) -> tuple[float, float]:
        """The plate's lift and induced drag in the Trefftz plane after the last step (`Stream3D.trefftz`)."""
        return self.stream.trefftz()

    def frame(self) -> dict:
        """The plate's mid-span line (deflected), its outline (rigid) and the wake's rings."""
        from .flow.lattice import corner_mean

        s = self.stream
        t = s.n * s.dt
        _, R, _, _ = s.frame(t)
        line = s.world(s.fin_points(self.line), t) + (self.W_line @ s.q[-1])[:, None] * R[:, 1][None]
        return {"time": t, "fin": line, "outline": s.world(s.fin_points(self.outline), t),
                "wake": corner_mean(s.wake_pts).reshape(-1, 3), "strength": s.wake_G.ravel()}

    def through(self) -> bool:
        """Does a wake ring's centre (not the ten newest rows') come within 2 % of a chord of the
        plate's plane inside its planform?"""
        from .flow.lattice import corner_mean
        from .meshing.planform import inside

        s = self.stream
        P = s.wake_pts[10:]
        if len(P) < 2:
            return False
        t = s.n * s.dt
        O, R, _, _ = s.frame(t)
        xi = (corner_mean(P).reshape(-1, 3) - O) @ R + s.pivot   # the rings' centres back in the fin frame
        near = np.abs(xi[:, 1] - s.origin[1]) < 0.02 * self.c
        if not near.any():
            return False
        return bool(inside(np.column_stack([xi[near, 0] - s.origin[0], xi[near, 2]]), self.outline).any())

    def check(self, last: int) -> dict:
        return {}


class CurvedSheetFlow:
    """The 2D strip's stream under large deflection: the sheet on the deformed mid-line and the
    fin's nonlinear reduced model (`flow.curved`, `hyperreduced`)."""

    series = SheetFlow.series
    trefftz = staticmethod(SheetFlow.trefftz)

    def __init__(self, sys_: System, case, U: float, dt: float, motion: Motion, blocks: int, status=None):
        from .flow.curved import CurvedStream, large_structure

        sw = case.swim
        self.sys_, self.case = sys_, case
        self.c = case.fin.length
        self.area = self.c
        self.sheet = Sheet.of(self.c, panels(case))
        Wq = sys_.normal_rows(self.sheet.s_q)[0]
        x = 2 * self.sheet.s_q / self.sheet.c - 1
        shapes = np.polynomial.legendre.legvander(x, LOAD_SHAPES - 1) * self.sheet.ds_q[:, None]
        self.rom, self.rom_info = memo(sys_, ("large sheet", self.sheet.n_terms, blocks), lambda: _large_rom(
            sys_, krylov_basis(sys_, np.hstack([sys_.fs_basis.T, Wq.T @ shapes]), blocks), self.c, status))
        self.structure = large_structure(sys_, self.sheet, self.rom, case)
        self.V = self.rom.V
        x_le, y_le, _ = sys_.chord()
        self.stream = CurvedStream(self.structure, self.sheet, Pose(motion, np.asarray(case.fin.pivot, float)),
                                   np.array([x_le, y_le]), U, case.water_density, dt, sw.wake == "free",
                                   sw.leading_edge_suction)
        self.tip_xi = np.array([x_le + self.c, y_le])
        self.describe = (f"sheet of {self.sheet.n_terms} terms on the deformed fin, large deflection "
                         f"({self.rom_info['linear']} + {self.rom_info['derivatives']} vectors, the force on "
                         f"{self.rom_info['sample']} elements)")
        self.panels = self.sheet.n_terms
        self.resolution = {"panels": self.panels}
        self.aspect_ratio = math.inf                                   # a strip of infinite span
        self.states = []

    def frame(self) -> dict:
        """The deformed mid-line and the wake; the state is kept for the reduced model's check."""
        s = self.stream
        t = s.n * s.dt
        self.states.append((t, s.q[-1].copy(), s.qd[-1].copy(), s.qd[-2].copy() if len(s.qd) > 1 else s.qd[-1].copy(),
                            s.dp.copy()))
        return {"time": t, "fin": s.midline(s.q[-1], t), "wake": s.wake.centres.copy(),
                "strength": s.wake.strength.copy()}

    def through(self) -> bool:
        """Does an element of the wake (not the ten newest) come within 2 % of a chord of the deformed fin?"""
        s = self.stream
        w = s.wake
        if len(w) <= 10:
            return False
        P = s.midline(s.q[-1], s.n * s.dt)
        z = w.centres[:-10]
        r = 0.02 * self.c
        z = z[np.all((z >= P.min(axis=0) - r) & (z <= P.max(axis=0) + r), axis=1)]     # near the fin's box only
        if not len(z):
            return False
        d = np.min(np.linalg.norm(z[:, None, :] - P[None, :, :], axis=2), axis=1)
        return bool(d.min() < r)

    def check(self, last: int) -> dict:
        """The reduced fin against the full plies at the last cycle's largest bend
        (`hyperreduced.check`)."""
        return {"structure": "reduced", **_check_large(self, last)}


class DeformedLatticeFlow(LatticeFlow):
    """The plate's stream under large deflection: the lattice on the deformed plate and the plate's
    nonlinear reduced model (`flow.curved3d`, `hyperreduced`)."""

    def __init__(self, sys_: System, case, U: float, dt: float, motion: Motion, blocks: int, status=None):
        from .flow import stream3d
        from .flow.curved3d import DeformedStream3D, large_structure3d
        from .flow.lattice import Lattice

        sw = case.swim
        outline = np.asarray(case.fin.planform.outline, float)
        self.sys_, self.case = sys_, case
        self.c = case.fin.planform.length
        span = float(np.ptp(outline[:, 1]))
        nc, ns = lattice_rings(case)
        self.lattice = Lattice.of(outline, nc, ns)
        self.area = case.fin.planform.area
        self.rom, self.rom_info = memo(sys_, ("large lattice", nc, ns, blocks), lambda: _large_rom(
            sys_, lattice_basis(sys_, self.lattice, blocks), self.c, status))
        self.condensed = sw.structure == "condensed"
        if self.condensed:
            from .flow.condensed3d import CondensedStream3D, CondensedStructure3D

            self.structure, Stream = CondensedStructure3D(sys_, self.lattice, self.rom.V, case), CondensedStream3D
            model = (f"the in-plane displacements and rotations at full order, the deflection on "
                     f"{self.structure.shapes} shapes")
        else:
            self.structure, Stream = large_structure3d(sys_, self.lattice, self.rom, case), DeformedStream3D
            model = (f"{self.rom_info['linear']} + {self.rom_info['derivatives']} vectors, the force on "
                     f"{self.rom_info['sample']} elements")
        x_r, y_p, _ = sys_.chord()
        root = outline[np.abs(outline[:, 0]) < 1e-12, 1]
        pivot = np.array([case.fin.pivot[0], case.fin.pivot[1], 0.5 * (root.min() + root.max())])
        rows = int(math.ceil(sw.wake_length * self.c / (U * dt)))
        self.stream = Stream(self.structure, self.lattice, motion, pivot, np.array([x_r, y_p, 0.0]), U,
                             case.water_density, dt, sw.wake == "free", sw.leading_edge_suction, rows,
                             stream3d.MERGE_AFTER)
        self.tip_xi = np.array([x_r + self.c, y_p])
        self.describe = (f"lattice of {nc} x {ns} rings on the deformed plate, the wake kept for {sw.wake_length:g} "
                         f"chords, large deflection ({model})")
        self.panels = nc                   # swim.panels' meaning: the rings along the chord
        self.resolution = {"panels": nc, "spanwise_rings": ns, "rings": nc * ns}
        self.aspect_ratio = span ** 2 / case.fin.planform.area
        mid = 0.5 * (root.min() + root.max())
        self.line = np.column_stack([np.linspace(0.0, self.c, 33), np.full(33, mid)])
        self.outline = np.vstack([outline, outline[:1]])
        on = (lambda r: r.toarray()) if self.condensed else (lambda r: r @ self.rom.V)       # the state's rows
        self.line_rows = np.stack([on(r) for r in sys_.surface_rows(self.line)])
        self.outline_rows = np.stack([on(r) for r in sys_.surface_rows(self.outline)])
        self.states = []

    def frame(self) -> dict:
        """The plate's deformed mid-span line and outline, the wake's rings; the state kept."""
        from .flow.lattice import corner_mean

        s = self.stream
        t = s.n * s.dt
        q = s.q[-1]
        self.states.append((t, q.copy(), s.qd[-1].copy(), s.qd[-2].copy() if len(s.qd) > 1 else s.qd[-1].copy(),
                            s.forces))
        line = s.world(s.fin_points(self.line) + (self.line_rows @ q).T, t)
        outline = s.world(s.fin_points(self.outline) + (self.outline_rows @ q).T, t)
        return {"time": t, "fin": line, "outline": outline, "wake": corner_mean(s.wake_pts).reshape(-1, 3),
                "strength": s.wake_G.ravel()}

    def through(self) -> bool:
        return False

    def check(self, last: int) -> dict:
        """The reduced plate against the full one at the last cycle's largest bend
        (`hyperreduced.check`); the condensed plate has its stretch at full order and no check."""
        if self.condensed:
            return {"structure": "condensed", "structure_shapes": self.structure.shapes,
                    "structure_refreshes": self.stream.refreshes}
        return {"structure": "reduced", **_check_large(self, last)}


def _falls_back(case, fl, attrs: dict) -> bool:
    """`swim.structure: auto` on a plate whose reduced model's check is above
    `hyperreduced.ERROR_WARNING`: the swim is run again with the condensed plate."""
    from .hyperreduced import ERROR_WARNING

    return (case.swim.structure == "auto" and isinstance(fl, DeformedLatticeFlow) and not fl.condensed
            and attrs["structure_error_estimate"] > ERROR_WARNING)


def _large_rom(sys_: System, V1: np.ndarray, length: float, status=None):
    """The fin's nonlinear reduced model on the linear basis V1 (`hyperreduced.build`): (rom, info)."""
    from . import hyperreduced

    ix, iy = sys_.tip_dofs()
    tip = np.zeros((2, sys_.n_u))
    tip[0, ix] = tip[1, iy] = 1.0
    return hyperreduced.build(sys_.large(), V1, sys_.K, sys_.M, sys_.factor("K").solve, tip, length, status=status)


def _check_large(flow, last: int) -> dict:
    """The large-deflection flows' check of their reduced fin at the last cycle's largest tip."""
    from . import hyperreduced

    frames = flow.states[-last:]
    st = flow.structure
    q = max(frames, key=lambda f: float(np.abs(st.tip @ f[1]).max()))[1]
    ix, iy = flow.sys_.tip_dofs()
    return hyperreduced.check(flow.sys_, flow.rom, q, (ix, iy))


def lattice_loads(sys_: System, lattice, Wc=None) -> np.ndarray:
    """The Krylov basis's start for the lattice: the frame's loads and smooth pressure shapes over
    the rings (Legendre products in x and z) on the plate's w rows at the centroids Wc."""
    if Wc is None:
        Wc = sys_.normal_rows(lattice.centroid.reshape(-1, 2))[0]
    cen = lattice.centroid.reshape(-1, 2)
    x = 2 * (cen[:, 0] - cen[:, 0].min()) / max(np.ptp(cen[:, 0]), 1e-12) - 1
    z = 2 * (cen[:, 1] - cen[:, 1].min()) / max(np.ptp(cen[:, 1]), 1e-12) - 1
    Px, Pz = np.polynomial.legendre.legvander(x, 3), np.polynomial.legendre.legvander(z, 3)
    shapes = (Px[:, :, None] * Pz[:, None, :]).reshape(len(x), -1) * lattice.area.ravel()[:, None]
    return np.hstack([sys_.fs_basis.T, Wc.T @ shapes])


def lattice_basis(sys_: System, lattice, blocks: int) -> np.ndarray:
    """The plate's Krylov basis for the lattice (`lattice_structure`'s)."""
    return krylov_basis(sys_, lattice_loads(sys_, lattice), blocks)


FLOWS = {"sheet": SheetFlow, "lattice": LatticeFlow}
LARGE_FLOWS = {"sheet": CurvedSheetFlow, "lattice": DeformedLatticeFlow}
DIVERGED = 1.0             # a run stops once the tip deflects by more than this many fin lengths
CHORD_PANELS = 16          # the lattice's rings along the chord by default ...
SPAN_RINGS = 4.0           # ... and across the span as many, or more where the span exceeds this many chords ...
SPAN_MIN = 16              # ... and never fewer than this many


def lattice_rings(case) -> tuple[int, int]:
    """The lattice's rings (along the chord, across the span) of a plate's swim: `swim.panels` or
    CHORD_PANELS along the chord c (the planform's length); across the span b as many (at least
    SPAN_MIN), times b / (SPAN_RINGS c) where that is more than 1, rounded up to an even count (a
    ring edge on the centre line). The lift and thrust converge at order 1.5 to 1.9 along the
    chord; across the span they change little once the rings are no wider than SPAN_RINGS of their
    lengths (bench/RESULTS.md: at 16 rings along the chord a rigid rectangle of aspect ratio 4 is
    0.6 % from the limit in lift, AR 8 0.5 %, and 64 rings across the span in place of 16 move AR
    4's lift by 7e-5). A flexible plate needs the floor: a plate of AR 4 at 6 rings along the
    chord swims 11 % more efficiently with 6 rings across than with 12, 16 or 48, which agree
    to 1.7 % (six rings' loads are too coarse a pattern to bend the plate right)."""
    outline = np.asarray(case.fin.planform.outline, float)
    nc = case.swim.panels or CHORD_PANELS
    return nc, spanwise_rings(nc, float(np.ptp(outline[:, 1])), case.fin.planform.length)


def spanwise_rings(nc: int, span: float, chord: float) -> int:
    """The rings across the span b of `lattice_rings` at nc along the chord c."""
    return 2 * int(math.ceil(0.5 * max(nc, SPAN_MIN) * max(1.0, span / (SPAN_RINGS * chord)) - 1e-9))


def flow_of(case):
    """The stream adapter of the case's model (and its deflection)."""
    from . import models

    kind = models.of(case).flow
    if case.fin.deflection == "large":
        if kind not in LARGE_FLOWS:
            from .config import ConfigError

            raise ConfigError(case.source, "fin.deflection", "large is not yet available in fin swim for this model")
        return LARGE_FLOWS[kind]
    return FLOWS[kind]


def lattice_structure(sys_: System, lattice, blocks: int, case=None):
    """The plate's reduced model for the lattice: Krylov blocks started on the frame's loads and
    on smooth pressure shapes over the panels (Legendre products in x and z)."""
    from .flow.stream3d import Structure3D

    Wk, Wxk, Wzk = sys_.normal_rows(lattice.collocation.reshape(-1, 2))
    Wc, Wxc, Wzc = sys_.normal_rows(lattice.centroid.reshape(-1, 2))
    Ws, _, _ = sys_.normal_rows(lattice.segment_points)
    V, (M, C, K, F, tip) = _reduced(sys_, lattice_loads(sys_, lattice, Wc), blocks, case)
    return Structure3D(M, C, K, F, Wk @ V, Wxk @ V, Wzk @ V, Wc @ V, Wxc @ V, Wzc @ V, Ws @ V, tip), V


def run(sys_: System, speed: float | None = None, cycles: int | None = None, steps: int | None = None,
        progress=None, status=None, case=None) -> tuple[dict, dict, dict]:
    """The swim of the case of `sys_` (its model in air), or of `case` (another kick, speed or
    water for the same fin), in the stream of its model (`Kind.flow`: "sheet" for a strip,
    "lattice" for a plate). Returns (out, attributes, timings): out holds the histories of
    every step, the slice of the last cycle, the wake at FRAMES moments of it and the tip's
    path across the stream; the attributes are what /swim keeps."""
    say = status or (lambda m: None)
    case = case or sys_.case
    sw = case.swim
    kin = kick(case)
    U = sw.speed if speed is None else speed
    f = kin.frequency
    glide = f == 0
    # a glide: the fin held at the kick's pitch amplitude in the stream, from rest, in spells of
    # GLIDE_CHORDS chords of travel (a spell is the cycle of a kick) until two spells agree
    if glide and kin.heave_amplitude != 0:
        raise SwimError("a glide (swim.kinematics.frequency: 0) holds the fin at the pitch amplitude: "
                        "swim.kinematics.heave_amplitude must be 0")
    spc = steps or steps_per_cycle(case, U)
    fixed_cycles = cycles or sw.cycles
    rho = case.water_density
    tm = {}
    t0 = time.perf_counter()
    dt = GLIDE_CHORDS * case.fin.length / (U * spc) if glide else 1.0 / (f * spc)
    if glide:
        from .flow.stream3d import Held                   # (the lattice's module: numba, only when used)

        motion = Held(math.radians(kin.pitch_amplitude))
    else:
        motion = Motion.of(kin)
    fl = flow_of(case)(sys_, case, U, dt, motion, sw.basis, status=say)
    c, stream, st = fl.c, fl.stream, fl.structure
    tm["basis"] = time.perf_counter() - t0
    condensed = getattr(fl, "condensed", False)
    say(f"{'condensed plate' if condensed else f'reduced fin: {st.size} vectors'}; {fl.describe}; {spc} steps a cycle")
    keys = ("time",) + fl.series + ("frame_on_elastic", "water_on_elastic")
    rows, tips, means, through, spells = [], [], [], False, []
    shots = set(np.linspace(0, spc, FRAMES, endpoint=False).round().astype(int))
    # a glide's spells agree in lift and drag; a kick's cycles in thrust and power
    i_thrust, i_power = keys.index("thrust"), keys.index("lift" if glide else "power")
    t1 = time.perf_counter()
    cycle = 0
    # one BLAS thread: the lattice's compiled sums take both cores, and a BLAS thread left
    # spinning after a step's dense solve halved them
    with threadpool_limits(1, user_api="blas"):
        while True:
            cycle += 1
            cyc, frames = [], []
            for i in range(spc):
                o = stream.step()
                cyc.append([o[k] for k in keys])
                tips.append(o["tip"])
                reach = float(np.max(np.abs(o["tip"])))
                if not reach <= DIVERGED * c:
                    raise SwimError(f"the swim diverged in cycle {cycle} at t = {o['time']:.3g} s: the tip deflected by "
                                    f"{reach:.3g} m, more than the fin's length (a kick far beyond this "
                                    f"{'' if case.fin.deflection == 'large' else 'linear '}model's range, or the fin meeting its own wake); a gentler kick, a higher speed or more "
                                    "swim.steps_per_cycle")
                if i in shots:
                    frames.append(fl.frame())
                through = through or fl.through()
            arr = np.array(cyc)
            if not np.all(np.isfinite(arr)):
                raise SwimError(f"the swim blew up in cycle {cycle} (non-finite forces); try more swim.steps_per_cycle")
            rows += cyc
            if glide:
                spells.append((o["time"], float(o["lift"]), *fl.trefftz(o)))
            T_, P_ = arr[:, i_thrust].mean(), arr[:, i_power].mean()
            # a glide's (thrust + lift, lift): its drag, a small fraction of the lift, on the lift's scale
            means.append((T_ + P_, P_) if glide else (T_, P_))
            change = _change(means[-2], means[-1]) if cycle > 1 else math.inf
            if progress is not None:
                progress(cycle, fixed_cycles, change)
            if (cycle >= fixed_cycles) if fixed_cycles is not None else (change < CYCLE_TOLERANCE or cycle >= MAX_CYCLES):
                break
    tm["stepping"] = time.perf_counter() - t1
    tm["per_step"] = tm["stepping"] / len(rows)
    H = np.array(rows)
    tips = np.array(tips)
    hist = dict(zip(keys, H.T))
    hist["tip_displacement"] = tips
    hist["pitch"], hist["heave"] = motion.theta(hist["time"]), motion.heave(hist["time"])
    # the last cycle
    sel = slice(len(rows) - spc, len(rows))
    S = fl.area
    Cf = ref.ittc_friction(U, c, case.water_viscosity) if sw.friction == "ittc-1957" else 0.0
    D = Cf * rho * U ** 2 * S
    hist["friction"] = np.full(len(rows), D)
    T, P = hist["thrust"][sel].mean(), hist["power"][sel].mean()
    te = _tip_path(motion, np.asarray(case.fin.pivot, float), fl.tip_xi, hist, tips)
    A = float(np.ptp(te[sel]))
    q = 0.5 * rho * U ** 2 * S
    attrs = {
        "speed": U, "cycles": cycle, "steps_per_cycle": spc, "time_step": dt, **fl.resolution,
        "stream": fl.describe,
        "basis_size": st.shapes if condensed else st.size, "wake": sw.wake, "leading_edge_suction": sw.leading_edge_suction,
        "friction_model": sw.friction, "reference_area": S, "reference_length": c,
        "mean_thrust": T, "mean_suction": hist["suction"][sel].mean(), "friction": D, "net_thrust": T - D,
        "mean_power": P, "mean_lift": hist["lift"][sel].mean(), "mean_moment": hist["moment"][sel].mean(),
        "lift_rms": float(np.sqrt(np.mean(hist["lift"][sel] ** 2))),
        "moment_rms": float(np.sqrt(np.mean(hist["moment"][sel] ** 2))),
        "efficiency": propulsive_efficiency(T, P, U),
        "net_efficiency": propulsive_efficiency(T - D, P, U),
        "regime": regime(T, P),
        "thrust_coefficient": T / q, "power_coefficient": P / (q * U), "friction_coefficient": Cf,
        "strouhal": f * A / U, "reduced_frequency": math.pi * f * c / U, "tip_excursion": A,
        "tip_peak": float(np.abs(tips[sel, 1]).max()), "wake_through_fin": through,
        "peak_incidence": float(np.degrees(np.abs(hist["incidence"][sel]).max())),
        # The fin's elastic energy over a periodic cycle comes back: the work of the frame's loads
        # and the water's on the elastic motion cancel, to the scheme's error, relative to the power.
        "elastic_power_frame": hist["frame_on_elastic"][sel].mean(),
        "elastic_power_water": hist["water_on_elastic"][sel].mean(),
        "energy_residual": abs(hist["frame_on_elastic"][sel].mean() + hist["water_on_elastic"][sel].mean())
        / abs(P) if P else math.nan,
        "cycle_change": _change(means[-2], means[-1]) if len(means) > 1 else math.nan,
        "error_estimate": cycle_error(means),
    }
    for extra in ("side_force", "roll_moment", "yaw_moment"):
        if extra in hist:
            attrs[f"{extra}_peak"] = float(np.abs(hist[extra][sel]).max())
    attrs["deflection"] = case.fin.deflection
    if glide:
        attrs.update(glide_attributes(spells, q, fl.aspect_ratio, kin.pitch_amplitude))
        attrs["regime"] = "glide"
    t2 = time.perf_counter()
    attrs.update(fl.check(len(frames)))
    if case.fin.deflection == "large":
        its = np.asarray(stream.iterations[-spc:])
        attrs.update({"newton_iterations": float(its.mean()), "newton_iterations_max": int(its.max())})
        tm["check"] = time.perf_counter() - t2
        if _falls_back(case, fl, attrs):
            from .config import with_values
            from .hyperreduced import ERROR_WARNING

            say(f"the reduced plate's check: its tip {100 * attrs['structure_error_estimate']:.2g} % of its peak from the "
                f"full plate's, above {100 * ERROR_WARNING:g} %: swimming again with the condensed plate "
                f"(swim.structure: condensed)")
            out, again, tm2 = run(sys_, speed, cycles, steps, progress, status,
                                  with_values(case, {"swim.structure": "condensed"}))
            again["reduced_structure_error_estimate"] = attrs["structure_error_estimate"]
            tm2["reduced swim"] = sum(v for k, v in tm.items() if k != "per_step")
            return out, again, tm2
    out = {"histories": hist, "last_cycle": sel, "frames": frames, "trailing_edge_y": te, "series": fl.series}
    return out, attrs, tm


def glide_attributes(spells: list, q_area: float, aspect: float, pitch: float) -> dict:
    """A glide's /swim attributes from the ends of its spells (time, lift, the Trefftz plane's lift
    and drag): the lift (the forces on the fin) and the induced drag (a plate's in the Trefftz
    plane, `Stream3D.trefftz`; a strip has none, and its near-field drag is the sheet's
    round-off) on the dynamic pressure times the reference area, and the span efficiency
    C_L^2 / (pi AR C_Di) of a plate with the Trefftz plane's lift, at most 1 (NaN for a strip, of
    infinite span). The starting vortex, left a distance d = U t behind, takes c / (2 d) of the
    lift (Wagner's tail, 1.3 % after 40 chords): each value is the last two spells' ends
    extrapolated as v(t) = v_inf + a / t, and `glide_extrapolation` says by how much that moved
    the lift."""
    if len(spells) > 1:
        (t1, *v1), (t2, *v2) = spells[-2], spells[-1]
        lift, far_lift, drag = ((t2 * b - t1 * a) / (t2 - t1) for a, b in zip(v1, v2))
        moved = abs(lift / v2[0] - 1)
    else:
        (_, lift, far_lift, drag), moved = spells[-1], math.nan
    CL, CD = lift / q_area, drag / q_area
    e = (far_lift / q_area) ** 2 / (math.pi * aspect * CD) if math.isfinite(aspect) and CD > 0 else math.nan
    return {"glide": True, "glide_pitch": pitch, "lift_coefficient": CL, "induced_drag_coefficient": CD,
            "span_efficiency": e, "aspect_ratio": aspect, "glide_extrapolation": moved}


def propulsive_efficiency(thrust: float, power: float, speed: float) -> float:
    """Froude's efficiency T U / P, defined only where the fin makes thrust (T > 0) for a power the
    ankle gives (P > 0); NaN elsewhere: a fin that makes drag, or one the water drives (energy
    harvesting), has no propulsive efficiency, and the ratio of two negatives is no efficiency."""
    return thrust * speed / power if thrust > 0 and power > 0 else math.nan


def regime(thrust: float, power: float) -> str:
    """`propulsion` (T > 0, P > 0), `drag` (the fin makes drag for the power it takes: T <= 0 < P)
    or `harvesting` (the water does work on the ankle: P <= 0)."""
    return "harvesting" if power <= 0 else ("propulsion" if thrust > 0 else "drag")


def regime_line(attrs: dict, units: dict) -> str | None:
    """One line that names a swim's regime when it is not propulsion, with its mean thrust and
    power (None for propulsion)."""
    T, P = attrs["mean_thrust"], attrs.get("mean_power_per_metre", attrs["mean_power"])
    F, W = units["force"], units["power"]
    if attrs["regime"] == "drag":
        return (f"the fin makes drag: mean thrust {T:.4g} {F} for a mean power of {P:.4g} {W}; it has no "
                "propulsive efficiency (NaN)")
    if attrs["regime"] == "glide":
        return None
    if attrs["regime"] == "harvesting":
        return (f"the water drives the ankle: mean power {P:.4g} {W} (the fin takes energy from the stream), mean "
                f"thrust {T:.4g} {F}; it has no propulsive efficiency (NaN)")
    return None


def cycle_error(means: list) -> float:
    """The last cycle's error in mean thrust and power against the periodic state, from the start-up's
    decay: each series' cycle means fitted by m_n = m_inf + A n^-q through the last three (the
    transient from rest dies off algebraically, about as n^-1.6 on A-5L), the error |A n^-q| /
    |m_n|, the larger of the two. With fewer than three cycles, or means that do not decay monotonically, the change
    between the last two. The change alone understated the error about threefold (A-5L, 6 cycles:
    6.0e-4 against 1.7e-3 from 24 cycles; this estimate 1.5e-3; within a factor 1.6 from 4 to 11
    cycles)."""
    if len(means) < 2:
        return math.nan
    if len(means) < 3:
        return _change(means[-2], means[-1])
    n = len(means)
    out = []
    for k in range(2):
        a, b, c = (m[k] for m in means[-3:])
        scale = max(abs(c), 1e-12)
        r = (c - b) / (b - a) if b != a else 0.0
        err = abs(c - b)
        if 0.0 < r < 1.0:
            g = lambda q: (n ** -q - (n - 1) ** -q) / ((n - 1) ** -q - (n - 2) ** -q) - r  # noqa: E731
            if g(1e-3) * g(50.0) < 0:
                from scipy.optimize import brentq

                q = brentq(g, 1e-3, 50.0)
                err = abs((c - b) / (n ** -q - (n - 1) ** -q) * n ** -q)
        out.append(err / scale)
    return max(max(out), _change(means[-2], means[-1]))


def step_error(coarse: dict, base: dict, fine: dict, speed: float) -> dict:
    """The step error of a swim (`base`) by Richardson's extrapolation over runs at half and at
    twice its steps a cycle (`richardson`): the attributes steps_order_*, steps_error_*,
    steps_check_* and steps_order_observed."""
    return richardson(coarse, base, fine, speed, "steps")


def richardson(coarse: dict, base: dict, fine: dict, speed: float, what: str) -> dict:
    """The error of a swim (`base`) in one resolution (`what`: "steps" a cycle, or the water's
    "panels") by Richardson's extrapolation over runs at half and at twice it: for thrust and
    power the observed order p = log2(d1 / d2) of the changes d1 (half -> base) and d2 (base ->
    twice), the converged value m = fine + d2 / (2^p - 1) and the base's relative error m / base
    - 1; the efficiency's from the converged thrust and power. Where the changes do not shrink by
    more than 1.25 a doubling, or change sign, no order is observed: the order is NaN and the
    error the change d2 scaled as for first order (2 d2), flagged `<what>_order_observed` False.
    Returns the attributes <what>_order_*, <what>_error_* and <what>_check_* (the change at
    twice)."""
    out, limit, observed = {}, {}, True
    for key in ("thrust", "power"):
        k = f"mean_{key}"
        d1, d2 = base[k] - coarse[k], fine[k] - base[k]
        r = d1 / d2 if d2 != 0 else math.inf
        if d1 == 0 or d2 == 0:
            p, m = math.inf, fine[k]
        elif r > 1.25:
            p = math.log2(r)
            m = fine[k] + d2 / (r - 1)
        else:
            p, m, observed = math.nan, fine[k] + d2, False
        limit[key] = m
        out[f"{what}_order_{key}"] = p
        out[f"{what}_error_{key}"] = m / base[k] - 1
        out[f"{what}_check_{key}"] = fine[k] / base[k] - 1
    eff = propulsive_efficiency(limit["thrust"], limit["power"], speed)
    out[f"{what}_error_efficiency"] = eff / base["efficiency"] - 1
    out[f"{what}_check_efficiency"] = fine["efficiency"] / base["efficiency"] - 1
    out[f"{what}_order_observed"] = observed
    return out


def panel_count(case) -> int:
    """The water's resolution a swim runs at, `swim.panels` or its default: the sheet's Glauert
    terms (2D), the lattice's chordwise rings (3D, twice as many per chord across the span)."""
    from . import models

    return panels(case) if models.of(case).flow == "sheet" else (case.swim.panels or CHORD_PANELS)


def _change(a, b) -> float:
    """The larger relative change of mean thrust and of mean power from cycle a to cycle b (the
    thrust's measured against the power's scale, P / U, where it is near zero)."""
    (Ta, Pa), (Tb, Pb) = a, b
    return max(abs(Tb - Ta) / max(abs(Tb), 1e-12), abs(Pb - Pa) / max(abs(Pb), 1e-12))


def _through(stream: Stream, sheet: Sheet) -> bool:
    """Does an element of the wake (not the ten newest) come within 2 % of a chord of the fin?"""
    w = stream.wake
    if len(w) <= 10:
        return False
    t = stream.n * stream.dt
    le, te = stream.points(np.array([0.0, sheet.c]), t)
    z = w.centres[:-10]
    d = te - le
    s = np.clip(((z - le) @ d) / (d @ d), 0.0, 1.0)
    dist = np.linalg.norm(z - (le[None] + s[:, None] * d[None]), axis=1)
    return bool(dist.min() < 0.02 * sheet.c)


def _frame(stream: Stream, sheet: Sheet, st: Structure) -> dict:
    """The fin's mid-line (rigid and deflected) and the wake at this step, for pictures."""
    t = stream.n * stream.dt
    s = np.linspace(0.0, sheet.c, 33)
    X = stream.points(s, t)
    _, tau, nrm, _, _ = stream.frame(t)
    w = np.interp(s, sheet.s_q, st.W_q @ stream.q[-1])
    w[0] = 0.0
    return {"time": t, "fin": X + w[:, None] * nrm[None], "wake": stream.wake.centres.copy(),
            "strength": stream.wake.strength.copy()}


def _tip_path(motion, pivot: np.ndarray, tip_xi: np.ndarray, hist: dict, tips: np.ndarray) -> np.ndarray:
    """The tip's position across the stream (inertial y) at every step: the rigid tip point
    tip_xi of the fin frame plus the elastic tip displacement (along the fin, across it)."""
    t = hist["time"]
    th, h = motion.theta(t), motion.heave(t)
    xi = tip_xi - pivot
    y_rigid = pivot[1] + h + xi[0] * np.sin(th) + xi[1] * np.cos(th)
    return y_rigid + tips[:, 1] * np.cos(th) + tips[:, 0] * np.sin(th)


def release(sys_: System, speed: float, periods: int = 6, steps_per_period: int = 200, guess: float = 1.0,
            blocks: int = 3) -> tuple[float, float]:
    """The fin's first wet mode in a stream, by a free vibration: held by the ankle (no kick),
    released from its deflection under a tip load at `speed`, its tip followed for `periods`
    periods of a first guess `guess` [Hz]. Returns (frequency [Hz] from the upward zero crossings
    after the first, damping ratio from the decay of the tip's RMS from the first period to the
    last)."""
    case = sys_.case
    dt = 1.0 / (guess * steps_per_period)
    still = Motion(0.0, 0.0, 0.0, 2 * np.pi * guess)
    fl = flow_of(case)(sys_, case, speed, dt, still, blocks)
    st, stream = fl.structure, fl.stream
    q0 = np.linalg.solve(st.K, st.tip[1])
    stream.q, stream.qd = [q0 / (st.tip[1] @ q0)], [np.zeros_like(q0)]
    n = steps_per_period * periods
    y = np.array([stream.step()["tip"][1] for _ in range(n)])
    t = dt * np.arange(1, n + 1)
    up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    tz = t[up] - y[up] * dt / (y[up + 1] - y[up])
    f = 1.0 / np.mean(np.diff(tz[1:]))
    first, last = y[:steps_per_period].std(), y[-steps_per_period:].std()
    zeta = np.log(first / last) / (2 * np.pi * f * (t[-1] - t[steps_per_period]))
    return float(f), float(zeta)
