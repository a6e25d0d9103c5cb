"""A vortex lattice on a planform (3D) and the Biot-Savart law of straight vortex segments.

The planform (x from the root, z across) is cut into n_span strips at spanwise stations z_j
(cosine-spaced: finer towards the side edges, where the load falls to zero), each strip from
the planform's upstream boundary x_le(z) to its downstream boundary x_te(z) (where a line of
constant z enters and leaves the polygon). So the leading edge is every upstream-facing edge of
the outline (the root, and the side edges where the blade widens), and the trailing edge every
downstream-facing one (the tip and the cut corners), from which the wake is shed.

Ring vortices (Katz & Plotkin 12.3), placed along each strip's chord as in Lan's quasi-vortex
lattice (Lan 1974, "A quasi-vortex-lattice method in thin wing theory", J. Aircraft 11) but with
the trailing edge's ring built in: the rings' spanwise lines at s_k = (1 - cos((2k - 1) pi /
(2n + 1))) / 2, k = 1..n, and at the trailing edge, ring k's no-flux point at s = (1 - cos(2k pi
/ (2n + 1))) / 2 (the zeros of the third- and fourth-kind Chebyshev polynomials: the quadrature
of thin-wing theory's chordwise integral with the Kutta condition in it, the last no-flux point
short of the trailing edge). It gives a flat plate's steady lift exactly and its added mass and
leading-edge suction to a fraction of a per cent with a handful of rings (the classic
quarter-chord lattice is exact in steady lift only, its added mass (1 + 1/n) times too large).
Across the span the same: the
no-flux points at the "semicircle" station z = z_m - (b / 2) cos(pi (j + 1/2) / n_span), where
the Kutta-Joukowski forces of the spanwise segments are taken too (`span_fraction`). A ring's
segments run (i, j+1) -> (i, j) -> (i+1, j) -> (i+1, j+1) -> (i, j+1) over the ring-corner grid
(i chordwise from the leading edge, j spanwise): a positive circulation induces a downwash
(-y) inside it and gives lift (+y) in a stream along +x. The panels of the plate's loads are
the rings themselves (the strip of each before its first line carries none).

Biot-Savart for a segment A -> B of circulation G at P (r1 = P - A, r2 = P - B, r0 = B - A):
v = G / (4 pi) (r1 x r2) / (|r1 x r2|^2 + (eps |r0|)^2) r0 . (r1 / |r1| - r2 / |r2|): a core
of radius eps [m] keeps it finite near the segment's line (its own points get no velocity);
`Lattice.core` is CORE of the smallest ring's chord or span; compiled with numba, vectorised over
the segments and on every core (`python bench/swim3d.py`: 1.5 ns a pair, some 260 times numpy's
vectorised form).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

CORE = 1e-2          # the segments' core radius, of the smallest ring's chord or span


def chord_at(outline, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x_le, x_te) of a polygon ((x, z), ...) at stations z: where the line of constant z
    enters and leaves it."""
    P = np.asarray(outline, float)
    Q = np.roll(P, -1, axis=0)
    z = np.asarray(z, float)
    lo, hi = np.full(len(z), np.inf), np.full(len(z), -np.inf)
    for (x0, z0), (x1, z1) in zip(P, Q):
        if z1 == z0:
            on = np.abs(z - z0) < 1e-12
            lo[on] = np.minimum(lo[on], min(x0, x1))
            hi[on] = np.maximum(hi[on], max(x0, x1))
            continue
        t = (z - z0) / (z1 - z0)
        hit = (t >= -1e-12) & (t <= 1 + 1e-12)
        x = x0 + np.clip(t, 0, 1) * (x1 - x0)
        lo[hit] = np.minimum(lo[hit], x[hit])
        hi[hit] = np.maximum(hi[hit], x[hit])
    return lo, hi


