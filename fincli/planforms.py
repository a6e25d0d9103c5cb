"""Planform families: a 3D fin's outline from a few named parameters (`fin.planform: {family: ...}`).

Every family's outline is a polygon in the plate's x-z plane (x along the stream from the root,
z across the span), symmetric about z = 0 (the +z half built and mirrored exactly, so that the
plate's mesh is mirrored too, `meshing.planform`), with its root edge on x = 0, where the foot is
clamped. s = span / 2 is the half span; curved edges are polylines of CURVE_SEGMENTS pieces a half.

- trapezoid {span and two of chord, tip_chord, sweep, taper, area}: the leading edge on x = 0
  across the span, the side edges along the stream, tip_chord long, and a straight trailing edge
  from (chord, 0) to (tip_chord, +-s). With the leading edge fixed, two numbers besides the span
  fix it; each is one linear equation in (chord, tip_chord): chord; tip_chord; the trailing
  edge's sweep [deg], chord - tip_chord = s tan(sweep) (positive when the centre reaches further
  back than the tips); taper = tip_chord / chord; area = (chord + tip_chord) s.
- ellipse {span, chord}: the leading edge on x = 0, the trailing edge the half ellipse
  x = chord sqrt(1 - (z / s)^2) (an elliptic chord distribution; the tips meet the leading edge).
- delta {span, chord}: the leading edge on x = 0, the trailing edge two straight lines from
  (chord, 0) to the leading edge's ends (0, +-s): the chord falls linearly to zero at the tips.
- lunate {span, chord, tip_sweep, root}: a crescent. The root edge on x = 0 is `root` wide (default
  a third of the span); the tips are points at (chord + tip_sweep, +-s); the trailing edge is the
  concave parabola x = chord + tip_sweep (z / s)^2, and the outer edges the convex parabolas
  x = (chord + tip_sweep) ((z - r) / (s - r))^2 from the root edge's ends (0, +-r) to the tips
  (r = root / 2; they lie ahead of the trailing edge for |z| < s for any tip_sweep >= 0).
- spline {span, trailing_edge: [[z, x], ...]}: the leading edge on x = 0 across the span and the
  trailing edge through the given half-span points (z from 0 to s, increasing; x > 0, the last
  may be 0 for a pointed tip), joined by the monotone cubic (PCHIP) interpolant, which does not
  overshoot its points: the chord stays positive between them.

`outline(family, values, key)` builds it; a value out of its range is a PlanformError naming the key.
`band` and `rails` are the polygons of a ply on part of the span (`fin.layers[].span`, `rails`).
"""

from __future__ import annotations

import math

import numpy as np

CURVE_SEGMENTS = 32        # the pieces of a curved edge's half

# each family's keys: (required, optional); the values are metres except `sweep` [deg]
FAMILIES = {
    "trapezoid": (("span",), ("chord", "tip_chord", "sweep", "taper", "area")),
    "ellipse": (("span", "chord"), ()),
    "delta": (("span", "chord"), ()),
    "lunate": (("span", "chord", "tip_sweep"), ("root",)),
    "spline": (("span", "trailing_edge"), ()),
}


class PlanformError(ValueError):
    """A family's value out of its range: key (the config key) and the reason."""

    def __init__(self, key: str, reason: str):
        super().__init__(f"{key}: {reason}")
        self.key, self.reason = key, reason


def outline(family: str, v: dict, key: str = "fin.planform") -> tuple:
    """The outline ((x, z), ...) of `family` with the values v (numbers, and the spline's points
    as [[z, x], ...]); `key` the planform's config key, for the errors."""
    def positive(name):
        x = float(v[name])
        if not (x > 0 and math.isfinite(x)):
            raise PlanformError(f"{key}.{name}", f"{v[name]!r}: must be > 0 [{'m^2' if name == 'area' else 'm'}]")
        return x

    s = positive("span") / 2
    if family == "spline":
        return _mirrored(_spline(s, v["trailing_edge"], f"{key}.trailing_edge"))
    if family == "trapezoid":
        chord, tip = _trapezoid(s, v, key, positive)
        return _mirrored([(0.0, s), (tip, s), (chord, 0.0)])
    chord = positive("chord")
    if family == "ellipse":
        th = np.linspace(0.0, 0.5 * math.pi, CURVE_SEGMENTS + 1)
        half = [(0.0, s)] + [(chord * math.sin(t), s * math.cos(t)) for t in th[1:-1]] + [(chord, 0.0)]
        return _mirrored(half)
    if family == "delta":
        return _mirrored([(0.0, s), (chord, 0.0)])
    if family == "lunate":
        sweep = float(v["tip_sweep"])
        if not (sweep >= 0 and math.isfinite(sweep)):
            raise PlanformError(f"{key}.tip_sweep", f"{v['tip_sweep']!r}: how far the tips reach behind the centre's "
                                                    "trailing edge, >= 0 [m]")
        r = positive("root") / 2 if "root" in v else s / 3
        if not r < s:
            raise PlanformError(f"{key}.root", f"{v['root']!r} m: the root edge must be narrower than the span")
        u = np.linspace(0.0, 1.0, CURVE_SEGMENTS + 1)
        tip_x = chord + sweep
        outer = [(tip_x * t * t, r + (s - r) * t) for t in u]                         # (0, r) -> the tip
        trailing = [(chord + sweep * t * t, s * t) for t in u[::-1][1:]]              # the tip -> (chord, 0)
        return _mirrored([(0.0, r)] + outer[1:] + trailing)
    raise PlanformError(f"{key}.family", f"{family!r}: one of {', '.join(FAMILIES)}")


