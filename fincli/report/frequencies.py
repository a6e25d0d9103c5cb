"""The frequency section: our f_1 ... f_n beside the paper's Tables 1-4, the mesh check's notes,
the 2D / 3D comparison and the mode shapes (paper Fig. 2).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..results import mesh_error_factor
from .cases import FAMILIES, ResultCase, fin_modes
from .plots import fin_outline, pyplot, save


def _order(values: dict) -> str:
    """'3L > 5L > 4L > 2L' from {n_plies: f1}."""
    return " > ".join(f"{n}L" for n, _ in sorted(values.items(), key=lambda kv: -kv[1]))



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
    refines = sorted({float(m["mesh_check_refine"]) for _, _, m in checked})
    lines = ["## Mesh check", "",
             "Each checked case was solved again with every element size divided by the stated factor (fin_size "
             "and far_size, and in 3D the growth rates of the pool's elements); the change of each frequency is "
             f"in the tables above. Fin modes that move by more than {MESH_FLAG:.0%} (bold there) are not "
             "converged to that level: refine the mesh before reading them to more digits. A change is not the "
             "error of the case's mesh: at refinement r and convergence order p it is 1 - r^-p of it, so the error "
             "is " + "; ".join(f"{mesh_error_factor(r, 2):.2g} (second order) to {mesh_error_factor(r, 1):.2g} (first "
                               f"order) times the change at r = {r:g}" for r in refines)
             + " (the 3D pool's wet modes converge at order 1.6-1.7: README, \"Convergence at the edges\").", ""]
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
                ours_f1[c.n_plies] = fin_modes(c, medium)[0]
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
    plt = pyplot()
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
    save(fig, path)
    return path.name, kinds, freqs



def figure_mode_shapes(c: ResultCase, out: Path) -> str | None:
    if "water" not in c.modal or "u" not in c.modal["water"]:
        return None
    plt = pyplot()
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
        fin_outline(ax, c, u, scale)
        ax.set_xlim(x0 - 0.3, x1 + 0.3)
        ax.set_ylim(y0 - 0.35, y0 + 0.35)
        ax.set_aspect("equal")
        kind = "fin" if m["fin_energy_fraction"][j] > 0.5 else "pool"
        ax.set_title(f"mode {j + 1}: {m['frequency'][j]:.2f} Hz ({kind})", fontsize=9)
        ax.set_xlabel("x [m]", fontsize=8)
        ax.set_ylabel("y [m]", fontsize=8)
    fig.suptitle(f"{c.name} in water: mode shapes (exaggerated) and pressure (red +, blue -)")
    path = out / f"modes_{c.name}_water.png"
    save(fig, path)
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
        return float(fin_modes(c, medium)[0]) if c is not None and medium in c.modal else None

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
