"""The Swimming section: the swims ranked by efficiency, 2D beside 3D, the swim studies, the
swimmer and large deflection.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..dynamic import LARGE_DEFLECTION
from .cases import ResultCase, is_free, is_self_propelled, rank_key, swim_deflection
from .cruise import cruise_curves_part, cruise_table, study_cruise_curve
from .large import small_and_large
from .wakes import free_and_prescribed
from .swim import animation_swim, figure_swim_curves, figure_swim_map, figure_wake, study_swim_curves, study_swim_map


def _swim_ranking(group: list[ResultCase], out: Path) -> list[str]:
    """One model's cases ranked by efficiency and by net thrust, the best one's wake and GIF."""
    F, P = group[0].swim["units"]["thrust"], group[0].swim["units"]["power"]
    lines = [f"| rank | case | efficiency | net efficiency | net thrust [{F}] | thrust [{F}] | friction [{F}] | "
             f"power [{P}] | C_T | St | k | tip peak [mm] | peak incidence [deg] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    by_eta = sorted(group, key=lambda c: rank_key(c.swim["attrs"]["efficiency"]))
    for i, c in enumerate(by_eta):
        a = c.swim["attrs"]
        flag = " (beyond small displacements)" if a["tip_peak"] > LARGE_DEFLECTION * c.fin_length else ""
        lines.append(f"| {i + 1} | {c.name} | {a['efficiency']:.3f} | {a['net_efficiency']:.3f} | "
                     f"{a['net_thrust']:.3g} | {a['mean_thrust']:.3g} | {a['friction']:.3g} | {a['mean_power']:.3g} | "
                     f"{a['thrust_coefficient']:.3f} | {a['strouhal']:.3f} | {a['reduced_frequency']:.3f} | "
                     f"{1e3 * a['tip_peak']:.0f}{flag} | {a['peak_incidence']:.1f} |")
    by_net = sorted(group, key=lambda c: -c.swim["attrs"]["net_thrust"])
    best = by_eta[0]
    return lines + ["", "By net thrust: " + " > ".join(f"{c.name} ({c.swim['attrs']['net_thrust']:.3g})"
                                                     for c in by_net) + f" {F}.", "",
                    f"![wake of {best.name}]({figure_wake(best, out)})", "",
                    f"One cycle of {best.name} (GIF): ![one cycle]({animation_swim(best, out)})", ""]



def _layup(c: ResultCase) -> str:
    return c.name[:-3] if c.name.endswith("-3d") else c.name



def _side_by_side(flat: list[ResultCase], plate: list[ResultCase]) -> list[str]:
    """The layups swum as a strip and as a plate: their coefficients side by side."""
    pairs = [(c, d) for c in flat for d in plate if _layup(c) == _layup(d)]
    if not pairs:
        return []
    lines = ["The same layups as a 2D strip (per metre of span, C_T on the chord) and as the 3D plate (C_T and "
             "C_P on the planform's area; the side edges' flow and the tip vortices in it):", "",
             "| layup | efficiency 2D | efficiency 3D | C_T 2D | C_T 3D | C_P 2D | C_P 3D | St 2D | St 3D | "
             "net thrust 3D [N] | power 3D [W] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c, d in sorted(pairs, key=lambda p: _layup(p[0])):
        a, b = c.swim["attrs"], d.swim["attrs"]
        lines.append(f"| {_layup(c)} | {a['efficiency']:.3f} | {b['efficiency']:.3f} | {a['thrust_coefficient']:.3f} | "
                     f"{b['thrust_coefficient']:.3f} | {a['power_coefficient']:.3f} | {b['power_coefficient']:.3f} | "
                     f"{a['strouhal']:.3f} | {b['strouhal']:.3f} | {b['net_thrust']:.3g} | {b['mean_power']:.3g} |")
    return lines + [""]



def swimming_section(cases: list[ResultCase], studies: list[Path], out: Path) -> list[str]:
    """The layups ranked by efficiency and by net thrust (the strips and the plates apart, then
    side by side), the wakes, one cycle animated, C_T and efficiency against St from the swim
    studies of one key and the efficiency maps of those over speed and kick frequency; with
    large-deflection swims beside the linear ones, the two side by side."""
    cruise = [c for c in cases if is_self_propelled(c)]
    free = [c for c in cases if is_free(c) and c not in cruise]
    large = [c for c in cases if c.swim is not None and swim_deflection(c) == "large" and c not in cruise + free]
    sw = [c for c in cases if c.swim is not None and swim_deflection(c) == "small" and c not in cruise + free] or large
    curves = [cv for cv in (study_swim_curves(p) for p in studies) if cv]
    maps = [mp for mp in (study_swim_map(p) for p in studies) if mp]
    cruising = [cv for cv in (study_cruise_curve(p) for p in studies) if cv]
    if not sw and not curves and not maps and not cruise and not cruising and not free:
        return []
    lines = ["## Swimming", ""]
    if sw:
        a0 = sw[0].swim["attrs"]
        lines += [f"`fin swim`: the fin at {a0['speed']:g} m/s in unbounded water with the wake it sheds, the ankle's "
                  "kick of each case's `swim.kinematics` (for the seed study the paper's amplitudes and frequency "
                  "with the pitch lagging the heave by 90 deg, so that the fin follows its path), the last of the "
                  "cycles run from rest. Thrust includes the leading-edge suction; the friction is ITTC-1957 on both "
                  "faces; efficiency = mean thrust x U / mean power, net efficiency with the net thrust; C_T = mean "
                  "thrust / (rho U^2 S / 2). Ranked by efficiency (the question the paper set out to answer).", ""]
        flat = [c for c in sw if c.model != "3d"]
        plate = [c for c in sw if c.model == "3d"]
        for title, group in (("The 2D strip (a vortex sheet on the chord)", flat),
                             ("The 3D plate (a vortex lattice on the planform)", plate)):
            if group:
                lines += [f"### {title}", ""] + _swim_ranking(group, out)
        if flat and plate:
            lines += ["### 2D and 3D", ""] + _side_by_side(flat, plate)
        for title, model in (("Small and large deflection: the 2D strip", "2d"), ("Small and large deflection: the 3D plate", "3d")):
            part = small_and_large([c for c in sw if c.model == model and c not in large],
                                   [c for c in large if c.model == model], out)
            if part:
                lines += [f"### {title}", ""] + part
    part = free_and_prescribed([c for c in sw if c not in large], free, out)
    if part:
        lines += ["### The free wake", ""] + part
    for title, model in (("The swimmer: how fast each fin swims (2D)", "2d"), ("The swimmer: how fast each fin swims (3D)", "3d")):
        group = [c for c in cruise if c.model == model]
        if group:
            lines += [f"### {title}", ""] + cruise_table(group)
    if cruising:
        lines += (["### The swimmer over the kick's frequency", ""] if not cruise else []) + cruise_curves_part(cruising, out)
    if curves:
        lines += ["C_T and efficiency against the Strouhal number over a sweep of kick frequencies (the swim studies "
                  + ", ".join(f"`{cv['name']}`" for cv in curves) + "):", "",
                  f"![C_T and efficiency against St]({figure_swim_curves(curves, out)})", ""]
    for mp in maps:
        good = np.isfinite(mp["eta"])
        best = np.unravel_index(np.nanargmax(np.where(good, mp["eta"], -np.inf)), mp["eta"].shape) if good.any() else None
        where = (f" Its best: efficiency {mp['eta'][best]:.3f} at {mp['U'][best[1]]:g} m/s and {mp['f'][best[0]]:g} Hz "
                 f"(St {mp['St'][best]:.2f}, net thrust {mp['net'][best]:.3g} {mp['units']})." if best else "")
        lines += [f"The efficiency map of `{mp['name']}` over swimming speed and kick frequency (the study "
                  f"`{mp['study']}`).{where}", "", f"![efficiency map of {mp['name']}]({figure_swim_map(mp, out)})", ""]
    return lines