@dataclass
class Lattice:
    """Rings on a planform: the grid (n_chord + 1, n_span + 1, 2) of their corners, the leading
    edge (x_le, z) at the spanwise stations, and per ring (n_chord, n_span) its no-flux point,
    its centroid, its area, its chord and span."""

    rings: np.ndarray
    leading: np.ndarray
    collocation: np.ndarray
    centroid: np.ndarray
    area: np.ndarray
    d_chord: np.ndarray
    d_span: np.ndarray
    span_fraction: np.ndarray      # (n_span,): where in its strip the no-flux points lie, 0..1 across

    @property
    def shape(self) -> tuple[int, int]:
        return self.area.shape

    @property
    def size(self) -> int:
        return self.area.size

    @property
    def line_points(self) -> np.ndarray:
        """(n_chord, n_span, 2): on each ring's leading line, the point at its strip's no-flux
        station, where that line's Kutta-Joukowski force is taken."""
        R, f = self.rings[:-1], self.span_fraction[None, :, None]
        return R[:, :-1] + f * (R[:, 1:] - R[:, :-1])

    @property
    def segment_points(self) -> np.ndarray:
        """(n_chord n_span + n_chord (n_span + 1), 2): where each bound segment's force is taken,
        in the order of `stream3d`'s segments: the spanwise lines' (`line_points`, row by row),
        then the midpoints of the streamwise sides."""
        R = self.rings
        return np.concatenate([self.line_points.reshape(-1, 2), (0.5 * (R[:-1] + R[1:])).reshape(-1, 2)])

    @property
    def core(self) -> float:
        """The vortex core's radius [m]: CORE of the smallest ring's chord or span."""
        sizes = np.concatenate([self.d_chord.ravel(), self.d_span.ravel()])
        return CORE * float(sizes[sizes > 1e-9 * sizes.max()].min())

    @property
    def planform_area(self) -> float:
        """The strips' area from leading to trailing edge [m^2] (the rings' less the first
        line's strip)."""
        x_le, x_te = self.leading[:, 0], self.rings[-1, :, 0]
        z = self.leading[:, 1]
        return float(np.sum(0.5 * ((x_te - x_le)[1:] + (x_te - x_le)[:-1]) * np.diff(z)))

    @classmethod
    def of(cls, outline, n_chord: int, n_span: int) -> "Lattice":
        P = np.asarray(outline, float)
        z0, z1 = P[:, 1].min(), P[:, 1].max()
        zs = 0.5 * (z0 + z1) - 0.5 * (z1 - z0) * np.cos(np.pi * np.arange(n_span + 1) / n_span)
        zc = 0.5 * (z0 + z1) - 0.5 * (z1 - z0) * np.cos(np.pi * (np.arange(n_span) + 0.5) / n_span)
        f = (zc - zs[:-1]) / np.diff(zs)
        x_le, x_te = chord_at(P, zs)
        k = np.arange(1, n_chord + 1)
        s_ring = np.append(0.5 * (1 - np.cos((2 * k - 1) * np.pi / (2 * n_chord + 1))), 1.0)
        s_point = 0.5 * (1 - np.cos(2 * k * np.pi / (2 * n_chord + 1)))
        along = lambda s_: np.stack([x_le[None] + s_[:, None] * (x_te - x_le)[None],  # noqa: E731
                                     np.broadcast_to(zs, (len(s_), len(zs)))], axis=-1)
        rings = along(s_ring)
        pts = along(s_point)
        colloc = pts[:, :-1] + f[None, :, None] * (pts[:, 1:] - pts[:, :-1])
        d = np.diff(rings, axis=0)
        c00, c01, c10, c11 = rings[:-1, :-1], rings[:-1, 1:], rings[1:, :-1], rings[1:, 1:]
        centroid = corner_mean(rings)
        e1, e2 = c11 - c00, c10 - c01
        area = 0.5 * np.abs(e1[..., 0] * e2[..., 1] - e1[..., 1] * e2[..., 0])
        d_chord = 0.5 * (np.linalg.norm(d[:, :-1], axis=-1) + np.linalg.norm(d[:, 1:], axis=-1))
        d_span = np.abs(np.diff(zs))[None].repeat(n_chord, axis=0)
        return cls(rings, np.column_stack([x_le, zs]), colloc, centroid, area, np.maximum(d_chord, 1e-12), d_span, f)


def corner_mean(grid: np.ndarray) -> np.ndarray:
    """The mean of each ring's four corners on a corner grid (n_rows + 1, n_cols + 1, d)."""
    return 0.25 * (grid[:-1, :-1] + grid[:-1, 1:] + grid[1:, :-1] + grid[1:, 1:])


