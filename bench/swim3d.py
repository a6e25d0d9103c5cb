"""fincli benchmark of `fin swim` on a 3D plate: a shipped layup's phases and its ratio to the 2D
run, the Biot-Savart kernel (numba against numpy), and the convergence of the defaults in the
lattice's size, the steps per cycle and the wake (its length, its merging).

    python bench/swim3d.py            (about 10 minutes on the project's 2-core machine)
    python bench/swim3d.py --quick    (the phases and the kernel only)
    python bench/swim3d.py --planform (section 4 only)

1. configs/3d/A-4L.yaml at its defaults (1 m/s, the seed study's kick): mesh and assembly, the
   plate's reduced basis, the stepping; `fin swim` end to end, and the same for configs/A-4L.yaml
   (2D): the ratio.
2. The velocity of 2e3 segments at 2e3 points: the compiled kernel against numpy's vectorised
   form of the same law (ns per point-segment pair).
3. A-4L (3D): mean thrust, efficiency and the lift's first harmonic against the lattice's
   chordwise rings (8 .. 32; across the span as many, at least 16: `swim.lattice_rings`), the steps per cycle (64 .. 512; the plate held rigid
   beside it) and the wake's length (10 .. 80 chords) and merging.
4. Planform against bending: the eight 3D layups on the shipped planform, on a rectangle of the
   same length and area, and as the 2D strip; then the three made rigid (every modulus 1e4
   times), which leaves the planform alone.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
A4 = ROOT / "configs" / "3d" / "A-4L.yaml"


def _wall(config: Path, d: str) -> float:
    best = np.inf
    for _ in range(2):
        t = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "fincli", "swim", config, "-o", Path(d) / "r.h5", "--mesh-dir", d],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        best = min(best, time.perf_counter() - t)
    return best


def phases():
    from fincli import swim
    from fincli.config import load_case
    from fincli.runs import prepare

    with tempfile.TemporaryDirectory() as d:
        case = load_case(A4)
        t0 = time.perf_counter()
        p = prepare(case, d, water=False)
        t1 = time.perf_counter()
        _, a, tm = swim.run(p.system)
        t2 = time.perf_counter()
        w3 = _wall(A4, d)
        w2 = _wall(ROOT / "configs" / "A-4L.yaml", d)
    print(f"A-4L (3D) at {a['speed']:g} m/s: {a['cycles']} cycles of {a['steps_per_cycle']} steps, plate basis "
          f"{a['basis_size']} vectors, {a['stream']}")
    print(f"  mesh + assembly {t1 - t0:.2f} s, basis {tm['basis']:.2f} s, stepping {tm['stepping']:.2f} s "
          f"({1e3 * tm['per_step']:.2f} ms a step); swim.run {t2 - t1:.2f} s")
    print(f"  fin swim end to end (mesh reused): 3D {w3:.2f} s, 2D (configs/A-4L.yaml) {w2:.2f} s: ratio {w3 / w2:.1f}")
    print(f"  thrust {a['mean_thrust']:.4g} N, power {a['mean_power']:.4g} W, efficiency {a['efficiency']:.4f}, "
          f"St {a['strouhal']:.3f}, last-cycle change {a['error_estimate']:.1e}")


def _numpy_velocity(P, A, B, G, core):
    r1 = P[:, None] - A[None]
    r2 = P[:, None] - B[None]
    r0 = (B - A)[None]
    c = np.cross(r1, r2)
    n1, n2 = np.linalg.norm(r1, axis=-1), np.linalg.norm(r2, axis=-1)
    dot = np.einsum("pmk,pmk->pm", r0, r1 / n1[..., None] - r2 / n2[..., None])
    k = dot / (4 * np.pi * (np.einsum("pmk,pmk->pm", c, c) + core ** 2 * np.einsum("pmk,pmk->pm", r0, r0)))
    return np.einsum("pm,pmk,m->pk", k, c, G)


def kernel():
    from fincli.flow import lattice as lat

    rng = np.random.default_rng(1)
    n = 2000
    P, A, B, G = rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), rng.normal(size=n)
    lat.velocity(P[:10], A[:10], B[:10], G[:10], 1e-3)                 # compiled (or read from the cache)
    t = time.perf_counter()
    v = lat.velocity(P, A, B, G, 1e-3)
    tn = time.perf_counter() - t
    t = time.perf_counter()
    w = _numpy_velocity(P, A, B, G, 1e-3)
    tp = time.perf_counter() - t
    print(f"\nBiot-Savart, {n} x {n} point-segment pairs: numba {1e9 * tn / n ** 2:.1f} ns a pair, numpy "
          f"{1e9 * tp / n ** 2:.1f} ns: {tp / tn:.0f} times; largest difference {np.abs(v - w).max():.1e}")


def convergence():
    from fincli import swim
    from fincli.config import load_case, with_values
    from fincli.flow import stream3d
    from fincli.runs import prepare

    with tempfile.TemporaryDirectory() as d:
        case = load_case(A4)
        s = prepare(case, d, water=False).system

        def go(**kw):
            o, a = swim.run(s, case=with_values(case, {f"swim.{k}": v for k, v in kw.items()}))[:2]
            h, sel = o["histories"], o["last_cycle"]
            t = h["time"][sel]
            w = 2 * np.pi / (t[-1] - t[0] + t[1] - t[0])
            lift = abs(2 * np.mean(h["lift"][sel] * np.exp(-1j * w * t)))
            return np.array([a["mean_thrust"], a["efficiency"], lift])

        base = go()
        print("\nA-4L (3D): mean thrust, efficiency and lift's first harmonic against the lattice's chordwise rings "
              "(default steps)")
        rows = {n: go(panels=n) for n in (8, 12, 16, 24, 32)}
        for n, v in rows.items():
            e = v / rows[32] - 1
            print(f"  {n:>3} x {swim.lattice_rings(with_values(case, {'swim.panels': n}))[1]:>2} rings: thrust {v[0]:.5g} N ({e[0]:+.1e} from 32), "
                  f"efficiency {v[1]:.5f} ({e[1]:+.1e}), lift {v[2]:.5g} N ({e[2]:+.1e})", flush=True)
        print("steps per cycle (default rings): the change at each doubling")
        prev = None
        for n in (64, 128, 256, 512):
            v = go(steps_per_cycle=n)
            d = "" if prev is None else f" ({v[0] / prev[0] - 1:+.1e}, {v[1] / prev[1] - 1:+.1e})"
            print(f"  {n:>4} steps: thrust {v[0]:.5g}, efficiency {v[1]:.5f}{d}")
            prev = v
        rigid_steps(case)
        print("the wake: its length (chords; default 40) and its merging far downstream (default after 16 rows)")
        long = go(wake_length=80.0)
        for L in (10.0, 20.0, 40.0):
            v = go(wake_length=L)
            e = np.abs(v / long - 1)
            print(f"  {L:>4g} chords: thrust {e[0]:.1e}, efficiency {e[1]:.1e} from 80 chords")
        stream3d.MERGE_AFTER = 0
        t = time.perf_counter()
        v = go()
        t = time.perf_counter() - t
        stream3d.MERGE_AFTER = 16
        e = np.abs(v / base - 1)
        print(f"  no merging ({t:.1f} s): thrust {e[0]:.1e}, efficiency {e[1]:.1e} from the default")


def rigid_steps(case):
    """The same kick on the plate held rigid (the lattice alone): its change with the steps."""
    from fincli import swim
    from fincli.dynamic import Motion
    from fincli.flow import stream3d as s3
    from fincli.flow.lattice import Lattice

    L = Lattice.of(np.asarray(case.fin.planform.outline, float), 6, 12)
    k = swim.kick(case)
    pivot = np.array([*case.fin.pivot, 0.0])
    got = {}
    for spc in (128, 512):
        dt = 1 / (k.frequency * spc)
        s = s3.Stream3D(s3.rigid(L), L, Motion.of(k), pivot, pivot, case.swim.speed, case.water_density, dt,
                        max_age=int(case.swim.wake_length * L.rings[-1, :, 0].max() / (case.swim.speed * dt)))
        out = [s.step() for _ in range(3 * spc)][-spc:]
        T, P = np.mean([o["thrust"] for o in out]), np.mean([o["power"] for o in out])
        got[spc] = np.array([T, T * case.swim.speed / P])
    e = got[128] / got[512] - 1
    print(f"  the plate held rigid, 6 x 12 rings: 128 against 512 steps, thrust {e[0]:+.1e}, efficiency {e[1]:+.1e}")


def planform():
    """What the shipped planform does beside a rectangle of its length and area (AR 0.63 against
    1.28; the root 0.51 m wide against 0.24) and the 2D strip, flexible and rigid."""
    from fincli import swim
    from fincli.config import load_case
    from fincli.runs import prepare

    shipped = load_case(A4).fin.planform
    w = shipped.area / shipped.length
    rect = {"fin": {"planform": {"outline": [[0.0, -w / 2], [0.0, w / 2], [shipped.length, w / 2],
                                             [shipped.length, -w / 2]]}}}
    rigid = {"materials": {"ply": {"micromechanics": {"fiber": {"E": 38.0e13}, "matrix": {"E": 3.45e13}}}}}
    print(f"\nPlanform against bending (1 m/s, the seed kick): the shipped planform ({shipped.area:.4f} m^2), "
          f"a rectangle {shipped.length:g} x {w:.4f} m of the same area, the 2D strip")
    print(f"  {'':6} {'thrust [N]':>17} {'efficiency':>23} {'tip peak [m]':>23}")
    print(f"  {'':6} {'shipped':>8} {'rect':>8} {'shipped':>7} {'rect':>7} {'2D':>7} {'shipped':>7} {'rect':>7} {'2D':>7}")
    with tempfile.TemporaryDirectory() as d:
        def go(path, over):
            return swim.run(prepare(load_case(path, over), d, water=False).system)[1]

        layups = ("A-2L", "A-3L", "A-4L", "A-5L", "B-2L", "B-3L", "B-4L", "B-5L")
        for name, layup, extra in [(n, n, {}) for n in layups] + [("rigid", "A-4L", rigid)]:
            three, two = ROOT / "configs" / "3d" / f"{layup}.yaml", ROOT / "configs" / f"{layup}.yaml"
            a, r, s = go(three, extra), go(three, {**extra, **rect}), go(two, extra)
            print(f"  {name:6} {a['mean_thrust']:8.2f} {r['mean_thrust']:8.2f} {a['efficiency']:7.4f} "
                  f"{r['efficiency']:7.4f} {s['efficiency']:7.4f} {a['tip_peak']:7.3f} {r['tip_peak']:7.3f} "
                  f"{s['tip_peak']:7.3f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--planform", action="store_true")
    a = ap.parse_args()
    print(f"fincli 3D swim benchmark, {time.strftime('%Y-%m-%d %H:%M %Z')}")
    if a.planform:
        planform()
        return
    phases()
    kernel()
    if not a.quick:
        convergence()
        planform()


if __name__ == "__main__":
    main()
