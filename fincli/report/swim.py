"""Swims drawn and swim studies read: the fin and its wake over a cycle, its animation, and the
efficiency and thrust of a sweep over the kick (curves and maps).
"""

from __future__ import annotations

from pathlib import Path
import re

import numpy as np
import yaml

from .. import files
from ..results import open_result
from .cases import ResultCase
from .plots import pyplot, save


# ----------------------------------------------------------------------------- swimming

def swim_frames(path: Path) -> dict:
    """The wake and the fin at the frames of a result's last swim cycle."""
    with open_result(path) as f:
        w = f["swim/wake"]
        return {k: w[k][()] for k in ("time", "offsets", "positions", "strengths", "fin", "outline") if k in w}



def _draw_swim(ax, fr: dict, i: int, scale: float, box=None, top: bool = False):
    """The fin and its wake at frame i: from the side (x, y) or, for a plate, from above (x, z)
    with its outline."""
    a, b = fr["offsets"][i], fr["offsets"][i + 1]
    p, g = fr["positions"][a:b], fr["strengths"][a:b]
    k = 2 if top else 1
    dots = ax.scatter(p[:, 0], p[:, k], c=g, cmap="coolwarm", vmin=-scale, vmax=scale, s=6, lw=0)
    line, = ax.plot(*_swim_line(fr, i, top), "k", lw=1.5 if top else 2.5)
    ax.set_aspect("equal")
    if box is not None:
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(*(box[4:6] if top else box[2:4]))
    ax.set_xlabel("x [m] (the stream along +x)")
    ax.set_ylabel("z [m] (across the span)" if top else "y [m]")
    return dots, line



def _swim_line(fr: dict, i: int, top: bool) -> tuple:
    """The fin at frame i: its outline from above, or its mid-line from the side."""
    return (fr["outline"][i][:, 0], fr["outline"][i][:, 2]) if top else (fr["fin"][i][:, 0], fr["fin"][i][:, 1])



def swim_box(fr: dict) -> tuple:
    """The axes' limits that hold the fin over the cycle and four metres of its wake: (x0, x1,
    y0, y1) and, for a plate, (z0, z1)."""
    fin = fr["fin"]
    x0, x1 = fin[..., 0].min() - 0.3, fin[..., 0].max() + 4.0
    y0, y1 = fin[..., 1].min() - 0.4, fin[..., 1].max() + 0.4
    if "outline" in fr:
        z = fr["outline"][..., 2]
        return x0, x1, y0, y1, z.min() - 0.3, z.max() + 0.3
    return x0, x1, y0, y1



def _swim_axes(plt, fr: dict, width: float, height: float):
    """One panel (the strip from the side) or two (the plate from the side and from above)."""
    if "outline" not in fr:
        fig, ax = plt.subplots(figsize=(width, height), constrained_layout=True)
        return fig, [ax]
    fig, axes = plt.subplots(2, 1, figsize=(width, 1.7 * height), constrained_layout=True)
    return fig, list(axes)



def draw_views(axes, fr, i, scale, box) -> list:
    """Frame i into the axes of `_swim_axes` (the side, and a plate from above too)."""
    return [_draw_swim(ax, fr, i, scale, box, top=j == 1) for j, ax in enumerate(axes)]



def figure_wake(c: ResultCase, out: Path) -> str:
    """The fin and its wake at the end of the last cycle, the vortices (3D: the rings' centres)
    coloured by their circulation (clockwise positive); a plate also from above."""
    fr = swim_frames(c.path)
    plt = pyplot()
    fig, axes = _swim_axes(plt, fr, 11, 4.2)
    scale = float(np.abs(fr["strengths"]).max()) or 1.0
    draw_views(axes, fr, len(fr["time"]) - 1, scale, swim_box(fr))
    a = c.swim["attrs"]
    axes[0].set_title(f"{c.name} at {a['speed']:g} m/s: the wake at t = {fr['time'][-1]:.2f} s (red: clockwise)",
                      fontsize=9)
    name = f"wake_{c.name}.png"
    save(fig, out / name)
    return name



