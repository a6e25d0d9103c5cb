"""The HDF5 result layout (docs/reference.md): written atomically, read back.

    /                     attrs: software, version, format, created (ISO 8601), complete, name
    /config               the resolved config, YAML text
    /mesh/                what the model holds (`System.mesh_arrays`; attribute `model`), for the
                          2D strip: points (n, 2) mesh vertices [m]; triangles (m, 3); region (m,)
                          0 water, i ply i; fin_nodes (nn, 2) P2 nodes of the fin [m]; fin_elements
                          (ne, 6); pressure_nodes (npn,) index into /mesh/points of each pressure
                          node (the 3D plate's: README)
    /modal/<medium>/      frequency [Hz], omega2 [rad^2/s^2], fin_energy_fraction [1],
                          residual [1], u (k, nn, 2) [m], p (k, npn) [Pa] (water media);
                          with absorbing sides also damping_ratio [1], u_imag, p_imag
    /dynamic/             time [s], pitch [rad], heave [m], thrust, lift [N/m], moment [N m/m],
                          force_x_pool, force_y_pool [N/m], tip_displacement (nt, 2) [m],
                          snapshots/{time, u, p}; attrs: per-cycle summary, solver (reduced |
                          full), basis_size, error_estimate (reduced: the change against a larger
                          basis, relative to each series' peak; full: NaN)
    /static/              u (nn, 2) [m], tip_displacement (2,) [m], tip_rotation [rad],
                          root_reaction (3,) [N/m, N/m, N m/m]; attrs: the loads, load_work,
                          strain_energy [J/m]

A writer builds the file in memory and writes it to a temporary file beside the target,
renamed over the target only when everything is written, with `complete` set last: a crash,
Ctrl-C or a full disk leaves the earlier result untouched. Groups of an earlier complete result of the same config that this run
does not write (the modal results when `fin dynamic` runs, and the other way round) are
carried over when the model they were computed on (fin, materials, section, water, pool,
mesh) is the same; each group keeps the config of the run that made it in its `config` attribute.
"""

from __future__ import annotations

import datetime as _dt
import os
from pathlib import Path

import h5py
import numpy as np
import yaml

from . import __version__, files

FORMAT = 1
MODEL_KEYS = ("fin", "materials", "section", "water", "pool", "mesh")


def same_model(config_a: str, config_b: str) -> bool:
    """Do two resolved configs (YAML text) describe the same fin, water and mesh?"""
    a, b = yaml.safe_load(config_a), yaml.safe_load(config_b)
    return all(a.get(k) == b.get(k) for k in MODEL_KEYS)


class ResultError(RuntimeError):
    """A result file that cannot be used (missing, not ours, incomplete)."""


def _dataset(g, name, data, units, compress=False, **attrs):
    """A dataset with its units. `compress`: gzip for large integer arrays (the mesh's
    connectivity shrinks several times); floating-point fields are stored as they are (on the
    A-5L snapshots gzip saved 20 % of 85 MB for 1.4 s of a 2.5 s run)."""
    data = np.asarray(data)
    kw = ({"compression": "gzip", "compression_opts": 4, "shuffle": True}
          if compress and data.size > 1024 and data.dtype.kind in "iub" else {})
    d = g.create_dataset(name, data=data, **kw)
    d.attrs["units"] = units
    for k, v in attrs.items():
        d.attrs[k] = v
    return d


def estimate_size(sys_, modes: int = 0, media=(), steps: int = 0, snapshots: int = 0, old=None) -> int:
    """Roughly the bytes of a result file: the mesh, the mode shapes of each medium, the
    histories and the field snapshots (`System.result_sizes`), and what would be carried over
    from an earlier file `old` (bounded by its size)."""
    mesh, field = sys_.result_sizes()
    shapes = sum(modes * field * (2 if md == "water" and sys_.B is not None else 1) for md in media)
    carried = Path(old).stat().st_size if old is not None and Path(old).exists() else 0
    return mesh + shapes + 8 * 12 * (steps + 1) + snapshots * field + carried


