"""ParaView export: mode shapes and dynamic snapshots as VTU files with .pvd collections.

Two meshes per file set: the fin (P2, 6-node triangles, displacement [m]) and the water (P1
triangles, pressure [Pa]). Vectors are padded to three components so ParaView can warp.
meshio writes the VTU files (binary, compressed); the .pvd collections are written here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .results import open_result


def _pad3(u: np.ndarray) -> np.ndarray:
    return np.concatenate([u, np.zeros((len(u), 1))], axis=1)


def _write_pvd(path: Path, entries: list[tuple[float, str]]) -> None:
    rows = "\n".join(f'    <DataSet timestep="{t:.9g}" part="0" file="{f}"/>' for t, f in entries)
    path.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                    f"{rows}\n  </Collection>\n</VTKFile>\n")


def export(result: str | Path, out_dir: str | Path) -> list[Path]:
    """Write VTU/PVD files for every mode and snapshot in `result`; returns the .pvd paths."""
    import meshio

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    with open_result(result) as f:
        name = str(f.attrs["name"])
        m = f["mesh"]
        fin_pts = _pad3(m["fin_nodes"][()])
        fin_cells = [("triangle6", m["fin_elements"][()])]
        ply = m["fin_element_ply"][()]
        has_p = "pressure_nodes" in m
        if has_p:
            pn = m["pressure_nodes"][()]
            pts = m["points"][()]
            wtri = m["triangles"][()][m["region"][()] == 0]
            remap = -np.ones(len(pts), np.int64)
            remap[pn] = np.arange(len(pn))
            w_pts = _pad3(pts[pn])
            w_cells = [("triangle", remap[wtri])]

        def write_pair(stem, u, p):
            files = []
            fm = meshio.Mesh(fin_pts, fin_cells, point_data={"displacement [m]": _pad3(u)},
                             cell_data={"ply": [ply]})
            fn = out / f"{stem}_fin.vtu"
            fm.write(fn)
            files.append(fn.name)
            if has_p and p is not None:
                wm = meshio.Mesh(w_pts, w_cells, point_data={"pressure [Pa]": p})
                wn = out / f"{stem}_water.vtu"
                wm.write(wn)
                files.append(wn.name)
            return files

        for medium in f.get("modal", {}):
            g = f["modal"][medium]
            freq = g["frequency"][()]
            entries = {"fin": [], "water": []}
            for k in range(len(freq)):
                p = g["p"][k] if "p" in g else None
                files = write_pair(f"{name}_{medium}_mode{k + 1:02d}", g["u"][k], p)
                entries["fin"].append((freq[k], files[0]))
                if len(files) > 1:
                    entries["water"].append((freq[k], files[1]))
            for part, ent in entries.items():
                if ent:
                    pvd = out / f"{name}_{medium}_modes_{part}.pvd"
                    _write_pvd(pvd, ent)   # "timestep" = frequency [Hz]
                    written.append(pvd)
        if "dynamic" in f:
            s = f["dynamic/snapshots"]
            t = s["time"][()]
            entries = {"fin": [], "water": []}
            for i in range(len(t)):
                p = s["p"][i] if "p" in s else None
                files = write_pair(f"{name}_dynamic_{i:05d}", s["u"][i], p)
                entries["fin"].append((t[i], files[0]))
                if len(files) > 1:
                    entries["water"].append((t[i], files[1]))
            for part, ent in entries.items():
                if ent:
                    pvd = out / f"{name}_dynamic_{part}.pvd"
                    _write_pvd(pvd, ent)
                    written.append(pvd)
    return written
