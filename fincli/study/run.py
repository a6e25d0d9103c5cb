"""The drivers of `fin sweep` and `fin optimize`: designs are made and checked here (a design the
case check refuses is a failed row at once), evaluated on the engine, and the table grows as
they finish; an interruption leaves the table of what finished, which `--resume` completes.

A study folder DIR holds study.yaml (what was asked: the study file and every design's
values), cases/<id>.yaml (each design as a case every `fin` command takes), designs.csv and
the rest of `table`; with --keep-results also results/<id>.h5. Meshes go to DIR/meshes and
are removed with each design's result unless kept.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import yaml

from .. import files
from ..config import ConfigError, with_values
from . import designs as ds
from . import table
from .evaluate import evaluate, one_line
from .spec import Study


class StudyError(RuntimeError):
    """A study folder that does not fit the command (an earlier study, nothing to resume)."""


class Interrupted(RuntimeError):
    """Ctrl-C during a study: the table of what finished is written."""


def _overrides(study: Study, design_id: str, values: dict, keep: bool) -> dict:
    """A design's case: the base with the design's values, its own name (so that its mesh and
    result are its own), two media of four modes for the modal metrics, and without field
    snapshots unless the results are kept."""
    base = study.base
    over = {"name": f"{base.name}-{design_id}", **values}
    if "modal" in study.analyses:
        over["modal.media"] = ["vacuum", "water"]
        over["modal.modes"] = 4
    if "dynamic" in study.analyses and not keep:
        over["dynamic.save_every"] = 10 ** 9
    return over


def make_designs(study: Study, ids: list, values: list, out: Path, keep: bool) -> tuple[list, list]:
    """(tasks, failed rows): each design's case checked and written to DIR/cases/<id>.yaml."""
    tasks, failed = [], []
    for did, vals in zip(ids, values):
        try:
            case = with_values(study.base, _overrides(study, did, vals, keep))
        except ConfigError as e:
            failed.append({"id": did, **vals, "status": "failed", "error": one_line(e)})
            continue
        files.write_bytes(out / "cases" / f"{did}.yaml", case.resolved_yaml().encode())
        tasks.append({"id": did, "values": vals, "case": case, "analyses": study.analyses,
                      "result": str(out / "results" / f"{did}.h5"), "mesh_dir": str(out / "meshes"), "keep": keep})
    return tasks, failed


def _manifest(study: Study, ids, values) -> dict:
    return {"study": str(Path(study.source).resolve()), "base": str(study.base_path.resolve()),
            "analyses": list(study.analyses), "designs": {i: v for i, v in zip(ids, values)}}


def _start(out: Path, resume: bool, manifest: dict | None) -> list[dict]:
    """Check the folder against --resume; the rows already done."""
    files.check_writable(out, directory=True)
    had = (out / "study.yaml").exists()
    if had and not resume:
        raise StudyError(f"{out} holds a study already: --resume continues it, another -o starts a new one")
    if not had and resume:
        raise StudyError(f"{out} holds no study to resume")
    if not had:
        if manifest is not None:
            files.write_bytes(out / "study.yaml", yaml.safe_dump(manifest, sort_keys=False).encode())
        return []
    old = yaml.safe_load((out / "study.yaml").read_text())
    if manifest is not None and old != manifest:
        raise StudyError(f"{out} was made by another study (or the study file has changed since); "
                         "use another -o")
    return table.read(out) if (out / "designs.csv").exists() else []


def _engine(workers, scheduler, tls, warn):
    """The engine asked for, checked (certificate files, addresses) and warned about (a plain
    tcp:// scheduler on another machine) before any folder is made; connected by its `with`."""
    from .engine import Engine, plain_warning

    eng = Engine(workers, scheduler, tls)
    msg = plain_warning(scheduler)
    if msg and warn:
        warn(msg)
    return eng


