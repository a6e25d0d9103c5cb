"""The study report: our tables and figures beside the paper's (markdown + PNG).

`write_report(paths, out_dir)` reads complete result files, groups the cases into families by
the first letter of their name (A: first ply along the fin, B: first ply spanwise) and the
number of plies, and writes `out_dir/README.md` with the frequency tables next to the paper's
Tables 1-4, the order of the layups by f_1, the 5-ply water mode shapes (paper Fig. 2), the
thrust / lift / moment histories (Figs. 3-8), the A-5L pressure field (Fig. 9) and a
per-cycle summary.
"""

from __future__ import annotations

import math
import re
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from . import files
from .dynamic import LARGE_DEFLECTION
from .results import ResultError, open_result, solver_description

FAMILIES = {"A": "0/90/0/90/0 (first ply along the fin)", "B": "90/0/90/0/90 (first ply spanwise)"}


def paper_tables() -> dict:
    text = resources.files("fincli").joinpath("data/paper_tables.yaml").read_text()
    return yaml.safe_load(text)


class ResultCase:
    """What the report needs of one result file, read once."""

    def __init__(self, path: Path):
        self.path = Path(path)
        with open_result(path) as f:
            self.name = str(f.attrs["name"])
            cfg = yaml.safe_load(f["config"][()].decode())
            self.n_plies = len(cfg["fin"]["layers"])
            self.angles = [p.get("angle", 0) for p in cfg["fin"]["layers"]]
            self.fin_length = float(cfg["fin"]["layers"][0]["length"])
            self.modal = {}
            for medium in f.get("modal", {}):
                g = f["modal"][medium]
                self.modal[medium] = {k: g[k][()] for k in ("frequency", "fin_energy_fraction")}
                self.modal[medium]["mesh_change"] = g["mesh_change"][()] if "mesh_change" in g else None
                self.modal[medium]["mesh_check_refine"] = g.attrs.get("mesh_check_refine")
                if medium == "water" and self.n_plies == 5:
                    self.modal[medium]["u"] = g["u"][:6]
                    self.modal[medium]["p"] = g["p"][:6]
            self.dynamic = None
            if "dynamic" in f:
                g = f["dynamic"]
                self.dynamic = {k: g[k][()] for k in ("time", "thrust", "lift", "moment", "tip_displacement")}
                self.dynamic["attrs"] = dict(g.attrs)
                self.dynamic["snap_time"] = g["snapshots/time"][()]
                self.dynamic["units"] = {q: str(g[q].attrs.get("units", "")) for q in ("thrust", "lift", "moment")}
            self.swim = None
            if "swim" in f:
                g = f["swim"]
                self.swim = {"attrs": dict(g.attrs), "units": {q: str(g[q].attrs["units"]) for q in ("thrust", "power")}}
            m = f["mesh"]
            self.model = str(m.attrs.get("model", "2d"))
            if self.model == "3d":
                self.mesh = {k: m[k][()] for k in ("fin_nodes", "fin_elements")}
                for medium in self.modal:       # the first six fin modes of each medium
                    fin = np.flatnonzero(self.modal[medium]["fin_energy_fraction"] > 0.5)[:6]
                    self.modal[medium]["u"] = f[f"modal/{medium}/u"][np.sort(fin)] if len(fin) else None
                    self.modal[medium]["u_index"] = fin
            else:
                self.mesh = {k: m[k][()] for k in ("points", "triangles", "region", "fin_nodes", "fin_elements")}
            if "pressure_nodes" in m:
                self.mesh["pressure_nodes"] = m["pressure_nodes"][()]
        match = re.match(r"([A-Za-z]+)-?(\d+)L", self.name)
        self.family = match.group(1) if match else self.name
        if self.model == "3d":
            self.family += " (3D)"

    def snapshots_at(self, times):
        """(u, p) snapshots closest to the given times."""
        with open_result(self.path) as f:
            s = f["dynamic/snapshots"]
            t = s["time"][()]
            idx = [int(np.argmin(np.abs(t - tt))) for tt in times]
            return [(float(t[i]), s["u"][i], s["p"][i]) for i in idx]


def _order(values: dict) -> str:
    """'3L > 5L > 4L > 2L' from {n_plies: f1}."""
    return " > ".join(f"{n}L" for n, _ in sorted(values.items(), key=lambda kv: -kv[1]))


def _fin_modes(c: ResultCase, medium: str) -> np.ndarray:
    m = c.modal[medium]
    if medium == "water":
        return m["frequency"][m["fin_energy_fraction"] > 0.5]
    return m["frequency"]


MESH_FLAG = 0.01      # a fin mode that moves more than this on the mesh check's finer mesh is flagged