class ResultWriter:
    """Context manager: `with ResultWriter(path, case) as w: w.mesh(sys); w.modal(res, sys)`.

    The file is built in memory (HDF5's core driver, no backing store) and written to disk in
    one piece at the end (`files.write_bytes`: a temporary file beside the target, renamed
    over it when complete). HDF5 itself never touches the disk, so a full disk or a file
    system gone read-only is one `WriteError` with no HDF5 object left on a dead file.
    """

    _count = 0

    def __init__(self, path: str | Path, case):
        self.path = Path(path)
        self.case = case
        self.f: h5py.File | None = None

    def __enter__(self):
        ResultWriter._count += 1
        self.f = h5py.File(f"fincli-result-{os.getpid()}-{ResultWriter._count}", "w", driver="core",
                           backing_store=False, block_size=1 << 22)
        a = self.f.attrs
        a["software"] = "fincli"
        a["version"] = __version__
        a["format"] = FORMAT
        a["created"] = _dt.datetime.now(_dt.timezone.utc).astimezone().isoformat(timespec="seconds")
        a["name"] = self.case.name
        a["complete"] = False
        self.f.create_dataset("config", data=self.case.resolved_yaml())
        return self

    def __exit__(self, exc_type, exc, tb):
        image = None
        try:
            if exc_type is None:
                self._carry_over()
                self.f.attrs["complete"] = True
                self.f.flush()
                image = self.f.id.get_file_image()
        finally:
            self.f.close()
        if image is not None:
            files.write_bytes(self.path, image)
        return False

    @property
    def size(self) -> int:
        """Bytes written so far (the in-memory file's size)."""
        return self.f.id.get_filesize()

    def _carry_over(self):
        """Copy what this run did not write (/dynamic, /modal, modal media, /static, /swim) from an
        earlier complete result of the same model, and the /mesh arrays this run's system does not
        hold (a swim's fin in air writes no water nodes, on which the modes' pressures live)."""
        if not self.path.exists():
            return
        try:
            with h5py.File(self.path, "r") as old:
                if not old.attrs.get("complete", False):
                    return
                if not same_model(old["config"][()].decode(), self.case.resolved_yaml()):
                    return
                for g in ("modal", "dynamic", "static", "swim"):
                    if g not in old:
                        continue
                    if g not in self.f:
                        old.copy(old[g], self.f, name=g)
                    elif g == "modal":
                        for medium in old["modal"]:
                            if medium not in self.f["modal"]:
                                old.copy(old["modal"][medium], self.f["modal"], name=medium)
                if "mesh" in old and "mesh" in self.f:
                    new = self.f["mesh"]
                    for name in old["mesh"]:
                        if name not in new:
                            old.copy(old["mesh"][name], new, name=name)
                    for k, v in old["mesh"].attrs.items():
                        if k not in new.attrs:
                            new.attrs[k] = v
        except (OSError, KeyError):
            return

    def mesh(self, sys_):
        """/mesh: what the model says it holds (`System.mesh_arrays`, `mesh_attrs`)."""
        g = self.f.create_group("mesh")
        for name, (data, units, desc) in sys_.mesh_arrays().items():
            _dataset(g, name, data, units, True, **({} if desc is None else {"description": desc}))
        for k, v in sys_.mesh_attrs().items():
            g.attrs[k] = v

    def modal(self, res, sys_):
        g = self.f.require_group("modal").create_group(res.medium)
        g.attrs["config"] = self.case.resolved_yaml()
        _dataset(g, "frequency", res.frequency, "Hz")
        _dataset(g, "omega2", res.omega2, "rad^2/s^2")
        _dataset(g, "fin_energy_fraction", res.fin_energy_fraction, "1",
                 description="u^T K u / (u^T K u + p^T Q p); a fin mode above 0.5")
        _dataset(g, "residual", res.residual, "1", description="normwise backward error")
        _dataset(g, "u", sys_.expand_u(res.u), "m", True,
                 description="mode shapes on /mesh/fin_nodes, u^T M u + p^T H p / omega^4 = 1")
        for name, (data, units, desc) in sys_.mode_fields(res.u).items():
            _dataset(g, name, data, units, True, description=desc)
        if res.p is not None:
            _dataset(g, "p", sys_.expand_p(res.p), "Pa", True, description="on /mesh/pressure_nodes")
        if res.damping_ratio is not None:
            _dataset(g, "damping_ratio", res.damping_ratio, "1",
                     description="absorbing sides: -Re(lambda)/|lambda|; frequency is |lambda|/2pi; 1 = overdamped")
            _dataset(g, "u_imag", sys_.expand_u(res.u_imag), "m", True)
            _dataset(g, "p_imag", sys_.expand_p(res.p_imag), "Pa", True)
        if res.mesh_change is not None:
            r = res.mesh_check["refine"]
            _dataset(g, "mesh_change", res.mesh_change, "1",
                     description=f"relative change of each frequency with every element size divided by {r:g} "
                                 "(fin modes matched to fin modes, pool modes to pool modes, by rank)")
            g.attrs["mesh_check_refine"] = r
            g.attrs["mesh_check_dofs"] = res.mesh_check["dofs"]
        for k, v in res.timings.items():
            g.attrs[f"time_{k}"] = v
        if res.applications is not None:
            g.attrs["operator_applications"] = res.applications

    def static(self, res):
        g = self.f.create_group("static")
        g.attrs["config"] = self.case.resolved_yaml()
        for name, (units, desc) in res.units.items():
            _dataset(g, name, getattr(res, name), units, description=desc)
        g.attrs["load_work"] = res.load_work
        g.attrs["strain_energy"] = res.strain_energy
        for k, v in res.loads.items():
            g.attrs[k] = v

    def dynamic(self, out: dict, summary: dict, attrs: dict):
        g = self.f.create_group("dynamic")
        g.attrs["config"] = self.case.resolved_yaml()
        units = {"time": "s", "pitch": "rad", "heave": "m", "tip_displacement": "m", **out["units"]}
        for k, u in units.items():
            _dataset(g, k, out[k], u, True)
        s = g.create_group("snapshots")
        _dataset(s, "time", out["snap_time"], "s")
        _dataset(s, "u", out["snap_u"], "m", True, description="on /mesh/fin_nodes, fin frame")
        if out.get("snap_p") is not None:
            _dataset(s, "p", out["snap_p"], "Pa", True, description="on /mesh/pressure_nodes")
        for k, v in summary.items():
            g.attrs[k] = v
        for k, v in attrs.items():
            g.attrs[k] = v


    def swim(self, out: dict, attrs: dict, units: dict):
        """/swim: the histories of every step, the wake and the fin at frames of the last cycle,
        and the summary in the attributes."""
        g = self.f.create_group("swim")
        g.attrs["config"] = self.case.resolved_yaml()
        h = out["histories"]
        F, Mu, P = units["force"], units["moment"], units["power"]
        series = [
            ("time", "s", "every step, from the start at rest"), ("heave", "m", "the ankle's, across the stream"),
            ("pitch", "rad", "the ankle's, counter-clockwise"),
            ("thrust", F, "-R_x, along the swimming direction (the leading-edge suction included when on)"),
            ("suction", F, "the leading-edge suction's share of the thrust"),
            ("friction", F, "skin friction on both faces (swim.friction), constant"),
            ("lift", F, "R_y, across the stream"), ("moment", Mu, "about the ankle's axis, counter-clockwise"),
            ("power", P, "the rate of work the fin does on the water (its cycle mean: the ankle's)"),
            ("incidence", "rad", "the stream's angle to the chord at the leading edge (rigid motion)"),
            ("tip_displacement", "m", "(x, y) of the tip's elastic displacement, fin frame"),
            ("tip_y", "m", "the tip's position across the stream (rigid and elastic)")]
        three_d = {"side_force": (F, "R_z, along the span"), "roll_moment": (Mu, "M_x, about the stream's axis"),
                   "yaw_moment": (Mu, "M_y, about the heave's axis")}
        series += [(k, *three_d[k]) for k in out["series"] if k in three_d]
        for name, u, desc in series:
            _dataset(g, name, out["trailing_edge_y"] if name == "tip_y" else h[name], u, True, description=desc)
        fr = out["frames"]
        w = g.create_group("wake")
        _dataset(w, "time", [f["time"] for f in fr], "s", description="frames over the last cycle")
        _dataset(w, "offsets", np.cumsum([0] + [len(f["strength"]) for f in fr]), "1",
                 description="frame i's vortices are rows offsets[i]:offsets[i+1]")
        _dataset(w, "positions", np.concatenate([f["wake"] for f in fr]), "m", True,
                 description="(x, y) of the wake's vortex elements (3D: (x, y, z) of its rings' centres), the "
                             "stream along +x")
        _dataset(w, "strengths", np.concatenate([f["strength"] for f in fr]), "m^2/s", True,
                 description="circulation of each element (2D: clockwise; 3D: each ring's, positive as on a "
                             "plate lifting along +y)")
        _dataset(w, "fin", np.array([f["fin"] for f in fr]), "m", True,
                 description="the fin's mid-line (deflected) at each frame (3D: at the root's mid-span)")
        if "outline" in fr[0]:
            _dataset(w, "outline", np.array([f["outline"] for f in fr]), "m", True,
                     description="the planform's outline (rigid motion) at each frame")
        for k, v in attrs.items():
            g.attrs[k] = v


