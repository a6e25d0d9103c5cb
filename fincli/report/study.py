"""The report of one sweep or optimisation folder."""

from __future__ import annotations

from pathlib import Path

import yaml

from .. import files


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