def _change_cell(v: float, fin: bool) -> str:
    """A mesh change as a percentage, bold for a fin mode that moves more than MESH_FLAG."""
    if not np.isfinite(v):
        return "–"
    cell = f"{100 * v:+.2f} %"
    return f"**{cell}**" if fin and abs(v) > MESH_FLAG else cell


def mesh_check_notes(cases: list[ResultCase]) -> list[str]:
    """A section on the mesh checks: which fin modes move by more than MESH_FLAG."""
    checked = [(c, md, m) for c in cases for md, m in c.modal.items() if m["mesh_change"] is not None]
    if not checked:
        return []
    lines = ["## Mesh check", "",
             "Each checked case was solved again with every element size divided by the stated factor (fin_size "
             "and far_size, and in 3D the growth rates of the pool's elements); the change of each frequency is "
             f"in the tables above. Fin modes that move by more than {MESH_FLAG:.0%} (bold there) are not "
             "converged to that level: refine the mesh before reading them to more digits.", ""]
    flagged = []
    for c, md, m in checked:
        for i, (v, share) in enumerate(zip(m["mesh_change"], m["fin_energy_fraction"])):
            if share > 0.5 and abs(v) > MESH_FLAG:
                flagged.append(f"{c.name} {md} mode {i + 1} ({100 * v:+.2f} %)")
    lines += ["Flagged: " + (", ".join(flagged) if flagged else f"none (every fin mode within {MESH_FLAG:.0%})") + ".",
              ""]
    return lines


def frequency_tables(cases: list[ResultCase], paper: dict) -> tuple[list[str], dict]:
    lines, orders = [], {}
    for fam in sorted({c.family for c in cases}):
        fam_cases = sorted((c for c in cases if c.family == fam), key=lambda c: c.n_plies)
        for medium, table in (("vacuum", {"A": 1, "B": 3}), ("water", {"A": 2, "B": 4})):
            have = [c for c in fam_cases if medium in c.modal]
            if not have:
                continue
            k = max(len(c.modal[medium]["frequency"]) for c in have)
            tno = table.get(fam)
            lines.append(f"### Family {fam}, {medium}" + (f" (paper Table {tno})" if tno else ""))
            lines.append("")
            lines.append(f"{FAMILIES.get(fam, fam)}. Frequencies f_n [Hz]; ours, then the paper's."
                         + (" Pool modes (fin energy share < 0.5) in italics." if medium == "water" else ""))
            lines.append("")
            lines.append("| layup | source | " + " | ".join(f"f{i + 1}" for i in range(k)) + " |")
            lines.append("|---|---|" + "---|" * k)
            ours_f1, paper_f1 = {}, {}
            for c in have:
                m = c.modal[medium]
                cells = []
                for i, fr in enumerate(m["frequency"]):
                    pool = medium == "water" and m["fin_energy_fraction"][i] < 0.5
                    cells.append(f"*{fr:.2f}*" if pool else f"{fr:.2f}")
                lines.append(f"| {c.name} | fincli | " + " | ".join(cells) + " |")
                if m["mesh_change"] is not None:
                    lines.append(f"| {c.name} | mesh change (sizes / {m['mesh_check_refine']:g}) | "
                                 + " | ".join(_change_cell(v, m["fin_energy_fraction"][i] > 0.5)
                                              for i, v in enumerate(m["mesh_change"])) + " |")
                pv = paper.get(fam, {}).get(medium, {}).get(c.n_plies)
                if pv:
                    lines.append(f"| {c.name} | paper | " + " | ".join(f"{v:.2f}" for v in pv[:k]) + " |")
                    paper_f1[c.n_plies] = pv[0]
                ours_f1[c.n_plies] = _fin_modes(c, medium)[0]
            lines.append("")
            ours_o, paper_o = _order(ours_f1), _order(paper_f1) if paper_f1 else ""
            same = paper_o and ours_o == paper_o
            orders[(fam, medium)] = (ours_o, paper_o, same)
            lines.append(f"Order by f1 (highest first): fincli **{ours_o}**"
                         + (f"; paper **{paper_o}** — {'the same' if same else 'different'}." if paper_o else "."))
            if paper_o and not same:
                ranked = sorted(ours_f1.items(), key=lambda kv: -kv[1])
                gaps = [(a[0], b[0], (a[1] - b[1]) / b[1]) for a, b in zip(ranked, ranked[1:])]
                lines.append("Our f1: " + ", ".join(f"{n}L {f:.4f} Hz" for n, f in ranked) + "; closest pair "
                             + "{}L / {}L, {:.1%} apart.".format(*min(gaps, key=lambda g: g[2])))
            lines.append("")
    return lines, orders


