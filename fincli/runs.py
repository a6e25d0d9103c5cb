"""The analyses as library calls: mesh, assemble, solve, write. The CLI is a thin layer over these.

Each `run_*` takes a validated `Case`, returns what it computed and its phase timings, and
writes its result file atomically (`results.ResultWriter`).
"""

from __future__ import annotations

import io
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import dynamic as dyn
from . import files
from . import modal
from . import models
from . import reduced
from . import static as stat
from .config import Case, ConfigError, check_pool, with_values
from .geometry import get_mesh, mesh_key
from .model import System
from .results import ResultWriter, estimate_size


@dataclass
class Prepared:
    system: System
    mesh_reused: bool
    timings: dict = field(default_factory=dict)


def prepare(case: Case, mesh_dir: str | Path = "meshes", water: bool = True) -> Prepared:
    """Mesh (or reuse the stored meshes) of the case's model, assemble it, and order its dofs (the
    ordering is stored beside the mesh and reused with it). `reused`: the fin's mesh was."""
    t0 = time.perf_counter()
    if water:
        check_pool(case)                    # a plate's pool is checked where it is used
    kind = models.of(case)
    meshes, reused = {}, False
    for part in kind.parts(water):
        meshes[part], was = get_mesh(case, mesh_dir, part=part)
        reused = was if part == "fin" else reused
    t1 = time.perf_counter()
    sys_ = kind.assemble(case, meshes, water)
    t2 = time.perf_counter()
    _load_or_store_ordering(sys_, Path(mesh_dir) / f"{case.name}.order.npz", mesh_key(case))
    t3 = time.perf_counter()
    return Prepared(sys_, reused, {"mesh": t1 - t0, "assembly": t2 - t1, "ordering": t3 - t2})


def _load_or_store_ordering(sys_: System, path: Path, key: str) -> None:
    """The nested-dissection ordering depends on the mesh and on which dofs are free."""
    free_sides = sorted(k for k, v in sys_.case.pool.boundaries.items() if v == "free")
    tag = f"{key}:{sys_.n_u}:{sys_.n_p}:{','.join(free_sides)}:{sys_.has_water}"
    try:
        with np.load(path) as z:
            if str(z["tag"]) == tag:
                sys_.set_order(z["coupled"])
                return
    except (OSError, KeyError, ValueError):
        pass
    perm = sys_.cached_order()
    buf = io.BytesIO()
    np.savez(buf, tag=np.array(tag), coupled=perm)
    try:
        files.write_bytes(path, buf.getvalue())
    except files.WriteError as e:
        if e.no_space:
            raise
        # A read-only mesh folder (a shared mesh cache) costs only the time to order again.


def run_mesh(case: Case, mesh_dir: str | Path = "meshes") -> dict:
    t0 = time.perf_counter()
    mesh, reused = get_mesh(case, mesh_dir)
    info = mesh.summary()
    info["mesh"] = mesh
    info["reused"] = reused
    info["time"] = time.perf_counter() - t0
    info["path"] = str(Path(mesh_dir) / f"{case.name}.msh")
    return info


def _space(output, needed: int, warn) -> None:
    """Warn before the solve when the result clearly cannot fit on its file system."""
    msg = files.space_warning(output, needed)
    if msg and warn:
        warn(msg)


def linear_only(case: Case, what: str) -> None:
    """The pool model stays linear: `fin.deflection: large` is refused, with why and where to go."""
    if case.fin.deflection == "large":
        raise ConfigError(case.source, "fin.deflection", f"large: {what} stays linear (the pool's water is meshed "
                                                         "around the undeformed fin, and its modes are small "
                                                         "vibrations); fin static and fin swim take large "
                                                         "deflection (--deflection small here)")


