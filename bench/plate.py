"""fincli benchmark of the 3D fin (the MITC4 plate): configs/3d/A-5L.yaml at its element size
(0.02 m) and at half of it.

    python bench/plate.py

Phases: mesh (gmsh, planform and ply regions in quadrilaterals), assembly (K and M, five
unknowns a node), ordering (nested dissection), the vacuum eigen-solve (8 modes, the LU of K
inside), a static solve; dofs and f1.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fincli import modal  # noqa: E402
from fincli.config import load_case  # noqa: E402
from fincli.geometry import build_mesh  # noqa: E402
from fincli.plate.system import assemble, load_vector, static_solve  # noqa: E402


def main():
    cfg = ROOT / "configs" / "3d" / "A-5L.yaml"
    print(f"fincli plate benchmark, {cfg.name} (3D), {time.strftime('%Y-%m-%d %H:%M %Z')}")
    for h in (0.02, 0.01):
        case = load_case(cfg, {"mesh": {"fin_size": h}})
        t = [time.perf_counter()]
        mesh = build_mesh(case)
        t.append(time.perf_counter())
        s = assemble(case, mesh)
        t.append(time.perf_counter())
        s.order("u")
        t.append(time.perf_counter())
        r = modal.solve_vacuum(s, 8)
        t.append(time.perf_counter())
        static_solve(s, load_vector(s, (0.0, -10.0)))
        t.append(time.perf_counter())
        names = ("mesh", "assembly", "ordering", "eig vacuum (8 modes)", "static solve")
        print(f"  element size {h * 1e3:.0f} mm: {len(mesh.quads)} quadrilaterals, {s.n_u} dofs, f1 {r.frequency[0]:.4f} Hz")
        print("    " + ", ".join(f"{n} {b - a:.3f} s" for n, a, b in zip(names, t, t[1:])) + f"; total {t[-1] - t[0]:.2f} s")


if __name__ == "__main__":
    main()