def _mpl():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    """Write a figure under a temporary name (`files.atomic`) and close it."""
    plt = _mpl()
    try:
        with files.atomic(path) as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
    return path


def _fin_outline_plot(ax, c: ResultCase, u=None, scale=0.0, color="k"):
    nodes = c.mesh["fin_nodes"] + (scale * u if u is not None else 0.0)
    tri = c.mesh["fin_elements"][:, :3]
    ax.triplot(nodes[:, 0], nodes[:, 1], tri, color=color, lw=0.2)


def figure_mesh(mesh, path: Path, title: str = "") -> Path:
    """The whole pool, and the root and the ply drops close up, with the ply regions shaded."""
    plt = _mpl()
    p, t, reg = mesh.points, mesh.triangles, mesh.region
    fin = p[np.unique(t[reg > 0])]
    x0, x1 = fin[:, 0].min(), fin[:, 0].max()
    y0, y1 = fin[:, 1].min(), fin[:, 1].max()
    fig = plt.figure(figsize=(11, 8), constrained_layout=True)
    gs = fig.add_gridspec(2, 2)
    views = [(fig.add_subplot(gs[0, :]), None),
             (fig.add_subplot(gs[1, 0]), (x0 - 0.01, x0 + 0.03, y0 - 0.01, y1 + 0.01)),
             (fig.add_subplot(gs[1, 1]), (x1 - 0.03, x1 + 0.01, y0 - 0.01, y1 + 0.01))]
    for ax, box in views:
        ax.tripcolor(p[:, 0], p[:, 1], t, facecolors=(reg > 0) * (1.0 + reg), cmap="Blues",
                     edgecolors="k", linewidth=0.1 if box is None else 0.3)
        if box:
            ax.set_xlim(box[0], box[1])
            ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    views[1][0].set_title("root (clamped edge)", fontsize=9)
    views[2][0].set_title("free end of ply 1", fontsize=9)
    fig.suptitle(title)
    _save(fig, path)
    return path


def figure_planform_mesh(mesh, path: Path, title: str = "") -> Path:
    """The plate's quadrilaterals on its planform, each laminate region shaded, the root edge
    (clamped) drawn heavy."""
    from matplotlib.collections import PolyCollection

    plt = _mpl()
    fig, ax = plt.subplots(figsize=(8, 8 * np.ptp(mesh.points[:, 1]) / max(np.ptp(mesh.points[:, 0]), 1e-9) + 1.0),
                           constrained_layout=True)
    polys = PolyCollection(mesh.points[mesh.quads], array=mesh.region.astype(float), cmap="Blues",
                           edgecolors="k", linewidths=0.3)
    polys.set_clim(-1, len(mesh.regions))
    ax.add_collection(polys)
    for a, b in mesh.edges["root"]:
        ax.plot(*mesh.points[[a, b]].T, "k", lw=2.5)
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (along the fin, root at x = 0)")
    ax.set_ylabel("z [m] (across)")
    labels = ", ".join(f"region {i}: plies {'-'.join(str(k + 1) for k in r)}" for i, r in enumerate(mesh.regions))
    ax.set_title(f"{title}\n{labels}", fontsize=9)
    _save(fig, path)
    return path


def plate_mode_kind(nodes: np.ndarray, quads: np.ndarray, u: np.ndarray) -> str:
    """bending, torsion or in-plane: a mode whose deflection w is small against its in-plane
    motion is in-plane; else torsion when w is mostly antisymmetric across the blade's centre
    line z = 0 (w interpolated linearly at the mirror image (x, -z) of every node), bending
    when mostly symmetric; '' for a planform that is not symmetric about z = 0."""
    from matplotlib.tri import LinearTriInterpolator, Triangulation

    w, inplane = u[:, 1], np.hypot(u[:, 0], u[:, 2])
    if np.linalg.norm(w) < 0.3 * np.linalg.norm(inplane):
        return "in-plane"
    tri = Triangulation(nodes[:, 0], nodes[:, 2], np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]))
    mirrored = np.ma.filled(LinearTriInterpolator(tri, w)(nodes[:, 0], -nodes[:, 2]), np.nan)
    # Outline nodes mirror onto the outline and may fall outside by round-off: left out, unless
    # most nodes do (a planform that is not symmetric).
    if np.mean(np.isnan(mirrored)) > 0.5:
        return ""
    ok = ~np.isnan(mirrored)
    anti = 0.5 * (w[ok] - mirrored[ok])
    return "torsion" if np.sum(anti ** 2) > 0.5 * np.sum(w[ok] ** 2) else "bending"


