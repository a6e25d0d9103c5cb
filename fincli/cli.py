"""The `fin` command: parse the command line, call the library, print. Nothing else lives here.

User errors (a bad config, a missing or incomplete result) print one line `error: ...` and
exit 2; runtime failures (gmsh, a solver, a file that cannot be written: a full disk, a
read-only or forbidden folder) exit 1 with one line; Ctrl-C exits 130 and SIGTERM
143, leaving any earlier result file untouched.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
from pathlib import Path
from typing import Optional

import typer

from . import __version__

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Modal and dynamic finite-element analysis of composite monofins in water.")

MESH_DIR = typer.Option("meshes", "--mesh-dir", help="Where meshes are stored and reused.")
OUTPUT = typer.Option(None, "-o", "--output", help="Result file (default: the config's `output`).")
FIN_SIZE = typer.Option(None, "--fin-size", help="Override mesh.fin_size, in m.")
FAR_SIZE = typer.Option(None, "--far-size", help="Override mesh.far_size, in m.")
MESH_CHECK = typer.Option(None, "--mesh-check/--no-mesh-check",
                          help="Also solve with every element size divided by mesh_check.refine and report the "
                               "relative changes (default: mesh_check.enabled).")
MESH_CHECK_REFINE = typer.Option(None, "--mesh-check-refine", help="Override mesh_check.refine (> 1).")
DEFLECTION = typer.Option(None, "--deflection", help="small (the linear structure) or large (large displacements "
                                                     "and rotations, small strains); default: fin.deflection (small).")
POOL_DEFLECTION = typer.Option(None, "--deflection", help="small only: the pool model stays linear (fin static and "
                                                          "fin swim take large).")


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that cleanup runs."""


def _on_sigterm(signum, frame):
    raise Terminated()


def _err(msg: str) -> None:
    typer.echo(f"error: {msg}", err=True)


@contextlib.contextmanager
def guard():
    """Turn the library's exceptions into one line and an exit code."""
    from .config import ConfigError
    from .files import WriteError
    from .meshing import MeshError
    from .modal import SolverError
    from .results import ResultError

    signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    except ConfigError as e:
        _err(str(e))
        raise typer.Exit(2) from None
    except ResultError as e:
        _err(str(e))
        raise typer.Exit(2) from None
    except WriteError as e:
        _err(str(e))
        raise typer.Exit(1) from None
    except _study_errors() as e:
        code = {"StudyError": 2, "EngineSettingsError": 2, "Interrupted": 130}.get(type(e).__name__, 1)
        _err(str(e))
        raise typer.Exit(code) from None
    except MeshError as e:
        _err(f"{e} (hint: check the fin and pool sizes, or try another mesh.fin_size)")
        raise typer.Exit(1) from None
    except SolverError as e:
        _err(str(e))
        raise typer.Exit(1) from None
    except OSError as e:
        where = f"{e.filename}: " if getattr(e, "filename", None) else ""
        _err(f"{where}{e.strerror or e} (hint: check the path and that it can be written)")
        raise typer.Exit(1) from None
    except MemoryError:
        _err("out of memory (hint: a coarser mesh: raise mesh.fin_size or mesh.far_size)")
        raise typer.Exit(1) from None
    except KeyboardInterrupt:
        _err("interrupted; earlier results were left as they were")
        raise typer.Exit(130) from None
    except Terminated:
        _err("terminated; earlier results were left as they were")
        raise typer.Exit(143) from None
    except typer.Exit:
        raise
    except Exception as e:  # a bug: one line for the user, the traceback on request
        if os.environ.get("FIN_DEBUG"):
            raise
        _err(f"internal error ({type(e).__name__}: {e}); earlier results were left as they were. "
             "Please report it; FIN_DEBUG=1 shows the traceback")
        raise typer.Exit(1) from None


def _study_errors() -> tuple:
    """The study package's errors, when it has been imported (it imports dask)."""
    mod_run, mod_engine = sys.modules.get("fincli.study.run"), sys.modules.get("fincli.study.engine")
    errs = []
    if mod_run:
        errs += [mod_run.StudyError, mod_run.Interrupted]
    if mod_engine:
        errs.append(mod_engine.EngineError)
    return tuple(errs) or (_NoError,)


class _NoError(Exception):
    pass


def _load(config: Path, overrides: dict | None = None):
    from .config import ConfigError, load_case, pivot_warning

    try:
        case = load_case(config, overrides)
    except ConfigError as e:
        # a value given by an option is the option's fault, not the file's
        given = {f"{s}.{k}" for s, kv in (overrides or {}).items() if isinstance(kv, dict) for k in kv}
        if e.key in given:
            raise ConfigError("the command line", f"--{e.key.rsplit('.', 1)[-1].replace('_', '-')} ({e.key})",
                              e.message) from None
        raise
    w = pivot_warning(case)
    if w:
        _warn(f"{config}: {w}")
    return case


def _overrides(**sections: dict) -> dict:
    """Config overrides from command-line options: {section: {key: value}}, None left out."""
    out = {}
    for section, values in sections.items():
        given = {k: v for k, v in values.items() if v is not None}
        if given:
            out[section] = given
    return out


def _status(msg: str) -> None:
    typer.echo(f"  {msg} ...", err=True)


def _warn(msg: str) -> None:
    typer.echo(f"warning: {msg}", err=True)