def ring_segments(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) (n_rows, n_cols, 4, 3): the four segments of every ring of a corner grid
    (n_rows + 1, n_cols + 1, 3), in the order of the module's docstring."""
    p00, p01 = grid[:-1, :-1], grid[:-1, 1:]
    p10, p11 = grid[1:, :-1], grid[1:, 1:]
    A = np.stack([p01, p00, p10, p11], axis=2)
    B = np.stack([p00, p10, p11, p01], axis=2)
    return A, B


def velocity(P: np.ndarray, A: np.ndarray, B: np.ndarray, G: np.ndarray, core: float) -> np.ndarray:
    """Velocity (n, 3) at points P (n, 3) of segments A -> B (m, 3) of circulations G (m,), the
    core's radius `core` [m]: the direct sum over every pair."""
    A, B, G = _f(A), _f(B), np.ascontiguousarray(G, float)
    R0 = B - A
    L2 = np.einsum("mk,mk->m", R0, R0)
    keep = (G != 0.0) & (L2 > 0.0)
    out = np.zeros((len(P), 3))
    if keep.any():
        _velocity(_f(P), _f(A[keep].T), _f(R0[keep].T), core ** 2 * L2[keep], G[keep] / (4.0 * np.pi), out)
    return out


def ring_velocity(P: np.ndarray, grid: np.ndarray, core: float) -> np.ndarray:
    """(n, rows, cols, 3): the velocity at each point P (n, 3) of each ring of a corner grid
    (rows + 1, cols + 1, 3) at unit circulation (its four segments in `ring_segments`' order;
    each segment shared by two rings computed once)."""
    out = np.zeros((len(P), 3, grid.shape[0] - 1, grid.shape[1] - 1))
    if out.size:
        _rings(_f(P), *_grid_segments(grid, core), out)
    return np.moveaxis(out, 1, -1)


def column_velocity(P: np.ndarray, grid: np.ndarray, core: float, W: np.ndarray) -> np.ndarray:
    """(len(W), n, cols, 3): at each point P (n, 3), the velocity of each column of a corner
    grid's rings (rows + 1, cols + 1, 3) with ring (i, j) at circulation W[a, i], for each
    weighting a of W (na, rows): `ring_velocity` summed over the rows without the (n, rows,
    cols, 3) array."""
    out = np.zeros((len(W), len(P), 3, grid.shape[1] - 1))
    if out.size:
        _weighted_rings(_f(P), *_grid_segments(grid, core), _f(W), out)
    return np.swapaxes(out, 2, 3)


def _grid_segments(grid: np.ndarray, core: float):
    """A corner grid's segments, each once, as the kernels take them: starts and vectors (3, m),
    core terms (m,), the spanwise (i, j + 1) -> (i, j) row by row and then the streamwise (i, j)
    -> (i + 1, j) (a ring (i, j) is span (i, j) + stream (i, j) - span (i + 1, j) - stream (i,
    j + 1)); and the grid's rings (rows, cols)."""
    g = _f(grid)
    A = np.concatenate([g[:, 1:].reshape(-1, 3), g[:-1].reshape(-1, 3)])
    B = np.concatenate([g[:, :-1].reshape(-1, 3), g[1:].reshape(-1, 3)])
    R0 = B - A
    return _f(A.T), _f(R0.T), core ** 2 * np.einsum("mk,mk->m", R0, R0), g.shape[0] - 1, g.shape[1] - 1


def _f(x):
    return np.ascontiguousarray(x, dtype=float)


