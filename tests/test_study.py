"""fin sweep and fin optimize: the study file, the table against single fin runs, a real
scheduler with a worker killed, Ctrl-C and --resume, and an optimum that is known.

Every cluster here is on 127.0.0.1 and is stopped by the test that starts it."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import fin, interruptible_child

BASE = """name: sw
fin:
  layers:
    - {length: 0.6, angle: 0}
    - {length: 0.4, angle: 90}
mesh: {fin_size: 2.9e-3, far_size: 0.4}
dynamic: {duration: 1.0, time_step: 0.01, kinematics: {frequency: 1.0}}
"""
# About 3 s a design on this machine: long enough to kill a worker or interrupt the driver mid-sweep.
SLOW = """name: slow
fin:
  layers:
    - {length: 0.6, angle: 0}
    - {length: 0.4, angle: 90}
mesh: {fin_size: 1.45e-3, far_size: 0.15}
modal: {modes: 4}
dynamic: {duration: 4.0, time_step: 0.01, solver: full}
"""
GRID = """base: base.yaml
vary:
  fin.layers[1].length: [0.3, 0.5, 0.7]     # 0.7 is longer than the ply below: a failed design
  fin.layers[1].angle: [0, 45, 90]
analyses: [modal, dynamic]
"""


@pytest.fixture
def study_dir(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "slow.yaml").write_text(SLOW)
    (tmp_path / "grid.yaml").write_text(GRID)
    return tmp_path


BAD = [
    ("vary:\n  fin.layers[1].length: [0.3]\n", "base", "required"),
    ("base: nowhere.yaml\nvary:\n  fin.layers[1].length: [0.3]\n", "base", "not found"),
    ("base: base.yaml\nvary:\n  fin.layrs[1].length: [0.3]\n", "vary.fin.layrs[1].length", "no such key"),
    ("base: base.yaml\nvary:\n  fin.layers[1].lenght: [0.3]\n", "vary.fin.layers[1].lenght", "no such key"),
    ("base: base.yaml\nvary:\n  fin.layers[1].length: {from: 0.3, to: 0.5}\n", "vary.fin.layers[1].length.num",
     "grid"),
    ("base: base.yaml\nvary:\n  fin.layers[1].length: [0.3]\nsampling: sobol\n", "samples", "required"),
    ("base: base.yaml\nvary:\n  fin.layers[1].length: [0.3]\ncolour: red\n", "colour", "unknown key"),
    ("base: base.yaml\nvary:\n  fin.layers[1].length: [0.3]\nanalyses: [modal, static]\n", "analyses[1]", "dynamic"),
    ("base: base.yaml\nanalyses: [modal]\noptimize:\n  variables:\n    fin.layers[1].length: {from: 0.3, to: 0.5}\n"
     "  objectives: {thrust_mean: max}\n", "optimize.objectives.thrust_mean", "dynamic analysis"),
    ("base: base.yaml\noptimize:\n  variables:\n    fin.layers[1].length: {from: 0.3, to: 0.5}\n"
     "  objectives: {f1_water: max}\n  constraints: ['tip_peak <= speed']\n", "optimize.constraints[0]", "unknown name"),
]


@pytest.mark.parametrize("text, key, words", BAD)
def test_bad_study_file_is_one_line_exit_2(study_dir, text, key, words):
    p = study_dir / "bad.yaml"
    p.write_text(text)
    r = fin("sweep", p, "-o", study_dir / "out")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = [line for line in r.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and f"{p}: {key}" in lines[0] and words in lines[0], r.stderr
    assert not (study_dir / "out").exists()


def metrics_from_single_runs(case_file: Path, tmp: Path) -> dict:
    """f1 in vacuum and water, and the last-cycle thrust mean and lift RMS, from `fin modal`
    and `fin dynamic` on the design's own case file, read straight from the HDF5."""
    out = tmp / f"{case_file.stem}.h5"
    for cmd in ("modal", "dynamic"):
        r = fin(cmd, case_file, "-o", out, "--mesh-dir", tmp / "m")
        assert r.returncode == 0, r.stderr
    with h5py.File(out) as f:
        share = f["modal/water/fin_energy_fraction"][()]
        t, thrust, lift = (f["dynamic"][k][()] for k in ("time", "thrust", "lift"))
        # one cycle at 1 Hz in 1 s: the last complete cycle is the run but its last sample, t = 1 s,
        # which opens the next cycle
        cyc = t < 1.0 - 1e-9
        return {"f1_vacuum": f["modal/vacuum/frequency"][0], "f1_water": f["modal/water/frequency"][()][share > 0.5][0],
                "thrust_mean": thrust[cyc].mean(), "lift_rms": np.sqrt(np.mean(lift[cyc] ** 2)),
                "tip_peak": np.abs(f["dynamic/tip_displacement"][()][:, 1]).max()}