def figure_plate_modes(c: ResultCase, out: Path, medium: str = "vacuum") -> tuple[str, list[str], list[float]] | None:
    """Contours of the deflection w on the planform, the first six fin modes of a 3D fin in the
    medium (in water: the modes whose energy is mostly the fin's)."""
    if c.model != "3d" or c.modal.get(medium, {}).get("u") is None:
        return None
    plt = _mpl()
    m = c.modal[medium]
    nodes, quads = c.mesh["fin_nodes"], c.mesh["fin_elements"]
    tri = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    fig, axes = plt.subplots(2, 3, figsize=(11, 6.5), constrained_layout=True)
    kinds, freqs = [], [float(m["frequency"][i]) for i in m["u_index"]]
    for j, ax in enumerate(axes.ravel()[: len(m["u"])]):
        u = m["u"][j]
        kind = plate_mode_kind(nodes, quads, u)
        kinds.append(kind)
        w = u[:, 1]
        lim = np.abs(w).max() or 1.0
        ax.tricontourf(nodes[:, 0], nodes[:, 2], tri, w, levels=np.linspace(-lim, lim, 21), cmap="RdBu_r")
        ax.tricontour(nodes[:, 0], nodes[:, 2], tri, w, levels=[0.0], colors="k", linewidths=0.8)
        ax.set_aspect("equal")
        ax.set_title(f"mode {m['u_index'][j] + 1}: {freqs[j]:.3g} Hz" + (f" ({kind})" if kind else ""), fontsize=9)
        ax.set_xlabel("x [m]", fontsize=8)
        ax.set_ylabel("z [m]", fontsize=8)
    for ax in axes.ravel()[len(m["u"]):]:
        ax.set_visible(False)
    fig.suptitle(f"{c.name} in {medium}: deflection w on the planform (red up, blue down, black: nodal lines)")
    path = out / f"plate_modes_{c.name}{'' if medium == 'vacuum' else '_' + medium}.png"
    _save(fig, path)
    return path.name, kinds, freqs


def figure_mode_shapes(c: ResultCase, out: Path) -> str | None:
    if "water" not in c.modal or "u" not in c.modal["water"]:
        return None
    plt = _mpl()
    m = c.modal["water"]
    pts = c.mesh["points"]
    wtri = c.mesh["triangles"][c.mesh["region"] == 0]
    pn = c.mesh["pressure_nodes"]
    # Pressure on the mesh vertices (zero where there is no pressure node: the fin).
    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5), constrained_layout=True)
    x0, x1 = c.mesh["fin_nodes"][:, 0].min(), c.mesh["fin_nodes"][:, 0].max()
    y0 = c.mesh["fin_nodes"][:, 1].mean()
    for j, ax in enumerate(axes.ravel()[: len(m["u"])]):
        u, p = m["u"][j], m["p"][j]
        pv = np.zeros(len(pts))
        pv[pn] = p
        lim = np.abs(pv).max() or 1.0
        ax.tricontourf(pts[:, 0], pts[:, 1], wtri, pv, levels=21, cmap="RdBu_r", vmin=-lim, vmax=lim)
        scale = 0.15 * (x1 - x0) / (np.abs(u).max() or 1.0)
        _fin_outline_plot(ax, c, u, scale)
        ax.set_xlim(x0 - 0.3, x1 + 0.3)
        ax.set_ylim(y0 - 0.35, y0 + 0.35)
        ax.set_aspect("equal")
        kind = "fin" if m["fin_energy_fraction"][j] > 0.5 else "pool"
        ax.set_title(f"mode {j + 1}: {m['frequency'][j]:.2f} Hz ({kind})", fontsize=9)
        ax.set_xlabel("x [m]", fontsize=8)
        ax.set_ylabel("y [m]", fontsize=8)
    fig.suptitle(f"{c.name} in water: mode shapes (exaggerated) and pressure (red +, blue -)")
    path = out / f"modes_{c.name}_water.png"
    _save(fig, path)
    return path.name


QUANT = {"thrust": ("thrust T [N/m]", "Figs. 3 / 6"), "lift": ("lift L [N/m]", "Figs. 4 / 7"),
         "moment": ("moment M_z [N m/m]", "Figs. 5 / 8")}


def figure_histories(cases: list[ResultCase], fam: str, out: Path) -> str | None:
    have = sorted((c for c in cases if c.family == fam and c.dynamic is not None), key=lambda c: c.n_plies)
    if not have:
        return None
    plt = _mpl()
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
    _save(fig, path)
    return path.name


