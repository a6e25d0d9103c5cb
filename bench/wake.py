"""fincli benchmark of the 3D lattice's cost against its size: a rigid rectangle (chord 1 m) of
aspect ratio 4, 8, 16 and 32 heaving 0.05 c at k = 0.5 in a 1 m/s stream, at `fin swim`'s 3D
defaults (16 chordwise rings, as many across the span up to AR 4 and 4 to a chord of span above:
`swim.lattice_rings`; 128 steps a cycle, the wake
kept for 40 chords and merged past 16 steps), from rest until the last two cycles' mean thrust
and power agree within swim.CYCLE_TOLERANCE (as `fin swim` runs).

    python bench/wake.py              (AR 4 and 8 run to the end; 16 and 32 timed over 2 cycles)
    python bench/wake.py --all        (every aspect ratio to the end)

Prints, for each: the rings, the wake's segments at the end, the time a step and its parts (the
wake's sum on the lattice, the newest stretch, the step's dense solve), the solver's LU
factorisations and GMRES iterations (`stream3d.StepSolver`), the cycles and the whole run's time.
A run timed over 2 cycles only says so, and its whole-run time is the per-step time times the
steps AR 8 needed (marked "est.").
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def run(aspect: float, cycles: int | None) -> dict:
    from threadpoolctl import threadpool_limits

    from fincli import swim
    from fincli.dynamic import Motion
    from fincli.flow import lattice as lat
    from fincli.flow import stream3d as s3
    from fincli.flow.lattice import Lattice

    c, U, k, spc = 1.0, 1.0, 0.5, swim.MIN_STEPS
    outline = [(0.0, -aspect * c / 2), (c, -aspect * c / 2), (c, aspect * c / 2), (0.0, aspect * c / 2)]
    nc = swim.CHORD_PANELS
    ns = swim.spanwise_rings(nc, aspect, 1.0)
    L = Lattice.of(outline, nc, ns)
    f = k * U / (math.pi * c)
    dt = 1 / (f * spc)
    t0 = time.perf_counter()
    s = s3.Stream3D(s3.rigid(L), L, Motion(0.0, 0.05 * c, 0.0, 2 * math.pi * f), np.zeros(3), np.zeros(3), U,
                    1000.0, dt, max_age=math.ceil(40 * c / (U * dt)), merge_after=s3.MERGE_AFTER)
    setup = time.perf_counter() - t0
    parts = {"wake sum": 0.0, "newest stretch": 0.0, "solve": 0.0}
    timed = {"wake sum": [(s3.Stream3D, "wake_velocity")],
             "newest stretch": [(s3.Stream3D, "newest_velocity"), (s3.Stream3D, "newest_at")],
             "solve": [(s3.StepSolver, "solve")]}
    originals = {(cls, name): getattr(cls, name) for pairs in timed.values() for cls, name in pairs}

    def clock(key, fn):
        def wrapped(*a, **kw):
            t = time.perf_counter()
            out = fn(*a, **kw)
            parts[key] += time.perf_counter() - t
            return out
        return wrapped

    for key, pairs in timed.items():
        for cls, name in pairs:
            setattr(cls, name, clock(key, originals[cls, name]))
    means, n = [], 0
    t0 = time.perf_counter()
    try:
        with threadpool_limits(1, user_api="blas"):
            while True:
                T, P = [], []
                for _ in range(spc):
                    o = s.step()
                    T.append(o["thrust"])
                    P.append(o["power"])
                n += spc
                means.append((np.mean(T), np.mean(P)))
                if cycles is not None and len(means) >= cycles:
                    break
                if len(means) > 1 and swim._change(means[-2], means[-1]) < swim.CYCLE_TOLERANCE:
                    break
                if len(means) >= swim.MAX_CYCLES:
                    break
    finally:
        for (cls, name), fn in originals.items():
            setattr(cls, name, fn)
    wall = time.perf_counter() - t0
    segs = len(s.wake_segments(s.world(s.body["rings"][-1], n * dt))[0])
    return {"AR": aspect, "rings": L.size, "segments": segs, "targets": L.size + len(s.seg_at), "steps": n,
            "cycles": len(means), "setup": setup, "wall": wall, "per_step": wall / n,
            "parts": {k: v / n for k, v in parts.items()}, "factorisations": s.solver.factorisations,
            "iterations": s.solver.iterations, "complete": cycles is None, "thrust": means[-1][0]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--all", action="store_true", help="every aspect ratio to the end")
    args = ap.parse_args()
    rows = []
    for aspect in (4, 8, 16, 32):
        full = args.all or aspect <= 8
        rows.append(run(aspect, None if full else 2))
    steps8 = next(r["steps"] for r in rows if r["AR"] == 8)
    from fincli import swim

    nc = swim.CHORD_PANELS
    print(f"rigid rectangles at the 3D defaults ({nc} x {swim.spanwise_rings(nc, 4.0, 1.0)} rings at AR 4, as many across "
          f"a metre of span above, 128 steps a cycle, wake 40 chords, merged)")
    print(f"{'AR':>3} {'rings':>6} {'targets':>7} {'wake segs':>9} {'ms/step':>8} {'wake sum':>9} {'newest':>7} "
          f"{'solve':>6} {'LU':>4} {'GMRES it':>8} {'cycles':>6} {'run [s]':>9} {'setup [s]':>9}")
    for r in rows:
        p = r["parts"]
        run_s = r["wall"] if r["complete"] else r["per_step"] * steps8
        est = "" if r["complete"] else " est."
        print(f"{r['AR']:>3g} {r['rings']:>6} {r['targets']:>7} {r['segments']:>9} {1e3 * r['per_step']:>8.1f} "
              f"{1e3 * p['wake sum']:>9.1f} {1e3 * p['newest stretch']:>7.1f} {1e3 * p['solve']:>6.1f} "
              f"{r['factorisations']:>4} {r['iterations']:>8} {r['cycles']:>6}{'' if r['complete'] else '*':1} "
              f"{run_s:>8.1f}{est} {r['setup']:>9.2f}")
    print("(* timed over 2 cycles; est.: its time a step times AR 8's steps)")
    base = rows[0]
    for r in rows[1:]:
        work = r["targets"] * r["segments"] / (base["targets"] * base["segments"])
        print(f"AR {r['AR']:g} / AR {base['AR']:g}: time a step x{r['per_step'] / base['per_step']:.1f}, "
              f"targets x segments x{work:.1f}, rings x{r['rings'] / base['rings']:.0f}")


if __name__ == "__main__":
    main()
