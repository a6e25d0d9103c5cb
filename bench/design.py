"""fincli benchmark of designing planform and layup together (`fin optimize` on the 3D swim).

    python bench/design.py            (about 3 minutes on the project's 2-core machine)

1. `fin optimize configs/studies/3d-design.yaml` (24 trials on two local workers): designs per
   minute over the whole command, each design's own time, the Pareto set.
2. The design loop's check, `fin optimize configs/studies/glide-taper.yaml`: 16 glides of a rigid
   trapezoid of aspect ratio 8 over its taper at a fixed span and area; the best taper and span
   efficiency the loop finds, beside lifting-line theory's best untwisted trapezoid (a taper of
   0.36, e 0.988) and the steady lattice's (0.48, e 0.996; both computed in
   tests/test_planforms.py::test_the_design_loop_finds_the_best_untwisted_trapezoid).
"""

from __future__ import annotations

import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def optimize(study: Path, out: Path) -> tuple[float, list[dict]]:
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "fincli", "optimize", str(study), "-o", str(out), "--workers", "2"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with open(out / "designs.csv") as f:
        return time.perf_counter() - t, list(csv.DictReader(f))


def main():
    print(f"fincli design benchmark, {time.strftime('%Y-%m-%d %H:%M %Z')}")
    with tempfile.TemporaryDirectory() as d:
        wall, rows = optimize(ROOT / "configs" / "studies" / "3d-design.yaml", Path(d) / "design")
        ok = [r for r in rows if r["status"] == "ok"]
        each = sorted(float(r["time"]) for r in ok)
        print(f"3d-design: {len(rows)} trials ({len(ok)} ran) in {wall:.1f} s on two workers: "
              f"{60 * len(rows) / wall:.1f} designs a minute (goal 12); a design {each[len(each) // 2]:.1f} s "
              f"(median; {each[0]:.1f}-{each[-1]:.1f})")
        with open(Path(d) / "design" / "pareto.csv") as f:
            for r in csv.DictReader(f):
                print(f"  Pareto {r['id']}: span {float(r['fin.planform.span']):.3f} m, taper "
                      f"{float(r['fin.planform.taper']):.2f}, efficiency {float(r['swim_efficiency']):.4f}, "
                      f"net thrust {float(r['swim_net_thrust']):.2f} N, mass {float(r['mass']):.3f} kg, "
                      f"tip {1e3 * float(r['swim_tip_peak']):.0f} mm")
        wall, rows = optimize(ROOT / "configs" / "studies" / "glide-taper.yaml", Path(d) / "glide")
        ok = sorted((r for r in rows if r["status"] == "ok"), key=lambda r: -float(r["span_efficiency"]))
        best = ok[0]
        print(f"glide-taper: {len(rows)} glides in {wall:.1f} s; the best taper {float(best['fin.planform.taper']):.3f}, "
              f"span efficiency {float(best['span_efficiency']):.4f} (lifting line: 0.36, 0.988; steady lattice: "
              "0.48, 0.996)")
        for r in sorted(ok, key=lambda r: float(r["fin.planform.taper"])):
            print(f"  taper {float(r['fin.planform.taper']):.3f}: e {float(r['span_efficiency']):.4f}")


if __name__ == "__main__":
    main()
