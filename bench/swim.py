"""fincli benchmark of `fin swim` (2D): a seed layup's phases, the accuracy against linear theory,
the convergence in steps and panels, and a study of 36 swims on two Dask workers.

    python bench/swim.py            (about 4 minutes on the project's 2-core machine)
    python bench/swim.py --quick    (the seed layup's phases and the convergence only)

1. configs/A-5L.yaml at its defaults (1 m/s, the kick feathered): mesh and assembly, the fin's
   reduced basis, the stepping; `fin swim` end to end.
2. A rigid plate (the plies 1e6 times stiffer) in small heave and pitch: lift and moment against
   Theodorsen, mean thrust and efficiency against Garrick (`flow.reference`), k = 0.1 .. 2.
3. A-5L: mean thrust and efficiency against steps per cycle (32 .. 512) and panels (8 .. 32),
   with the observed order.
4. The shipped swimmer propelled by A-5L and by the 3D A-4L (`--self-propelled`): the swims each
   root-find needed, the time against one swim.
5. 36 designs of A-3L (second ply's length and angle, kick frequency) with analyses [swim] on a
   LocalCluster of 2 workers: designs per minute.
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


def seed_phases():
    from fincli import swim
    from fincli.config import load_case
    from fincli.runs import prepare

    with tempfile.TemporaryDirectory() as d:
        case = load_case(ROOT / "configs" / "A-5L.yaml")
        t0 = time.perf_counter()
        p = prepare(case, d, water=False)
        t1 = time.perf_counter()
        out, a, tm = swim.run(p.system)
        t2 = time.perf_counter()
        wall = []
        for _ in range(2):
            t3 = time.perf_counter()
            r = subprocess.run([sys.executable, "-m", "fincli", "swim", ROOT / "configs" / "A-5L.yaml", "-o",
                                Path(d) / "r.h5", "--mesh-dir", d], capture_output=True, text=True)
            assert r.returncode == 0, r.stderr
            wall.append(time.perf_counter() - t3)
    print(f"A-5L at {a['speed']:g} m/s: {a['cycles']} cycles of {a['steps_per_cycle']} steps, fin basis {a['basis_size']} "
          f"vectors, sheet {a['panels']} terms")
    print(f"  mesh + assembly {t1 - t0:.2f} s (the pool's mesh built once), basis {tm['basis']:.2f} s, stepping "
          f"{tm['stepping']:.2f} s ({1e3 * tm['per_step']:.2f} ms a step); after the basis {tm['stepping']:.2f} s, "
          f"swim.run {t2 - t1:.2f} s")
    print(f"  fin swim end to end (mesh reused): {min(wall):.2f} s")
    print(f"  thrust {a['mean_thrust']:.4g} N/m, power {a['mean_power']:.4g} W/m, efficiency {a['efficiency']:.4f}, "
          f"St {a['strouhal']:.3f}, last-cycle change {a['error_estimate']:.1e}")


def linear_theory():
    sys.path.insert(0, str(ROOT / "tests"))
    from test_swim import STIFF, kick, phasor, theodorsen

    from fincli.config import parse_case
    from fincli.geometry import build_mesh
    from fincli.strip.system import assemble

    case = parse_case(STIFF, "<stiff>")
    s = assemble(case, build_mesh(case), water=False)
    print("\nrigid plate against Theodorsen (lift, moment: amplitude ratio - 1, phase [rad]) and Garrick "
          "(mean thrust, efficiency: ratio - 1)")
    for label, h, p, ph in (("heave 0.01 c", 0.008, 0.0, 0.0), ("pitch 0.5 deg", 0.0, 0.5, 0.0),
                            ("heave + pitch, 90 deg", 0.008, 0.5, 90.0)):
        for k in (0.1, 0.5, 1.0, 2.0):
            out, a, c = kick(s, k, h, p, ph)
            th = theodorsen(c, h, p, ph)
            f = c.dynamic.kinematics.frequency
            rl, rm = phasor(out, "lift", f) / th["lift"], -phasor(out, "moment", f) / th["moment"]
            g = ""
            if h:
                g = (f"; thrust {a['mean_thrust'] / th['thrust'] - 1:+.2e}, efficiency "
                     f"{a['efficiency'] / th['efficiency'] - 1:+.2e}")
            print(f"  {label:<22} k {k:<4}: lift {abs(rl) - 1:+.2e} / {np.angle(rl):+.1e}, moment {abs(rm) - 1:+.2e} / "
                  f"{np.angle(rm):+.1e}{g}")


def convergence():
    from fincli import swim
    from fincli.config import load_case, with_values
    from fincli.runs import prepare

    with tempfile.TemporaryDirectory() as d:
        case = load_case(ROOT / "configs" / "A-5L.yaml", {"swim": {"cycles": 8}})   # one start transient for all
        s = prepare(case, d, water=False).system

        def go(**kw):
            a = swim.run(s, case=with_values(case, {f"swim.{k}": v for k, v in kw.items()}))[1]
            return np.array([a["mean_thrust"], a["efficiency"]]), a["steps_per_cycle"]

        best, _ = go(steps_per_cycle=1024)
        print("\nA-5L, 8 cycles: mean thrust and efficiency against the steps per cycle (against 1024 steps)")
        prev = None
        for n in (32, 64, 128, 256, 512):
            v, _ = go(steps_per_cycle=n)
            e = np.abs(v / best - 1)
            order = "" if prev is None else f", order {np.log2(prev[0] / e[0]):.2f} / {np.log2(prev[1] / e[1]):.2f}"
            print(f"  {n:>4} steps: thrust {v[0]:.5g} ({e[0]:.2e}), efficiency {v[1]:.5f} ({e[1]:.2e}){order}")
            prev = e
        v, n = go()
        print(f"  default ({n} steps, 16 panels): thrust {np.abs(v[0] / best[0] - 1):.2e}, efficiency "
              f"{np.abs(v[1] / best[1] - 1):.2e} from the converged values")
        print("panels (Glauert terms), default steps")
        ref_p, _ = go(panels=48)
        for p in (8, 16, 32):
            v, _ = go(panels=p)
            e = np.abs(v / ref_p - 1)
            print(f"  {p:>3} terms: thrust {v[0]:.6g} ({e[0]:.1e} from 48), efficiency {v[1]:.6f} ({e[1]:.1e})")


def cruise():
    """The shipped swimmer propelled by A-5L (2D) and A-4L (3D): the swims each root-find needed and
    the whole command's time against one `fin swim` at a prescribed speed (the mesh reused)."""
    print("\nself-propelled (configs/swimmer.yaml), whole commands with the mesh reused")
    with tempfile.TemporaryDirectory() as d:
        for cfg in (ROOT / "configs" / "A-5L.yaml", ROOT / "configs" / "3d" / "A-4L.yaml"):
            times = {}
            for name, extra in (("mesh", []), ("one swim", []), ("cruise", ["--self-propelled"])):
                t0 = time.perf_counter()
                r = subprocess.run([sys.executable, "-m", "fincli", "swim", cfg, "-o", Path(d) / "r.h5", "--mesh-dir", d,
                                    *extra], capture_output=True, text=True)
                assert r.returncode == 0, r.stderr
                times[name] = time.perf_counter() - t0
            line = next(x for x in r.stdout.splitlines() if "self-propelled  " in x).split()
            print(f"  {cfg.relative_to(ROOT)}: {line[1]} m/s in {r.stderr.count('trial ')} swims, {times['cruise']:.1f} s "
                  f"against {times['one swim']:.1f} s for one swim: {times['cruise'] / times['one swim']:.2f} times")


STUDY = """base: {base}
vary:
  fin.layers[1].length: [0.5, 0.6, 0.7]
  fin.layers[1].angle: [0, 45, 90]
  swim.kinematics.frequency: {{from: 0.2, to: 0.35, num: 4}}
analyses: [swim]
"""


def study():
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "s.yaml").write_text(STUDY.format(base=ROOT / "configs" / "A-3L.yaml"))
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "fincli", "sweep", Path(d) / "s.yaml", "-o", Path(d) / "out",
                            "--workers", "2"], capture_output=True, text=True)
        dt = time.perf_counter() - t0
        assert r.returncode == 0, r.stderr
        print(f"\n36 swim designs of A-3L on 2 workers: {dt:.1f} s, {36 / dt * 60:.1f} designs/min ({r.stdout.splitlines()[0]})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    print(f"fincli swim benchmark, {time.strftime('%Y-%m-%d %H:%M %Z')}")
    seed_phases()
    if not a.quick:
        linear_theory()
    convergence()
    if not a.quick:
        cruise()
        study()


if __name__ == "__main__":
    main()