def mesh_error_factor(refine: float, order: float) -> float:
    """A mesh's own error over the change (`mesh_change`) its mesh check shows, at a convergence
    order p: e(h) = C h^p, so e(h) - e(h / r) = e(h) (1 - r^-p)."""
    return 1.0 / (1.0 - refine ** -order)


def solver_description(attrs) -> str:
    """'reduced solver, 24 vectors, error estimate 1.9e-06' or 'full solver, 105321 dofs'."""
    solver = attrs.get("solver", "full")
    if solver == "reduced":
        return (f"reduced solver, {int(attrs['basis_size'])} vectors, error estimate "
                f"{float(attrs['error_estimate']):.1e} of each series' peak")
    size = attrs.get("basis_size")
    return "full solver" + (f", {int(size)} dofs" if size is not None else "")


def open_result(path: str | Path) -> h5py.File:
    """Open a complete fincli result for reading; a clear error otherwise."""
    path = Path(path)
    if not path.exists():
        raise ResultError(f"{path}: no such result file")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise ResultError(f"{path}: not an HDF5 file") from None
    if f.attrs.get("software") != "fincli":
        f.close()
        raise ResultError(f"{path}: not a fincli result")
    if not f.attrs.get("complete", False):
        f.close()
        raise ResultError(f"{path}: incomplete result (the run that wrote it did not finish); run it again")
    return f