@numba.njit(cache=True, fastmath=True, inline="always")
def _segment(px, py, pz, A, R0, C2, j):
    """Segment j (start A[:, j], vector R0[:, j], core term C2[j] = core^2 |R0|^2) at (px, py, pz):
    r1 x r2, the module docstring's r0 . (r1 / |r1| - r2 / |r2|) and its denominator
    |r1 x r2|^2 + C2: the velocity is G / (4 pi) times the cross product times their ratio, zero
    at the segment's ends (r1 x r2 is) and nothing (0 / 0) for a segment of no length. Branch-free
    but for selects, so that a loop over j vectorises."""
    r1x, r1y, r1z = px - A[0, j], py - A[1, j], pz - A[2, j]
    r0x, r0y, r0z = R0[0, j], R0[1, j], R0[2, j]
    r2x, r2y, r2z = r1x - r0x, r1y - r0y, r1z - r0z
    cx, cy, cz = r1y * r2z - r1z * r2y, r1z * r2x - r1x * r2z, r1x * r2y - r1y * r2x
    s1 = r1x * r1x + r1y * r1y + r1z * r1z
    s2 = r2x * r2x + r2y * r2y + r2z * r2z
    i1 = 1.0 / np.sqrt(s1) if s1 > 0.0 else 0.0
    i2 = 1.0 / np.sqrt(s2) if s2 > 0.0 else 0.0
    dot = r0x * (r1x * i1 - r2x * i2) + r0y * (r1y * i1 - r2y * i2) + r0z * (r1z * i1 - r2z * i2)
    return cx, cy, cz, dot, cx * cx + cy * cy + cz * cz + C2[j]


@numba.njit(cache=True, fastmath=True, parallel=True)
def _velocity(P, A, R0, C2, G, out):
    """The direct sum, laid out for the compiler to vectorise over the segments: their starts A
    and vectors R0 (3, m), core terms C2 = core^2 |R0|^2 (m,) and G / (4 pi) (m,), every
    segment of some length."""
    for i in numba.prange(P.shape[0]):
        px, py, pz = P[i, 0], P[i, 1], P[i, 2]
        u = v = w = 0.0
        for j in range(A.shape[1]):
            cx, cy, cz, dot, c2 = _segment(px, py, pz, A, R0, C2, j)
            k = G[j] * dot / c2
            u += k * cx
            v += k * cy
            w += k * cz
        out[i, 0], out[i, 1], out[i, 2] = u, v, w


@numba.njit(cache=True, fastmath=True, inline="always")
def _unit(px, py, pz, A, R0, C2, out):
    """The unit-circulation velocities at (px, py, pz) of segments (starts A, vectors R0 (3, m),
    C2 = core^2 |R0|^2) into out (3, m); zero for a segment of no length."""
    for j in range(A.shape[1]):
        cx, cy, cz, dot, c2 = _segment(px, py, pz, A, R0, C2, j)
        k = dot / (4.0 * np.pi * c2) if c2 > 0.0 else 0.0
        out[0, j], out[1, j], out[2, j] = k * cx, k * cy, k * cz


@numba.njit(cache=True, fastmath=True, parallel=True)
def _rings(P, A, R0, C2, R, C, out):
    """Each point's unit-circulation velocities of a corner grid's segments (`_grid_segments`) as
    its rings': out (n, 3, rows, cols)."""
    ns = (R + 1) * C
    for p in numba.prange(P.shape[0]):
        u = np.empty((3, A.shape[1]))
        _unit(P[p, 0], P[p, 1], P[p, 2], A, R0, C2, u)
        for k in range(3):
            for i in range(R):
                s0, s1, s2 = i * C, ns + i * (C + 1), (i + 1) * C
                for j in range(C):
                    out[p, k, i, j] = u[k, s0 + j] + u[k, s1 + j] - u[k, s2 + j] - u[k, s1 + j + 1]


@numba.njit(cache=True, fastmath=True, parallel=True)
def _weighted_rings(P, A, R0, C2, R, C, W, out):
    """The same summed down each column with ring (i, j) at circulation W[a, i]: out (len(W), n,
    3, cols)."""
    ns = (R + 1) * C
    for p in numba.prange(P.shape[0]):
        u = np.empty((3, A.shape[1]))
        _unit(P[p, 0], P[p, 1], P[p, 2], A, R0, C2, u)
        for a in range(W.shape[0]):
            for k in range(3):
                for i in range(R):
                    w = W[a, i]
                    s0, s1, s2 = i * C, ns + i * (C + 1), (i + 1) * C
                    for j in range(C):
                        out[a, p, k, j] += w * (u[k, s0 + j] + u[k, s1 + j] - u[k, s2 + j] - u[k, s1 + j + 1])