TRAPEZOID = ("chord", "tip_chord", "sweep", "taper", "area")


def _trapezoid(s: float, v: dict, key: str, positive) -> tuple[float, float]:
    """(chord, tip_chord) of a trapezoid from two of TRAPEZOID: each a linear equation
    a c + b t = r, the pair solved."""
    given = [k for k in TRAPEZOID if k in v]
    if len(given) != 2:
        name = given[2] if len(given) > 2 else ("tip_chord" if "chord" in given else "chord")
        raise PlanformError(f"{key}.{name}", "a trapezoid takes the span and two of chord, tip_chord, sweep, "
                                             f"taper and area (given: {', '.join(given) or 'none'})")
    rows = []
    for k in given:
        if k == "sweep":
            a = float(v[k])
            if not abs(a) < 90:
                raise PlanformError(f"{key}.sweep", f"{v[k]!r}: a sweep [deg] between -90 and 90")
            rows.append((1.0, -1.0, s * math.tan(math.radians(a))))
        elif k == "taper":
            lam = float(v[k])
            if not (lam >= 0 and math.isfinite(lam)):
                raise PlanformError(f"{key}.taper", f"{v[k]!r}: tip_chord / chord, > 0")
            rows.append((-lam, 1.0, 0.0))
        else:
            x = positive(k)
            rows.append({"chord": (1.0, 0.0, x), "tip_chord": (0.0, 1.0, x), "area": (s, s, x)}[k])
    (a1, b1, r1), (a2, b2, r2) = rows
    det = a1 * b2 - a2 * b1
    if abs(det) < 1e-12:
        raise PlanformError(f"{key}.{given[1]}", f"{given[0]} and {given[1]} do not fix a trapezoid together")
    chord, tip = (r1 * b2 - r2 * b1) / det, (a1 * r2 - a2 * r1) / det
    if not (chord > 0 and tip > 0):
        raise PlanformError(f"{key}.{given[1]}", f"{given[0]} {v[given[0]]!r} and {given[1]} {v[given[1]]!r} give "
                                                 f"a chord of {chord:.4g} m and a tip chord of {tip:.4g} m: both "
                                                 "must be > 0")
    return chord, tip


def _spline(s: float, points, key: str) -> list:
    from scipy.interpolate import PchipInterpolator

    try:
        P = np.array(points, dtype=float)
    except (TypeError, ValueError):
        raise PlanformError(key, "a list of [z, x] points along the half span [m]") from None
    if P.ndim != 2 or P.shape[1] != 2 or len(P) < 2 or not np.all(np.isfinite(P)):
        raise PlanformError(key, "a list of at least two [z, x] points along the half span [m]")
    z, x = P[:, 0], P[:, 1]
    if z[0] != 0.0 or not np.all(np.diff(z) > 0) or abs(z[-1] - s) > 1e-9 * s:
        raise PlanformError(key, f"the points' z must rise from 0 (the centre line) to the half span, {s:g} m")
    if not (np.all(x[:-1] > 0) and x[-1] >= 0):
        raise PlanformError(key, "the chords x must be > 0 (the last may be 0, a pointed tip)")
    zz = np.linspace(0.0, s, 2 * CURVE_SEGMENTS + 1)
    xx = PchipInterpolator(z, x)(zz)
    half = [(0.0, s)] + ([(float(xx[-1]), s)] if xx[-1] > 0 else [])
    return half + [(float(a), float(b)) for a, b in zip(xx[::-1][1:], zz[::-1][1:])]