def _version(value: bool):
    if value:
        typer.echo(f"fincli {__version__}")
        raise typer.Exit()


@app.callback()
def main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                      help="Print the version and exit.")):
    """fin: natural frequencies in vacuum and water, and the thrust, lift and moment of a
    heaving and pitching composite monofin."""


@app.command()
def validate(config: Path = typer.Argument(..., help="YAML case file.")):
    """Check a config and print the resolved case (every default filled in)."""
    with guard():
        case = _load(config)
        typer.echo(case.resolved_yaml(), nl=False)
        typer.echo(f"# {config}: valid ({len(case.fin.layers)} plies, output {case.output_path})", err=True)
        pf = case.fin.planform
        if pf is not None and pf.family is not None:
            zs = [z for _, z in pf.outline]
            typer.echo(f"# planform: {pf.family}, {pf.length:g} m long, {max(zs) - min(zs):g} m across, area "
                       f"{pf.area:.4g} m^2 (aspect ratio {(max(zs) - min(zs)) ** 2 / pf.area:.3g}), an outline of "
                       f"{len(pf.outline)} points", err=True)
        if pf is not None:
            from .meshing.planform import ply_map

            zs = [z for _, z in pf.outline]
            typer.echo(f"# ply map: the plies at each point, x from the root (0) to {pf.length:g} m across, "
                       f"z from {max(zs):g} down to {min(zs):g} m ('.': off the blade)", err=True)
            for line in ply_map(case):
                typer.echo(f"#   {line}", err=True)
            from . import swim

            nc, ns = swim.lattice_rings(case)
            how = "swim.panels" if case.swim.panels else (
                f"swim.panels auto: {swim.CHORD_PANELS} along the chord, as many across (at least "
                f"{swim.SPAN_MIN}), more past a span of {swim.SPAN_RINGS:g} chords")
            typer.echo(f"# fin swim's lattice: {nc} x {ns} rings ({how})", err=True)


@app.command()
def mesh(config: Path = typer.Argument(..., help="YAML case file."), mesh_dir: str = MESH_DIR,
         fin_size: Optional[float] = FIN_SIZE, far_size: Optional[float] = FAR_SIZE,
         plot: Optional[Path] = typer.Option(None, "--plot", help="Also draw the mesh to this PNG.")):
    """Build (or reuse) the case's mesh and report its size."""
    with guard():
        from .runs import run_mesh

        case = _load(config, _overrides(mesh={"fin_size": fin_size, "far_size": far_size}))
        info = run_mesh(case, mesh_dir)
        typer.echo(f"mesh {info['path']} ({'reused' if info['reused'] else 'built'} in {info['time']:.2f} s)")
        typer.echo(f"  nodes      {info['nodes']}")
        typer.echo(f"  triangles  {info['triangles']}")
        for g, n in info["groups"].items():
            typer.echo(f"    {g:<8} {n}")
        typer.echo("  boundary edges  " + ", ".join(f"{k} {v}" for k, v in info["edges"].items()))
        typer.echo(f"  smallest edge {info['smallest_edge'] * 1e3:.3f} mm, largest {info['largest_edge'] * 1e3:.1f} mm")
        if plot is not None:
            from .models import of

            counts = ", ".join(f"{info[k]} {k}" for k in ("triangles", "quadrilaterals") if info.get(k))
            of(case).figure_mesh(info["mesh"], plot, f"{case.name}: {counts}")
            typer.echo(f"wrote {plot}")


def format_modal_table(results: dict) -> str:
    """The frequency table: one column block per medium, the same mode on a row (fin modes paired
    by their shapes, `modal.pair_modes`; then the pool's modes, labelled p1, p2, ...), fin or
    pool per water mode, and with a mesh check the change of each frequency on the refined mesh."""
    import numpy as np

    from .modal import pair_modes

    media = list(results)
    head = f"{'mode':>4}"
    damped = "water" in results and results["water"].damping_ratio is not None
    checked = any(r.mesh_change is not None for r in results.values())
    for m in media:
        head += f"  {m + ' [Hz]':>24}" + (f"  {'mesh chg':>9}" if checked else "")
        head += f"  {'fin share':>9}  {'kind':<4}" if m == "water" else ""
        if m == "water" and damped:
            head += f"  {'damping':>9}"
    lines = [head]
    count = {"fin": 0, "pool": 0}
    wet_dry = None
    for kind, row in pair_modes(results):
        count[kind] += 1
        line = f"{('' if kind == 'fin' else 'p') + str(count[kind]):>4}"
        for m in media:
            r = results[m]
            i = row.get(m)
            if i is None:
                line += f"  {'-':>24}" + (f"  {'':>9}" if checked else "")
                line += f"  {'':>9}  {'':<4}" if m == "water" else ""
                line += f"  {'':>9}" if m == "water" and damped else ""
                continue
            line += f"  {r.frequency[i]:>24.4f}"
            if checked:
                line += f"  {100 * r.mesh_change[i]:>+8.3f}%" if r.mesh_change is not None else f"  {'':>9}"
            if m == "water":
                share = r.fin_energy_fraction[i]
                line += f"  {share:>9.4f}  {'fin' if share > 0.5 else 'pool':<4}"
                if damped:
                    z = r.damping_ratio[i]
                    line += f"  {z:>9.2e}" if z < 1 - 1e-9 else f"  {'overdamp.':>9}"
        lines.append(line.rstrip())
        if wet_dry is None and kind == "fin" and "vacuum" in row and "water" in row:
            wet_dry = (results["water"].frequency[row["water"]], results["vacuum"].frequency[row["vacuum"]],
                       row["vacuum"] + 1)
    if wet_dry:
        f1w, f1v, n = wet_dry
        lines.append(f"wet/dry ratio of f{n}: {f1w / f1v:.4f} ({f1w:.4f} Hz in water, {f1v:.4f} Hz in vacuum)")
    if checked:
        r = next(r for r in results.values() if r.mesh_check)
        worst = max(float(np.nanmax(np.abs(r.mesh_change[r.fin_energy_fraction > 0.5]), initial=0.0))
                    for r in results.values())
        refine = r.mesh_check['refine']
        lines.append(f"mesh check: every element size / {refine:g} ({r.mesh_check['dofs']} dofs); "
                     f"the largest change of a fin mode {100 * worst:.3g} %"
                     + ("  (above 1 %: refine the mesh)" if worst > 0.01 else ""))
        lines.append(error_line(refine))      # the change is the error times 1 - refine^-p
    return "\n".join(lines)


