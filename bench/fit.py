"""fincli benchmark of `fin fit`: two constants of A-5L from its first three dry frequencies
and a tip deflection, computed at known constants (fibre fraction 0.55, matrix 3.0 GPa) and
fitted from the nominal ones (0.6, 3.45 GPa) on the default mesh.

    python bench/fit.py

Prints the time of the fit (set-up, which meshes or reuses the mesh, and the least-squares
iterations), the model evaluations, the eigen-solves and linear solves, and the result.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fincli import fit  # noqa: E402
from fincli.runs import prepare  # noqa: E402

PARS = {"materials.ply.micromechanics.fiber_fraction": {"from": 0.4, "to": 0.75},
        "materials.ply.micromechanics.matrix.E": {"from": 1.0e9, "to": 6.0e9}}
TRUE = np.array([0.55, 3.0e9])
SHAPE = [{"medium": "vacuum", "mode": k} for k in (1, 2, 3)] + [{"static": "tip"}]


def measurement_file(d: Path, values, sigmas) -> Path:
    meas = [dict(m, **{"deflection" if "static" in m else "frequency": float(v)}, sigma=float(s))
            for m, v, s in zip(SHAPE, values, sigmas)]
    path = d / "a5l.yaml"
    path.write_text(yaml.safe_dump({"parameters": PARS, "measurements": meas}, sort_keys=False))
    return path


def main():
    case = ROOT / "configs" / "A-5L.yaml"
    mesh_dir = ROOT / "meshes"

    def prep(c, water):
        return prepare(c, mesh_dir, water=water).system

    print(f"fincli fit benchmark, A-5L, {time.strftime('%Y-%m-%d %H:%M %Z')}")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        ones = measurement_file(d, np.ones(4), np.ones(4))
        t0 = time.perf_counter()
        clean = fit.Evaluator(fit.load_fit(case, ones), prep).values(TRUE)
        t_data = time.perf_counter() - t0
        ff = fit.load_fit(case, measurement_file(d, clean, 0.005 * clean))
        r = fit.fit(ff, prep)
    print(f"  synthetic data (one evaluation at the true constants, mesh reused or built): {t_data:.2f} s")
    modes = max(m["mode"] for m in SHAPE if "mode" in m) + 2
    print(f"  fit: {r.time:.2f} s, {r.evaluations} evaluations, {r.solves['eigen']} eigen-solves "
          f"({modes} modes each), {r.solves['linear']} linear solves")
    for prm, v, s, t in zip(r.parameters, r.values, r.std, TRUE):
        print(f"  {prm.path:<46} fitted {v:.6g} +- {s:.2g} (true {t:.6g}, {(v - t) / s:+.2f} std errors)")


if __name__ == "__main__":
    main()
