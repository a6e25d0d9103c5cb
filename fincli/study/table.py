"""The designs table of a study folder, its units, plots and Pareto set.

    DIR/designs.csv       one row per design: id, each varied key, status, error, window, metrics, time
    DIR/designs.parquet   the same, the units in each field's metadata
    DIR/columns.csv       column, units, description
    DIR/plots/<key>.png   each metric against each varied key
    DIR/pareto.csv        (fin optimize) the feasible non-dominated designs
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from .. import files
from .designs import METRICS

KEY_UNITS = {"length": "m", "thickness": "m", "angle": "deg", "frequency": "Hz", "heave_amplitude": "m",
             "pitch_amplitude": "deg", "phase": "deg", "duration": "s", "time_step": "s", "density": "kg/m3",
             "sound_speed": "m/s", "fin_size": "m", "far_size": "m", "depth": "m", "E": "Pa", "E1": "Pa",
             "E2": "Pa", "E3": "Pa", "G12": "Pa", "G13": "Pa", "G23": "Pa", "fiber_fraction": "1"}


def key_units(path: str) -> str:
    last = path.replace("]", "").split(".")[-1].split("[")[0]
    return KEY_UNITS.get(last, "")


def columns(keys: list, metrics: tuple) -> list[tuple[str, str, str]]:
    """(name, units, description) of every column, in order."""
    cols = [("id", "", "design id; DIR/cases/<id>.yaml is its case")]
    cols += [(k, key_units(k), "varied case key") for k in keys]
    cols += [("status", "", "ok or failed"), ("error", "", "why a design failed"),
             ("flags", "", "what puts an ok design beyond the model's range (a tip beyond its limit, a swim "
                           "without propulsion)")]
    if any(METRICS[m][1] == "dynamic" for m in metrics):
        cols.append(("window", "", "what thrust_mean, lift_rms, moment_rms are taken over: last cycle or whole run"))
    cols += [(m, METRICS[m][0], METRICS[m][2]) for m in METRICS if m in metrics]
    cols.append(("time", "s", "wall time of the design's evaluation"))
    return cols


def frame(rows: list[dict], cols):
    import pandas as pd

    names = [c[0] for c in cols]
    df = pd.DataFrame([{n: r.get(n, "" if n in ("error", "window", "flags") else math.nan) for n in names} for r in rows],
                      columns=names)
    return df.sort_values("id", kind="stable").reset_index(drop=True)


def write(out: Path, rows: list[dict], cols, parquet: bool = True) -> None:
    """designs.csv (and designs.parquet, columns.csv), each written atomically."""
    df = frame(rows, cols)
    files.write_bytes(out / "designs.csv", df.to_csv(index=False, float_format="%.12g").encode())
    if not parquet:
        return
    buf = io.StringIO()
    buf.write("column,units,description\n")
    for name, units, desc in cols:
        buf.write(f"{name},{units},\"{desc}\"\n")
    files.write_bytes(out / "columns.csv", buf.getvalue().encode())
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(df, preserve_index=False)
    fields = [f.with_metadata({"units": u, "description": d}) for f, (_, u, d) in zip(table.schema, cols)]
    table = table.cast(pa.schema(fields))
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    files.write_bytes(out / "designs.parquet", sink.getvalue().to_pybytes())


def read(out: Path) -> list[dict]:
    """The rows of an earlier designs.csv (for --resume)."""
    import pandas as pd

    df = pd.read_csv(out / "designs.csv", keep_default_na=False, na_values=[""])
    return [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
            for r in df.to_dict("records")]


def plots(out: Path, rows: list[dict], keys: list, metrics: tuple) -> list[Path]:
    """One PNG per varied key: each metric against it, failed designs left out."""
    from ..report.plots import pyplot, save

    ok = [r for r in rows if r.get("status") == "ok"]
    mets = [m for m in METRICS if m in metrics]
    written = []
    if not ok:
        return written
    plt = pyplot()
    for k in keys:
        fig, axes = plt.subplots(len(mets), 1, figsize=(6, 2.2 * len(mets)), sharex=True, squeeze=False,
                                 constrained_layout=True)
        x = [r[k] for r in ok]
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in x)
        xs = np.asarray(x, float) if numeric else np.asarray([str(v) for v in x])
        for ax, m in zip(axes[:, 0], mets):
            ax.plot(xs, [r.get(m, math.nan) for r in ok], "o", ms=4)
            ax.set_ylabel(f"{m} [{METRICS[m][0]}]", fontsize=8)
            ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel(f"{k}" + (f" [{key_units(k)}]" if key_units(k) else ""))
        fig.suptitle(f"metrics against {k} ({len(ok)} designs)", fontsize=10)
        safe = k.replace("[", "_").replace("]", "").replace(".", "_")
        path = out / "plots" / f"{safe}.png"
        written.append(save(fig, path))
    return written


def pareto(rows: list[dict], objectives: dict, feasible) -> list[dict]:
    """The designs that are ok, feasible and dominated by no other such design."""
    cand = [r for r in rows if r.get("status") == "ok" and feasible(r)
            and all(np.isfinite(float(r.get(m, math.nan))) for m in objectives)]
    sign = {m: (-1.0 if d == "max" else 1.0) for m, d in objectives.items()}   # minimise sign * value
    vals = np.array([[sign[m] * float(r[m]) for m in objectives] for r in cand])
    keep = []
    for i in range(len(cand)):
        dominated = np.any(np.all(vals <= vals[i], axis=1) & np.any(vals < vals[i], axis=1))
        if not dominated:
            keep.append(cand[i])
    return keep