def grid_velocity(P: np.ndarray, grid: np.ndarray, G_span: np.ndarray, G_stream: np.ndarray, core: float) -> np.ndarray:
    """Velocity (n, 3) at points P (n, 3) of a corner grid's lines (rows + 1, cols + 1, 3): the
    spanwise segments (i, j + 1) -> (i, j) at circulations G_span (rows + 1, cols) and the
    streamwise (i, j) -> (i + 1, j) at G_stream (rows, cols + 1), each with the core of
    `velocity`. The same law and sum as `velocity` of those segments, but each grid point's
    distance from a point is taken once for the up to four segments that meet there, not once
    per segment end: a quarter of the square roots (`python bench/swim3d.py`)."""
    g = _f(grid)
    out = np.zeros((len(P), 3))
    if g.shape[0] < 1 or g.shape[1] < 2 or len(P) == 0:
        return out
    ds = g[:, :-1] - g[:, 1:]                                       # spanwise vectors B - A
    dt = g[1:] - g[:-1]                                             # streamwise vectors
    c2 = core ** 2
    _grid(_f(P), _f(np.moveaxis(g, -1, 0)), _f(G_span) / (4.0 * np.pi), _f(G_stream) / (4.0 * np.pi),
          c2 * np.einsum("ijk,ijk->ij", ds, ds), c2 * np.einsum("ijk,ijk->ij", dt, dt), out)
    return out


@numba.njit(cache=True, fastmath=True, inline="always")
def _pair(ax, ay, az, ia, bx, by, bz, ib, c2):
    """One segment A -> B seen from a point, given r1 = P - A (ax, ay, az) and r2 = P - B and
    their inverse lengths ia, ib (0 at a zero length): the unit-circulation factor times r1 x r2,
    as `_segment` gives it (r0 = r1 - r2)."""
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    rx, ry, rz = ax - bx, ay - by, az - bz
    dot = rx * (ax * ia - bx * ib) + ry * (ay * ia - by * ib) + rz * (az * ia - bz * ib)
    den = cx * cx + cy * cy + cz * cz + c2
    k = dot / (den + 1e-300)
    return k * cx, k * cy, k * cz


@numba.njit(cache=True, fastmath=True, parallel=True)
def _grid(P, g, Gs, Gt, C2s, C2t, out):
    """`grid_velocity`'s sum: g (3, rows + 1, cols + 1); Gs, Gt the circulations over 4 pi;
    C2s, C2t the core terms core^2 |r0|^2 of the spanwise and streamwise segments (a segment of
    no length gives nothing)."""
    R1, C1 = g.shape[1], g.shape[2]
    for p in numba.prange(P.shape[0]):
        px, py, pz = P[p, 0], P[p, 1], P[p, 2]
        dx, dy, dz, inv = np.empty(C1), np.empty(C1), np.empty(C1), np.empty(C1)
        ex, ey, ez, jnv = np.empty(C1), np.empty(C1), np.empty(C1), np.empty(C1)
        u = v = w = 0.0
        for i in range(R1):
            for j in range(C1):
                x, y, z = px - g[0, i, j], py - g[1, i, j], pz - g[2, i, j]
                s = x * x + y * y + z * z
                dx[j], dy[j], dz[j] = x, y, z
                inv[j] = 1.0 / np.sqrt(s + 1e-300)         # (a point on the grid: r = 0, r / |r| = 0)
            gs, cs = Gs[i], C2s[i]
            for j in range(C1 - 1):                       # spanwise: (i, j + 1) -> (i, j)
                a, b, c = _pair(dx[j + 1], dy[j + 1], dz[j + 1], inv[j + 1], dx[j], dy[j], dz[j], inv[j], cs[j])
                u += gs[j] * a
                v += gs[j] * b
                w += gs[j] * c
            if i > 0:
                gt, ct = Gt[i - 1], C2t[i - 1]
                for j in range(C1):                       # streamwise: (i - 1, j) -> (i, j)
                    a, b, c = _pair(ex[j], ey[j], ez[j], jnv[j], dx[j], dy[j], dz[j], inv[j], ct[j])
                    u += gt[j] * a
                    v += gt[j] * b
                    w += gt[j] * c
            for j in range(C1):
                ex[j], ey[j], ez[j], jnv[j] = dx[j], dy[j], dz[j], inv[j]
        out[p, 0], out[p, 1], out[p, 2] = u, v, w
