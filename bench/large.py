"""fincli benchmark of large deflection (`fin.deflection: large`): `fin static` and `fin swim` with
`large` against `small`, whole commands with the mesh reused (the best of two runs), and the
large runs' phases.

    python bench/large.py            (about 8 minutes on the project's 2-core machine)
    python bench/large.py --quick    (the 2D lines only)

1. `fin static configs/A-3L.yaml` with the seed tip force (10 N/m), small and large; and at
   200 N/m (the tip 17 % of the length down), large.
2. `fin swim configs/A-5L.yaml` (2D) small and large: the ratio, and the large run's phases
   (the reduced basis with its modal derivatives and sampled elements, the stepping, the check).
3. `fin swim configs/3d/A-4L.yaml` small and large, the same.
4. `fin swim configs/3d/A-5L.yaml` large: its reduced plate fails its check, and `swim.structure:
   auto` swims it again condensed (`flow.condensed3d`): the whole command and its phases.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(args: list, d: str) -> tuple[float, str]:
    """(the best wall time of two runs [s], the last run's stdout) of a `fin` command, the mesh kept
    in d (the first run of a case makes it; bench runs after `make setup`)."""
    best, out = float("inf"), ""
    for _ in range(2):
        t = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "fincli", *map(str, args), "-o", Path(d) / "r.h5", "--mesh-dir", d,
                            "--timings"], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        best, out = min(best, time.perf_counter() - t), r.stdout
    return best, out


def _timings(out: str) -> str:
    m = re.search(r"timings \[s\]: (.*)", out)
    return m.group(1) if m else ""


def _line(out: str, word: str) -> str:
    return next((line.strip() for line in out.splitlines() if word in line), "")


def static(d: str):
    cfg = ROOT / "configs" / "A-3L.yaml"
    _run(["static", cfg], d)                                        # the mesh, once
    ts, _ = _run(["static", cfg], d)
    tl, out = _run(["static", cfg, "--deflection", "large"], d)
    print(f"fin static A-3L, seed tip force 10 N/m: small {ts:.2f} s, large {tl:.2f} s whole command ({tl / ts:.2f}x); "
          f"large's phases: {_timings(out)}")
    print(f"  {_line(out, 'Newton')}")
    tl2, out = _run(["static", cfg, "--deflection", "large", "--tip-force", "0,-200"], d)
    print(f"fin static A-3L, 200 N/m, large: {tl2:.2f} s; {_line(out, 'Newton')}; {_line(out, 'tip deflection')}")


def swim(cfg: Path, d: str, label: str):
    ts, outs = _run(["swim", cfg], d)
    tl, outl = _run(["swim", cfg, "--deflection", "large"], d)
    print(f"fin swim {label}: small {ts:.1f} s, large {tl:.1f} s whole command: {tl / ts:.2f}x")
    print(f"  small's phases: {_timings(outs)}")
    print(f"  large's phases: {_timings(outl)}")
    print(f"  large: {_line(outl, 'Newton iterations')}")
    for word in ("mean thrust", "efficiency", "tip deflection"):
        print(f"  small {_line(outs, word)}  |  large {_line(outl, word)}")


def condensed(cfg: Path, d: str, label: str):
    """A layup whose reduced plate fails its check: `swim.structure: auto` swims it again with the
    condensed plate (one run: about 3 minutes)."""
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "fincli", "swim", str(cfg), "--deflection", "large", "-o",
                        Path(d) / "c.h5", "--mesh-dir", d, "--timings"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    print(f"fin swim {label} large, auto: {time.perf_counter() - t:.1f} s whole command (the reduced plate, then the "
          f"condensed one); phases: {_timings(r.stdout)}")
    print(f"  {_line(r.stdout, 'Newton iterations')}")
    for word in ("mean thrust", "efficiency", "tip deflection"):
        print(f"  {_line(r.stdout, word)}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    print(f"fincli large-deflection benchmark, {time.strftime('%Y-%m-%d %H:%M %Z')}")
    with tempfile.TemporaryDirectory() as d:
        static(d)
        swim(ROOT / "configs" / "A-5L.yaml", d, "A-5L (2D)")
        if not a.quick:
            swim(ROOT / "configs" / "3d" / "A-4L.yaml", d, "A-4L (3D)")
            condensed(ROOT / "configs" / "3d" / "A-5L.yaml", d, "A-5L (3D)")


if __name__ == "__main__":
    main()
