"""fincli benchmark: phase timings, model size, peak memory and the ratios that matter.

    python bench/bench.py                 # A-5L at the default mesh and two refinements
    python bench/bench.py --levels 1      # the default mesh only
    python bench/bench.py --steps 200     # more time steps per level

Each mesh level runs in a fresh process (so its peak memory is its own). Ratios:
  assembly / LU        assembling K, M, H, Q, C against one sparse LU of the coupled matrix
  water eig / LU       the whole water eigen-solve (8 modes) against that LU
  step / solve         one time step against one back-substitution with the step's LU (each
                       the mean over --steps of them)
  growth exponent      total time ~ dofs^k, fitted over the levels
Total time per level = mesh + assembly + ordering + vacuum and water eigen-solves + the time
steps (the nested-dissection ordering is computed once per system and serves every LU).
Each eigen-solve is timed cold, making its own factors; "eig all three" is `fin modal
--medium all`, where the three share the factors of K and H, and "eig water after vacuum"
the water solve within it (the way `fin modal` runs the default media, vacuum and water).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "A-5L.yaml"
MEDIA = ("vacuum", "water", "water-incompressible")


def best_of(fn, n=3):
    """The shortest of n runs of fn, and what that run returned."""
    best = None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
        if best is None or dt < best[0]:
            best = (dt, out)
    return best


def one_level(scale: float, steps: int) -> dict:
    sys.path.insert(0, str(ROOT))
    from fincli import dynamic as dyn
    from fincli import modal
    from fincli.config import load_case
    from fincli.geometry import build_mesh, get_mesh
    from fincli.strip.system import assemble

    base = load_case(CONFIG)
    case = load_case(CONFIG, {"mesh": {"fin_size": base.mesh.fin_size * scale}})
    r = {"scale": scale, "fin_size": case.mesh.fin_size}
    t0 = time.perf_counter()
    mesh = build_mesh(case)
    r["mesh"] = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as d:
        get_mesh(case, d)
        t0 = time.perf_counter()
        _, reused = get_mesh(case, d)
        r["mesh_reuse"] = time.perf_counter() - t0
        assert reused
    r["assembly"], s = best_of(lambda: assemble(case, mesh), 5)
    r["n_u"], r["n_p"] = s.n_u, s.n_p
    sc = modal.CoupledScaling.of(s)
    A, B = modal.coupled_blocks(s, sc)
    shifted = (A + (2 * np.pi * 0.5) ** 2 * B).tocsc()
    r["nnz"] = int(shifted.nnz)
    t0 = time.perf_counter()
    order = s.order("coupled")
    r["ordering"] = time.perf_counter() - t0
    r["lu"], lu = best_of(lambda: modal.factorize(shifted, order), 5)
    r["lu_fill"] = lu.fill
    b = np.ones(shifted.shape[0])
    r["solve"], _ = best_of(lambda: lu.solve(b), 5)
    lu = None  # free the factors before the next phase
    r["lu_kh"], _ = best_of(lambda: (s.drop_factors(), s.factor("K"), s.factor("H")), 3)

    def cold(solve):
        """An eigen-solve that makes its own factors (none shared from an earlier one)."""
        s.drop_factors()
        return solve(s, 8)

    r["eig_vacuum"], _ = best_of(lambda: cold(modal.solve_vacuum), 3)
    r["eig_water"], wres = best_of(lambda: cold(modal.solve_water), 3)
    r["eig_incompressible"], _ = best_of(lambda: cold(modal.solve_incompressible), 3)
    r["eig_all"], (_, runs) = best_of(lambda: (s.drop_factors(), [modal.solve(s, m, 8) for m in MEDIA]), 3)
    r["eig_water_shared"] = sum(runs[1].timings.values())
    s.drop_factors()
    r["f_water"] = wres.frequency.tolist()
    r["applications"] = wres.applications
    # Time stepping: the case's own step; the step matrix's LU and back-substitution.
    ops = dyn.coupled_operators(s)
    integ = dyn.Integrator(ops.M, ops.C, ops.K, case.dynamic.time_step, dyn.AlphaParameters.newmark(), order)
    r["step_lu"] = integ.factor_time
    bb = np.ones(ops.K.shape[0])
    # Mean over as many back-substitutions as there are steps, as the step time is a mean.
    t0 = time.perf_counter()
    for _ in range(steps):
        integ.lu.solve(bb)
    r["step_solve"] = (time.perf_counter() - t0) / steps
    integ = None
    out, _, tm = dyn.run(s, duration=steps * case.dynamic.time_step)
    r["step"] = tm["per_step"]
    r["dynamic_setup"] = tm["setup"]
    r["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    r["total"] = (r["mesh"] + r["assembly"] + r["ordering"] + r["eig_vacuum"] + r["eig_water"]
                  + tm["setup"] + tm["stepping"])
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--levels", type=int, default=3, help="number of mesh levels (fin_size x 1, 1/sqrt2, 1/2)")
    ap.add_argument("--steps", type=int, default=100, help="time steps per level")
    ap.add_argument("--level", type=float, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.level is not None:
        print(json.dumps(one_level(a.level, a.steps)))
        return
    scales = [1.0, 2 ** -0.5, 0.5][: a.levels]
    rows = []
    for sc in scales:
        p = subprocess.run([sys.executable, __file__, "--level", str(sc), "--steps", str(a.steps)],
                           capture_output=True, text=True, cwd=ROOT)
        if p.returncode != 0:
            sys.exit(f"level {sc} failed:\n{p.stderr}")
        rows.append(json.loads(p.stdout.strip().splitlines()[-1]))
    import scipy

    print(f"fincli benchmark, {CONFIG.name}, {time.strftime('%Y-%m-%d %H:%M %Z')}")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"numpy {np.__version__}, scipy {scipy.__version__}")
    print()
    fields = [("u dofs", "n_u", "d"), ("p dofs", "n_p", "d"), ("nnz", "nnz", "d"), ("LU fill", "lu_fill", "d"),
              ("mesh [s]", "mesh", ".3f"), ("mesh reuse [s]", "mesh_reuse", ".3f"),
              ("assembly [s]", "assembly", ".3f"), ("ordering [s]", "ordering", ".3f"), ("LU [s]", "lu", ".3f"),
              ("back-subst. [s]", "solve", ".4f"), ("LU of K and H [s]", "lu_kh", ".3f"),
              ("eig vacuum [s]", "eig_vacuum", ".3f"), ("eig water [s]", "eig_water", ".3f"),
              ("  back-substitutions", "applications", "d"),
              ("eig water after vacuum [s]", "eig_water_shared", ".3f"),
              ("eig water-incomp. [s]", "eig_incompressible", ".3f"), ("eig all three [s]", "eig_all", ".3f"),
              ("step LU [s]", "step_lu", ".3f"), ("step back-subst. [s]", "step_solve", ".4f"),
              ("time step [s]", "step", ".4f"), ("peak memory [MB]", "peak_rss_mb", ".0f"), ("total [s]", "total", ".2f")]
    cols = [("fin_size [mm]", lambda r: f"{r['fin_size'] * 1e3:.3f}")]
    cols += [(label, lambda r, k=key, f=fmt: format(r[k], f)) for label, key, fmt in fields]
    cols += [("ratio assembly / LU (<= 0.3)", lambda r: f"{r['assembly'] / r['lu']:.2f}"),
             ("ratio water eig / LU (<= 1.5)", lambda r: f"{r['eig_water'] / r['lu']:.2f}"),
             ("ratio step / back-subst. (<= 1.3)", lambda r: f"{r['step'] / r['step_solve']:.2f}"),
             ("  water eig after vacuum / LU", lambda r: f"{r['eig_water_shared'] / r['lu']:.2f}"),
             ("water f1 [Hz]", lambda r: f"{r['f_water'][0]:.5f}")]
    w = max(len(c) for c, _ in cols)
    print(f"{'':<{w}}  " + "  ".join(f"{'level ' + str(i):>12}" for i in range(len(rows))))
    for name, fmt in cols:
        print(f"{name:<{w}}  " + "  ".join(f"{fmt(r):>12}" for r in rows))
    if len(rows) > 1:
        dofs = np.array([r["n_u"] + r["n_p"] for r in rows], float)
        tot = np.array([r["total"] for r in rows])
        k = np.polyfit(np.log(dofs), np.log(tot), 1)[0]
        print(f"\ntotal time ~ dofs^{k:.2f} (target <= 1.3) over {len(rows)} levels")


if __name__ == "__main__":
    main()
