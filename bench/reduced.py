"""fincli benchmark of `fin dynamic`: the reduced solver against the full one.

    python bench/reduced.py                # everything below (about 6 minutes)
    python bench/reduced.py --quick        # A-5L end to end and the long run only

1. A-5L, 10 s at dt = 0.01: `fin dynamic --solver reduced` and `--solver full` end to end
   (wall time of the command, mesh reused), the speed-up, and the reduced run's phases.
2. The reduced stepping per step at the default mesh and at fin_size / 2 (4x the dofs).
3. A-5L, 100 s at dt = 0.001 (100 000 steps, a snapshot every 1000) with the reduced
   solver, end to end.
4. All eight seed configs, 10 s: thrust, lift, moment and tip of the reduced run against
   the full one, each as max |reduced - full| / max |full|, beside the run's own estimate;
   then A-2L with Rayleigh damping and absorbing sides (left, right, bottom), from the
   quasi-static state and from rest, after 0.1, 0.5 and 2 s.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = ["A-2L", "A-3L", "A-4L", "A-5L", "B-2L", "B-3L", "B-4L", "B-5L"]
SERIES = ("thrust", "lift", "moment")


def fin(*args) -> float:
    """Run `fin` and return its wall time."""
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "fincli", *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    if p.returncode != 0:
        sys.exit(f"fin {' '.join(map(str, args))} failed:\n{p.stderr}")
    return time.perf_counter() - t0


def read(path: Path) -> dict:
    with h5py.File(path) as f:
        g = f["dynamic"]
        out = {q: g[q][()] for q in SERIES + ("time",)}
        out["tip"] = g["tip_displacement"][()][:, 1]
        out["attrs"] = dict(g.attrs)
    return out


def errors(red: dict, full: dict, after: float = 0.0) -> dict:
    sel = full["time"] >= after - 1e-9
    return {q: float(np.abs(red[q][sel] - full[q][sel]).max() / np.abs(full[q]).max())
            for q in SERIES + ("tip",)}


def phases(config: Path, **over) -> dict:
    """The reduced run's phase timings, in-process (mesh reused)."""
    sys.path.insert(0, str(ROOT))
    from fincli import reduced
    from fincli.config import load_case
    from fincli.runs import prepare

    case = load_case(config, over or None)
    t0 = time.perf_counter()
    prep = prepare(case, ROOT / "meshes")
    t1 = time.perf_counter()
    _, _, tm, info = reduced.run(prep.system)
    tm = {"prepare (mesh reused, assembly)": t1 - t0, **tm}
    return {"timings": tm, "info": info, "dofs": prep.system.n_u + prep.system.n_p}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="sections 1 and 3 only")
    a = ap.parse_args()
    cfg = ROOT / "configs" / "A-5L.yaml"
    print(f"fincli reduced-dynamics benchmark, {time.strftime('%Y-%m-%d %H:%M %Z')}\n")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        fin("mesh", cfg)                                   # build or reuse the mesh once
        t_red = min(fin("dynamic", cfg, "--solver", "reduced", "-o", d / "red.h5") for _ in range(3))
        t_full = fin("dynamic", cfg, "--solver", "full", "-o", d / "full.h5")
        red, full = read(d / "red.h5"), read(d / "full.h5")
        print("1. A-5L, 10 s at dt = 0.01, `fin dynamic` end to end (mesh reused)")
        print(f"   reduced {t_red:.2f} s (best of 3), full {t_full:.2f} s: {t_full / t_red:.1f}x")
        e = errors(red, full)
        print("   reduced vs full: " + ", ".join(f"{q} {v:.1e}" for q, v in e.items())
              + f"; estimate {red['attrs']['error_estimate']:.1e}, basis {red['attrs']['basis_size']}")
        ph = phases(cfg)
        print("   reduced phases [s]: " + ", ".join(f"{k} {v:.3f}" for k, v in ph["timings"].items() if k != "per_step"))
        print(f"   ({ph['info']['solves']} solves with the factors of K and H, {ph['info']['blocks']} blocks)\n")

        if not a.quick:
            print("2. reduced stepping per step against the mesh")
            for scale in (1.0, 0.5):
                from fincli.config import load_case

                base = load_case(cfg)
                ph = phases(cfg, mesh={"fin_size": base.mesh.fin_size * scale})
                print(f"   fin_size x {scale}: {ph['dofs']} dofs, basis {ph['info']['basis_size']}, "
                      f"step {ph['timings']['per_step'] * 1e6:.1f} us, "
                      f"basis and choice {ph['timings']['basis and choice']:.2f} s")
            print()

        # Snapshots every 1000 steps (100 of them, as the default run keeps): every 10th step
        # would be 10 001 fields, 8.5 GB.
        t_long = fin("dynamic", cfg, "--duration", 100, "--time-step", 1e-3, "--save-every", 1000, "-o", d / "long.h5")
        long = read(d / "long.h5")
        print(f"3. A-5L, 100 s at dt = 0.001 (100 000 steps), reduced, end to end: {t_long:.2f} s "
              f"(estimate {long['attrs']['error_estimate']:.1e})\n")
        if a.quick:
            return

        print("4. the seed configs, 10 s: max |reduced - full| / max |full|")
        print(f"   {'case':<6} {'thrust':>9} {'lift':>9} {'moment':>9} {'tip':>9} {'estimate':>9} {'basis':>6} "
              f"{'full [s]':>9} {'red. [s]':>9}")
        for c in CASES:
            path = ROOT / "configs" / f"{c}.yaml"
            tf = fin("dynamic", path, "--solver", "full", "-o", d / f"{c}.full.h5")
            tr = fin("dynamic", path, "--solver", "reduced", "-o", d / f"{c}.red.h5")
            r, f = read(d / f"{c}.red.h5"), read(d / f"{c}.full.h5")
            e = errors(r, f)
            print(f"   {c:<6} " + " ".join(f"{e[q]:>9.1e}" for q in SERIES + ("tip",))
                  + f" {r['attrs']['error_estimate']:>9.1e} {r['attrs']['basis_size']:>6} {tf:>9.2f} {tr:>9.2f}")
        print("\n   A-2L, Rayleigh damping (mass 0.1, stiffness 1e-4), absorbing left, right and bottom:")
        for start in ("quasi-static", "rest"):
            case = d / f"damped-{start}.yaml"
            case.write_text(f"extends: {ROOT / 'configs' / 'A-2L.yaml'}\nname: A-2L-damped\n"
                            "pool: {boundaries: {left: absorbing, right: absorbing, bottom: absorbing}}\n"
                            f"dynamic: {{start: {start}, damping: {{mass: 0.1, stiffness: 1.0e-4}}}}\n")
            fin("dynamic", case, "--solver", "full", "-o", d / "df.h5")
            fin("dynamic", case, "--solver", "reduced", "-o", d / "dr.h5")
            r, f = read(d / "dr.h5"), read(d / "df.h5")
            for after in (0.0, 0.1, 0.5, 2.0):
                e = errors(r, f, after)
                print(f"   start {start:<12} after {after:>3} s: " + ", ".join(f"{q} {v:.1e}" for q, v in e.items()))


if __name__ == "__main__":
    main()