@app.command("modal")
def modal_cmd(config: Path = typer.Argument(..., help="YAML case file."),
              medium: Optional[str] = typer.Option(
                  None, "--medium", help="vacuum, water, water-incompressible or all (default: modal.media)."),
              modes: Optional[int] = typer.Option(None, "--modes", help="Number of modes (default: modal.modes)."),
              output: Optional[Path] = OUTPUT, mesh_dir: str = MESH_DIR,
              fin_size: Optional[float] = FIN_SIZE, far_size: Optional[float] = FAR_SIZE,
              mesh_check: Optional[bool] = MESH_CHECK, mesh_check_refine: Optional[float] = MESH_CHECK_REFINE,
              deflection: Optional[str] = POOL_DEFLECTION,
              timings: bool = typer.Option(False, "--timings", help="Print phase timings.")):
    """Natural frequencies and mode shapes in vacuum and in water."""
    with guard():
        from .config import MEDIA
        from .runs import linear_only, run_modal

        media = None if medium is None else (list(MEDIA) if medium == "all" else [medium])
        case = _load(config, _overrides(mesh={"fin_size": fin_size, "far_size": far_size}, fin={"deflection": deflection},
                                        modal={"media": media, "modes": modes},
                                        mesh_check={"enabled": mesh_check, "refine": mesh_check_refine}))
        out = output or case.output_path
        linear_only(case, "fin modal")
        typer.echo(f"{case.name}: {len(case.fin.layers)} plies, modal analysis ({', '.join(case.media)})", err=True)
        r = run_modal(case, case.media, case.modes, out, mesh_dir, status=_status, warn=_warn)
        sys_ = r["system"]
        typer.echo(f"{case.name}: {sys_.n_u} displacement dofs, {sys_.n_p} pressure dofs")
        typer.echo(format_modal_table(r["results"]))
        if timings:
            typer.echo("timings [s]: " + ", ".join(f"{k} {v:.3f}" for k, v in r["timings"].items()))
        typer.echo(f"wrote {out}")


@app.command("dynamic")
def dynamic_cmd(config: Path = typer.Argument(..., help="YAML case file."),
                output: Optional[Path] = OUTPUT, mesh_dir: str = MESH_DIR,
                duration: Optional[float] = typer.Option(None, "--duration", help="Simulated time, in s."),
                time_step: Optional[float] = typer.Option(None, "--time-step", help="Time step, in s."),
                save_every: Optional[int] = typer.Option(
                    None, "--save-every", help="Field snapshots every N steps (default: dynamic.save_every)."),
                solver: Optional[str] = typer.Option(
                    None, "--solver", help="reduced (a reduced model, the default) or full (every dof)."),
                tolerance: Optional[float] = typer.Option(
                    None, "--tolerance", help="Reduced solver: output error aimed at, relative to each series' peak."),
                fin_size: Optional[float] = FIN_SIZE, far_size: Optional[float] = FAR_SIZE,
                mesh_check: Optional[bool] = MESH_CHECK, mesh_check_refine: Optional[float] = MESH_CHECK_REFINE,
                deflection: Optional[str] = POOL_DEFLECTION,
                timings: bool = typer.Option(False, "--timings", help="Print phase timings.")):
    """Heave + pitch response in the ankle's frame: thrust, lift and moment histories."""
    with guard():
        from .dynamic import large_deflection_warning
        from .runs import linear_only, run_dynamic

        case = _load(config, _overrides(mesh={"fin_size": fin_size, "far_size": far_size}, fin={"deflection": deflection},
                                        dynamic={"duration": duration, "time_step": time_step,
                                                 "save_every": save_every, "solver": solver,
                                                 "tolerance": tolerance},
                                        mesh_check={"enabled": mesh_check, "refine": mesh_check_refine}))
        out = output or case.output_path
        d = case.dynamic
        linear_only(case, "fin dynamic's pool model")
        typer.echo(f"{case.name}: {len(case.fin.layers)} plies, {d.duration:g} s at dt = {d.time_step:g} s "
                   f"({d.scheme}, start {d.start}, {d.solver} solver)", err=True)
        with step_progress(d.time_step) as progress:
            r = run_dynamic(case, out, mesh_dir, progress=progress, status=_status, warn=_warn)
        typer.echo(format_solver_line(r["info"]))
        typer.echo(format_dynamic_summary(case.name, r["histories"], r["summary"]))
        if "mesh_change" in r["info"]:
            typer.echo(format_peak_changes(r["info"]["mesh_change"], case.mesh_check.refine))
        warn = large_deflection_warning(r["histories"]["tip_displacement"], case.fin.length)
        if warn:
            typer.echo(f"warning: {warn}", err=True)
        if timings:
            typer.echo("timings [s]: " + ", ".join(f"{k} {v:.4g}" for k, v in r["timings"].items()))
        typer.echo(f"wrote {out}")