def _mirrored(half: list) -> tuple:
    """The polygon from its +z half: (0, z0) on the root edge, ..., (x, 0) on the centre line last;
    the -z half is its exact mirror image (the centre-line point once)."""
    first = [(0.0, -half[0][1])] if half[0][1] > 0 else []
    mirror = [(x, -z) for x, z in half[::-1][1:]]
    pts = first + [(float(x), float(z)) for x, z in half] + mirror
    if pts[-1] == pts[0]:
        pts = pts[:-1]
    return tuple(pts)


# -- plies that cover part of the span (`fin.layers[].span`, `fin.layers[].rails`)

MARGIN = 1.0               # [m] how far a piece reaches past the blade where it meets its outline


def band(length: float, z0: float, z1: float, full: bool) -> tuple:
    """A ply across z0 < z < z1 from the root to `length` (past the tip when it is `full`
    length): one polygon, reaching MARGIN ahead of the root so that no edge of it lies on the
    blade's own."""
    x1 = length + MARGIN if full else length
    return (((-MARGIN, z0), (x1, z0), (x1, z1), (-MARGIN, z1)),)


def rails(outline, length: float, width: float, full: bool) -> tuple:
    """A ply on both side edges, `width` wide across the span, from the root to `length`: the
    parts of the blade within `width` of its highest (and of its lowest) z at each x, where that
    edge is a side: any edge but one facing downstream (its outward normal within 45 deg of +x,
    a trailing edge). Their inner edges are the outline's sides moved in by width, exact at the
    outline's corners, between which both are straight; each polygon reaches MARGIN past the
    blade (ahead of the root, past the tip when `full`) so that only its inner edge and the cut
    where a side meets a trailing edge are new. The lower pieces are the upper's images."""
    P = np.asarray(outline, float)
    xs = sorted({0.0, length} | {float(x) for x in P[:, 0] if 0.0 < x < length})
    zlo, zhi = P[:, 1].min() - MARGIN, P[:, 1].max() + MARGIN
    pieces = []
    for upper in (True, False):
        side = [_side(P, 0.5 * (a + b), upper) for a, b in zip(xs, xs[1:])]
        k = 0
        while k < len(side):                      # each run of side-facing intervals: one piece
            if not side[k]:
                k += 1
                continue
            j = k
            while j + 1 < len(side) and side[j + 1]:
                j += 1
            a, b = xs[k], xs[j + 1]
            edge = [(x, _edge_z(P, x, upper, a, b)) for x in xs[k:j + 2]]
            inner = [(x, z - width if upper else z + width) for x, z in edge]
            start = [(-MARGIN, inner[0][1])] if a == 0.0 else []
            reach = full and b == xs[-1]
            end = [(b + MARGIN, inner[-1][1])] if reach else []
            far = zhi if upper else zlo
            piece = start + inner + end + [((b + MARGIN) if reach else b, far), (-MARGIN if a == 0.0 else a, far)]
            pieces.append(tuple(piece))
            k = j + 1
    return tuple(pieces)


def _edge_z(P: np.ndarray, x: float, upper: bool, a: float, b: float) -> float:
    """z of the outline's highest (lowest) edge at x, taken on the interval [a, b] it bounds (at a
    corner, the edge on the interval's side)."""
    eps = 1e-9 * (b - a)
    xm = x - eps if x - eps > a else x + eps                      # inside an interval next to x
    e = _chain_edge(P, xm, upper)
    (x0, z0), (x1, z1) = e
    return z0 + (x - x0) * (z1 - z0) / (x1 - x0)


def _chain_edge(P: np.ndarray, x: float, upper: bool):
    """The outline's edge with the highest (lowest) z at x (inside an interval between corners)."""
    best, out = None, None
    for (x0, z0), (x1, z1) in zip(P, np.roll(P, -1, axis=0)):
        if min(x0, x1) < x < max(x0, x1):
            z = z0 + (x - x0) * (z1 - z0) / (x1 - x0)
            if best is None or (z > best if upper else z < best):
                best, out = z, ((x0, z0), (x1, z1))
    return out


def _side(P: np.ndarray, x: float, upper: bool) -> bool:
    """Is the outline's highest (lowest) edge at x a side, not a trailing edge (outward normal
    within 45 deg of +x)?"""
    (x0, z0), (x1, z1) = _chain_edge(P, x, upper)
    nx, nz = z0 - z1, x1 - x0                                    # a normal; turned to point away from the blade
    if (nz < 0) == upper:
        nx, nz = -nx, -nz
    return not nx >= abs(nz)
