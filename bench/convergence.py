"""fincli benchmark of the 3D lattice's convergence at `fin swim`'s defaults: a rigid rectangle of
aspect ratio 4 (chord 1 m) heaving 0.05 c at k = 0.5 in a 1 m/s stream, 128 steps a cycle, the
wake kept for 40 chords and merged (as `fin swim` runs), four cycles from rest; the lift's
amplitude and the mean thrust over the last cycle against the rings along the chord (n_c) and
across the span (n_s), and against the steps a cycle.

    python bench/convergence.py

Prints each run, the observed order and Richardson's limit along the chord (from n_c = 8, 16,
32), and the defaults' error from that limit.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def run(nc: int, ns: int, spc: int = 128, cycles: int = 4, aspect: float = 4.0) -> tuple[float, float, float]:
    from threadpoolctl import threadpool_limits

    from fincli.dynamic import Motion
    from fincli.flow import stream3d as s3
    from fincli.flow.lattice import Lattice

    c, U, k, h = 1.0, 1.0, 0.5, 0.05
    f = k * U / (math.pi * c)
    w = 2 * math.pi * f
    L = Lattice.of([(0.0, -aspect / 2), (c, -aspect / 2), (c, aspect / 2), (0.0, aspect / 2)], nc, ns)
    dt = 1 / (f * spc)
    t0 = time.perf_counter()
    s = s3.Stream3D(s3.rigid(L), L, Motion(0.0, h * c, 0.0, w), np.zeros(3), np.zeros(3), U, 1000.0, dt,
                    max_age=math.ceil(40 * c / (U * dt)), merge_after=s3.MERGE_AFTER)
    with threadpool_limits(1, user_api="blas"):
        out = [s.step() for _ in range(cycles * spc)][-spc:]
    t = np.array([o["time"] for o in out])
    lift = abs(2 * np.mean(np.array([o["lift"] for o in out]) * np.exp(-1j * w * t)))
    return lift, float(np.mean([o["thrust"] for o in out])), time.perf_counter() - t0


def main():
    from fincli import swim

    nc0 = swim.CHORD_PANELS
    ns0 = swim.spanwise_rings(nc0, 4.0, 1.0)
    print(f"rigid AR 4 rectangle in heave (h / c 0.05, k 0.5); the defaults: {nc0} x {ns0} rings, 128 steps a cycle")
    print(f"{'n_c':>4} {'n_s':>4} {'steps':>5} {'lift amp [N]':>12} {'thrust [N]':>10} {'time [s]':>8}")
    rows = {}
    chord = (nc0 // 2, nc0, 2 * nc0, 4 * nc0)
    for nc, ns, spc in ((nc0, ns0, 128), (nc0, 4 * ns0, 128), (nc0, ns0, 64), (nc0, ns0, 256),
                        *((n, ns0, 128) for n in chord if n != nc0)):
        rows[nc, ns, spc] = run(nc, ns, spc)
        L, T, sec = rows[nc, ns, spc]
        print(f"{nc:>4} {ns:>4} {spc:>5} {L:>12.4f} {T:>10.5f} {sec:>8.1f}", flush=True)
    for i, name in ((0, "lift amplitude"), (1, "mean thrust")):
        default = rows[nc0, ns0, 128][i]
        for three in (chord[:3], chord[1:]):
            a, b, c = (rows[n, ns0, 128][i] for n in three)
            ratio = (a - b) / (b - c)
            p = math.log2(ratio) if ratio > 1 else float("nan")
            limit = c - (b - c) / (ratio - 1) if ratio > 1 else float("nan")
            print(f"{name}: along the chord from {three[0]}, {three[1]}, {three[2]} rings order {p:.2f}, limit {limit:.4f}; "
                  f"the defaults {100 * (default / limit - 1):+.2f} %")
        print(f"{name}: across the span {4 * ns0} against {ns0} rings {100 * (rows[nc0, 4 * ns0, 128][i] / default - 1):+.3f} %; "
              f"steps 128 against 256 {100 * (default / rows[nc0, ns0, 256][i] - 1):+.3f} %, 64 against 128 "
              f"{100 * (rows[nc0, ns0, 64][i] / default - 1):+.3f} %")


if __name__ == "__main__":
    main()