def test_grid_on_a_local_cluster_equals_single_runs(study_dir, tmp_path):
    r = fin("sweep", study_dir / "grid.yaml", "-o", study_dir / "out", "--workers", 2)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(study_dir / "out" / "designs.csv").fillna({"error": "", "window": ""})
    assert len(df) == 9 and list(df["id"]) == [f"d{i:04d}" for i in range(1, 10)]
    failed = df[df.status == "failed"]
    assert set(failed["fin.layers[1].length"]) == {0.7}
    assert all("longer than the ply below" in e for e in failed["error"])
    ok = df[df.status == "ok"]
    assert len(ok) == 6 and set(ok.window) == {"last cycle"}
    for _, row in ok.iloc[[0, 4]].iterrows():
        ref = metrics_from_single_runs(study_dir / "out" / "cases" / f"{row['id']}.yaml", tmp_path)
        for k, v in ref.items():
            assert row[k] == pytest.approx(v, rel=1e-9, abs=1e-12), k
    # The Parquet copy carries the units; the plots exist.
    import pyarrow.parquet as pq

    schema = pq.read_schema(study_dir / "out" / "designs.parquet")
    assert schema.field("f1_water").metadata[b"units"] == b"Hz"
    assert schema.field("fin.layers[1].length").metadata[b"units"] == b"m"
    assert (study_dir / "out" / "plots" / "fin_layers_1_angle.png").stat().st_size > 10_000
    # A second sweep into the same folder is refused; fin report reads the folder.
    r = fin("sweep", study_dir / "grid.yaml", "-o", study_dir / "out")
    assert r.returncode == 2 and "--resume" in r.stderr
    r = fin("report", study_dir / "out", "-o", study_dir / "rep")
    assert r.returncode == 0, r.stderr
    text = (study_dir / "rep" / "README.md").read_text()
    assert "d0007" in text and "longer than the ply below" in text and "fin_layers_1_angle.png" in text


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def scheduler(tmp_path):
    """`dask scheduler` and two `dask worker` processes on 127.0.0.1, stopped afterwards."""
    dask = Path(sys.executable).with_name("dask")
    port = free_port()
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)]
    address = f"tcp://127.0.0.1:{port}"
    time.sleep(1.5)
    for _ in range(2):
        procs.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--nworkers", "1", "--host",
                                       "127.0.0.1", "--no-dashboard"], stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, start_new_session=True))
    time.sleep(3)
    yield address, procs
    for p in procs:
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait()


def rows_done(path: Path) -> int:
    try:
        return len(pd.read_csv(path / "designs.csv", keep_default_na=False).query("status == 'ok'"))
    except (FileNotFoundError, pd.errors.EmptyDataError):
        return 0


def wait_for(cond, timeout=120):
    t0 = time.time()
    while not cond():
        if time.time() - t0 > timeout:
            pytest.fail("timed out")
        time.sleep(0.2)


