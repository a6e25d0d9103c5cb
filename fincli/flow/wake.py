"""The wake a fin sheds into the stream (2D): vortex elements left at the trailing edge.

Each step sheds one element: the vorticity that left the trailing edge during the step, of
circulation Gamma_new (Kelvin: the bound and the shed circulation add up to zero), lying on
the segment from the trailing edge now to where the edge's vorticity of the step before has
gone. The elements of the near wake, those shed within NEAR_WAKE chords' travel of the stream
behind the edge, are straight vortex panels of uniform strength: the newest ends at the edge,
where the wake's vorticity joins the sheet's, and a point vortex there, half a step behind the
edge, puts a near-singular downwash on the edge that the sheet's series cannot represent (a
first version with points only was 1-5 % off Theodorsen's lift and 0.5 %-off at best, for a
position chosen to suit). With only the newest as a panel, the points a step or two behind the
edge still gave the fin's loads a step error of order below one (A-5L: 0.2 to 0.4); with a
near wake of a fifth of a chord, of order 1.3. Older elements act as point vortices at their
centres with a smoothed kernel. Elements move with the stream (`prescribed`) or with the stream and the velocity the
sheet and the wake induce at them (`free`, first-order Euler).

Panel velocity (clockwise circulation Gamma over the segment z1 -> z2 of length l, direction
e): u - i v = i (Gamma / l) / (2 pi) conj(e) log((z - z1) / (z - z2)).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .sheet import induced

NEAR_WAKE = 0.2          # the near wake of panels, in chords of the stream's travel behind the edge
CORE = 0.5               # the point vortices' smoothing radius (Krasny's delta), in steps of the stream's travel


def panel_velocity(points: np.ndarray, z1: np.ndarray, z2: np.ndarray, strengths: np.ndarray) -> np.ndarray:
    """Velocity (n, 2) at points (n, 2) of uniform clockwise vortex panels z1 -> z2 (complex,
    (m,)) of total circulations (m,)."""
    if len(z1) == 0:
        return np.zeros_like(points)
    z = points[:, 0] + 1j * points[:, 1]
    d = z2 - z1
    length = np.abs(d)
    w = (1j / (2 * np.pi)) * (strengths / length * np.conj(d / length))[None] * np.log(
        (z[:, None] - z1[None]) / (z[:, None] - z2[None]))
    w = w.sum(axis=1)
    return np.stack([w.real, -w.imag], axis=1)


@dataclass
class Wake:
    """The shed elements: ends z1 (shed end, at the trailing edge when shed) and z2, complex
    positions [m], clockwise circulations [m^2/s]; the last one is the newest."""

    delta: float                                   # the point vortices' smoothing radius [m]
    trail: complex = 0j                            # where the edge's vorticity of the last step is now
    panels: int = 1                                # the newest elements taken as panels (the near wake)
    z1: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    z2: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    strength: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def behind(cls, edge: np.ndarray, chord: float, U: float, dt: float) -> "Wake":
        """The empty wake of a fin of `chord` [m] whose trailing edge is at `edge` (2,) in a
        stream U with step dt: smoothing radius CORE steps' travel (at least 1e-3 chord), the
        near wake NEAR_WAKE chords long."""
        return cls(max(CORE * U * dt, 1e-3 * chord), trail=complex(edge[0], edge[1]),
                   panels=max(1, int(np.ceil(NEAR_WAKE * chord / (U * dt)))))

    def __len__(self) -> int:
        return len(self.strength)

    @property
    def total(self) -> float:
        return float(self.strength.sum())

    @property
    def centres(self) -> np.ndarray:
        z = 0.5 * (self.z1 + self.z2)
        return np.stack([z.real, z.imag], axis=1)

    def velocity(self, points: np.ndarray) -> np.ndarray:
        """The wake's velocity at points (n, 2): the near wake (the newest `panels` elements) as
        panels, the others as smoothed point vortices."""
        if not len(self):
            return np.zeros_like(points)
        k = min(len(self), self.panels)
        v = panel_velocity(points, self.z1[-k:], self.z2[-k:], self.strength[-k:])
        if len(self) > k:
            v += induced(points, self.centres[:-k], self.strength[:-k], self.delta)
        return v

    def shed(self, edge: complex, strength: float) -> None:
        """Add the element from the edge to `trail`, where the edge's vorticity of the step before
        has gone (the edge at the start, for the first)."""
        self.z1 = np.append(self.z1, edge)
        self.z2 = np.append(self.z2, self.trail)
        self.strength = np.append(self.strength, strength)
        self.trail = edge

    def move(self, velocity_at=None, U: float = 0.0, dt: float = 0.0) -> None:
        """Convect every element's ends and the trail by U dt along x, plus velocity_at(points) dt
        (a free wake)."""
        shift = U * dt
        p = np.concatenate([self.z1, self.z2, [self.trail]])
        if velocity_at is not None:
            v = velocity_at(np.stack([p.real, p.imag], axis=1)) * dt
            p = p + v[:, 0] + 1j * v[:, 1]
        p = p + shift
        n = len(self)
        self.z1, self.z2, self.trail = p[:n], p[n:2 * n], complex(p[-1])
