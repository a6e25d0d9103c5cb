"""The swimmer a fin propels: the speed at which the fin's mean net thrust carries the body's
drag (`fin swim` with `swim.speed: self-propelled`), and the kick's frequency at which that
cruise costs the ankle a given power (`swim.power`).

- The balance: F(U) = w T_net(U) - D(U) = 0, T_net the fin's mean net thrust (friction
  included) of the periodic swim at U (`swim.run`), w = `swimmer.fin_width` for the 2D strip
  (its forces are per metre of span; 1 for the plate) and D the body's passive drag, the fin
  excluded (`config.Swimmer`). F falls with U: the kick's thrust falls as the stream gets
  faster and the drag grows as U^2. The root is bracketed from SELF_PROPELLED_START (the next
  trial where the first trial's fin force would meet the drag if it held, then steps of
  BRACKET_STEP outwards) within [LOWEST, HIGHEST] m/s, then found by Brent's method to a
  relative SPEED_TOLERANCE; each trial is a whole periodic swim, printed.
- At a power: the kick's frequency f scaled (amplitudes and phase kept) until the ankle's mean
  power of the self-propelled swim at f, P(f) = w P_strip, is the target; P grows about as f^3.
  Each frequency's cruise starts from the speed the last one found.
- Results (the `/swim` attributes of the swim at the root, beside the swim's own): `speed`,
  `frequency`, `mean_power` (the whole fin's: w times the strip's, which stays as
  `mean_power_per_metre` in 2D), `body_drag`, `fin_net_thrust`, `distance_per_kick` U / f,
  `cost_of_transport` P / U [J/m] and per kilogram of `swimmer.mass`, `froude_efficiency`
  D U / P (the useful power of the body's drag over the ankle's power: at the balance the net
  efficiency) and `balance_residual` (w T_net - D) / D, the root's honesty.
"""

from __future__ import annotations

import math

from .swim import SwimError, kick, propulsive_efficiency, run

LOWEST, HIGHEST = 0.1, 5.0       # m/s: the speeds a cruise is searched within
BRACKET_STEP = 1.6               # the bracket's growth a trial
SPEED_TOLERANCE = 1e-3           # relative, on the cruising speed
FREQUENCY_TOLERANCE = 1e-3       # relative, on the kick's frequency at a power
FREQUENCY_RANGE = (0.02, 20.0)   # Hz: the kicks searched for a power


WARM_STEP = 0.01                 # a warm-started cruise's second trial, relative to its first
BALANCE_TOLERANCE = 1e-3         # a trial whose |w T_net - D| is below this times D is the cruise


class CruiseError(SwimError):
    """No speed (or frequency) balances: one line, no result file."""


class _Balanced(Exception):
    """A trial that balances within tolerance ends the search."""

    def __init__(self, x: float):
        self.x = x


def fin_width(case) -> float:
    """The factor from the model's forces to the fin's: the 2D strip's per-metre forces times
    swimmer.fin_width, the plate's as they are."""
    return case.swimmer.fin_width if _per_span(case) else 1.0


def _per_span(case) -> bool:
    from . import models

    return models.of(case).per_span


class _Trials:
    """Swims at speeds for one kick, each run once, with their margins w T_net - D [N]."""

    def __init__(self, sys_, case, cycles, steps, say):
        self.sys_, self.case, self.cycles, self.steps, self.say = sys_, case, cycles, steps, say
        self.runs = {}
        self.w = fin_width(case)

    def margin(self, U: float) -> float:
        if U not in self.runs:
            out, a, tm = run(self.sys_, U, self.cycles, self.steps, case=self.case)
            D = self.case.swimmer.drag(U)
            m = self.w * a["net_thrust"] - D
            self.runs[U] = (out, a, tm, m, D)
            self.say(f"  trial {len(self.runs)}: {U:.4g} m/s: the fin's net thrust {self.w * a['net_thrust']:.4g} N, "
                     f"the body's drag {D:.4g} N, margin {m:+.4g} N")
            if abs(m) <= BALANCE_TOLERANCE * D:
                raise _Balanced(U)
        return self.runs[U][3]

    def best(self):
        return max(self.runs.items(), key=lambda kv: kv[1][3])