@contextlib.contextmanager
def step_progress(dt: float):
    """A progress bar on a terminal (steps, simulated time, steps per second, time left);
    yields the callback progress(i, n) that the time stepping calls after step i of n."""
    import time

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    with Progress(TextColumn("  stepping"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("t = {task.fields[t]:.2f} s"), TextColumn("{task.fields[rate]:.0f} steps/s"),
                  TimeRemainingColumn(), transient=True, disable=not sys.stderr.isatty()) as bar:
        state = {}

        def progress(i, n):
            if not state:
                state["task"] = bar.add_task("steps", total=n, t=0.0, rate=0.0)
                state["t0"] = time.perf_counter()
            if i % 10 == 0 or i == n:
                elapsed = time.perf_counter() - state["t0"]
                bar.update(state["task"], completed=i, t=i * dt, rate=i / elapsed if elapsed > 0 else 0.0)

        yield progress


def format_solver_line(info: dict) -> str:
    """Which solver made the history, and how sure it is."""
    if info["solver"] == "full":
        return f"solver: full ({info['basis_size']} dofs)"
    return (f"solver: reduced, {info['basis_size']} vectors ({info['blocks']} Krylov blocks, "
            f"{info['resolved_modes']} modes below {info['resolved_below']:.3g} Hz integrated, the rest "
            f"quasi-static); error estimate {info['error_estimate']:.1e} of each series' peak "
            f"(tolerance {info['tolerance']:.0e})")


def format_dynamic_summary(name: str, h: dict, summary: dict) -> str:
    """Per-cycle mean / peak / RMS of thrust, lift and moment (or the whole run if < 1 cycle)."""
    import numpy as np

    lines = [f"{name}: {len(h['time']) - 1} steps to t = {h['time'][-1]:.3f} s; "
             f"tip deflection peak {np.abs(h['tip_displacement'][:, 1]).max() * 1e3:.2f} mm"]
    units = {"thrust": "N/m", "lift": "N/m", "moment": "N m/m"}
    units = {q: h.get("units", {}).get(q, u) for q, u in units.items()}     # N, N m for a 3D fin
    n = summary.get("cycles", 0)
    if n:
        lines.append(f"{'cycle':>5}  " + "  ".join(f"{q + ' ' + stat:>14}" for q in units for stat in ("mean", "peak")))
        for c in range(n):
            lines.append(f"{c + 1:>5}  " + "  ".join(f"{summary[f'{q}_{stat}'][c]:>14.4g}"
                                                     for q in units for stat in ("mean", "peak")))
    else:
        lines.append("(less than one cycle: whole-run values)")
        for q, u in units.items():
            y = h[q]
            lines.append(f"  {q:<7} mean {y.mean():>10.4g}  peak {y[np.argmax(np.abs(y))]:>10.4g}  "
                         f"rms {np.sqrt(np.mean(y ** 2)):>10.4g} {u}")
    if "side_force" in h:      # 3D: zero for a planform and layup symmetric about the centre line
        lines.append("  3D, whole run: " + ", ".join(
            f"{q.replace('_', ' ')} peak {h[q][np.argmax(np.abs(h[q]))]:.3g} {h['units'][q]}"
            for q in ("side_force", "roll_moment", "yaw_moment")))
    return "\n".join(lines)


def format_peak_changes(changes: dict, refine: float) -> str:
    """The mesh check of a time response: the largest change of each series' per-cycle peak."""
    import numpy as np

    worst = {k: float(np.max(np.abs(v))) for k, v in changes.items()}
    cells = ", ".join(f"{k.replace('_peak', '')} {100 * v:.3g} %" for k, v in worst.items())
    return (f"mesh check: every element size / {refine:g}; largest change of a per-cycle peak: {cells}"
            + ("  (above 1 %: refine the mesh)" if max(worst.values()) > 0.01 else "") + "\n"
            + error_line(refine))


def error_line(refine: float) -> str:
    """What a mesh check's change says of the mesh's own error (`results.mesh_error_factor`)."""
    from .results import mesh_error_factor

    return (f"  this mesh's own error is larger than the change: {mesh_error_factor(refine, 2):.2g} times it at "
            f"second order, {mesh_error_factor(refine, 1):.2g} at first")


@app.command("swim")
def swim_cmd(config: Path = typer.Argument(..., help="YAML case file."),
             speed: Optional[float] = typer.Option(None, "--speed", help="Swimming speed U, in m/s (default: swim.speed)."),
             cycles: Optional[int] = typer.Option(None, "--cycles", help="Kicks from rest (default: swim.cycles)."),
             steps_per_cycle: Optional[int] = typer.Option(None, "--steps-per-cycle", help="Time steps a kick."),
             wake: Optional[str] = typer.Option(None, "--wake", help="prescribed (convected by U) or free."),
             self_propelled: bool = typer.Option(False, "--self-propelled", help="The speed where the fin's net "
                                                 "thrust carries the body's drag (swimmer.drag), instead of --speed."),
             power: Optional[float] = typer.Option(None, "--power", help="With --self-propelled (or speed: "
                                                   "self-propelled): the ankle's mean power [W], the kick's "
                                                   "frequency scaled to it."),
             check_steps: bool = typer.Option(False, "--check-steps", help="Also run at half and twice the "
                                                                          "steps a cycle: the step's error by Richardson's extrapolation."),
             check_panels: bool = typer.Option(False, "--check-panels", help="Also run at half and twice the "
                                               "water's panels (swim.panels: the sheet's terms in 2D, the lattice's "
                                               "chordwise rings in 3D): their error by Richardson's extrapolation."),
             deflection: Optional[str] = DEFLECTION,
             structure: Optional[str] = typer.Option(None, "--structure", help="3D with --deflection large: "
                                                     "reduced, condensed (the plate's stretch at full order) or "
                                                     "auto (condensed where the reduced plate's check is above 1 %)."),
             output: Optional[Path] = OUTPUT, mesh_dir: str = MESH_DIR,
             fin_size: Optional[float] = FIN_SIZE, far_size: Optional[float] = FAR_SIZE,
             timings: bool = typer.Option(False, "--timings", help="Print phase timings.")):
    """The fin swimming at a speed: thrust, power and efficiency of the kick, with the wake it sheds."""
    with guard():
        from .dynamic import SMALL_DEFLECTION, large_deflection_warning
        from .hyperreduced import ERROR_WARNING
        from .models import of
        from .runs import run_swim

        case = _load(config, _overrides(mesh={"fin_size": fin_size, "far_size": far_size}, fin={"deflection": deflection},
                                        swim={"speed": "self-propelled" if self_propelled else speed,
                                              "cycles": cycles, "steps_per_cycle": steps_per_cycle, "wake": wake,
                                              "power": power, "structure": structure}))
        from .swim import kick, regime_line

        out = output or case.output_path
        k = kick(case)
        pace = ("self-propelled" + (f" at an ankle power of {case.swim.power:g} W" if case.swim.power else "")
                if case.swim.self_propelled else f"swimming at {case.swim.speed:g} m/s")
        typer.echo(f"{case.name}: {len(case.fin.layers)} plies, {pace}, kick "
                   f"{k.frequency:g} Hz (heave {k.heave_amplitude:g} m, pitch {k.pitch_amplitude:g} deg, phase "
                   f"{k.phase:g} deg), wake {case.swim.wake}, {case.fin.deflection} deflection", err=True)

        def progress(cycle, total, change):
            if sys.stderr.isatty():
                typer.echo(f"  cycle {cycle}{'' if total is None else f' of {total}'}: mean thrust and power "
                           f"changed by {change:.1e}", err=True)

        r = run_swim(case, out, mesh_dir, progress=progress, status=_status, warn=_warn, check_steps=check_steps,
                     check_panels=check_panels)
        typer.echo(format_swim_summary(case.name, r["attrs"], of(case).units))
        line = regime_line(r["attrs"], of(case).units)
        if line:
            _warn(line)
        if case.fin.deflection == "small":
            w = large_deflection_warning(r["swim"]["histories"]["tip_displacement"][r["swim"]["last_cycle"]],
                                         case.fin.length, SMALL_DEFLECTION, remedy=True)
            if w:
                _warn(w)
        elif r["attrs"].get("structure_error_estimate", 0.0) > ERROR_WARNING:
            _warn(f"the reduced fin's tip is {100 * r['attrs']['structure_error_estimate']:.2g} % of its peak from the "
                  "full plies' (the full model solved under the reduced one's load at the last cycle's largest bend): "
                  f"above {100 * ERROR_WARNING:g} %: the large-deflection results are outside the reduced fin's range")
        a = r["attrs"]
        if a["wake_through_fin"]:
            _warn("the wake passes through the fin (a shed vortex came within 2 % of a chord of it): the fin "
                  "meets its own wake, which a prescribed wake follows poorly; try --wake free or a higher speed")
        if a["peak_incidence"] > SWIM_INCIDENCE:
            _warn(f"the stream meets the fin's leading edge at up to {a['peak_incidence']:.0f} degrees: attached "
                  "flow, which this model assumes, ends at 10-15 degrees; the leading-edge suction and the forces "
                  "are then an upper bound (the kick pitches the fin against its path? compare the phase and the "
                  "pitch amplitude with atan(heave speed / U))")
        if timings:
            typer.echo("timings [s]: " + ", ".join(f"{k} {v:.4g}" for k, v in r["timings"].items()))
        typer.echo(f"wrote {out}")


SWIM_INCIDENCE = 20.0          # degrees: beyond it the swim warns that attached flow is unlikely


def format_swim_summary(name: str, a: dict, units: dict) -> str:
    F, P = units["force"], units["power"]
    fin = (f"the plate at full order but its deflection ({a['basis_size']} shapes)" if a.get("structure") == "condensed"
           else f"reduced fin of {a['basis_size']} vectors")
    lines = [f"{name}: {a['cycles']} cycles of {a['steps_per_cycle']} steps (dt {a['time_step']:.4g} s), {fin}, "
             f"{a['stream']}; last cycle:",
             f"  mean thrust     {a['mean_thrust']:>11.4g} {F}   (leading-edge suction {a['mean_suction']:.4g} {F}"
             + ("" if a["leading_edge_suction"] else ", not counted") + ")",
             f"  friction        {a['friction']:>11.4g} {F}   (C_f {a['friction_coefficient']:.4g}, {a['friction_model']})",
             f"  net thrust      {a['net_thrust']:>11.4g} {F}",
             f"  mean power      {a.get('mean_power_per_metre', a['mean_power']):>11.4g} {P}",
             f"  efficiency      {a['efficiency']:>11.4f}   (net {a['net_efficiency']:.4f})",
             f"  Strouhal        {a['strouhal']:>11.4f}   (tip excursion {a['tip_excursion']:.3g} m peak to peak)",
             f"  reduced freq.   {a['reduced_frequency']:>11.4f}",
             f"  C_T, C_P        {a['thrust_coefficient']:>11.4g}, {a['power_coefficient']:.4g}",
             f"  tip deflection  {a['tip_peak'] * 1e3:>11.4g} mm peak; peak incidence {a['peak_incidence']:.1f} deg",
             f"  lift            mean {a['mean_lift']:.4g}, rms {a['lift_rms']:.4g} {F}; moment rms {a['moment_rms']:.4g} "
             f"{units['moment']}",
             f"  the last two cycles' mean thrust and power differ by {a.get('cycle_change', math.nan):.1e}; the "
             f"last cycle's error from the periodic state, from the start-up's decay: {a['error_estimate']:.1e}"]
    if a.get("glide"):
        e = a["span_efficiency"]
        lines[1:9] = [f"  glide           held at {a['glide_pitch']:g} deg, no kick",
                      f"  lift            {a['mean_lift']:>11.4g} {F}   (C_L {a['lift_coefficient']:.4g})",
                      (f"  induced drag    {a['induced_drag_coefficient'] * a['mean_lift'] / a['lift_coefficient']:>11.4g} {F}"
                       f"   (C_Di {a['induced_drag_coefficient']:.4g}"
                       + (f"; span efficiency {e:.4f} at AR {a['aspect_ratio']:.3g}, the Trefftz plane's)" if math.isfinite(e)
                          else "; a strip of infinite span has none: the sheet's round-off)")),
                      f"  friction        {a['friction']:>11.4g} {F}   (C_f {a['friction_coefficient']:.4g}, {a['friction_model']})"]
    if "side_force_peak" in a:
        lines.insert(-1, f"  side force      {a['side_force_peak']:>11.4g} {F} peak; roll {a['roll_moment_peak']:.4g}, "
                         f"yaw {a['yaw_moment_peak']:.4g} {units['moment']} peak")
    if a.get("deflection") == "large":
        newton = (f"  large deflection: {a['newton_iterations']:.2f} Newton iterations a step (at most "
                  f"{a['newton_iterations_max']}); ")
        if a.get("structure") == "condensed":
            was = a.get("reduced_structure_error_estimate")
            lines.insert(-1, newton + "the plate's in-plane displacements and rotations at full order (swim.structure: "
                         "condensed" + (f"; the reduced plate's check was {100 * was:.2g} %" if was is not None else "")
                         + ")")
        else:
            lines.insert(-1, newton + f"the reduced fin's tip within {100 * a['structure_error_estimate']:.2g} % of its "
                         "peak of the full plies'")
    if a.get("self_propelled"):
        per = (f"; the strip's per-metre forces and power times fin_width {a['fin_width']:g} m" if "fin_width" in a
               else "")
        kg = a["cost_of_transport_per_kg"]
        lines += [f"  self-propelled  {a['speed']:>11.4g} m/s   (the fin's net thrust {a['fin_net_thrust']:.4g} N against "
                  f"the body's drag {a['body_drag']:.4g} N: residual {a['balance_residual']:+.1e}, {a['trials']} "
                  f"swims{per})",
                  f"  kick            {a['frequency']:>11.4g} Hz    ({a['distance_per_kick']:.3g} m a kick), the ankle's "
                  f"mean power {a['mean_power']:.4g} W" + (f" (asked {a['target_power']:g} W)" if "target_power" in a
                                                           else ""),
                  f"  cost            {a['cost_of_transport']:>11.4g} J/m" + ("" if not math.isfinite(kg) else
                                                                          f"   ({kg:.3g} J/(kg m))")
                  + f"; Froude efficiency {a['froude_efficiency']:.4f}"]
    if "steps_error_thrust" in a:
        n = a["steps_per_cycle"]
        lines.append(_richardson_line(a, "steps", "step", f"{n // 2}/{n}/{2 * n} steps"))
    if "panels_error_thrust" in a:
        lo, n, hi = (int(v) for v in a["panels_checked"])
        lines.append(_richardson_line(a, "panels", "panel", f"{lo}/{n}/{hi} panels"))
    return "\n".join(lines)


def _richardson_line(a: dict, what: str, name: str, runs: str) -> str:
    """The summary's line of `swim.richardson`'s attributes <what>_error_* and <what>_order_*."""
    def part(k):
        p = a[f"{what}_order_{k}"]
        return f"{100 * a[f'{what}_error_{k}']:+.3f} %" + (f" (order {p:.2g})" if math.isfinite(p) else "")

    return (f"  {name} error (Richardson, {runs}): thrust {part('thrust')}, power {part('power')}, efficiency "
            f"{100 * a[f'{what}_error_efficiency']:+.3f} %")


@app.command("static")
def static_cmd(config: Path = typer.Argument(..., help="YAML case file."),
               output: Optional[Path] = OUTPUT, mesh_dir: str = MESH_DIR,
               tip_force: Optional[str] = typer.Option(
                   None, "--tip-force", help="Tip force 'FX,FY': N per metre of span in 2D, N in 3D (default: static.tip_force)."),
               tip_moment: Optional[float] = typer.Option(
                   None, "--tip-moment", help="Tip moment about the span axis: N m per metre in 2D, N m in 3D."),
               pressure: Optional[float] = typer.Option(None, "--pressure", help="Pressure on the top face, in Pa."),
               gravity: Optional[bool] = typer.Option(None, "--gravity/--no-gravity", help="The fin's own weight."),
               deflection: Optional[str] = DEFLECTION,
               fin_size: Optional[float] = FIN_SIZE, far_size: Optional[float] = FAR_SIZE,
               timings: bool = typer.Option(False, "--timings", help="Print phase timings.")):
    """The fin clamped at its root, in air, under a tip force, a pressure or its weight (a bench test)."""
    with guard():
        from .models import of
        from .runs import run_static

        force = None
        if tip_force is not None:
            try:
                force = [float(v) for v in tip_force.split(",")]
            except ValueError:
                force = tip_force          # the config check names the key
        case = _load(config, _overrides(mesh={"fin_size": fin_size, "far_size": far_size}, fin={"deflection": deflection},
                                        static={"tip_force": force, "tip_moment": tip_moment,
                                                "pressure": pressure, "gravity": gravity}))
        out = output or case.output_path
        st = case.static
        units = of(case).units
        typer.echo(f"{case.name}: {len(case.fin.layers)} plies, static: tip force {list(st.tip_force)} {units['force']}, "
                   f"tip moment {st.tip_moment:g} {units['moment']}, pressure {st.pressure:g} Pa, "
                   f"gravity {'on' if st.gravity else 'off'}; {case.fin.deflection} deflection", err=True)
        r = run_static(case, out, mesh_dir, status=_status, warn=_warn)
        for line in r["result"].summary:
            typer.echo(line)
        if timings:
            typer.echo("timings [s]: " + ", ".join(f"{k} {v:.3f}" for k, v in r["timings"].items()))
        typer.echo(f"wrote {out}")


@app.command("fit")
def fit_cmd(config: Path = typer.Argument(..., help="YAML case file (of measurements without case:)."),
            measurements: Path = typer.Argument(..., help="YAML file: parameters (with bounds) and measurements."),
            output: Optional[Path] = typer.Option(
                None, "-o", "--output", help="Folder for the fitted cases (default: results/fit)."),
            mesh_dir: str = MESH_DIR, fin_size: Optional[float] = FIN_SIZE, far_size: Optional[float] = FAR_SIZE):
    """Fit ply (and water) constants to measured frequencies and tip deflections."""
    with guard():
        from .fit import format_result
        from .runs import run_fit

        r = run_fit(config, measurements, output, mesh_dir, status=_status, warn=_warn,
                    overrides=_overrides(mesh={"fin_size": fin_size, "far_size": far_size}))
        typer.echo(format_result(r["result"]))
        if not r["result"].success:
            _warn(f"the least-squares solver stopped: {r['result'].message}")
        for p in r["written"]:
            typer.echo(f"wrote {p}")


WORKERS = typer.Option(None, "--workers", help="Local worker processes (default: the cores).")
SCHEDULER = typer.Option(None, "--scheduler", help="An existing Dask scheduler, tls://HOST:PORT (or tcp://), instead "
                                                   "of local workers.")
TLS_CA = typer.Option(None, "--tls-ca", help="The CA certificate (PEM) a tls:// scheduler's certificate is signed by.")
TLS_CERT = typer.Option(None, "--tls-cert", help="This client's certificate (PEM), signed by the CA.")
TLS_KEY = typer.Option(None, "--tls-key", help="This client's private key (PEM).")
KEEP = typer.Option(False, "--keep-results", help="Keep each design's HDF5 result (DIR/results) and mesh.")
RESUME = typer.Option(False, "--resume", help="Go on with an interrupted study in DIR (only what is not done).")


@contextlib.contextmanager
def study_progress(what: str):
    """A progress bar of a study: designs done of all, failed, running, time left."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    with Progress(TextColumn(f"  {what}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("failed {task.fields[failed]}, running {task.fields[running]}"),
                  TimeRemainingColumn(), transient=True, disable=not sys.stderr.isatty()) as bar:
        state = {}

        def progress(done, failed, running, total, elapsed):
            if not state:
                state["task"] = bar.add_task(what, total=total, failed=0, running=0)
            bar.update(state["task"], completed=done, failed=failed, running=running)

        yield progress


def _study_summary(rows: list, written: list) -> None:
    ok = sum(r["status"] == "ok" for r in rows)
    typer.echo(f"{len(rows)} designs: {ok} ok, {len(rows) - ok} failed")
    for r in rows:
        if r["status"] != "ok":
            typer.echo(f"  {r['id']} failed: {r['error']}")
    for p in written:
        typer.echo(f"wrote {p}")


@app.command()
def sweep(study: Path = typer.Argument(..., help="YAML study file (base, vary, sampling, analyses)."),
          output: Path = typer.Option(..., "-o", "--output", help="Study folder for the designs table and plots."),
          workers: Optional[int] = WORKERS, scheduler: Optional[str] = SCHEDULER,
          keep_results: bool = KEEP, resume: bool = RESUME, tls_ca: Optional[Path] = TLS_CA,
          tls_cert: Optional[Path] = TLS_CERT, tls_key: Optional[Path] = TLS_KEY):
    """Evaluate every design of a grid or a sample of layups, on a Dask cluster."""
    with guard():
        from .study.run import run_sweep
        from .study.spec import load_study

        st = load_study(study)
        tls = {"ca": tls_ca, "cert": tls_cert, "key": tls_key}
        with study_progress("designs") as progress:
            r = run_sweep(st, output, workers, scheduler, keep_results, resume, progress, _status, tls, _warn)
        _study_summary(r["rows"], r["written"])


@app.command()
def optimize(study: Path = typer.Argument(..., help="YAML study file with an optimize: section."),
             output: Path = typer.Option(..., "-o", "--output", help="Study folder for the trials, Pareto set and best cases."),
             workers: Optional[int] = WORKERS, scheduler: Optional[str] = SCHEDULER,
             keep_results: bool = KEEP, resume: bool = RESUME, tls_ca: Optional[Path] = TLS_CA,
             tls_cert: Optional[Path] = TLS_CERT, tls_key: Optional[Path] = TLS_KEY):
    """Search layups for the best objectives under constraints (optuna), trials on a Dask cluster."""
    with guard():
        from .study.run import run_optimize
        from .study.spec import load_study

        st = load_study(study)
        if st.optimize is None:
            from .config import ConfigError

            raise ConfigError(st.source, "optimize", "required by fin optimize (fin sweep takes vary:)")
        tls = {"ca": tls_ca, "cert": tls_cert, "key": tls_key}
        with study_progress("trials") as progress:
            r = run_optimize(st, output, workers, scheduler, keep_results, resume, progress, _status, tls, _warn)
        _study_summary(r["rows"], r["written"])
        typer.echo(f"Pareto set: {len(r['pareto'])} designs ({', '.join(p['id'] for p in r['pareto'])})")


@app.command()
def report(results: list[Path] = typer.Argument(..., help="Result files (HDF5), or a study folder."),
           output: Path = typer.Option(Path("report"), "-o", "--output", help="Report folder.")):
    """Tables and figures of the study beside the paper's: writes OUTPUT/README.md and PNGs.
    Given a folder of fin sweep or fin optimize, the report of that study."""
    with guard():
        from .report import is_study, write_report, write_study_report

        if len(results) == 1 and is_study(results[0]):
            path = write_study_report(results[0], output)
        else:
            path = write_report(results, output)
        typer.echo(f"wrote {path}")


@app.command()
def export(result: Path = typer.Argument(..., help="Result file (HDF5)."),
           output: Path = typer.Option(Path("export"), "-o", "--output", help="Folder for the VTU/PVD files.")):
    """Mode shapes and dynamic snapshots for ParaView (VTU files, PVD collections)."""
    with guard():
        from .export import export as do_export

        for p in do_export(result, output):
            typer.echo(f"wrote {p}")


@app.command()
def show(result: Path = typer.Argument(..., help="Result file (HDF5).")):
    """Print what a result file holds: case, media, frequencies, dynamic summary."""
    with guard():
        from .results import describe

        typer.echo(describe(result))



def run() -> None:
    """The `fin` command: the app, with a command line it cannot parse (an unknown option, a
    value that is not a number, a missing file name) said in one line, exit 2, in place of
    click's framed message."""
    try:                                     # typer carries its own click from 0.25 on
        from typer._click import exceptions as cx
        from typer.exceptions import Abort
    except ImportError:                      # pragma: no cover
        from click import exceptions as cx
        from click.exceptions import Abort

    try:
        code = app(prog_name="fin", standalone_mode=False)
    except cx.NoArgsIsHelpError:             # `fin` alone: the help, which typer has printed
        code = 0
    except cx.UsageError as e:
        where = e.ctx.command_path if e.ctx is not None else "fin"
        hint = f" (see '{where} --help')" if e.ctx is not None else ""
        typer.echo(f"error: {where}: {' '.join(e.format_message().split())}{hint}", err=True)
        code = 2
    except Abort:
        typer.echo("Aborted!", err=True)
        code = 1
    finish(code if isinstance(code, int) else 0)


def finish(code: int) -> None:
    """Exit with `code`; where Ctrl-C left a factorisation running in its thread
    (`ordering.interruptible`), without the interpreter's shutdown, which would tear the modules
    down under it (the results are written or removed by then)."""
    ordering = sys.modules.get("fincli.fem.ordering")          # (not imported: nothing factorised)
    if ordering is not None and ordering.factorising():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)