def run_sweep(study: Study, out: str | Path, workers: int | None = None, scheduler: str | None = None,
              keep: bool = False, resume: bool = False, progress=None, status=None, tls: dict | None = None,
              warn=None) -> dict:
    """Evaluate every design of the study; returns the rows and the files written. The engine is
    connected before the study folder is made, so that a cluster that refuses leaves nothing."""
    with _engine(workers, scheduler, tls, warn) as eng:
        return _sweep(study, Path(out), eng, keep, resume, progress, status)


def _sweep(study: Study, out: Path, eng, keep: bool, resume: bool, progress, status) -> dict:
    say = status or (lambda m: None)
    values = ds.sample(study.vary, study.sampling, study.samples, study.seed)
    ids = ds.design_ids(len(values))
    done = {r["id"]: r for r in _start(out, resume, _manifest(study, ids, values))}
    tasks, failed = make_designs(study, ids, values, out, keep)
    rows = list(done.values()) + [r for r in failed if r["id"] not in done]
    todo = [t for t in tasks if t["id"] not in done]
    cols = table.columns(study.keys, study.metrics)
    total = len(ids)
    t0 = time.perf_counter()

    def tick(running):
        if progress:
            progress(len(rows), sum(r["status"] == "failed" for r in rows), running, total, time.perf_counter() - t0)

    say(f"{total} designs, {len(todo)} to evaluate" + (f" ({len(done)} done before)" if done else ""))
    table.write(out, rows, cols, parquet=False)
    if todo:
        say(f"engine: {eng.n_workers} workers at {eng.address}")
        futures = {eng.submit(evaluate, t): t for t in todo}
        tick(min(len(todo), eng.n_workers))
        try:
            for fut in eng.as_completed(list(futures)):
                rows.append(_row(fut, futures[fut]))
                table.write(out, rows, cols, parquet=False)
                tick(min(total - len(rows), eng.n_workers))
        except KeyboardInterrupt:
            table.write(out, rows, cols, parquet=False)
            raise Interrupted(f"interrupted: {len(rows)} of {total} designs finished ({out / 'designs.csv'}); "
                              "--resume does the rest") from None
    table.write(out, rows, cols)
    written = [out / "designs.csv", out / "designs.parquet", out / "columns.csv"]
    written += table.plots(out, rows, study.keys, study.metrics)
    return {"rows": rows, "written": written, "todo": len(todo), "time": time.perf_counter() - t0}


def _row(fut, task) -> dict:
    """The row of a finished future: the design's values and what evaluate returned."""
    try:
        r = fut.result()
    except Exception as e:  # noqa: BLE001 -- the worker gave up on it (killed too often, ...)
        r = {"id": task["id"], "status": "failed", "error": f"not evaluated ({type(e).__name__}: {e})"}
    r.pop("phases", None)
    return {**task["values"], **r}


# ----------------------------------------------------------------------------- optimize

def run_optimize(study: Study, out: str | Path, workers: int | None = None, scheduler: str | None = None,
                 keep: bool = False, resume: bool = False, progress=None, status=None, tls: dict | None = None,
                 warn=None) -> dict:
    """optuna's ask/tell in the driver, the trials evaluated on the engine, as many in flight as
    there are workers; the optuna study is stored in DIR/optuna.db, so that --resume goes on.
    The engine is connected before the study folder is made."""
    with _engine(workers, scheduler, tls, warn) as eng:
        return _optimize(study, Path(out), eng, keep, resume, progress, status)


