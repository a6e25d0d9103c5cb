"""fincli benchmark of design studies: designs per minute with 1 and 2 local workers, and one
A-5L-size design's evaluation by phase.

    python bench/study.py

The sweep: A-5L at its default mesh, ply 2 at 0.55 / 0.6 / 0.65 / 0.7 m and 0 / 90 deg
(8 designs), modal (vacuum and water, 4 modes) and 10 s of dynamics on the reduced solver,
each design meshing on its own worker.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDY = f"""base: {ROOT / 'configs' / 'A-5L.yaml'}
vary:
  fin.layers[1].length: [0.55, 0.6, 0.65, 0.7]
  fin.layers[1].angle: [0, 90]
analyses: [modal, dynamic]
"""


def sweep(d: Path, workers: int) -> float:
    out = d / f"w{workers}"
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "fincli", "sweep", d / "s.yaml", "-o", out, "--workers", str(workers)],
                       capture_output=True, text=True, cwd=ROOT)
    if p.returncode != 0:
        sys.exit(p.stderr)
    return time.perf_counter() - t0


def main():
    sys.path.insert(0, str(ROOT))
    from fincli.study.evaluate import evaluate
    from fincli.study.run import make_designs
    from fincli.study.spec import load_study

    print(f"fincli study benchmark, {time.strftime('%Y-%m-%d %H:%M %Z')}")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "s.yaml").write_text(STUDY)
        t1 = sweep(d, 1)
        t2 = sweep(d, 2)
        print(f"  8 A-5L designs: 1 worker {t1:.1f} s ({8 / t1 * 60:.1f} designs/min), "
              f"2 workers {t2:.1f} s ({8 / t2 * 60:.1f} designs/min): {t1 / t2:.2f}x")
        study = load_study(d / "s.yaml")
        tasks, _ = make_designs(study, ["one"], [{"fin.layers[1].length": 0.6, "fin.layers[1].angle": 90}], d / "one",
                                keep=False)
        row = evaluate(tasks[0])
    print(f"  one design, in-process: {row['time']:.2f} s")
    for k, v in row["phases"].items():
        if k.endswith("per_step"):
            continue
        print(f"    {k:<36} {v:.3f} s")


if __name__ == "__main__":
    main()