def cruise(sys_, case, cycles=None, steps=None, status=None, start: float | None = None, step: float | None = None):
    """The self-propelled swim of `case` (its kick): (out, attrs, timings, trials) of the swim at
    the speed where the fin's mean net thrust equals the body's drag. CruiseError when none
    does between LOWEST and HIGHEST m/s (or the drag table's reach)."""
    say = status or (lambda m: None)
    sm = case.swimmer
    hi_limit = min(HIGHEST, sm.top_speed)
    t = _Trials(sys_, case, cycles, steps, say)
    try:
        root = _search(t, sm, start or case.swim.speed, hi_limit, step)
    except _Balanced as b:
        root = b.x
    U = min(t.runs, key=lambda u: abs(u - root))
    out, attrs, tm, m, D = t.runs[U]
    attrs = dict(attrs)
    attrs.update(_swimmer_attrs(case, attrs, D, m))
    attrs["trials"] = len(t.runs)
    tm = dict(tm, trials=len(t.runs))
    return out, attrs, tm, len(t.runs)


def _search(t: _Trials, sm, start: float, hi_limit: float, step: float | None) -> float:
    """The cruising speed from `start`: the second trial at `step` (relative) towards the root, or
    where the first trial's fin force would meet the drag if it held (_Balanced ends it early)."""
    U0 = min(max(start, LOWEST), hi_limit)
    m0 = t.margin(U0)
    up = m0 > 0                                          # the margin falls with U: the root lies above
    if step is not None:
        U1 = U0 * (1 + step if up else 1 - step)
    else:
        force = m0 + sm.drag(U0)
        guess = math.sqrt(force / sm.drag_coefficient) if force > 0 and sm.drag_coefficient else 0.0
        U1 = guess if (guess > U0 if up else 0 < guess < U0) else U0 * (BRACKET_STEP if up else 1 / BRACKET_STEP)
    try:
        return root_of(t.margin, U0, U1, LOWEST, hi_limit, True, SPEED_TOLERANCE)
    except _Unbracketed:
        U, (_, _, _, m, _) = t.best()
        raise CruiseError(f"the fin's net thrust never reaches the body's drag between {LOWEST:g} and {hi_limit:g} "
                          f"m/s; largest margin {m:+.3g} N at {U:.3g} m/s" if m < 0 else
                          f"the fin's net thrust exceeds the body's drag up to {hi_limit:g} m/s (margin {m:+.3g} N "
                          f"at {U:.3g} m/s): the swimmer would go faster than this search reaches") from None


class _Unbracketed(Exception):
    """The root search met a bound of its range without a change of sign."""


def root_of(fun, x0: float, x1: float, lo: float, hi: float, falling: bool, rtol: float,
            overshoot: float = 1.25, widest: float = 3.0) -> float:
    """The root of a monotone fun (falling or rising) in [lo, hi] from two first trials x0, x1:
    while the two do not bracket it, a secant step from the last two, taken `overshoot` times as
    far (at most `widest` times the last x, at least BRACKET_STEP beyond where the secant fails);
    then Brent's method to rtol. _Unbracketed at a bound of [lo, hi]."""
    from scipy.optimize import brentq

    clamp = lambda x: min(max(x, lo), hi)  # noqa: E731
    x0, x1 = clamp(x0), clamp(x1)
    r0 = fun(x0)
    while True:
        if x1 == x0:
            raise _Unbracketed
        r1 = fun(x1)
        if (r1 > 0) != (r0 > 0):
            break
        ahead = (r1 > 0) == falling                    # the root lies above x1
        slope = (r1 - r0) / (x1 - x0)
        x2 = x1 - r1 / slope if slope != 0 and (slope < 0) == falling else math.nan
        if not (x2 > x1 if ahead else x2 < x1):
            x2 = x1 * (BRACKET_STEP if ahead else 1 / BRACKET_STEP)
        x2 = x1 + overshoot * (x2 - x1)
        x2 = min(x2, widest * x1) if ahead else max(x2, x1 / widest)
        x0, r0, x1 = x1, r1, clamp(x2)
    lo_, hi_ = sorted((x0, x1))
    return brentq(fun, lo_, hi_, xtol=rtol * lo_, rtol=rtol)