def _optimize(study: Study, out: Path, eng, keep: bool, resume: bool, progress, status) -> dict:
    import optuna

    say = status or (lambda m: None)
    opt = study.optimize
    manifest = {"study": str(Path(study.source).resolve()), "base": str(study.base_path.resolve()),
                "analyses": list(study.analyses), "optimize": {"variables": list(opt.variables),
                                                              "objectives": opt.objectives,
                                                              "constraints": [c.text for c in opt.constraints]}}
    rows = _start(out, resume, manifest)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    dists = {k: (optuna.distributions.CategoricalDistribution(list(v.choices)) if v.choices is not None
                 else optuna.distributions.FloatDistribution(v.lo, v.hi)) for k, v in opt.variables.items()}

    def constraints(trial):
        return trial.user_attrs.get("constraints", [1.0] * len(opt.constraints))

    # optuna 5 reads a trial's constraints from Trial.set_constraint and deprecates constraints_func
    modern = int(optuna.__version__.split(".")[0]) >= 5
    cf = constraints if (opt.constraints and not modern) else None
    sampler = (optuna.samplers.NSGAIISampler(seed=opt.seed, constraints_func=cf) if opt.sampler == "nsga2"
               else optuna.samplers.TPESampler(seed=opt.seed, constraints_func=cf))
    storage = f"sqlite:///{(out / 'optuna.db').resolve()}"
    st = optuna.create_study(study_name="fin-optimize", storage=storage, sampler=sampler, load_if_exists=resume,
                             directions=["maximize" if d == "max" else "minimize" for d in opt.objectives.values()])
    # Trials an interruption left running are failed and asked again.
    for t in st.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        st.tell(t.number, state=optuna.trial.TrialState.FAIL)
        st.enqueue_trial(t.params)
        rows = [r for r in rows if r["id"] != f"t{t.number:04d}"]
    cols = table.columns(study.keys, study.metrics)
    finished = len(rows)
    say(f"{opt.trials} trials, {finished} done before" if finished else f"{opt.trials} trials")
    t0 = time.perf_counter()

    def feasible(r):
        env = ds.constraint_env(r, study.base)
        return all(c.value(env) <= 0 for c in opt.constraints)

    def tick(running):
        if progress:
            progress(len(rows), sum(r["status"] == "failed" for r in rows), running, opt.trials, time.perf_counter() - t0)

    say(f"engine: {eng.n_workers} workers at {eng.address}")
    ac = eng.as_completed()
    flight = {}

    def ask():
        trial = st.ask(dists)
        did = f"t{trial.number:04d}"
        tasks, failed = make_designs(study, [did], [dict(trial.params)], out, keep)
        if failed:
            st.tell(trial, state=optuna.trial.TrialState.FAIL)
            rows.append(failed[0])
            return
        fut = eng.submit(evaluate, tasks[0])
        flight[fut] = (trial, tasks[0])
        ac.add(fut)

    try:
        while len(rows) + len(flight) < opt.trials and len(flight) < eng.n_workers:
            ask()
        tick(len(flight))
        for fut in ac:
            trial, task = flight.pop(fut)
            row = _row(fut, task)
            rows.append(row)
            case = task["case"]
            objs = [row.get(m, math.nan) for m in opt.objectives]
            if row["status"] == "ok" and all(math.isfinite(float(v)) for v in objs):
                env = ds.constraint_env(row, case)
                values = [c.value(env) for c in opt.constraints]
                trial.set_user_attr("constraints", values)
                if modern:
                    for i, v in enumerate(values):
                        trial.set_constraint(f"c{i}", float(v))
                st.tell(trial, [float(v) for v in objs])
            else:
                st.tell(trial, state=optuna.trial.TrialState.FAIL)
            table.write(out, rows, cols, parquet=False)
            while len(rows) + len(flight) < opt.trials and len(flight) < eng.n_workers:
                ask()
            tick(len(flight))
    except KeyboardInterrupt:
        table.write(out, rows, cols, parquet=False)
        raise Interrupted(f"interrupted: {len(rows)} of {opt.trials} trials finished ({out / 'designs.csv'}); "
                          "--resume goes on from there") from None
    table.write(out, rows, cols)
    front = table.pareto(rows, opt.objectives, feasible)
    front_cols = [c for c in cols if c[0] not in ("status", "error")]
    files.write_bytes(out / "pareto.csv", table.frame(front, front_cols).to_csv(index=False, float_format="%.12g").encode())
    best = []
    for r in front:
        text = (out / "cases" / f"{r['id']}.yaml").read_text()
        best.append(out / "best" / f"{r['id']}.yaml")
        files.write_bytes(best[-1], (f"# a Pareto design of {study.source}: "
                                     + ", ".join(f"{m} {r[m]:.6g}" for m in opt.objectives) + "\n" + text).encode())
    written = [out / "designs.csv", out / "pareto.csv", *best, *table.plots(out, rows, study.keys, study.metrics)]
    written.append(pareto_plot(out, rows, front, opt.objectives, feasible))
    if study.base.fin.planform is not None and front:             # a plate's: its fins drawn
        written.append(pareto_fins(out, front, opt.objectives))
    return {"rows": rows, "pareto": front, "written": [w for w in written if w], "time": time.perf_counter() - t0}


