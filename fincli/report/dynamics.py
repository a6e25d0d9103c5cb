"""The dynamics section: thrust, lift and moment histories (paper Figs. 3-8), the pressure field
(Fig. 9) and the per-cycle summary.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..dynamic import LARGE_DEFLECTION
from .cases import FAMILIES, ResultCase
from .plots import fin_outline, pyplot, save


QUANT = {"thrust": ("thrust T [N/m]", "Figs. 3 / 6"), "lift": ("lift L [N/m]", "Figs. 4 / 7"),
         "moment": ("moment M_z [N m/m]", "Figs. 5 / 8")}



def figure_histories(cases: list[ResultCase], fam: str, out: Path) -> str | None:
    have = sorted((c for c in cases if c.family == fam and c.dynamic is not None), key=lambda c: c.n_plies)
    if not have:
        return None
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True, constrained_layout=True)
    for ax, (q, (label, _)) in zip(axes, QUANT.items()):
        for c in have:
            ax.plot(c.dynamic["time"], c.dynamic[q], lw=1.0, label=c.name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.axhline(0, color="k", lw=0.5)
    axes[0].legend(ncol=4, fontsize=8)
    axes[-1].set_xlabel("time t [s]")
    units = have[0].dynamic["units"]
    for ax, q in zip(axes, QUANT):
        ax.set_ylabel(f"{ax.get_ylabel().split('[')[0].strip()} [{units[q]}]" if units.get(q) else ax.get_ylabel())
    fig.suptitle(f"Family {fam}, {FAMILIES.get(fam.split()[0], '')}: fin-frame forces"
                 + (" per metre of span" if have[0].model == "2d" else " on the blade"))
    path = out / f"forces_{fam.replace(' (3D)', '-3d')}.png"
    save(fig, path)
    return path.name



def figure_pressure_snapshots(c: ResultCase, out: Path, times=(2.0, 4.0, 6.0, 8.0)) -> str | None:
    if c.dynamic is None or len(c.dynamic["snap_time"]) == 0:
        return None
    times = [t for t in times if t <= c.dynamic["snap_time"][-1] + 1e-9] or [c.dynamic["snap_time"][-1]]
    plt = pyplot()
    snaps = c.snapshots_at(times)
    pts = c.mesh["points"]
    wtri = c.mesh["triangles"][c.mesh["region"] == 0]
    pn = c.mesh["pressure_nodes"]
    fig, axes = plt.subplots(len(snaps), 1, figsize=(9, 2.6 * len(snaps)), constrained_layout=True, squeeze=False)
    lim = max(np.abs(p).max() for _, _, p in snaps) or 1.0
    for ax, (t, u, p) in zip(axes[:, 0], snaps):
        pv = np.full(len(pts), np.nan)
        pv[pn] = p
        cs = ax.tricontourf(pts[:, 0], pts[:, 1], wtri, np.nan_to_num(pv), levels=np.linspace(-lim, lim, 25),
                            cmap="RdBu_r")
        ax.tricontour(pts[:, 0], pts[:, 1], wtri, np.nan_to_num(pv), levels=np.linspace(-lim, lim, 13),
                      colors="k", linewidths=0.3)
        fin_outline(ax, c, u, 1.0, color="y")
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.2f} s (deformation true scale)", fontsize=9)
        ax.set_ylabel("y [m]")
        fig.colorbar(cs, ax=ax, label="p [Pa]", shrink=0.8)
    axes[-1, 0].set_xlabel("x [m]")
    fig.suptitle(f"{c.name}: pressure in the moving frame and the deformed fin (paper Fig. 9)")
    path = out / f"pressure_{c.name}.png"
    save(fig, path)
    return path.name



def summary_table(cases: list[ResultCase]) -> list[str]:
    have = [c for c in sorted(cases, key=lambda c: (c.family, c.n_plies)) if c.dynamic is not None]
    if not have:
        return []
    lines = ["| case | cycle | thrust mean | thrust peak | lift mean | lift peak | moment mean | moment peak | tip peak [mm] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for c in have:
        a = c.dynamic["attrs"]
        n = int(a.get("cycles", 0))
        tip_m = np.abs(c.dynamic["tip_displacement"][:, 1]).max()
        tip = tip_m * 1e3
        flag = " (beyond small displacements)" if tip_m > LARGE_DEFLECTION * c.fin_length else ""
        for k in range(n):
            lines.append(f"| {c.name} | {k + 1} | " + " | ".join(
                f"{a[f'{q}_{s}'][k]:.3g}" for q in ("thrust", "lift", "moment") for s in ("mean", "peak"))
                + f" | {tip:.1f}{flag} |")
        if n == 0:
            lines.append(f"| {c.name} | (< 1 cycle) | " + " | ".join(
                f"{v:.3g}" for q in ("thrust", "lift", "moment")
                for v in (c.dynamic[q].mean(), c.dynamic[q][np.argmax(np.abs(c.dynamic[q]))])) + f" | {tip:.1f}{flag} |")
    return lines
