"""The swimmer: each fin's cruising speed at the seed kick beside Zamparo's measurements, and the
cruise sweeps over the kick frequency read at one ankle power.
"""

from __future__ import annotations

from pathlib import Path
import math

import numpy as np

from .cases import ResultCase
from .plots import pyplot, save
from .swim import swim_designs


# The monofin swimmers measured by Zamparo et al. (2006), set beside the cruises (a comparison,
# not a fit): speed [m/s], kick frequency [Hz], Froude efficiency (mean, sd).
ZAMPARO_2006 = {"speed": 0.8, "frequency": 0.64, "froude_efficiency": (0.76, 0.05)}



def cruise_table(group: list[ResultCase]) -> list[str]:
    """The self-propelled swims ranked by their cruising speed: what each fin gives the swimmer
    (the speed, the distance a kick, the ankle's power, the cost of a metre, Froude's efficiency),
    with Zamparo's monofin swimmers below as a comparison."""
    z = ZAMPARO_2006
    a0 = group[0].swim["attrs"]
    width = f" The 2D strips' forces and power are times the fin's width {a0['fin_width']:g} m." if "fin_width" in a0 else ""
    lines = ["Each fin propelling the swimmer of its case (`swimmer`: the body's passive drag, the fin excluded) "
             "at the speed where its mean net thrust carries that drag (`fin swim --self-propelled`), with the "
             f"kick of its case.{width} Passive drag is the least a kicking body meets (its active drag is some 1.5 "
             "times it), so each speed is an upper bound and each cost a lower one.", "",
             "| rank | case | speed [m/s] | kick [Hz] | distance a kick [m] | ankle power [W] | cost [J/m] | "
             "cost [J/(kg m)] | Froude efficiency | St | tip peak [mm] | balance residual |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for i, c in enumerate(sorted(group, key=lambda c: -c.swim["attrs"]["speed"])):
        a = c.swim["attrs"]
        lines.append(f"| {i + 1} | {c.name} | {a['speed']:.3f} | {a['frequency']:.3g} | {a['distance_per_kick']:.3g} | "
                     f"{a['mean_power']:.3g} | {a['cost_of_transport']:.3g} | {a['cost_of_transport_per_kg']:.3g} | "
                     f"{a['froude_efficiency']:.3f} | {a['strouhal']:.3f} | {1e3 * a['tip_peak']:.0f} | "
                     f"{a['balance_residual']:+.1e} |")
    lines += [f"| | Zamparo et al. 2006, monofin swimmers (measured) | about {z['speed']:g} | {z['frequency']:g} | "
              f"{z['speed'] / z['frequency']:.2g} | | | | {z['froude_efficiency'][0]:.2f} +- "
              f"{z['froude_efficiency'][1]:.2f} | | | |", ""]
    return lines



KICK_FREQUENCY = "swim.kinematics.frequency"



def study_cruise_curve(study: Path) -> dict | None:
    """The cruise against the kick's frequency from a self-propelled swim study that varies it
    (the `configs/studies/*-cruise.yaml`): frequency f [Hz], speed U [m/s], the ankle's mean
    power P (the whole fin's) [W] and the cost of transport [J/m], sorted by f; or None."""
    got = swim_designs(study)
    if got is None or "speed" not in got[0].columns or KICK_FREQUENCY not in got[0].columns:
        return None
    t, cfgs, info = got
    if len(t) < 2:
        return None
    f = t[KICK_FREQUENCY].astype(float).to_numpy()
    U, cot = t["speed"].astype(float).to_numpy(), t["cost_of_transport"].astype(float).to_numpy()
    o = np.argsort(f)
    mass = (cfgs[0].get("swimmer") or {}).get("mass") if cfgs else None
    return {"name": Path(info.get("base", study.name)).stem, "study": study.name, "f": f[o], "U": U[o],
            "P": (cot * U)[o], "cot": cot[o], "mass": mass}



def at_power(cv: dict, power: float) -> dict | None:
    """A cruise curve at an ankle power [W]: the frequency, speed and cost there, interpolated
    linearly in log P between the two sweep points that bracket it (U ~ P^(1/3), f ~ P^(1/3)
    where the thrust and the power follow f^2 and f^3), or None where the curve's power does not
    rise with the frequency or does not reach the power."""
    P = cv["P"]
    if len(P) < 2 or not np.all(np.diff(P) > 0) or not P[0] <= power <= P[-1]:
        return None
    x = np.log(P)
    f, U = (float(np.exp(np.interp(np.log(power), x, np.log(cv[k])))) for k in ("f", "U"))
    return {"f": f, "U": U, "cot": power / U, "distance_per_kick": U / f}



def _round2(x: float) -> float:
    return float(f"{x:.2g}")



def power_levels(curves: list[dict], n: int = 5) -> tuple[float, list[float]]:
    """The power every curve reaches, at which the layups are ranked (the geometric middle of
    their common range, to two figures; NaN when they share none), and n iso-power levels
    across the range any of them reaches (to two figures)."""
    lo = max(float(cv["P"].min()) for cv in curves)
    hi = min(float(cv["P"].max()) for cv in curves)
    low, high = min(float(cv["P"].min()) for cv in curves), max(float(cv["P"].max()) for cv in curves)
    levels = sorted({_round2(p) for p in np.geomspace(low, high, n + 2)[1:-1]})
    if not lo < hi:
        return math.nan, levels
    mid = _round2(math.sqrt(lo * hi))
    return (mid if lo <= mid <= hi else math.sqrt(lo * hi)), levels



def figure_cruise_curves(curves: list[dict], levels: list[float], power: float, out: Path) -> str:
    """Left: the cruising speed against the kick's frequency, a line a layup, and the iso-power
    curves across the layups (each through every layup's point at that ankle power, in order of
    frequency: where the layups' lines lie close, it runs along them). Right: the
    ankle's power against the frequency, with the power the layups are ranked at."""
    plt = pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    for cv in curves:
        line, = ax.plot(cv["f"], cv["U"], "o-", ms=3.5, lw=1.2, label=cv["name"])
        bx.plot(cv["f"], cv["P"], "o-", ms=3.5, lw=1.2, color=line.get_color(), label=cv["name"])
    for p in levels:
        pts = sorted((q["f"], q["U"]) for q in (at_power(cv, p) for cv in curves) if q)
        if pts:
            x, y = np.array(pts).T
            ax.plot(x, y, "-", color="0.3", lw=0.7, marker="D", ms=3.5, mfc="k", mec="k", zorder=5)
            ax.annotate(f"{p:g} W", (x[-1], y[-1]), textcoords="offset points", xytext=(5, -4), fontsize=8)
    ax.set_xlabel("kick frequency f [Hz] (the seed kick's amplitudes and phase)")
    ax.set_ylabel("cruising speed U [m/s]")
    ax.set_title("Speed against kick frequency; black diamonds: each layup at the same ankle power", fontsize=9)
    bx.set_yscale("log")
    if math.isfinite(power):
        bx.axhline(power, color="k", lw=0.8, ls="--")
        bx.annotate(f"ranked at {power:g} W", (bx.get_xlim()[0], power), textcoords="offset points", xytext=(4, 4),
                    fontsize=8)
    bx.set_xlabel("kick frequency f [Hz]")
    bx.set_ylabel("the ankle's mean power [W] (the whole fin's)")
    bx.set_title("What each kick costs", fontsize=9)
    for a in (ax, bx):
        a.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    name = "cruise_frequency.png"
    save(fig, out / name)
    return name



def cruise_curves_part(curves: list[dict], out: Path) -> list[str]:
    """The cruise sweeps: the speed against the kick frequency with the iso-power curves, and the
    layups ranked by the speed each gives at one ankle power."""
    power, levels = power_levels(curves)
    lines = ["The same swimmer over the kick's frequency (the sweeps " + ", ".join(f"`{cv['study']}`" for cv in curves)
             + ": the seed kick's amplitudes and phase, each point a self-propelled swim):", "",
             f"![speed against kick frequency]({figure_cruise_curves(curves, levels, power, out)})", ""]
    if not math.isfinite(power):
        return lines + ["The sweeps share no range of ankle power: no ranking at one power.", ""]
    rows = sorted(((cv, at_power(cv, power)) for cv in curves), key=lambda r: -r[1]["U"] if r[1] else math.inf)
    lines += [f"By the speed at one ankle power, {power:g} W (each sweep interpolated in log P between the two "
              "frequencies that bracket it):", "",
              "| rank | case | speed [m/s] | kick [Hz] | distance a kick [m] | cost [J/m] | cost [J/(kg m)] |",
              "|---|---|---|---|---|---|---|"]
    for i, (cv, q) in enumerate(rows):
        if q is None:
            lines.append(f"| | {cv['name']} | (its sweep's power does not rise steadily through {power:g} W) | | | | |")
            continue
        per_kg = f"{q['cot'] / cv['mass']:.3g}" if cv.get("mass") else ""
        lines.append(f"| {i + 1} | {cv['name']} | {q['U']:.3f} | {q['f']:.3g} | {q['distance_per_kick']:.3g} | "
                     f"{q['cot']:.3g} | {per_kg} |")
    return lines + [""]