def figure_pressure_snapshots(c: ResultCase, out: Path, times=(2.0, 4.0, 6.0, 8.0)) -> str | None:
    if c.dynamic is None or len(c.dynamic["snap_time"]) == 0:
        return None
    times = [t for t in times if t <= c.dynamic["snap_time"][-1] + 1e-9] or [c.dynamic["snap_time"][-1]]
    plt = _mpl()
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
        _fin_outline_plot(ax, c, u, 1.0, color="y")
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.2f} s (deformation true scale)", fontsize=9)
        ax.set_ylabel("y [m]")
        fig.colorbar(cs, ax=ax, label="p [Pa]", shrink=0.8)
    axes[-1, 0].set_xlabel("x [m]")
    fig.suptitle(f"{c.name}: pressure in the moving frame and the deformed fin (paper Fig. 9)")
    path = out / f"pressure_{c.name}.png"
    _save(fig, path)
    return path.name


def two_d_and_three_d(cases: list[ResultCase], paper: dict) -> list[str]:
    """The seed layups' f1 in vacuum and in water as 2D strips and as 3D plates, side by side,
    with the paper's 2D tables and its one 3D figure (4 plies, family A)."""
    by = {}
    for c in cases:
        if "vacuum" in c.modal or "water" in c.modal:
            by[(c.family.replace(" (3D)", ""), c.n_plies, c.model)] = c
    rows = sorted({(f, n) for f, n, m in by if m == "3d"})
    if not rows:
        return []

    def f1(c, medium):
        return float(_fin_modes(c, medium)[0]) if c is not None and medium in c.modal else None

    def cell(v, digits=3):          # three significant digits, trailing zeros kept: 5.10, 0.615, 22.7
        if v is None:
            return "–"
        return f"{v:.{max(0, digits - 1 - int(np.floor(np.log10(abs(v)))))}f}" if v else "0"

    lines = ["## 2D strip and 3D plate: f1 in vacuum and in water", "",
             "f1 [Hz]. The 2D model is a strip of the fin in plane strain, its water a 2D pool; the 3D model the "
             "laminated plate with its planform (configs/3d) in the 3D pool. In 3D the water flows round the "
             "blade's sides and tip, so its added mass is a fraction of the strip's and the wet/dry ratio rises. "
             "The paper gives one 3D figure, for 4 plies: 7.74 Hz in vacuum, 1.13 Hz in water (its planform is "
             "not published).", "",
             "| layup | 2D vacuum | 2D water | 2D wet/dry | 3D vacuum | 3D water | 3D wet/dry | paper 2D vac / water | paper 3D vac / water |",
             "|---|---|---|---|---|---|---|---|---|"]
    for fam, n in rows:
        c2, c3 = by.get((fam, n, "2d")), by.get((fam, n, "3d"))
        v2, w2, v3, w3 = f1(c2, "vacuum"), f1(c2, "water"), f1(c3, "vacuum"), f1(c3, "water")
        p2 = paper.get(fam, {})
        pv, pw = (p2.get("vacuum", {}).get(n) or [None])[0], (p2.get("water", {}).get(n) or [None])[0]
        p3 = paper.get("3d", {}).get(fam, {}).get(n, {})
        ratio = lambda w, v: f"{w / v:.3f}" if w and v else "–"  # noqa: E731
        lines.append(f"| {fam}-{n}L | {cell(v2)} | {cell(w2)} | {ratio(w2, v2)} | {cell(v3)} | {cell(w3)} | "
                     f"{ratio(w3, v3)} | {cell(pv)} / {cell(pw)} | "
                     + (f"{p3['vacuum']} / {p3['water']} (ratio {p3['water'] / p3['vacuum']:.3f})" if p3 else "–") + " |")
    return lines + [""]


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