def run_modal(case: Case, media: tuple[str, ...], modes: int, output: str | Path,
              mesh_dir: str | Path = "meshes", status=None, warn=None, prepared: Prepared | None = None) -> dict:
    """Eigen-solve each medium and write /modal/<medium> (and /mesh, /config) to `output`.
    `prepared`: the case's system already made (a study runs modal and dynamic on one)."""
    say = status or (lambda msg: None)
    linear_only(case, "fin modal")
    needs_water = any(m != "vacuum" for m in media)
    files.check_writable(output)
    say("meshing and assembling")
    prep = prepared or prepare(case, mesh_dir, water=needs_water)
    if modes > prep.system.n_u - 2:
        raise ConfigError(case.source, "modal.modes", f"{modes} modes asked for, but this mesh has only "
                                                      f"{prep.system.n_u} fin dofs")
    _space(output, estimate_size(prep.system, modes, media, old=output), warn)
    results = {}
    for medium in media:
        say(f"solving {medium}")
        t0 = time.perf_counter()
        results[medium] = modal.solve(prep.system, medium, modes)
        prep.timings[f"solve {medium}"] = time.perf_counter() - t0
    if case.mesh_check.enabled:
        fine = _refined(case, mesh_dir, needs_water, prep, say)
        for medium, res in results.items():
            say(f"mesh check: solving {medium}")
            t0 = time.perf_counter()
            res.mesh_change = modal.mesh_change(res, modal.solve(fine.system, medium, modes))
            res.mesh_check = {"refine": case.mesh_check.refine, "dofs": fine.system.n_u + fine.system.n_p}
            prep.timings[f"mesh check {medium}"] = time.perf_counter() - t0
    with ResultWriter(output, case) as w:
        w.mesh(prep.system)
        for res in results.values():
            w.modal(res, prep.system)
    return {"results": results, "timings": prep.timings, "system": prep.system,
            "mesh_reused": prep.mesh_reused, "output": str(output)}