def _swimmer_attrs(case, a: dict, D: float, m: float) -> dict:
    w, U, f = fin_width(case), a["speed"], kick(case).frequency
    P = w * a["mean_power"]
    out = {"self_propelled": True, "frequency": f, "body_drag": D, "fin_net_thrust": m + D,
           "mean_power": P, "distance_per_kick": U / f, "cost_of_transport": P / U,
           "cost_of_transport_per_kg": P / U / case.swimmer.mass if case.swimmer.mass else math.nan,
           "froude_efficiency": propulsive_efficiency(D, P, U), "balance_residual": m / D}
    if _per_span(case):
        out.update({"fin_width": w, "mean_power_per_metre": a["mean_power"]})
    return out


def at_power(sys_, case, power: float, cycles=None, steps=None, status=None):
    """The self-propelled swim whose kick (its frequency scaled, amplitudes and phase kept)
    costs the ankle `power` [W, the whole fin's]: (out, attrs, timings, swims), the attributes
    with `target_power` and `power_residual`."""
    from scipy.optimize import brentq

    from .config import with_values

    say = status or (lambda m: None)
    f0 = kick(case).frequency
    cases, found, swims = {}, {}, [0]
    last = [(f0, case.swim.speed)]                 # the last cruise's (frequency, speed): U ~ f to start the next

    def excess(f: float) -> float:
        if f not in found:
            c = with_values(case, {"swim.kinematics.frequency": f})
            say(f"kick at {f:.4g} Hz:")
            try:
                out, a, tm, n = cruise(sys_, c, cycles, steps, status, start=last[0][1] * f / last[0][0],
                                       step=WARM_STEP)
            except CruiseError as e:
                raise CruiseError(f"at a kick of {f:.4g} Hz (searching for the ankle power {power:g} W): {e}") from None
            swims[0] += n
            last[0] = (f, a["speed"])
            found[f], cases[f] = (out, a, tm), c
            say(f"  {f:.4g} Hz: {a['speed']:.4g} m/s for an ankle power of {a['mean_power']:.4g} W")
            if abs(a["mean_power"] - power) <= BALANCE_TOLERANCE * power:
                raise _Balanced(f)
        return found[f][1]["mean_power"] - power

    try:
        root = _power_search(excess, f0, power)
    except _Balanced as b:
        root = b.x
    f = min(found, key=lambda x: abs(x - root))
    out, attrs, tm = found[f]
    attrs = dict(attrs, target_power=power, power_residual=(attrs["mean_power"] - power) / power, trials=swims[0])
    return out, attrs, dict(tm, trials=swims[0]), swims[0], cases[f]


def _power_search(excess, f0: float, power: float) -> float:
    """The frequency whose cruise costs `power`: the second trial where P ~ f^3 puts it, then
    `root_of` (the power rises with the frequency)."""
    P0 = excess(f0) + power
    f1 = f0 * (power / P0) ** (1 / 3) if P0 > 0 else f0 * BRACKET_STEP
    try:
        return root_of(excess, f0, f1, *FREQUENCY_RANGE, False, FREQUENCY_TOLERANCE)
    except _Unbracketed:
        raise CruiseError(f"no kick between {FREQUENCY_RANGE[0]:g} and {FREQUENCY_RANGE[1]:g} Hz costs the ankle "
                          f"{power:g} W self-propelled") from None
