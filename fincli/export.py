"""ParaView export: mode shapes and dynamic snapshots as VTU files with .pvd collections.

Two meshes per file set: the fin (P2, 6-node triangles, displacement [m]; for a 3D fin the
plate's quadrilaterals with its mid-plane displacement) and the water (P1 triangles, pressure
[Pa]). 2D vectors are padded to three components so ParaView can warp.
meshio writes the VTU files (binary, compressed); the .pvd collections are written here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import files
from .results import open_result


def _pad3(u: np.ndarray) -> np.ndarray:
    """Points (n, 2) or (n, 3) as (n, 3): a 2D model's in its plane z = 0."""
    return u if u.shape[1] == 3 else np.concatenate([u, np.zeros((len(u), 1))], axis=1)


def _write_pvd(path: Path, entries: list[tuple[float, str]]) -> None:
    rows = "\n".join(f'    <DataSet timestep="{t:.9g}" part="0" file="{f}"/>' for t, f in entries)
    files.write_bytes(path, ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                             f"{rows}\n  </Collection>\n</VTKFile>\n").encode())


def _write_vtu(mesh, path: Path) -> None:
    """meshio writes the file under a temporary name (`files.atomic`; its extension says VTU)."""
    with files.atomic(path) as tmp:
        mesh.write(tmp)


def export(result: str | Path, out_dir: str | Path) -> list[Path]:
    """Write VTU/PVD files for every mode and snapshot in `result`; returns the .pvd paths."""
    import meshio

    out = Path(out_dir)
    with open_result(result):                     # a result that cannot be read makes no folder
        pass
    files.check_writable(out, directory=True)
    written = []
    with open_result(result) as f:
        name = str(f.attrs["name"])
        m = f["mesh"]
        if m.attrs.get("model") == "3d":           # a plate: MITC4 quadrilaterals in y = 0
            fin_pts = m["fin_nodes"][()]
            fin_cells = [("quad", m["fin_elements"][()])]
            ply = m["fin_element_region"][()]
            has_p = "water_points" in m               # the pool's tetrahedra, the plate's nodes doubled
            if has_p:
                w_pts, w_cells = m["water_points"][()], [("tetra", m["water_tets"][()])]
        else:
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
            fm = meshio.Mesh(fin_pts, fin_cells, point_data={"displacement [m]": u if u.shape[1] == 3 else _pad3(u)},
                             cell_data={"ply": [ply]})
            fn = out / f"{stem}_fin.vtu"
            _write_vtu(fm, fn)
            files.append(fn.name)
            if has_p and p is not None:
                wm = meshio.Mesh(w_pts, w_cells, point_data={"pressure [Pa]": p})
                wn = out / f"{stem}_water.vtu"
                _write_vtu(wm, wn)
                files.append(wn.name)
            return files

        def write_series(stem, keys, u, p):
            """One VTU pair per entry, and a .pvd per part with `keys` as its timesteps."""
            entries = {"fin": [], "water": []}
            for k, key in enumerate(keys):
                files = write_pair(f"{stem}_{k + 1:05d}", u[k], None if p is None else p[k])
                for part, fname in zip(("fin", "water"), files):
                    entries[part].append((key, fname))
            for part, ent in entries.items():
                if ent:
                    pvd = out / f"{stem}_{part}.pvd"
                    _write_pvd(pvd, ent)
                    written.append(pvd)

        for medium in f.get("modal", {}):
            g = f["modal"][medium]   # the .pvd "timestep" of a mode is its frequency [Hz]
            write_series(f"{name}_{medium}_mode", g["frequency"][()], g["u"], g["p"] if "p" in g else None)
        if "dynamic" in f:
            s = f["dynamic/snapshots"]
            write_series(f"{name}_dynamic", s["time"][()], s["u"], s["p"] if "p" in s else None)
        if "swim" in f:
            written += _swim_frames(f["swim/wake"], out, f"{name}_swim")
    return written


def _swim_frames(w, out: Path, stem: str) -> list[Path]:
    """The swim's frames: the fin's mid-line (a polyline; a plate's outline beside it) and the
    wake's vortices (points with their circulation; a plate's: its rings' centres), one VTU pair
    a frame in the swimmer's frame (the stream along +x)."""
    import meshio

    times, off, pos, gam, fins = (w[k][()] for k in ("time", "offsets", "positions", "strengths", "fin"))
    outline = w["outline"][()] if "outline" in w else None
    entries = {"fin": [], "wake": []}
    for i, t in enumerate(times):
        line = _pad3(fins[i])
        n = len(line)
        seg = np.stack([np.arange(n - 1), np.arange(1, n)], 1)
        if outline is not None:                     # a plate: its outline too (a closed polyline)
            m = len(outline[i])
            line = np.vstack([line, outline[i]])
            seg = np.vstack([seg, n + np.stack([np.arange(m - 1), np.arange(1, m)], 1)])
        fm = meshio.Mesh(line, [("line", seg)])
        fn = out / f"{stem}_{i + 1:05d}_fin.vtu"
        _write_vtu(fm, fn)
        entries["fin"].append((t, fn.name))
        p = pos[off[i]:off[i + 1]]
        wm = meshio.Mesh(_pad3(p), [("vertex", np.arange(len(p))[:, None])],
                         point_data={"circulation [m^2/s]": gam[off[i]:off[i + 1]]})
        wn = out / f"{stem}_{i + 1:05d}_wake.vtu"
        _write_vtu(wm, wn)
        entries["wake"].append((t, wn.name))
    written = []
    for part, ent in entries.items():
        pvd = out / f"{stem}_{part}.pvd"
        _write_pvd(pvd, ent)
        written.append(pvd)
    return written