def run_dynamic(case: Case, output: str | Path, mesh_dir: str | Path = "meshes",
                duration: float | None = None, time_step: float | None = None,
                progress=None, status=None, warn=None, prepared: Prepared | None = None) -> dict:
    """Integrate the heave + pitch response and write /dynamic (and /mesh, /config).

    `dynamic.solver` chooses the reduced model (`reduced.run`) or the full one (`dynamic.run`);
    a closed pool (no free side) has no reduced model and is solved on the full one."""
    say = status or (lambda msg: None)
    warn = warn or (lambda msg: None)
    linear_only(case, "fin dynamic's pool model")
    files.check_writable(output)
    say("meshing and assembling")
    prep = prepared or prepare(case, mesh_dir, water=True)
    d = case.dynamic
    steps = int(round((duration or d.duration) / (time_step or d.time_step)))
    _space(output, estimate_size(prep.system, steps=steps, snapshots=steps // d.save_every + 1, old=output), warn)
    out, summary, tm, info, attrs = _integrate(prep.system, duration, time_step, progress, status, warn)
    prep.timings.update({f"dynamic {k}": v for k, v in tm.items()})
    if case.mesh_check.enabled:
        fine = _refined(case, mesh_dir, True, prep, say)
        say("mesh check: time stepping")
        t0 = time.perf_counter()
        fout, fsummary = _integrate(fine.system, duration, time_step, None, None, lambda msg: None)[:2]
        prep.timings["mesh check dynamic"] = time.perf_counter() - t0
        info["mesh_change"] = peak_changes(out, summary, fout, fsummary)
        attrs.update({f"mesh_change_{k}": v for k, v in info["mesh_change"].items()})
        attrs.update({"mesh_check_refine": case.mesh_check.refine,
                      "mesh_check_dofs": fine.system.n_u + fine.system.n_p})
    with ResultWriter(output, case) as w:
        w.mesh(prep.system)
        w.dynamic(out, summary, attrs)
    return {"histories": out, "summary": summary, "timings": prep.timings, "info": info,
            "system": prep.system, "output": str(output)}


def _integrate(sys_: System, duration, time_step, progress, status, warn):
    """The time response on the case's solver: (histories, cycle summary, timings, info, the
    attributes /dynamic keeps of how it was made)."""
    say = status or (lambda msg: None)
    d = sys_.case.dynamic
    solver = d.solver
    if solver == "reduced" and not modal.pressure_fixed(sys_):
        warn("the reduced solver needs a free pool side (H regular): solving on the full model")
        solver = "full"
    if solver == "reduced":
        say("building the reduced model")
        out, summary, tm, info = reduced.run(sys_, duration, time_step, progress, status=status)
    else:
        say("time stepping")
        out, summary, tm = dyn.run(sys_, duration, time_step, progress)
        info = {"solver": "full", "basis_size": sys_.n_u + sys_.n_p, "error_estimate": float("nan")}
    attrs = {"scheme": d.scheme, "start": d.start,
             "time_step": time_step or d.time_step, "duration": duration or d.duration,
             **{k: info[k] for k in ("solver", "basis_size", "error_estimate")}}
    if solver == "reduced":
        attrs.update({"tolerance": info["tolerance"], "resolved_below": info["resolved_below"],
                      "resolved_modes": info["resolved_modes"], "basis_blocks": info["blocks"]})
        if not info["error_estimate"] <= info["tolerance"]:
            warn(f"the reduced model's error estimate {info['error_estimate']:.2g} is above dynamic.tolerance "
                 f"{info['tolerance']:.2g} (the basis stopped at {info['blocks']} blocks); "
                 "compare with --solver full")
    return out, summary, tm, info, attrs


# ----------------------------------------------------------------------------- the mesh check

def refined_case(case: Case) -> Case:
    """The case with every element size divided by mesh_check.refine (the model's size keys:
    lengths and growth rates alike, so that the whole size field shrinks by that factor), named
    <name>.check so that its meshes are stored beside the case's."""
    r = case.mesh_check.refine
    values = {f"mesh.{k}": getattr(case.mesh, k) / r for k in models.of(case).size_keys}
    return with_values(case, {"name": f"{case.name}.check", **values})


def _refined(case: Case, mesh_dir, water: bool, prep: Prepared, say) -> Prepared:
    say(f"mesh check: meshing and assembling with every element size / {case.mesh_check.refine:g}")
    prep.system.drop_factors()              # the case's own are not needed again
    t0 = time.perf_counter()
    fine = prepare(refined_case(case), mesh_dir, water=water)
    prep.timings["mesh check prepare"] = time.perf_counter() - t0
    return fine


PEAK_SERIES = ("thrust", "lift", "moment")


def peak_changes(out: dict, summary: dict, fout: dict, fsummary: dict) -> dict:
    """The relative change of each cycle's peak of thrust, lift and moment (of the whole run's
    when no cycle completes) and of the tip's largest deflection, from the case's run to the
    refined mesh's: (fine - base) / |base|."""
    out_ = {}
    for q in PEAK_SERIES:
        if summary.get("cycles"):
            base, fine = summary[f"{q}_peak"], fsummary[f"{q}_peak"]
        else:
            base = np.array([out[q][np.argmax(np.abs(out[q]))]])
            fine = np.array([fout[q][np.argmax(np.abs(fout[q]))]])
        out_[f"{q}_peak"] = (fine - base) / np.abs(base)
    tb, tf = (float(np.abs(h["tip_displacement"][:, 1]).max()) for h in (out, fout))
    out_["tip_peak"] = np.array([(tf - tb) / tb])
    return out_


def run_swim(case: Case, output: str | Path, mesh_dir: str | Path = "meshes", speed: float | None = None,
             cycles: int | None = None, steps: int | None = None, progress=None, status=None, warn=None,
             prepared: Prepared | None = None, check_steps: bool = False, check_panels: bool = False) -> dict:
    """The fin swimming at a speed (`swim.run`): its model in air and the stream; writes /swim."""
    from . import swim

    say = status or (lambda msg: None)
    warn = warn or (lambda msg: None)
    files.check_writable(output)
    say("meshing and assembling")
    prep = prepared or prepare(case, mesh_dir, water=False)
    U = case.swim.speed if speed is None else speed
    spc = steps or swim.steps_per_cycle(case, U)
    n = spc * (cycles or case.swim.cycles or swim.MAX_CYCLES)
    _space(output, estimate_size(prep.system, steps=n, snapshots=0, old=output), warn)
    ran = case
    if case.swim.self_propelled and speed is None:
        from . import swimmer

        if case.swim.power is not None:
            say(f"finding the kick's frequency at an ankle power of {case.swim.power:g} W, self-propelled")
            out, attrs, tm, _, ran = swimmer.at_power(prep.system, case, case.swim.power, cycles, steps, status)
        else:
            say("finding the self-propelled speed (the fin's net thrust = the body's drag)")
            out, attrs, tm, _ = swimmer.cruise(prep.system, case, cycles, steps, status)
        U = attrs["speed"]
    else:
        out, attrs, tm = swim.run(prep.system, speed, cycles, steps, progress, status)
    prep.timings.update({f"swim {k}": v for k, v in tm.items()})
    if check_steps:
        n = attrs["steps_per_cycle"]
        say(f"checking the time step: {n // 2} and {2 * n} steps a cycle")
        coarse = swim.run(prep.system, U, attrs["cycles"], n // 2, case=ran)[1]
        fine = swim.run(prep.system, U, attrs["cycles"], 2 * n, case=ran)[1]
        attrs.update(swim.step_error(coarse, attrs, fine, U))
        if not attrs["steps_order_observed"]:
            warn(f"the step's error shows no order over {n // 2}, {n} and {2 * n} steps a cycle (the changes do "
                 "not shrink): its estimate assumes first order; set swim.steps_per_cycle higher")
    if check_panels:
        n = swim.panel_count(ran)
        lo, hi = max(n // 2, 2), 2 * n
        say(f"checking the water's panels: {lo} and {hi} (swim.panels)")
        at = lambda k: swim.run(prep.system, U, attrs["cycles"], attrs["steps_per_cycle"],  # noqa: E731
                                case=with_values(ran, {"swim.panels": k}))[1]
        attrs.update(swim.richardson(at(lo), attrs, at(hi), U, "panels"))
        attrs["panels_checked"] = np.array([lo, n, hi])
        if not attrs["panels_order_observed"]:
            warn(f"the panels' error shows no order over {lo}, {n} and {hi} panels (the changes do not shrink): "
                 "its estimate assumes first order")
    if case.swim.cycles is None and cycles is None and attrs["cycle_change"] >= swim.CYCLE_TOLERANCE:
        warn(f"the last two of {attrs['cycles']} cycles still differ by {attrs['cycle_change']:.1e} in mean thrust "
             "or power; set swim.cycles higher")
    units = models.of(case).units
    with ResultWriter(output, case) as w:
        w.mesh(prep.system)
        w.swim(out, attrs, units)
    return {"swim": out, "attrs": attrs, "timings": prep.timings, "system": prep.system, "output": str(output)}


def run_static(case: Case, output: str | Path, mesh_dir: str | Path = "meshes", status=None, warn=None) -> dict:
    """The fin clamped at its root, in air, under the case's `static` loads; writes /static."""
    say = status or (lambda msg: None)
    files.check_writable(output)
    say("meshing and assembling")
    prep = prepare(case, mesh_dir, water=False)
    st = case.static
    _space(output, estimate_size(prep.system, modes=1, media=("vacuum",), old=output), warn)
    say("solving")
    t0 = time.perf_counter()
    res = stat.solve(prep.system, None, st.tip_force, st.pressure, st.gravity, st.tip_moment, status=say)
    prep.timings["solve"] = time.perf_counter() - t0
    if case.fin.deflection == "small" and warn:
        w = dyn.large_deflection_warning(np.atleast_2d(res.tip_displacement[[0, 1]]), case.fin.length,
                                         dyn.SMALL_DEFLECTION, remedy=True)
        if w:
            warn(w)
    with ResultWriter(output, case) as w:
        w.mesh(prep.system)
        w.static(res)
    return {"result": res, "timings": prep.timings, "system": prep.system, "output": str(output)}


def run_fit(case_path: str | Path, measurements: str | Path, out_dir: str | Path | None = None,
            mesh_dir: str | Path = "meshes", status=None, warn=None, overrides: dict | None = None) -> dict:
    """fin fit: read the measurement file, fit, write <name>.fitted.yaml for each case and
    <measurements>.fit.yaml (in out_dir, default results/fit). `overrides`
    (mesh sizes) apply to every case."""
    from . import fit

    ff = fit.load_fit(case_path, measurements, overrides)
    out_dir = Path("results") / "fit" if out_dir is None else Path(out_dir)   # not into the source tree
    files.check_writable(out_dir, directory=True)
    res = fit.fit(ff, lambda case, water: prepare(case, mesh_dir, water=water).system, status)
    for w in res.undetermined:
        if warn:
            warn(w)
    written = fit.write_outputs(res, ff, out_dir)
    return {"result": res, "written": written, "fitfile": ff}