def test_a_real_scheduler_survives_a_killed_worker(study_dir, scheduler):
    address, procs = scheduler
    (study_dir / "s.yaml").write_text("base: slow.yaml\nvary:\n  fin.layers[1].length: {from: 0.2, to: 0.5, num: 2}\n"
                                      "  fin.layers[1].angle: [0, 90]\n")
    out = study_dir / "out"
    p = subprocess.Popen([sys.executable, "-m", "fincli", "sweep", study_dir / "s.yaml", "-o", out, "--scheduler",
                          address], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: rows_done(out) >= 1)
    os.killpg(procs[1].pid, signal.SIGKILL)          # one worker and its nanny, mid-sweep
    stdout, stderr = p.communicate(timeout=300)
    assert p.returncode == 0, stderr
    df = pd.read_csv(out / "designs.csv", keep_default_na=False)
    assert len(df) == 4 and set(df.status) == {"ok"}, df


def test_interrupted_sweep_resumes_with_only_the_rest(study_dir):
    (study_dir / "s.yaml").write_text("base: slow.yaml\nvary:\n  fin.layers[1].length: {from: 0.2, to: 0.5, num: 4}\n")
    out = study_dir / "out"
    p = subprocess.Popen([sys.executable, "-m", "fincli", "sweep", study_dir / "s.yaml", "-o", out, "--workers", "1"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=interruptible_child)
    wait_for(lambda: rows_done(out) >= 1)
    p.send_signal(signal.SIGINT)
    _, stderr = p.communicate(timeout=120)
    assert p.returncode == 130 and "Traceback" not in stderr, stderr
    assert "--resume does the rest" in stderr
    done = rows_done(out)
    assert 1 <= done < 4
    before = pd.read_csv(out / "designs.csv", keep_default_na=False)
    r = fin("sweep", study_dir / "s.yaml", "-o", out, "--workers", "1", "--resume")
    assert r.returncode == 0, r.stderr
    assert f"4 designs, {4 - done} to evaluate ({done} done before)" in r.stderr
    after = pd.read_csv(out / "designs.csv", keep_default_na=False)
    assert len(after) == 4 and set(after.status) == {"ok"}
    kept = after.set_index("id").loc[before.query("status == 'ok'")["id"]]
    np.testing.assert_array_equal(kept["f1_water"].to_numpy(), before.query("status == 'ok'")["f1_water"].to_numpy())


OPT = """base: base.yaml
analyses: [modal]
optimize:
  variables:
    fin.layers[1].length: {from: 0.1, to: 0.6}
  objectives: {mass: min}
  constraints: ["f1_vacuum >= TARGET"]
  trials: 24
  seed: 3
"""


def test_optimize_finds_a_known_optimum(study_dir, tmp_path):
    """Lightest fin whose dry f1 reaches a target, over the second ply's length: the mass grows
    with the length, so the optimum is the length where f1 meets the target, found here by
    bisection with single fin runs. The Pareto set (one objective: the best design) is feasible,
    and its best/<id>.yaml, rerun by fin modal, gives its metrics."""
    from fincli import modal
    from fincli.config import parse_case
    from fincli.runs import prepare

    def f1(length):
        # a single fin run (in this process: the same model as fin modal's)
        case = yaml.safe_load(BASE)
        case["fin"]["layers"][1]["length"] = float(length)
        case["modal"] = {"media": ["vacuum"], "modes": 2}
        sys_ = prepare(parse_case(yaml.safe_dump(case), "<b>"), tmp_path / "m", water=False).system
        return float(modal.solve(sys_, "vacuum", 1).frequency[0])

    lo, hi = 0.1, 0.6
    target = 0.5 * (f1(lo) + f1(hi))
    for _ in range(5):                   # to 0.016 m, within the 0.02 asked of the optimiser
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f1(mid) < target else (lo, mid)
    (study_dir / "opt.yaml").write_text(OPT.replace("TARGET", f"{target:.6f}"))
    out = study_dir / "opt"
    r = fin("optimize", study_dir / "opt.yaml", "-o", out, "--workers", 2)
    assert r.returncode == 0, r.stderr
    pareto = pd.read_csv(out / "pareto.csv")
    assert len(pareto) == 1
    best = pareto.iloc[0]
    assert best["f1_vacuum"] >= target
    assert best["fin.layers[1].length"] == pytest.approx(0.5 * (lo + hi), abs=0.02)
    r = fin("modal", out / "best" / f"{best['id']}.yaml", "-o", tmp_path / "best.h5", "--mesh-dir", tmp_path / "m")
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "best.h5") as f:
        assert f["modal/vacuum/frequency"][0] == pytest.approx(best["f1_vacuum"], rel=1e-9)
    assert (out / "pareto.png").exists() and len(pd.read_csv(out / "designs.csv")) == 24


