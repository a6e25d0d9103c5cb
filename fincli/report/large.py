"""The linear structure beside large deflection: the swim tables side by side, with ranks and
how far each number moved, and one layup's shapes over a cycle.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from ..hyperreduced import ERROR_WARNING
from ..results import open_result
from .cases import ResultCase, rank_key
from .plots import pyplot, save
from .swim import swim_frames


def _ranks(group: list[ResultCase]) -> dict:
    """name -> rank by efficiency (1 the best; NaN last)."""
    return {c.name: i + 1 for i, c in enumerate(sorted(group, key=lambda c: rank_key(c.swim["attrs"]["efficiency"])))}



def moved(a: float, b: float) -> str:
    """How far b moved from a, in per cent ("-" where either is not a number or a is 0)."""
    return f"{100 * (b / a - 1):+.1f} %" if np.isfinite(a) and np.isfinite(b) and a else "-"



def _checked(attrs: dict) -> str:
    """The check's error in per cent, marked ! above the reduced fin's range; a condensed plate's
    swim (`swim.structure`) says so, with the reduced plate's check that sent it there."""
    if attrs.get("structure") == "condensed":
        was = attrs.get("reduced_structure_error_estimate")
        return "condensed" + (f" (reduced {100 * was:.2g} %)" if was is not None else "")
    err = attrs.get("structure_error_estimate", np.nan)
    return f"{100 * err:.2g} %" + (" !" if err > ERROR_WARNING else "")


def small_and_large(small: list[ResultCase], large: list[ResultCase], out: Path) -> list[str]:
    """The layups swum with the linear structure and with large deflection, side by side: the
    efficiency, net thrust, power, tip deflection and rank of each, how far each moved; one
    layup's shapes over the last cycle, the two beside each other."""
    pairs = [(c, d) for c in small for d in large if c.name == d.name and c.model == d.model]
    if not pairs:
        return []
    F, P = pairs[0][0].swim["units"]["thrust"], pairs[0][0].swim["units"]["power"]
    rs, rl = _ranks([c for c, _ in pairs]), _ranks([d for _, d in pairs])
    lines = [f"The same swims with the linear structure (`small`) and with large displacements and rotations "
             f"(`large`: the plies' total Lagrangian or the plate's exact director, the sheet or lattice on the "
             f"deformed fin; docs/large-deflection.md). Ranked by the large ones' efficiency.", "",
             f"| layup | efficiency small | large | moved | net thrust small [{F}] | large | moved | power small "
             f"[{P}] | large | moved | tip small [mm] | large [mm] | rank small | rank large | large's check |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c, d in sorted(pairs, key=lambda p: rl[p[1].name]):
        a, b = c.swim["attrs"], d.swim["attrs"]
        lines.append(f"| {c.name} | {a['efficiency']:.3f} | {b['efficiency']:.3f} | {moved(a['efficiency'], b['efficiency'])} "
                     f"| {a['net_thrust']:.3g} | {b['net_thrust']:.3g} | {moved(a['net_thrust'], b['net_thrust'])} | "
                     f"{a['mean_power']:.3g} | {b['mean_power']:.3g} | {moved(a['mean_power'], b['mean_power'])} | "
                     f"{1e3 * a['tip_peak']:.0f} | {1e3 * b['tip_peak']:.0f} | {rs[c.name]} | {rl[d.name]} | "
                     f"{_checked(b)} |")
    lines += ["", "large's check: the reduced fin's tip against the full model's under the same loads at the last "
              "cycle's largest bend. condensed: the reduced plate's check was above "
              f"{100 * ERROR_WARNING:g} %, and the swim was run again with the plate's in-plane displacements and "
              "rotations at full order (`swim.structure: condensed`, docs/large-deflection.md)."]
    outside = [d.name for _, d in pairs if d.swim["attrs"].get("structure") != "condensed"
               and d.swim["attrs"].get("structure_error_estimate", 0.0) > ERROR_WARNING]
    if outside:
        lines += ["", f"**Outside the reduced fin's range** (check above {100 * ERROR_WARNING:g} %, marked !): "
                  f"{', '.join(outside)}. Their large-deflection numbers are not a model of the full plies, and "
                  "their rank among the large ones is not to be read."]
    lines += [""]
    c, d = max(pairs, key=lambda p: p[1].swim["attrs"]["tip_peak"])
    lines += [f"The shapes of {c.name}, the layup that bends most, over its last cycle:", "",
              f"![{c.name} small and large]({figure_shapes(c, d, out)})", ""]
    return lines



def figure_shapes(small: ResultCase, large: ResultCase, out: Path) -> str:
    """The fin's mid-line at the frames of the last cycle, seen in the ankle's frame (the heave
    and the pitch taken out): small beside large."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True, sharey=True)
    for ax, c, title in ((axes[0], small, "small"), (axes[1], large, "large")):
        fr = swim_frames(c.path)
        with open_result(c.path) as f:
            t_all, pitch, heave = (f[f"swim/{k}"][()] for k in ("time", "pitch", "heave"))
            cfg = yaml.safe_load(f["config"][()].decode())
        pivot = np.asarray(_pivot(cfg), float)
        for i, t in enumerate(fr["time"]):
            j = int(np.argmin(np.abs(t_all - t)))
            th, h = pitch[j], heave[j]
            P = fr["fin"][i][:, :2] - np.array([pivot[0], pivot[1] + h])
            R = np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])     # back to the fin frame
            Q = P @ R.T
            ax.plot(Q[:, 0], Q[:, 1], color=plt.cm.viridis(i / len(fr["time"])), lw=1.2)
        ax.set_aspect("equal")
        ax.set_title(f"{c.name}, {title} deflection: tip peak {1e3 * c.swim['attrs']['tip_peak']:.0f} mm", fontsize=9)
        ax.set_xlabel("along the fin [m] (from the ankle)")
    axes[0].set_ylabel("across it [m]")
    name = f"shapes_{small.name}.png"
    save(fig, out / name)
    return name



def _pivot(cfg: dict) -> tuple:
    """The ankle in the fin frame of a resolved config (its `fin.pivot`, or the root's middle)."""
    from ..config import build_case

    case = build_case(cfg, "<report>", default_name=str(cfg.get("name", "case")))
    return case.fin.pivot