def write_report(paths: list[str | Path], out_dir: str | Path) -> Path:
    """Write out_dir/README.md and its figures from result files (and study folders of swims, for
    the Swimming section); returns the README path."""
    out = Path(out_dir)
    studies = [Path(p) for p in paths if is_study(Path(p))]
    every = [ResultCase(p) for p in paths if not is_study(Path(p))]
    if not every and not studies:
        raise ResultError("no result files given")
    cases = [c for c in every if c.modal or c.dynamic or (_deflection(c) == "small" and not _self_propelled(c))] or every
    # (the large swims and the self-propelled ones aside: the Swimming section takes them)
    files.check_writable(out, directory=True)
    paper = paper_tables()
    lines = ["# fincli seed study: our numbers beside the paper's", "",
             "Mahiou, Razafimahery & Rakotomanana, COMPDYN 2011. The paper's ply constants are not all "
             "published (docs/reference.md), so its frequencies are not a target; the order of the layups "
             "by f1 inside each family is the comparison that carries over.", "",
             "Cases: " + ", ".join(f"`{c.name}` ({'/'.join(str(int(a)) for a in c.angles)} deg)" for c in cases), "",
             "## Frequencies", ""]
    tables, orders = frequency_tables(cases, paper)
    lines += tables
    lines += mesh_check_notes(cases)
    lines += ["## Order of the layups by f1", "", "| family | medium | fincli | paper | same |", "|---|---|---|---|---|"]
    for (fam, medium), (o, p, same) in sorted(orders.items()):
        lines.append(f"| {fam} | {medium} | {o} | {p} | {'yes' if same else 'no'} |")
    lines.append("")
    plates = [c for c in cases if c.model == "3d"]
    if plates:
        lines += two_d_and_three_d(cases, paper)
        for medium in ("vacuum", "water"):
            have = [c for c in plates if c.modal.get(medium, {}).get("u") is not None]
            if not have:
                continue
            lines += [f"## 3D plates: mode shapes in {medium}", "",
                      "Deflection w on the planform; a mode is torsion when w is mostly antisymmetric across the "
                      "blade's centre line, bending when mostly symmetric."
                      + (" Fin modes only (fin energy share > 0.5), numbered among all wet modes." if medium == "water" else ""),
                      ""]
            for c in have:
                name, kinds, freqs = figure_plate_modes(c, out, medium)
                idx = c.modal[medium]["u_index"]
                lines += [f"{c.name}: " + ", ".join(f"mode {i + 1} {k or '?'} ({fr:.3g} Hz)"
                                                      for i, k, fr in zip(idx, kinds, freqs)) + ".", "",
                          f"![{c.name} plate modes in {medium}]({name})", ""]
    five = [c for c in cases if c.model == "2d" and c.n_plies == 5 and "water" in c.modal]
    if five:
        lines += ["## Mode shapes in water (paper Fig. 2)", ""]
        for c in five:
            name = figure_mode_shapes(c, out)
            if name:
                lines += [f"![{c.name} water modes]({name})", ""]
    dyn = [c for c in cases if c.dynamic is not None]
    if dyn:
        lines += ["## Thrust, lift and moment (paper Figs. 3-8)", "",
                  "Fin frame: thrust T = -R_x, lift L = R_y, moment about the ankle's axis; per metre of span "
                  "for the 2D strips (N/m, N m/m), for the whole blade for the 3D plates (N, N m).", "",
                  "Histories computed by: " + "; ".join(
                      f"{c.name} {solver_description(c.dynamic['attrs'])}" for c in dyn) + ".", ""]
        for fam in sorted({c.family for c in dyn}):
            name = figure_histories(cases, fam, out)
            if name:
                lines += [f"![forces {fam}]({name})", ""]
        flat = [c for c in dyn if c.model == "2d"]
        a5 = next((c for c in flat if c.family == "A" and c.n_plies == 5), flat[0] if flat else None)
        name = figure_pressure_snapshots(a5, out) if a5 else None
        if name:
            lines += ["## Pressure field (paper Fig. 9)", "", f"![pressure {a5.name}]({name})", ""]
        lines += ["## Per-cycle summary", "", "Forces in N/m and moments in N m/m for the 2D strips, in N and N m for "
                  "the 3D plates; peak is the value of largest magnitude. "
                  f"A tip deflection above {LARGE_DEFLECTION:.0%} of the fin length is flagged: the linear model is then outside "
                  "its range; look for a wet frequency near the kinematic frequency or its double (the "
                  "centrifugal term theta'^2 oscillates at twice the kinematic frequency).", ""]
        lines += summary_table(cases) + [""]
    lines += swimming_section(cases + [c for c in every if c not in cases], studies, out)
    readme = out / "README.md"
    files.write_bytes(readme, "\n".join(lines).encode())
    return readme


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


def _swim_box(fr: dict) -> tuple:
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


def _draw_views(axes, fr, i, scale, box) -> list:
    return [_draw_swim(ax, fr, i, scale, box, top=j == 1) for j, ax in enumerate(axes)]


def figure_wake(c: ResultCase, out: Path) -> str:
    """The fin and its wake at the end of the last cycle, the vortices (3D: the rings' centres)
    coloured by their circulation (clockwise positive); a plate also from above."""
    fr = swim_frames(c.path)
    plt = _mpl()
    fig, axes = _swim_axes(plt, fr, 11, 4.2)
    scale = float(np.abs(fr["strengths"]).max()) or 1.0
    _draw_views(axes, fr, len(fr["time"]) - 1, scale, _swim_box(fr))
    a = c.swim["attrs"]
    axes[0].set_title(f"{c.name} at {a['speed']:g} m/s: the wake at t = {fr['time'][-1]:.2f} s (red: clockwise)",
                      fontsize=9)
    name = f"wake_{c.name}.png"
    _save(fig, out / name)
    return name