SWIM_BASE = """name: sv
fin:
  layers:
    - {length: 0.6, angle: 0}
    - {length: 0.4, angle: 90}
mesh: {fin_size: 2.9e-3, far_size: 0.4}
dynamic: {kinematics: {frequency: 0.6, phase: -90, pitch_amplitude: 20, heave_amplitude: 0.2}}
swim: {speed: 1.0, cycles: 4, steps_per_cycle: 64}
"""


def test_swim_sweep_against_single_runs(tmp_path):
    """analyses: [swim] on a LocalCluster of one worker: each design's swim metrics in designs.csv
    are those `fin swim` gives for its case, and the constraint names include them."""
    (tmp_path / "base.yaml").write_text(SWIM_BASE)
    (tmp_path / "s.yaml").write_text("base: base.yaml\nvary:\n  swim.speed: [0.8, 1.2]\nanalyses: [swim]\n")
    r = fin("sweep", tmp_path / "s.yaml", "-o", tmp_path / "out", "--workers", 1)
    assert r.returncode == 0, r.stderr
    t = pd.read_csv(tmp_path / "out" / "designs.csv")
    assert list(t["status"]) == ["ok", "ok"]
    for _, row in t.iterrows():
        one = tmp_path / f"{row['id']}.h5"
        assert fin("swim", tmp_path / "out" / "cases" / f"{row['id']}.yaml", "-o", one,
                   "--mesh-dir", tmp_path / "m").returncode == 0
        with h5py.File(one) as f:
            a = f["swim"].attrs
            for col, key in (("swim_thrust", "mean_thrust"), ("swim_net_thrust", "net_thrust"),
                             ("swim_power", "mean_power"), ("swim_efficiency", "efficiency"), ("strouhal", "strouhal")):
                assert row[col] == pytest.approx(a[key], rel=1e-9), col
    cols = pd.read_csv(tmp_path / "out" / "columns.csv")
    assert "swim_efficiency" in set(cols.iloc[:, 0])


def test_a_design_beyond_the_models_range_is_flagged():
    """An ok design whose pool tip swings beyond 20 % of the length (d0028 of the shipped A-3L sweep
    swung 1.367 m on a 0.8 m fin), whose linear swim bends beyond 10 %, or whose swim makes drag, is
    flagged in its row; one inside every range is not."""
    from fincli.config import load_case
    from fincli.study.designs import range_flags

    case = load_case(Path(__file__).resolve().parents[1] / "configs" / "A-3L.yaml")
    assert range_flags({"tip_peak": 0.1, "swim_tip_peak": 0.05, "_regime": "propulsion"}, case) == ""
    f = range_flags({"tip_peak": 1.367}, case)
    assert "1.37 m beyond 20% of the length" in f
    assert "fin.deflection: large" in range_flags({"swim_tip_peak": 0.12}, case)
    assert "drag" in range_flags({"_regime": "drag"}, case)


def test_the_shipped_sweep_has_no_design_that_fails_by_construction():
    """Every design of configs/studies/A-3L-sweep.yaml is a valid case (its second ply never
    longer than the first nor shorter than the third)."""
    from fincli.config import with_values
    from fincli.study.designs import sample
    from fincli.study.spec import load_study

    st = load_study(Path(__file__).resolve().parents[1] / "configs" / "studies" / "A-3L-sweep.yaml")
    designs = sample(st.vary, st.sampling, st.samples, st.seed)
    assert len(designs) == 36
    for values in designs:
        with_values(st.base, values)