def describe(path: str | Path) -> str:
    """A plain-text account of a result file (for `fin show`)."""
    with open_result(path) as f:
        a = f.attrs
        lines = [f"{path}: case {a['name']}, written by fincli {a['version']} on {a['created']}"]
        m = f["mesh"]
        if m.attrs.get("model") == "3d":
            lines.append(f"  mesh (3D plate): {len(m['fin_nodes'])} nodes, {len(m['fin_elements'])} MITC4 "
                         f"quadrilaterals, {len(m.attrs['regions'])} laminate regions")
        else:
            lines.append(f"  mesh: {len(m['points'])} vertices, {len(m['triangles'])} triangles, "
                         f"{len(m['fin_nodes'])} fin P2 nodes")
        for medium in f.get("modal", {}):
            g = f["modal"][medium]
            fr = g["frequency"][()]
            share = g["fin_energy_fraction"][()]
            cells = [f"{x:.4g}" + ("" if s > 0.5 else " (pool)") for x, s in zip(fr, share)]
            lines.append(f"  modal/{medium} [Hz]: " + ", ".join(cells))
            if "mesh_change" in g:
                ch = g["mesh_change"][()]
                lines.append(f"    mesh change (every element size / {g.attrs['mesh_check_refine']:g}): "
                             + ", ".join(f"{100 * c:+.2f} %" for c in ch))
        if "static" in f and f["static/tip_displacement"].shape == (3,):
            g = f["static"]
            ux, uy, uz = g["tip_displacement"][()]
            lines.append(f"  static (3D; tip force [{', '.join(f'{v:g}' for v in g.attrs['tip_force'])}] N, tip moment "
                         f"{g.attrs['tip_moment']:g} N m, pressure {g.attrs['pressure']:g} Pa): tip ({ux * 1e3:.4g}, "
                         f"{uy * 1e3:.4g}, {uz * 1e3:.4g}) mm; root reaction "
                         + ", ".join(f"{v:.4g}" for v in g["root_reaction"][()]))
        elif "static" in f:
            g = f["static"]
            ux, uy = g["tip_displacement"][()]
            rx, ry, mz = g["root_reaction"][()]
            lines.append(f"  static (tip force [{', '.join(f'{v:g}' for v in g.attrs['tip_force'])}] N/m, pressure {g.attrs['pressure']:g} Pa, "
                         f"gravity {'on' if g.attrs['gravity'] else 'off'}): tip ({ux * 1e3:.4g}, {uy * 1e3:.4g}) mm, "
                         f"rotation {g['tip_rotation'][()]:.4g} rad; root reaction ({rx:.4g}, {ry:.4g}) N/m, "
                         f"{mz:.4g} N m/m")
        if "swim" in f:
            g, a = f["swim"], f["swim"].attrs
            F, P = g["thrust"].attrs["units"], g["power"].attrs["units"]
            lines.append(f"  swim at {a['speed']:g} m/s ({a['cycles']} cycles of {a['steps_per_cycle']} steps, wake "
                         f"{a['wake']}): thrust {a['mean_thrust']:.4g} {F} (suction {a['mean_suction']:.4g}), friction "
                         f"{a['friction']:.4g}, net {a['net_thrust']:.4g} {F}; power {a['mean_power']:.4g} {P}; "
                         f"efficiency {a['efficiency']:.4f}{'' if a.get('regime', 'propulsion') == 'propulsion' else ' (' + a['regime'] + ')'}; St {a['strouhal']:.3f}, k {a['reduced_frequency']:.3f}; "
                         f"cycle error {a['error_estimate']:.1e}")
        if "dynamic" in f:
            g = f["dynamic"]
            t = g["time"][()]
            lines.append(f"  dynamic: {len(t) - 1} steps to {t[-1]:.4g} s, {g.attrs.get('scheme', '?')}, "
                         f"start {g.attrs.get('start', '?')}, {len(g['snapshots/time'])} snapshots")
            lines.append(f"    {solver_description(g.attrs)}")
            if "mesh_check_refine" in g.attrs:
                lines.append(f"    mesh check (every element size / {g.attrs['mesh_check_refine']:g}), largest change "
                             "of a per-cycle peak: " + ", ".join(
                                 f"{q} {100 * np.abs(g.attrs[f'mesh_change_{q}_peak']).max():.3g} %"
                                 for q in ("thrust", "lift", "moment", "tip")))
            for q in ("thrust", "lift", "moment", "side_force", "roll_moment", "yaw_moment"):
                if q not in g:
                    continue
                y, u = g[q][()], g[q].attrs["units"]
                lines.append(f"    {q:<7} mean {y.mean():>10.4g}  peak {y[np.argmax(np.abs(y))]:>10.4g}  "
                             f"rms {np.sqrt(np.mean(y ** 2)):>10.4g} {u}")
    return "\n".join(lines)
