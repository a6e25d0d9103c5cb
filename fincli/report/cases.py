"""The result files a report reads (`ResultCase`), the paper's tables, and what every section asks of a case."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
import re

import numpy as np
import yaml

from ..results import open_result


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



def fin_modes(c: ResultCase, medium: str) -> np.ndarray:
    m = c.modal[medium]
    if medium == "water":
        return m["frequency"][m["fin_energy_fraction"] > 0.5]
    return m["frequency"]



def is_self_propelled(c: ResultCase) -> bool:
    return c.swim is not None and bool(c.swim["attrs"].get("self_propelled", False))



def is_free(c: ResultCase) -> bool:
    """A swim whose wake was free (moved by the velocity it and the fin induce)."""
    return c.swim is not None and str(c.swim["attrs"].get("wake", "prescribed")) == "free"


def swim_deflection(c: ResultCase) -> str:
    return str(c.swim["attrs"].get("deflection", "small")) if c.swim is not None else "small"



def is_study(path: Path) -> bool:
    """A folder made by fin sweep or fin optimize."""
    return Path(path).is_dir() and (Path(path) / "designs.csv").exists()



def rank_key(value: float) -> tuple:
    """Largest first, a NaN (no efficiency: a drag, or power from the water) last."""
    return (not np.isfinite(value), -value if np.isfinite(value) else 0.0)
