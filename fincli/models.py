"""The registry of fincli's models: a case's `model:` -> its `model.Kind` (meshes, assembly,
units, mesh figure, the stream of `fin swim`). The one place that knows the concrete models;
the runs, the writers and the command line ask it and never test which model a case has.

    2d   the strip of `strip.system`: the ply stack in plane strain or stress, P2 in a 2D pool (P1)
    3d   the plate of `plate.system`: MITC4 with its planform and laminates, in a 3D pool
         (`plate.pool`, P1 tetrahedra, the pressure doubled across the plate)
"""

from __future__ import annotations

from .model import Kind


def _strip() -> Kind:
    from .strip import system
    from .meshing import strip

    def figure(mesh, path, title=""):
        from .report.plots import figure_mesh

        return figure_mesh(mesh, path, title)

    return Kind("2d", {"fin": strip.RECIPE},
                lambda case, meshes, water: system.assemble(case, meshes["fin"], water=water),
                {"force": "N/m", "moment": "N m/m", "energy": "J/m", "power": "W/m"}, figure, ("fin_size", "far_size"),
                "sheet")


def _plate() -> Kind:
    from .meshing import box, planform
    from .plate import pool, system

    def assemble(case, meshes, water):
        s = system.assemble(case, meshes["fin"])
        return pool.add_water(s, meshes["pool"]) if water else s

    def figure(mesh, path, title=""):
        from .report.plots import figure_planform_mesh

        return figure_planform_mesh(mesh, path, title)

    return Kind("3d", {"fin": planform.RECIPE, "pool": box.RECIPE}, assemble,
                {"force": "N", "moment": "N m", "energy": "J", "power": "W"}, figure,
                ("fin_size", "far_size", "far_slope", "edge_slope"), "lattice")


_MAKERS = {"2d": _strip, "3d": _plate}
_KINDS: dict = {}


def kind(name: str) -> Kind:
    """The model of that name (`config.build_case` has checked it is one of these)."""
    if name not in _KINDS:
        _KINDS[name] = _MAKERS[name]()
    return _KINDS[name]


def of(case) -> Kind:
    """The model of a case."""
    return kind(case.model)
