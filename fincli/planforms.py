"""Planform families: a 3D fin's outline from a few named parameters (`fin.planform: {family: ...}`).

Every family's outline is a polygon in the plate's x-z plane (x along the stream from the root,
z across the span), symmetric about z = 0 (the +z half built and mirrored exactly, so that the
plate's mesh is mirrored too, `meshing.planform`), with its root edge on x = 0, where the foot is
clamped. s = span / 2 is the half span; curved edges are polylines of CURVE_SEGMENTS pieces a half.

- trapezoid {span, chord, tip_chord | sweep}: the leading edge on x = 0 across the span, the side
  edges along the stream, tip_chord long, and a straight trailing edge from (chord, 0) to
  (tip_chord, +-s). With the leading edge fixed, the trailing edge's sweep is fixed by the three:
  tan(sweep) = (chord - tip_chord) / s (positive when the centre reaches further back than the
  tips); `sweep` [deg] may be given instead of tip_chord, not with it.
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
"""

from __future__ import annotations

import math

import numpy as np

CURVE_SEGMENTS = 32        # the pieces of a curved edge's half

# each family's keys: (required, optional); the values are metres except `sweep` [deg]
FAMILIES = {
    "trapezoid": (("span", "chord"), ("tip_chord", "sweep")),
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
            raise PlanformError(f"{key}.{name}", f"{v[name]!r}: must be a length > 0 [m]")
        return x

    s = positive("span") / 2
    if family == "spline":
        return _mirrored(_spline(s, v["trailing_edge"], f"{key}.trailing_edge"))
    chord = positive("chord")
    if family == "trapezoid":
        if "tip_chord" in v and "sweep" in v:
            raise PlanformError(f"{key}.sweep", "give tip_chord or sweep, not both: with the leading edge on x = 0 and "
                                                "a straight trailing edge, either fixes the other "
                                                "(tan(sweep) = (chord - tip_chord) / (span / 2))")
        if "sweep" in v:
            sweep = float(v["sweep"])
            tip = chord - s * math.tan(math.radians(sweep)) if abs(sweep) < 90 else -1.0
            if not tip > 0:
                limit = math.degrees(math.atan(chord / s))
                raise PlanformError(f"{key}.sweep", f"{v['sweep']!r} deg leaves no chord at the side edges: "
                                                    f"below {limit:.4g} deg for this chord and span")
        elif "tip_chord" in v:
            tip = positive("tip_chord")
        else:
            raise PlanformError(f"{key}.tip_chord", "required for a trapezoid (or sweep): the side edges' chord [m]")
        return _mirrored([(0.0, s), (tip, s), (chord, 0.0)])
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


def half_width(outline, x: float) -> tuple[float, float]:
    """(lowest z, highest z) of the outline polygon on the line at x (its edges met there)."""
    P = np.asarray(outline, float)
    Q = np.roll(P, -1, axis=0)
    zs = []
    for (x0, z0), (x1, z1) in zip(P, Q):
        if min(x0, x1) - 1e-12 <= x <= max(x0, x1) + 1e-12:
            if abs(x1 - x0) < 1e-15:
                zs += [z0, z1]
            else:
                zs.append(z0 + (x - x0) * (z1 - z0) / (x1 - x0))
    return min(zs), max(zs)


def band(length: float, z0: float, z1: float, full: bool) -> tuple:
    """A ply across z0 < z < z1 from the root to `length` (past the tip when it is `full`
    length): one polygon, reaching MARGIN ahead of the root so that no edge of it lies on the
    blade's own."""
    x1 = length + MARGIN if full else length
    return (((-MARGIN, z0), (x1, z0), (x1, z1), (-MARGIN, z1)),)


def rails(outline, length: float, width: float, full: bool) -> tuple:
    """A ply on both side edges, `width` wide across the span, from the root to `length`: two
    polygons, the parts of the blade within `width` of its highest and of its lowest z at each x
    (their inner edges the outline's sides moved in by width, exact at the outline's corners,
    between which both are straight), each reaching MARGIN past the blade (past the tip when
    `full`) so that only the inner edge is new."""
    P = np.asarray(outline, float)
    xs = sorted({0.0, length} | {float(x) for x in P[:, 0] if 0.0 < x < length})
    lo_hi = [half_width(P, x) for x in xs]
    zlo, zhi = P[:, 1].min() - MARGIN, P[:, 1].max() + MARGIN
    x_end = length + MARGIN if full else length
    ends = ([(x_end, lo_hi[-1][1] - width)] if full else [])
    upper = [(-MARGIN, lo_hi[0][1] - width)] + [(x, h - width) for x, (_, h) in zip(xs, lo_hi)] + ends \
        + [(x_end, zhi), (-MARGIN, zhi)]
    ends = ([(x_end, lo_hi[-1][0] + width)] if full else [])
    lower = [(-MARGIN, lo_hi[0][0] + width)] + [(x, g + width) for x, (g, _) in zip(xs, lo_hi)] + ends \
        + [(x_end, zlo), (-MARGIN, zlo)]
    return tuple(tuple(map(tuple, piece)) for piece in (upper, lower[::-1]))