def animation_swim(c: ResultCase, out: Path, name: str | None = None) -> str:
    """One cycle of the fin and its wake as a GIF (matplotlib's Pillow writer), out / name
    (swim_<case>.gif unless given)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    fr = swim_frames(c.path)
    plt = pyplot()
    fig, axes = _swim_axes(plt, fr, 9, 3.6)
    scale = float(np.abs(fr["strengths"]).max()) or 1.0
    box = swim_box(fr)

    views = draw_views(axes, fr, 0, scale, box)
    title = axes[0].set_title(f"{c.name}: t = {fr['time'][0]:.2f} s", fontsize=9)
    fig.canvas.draw()
    fig.set_layout_engine("none")            # the layout of the first frame serves every frame

    def draw(i):
        # the frame's wake and fin into the first frame's artists (a redraw from scratch, with
        # its layout, took 0.35 s a frame)
        a, b = fr["offsets"][i], fr["offsets"][i + 1]
        p, g = fr["positions"][a:b], fr["strengths"][a:b]
        for j, (dots, line) in enumerate(views):
            dots.set_offsets(p[:, [0, 2 if j == 1 else 1]])
            dots.set_array(g)
            line.set_data(*_swim_line(fr, i, j == 1))
        title.set_text(f"{c.name}: t = {fr['time'][i]:.2f} s")

    anim = FuncAnimation(fig, draw, frames=len(fr["time"]))
    name = name or f"swim_{c.name}.gif"
    with files.atomic(out / name) as tmp:
        anim.save(str(tmp), writer=PillowWriter(fps=8))
    plt.close(fig)
    return name



def _reference_area(cfg: dict) -> float:
    """C_T's area of a case file's fin: the 3D planform's, or the 2D strip's chord (per metre)."""
    if cfg.get("model") == "3d":
        from ..config import Planform

        return Planform(tuple(tuple(map(float, p)) for p in cfg["fin"]["planform"]["outline"])).area
    return float(cfg["fin"]["layers"][0]["length"])



def swim_designs(study: Path):
    """(table of the ok designs, their case files, the study's spec) of a study with analyses
    [swim], or None."""
    import pandas as pd

    t = pd.read_csv(study / "designs.csv", keep_default_na=False)
    if "swim_thrust" not in t.columns:
        return None
    t = t[t.status == "ok"]
    cfgs = [yaml.safe_load((study / "cases" / f"{i}.yaml").read_text()) for i in t["id"]]
    return t, cfgs, yaml.safe_load((study / "study.yaml").read_text())



def _efficiency(r) -> float:
    # an efficiency only where the fin makes thrust for the power it takes (not a drag or a
    # power the water gives the fin, where the ratio has no meaning)
    good = float(r["swim_thrust"]) > 0 and float(r["swim_power"]) > 0
    return float(r["swim_efficiency"]) if good else np.nan



MAP_KEYS = ("swim.speed", "swim.kinematics.frequency")



def study_swim_curves(study: Path) -> dict | None:
    """C_T, C_P and efficiency against Strouhal from a study with analyses [swim] that varies one
    key (each design's speed, reference area and water from its case file)."""
    got = swim_designs(study)
    if got is None or all(k in got[0].columns for k in MAP_KEYS) or "speed" in got[0].columns:
        return None
    t, cfgs, info = got
    ct, st, eta = [], [], []
    for (_, r), cfg in zip(t.iterrows(), cfgs):
        U, rho = cfg["swim"]["speed"], cfg["water"]["density"]
        ct.append(float(r["swim_thrust"]) / (0.5 * rho * U ** 2 * _reference_area(cfg)))
        st.append(float(r["strouhal"]))
        eta.append(_efficiency(r))
    order = np.argsort(st)
    return {"name": Path(info.get("base", study.name)).stem, "St": np.array(st)[order], "C_T": np.array(ct)[order],
            "eta": np.array(eta)[order]}



def study_swim_map(study: Path) -> dict | None:
    """Efficiency and net thrust over speed x kick frequency from a swim study that varies both
    (`MAP_KEYS`), or None."""
    got = swim_designs(study)
    if got is None or not all(k in got[0].columns for k in MAP_KEYS) or "speed" in got[0].columns:
        return None
    t, cfgs, info = got
    U = np.unique(t[MAP_KEYS[0]].astype(float))
    f = np.unique(t[MAP_KEYS[1]].astype(float))
    eta, net, st = (np.full((len(f), len(U)), np.nan) for _ in range(3))
    for _, r in t.iterrows():
        i, j = np.searchsorted(f, float(r[MAP_KEYS[1]])), np.searchsorted(U, float(r[MAP_KEYS[0]]))
        eta[i, j], net[i, j], st[i, j] = _efficiency(r), float(r["swim_net_thrust"]), float(r["strouhal"])
    plate = bool(cfgs) and cfgs[0].get("model") == "3d"
    name = re.sub(r"-d\d+$", "", str(cfgs[0].get("name", ""))) if cfgs else ""
    return {"name": name or Path(info.get("base", study.name)).stem, "study": study.name, "U": U, "f": f, "eta": eta,
            "net": net, "St": st, "units": "N" if plate else "N/m"}



def figure_swim_map(mp: dict, out: Path) -> str:
    """The efficiency over speed and kick frequency (colour), the net thrust's zero and the
    Strouhal numbers' contours."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5), constrained_layout=True)
    im = ax.pcolormesh(mp["U"], mp["f"], mp["eta"], shading="nearest", cmap="viridis", vmin=0.0, vmax=1.0)
    fig.colorbar(im, ax=ax, label="efficiency (blank: a drag, or power from the water)")
    for i, f in enumerate(mp["f"]):
        for j, U in enumerate(mp["U"]):
            if np.isfinite(mp["eta"][i, j]):
                ax.text(U, f, f"{mp['eta'][i, j]:.2f}", ha="center", va="center", fontsize=7, color="w")
    if len(mp["U"]) > 1 and len(mp["f"]) > 1:
        cs = ax.contour(mp["U"], mp["f"], mp["net"], levels=[0.0], colors="w", linewidths=2)
        ax.clabel(cs, fmt={0.0: f"net thrust 0 {mp['units']}"}, fontsize=8)
        cs = ax.contour(mp["U"], mp["f"], mp["St"], levels=[0.2, 0.3, 0.4, 0.6], colors="k", linewidths=0.8,
                        linestyles="--")
        ax.clabel(cs, fmt="St %.1f", fontsize=8)
    ax.set_xlabel("swimming speed U [m/s]")
    ax.set_ylabel("kick frequency f [Hz]")
    ax.set_title(f"{mp['name']}: efficiency over speed and kick", fontsize=9)
    name = f"swim_map_{mp['study']}.png"
    save(fig, out / name)
    return name



def figure_swim_curves(curves: list[dict], out: Path) -> str:
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for cv in curves:
        a1.plot(cv["St"], cv["C_T"], "o-", label=cv["name"])
        a2.plot(cv["St"], cv["eta"], "o-", label=cv["name"])
    a1.set_xlabel("Strouhal St = f A / U")
    a1.set_ylabel("C_T = mean thrust / (rho U^2 c / 2)")
    a1.axhline(0.0, color="k", lw=0.6)
    a2.set_xlabel("Strouhal St = f A / U")
    a2.set_ylabel("efficiency = mean thrust U / mean power\n(where thrust and power are positive)")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    name = "swim_strouhal.png"
    save(fig, out / name)
    return name