def animation_swim(c: ResultCase, out: Path) -> str:
    """One cycle of the fin and its wake as a GIF (matplotlib's Pillow writer)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    fr = swim_frames(c.path)
    plt = _mpl()
    fig, axes = _swim_axes(plt, fr, 9, 3.6)
    scale = float(np.abs(fr["strengths"]).max()) or 1.0
    box = _swim_box(fr)

    views = _draw_views(axes, fr, 0, scale, box)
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
    name = f"swim_{c.name}.gif"
    with files.atomic(out / name) as tmp:
        anim.save(str(tmp), writer=PillowWriter(fps=8))
    plt.close(fig)
    return name


def _reference_area(cfg: dict) -> float:
    """C_T's area of a case file's fin: the 3D planform's, or the 2D strip's chord (per metre)."""
    if cfg.get("model") == "3d":
        from .config import Planform

        return Planform(tuple(tuple(map(float, p)) for p in cfg["fin"]["planform"]["outline"])).area
    return float(cfg["fin"]["layers"][0]["length"])


def _swim_designs(study: Path):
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
    got = _swim_designs(study)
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
    got = _swim_designs(study)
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
    plt = _mpl()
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
    _save(fig, out / name)
    return name


def figure_swim_curves(curves: list[dict], out: Path) -> str:
    plt = _mpl()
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
    _save(fig, out / name)
    return name


def _rank_key(value: float) -> tuple:
    """Largest first, a NaN (no efficiency: a drag, or power from the water) last."""
    return (not np.isfinite(value), -value if np.isfinite(value) else 0.0)


def _swim_ranking(group: list[ResultCase], out: Path) -> list[str]:
    """One model's cases ranked by efficiency and by net thrust, the best one's wake and GIF."""
    F, P = group[0].swim["units"]["thrust"], group[0].swim["units"]["power"]
    lines = [f"| rank | case | efficiency | net efficiency | net thrust [{F}] | thrust [{F}] | friction [{F}] | "
             f"power [{P}] | C_T | St | k | tip peak [mm] | peak incidence [deg] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    by_eta = sorted(group, key=lambda c: _rank_key(c.swim["attrs"]["efficiency"]))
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


# The monofin swimmers measured by Zamparo et al. (2006), set beside the cruises (a comparison,
# not a fit): speed [m/s], kick frequency [Hz], Froude efficiency (mean, sd).
ZAMPARO_2006 = {"speed": 0.8, "frequency": 0.64, "froude_efficiency": (0.76, 0.05)}


def _self_propelled(c: ResultCase) -> bool:
    return c.swim is not None and bool(c.swim["attrs"].get("self_propelled", False))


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
    got = _swim_designs(study)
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
    plt = _mpl()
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
    _save(fig, out / name)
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


def _deflection(c: ResultCase) -> str:
    return str(c.swim["attrs"].get("deflection", "small")) if c.swim is not None else "small"


def _ranks(group: list[ResultCase]) -> dict:
    """name -> rank by efficiency (1 the best; NaN last)."""
    return {c.name: i + 1 for i, c in enumerate(sorted(group, key=lambda c: _rank_key(c.swim["attrs"]["efficiency"])))}


def _moved(a: float, b: float) -> str:
    return f"{100 * (b / a - 1):+.1f} %" if np.isfinite(a) and np.isfinite(b) and a else "-"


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
        lines.append(f"| {c.name} | {a['efficiency']:.3f} | {b['efficiency']:.3f} | {_moved(a['efficiency'], b['efficiency'])} "
                     f"| {a['net_thrust']:.3g} | {b['net_thrust']:.3g} | {_moved(a['net_thrust'], b['net_thrust'])} | "
                     f"{a['mean_power']:.3g} | {b['mean_power']:.3g} | {_moved(a['mean_power'], b['mean_power'])} | "
                     f"{1e3 * a['tip_peak']:.0f} | {1e3 * b['tip_peak']:.0f} | {rs[c.name]} | {rl[d.name]} | "
                     f"{100 * b.get('structure_error_estimate', np.nan):.2g} % |")
    lines += ["", "large's check: the reduced fin's tip against the full model's under the same loads at the last "
              "cycle's largest bend.", ""]
    c, d = max(pairs, key=lambda p: p[1].swim["attrs"]["tip_peak"])
    lines += [f"The shapes of {c.name}, the layup that bends most, over its last cycle:", "",
              f"![{c.name} small and large]({figure_shapes(c, d, out)})", ""]
    return lines


def figure_shapes(small: ResultCase, large: ResultCase, out: Path) -> str:
    """The fin's mid-line at the frames of the last cycle, seen in the ankle's frame (the heave
    and the pitch taken out): small beside large."""
    plt = _mpl()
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
    _save(fig, out / name)
    return name


def _pivot(cfg: dict) -> tuple:
    """The ankle in the fin frame of a resolved config (its `fin.pivot`, or the root's middle)."""
    from .config import build_case

    case = build_case(cfg, "<report>", default_name=str(cfg.get("name", "case")))
    return case.fin.pivot


def swimming_section(cases: list[ResultCase], studies: list[Path], out: Path) -> list[str]:
    """The layups ranked by efficiency and by net thrust (the strips and the plates apart, then
    side by side), the wakes, one cycle animated, C_T and efficiency against St from the swim
    studies of one key and the efficiency maps of those over speed and kick frequency; with
    large-deflection swims beside the linear ones, the two side by side."""
    cruise = [c for c in cases if _self_propelled(c)]
    large = [c for c in cases if c.swim is not None and _deflection(c) == "large" and c not in cruise]
    sw = [c for c in cases if c.swim is not None and _deflection(c) == "small" and c not in cruise] or large
    curves = [cv for cv in (study_swim_curves(p) for p in studies) if cv]
    maps = [mp for mp in (study_swim_map(p) for p in studies) if mp]
    cruising = [cv for cv in (study_cruise_curve(p) for p in studies) if cv]
    if not sw and not curves and not maps and not cruise and not cruising:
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


def is_study(path: Path) -> bool:
    """A folder made by fin sweep or fin optimize."""
    return Path(path).is_dir() and (Path(path) / "designs.csv").exists()


def write_study_report(study_dir: str | Path, out_dir: str | Path) -> Path:
    """out_dir/README.md of a sweep or an optimisation: its designs table with units, the failed
    designs and why, the plots of each metric against each varied key, the Pareto set."""
    import shutil

    import pandas as pd

    src, out = Path(study_dir), Path(out_dir)
    files.check_writable(out, directory=True)
    df = pd.read_csv(src / "designs.csv", keep_default_na=False)
    units = dict(pd.read_csv(src / "columns.csv", keep_default_na=False)[["column", "units"]].values) \
        if (src / "columns.csv").exists() else {}
    info = yaml.safe_load((src / "study.yaml").read_text()) if (src / "study.yaml").exists() else {}
    kind = "optimisation" if "optimize" in info else "sweep"
    ok = df[df.status == "ok"]
    lines = [f"# fincli {kind}: {src}", "",
             f"Study file `{info.get('study', '?')}`, base case `{info.get('base', '?')}`, analyses "
             f"{', '.join(info.get('analyses', []))}. {len(df)} designs: {len(ok)} ok, {len(df) - len(ok)} failed.", ""]
    shown = [c for c in df.columns if c not in ("error",)]
    head = [f"{c} [{units[c]}]" if units.get(c) else c for c in shown]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(shown)]
    for _, r in df.iterrows():
        cells = [("beyond (see below)" if r[c] else "") if c == "flags" else
                 (f"{v:.5g}" if isinstance(v, float) else str(v)) for c, v in ((c, r[c]) for c in shown)]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    bad = df[df.status != "ok"]
    if len(bad):
        lines += ["## Failed designs", ""] + [f"- `{r['id']}`: {r['error']}" for _, r in bad.iterrows()] + [""]
    beyond = df[(df.status == "ok") & (df["flags"] != "")] if "flags" in df.columns else df.iloc[:0]
    if len(beyond):
        lines += ["## Designs beyond the model's range", "",
                  f"{len(beyond)} of the ok designs (their rows' `flags`):", ""] \
            + [f"- `{r['id']}`: {r['flags']}" for _, r in beyond.iterrows()] + [""]
    pngs = sorted((src / "plots").glob("*.png")) if (src / "plots").exists() else []
    if (src / "pareto.csv").exists():
        front = pd.read_csv(src / "pareto.csv")
        lines += ["## Pareto set", "", f"{len(front)} feasible, non-dominated designs: "
                  + ", ".join(f"`{i}`" for i in front["id"]) + f" (cases in `{src / 'best'}`).", ""]
        if (src / "pareto.png").exists():
            pngs = [src / "pareto.png"] + pngs
    if pngs:
        lines += ["## Metrics against the varied keys", ""]
        for p in pngs:
            with files.atomic(out / p.name) as tmp:
                shutil.copyfile(p, tmp)
            lines += [f"![{p.stem}]({p.name})", ""]
    readme = out / "README.md"
    files.write_bytes(readme, "\n".join(lines).encode())
    return readme