def pareto_fins(out: Path, front, objectives: dict, most: int = 12) -> Path:
    """The Pareto designs of a 3D study drawn (at most `most`, by the first objective): each
    planform's outline with its plies counted over it (`meshing.planform.ply_counts`), titled
    with the design, its objectives and its tip deflection in the swim."""
    from ..config import parse_case
    from ..meshing.planform import ply_counts
    from ..report.plots import pyplot, save

    first = next(iter(objectives))
    order = sorted(front, key=lambda r: -r[first] if objectives[first] == "max" else r[first])[:most]
    plt = pyplot()
    n = len(order)
    cols = min(n, 4)
    nrows = (n + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(3.2 * cols, 3.0 * nrows), constrained_layout=True, squeeze=False)
    cases = [parse_case((out / "cases" / f"{r['id']}.yaml").read_text(), str(out / "cases" / f"{r['id']}.yaml"))
             for r in order]
    most_plies = max(max(len(c.fin.layers) for c in cases), 1)           # one colour scale for all
    image = None
    for ax, r, case in zip(axes.ravel(), order, cases):
        xs, zs, counts = ply_counts(case, 64, aspect=1.0)
        shown = np.ma.masked_less(counts, 0)
        image = ax.pcolormesh(xs, zs, shown, cmap="viridis", vmin=0, vmax=most_plies, shading="nearest")
        P = np.asarray(case.fin.planform.outline + (case.fin.planform.outline[0],))
        ax.plot(P[:, 0], P[:, 1], "k-", lw=1)
        ax.set_aspect("equal")
        tip = r.get("swim_tip_peak", math.nan)
        ax.set_title(f"{r['id']}\n" + "\n".join(f"{m} {r[m]:.4g}" for m in objectives)
                     + f"\ntip {tip * 1e3:.0f} mm, {case.fin.planform.area:.3g} m^2", fontsize=7)
        ax.tick_params(labelsize=6)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.6, label="plies")
    fig.supxlabel("x from the root [m]", fontsize=8)
    fig.supylabel("z across [m]", fontsize=8)
    return save(fig, out / "pareto-fins.png")


def pareto_plot(out: Path, rows, front, objectives: dict, feasible) -> Path | None:
    """The trials in the objectives' plane (the first two), the Pareto set marked."""
    from ..report.plots import pyplot, save

    names = list(objectives)
    ok = [r for r in rows if r.get("status") == "ok"]
    if not ok:
        return None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    x = names[0]
    y = names[1] if len(names) > 1 else "mass"
    for group, style, label in (([r for r in ok if not feasible(r)], "x", "infeasible"),
                                ([r for r in ok if feasible(r)], "o", "feasible"),
                                (front, "*", "Pareto set")):
        if group:
            ax.plot([r[x] for r in group], [r[y] for r in group], style, ms=9 if style == "*" else 5, label=label)
    ax.set_xlabel(f"{x} [{ds.METRICS[x][0]}] ({objectives[x]})")
    ax.set_ylabel(f"{y} [{ds.METRICS[y][0]}]" + (f" ({objectives[y]})" if y in objectives else ""))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, out / "pareto.png")
