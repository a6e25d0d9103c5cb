"""The study report: our tables and figures beside the paper's (markdown + PNG).

`write_report(paths, out_dir)` reads complete result files, groups the cases into families by
the first letter of their name (A: first ply along the fin, B: first ply spanwise) and the
number of plies, and writes `out_dir/README.md` with the frequency tables next to the paper's
Tables 1-4, the order of the layups by f_1, the 5-ply water mode shapes (paper Fig. 2), the
thrust / lift / moment histories (Figs. 3-8), the A-5L pressure field (Fig. 9) and a
per-cycle summary. `write_study_report(folder, out_dir)` writes one sweep's or optimisation's.

One module per part of the report: `cases` (the result files read), `plots` (figures written
atomically), `frequencies`, `dynamics`, `swimming` (with `swim`, `cruise`, `large` and `wakes`) and `study`.
"""

from __future__ import annotations

from pathlib import Path

from .. import files
from ..dynamic import LARGE_DEFLECTION
from ..results import ResultError, solver_description
from .cases import ResultCase, is_free, is_self_propelled, is_study, paper_tables, swim_deflection
from .dynamics import figure_histories, figure_pressure_snapshots, summary_table
from .frequencies import figure_mode_shapes, figure_plate_modes, frequency_tables, mesh_check_notes, two_d_and_three_d
from .study import write_study_report
from .swimming import swimming_section

__all__ = ["is_study", "write_report", "write_study_report"]


def write_report(paths: list[str | Path], out_dir: str | Path) -> Path:
    """Write out_dir/README.md and its figures from result files (and study folders of swims, for
    the Swimming section); returns the README path."""
    out = Path(out_dir)
    studies = [Path(p) for p in paths if is_study(Path(p))]
    every = [ResultCase(p) for p in paths if not is_study(Path(p))]
    if not every and not studies:
        raise ResultError("no result files given")
    cases = [c for c in every if c.modal or c.dynamic
             or (swim_deflection(c) == "small" and not is_self_propelled(c) and not is_free(c))] or every
    # (the large swims, the self-propelled ones and the free wakes aside: the Swimming section takes them)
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
